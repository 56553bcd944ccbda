#!/usr/bin/env python3
"""Write the CSV test files of tests/ingest_csv_shapes.rs: one recording in the shapes three
kinds of data acquisition software export.

Regenerate (from the repo root; the source is the one the TDMS, MDF4 and MCAP test files are
made from):

    target/release/bogieval fixture --out tests/data/formats/source.mcap --seed 7 --profile 0-50:117
    pip install mcap    # the reader of source.mcap (pure Python)
    python3 tests/data/formats/generate_csv.py

`source.mcap` is 50 s at 117 km/h: four acceleration channels at 2048 Hz as JSON blocks
`{"t0_ns", "rate_hz", "values"}` on `/accel/*` (values at 1e-3 m/s^2 resolution) and
`{"speed_kmh"}` at 1 Hz on `/gps/speed`. The files, written with Python's own number
formatting (not bogieval's writer), each with the map that reads it (`<name>.toml`):

- `csv_diadem.csv`, as DIAdem exports a channel group: `;`-separated, decimal commas, CRLF,
  Windows-1252 text (so `m/s²` is the byte 0xB2), a header `Time;AB1_Z;AB2_Z;BF1_Z;BF2_Z;Speed`,
  a units row `s;m/s²;m/s²;g;g;km/h`; times in s rounded to the microsecond (as exporters
  round them: 0,000488 for 1/2048); the axle-boxes in m/s^2 with 3 decimals (the source's own
  values), the frame channels converted to g with 6 decimals; speed on the rows of the GPS
  samples, empty elsewhere.
- `csv_catman.csv`, as catman, Dewesoft or FlexLogger write a header block: metadata lines
  (`catman Export`, test name, start, `Sample rate` 2048 Hz, channel count) before a
  tab-separated header without a time column, a units row in brackets (`[m/s²]`, `[mg]`,
  `[km/h]`), UTF-8; frames in mg with 2 decimals; the rows' times come from the sample rate.
- `csv_iso.csv`, as a logger or a script writes absolute time: `,`-separated, a `Timestamp`
  column of `2026-05-04 08:00:00.000488` (UTC, microseconds), names with the unit in the
  header (`axle box 1 (m/s^2)`, `speed (m/s)`), speed in m/s with 6 decimals.

`expected_csv.json` says, for each file, how each column relates to the source (so the Rust
test can check every sample without repeating this script) and the map it is read with.

`generate_csv.py PLAIN.csv DIR` writes the three shapes of any recording given as a plain CSV
(`bogieval fixture --out PLAIN.csv`; `time_s`, four accelerations, a sparse speed) into DIR,
streaming: `benches/formats.sh --shapes` makes its 1 h files so.
"""
import datetime as dt
import json
import os
import sys

from formats_source import read_blocks, samples


HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "source.mcap")
G = 9.80665
RATE = 2048
START = dt.datetime(2026, 5, 4, 8, 0, 0, tzinfo=dt.timezone.utc)
TOPICS = ["/accel/axle1", "/accel/axle2", "/accel/frame1", "/accel/frame2"]


def read_source():
    """The source's rows: (sample index, [axle1, axle2, frame1, frame2] in m/s^2, speed in km/h
    or None), in order."""
    blocks, gps = read_blocks(SOURCE)
    cols = {t: samples(blocks[t.rsplit("/", 1)[-1]]) for t in TOPICS}
    n = len(cols[TOPICS[0]])
    assert all(len(v) == n for v in cols.values())
    speed = {}
    for t_ns, v in gps:
        i = round(t_ns * RATE / 1e9)
        if i < n:  # a CSV row needs acceleration samples
            assert abs(i * 1e9 / RATE - t_ns) < 1e3, t_ns
            speed[i] = v
    rows = [(i, [cols[t][i] for t in TOPICS], speed.get(i)) for i in range(n)]
    return rows, n


def rows_from_csv(path):
    """The rows of a plain CSV (`time_s`, four accelerations in m/s^2, a sparse speed in km/h,
    by position), as `bogieval fixture --out X.csv` writes them: for a long recording (the
    bench's hour), streamed. Rows missing from the file (a gap) come back as None values."""
    with open(path) as f:
        f.readline()
        nxt = 0
        for line in f:
            c = line.rstrip("\n").split(",")
            i = round(float(c[0]) * RATE)
            while nxt < i:
                yield nxt, None, None
                nxt += 1
            yield i, [float(x) for x in c[1:5]], (float(c[5]) if c[5] else None)
            nxt = i + 1


def fixed(x, decimals, comma=False):
    s = f"{x:.{decimals}f}"
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s.replace(".", ",") if comma else s


