//! Long MCAP files in the layouts of `tests/data/formats/` (ROS 2 CDR blocks, sensor_msgs/Imu
//! one message per sample, protobuf blocks, JSON blocks), for the benches and the memory test:
//! the schemas are taken from the committed files (written by the official writers), the
//! payloads are encoded here in the same layout, four channels at 2048 Hz.
//!
//! Shared by `benches/ingest.rs` and `tests/ingest_mcap_signals_memory.rs` through `#[path]`.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Cursor;

/// The layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Ros2Blocks,
    Ros2Imu,
    ProtobufBlocks,
    JsonBlocks,
}

impl Kind {
    /// The committed file whose schema is used, and the schema's name.
    fn schema_source(self) -> (&'static str, &'static str) {
        match self {
            Kind::Ros2Blocks => ("ros2_blocks.mcap", "bogie_msgs/msg/AccelBlock"),
            Kind::Ros2Imu => ("ros2_imu.mcap", "sensor_msgs/msg/Imu"),
            Kind::ProtobufBlocks => ("protobuf.mcap", "bogie.proto.AccelBlock"),
            Kind::JsonBlocks => ("json_other.mcap", "rig.Axle"),
        }
    }

    fn message_encoding(self) -> &'static str {
        match self {
            Kind::Ros2Blocks | Kind::Ros2Imu => "cdr",
            Kind::ProtobufBlocks => "protobuf",
            Kind::JsonBlocks => "json",
        }
    }

    /// The field that holds the acceleration.
    pub fn field(self) -> &'static str {
        match self {
            Kind::Ros2Blocks => "data",
            Kind::Ros2Imu => "linear_acceleration.z",
            Kind::ProtobufBlocks => "samples",
            Kind::JsonBlocks => "accel.z",
        }
    }
}

/// The four topics.
pub const TOPICS: [&str; 4] = ["/a/axle1", "/a/axle2", "/a/frame1", "/a/frame2"];

const RATE: u64 = 2048;
const BLOCK: usize = 256;
const T0: u64 = 1_700_000_000_000_000_000;

fn schema(kind: Kind) -> (String, String, Vec<u8>) {
    let (file, name) = kind.schema_source();
    let path = format!("{}/tests/data/formats/{file}", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).expect("committed test file");
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let s = summary
        .schemas
        .values()
        .find(|s| s.name == name)
        .expect("schema in the committed file");
    (s.name.clone(), s.encoding.clone(), s.data.to_vec())
}

/// Sample `i` of channel `c`: a sine plus hash noise, at 0.1 mm/s^2 resolution, as f32.
pub fn value(c: usize, i: usize) -> f32 {
    let h = (i as u64 ^ (c as u64) << 40).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40;
    let noise = h as f64 / (1u64 << 24) as f64 - 0.5;
    let t = i as f64 / RATE as f64;
    let v = (1.0 + c as f64) * (2.0 * std::f64::consts::PI * 11.0 * t).sin() + 0.8 * noise;
    ((v * 1e4).round() / 1e4) as f32
}

fn t_ns(i: usize) -> u64 {
    T0 + (i as u64 * 1_000_000_000 + RATE / 2) / RATE
}

/// A little CDR writer (alignment counted from the end of the 4-byte header).
struct Cdr(Vec<u8>);

