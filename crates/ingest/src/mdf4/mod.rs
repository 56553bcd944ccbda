//! ASAM MDF 4 files (`.mf4`: HBK, Dewesoft, imc, Vector, asammdf) as a [`SignalFile`].
//!
//! What is read, after ASAM's public description of MDF 4.x:
//! - the ID block (`MDF     `, version 4.00 to 4.2x; MDF 3 is refused with a clear error) and
//!   the HD block's start time (ns since the Unix epoch, UTC unless the file flags it as local
//!   time, which is then taken as it is and said in the properties);
//! - data groups and their channel groups, sorted (one group per data group) or unsorted
//!   (record ids 1, 2, 4 or 8 bytes; VLSD groups in them are stepped over);
//! - channels of unsigned and signed integers (any bit offset and width up to 64, little- and
//!   big-endian) and 32/64-bit floats, with CC conversions identity, linear and rational;
//!   channels of other types or with other conversions (tables, text, formulas) are skipped and
//!   listed in the file's properties (`skipped channel`, with the reason);
//! - invalidation bits: an invalid sample is given as NaN and counted in a warning;
//! - data in DT blocks, DZ blocks (deflate and transposed deflate, via `flate2`), DL lists and
//!   HL headers; a record may straddle two blocks. MDF 4.2's column storage (DV/DI) is refused.
//!
//! Time: each channel group's master channel (`cn_type` 2, or 3 for a virtual master such as
//! a cycle counter, converted by its CC) with sync type time, in s from the HD start. A group
//! whose master is a uniform ramp is delivered as [`Piece::Block`]s at its rate (checked on
//! every window of records; a window that is not uniform comes as [`Piece::Stamped`]); an
//! irregular master gives `Piece::Stamped`. The rate in [`SignalInfo`] is taken from the first
//! records of the group at [`Mdf4File::open`]. A group without a time master is listed, but
//! reading its channels is refused (their sample times are unknown).
//!
//! Names: a signal is named by its channel name. Where the same name occurs more than once in
//! the file (say `Temp` in two channel groups), each of those becomes `group/name`, `group`
//! being the channel group's acquisition name, else `CG<n>` (its 1-based place in the file);
//! a name still repeated after that gets `#2`, `#3`, ... in file order. Master channels are the
//! time base, not signals. Units: the channel's unit (TX or MD block), else its conversion's.
//!
//! Streaming: metadata is read at open (a few hundred bytes per channel); [`SignalFile::read`]
//! then walks each data group's blocks once, one block at a time (a DZ block is inflated into
//! a reused buffer), and delivers windows of at most [`WINDOW`] records. The wanted channels
//! of one data group progress together; data groups are read one after another, the smaller
//! first. [`Mdf4File::open_with_release`] lets the caller give back a map's pages as it goes.

mod blocks;
mod data;
mod records;

use crate::IngestError;
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo, SourceDamage};
use blocks::{BadBlock, Conversion, block, conversion, text};
use records::{Field, RecordKind, walk};

/// Records per delivered piece at most.
pub const WINDOW: usize = 16_384;

/// Records read at open to tell whether a master is a uniform ramp, and its rate.
const PROBE: usize = 1024;

/// Whether `head` (at least the first 10 bytes) starts an MDF 4 file: the `MDF     ` id (or
/// `UnFinMF ` of a file its writer did not finalize) and a version 4.x.
pub fn is_mdf4(head: &[u8]) -> bool {
    is_mdf(head) && head.get(8..10) == Some(b"4.")
}

/// Whether `head` (8 bytes are enough) starts an MDF file of any version: a format registry
/// sends these to [`Mdf4File::open`], which refuses MDF 3 with an error that says so.
pub fn is_mdf(head: &[u8]) -> bool {
    head.starts_with(b"MDF     ") || head.starts_with(b"UnFinMF ")
}

