//! Any MCAP file as a [`SignalFile`]: every numeric field of every topic whose schema can be
//! decoded is a signal (ROS 2 `ros2msg`/CDR, `protobuf`, `jsonschema`/JSON and schemaless
//! JSON; what counts as a signal, the time and rate rules: [`super::layout`]).
//!
//! Opening reads the summary section when there is one (channels, schemas, message counts)
//! and then the start of the file, up to [`RATE_BLOCKS`] messages per channel or
//! [`PEEK_BYTES`] of file, to learn each signal's first time, array length and rate. A file
//! without a summary (a logger that died) is scanned to its end instead, so its channels and
//! message counts are complete; that costs one extra pass, of records only.
//!
//! [`SignalFile::read`] is one pass over the records through the shared record loop
//! (`records.rs`: chunk CRCs checked, a damaged chunk skipped with a warning, a cut or damaged
//! file read up to the damage), decoding only the wanted signals' topics. Scalar fields come
//! as [`Piece::Stamped`] batches of up to [`STAMPED_BATCH`] samples, arrays as one
//! [`Piece::Block`] per message. An array without a rate field holds its first
//! [`RATE_BLOCKS`] messages until their stamps give the rate (`rate.rs`); memory is that,
//! plus the batches, whatever the file's length.
//!
//! Pieces come in file order, which is time order in any recorder's file; stamps that go
//! backwards are passed on as they are, for the assembler to report.
//!
//! Units: an MCAP channel's metadata `unit.<field path>` (or `unit`, for every field of the
//! topic), else a JSON schema's `unit`; schemas of ROS 2 and protobuf carry none.

use super::cdr::CdrLayout;
use super::json_fields::JsonLayout;
use super::layout::{Decoded, Layout, MessageDecoder, Shape};
use super::protobuf::ProtoLayout;
use super::rate::{RATE_BLOCKS, fit};
use super::records::{Records, SkippedChunk};
use crate::IngestError;
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo, SourceDamage};
use mcap::records::Record;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// File bytes read at open to learn first times, lengths and rates (when there is a summary).
pub const PEEK_BYTES: usize = 16 << 20;

/// Samples of a scalar signal handed over in one [`Piece::Stamped`].
pub const STAMPED_BATCH: usize = 4096;

/// Largest first message kept to learn a schemaless JSON topic's layout, bytes.
const MAX_LAYOUT_MESSAGE: usize = 1 << 20;

/// One topic that can be decoded.
struct Topic {
    name: String,
    channel_ids: Vec<u16>,
    layout: Arc<dyn Layout>,
}

/// An MCAP file opened as a [`SignalFile`].
pub struct McapSignals<'a> {
    bytes: &'a [u8],
    source: String,
    format: String,
    start_ns: Option<i128>,
    properties: Vec<(String, String)>,
    signals: Vec<SignalInfo>,
    /// Per signal: its topic (index into `topics`) and its index in the topic's layout.
    refs: Vec<(usize, usize)>,
    topics: Vec<Topic>,
    /// Log time of the file's first message, ns (for times in warnings).
    first_log_ns: Option<u64>,
}

/// What the open scan learns about one channel.
#[derive(Default)]
struct ChanScan {
    topic: String,
    schema_id: u16,
    message_encoding: String,
    metadata: BTreeMap<String, String>,
    /// Messages counted (the whole file when it has no summary).
    count: u64,
    /// The first message's payload, for a schemaless JSON topic.
    first_payload: Option<Vec<u8>>,
    layout: Option<Result<Arc<dyn Layout>, String>>,
    decoder: Option<Box<dyn MessageDecoder>>,
    /// Per layout signal: (time, values) of the first messages that held it.
    peeked: Vec<Vec<(i128, usize)>>,
    /// Per layout signal: the first message's rate field value.
    first_rate: Vec<Option<f64>>,
    peeked_messages: usize,
    /// Messages met by the open scan.
    seen: u64,
}

