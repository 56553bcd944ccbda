//! Streaming MCAP reader.
//!
//! The file is fed to mcap's sans-io `LinearReader` from the caller's (memory-mapped) bytes, so
//! it works without a summary or index and stops cleanly at the first damage: everything before
//! it is kept, `Recording::damage` says where (byte offset) and up to which time, and a warning
//! says the same; `strict` turns that into an error. Chunk CRCs are checked before a chunk's
//! messages are used. One exception to stopping: a chunk whose content is damaged (CRC or
//! decompression) while the record framing around it is intact is skipped, with a warning,
//! and reading goes on after it, so a flipped byte costs that chunk's data (a block gap,
//! flagged like any other) instead of the rest of the file; `strict` refuses it instead.
//!
//! Acceleration payloads are copied into batches of about [`BATCH_BYTES`]: a thread of its own
//! decompresses and fills them while the previous one is parsed in parallel (rayon), then the
//! parsed blocks are placed on the channels in file order. A whole-file read ([`read`]) holds
//! the f32 channels plus a few batches; the streaming read ([`super::stream`]) hands the
//! samples on and holds only the batches.

use super::records::{Records, SummaryChannels};
use super::{ACCEL_SCHEMA, MESSAGE_ENCODING, SCHEMA_ENCODING, SPEED_SCHEMA};
use crate::IngestError;
use crate::grid::{AssembleError, ChannelGrid, MAX_RATE_HZ, assemble, damage_warning, grid_error};
use crate::json::{parse_accel, parse_speed};
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::ChannelsConfig;
use bogieval_core::recording::{Damage, Recording, SpeedSample};
use mcap::records::Record;
use rayon::prelude::*;
use std::collections::{BTreeSet, HashMap};

/// Payload bytes collected before a batch is parsed.
pub const BATCH_BYTES: usize = 4 << 20;

/// Batches the filling thread may have ready before the parsing catches up.
const BATCHES_AHEAD: usize = 1;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Accel(Channel),
    Speed,
    Other,
}

struct ChanInfo {
    role: Role,
}

/// Raw acceleration payloads waiting to be parsed, in file order.
#[derive(Default)]
pub(super) struct Batch {
    data: Vec<u8>,
    /// (channel index, log_time, start, end) into `data`.
    items: Vec<(u8, u64, usize, usize)>,
    /// The speed messages read while filling it: (log_time ns, km/h).
    pub(super) speed: Vec<(u64, f64)>,
    /// Bytes of the file fed to the reader when it was full.
    pub(super) fed: usize,
    /// Log time of the file's first acceleration message, ns, when it was full.
    first_accel_ns: Option<u64>,
}

impl Batch {
    fn with_capacity() -> Self {
        Batch {
            data: Vec::with_capacity(BATCH_BYTES + (256 << 10)),
            items: Vec::new(),
            speed: Vec::new(),
            fed: 0,
            first_accel_ns: None,
        }
    }

    fn clear(&mut self) {
        self.data.clear();
        self.items.clear();
        self.speed.clear();
    }

    /// Seconds of `t_ns` after the first acceleration message (for messages).
    fn rel_s(&self, t_ns: u64) -> f64 {
        let base = self.first_accel_ns.unwrap_or(t_ns);
        (t_ns as f64 - base as f64) / 1e9
    }
}

/// A parsed acceleration message.
struct Parsed {
    t0_ns: u64,
    rate_hz: Option<f64>,
    values: Vec<f32>,
    point: Option<f32>,
}

/// Everything the record loop keeps between batches.
pub(super) struct Stream<'a> {
    bytes: &'a [u8],
    pub(super) source: &'a str,
    cfg: &'a ChannelsConfig,
    pub(super) records: Records<'a>,
    past_data_end: bool,
    catalog: Catalog,
    pub(super) seen: [bool; 4],
    pub(super) speed: Vec<(u64, f64)>,
    first_accel_ns: Option<u64>,
    pub(super) error: Option<IngestError>,
    pub(super) warnings: Vec<String>,
}

/// The schemas and channels the file has defined so far.
#[derive(Default)]
struct Catalog {
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, ChanInfo>,
    topics: BTreeSet<String>,
    /// The summary section's channels (see [`Catalog::channel_from_summary`]).
    summary: SummaryChannels,
}

