#!/usr/bin/env bash
# The animation viewer opens offline in headless Chromium, draws the vehicle
# (the screenshot is not blank) and plays (the frame index advances).
set -u
exe=$1; src=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
command -v chromium >/dev/null || { echo "FAIL chromium not installed (tools/install-deps.sh installs it)"; exit 1; }
"$exe" run "$src/scenarios/paper/pit_30kmh.json" --out "$tmp/run" --animate "$tmp/pit.html" >/dev/null || exit 1
grep -qE 'src="http|href="http' "$tmp/pit.html" && { echo "FAIL the page loads something from the network"; exit 1; }
chrome="chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir=$tmp/profile"
$chrome --window-size=1250,750 --virtual-time-budget=1000 --screenshot="$tmp/shot.png" "file://$tmp/pit.html" >/dev/null 2>&1
[ -s "$tmp/shot.png" ] || { echo "FAIL no screenshot"; exit 1; }
/usr/bin/python3 - "$tmp/shot.png" <<'PY' || exit 1
import sys
import matplotlib.image as mpimg
import numpy as np
img = mpimg.imread(sys.argv[1])[:, :, :3]
colours = len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0))
inked = float(np.mean(np.abs(img - img[0, 0]).sum(axis=2) > 0.1))
# Road, hull, wheels in three contact colours, band and arrows: many colours,
# and a good part of the canvas drawn on.
if colours < 50 or inked < 0.15:
    sys.exit(f"FAIL screenshot looks blank: {colours} colours, {inked:.1%} inked")
PY
frame() { $chrome --virtual-time-budget="$1" --dump-dom "file://$tmp/pit.html" 2>/dev/null | grep -o 'data-frame="[0-9]*"' | grep -o '[0-9]*'; }
f1=$(frame 500); f2=$(frame 2500)
[ -n "$f1" ] && [ -n "$f2" ] && [ "$f2" -gt "$f1" ] || { echo "FAIL frames do not advance: '$f1' then '$f2'"; exit 1; }
echo "viewer: frame $f1 after 0.5 s, $f2 after 2.5 s"
