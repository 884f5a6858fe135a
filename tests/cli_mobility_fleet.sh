#!/usr/bin/env bash
# `trackride mobility VEH1.json VEH2.json ...`: several vehicles in one pool.
# Each vehicle's tables, rows and scenarios are byte for byte those of its own
# run; DIR/mobility.csv holds every row; --resume works per vehicle and
# course; shards (--shard K/N) joined by mobility-merge are the unsharded
# study's files; bad input is refused before anything is written.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
# A measured course: a 100 m KRC-shaped lane at 3 in spacing, as trackride draws it.
cat >"$tmp/lane.json" <<JSON
{"vehicle": "$src/vehicles/paper.json", "road": {"type": "rms_course", "rms_in": 1.2, "seed": 2, "length_m": 100,
 "spectrum": "krc"}, "speed_kmh": 10, "duration_s": 1}
JSON
"$exe" road "$tmp/lane.json" --out "$tmp/lane_b.csv" --step-m 0.0762 --from-m 0 --to-m 100 >/dev/null || { echo "FAIL road"; exit 1; }
levels=(--roughness-in 0.5,1 --obstacles-in 8 --window-m 50 --course "$tmp/lane_b.csv:1.2")
quick=("${levels[@]}" --top-speed-kmh 10 --jobs 2)
vehicles=("$src/vehicles/m113.json" "$src/vehicles/paper.json")
"$exe" mobility "${vehicles[@]}" "${quick[@]}" --out "$tmp/fleet" >"$tmp/out" 2>"$tmp/err" \
  || { echo "FAIL fleet: $(cat "$tmp/err")"; fail=1; }
grep -q '^mobility 2 vehicles: 8 courses (0 done before), 2 threads$' "$tmp/err" \
  && grep -q '^m113: roughness 0.5 in (' "$tmp/err" && grep -q '^paper: course lane_b (1.2 in) (' "$tmp/err" \
  || { echo "FAIL fleet progress: $(cat "$tmp/err")"; fail=1; }
for v in m113 paper; do
  "$exe" mobility "$src/vehicles/$v.json" "${quick[@]}" --out "$tmp/$v" >/dev/null 2>&1 || { echo "FAIL $v alone"; fail=1; }
  for f in ride_limited_speed.csv obstacle_speed.csv measured_course_speed.csv rows scenarios; do
    diff -r "$tmp/$v/$f" "$tmp/fleet/$v/$f" >/dev/null || { echo "FAIL $v's $f differs in the fleet's directory"; fail=1; }
  done
done
# The long table: a header and a row per vehicle and course, whose fields are
# the vehicle's own tables'.
long=$tmp/fleet/mobility.csv
head -1 "$long" | grep -qx 'vehicle,table,course,level_in,speed_kmh,metric,unit,runs,scenario' || { echo "FAIL long header: $(head -1 "$long")"; fail=1; }
[ "$(wc -l <"$long")" -eq 9 ] || { echo "FAIL long table: $(cat "$long")"; fail=1; }
for v in m113 paper; do
  want=$(tail -n +2 "$tmp/$v/ride_limited_speed.csv" | sed "s#,scenarios/#,$v/scenarios/#" | cut -d, -f2-)
  got=$(grep "^$v,roughness," "$long" | cut -d, -f5,6,8-)
  [ "$want" = "$got" ] || { echo "FAIL $v's long rows: '$got', its table: '$want'"; fail=1; }
  grep -q "^$v,measured,course_lane_b,1.2,[^,]*,[0-9.]*,W,[0-9]*,$v/scenarios/course_lane_b.json$" "$long" \
    || { echo "FAIL $v's measured course in the long table: $(cat "$long")"; fail=1; }
  grep -q "^$v,obstacle,obstacle_8in,8,.*,g," "$long" || { echo "FAIL $v's obstacle in the long table"; fail=1; }
done
# One vehicle: its tables where they always were, and the long table beside them.
[ "$(cut -d, -f1 "$tmp/m113/mobility.csv" | sort -u | tr '\n' ' ')" = "m113 vehicle " ] \
  || { echo "FAIL one vehicle's long table: $(cat "$tmp/m113/mobility.csv")"; fail=1; }
# --resume per vehicle and course: only what is missing runs, and the tables are the same.
cp -r "$tmp/fleet" "$tmp/again"
rm "$tmp/again/paper/rows/obstacle_8in.json" "$tmp/again/m113/rows/course_lane_b.json"
"$exe" mobility "${vehicles[@]}" "${quick[@]}" --resume --out "$tmp/again" >/dev/null 2>"$tmp/err" \
  && grep -q '8 courses (6 done before)' "$tmp/err" || { echo "FAIL fleet resume: $(cat "$tmp/err")"; fail=1; }
