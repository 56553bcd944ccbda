#!/usr/bin/env python3
"""Write the TDMS and MDF4 test files of tests/ingest_tdms.rs and tests/ingest_mdf4.rs.

Regenerate (from the repo root):

    target/release/bogieval fixture --out tests/data/formats/source.mcap --seed 7 --profile 0-50:117
    pip install -r tests/data/formats/requirements-daq.txt
    python3 tests/data/formats/generate_daq.py

Every file holds samples of ONE source recording, `source.mcap` (50 s at 117 km/h: four
acceleration channels at 2048 Hz as JSON blocks `{"t0_ns", "rate_hz", "values"}` on `/accel/*`,
and `{"speed_kmh"}` at 1 Hz on `/gps/speed`). The files:

- `npt_segments.tdms`: written by npTDMS's `TdmsWriter`, 25 segments, non-interleaved;
  `Accelerations/AB1_Z`, `AB2_Z` as f64 in m/s^2, `FR1_Z`, `FR2_Z` as f32 in g (the source
  divided by 9.80665); `GPS/Speed` (f64, km/h, `wf_increment` 1 s) in every fifth segment.
- `hand_incremental.tdms`: the first 10 s, written byte by byte below (npTDMS's writer always
  writes full metadata, non-interleaved, little-endian) and checked here with npTDMS's reader:
  interleaved and non-interleaved segments, chunked raw data (2 chunks), a segment without
  metadata, raw data index 0 ("same as before"), an object without data in one segment
  (0xFFFFFFFF), a new object list in another order, a string and a timestamp channel (which a
  numeric reader skips), a name with a quote in it.
- `hand_bigendian.tdms`: the first 2 s in a big-endian segment, plus a `Types` group holding
  each integer type (i8..u64) and f32/f64.
- `mdf_plain.mf4`: asammdf, MDF 4.10, uncompressed, data split into several DT blocks (a DL
  list): channel group `Accelerations` (time master, AB1_Z f32 m/s^2, AB2_Z f64 m/s^2, FR1_Z f32
  in g, FR2_Z as int16 counts with a linear conversion 0.001 m/s^2 per count) and channel group
  `GNSS` (its own time master at 1 Hz, `Speed` as uint16 counts with a rational conversion
  0.01 km/h per count).
- `mdf_dz.mf4`: the same content saved with `compression=2` (transposed deflate DZ blocks,
  behind HL/DL lists).
- `mdf_dz_small.mf4`: 2 s of the same in 8 KB transposed-deflate DZ blocks (the fuzz seed).
- `mdf_extra.mf4`: 2 s of AB1_Z with invalidation bits on some samples, a group whose time
  master is irregular (stamped), and `Temp` in two groups (a repeated name).

`manifest.json` says for each file which signal holds which source samples, scaled how and
stored as what, so the Rust tests compare every sample without repeating this script.
"""
import datetime as dt
import json
import os
import struct
import sys

import numpy as np

from formats_source import read_blocks, samples

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "source.mcap")
G = 9.80665
RATE = 2048
# The campaign's absolute start (the source recording's clock starts at 0): 2026-05-04 08:00 UTC.
START = dt.datetime(2026, 5, 4, 8, 0, 0, tzinfo=dt.timezone.utc)
START_NS = int(START.timestamp()) * 1_000_000_000
TOPIC_OF = {"AB1_Z": "/accel/axle1", "AB2_Z": "/accel/axle2", "FR1_Z": "/accel/frame1", "FR2_Z": "/accel/frame2"}


def read_source(source=SOURCE):
    """The source's four acceleration channels (f64 arrays) and the GPS (t_s, speed_kmh)."""
    blocks, gps = read_blocks(source)
    out = {t: np.array(samples(blocks[t.rsplit("/", 1)[-1]]), dtype=np.float64)
           for t in TOPIC_OF.values()}
    gps_t = [t / 1e9 for t, _ in gps]
    gps_v = [v for _, v in gps]
    return out, np.array(gps_t), np.array(gps_v)


# ---------------------------------------------------------------- TDMS through npTDMS's writer


