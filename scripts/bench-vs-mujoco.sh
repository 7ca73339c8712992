#!/usr/bin/env bash
# The throughput ratios of issue 16: CPU of the 60 s whiteboard run (release binary; the
# whole `rtlplan run` process, the closed loop alone as one more run of a sweep, and the run
# with its trace written) over MuJoCo's physics step alone on the same URDF (60 000 Euler
# steps of 1 ms, stepped in C), all on one core, in one run. See bench-vs-mujoco.py.
#   scripts/bench-vs-mujoco.sh [runs (default 5)] [core (default 1)]
# Needs: cargo, python3 with venv; installs the `mujoco` PyPI package into
# target/mujoco-venv (benchmark only, never a dependency of rtlplan).
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-5}"
core="${2:-1}"
target="${CARGO_TARGET_DIR:-target}"
venv="$target/mujoco-venv"
if [[ ! -x "$venv/bin/python" ]] || ! "$venv/bin/python" -c 'import mujoco' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "mujoco>=3,<4"
fi
cargo build --release --locked --bin rtlplan
exec taskset -c "$core" "$venv/bin/python" scripts/bench-vs-mujoco.py "$target/release/rtlplan" "$runs"