struct SchemaRec {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

fn build_layout(
    schema: Option<&SchemaRec>,
    message_encoding: &str,
    first: Option<&[u8]>,
) -> Result<Arc<dyn Layout>, String> {
    let enc = schema.map_or("", |s| s.encoding.as_str());
    match (enc, message_encoding) {
        ("ros2msg", "cdr") => {
            let s = schema.expect("ros2msg has a schema");
            let text = std::str::from_utf8(&s.data)
                .map_err(|_| "the ros2msg schema text is not UTF-8".to_string())?;
            Ok(Arc::new(CdrLayout::new(&s.name, text)?))
        }
        ("protobuf", "protobuf") => {
            let s = schema.expect("protobuf has a schema");
            Ok(Arc::new(ProtoLayout::new(&s.name, &s.data)?))
        }
        ("jsonschema", "json") => Ok(Arc::new(JsonLayout::from_schema_and_message(
            &schema.expect("jsonschema has a schema").data,
            first,
        )?)),
        ("", "json") => match first {
            Some(m) => Ok(Arc::new(JsonLayout::from_message(m)?)),
            None => Err("schemaless JSON topic without messages".into()),
        },
        (e, m) => Err(format!(
            "schema encoding `{e}` with message encoding `{m}` is not read (ros2msg/cdr, protobuf, jsonschema/json and schemaless json are)"
        )),
    }
}

/// One message decoded by [`decode_message`].
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedMessage {
    /// The message's own time, ns, when its layout has one (see `layout.rs`) and it is set.
    pub stamp_ns: Option<i128>,
    /// Every signal of the layout, in schema order: (field path, values), with the array's
    /// rate field value, Hz, where it has one.
    pub fields: Vec<(String, Vec<f64>, Option<f64>)>,
}

/// Decode one message payload the way [`open_signals`] reads its topic: the schema record's
/// name, encoding and data, the channel's message encoding. For a look at one message and
/// for fuzzing; an `Err` says why the schema or the payload cannot be read.
pub fn decode_message(
    schema_name: &str,
    schema_encoding: &str,
    schema_data: &[u8],
    message_encoding: &str,
    payload: &[u8],
) -> Result<DecodedMessage, String> {
    let schema = (!schema_encoding.is_empty()).then(|| SchemaRec {
        name: schema_name.to_string(),
        encoding: schema_encoding.to_string(),
        data: schema_data.to_vec(),
    });
    let layout = build_layout(schema.as_ref(), message_encoding, Some(payload))?;
    let all: Vec<usize> = (0..layout.signals().len()).collect();
    let mut out = Decoded::default();
    out.reset(all.len());
    layout.decoder(&all).decode(payload, &mut out)?;
    Ok(DecodedMessage {
        stamp_ns: out.stamp_ns,
        fields: layout
            .signals()
            .iter()
            .zip(out.fields)
            .map(|(s, f)| (s.path.clone(), f.values, f.rate_hz))
            .collect(),
    })
}

/// The unit of field `path` on a channel: metadata `unit.<path>`, else `unit`.
fn metadata_unit(meta: &BTreeMap<String, String>, path: &str) -> Option<String> {
    meta.get(&format!("unit.{path}"))
        .or_else(|| meta.get("unit"))
        .cloned()
}

/// Open the MCAP file `bytes` (named `source` in messages) and list its signals.
pub fn open_signals<'a>(bytes: &'a [u8], source: &str) -> Result<McapSignals<'a>, IngestError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(IngestError::format(
            source,
            "not an MCAP file: it does not start with the MCAP magic bytes",
        ));
    }
    let mut properties = Vec::new();
    let summary = match mcap::Summary::read(bytes) {
        Ok(s) => s,
        Err(e) => {
            properties.push(("summary".into(), format!("unreadable ({e}); file scanned")));
            None
        }
    };
    let mut schemas: HashMap<u16, SchemaRec> = HashMap::new();
    let mut chans: BTreeMap<u16, ChanScan> = BTreeMap::new();
    if let Some(s) = &summary {
        for (id, sc) in &s.schemas {
            schemas.insert(
                *id,
                SchemaRec {
                    name: sc.name.clone(),
                    encoding: sc.encoding.clone(),
                    data: sc.data.to_vec(),
                },
            );
        }
        for (id, ch) in &s.channels {
            chans.insert(
                *id,
                ChanScan {
                    topic: ch.topic.clone(),
                    schema_id: ch.schema.as_ref().map_or(0, |s| s.id),
                    message_encoding: ch.message_encoding.clone(),
                    metadata: ch.metadata.clone().into_iter().collect(),
                    ..ChanScan::default()
                },
            );
        }
        if let Some(st) = &s.stats {
            for (id, n) in &st.channel_message_counts {
                if let Some(c) = chans.get_mut(id) {
                    c.count = *n;
                }
            }
            properties.push(("messages".into(), st.message_count.to_string()));
        }
        for mi in &s.metadata_indexes {
            // mcap's `metadata` adds offset and length unchecked: a damaged index wraps round
            // into a slice panic. An index that points outside the file is passed over.
            let inside = mi
                .offset
                .checked_add(mi.length)
                .is_some_and(|end| end <= bytes.len() as u64);
            if !inside {
                properties.push((
                    "metadata".into(),
                    format!(
                        "index of `{}` points outside the file (offset {}, length {}); not read",
                        mi.name, mi.offset, mi.length
                    ),
                ));
                continue;
            }
            if let Ok(m) = mcap::read::metadata(bytes, mi) {
                for (k, v) in m.metadata {
                    properties.push((format!("{}.{k}", m.name), v));
                }
            }
        }
    }
    let full_scan = summary.is_none();
    let counted = summary.as_ref().is_some_and(|s| s.stats.is_some());
    let mut records = Records::new(bytes, false);
    let mut first_log_ns: Option<u64> = None;
    let mut library = None;
    loop {
        if !full_scan && records.fed() > PEEK_BYTES {
            break;
        }
        let all_peeked = !full_scan
            && !chans.is_empty()
            && chans.values().all(|c| {
                c.peeked_messages >= RATE_BLOCKS
                    || matches!(c.layout, Some(Err(_)))
                    || (counted && c.seen >= c.count)
            });
        if all_peeked {
            break;
        }
        let more = records.next_with(|rec| match rec {
            Record::Header(h) => library = Some((h.profile, h.library)),
            Record::Schema { header, data } => {
                schemas.entry(header.id).or_insert(SchemaRec {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.to_vec(),
                });
            }
            Record::Channel(ch) => {
                chans.entry(ch.id).or_insert_with(|| ChanScan {
                    topic: ch.topic.clone(),
                    schema_id: ch.schema_id,
                    message_encoding: ch.message_encoding.clone(),
                    metadata: ch.metadata.clone(),
                    ..ChanScan::default()
                });
            }
            Record::Metadata(m) if full_scan => {
                for (k, v) in m.metadata {
                    properties.push((format!("{}.{k}", m.name), v));
                }
            }
            Record::Message { header, data } => {
                first_log_ns.get_or_insert(header.log_time);
                if let Some(c) = chans.get_mut(&header.channel_id) {
                    c.seen += 1;
                    if !counted {
                        c.count += 1;
                    }
                    peek(c, &schemas, header.log_time, &data);
                }
            }
            _ => {}
        });
        if more.is_none() {
            break;
        }
    }
    if let Some((off, m)) = records.damage() {
        properties.push((
            "damage".into(),
            format!("damaged or cut short at byte {off} ({m})"),
        ));
    }
    for sk in records.take_skipped() {
        properties.push((
            "damaged chunk".into(),
            format!("at byte {} ({}), skipped", sk.offset, sk.message),
        ));
    }
    if let Some((profile, lib)) = library {
        if !profile.is_empty() {
            properties.insert(0, ("profile".into(), profile));
        }
        if !lib.is_empty() {
            properties.insert(0, ("library".into(), lib));
        }
    }
    let mut topics: Vec<Topic> = Vec::new();
    let mut signals = Vec::new();
    let mut refs = Vec::new();
    let mut encodings: Vec<String> = Vec::new();
    for (&id, c) in chans.iter_mut() {
        let layout = match c.layout.take() {
            Some(l) => l,
            None => build_layout(
                schemas.get(&c.schema_id),
                &c.message_encoding,
                c.first_payload.as_deref(),
            ),
        };
        let layout = match layout {
            Ok(l) => l,
            Err(e) => {
                properties.push((format!("topic {}", c.topic), format!("not read: {e}")));
                continue;
            }
        };
        if let Some(t) = topics.iter_mut().find(|t| t.name == c.topic) {
            if t.layout.signals() == layout.signals() && t.layout.stamp() == layout.stamp() {
                t.channel_ids.push(id);
            } else {
                properties.push((
                    format!("topic {}", c.topic),
                    format!(
                        "channel {id} has another schema than the topic's first channel; not read"
                    ),
                ));
            }
            continue;
        }
        let enc = format!("{}/{}", layout.encoding(), c.message_encoding);
        if !encodings.contains(&enc) {
            encodings.push(enc.clone());
        }
        let ti = topics.len();
        let schema_name = schemas
            .get(&c.schema_id)
            .map(|s| s.name.clone())
            .unwrap_or_default();
        for (li, fs) in layout.signals().iter().enumerate() {
            let peeked = c.peeked.get(li).map(Vec::as_slice).unwrap_or(&[]);
            let first_rate = c.first_rate.get(li).copied().flatten();
            // A JSON message may leave a field out: one absent from every message looked at
            // has no count to tell.
            let absent = peeked.is_empty() && c.peeked_messages > 0;
            let json = matches!(layout.encoding(), "json" | "jsonschema");
            let len = if json && absent {
                None
            } else {
                fs.fixed_len.or_else(|| peeked.first().map(|p| p.1))
            };
            let (rate_hz, basis) = match fs.shape {
                Shape::Array => match (&fs.rate_field, first_rate) {
                    (Some(f), Some(r)) if r.is_finite() && r > 0.0 => {
                        (Some(r), format!("field `{f}`"))
                    }
                    _ => match fit(peeked) {
                        Some(f) => (
                            Some(f.rate_hz),
                            format!("stamps of the first {} messages", peeked.len()),
                        ),
                        None => (None, "unknown (fewer than two messages seen)".into()),
                    },
                },
                Shape::Scalar => match fit(peeked) {
                    Some(f) if f.is_uniform() => (
                        Some(f.rate_hz),
                        format!("stamps of the first {} messages", peeked.len()),
                    ),
                    Some(_) => (None, "irregular stamps".into()),
                    None => (None, "unknown (fewer than two messages seen)".into()),
                },
            };
            let mut props = vec![
                ("type".to_string(), fs.type_name.clone()),
                ("schema".to_string(), format!("{schema_name} ({enc})")),
                ("time".to_string(), layout.stamp().describe()),
                ("rate".to_string(), basis),
            ];
            if json && absent {
                props.push((
                    "samples".into(),
                    format!("absent from the first {} messages", c.peeked_messages),
                ));
            }
            if fs.shape == Shape::Array && fs.fixed_len.is_none() && len.is_some() {
                props.push((
                    "samples".into(),
                    "message count x the first message's length".into(),
                ));
            }
            signals.push(SignalInfo {
                name: c.topic.clone(),
                field: Some(fs.path.clone()),
                unit: metadata_unit(&c.metadata, &fs.path).or_else(|| fs.unit.clone()),
                rate_hz,
                samples: (counted || full_scan)
                    .then(|| len.map(|l| c.count * l as u64))
                    .flatten(),
                start_ns: peeked.first().map(|p| p.0),
                start_unknown: false,
                properties: props,
            });
            refs.push((ti, li));
        }
        topics.push(Topic {
            name: c.topic.clone(),
            channel_ids: vec![id],
            layout,
        });
    }
    let start_ns = signals.iter().filter_map(|s| s.start_ns).min().or_else(|| {
        summary
            .as_ref()
            .and_then(|s| s.stats.as_ref())
            .map(|st| st.message_start_time as i128)
    });
    let format = if encodings.is_empty() {
        "MCAP".to_string()
    } else {
        format!("MCAP ({})", encodings.join(", "))
    };
    Ok(McapSignals {
        bytes,
        source: source.to_string(),
        format,
        start_ns,
        properties,
        signals,
        refs,
        topics,
        first_log_ns,
    })
}