def write_npt_segments(acc, gps_t, gps_v, manifest, out_dir=HERE, check=True):
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    path = os.path.join(out_dir, "npt_segments.tdms")
    start64 = np.datetime64(START_NS, "ns")
    gps_rate = 1.0 / (gps_t[1] - gps_t[0])
    assert np.allclose(np.diff(gps_t), 1.0 / gps_rate)
    per_seg = 2 * RATE
    n = len(acc["/accel/axle1"])
    chans = [("AB1_Z", np.float64, 1.0, "m/s^2"), ("AB2_Z", np.float64, 1.0, "m/s^2"),
             ("FR1_Z", np.float32, 1.0 / G, "g"), ("FR2_Z", np.float32, 1.0 / G, "g")]
    with TdmsWriter(path) as w:
        gps_done = 0
        for k, a in enumerate(range(0, n, per_seg)):
            objs = []
            first = k == 0
            if first:
                objs.append(RootObject({"name": "bogie run 117 km/h", "author": "generate_daq.py"}))
                objs.append(GroupObject("Accelerations", {"description": "vertical accelerations"}))
                objs.append(GroupObject("GPS", {}))
            for name, dtype, scale, unit in chans:
                props = {}
                if first:
                    props = {"unit_string": unit, "wf_increment": 1.0 / RATE, "wf_start_time": start64,
                             "wf_start_offset": 0.0, "NI_ChannelName": name}
                data = (acc[TOPIC_OF[name]][a:a + per_seg] * scale).astype(dtype)
                objs.append(ChannelObject("Accelerations", name, data, properties=props))
            if k % 5 == 0:  # GPS in every fifth segment, 10 fixes at a time
                props = {}
                if first:
                    props = {"unit_string": "km/h", "wf_increment": 1.0 / gps_rate,
                             "wf_start_time": start64 + np.timedelta64(int(round(gps_t[0] * 1e9)), "ns")}
                take = gps_v[gps_done:gps_done + 10]
                gps_done += len(take)
                objs.append(ChannelObject("GPS", "Speed", take.astype(np.float64), properties=props))
            w.write_segment(objs)
    assert gps_done == len(gps_v)
    manifest["npt_segments.tdms"] = {
        "format": "TDMS", "start_ns": START_NS,
        "signals": [sig(f"Accelerations/{name}", TOPIC_OF[name], scale, kind_of(dtype), unit, RATE, n, START_NS)
                    for name, dtype, scale, unit in chans]
        + [sig("GPS/Speed", "/gps/speed", 1.0, "f64", "km/h", gps_rate, len(gps_v),
               START_NS + int(round(gps_t[0] * 1e9)))],
    }
    if check:
        check_with_nptdms(path, manifest["npt_segments.tdms"], acc, gps_v)


def kind_of(dtype):
    return {np.float64: "f64", np.float32: "f32"}[dtype]


def sig(name, topic, scale, stored, unit, rate, samples, start_ns, **extra):
    d = {"name": name, "topic": topic, "scale": scale, "stored": stored, "unit": unit,
         "rate_hz": rate, "samples": samples, "start_ns": start_ns}
    d.update(extra)
    return d


def expected_values(s, acc, gps_v):
    """The values a reader must give for manifest entry `s`, from the source samples."""
    src = gps_v if s["topic"] == "/gps/speed" else acc[s["topic"]]
    first = s.get("first", 0)
    v = src[first:first + s["samples"]] * s["scale"]
    if s["stored"] == "f32":
        v = v.astype(np.float32).astype(np.float64)
    elif s["stored"].startswith("counts:"):
        step = float(s["stored"].split(":")[1])
        v = np.round(v / step) * step
    return v


def check_with_nptdms(path, entry, acc, gps_v):
    """npTDMS's reader (an independent implementation) must read back what we meant to write."""
    from nptdms import TdmsFile

    f = TdmsFile.read(path)
    for s in entry["signals"]:
        group, chan = split_name(s["name"])
        ch = f[group][chan]
        want = expected_values(s, acc, gps_v)
        got = ch[:].astype(np.float64)
        assert len(got) == len(want), (path, s["name"], len(got), len(want))
        assert np.allclose(got, want, rtol=0, atol=1e-12), (path, s["name"])
        assert ch.properties.get("unit_string") == s["unit"], (path, s["name"])
        assert abs(ch.properties["wf_increment"] - 1.0 / s["rate_hz"]) < 1e-15
        t0 = ch.properties["wf_start_time"]
        assert int((t0 - np.datetime64(0, "ns")) / np.timedelta64(1, "ns")) == s["start_ns"], (path, s["name"])
    return f


