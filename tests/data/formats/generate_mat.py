#!/usr/bin/env python3
"""Write the MATLAB MAT test files of tests/ingest_mat.rs from one fixture recording.

Regenerate (from the repo root):

    target/release/bogieval fixture --config tests/data/formats/mat_source.fixture.toml \
        --out tests/data/formats/mat_source.mcap --seed 7 --profile 0-26:117
    python3 -m venv /tmp/matvenv && /tmp/matvenv/bin/pip install -r tests/data/formats/requirements-mat.txt
    /tmp/matvenv/bin/python tests/data/formats/generate_mat.py

The source, `mat_source.mcap`, is bogieval's own layout at 256 Hz (the band at 117 km/h ends at
10.8 Hz, so 256 Hz keeps the files small): 26 s at 117 km/h, four acceleration topics in m/s^2
and `/gps/speed` at 1 Hz; one 20 s sequence. Every file below holds its samples, written by
scipy.io.savemat (the independent writer) except where said:

- `mat_mbs.mat`: MAT v5 with compressed variables (`do_compression=True`), in the shape of an
  MBS export: a struct `sim` with `t` (s, a column), `acc.ab1`, `acc.ab2`, `acc.fr2` in g
  (`acc.fr2` a row vector), `acc.fr1` in m/s^2, `v` the speed in m/s at the same rate, `dt`
  (a scalar), `model` (a char array), `step` (int32 counter); the map: `mat_mbs.toml`.
- `mat_v6.mat`: MAT v5 uncompressed (what `save -v6` writes): `acc` a N x 4 single matrix
  (columns ab1, ab2, fr1, fr2 in m/s^2), `time` (s), `speed_kmh` (double), `ok` (logical);
  the map: `mat_v6.toml`.
- `mat_bigendian.mat`: the first 4 s, written byte by byte below in big-endian byte order
  (scipy writes native order only) and checked with scipy.io.loadmat: `rec.t` as double, the
  four accelerations as single, int16 and uint8 and double in nested structs, the speed as
  int32 km/h; the map: `mat_bigendian.toml`.
- `mat_v73.mat`: MAT v7.3 (HDF5 with the 512-byte MAT header), written with h5py the way
  MATLAB lays it out (`MATLAB_class` attributes), 1 s; bogieval refuses it with advice.

`mat_manifest.json` says for each file which signal holds which source channel, scaled how,
so the Rust tests compare every sample without repeating this script.
"""
import json
import os
import struct

import numpy as np
import scipy.io

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "mat_source.mcap")
G = 9.80665
RATE = 256
ACCEL = ["axle1", "axle2", "frame1", "frame2"]


def read_source(path=SOURCE):
    """The four acceleration channels (f64 arrays, m/s^2) and the GPS (t_s, speed_kmh)."""
    from mcap.reader import make_reader

    blocks = {c: [] for c in ACCEL}
    gps = []
    with open(path, "rb") as f:
        for _schema, channel, msg in make_reader(f).iter_messages(log_time_order=True):
            data = json.loads(msg.data)
            name = channel.topic.rsplit("/", 1)[-1]
            if channel.topic.startswith("/accel/") and name in blocks:
                assert data["rate_hz"] == RATE, (channel.topic, data["rate_hz"])
                blocks[name].append((data["t0_ns"], data["values"]))
            elif channel.topic == "/gps/speed":
                gps.append((msg.log_time / 1e9, data["speed_kmh"]))
    acc = {}
    for name, b in blocks.items():
        b.sort(key=lambda x: x[0])
        n = 0
        for t0, values in b:
            assert t0 == round(n * 1e9 / RATE), (name, t0, n)
            n += len(values)
        acc[name] = np.array([v for _, vs in b for v in vs], dtype=np.float64)
    lens = {len(v) for v in acc.values()}
    assert len(lens) == 1, lens
    return acc, np.array([t for t, _ in gps]), np.array([v for _, v in gps])


def speed_at(t, gps_t, gps_v):
    """The GPS speed (km/h) at times `t`, held constant past the last fix (the MBS export's
    vehicle speed at its own rate)."""
    return np.interp(t, gps_t, gps_v)


def check_loadmat(path, expect):
    """Read `path` back with scipy and compare each (dotted path -> array)."""
    m = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    for dotted, want in expect.items():
        node = m
        for k, part in enumerate(dotted.split(".")):
            node = node[part] if k == 0 else getattr(node, part)
        got = np.asarray(node, dtype=np.float64).ravel()
        assert np.array_equal(got, np.asarray(want, dtype=np.float64).ravel()), dotted


