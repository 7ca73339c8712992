#!/usr/bin/env bash
# Regenerates the shipped demonstrations (seeded, reproducible) and re-learns their models.
# Run from the repository root: bash specs/motions/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
for p in wipe_left wipe_right wipe_legs wipe_hands wipe_back stir; do
  cargo run --release --quiet -- learn "specs/motions/$p.csv" --generate "$p" --seed 1 --demos-count 3 --out "specs/motions/$p.json"
done
