#!/usr/bin/env bash
# Interrupted and time-limited runs: what finished is kept (and marked), what
# did not is said, and nothing half-written is left behind.
set -u
exe=$1; src=$(realpath "$2")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
# The test holds whatever the solver's speed: every run below is far longer
# than any machine could finish before it is stopped, and where a stage
# matters the wait is for what the run has done (rows written, a case kept).
source "$src/tests/poll.sh"
# 1e6 s (the most a scenario may ask) over the class C road (flat beyond its
# 200 m) at rtol 1e-8, on a 2 cm trajectory grid held in windows: hours at
# any speed trackride has had.
slow="$src/scenarios/examples/iso8608_c_60kmh.json"
long=(--set duration_s=1e6 --set trajectory_step_m=0.02 --set solver.rtol=1e-8 --set solver.atol=1e-10)
# SIGINT once rows are streaming: exit 130, the samples so far written,
# "complete": false.
"$exe" run "$slow" "${long[@]}" --out "$tmp/int" >/dev/null 2>"$tmp/err" & pid=$!
until_seen lines_over 10 "$tmp/int/timeseries.csv.tmp.*" || { echo "FAIL SIGINT: no rows streamed in 60 s"; fail=1; }
kill -INT $pid; wait $pid; rc=$?
[ $rc -eq 130 ] || { echo "FAIL SIGINT exit $rc"; fail=1; }
grep -q 'interrupted by SIGINT' "$tmp/err" || { echo "FAIL SIGINT message: $(cat "$tmp/err")"; fail=1; }
grep -q '"complete": false' "$tmp/int/summary.json" || { echo "FAIL SIGINT summary not marked incomplete"; fail=1; }
[ "$(tail -n +2 "$tmp/int/timeseries.csv" | wc -l)" -gt 5 ] || { echo "FAIL SIGINT kept no samples"; fail=1; }
ls "$tmp/int" | grep -q '\.tmp' && { echo "FAIL temporary files left"; fail=1; }
# A wall-clock limit: exit 3, same marking.
"$exe" run "$slow" "${long[@]}" --max-wall-s 0.3 --out "$tmp/wall" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] || { echo "FAIL --max-wall-s exit $rc"; fail=1; }
grep -q 'wall-clock limit of 0.3' "$tmp/err" || { echo "FAIL --max-wall-s message: $(cat "$tmp/err")"; fail=1; }
grep -q '"complete": false' "$tmp/wall/summary.json" || { echo "FAIL --max-wall-s summary"; fail=1; }
# Every long command stops within half a second of SIGINT, 0.7 s after it
# started: a run with one output interval over 1e6 s of flat road (rows at
# its start and end only, so the stop comes from inside the integration),
# the trajectory command over 20 km (its build and its writing; 10 s on this
# project's machines), and validate. Nothing is left half-written. The half
# second is the work the process does after the signal, its own CPU time
# (all its threads), which other load on the machine does not stretch as it
# stretches the wall clock; the wall clock only has to show that it stops.
cpu_ticks() { awk '{ print $14 + $15 }' "/proc/$1/stat"; }  # utime + stime, all threads
children_ms() {  # CPU time of this shell's reaped children, ms (bash's times, second line), into $children
  times >"$tmp/times"  # here, not in a $( ) subshell, which has children of its own
  children=$(tail -n 1 "$tmp/times" | awk '{ t = 0; for (i = 1; i <= 2; ++i) { split($i, p, "m"); t += 60 * p[1] + p[2] } print int(1000 * t) }')
}
stops_quickly() {  # name, then the command
  local name=$1; shift
  children_ms; local before=$children
  "$@" >/dev/null 2>"$tmp/err" & local pid=$!
  sleep 0.7
  local at_signal; at_signal=$(cpu_ticks $pid) || at_signal=-1
  local t0; t0=$(date +%s%N); kill -INT $pid; wait $pid; local rc=$?
  local wall_ms=$(( ($(date +%s%N) - t0) / 1000000 )); children_ms; local after=$children
  local tick_ms=$(( 1000 / $(getconf CLK_TCK) ))
  local cpu_ms=$(( after - before - at_signal * tick_ms ))
  [ $rc -eq 130 ] || { echo "FAIL $name: SIGINT exit $rc $(cat "$tmp/err")"; fail=1; }
  [ "$at_signal" -ge 0 ] || { echo "FAIL $name: had ended before the signal"; fail=1; }
  # The CPU clocks count in ticks: one tick's rounding either side.
  [ $cpu_ms -lt $(( 500 + 2 * tick_ms )) ] || { echo "FAIL $name: worked $cpu_ms ms of CPU time after SIGINT"; fail=1; }
  [ $wall_ms -lt 30000 ] || { echo "FAIL $name: took $wall_ms ms to stop"; fail=1; }
  echo "figure: $name stopped $wall_ms ms after SIGINT, $cpu_ms ms of CPU time"
}
cat >"$tmp/flat.json" <<JSON
{"vehicle": "$src/vehicles/paper.json", "road": {"type": "flat"}, "speed_kmh": 60, "duration_s": 1e6,
 "output_interval_s": 1e6, "trajectory_step_m": 0.01}