impl Catalog {
    /// The channel `id` as the file's summary section defines it, for a message whose channel
    /// record was lost (it sits in the first chunk, so one damaged chunk there would otherwise
    /// lose the whole file). The summary is read once, on first need; `None` when there is
    /// none, it is damaged, it lacks the channel, or the channel is not one we can read (the
    /// caller then treats the message as damage, as before).
    fn channel_from_summary(
        &mut self,
        bytes: &[u8],
        cfg: &ChannelsConfig,
        source: &str,
        id: u16,
        warnings: &mut Vec<String>,
    ) -> Option<Role> {
        let ch = self.summary.get(bytes, id)?;
        if let Some(schema) = &ch.schema {
            self.schemas
                .entry(schema.id)
                .or_insert_with(|| (schema.name.clone(), schema.encoding.clone()));
        }
        let record = mcap::records::Channel {
            id: ch.id,
            schema_id: ch.schema.as_ref().map_or(0, |s| s.id),
            topic: ch.topic.clone(),
            message_encoding: ch.message_encoding.clone(),
            metadata: ch.metadata.clone(),
        };
        let role = role_of(cfg, &record.topic);
        self.check_channel(source, warnings, role, &record).ok()?;
        self.topics.insert(record.topic.clone());
        self.channels.insert(id, ChanInfo { role });
        warnings.push(format!(
            "{source}: channel `{}` (id {id}) taken from the file's summary section: its record in the data was lost to damage",
            record.topic
        ));
        Some(role)
    }

    fn check_channel(
        &self,
        source: &str,
        warnings: &mut Vec<String>,
        role: Role,
        ch: &mcap::records::Channel,
    ) -> Result<(), IngestError> {
        if role == Role::Other {
            return Ok(());
        }
        let schema_err = |what: &str, found: &str, expected: &str| IngestError::Schema {
            file: source.to_string(),
            topic: ch.topic.clone(),
            found: format!("{what} `{found}`"),
            expected: expected.to_string(),
        };
        if ch.message_encoding != MESSAGE_ENCODING {
            return Err(schema_err(
                "message encoding",
                &ch.message_encoding,
                MESSAGE_ENCODING,
            ));
        }
        if ch.schema_id != 0 {
            let Some((name, enc)) = self.schemas.get(&ch.schema_id).cloned() else {
                return Err(schema_err(
                    "schema id",
                    &ch.schema_id.to_string(),
                    "a schema record defined before the channel",
                ));
            };
            if enc != SCHEMA_ENCODING {
                return Err(schema_err("schema encoding", &enc, SCHEMA_ENCODING));
            }
            let want = if role == Role::Speed {
                SPEED_SCHEMA
            } else {
                ACCEL_SCHEMA
            };
            if name != want {
                warnings.push(format!(
                    "{source}: topic `{}` has schema `{name}`, expected `{want}`; read as the default layout",
                    ch.topic
                ));
            }
        }
        Ok(())
    }
}

/// What the record loop does besides placing samples: nothing for a whole-file read; a
/// streaming read hands the placed samples on.
pub(super) trait Hooks {
    /// Runs while a batch is being parsed.
    fn between(&mut self);
    /// Runs after a batch was placed on the grids; `false` stops the read.
    fn after(&mut self, batch: &Batch, grids: &mut PerChannel<ChannelGrid>) -> bool;
}

/// The whole-file read: no hooks.
struct WholeFile;

impl Hooks for WholeFile {
    fn between(&mut self) {}
    fn after(&mut self, _: &Batch, _: &mut PerChannel<ChannelGrid>) -> bool {
        true
    }
}

impl<'a> Stream<'a> {
    pub(super) fn new(
        bytes: &'a [u8],
        source: &'a str,
        cfg: &'a ChannelsConfig,
        strict: bool,
    ) -> Self {
        Stream {
            bytes,
            source,
            cfg,
            records: Records::new(bytes, strict),
            past_data_end: false,
            catalog: Catalog::default(),
            seen: [false; 4],
            speed: Vec::new(),
            first_accel_ns: None,
            error: None,
            warnings: Vec::new(),
        }
    }

