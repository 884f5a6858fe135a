#!/usr/bin/env bash
# The paper's scenarios run from the command line and write the documented
# files: the time-series header, finite numbers only, every summary field.
set -u
exe=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
for f in "$src"/scenarios/paper/*.json "$src"/scenarios/examples/*.json; do
  name=$(basename "$f" .json)
  "$exe" run "$f" --out "$tmp/$name" >/dev/null || { echo "FAIL $name: exit $?"; fail=1; continue; }
  head -1 "$tmp/$name/timeseries.csv" | grep -q '^t_s,x_m,y_m,pitch_rad,vx_mps,vy_mps,pitch_rate_radps,alpha1_rad,contact1,mode1,normal_force1_N,' \
    || { echo "FAIL $name: header"; fail=1; }
  head -1 "$tmp/$name/timeseries.csv" | grep -q 'tension8_N,sprocket_torque_Nm,driver_az_mps2,driver_ax_mps2$' || { echo "FAIL $name: header end"; fail=1; }
  if grep -qiE 'nan|inf' "$tmp/$name/timeseries.csv"; then echo "FAIL $name: non-finite value"; fail=1; fi
  for key in model duration_s steps rhs_evaluations wall_time_s total_mass_kg vertical_amplitude_m \
             pitch_amplitude_rad min_y_m max_y_m max_abs_pitch_rad contact_switches final_x_m; do
    grep -q "\"$key\":" "$tmp/$name/summary.json" || { echo "FAIL $name: summary lacks $key"; fail=1; }
  done
done
# The traditional model runs every paper scenario with the same outputs.
for f in "$src"/scenarios/paper/*.json; do
  name=full_$(basename "$f" .json)
  "$exe" run "$f" --set model=full --out "$tmp/$name" >/dev/null || { echo "FAIL $name: exit $?"; fail=1; continue; }
  cmp -s <(head -1 "$tmp/$name/timeseries.csv") <(head -1 "$tmp/${name#full_}/timeseries.csv") \
    || { echo "FAIL $name: header differs from the reduced model's"; fail=1; }
  if grep -qiE 'nan|inf' "$tmp/$name/timeseries.csv"; then echo "FAIL $name: non-finite value"; fail=1; fi
  grep -q '"model": "full"' "$tmp/$name/summary.json" || { echo "FAIL $name: summary model"; fail=1; }
  grep -q '"max_penetration_m":' "$tmp/$name/summary.json" || { echo "FAIL $name: summary lacks max_penetration_m"; fail=1; }
done
# The M113 runs every paper scenario in both models. At 10 km/h it nose-dives
# into the pit; the traditional model then stops with the chassis past 1 rad.
for f in "$src"/scenarios/paper/*.json; do
  for model in reduced full; do
    name=m113_${model}_$(basename "$f" .json)
    "$exe" run "$f" --set vehicle=../../vehicles/m113.json --set model=$model --out "$tmp/$name" >/dev/null 2>"$tmp/err"
    rc=$?
    if [ "$name" = m113_full_pit_10kmh ]; then
      [ $rc -eq 3 ] && grep -q 'pitches past 1 rad' "$tmp/err" || { echo "FAIL $name: rc $rc $(cat "$tmp/err")"; fail=1; }
      continue
    fi
    [ $rc -eq 0 ] || { echo "FAIL $name: exit $rc $(cat "$tmp/err")"; fail=1; continue; }
    grep -q '"vehicle": "M113 (both sides lumped)"' "$tmp/$name/summary.json" || { echo "FAIL $name: vehicle"; fail=1; }
    head -1 "$tmp/$name/timeseries.csv" | grep -q 'alpha5_rad,contact5,mode5,normal_force5_N,tension1_N' || { echo "FAIL $name: header"; fail=1; }
  done
done
"$exe" trajectory "$src/scenarios/paper/pit_30kmh.json" --step-m 0.01 --from-m 0 --to-m 20 --out "$tmp/t.csv" >/dev/null \
  || { echo "FAIL trajectory: exit"; fail=1; }
[ "$(grep -v '^#' "$tmp/t.csv" | head -1)" = "x_m,y_m,normal_angle_rad,slope,curvature_per_m" ] || { echo "FAIL trajectory header"; fail=1; }
grep -qx '# fit=quintic' "$tmp/t.csv" || { echo "FAIL the default (wheel inertia) trajectory is not the quintic"; fail=1; }
[ "$(grep -vc '^#' "$tmp/t.csv")" -eq 2002 ] || { echo "FAIL trajectory rows: $(grep -vc '^#' "$tmp/t.csv")"; fail=1; }
# A run can reuse a saved trajectory; covering too little is an error.
"$exe" run "$src/scenarios/paper/pit_30kmh.json" --set trajectory_file="\"$tmp/t.csv\"" --out "$tmp/reuse" 2>"$tmp/err" >/dev/null \
  && { echo "FAIL short trajectory accepted"; fail=1; }
grep -q "trajectory_file: covers x in" "$tmp/err" || { echo "FAIL short trajectory message: $(cat "$tmp/err")"; fail=1; }
# A saved trajectory is the one a run builds, bit for bit (every number with
# 17 digits and the grid written exactly): a run on it writes the same time
# series, for the default quintic and the paper model's cubic.
for model in "" "--set reduced.wheel_inertia=false"; do
  "$exe" trajectory "$src/scenarios/paper/pit_30kmh.json" $model --out "$tmp/full.csv" >/dev/null
  "$exe" run "$src/scenarios/paper/pit_30kmh.json" $model --out "$tmp/built" >/dev/null
  "$exe" run "$src/scenarios/paper/pit_30kmh.json" $model --set trajectory_file="\"$tmp/full.csv\"" --out "$tmp/reuse" >/dev/null \
    || { echo "FAIL reuse of a saved trajectory ($model)"; fail=1; }
  cmp -s "$tmp/reuse/timeseries.csv" "$tmp/built/timeseries.csv" \
    || { echo "FAIL a saved trajectory moves the run ($model)"; fail=1; }
done
# A trajectory on a grid that is not a round decimal, far from 0, reads back.
"$exe" trajectory "$src/scenarios/paper/pit_30kmh.json" --from-m -6.12345678 --to-m 120 --out "$tmp/odd.csv" >/dev/null \
  || { echo "FAIL odd trajectory"; fail=1; }
"$exe" run "$src/scenarios/paper/pit_30kmh.json" --set trajectory_file="\"$tmp/odd.csv\"" --set duration_s=1 \
  --set amplitude_after_s=0.5 --out "$tmp/odd" >/dev/null 2>"$tmp/err" || { echo "FAIL odd trajectory refused: $(cat "$tmp/err")"; fail=1; }
[ $fail -eq 0 ] && echo "cli_scenarios: all checks passed"
exit $fail
