#!/usr/bin/env bash
# Schema-driven fuzzing of the REST API from its own OpenAPI document (schemathesis, PyPI),
# bounded in time: fails if any request gets a 5xx (or a response off its documented schema
# for status codes and content types). Starts the server on a free loopback port, fuzzes, stops it.
#   scripts/fuzz-api.sh [max_seconds (default 120)] [max_examples per operation (default 25)]
# Needs: cargo, python3 (a venv with schemathesis is created under target/fuzz-venv).
set -euo pipefail
cd "$(dirname "$0")/.."
max_s="${1:-120}"
examples="${2:-25}"
target="${CARGO_TARGET_DIR:-target}"

venv="$target/fuzz-venv"
if [[ ! -x "$venv/bin/schemathesis" ]]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "schemathesis>=4,<5"
fi

cargo build --locked --bin rtlplan
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
data=$(mktemp -d)
"$target/debug/rtlplan" serve --bind "127.0.0.1:$port" --data-dir "$data" --max-run-duration-s 5 --max-sweep-runs 4 >"$data/server.log" 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; rm -rf "$data"' EXIT
for _ in $(seq 1 300); do
    curl -sf "http://127.0.0.1:$port/api/health" >/dev/null 2>&1 && break
    sleep 0.1
done

echo "== schemathesis against http://127.0.0.1:$port (≤ ${max_s} s, ${examples} examples per operation)"
"$venv/bin/schemathesis" run "http://127.0.0.1:$port/api/openapi.json" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance \
    --max-examples "$examples" --max-time "$max_s" --request-timeout 20 \
    --suppress-health-check all
