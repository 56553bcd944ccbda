//! A TDMS segment's raw data, chunk by chunk, into [`Piece::Block`]s of the wanted channels.
//!
//! A segment's raw data is one or more chunks of the same layout ([`Segment::chunk_bytes`]
//! each). Non-interleaved, a chunk holds each channel's values in a run, channel after channel;
//! interleaved, it holds rows of one value per channel. Within a chunk the wanted channels are
//! delivered in windows of at most [`WINDOW`] values that cover the same stretch of time, so a
//! long segment never fills a buffer larger than that and the channels progress together.

use super::meta::Segment;
use super::value::decode;
use crate::IngestError;
use crate::source::{Piece, PieceSink};

/// Values per delivered piece at most.
pub(super) const WINDOW: usize = 16_384;

/// A wanted channel's clock and buffer while reading.
#[derive(Debug, Clone, Default)]
pub(super) struct Chan {
    /// Index into the `wanted` slice given to `read`.
    pub wanted: usize,
    /// Time of the first sample since the clock (re)started, ns on the file's clock.
    pub base_ns: i128,
    /// Sample interval, ns.
    pub step_ns: f64,
    pub rate_hz: f64,
    /// Samples delivered since `base_ns`.
    pub counted: u64,
    pub buf: Vec<f64>,
}

impl Chan {
    fn emit(&mut self, sink: &mut dyn PieceSink) -> Result<(), IngestError> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let t_ns = self.base_ns + (self.counted as f64 * self.step_ns).round() as i128;
        sink.piece(
            self.wanted,
            Piece::Block {
                t_ns,
                rate_hz: self.rate_hz,
                values: &self.buf,
            },
        )?;
        self.counted += self.buf.len() as u64;
        self.buf.clear();
        Ok(())
    }
}

/// How much of a segment's raw data is there: complete chunks, and the values per entry of a
/// last partial chunk (empty when there is none).
pub(super) struct Extent {
    pub chunks: u64,
    pub tail: Vec<u64>,
}

/// What the segment's raw data holds, given its length.
pub(super) fn extent(seg: &Segment) -> Extent {
    let len = (seg.raw_end - seg.raw_start) as u64;
    if seg.chunk_bytes == 0 {
        return Extent {
            chunks: 0,
            tail: Vec::new(),
        };
    }
    let chunks = len / seg.chunk_bytes;
    let rem = len % seg.chunk_bytes;
    let mut tail = Vec::new();
    if rem > 0 {
        if seg.interleaved {
            let row: u64 = seg
                .entries
                .iter()
                .map(|e| e.1.dtype.size().unwrap_or(0) as u64)
                .sum();
            let rows = rem / row.max(1);
            tail = seg.entries.iter().map(|_| rows).collect();
        } else {
            tail = seg
                .entries
                .iter()
                .map(|&(_, ix, off)| {
                    let have = rem.saturating_sub(off).min(ix.bytes);
                    match ix.dtype.size() {
                        Some(s) => have / s as u64,
                        // A string run is usable only whole (and is never a signal).
                        None => u64::from(have == ix.bytes) * ix.count,
                    }
                })
                .collect();
        }
    }
    Extent { chunks, tail }
}

/// Deliver the wanted channels' data of one segment. `chans[id]` is the reading state of
/// object `id` when it is wanted. `true` when the raw data ended in a partial chunk.
pub(super) fn deliver(
    seg: &Segment,
    bytes: &[u8],
    chans: &mut [Option<Chan>],
    sink: &mut dyn PieceSink,
) -> Result<bool, IngestError> {
    let ext = extent(seg);
    let wanted: Vec<usize> = (0..seg.entries.len())
        .filter(|&e| {
            let (id, ix, _) = seg.entries[e];
            ix.dtype.numeric() && chans.get(id).is_some_and(|c| c.is_some())
        })
        .collect();
    let mut counts: Vec<u64> = seg.entries.iter().map(|e| e.1.count).collect();
    let mut chunk_at = seg.raw_start as u64;
    for k in 0..ext.chunks + u64::from(!ext.tail.is_empty()) {
        if k == ext.chunks {
            counts.clone_from(&ext.tail);
        }
        if !wanted.is_empty() {
            chunk(seg, bytes, chunk_at as usize, &counts, &wanted, chans, sink)?;
        }
        chunk_at += seg.chunk_bytes;
    }
    Ok(!ext.tail.is_empty())
}

fn chunk(
    seg: &Segment,
    bytes: &[u8],
    at: usize,
    counts: &[u64],
    wanted: &[usize],
    chans: &mut [Option<Chan>],
    sink: &mut dyn PieceSink,
) -> Result<(), IngestError> {
    let big = seg.big_endian;
    if seg.interleaved {
        let row: usize = seg
            .entries
            .iter()
            .map(|e| e.1.dtype.size().unwrap_or(0))
            .sum();
        let rows = counts.first().copied().unwrap_or(0) as usize;
        let mut lo = 0;
        while lo < rows {
            let n = WINDOW.min(rows - lo);
            for &e in wanted {
                let (id, ix, off) = seg.entries[e];
                let Some(c) = chans[id].as_mut() else {
                    continue;
                };
                let start = at + lo * row + off as usize;
                decode(
                    ix.dtype,
                    big,
                    bytes.get(start..).unwrap_or_default(),
                    row,
                    n,
                    &mut c.buf,
                );
                c.emit(sink)?;
            }
            lo += n;
        }
        return Ok(());
    }
    // Windows that cover the same fraction of the chunk in every wanted channel.
    let windows = wanted
        .iter()
        .map(|&e| counts[e].div_ceil(WINDOW as u64))
        .max()
        .unwrap_or(0);
    for w in 0..windows {
        for &e in wanted {
            let (id, ix, off) = seg.entries[e];
            let Some(c) = chans[id].as_mut() else {
                continue;
            };
            let size = ix.dtype.size().unwrap_or(1) as u64;
            let lo = counts[e] * w / windows;
            let hi = counts[e] * (w + 1) / windows;
            let start = at + (off + lo * size) as usize;
            decode(
                ix.dtype,
                big,
                bytes.get(start..).unwrap_or_default(),
                0,
                (hi - lo) as usize,
                &mut c.buf,
            );
            c.emit(sink)?;
        }
    }
    Ok(())
}