def split_name(name):
    group, chan = name.split("/", 1)
    return group, chan


# ---------------------------------------------------------------- TDMS written byte by byte

TOC_META, TOC_RAW, TOC_NEWOBJ, TOC_INTERLEAVED, TOC_BIGENDIAN = 1 << 1, 1 << 3, 1 << 2, 1 << 5, 1 << 6
TDMS_TYPES = {"i8": (1, "b"), "i16": (2, "h"), "i32": (3, "i"), "i64": (4, "q"), "u8": (5, "B"),
              "u16": (6, "H"), "u32": (7, "I"), "u64": (8, "Q"), "f32": (9, "f"), "f64": (10, "d")}
T_STRING, T_TIMESTAMP = 0x20, 0x44
EPOCH_1904_TO_1970_S = 2_082_844_800


class Seg:
    """One TDMS segment: its flags, its metadata objects and its raw data bytes."""

    def __init__(self, toc, big=False):
        self.toc = toc | (TOC_BIGENDIAN if big else 0)
        self.e = ">" if big else "<"
        self.meta = b""
        self.count = 0
        self.raw = b""

    def p(self, fmt, *v):
        return struct.pack(self.e + fmt, *v)

    def s(self, text):
        b = text.encode("utf-8")
        return self.p("I", len(b)) + b

    def timestamp(self, ns):
        secs, rem = divmod(ns, 1_000_000_000)
        secs += EPOCH_1904_TO_1970_S
        frac = (rem << 64) // 1_000_000_000
        return self.p("qQ", secs, frac) if self.e == ">" else self.p("Qq", frac, secs)

    def prop_bytes(self, props):
        out = self.p("I", len(props))
        for key, (kind, value) in props.items():
            out += self.s(key)
            if kind == "str":
                out += self.p("I", T_STRING) + self.s(value)
            elif kind == "ts":
                out += self.p("I", T_TIMESTAMP) + self.timestamp(value)
            else:
                code, fmt = TDMS_TYPES[kind]
                out += self.p("I", code) + self.p(fmt, value)
        return out

    def obj(self, path, index=None, props=None, string_bytes=None):
        """index: None = no data (0xFFFFFFFF), 0 = same as before, (kind, count) = a new index."""
        out = self.s(path)
        if index is None:
            out += self.p("I", 0xFFFFFFFF)
        elif index == 0:
            out += self.p("I", 0)
        else:
            kind, count = index
            if kind == "string":
                out += self.p("IIIQQ", 28, T_STRING, 1, count, string_bytes)
            elif kind == "ts":
                out += self.p("IIIQ", 20, T_TIMESTAMP, 1, count)
            else:
                out += self.p("IIIQ", 20, TDMS_TYPES[kind][0], 1, count)
        out += self.prop_bytes(props or {})
        self.meta += out
        self.count += 1
        return self

    def values(self, kind, values):
        fmt = TDMS_TYPES[kind][1]
        self.raw += struct.pack(self.e + fmt * len(values), *values)
        return self

    def interleaved(self, cols):
        """cols: [(kind, values)], all the same length: sample by sample, channel by channel."""
        n = len(cols[0][1])
        assert all(len(v) == n for _, v in cols)
        fmt = self.e + "".join(TDMS_TYPES[k][1] for k, _ in cols)
        rows = zip(*[list(v) for _, v in cols])
        self.raw += b"".join(struct.pack(fmt, *r) for r in rows)
        return self

    def bytes(self, version=4713):
        meta = self.p("I", self.count) + self.meta if self.toc & TOC_META else b""
        lead = b"TDSm" + struct.pack("<I", self.toc) + self.p("IQQ", version, len(meta) + len(self.raw), len(meta))
        return lead + meta + self.raw


def chan_path(group, chan):
    return "/'" + group.replace("'", "''") + "'/'" + chan.replace("'", "''") + "'"