/// A channel group's time base.
#[derive(Debug, Clone)]
enum Master {
    /// A master channel stored in the record.
    Stored(Field),
    /// A virtual master: the record's index, converted.
    Virtual(Conversion),
    /// No time master: the reason.
    None(String),
}

/// One channel group.
#[derive(Debug, Clone)]
struct Group {
    label: String,
    master: Master,
    /// Uniform rate found at open, Hz.
    rate_hz: Option<f64>,
    first_s: Option<f64>,
}

/// One data group.
#[derive(Debug, Clone)]
struct DataGroup {
    data_link: u64,
    rec_id_size: u8,
    kinds: Vec<RecordKind>,
    /// The channel group (index into `groups`) of each record kind.
    groups: Vec<usize>,
    /// Bytes of record data, from the cycle counts (for the reading order).
    size: u64,
}

/// An MDF 4 file opened over its bytes (a memory map or a buffer).
pub struct Mdf4File<'a> {
    bytes: &'a [u8],
    source: String,
    version: String,
    start_ns: Option<i128>,
    properties: Vec<(String, String)>,
    signals: Vec<SignalInfo>,
    /// Channel group and field of each signal.
    fields: Vec<(usize, Field)>,
    groups: Vec<Group>,
    dgs: Vec<DataGroup>,
    release: Option<&'a dyn Fn(usize)>,
}

impl std::fmt::Debug for Mdf4File<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mdf4File")
            .field("source", &self.source)
            .field("version", &self.version)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

fn refuse(source: &str, e: BadBlock) -> IngestError {
    IngestError::format(
        source,
        format!("damaged MDF file: {} (byte {})", e.message, e.at),
    )
}

/// A chain of blocks linked by their link 0, bounded so a loop in a damaged file ends.
fn chain(bytes: &[u8], first: u64, id: &[u8; 2]) -> Result<Vec<u64>, BadBlock> {
    let mut out = Vec::new();
    let mut at = first;
    while at != 0 {
        if out.len() > bytes.len() / 24 {
            return Err(blocks::bad(at, "a chain of blocks loops back on itself"));
        }
        let b = block(bytes, at, &[id])?;
        out.push(at);
        at = b.link(0);
    }
    Ok(out)
}

