#!/usr/bin/env bash
# Simulation runs in the shape of an MBS tool's CSV export, made by this project's own model
# (`bogieval fixture`: the 6-DOF bogie on ORE B176 track at the UIC 518 level), renamed and
# converted as such an export would be: a `Time [s]` column, `$Y_...` signal names with their
# unit in brackets, accelerations in g with 5 significant digits, a speed column on every row
# (or none), at RATE_HZ (default 256 Hz; the band at 117 km/h ends at 10.8 Hz). runs.toml
# beside them is the [simulated] map that reads them.
#
# usage: generate.sh OUT_DIR RUNS DURATION_S SPEED_KMH [SCALE [SEED0 [speed|nospeed]]]
#   SCALE multiplies every acceleration (0.7: a model 30 % low); run i has route seed SEED0 + i.
#   BOGIEVAL names the binary (default: bogieval on the PATH).
#
# The two committed runs (tests/data/external/committed/) were written with
#   RATE_HZ=128 tests/data/external/generate.sh tests/data/external/committed 2 40 117 1 500 nospeed
# the tests write the ten 200 s runs at run time (tests/external_runs.rs).
set -euo pipefail
out=$1 runs=$2 dur=$3 speed=$4 scale=${5:-1} seed0=${6:-100} with_speed=${7:-speed}
bin=${BOGIEVAL:-bogieval}
rate=${RATE_HZ:-256}
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '[simulation]\noutput_rate_hz = %s\ninternal_rate_hz = %s\n' "$rate.0" "$((rate * 8)).0" \
    > "$tmp/gen.toml"
for i in $(seq 1 "$runs"); do
    "$bin" fixture --config "$tmp/gen.toml" --out "$tmp/run.csv" --profile "0-$dur:$speed" \
        --quality QN2 --seed $((seed0 + i)) --force > /dev/null
    # time_s,axle1,axle2,frame1,frame2,speed_kmh (m/s^2; speed on the GPS rows only)
    awk -F, -v scale="$scale" -v speed="$speed" -v with_speed="$with_speed" '
        NR == 1 {
            h = "Time [s],$Y_AB1_ACC_Z [g],$Y_AB2_ACC_Z [g],$Y_FR1_ACC_Z [g],$Y_FR2_ACC_Z [g]"
            if (with_speed == "speed") h = h ",$Y_VEHICLE_SPEED [km/h]"
            print h
            next
        }
        {
            line = sprintf("%.8g", $1)
            for (c = 2; c <= 5; c++) line = line sprintf(",%.5g", scale * $c / 9.80665)
            if (with_speed == "speed") line = line "," speed
            print line
        }' "$tmp/run.csv" > "$out/run_$(printf '%02d' "$i").csv"
done
cat > "$out/runs.toml" <<TOML
# The [simulated] map of the runs generate.sh writes.
[simulated]
speed_kmh = $speed
[simulated.channels]
time_column = "Time [s]"
[simulated.channels.axle1]
source = "\$Y_AB1_ACC_Z [g]"
[simulated.channels.axle2]
source = "\$Y_AB2_ACC_Z [g]"
[simulated.channels.frame1]
source = "\$Y_FR1_ACC_Z [g]"
[simulated.channels.frame2]
source = "\$Y_FR2_ACC_Z [g]"
TOML
if [ "$with_speed" = speed ]; then
    printf '[simulated.channels.speed]\nsource = "$Y_VEHICLE_SPEED [km/h]"\n' >> "$out/runs.toml"
fi