/// Learn from one message at open: its layout (first message), then the first
/// [`RATE_BLOCKS`] messages' times and lengths.
fn peek(c: &mut ChanScan, schemas: &HashMap<u16, SchemaRec>, log_time: u64, data: &[u8]) {
    if c.peeked_messages >= RATE_BLOCKS {
        return;
    }
    if c.layout.is_none() {
        let schemaless = schemas
            .get(&c.schema_id)
            .is_none_or(|s| s.encoding == "jsonschema");
        if schemaless && c.message_encoding == "json" && data.len() <= MAX_LAYOUT_MESSAGE {
            c.first_payload = Some(data.to_vec());
        }
        let l = build_layout(
            schemas.get(&c.schema_id),
            &c.message_encoding,
            c.first_payload.as_deref(),
        );
        if let Ok(l) = &l {
            let all: Vec<usize> = (0..l.signals().len()).collect();
            c.decoder = Some(l.decoder(&all));
            c.peeked = vec![Vec::new(); all.len()];
            c.first_rate = vec![None; all.len()];
        }
        c.layout = Some(l);
    }
    let (Some(Ok(_)), Some(dec)) = (&c.layout, c.decoder.as_mut()) else {
        return;
    };
    let mut out = Decoded::default();
    out.reset(c.peeked.len());
    if dec.decode(data, &mut out).is_err() {
        return;
    }
    c.peeked_messages += 1;
    let t = out.stamp_ns.unwrap_or(log_time as i128);
    for (k, f) in out.fields.iter().enumerate() {
        if f.values.is_empty() {
            continue;
        }
        if c.peeked[k].is_empty() {
            c.first_rate[k] = f.rate_hz;
        }
        c.peeked[k].push((t, f.values.len()));
    }
}

