#!/usr/bin/env bash
# `trackride mobility`: the tables' rows stand for their limits, and the
# scenario a row names reproduces its 6 W or 2.5 g within 2 % under
# `trackride run`.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
source "$src/tests/poll.sh"
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --obstacles-in 8 --window-m 200 --jobs 2 --out "$tmp/m" >/dev/null 2>"$tmp/err" \
  || { echo "FAIL mobility: $(cat "$tmp/err")"; fail=1; }
head -1 "$tmp/m/ride_limited_speed.csv" | grep -qx 'roughness_rms_in,speed_6W_kmh,absorbed_power_W,runs,scenario' || { echo "FAIL ride header"; fail=1; }
head -1 "$tmp/m/obstacle_speed.csv" | grep -qx 'obstacle_height_in,speed_2p5g_kmh,peak_accel_g,runs,scenario' || { echo "FAIL obstacle header"; fail=1; }
check() {  # table, summary key, limit
  local row; row=$(sed -n 2p "$1")
  local speed file; speed=$(echo "$row" | cut -d, -f2); file=$(echo "$row" | cut -d, -f5)
  awk -v v="$speed" 'BEGIN { exit !(v + 0 > 5 && v + 0 < 70) }' || { echo "FAIL $1: speed '$speed' is not a limit found"; fail=1; return; }
  "$exe" run "$tmp/m/$file" --out "$tmp/rerun" >/dev/null 2>"$tmp/err" || { echo "FAIL rerun of $file: $(cat "$tmp/err")"; fail=1; return; }
  /usr/bin/python3 -c "
import json, sys
v = json.load(open('$tmp/rerun/summary.json'))['ride']['driver']['vertical']['$2']
sys.exit(0 if abs(v - $3) <= 0.02 * $3 else 1)" \
    || { echo "FAIL $file reruns to $2 = $(grep -o "\"$2\": [0-9.e+-]*" "$tmp/rerun/summary.json"), not $3 within 2 %"; fail=1; }
}
check "$tmp/m/ride_limited_speed.csv" absorbed_power_W 6
check "$tmp/m/obstacle_speed.csv" peak_accel_g 2.5
# Interrupted: exit 130, no table, the finished courses kept; --resume runs the
# rest and gives the uninterrupted tables; other settings are refused. On
# short courses (50 m, up to 10 km/h), so that the first course is kept
# within the wait under the sanitizers too (it takes 0.6 s here, about 10 s
# there; the 200 m courses above take 7 s here).
quick=(--roughness-in 0.5 --window-m 50 --top-speed-kmh 10)
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 8 --jobs 1 --out "$tmp/q" >/dev/null 2>&1 \
  || { echo "FAIL quick mobility"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 8 --jobs 1 --out "$tmp/i" >/dev/null 2>"$tmp/err" & pid=$!
# SIGINT once the first course is kept, whatever this machine's speed.
until_seen compgen -G "$tmp/i/rows/*.json" >/dev/null || { echo "FAIL no course kept in 60 s"; fail=1; }
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 130 ] && grep -q 'mobility interrupted by signal 2' "$tmp/err" || { echo "FAIL interrupted mobility: rc $rc $(cat "$tmp/err")"; fail=1; }
[ -e "$tmp/i/ride_limited_speed.csv" ] && { echo "FAIL an interrupted mobility wrote a table"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 8 --jobs 1 --resume --out "$tmp/i" >/dev/null 2>&1 \
  || { echo "FAIL resume"; fail=1; }
for t in ride_limited_speed obstacle_speed; do
  cmp -s "$tmp/i/$t.csv" "$tmp/q/$t.csv" || { echo "FAIL resumed $t differs: $(cat "$tmp/i/$t.csv")"; fail=1; }
done
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --window-m 50 --top-speed-kmh 60 --obstacles-in 8 --resume --out "$tmp/i" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'made for another vehicle file, other settings' "$tmp/err" || { echo "FAIL resume with other settings: rc $rc $(cat "$tmp/err")"; fail=1; }
# Bad settings: one line, exit 2.
"$exe" mobility "$src/vehicles/m113.json" --point gunner --out "$tmp/bad" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'ride_points: has no point named "gunner"' "$tmp/err" || { echo "FAIL no such point: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" --window-m 10 --out "$tmp/bad" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'command line: --window-m: must be from 50 m to 10 km' "$tmp/err" || { echo "FAIL short window: rc $rc $(cat "$tmp/err")"; fail=1; }
# Every input is checked before the output directory is touched (issue 23):
# a bad setting keeps an earlier run's rows, a missing vehicle creates nothing.
mkdir -p "$tmp/keep/rows"; echo '{}' >"$tmp/keep/rows/x.json"
"$exe" mobility "$src/vehicles/m113.json" --window-m 10 --out "$tmp/keep" >/dev/null 2>&1
[ -e "$tmp/keep/rows/x.json" ] || { echo "FAIL a bad setting emptied the earlier rows"; fail=1; }
"$exe" mobility "$tmp/no-such-vehicle.json" --out "$tmp/none" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && [ ! -e "$tmp/none" ] || { echo "FAIL a missing vehicle: rc $rc, $(ls "$tmp/none" 2>&1)"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" --obstacles-in 6,6 --out "$tmp/none" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'command line: --obstacles-in: lists 6 in twice' "$tmp/err" || { echo "FAIL a level twice: rc $rc $(cat "$tmp/err")"; fail=1; }
rm -rf "$tmp/keep/rows"; echo x >"$tmp/keep/rows"
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --resume --out "$tmp/keep" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "keep/rows: cannot prepare the output directory" "$tmp/err" && [ "$(wc -l <"$tmp/err")" -eq 1 ] \
  || { echo "FAIL rows a file: rc $rc $(cat "$tmp/err")"; fail=1; }
# Levels that differ beyond 6 digits have files of their own, so a resume finds both.
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 6,6.0000001 --out "$tmp/close" >/dev/null 2>&1
[ -e "$tmp/close/rows/obstacle_6in.json" ] && [ -e "$tmp/close/rows/obstacle_6p0000001in.json" ] \
  || { echo "FAIL close levels share a file: $(ls "$tmp/close/rows")"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 6,6.0000001 --resume --out "$tmp/close" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 0 ] && grep -q '3 courses (3 done before)' "$tmp/err" || { echo "FAIL resume of close levels: rc $rc $(cat "$tmp/err")"; fail=1; }
grep -q '^6.0000001,' "$tmp/close/obstacle_speed.csv" || { echo "FAIL the table names 6.0000001 in: $(cat "$tmp/close/obstacle_speed.csv")"; fail=1; }
# A course that fails is a row with its reason; the others go on and the tables are written (exit 1).
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 39,4 --out "$tmp/failing" >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] && grep -q '^39,failed,,1,"the run at 5' "$tmp/failing/obstacle_speed.csv" \
  && grep -q '^4,above 10,' "$tmp/failing/obstacle_speed.csv" && grep -q '^0.5,' "$tmp/failing/ride_limited_speed.csv" \
  || { echo "FAIL a failing course: rc $rc $(cat "$tmp/failing/obstacle_speed.csv")"; fail=1; }
# Every row is a crossing (docs/RIDE.md §4): the M113's rigid wheels on the 4 in
# half-round gave 0.73 g at the row's 29.95 km/h and 5.08 g at 30 (an impact
# sampled) until the corners became impacts in closed form, and its 16 in row
# stopped 4 % off the limit on a peak that rises 0.8 g per 0.01 km/h at walking
# pace; the row limited at 5 km/h says nothing. (The note itself:
# Mobility.TheBisectionEndsAtACrossingOfASteepPeak.)
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 4 --window-m 50 --obstacles-in 4,16 --out "$tmp/rows" >"$tmp/rows.out" 2>&1
grep -q '^half-round 16 in .* ok after' "$tmp/rows.out" && ! grep -q 'a jump, not a crossing' "$tmp/rows.out" \
  || { echo "FAIL a row that is not a crossing: $(cat "$tmp/rows.out")"; fail=1; }
# A fresh run stopped before it ends leaves no table of the run before it.
"$exe" mobility "$src/vehicles/m113.json" "${quick[@]}" --obstacles-in 4,6,8 --jobs 1 --out "$tmp/close" >/dev/null 2>&1 & pid=$!
until_seen test -e "$tmp/close/rows/obstacle_4in.json" || { echo "FAIL no course kept in 60 s"; fail=1; }
kill -INT $pid; wait $pid
[ -e "$tmp/close/obstacle_speed.csv" ] || [ -e "$tmp/close/ride_limited_speed.csv" ] \
  && { echo "FAIL an interrupted fresh run left the earlier run's tables"; fail=1; }
exit $fail
