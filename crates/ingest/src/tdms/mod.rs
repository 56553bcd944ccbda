//! NI TDMS files (LabVIEW, NI DAQmx loggers, npTDMS) as a [`SignalFile`].
//!
//! What is read, after NI's public description of the format:
//! - segments one after another (`TDSm` lead-in, version 4712 or 4713), each with optional
//!   metadata and raw data; incremental metadata (a segment without a new object list extends
//!   the previous list, raw data index `0` reuses the object's previous index, `0xFFFFFFFF`
//!   means no data in this segment; a segment without metadata repeats the previous layout);
//! - interleaved and non-interleaved raw data, several chunks per segment, big-endian
//!   segments; a last segment cut short or never closed by its writer is read as far as its
//!   data goes (with [`ReadEnd::damage`]);
//! - channels of i8..i64, u8..u64, f32, f64 (plain and "with unit") and bool, as signals;
//!   string, timestamp, complex and extended-float channels are skipped and listed in the
//!   file's properties (`skipped channel`).
//!
//! Not read: DAQmx raw data (values stored unscaled with the driver's format-changing or
//! digital-line scalers); such a file is refused with an error that says how to convert it.
//! No well-kept Rust crate reads it either (`tdms-rs` 2.0 and `tdms` 0.3, checked: see the
//! branch's report). The `.tdms_index` file is not needed: it repeats the lead-ins and metadata
//! of the `.tdms` file, which the reader walks itself (a `TDSh` file given instead is refused
//! with a pointer to the `.tdms` file).
//!
//! Names: a channel at path `/'group'/'channel'` is the signal `group/channel`, quotes undone
//! (`''` inside a name is one `'`); a `/` inside a group or channel name is kept as it is.
//! Units: the `unit_string` property. Time: `wf_start_time` (a TDMS timestamp, seconds since
//! 1904-01-01 UTC plus 2^-64 fractions) plus `wf_start_offset` (s) is the first sample's time,
//! ns since the Unix epoch; without it the channel's samples are timed from 0 and it is marked
//! [`SignalInfo::start_unknown`]. `wf_increment` (s) gives the
//! rate; a channel without it is listed with no rate, and reading it is refused (its sample
//! times are unknown). A later segment that sets a channel's `wf_start_time` again restarts
//! its clock there. Every other property is listed.
//!
//! Streaming: [`TdmsFile::open`] walks the segments' metadata once (jumping over the raw
//! data); [`SignalFile::read`] walks them again and decodes the wanted channels' raw data
//! straight from the bytes in windows of at most 16384 values, segment by segment, so memory
//! stays flat whatever the file's length ([`TdmsFile::open_with_release`] lets the caller give
//! back a map's pages as it goes). Lengths in a damaged file are checked against the bytes
//! there are before anything is read or allocated.

mod meta;
mod raw;
mod value;

use crate::IngestError;
use crate::source::{PieceSink, ReadEnd, SignalFile, SignalInfo};
use meta::{ObjKind, Object, Stop, Walker};
use raw::{Chan, deliver, extent};
use value::Value;

/// Whether `head` (the first 4 bytes of a file are enough) starts a TDMS file (`TDSm`).
pub fn is_tdms(head: &[u8]) -> bool {
    head.starts_with(b"TDSm")
}

/// Whether `head` starts a `.tdms_index` file (`TDSh`): a format registry sends these to
/// [`TdmsFile::open`] too, which refuses them with a pointer to the `.tdms` file.
pub fn is_tdms_index(head: &[u8]) -> bool {
    head.starts_with(b"TDSh")
}

/// A TDMS file opened over its bytes (a memory map or a buffer).
pub struct TdmsFile<'a> {
    bytes: &'a [u8],
    source: String,
    signals: Vec<SignalInfo>,
    /// The metadata object of each signal (ids in the order the walk meets them).
    signal_obj: Vec<usize>,
    properties: Vec<(String, String)>,
    start_ns: Option<i128>,
    release: Option<&'a dyn Fn(usize)>,
}

impl std::fmt::Debug for TdmsFile<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TdmsFile")
            .field("source", &self.source)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

/// A channel's time base as its properties give it.
struct Timing {
    start_ns: Option<i128>,
    step_s: Option<f64>,
}