impl<'a> Mdf4File<'a> {
    /// Read the metadata (ID, HD, DG, CG, CN, CC, TX/MD blocks) and the first records of each
    /// channel group (for the rate). Refused: a file that is not MDF 4 (MDF 3 named as such),
    /// metadata that is damaged.
    pub fn open(bytes: &'a [u8], source: &str) -> Result<Mdf4File<'a>, IngestError> {
        Self::open_with_release(bytes, source, None)
    }

    /// [`Self::open`], and call `release(upto)` after each data block (at open and in
    /// [`SignalFile::read`]) with the block's end, so the caller can give a memory map's pages
    /// before it back (`madvise`), as [`crate::mcap::stream`]'s `release` does: a
    /// mapped file's pages otherwise stay resident once touched, so memory would grow with the
    /// file. Writers put a data group's blocks in file order; where the file interleaves data
    /// groups or puts metadata first, released pages are touched again later and read back
    /// in (correct, a little slower).
    pub fn open_with_release(
        bytes: &'a [u8],
        source: &str,
        release: Option<&'a dyn Fn(usize)>,
    ) -> Result<Mdf4File<'a>, IngestError> {
        if !is_mdf(bytes) {
            return Err(IngestError::format(
                source,
                format!(
                    "not an MDF file: it starts with {:?}, expected `MDF     `",
                    String::from_utf8_lossy(&bytes[..bytes.len().min(8)])
                ),
            ));
        }
        let version = String::from_utf8_lossy(bytes.get(8..16).unwrap_or_default())
            .trim()
            .to_string();
        if bytes.len() < 64 {
            return Err(IngestError::format(
                source,
                format!(
                    "cut short: {} bytes, an MDF file has a 64-byte id block",
                    bytes.len()
                ),
            ));
        }
        if !version.starts_with("4.") {
            return Err(IngestError::format(
                source,
                format!(
                    "MDF version {version}: bogieval reads MDF 4 only; convert it (e.g. asammdf: `MDF(path).convert(\"4.10\").save(...)`)"
                ),
            ));
        }
        let mut properties = vec![(
            "program".to_string(),
            String::from_utf8_lossy(&bytes[16..24]).trim().to_string(),
        )];
        let unfinished = u16::from_le_bytes([bytes[60], bytes[61]]);
        if bytes.starts_with(b"UnFinMF ") || unfinished != 0 {
            properties.push((
                "unfinalized".into(),
                format!("yes (flags 0x{unfinished:04X}): sample counts may be wrong"),
            ));
        }
        let hd = block(bytes, 64, &[b"HD"]).map_err(|e| refuse(source, e))?;
        let time_flags = hd.u8(12);
        let start_ns = Some(hd.u64(0) as i128);
        if time_flags & 1 == 1 {
            properties.push((
                "start time".into(),
                "local time (no time zone in the file)".into(),
            ));
        }
        if let Ok(Some(c)) = text(bytes, hd.link(5))
            && !c.is_empty()
        {
            properties.push(("comment".into(), c));
        }
        let mut file = Mdf4File {
            bytes,
            source: source.to_string(),
            version,
            start_ns,
            properties,
            signals: Vec::new(),
            fields: Vec::new(),
            groups: Vec::new(),
            dgs: Vec::new(),
            release,
        };
        file.read_groups(hd.link(0))
            .map_err(|e| refuse(source, e))?;
        file.name_signals();
        file.probe_rates();
        Ok(file)
    }