JSON
stops_quickly "run between outputs" "$exe" run "$tmp/flat.json" --out "$tmp/flat"
grep -q 'interrupted by SIGINT' "$tmp/err" && grep -q '"complete": false' "$tmp/flat/summary.json" \
  || { echo "FAIL run between outputs: $(cat "$tmp/err")"; fail=1; }
# A limit of 1e-9 s is a limit, not "0.000000" (none).
"$exe" run "$tmp/flat.json" --max-wall-s 1e-9 --out "$tmp/flat" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] && grep -q 'wall-clock limit of 1e-09 s' "$tmp/err" || { echo "FAIL --max-wall-s 1e-9: rc $rc $(cat "$tmp/err")"; fail=1; }
stops_quickly trajectory "$exe" trajectory "$tmp/flat.json" --from-m 0 --to-m 20000 --out "$tmp/traj.csv"
[ -e "$tmp/traj.csv" ] && { echo "FAIL an interrupted trajectory was written"; fail=1; }
ls "$tmp" | grep -q 'traj.csv.tmp' && { echo "FAIL the trajectory's temporary file was left"; fail=1; }
stops_quickly validate "$exe" validate --scenarios "$src/scenarios/paper" --out "$tmp/val" --repeats 1
# The generation of a long random road looks at the flag too (a 100 km ISO
# 8608 road takes about 1.5 s here; a 50 km one used not to finish at all),
# and so does the writing of its 5e7 points, should a faster machine finish
# the generation before the SIGINT.
cat >"$tmp/iso.json" <<JSON
{"vehicle": "$src/vehicles/paper.json", "road": {"type": "iso8608", "class": "C", "seed": 1, "length_m": 100000},
 "speed_kmh": 60, "duration_s": 1}
JSON
stops_quickly "random road" "$exe" road "$tmp/iso.json" --from-m 0 --to-m 100000 --step-m 0.002 --out "$tmp/iso.csv"
[ -e "$tmp/iso.csv" ] && { echo "FAIL an interrupted road was written"; fail=1; }
# Memory does not grow with simulated time: Fig 4 (sine road, its 1 cm grid)
# run for 60 s, 600 s and an hour (1 km, 10 km, 60 km; time series streamed,
# a row every 50 ms) peaks within 8 MB of the 60 s run. Held whole, the 10 km
# trajectory would add 24 MB; held in memory, the hour's rows 20 MB. The
# sanitizers' quarantine of freed memory is kept small so that it does not
# count, and their build leaves the hour out (CI's time; TRACKRIDE_SANITIZED).
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=4"
peak() { grep -o '"peak_memory_MB": [0-9.e+]*' "$1/summary.json" | awk '{print $2}'; }
durations="60 600"; [ -n "${TRACKRIDE_SANITIZED:-}" ] || durations="$durations 3600"
for d in $durations; do
  "$exe" run "$src/scenarios/paper/fig4_sine015_60kmh.json" --set duration_s=$d --set output_interval_s=0.05 \
    --out "$tmp/mem$d" >/dev/null 2>"$tmp/err" || { echo "FAIL $d s run: $(cat "$tmp/err")"; fail=1; }
  [ "$(tail -n +2 "$tmp/mem$d/timeseries.csv" | wc -l)" -eq $((d * 20 + 1)) ] || { echo "FAIL $d s run rows"; fail=1; }
  grep -q '"complete": true' "$tmp/mem$d/summary.json" || { echo "FAIL $d s run incomplete"; fail=1; }
  echo "figure: Fig 4 for $d s peaks at $(peak "$tmp/mem$d") MB"
  awk -v a="$(peak "$tmp/mem60")" -v b="$(peak "$tmp/mem$d")" 'BEGIN { exit !(a > 0 && b < a + 8) }' \
    || { echo "FAIL memory grows with simulated time: $(peak "$tmp/mem60") MB for 60 s, $(peak "$tmp/mem$d") MB for $d s"; fail=1; }
