//! Ingest speed (DESIGN section 9): a recording of 4 x 2048 Hz written as zstd MCAP by our
//! writer in memory, then read.
//!
//! `BOGIEVAL_BENCH_MINUTES` sets the length (default 10; 60 for the 1 h target). Benches:
//! - `mcap_messagestream_floor`: mcap's `MessageStream` over the file, touching each payload
//!   (decompression and record parsing only: the floor);
//! - `serde_json_typed_1thread`: typed serde_json parsing of every block, one thread (the
//!   straightforward way, for comparison);
//! - `block_parser_1thread`: bogieval's own block parser (`ingest::json::parse_accel`) over
//!   every acceleration payload, already decompressed, one thread;
//! - `read`: `ingest::mcap::read`, the full reader (dedicated parser, rayon batches, grid).
//!
//! Group `signals_<m>min`: the same four channels in the layouts of `tests/data/formats/`
//! (`tests/support/mcap_layouts.rs`), zstd chunks, read as signal files
//! (`ingest::mcap::open_signals` and `read` of the four acceleration fields into a sink that
//! counts): ROS 2 CDR `float32[]` blocks, protobuf blocks, JSON blocks, and sensor_msgs/Imu one
//! message per sample (that one for at most 2 min: an hour of it is 29.5 M messages, about
//! 10 GB of CDR). Each with its `_floor` (mcap's `MessageStream` touching every payload), and
//! for protobuf `dynamicmessage_1thread`: prost-reflect's `DynamicMessage::decode` of every
//! payload, already decompressed (the way the reader does not take).

use bogieval::ingest::json::parse_accel;
use bogieval::ingest::mcap::{self as imcap, McapWriteOptions};
use bogieval::{Config, PerChannel, Recording};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::io::Cursor;

#[path = "../tests/support/mcap_layouts.rs"]
mod layouts;

fn synth(minutes: f64) -> Recording {
    let rate = 2048.0;
    let n = (minutes * 60.0 * rate) as usize;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let accel = PerChannel::from_fn(|c| {
        (0..n)
            .map(|i| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = i as f64 / rate;
                let v = (1.0 + c.index() as f64) * (2.0 * std::f64::consts::PI * 11.0 * t).sin()
                    + 0.8 * noise;
                // 0.1 mm/s^2 resolution, as a logger's ADC gives
                ((v * 1e4).round() / 1e4) as f32
            })
            .collect()
    });
    Recording {
        source: "bench".into(),
        sample_rate_hz: rate,
        t0_abs_ns: 1_700_000_000_000_000_000,
        accel,
        speed: (0..(minutes * 600.0) as usize)
            .map(|k| bogieval::recording::SpeedSample {
                t_s: k as f64 * 0.1,
                speed_kmh: 100.0,
            })
            .collect(),
        ..Default::default()
    }
}

#[derive(serde::Deserialize)]
#[allow(dead_code)]
struct Block {
    t0_ns: u64,
    rate_hz: f64,
    values: Vec<f64>,
}

fn bench(c: &mut Criterion) {
    let minutes: f64 = std::env::var("BOGIEVAL_BENCH_MINUTES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let rec = synth(minutes);
    let mut buf = Cursor::new(Vec::new());
    imcap::write(&rec, &mut buf, &McapWriteOptions::default()).unwrap();
    let bytes = buf.into_inner();
    let payload: usize = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().data.len())
        .sum();
    let samples = rec.len() * 4;
    drop(rec);
    eprintln!(
        "{minutes} min: {samples} samples, file {:.1} MB (zstd), JSON payload {:.1} MB",
        bytes.len() as f64 / 1e6,
        payload as f64 / 1e6
    );
    let cfg = Config::default();
    let mut g = c.benchmark_group(format!("ingest_{minutes}min"));
    g.sample_size(10);
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("mcap_messagestream_floor", |b| {
        b.iter(|| {
            let mut sum = 0usize;
            for m in mcap::MessageStream::new(&bytes).unwrap() {
                sum += m.unwrap().data.len();
            }
            black_box(sum)
        })
    });
    g.bench_function("serde_json_typed_1thread", |b| {
        b.iter(|| {
            let mut sum = 0usize;
            for m in mcap::MessageStream::new(&bytes).unwrap() {
                let m = m.unwrap();
                if m.channel.topic.starts_with("/accel/") {
                    let blk: Block = serde_json::from_slice(&m.data).unwrap();
                    sum += blk.values.len();
                }
            }
            black_box(sum)
        })
    });
    // The file as written (shortest f32 digits), and the same samples at a logger's 1 mm/s^2
    // resolution (what the fixtures and most loggers write: "-0.199").
    let accel_payloads = |bytes: &[u8]| -> Vec<Vec<u8>> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .filter(|m| m.channel.topic.starts_with("/accel/"))
            .map(|m| m.data.into_owned())
            .collect()
    };
    let mut rec3 = synth(minutes);
    for c in bogieval::CHANNELS {
        for v in rec3.accel.get_mut(c) {
            *v = (*v * 1000.0).round() / 1000.0;
        }
    }
    let mut buf3 = Cursor::new(Vec::new());
    imcap::write(&rec3, &mut buf3, &McapWriteOptions::default()).unwrap();
    drop(rec3);
    for (name, payloads) in [
        ("block_parser_1thread", accel_payloads(&bytes)),
        (
            "block_parser_1thread_3_decimals",
            accel_payloads(buf3.get_ref()),
        ),
    ] {
        g.bench_function(name, |b| {
            let mut out = Vec::new();
            b.iter(|| {
                let mut sum = 0usize;
                for p in &payloads {
                    out.clear();
                    parse_accel(p, 1.0, &mut out).unwrap();
                    sum += out.len();
                }
                black_box(sum)
            })
        });
    }
    g.bench_function("read", |b| {
        b.iter(|| {
            let r = imcap::read(&bytes, "bench.mcap", &cfg.channels, true).unwrap();
            black_box(r.len())
        })
    });
    g.finish();
}