fn timing(obj: &Object) -> Timing {
    let offset_s = obj
        .prop("wf_start_offset")
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let start_ns = match obj.prop("wf_start_time") {
        // A start beyond i128 ns (a damaged offset) is no start.
        Some(Value::Time(ns)) => ns.checked_add((offset_s * 1e9).round() as i128),
        _ => None,
    };
    // A step is usable when it is positive and its rate finite: a subnormal increment (a
    // damaged file) would give an infinite rate.
    let step_s = obj
        .prop("wf_increment")
        .and_then(Value::as_f64)
        .filter(|s| s.is_finite() && *s > 0.0 && (1.0 / s).is_finite());
    Timing { start_ns, step_s }
}

/// Properties shown apart from the ones the reader interprets.
const INTERPRETED: [&str; 4] = [
    "unit_string",
    "wf_increment",
    "wf_start_time",
    "wf_start_offset",
];

impl<'a> TdmsFile<'a> {
    /// Read the metadata of every segment. `source` names the file in messages. Refused: a
    /// file that is not TDMS, a `.tdms_index` file, DAQmx raw data, a file whose first
    /// segment is unreadable. Damage after the first segment is found again (and reported)
    /// by [`SignalFile::read`].
    pub fn open(bytes: &'a [u8], source: &str) -> Result<TdmsFile<'a>, IngestError> {
        Self::open_with_release(bytes, source, None)
    }

    /// [`Self::open`], and call `release(upto)` as the reader is done with the bytes before
    /// `upto` (after each segment, at open and in [`SignalFile::read`]), so the caller can give
    /// a memory map's pages back (`madvise`), as [`crate::mcap::stream`]'s `release`
    /// does: a mapped file's pages otherwise stay resident once touched (and the kernel maps
    /// cached pages around each one touched), so memory would grow with the file. Released
    /// bytes may be touched again by a later read; their pages are then read back in.
    pub fn open_with_release(
        bytes: &'a [u8],
        source: &str,
        release: Option<&'a dyn Fn(usize)>,
    ) -> Result<TdmsFile<'a>, IngestError> {
        if is_tdms_index(bytes) {
            return Err(IngestError::format(
                source,
                "this is a TDMS index file (`.tdms_index`); give the `.tdms` file beside it (the index is not needed)",
            ));
        }
        if !is_tdms(bytes) {
            return Err(IngestError::format(
                source,
                format!(
                    "not a TDMS file: it starts with {:?}, expected `TDSm`",
                    String::from_utf8_lossy(&bytes[..bytes.len().min(4)])
                ),
            ));
        }
        let mut w = Walker::new(bytes, source);
        let mut samples: Vec<u64> = Vec::new();
        let mut first_timing: Vec<Option<(Option<i128>, Option<f64>)>> = Vec::new();
        let mut dtypes: Vec<Option<value::Dtype>> = Vec::new();
        loop {
            match w.next_segment() {
                Ok(Some(seg)) => {
                    // Only the metadata was read, but the kernel maps cached pages around
                    // it: all up to the segment's end is given back.
                    if let Some(r) = release {
                        r(seg.raw_end);
                    }
                    let ext = extent(&seg);
                    for (e, &(id, ix, _)) in seg.entries.iter().enumerate() {
                        if samples.len() <= id {
                            samples.resize(id + 1, 0);
                            first_timing.resize(id + 1, None);
                            dtypes.resize(id + 1, None);
                        }
                        let n = ix.count.saturating_mul(ext.chunks)
                            + ext.tail.get(e).copied().unwrap_or(0);
                        samples[id] = samples[id].saturating_add(n);
                        dtypes[id].get_or_insert(ix.dtype);
                        if n > 0 && first_timing[id].is_none() {
                            let t = timing(&w.objects[id]);
                            first_timing[id] = Some((t.start_ns, t.step_s));
                        }
                    }
                    if seg.cut.is_some() {
                        break;
                    }
                }
                Ok(None) => break,
                Err(Stop::Refuse(e)) => return Err(e),
                Err(Stop::Damage(d)) if w.segments == 0 => {
                    return Err(IngestError::format(
                        source,
                        format!(
                            "damaged TDMS file: {} (byte {}); nothing before it to read",
                            d.message, d.byte_offset
                        ),
                    ));
                }
                Err(Stop::Damage(_)) => break,
            }
        }
        let mut file = TdmsFile {
            bytes,
            source: source.to_string(),
            signals: Vec::new(),
            signal_obj: Vec::new(),
            properties: Vec::new(),
            start_ns: None,
            release,
        };
        let mut skipped = Vec::new();
        for (id, obj) in w.objects.iter().enumerate() {
            match &obj.kind {
                ObjKind::Root => file
                    .properties
                    .extend(obj.props.iter().map(|(k, v)| (k.clone(), v.show()))),
                ObjKind::Group(g) => file.properties.extend(
                    obj.props
                        .iter()
                        .map(|(k, v)| (format!("{g}/{k}"), v.show())),
                ),
                ObjKind::Channel { group, channel } => {
                    let name = format!("{group}/{channel}");
                    let Some(dtype) = dtypes.get(id).copied().flatten() else {
                        continue; // a channel that never holds data
                    };
                    if !dtype.numeric() {
                        skipped.push(format!("{name} ({})", dtype.name()));
                        continue;
                    }
                    let (start_ns, step_s) = first_timing[id].unwrap_or((None, None));
                    let mut properties = vec![("data type".to_string(), dtype.name())];
                    properties.extend(
                        obj.props
                            .iter()
                            .filter(|(k, _)| !INTERPRETED.contains(&k.as_str()))
                            .map(|(k, v)| (k.clone(), v.show())),
                    );
                    if step_s.is_none() {
                        properties.push((
                            "time base".into(),
                            "none: no usable wf_increment (missing, or not a positive time step), so the sample rate is unknown".into(),
                        ));
                    }
                    file.start_ns = match (file.start_ns, start_ns) {
                        (Some(a), Some(b)) => Some(a.min(b)),
                        (a, b) => a.or(b),
                    };
                    file.signals.push(SignalInfo {
                        name,
                        field: None,
                        unit: match obj.prop("unit_string") {
                            Some(Value::Str(u)) if !u.is_empty() => Some(u.clone()),
                            _ => None,
                        },
                        rate_hz: step_s.map(|s| 1.0 / s),
                        samples: Some(samples[id]),
                        start_ns,
                        start_unknown: start_ns.is_none(),
                        properties,
                    });
                    file.signal_obj.push(id);
                }
            }
        }
        file.properties
            .push(("segments".into(), w.segments.to_string()));
        for s in skipped {
            file.properties.push(("skipped channel".into(), s));
        }
        Ok(file)
    }
}

