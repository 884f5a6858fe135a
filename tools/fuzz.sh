#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (AddressSanitizer + UBSan) and runs
# each for SECONDS (default 60) from a seed corpus of the shipped files.
# A crash, a leak or a timeout is saved under build-fuzz/findings/<target>/ and
# fails the run: copy it into fuzz/regressions/<target>/ once fixed, where
# ctest replays it. Usage: tools/fuzz.sh [SECONDS] [BUILD_DIR] [SEED]
# SEED (default 1) makes a run repeatable, as CI needs; SEED=0 lets libFuzzer
# pick one (exploratory runs).
set -euo pipefail
seconds=${1:-60}; build=${2:-build-fuzz}; seed=${3:-1}
src=$(cd "$(dirname "$0")/.." && pwd)
CC=clang CXX=clang++ cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRACKRIDE_FUZZ=ON \
  -DBUILD_TESTING=OFF >/dev/null
cmake --build "$build" -j "${JOBS:-2}" --target fuzz_scenario fuzz_vehicle fuzz_overrides fuzz_profile_csv fuzz_run fuzz_sweep_table >/dev/null
declare -A seeds=(
  [fuzz_scenario]="$src/scenarios"
  [fuzz_vehicle]="$src/vehicles"
  [fuzz_overrides]="$src/fuzz/seeds/overrides"
  [fuzz_profile_csv]="$src/scenarios/examples"
  [fuzz_run]="$src/fuzz/seeds/run"
  [fuzz_sweep_table]="$src/fuzz/seeds/sweep_table"
)
status=0
for target in fuzz_scenario fuzz_vehicle fuzz_overrides fuzz_profile_csv fuzz_run fuzz_sweep_table; do
  corpus="$build/corpus/$target"; findings="$build/findings/$target"
  mkdir -p "$corpus" "$findings"
  find "${seeds[$target]}" -type f ! -name README -exec cp {} "$corpus/" \;
  if [ -d "$src/fuzz/regressions/$target" ]; then
    find "$src/fuzz/regressions/$target" -type f ! -name README -exec cp {} "$corpus/" \;
  fi
  echo "fuzz: $target for $seconds s"
  if ! "$build/$target" "$corpus" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -artifact_prefix="$findings/" -print_final_stats=1 >"$build/$target.log" 2>&1; then
    echo "fuzz: $target FOUND A PROBLEM (see $build/$target.log and $findings/)"
    tail -30 "$build/$target.log"
    status=1
  fi
  grep -E "stat::number_of_executed_units|cov:" "$build/$target.log" | tail -2 || true
done
exit $status
