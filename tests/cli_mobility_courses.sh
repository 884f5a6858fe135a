#!/usr/bin/env bash
# `trackride mobility --course FILE:RATING`: a measured course's row is its
# limit, reruns to 6 W within 2 % under `trackride run`, does not depend on
# the profile's grade or offset, and is kept and checked on --resume; the
# KRC-shaped generated courses (--spectrum krc) likewise. Bad courses are
# refused in one line before anything is written.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
veh="$src/vehicles/paper.json"
# A 130 m lane at 3 in spacing: a KRC-shaped 1.5 in course as trackride draws
# it, and the same lane 100 m along on a 1 % grade, 3 m up.
cat >"$tmp/lane.json" <<JSON
{"vehicle": "$veh", "road": {"type": "rms_course", "rms_in": 1.5, "seed": 4, "length_m": 130, "spectrum": "krc"},
 "speed_kmh": 10, "duration_s": 1}
JSON
"$exe" road "$tmp/lane.json" --out "$tmp/lane.csv" --step-m 0.0762 --from-m 0 --to-m 130 >/dev/null || { echo "FAIL road"; exit 1; }
mkdir -p "$tmp/b"
awk -F, 'NR > 1 { printf "%.17g,%.17g\n", $1 + 100, $2 + 0.01 * $1 + 3 }' "$tmp/lane.csv" | sed '1i x_m,y_m' >"$tmp/b/graded.csv"
courses=(--course "$tmp/lane.csv:1.5" --course "$tmp/b/graded.csv:1.5" --only-courses --top-speed-kmh 30)
"$exe" mobility "$veh" "${courses[@]}" --jobs 2 --out "$tmp/m" >/dev/null 2>"$tmp/err" \
  || { echo "FAIL mobility: $(cat "$tmp/err")"; fail=1; }
[ -e "$tmp/m/ride_limited_speed.csv" ] || [ -e "$tmp/m/obstacle_speed.csv" ] && { echo "FAIL --only-courses wrote generated tables"; fail=1; }
t="$tmp/m/measured_course_speed.csv"
head -1 "$t" | grep -qx 'course,rating_in,profile_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario' || { echo "FAIL header: $(head -1 "$t")"; fail=1; }
/usr/bin/python3 - "$t" <<'PY' || fail=1
import csv, sys
rows = {r["course"]: r for r in csv.DictReader(open(sys.argv[1]))}
ok = set(rows) == {"lane", "graded"}
for name, r in rows.items():
    # its own RMS is the course's 1.5 in (the 5 m fades and the 3 in spline aside)
    ok &= r["rating_in"] == "1.5" and abs(float(r["profile_rms_in"]) - 1.5) < 0.05
    ok &= 5 < float(r["speed_6W_kmh"]) < 30
if ok:  # the grade and the offset are removed with the trend
    ok = abs(float(rows["lane"]["speed_6W_kmh"]) - float(rows["graded"]["speed_6W_kmh"])) <= 0.1
if not ok:
    print("FAIL measured rows:", rows)
    sys.exit(1)
PY
file=$(sed -n 2p "$t" | cut -d, -f7)
"$exe" run "$tmp/m/$file" --out "$tmp/rerun" >/dev/null 2>"$tmp/err" || { echo "FAIL rerun of $file: $(cat "$tmp/err")"; fail=1; }
/usr/bin/python3 -c "
import json, sys
v = json.load(open('$tmp/rerun/summary.json'))['ride']['driver']['vertical']['absorbed_power_W']
sys.exit(0 if abs(v - 6) <= 0.12 else 1)" || { echo "FAIL $file does not rerun to 6 W within 2 %"; fail=1; }
# --resume keeps both rows; an edited profile is refused, not reused.
"$exe" mobility "$veh" "${courses[@]}" --resume --out "$tmp/m" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 0 ] && grep -q '2 courses (2 done before)' "$tmp/err" || { echo "FAIL resume: rc $rc $(cat "$tmp/err")"; fail=1; }
sed -i '500s/,.*/,0.01/' "$tmp/b/graded.csv"
"$exe" mobility "$veh" "${courses[@]}" --resume --out "$tmp/m" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'course_graded.json: fingerprint: made for another vehicle file, other settings, another course profile' "$tmp/err" \
  || { echo "FAIL an edited course resumed: rc $rc $(cat "$tmp/err")"; fail=1; }