def write_mbs(acc, gps_t, gps_v, manifest):
    n = len(acc["axle1"])
    t = np.arange(n) / RATE
    v_mps = speed_at(t, gps_t, gps_v) / 3.6
    sim = {
        "t": t.reshape(-1, 1),
        "dt": 1.0 / RATE,
        "model": "bogie6dof external run",
        "step": np.arange(n, dtype=np.int32).reshape(-1, 1),
        "acc": {
            "ab1": (acc["axle1"] / G).reshape(-1, 1),
            "ab2": (acc["axle2"] / G).reshape(-1, 1),
            "fr1": acc["frame1"].reshape(-1, 1),
            "fr2": (acc["frame2"] / G).reshape(1, -1),
        },
        "v": v_mps.reshape(-1, 1),
    }
    path = os.path.join(HERE, "mat_mbs.mat")
    scipy.io.savemat(path, {"sim": sim}, format="5", do_compression=True, oned_as="column")
    check_loadmat(path, {"sim.t": t, "sim.acc.ab1": acc["axle1"] / G, "sim.acc.fr2": acc["frame2"] / G})
    manifest["mat_mbs.mat"] = {
        "time": "sim.t",
        "signals": [
            {"name": "sim.acc.ab1", "channel": "axle1", "scale": 1 / G, "stored": "f64"},
            {"name": "sim.acc.ab2", "channel": "axle2", "scale": 1 / G, "stored": "f64"},
            {"name": "sim.acc.fr1", "channel": "frame1", "scale": 1.0, "stored": "f64"},
            {"name": "sim.acc.fr2", "channel": "frame2", "scale": 1 / G, "stored": "f64"},
        ],
        "samples": n,
    }


def write_v6(acc, gps_t, gps_v, manifest):
    n = len(acc["axle1"])
    t = np.arange(n) / RATE
    m = np.stack([acc[c] for c in ACCEL], axis=1).astype(np.float32)
    path = os.path.join(HERE, "mat_v6.mat")
    scipy.io.savemat(
        path,
        {
            "acc": m,
            "time": t.reshape(-1, 1),
            "speed_kmh": speed_at(t, gps_t, gps_v).reshape(-1, 1),
            "ok": np.ones((n, 1), dtype=bool),
        },
        format="5",
        do_compression=False,
    )
    check_loadmat(path, {"acc": m, "time": t})
    manifest["mat_v6.mat"] = {
        "time": "time",
        "signals": [
            {"name": f"acc(:,{k + 1})", "channel": c, "scale": 1.0, "stored": "f32"}
            for k, c in enumerate(ACCEL)
        ],
        "samples": n,
    }


# ------------------------------------------------ big-endian MAT v5, written byte by byte

MI = {"int8": 1, "uint8": 2, "int16": 3, "uint16": 4, "int32": 5, "uint32": 6,
      "single": 7, "double": 9}
CLASS = {"struct": 2, "char": 4, "double": 6, "single": 7, "int8": 8, "uint8": 9,
         "int16": 10, "uint16": 11, "int32": 12, "uint32": 13}
NP = {"int8": ">i1", "uint8": ">u1", "int16": ">i2", "uint16": ">u2", "int32": ">i4",
      "uint32": ">u4", "single": ">f4", "double": ">f8"}


def pad8(b):
    return b + b"\0" * (-len(b) % 8)


def element(mi_type, payload):
    """A big-endian data element; payloads of 4 bytes or less in the small element format."""
    if 0 < len(payload) <= 4:
        return struct.pack(">HH", len(payload), mi_type) + payload + b"\0" * (4 - len(payload))
    return struct.pack(">II", mi_type, len(payload)) + pad8(payload)


def matrix(name, cls, dims, body):
    inner = (element(MI["uint32"], struct.pack(">II", CLASS[cls], 0))
             + element(MI["int32"], struct.pack(">" + "i" * len(dims), *dims))
             + element(MI["int8"], name.encode()) + body)
    return struct.pack(">II", 14, len(inner)) + inner


def numeric(name, cls, values):
    a = np.asarray(values).astype(NP[cls])
    return matrix(name, cls, [a.size, 1], element(MI[cls], a.tobytes()))


