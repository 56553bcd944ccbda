#!/usr/bin/env python3
"""Write the test files of tests/ingest_wild.rs: one synthetic recording in the shapes of files
"from the wild" (issue 23), each with the map that reads it (`<name>.toml`).

Regenerate from the repository root, after `cargo build --release`:

    python3 tests/data/wild/generate.py [path/to/bogieval]

The source is one fixture, made here by `bogieval fixture` into a temporary folder: seed 23,
60 s at 117 km/h on QN2 track, written at 500 Hz (`simulation.output_rate_hz = 500`, internal
rate 16000 Hz) as a plain CSV (`time_s`, four accelerations at 1e-3 m/s^2 resolution, the
1 Hz GPS speed). Its truth file is kept as `source.truth.json`: the tests compare the mean
band-passed RMS each shape gives with the truth's. The shapes, written with Python's own
formatting (not bogieval's writer):

- `logger_xyz.txt`, an accelerometer logger's text: whitespace-separated (single spaces,
  padded columns and a tab), a header `x y z w v_kmh` with no time column (read with
  `--rate 500`), the four accelerations and the speed, `NaN` on the rows without a GPS fix.
- `phone_headerless.txt`, a phone logger's text: no header at all, six whitespace-separated
  columns `ax ay az aw v dt_ms` (named `1` ... `6` by position), the last the time step in ms.
- `car_export.csv`, a track-recording car's "Running Dynamics" export: a quoted preamble line
  `"Running Date","24/10/2022 1:35:38 PM"`, quoted Finnish headers with units in brackets,
  `,`-separated quoted cells, one row every 0.25 m of distance (not of time): the location in
  `km+m` (`130+0663.25`), latitude and longitude with `° N` / `° E`, the speed in km/h on
  every row, the right and left axle-box of axle 1 (C1: the fixture's axle 1 plus and minus
  a tenth of its axle 2, so their mean is axle 1), the bogie (C2: the fixture's frame 1),
  the car body (C3: a fifth of frame 2, `NaN` over 50 m where the channel was off), and the
  right and left axle-box of axle 2 (C4, the same way) and the bogie over axle 2 (C5: frame
  2), so that its test compares all four channels (a subset is `two_channel.csv`'s case). The fixture's signals are anti-aliased before they are sampled at 0.25 m (7.69 ms at
  117 km/h, 130 Hz): a Blackman-windowed sinc low-pass at 45 Hz, 129 taps at 500 Hz,
  evaluated at each row's time. Its map (`car_export.toml`) reads it by distance, each axle
  as the mean of its right and left axle-box.
- `two_channel.csv`, a campaign that instrumented one axle-box and the frame above it: the
  plain CSV layout with only `time_s, axle1, frame1, speed_kmh` (the fixture's axle 1, frame 1
  and speed cells as written). Its map (`two_channel.toml`) says `not_recorded = ["axle2",
  "frame2"]`; the tests also read it under a custom map that leaves the two out.
"""
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
SEED = 23
PROFILE = "0-60:117"
RATE = 500


def make_fixture(binary, tmp):
    """The fixture as a plain CSV in `tmp`: (header, rows of cells as written)."""
    cfg = os.path.join(tmp, "c500.toml")
    with open(cfg, "w") as f:
        f.write("[simulation]\noutput_rate_hz = 500.0\ninternal_rate_hz = 16000.0\n")
    out = os.path.join(tmp, "source.csv")
    subprocess.run(
        [binary, "fixture", "--config", cfg, "--out", out, "--seed", str(SEED),
         "--profile", PROFILE, "--force"],
        check=True, stdout=subprocess.DEVNULL)
    shutil.copyfile(os.path.join(tmp, "source.truth.json"),
                    os.path.join(HERE, "source.truth.json"))
    with open(out) as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    assert header == ["time_s", "axle1", "axle2", "frame1", "frame2", "speed_kmh"], header
    return [l.split(",") for l in lines[1:]]


def write(name, text):
    with open(os.path.join(HERE, name), "w", newline="\n") as f:
        f.write(text)


def logger_xyz(rows):
    out = ["x y z w v_kmh"]
    for i, r in enumerate(rows):
        v = r[5] if r[5] else "NaN"
        cells = r[1:5] + [v]
        if i % 3 == 1:
            out.append("  ".join(f"{c:>7}" for c in cells))
        elif i % 3 == 2:
            out.append(" ".join(cells[:2]) + "\t" + " ".join(cells[2:]))
        else:
            out.append(" ".join(cells))
    write("logger_xyz.txt", "\n".join(out) + "\n")
    write("logger_xyz.toml", """# logger_xyz.txt: whitespace text, header `x y z w v_kmh`, no time column.
# Read with `--rate 500` (or `rate_hz = 500.0` here).
[channels.axle1]
source = "x"
[channels.axle2]
source = "y"
[channels.frame1]
source = "z"
[channels.frame2]
source = "w"
[channels.speed]
source = "v_kmh"
""")


