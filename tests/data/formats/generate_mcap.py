#!/usr/bin/env python3
"""Write the MCAP test files of tests/ingest_mcap_signals.rs with the official writers.

Regenerate (from the repo root):

    bogieval fixture --out tests/data/formats/source.mcap --seed 7 --profile 0-50:117
    pip install -r tests/data/formats/requirements-mcap.txt
    python3 tests/data/formats/generate_mcap.py

Every file is made from ONE source recording, `source.mcap` (bogieval's own layout: four
acceleration topics of JSON blocks, 256 samples at 2048 Hz, m/s^2; GPS speed 1 Hz, km/h; log
times from 0). Each output topic holds one source channel, transformed as `expected_mcap.json`
says, so the Rust test can recompute every value exactly:

    file value = sign * (source value / divisor)        (IEEE f64, then f32 where the field is)

Times: the source's times plus T0 = 1.7e18 ns (a real epoch time). Blocks are stamped with
their first sample's time; one-sample messages (sensor_msgs/Imu) with
T0 + (i * 10^9 + 1024) // 2048 for sample i; log_time is set later than the stamp (a logger
receives a block after it is complete) wherever the message has a stamp, so a reader that
took log_time would be caught.

Files:
  ros2_blocks.mcap   ROS 2 (CDR) blocks with std_msgs/Header: a custom AccelBlock with a
                     `sample_rate` field and `float32[] data`, and (frame2) a RawBlock without
                     a rate field; GPS as std_msgs/Float64 in m/s (no header: log_time).
                     axle1 in g, sign flipped, with channel metadata unit=g.
  ros2_imu.mcap      sensor_msgs/msg/Imu, one message per sample, 2 s (samples 40960-45055)
                     of axle1 (upside down: sign -1) and frame1; GPS as
                     geometry_msgs/TwistStamped (twist.linear.x, m/s).
  protobuf.mcap      protobuf with the FileDescriptorSet embedded: AccelBlock
                     {google.protobuf.Timestamp timestamp, float sampling_frequency,
                     repeated float samples}; frames in g, frame2 sign flipped; GPS as
                     Gnss {timestamp, latitude, longitude, Ground ground {speed_knots}}.
  json_other.mcap    JSON in other layouts: axle1 `accel.z` blocks in g (schema `unit`),
                     header.stamp and a top-level `sampling_rate`; axle2 schemaless
                     `{"timestamp": {"sec", "nsec"}, "values": [...]}` without a rate; frames
                     `{"stamp_ns", "sample_rate_hz", "values"}`; speed `gnss.speed_kmh` by log_time.
"""
import json
import os

from formats_source import read_blocks
from mcap.writer import CompressionType, Writer as McapWriter
from mcap_protobuf.writer import Writer as ProtobufWriter
from mcap_ros2.writer import Writer as Ros2Writer
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, timestamp_pb2

HERE = os.path.dirname(os.path.abspath(__file__))
T0 = 1_700_000_000_000_000_000
RATE = 2048
G = 9.80665
LATENCY = 130_000_000  # log_time after a block's stamp, ns
CHUNK = 128 << 10  # chunk size, bytes (several chunks per file, for the damaged-chunk tests)
ACCEL = ["axle1", "axle2", "frame1", "frame2"]


def load_source():
    """Blocks per channel [(t0_ns, [values])] and speed [(log_time, kmh)] of source.mcap."""
    blocks, speed = read_blocks(os.path.join(HERE, "source.mcap"))
    return blocks, speed


def conv(v, sign, divisor):
    return sign * (v / divisor)


def split(ns):
    return ns // 1_000_000_000, ns % 1_000_000_000


