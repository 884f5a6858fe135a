#!/usr/bin/env bash
# `trackride ride-metrics` and a run's ride metrics: a run's summary agrees
# with the metrics of its own time series (the model's accelerations at every
# 1 ms), a sine gives the closed-form absorbed power, bad signals exit 2 in
# one line naming the file and the line.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
"$exe" run "$src/scenarios/paper/pit_30kmh.json" --set output_interval_s=0.001 --out "$tmp/run" >/dev/null \
  || { echo "FAIL run"; fail=1; }
"$exe" ride-metrics "$tmp/run/timeseries.csv" --point driver --settle-s 0 --impacts "$tmp/run/impacts.csv" \
  --out "$tmp/m.json" >/dev/null || { echo "FAIL ride-metrics on a time series"; fail=1; }
"$exe" ride-metrics "$tmp/run/timeseries.csv" --point driver --settle-s 0 --out "$tmp/no_impacts.json" >/dev/null \
  || { echo "FAIL ride-metrics on a time series without its impacts"; fail=1; }
/usr/bin/python3 - "$tmp/m.json" "$tmp/run/summary.json" "$tmp/no_impacts.json" "$tmp/run/impacts.csv" <<'PY' || fail=1
import json, sys
m = json.load(open(sys.argv[1])); s = json.load(open(sys.argv[2]))["ride"]["driver"]
for axis in ("vertical", "longitudinal"):
    for k, v in m[axis].items():
        # The summary's from the mean accelerations over each millisecond of
        # the dense output, the command's from the model's accelerations at
        # the samples, both with the impacts' Diracs: within 0.5 %.
        if abs(v - s[axis][k]) > 5e-3 * abs(s[axis][k]) + 1e-9:
            print(f"FAIL {axis}.{k}: ride-metrics {v} against the summary's {s[axis][k]}"); sys.exit(1)
if s["vertical"]["absorbed_power_W"] <= 0 or abs(s["duration_s"] - 3.5) > 1e-3: print("FAIL summary ride", s); sys.exit(1)
# The pit's floor is bridged: the wheels meet its corners (and land) in
# impacts, which the samples alone do not hold.
impacts = open(sys.argv[4]).read().splitlines()
if not impacts[0].startswith("t_s,chassis_dvx_mps,chassis_dvy_mps,chassis_dpitch_rate_radps,driver_dvz_mps") or len(impacts) < 5:
    print("FAIL impacts.csv:", impacts[:3]); sys.exit(1)
p = json.load(open(sys.argv[3]))["vertical"]["absorbed_power_W"]
if not p < 0.97 * s["vertical"]["absorbed_power_W"]: print("FAIL the impacts weigh nothing:", p, s["vertical"]); sys.exit(1)
PY
# A 5 Hz sine of 1 m/s^2 RMS at 1 kHz for 20 s: 2.109 W (Pradko and Lee's check value).
awk 'BEGIN { print "t_s,az_mps2"; for (k = 0; k <= 20000; k++) { t = k / 1000; printf "%.3f,%.12g\n", t, sqrt(2) * sin(2 * 3.141592653589793 * 5 * t) } }' >"$tmp/sine.csv"
"$exe" ride-metrics "$tmp/sine.csv" --out "$tmp/sine.json" >/dev/null || { echo "FAIL sine"; fail=1; }
/usr/bin/python3 -c "
import json, sys; v = json.load(open('$tmp/sine.json'))
p = v['vertical']['absorbed_power_W']
sys.exit(0 if abs(p - 2.109) < 0.02 and 'longitudinal' not in v and v['sample_rate_hz'] == 1000 else 1)" \
  || { echo "FAIL sine absorbed power: $(cat "$tmp/sine.json")"; fail=1; }
# A steady sine is taken as ISO 2631-1 measures it: once the filters have
# settled its crest factor is sqrt 2 whatever its phase (from rest it was
# 1.457 with sin phase, 1.422 with cos).
for phase in 0 1.5707963267948966; do
  awk -v p=$phase 'BEGIN { print "t_s,az_mps2"; for (k = 0; k <= 60000; k++) { t = k / 1000; printf "%.3f,%.12g\n", t, sin(2 * 3.141592653589793 * 5 * t + p) } }' >"$tmp/steady.csv"
  "$exe" ride-metrics "$tmp/steady.csv" --out "$tmp/steady.json" >/dev/null || { echo "FAIL steady sine"; fail=1; }
  /usr/bin/python3 -c "
