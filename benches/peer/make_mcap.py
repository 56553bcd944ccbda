#!/usr/bin/env python3
"""Write a synthetic measurement campaign as MCAP in bogieval's default layout.

An independent writer (the Python `mcap` package) for the benchmark and for cross-checks:
  /accel/axle1, /accel/axle2, /accel/frame1, /accel/frame2
      schema `bogie.AccelBlock` (jsonschema), JSON messages
      {"t0_ns": <int>, "rate_hz": 2048.0, "values": [m/s^2, ...]}, log_time = t0_ns
  /gps/speed
      schema `bogie.Speed` (jsonschema), JSON {"speed_kmh": x} at 1 Hz, log_time = fix time
Chunks are zstd (or lz4, or none) compressed, with the summary and chunk index.

The speed profile is a train run: constant-speed stretches joined by ramps at a fixed
acceleration, with stops, small GPS noise, one GPS dropout (a gap longer than 3 s) and one
impossible speed spike every ten minutes, so that the segmentation has real work to do.
The accelerations are coloured random vibration whose level grows with speed, plus a small
sensor bias. Everything is drawn from one seeded generator: same seed, same file.
"""

import argparse
import json
import sys

import numpy as np
from mcap.writer import CompressionType, Writer
from scipy import signal

CHANNELS = ("axle1", "axle2", "frame1", "frame2")

ACCEL_SCHEMA = {
    "title": "bogie.AccelBlock",
    "type": "object",
    "properties": {
        "t0_ns": {"type": "integer", "description": "time of the first sample, ns"},
        "rate_hz": {"type": "number", "description": "sample rate, Hz"},
        "values": {"type": "array", "items": {"type": "number"}, "description": "m/s^2"},
    },
    "required": ["t0_ns", "rate_hz", "values"],
}
SPEED_SCHEMA = {
    "title": "bogie.Speed",
    "type": "object",
    "properties": {"speed_kmh": {"type": "number"}},
    "required": ["speed_kmh"],
}

# Cruising speeds the run visits (km/h), cycled; 0 is a station stop.
CRUISE_KMH = (0.0, 60.0, 117.0, 137.0, 117.0, 80.0, 0.0, 40.0, 100.0, 137.0, 120.0, 60.0)
RAMP_MPS2 = 0.4


def speed_profile(duration_s, rng):
    """Speed (km/h) at 1 s steps over `duration_s`: holds at CRUISE_KMH joined by ramps."""
    n = int(np.ceil(duration_s)) + 1
    v = np.empty(n)
    i, k, current = 0, 0, CRUISE_KMH[0]
    ramp_kmh_per_s = RAMP_MPS2 * 3.6
    while i < n:
        target = CRUISE_KMH[k % len(CRUISE_KMH)]
        steps = int(np.ceil(abs(target - current) / ramp_kmh_per_s))
        ramp = np.linspace(current, target, steps + 1)[1:] if steps else np.empty(0)
        hold = np.full(int(rng.integers(30, 60)) if target == 0 else int(rng.integers(80, 260)), target)
        seg = np.concatenate([ramp, hold])[: n - i]
        v[i : i + len(seg)] = seg
        i += len(seg)
        current, k = target, k + 1
    return v