def sample_ns(i):
    return T0 + (i * 1_000_000_000 + RATE // 2) // RATE


HEADER_DEFS = """================================================================================
MSG: std_msgs/Header
# Standard metadata for higher-level stamped data types.
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""

ACCEL_BLOCK = """# One block of accelerometer samples, the first at header.stamp.
uint8 AXIS_Z=2
std_msgs/Header header
float32 sample_rate   # Hz
float32[] data        # acceleration
""" + HEADER_DEFS

RAW_BLOCK = """# Samples without a rate: the reader must tell it from the stamps.
std_msgs/Header header
float32[] data
""" + HEADER_DEFS

FLOAT64 = "float64 data\n"

VECTOR3 = """================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""

IMU = """# This is a message to hold data from an IMU (Inertial Measurement Unit)
std_msgs/Header header

geometry_msgs/Quaternion orientation
float64[9] orientation_covariance # Row major about x, y, z axes

geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance # Row major about x, y, z axes

geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance # Row major x, y z
""" + HEADER_DEFS + """================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
""" + VECTOR3

TWIST_STAMPED = """std_msgs/Header header
Twist twist
""" + HEADER_DEFS + """================================================================================
MSG: geometry_msgs/Twist
Vector3  linear
Vector3  angular
""" + VECTOR3


def ros2_channel(w, topic, schema, metadata):
    """Register a ROS 2 channel with metadata (the Writer's own registration has none)."""
    cid = w._writer.register_channel(topic=topic, message_encoding="cdr",
                                     schema_id=schema.id, metadata=metadata)
    w._channel_ids[topic] = cid


def write_ros2_blocks(blocks, speed, exp):
    path = os.path.join(HERE, "ros2_blocks.mcap")
    topics = {
        "axle1": ("/bogie/axlebox1/accel", -1.0, G, {"unit": "g"}),
        "axle2": ("/bogie/axlebox2/accel", 1.0, 1.0, {}),
        "frame1": ("/bogie/frame1/accel", 1.0, 1.0, {}),
        "frame2": ("/bogie/frame2/raw", 1.0, 1.0, {}),
    }
    with open(path, "wb") as f:
        w = Ros2Writer(f, chunk_size=CHUNK, compression=CompressionType.ZSTD)
        block = w.register_msgdef("bogie_msgs/msg/AccelBlock", ACCEL_BLOCK)
        raw = w.register_msgdef("bogie_msgs/msg/RawBlock", RAW_BLOCK)
        f64 = w.register_msgdef("std_msgs/msg/Float64", FLOAT64)
        for c, (topic, _, _, meta) in topics.items():
            ros2_channel(w, topic, raw if c == "frame2" else block, meta)
        k = 0
        for i in range(len(blocks["axle1"])):
            for c in ACCEL:
                topic, sign, div, _ = topics[c]
                t0, vals = blocks[c][i]
                sec, nsec = split(T0 + t0)
                msg = {"header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": c},
                       "data": [conv(v, sign, div) for v in vals]}
                if c != "frame2":
                    msg["sample_rate"] = float(RATE)
                # Receive jitter on log_time only: the stamps are the truth.
                log = T0 + t0 + LATENCY + (k * 7919) % 3_000_000
                w.write_message(topic, raw if c == "frame2" else block, msg, log_time=log,
                                sequence=k)
                k += 1
            while speed and speed[0][0] <= blocks["axle1"][i][0]:
                t, kmh = speed.pop(0)
                w.write_message("/gps/speed", f64, {"data": kmh / 3.6}, log_time=T0 + t)
        w.finish()
    fields = [
        dict(topic=topics[c][0], field="data", source=c, sign=topics[c][1], divisor=topics[c][2],
             dtype="f32", shape="block", time="stamp",
             rate_field=None if c == "frame2" else "sample_rate",
             unit="g" if c == "axle1" else None)
        for c in ACCEL
    ] + [dict(topic="/gps/speed", field="data", source="speed", sign=1.0, divisor=3.6,
              dtype="f64", shape="stamped", time="log_time", rate_field=None, unit=None)]
    exp["ros2_blocks.mcap"] = dict(fields=fields, slice=None, encoding="ros2msg/cdr")