    /// Read the file batch by batch. A thread of its own decompresses and fills the batches
    /// (the one step that cannot be split), up to [`BATCHES_AHEAD`] ahead; meanwhile each
    /// batch is parsed in parallel beside `hooks.between` (a streaming sink measures what the
    /// last batch completed), then its blocks are placed on `grids` in file order and
    /// `hooks.after` runs. An error, or `after` saying stop, ends the read early.
    pub(super) fn run<H: Hooks + Send>(
        &mut self,
        grids: &mut PerChannel<ChannelGrid>,
        scale: f64,
        hooks: &mut H,
    ) -> Result<(), IngestError> {
        let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Batch>(BATCHES_AHEAD);
        let (empty_tx, empty_rx) = std::sync::mpsc::sync_channel::<Batch>(BATCHES_AHEAD + 2);
        for _ in 0..BATCHES_AHEAD + 2 {
            empty_tx
                .send(Batch::with_capacity())
                .expect("room for every batch");
        }
        let (source, cfg) = (self.source, self.cfg);
        std::thread::scope(|scope| {
            scope.spawn(move || {
                while let Ok(mut b) = empty_rx.recv() {
                    b.clear();
                    self.fill(&mut b);
                    b.fed = self.records.fed();
                    b.first_accel_ns = self.first_accel_ns;
                    let last = b.items.is_empty();
                    if full_tx.send(b).is_err() || last {
                        break;
                    }
                }
            });
            // Dropping the channels at the end (also early) lets the filler stop.
            let (full_rx, empty_tx) = (full_rx, empty_tx);
            while let Ok(cur) = full_rx.recv() {
                let last = cur.items.is_empty();
                let (parsed, ()) = rayon::join(|| parse_batch(&cur, scale), || hooks.between());
                for (r, &(ci, log_time, _, _)) in parsed.into_iter().zip(&cur.items) {
                    let c = CHANNELS[ci as usize];
                    let p = r.map_err(|(found, expected)| IngestError::Message {
                        file: source.to_string(),
                        topic: topic(cfg, c).to_string(),
                        t_s: cur.rel_s(log_time),
                        found,
                        expected,
                    })?;
                    let g = grids.get_mut(c);
                    let res = match (p.point, p.rate_hz) {
                        (Some(v), _) => g.push_point(p.t0_ns as i128, v),
                        (None, Some(rate)) => g.push_block(p.t0_ns as i128, rate, &p.values),
                        (None, None) => Ok(()),
                    };
                    res.map_err(|e| {
                        grid_error(source, c, e, cur.first_accel_ns.unwrap_or(0) as i128)
                    })?;
                }
                if !hooks.after(&cur, grids) || last {
                    break;
                }
                if empty_tx.send(cur).is_err() {
                    break;
                }
            }
            Ok(())
        })
    }

    fn rel_s(&self, t_ns: u64) -> f64 {
        let base = self.first_accel_ns.unwrap_or(t_ns);
        (t_ns as f64 - base as f64) / 1e9
    }

    /// Turn the skipped damaged chunks into warnings.
    pub(super) fn note_skipped(&mut self) {
        for sk in self.records.take_skipped() {
            let (off, m) = (sk.offset, sk.message);
            let (a, b) = (self.rel_s(sk.start_ns), self.rel_s(sk.end_ns));
            let source = self.source;
            self.warnings.push(format!(
                "{source}: the chunk at byte {off} (messages from t = {a:.3} to {b:.3} s) is damaged ({m}) and was skipped: its data is missing (flagged as a block gap), the rest of the file was read"
            ));
        }
    }

    fn topic_of(&self, c: Channel) -> &str {
        topic(self.cfg, c)
    }

