//! MCAP writer in the default layout (used by the fixture generator and the round-trip tests).
//!
//! For each block index the four channels' blocks are written in channel order, then the speed
//! samples up to the block's end, so the file is in log-time order. Samples that are NaN in the
//! recording (gaps) are not written: a block ends before a NaN run and the next starts after it,
//! so a reader sees the gap again. Values are written as the shortest decimal that reads back to
//! the same f32.

use super::{ACCEL_SCHEMA, MESSAGE_ENCODING, SCHEMA_ENCODING, SPEED_SCHEMA};
use crate::IngestError;
use bogieval_core::channel::{CHANNELS, Channel};
use bogieval_core::config::ChannelsConfig;
use bogieval_core::recording::Recording;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{Seek, Write};

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum McapCompression {
    /// No compression.
    None,
    /// Zstandard (the mcap default).
    #[default]
    Zstd,
    /// LZ4 frames.
    Lz4,
}

/// Unit of the speed messages written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedUnit {
    /// `{"speed_kmh": v}`.
    #[default]
    Kmh,
    /// `{"speed_mps": v}`.
    Mps,
}

/// How [`write()`](fn@write) lays the file out.
#[derive(Debug, Clone, PartialEq)]
pub struct McapWriteOptions {
    /// Chunk compression (ignored when `chunked` is false: MCAP compresses only chunks).
    pub compression: McapCompression,
    /// Put messages in chunks.
    pub chunked: bool,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// Samples per block message.
    pub block_len_samples: usize,
    /// Write the summary section (repeated schemas/channels, statistics, chunk indexes) and
    /// summary offsets.
    pub with_summary: bool,
    /// Write message indexes after each chunk and chunk indexes in the summary.
    pub with_indexes: bool,
    /// Unit of the speed messages.
    pub speed_unit: SpeedUnit,
    /// One sample per message (`{"value"}`, timed by `log_time`) instead of blocks.
    pub one_sample_messages: bool,
    /// Topic names.
    pub channels: ChannelsConfig,
}

impl Default for McapWriteOptions {
    fn default() -> Self {
        McapWriteOptions {
            compression: McapCompression::Zstd,
            chunked: true,
            chunk_size: mcap::WriteOptions::DEFAULT_CHUNK_SIZE,
            block_len_samples: 256,
            with_summary: true,
            with_indexes: true,
            speed_unit: SpeedUnit::Kmh,
            one_sample_messages: false,
            channels: ChannelsConfig::default(),
        }
    }
}

const ACCEL_SCHEMA_JSON: &str = r#"{"type":"object","properties":{"t0_ns":{"type":"integer","description":"time of the first sample, ns"},"rate_hz":{"type":"number","description":"sample rate, Hz"},"values":{"type":"array","items":{"type":"number"},"description":"acceleration, m/s^2"}}}"#;
const SPEED_SCHEMA_JSON: &str = r#"{"type":"object","properties":{"speed_kmh":{"type":"number","description":"ground speed, km/h"},"speed_mps":{"type":"number","description":"ground speed, m/s"}}}"#;

fn topic(cfg: &ChannelsConfig, c: Channel) -> &str {
    match c {
        Channel::Axle1 => &cfg.axle1_topic,
        Channel::Axle2 => &cfg.axle2_topic,
        Channel::Frame1 => &cfg.frame1_topic,
        Channel::Frame2 => &cfg.frame2_topic,
    }
}

