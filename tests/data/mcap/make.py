#!/usr/bin/env python3
"""Write the MCAP fixtures of tests/ingest_mcap_python.rs with the official Python `mcap` package.

Regenerate (from the repo root):  pip install mcap zstandard lz4 && python3 tests/data/mcap/make.py

Every file holds the four acceleration channels at 2048 Hz in the default layout of DESIGN
section 2 (or a variant of it) and a 10 Hz speed topic. Sample values follow formulas the Rust
test computes too, so the test checks every sample exactly:

  "grid": v(c, i) = ((i * (2c + 3) * 37 + 101 c) % 2001 - 1000) / 128   (exact binary fractions)
  "div":  v(c, i) = (i * (c + 1) % 1000003 - 500001) / 1000003 * 3   (17-digit decimals;
          the division and the product are single IEEE operations, identical in Python and Rust)

  speed k (t = 0.1 k s from the first sample): 80 + 0.5 k km/h (written as m/s / 3.6 in the
  `speed_mps` file; that test allows 1e-9 km/h).

expected.json lists, per file, the layout and what a reader must find.
"""
import json
import os

from mcap.writer import CompressionType, IndexType, Writer

HERE = os.path.dirname(os.path.abspath(__file__))
RATE = 2048
T0_NS = 1_700_000_000_000_000_000
TOPICS = ["/accel/axle1", "/accel/axle2", "/accel/frame1", "/accel/frame2"]
ACCEL_SCHEMA = {"type": "object", "properties": {"t0_ns": {"type": "integer"}, "rate_hz": {"type": "number"}, "values": {"type": "array", "items": {"type": "number"}}}}
SPEED_SCHEMA = {"type": "object", "properties": {"speed_kmh": {"type": "number"}, "speed_mps": {"type": "number"}}}


def value(formula, c, i):
    if formula == "grid":
        return ((i * (2 * c + 3) * 37 + 101 * c) % 2001 - 1000) / 128
    return (i * (c + 1) % 1000003 - 500001) / 1000003 * 3


def t_ns(i):
    # round(i * 1e9 / 2048), half up, in integers
    return T0_NS + (i * 1_000_000_000 + RATE // 2) // RATE


def write(name, seconds=2.0, formula="grid", chunked=True, compression=CompressionType.ZSTD,
          summary=True, indexes=True, block=256, one_sample=False, speed_unit="kmh",
          chunk_size=1 << 20, nan_at=None):
    n = int(seconds * RATE)
    path = os.path.join(HERE, name)
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=compression,
                   index_types=IndexType.ALL if indexes else IndexType.NONE,
                   repeat_channels=summary, repeat_schemas=summary, use_chunking=chunked,
                   use_statistics=summary, use_summary_offsets=summary)
        w.start(profile="", library="make.py")
        sa = w.register_schema("bogie.AccelBlock", "jsonschema", json.dumps(ACCEL_SCHEMA).encode())
        ss = w.register_schema("bogie.Speed", "jsonschema", json.dumps(SPEED_SCHEMA).encode())
        chans = [w.register_channel(t, "json", sa) for t in TOPICS]
        speed = w.register_channel("/gps/speed", "json", ss)
        k = 0
        seq = 0
        for start in range(0, n, block):
            end = min(start + block, n)
            for c, ch in enumerate(chans):
                vals = [value(formula, c, i) for i in range(start, end)]
                if nan_at is not None and c == 0 and start <= nan_at < end:
                    vals[nan_at - start] = float("nan")
                    vals[nan_at - start + 1] = float("inf")
                if one_sample:
                    for i, v in zip(range(start, end), vals):
                        seq += 1
                        w.add_message(ch, t_ns(i), json.dumps({"value": v}).encode(), t_ns(i), seq)
                else:
                    seq += 1
                    msg = {"t0_ns": t_ns(start), "rate_hz": float(RATE), "values": vals}
                    w.add_message(ch, t_ns(start), json.dumps(msg).encode(), t_ns(start), seq)
            while k * 0.1 * RATE < end:
                ts = T0_NS + k * 100_000_000
                kmh = 80 + 0.5 * k
                body = {"speed_kmh": kmh} if speed_unit == "kmh" else {"speed_mps": kmh / 3.6}
                seq += 1
                w.add_message(speed, ts, json.dumps(body).encode(), ts, seq)
                k += 1
        w.finish()
    return {"file": name, "samples": n, "rate_hz": RATE, "formula": formula, "speed_samples": k,
            "one_sample": one_sample, "speed_unit": speed_unit, "nan_at": nan_at}


def main():
    Z, L, N = CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE
    exp = [
        write("chunked_zstd.mcap"),
        write("chunked_lz4.mcap", compression=L),
        write("chunked_none.mcap", compression=N, seconds=1.0),
        write("chunked_zstd_nosummary.mcap", summary=False, indexes=False),
        write("chunked_lz4_noindex.mcap", compression=L, indexes=False),
        write("chunked_none_nosummary.mcap", compression=N, summary=False, indexes=False, seconds=1.0),
        write("unchunked.mcap", chunked=False, seconds=1.0),
        write("unchunked_nosummary.mcap", chunked=False, summary=False, indexes=False, seconds=1.0),
        write("one_sample.mcap", one_sample=True, seconds=1.0),
        write("speed_mps.mcap", speed_unit="mps"),
        write("div_lz4.mcap", compression=L, formula="div", block=1000),
        write("nan_inf.mcap", nan_at=1000),
    ]
    full = write("truncated_full.mcap", chunk_size=32 * 1024, seconds=3.0, summary=False)
    path = os.path.join(HERE, "truncated_full.mcap")
    data = open(path, "rb").read()
    os.remove(path)
    cut = int(len(data) * 0.6)
    with open(os.path.join(HERE, "truncated.mcap"), "wb") as f:
        f.write(data[:cut])
    full.update({"file": "truncated.mcap", "truncated_at": cut, "full_bytes": len(data)})
    exp.append(full)
    with open(os.path.join(HERE, "expected.json"), "w") as f:
        json.dump(exp, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