    fn read_groups(&mut self, dg_first: u64) -> Result<(), BadBlock> {
        let b = self.bytes;
        let mut skipped = Vec::new();
        for dg_at in chain(b, dg_first, b"DG")? {
            let dg = block(b, dg_at, &[b"DG"])?;
            let rec_id_size = dg.u8(0);
            let mut dgrp = DataGroup {
                data_link: dg.link(2),
                rec_id_size,
                kinds: Vec::new(),
                groups: Vec::new(),
                size: 0,
            };
            for cg_at in chain(b, dg.link(1), b"CG")? {
                let cg = block(b, cg_at, &[b"CG"])?;
                let g = self.groups.len();
                let label = text(b, cg.link(2))?
                    .filter(|s| !s.is_empty())
                    .unwrap_or_else(|| format!("CG{}", g + 1));
                let cycles = cg.u64(8);
                let flags = cg.u16(16);
                let data_bytes = cg.u32(24) as usize;
                let inval_bytes = cg.u32(28) as usize;
                let vlsd = flags & 1 == 1;
                dgrp.kinds.push(RecordKind {
                    record_id: cg.u64(0),
                    len: (!vlsd).then_some(data_bytes + inval_bytes),
                });
                dgrp.groups.push(g);
                let rec = (rec_id_size as u64).saturating_add((data_bytes + inval_bytes) as u64);
                dgrp.size = dgrp.size.saturating_add(cycles.saturating_mul(rec));
                let mut group = Group {
                    label: label.clone(),
                    master: Master::None("it has no master channel".into()),
                    rate_hz: None,
                    first_s: None,
                };
                for cn_at in chain(b, cg.link(1), b"CN")? {
                    let cn = block(b, cn_at, &[b"CN"])?;
                    let name = text(b, cn.link(2))?.unwrap_or_default();
                    let (conv, cc_unit) = conversion(b, cn.link(4))?;
                    let unit = text(b, cn.link(6))?.filter(|u| !u.is_empty()).or(cc_unit);
                    let cn_type = cn.u8(0);
                    let sync = cn.u8(1);
                    let cn_flags = cn.u32(12);
                    let field = Field {
                        byte_offset: cn.u32(4) as usize,
                        bit_offset: cn.u8(3) as u32,
                        bit_count: cn.u32(8),
                        data_type: cn.u8(2),
                        conv: conv.clone(),
                        inval_bit: (cn_flags & 2 != 0).then_some(cn.u32(16)),
                        data_bytes,
                    };
                    if cn_type == 2 || cn_type == 3 {
                        group.master = if sync != 1 {
                            Master::None(format!(
                                "its master channel `{name}` is not time (sync type {sync}: {})",
                                match sync {
                                    2 => "angle",
                                    3 => "distance",
                                    4 => "index",
                                    _ => "none",
                                }
                            ))
                        } else if cn_type == 3 {
                            Master::Virtual(conv)
                        } else {
                            match field.check(data_bytes, inval_bytes) {
                                Ok(()) => Master::Stored(Field {
                                    inval_bit: None,
                                    ..field
                                }),
                                Err(why) => Master::None(format!(
                                    "its master channel `{name}` cannot be read: {why}"
                                )),
                            }
                        };
                        continue;
                    }
                    let why = if vlsd {
                        Err("in a variable-length group".to_string())
                    } else if cn_type != 0 {
                        Err(format!("channel type {cn_type} (not fixed-length data)"))
                    } else if cn.link(1) != 0 {
                        Err("a composed channel (structure or array)".to_string())
                    } else if cn_flags & 1 != 0 {
                        Err("all its values are flagged invalid".to_string())
                    } else {
                        field.check(data_bytes, inval_bytes)
                    };
                    if let Err(why) = why {
                        skipped.push(format!("{label}/{name} ({why})"));
                        continue;
                    }
                    let mut props = vec![
                        ("channel group".to_string(), label.clone()),
                        ("data type".to_string(), type_name(&field)),
                    ];
                    if field.conv != Conversion::Identity {
                        props.push(("conversion".into(), field.conv.describe()));
                    }
                    if let Ok(Some(c)) = text(b, cn.link(7))
                        && !c.is_empty()
                    {
                        props.push(("comment".into(), c));
                    }
                    self.signals.push(SignalInfo {
                        name,
                        field: None,
                        unit,
                        rate_hz: None,
                        samples: Some(cycles),
                        start_ns: None,
                        start_unknown: false,
                        properties: props,
                    });
                    self.fields.push((g, field));
                }
                self.groups.push(group);
            }
            self.dgs.push(dgrp);
        }
        self.properties
            .push(("data groups".into(), self.dgs.len().to_string()));
        self.properties
            .push(("channel groups".into(), self.groups.len().to_string()));
        for s in skipped {
            self.properties.push(("skipped channel".into(), s));
        }
        Ok(())
    }

    /// Apply the naming rule of the module docs.
    fn name_signals(&mut self) {
        let count = |names: &[String], n: &str| names.iter().filter(|m| *m == n).count();
        let plain: Vec<String> = self.signals.iter().map(|s| s.name.clone()).collect();
        let mut named: Vec<String> = plain
            .iter()
            .enumerate()
            .map(|(i, n)| {
                if count(&plain, n) > 1 {
                    format!("{}/{n}", self.groups[self.fields[i].0].label)
                } else {
                    n.clone()
                }
            })
            .collect();
        for i in 0..named.len() {
            let before = named[..i].iter().filter(|m| **m == named[i]).count();
            if before > 0 {
                named[i] = format!("{}#{}", named[i], before + 1);
            }
        }
        for (s, n) in self.signals.iter_mut().zip(named) {
            s.name = n;
        }
    }

