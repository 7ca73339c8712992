#!/usr/bin/env bash
# Reads the MCAP recording of a real run back with the official Python `mcap` library (PyPI)
# and checks it against the run's CSV (tests/foxglove/read_mcap.py: channels, schemas, counts
# against the rates, monotonic timestamps, payloads valid against their JSON Schemas, joint
# positions and the TCP equal to the CSV's). Runs `rtlplan run whiteboard --events
# whiteboard_fig6 --duration 12 --out DIR` (a stain, its wiping and a reach).
#   scripts/mcap-check.sh
# Needs: cargo, python3 with venv (a venv with mcap + jsonschema is created under
# target/mcap-venv). Without python3 it skips with a message, except under CI=true, where
# it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"

if ! command -v python3 >/dev/null 2>&1 || ! python3 -m venv --help >/dev/null 2>&1; then
    if [[ "${CI:-}" == "true" ]]; then
        echo "mcap-check: python3 with venv is required under CI" >&2
        exit 1
    fi
    echo "mcap-check: SKIPPED (no python3 with venv; the MCAP files were not read back)"
    exit 0
fi

venv="$target/mcap-venv"
if [[ ! -x "$venv/bin/python" ]] || ! "$venv/bin/python" -c 'import mcap, jsonschema' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "mcap>=1.2,<2" "jsonschema>=4.18,<5"
fi

cargo build --locked --bin rtlplan
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Exit code 1 = a verdict other than satisfied: the files are written either way.
"$target/debug/rtlplan" run whiteboard --events whiteboard_fig6 --duration 12 --out "$out" >"$out/summary.line" || [[ $? -eq 1 ]]
"$venv/bin/python" tests/foxglove/read_mcap.py "$out"