def write_ros2_imu(blocks, speed, exp):
    path = os.path.join(HERE, "ros2_imu.mcap")
    first, n = 40960, 4096  # 20 s to 22 s
    per = 256
    with open(path, "wb") as f:
        w = Ros2Writer(f, compression=CompressionType.ZSTD)
        imu = w.register_msgdef("sensor_msgs/msg/Imu", IMU)
        twist = w.register_msgdef("geometry_msgs/msg/TwistStamped", TWIST_STAMPED)
        zero9 = [0.0] * 9
        kgps = 0
        for i in range(first, first + n):
            t = sample_ns(i)
            sec, nsec = split(t)
            for c, topic, sign in [("axle1", "/bogie/axlebox1/imu", -1.0),
                                   ("frame1", "/bogie/frame1/imu", 1.0)]:
                v = blocks[c][i // per][1][i % per]
                msg = {"header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": topic[1:]},
                       "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                       "orientation_covariance": [-1.0] + [0.0] * 8,
                       "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0},
                       "angular_velocity_covariance": zero9,
                       "linear_acceleration": {"x": 0.0, "y": 0.0, "z": conv(v, sign, 1.0)},
                       "linear_acceleration_covariance": zero9}
                w.write_message(topic, imu, msg, log_time=t + 2_000_000)
            while kgps < len(speed) and T0 + speed[kgps][0] <= t:
                ts, kmh = speed[kgps]
                if ts >= (first * 1_000_000_000) // RATE:
                    s2, n2 = split(T0 + ts)
                    w.write_message("/gps/velocity", twist, {
                        "header": {"stamp": {"sec": s2, "nanosec": n2}, "frame_id": "gps"},
                        "twist": {"linear": {"x": kmh / 3.6, "y": 0.0, "z": 0.0},
                                  "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}},
                        log_time=T0 + ts + 50_000_000)
                kgps += 1
        w.finish()
    fields = [
        dict(topic="/bogie/axlebox1/imu", field="linear_acceleration.z", source="axle1",
             sign=-1.0, divisor=1.0, dtype="f64", shape="stamped", time="stamp",
             rate_field=None, unit=None),
        dict(topic="/bogie/frame1/imu", field="linear_acceleration.z", source="frame1",
             sign=1.0, divisor=1.0, dtype="f64", shape="stamped", time="stamp",
             rate_field=None, unit=None),
        dict(topic="/gps/velocity", field="twist.linear.x", source="speed", sign=1.0,
             divisor=3.6, dtype="f64", shape="stamped", time="stamp", rate_field=None,
             unit=None),
    ]
    exp["ros2_imu.mcap"] = dict(fields=fields, slice=[first, first + n], encoding="ros2msg/cdr")


def proto_classes():
    fdp = descriptor_pb2.FileDescriptorProto()
    fdp.name = "bogie/sensors.proto"
    fdp.package = "bogie.proto"
    fdp.syntax = "proto3"
    fdp.dependency.append("google/protobuf/timestamp.proto")
    T = descriptor_pb2.FieldDescriptorProto

    def msg(name, fields):
        m = fdp.message_type.add()
        m.name = name
        for num, (fname, ftype, label, tname) in enumerate(fields, start=1):
            fd = m.field.add()
            fd.name, fd.number, fd.type, fd.label = fname, num, ftype, label
            if tname:
                fd.type_name = tname

    opt, rep = T.LABEL_OPTIONAL, T.LABEL_REPEATED
    msg("AccelBlock", [("timestamp", T.TYPE_MESSAGE, opt, ".google.protobuf.Timestamp"),
                       ("frame_id", T.TYPE_STRING, opt, None),
                       ("sampling_frequency", T.TYPE_FLOAT, opt, None),
                       ("samples", T.TYPE_FLOAT, rep, None)])
    msg("Ground", [("speed_knots", T.TYPE_DOUBLE, opt, None),
                   ("course_deg", T.TYPE_DOUBLE, opt, None)])
    msg("Gnss", [("timestamp", T.TYPE_MESSAGE, opt, ".google.protobuf.Timestamp"),
                 ("latitude", T.TYPE_DOUBLE, opt, None),
                 ("longitude", T.TYPE_DOUBLE, opt, None),
                 ("ground", T.TYPE_MESSAGE, opt, ".bogie.proto.Ground"),
                 ("satellites", T.TYPE_UINT32, opt, None)])
    pool = descriptor_pool.DescriptorPool()
    tsp = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(tsp)
    pool.Add(tsp)
    pool.Add(fdp)
    get = lambda n: message_factory.GetMessageClass(pool.FindMessageTypeByName(n))
    return get("bogie.proto.AccelBlock"), get("bogie.proto.Gnss")


def write_protobuf(blocks, speed, exp):
    AccelBlock, Gnss = proto_classes()
    path = os.path.join(HERE, "protobuf.mcap")
    topics = {
        "axle1": ("/sensors/axle1", 1.0, 1.0),
        "axle2": ("/sensors/axle2", 1.0, 1.0),
        "frame1": ("/sensors/frame1", 1.0, G),
        "frame2": ("/sensors/frame2", -1.0, G),
    }
    with open(path, "wb") as f:
        w = ProtobufWriter(f, chunk_size=CHUNK, compression=CompressionType.LZ4)
        for i in range(len(blocks["axle1"])):
            for c in ACCEL:
                topic, sign, div = topics[c]
                t0, vals = blocks[c][i]
                m = AccelBlock()
                m.timestamp.seconds, m.timestamp.nanos = split(T0 + t0)
                m.frame_id = c
                m.sampling_frequency = RATE
                m.samples.extend(conv(v, sign, div) for v in vals)
                w.write_message(topic, m, log_time=T0 + t0 + LATENCY, publish_time=T0 + t0)
            while speed and speed[0][0] <= blocks["axle1"][i][0]:
                t, kmh = speed.pop(0)
                g = Gnss()
                g.timestamp.seconds, g.timestamp.nanos = split(T0 + t)
                g.latitude, g.longitude = 52.1, 8.6 + t * 1e-12
                g.ground.speed_knots = kmh / 1.852
                g.ground.course_deg = 90.0
                g.satellites = 9
                w.write_message("/gnss", g, log_time=T0 + t + 80_000_000,
                                publish_time=T0 + t + 80_000_000)
        w.finish()
    fields = [
        dict(topic=topics[c][0], field="samples", source=c, sign=topics[c][1],
             divisor=topics[c][2], dtype="f32", shape="block", time="stamp",
             rate_field="sampling_frequency", unit=None)
        for c in ACCEL
    ] + [dict(topic="/gnss", field="ground.speed_knots", source="speed", sign=1.0,
              divisor=1.852, dtype="f64", shape="stamped", time="stamp", rate_field=None,
              unit=None)]
    exp["protobuf.mcap"] = dict(fields=fields, slice=None, encoding="protobuf/protobuf")


AXLE1_SCHEMA = {
    "type": "object",
    "properties": {
        "header": {"type": "object", "properties": {
            "stamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nanosec": {"type": "integer"}}},
            "frame_id": {"type": "string"}}},
        "sampling_rate": {"type": "number", "description": "Hz"},
        "accel": {"type": "object", "properties": {
            "z": {"type": "array", "items": {"type": "number"}, "unit": "g"}}},
    },
}
FRAME_SCHEMA = {
    "type": "object",
    "properties": {"stamp_ns": {"type": "integer"}, "sample_rate_hz": {"type": "number"},
                   "values": {"type": "array", "items": {"type": "number"}}},
}
SPEED_SCHEMA = {
    "type": "object",
    "properties": {"gnss": {"type": "object", "properties": {
        "speed_kmh": {"type": "number", "unit": "km/h"}, "fix": {"type": "integer"}}}},
}


