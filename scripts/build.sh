#!/usr/bin/env bash
# Release build of the one binary, used by the Dockerfile (and usable by CI / by hand):
#   scripts/build.sh web     front end only (web/ → web/dist), needs Node ≥ 20.19 + npm
#   scripts/build.sh server  the rtlplan binary (embeds web/dist if present), needs cargo
#   scripts/build.sh         both
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-all}"

if [[ "$what" == web || "$what" == all ]]; then
    echo "== web: npm ci && npm run build"
    (cd web && npm ci --no-audit --no-fund && npm run build)
fi

if [[ "$what" == server || "$what" == all ]]; then
    echo "== server: cargo build --release --locked --bin rtlplan"
    cargo build --release --locked --bin rtlplan
fi
