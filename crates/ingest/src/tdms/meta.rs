//! TDMS segment lead-ins and metadata: the object list, raw data indexes and properties as they
//! accumulate from segment to segment.
//!
//! A [`Walker`] steps from segment to segment (by each lead-in's next-segment offset) and keeps
//! the state TDMS's incremental metadata needs: every object seen so far with its last raw data
//! index and properties, and the current object list (the order of the raw data). It never
//! reads raw data; [`super::raw`] does, from the [`Segment`] layout it returns.

use super::value::{Dtype, Value, read_value};
use crate::IngestError;
use crate::source::SourceDamage;
use std::collections::HashMap;

/// Length of a segment's lead-in: tag, ToC mask, version, next-segment and raw-data offsets.
pub(super) const LEAD_IN: usize = 28;

const TOC_META_DATA: u32 = 1 << 1;
const TOC_NEW_OBJ_LIST: u32 = 1 << 2;
const TOC_RAW_DATA: u32 = 1 << 3;
const TOC_INTERLEAVED: u32 = 1 << 5;
const TOC_BIG_ENDIAN: u32 = 1 << 6;
const TOC_DAQMX_RAW: u32 = 1 << 7;

/// The raw data index of an object in a segment: what one chunk holds of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RawIndex {
    pub dtype: Dtype,
    /// Values per chunk.
    pub count: u64,
    /// Bytes per chunk (for strings, as the index says; else `count` times the type's size).
    pub bytes: u64,
}

/// What a TDMS path names.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum ObjKind {
    Root,
    Group(String),
    Channel { group: String, channel: String },
}

/// One object (root, group or channel) as the metadata so far describes it.
#[derive(Debug, Clone)]
pub(super) struct Object {
    pub path: String,
    pub kind: ObjKind,
    pub last_index: Option<RawIndex>,
    /// Properties in the order first seen; a later segment's value replaces an earlier one.
    pub props: Vec<(String, Value)>,
    /// Set when a segment's metadata gives this object a (new) `wf_start_time`: the reader
    /// restarts the channel's clock there.
    pub timing_changed: bool,
}

impl Object {
    pub fn prop(&self, key: &str) -> Option<&Value> {
        self.props.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }
}

/// One segment's raw data layout.
#[derive(Debug, Clone)]
pub(super) struct Segment {
    /// Byte offset of the lead-in.
    pub start: usize,
    pub big_endian: bool,
    pub interleaved: bool,
    /// The raw data: byte range in the file (cut at the end of the file when it runs past).
    pub raw_start: usize,
    pub raw_end: usize,
    /// Objects with data in this segment, in raw data order: (object id, index, byte offset
    /// of its data within a chunk; for interleaved data, within a row).
    pub entries: Vec<(usize, RawIndex, u64)>,
    /// Bytes per chunk (interleaved: per row times the common count).
    pub chunk_bytes: u64,
    /// Set when the raw data is shorter than the lead-in says (a file cut while written).
    pub cut: Option<SourceDamage>,
}

/// Why the walk stopped before the end of the file.
#[derive(Debug)]
pub(super) enum Stop {
    /// The file is damaged or cut here; what came before stands.
    Damage(SourceDamage),
    /// The file holds something bogieval refuses to read (DAQmx raw data).
    Refuse(IngestError),
}

/// Steps through the segments of a TDMS file held in memory.
pub(super) struct Walker<'a> {
    bytes: &'a [u8],
    file: &'a str,
    pos: usize,
    pub segments: usize,
    pub objects: Vec<Object>,
    by_path: HashMap<String, usize>,
    /// The current object list: (object id, index of this segment or `None` for no data).
    list: Vec<(usize, Option<RawIndex>)>,
    pub warnings: Vec<String>,
}

fn damage(at: usize, message: String) -> Stop {
    Stop::Damage(SourceDamage {
        byte_offset: at as u64,
        message,
    })
}