    /// Read records until the batch holds [`BATCH_BYTES`] or the file ends.
    fn fill(&mut self, batch: &mut Batch) {
        while !self.records.done() && batch.data.len() < BATCH_BYTES {
            let (catalog, cfg, source, bytes) =
                (&mut self.catalog, self.cfg, self.source, self.bytes);
            let (warnings, error, speed) = (&mut self.warnings, &mut self.error, &mut self.speed);
            let (seen, first_accel_ns, past_data_end) = (
                &mut self.seen,
                &mut self.first_accel_ns,
                &mut self.past_data_end,
            );
            let flow = self.records.next_with(|rec| {
                match rec {
                    Record::Schema { header, .. } => {
                        catalog
                            .schemas
                            .insert(header.id, (header.name, header.encoding));
                    }
                    Record::Channel(ch) => {
                        let role = role_of(cfg, &ch.topic);
                        catalog.topics.insert(ch.topic.clone());
                        if let Err(e) = catalog.check_channel(source, warnings, role, &ch) {
                            *error = Some(e);
                            return Flow::Stop;
                        }
                        catalog.channels.insert(ch.id, ChanInfo { role });
                    }
                    Record::Message { header, data } if !*past_data_end => {
                        let known = match catalog.channels.get(&header.channel_id) {
                            Some(ci) => Some(ci.role),
                            None => catalog.channel_from_summary(
                                bytes,
                                cfg,
                                source,
                                header.channel_id,
                                warnings,
                            ),
                        };
                        let Some(role) = known else {
                            return Flow::Damage(format!(
                                "message {} refers to channel id {} that no channel record defined",
                                header.sequence, header.channel_id
                            ));
                        };
                        match role {
                            Role::Accel(c) => {
                                seen[c.index()] = true;
                                first_accel_ns.get_or_insert(header.log_time);
                                let start = batch.data.len();
                                batch.data.extend_from_slice(&data);
                                batch.items.push((
                                    c.index() as u8,
                                    header.log_time,
                                    start,
                                    batch.data.len(),
                                ));
                            }
                            Role::Speed => match parse_speed(&data) {
                                Ok(v) => {
                                    speed.push((header.log_time, v));
                                    batch.speed.push((header.log_time, v));
                                }
                                Err((found, expected)) => {
                                    let base = first_accel_ns.unwrap_or(header.log_time);
                                    *error = Some(IngestError::Message {
                                        file: source.to_string(),
                                        topic: cfg.speed_topic.clone(),
                                        t_s: (header.log_time as f64 - base as f64) / 1e9,
                                        found,
                                        expected,
                                    });
                                    return Flow::Stop;
                                }
                            },
                            Role::Other => {}
                        }
                    }
                    Record::DataEnd(_) => *past_data_end = true,
                    _ => {}
                }
                Flow::Continue
            });
            match flow {
                None | Some(Flow::Continue) => {}
                Some(Flow::Stop) => self.records.finish(),
                Some(Flow::Damage(m)) => self.records.stop(m),
            }
        }
    }
}

/// What the record loop does after a record.
enum Flow {
    Continue,
    /// An error of ours was set: stop reading.
    Stop,
    /// The file is damaged here, for this reason: stop reading.
    Damage(String),
}

fn topic(cfg: &ChannelsConfig, c: Channel) -> &str {
    match c {
        Channel::Axle1 => &cfg.axle1_topic,
        Channel::Axle2 => &cfg.axle2_topic,
        Channel::Frame1 => &cfg.frame1_topic,
        Channel::Frame2 => &cfg.frame2_topic,
    }
}

fn role_of(cfg: &ChannelsConfig, t: &str) -> Role {
    for c in CHANNELS {
        if topic(cfg, c) == t {
            return Role::Accel(c);
        }
    }
    if cfg.speed_topic == t {
        Role::Speed
    } else {
        Role::Other
    }
}

fn parse_batch(batch: &Batch, scale: f64) -> Vec<Result<Parsed, (String, String)>> {
    batch
        .items
        .par_iter()
        .with_min_len(16)
        .map(|&(_, log_time, s, e)| {
            // About what the block holds (a sample takes 5 bytes or more: "-0.1,"), so the
            // vector does not grow by doubling.
            let mut values = Vec::with_capacity((e - s) / 5);
            let h = parse_accel(&batch.data[s..e], scale, &mut values)?;
            if h.has_values {
                let rate = h.rate_hz.ok_or_else(|| {
                    (
                        "a block without `rate_hz`".to_string(),
                        "`rate_hz` (Hz) with every block".to_string(),
                    )
                })?;
                if !(rate.is_finite() && rate > 0.0 && rate <= MAX_RATE_HZ) {
                    return Err((
                        format!("`rate_hz` is {rate:?}"),
                        format!("a positive sample rate up to {MAX_RATE_HZ} Hz"),
                    ));
                }
                Ok(Parsed {
                    t0_ns: h.t0_ns.unwrap_or(log_time),
                    rate_hz: Some(rate),
                    values,
                    point: None,
                })
            } else if let Some(v) = h.value {
                Ok(Parsed {
                    t0_ns: log_time,
                    rate_hz: None,
                    values,
                    point: Some(v as f32),
                })
            } else {
                Err((
                    "a message with neither `values` nor `value`".into(),
                    "a block {\"t0_ns\",\"rate_hz\",\"values\"} or one sample {\"value\"}".into(),
                ))
            }
        })
        .collect()
}

