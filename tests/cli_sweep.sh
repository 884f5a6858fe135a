#!/usr/bin/env bash
# trackride sweep from the command line: one row per case, a failing case
# reported in its row, --resume runs only what is missing, and a sweep of a
# different shape is not mixed into an old table.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
cat >"$tmp/s.json" <<JSON
{"vehicle": "$src/vehicles/paper.json", "road": {"type": "sine", "amplitude_m": 0.05, "frequency_per_m": 0.2},
 "speed_kmh": 30, "duration_s": 0.5, "amplitude_after_s": 0.1,
 "sweep": [{"key": "speed_kmh", "values": [20, "fast", 40]}, {"key": "road.frequency_per_m", "from": 0.1, "to": 0.3, "step": 0.1}]}
JSON
"$exe" sweep "$tmp/s.json" --out "$tmp/a" --jobs 2 >"$tmp/out" 2>"$tmp/err"
[ $? -eq 1 ] || { echo "FAIL exit status with failed cases should be 1"; fail=1; }
[ "$(tail -n +2 "$tmp/a/sweep.csv" | wc -l)" -eq 9 ] || { echo "FAIL rows: $(wc -l <"$tmp/a/sweep.csv")"; fail=1; }
head -1 "$tmp/a/sweep.csv" | grep -q '^case,speed_kmh,road.frequency_per_m,status,error,vertical_amplitude_m,' \
  || { echo "FAIL header: $(head -1 "$tmp/a/sweep.csv")"; fail=1; }
[ "$(grep -c ',failed,' "$tmp/a/sweep.csv")" -eq 3 ] || { echo "FAIL failed rows"; fail=1; }
grep -q '^3,fast,0.1,failed,.*speed_kmh: must be a number' "$tmp/a/sweep.csv" || { echo "FAIL failure message"; fail=1; }
[ "$(grep -c '^case ' "$tmp/err")" -eq 9 ] || { echo "FAIL a progress line per case (stderr not a terminal)"; fail=1; }
[ -e "$tmp/a/sweep.partial.csv" ] && { echo "FAIL partial table left behind"; fail=1; }
# An interrupted sweep leaves a partial table: resume runs the rest only.
mkdir "$tmp/b"; head -4 "$tmp/a/sweep.csv" >"$tmp/b/sweep.partial.csv"
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >"$tmp/out" 2>/dev/null
grep -q '9 cases (6 run now, 3 failed)' "$tmp/out" || { echo "FAIL resume: $(cat "$tmp/out")"; fail=1; }
cmp -s <(cut -d, -f1-7 "$tmp/a/sweep.csv") <(cut -d, -f1-7 "$tmp/b/sweep.csv") \
  || { echo "FAIL resumed table differs"; fail=1; }
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >"$tmp/out" 2>/dev/null
grep -q '9 cases (0 run now' "$tmp/out" || { echo "FAIL second resume reran cases: $(cat "$tmp/out")"; fail=1; }
# A different sweep into the same directory is refused with --resume.
sed -i 's/"values": \[20, "fast", 40\]/"values": [20, 40]/; s/"key": "speed_kmh"/"key": "speed_kmh", "_": 1/' "$tmp/s.json"
sed -i 's/{"key": "road.frequency_per_m"/{"key": "duration_s", "values": [0.5]}, {"key": "road.frequency_per_m"/' "$tmp/s.json"
"$exe" sweep "$tmp/s.json" --out "$tmp/b" --resume >/dev/null 2>"$tmp/err" && { echo "FAIL mixed sweeps"; fail=1; }
grep -q 'sweep.csv: made by a different sweep' "$tmp/err" || { echo "FAIL mixed message: $(cat "$tmp/err")"; fail=1; }
# No sweep list: a clear error.
"$exe" sweep "$src/scenarios/paper/pit_30kmh.json" --out "$tmp/c" 2>"$tmp/err" >/dev/null
[ $? -eq 2 ] && grep -q 'pit_30kmh.json: sweep: missing: nothing to sweep' "$tmp/err" || { echo "FAIL no-sweep: $(cat "$tmp/err")"; fail=1; }
exit $fail
