#!/usr/bin/env bash
# Browser tests of the dashboard: builds the web app, builds the server binary (debug), runs
# the Playwright (playwright-core + Debian chromium) tests against the real server.
# Prints `N passed, N failed` last; exits non-zero on failure. Screenshots: web/test-results/.
# Needs: node >= 20.19 with npm, /usr/bin/chromium (apt: chromium), the shared data dir.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x "${CHROMIUM:-/usr/bin/chromium}" ]; then
  echo "web-test: ${CHROMIUM:-/usr/bin/chromium} not found (apt-get install -y chromium)"
  echo "0 passed, 1 failed"
  exit 1
fi

echo "== web: npm ci (when needed) and vite build"
( cd web && { [ -f node_modules/.package-lock.json ] || npm ci --no-audit --no-fund; } && npm run build --silent )

echo "== cargo build --bin rtlplan (debug)"
# server/api/build.rs finds web/dist fresh and leaves it alone.
cargo build --bin rtlplan --locked

echo "== browser tests"
export RTLPLAN_BIN="${CARGO_TARGET_DIR:-target}/debug/rtlplan"
node web/tests/run.mjs "$@"