impl SignalFile for TdmsFile<'_> {
    fn format_name(&self) -> String {
        "TDMS".into()
    }

    crate::source::metadata_accessors!();

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let n_obj = self.signal_obj.iter().max().map_or(0, |m| m + 1);
        let mut chans: Vec<Option<Chan>> = vec![None; n_obj];
        for (k, &s) in wanted.iter().enumerate() {
            let info = self.signals.get(s).ok_or_else(|| {
                IngestError::format(
                    &self.source,
                    format!("signal {s} asked for, the file has {}", self.signals.len()),
                )
            })?;
            let rate_hz = info.rate_hz.ok_or_else(|| {
                IngestError::format(
                    &self.source,
                    format!(
                        "channel `{}` has no usable wf_increment property (missing, or not a positive time step), so its sample rate is unknown; bogieval reads waveform channels only",
                        info.name
                    ),
                )
            })?;
            chans[self.signal_obj[s]] = Some(Chan {
                wanted: k,
                base_ns: info.start_ns.unwrap_or(0),
                step_ns: 1e9 / rate_hz,
                rate_hz,
                counted: 0,
                buf: Vec::with_capacity(raw::WINDOW),
            });
        }
        let mut end = ReadEnd::default();
        let mut w = Walker::new(self.bytes, &self.source);
        loop {
            let seg = match w.next_segment() {
                Ok(Some(seg)) => seg,
                Ok(None) => break,
                Err(Stop::Refuse(e)) => return Err(e),
                Err(Stop::Damage(d)) => {
                    end.damage = Some(d);
                    break;
                }
            };
            // A channel whose start time a segment changes restarts its clock there (a
            // writer that repeats the same start in every segment does not).
            for (id, obj) in w.objects.iter_mut().enumerate() {
                if std::mem::take(&mut obj.timing_changed)
                    && let Some(Some(c)) = chans.get_mut(id)
                    && let Some(start) = timing(obj).start_ns
                    && start != c.base_ns
                    && c.counted > 0
                {
                    c.base_ns = start;
                    c.counted = 0;
                }
            }
            let partial = deliver(&seg, self.bytes, &mut chans, sink)?;
            if let Some(r) = self.release {
                r(seg.raw_end);
            }
            if let Some(cut) = seg.cut {
                end.damage = Some(cut);
                break;
            }
            if partial {
                end.warnings.push(format!(
                    "the raw data of the segment at byte {} ({} bytes) is not a whole number of {}-byte chunks; the last, partial chunk was read as far as it goes",
                    seg.start,
                    seg.raw_end - seg.raw_start,
                    seg.chunk_bytes
                ));
            }
        }
        end.warnings.append(&mut w.warnings);
        Ok(end)
    }
}

#[cfg(test)]
mod tests;