import json, math, sys; c = json.load(open('$tmp/steady.json'))['vertical']['crest_factor']
sys.exit(0 if abs(c - math.sqrt(2)) < 1e-3 else 1)" || { echo "FAIL steady sine's crest factor (phase $phase): $(cat "$tmp/steady.json")"; fail=1; }
done
# One huge but finite sample: every metric finite (the VDV was null), exit 0.
{ head -10000 "$tmp/sine.csv"; echo "9.999,1e80"; sed -n '10002,20002p' "$tmp/sine.csv"; } >"$tmp/huge.csv"
"$exe" ride-metrics "$tmp/huge.csv" --out "$tmp/huge.json" >/dev/null || { echo "FAIL huge sample: exit $?"; fail=1; }
/usr/bin/python3 -c "
import json, math, sys; v = json.load(open('$tmp/huge.json'))['vertical']
sys.exit(0 if all(isinstance(x, float) and math.isfinite(x) for x in v.values()) and v['vdv_mps175'] > 1e76 else 1)" \
  || { echo "FAIL huge sample's metrics: $(cat "$tmp/huge.json")"; fail=1; }
# A spreadsheet's byte-order mark before the header is read past.
{ printf '\xef\xbb\xbf'; cat "$tmp/sine.csv"; } >"$tmp/bom.csv"
"$exe" ride-metrics "$tmp/bom.csv" --out "$tmp/bom.json" >/dev/null 2>"$tmp/err" && cmp -s "$tmp/bom.json" "$tmp/sine.json" \
  || { echo "FAIL byte-order mark: $(cat "$tmp/err")"; fail=1; }
bad() {  # name, expected text, file contents
  printf '%b' "$3" >"$tmp/$1.csv"
  "$exe" ride-metrics "$tmp/$1.csv" --out "$tmp/bad.json" >/dev/null 2>"$tmp/err"; local rc=$?
  [ $rc -eq 2 ] || { echo "FAIL $1: exit $rc"; fail=1; }
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || { echo "FAIL $1: not one line: $(cat "$tmp/err")"; fail=1; }
  grep -qF -- "$2" "$tmp/err" || { echo "FAIL $1: expected '$2' in: $(cat "$tmp/err")"; fail=1; }
  [ -e "$tmp/bad.json" ] && { echo "FAIL $1: output written"; fail=1; }
}
head -1200 "$tmp/sine.csv" >"$tmp/head"
bad no-column "no-column.csv: line 1: the header needs columns t_s and az_mps2" "t_s,a\n0,1\n"
bad not-a-number "not-a-number.csv: line 4: az_mps2 'x1' is not a finite number" "t_s,az_mps2\n0,1\n0.001,2\n0.002,x1\n"
bad not-increasing "line 3: t_s does not increase" "t_s,az_mps2\n0,1\n0,2\n"
bad not-uniform "line 4: t_s is not uniformly sampled" "t_s,az_mps2\n0,1\n0.001,2\n0.0025,3\n"
bad few "too few samples: 1" "t_s,az_mps2\n0,1\n"
# At Unix-time stamps a 1 s gap in a 1 kHz signal is a gap (the tolerance used to grow with |t|).
bad unix-gap "line 3004: t_s is not uniformly sampled" "$(awk 'BEGIN { print "t_s,az_mps2"; for (k = 0; k <= 6000; k++) printf "%.17g,0\n", 1.7e9 + k / 1000 + (k >= 3002 ? 1 : 0) }' | sed 's/$/\\n/' | tr -d '\n')"
bad settle "leave less than the 1 s the running RMS needs after the 5" "$(head -3000 "$tmp/sine.csv" | sed 's/$/\\n/' | tr -d '\n')"
bad short "cover less than the 1 s" "$(head -500 "$tmp/sine.csv" | sed 's/$/\\n/' | tr -d '\n')"
bad slow "sampled at 100.000000 Hz, below the 400 Hz" "$(awk 'BEGIN { print "t_s,az_mps2"; for (k = 0; k <= 300; k++) printf "%.2f,0\n", k / 100 }' | sed 's/$/\\n/' | tr -d '\n')"
# Bad impacts files: one line naming the impacts file and its line, exit 2.
bad_impacts() {  # name, expected text, impacts file contents
  printf '%b' "$3" >"$tmp/$1.csv"
  "$exe" ride-metrics "$tmp/sine.csv" --impacts "$tmp/$1.csv" --out "$tmp/bad.json" >/dev/null 2>"$tmp/err"; local rc=$?
  [ $rc -eq 2 ] || { echo "FAIL $1: exit $rc"; fail=1; }
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || { echo "FAIL $1: not one line: $(cat "$tmp/err")"; fail=1; }
  grep -qF -- "$2" "$tmp/err" || { echo "FAIL $1: expected '$2' in: $(cat "$tmp/err")"; fail=1; }
  [ -e "$tmp/bad.json" ] && { echo "FAIL $1: output written"; fail=1; }
}
bad_impacts impacts-column "impacts-column.csv: line 1: the header needs columns t_s and dvz_mps" "t_s,dv\n1,2\n"
bad_impacts impacts-outside "impacts-outside.csv: line 2: t_s lies outside the signal" "t_s,dvz_mps\n25,0.1\n"
bad_impacts impacts-order "impacts-order.csv: line 3: t_s comes before the line above it" "t_s,dvz_mps\n2,0.1\n1,0.1\n"
bad_impacts impacts-nan "impacts-nan.csv: line 2: dvz_mps 'nan' is not a finite number" "t_s,dvz_mps\n2,nan\n"
# One impulse of 0.5 m/s at t = 10 s on a silent signal, between two samples:
# its peak after the 30 Hz low-pass is the area times the peak of the 4-pole
# Butterworth's impulse response, 0.381567 w_c = 71.924 1/s, 15.35 ms after it.
awk 'BEGIN { print "t_s,az_mps2"; for (k = 0; k <= 20000; k++) printf "%.3f,0\n", k / 1000 }' >"$tmp/silent.csv"
printf 't_s,dvz_mps\n10.0004,0.5\n' >"$tmp/one.csv"
"$exe" ride-metrics "$tmp/silent.csv" --impacts "$tmp/one.csv" --out "$tmp/one.json" >/dev/null || { echo "FAIL one impulse"; fail=1; }
/usr/bin/python3 -c "
import json, sys; v = json.load(open('$tmp/one.json'))['vertical']
sys.exit(0 if abs(v['peak_accel_g'] - 0.5 * 71.924 / 9.80665) < 1e-3 * v['peak_accel_g'] else 1)" \
  || { echo "FAIL one impulse's peak: $(cat "$tmp/one.json")"; fail=1; }
