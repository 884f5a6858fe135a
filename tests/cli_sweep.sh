#!/usr/bin/env bash
# trackride sweep from the command line: one row per case, a failing case
# reported in its row, --resume runs only what is missing, and a sweep of a
# different shape is not mixed into an old table.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
. "$(dirname "$0")/sweep_scenario.sh"
. "$(dirname "$0")/poll.sh"
sweep_scenario "$tmp/s.json" 0.5 0.3
"$exe" sweep "$tmp/s.json" --out "$tmp/a" --jobs 2 >"$tmp/out" 2>"$tmp/err"
[ $? -eq 1 ] || { echo "FAIL exit status with failed cases should be 1"; fail=1; }
[ "$(tail -n +2 "$tmp/a/sweep.csv" | wc -l)" -eq 9 ] || { echo "FAIL rows: $(wc -l <"$tmp/a/sweep.csv")"; fail=1; }
head -1 "$tmp/a/sweep.csv" | grep -q '^case,speed_kmh,road.frequency_per_m,status,error,vertical_amplitude_m,' \
  || { echo "FAIL header: $(head -1 "$tmp/a/sweep.csv")"; fail=1; }
[ "$(grep -c ',failed,' "$tmp/a/sweep.csv")" -eq 3 ] || { echo "FAIL failed rows"; fail=1; }
grep -q '^3,fast,0.1,failed,.*speed_kmh: must be a number' "$tmp/a/sweep.csv" || { echo "FAIL failure message"; fail=1; }
[ "$(grep -c '^case ' "$tmp/err")" -eq 9 ] || { echo "FAIL a progress line per case (stderr not a terminal)"; fail=1; }
[ -e "$tmp/a/sweep.partial.csv" ] && { echo "FAIL partial table left behind"; fail=1; }
[ -s "$tmp/a/sweep.manifest.json" ] || { echo "FAIL no sweep manifest"; fail=1; }
# An interrupted sweep leaves a partial table (and its manifest): resume runs the rest only.
mkdir "$tmp/b"; head -4 "$tmp/a/sweep.csv" >"$tmp/b/sweep.partial.csv"; cp "$tmp/a/sweep.manifest.json" "$tmp/b/"
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >"$tmp/out" 2>/dev/null
grep -q '9 cases (6 run now, 3 failed)' "$tmp/out" || { echo "FAIL resume: $(cat "$tmp/out")"; fail=1; }
cmp -s <(cut -d, -f1-7 "$tmp/a/sweep.csv") <(cut -d, -f1-7 "$tmp/b/sweep.csv") \
  || { echo "FAIL resumed table differs"; fail=1; }
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >"$tmp/out" 2>/dev/null
grep -q '9 cases (0 run now' "$tmp/out" || { echo "FAIL second resume reran cases: $(cat "$tmp/out")"; fail=1; }
# Resume refuses a table of another sweep, naming what differs, whatever changed:
# a value alone (same keys, same header), a --set alone, a file the sweep reads.
resume_refused() {  # resume_refused NAME EXPECTED-TEXT SWEEP-ARGS...
  local name=$1 text=$2; shift 2
  "$exe" sweep "$@" --out "$tmp/a" --resume >/dev/null 2>"$tmp/err"; local rc=$?
  [ $rc -eq 2 ] || { echo "FAIL $name: exit $rc"; fail=1; }
  grep -q "$text" "$tmp/err" || { echo "FAIL $name message: $(cat "$tmp/err")"; fail=1; }
}
sed 's/"values": \[20, "fast", 40\]/"values": [20, "fast", 45]/' "$tmp/s.json" >"$tmp/s_values.json"
resume_refused "changed value" 'line 8: case 6 has speed_kmh = 40, this sweep 45' "$tmp/s_values.json"
resume_refused "changed --set" 'the scenario differs at /duration_s' "$tmp/s.json" --set duration_s=0.6
sed "s#$src/vehicles/paper.json#$tmp/v.json#" "$tmp/s.json" >"$tmp/s_vehicle.json"
cp "$src/vehicles/paper.json" "$tmp/v.json"
"$exe" sweep "$tmp/s_vehicle.json" --out "$tmp/d" >/dev/null 2>&1
sed -i 's/"mass_kg": 7800/"mass_kg": 7900/' "$tmp/v.json"
"$exe" sweep "$tmp/s_vehicle.json" --out "$tmp/d" --resume >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'the scenario differs at /vehicle/chassis/mass_kg' "$tmp/err" \
  || { echo "FAIL changed vehicle file: rc $rc $(cat "$tmp/err")"; fail=1; }
