#!/usr/bin/env bash
# Regenerate the SYNTHETIC demo campaign (the same commands as in recordings/demo/README.md).
# Run from the repository root: recordings/demo/generate.sh   (needs a release build)
set -euo pipefail
cd "$(dirname "$0")/../.."
B="cargo run --release --quiet --"
$B fixture --force --out recordings/demo/demo-run1.mcap --seed 1003 \
  --profile '0-15:100>117,15-140:117' --noise 0.02 --out-of-band --gps-noise-kmh 0.15
$B fixture --force --out recordings/demo/demo-run2.mcap --seed 2003 \
  --profile '0-15:120>137,15-140:137' --noise 0.02 --out-of-band --gps-noise-kmh 0.15