def write_hand_incremental(acc, manifest):
    """10 s of the four channels in segments that use each kind of incremental metadata."""
    path = os.path.join(HERE, "hand_incremental.tdms")
    n_total = 10 * RATE
    kinds = {"AB1_Z": "f64", "AB2_Z": "f32", "FR1_Z": "f32", "FR2_Z": "f64"}
    scale = {"AB1_Z": 1.0, "AB2_Z": 1.0, "FR1_Z": 1.0 / G, "FR2_Z": 1.0}
    units = {"AB1_Z": "m/s^2", "AB2_Z": "m/s^2", "FR1_Z": "g", "FR2_Z": "m/s^2"}
    # FR2_Z's channel name has a quote in it, doubled inside the path.
    names = {"AB1_Z": "AB1_Z", "AB2_Z": "AB2_Z", "FR1_Z": "FR1_Z", "FR2_Z": "FR2'Z"}
    pos = {k: 0 for k in kinds}

    def take(ch, count):
        a = pos[ch]
        pos[ch] += count
        v = acc[TOPIC_OF[ch]][a:a + count] * scale[ch]
        return (kinds[ch], list(v.astype(np.float32) if kinds[ch] == "f32" else v))

    def props(ch):
        return {"unit_string": ("str", units[ch]), "wf_increment": ("f64", 1.0 / RATE),
                "wf_start_time": ("ts", START_NS), "wf_start_offset": ("f64", 0.0),
                "NI_ChannelName": ("str", names[ch])}

    order = ["AB1_Z", "AB2_Z", "FR1_Z", "FR2_Z"]
    segs = []
    # 1: new object list, interleaved, 2 chunks of 1024 samples per channel.
    s = Seg(TOC_META | TOC_NEWOBJ | TOC_RAW | TOC_INTERLEAVED)
    s.obj("/", None, {"name": ("str", "hand-written incremental TDMS"), "source": ("str", "generate_daq.py")})
    s.obj("/'Accelerations'", None, {"description": ("str", "vertical")})
    for ch in order:
        s.obj(chan_path("Accelerations", names[ch]), (kinds[ch], 1024), props(ch))
    for _ in range(2):
        s.interleaved([take(ch, 1024) for ch in order])
    segs.append(s)
    # 2: raw data only: the previous segment's list and indexes, 3 chunks.
    s = Seg(TOC_RAW | TOC_INTERLEAVED)
    for _ in range(3):
        s.interleaved([take(ch, 1024) for ch in order])
    segs.append(s)
    # 3: metadata without a new list: a GPS-like string channel and a timestamp channel are
    #    added at the end; the accelerations keep their index (0) and go non-interleaved.
    s = Seg(TOC_META | TOC_RAW)
    for ch in order:
        s.obj(chan_path("Accelerations", names[ch]), 0)
    notes = ["start", "bridge", "tunnel"]
    # A string channel's index counts its bytes with the u32 end offsets in front of them.
    nb = sum(len(x.encode()) for x in notes) + 4 * len(notes)
    s.obj(chan_path("Log", "Note"), ("string", len(notes)), {}, string_bytes=nb)
    s.obj(chan_path("Log", "Stamp"), ("ts", 3), {})
    for ch in order:
        s.values(*take(ch, 1024))
    ends, acc_len = [], 0
    for x in notes:
        acc_len += len(x.encode())
        ends.append(acc_len)
    s.raw += struct.pack("<" + "I" * len(ends), *ends) + "".join(notes).encode()
    for k in range(3):
        s.raw += s.timestamp(START_NS + k * 1_000_000_000)
    segs.append(s)
    # 4: AB2_Z has no data in this segment (0xFFFFFFFF); the others 2048 each, non-interleaved;
    #    Log channels have none either.
    s = Seg(TOC_META | TOC_RAW)
    s.obj(chan_path("Accelerations", names["AB2_Z"]), None)
    s.obj(chan_path("Log", "Note"), None)
    s.obj(chan_path("Log", "Stamp"), None)
    for ch in ["AB1_Z", "FR1_Z", "FR2_Z"]:
        s.obj(chan_path("Accelerations", names[ch]), (kinds[ch], 2048))
    for ch in order:
        if ch != "AB2_Z":
            s.values(*take(ch, 2048))
    segs.append(s)
    # 5: AB2_Z catches up with 4096 values, the others 2048 (index 0: as in segment 4).
    s = Seg(TOC_META | TOC_RAW)
    s.obj(chan_path("Accelerations", names["AB2_Z"]), ("f32", 4096))
    for ch in order:
        s.values(*take(ch, 4096 if ch == "AB2_Z" else 2048))
    segs.append(s)
    # 6: a new object list in another order, indexes reused (0), interleaved, to the end.
    rest = n_total - pos["AB1_Z"]
    rev = list(reversed(order))
    s = Seg(TOC_META | TOC_NEWOBJ | TOC_RAW | TOC_INTERLEAVED)
    for ch in rev:
        s.obj(chan_path("Accelerations", names[ch]), (kinds[ch], rest // 2))
    for _ in range(2):
        s.interleaved([take(ch, rest // 2) for ch in rev])
    segs.append(s)
    assert all(p == n_total for p in pos.values()), pos
    with open(path, "wb") as f:
        for s in segs:
            f.write(s.bytes())
    entry = {"format": "TDMS", "start_ns": None, "signals": [
        sig(f"Accelerations/{names[ch]}", TOPIC_OF[ch], scale[ch], kinds[ch], units[ch], RATE, n_total, START_NS)
        for ch in order]}
    manifest["hand_incremental.tdms"] = entry
    f = check_with_nptdms(path, entry, acc, None)
    assert list(f["Log"]["Note"][:]) == notes
    assert len(f["Log"]["Stamp"][:]) == 3


def write_hand_bigendian(acc, manifest):
    """2 s of AB1_Z and FR1_Z in one big-endian segment, and a group of every integer type."""
    path = os.path.join(HERE, "hand_bigendian.tdms")
    n = 2 * RATE
    s = Seg(TOC_META | TOC_NEWOBJ | TOC_RAW, big=True)
    s.obj("/", None, {"name": ("str", "big-endian TDMS")})
    p = {"wf_increment": ("f64", 1.0 / RATE), "wf_start_time": ("ts", START_NS)}
    s.obj(chan_path("Accelerations", "AB1_Z"), ("f64", n), dict(p, unit_string=("str", "m/s^2")))
    s.obj(chan_path("Accelerations", "FR1_Z"), ("f32", n), dict(p, unit_string=("str", "g")))
    type_vals = {}
    for kind in ["i8", "i16", "i32", "i64", "u8", "u16", "u32", "u64", "f32", "f64"]:
        bits = int(kind[1:])
        if kind.startswith("i"):
            lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
            vals = [lo, -1, 0, 1, hi]
        elif kind.startswith("u"):
            vals = [0, 1, 2, (1 << bits) - 2, (1 << bits) - 1]
        else:
            vals = [-1.5, 0.0, 0.25, 1e30, -3.0e-3]
        type_vals[kind] = vals
        s.obj(chan_path("Types", kind), (kind, len(vals)), {"wf_increment": ("f64", 0.5)})
    s.values("f64", list(acc["/accel/axle1"][:n]))
    s.values("f32", list((acc["/accel/frame1"][:n] / G).astype(np.float32)))
    for kind, vals in type_vals.items():
        s.values(kind, vals)
    with open(path, "wb") as f:
        f.write(s.bytes())
    entry = {"format": "TDMS", "start_ns": None, "signals": [
        sig("Accelerations/AB1_Z", "/accel/axle1", 1.0, "f64", "m/s^2", RATE, n, START_NS),
        sig("Accelerations/FR1_Z", "/accel/frame1", 1.0 / G, "f32", "g", RATE, n, START_NS)],
        # Exact values (as decimal strings for the 64-bit integers JSON floats cannot hold).
        "types": {k: [str(v) for v in vals] for k, vals in type_vals.items()}}
    manifest["hand_bigendian.tdms"] = entry
    f = check_with_nptdms(path, entry, acc, None)
    for kind, vals in type_vals.items():
        got = list(f["Types"][kind][:])
        assert [float(x) if kind.startswith("f") else int(x) for x in got] == \
            [float(np.float32(v)) if kind == "f32" else v for v in vals], (kind, got)


# ---------------------------------------------------------------- MDF4 through asammdf


def mdf_signals(acc, gps_t, gps_v, n):
    from asammdf import Signal

    t = np.arange(n, dtype=np.float64) / RATE
    ab1 = Signal(acc["/accel/axle1"][:n].astype(np.float32), t, unit="m/s^2", name="AB1_Z")
    ab2 = Signal(acc["/accel/axle2"][:n], t, unit="m/s^2", name="AB2_Z")
    fr1 = Signal((acc["/accel/frame1"][:n] / G).astype(np.float32), t, unit="g", name="FR1_Z")
    counts = np.round(acc["/accel/frame2"][:n] / 0.001).astype(np.int16)
    fr2 = Signal(counts, t, unit="m/s^2", name="FR2_Z", conversion={"a": 0.001, "b": 0.0})
    speed_counts = np.round(gps_v / 0.01).astype(np.uint16)
    speed = Signal(speed_counts, gps_t, unit="km/h", name="Speed",
                   conversion={"P1": 0.0, "P2": 0.01, "P3": 0.0, "P4": 0.0, "P5": 0.0, "P6": 1.0})
    return [ab1, ab2, fr1, fr2], [speed]


def mdf_entry(n, gps_t, gps_v):
    return {"format": "MDF 4.10", "start_ns": START_NS, "signals": [
        sig("AB1_Z", "/accel/axle1", 1.0, "f32", "m/s^2", RATE, n, START_NS),
        sig("AB2_Z", "/accel/axle2", 1.0, "f64", "m/s^2", RATE, n, START_NS),
        sig("FR1_Z", "/accel/frame1", 1.0 / G, "f32", "g", RATE, n, START_NS),
        sig("FR2_Z", "/accel/frame2", 1.0, "counts:0.001", "m/s^2", RATE, n, START_NS),
        sig("Speed", "/gps/speed", 1.0, "counts:0.01", "km/h", 1.0, len(gps_v),
            START_NS + int(round(gps_t[0] * 1e9)))]}


def save_mdf(mdf, out, **kw):
    """asammdf's `save`, with its file history block stamped at START instead of the time of
    writing, so that the same inputs give the same bytes (the block is otherwise asammdf's own:
    `add_history_block=False` only stops it adding a second one)."""
    from asammdf import tool
    from asammdf.blocks.v4_blocks import FileHistory

    fh = FileHistory()
    fh.abs_time = START_NS
    fh.tz_offset = 0
    fh.daylight_save_time = 0
    fh.comment = (f"<FHcomment>\n    <TX>created</TX>\n    <tool_id>{tool.__tool__}</tool_id>\n"
                  f"    <tool_vendor>{tool.__vendor__}</tool_vendor>\n"
                  f"    <tool_version>{tool.__version__}</tool_version>\n</FHcomment>")
    mdf.file_history.append(fh)
    mdf.save(out, overwrite=True, add_history_block=False, **kw)


def write_mdf(acc, gps_t, gps_v, manifest, out_dir=HERE, check=True):
    from asammdf import MDF

    n = len(acc["/accel/axle1"])
    for fname, compression in [("mdf_plain.mf4", 0), ("mdf_dz.mf4", 2)]:
        mdf = MDF(version="4.10")
        # Small fragments so that the data of a group spans several blocks behind a list.
        mdf.configure(write_fragment_size=256 * 1024)
        mdf.header.start_time = START
        accel, gnss = mdf_signals(acc, gps_t, gps_v, n)
        mdf.append(accel, acq_name="Accelerations", comment="vertical accelerations")
        mdf.append(gnss, acq_name="GNSS", comment="GNSS receiver")
        out = os.path.join(out_dir, fname)
        save_mdf(mdf, out, compression=compression)
        mdf.close()
        manifest[fname] = mdf_entry(n, gps_t, gps_v)
        if check:
            check_with_asammdf(out, manifest[fname], acc, gps_v)


def write_mdf_small_dz(acc, gps_t, gps_v, manifest):
    """2 s in transposed-deflate DZ blocks of 8 KB behind HL/DL: the fuzz target's seed."""
    from asammdf import MDF

    n = 2 * RATE
    mdf = MDF(version="4.10")
    mdf.configure(write_fragment_size=8 * 1024)
    mdf.header.start_time = START
    accel, gnss = mdf_signals(acc, gps_t[:2], gps_v[:2], n)
    mdf.append(accel, acq_name="Accelerations")
    mdf.append(gnss, acq_name="GNSS")
    out = os.path.join(HERE, "mdf_dz_small.mf4")
    save_mdf(mdf, out, compression=2)
    mdf.close()
    entry = mdf_entry(n, gps_t[:2], gps_v[:2])
    manifest["mdf_dz_small.mf4"] = entry
    check_with_asammdf(out, entry, acc, gps_v)


def write_mdf_extra(acc, manifest):
    """Invalidation bits, an irregular master, and one channel name in two groups."""
    from asammdf import MDF, Signal

    n = 2 * RATE
    t = np.arange(n, dtype=np.float64) / RATE
    invalid = np.zeros(n, dtype=bool)
    bad = [5, 6, 7, 1000, n - 1]
    invalid[bad] = True
    ab1 = Signal(acc["/accel/axle1"][:n], t, unit="m/s^2", name="AB1_Z", invalidation_bits=invalid)
    rng = np.random.default_rng(7)
    # A receiver's fixes, about 5 Hz with jitter, by their own clock.
    tg = np.cumsum(0.2 + rng.uniform(-0.02, 0.02, 10))
    temp1 = Signal(np.linspace(20, 21, n).astype(np.float32), t, unit="degC", name="Temp")
    temp2 = Signal(np.linspace(30, 31, 10), tg, unit="degC", name="Temp")
    stamped = Signal(np.arange(10, dtype=np.float64) * 1.5, tg, unit="km/h", name="Speed")
    mdf = MDF(version="4.10")
    mdf.header.start_time = START
    mdf.append([ab1, temp1], acq_name="Axlebox")
    mdf.append([temp2, stamped], acq_name="Receiver")
    out = os.path.join(HERE, "mdf_extra.mf4")
    save_mdf(mdf, out)
    mdf.close()
    manifest["mdf_extra.mf4"] = {
        "format": "MDF 4.10", "start_ns": START_NS,
        "invalid": {"AB1_Z": bad},
        "stamped": {"Receiver/Temp": [float(x) for x in tg], "Speed": [float(x) for x in tg]},
        "names": ["AB1_Z", "Axlebox/Temp", "Receiver/Temp", "Speed"],
        "signals": [sig("AB1_Z", "/accel/axle1", 1.0, "f64", "m/s^2", RATE, n, START_NS)]}


def check_with_asammdf(path, entry, acc, gps_v):
    """asammdf reads back every channel as we meant it."""
    from asammdf import MDF

    with MDF(path) as mdf:
        assert mdf.version == "4.10"
        for s in entry["signals"]:
            got = mdf.get(s["name"])
            want = expected_values(s, acc, gps_v)
            assert len(got.samples) == len(want), (path, s["name"])
            assert np.allclose(got.samples.astype(np.float64), want, rtol=0, atol=1e-9), (path, s["name"])
            assert got.unit == s["unit"], (path, s["name"], got.unit)


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--long":
        # Bench files (not committed): the same writers over a long recording, e.g.
        #   bogieval fixture --out /tmp/daq1h/source.mcap --seed 7 --profile 0-3600:117
        #   python3 tests/data/formats/generate_daq.py --long /tmp/daq1h/source.mcap /tmp/daq1h
        acc, gps_t, gps_v = read_source(sys.argv[2])
        manifest = {}
        write_npt_segments(acc, gps_t, gps_v, manifest, sys.argv[3], check=False)
        write_mdf(acc, gps_t, gps_v, manifest, sys.argv[3], check=False)
        for name in sorted(manifest):
            print(f"{name:24s} {os.path.getsize(os.path.join(sys.argv[3], name)):11d} bytes")
        return
    acc, gps_t, gps_v = read_source()
    manifest = {"source": "source.mcap", "g": G, "rate_hz": RATE}
    write_npt_segments(acc, gps_t, gps_v, manifest)
    write_hand_incremental(acc, manifest)
    write_hand_bigendian(acc, manifest)
    write_mdf(acc, gps_t, gps_v, manifest)
    write_mdf_small_dz(acc, gps_t, gps_v, manifest)
    write_mdf_extra(acc, manifest)
    with open(os.path.join(HERE, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    for name in sorted(os.listdir(HERE)):
        print(f"{name:24s} {os.path.getsize(os.path.join(HERE, name)):9d} bytes")


if __name__ == "__main__":
    main()
