//! The record loop every MCAP reader here shares: mcap's sans-io `LinearReader` fed from the
//! caller's (memory-mapped) bytes, so a file reads without a summary or index and stops cleanly
//! at the first damage.
//!
//! - Chunk CRCs are checked before a chunk's messages are used
//!   (`with_prevalidate_chunk_crcs`), so a damaged chunk yields no message at all.
//! - No record (or decompressed chunk) may claim more than 64 times the file, at least 64 MiB,
//!   at most [`RECORD_LIMIT`]: a corrupt length cannot make the reader allocate gigabytes.
//! - A chunk whose content is damaged (CRC or decompression) while the record framing around
//!   it is intact is skipped and reading goes on after it (not in strict reading): the skip is
//!   listed in [`Records::take_skipped`] for the caller to word as a warning.
//! - Anything else that stops the reader is damage: [`Records::damage`] says at which byte
//!   and why, and everything before it has been yielded.

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::sync::Arc;

/// Largest record (or decompressed chunk) accepted, bytes: guards against absurd lengths in a
/// damaged file. The limit for a file is 64 times its size, at least 64 MiB, at most this.
pub(super) const RECORD_LIMIT: usize = 512 << 20;

/// Reader options for a file of `file_len` bytes (see the module docs).
fn reader_options(file_len: usize) -> LinearReaderOptions {
    LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(file_len.saturating_mul(64).clamp(64 << 20, RECORD_LIMIT))
}

/// A damaged chunk that was skipped.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SkippedChunk {
    /// Byte offset of the chunk record in the file.
    pub offset: usize,
    /// Its first and last message log time as its header gives them, ns.
    pub start_ns: u64,
    pub end_ns: u64,
    /// What was wrong.
    pub message: String,
}

/// The records of one MCAP file, in file order.
pub(super) struct Records<'a> {
    bytes: &'a [u8],
    reader: LinearReader,
    /// Bytes of the file fed to the reader so far.
    fed: usize,
    done: bool,
    /// Whether a damaged chunk may be skipped (not in strict reading).
    skip_damaged_chunks: bool,
    /// Where reading last resumed after a skipped chunk (a record boundary; 8 at the start).
    resumed_at: usize,
    skipped: Vec<SkippedChunk>,
    damage: Option<(u64, String)>,
}

impl<'a> Records<'a> {
    /// Read `bytes` from the start; `strict` refuses to skip damaged chunks.
    pub(super) fn new(bytes: &'a [u8], strict: bool) -> Self {
        Records {
            bytes,
            reader: LinearReader::new_with_options(reader_options(bytes.len())),
            fed: 0,
            done: false,
            skip_damaged_chunks: !strict,
            resumed_at: 8,
            skipped: Vec::new(),
            damage: None,
        }
    }

