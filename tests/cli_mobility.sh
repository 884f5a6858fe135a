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
# rest and gives the uninterrupted tables; other settings are refused.
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --obstacles-in 8 --window-m 200 --jobs 1 --out "$tmp/i" >/dev/null 2>"$tmp/err" & pid=$!
# SIGINT once the first course is kept, whatever this machine's speed.
until_seen compgen -G "$tmp/i/rows/*.json" >/dev/null || { echo "FAIL no course kept in 60 s"; fail=1; }
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 130 ] && grep -q 'mobility interrupted by signal 2' "$tmp/err" || { echo "FAIL interrupted mobility: rc $rc $(cat "$tmp/err")"; fail=1; }
[ -e "$tmp/i/ride_limited_speed.csv" ] && { echo "FAIL an interrupted mobility wrote a table"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --obstacles-in 8 --window-m 200 --jobs 1 --resume --out "$tmp/i" >/dev/null 2>&1 \
  || { echo "FAIL resume"; fail=1; }
for t in ride_limited_speed obstacle_speed; do
  cmp -s "$tmp/i/$t.csv" "$tmp/m/$t.csv" || { echo "FAIL resumed $t differs: $(cat "$tmp/i/$t.csv")"; fail=1; }
done
"$exe" mobility "$src/vehicles/m113.json" --roughness-in 0.5 --obstacles-in 8 --window-m 200 --top-speed-kmh 60 --resume --out "$tmp/i" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'made for another vehicle file, other settings' "$tmp/err" || { echo "FAIL resume with other settings: rc $rc $(cat "$tmp/err")"; fail=1; }
# Bad settings: one line, exit 2.
"$exe" mobility "$src/vehicles/m113.json" --point gunner --out "$tmp/bad" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'ride_points: has no point named "gunner"' "$tmp/err" || { echo "FAIL no such point: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility "$src/vehicles/m113.json" --window-m 10 --out "$tmp/bad" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'command line: --window-m: must be from 50 m to 10 km' "$tmp/err" || { echo "FAIL short window: rc $rc $(cat "$tmp/err")"; fail=1; }
exit $fail