impl Cdr {
    fn new(buf: &mut Vec<u8>) -> Cdr {
        buf.clear();
        buf.extend_from_slice(&[0, 1, 0, 0]);
        Cdr(std::mem::take(buf))
    }
    fn pad(&mut self, a: usize) {
        while !(self.0.len() - 4).is_multiple_of(a) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.pad(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.pad(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.pad(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn header(&mut self, t: u64, frame: &str) {
        self.u32((t / 1_000_000_000) as u32);
        self.u32((t % 1_000_000_000) as u32);
        self.u32(frame.len() as u32 + 1);
        self.0.extend_from_slice(frame.as_bytes());
        self.0.push(0);
    }
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Write `seconds` of the four channels in layout `kind`, in 1 MiB chunks, zstd-compressed
/// or not.
pub fn write(kind: Kind, seconds: f64, zstd: bool) -> Vec<u8> {
    let (name, enc, data) = schema(kind);
    let mut out = Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(zstd.then_some(mcap::Compression::Zstd))
        .chunk_size(Some(1 << 20))
        .create(&mut out)
        .unwrap();
    let sid = w.add_schema(&name, &enc, &data).unwrap();
    let meta = BTreeMap::new();
    let ids: Vec<u16> = TOPICS
        .iter()
        .map(|t| {
            w.add_channel(sid, t, kind.message_encoding(), &meta)
                .unwrap()
        })
        .collect();
    let n = (seconds * RATE as f64) as usize;
    let mut buf = Vec::new();
    let mut seq = 0u32;
    let per = if kind == Kind::Ros2Imu { 1 } else { BLOCK };
    let mut i = 0;
    while i + per <= n {
        for (c, &id) in ids.iter().enumerate() {
            let t = t_ns(i);
            let payload = match kind {
                Kind::Ros2Blocks => {
                    let mut m = Cdr::new(&mut buf);
                    m.header(t, "axle");
                    m.f32(RATE as f32);
                    m.u32(per as u32);
                    for k in i..i + per {
                        m.f32(value(c, k));
                    }
                    m.0
                }
                Kind::Ros2Imu => {
                    // header, orientation, its covariance, angular velocity, its covariance,
                    // linear acceleration (z = the sample), its covariance.
                    let mut m = Cdr::new(&mut buf);
                    m.header(t, "bogie/axlebox1/imu");
                    for x in [0.0, 0.0, 0.0, 1.0] {
                        m.f64(x);
                    }
                    for k in 0..9 {
                        m.f64(if k == 0 { -1.0 } else { 0.0 });
                    }
                    for vector in 0..2 {
                        for axis in 0..3 {
                            let z = vector == 1 && axis == 2;
                            m.f64(if z { value(c, i) as f64 } else { 0.0 });
                        }
                        for _ in 0..9 {
                            m.f64(0.0);
                        }
                    }
                    m.0
                }
                Kind::ProtobufBlocks => {
                    let mut m = std::mem::take(&mut buf);
                    m.clear();
                    let mut ts = Vec::new();
                    varint(&mut ts, 0x08);
                    varint(&mut ts, t / 1_000_000_000);
                    varint(&mut ts, 0x10);
                    varint(&mut ts, t % 1_000_000_000);
                    m.push(0x0a);
                    varint(&mut m, ts.len() as u64);
                    m.extend_from_slice(&ts);
                    m.extend_from_slice(&[0x12, 4]);
                    m.extend_from_slice(b"axle");
                    m.push(0x1d);
                    m.extend_from_slice(&(RATE as f32).to_le_bytes());
                    m.push(0x22);
                    varint(&mut m, (per * 4) as u64);
                    for k in i..i + per {
                        m.extend_from_slice(&value(c, k).to_le_bytes());
                    }
                    m
                }
                Kind::JsonBlocks => {
                    use std::fmt::Write;
                    let mut s = String::with_capacity(per * 10);
                    write!(
                        s,
                        "{{\"header\":{{\"stamp\":{{\"sec\":{},\"nanosec\":{}}},\"frame_id\":\"a\"}},\"sampling_rate\":{RATE},\"accel\":{{\"z\":[",
                        t / 1_000_000_000,
                        t % 1_000_000_000
                    )
                    .unwrap();
                    for k in i..i + per {
                        if k > i {
                            s.push(',');
                        }
                        write!(s, "{}", value(c, k)).unwrap();
                    }
                    s.push_str("]}}");
                    s.into_bytes()
                }
            };
            seq += 1;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: seq,
                    log_time: t + 1_000_000,
                    publish_time: t,
                },
                &payload,
            )
            .unwrap();
            buf = payload;
        }
        i += per;
    }
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}
