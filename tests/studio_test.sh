#!/usr/bin/env bash
# The studio's two browser tests (tests/studio_test.mjs) in Debian's headless
# chromium, through puppeteer-core from npm, installed once into
# build-web/npm at the pinned version (24.x: the last line that runs on
# Node 20). Usage: studio_test.sh PAGE CLI SOURCE_DIR [SCREENSHOT]
set -euo pipefail
page=$1; cli=$2; src=$3; shot=${4:-}
command -v chromium >/dev/null || { echo "FAIL chromium not installed (tools/install-deps.sh installs it)"; exit 1; }
modules=$(dirname "$page")/../npm
if [ ! -d "$modules/node_modules/puppeteer-core" ]; then
  mkdir -p "$modules"
  npm install --prefix "$modules" --no-audit --no-fund --no-save --loglevel=error puppeteer-core@24.43.1 >/dev/null
fi
STUDIO_NODE_MODULES=$(cd "$modules/node_modules" && pwd) node "$src/tests/studio_test.mjs" "$page" "$cli" "$src" $shot