def vibration(n, fs, speed_at_sample, rng, channel_index):
    """Coloured random acceleration (m/s^2), level proportional to speed plus a floor."""
    white = rng.standard_normal(n)
    # Axle-boxes are broadband and strong; the frame is softer and low-frequency.
    if channel_index < 2:
        sos = signal.butter(2, [0.2, 200.0], "bandpass", output="sos", fs=fs)
        gain = 6.0
    else:
        sos = signal.butter(2, [0.2, 20.0], "bandpass", output="sos", fs=fs)
        gain = 2.0
    coloured = signal.sosfilt(sos, white)
    level = 0.05 + gain * speed_at_sample / 100.0
    bias = 0.01 * (channel_index + 1)
    return bias + level * coloured


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="output .mcap path")
    p.add_argument("--duration-s", type=float, default=600.0, help="recording length, s (default 600)")
    p.add_argument("--rate-hz", type=float, default=2048.0, help="acceleration sample rate, Hz")
    p.add_argument("--block", type=int, default=2048, help="samples per acceleration message")
    p.add_argument("--seed", type=int, default=1, help="random seed")
    p.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd")
    p.add_argument("--chunk-size", type=int, default=1024 * 1024, help="uncompressed chunk size, bytes")
    p.add_argument("--start-ns", type=int, default=1_700_000_000_000_000_000, help="time of the first sample, ns")
    args = p.parse_args(argv)
    if args.duration_s <= 0 or args.rate_hz <= 0 or args.block <= 0:
        p.error("--duration-s, --rate-hz and --block must be positive")

    rng = np.random.default_rng(args.seed)
    fs = args.rate_hz
    n = int(round(args.duration_s * fs))
    gps_t = np.arange(0.0, args.duration_s + 1e-9, 1.0)
    gps_v = speed_profile(args.duration_s, rng)[: len(gps_t)]
    speed_at_sample = np.interp(np.arange(n) / fs, gps_t, gps_v)
    data = [np.round(vibration(n, fs, speed_at_sample, rng, c), 4) for c in range(len(CHANNELS))]

    gps_meas = np.maximum(gps_v + rng.normal(0.0, 0.1, len(gps_v)), 0.0)
    keep = np.ones(len(gps_t), dtype=bool)
    for start in range(300, len(gps_t), 600):
        keep[start : start + 6] = False  # a 7 s gap between fixes: breaks the speed track
        if start + 100 < len(gps_t):
            gps_meas[start + 100] += 30.0  # an impossible jump, to be dropped

    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[args.compression]
    with open(args.out, "wb") as f:
        w = Writer(f, chunk_size=args.chunk_size, compression=comp)
        w.start(profile="", library="bogieval-bench make_mcap.py")
        accel_schema = w.register_schema("bogie.AccelBlock", "jsonschema", json.dumps(ACCEL_SCHEMA).encode())
        speed_schema = w.register_schema("bogie.Speed", "jsonschema", json.dumps(SPEED_SCHEMA).encode())
        chans = [w.register_channel(f"/accel/{c}", "json", accel_schema) for c in CHANNELS]
        gps_chan = w.register_channel("/gps/speed", "json", speed_schema)
        gps_ns = [args.start_ns + int(round(t * 1e9)) for t in gps_t]
        g = 0
        for b0 in range(0, n, args.block):
            t0_ns = args.start_ns + int(round(b0 * 1e9 / fs))
            # GPS fixes up to this block's start go first, so the file is in log-time order.
            while g < len(gps_t) and gps_ns[g] <= t0_ns:
                if keep[g]:
                    msg = json.dumps({"speed_kmh": round(float(gps_meas[g]), 2)}).encode()
                    w.add_message(gps_chan, gps_ns[g], msg, gps_ns[g])
                g += 1
            for ch, x in zip(chans, data):
                msg = json.dumps({"t0_ns": t0_ns, "rate_hz": fs, "values": x[b0 : b0 + args.block].tolist()}).encode()
                w.add_message(ch, t0_ns, msg, t0_ns)
        while g < len(gps_t):
            if keep[g]:
                msg = json.dumps({"speed_kmh": round(float(gps_meas[g]), 2)}).encode()
                w.add_message(gps_chan, gps_ns[g], msg, gps_ns[g])
            g += 1
        w.finish()
    print(f"wrote {args.out}: {args.duration_s:.0f} s, {n} samples x {len(CHANNELS)} channels at {fs:g} Hz, "
          f"{int(keep.sum())} GPS fixes, {args.compression}", file=sys.stderr)


if __name__ == "__main__":
    main()