# ... and the refusal leaves the finished table where it was (it used to be
# deleted before the rows were checked).
[ -s "$t" ] || { echo "FAIL a refused --resume deleted $t"; fail=1; }
# The same for other settings.
"$exe" mobility "$veh" --course "$tmp/lane.csv:1.5" --course "$tmp/b/graded.csv:1.5" --only-courses --top-speed-kmh 31 \
  --resume --out "$tmp/m" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && [ -s "$t" ] || { echo "FAIL a --resume for other settings: rc $rc, table there: $([ -s "$t" ] && echo yes || echo no)"; fail=1; }
# The KRC-shaped generated courses: the row's scenario holds its shape and reruns to 6 W.
"$exe" mobility "$veh" --spectrum krc --roughness-in 1.5 --obstacles-in 4 --window-m 50 --top-speed-kmh 30 --out "$tmp/k" >/dev/null 2>"$tmp/err" \
  || { echo "FAIL krc mobility: $(cat "$tmp/err")"; fail=1; }
file=$(sed -n 2p "$tmp/k/ride_limited_speed.csv" | cut -d, -f5)
grep -q '"spectrum": "krc"' "$tmp/k/$file" || { echo "FAIL the krc row's scenario has no krc road"; fail=1; }
"$exe" run "$tmp/k/$file" --out "$tmp/rerun" >/dev/null 2>"$tmp/err" || { echo "FAIL rerun of $file: $(cat "$tmp/err")"; fail=1; }
/usr/bin/python3 -c "
import json, sys
v = json.load(open('$tmp/rerun/summary.json'))['ride']['driver']['vertical']['absorbed_power_W']
sys.exit(0 if abs(v - 6) <= 0.12 else 1)" || { echo "FAIL krc $file does not rerun to 6 W within 2 %"; fail=1; }
# Bad courses: one line naming what is wrong, exit 2, nothing created.
printf 'x_m,y_m\n0,0\n20,0.01\n' >"$tmp/short.csv"
bad() {  # expected message, arguments...
  local want=$1; shift
  "$exe" mobility "$veh" "$@" --out "$tmp/none" >/dev/null 2>"$tmp/err"; local rc=$?
  [ $rc -eq 2 ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -qF -- "$want" "$tmp/err" && [ ! -e "$tmp/none" ] \
    || { echo "FAIL bad course ($*): rc $rc $(cat "$tmp/err")"; fail=1; }
}
bad 'command line: --course: expects FILE:RATING_IN' --course "$tmp/lane.csv"
bad 'command line: --course: expects FILE:RATING_IN' --course "$tmp/lane.csv:1.5in"
bad "$tmp/lane.csv: the rating must be in (0, 39] in" --course "$tmp/lane.csv:0"
bad "$tmp/missing.csv: not a regular file" --course "$tmp/missing.csv:1"
bad "$tmp/short.csv: is too short for this vehicle" --course "$tmp/short.csv:1"
cp "$tmp/lane.csv" "$tmp/b/lane.csv"
bad 'command line: --course: lists two courses named lane' --course "$tmp/lane.csv:1" --course "$tmp/b/lane.csv:2"
bad 'command line: --spectrum: must be minus2 or krc, got "pink"' --spectrum pink
bad 'command line: --only-courses: needs at least one --course' --only-courses
# Heights no road has (1e200 m gave a failed row whose own RMS read inf).
awk 'BEGIN { print "x_m,y_m"; for (k = 0; k <= 2000; k++) printf "%g,%s\n", k * 0.1, k == 700 ? "1e200" : "0" }' >"$tmp/tall.csv"
bad "$tmp/tall.csv: y_m: a height of 1e+200 m at x = 70 m (point 701): beyond +-1e5 m, not a road" --course "$tmp/tall.csv:1" --only-courses
exit $fail
