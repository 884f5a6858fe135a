#!/usr/bin/env bash
# Bad input: one line on stderr naming file and key, exit 2 exactly, and no
# summary.json or partial CSV left behind.
set -u
exe=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check NAME EXPECTED_SUBSTRING ARGS...
  local name=$1 expect=$2; shift 2
  "$exe" "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  if [ $rc -ne 2 ]; then echo "FAIL $name: exit $rc, not 2"; fail=1; fi
  if [ "$(wc -l <"$tmp/err")" -ne 1 ]; then echo "FAIL $name: stderr is not one line:"; cat "$tmp/err"; fail=1; fi
  grep -qF -- "$expect" "$tmp/err" || { echo "FAIL $name: expected '$expect' in: $(cat "$tmp/err")"; fail=1; }
  if [ -e "$tmp/run/summary.json" ] || [ -e "$tmp/run/timeseries.csv" ] || ls "$tmp/run"/*.tmp >/dev/null 2>&1; then
    echo "FAIL $name: output left behind"; fail=1; fi
  rm -rf "$tmp/run"
}
scen=$src/scenarios/paper/fig4_sine015_60kmh.json
check missing-file "no_such.json: cannot open file" run "$tmp/no_such.json" --out "$tmp/run"
echo '{"vehicle": ' >"$tmp/bad.json"
check malformed "bad.json: malformed JSON" run "$tmp/bad.json" --out "$tmp/run"
check unknown-key "road.colour: unknown key" run "$scen" --set road.colour=1 --out "$tmp/run"
check unknown-road "road.type: unknown road type" run "$scen" --set road.type=moon --out "$tmp/run"
check wrong-type "duration_s: must be a number" run "$scen" --set 'duration_s="long"' --out "$tmp/run"
check negative-mass "chassis.mass_kg: must be > 0" run "$scen" --set vehicle.chassis.mass_kg=-1 --out "$tmp/run"
check zero-radius "road_wheels.radius_m: must be > 0" run "$scen" --set vehicle.road_wheels.radius_m=0 --out "$tmp/run"
check nan "speed_kmh: must be a number" run "$scen" --set speed_kmh=NaN --out "$tmp/run"
printf 'x_m,y_m\n0,0\n2,0\n1,0\n' >"$tmp/p.csv"
check profile-order "p.csv: line 4: x_m is not strictly increasing" run "$scen" --set road='{"type":"profile","file":"'"$tmp/p.csv"'"}' --out "$tmp/run"
check dev-zero-vehicle "/dev/zero: not a regular file" run "$scen" --set vehicle=/dev/zero --out "$tmp/run"
check dev-zero-profile "/dev/zero: not a regular file" run "$scen" --set road='{"type":"profile","file":"/dev/zero"}' --out "$tmp/run"
check bad-utf8 "--set: not valid UTF-8 text" run "$scen" --set "$(printf 'road.x=\xdb0')" --out "$tmp/run"
check wall "road: rises almost vertically" run "$scen" --set road='{"type":"profile","x_m":[0,8,8.001,40],"y_m":[0,0,1,1],"interpolation":"linear"}' --out "$tmp/run"
check trajectory-bad "road.type: unknown road type" trajectory "$scen" --set road.type=moon --out "$tmp/run/t.csv"
# Hostile input: refused in one line, never a crash.
{ head -c 60000 /dev/zero | tr '\0' '['; head -c 60000 /dev/zero | tr '\0' ']'; } >"$tmp/nest"
{ printf '{"vehicle": "%s", "road": {"type": "flat"}, "duration_s": 1, "speed_kmh": ' "$src/vehicles/paper.json"; cat "$tmp/nest"; printf '}'; } >"$tmp/deep.json"
check deep-json "deep.json: nested deeper than 64 levels" run "$tmp/deep.json" --out "$tmp/run"
check deep-set "nested deeper than 64 levels" run "$scen" --set "speed_kmh=$(cat "$tmp/nest")" --out "$tmp/run"
printf '{"speed_kmh": 1e999}' >"$tmp/big.json"
check huge-number "big.json: a number is out of range" run "$tmp/big.json" --out "$tmp/run"
check huge-duration "duration_s: must be at most 1e6 s" run "$scen" --set duration_s=1e38 --out "$tmp/run"
check huge-speed "speed_kmh: must be within +-1000 km/h" run "$scen" --set speed_kmh=1e300 --out "$tmp/run"
check long-run "trajectory_step_m: the trajectory over" run "$scen" --set duration_s=1e6 --set trajectory_step_m=1e-5 --set output_interval_s=1 --out "$tmp/run"
check max-order "solver.max_order: must be a whole number from 0" run "$scen" --set solver.max_order=13 --out "$tmp/run"
check sheer-rise "road: the road rises or turns too sharply at x = 10.00" run "$scen" --set road='{"type":"profile","x_m":[0,10,15,30],"y_m":[0,0,1e8,1e8]}' --out "$tmp/run"
check validate-dir "cannot create the output directory" validate --out /dev/null/v
check many-jobs "--jobs: 1000000 threads: at most" sweep "$src/scenarios/sweeps/fig5.json" --jobs 1000000 --out "$tmp/run"
check infinite-range "--from-m: must be a finite number" trajectory "$scen" --from-m -inf --to-m inf --out "$tmp/run/t.csv"
check vast-range "would need 2e+12 nodes" trajectory "$scen" --from-m -1e9 --to-m 1e9 --out "$tmp/run/t.csv"
# Far from the origin a step below the spacing of doubles is refused (it gave 201 rows of 2 distinct x).
check far-road "--step-m: 0.01 m is too fine for x as far out as 10000000000000002 m" road "$scen" --from-m 1e16 --to-m 1.0000000000000002e16 --step-m 0.01 --out "$tmp/run/r.csv"
check far-trajectory "--step-m: 0.01 m is too fine" trajectory "$scen" --from-m 1e16 --to-m 1.0000000000000002e16 --step-m 0.01 --out "$tmp/run/t.csv"
# (Fig 4's road is smooth and no wheel bridges it: its default trajectory step is 1 cm, Scenario::trajectory_step_m.)
check far-run "trajectory_step_m: 0.01 m is too fine for x as far out as" run "$scen" --set start_x_m=1e16 --out "$tmp/run"
check tiny-step "--step-m: gives 8.99e+301 points, more than 100000000" road "$scen" --step-m 1e-300 --out "$tmp/run/r.csv"
check many-points "--step-m: gives 898533334 points, more than 100000000" road "$scen" --step-m 1e-7 --out "$tmp/run/r.csv"
# A contact too soft for the weight is blamed on the contact's stiffness, the
# key that was changed, not on the torsion bars (which stand it on rigid wheels).
printf '{"vehicle": "%s", "road": {"type": "flat"}, "speed_kmh": 10, "duration_s": 1}' "$(realpath "$src")/vehicles/m113_fielded.json" >"$tmp/fielded.json"
for k in 5e4 2e4; do
  check soft-contact-$k "road_wheels.contact.stiffness_N_per_m: the vehicle cannot stand on flat ground: at rest wheel" \
    run "$tmp/fielded.json" --set vehicle.road_wheels.contact.stiffness_N_per_m=$k --out "$tmp/run"
done
# --version answers, with the version the fingerprints hold.
"$exe" --version >"$tmp/v" 2>&1 && grep -qx 'trackride [0-9][0-9.]*' "$tmp/v" || { echo "FAIL --version: $(cat "$tmp/v")"; fail=1; }
[ $fail -eq 0 ] && echo "cli_bad_input: all checks passed"
exit $fail