impl McapSignals<'_> {
    /// Seconds of log time `t` after the file's first message (for warnings).
    fn rel_s(&self, t: u64) -> f64 {
        let base = self.first_log_ns.unwrap_or(t);
        (t as f64 - base as f64) / 1e9
    }
}

/// The state of one wanted signal during a read.
enum Flow {
    /// Scalars waiting to be handed over.
    Stamped { t: Vec<i128>, v: Vec<f64> },
    /// An array with a rate field, or whose rate is known.
    Blocks { rate: Option<f64> },
    /// An array without a rate field, holding its first messages until their stamps say it.
    Holding { held: Vec<(i128, Vec<f64>)> },
}

/// A wanted channel during a read: its decoder and which wanted signals it feeds.
struct Reading {
    decoder: Box<dyn MessageDecoder>,
    /// For each value the decoder gives (in order): the wanted signal's position.
    outs: Vec<usize>,
    out: Decoded,
    topic: usize,
    /// Whether its channel record was seen in the data.
    defined: bool,
    messages: u64,
    bad: u64,
    first_bad: Option<(u64, String)>,
    unstamped: u64,
}

impl SignalFile for McapSignals<'_> {
    fn format_name(&self) -> String {
        self.format.clone()
    }

    crate::source::metadata_accessors!();

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let mut readings: HashMap<u16, Reading> = HashMap::new();
        let mut flows: Vec<Flow> = Vec::with_capacity(wanted.len());
        let mut by_topic: BTreeMap<usize, (Vec<usize>, Vec<usize>)> = BTreeMap::new();
        for (pos, &si) in wanted.iter().enumerate() {
            let Some(&(ti, li)) = self.refs.get(si) else {
                return Err(IngestError::format(
                    &self.source,
                    format!("signal {si} asked for, the file has {}", self.signals.len()),
                ));
            };
            let e = by_topic.entry(ti).or_default();
            e.0.push(li);
            e.1.push(pos);
            let fs = &self.topics[ti].layout.signals()[li];
            flows.push(match fs.shape {
                Shape::Scalar => Flow::Stamped {
                    t: Vec::with_capacity(STAMPED_BATCH),
                    v: Vec::with_capacity(STAMPED_BATCH),
                },
                Shape::Array if fs.rate_field.is_some() => Flow::Blocks { rate: None },
                Shape::Array => Flow::Holding { held: Vec::new() },
            });
        }
        for (&ti, (lis, poss)) in &by_topic {
            let t = &self.topics[ti];
            for &id in &t.channel_ids {
                readings.insert(
                    id,
                    Reading {
                        decoder: t.layout.decoder(lis),
                        outs: poss.clone(),
                        out: Decoded::default(),
                        topic: ti,
                        defined: false,
                        messages: 0,
                        bad: 0,
                        first_bad: None,
                        unstamped: 0,
                    },
                );
            }
        }
        let mut st = ReadState {
            unrated: vec![0; flows.len()],
            flows,
            warnings: Vec::new(),
            wanted,
            signals: &self.signals,
        };
        let mut records = Records::new(self.bytes, false);
        let mut past_data_end = false;
        let mut failed: Option<IngestError> = None;
        while failed.is_none() {
            let more = records.next_with(|rec| match rec {
                Record::Channel(ch) => {
                    if let Some(r) = readings.get_mut(&ch.id) {
                        r.defined = true;
                    }
                }
                Record::Message { header, data } if !past_data_end => {
                    let Some(r) = readings.get_mut(&header.channel_id) else {
                        return;
                    };
                    r.messages += 1;
                    r.out.reset(r.outs.len());
                    if let Err(e) = r.decoder.decode(&data, &mut r.out) {
                        r.bad += 1;
                        r.first_bad.get_or_insert((header.log_time, e));
                        return;
                    }
                    let t = match r.out.stamp_ns {
                        Some(t) => t,
                        None => {
                            if self.topics[r.topic].layout.stamp().path().is_some() {
                                r.unstamped += 1;
                            }
                            header.log_time as i128
                        }
                    };
                    for (j, &pos) in r.outs.iter().enumerate() {
                        if let Err(e) = st.value(pos, t, &r.out.fields[j], sink) {
                            failed = Some(e);
                            return;
                        }
                    }
                }
                Record::DataEnd(_) => past_data_end = true,
                _ => {}
            });
            if more.is_none() {
                break;
            }
        }
        if let Some(e) = failed {
            return Err(e);
        }
        for pos in 0..st.flows.len() {
            st.finish(pos, sink)?;
        }
        let mut warnings = std::mem::take(&mut st.warnings);
        let mut ids: Vec<&u16> = readings.keys().collect();
        ids.sort();
        for id in ids {
            let r = &readings[id];
            let topic = &self.topics[r.topic].name;
            if let Some((t, e)) = &r.first_bad {
                warnings.push(format!(
                    "topic `{topic}`: {} message(s) could not be decoded and were skipped; the first, at log time {:.6} s, because: {e}",
                    r.bad,
                    self.rel_s(*t)
                ));
            }
            if r.unstamped > 0 {
                warnings.push(format!(
                    "topic `{topic}`: {} message(s) without `{}`; timed by log_time instead",
                    r.unstamped,
                    self.topics[r.topic].layout.stamp().describe()
                ));
            }
            if !r.defined && r.messages > 0 {
                warnings.push(format!(
                    "topic `{topic}` (channel {id}) taken from the file's summary section: its channel record in the data was lost to damage"
                ));
            }
        }
        for SkippedChunk {
            offset,
            start_ns,
            end_ns,
            message,
        } in records.take_skipped()
        {
            warnings.push(format!(
                "the chunk at byte {offset} (messages logged {:.3} to {:.3} s after the first) is damaged ({message}) and was skipped: its data is missing, the rest of the file was read",
                self.rel_s(start_ns),
                self.rel_s(end_ns)
            ));
        }
        // The damage is said by whoever turns `ReadEnd::damage` into a warning (with the time
        // read up to), as for the other formats; not here too.
        let damage = records.take_damage().map(|(off, message)| SourceDamage {
            byte_offset: off,
            message,
        });
        Ok(ReadEnd { damage, warnings })
    }
}

