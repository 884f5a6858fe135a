#!/usr/bin/env bash
# The main job: the paper's headline scenarios, a Fig 5 frequency sweep, and
# their pictures, all into RESULTS_DIR. Usage: tools/run-paper.sh TRACKRIDE RESULTS_DIR
set -euo pipefail
exe=$(realpath "$1"); out=$2
src=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
for f in "$src"/scenarios/paper/*.json; do
  "$exe" run "$f" --out "$out/$(basename "$f" .json)"
  "$exe" run "$f" --set model=full --out "$out/full/$(basename "$f" .json)"
done
# Reduced against traditional model: Table 2, convergence, matched-accuracy speed.
"$exe" validate --scenarios "$src/scenarios/paper" --out "$out/validation"
# Fig 5: vertical amplitude against road frequency at 30 and 60 km/h.
sweep="$out/fig5_sweep.csv.tmp"
echo "speed_kmh,frequency_per_m,vertical_amplitude_m,pitch_amplitude_rad,contact_switches,wall_time_s" >"$sweep"
for v in 30 60; do
  for w in 0.02 0.04 0.06 0.08 0.10 0.12 0.14 0.16 0.18 0.20 0.22 0.24 0.26 0.28 0.30 \
           0.34 0.38 0.42 0.46 0.50 0.55 0.60; do
    d=$(mktemp -d)
    "$exe" run "$src/scenarios/paper/table2_sine02_30kmh.json" --set speed_kmh=$v \
      --set road.frequency_per_m=$w --set duration_s=12 --set amplitude_after_s=4 --out "$d" >/dev/null
    /usr/bin/python3 - "$d/summary.json" "$v" "$w" >>"$sweep" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]},{sys.argv[3]},{j['vertical_amplitude_m']:.6g},{j['pitch_amplitude_rad']:.6g},"
      f"{j['contact_switches']},{j['wall_time_s']:.6g}")
PY
    rm -rf "$d"
  done
done
mv "$sweep" "$out/fig5_sweep.csv"
echo "fig 5 sweep: $out/fig5_sweep.csv"
/usr/bin/python3 "$src/tools/plot_paper.py" "$out" "$src/vehicles/paper.json"