# `trackride road` writes a scenario's road: a half-round's crest is its height.
cat >"$tmp/hr.json" <<JSON
{"vehicle": "$src/vehicles/m113.json", "road": {"type": "half_round", "height_m": 0.2032, "center_m": 10},
 "speed_kmh": 10, "duration_s": 4}
JSON
"$exe" road "$tmp/hr.json" --from-m 9 --to-m 11 --step-m 0.001 --out "$tmp/hr.csv" >/dev/null || { echo "FAIL road"; fail=1; }
[ "$(grep -c . "$tmp/hr.csv")" -eq 2002 ] || { echo "FAIL road rows"; fail=1; }
grep -q '^10,0.2032$' "$tmp/hr.csv" || { echo "FAIL half-round crest: $(grep '^10,' "$tmp/hr.csv")"; fail=1; }
grep -q '^9.5,0$' "$tmp/hr.csv" || { echo "FAIL half-round foot: $(grep '^9.5,' "$tmp/hr.csv")"; fail=1; }
# An ISO 8608 road: flat before start_m, the same bytes from the same seed.
iso='{"type":"iso8608","class":"C","seed":3,"length_m":100,"start_m":20}'
"$exe" road "$tmp/hr.json" --set road="$iso" --from-m 0 --to-m 130 --out "$tmp/iso1.csv" >/dev/null || { echo "FAIL iso road"; fail=1; }
"$exe" road "$tmp/hr.json" --set road="$iso" --from-m 0 --to-m 130 --out "$tmp/iso2.csv" >/dev/null
cmp -s "$tmp/iso1.csv" "$tmp/iso2.csv" || { echo "FAIL iso road differs between runs"; fail=1; }
awk -F, 'NR > 1 && $1 < 20 && $2 != 0 { bad = 1 } END { exit bad }' "$tmp/iso1.csv" || { echo "FAIL iso road not flat before start_m"; fail=1; }
awk -F, 'NR > 1 && $1 > 40 && $1 < 100 && ($2 > 0.001 || $2 < -0.001) { rough = 1 } END { exit !rough }' "$tmp/iso1.csv" || { echo "FAIL iso road flat"; fail=1; }
for spec in '{"type":"iso8608","class":"Z","seed":1,"length_m":100}|road.class: must be one of A to H' \
            '{"type":"iso8608","seed":1,"length_m":100}|road.class: give either' \
            '{"type":"iso8608","class":"C","seed":1.5,"length_m":100}|road.seed: must be a whole number' \
            '{"type":"half_round","height_m":-1,"center_m":3}|road.height_m: must be > 0' \
            '{"type":"iso8608","class":"C","seed":1,"length_m":100,"start_m":1e17}|hr.json: road.start_m: must be within +-1e8 m' \
            '{"type":"rms_course","rms_in":1,"seed":1,"length_m":100,"shortest_wave_m":0.1,"longest_wave_m":0.1000001}|hr.json: road.longest_wave_m: the band of waves'; do
  "$exe" road "$tmp/hr.json" --set road="${spec%%|*}" --out "$tmp/bad.csv" >/dev/null 2>"$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -qF -- "${spec#*|}" "$tmp/err" || { echo "FAIL bad road ${spec%%|*}: rc $rc $(cat "$tmp/err")"; fail=1; }
done
exit $fail