    /// Read the first records of every channel group with a time master: its first time and,
    /// when the times form a uniform ramp, its rate.
    fn probe_rates(&mut self) {
        for d in 0..self.dgs.len() {
            let dg = &self.dgs[d];
            let mut times: Vec<Vec<f64>> = vec![Vec::new(); dg.kinds.len()];
            let groups = &self.groups;
            let mut index = vec![0u64; dg.kinds.len()];
            walk(
                self.bytes,
                dg.data_link,
                dg.rec_id_size,
                &dg.kinds,
                self.release,
                &mut |k, rec| {
                    let t = master_time(&groups[dg.groups[k]].master, rec, index[k]);
                    index[k] += 1;
                    if let Some(t) = t
                        && times[k].len() < PROBE
                    {
                        times[k].push(t);
                    }
                    times.iter().zip(&dg.groups).any(|(t, &g)| {
                        t.len() < PROBE && !matches!(groups[g].master, Master::None(_))
                    })
                },
            );
            for (k, t) in times.iter().enumerate() {
                let g = dg.groups[k];
                self.groups[g].first_s = t.first().copied();
                self.groups[g].rate_hz = uniform_rate(t);
            }
        }
        for (s, (g, _)) in self.signals.iter_mut().zip(&self.fields) {
            let grp = &self.groups[*g];
            s.rate_hz = grp.rate_hz;
            s.start_ns = grp
                .first_s
                .map(|t| self.start_ns.unwrap_or(0) + (t * 1e9).round() as i128);
            if let Master::None(why) = &grp.master {
                s.properties
                    .push(("time base".into(), format!("none: {why}")));
            }
        }
    }
}

/// The time of a record, s from the HD start, by the group's master.
#[inline]
fn master_time(m: &Master, rec: &[u8], index: u64) -> Option<f64> {
    match m {
        Master::Stored(f) => Some(f.value(rec).0),
        Master::Virtual(c) => Some(c.apply(index as f64)),
        Master::None(_) => None,
    }
}

/// The rate of `t` when it is a uniform ramp (at least 2 samples), Hz.
fn uniform_rate(t: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let step = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    // A subnormal step (a damaged master) would give an infinite rate: such a master is not
    // a uniform ramp either.
    (step > 0.0 && step.is_finite() && on_grid(t, t[0], step))
        .then(|| 1.0 / step)
        .filter(|r| r.is_finite())
}

/// Whether every `t[i]` is within 1e-4 of a step of `t0 + i step`.
fn on_grid(t: &[f64], t0: f64, step: f64) -> bool {
    let tol = 1e-4 * step;
    t.iter()
        .enumerate()
        .all(|(i, &ti)| (ti - (t0 + i as f64 * step)).abs() <= tol)
}

fn type_name(f: &Field) -> String {
    let kind = match f.data_type {
        0 | 1 => "u",
        2 | 3 => "i",
        _ => "f",
    };
    let order = if f.data_type % 2 == 1 { "BE" } else { "LE" };
    format!("{kind}{} {order}", f.bit_count)
}

/// A channel group's reading state.
struct GroupRead {
    /// (index into `wanted`, field, buffer)
    chans: Vec<(usize, Field, Vec<f64>)>,
    times: Vec<f64>,
    stamps: Vec<i128>,
    index: u64,
    invalid: Vec<u64>,
}

