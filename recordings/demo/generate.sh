#!/usr/bin/env bash
# Regenerate the SYNTHETIC demo campaign (the same commands as in recordings/demo/README.md).
# Run from the repository root: recordings/demo/generate.sh   (needs a release build)
set -euo pipefail
cd "$(dirname "$0")/../.."
B="cargo run --release --quiet --"
# The accelerations at 512 Hz (the paper's DAQ ran at 2048 Hz): the band's top at 117 km/h is
# 10.8 Hz, so 512 Hz loses nothing of it and keeps six runs under 12 MB.
rate="$(mktemp)"
trap 'rm -f "$rate"' EXIT
printf '[simulation]\noutput_rate_hz = 512.0\n' > "$rate"
rm -f recordings/demo/demo-run*.mcap recordings/demo/demo-run*.truth.json
for k in 1 2 3 4 5 6; do
  $B fixture --config "$rate" --force --out "recordings/demo/demo-run$k.mcap" --seed "${k}003" \
    --profile '0-15:100>117,15-415:117' --noise 0.02 --out-of-band --gps-noise-kmh 0.15 \
    --resolution 0.005
done
