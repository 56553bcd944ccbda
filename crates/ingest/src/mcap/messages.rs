//! The messages of an MCAP file of any layout, with their channels, in file order: what
//! `inspect` and the choice of reader ([`crate::registry::mcap_route`]) look at.
//!
//! They come through the guarded record loop of `records.rs`, never through mcap's own
//! `MessageStream`: that one reads without a record length limit, so it takes a chunk's
//! declared uncompressed size and a record's length on trust. A damaged chunk header made it
//! reserve 257 TB and abort ("memory allocation of 257005568668359 bytes failed"), and a
//! length near 2^64 wrapped round in its arithmetic into a slice panic. Here every declared
//! length is checked against the file's size before anything is allocated, a chunk whose
//! content is damaged is skipped (as every other MCAP path here does), and any other damage
//! ends the messages with its byte offset.

use super::records::{Records, SummaryChannels};
use mcap::records::Record;
use std::collections::HashMap;
use std::collections::hash_map::Entry;

/// One message and what its channel says about it. Borrows the reader's buffer.
#[derive(Debug, Clone, Copy)]
pub struct MessageRef<'r> {
    /// The channel id of the message.
    pub channel_id: u16,
    /// Its channel's topic.
    pub topic: &'r str,
    /// Its channel's message encoding (`json`, `cdr`, `protobuf`, ...).
    pub message_encoding: &'r str,
    /// Its channel's schema name; empty without a schema.
    pub schema_name: &'r str,
    /// Log time, ns.
    pub log_time: u64,
    /// The payload.
    pub data: &'r [u8],
}

/// A channel as the file defines it.
struct Chan {
    topic: String,
    message_encoding: String,
    schema_name: String,
}

/// The messages of one MCAP file (see the module docs).
pub struct Messages<'a> {
    bytes: &'a [u8],
    records: Records<'a>,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, Chan>,
    summary: SummaryChannels,
    orphans: u64,
}

/// What one record was, for the loop in [`Messages::next_with`].
enum Step<R> {
    Message(R),
    Other,
}

impl<'a> Messages<'a> {
    /// Read the file `bytes` from its start. Damaged chunks are skipped (listed by
    /// [`Messages::skipped`]).
    pub fn new(bytes: &'a [u8]) -> Self {
        Messages {
            bytes,
            records: Records::new(bytes, false),
            schemas: HashMap::new(),
            channels: HashMap::new(),
            summary: SummaryChannels::default(),
            orphans: 0,
        }
    }

