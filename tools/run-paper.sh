#!/usr/bin/env bash
# The main job: the paper's scenarios in both models (with animations), the
# validation study, the Fig 5 sweep, the ride limits of both vehicles, the
# figures and results/index.html.
# Usage: [STUDIO_PAGE=build-web/studio/index.html] tools/run-paper.sh TRACKRIDE RESULTS_DIR [quick]
#   quick: short runs and a small sweep, to test the pipeline (tests/figures_test.sh)
set -euo pipefail
exe=$(realpath "$1"); out=$2; quick=${3:-}
src=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
timings="$out/timings.csv.tmp"
trap 'rm -f "$timings"' EXIT  # a study that stops the demo leaves no half-written table
echo "study,seconds" >"$timings"
timed() {  # timed NAME COMMAND...: runs it and records its wall time
  local name=$1; shift
  local t0; t0=$(date +%s%N)
  "$@"
  local ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  printf '"%s",%d.%03d\n' "$name" $((ms / 1000)) $((ms % 1000)) >>"$timings"
}

short=()
[ "$quick" = quick ] && short=(--set duration_s=2 --set amplitude_after_s=1)
paper_runs() {
  for f in "$src"/scenarios/paper/*.json; do
    local name; name=$(basename "$f" .json)
    extra=("${short[@]}")
    case $name in pit_*|fig4_*) extra=() ;; esac  # the pit must be crossed; Fig 4 is 4 s
    "$exe" run "$f" "${extra[@]}" --out "$out/$name" --animate "$out/$name/animation.html" \
      --scene "$out/$name/scene.json"
    "$exe" run "$f" "${extra[@]}" --set model=full --out "$out/full/$name" \
      --animate "$out/full/$name/animation.html" --scene "$out/full/$name/scene.json"
  done
}
timed "paper scenarios, both models, with animations" paper_runs

m113_runs() {  # the M113 (vehicles/m113.json) on the Table 2 roads and the pit at 30 km/h
  local name model
  for name in table2_sine005_30kmh table2_sine02_30kmh table2_sine05_30kmh pit_30kmh; do
    for model in reduced full; do
      "$exe" run "$src/scenarios/paper/$name.json" "${short[@]}" --set vehicle=../../vehicles/m113.json \
        --set model=$model --out "$out/m113/$model/$name" --animate "$out/m113/$model/$name/animation.html"
    done
  done
}
timed "M113, both models" m113_runs

if [ "$quick" = quick ]; then
  timed "validation study (quick)" "$exe" validate --scenarios "$src/scenarios/paper" --out "$out/validation" \
    --repeats 1 --set duration_s=1 --set amplitude_after_s=0.5
  sweep=$(mktemp -d)/fig5.json
  sed 's/"from": 0.02, "to": 0.6, "step": 0.01/"from": 0.1, "to": 0.3, "step": 0.1/; s/"duration_s": 10/"duration_s": 2/; s/"amplitude_after_s": 3/"amplitude_after_s": 1/' \
    "$src/scenarios/sweeps/fig5.json" | sed "s#\.\./\.\./vehicles#$src/vehicles#" >"$sweep"
else
  timed "validation study" "$exe" validate --scenarios "$src/scenarios/paper" --out "$out/validation"
  sweep="$src/scenarios/sweeps/fig5.json"
fi
timed "Fig 5 sweep (parallel)" "$exe" sweep "$sweep" --out "$out/fig5"
# NRMM-style ride limits (docs/RIDE.md §4) for both vehicles, and the M113 with compliant wheels.
mobility_limits=()
[ "$quick" = quick ] && mobility_limits=(--roughness-in 0.5,1 --obstacles-in 6 --top-speed-kmh 40 --window-m 200)
mobility_runs() {
  # One study of the four vehicles, their courses in one pool (each vehicle's
  # tables in mobility/<vehicle>/, all rows in mobility/mobility.csv). Exit 1:
  # some course failed. That is a result (its row says why, and the page
  # shows it), not a failure of the demo; any other status is.
  local rc=0
  "$exe" mobility "$src/vehicles/paper.json" "$src/vehicles/m113.json" "$src/vehicles/m113_fielded.json" \
    "$src/vehicles/m113a.json" \
    "${mobility_limits[@]}" --out "$out/mobility" || rc=$?
  [ "$rc" -eq 0 ] || [ "$rc" -eq 1 ] || return "$rc"
}
timed "mobility: 6 W and 2.5 g speeds, four vehicle files in one pool" mobility_runs
mv "$timings" "$out/timings.csv"
# The studio (make web), beside the results and linked from their page.
if [ -n "${STUDIO_PAGE:-}" ]; then
  mkdir -p "$out/studio"
  cp "$STUDIO_PAGE" "$out/studio/index.html"
fi
/usr/bin/python3 "$src/tools/plot_paper.py" "$out"
echo "results page: $out/index.html"
