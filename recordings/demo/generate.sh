#!/usr/bin/env bash
# Regenerate the SYNTHETIC demo campaign (the same commands as in recordings/demo/README.md).
# Run from the repository root: recordings/demo/generate.sh   (needs a release build)
set -euo pipefail
cd "$(dirname "$0")/../.."
B="cargo run --release --quiet --"
rm -f recordings/demo/demo-run*.mcap recordings/demo/demo-run*.truth.json
for k in 1 2 3; do
  $B fixture --force --out "recordings/demo/demo-run$k.mcap" --seed "${k}003" \
    --profile '0-15:100>117,15-215:117' --noise 0.02 --out-of-band --gps-noise-kmh 0.15 \
    --resolution 0.005
done