def write_json(blocks, speed, exp):
    path = os.path.join(HERE, "json_other.mcap")
    with open(path, "wb") as f:
        w = McapWriter(f, chunk_size=CHUNK, compression=CompressionType.ZSTD)
        w.start(profile="", library="bogieval generate_mcap.py")
        sid = lambda name, s: w.register_schema(name, "jsonschema", json.dumps(s).encode())
        a1 = sid("rig.Axle", AXLE1_SCHEMA)
        fr = sid("rig.Frame", FRAME_SCHEMA)
        sp = sid("rig.Gnss", SPEED_SCHEMA)
        ch = {
            "axle1": w.register_channel("/rig/axle1", "json", a1),
            "axle2": w.register_channel("/rig/axle2", "json", 0),
            "frame1": w.register_channel("/rig/frame1", "json", fr),
            "frame2": w.register_channel("/rig/frame2", "json", fr),
        }
        gps = w.register_channel("/rig/gnss", "json", sp)
        for i in range(len(blocks["axle1"])):
            for c in ACCEL:
                t0, vals = blocks[c][i]
                t = T0 + t0
                sec, nsec = split(t)
                if c == "axle1":
                    m = {"header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": "a1"},
                         "sampling_rate": RATE, "accel": {"z": [conv(v, 1.0, G) for v in vals]}}
                elif c == "axle2":
                    m = {"values": vals, "timestamp": {"sec": sec, "nsec": nsec}}
                else:
                    m = {"sample_rate_hz": RATE, "stamp_ns": t, "values": vals}
                w.add_message(ch[c], log_time=t + LATENCY, data=json.dumps(m).encode(),
                              publish_time=t)
            while speed and speed[0][0] <= blocks["axle1"][i][0]:
                t, kmh = speed.pop(0)
                w.add_message(gps, log_time=T0 + t, publish_time=T0 + t,
                              data=json.dumps({"gnss": {"fix": 3, "speed_kmh": kmh}}).encode())
        w.finish()
    fields = [
        dict(topic="/rig/axle1", field="accel.z", source="axle1", sign=1.0, divisor=G,
             dtype="f64", shape="block", time="stamp", rate_field="sampling_rate", unit="g"),
        dict(topic="/rig/axle2", field="values", source="axle2", sign=1.0, divisor=1.0,
             dtype="f64", shape="block", time="stamp", rate_field=None, unit=None),
        dict(topic="/rig/frame1", field="values", source="frame1", sign=1.0, divisor=1.0,
             dtype="f64", shape="block", time="stamp", rate_field="sample_rate_hz", unit=None),
        dict(topic="/rig/frame2", field="values", source="frame2", sign=1.0, divisor=1.0,
             dtype="f64", shape="block", time="stamp", rate_field="sample_rate_hz", unit=None),
        dict(topic="/rig/gnss", field="gnss.speed_kmh", source="speed", sign=1.0, divisor=1.0,
             dtype="f64", shape="stamped", time="log_time", rate_field=None, unit="km/h"),
    ]
    exp["json_other.mcap"] = dict(fields=fields, slice=None, encoding="jsonschema/json")


def main():
    blocks, speed = load_source()
    exp = {"t0_ns": T0, "rate_hz": RATE, "g": G}
    write_ros2_blocks(blocks, list(speed), exp)
    write_ros2_imu(blocks, list(speed), exp)
    write_protobuf(blocks, list(speed), exp)
    write_json(blocks, list(speed), exp)
    with open(os.path.join(HERE, "expected_mcap.json"), "w") as f:
        json.dump(exp, f, indent=1, sort_keys=True)
        f.write("\n")
    for name in sorted(k for k in exp if k.endswith(".mcap")):
        print(f"{name}: {os.path.getsize(os.path.join(HERE, name))} bytes")


if __name__ == "__main__":
    main()