impl SignalFile for Mdf4File<'_> {
    fn format_name(&self) -> String {
        format!("MDF {}", self.version)
    }

    crate::source::metadata_accessors!();

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let mut reads: Vec<Option<GroupRead>> = (0..self.groups.len()).map(|_| None).collect();
        for (k, &s) in wanted.iter().enumerate() {
            let (g, field) = self.fields.get(s).ok_or_else(|| {
                IngestError::format(
                    &self.source,
                    format!("signal {s} asked for, the file has {}", self.signals.len()),
                )
            })?;
            if let Master::None(why) = &self.groups[*g].master {
                return Err(IngestError::format(
                    &self.source,
                    format!(
                        "channel `{}`: its channel group `{}` has no time base ({why}), so its sample times are unknown",
                        self.signals[s].name, self.groups[*g].label
                    ),
                ));
            }
            let r = reads[*g].get_or_insert_with(|| GroupRead {
                chans: Vec::new(),
                times: Vec::with_capacity(WINDOW),
                stamps: Vec::new(),
                index: 0,
                invalid: Vec::new(),
            });
            r.chans.push((k, field.clone(), Vec::with_capacity(WINDOW)));
            r.invalid.push(0);
        }
        let mut order: Vec<usize> = (0..self.dgs.len())
            .filter(|&d| self.dgs[d].groups.iter().any(|&g| reads[g].is_some()))
            .collect();
        order.sort_by_key(|&d| self.dgs[d].size);
        let mut end = ReadEnd::default();
        let t0 = self.start_ns.unwrap_or(0);
        for d in order {
            let dg = &self.dgs[d];
            let mut failed: Option<IngestError> = None;
            let damage = walk(
                self.bytes,
                dg.data_link,
                dg.rec_id_size,
                &dg.kinds,
                self.release,
                &mut |k, rec| {
                    let g = dg.groups[k];
                    let Some(r) = reads[g].as_mut() else {
                        return true;
                    };
                    let t = master_time(&self.groups[g].master, rec, r.index).unwrap_or(f64::NAN);
                    r.index += 1;
                    r.times.push(t);
                    for (c, (_, f, buf)) in r.chans.iter_mut().enumerate() {
                        let (v, ok) = f.value(rec);
                        buf.push(v);
                        r.invalid[c] += u64::from(!ok);
                    }
                    if r.times.len() >= WINDOW
                        && let Err(e) = flush(r, self.groups[g].rate_hz, t0, sink)
                    {
                        failed = Some(e);
                        return false;
                    }
                    true
                },
            );
            if let Some(e) = failed {
                return Err(e);
            }
            for &g in &dg.groups {
                if let Some(r) = reads[g].as_mut() {
                    flush(r, self.groups[g].rate_hz, t0, sink)?;
                    for (c, (k, _, _)) in r.chans.iter().enumerate() {
                        if r.invalid[c] > 0 {
                            end.warnings.push(format!(
                                "channel `{}`: {} sample(s) flagged invalid in the file were given as NaN",
                                self.signals[wanted[*k]].name, r.invalid[c]
                            ));
                        }
                    }
                }
            }
            if let Some(bad) = damage {
                end.damage = Some(SourceDamage {
                    byte_offset: bad.at,
                    message: format!(
                        "channel group `{}`: {}",
                        dg.groups
                            .iter()
                            .map(|&g| self.groups[g].label.as_str())
                            .collect::<Vec<_>>()
                            .join("`, `"),
                        bad.message
                    ),
                });
                break;
            }
        }
        Ok(end)
    }
}

/// Deliver a group's buffered records: as a block when the times are on the group's uniform
/// grid, else stamped.
fn flush(
    r: &mut GroupRead,
    rate_hz: Option<f64>,
    t0_ns: i128,
    sink: &mut dyn PieceSink,
) -> Result<(), IngestError> {
    if r.times.is_empty() {
        return Ok(());
    }
    let first = r.times[0];
    let uniform = rate_hz.filter(|&rate| on_grid(&r.times, first, 1.0 / rate));
    if uniform.is_none() {
        r.stamps.clear();
        r.stamps
            .extend(r.times.iter().map(|&t| t0_ns + (t * 1e9).round() as i128));
    }
    for (k, _, buf) in &mut r.chans {
        let piece = match uniform {
            Some(rate_hz) => Piece::Block {
                t_ns: t0_ns + (first * 1e9).round() as i128,
                rate_hz,
                values: buf,
            },
            None => Piece::Stamped {
                t_ns: &r.stamps,
                values: buf,
            },
        };
        sink.piece(*k, piece)?;
        buf.clear();
    }
    r.times.clear();
    Ok(())
}

#[cfg(test)]
mod tests;