    /// Hand the next message to `f` and return what it returns; `None` at the end of the file
    /// or at damage ([`Messages::damage`]). A message whose channel neither the data nor the
    /// summary section defines is passed over and counted ([`Messages::orphans`]).
    pub fn next_with<R>(&mut self, f: impl FnOnce(MessageRef<'_>) -> R) -> Option<R> {
        let Messages {
            bytes,
            records,
            schemas,
            channels,
            summary,
            orphans,
        } = self;
        let mut f = Some(f);
        loop {
            let step = records.next_with(|rec| match rec {
                Record::Schema { header, .. } => {
                    schemas.entry(header.id).or_insert(header.name);
                    Step::Other
                }
                Record::Channel(ch) => {
                    let schema_name = schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                    channels.entry(ch.id).or_insert(Chan {
                        topic: ch.topic,
                        message_encoding: ch.message_encoding,
                        schema_name,
                    });
                    Step::Other
                }
                Record::Message { header, data } => {
                    let id = header.channel_id;
                    let ch = match channels.entry(id) {
                        Entry::Occupied(e) => e.into_mut(),
                        Entry::Vacant(v) => {
                            // Its channel record was lost to damage (or never written): the
                            // summary section may still have it.
                            let Some(ch) = summary.get(bytes, id) else {
                                *orphans += 1;
                                return Step::Other;
                            };
                            v.insert(Chan {
                                topic: ch.topic.clone(),
                                message_encoding: ch.message_encoding.clone(),
                                schema_name: ch
                                    .schema
                                    .as_ref()
                                    .map_or(String::new(), |s| s.name.clone()),
                            })
                        }
                    };
                    let g = f.take().expect("one message per call");
                    Step::Message(g(MessageRef {
                        channel_id: id,
                        topic: &ch.topic,
                        message_encoding: &ch.message_encoding,
                        schema_name: &ch.schema_name,
                        log_time: header.log_time,
                        data: &data,
                    }))
                }
                _ => Step::Other,
            })?;
            if let Step::Message(r) = step {
                return Some(r);
            }
        }
    }

    /// Where the file was found damaged (byte offset) and why, once the messages ended there.
    pub fn damage(&self) -> Option<&(u64, String)> {
        self.records.damage()
    }

    /// The damaged chunks skipped so far: (byte offset of the chunk record, what was wrong).
    pub fn skipped(&mut self) -> Vec<(usize, String)> {
        self.records
            .take_skipped()
            .into_iter()
            .map(|s| (s.offset, s.message))
            .collect()
    }

    /// Messages passed over because no channel record defines their channel.
    pub fn orphans(&self) -> u64 {
        self.orphans
    }

    /// Bytes of the file read so far.
    pub fn fed(&self) -> usize {
        self.records.fed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::{McapWriteOptions, write};
    use bogieval_core::channel::PerChannel;
    use bogieval_core::recording::{Recording, SpeedSample};

    fn small_file() -> Vec<u8> {
        let n = 4096;
        let rec = Recording {
            sample_rate_hz: 2048.0,
            accel: PerChannel::from_fn(|c| {
                (0..n)
                    .map(|i| (i as f32 * 0.01 + c.index() as f32).sin())
                    .collect()
            }),
            speed: (0..3)
                .map(|i| SpeedSample {
                    t_s: i as f64,
                    speed_kmh: 100.0,
                })
                .collect(),
            ..Recording::default()
        };
        let mut buf = std::io::Cursor::new(Vec::new());
        write(&rec, &mut buf, &McapWriteOptions::default()).unwrap();
        buf.into_inner()
    }

    /// Byte offset of the first chunk record.
    fn first_chunk(b: &[u8]) -> usize {
        let mut at = 8;
        while b[at] != 0x06 {
            at += 9 + u64::from_le_bytes(b[at + 1..at + 9].try_into().unwrap()) as usize;
        }
        at
    }

    fn count(bytes: &[u8]) -> (usize, Option<(u64, String)>, usize) {
        let mut m = Messages::new(bytes);
        let mut n = 0;
        while m.next_with(|_| ()).is_some() {
            n += 1;
        }
        (n, m.damage().cloned(), m.skipped().len())
    }

    #[test]
    fn reads_what_mcap_reads() {
        let b = small_file();
        let theirs: Vec<(String, u64, usize)> = mcap::MessageStream::new(&b)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.topic.clone(), m.log_time, m.data.len())
            })
            .collect();
        let mut m = Messages::new(&b);
        let mut ours = Vec::new();
        while let Some(x) = m.next_with(|r| (r.topic.to_string(), r.log_time, r.data.len())) {
            ours.push(x);
        }
        assert!(!ours.is_empty());
        assert_eq!(ours, theirs);
        assert!(m.damage().is_none());
    }

    /// A chunk's declared uncompressed size (and its record length) set to all ones: mcap's
    /// `MessageStream` reserves that much (an abort) or overflows (a panic); here it is damage
    /// with a byte offset, or a skipped chunk.
    #[test]
    fn absurd_lengths_are_damage() {
        let b = small_file();
        let chunk = first_chunk(&b);
        for at in [chunk + 1, chunk + 9 + 16, chunk + 9 + 28, chunk + 9 + 32] {
            let mut d = b.clone();
            d[at..at + 8].fill(0xFF);
            let (_, damage, skipped) = count(&d);
            assert!(damage.is_some() || skipped > 0, "edit at {at}");
        }
    }
}
