#!/usr/bin/env bash
# `trackride validate` whole, on short runs (the sanitizer build's check of the
# one command that no other test there runs to its end; the Release suite runs
# it inside figures_test.sh): every table written, three Table 2 rows of
# finite amplitudes, exit 0.
set -u
exe=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
"$exe" validate --scenarios "$src/scenarios/paper" --out "$tmp/v" --repeats 1 --set duration_s=1 \
  --set amplitude_after_s=0.5 >"$tmp/log" 2>&1 || { echo "FAIL validate: $(tail -3 "$tmp/log")"; exit 1; }
for f in table2.csv convergence.csv wheel_inertia.csv matched_speed.csv validation.md; do
  [ -s "$tmp/v/$f" ] || { echo "FAIL validate wrote no $f"; fail=1; }
done
awk -F, 'NR > 1 { for (i = 2; i <= 4; ++i) if ($i !~ /^[0-9.e+-]+$/ || $i + 0 <= 0) bad = 1; ++n }
         END { exit !(n == 3 && !bad) }' "$tmp/v/table2.csv" || { echo "FAIL table2.csv: $(cat "$tmp/v/table2.csv")"; fail=1; }
exit $fail
