//! Inspecting an MCAP file in bogieval's own layout: every topic whose messages are our JSON
//! blocks (`{"t0_ns","rate_hz","values"}`), single samples (`{"value"}`) or speeds
//! (`{"speed_kmh"}` / `{"speed_mps"}`) is a signal, whatever its name; other topics are listed
//! in the warnings with their encoding and message count. Read message by message, in one
//! pass; a damaged file is inspected up to the damage.

use super::{Inspection, Property, Tally, assemble_inspection};
use crate::json::{parse_accel, parse_speed};
use crate::source::{Piece, SignalInfo};
use bogieval_core::config::Config;
use std::collections::HashMap;

/// Log times at or after 2000-01-01 are taken as Unix time (ns).
const UNIX_2000_NS: u64 = 946_684_800_000_000_000;

struct Topic {
    info: SignalInfo,
    tally: Tally,
    messages: u64,
    /// Messages that were not one of our payloads.
    foreign: u64,
    encoding: String,
    schema: String,
}

/// Messages read between two calls of `release`.
const RELEASE_MESSAGES: u64 = 4096;

pub(super) fn inspect(bytes: &[u8], source: &str, cfg: &Config, release: &dyn Fn()) -> Inspection {
    let mut topics: Vec<Topic> = Vec::new();
    let mut by_id: HashMap<u16, usize> = HashMap::new();
    let mut warnings = Vec::new();
    let mut messages = 0u64;
    let mut first_log: Option<u64> = None;
    let mut vals: Vec<f32> = Vec::new();
    let mut wide: Vec<f64> = Vec::new();
    // The guarded message loop: mcap's `MessageStream` trusts a damaged file's lengths.
    let mut stream = crate::mcap::Messages::new(bytes);
    while let Some(()) = stream.next_with(|m| {
        messages += 1;
        if messages.is_multiple_of(RELEASE_MESSAGES) {
            release();
        }
        first_log = Some(first_log.map_or(m.log_time, |f| f.min(m.log_time)));
        let k = *by_id.entry(m.channel_id).or_insert_with(|| {
            topics.push(Topic {
                info: SignalInfo {
                    name: m.topic.to_string(),
                    ..SignalInfo::default()
                },
                tally: Tally::new(),
                messages: 0,
                foreign: 0,
                encoding: m.message_encoding.to_string(),
                schema: m.schema_name.to_string(),
            });
            topics.len() - 1
        });
        let t = &mut topics[k];
        t.messages += 1;
        if t.encoding != crate::mcap::MESSAGE_ENCODING {
            t.foreign += 1;
            return;
        }
        let log = m.log_time as i128;
        vals.clear();
        match parse_accel(m.data, 1.0, &mut vals) {
            Ok(h) if h.has_values && h.rate_hz.is_some() => {
                wide.clear();
                wide.extend(vals.iter().map(|&v| f64::from(v)));
                t.tally.piece(&Piece::Block {
                    t_ns: h.t0_ns.map_or(log, i128::from),
                    rate_hz: h.rate_hz.expect("checked"),
                    values: &wide,
                });
            }
            Ok(h) if h.value.is_some() => {
                t.tally.piece(&Piece::Stamped {
                    t_ns: &[log],
                    values: &[h.value.expect("checked")],
                });
            }
            _ => match parse_speed(m.data) {
                Ok(v) => {
                    t.info.unit = Some("km/h".into());
                    t.tally.piece(&Piece::Stamped {
                        t_ns: &[log],
                        values: &[v],
                    });
                }
                Err(_) => t.foreign += 1,
            },
        }
    }) {}
    for (off, e) in stream.skipped() {
        warnings.push(format!(
            "the chunk at byte {off} is damaged ({e}) and was skipped: its messages are not in the figures"
        ));
    }
    if stream.orphans() > 0 {
        warnings.push(format!(
            "{} messages name a channel no channel record defines (lost to damage?) and were left out",
            stream.orphans()
        ));
    }
    if let Some((off, e)) = stream.damage() {
        warnings.push(if messages == 0 && *off <= 8 {
            format!("not a readable MCAP file: {e}")
        } else {
            format!(
                "read stopped at byte {off} after {messages} messages: {e}; the figures cover the data before it"
            )
        });
    }
    let mut infos = Vec::new();
    let mut tallies = Vec::new();
    for t in topics {
        if t.tally.samples == 0 {
            warnings.push(format!(
                "topic `{}` ({} messages, encoding `{}`{}) is not in bogieval's JSON layout{}",
                t.info.name,
                t.messages,
                t.encoding,
                if t.schema.is_empty() {
                    String::new()
                } else {
                    format!(", schema `{}`", t.schema)
                },
                if crate::registry::MCAP_SIGNALS.is_some() {
                    ""
                } else {
                    ": this build reads no other MCAP layout"
                }
            ));
            continue;
        }
        let mut info = t.info;
        info.properties = vec![
            ("messages".into(), t.messages.to_string()),
            ("encoding".into(), t.encoding.clone()),
        ];
        if !t.schema.is_empty() {
            info.properties.push(("schema".into(), t.schema.clone()));
        }
        if t.foreign > 0 {
            warnings.push(format!(
                "topic `{}`: {} of its {} messages are not one of bogieval's payloads",
                info.name, t.foreign, t.messages
            ));
        }
        infos.push(info);
        tallies.push(t.tally);
    }
    let start_ns = first_log
        .filter(|&t| t >= UNIX_2000_NS)
        .map(|_| tallies.iter().filter_map(|t| t.first_ns).min().unwrap_or(0));
    let properties = vec![
        Property {
            key: "messages".into(),
            value: messages.to_string(),
        },
        Property {
            key: "layout".into(),
            value: "bogieval JSON blocks (DESIGN section 2)".into(),
        },
    ];
    assemble_inspection(
        source,
        "MCAP".to_string(),
        start_ns,
        properties,
        &infos,
        &tallies,
        warnings,
        cfg,
    )
}