def phone_headerless(rows):
    out = []
    dt_ms = 1000 / RATE
    for r in rows:
        v = r[5] if r[5] else "NaN"
        out.append(" ".join(r[1:5] + [v, f"{dt_ms:g}"]))
    write("phone_headerless.txt", "\n".join(out) + "\n")
    write("phone_headerless.toml", """# phone_headerless.txt: no header, columns by position: 1-4 accelerations, 5 the speed in
# km/h (NaN without a fix), 6 the time step in ms.
[channels]
time_step_column = "6"
time_step_unit = "ms"
[channels.axle1]
source = "1"
[channels.axle2]
source = "2"
[channels.frame1]
source = "3"
[channels.frame2]
source = "4"
[channels.speed]
source = "5"
""")


def car_export(rows):
    v_kmh = 117.0
    v = v_kmh / 3.6
    dx = 0.25
    x0 = 130_663.25
    t_end = (len(rows) - 1) / RATE
    n = int(t_end * v / dx)
    cols = [[float(r[k]) for r in rows] for k in range(1, 5)]
    fc, half = 45.0, 64
    win = [0.42 + 0.5 * math.cos(math.pi * j / (half + 1)) + 0.08 * math.cos(2 * math.pi * j / (half + 1))
           for j in range(-half, half + 1)]

    def sample(col, t):
        # Band-limited value of `col` at time t (s): the windowed sinc around the nearest sample.
        c = t * RATE
        i0 = int(round(c))
        acc = 0.0
        for j in range(-half, half + 1):
            i = i0 + j
            if 0 <= i < len(col):
                u = (c - i) / RATE
                x = 2 * fc * u
                sinc = 1.0 if x == 0 else math.sin(math.pi * x) / (math.pi * x)
                acc += col[i] * 2 * fc / RATE * sinc * win[j + half]
        return acc

    def q(c):
        return '"' + c + '"'

    out = [
        '"Running Date","24/10/2022 1:35:38 PM"',
        ",".join(q(h) for h in ["Sijainti [km+m]", "Leveysaste", "Pituusaste", "Nopeus [km/h]",
                                "C1 oikea [m/s^2]", "C1 vasen [m/s^2]", "C2 teli [m/s^2]",
                                "C3 kori [m/s^2]", "C4 oikea [m/s^2]", "C4 vasen [m/s^2]",
                                "C5 teli [m/s^2]"]),
    ]
    off_from, off_to = int(600 / dx), int(650 / dx)
    for k in range(n):
        t = k * dx / v
        a1, a2, f1, f2 = (sample(c, t) for c in cols)
        x = x0 + k * dx
        km = int(x // 1000)
        loc = f"{km}+{x - km * 1000:07.2f}"
        lat = f"{61.497810 + k * dx * 8.9e-6:.6f}\u00b0 N"
        lon = f"{23.760950 + k * dx * 1.8e-6:.6f}\u00b0 E"
        body = "NaN" if off_from <= k < off_to else f"{0.2 * f2:.4f}"
        cells = [loc, lat, lon, f"{v_kmh:.1f}", f"{a1 + 0.1 * a2:.4f}", f"{a1 - 0.1 * a2:.4f}",
                 f"{f1:.4f}", body, f"{a2 + 0.1 * a1:.4f}", f"{a2 - 0.1 * a1:.4f}", f"{f2:.4f}"]
        out.append(",".join(q(c) for c in cells))
    with open(os.path.join(HERE, "car_export.csv"), "w", newline="\r\n", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")
    write("car_export.toml", """# car_export.csv: a track-recording car's export, one row every 0.25 m; the time from the
# distance and each row's speed; each axle the mean of its right and left axle-box.
[channels]
distance_column = "Sijainti"
[channels.axle1]
source = ["C1 oikea [m/s^2]", "C1 vasen [m/s^2]"]
[channels.axle2]
source = ["C4 oikea [m/s^2]", "C4 vasen [m/s^2]"]
[channels.frame1]
source = "C2 teli [m/s^2]"
[channels.frame2]
source = "C5 teli [m/s^2]"
[channels.speed]
source = "Nopeus [km/h]"
""")


def two_channel(rows):
    out = ["time_s,axle1,frame1,speed_kmh"]
    for r in rows:
        out.append(",".join([r[0], r[1], r[3], r[5]]))
    write("two_channel.csv", "\n".join(out) + "\n")
    write("two_channel.toml", """# two_channel.csv: one axle-box and the frame above it, the plain CSV layout; the other two
# channels are not recorded (not judged; the reports name them).
[channels]
not_recorded = ["axle2", "frame2"]
""")


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target/release/bogieval")
    with tempfile.TemporaryDirectory() as tmp:
        rows = make_fixture(binary, tmp)
    logger_xyz(rows)
    phone_headerless(rows)
    car_export(rows)
    two_channel(rows)


if __name__ == "__main__":
    main()
