#!/usr/bin/env bash
# The one test command (README). Runs, in order, and stops at the first failure:
#   1. formatting and lints (cargo fmt --check, clippy -D warnings on every target,
#      hadolint on the Dockerfile);
#   2. the browser tests (builds web/ and the server, drives Debian's chromium);
#   3. schema-driven fuzzing of the REST API (schemathesis, time-bounded);
#   4. a run's MCAP recording read back with the official Python `mcap` library;
#   5. every Rust test: unit, property, differential, closed-loop, server and
#      scenario acceptance tests (last, so its summary closes the log).
# Needs what .ci/run installs: chromium, python3-venv, node + npm.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
stage() { echo; echo "== [$(( $(date +%s) - start )) s] $*"; }

stage "cargo fmt --check"
cargo fmt --all -- --check

stage "cargo clippy -D warnings"
cargo clippy --workspace --all-targets --locked -- -D warnings

stage "Dockerfile lint (hadolint)"
bash scripts/lint-docker.sh

stage "browser tests"
bash scripts/web-test.sh

stage "REST API fuzzing"
bash scripts/fuzz-api.sh "${RTLPLAN_FUZZ_SECONDS:-60}"

stage "MCAP recording read back (Python mcap)"
bash scripts/mcap-check.sh

stage "cargo test"
cargo test --workspace --locked

stage "all stages passed"
