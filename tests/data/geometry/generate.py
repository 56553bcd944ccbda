#!/usr/bin/env python3
"""Regenerate the track geometry files of tests/data/geometry/ in recording-car shapes from one
fixture's track (`bogieval fixture --track-out`). Python 3 standard library only.

From the repo root:

    cargo build --release
    python3 tests/data/geometry/generate.py

1. `bogieval fixture --out <tmp>/g.mcap --seed 11 --profile 0-45:117 --track-out
   tests/data/geometry/track.csv --force`: 45 s at 117 km/h (two 20 s sequences) and the exact
   track under it, `chainage_m,level_mm` every 0.25 m. `tests/geometry_shapes.rs` makes the same
   fixture again (the same seed gives the same bytes) and checks that its track equals the
   committed track.csv.
2. From track.csv, the same track in the layouts recording cars export, each with the
   `[geometry]` map that reads it (FILE.toml):
   - `car_gbk_desc.csv`: GBK, `里程` (km) + `Meters` (m within the km), the left and right rail
     `左高程(mm)` / `右高程(mm)` (level + w and level - w, w a deterministic wiggle, so their mean
     is the level), a flag column `标志`, rows in descending chainage.
   - `car_gbk_reversed.csv`: as car_gbk_desc.csv on the reversed chainage axis c' = 10000 - c
     (the train ran towards lower kilometres: read with `--chainage-start 10000
     --chainage-direction decreasing`), rows in ascending c'.
   - `de_windows1252.csv`: Windows-1252, `;` with decimal commas, `Km;Meter;Höhe links
     [mm];Höhe rechts [mm];Ereignis`, ascending rows.
   - `utf16_m.csv`: UTF-16 LE with a byte-order mark, tab-separated, `Position (m)`, `Level (m)`
     in metres, and an `Event` column.
"""

import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
BIN = os.path.join(ROOT, "target", "release", "bogieval")
REVERSE_C = 10000.0


def track():
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [BIN, "fixture", "--out", os.path.join(tmp, "g.mcap"), "--seed", "11",
             "--profile", "0-45:117", "--track-out", os.path.join(HERE, "track.csv"), "--force"],
            check=True, stdout=subprocess.DEVNULL)
    rows = []
    with open(os.path.join(HERE, "track.csv"), encoding="utf-8") as f:
        for line in f:
            if line.startswith("#") or line.startswith("chainage_m"):
                continue
            c, z = line.strip().split(",")
            rows.append((c, z))
    return rows


def wiggle(i):
    """Half the left-right difference, mm, with 3 decimals (exact in the file)."""
    return round(1.5 * math.sin(0.01 * i), 3)


def side(z, w, sign):
    """Level z (a decimal string, mm) plus sign * w, to 6 decimals, computed exactly."""
    micro = round(float(z) * 1e6) + sign * round(w * 1e6)
    return f"{micro / 1e6:.6f}"


def km_m(c):
    x = float(c)
    km = math.floor(x / 1000.0)
    return km, x - 1000.0 * km


def write(name, text, encoding, toml):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(text.encode(encoding))
    with open(os.path.join(HERE, name.replace(".csv", ".toml")), "w", encoding="utf-8") as f:
        f.write(toml)


def main():
    if not os.path.exists(BIN):
        sys.exit(f"{BIN} missing: run cargo build --release first")
    rows = track()
    gbk_map = ('[geometry]\nchainage = "Meters"\nkm = "里程"\n'
               'level = ["左高程(mm)", "右高程(mm)"]\nunit = "mm"\nencoding = "gbk"\n')

    lines = ["里程,Meters,左高程(mm),右高程(mm),标志"]
    for i, (c, z) in reversed(list(enumerate(rows))):
        km, m = km_m(c)
        w = wiggle(i)
        lines.append(f"{km},{m:.3f},{side(z, w, 1)},{side(z, w, -1)},{'E' if i % 400 == 0 else 0}")
    write("car_gbk_desc.csv", "\r\n".join(lines) + "\r\n", "gbk", gbk_map)

    lines = ["里程,Meters,左高程(mm),右高程(mm),标志"]
    for i, (c, z) in reversed(list(enumerate(rows))):
        km, m = km_m(REVERSE_C - float(c))
        w = wiggle(i)
        lines.append(f"{km},{m:.3f},{side(z, w, 1)},{side(z, w, -1)},0")
    write("car_gbk_reversed.csv", "\r\n".join(lines) + "\r\n", "gbk", gbk_map)

    lines = ["Km;Meter;Höhe links [mm];Höhe rechts [mm];Ereignis"]
    for i, (c, z) in enumerate(rows):
        km, m = km_m(c)
        w = wiggle(i)
        cells = [str(km), f"{m:.3f}", side(z, w, 1), side(z, w, -1), "Weiche" if i % 500 == 0 else ""]
        lines.append(";".join(x.replace(".", ",") for x in cells))
    write("de_windows1252.csv", "\r\n".join(lines) + "\r\n", "cp1252",
          '[geometry]\nchainage = "Meter"\nkm = "Km"\n'
          'level = ["Höhe links [mm]", "Höhe rechts [mm]"]\nencoding = "windows-1252"\n')

    lines = ["Position (m)\tLevel (m)\tEvent"]
    for i, (c, z) in enumerate(rows):
        micro = round(float(z) * 1e6)  # nm
        lines.append(f"{c}\t{micro / 1e9:.9f}\t{'x' if i % 700 == 0 else ''}")
    write("utf16_m.csv", "\ufeff" + "\r\n".join(lines) + "\r\n", "utf-16-le",
          '[geometry]\nchainage = "Position (m)"\nlevel = "Level (m)"\nunit = "m"\n'
          'encoding = "utf-16"\n')
    for n in sorted(os.listdir(HERE)):
        print(n, os.path.getsize(os.path.join(HERE, n)))


if __name__ == "__main__":
    main()
