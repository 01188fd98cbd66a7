#!/usr/bin/env bash
# The viewer's end-to-end test in headless Chromium (tests/browser/viewer.test.mjs).
# Needs Debian's chromium and Node.js with npm, and a built rlc (scripts/build.sh release).
#   RLC_BINARY          the rlc binary (default build/release/server/rlc)
#   RLC_SCREENSHOT_DIR  where the screenshots go (default artifacts/screenshots)
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in node npm; do
  command -v "$tool" >/dev/null 2>&1 || { echo "test-browser: $tool is missing (apt-get install nodejs npm)" >&2; exit 2; }
done
[ -x "${RLC_CHROMIUM:-/usr/bin/chromium}" ] || { echo "test-browser: ${RLC_CHROMIUM:-/usr/bin/chromium} is missing (apt-get install chromium)" >&2; exit 2; }
binary="${RLC_BINARY:-build/release/server/rlc}"
[ -x "$binary" ] || { echo "test-browser: $binary is missing; build it first (scripts/build.sh release)" >&2; exit 2; }
if [ ! -d tests/browser/node_modules/playwright-core ]; then
  # playwright-core only: it drives the system's Chromium and downloads no browser.
  (cd tests/browser && npm ci --no-audit --no-fund)
fi
exec node --test --test-reporter=spec tests/browser/viewer.test.mjs