    /// Hand the next record to `f` and return what it returns; `None` at the end of the file
    /// or at damage (see [`Records::damage`]). The record borrows the reader's buffer, hence
    /// the closure: what `f` returns must not borrow it.
    pub(super) fn next_with<R>(&mut self, f: impl FnOnce(Record<'_>) -> R) -> Option<R> {
        loop {
            if self.done {
                return None;
            }
            match self.reader.next_event() {
                None => self.done = true,
                Some(Err(e)) => {
                    let message = e.to_string();
                    if !self.skip_damaged_chunk(&message) {
                        self.damage = Some((self.fed as u64, message));
                        self.done = true;
                    }
                }
                Some(Ok(LinearReadEvent::ReadRequest(n))) => {
                    let m = n.min(self.bytes.len() - self.fed);
                    let buf = self.reader.insert(m);
                    buf.copy_from_slice(&self.bytes[self.fed..self.fed + m]);
                    self.reader.notify_read(m);
                    self.fed += m;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => {
                    match mcap::parse_record(opcode, data) {
                        Ok(rec) => return Some(f(rec)),
                        Err(e) => {
                            self.damage = Some((self.fed as u64, e.to_string()));
                            self.done = true;
                            return None;
                        }
                    }
                }
            }
        }
    }

    /// Stop reading: the file is damaged at the current position, for `message`.
    pub(super) fn stop(&mut self, message: String) {
        self.damage = Some((self.fed as u64, message));
        self.done = true;
    }

    /// Stop reading without damage (the caller has what it needs, or hit an error of its own).
    pub(super) fn finish(&mut self) {
        self.done = true;
    }

    /// Bytes of the file fed to the reader so far (a bound on what has been read).
    pub(super) fn fed(&self) -> usize {
        self.fed
    }

    /// Whether reading has ended (end of file, damage or [`Records::stop`]).
    pub(super) fn done(&self) -> bool {
        self.done
    }

    /// Where the file was found damaged (byte offset) and why, once reading stopped there.
    pub(super) fn damage(&self) -> Option<&(u64, String)> {
        self.damage.as_ref()
    }

    /// Take the damage (see [`Records::damage`]).
    pub(super) fn take_damage(&mut self) -> Option<(u64, String)> {
        self.damage.take()
    }

    /// Take the list of damaged chunks skipped so far.
    pub(super) fn take_skipped(&mut self) -> Vec<SkippedChunk> {
        std::mem::take(&mut self.skipped)
    }

    /// If the reader failed inside a chunk record whose framing is intact, start a fresh
    /// reader on the record after it and note the chunk as skipped. False when that is not
    /// possible (not in a chunk, framing broken, strict reading), so reading stops there.
    fn skip_damaged_chunk(&mut self, message: &str) -> bool {
        const OP_CHUNK: u8 = 0x06;
        if !self.skip_damaged_chunks {
            return false;
        }
        let b = self.bytes;
        let mut at = self.resumed_at;
        while at + 9 <= b.len() {
            let op = b[at];
            let len = u64::from_le_bytes(b[at + 1..at + 9].try_into().expect("8 bytes"));
            let Some(end) = (at as u64 + 9)
                .checked_add(len)
                .filter(|&e| e <= b.len() as u64)
            else {
                return false;
            };
            let end = end as usize;
            if self.fed <= end {
                // The record the reader was in when it failed: only a whole chunk that lies
                // after the last resume point is skipped, so every skip moves forward.
                if op != OP_CHUNK || at >= self.fed {
                    return false;
                }
                self.reader = LinearReader::new_with_options(
                    reader_options(self.bytes.len()).with_skip_start_magic(true),
                );
                self.fed = end;
                self.resumed_at = end;
                let time = |k: usize| {
                    b.get(at + 9 + k..at + 17 + k)
                        .map_or(0, |t| u64::from_le_bytes(t.try_into().expect("8 bytes")))
                };
                self.skipped.push(SkippedChunk {
                    offset: at,
                    start_ns: time(0),
                    end_ns: time(8),
                    message: message.to_string(),
                });
                return true;
            }
            at = end;
        }
        false
    }
}

/// The summary section's channels, read once on first need: for a message whose channel
/// record was lost (it sits in the first chunk, so one damaged chunk there would otherwise
/// lose the whole file).
#[derive(Default)]
pub(super) struct SummaryChannels {
    channels: Option<HashMap<u16, Arc<mcap::Channel<'static>>>>,
}

impl SummaryChannels {
    /// The channel `id` as the summary of `bytes` defines it; `None` when there is no summary,
    /// it is damaged or it lacks the channel.
    pub(super) fn get(&mut self, bytes: &[u8], id: u16) -> Option<Arc<mcap::Channel<'static>>> {
        let channels = self.channels.get_or_insert_with(|| {
            mcap::Summary::read(bytes)
                .ok()
                .flatten()
                .map(|s| s.channels)
                .unwrap_or_default()
        });
        channels.get(&id).cloned()
    }
}
