#!/usr/bin/env bash
# A run's files belong together and nothing stale looks current: a second
# run on the same --out is refused while the first writes, every output path
# is checked before the run, and a failed run replaces an earlier complete
# result with its own, marked "complete": false.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT
fail=0
source "$src/tests/poll.sh"
pit="$src/scenarios/paper/pit_30kmh.json"
# Two runs, one directory: the second is refused at once (exit 2), the first
# writes its own set. The first is 1e6 s long (it is stopped) and the second
# starts once the first streams rows, whatever the machine's speed.
"$exe" run "$src/scenarios/examples/iso8608_c_60kmh.json" --set duration_s=1e6 --out "$tmp/a" >/dev/null 2>&1 & pid=$!
until_seen lines_over 10 "$tmp/a/timeseries.csv.tmp.*" || { echo "FAIL the first run streamed no rows in 60 s"; fail=1; }
"$exe" run "$pit" --out "$tmp/a" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] || { echo "FAIL second run on a busy --out: exit $rc"; fail=1; }
grep -q 'another trackride run is writing its outputs here' "$tmp/err" || { echo "FAIL busy message: $(cat "$tmp/err")"; fail=1; }
kill -INT $pid; wait $pid
grep -q '"scenario": ".*iso8608_c_60kmh.json"' "$tmp/a/summary.json" || { echo "FAIL the first run's summary"; fail=1; }
last_x=$(tail -1 "$tmp/a/timeseries.csv" | cut -d, -f2)
summary_x=$(grep -o '"final_x_m": [-0-9.e]*' "$tmp/a/summary.json" | awk '{print $2}')
awk -v a="$last_x" -v b="$summary_x" 'BEGIN { exit !(a - b < 1e-6 && b - a < 1e-6) }' \
  || { echo "FAIL summary and time series from different runs: $last_x, $summary_x"; fail=1; }
ls -a "$tmp/a" | grep -q '\.tmp' && { echo "FAIL temporary files left: $(ls -a "$tmp/a")"; fail=1; }
# After it, the directory is free again.
"$exe" run "$pit" --out "$tmp/a" >/dev/null 2>"$tmp/err" || { echo "FAIL run after the lock: $(cat "$tmp/err")"; fail=1; }
# An unwritable --animate path is found before the run: exit 2, nothing written.
"$exe" run "$pit" --out "$tmp/b" --animate "$tmp/no/such/dir/a.html" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q 'no/such/dir/a.html: cannot open for writing' "$tmp/err" \
  || { echo "FAIL unwritable --animate: rc $rc $(cat "$tmp/err")"; fail=1; }
[ -e "$tmp/b/summary.json" ] && { echo "FAIL a summary written despite the bad path"; fail=1; }
# A failing run after a complete one: its own summary, marked incomplete.
"$exe" run "$pit" --out "$tmp/c" >/dev/null 2>&1
"$exe" run "$pit" --set road.depth_m=2.41 --set road.sigma2_m2=1.82 --set road.center_m=8 --set speed_kmh=20 \
  --set duration_s=3 --out "$tmp/c" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] || { echo "FAIL falling run: exit $rc $(cat "$tmp/err")"; fail=1; }
grep -q '"complete": false' "$tmp/c/summary.json" || { echo "FAIL stale summary after a failure"; fail=1; }
grep -q '"speed_kmh": 20' "$tmp/c/summary.json" || { echo "FAIL the summary is not the failed run's"; fail=1; }
exit $fail