diff -r -x .trackride.lock "$tmp/fleet" "$tmp/again" >/dev/null || { echo "FAIL a resumed fleet differs"; fail=1; }
# Shards: three array tasks, each a third of the 8 courses, and their merge
# is the unsharded directory, file for file.
for k in 1 2 3; do
  "$exe" mobility "${vehicles[@]}" "${quick[@]}" --shard $k/3 --out "$tmp/shard-$k" >"$tmp/out" 2>"$tmp/err" \
    || { echo "FAIL shard $k: $(cat "$tmp/err")"; fail=1; }
  [ ! -e "$tmp/shard-$k/mobility.csv" ] && grep -q "join the shards with trackride mobility-merge" "$tmp/out" \
    || { echo "FAIL shard $k wrote tables: $(cat "$tmp/out")"; fail=1; }
done
grep -q 'courses of shard 3/3' "$tmp/err" || { echo "FAIL shard progress: $(cat "$tmp/err")"; fail=1; }
"$exe" mobility-merge "$tmp"/shard-1 "$tmp"/shard-2 "$tmp"/shard-3 --out "$tmp/merged" >"$tmp/out" 2>"$tmp/err" \
  && grep -q 'mobility-merge: 3 shards, 8 rows (0 failed)' "$tmp/out" || { echo "FAIL merge: $(cat "$tmp/out" "$tmp/err")"; fail=1; }
diff -r -x .trackride.lock "$tmp/fleet" "$tmp/merged" || { echo "FAIL the merged shards are not the unsharded study"; fail=1; }
"$exe" mobility-merge "$tmp"/shard-1 "$tmp"/shard-3 --out "$tmp/m2" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -qx 'trackride: command line: mobility-merge: 3 rows are missing, the first m113 roughness_1in (shard 2/3, not given)' "$tmp/err" \
  && [ ! -e "$tmp/m2" ] || { echo "FAIL merge without a shard: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility-merge "$tmp"/shard-1 "$tmp"/shard-1 --out "$tmp/m2" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'shard-1: is shard 1/3 again' "$tmp/err" || { echo "FAIL a shard twice: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility "${vehicles[@]}" "${levels[@]}" --top-speed-kmh 9 --shard 2/3 --out "$tmp/other" >/dev/null 2>&1
"$exe" mobility-merge "$tmp"/shard-1 "$tmp"/other "$tmp"/shard-3 --out "$tmp/m2" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'other: a shard of a different study' "$tmp/err" || { echo "FAIL a shard of another study: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility-merge "$tmp/shard-1" --out "$tmp/shard-1" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "is the merge's output directory too" "$tmp/err" || { echo "FAIL merge into a shard: rc $rc $(cat "$tmp/err")"; fail=1; }
# Bad input: one line, exit 2, nothing written.
"$exe" mobility "$src/vehicles/m113.json" "$tmp/no-such.json" "${quick[@]}" --out "$tmp/bad1" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && [ ! -e "$tmp/bad1" ] && [ "$(wc -l <"$tmp/err")" -eq 1 ] && grep -q 'no-such.json' "$tmp/err" \
  || { echo "FAIL a missing second vehicle: rc $rc $(cat "$tmp/err")"; fail=1; }
mkdir -p "$tmp/x"; cp "$src/vehicles/paper.json" "$tmp/x/m113.json"
"$exe" mobility "$src/vehicles/m113.json" "$tmp/x/m113.json" "${quick[@]}" --out "$tmp/bad2" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && [ ! -e "$tmp/bad2" ] && grep -q 'command line: vehicle: two vehicles named m113' "$tmp/err" \
  || { echo "FAIL two vehicles of one name: rc $rc $(cat "$tmp/err")"; fail=1; }
"$exe" mobility "${vehicles[@]}" "${quick[@]}" --shard 4/3 --out "$tmp/bad3" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && [ ! -e "$tmp/bad3" ] && grep -q -- '--shard' "$tmp/err" || { echo "FAIL shard 4/3: rc $rc $(cat "$tmp/err")"; fail=1; }
# tools/slurm's example without Slurm: its shard and merge modes, as an array runs them.
for k in 1 2; do
  SLURM_ARRAY_TASK_ID=$k TRACKRIDE="$exe" bash "$src/tools/slurm/mobility-array.sh" shard "$tmp/slurm" 2 \
    "${vehicles[@]}" -- "${levels[@]}" --top-speed-kmh 10 >/dev/null 2>&1 || { echo "FAIL slurm shard $k"; fail=1; }
done
TRACKRIDE="$exe" bash "$src/tools/slurm/mobility-array.sh" merge "$tmp/slurm" 2 "${vehicles[@]}" -- "${levels[@]}" --top-speed-kmh 10 \
  >/dev/null 2>&1 || { echo "FAIL slurm merge"; fail=1; }
cmp -s "$tmp/slurm/mobility.csv" "$tmp/fleet/mobility.csv" || { echo "FAIL the slurm example's table differs"; fail=1; }
exit $fail