/// A bounded reader over the metadata bytes of one segment, in the segment's byte order.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    end: usize,
    big: bool,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], Stop> {
        if n > self.end - self.pos {
            return Err(damage(
                self.pos,
                format!(
                    "{what} needs {n} bytes, the segment's metadata has {} left",
                    self.end - self.pos
                ),
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, Stop> {
        let b: [u8; 4] = self.take(4, what)?.try_into().unwrap_or_default();
        Ok(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }
    fn u64(&mut self, what: &str) -> Result<u64, Stop> {
        let b: [u8; 8] = self.take(8, what)?.try_into().unwrap_or_default();
        Ok(if self.big {
            u64::from_be_bytes(b)
        } else {
            u64::from_le_bytes(b)
        })
    }
    fn string(&mut self, what: &str) -> Result<String, Stop> {
        let at = self.pos;
        let n = self.u32(what)? as usize;
        let left = self.end - self.pos;
        let b = self.take(n, what).map_err(|_| {
            damage(
                at,
                format!("{what} of {n} bytes runs past the segment's metadata ({left} bytes left)"),
            )
        })?;
        String::from_utf8(b.to_vec()).map_err(|_| damage(at, format!("{what} is not valid UTF-8")))
    }
}

/// Split a TDMS path (`/`, `/'group'`, `/'group'/'channel'`, a quote inside a name doubled)
/// into its parts, or `None` when it is not one.
pub(super) fn parse_path(path: &str) -> Option<ObjKind> {
    let mut parts = Vec::new();
    let mut rest = path;
    if rest == "/" {
        return Some(ObjKind::Root);
    }
    while !rest.is_empty() {
        rest = rest.strip_prefix("/'")?;
        let mut name = String::new();
        let mut chars = rest.char_indices().peekable();
        let mut end = None;
        while let Some((i, c)) = chars.next() {
            if c == '\'' {
                if let Some((_, '\'')) = chars.peek() {
                    chars.next();
                    name.push('\'');
                    continue;
                }
                end = Some(i + 1);
                break;
            }
            name.push(c);
        }
        rest = &rest[end?..];
        parts.push(name);
    }
    match parts.len() {
        1 => Some(ObjKind::Group(parts.remove(0))),
        2 => {
            let channel = parts.remove(1);
            Some(ObjKind::Channel {
                group: parts.remove(0),
                channel,
            })
        }
        _ => None,
    }
}

impl<'a> Walker<'a> {
    pub fn new(bytes: &'a [u8], file: &'a str) -> Self {
        Walker {
            bytes,
            file,
            pos: 0,
            segments: 0,
            objects: Vec::new(),
            by_path: HashMap::new(),
            list: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// The next segment's layout, `Ok(None)` at the end of the file.
    pub fn next_segment(&mut self) -> Result<Option<Segment>, Stop> {
        let b = self.bytes;
        let start = self.pos;
        if start >= b.len() {
            return Ok(None);
        }
        let n = self.segments + 1;
        if b.len() - start < LEAD_IN {
            return Err(damage(
                start,
                format!(
                    "segment {n}: the file ends {} bytes into its {LEAD_IN}-byte lead-in",
                    b.len() - start
                ),
            ));
        }
        let lead = &b[start..start + LEAD_IN];
        if &lead[..4] != b"TDSm" {
            return Err(damage(
                start,
                format!(
                    "segment {n}: expected the tag `TDSm`, found {:?}",
                    String::from_utf8_lossy(&lead[..4])
                ),
            ));
        }
        let toc = u32::from_le_bytes([lead[4], lead[5], lead[6], lead[7]]);
        let big = toc & TOC_BIG_ENDIAN != 0;
        let mut c = Cursor {
            bytes: b,
            pos: start + 8,
            end: start + LEAD_IN,
            big,
        };
        let version = c.u32("version")?;
        let next = c.u64("next segment offset")?;
        let raw_off = c.u64("raw data offset")?;
        if !(4712..=4713).contains(&version) {
            self.warnings.push(format!(
                "segment {n} at byte {start}: TDMS version {version}, expected 4712 or 4713; read as 4713"
            ));
        }
        let body = start + LEAD_IN;
        let avail = (b.len() - body) as u64;
        let mut cut = None;
        // A writer that died leaves the next-segment offset at all ones: the data runs to the
        // end of the file.
        let seg_len = if next == u64::MAX {
            self.warnings.push(format!(
                "segment {n} at byte {start} was never closed by its writer (next-segment offset unset); its data is read to the end of the file"
            ));
            avail
        } else if next > avail {
            cut = Some(SourceDamage {
                byte_offset: b.len() as u64,
                message: format!(
                    "segment {n} at byte {start} declares {next} bytes after its lead-in, the file has {avail}: cut short"
                ),
            });
            avail
        } else {
            next
        };
        if raw_off > seg_len {
            return Err(damage(
                start + 20,
                format!(
                    "segment {n}: raw data offset {raw_off} lies past the segment's {seg_len} bytes"
                ),
            ));
        }
        if toc & TOC_META_DATA != 0 {
            let mut m = Cursor {
                bytes: b,
                pos: body,
                end: body + raw_off as usize,
                big,
            };
            self.read_meta(&mut m, toc & TOC_NEW_OBJ_LIST != 0, n)?;
        } else if toc & TOC_NEW_OBJ_LIST != 0 {
            self.list.clear();
        }
        if toc & TOC_DAQMX_RAW != 0 {
            return Err(Stop::Refuse(self.daqmx(start, None)));
        }
        let raw_start = body + raw_off as usize;
        let raw_end = body + seg_len as usize;
        self.pos = raw_end;
        self.segments = n;
        let interleaved = toc & TOC_INTERLEAVED != 0;
        let mut seg = Segment {
            start,
            big_endian: big,
            interleaved,
            raw_start,
            raw_end,
            entries: Vec::new(),
            chunk_bytes: 0,
            cut,
        };
        if toc & TOC_RAW_DATA != 0 {
            self.layout(&mut seg, n)?;
        }
        Ok(Some(seg))
    }

    fn daqmx(&self, at: usize, path: Option<&str>) -> IngestError {
        IngestError::format(
            self.file,
            format!(
                "{} at byte {at} holds DAQmx raw data (values the NI driver scales when reading), which bogieval does not read; save the channels as scaled values (for example with NI's TDMS tools, or npTDMS in Python) and read that file",
                path.map(|p| format!("channel {p}"))
                    .unwrap_or_else(|| "a segment".into())
            ),
        )
    }

    fn object_id(&mut self, path: String, at: usize, seg: usize) -> Result<usize, Stop> {
        if let Some(&id) = self.by_path.get(&path) {
            return Ok(id);
        }
        let kind = parse_path(&path).ok_or_else(|| {
            damage(
                at,
                format!(
                    "segment {seg}: object path {path:?} is not a TDMS path (`/'group'/'channel'`)"
                ),
            )
        })?;
        let id = self.objects.len();
        self.by_path.insert(path.clone(), id);
        self.objects.push(Object {
            path,
            kind,
            last_index: None,
            props: Vec::new(),
            timing_changed: false,
        });
        Ok(id)
    }

    fn read_meta(&mut self, m: &mut Cursor<'_>, new_list: bool, seg: usize) -> Result<(), Stop> {
        // Without a new list, objects not named again keep their place and what they had in
        // the previous segment (data with the same index, or none).
        if new_list {
            self.list.clear();
        }
        let count = m.u32("object count")?;
        for _ in 0..count {
            let at = m.pos;
            let path = m.string("object path")?;
            let id = self.object_id(path, at, seg)?;
            let idx_at = m.pos;
            let tag = m.u32("raw data index")?;
            let index = match tag {
                0xFFFF_FFFF => None,
                0 => Some(self.objects[id].last_index.ok_or_else(|| {
                    damage(
                        idx_at,
                        format!(
                            "segment {seg}: {} reuses the previous raw data index, but it has none",
                            self.objects[id].path
                        ),
                    )
                })?),
                0x1269 | 0x126A => {
                    return Err(Stop::Refuse(
                        self.daqmx(idx_at, Some(&self.objects[id].path.clone())),
                    ));
                }
                len => Some(self.read_index(m, len, idx_at, seg, id)?),
            };
            if let Some(ix) = index {
                self.objects[id].last_index = Some(ix);
            }
            match self.list.iter_mut().find(|e| e.0 == id) {
                Some(e) => e.1 = index,
                None => self.list.push((id, index)),
            }
            let n_props = m.u32("property count")?;
            for _ in 0..n_props {
                let key = m.string("property name")?;
                let t_at = m.pos;
                let code = m.u32("property type")?;
                let value = read_value(code, m.big, &mut |n| m.take(n, "property value")).map_err(
                    |e| match e {
                        Some(stop) => stop,
                        None => damage(
                            t_at,
                            format!(
                                "segment {seg}: property {key:?} of {} has unknown type 0x{code:X}",
                                self.objects[id].path
                            ),
                        ),
                    },
                )?;
                let obj = &mut self.objects[id];
                if key == "wf_start_time" {
                    obj.timing_changed = true;
                }
                match obj.props.iter_mut().find(|(k, _)| *k == key) {
                    Some(p) => p.1 = value,
                    None => obj.props.push((key, value)),
                }
            }
        }
        Ok(())
    }

    fn read_index(
        &self,
        m: &mut Cursor<'_>,
        len: u32,
        at: usize,
        seg: usize,
        id: usize,
    ) -> Result<RawIndex, Stop> {
        let path = &self.objects[id].path;
        let code = m.u32("data type")?;
        if code == 0xFFFF_FFFF {
            return Err(Stop::Refuse(self.daqmx(at, Some(path))));
        }
        let dim = m.u32("array dimension")?;
        let count = m.u64("number of values")?;
        let dtype = Dtype::from_code(code);
        let bytes = match dtype {
            Dtype::String => Some(m.u64("string data size")?),
            Dtype::Unknown(code) => {
                return Err(damage(
                    at,
                    format!("segment {seg}: {path}: unknown data type 0x{code:X}"),
                ));
            }
            _ => dtype.size().and_then(|size| count.checked_mul(size as u64)),
        };
        let want_len = if dtype == Dtype::String { 28 } else { 20 };
        if len != want_len || dim != 1 {
            return Err(damage(
                at,
                format!(
                    "segment {seg}: {path}: raw data index of length {len} and dimension {dim}, expected {want_len} and 1"
                ),
            ));
        }
        let bytes = bytes.ok_or_else(|| {
            damage(
                at,
                format!("segment {seg}: {path}: {count} values do not fit in a file"),
            )
        })?;
        Ok(RawIndex {
            dtype,
            count,
            bytes,
        })
    }

    /// The raw data layout of the segment from the current object list.
    fn layout(&self, seg: &mut Segment, n: usize) -> Result<(), Stop> {
        let mut off = 0u64;
        for &(id, index) in &self.list {
            let Some(ix) = index else { continue };
            if ix.count == 0 {
                continue;
            }
            seg.entries.push((id, ix, off));
            let step = if seg.interleaved {
                ix.dtype.size().map(|s| s as u64)
            } else {
                Some(ix.bytes)
            };
            off = step.and_then(|s| off.checked_add(s)).ok_or_else(|| {
                damage(
                    seg.start,
                    format!(
                        "segment {n}: interleaved data of variable-size type in {}",
                        self.objects[id].path
                    ),
                )
            })?;
        }
        seg.chunk_bytes = off;
        if seg.interleaved {
            let first = seg.entries.first().map(|e| e.1.count).unwrap_or(0);
            if let Some(e) = seg.entries.iter().find(|e| e.1.count != first) {
                return Err(damage(
                    seg.start,
                    format!(
                        "segment {n}: interleaved data with {} values of {} but {first} of the first channel",
                        e.1.count, self.objects[e.0].path
                    ),
                ));
            }
            seg.chunk_bytes = off.saturating_mul(first);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_with_doubled_quotes() {
        assert_eq!(parse_path("/"), Some(ObjKind::Root));
        assert_eq!(parse_path("/'G'"), Some(ObjKind::Group("G".into())));
        assert_eq!(
            parse_path("/'Acc''s'/'a/b'"),
            Some(ObjKind::Channel {
                group: "Acc's".into(),
                channel: "a/b".into()
            })
        );
        assert_eq!(parse_path("/'G"), None);
        assert_eq!(parse_path("G"), None);
        assert_eq!(parse_path("/'a'/'b'/'c'"), None);
        assert_eq!(parse_path(""), None);
    }
}