/// Counts the samples handed over.
struct Count(u64);

impl bogieval::ingest::source::PieceSink for Count {
    fn piece(
        &mut self,
        _: usize,
        p: bogieval::ingest::source::Piece<'_>,
    ) -> Result<(), bogieval::ingest::IngestError> {
        use bogieval::ingest::source::Piece;
        self.0 += match p {
            Piece::Block { values, .. } | Piece::Stamped { values, .. } => values.len() as u64,
        };
        Ok(())
    }
}

fn bench_signals(c: &mut Criterion) {
    use bogieval::ingest::source::SignalFile;
    use layouts::Kind;
    let minutes: f64 = std::env::var("BOGIEVAL_BENCH_MINUTES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut g = c.benchmark_group(format!("signals_{minutes}min"));
    g.sample_size(10);
    for (kind, name) in [
        (Kind::Ros2Blocks, "ros2_blocks"),
        (Kind::ProtobufBlocks, "protobuf_blocks"),
        (Kind::JsonBlocks, "json_blocks"),
        (Kind::Ros2Imu, "ros2_imu"),
    ] {
        let m = if kind == Kind::Ros2Imu {
            minutes.min(2.0)
        } else {
            minutes
        };
        let bytes = layouts::write(kind, m * 60.0, true);
        let messages = mcap::MessageStream::new(&bytes).unwrap().count();
        eprintln!(
            "{name}: {m} min, file {:.1} MB (zstd), {messages} messages",
            bytes.len() as f64 / 1e6
        );
        g.throughput(Throughput::Elements(messages as u64));
        g.bench_function(format!("{name}_{m}min_floor"), |b| {
            b.iter(|| {
                let mut sum = 0usize;
                for msg in mcap::MessageStream::new(&bytes).unwrap() {
                    sum += msg.unwrap().data.len();
                }
                black_box(sum)
            })
        });
        g.bench_function(format!("{name}_{m}min_read"), |b| {
            b.iter(|| {
                let f = imcap::open_signals(&bytes, "bench.mcap").unwrap();
                let wanted: Vec<usize> = layouts::TOPICS
                    .iter()
                    .map(|t| {
                        f.signals()
                            .iter()
                            .position(|s| &s.name == t && s.field.as_deref() == Some(kind.field()))
                            .unwrap()
                    })
                    .collect();
                let mut sink = Count(0);
                f.read(&wanted, &mut sink).unwrap();
                black_box(sink.0)
            })
        });
        if kind == Kind::ProtobufBlocks {
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            let schema = summary.schemas.values().next().unwrap().clone();
            let pool = prost_reflect::DescriptorPool::decode(&schema.data[..]).unwrap();
            let desc = pool.get_message_by_name(&schema.name).unwrap();
            let payloads: Vec<Vec<u8>> = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(|m| m.unwrap().data.into_owned())
                .collect();
            g.bench_function(format!("{name}_{m}min_dynamicmessage_1thread"), |b| {
                b.iter(|| {
                    let mut n = 0usize;
                    for p in &payloads {
                        let d =
                            prost_reflect::DynamicMessage::decode(desc.clone(), &p[..]).unwrap();
                        n += d.fields().count();
                    }
                    black_box(n)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, bench_signals);
criterion_main!(benches);
