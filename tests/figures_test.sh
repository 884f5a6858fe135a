#!/usr/bin/env bash
# The demo pipeline end to end on short runs: every figure as PNG and SVG,
# the results page with its tables, figures and animation links.
set -u
exe=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
bash "$src/tools/run-paper.sh" "$exe" "$tmp/results" quick >"$tmp/log" 2>&1 || { echo "FAIL run-paper.sh quick:"; tail -20 "$tmp/log"; exit 1; }
for fig in fig4 table2 fig5 fig6_7_pit_snapshots fig8 pit_contacts mobility; do
  for ext in png svg; do
    [ -s "$tmp/results/$fig.$ext" ] || { echo "FAIL missing $fig.$ext"; fail=1; }
  done
  grep -q "src=\"$fig.png\"" "$tmp/results/index.html" || { echo "FAIL index.html lacks $fig"; fail=1; }
done
head -c 200 "$tmp/results/fig5.svg" | grep -q '<svg\|<?xml' || { echo "FAIL fig5.svg is not SVG"; fail=1; }
for a in pit_10kmh pit_30kmh full/pit_30kmh table2_sine02_30kmh; do
  [ -s "$tmp/results/$a/animation.html" ] || { echo "FAIL no animation for $a"; fail=1; }
  grep -q "href=\"$a/animation.html\"" "$tmp/results/index.html" || { echo "FAIL index.html lacks the $a animation"; fail=1; }
done
for text in "Table 2" "paper traditional" "Convergence" "The M113" "Time per study" "Fig 5 sweep (parallel)" \
            "Ride-limited speed" "Obstacle speed" "M113: 6 W speed"; do
  grep -q "$text" "$tmp/results/index.html" || { echo "FAIL index.html lacks '$text'"; fail=1; }
done
[ "$(tail -n +2 "$tmp/results/fig5/sweep.csv" | grep -c ',ok,')" -eq 6 ] || { echo "FAIL quick sweep rows"; fail=1; }
# One study of the four vehicles: each one's tables, and every row in the long table the page draws from.
for v in paper m113 m113_fielded m113a; do
  [ "$(tail -n +2 "$tmp/results/mobility/$v/ride_limited_speed.csv" | wc -l)" -eq 2 ] || { echo "FAIL $v mobility rows"; fail=1; }
  [ "$(grep -c "^$v," "$tmp/results/mobility/mobility.csv")" -eq 3 ] || { echo "FAIL $v's rows in mobility.csv"; fail=1; }
done
grep -q "M113, compliant wheels: 2.5 g speed" "$tmp/results/index.html" || { echo "FAIL index.html lacks the third vehicle"; fail=1; }
exit $fail