def write_diadem(rows, out_dir):
    with open(os.path.join(out_dir, "csv_diadem.csv"), "wb") as f:
        f.write("Time;AB1_Z;AB2_Z;BF1_Z;BF2_Z;Speed\r\ns;m/s\u00b2;m/s\u00b2;g;g;km/h\r\n".encode("cp1252"))
        for i, a, sp in rows:
            if a is None:
                continue  # a gap: the rows are not there
            cells = [fixed(i / RATE, 6, True), fixed(a[0], 3, True), fixed(a[1], 3, True),
                     fixed(a[2] / G, 6, True), fixed(a[3] / G, 6, True),
                     fixed(sp, 6, True) if sp is not None else ""]
            f.write((";".join(cells) + "\r\n").encode("cp1252"))
    return {
        "columns": {"AB1_Z": ["/accel/axle1", 1.0, 0.0005], "AB2_Z": ["/accel/axle2", 1.0, 0.0005],
                    "BF1_Z": ["/accel/frame1", 1.0 / G, 5e-7], "BF2_Z": ["/accel/frame2", 1.0 / G, 5e-7]},
        "map": {"axle1": "AB1_Z", "axle2": "AB2_Z", "frame1": "BF1_Z", "frame2": "BF2_Z", "speed": "Speed"},
    }


def write_catman(rows, out_dir):
    head = [
        "catman Export\tbogieval test data",
        "Test\tMinden-Deutz bogie, run 7",
        "Start\t" + START.strftime("%Y-%m-%d %H:%M:%S"),
        "Sample rate\t2048 Hz",
        "Channels\t5",
        "",
        "AB1_Z\tAB2_Z\tFR1_Z\tFR2_Z\tGPS_Speed",
        "[m/s\u00b2]\t[m/s\u00b2]\t[mg]\t[mg]\t[km/h]",
    ]
    with open(os.path.join(out_dir, "csv_catman.csv"), "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(head) + "\n")
        for _i, a, sp in rows:
            if a is None:
                f.write("\t\t\t\t\n")  # a gap: no time column, so empty cells hold the place
                continue
            cells = [fixed(a[0], 3), fixed(a[1], 3), fixed(a[2] / G * 1e3, 2),
                     fixed(a[3] / G * 1e3, 2), fixed(sp, 6) if sp is not None else ""]
            f.write("\t".join(cells) + "\n")
    return {
        "columns": {"AB1_Z": ["/accel/axle1", 1.0, 0.0005], "AB2_Z": ["/accel/axle2", 1.0, 0.0005],
                    "FR1_Z": ["/accel/frame1", 1e3 / G, 0.005], "FR2_Z": ["/accel/frame2", 1e3 / G, 0.005]},
        "map": {"axle1": "AB1_Z", "axle2": "AB2_Z", "frame1": "FR1_Z", "frame2": "FR2_Z", "speed": "GPS_Speed"},
    }


def write_iso(rows, out_dir):
    names = ["axle box 1 (m/s^2)", "axle box 2 (m/s^2)", "frame 1 (m/s^2)", "frame 2 (m/s^2)"]
    with open(os.path.join(out_dir, "csv_iso.csv"), "w", encoding="utf-8", newline="\n") as f:
        f.write("Timestamp," + ",".join(names) + ",speed (m/s)\n")
        for i, a, sp in rows:
            if a is None:
                continue
            t = START + dt.timedelta(microseconds=round(i * 1e6 / RATE))
            cells = [t.strftime("%Y-%m-%d %H:%M:%S.%f")] + [fixed(x, 3) for x in a]
            cells.append(fixed(sp / 3.6, 6) if sp is not None else "")
            f.write(",".join(cells) + "\n")
    return {
        "columns": {names[k]: [TOPICS[k], 1.0, 0.0005] for k in range(4)},
        "map": {"axle1": names[0], "axle2": names[1], "frame1": names[2], "frame2": names[3],
                "speed": "speed (m/s)"},
        "start_utc": START.strftime("%Y-%m-%dT%H:%M:%S.000000Z"),
    }


SHAPES = [("csv_diadem.csv", write_diadem), ("csv_catman.csv", write_catman), ("csv_iso.csv", write_iso)]


def write_map(out_dir, name, e):
    with open(os.path.join(out_dir, name.replace(".csv", ".toml")), "w") as f:
        f.write(f"# The channel map that reads {name} (tests/data/formats/generate_csv.py).\n")
        for q, src in e["map"].items():
            f.write(f"[channels.{q}]\nsource = {json.dumps(src)}\n")


def main():
    if len(sys.argv) == 3:
        # benches/formats.sh: the shapes of a long recording given as a plain CSV, into a folder.
        src, out_dir = sys.argv[1], sys.argv[2]
        for name, write in SHAPES:
            write_map(out_dir, name, write(rows_from_csv(src), out_dir))
        return
    rows, n = read_source()
    expected = {"source": "source.mcap", "rate_hz": RATE, "samples": n, "g": G, "files": {}}
    for name, write in SHAPES:
        e = write(rows, HERE)
        expected["files"][name] = e
        write_map(HERE, name, e)
    with open(os.path.join(HERE, "expected_csv.json"), "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