# A row cut mid-line is re-run; a garbage row is refused with its line number.
mkdir "$tmp/e"; cp "$tmp/a/sweep.manifest.json" "$tmp/e/"
{ head -3 "$tmp/a/sweep.csv"; sed -n 4p "$tmp/a/sweep.csv" | head -c 25; } >"$tmp/e/sweep.partial.csv"
"$exe" sweep "$tmp/s.json" --out "$tmp/e" --resume >"$tmp/out" 2>"$tmp/err"
grep -q '9 cases (7 run now, 3 failed)' "$tmp/out" || { echo "FAIL truncated row: $(cat "$tmp/out") $(cat "$tmp/err")"; fail=1; }
grep -q 'line 4 was cut short' "$tmp/err" || { echo "FAIL truncated row message: $(cat "$tmp/err")"; fail=1; }
cmp -s <(cut -d, -f1-7 "$tmp/a/sweep.csv") <(cut -d, -f1-7 "$tmp/e/sweep.csv") || { echo "FAIL truncated row table"; fail=1; }
{ head -3 "$tmp/a/sweep.csv"; echo "x7,garbage"; sed -n 5p "$tmp/a/sweep.csv"; } >"$tmp/e/sweep.csv"
"$exe" sweep "$tmp/s.json" --out "$tmp/e" --resume >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'sweep.csv: line 4: has 2 fields' "$tmp/err" || { echo "FAIL garbage row: rc $rc $(cat "$tmp/err")"; fail=1; }
{ head -3 "$tmp/a/sweep.csv"; sed -n 4p "$tmp/a/sweep.csv" | sed 's/^[0-9]*,/77,/'; } >"$tmp/e/sweep.csv"
"$exe" sweep "$tmp/s.json" --out "$tmp/e" --resume >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "line 4: '77' is not a case number" "$tmp/err" || { echo "FAIL bad case number: rc $rc $(cat "$tmp/err")"; fail=1; }
# A different sweep into the same directory is refused with --resume.
sed -i 's/"values": \[20, "fast", 40\]/"values": [20, 40]/; s/"key": "speed_kmh"/"key": "speed_kmh", "_": 1/' "$tmp/s.json"
sed -i 's/{"key": "road.frequency_per_m"/{"key": "duration_s", "values": [0.5]}, {"key": "road.frequency_per_m"/' "$tmp/s.json"
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'sweep.csv: made by a different sweep' "$tmp/err" || { echo "FAIL mixed sweeps: rc $rc $(cat "$tmp/err")"; fail=1; }
# A fresh sweep into a directory that holds a finished one, then stopped: its
# --resume must not take the old table's rows for its own (issue 23). The
# fresh sweep drops the old table at once, and every row carries its case's
# fingerprint, so an old table put back is refused.
sweep_scenario "$tmp/old.json" 0.5 0.3
"$exe" sweep "$tmp/old.json" --out "$tmp/f" >/dev/null 2>&1
cp "$tmp/f/sweep.csv" "$tmp/old_sweep.csv"
sweep_scenario "$tmp/new.json" 1e6 0.3  # cases of 1e6 s, cut at 0.5 s of wall time: stopped before one ends
"$exe" sweep "$tmp/new.json" --out "$tmp/f" --jobs 1 --max-wall-s 0.5 >/dev/null 2>&1 & pid=$!
until_seen grep -q '1000000' "$tmp/f/sweep.manifest.json" || { echo "FAIL the fresh sweep wrote no manifest"; fail=1; }
kill -TERM $pid; wait $pid
[ -e "$tmp/f/sweep.csv" ] && { echo "FAIL a fresh sweep left the old sweep.csv beside its manifest"; fail=1; }
cp "$tmp/old_sweep.csv" "$tmp/f/sweep.csv"
"$exe" sweep "$tmp/new.json" --out "$tmp/f" --resume --max-wall-s 0.5 >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'sweep.csv: case 0 was computed by another sweep' "$tmp/err" \
  || { echo "FAIL old rows taken for the new sweep's: rc $rc $(cat "$tmp/err")"; fail=1; }
