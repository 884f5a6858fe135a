#!/usr/bin/env bash
# The rigid limit (docs/VALIDATION.md, issue 34): the traditional model and the
# reduced model with compliant wheels on the shipped ISO 8608 road at 60 km/h,
# at k = 1e7 .. 1e10 N/m with c = 2 sqrt(k m), m = 300 kg (near critical),
# against the reduced model's rigid wheels. Extra arguments go to every run
# (e.g. --set vehicle.track.road_friction_coefficient=0.001).
# Usage: tools/rigid-limit-ladder.sh build/trackride [--set key=value]...
set -euo pipefail
exe=$1; shift
src=$(cd "$(dirname "$0")/.." && pwd)
sc="$src/scenarios/examples/iso8608_c_60kmh.json"
out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
row() {  # label, run directory
  /usr/bin/python3 - "$1" "$2/summary.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2])); r = d["ride"]["driver"]["vertical"]
print(f'{sys.argv[1]:34s} {r["absorbed_power_W"]:8.3f} W {r["peak_accel_g"]:7.3f} g '
      f'{r["aw_rms_mps2"]:7.3f} m/s2 {d["vertical_amplitude_m"]:8.4f} m {d["steps"]:8d} steps '
      f'{d["timing"]["wall_time_s"]:6.1f} s {"" if d["complete"] else "INCOMPLETE"}')
PY
}
"$exe" run "$sc" "$@" --out "$out/rigid" >/dev/null
row "reduced, rigid wheels" "$out/rigid"
for k in 1e7 1e8 1e9 1e10; do
  c=$(/usr/bin/python3 -c "import math; print(2 * math.sqrt($k * 300))")
  "$exe" run "$sc" "$@" --set model=full --set road_stiffness_N_per_m=$k --set road_damping_Ns_per_m=$c \
    --out "$out/full" >/dev/null
  row "traditional, k = $k" "$out/full"
  "$exe" run "$sc" "$@" --set "vehicle.road_wheels.contact={\"stiffness_N_per_m\":$k,\"damping_Ns_per_m\":$c}" \
    --out "$out/compliant" >/dev/null
  row "reduced, compliant wheels, k = $k" "$out/compliant"
done