/// Read a recording from the bytes of an MCAP file (memory-map the file with memmap2).
/// `source` names the file in messages.
pub fn read(
    bytes: &[u8],
    source: &str,
    cfg: &ChannelsConfig,
    strict: bool,
) -> Result<Recording, IngestError> {
    let scale = cfg.accel_unit.to_mps2();
    let mut st = Stream::new(bytes, source, cfg, strict);
    let mut grids: PerChannel<ChannelGrid> = PerChannel::from_fn(|_| ChannelGrid::new());
    st.run(&mut grids, scale, &mut WholeFile)?;
    for c in CHANNELS {
        grids.get_mut(c).shrink();
    }
    if let Some(e) = st.error.take() {
        return Err(e);
    }
    let damage_note = st
        .records
        .damage()
        .map(|(off, m)| format!(" (the file is damaged at byte {off}: {m})"))
        .unwrap_or_default();
    if let Some((off, m)) = st.records.damage()
        && *off <= 8
        && !st.seen.iter().any(|&s| s)
    {
        return Err(IngestError::format(
            source,
            format!("not a readable MCAP file: {m}"),
        ));
    }
    let expected_topics = CHANNELS.map(|c| format!("`{}`", topic(cfg, c))).join(", ");
    let present = if st.catalog.topics.is_empty() {
        "none".to_string()
    } else {
        st.catalog
            .topics
            .iter()
            .map(|t| format!("`{t}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !CHANNELS.iter().any(|&c| {
        st.catalog
            .channels
            .values()
            .any(|ci| ci.role == Role::Accel(c))
    }) {
        return Err(IngestError::NoChannels {
            file: source.to_string(),
            present: format!("{present}{damage_note}"),
            expected: expected_topics,
        });
    }
    for c in CHANNELS {
        let defined = st
            .catalog
            .channels
            .values()
            .any(|ci| ci.role == Role::Accel(c));
        if !grids.get(c).has_data() {
            return Err(IngestError::MissingChannel {
                file: source.to_string(),
                channel: c.name().to_string(),
                source_name: format!("topic `{}`", st.topic_of(c)),
                problem: format!(
                    "{}{damage_note}; present are topics {present}",
                    if defined {
                        "has no samples"
                    } else {
                        "not found"
                    }
                ),
            });
        }
    }
    let base = st.first_accel_ns.unwrap_or(0) as i128;
    let asm = assemble(grids).map_err(|e| match e {
        AssembleError::Grid(c, g) => grid_error(source, c, g, base),
        AssembleError::RateMismatch {
            channel,
            found_hz,
            expected_hz,
            t_ns,
        } => IngestError::RateMismatch {
            file: source.to_string(),
            channel: channel.name().to_string(),
            t_s: (t_ns - base) as f64 / 1e9,
            found_hz,
            expected_hz,
            basis: "the rate of `axle1`; the four channels must share one rate".into(),
        },
    })?;
    let t0 = asm.t0_ns;
    let mut speed: Vec<SpeedSample> = st
        .speed
        .iter()
        .map(|&(t, v)| SpeedSample {
            t_s: (t as i128 - t0) as f64 / 1e9,
            speed_kmh: v,
        })
        .collect();
    if speed.windows(2).any(|w| w[1].t_s < w[0].t_s) {
        speed.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        st.warnings.push(format!(
            "{source}: speed messages on `{}` were not in time order; sorted",
            cfg.speed_topic
        ));
    }
    st.note_skipped();
    let mut warnings = st.warnings;
    warnings.extend(asm.warnings.into_iter().map(|w| format!("{source}: {w}")));
    let rate = asm.rate_hz;
    let len = asm.accel.axle1.len();
    let mut rec = Recording {
        source: source.to_string(),
        sample_rate_hz: rate,
        t0_abs_ns: t0.max(0) as u64,
        accel: asm.accel,
        recorded: bogieval_core::channel::ChannelSet::ALL,
        speed,
        flags: asm.flags,
        warnings,
        damage: None,
    };
    if let Some((off, message)) = st.records.take_damage() {
        let last_good_t_s = len as f64 / rate;
        if strict {
            return Err(IngestError::Damaged {
                file: source.to_string(),
                byte_offset: off,
                last_good_t_s,
                message,
            });
        }
        rec.warnings
            .push(damage_warning(source, off, &message, last_good_t_s));
        rec.damage = Some(Damage {
            byte_offset: off,
            last_good_t_s,
            message,
        });
    }
    Ok(rec)
}