/// Write `rec` as MCAP. Sample `i` gets `t0_abs_ns + round(i * 1e9 / rate)`.
pub fn write(
    rec: &Recording,
    out: impl Write + Seek,
    opts: &McapWriteOptions,
) -> Result<(), IngestError> {
    let werr = |e: mcap::McapError| IngestError::Write {
        file: rec.source.clone(),
        message: e.to_string(),
    };
    if rec.sample_rate_hz.is_nan() || rec.sample_rate_hz <= 0.0 {
        return Err(IngestError::Write {
            file: rec.source.clone(),
            message: format!(
                "sample rate {} Hz, expected a positive rate",
                rec.sample_rate_hz
            ),
        });
    }
    let compression = match opts.compression {
        McapCompression::None => None,
        McapCompression::Zstd => Some(mcap::Compression::Zstd),
        McapCompression::Lz4 => Some(mcap::Compression::Lz4),
    };
    let wopts = mcap::WriteOptions::new()
        .compression(compression)
        .use_chunks(opts.chunked)
        .chunk_size(Some(opts.chunk_size))
        .library(concat!("bogieval/", env!("CARGO_PKG_VERSION")))
        .emit_summary_records(opts.with_summary)
        .emit_summary_offsets(opts.with_summary)
        .emit_message_indexes(opts.with_indexes)
        .emit_chunk_indexes(opts.with_indexes && opts.with_summary);
    let mut w = wopts.create(out).map_err(werr)?;
    let accel_schema = w
        .add_schema(ACCEL_SCHEMA, SCHEMA_ENCODING, ACCEL_SCHEMA_JSON.as_bytes())
        .map_err(werr)?;
    let speed_schema = w
        .add_schema(SPEED_SCHEMA, SCHEMA_ENCODING, SPEED_SCHEMA_JSON.as_bytes())
        .map_err(werr)?;
    let meta = BTreeMap::new();
    let mut ids = [0u16; 4];
    for c in CHANNELS {
        ids[c.index()] = w
            .add_channel(
                accel_schema,
                topic(&opts.channels, c),
                MESSAGE_ENCODING,
                &meta,
            )
            .map_err(werr)?;
    }
    let speed_id = w
        .add_channel(
            speed_schema,
            &opts.channels.speed_topic,
            MESSAGE_ENCODING,
            &meta,
        )
        .map_err(werr)?;
    let rate = rec.sample_rate_hz;
    let t_of = |i: usize| rec.t0_abs_ns + (i as f64 * 1e9 / rate).round() as u64;
    let n = rec.len();
    let bl = opts.block_len_samples.max(1);
    let mut seq = [0u32; 5];
    let mut buf = String::new();
    let mut sp = 0usize;
    let mut start = 0usize;
    while start < n || sp < rec.speed.len() {
        let end = (start + bl).min(n);
        for c in CHANNELS {
            let v = rec.accel.get(c);
            let mut i = start;
            while i < end {
                if v[i].is_nan() {
                    i += 1;
                    continue;
                }
                let j = (i..end).find(|&k| v[k].is_nan()).unwrap_or(end);
                if opts.one_sample_messages {
                    for (k, x) in v[i..j].iter().enumerate() {
                        buf.clear();
                        write!(buf, "{{\"value\":{x}}}").unwrap();
                        let t = t_of(i + k);
                        write_msg(&mut w, ids[c.index()], &mut seq[c.index()], t, &buf)
                            .map_err(werr)?;
                    }
                } else {
                    buf.clear();
                    let t = t_of(i);
                    write!(buf, "{{\"t0_ns\":{t},\"rate_hz\":{rate:?},\"values\":[").unwrap();
                    for (k, x) in v[i..j].iter().enumerate() {
                        if k > 0 {
                            buf.push(',');
                        }
                        write!(buf, "{x}").unwrap();
                    }
                    buf.push_str("]}");
                    write_msg(&mut w, ids[c.index()], &mut seq[c.index()], t, &buf)
                        .map_err(werr)?;
                }
                i = j;
            }
        }
        let t_end_s = if end >= n {
            f64::INFINITY
        } else {
            end as f64 / rate
        };
        while sp < rec.speed.len() && rec.speed[sp].t_s < t_end_s {
            let s = rec.speed[sp];
            let t_ns = rec.t0_abs_ns as f64 + s.t_s * 1e9;
            if t_ns < 0.0 {
                return Err(IngestError::Write {
                    file: rec.source.clone(),
                    message: format!(
                        "speed sample at t = {} s lies before log time 0 (t0_abs_ns = {})",
                        s.t_s, rec.t0_abs_ns
                    ),
                });
            }
            buf.clear();
            match opts.speed_unit {
                SpeedUnit::Kmh => write!(buf, "{{\"speed_kmh\":{:?}}}", s.speed_kmh).unwrap(),
                SpeedUnit::Mps => write!(buf, "{{\"speed_mps\":{:?}}}", s.speed_kmh / 3.6).unwrap(),
            }
            write_msg(&mut w, speed_id, &mut seq[4], t_ns.round() as u64, &buf).map_err(werr)?;
            sp += 1;
        }
        start = end;
    }
    w.finish().map_err(werr)?;
    Ok(())
}

fn write_msg<W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    channel_id: u16,
    seq: &mut u32,
    t: u64,
    payload: &str,
) -> mcap::McapResult<()> {
    *seq = seq.wrapping_add(1);
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id,
            sequence: *seq,
            log_time: t,
            publish_time: t,
        },
        payload.as_bytes(),
    )
}