/// The wanted signals' state during a read.
struct ReadState<'s> {
    flows: Vec<Flow>,
    /// Per wanted signal: array blocks skipped for want of a rate.
    unrated: Vec<u64>,
    warnings: Vec<String>,
    wanted: &'s [usize],
    signals: &'s [SignalInfo],
}

impl ReadState<'_> {
    fn describe(&self, pos: usize) -> String {
        let s = &self.signals[self.wanted[pos]];
        format!("`{}` field `{}`", s.name, s.field.as_deref().unwrap_or(""))
    }

    /// Take one message's values of wanted signal `pos`, timed `t`.
    fn value(
        &mut self,
        pos: usize,
        t: i128,
        f: &super::layout::FieldOut,
        sink: &mut dyn PieceSink,
    ) -> Result<(), IngestError> {
        if f.values.is_empty() {
            return Ok(());
        }
        match &mut self.flows[pos] {
            Flow::Stamped { t: ts, v } => {
                ts.push(t);
                v.push(f.values[0]);
                if ts.len() >= STAMPED_BATCH {
                    sink.piece(
                        pos,
                        Piece::Stamped {
                            t_ns: ts,
                            values: v,
                        },
                    )?;
                    ts.clear();
                    v.clear();
                }
            }
            Flow::Blocks { rate } => {
                let r = match f.rate_hz {
                    Some(r) if r.is_finite() && r > 0.0 => Some(r),
                    _ => *rate,
                };
                match r {
                    Some(rate_hz) => {
                        *rate = Some(rate_hz);
                        sink.piece(
                            pos,
                            Piece::Block {
                                t_ns: t,
                                rate_hz,
                                values: &f.values,
                            },
                        )?;
                    }
                    None => self.unrated[pos] += 1,
                }
            }
            Flow::Holding { held } => {
                held.push((t, f.values.clone()));
                if held.len() >= RATE_BLOCKS {
                    self.release(pos, sink)?;
                }
            }
        }
        Ok(())
    }

    /// Estimate a holding array's rate from what it holds and hand the blocks over.
    fn release(&mut self, pos: usize, sink: &mut dyn PieceSink) -> Result<(), IngestError> {
        let Flow::Holding { held } = &mut self.flows[pos] else {
            return Ok(());
        };
        let held = std::mem::take(held);
        let stamps: Vec<(i128, usize)> = held.iter().map(|(t, v)| (*t, v.len())).collect();
        let what = self.describe(pos);
        let Some(f) = fit(&stamps) else {
            self.unrated[pos] += held.len() as u64;
            return Ok(());
        };
        if !f.is_uniform() {
            self.warnings.push(format!(
                "{what}: the stamps of the first {} messages stray up to {:.2} sample periods from a uniform grid; rate taken as {} Hz",
                held.len(),
                f.worst_residual,
                f.rate_hz
            ));
        }
        for (t, v) in &held {
            sink.piece(
                pos,
                Piece::Block {
                    t_ns: *t,
                    rate_hz: f.rate_hz,
                    values: v,
                },
            )?;
        }
        self.flows[pos] = Flow::Blocks {
            rate: Some(f.rate_hz),
        };
        Ok(())
    }

    /// Hand over what is left of signal `pos` at the end of the read.
    fn finish(&mut self, pos: usize, sink: &mut dyn PieceSink) -> Result<(), IngestError> {
        match &mut self.flows[pos] {
            Flow::Stamped { t, v } if !t.is_empty() => {
                sink.piece(pos, Piece::Stamped { t_ns: t, values: v })?;
                t.clear();
                v.clear();
                Ok(())
            }
            Flow::Holding { held } if !held.is_empty() => self.release(pos, sink),
            _ => Ok(()),
        }?;
        if self.unrated[pos] > 0 {
            let what = self.describe(pos);
            self.warnings.push(format!(
                "{what}: {} block(s) skipped: no valid rate field value before them, or stamps that do not tell the rate (fewer than two messages, or not advancing)",
                self.unrated[pos]
            ));
        }
        Ok(())
    }
}