rm "$tmp/f/sweep.csv"
"$exe" sweep "$tmp/new.json" --out "$tmp/f" --resume --max-wall-s 0.5 >"$tmp/out" 2>/dev/null
grep -q '9 cases (9 run now, 9 failed)' "$tmp/out" || { echo "FAIL resumed fresh sweep: $(cat "$tmp/out")"; fail=1; }
# A tampered manifest: one line naming the file and the key, not a raw JSON error.
mkdir -p "$tmp/g"; cp "$tmp/a/sweep.csv" "$tmp/g/"
sed 's/"fingerprint": "[0-9a-f]*"/"fingerprint": 7/' "$tmp/a/sweep.manifest.json" >"$tmp/g/sweep.manifest.json"
"$exe" sweep-merge "$tmp/g" --out "$tmp/h" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "g/sweep.manifest.json: cases\[0\].fingerprint: must be a string" "$tmp/err" \
  && [ "$(wc -l <"$tmp/err")" -eq 1 ] || { echo "FAIL tampered manifest: rc $rc $(cat "$tmp/err")"; fail=1; }
# Files replaced while a sweep runs (issue 37): every file is read once, as
# the sweep plans its cases, and each case runs on the bytes its fingerprint
# is of. A profile and a vehicle file swapped after the first row: every row
# is still `trackride run` of its case on the files as they were, and with
# the files put back --resume runs nothing and keeps them (6 of 8 rows used
# the new contents under the old fingerprint).
"$exe" road "$src/scenarios/paper/table2_sine02_30kmh.json" --from-m -20 --to-m 300 --step-m 0.05 --out "$tmp/w_road.csv" >/dev/null
cp "$src/vehicles/paper.json" "$tmp/w_vehicle.json"
cat >"$tmp/w.json" <<JSON
{"vehicle": "$tmp/w_vehicle.json", "road": {"type": "profile", "file": "$tmp/w_road.csv"}, "speed_kmh": 30,
 "duration_s": 30, "sweep": [{"key": "vehicle.damping.vertical_Ns_per_m", "values": [4000, 4500, 5000, 5500, 6000, 6500, 7000, 7500]}]}
JSON
cp "$tmp/w_road.csv" "$tmp/w_road.orig"; cp "$tmp/w_vehicle.json" "$tmp/w_vehicle.orig"
"$exe" sweep "$tmp/w.json" --out "$tmp/w" --jobs 1 >/dev/null 2>&1 & pid=$!
until_seen lines_over 1 "$tmp/w/sweep.partial.csv" || { echo "FAIL no row of the sweep over files in 60 s"; fail=1; }
awk -F, 'NR == 1 { print; next } { printf "%s,%.9g\n", $1, 2 * $2 }' "$tmp/w_road.orig" >"$tmp/w_road.csv"
sed -i 's/"mass_kg": 7800/"mass_kg": 9000/' "$tmp/w_vehicle.json"
wait $pid; rc=$?
[ $rc -eq 0 ] || { echo "FAIL the sweep over files: exit $rc"; fail=1; }
cp "$tmp/w_road.orig" "$tmp/w_road.csv"; cp "$tmp/w_vehicle.orig" "$tmp/w_vehicle.json"
"$exe" sweep "$tmp/w.json" --out "$tmp/w" --resume >"$tmp/out" 2>/dev/null
grep -q '8 cases (0 run now' "$tmp/out" || { echo "FAIL the sweep over files resumed: $(cat "$tmp/out")"; fail=1; }
for k in 0 1 2 3 4 5 6 7; do
  value=$(awk -F, -v k=$k '$1 == k { print $2 }' "$tmp/w/sweep.csv")
  "$exe" run "$tmp/w.json" --set vehicle.damping.vertical_Ns_per_m=$value --out "$tmp/w_run" >/dev/null 2>&1
  /usr/bin/python3 - "$tmp/w/sweep.csv" "$k" "$tmp/w_run/summary.json" <<'PY' || fail=1
import csv, json, sys
row = [r for r in csv.DictReader(open(sys.argv[1])) if r["case"] == sys.argv[2]][0]
run = json.load(open(sys.argv[3]))
if abs(float(row["vertical_amplitude_m"]) - run["vertical_amplitude_m"]) > 1e-9 * run["vertical_amplitude_m"]:
    print(f"FAIL case {sys.argv[2]} of the sweep over files: {row['vertical_amplitude_m']} against trackride run's "
          f"{run['vertical_amplitude_m']}"); sys.exit(1)
PY
done
# No sweep list: a clear error.
"$exe" sweep "$src/scenarios/paper/pit_30kmh.json" --out "$tmp/c" 2>"$tmp/err" >/dev/null
[ $? -eq 2 ] && grep -q 'pit_30kmh.json: sweep: missing: nothing to sweep' "$tmp/err" || { echo "FAIL no-sweep: $(cat "$tmp/err")"; fail=1; }
exit $fail