done
# A SUNDIALS failure names its flag (under the sanitizer build this also
# checks that the flag's name, which SUNDIALS mallocs, is freed).
"$exe" run "$slow" --set solver.method=adams --set solver.max_steps=10 --out "$tmp/steps" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] || { echo "FAIL max_steps exit $rc: $(cat "$tmp/err")"; fail=1; }
grep -q 'CV_TOO_MUCH_WORK' "$tmp/err" || { echo "FAIL max_steps message: $(cat "$tmp/err")"; fail=1; }
grep -q '"complete": false' "$tmp/steps/summary.json" || { echo "FAIL max_steps summary"; fail=1; }
# The limit holds over the whole run for CVODE too, which counts per call
# (3000 steps are more than any 1 ms advance takes, fewer than the run's).
"$exe" run "$slow" --set solver.method=adams --set solver.max_steps=3000 --out "$tmp/steps3" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] && grep -q 'solver.max_steps (3000) reached' "$tmp/err" || { echo "FAIL adams max_steps per run: rc $rc $(cat "$tmp/err")"; fail=1; }
# The same limit in trackride's own stepper, over the whole run.
"$exe" run "$slow" --set solver.max_steps=10 --out "$tmp/steps2" >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 3 ] || { echo "FAIL dopri max_steps exit $rc: $(cat "$tmp/err")"; fail=1; }
grep -q 'solver.max_steps (10) reached' "$tmp/err" || { echo "FAIL dopri max_steps message: $(cat "$tmp/err")"; fail=1; }
# SIGTERM during a sweep, once its first case is kept: finished cases kept in
# the partial table, the rest listed as not run, and --resume completes it
# with the same rows. (21 cases of 30 s on one thread: 2 s here.)
cat >"$tmp/s.json" <<JSON
{"vehicle": "$src/vehicles/paper.json", "road": {"type": "sine", "amplitude_m": 0.05, "frequency_per_m": 0.2},
 "speed_kmh": 30, "duration_s": 30, "sweep": [{"key": "road.frequency_per_m", "from": 0.1, "to": 0.5, "step": 0.02}]}
JSON
"$exe" sweep "$tmp/s.json" --out "$tmp/sw" --jobs 1 >/dev/null 2>"$tmp/err" & pid=$!
until_seen lines_over 1 "$tmp/sw/sweep.partial.csv" || { echo "FAIL sweep: no case kept in 60 s"; fail=1; }
kill -TERM $pid; wait $pid; rc=$?
[ $rc -eq 143 ] || { echo "FAIL sweep SIGTERM exit $rc"; fail=1; }
grep -q 'sweep interrupted by signal 15' "$tmp/err" || { echo "FAIL sweep SIGTERM message: $(tail -1 "$tmp/err")"; fail=1; }
[ -e "$tmp/sw/sweep.csv" ] && { echo "FAIL an interrupted sweep wrote sweep.csv"; fail=1; }
done_rows=$(tail -n +2 "$tmp/sw/sweep.partial.csv" | wc -l)
grep -q ',failed,' "$tmp/sw/sweep.partial.csv" && { echo "FAIL the interrupted case was recorded"; fail=1; }
"$exe" sweep "$tmp/s.json" --out "$tmp/sw" --resume >"$tmp/out" 2>/dev/null || { echo "FAIL resume"; fail=1; }
grep -q "21 cases ($((21 - done_rows)) run now, 0 failed)" "$tmp/out" || { echo "FAIL resume count: $(cat "$tmp/out") (had $done_rows)"; fail=1; }
"$exe" sweep "$tmp/s.json" --out "$tmp/ref" >/dev/null 2>&1
cmp -s <(cut -d, -f1-6 "$tmp/sw/sweep.csv") <(cut -d, -f1-6 "$tmp/ref/sweep.csv") || { echo "FAIL resumed sweep differs from an uninterrupted one"; fail=1; }
exit $fail