def struct_of(name, fields):
    """A 1x1 struct; `fields` a list of (name, function of the field name -> element)."""
    width = 32
    names = b"".join(f.encode().ljust(width, b"\0") for f, _ in fields)
    body = element(MI["int32"], struct.pack(">i", width)) + element(MI["int8"], names)
    body += b"".join(make("") for _, make in fields)
    return matrix(name, "struct", [1, 1], body)


def write_bigendian(acc, gps_t, gps_v, manifest):
    n = 4 * RATE
    t = np.arange(n) / RATE
    ab2_counts = np.round(acc["axle2"][:n] / 0.001).astype(np.int16)
    fr1_u8 = np.clip(np.round(acc["frame1"][:n] / 0.05) + 128, 0, 255).astype(np.uint8)
    speed = np.round(speed_at(t, gps_t, gps_v)).astype(np.int32)
    rec = struct_of("rec", [
        ("t", lambda nm: numeric(nm, "double", t)),
        ("axles", lambda nm: struct_of(nm, [
            ("ab1", lambda nm: numeric(nm, "single", acc["axle1"][:n])),
            ("ab2", lambda nm: numeric(nm, "int16", ab2_counts)),
        ])),
        ("frame", lambda nm: struct_of(nm, [
            ("fr1", lambda nm: numeric(nm, "uint8", fr1_u8)),
            ("fr2", lambda nm: numeric(nm, "double", acc["frame2"][:n])),
        ])),
        ("speed", lambda nm: numeric(nm, "int32", speed)),
    ])
    text = b"MATLAB 5.0 MAT-file, written byte by byte by bogieval's generate_mat.py (big-endian)"
    header = text.ljust(116, b" ") + b"\0" * 8 + struct.pack(">H", 0x0100) + b"MI"
    path = os.path.join(HERE, "mat_bigendian.mat")
    with open(path, "wb") as f:
        f.write(header + rec)
    check_loadmat(path, {"rec.t": t, "rec.axles.ab1": acc["axle1"][:n].astype(np.float32),
                         "rec.axles.ab2": ab2_counts, "rec.frame.fr1": fr1_u8,
                         "rec.frame.fr2": acc["frame2"][:n], "rec.speed": speed})
    manifest["mat_bigendian.mat"] = {
        "time": "rec.t",
        "signals": [
            {"name": "rec.axles.ab1", "channel": "axle1", "scale": 1.0, "stored": "f32"},
            {"name": "rec.axles.ab2", "channel": "axle2", "scale": 1000.0, "stored": "i16"},
            {"name": "rec.frame.fr2", "channel": "frame2", "scale": 1.0, "stored": "f64"},
        ],
        "samples": n,
    }


def write_v73(acc, manifest):
    import h5py

    n = RATE
    path = os.path.join(HERE, "mat_v73.mat")
    with h5py.File(path, "w", userblock_size=512) as f:
        g = f.create_group("sim")
        g.attrs["MATLAB_class"] = np.bytes_("struct")
        for k, c in enumerate(ACCEL):
            d = g.create_dataset(f"a{k + 1}", data=acc[c][:n].reshape(1, -1),
                                 chunks=True, compression="gzip")
            d.attrs["MATLAB_class"] = np.bytes_("double")
        d = g.create_dataset("t", data=(np.arange(n) / RATE).reshape(1, -1))
        d.attrs["MATLAB_class"] = np.bytes_("double")
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created by bogieval's generate_mat.py HDF5 schema 1.00 ."
    header = text.ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0200) + b"IM"
    with open(path, "r+b") as f:
        f.write(header)
    with h5py.File(path, "r") as f:
        assert np.array_equal(f["sim/a1"][0], acc["axle1"][:n])
    manifest["mat_v73.mat"] = {"refused": True}


def main():
    acc, gps_t, gps_v = read_source()
    manifest = {"source": "mat_source.mcap", "g": G, "rate_hz": RATE}
    write_mbs(acc, gps_t, gps_v, manifest)
    write_v6(acc, gps_t, gps_v, manifest)
    write_bigendian(acc, gps_t, gps_v, manifest)
    write_v73(acc, manifest)
    with open(os.path.join(HERE, "mat_manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    for name in sorted(os.listdir(HERE)):
        if name.startswith("mat_"):
            print(f"{name:24s} {os.path.getsize(os.path.join(HERE, name)):9d} bytes")


if __name__ == "__main__":
    main()
