//! The MAT v5 element walk: the header, tags (long and small form), arrays, structs, cells
//! and compressed variables, every declared size checked against the bytes there are before
//! anything is read or allocated.
//!
//! Layout, after MathWorks' "MAT-File Format" (level 5): a 128-byte header (116 bytes of text,
//! 8 bytes of subsystem offset, a u16 version, the byte-order mark `IM` little-endian or `MI`
//! big-endian), then data elements. A data element is a tag (u32 type, u32 byte count) and
//! its bytes padded to 8; a tag whose upper 16 bits are not zero is the small form (u16 count,
//! u16 type, up to 4 bytes in the tag's second word). A variable is an `miMATRIX` element
//! (array flags with the class, dimensions, name, then the class's parts) or an
//! `miCOMPRESSED` element holding one, zlib-compressed (not padded).

use std::io::Read;

/// `miMATRIX`.
pub(crate) const MI_MATRIX: u32 = 14;
/// `miCOMPRESSED`.
pub(crate) const MI_COMPRESSED: u32 = 15;
/// Nesting of structs and cells followed at most (a damaged file could nest one per 8 bytes).
const MAX_DEPTH: usize = 32;
/// zlib's largest expansion is about 1032:1; a compressed variable declaring more than this
/// per compressed byte is damaged, and is refused before anything is inflated.
const MAX_INFLATE_RATIO: usize = 1100;
/// Characters of a char array kept (for the file's properties).
const MAX_TEXT: usize = 200;

/// Byte order of a file's tags and data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Order {
    Little,
    Big,
}

impl Order {
    pub(crate) fn u32(self, b: &[u8], at: usize) -> u32 {
        let w: [u8; 4] = b[at..at + 4].try_into().expect("4 bytes");
        match self {
            Order::Little => u32::from_le_bytes(w),
            Order::Big => u32::from_be_bytes(w),
        }
    }

    pub(crate) fn u16(self, b: &[u8], at: usize) -> u16 {
        let w: [u8; 2] = b[at..at + 2].try_into().expect("2 bytes");
        match self {
            Order::Little => u16::from_le_bytes(w),
            Order::Big => u16::from_be_bytes(w),
        }
    }
}

/// A numeric storage type (`miINT8` ... `miUINT64`, `miSINGLE`, `miDOUBLE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mi {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
    I64,
    U64,
}

impl Mi {
    fn of(t: u32) -> Option<Mi> {
        Some(match t {
            1 => Mi::I8,
            2 => Mi::U8,
            3 => Mi::I16,
            4 => Mi::U16,
            5 => Mi::I32,
            6 => Mi::U32,
            7 => Mi::F32,
            9 => Mi::F64,
            12 => Mi::I64,
            13 => Mi::U64,
            _ => return None,
        })
    }

    pub(crate) fn size(self) -> usize {
        match self {
            Mi::I8 | Mi::U8 => 1,
            Mi::I16 | Mi::U16 => 2,
            Mi::I32 | Mi::U32 | Mi::F32 => 4,
            Mi::F64 | Mi::I64 | Mi::U64 => 8,
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Mi::I8 => "int8",
            Mi::U8 => "uint8",
            Mi::I16 => "int16",
            Mi::U16 => "uint16",
            Mi::I32 => "int32",
            Mi::U32 => "uint32",
            Mi::F32 => "single",
            Mi::F64 => "double",
            Mi::I64 => "int64",
            Mi::U64 => "uint64",
        }
    }

    /// Value `i` of data at `b[at..]` in byte order `o` (the caller checked the bounds).
    pub(crate) fn get(self, o: Order, b: &[u8], at: usize) -> f64 {
        let s = self.size();
        let mut w = [0u8; 8];
        w[..s].copy_from_slice(&b[at..at + s]);
        if o == Order::Big {
            w[..s].reverse();
        }
        match self {
            Mi::I8 => w[0] as i8 as f64,
            Mi::U8 => w[0] as f64,
            Mi::I16 => i16::from_le_bytes([w[0], w[1]]) as f64,
            Mi::U16 => u16::from_le_bytes([w[0], w[1]]) as f64,
            Mi::I32 => i32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Mi::U32 => u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Mi::F32 => f32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Mi::F64 => f64::from_le_bytes(w),
            Mi::I64 => i64::from_le_bytes(w) as f64,
            Mi::U64 => u64::from_le_bytes(w) as f64,
        }
    }
}

/// MATLAB's name of array class `c` (`mxDOUBLE_CLASS` = 6 is `double`).
pub(crate) fn class_name(c: u32) -> &'static str {
    match c {
        1 => "cell",
        2 => "struct",
        3 => "object",
        4 => "char",
        5 => "sparse",
        6 => "double",
        7 => "single",
        8 => "int8",
        9 => "uint8",
        10 => "int16",
        11 => "uint16",
        12 => "int32",
        13 => "uint32",
        14 => "int64",
        15 => "uint64",
        16 => "function handle",
        17 => "opaque (MATLAB object)",
        _ => "unknown",
    }
}

/// Where an array's values are: buffer `buf` (0 the file, `k + 1` the `k`-th inflated
/// variable), from byte `offset`, `count` values of type `mi`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Data {
    pub buf: usize,
    pub offset: usize,
    pub mi: Mi,
    pub count: usize,
}

/// What a variable (or a struct field, a cell) is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Kind {
    /// A real numeric or logical array.
    Numeric {
        class: u32,
        logical: bool,
        data: Data,
    },
    /// A char array of one row, its text (cut at [`MAX_TEXT`] characters).
    Text(String),
    /// Not read as signals: why (`complex`, `sparse`, `object of class ...`).
    Skipped(String),
}

/// One leaf of the walk: a variable, or a field of a struct, or a cell of a cell array.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    /// Dotted path: `sim.acc.ab1`; `s(2).x` in a struct array, `c{3}` in a cell array.
    pub path: String,
    pub dims: Vec<usize>,
    pub kind: Kind,
}

/// Damage found: where (in the buffer walked) and what.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bad {
    pub at: usize,
    pub message: String,
}

fn bad(at: usize, message: impl Into<String>) -> Bad {
    Bad {
        at,
        message: message.into(),
    }
}

/// A data element's tag: its type, its bytes `b[data..data + len]`, the next element's start.
#[derive(Debug, Clone, Copy)]
struct Tag {
    ty: u32,
    data: usize,
    len: usize,
    next: usize,
}

/// The tag at `at` of an element that must end by `end`.
fn tag(o: Order, b: &[u8], at: usize, end: usize) -> Result<Tag, Bad> {
    if end.saturating_sub(at) < 8 {
        return Err(bad(
            at,
            format!(
                "a data element's tag needs 8 bytes, {} remain",
                end.saturating_sub(at)
            ),
        ));
    }
    let first = o.u32(b, at);
    if first >> 16 != 0 {
        // The small form: the count in the upper half, the data in the second word.
        let len = (first >> 16) as usize;
        if len > 4 {
            return Err(bad(
                at,
                format!("a small data element declares {len} bytes, at most 4 fit"),
            ));
        }
        return Ok(Tag {
            ty: first & 0xFFFF,
            data: at + 4,
            len,
            next: at + 8,
        });
    }
    let len = o.u32(b, at + 4) as usize;
    let data = at + 8;
    if len > end - data {
        return Err(bad(
            at,
            format!(
                "a data element (type {first}) declares {len} bytes, {} remain in its enclosing element",
                end - data
            ),
        ));
    }
    // Padding to 8 bytes, which the last element of an enclosing one may leave out.
    let next = (data + len).div_ceil(8).saturating_mul(8).min(end);
    Ok(Tag {
        ty: first,
        data,
        len,
        next,
    })
}

/// The walk over one buffer.
pub(crate) struct Walk<'w> {
    pub order: Order,
    pub buf: usize,
    pub out: &'w mut Vec<Entry>,
}

impl Walk<'_> {
    /// The `miMATRIX` element whose tag is at `at`, named `path` (a top-level variable's name
    /// is read from it when `path` is `None`); returns the variable's name.
    pub(crate) fn matrix(
        &mut self,
        b: &[u8],
        at: usize,
        end: usize,
        path: Option<&str>,
        depth: usize,
    ) -> Result<String, Bad> {
        let o = self.order;
        let t = tag(o, b, at, end)?;
        if t.ty != MI_MATRIX {
            return Err(bad(
                at,
                format!(
                    "expected an array (miMATRIX, type 14), found an element of type {}",
                    t.ty
                ),
            ));
        }
        if t.len == 0 {
            // An empty array (a struct field never set).
            return Ok(path.unwrap_or_default().to_string());
        }
        if depth > MAX_DEPTH {
            return Err(bad(
                at,
                format!("structs or cells nested more than {MAX_DEPTH} deep"),
            ));
        }
        let end = t.data + t.len;
        let flags = tag(o, b, t.data, end)?;
        if flags.len != 8 || !(flags.ty == 6 || flags.ty == 5) {
            return Err(bad(
                t.data,
                format!(
                    "array flags: expected 8 bytes of type uint32, found {} bytes of type {}",
                    flags.len, flags.ty
                ),
            ));
        }
        let word = o.u32(b, flags.data);
        let class = word & 0xFF;
        let complex = word & 0x800 != 0;
        let logical = word & 0x200 != 0;
        let dt = tag(o, b, flags.next, end)?;
        if dt.ty != 5 || dt.len % 4 != 0 || dt.len < 8 {
            return Err(bad(
                flags.next,
                format!(
                    "dimensions: expected at least two int32 values, found {} bytes of type {}",
                    dt.len, dt.ty
                ),
            ));
        }
        let mut dims = Vec::with_capacity(dt.len / 4);
        for k in 0..dt.len / 4 {
            let d = o.u32(b, dt.data + 4 * k) as i32;
            if d < 0 {
                return Err(bad(dt.data + 4 * k, format!("negative dimension {d}")));
            }
            dims.push(d as usize);
        }
        let nt = tag(o, b, dt.next, end)?;
        if nt.ty != 1 && nt.ty != 2 && nt.ty != 16 {
            return Err(bad(
                dt.next,
                format!("array name: expected int8 text, found type {}", nt.ty),
            ));
        }
        let own = String::from_utf8_lossy(&b[nt.data..nt.data + nt.len])
            .trim_end_matches('\0')
            .to_string();
        let path = path.map_or(own.clone(), str::to_string);
        let elements = dims
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| bad(dt.data, format!("dimensions {dims:?} overflow")))?;
        let mut at = nt.next;
        macro_rules! leaf {
            ($kind:expr, $dims:expr $(,)?) => {
                self.out.push(Entry {
                    path: path.clone(),
                    dims: $dims,
                    kind: $kind,
                })
            };
        }
        match class {
            6..=15 => {
                if complex {
                    leaf!(Kind::Skipped("complex".into()), dims);
                    return Ok(own);
                }
                let rt = tag(o, b, at, end)?;
                let Some(mi) = Mi::of(rt.ty) else {
                    return Err(bad(
                        at,
                        format!(
                            "`{path}`: values of element type {}, expected a numeric type",
                            rt.ty
                        ),
                    ));
                };
                if rt.len % mi.size() != 0 || rt.len / mi.size() != elements {
                    return Err(bad(
                        at,
                        format!(
                            "`{path}`: {} bytes of {} values, its dimensions {} say {elements} values",
                            rt.len,
                            mi.name(),
                            show_dims(&dims)
                        ),
                    ));
                }
                let data = Data {
                    buf: self.buf,
                    offset: rt.data,
                    mi,
                    count: elements,
                };
                leaf!(
                    Kind::Numeric {
                        class,
                        logical,
                        data,
                    },
                    dims,
                );
            }
            4 => {
                let ct = tag(o, b, at, end)?;
                let bytes = &b[ct.data..ct.data + ct.len];
                let text = match ct.ty {
                    4 | 17 => {
                        let units: Vec<u16> = bytes
                            .chunks_exact(2)
                            .map(|c| o.u16(c, 0))
                            .take(MAX_TEXT)
                            .collect();
                        String::from_utf16_lossy(&units)
                    }
                    _ => String::from_utf8_lossy(&bytes[..bytes.len().min(4 * MAX_TEXT)])
                        .into_owned(),
                };
                if dims.first() == Some(&1) || elements <= 1 {
                    let text: String = text.chars().take(MAX_TEXT).collect();
                    leaf!(Kind::Text(text), dims);
                } else {
                    leaf!(Kind::Skipped("char array of several rows".into()), dims);
                }
            }
            2 | 3 => {
                if class == 3 {
                    let cn = tag(o, b, at, end)?;
                    let name = String::from_utf8_lossy(&b[cn.data..cn.data + cn.len]).into_owned();
                    leaf!(Kind::Skipped(format!("object of class `{name}`")), dims);
                    return Ok(own);
                }
                let lt = tag(o, b, at, end)?;
                if lt.len != 4 || lt.ty != 5 {
                    return Err(bad(
                        at,
                        format!(
                            "`{path}`: field name length: expected one int32, found {} bytes of type {}",
                            lt.len, lt.ty
                        ),
                    ));
                }
                let width = o.u32(b, lt.data) as usize;
                let ft = tag(o, b, lt.next, end)?;
                let n_fields = ft.len.checked_div(width).unwrap_or(0);
                if width == 0 && ft.len != 0 || width != 0 && ft.len % width != 0 {
                    return Err(bad(
                        lt.next,
                        format!(
                            "`{path}`: {} bytes of field names are not a whole number of {width}-byte names",
                            ft.len
                        ),
                    ));
                }
                let names: Vec<String> = (0..n_fields)
                    .map(|k| {
                        let s = &b[ft.data + k * width..ft.data + (k + 1) * width];
                        let s = &s[..s.iter().position(|&c| c == 0).unwrap_or(s.len())];
                        String::from_utf8_lossy(s).into_owned()
                    })
                    .collect();
                at = ft.next;
                // Every field of every element is at least a tag: check before walking.
                let needed = elements
                    .checked_mul(n_fields)
                    .and_then(|n| n.checked_mul(8))
                    .unwrap_or(usize::MAX);
                if needed > end.saturating_sub(at) {
                    return Err(bad(
                        at,
                        format!(
                            "`{path}`: {elements} struct element(s) of {n_fields} field(s) need at least {needed} bytes, {} remain",
                            end.saturating_sub(at)
                        ),
                    ));
                }
                for e in 0..elements {
                    for f in &names {
                        let sub = if elements == 1 {
                            format!("{path}.{f}")
                        } else {
                            format!("{path}({}).{f}", e + 1)
                        };
                        let next = tag(o, b, at, end)?.next;
                        self.matrix(b, at, end, Some(&sub), depth + 1)?;
                        at = next;
                    }
                }
            }
            1 => {
                if elements.saturating_mul(8) > end.saturating_sub(at) {
                    return Err(bad(
                        at,
                        format!(
                            "`{path}`: {elements} cells need at least {} bytes, {} remain",
                            elements.saturating_mul(8),
                            end.saturating_sub(at)
                        ),
                    ));
                }
                for e in 0..elements {
                    let sub = format!("{path}{{{}}}", e + 1);
                    let next = tag(o, b, at, end)?.next;
                    self.matrix(b, at, end, Some(&sub), depth + 1)?;
                    at = next;
                }
            }
            c => leaf!(Kind::Skipped(class_name(c).to_string()), dims),
        }
        Ok(own)
    }
}

/// `6656x1`.
pub(crate) fn show_dims(dims: &[usize]) -> String {
    dims.iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("x")
}

/// A top-level element of the file: its tag, checked against the file's length.
pub(crate) struct TopLevel {
    pub ty: u32,
    pub data: usize,
    pub len: usize,
    /// The next top-level element (a compressed one is not padded).
    pub next: usize,
}

/// The top-level element at `at` of the file `b`.
pub(crate) fn top_level(o: Order, b: &[u8], at: usize) -> Result<TopLevel, Bad> {
    let t = tag(o, b, at, b.len())?;
    let next = if t.ty == MI_COMPRESSED {
        t.data + t.len
    } else {
        t.next
    };
    Ok(TopLevel {
        ty: t.ty,
        data: t.data,
        len: t.len,
        next,
    })
}

/// Inflate a compressed variable's bytes `z` (zlib): the inner element's tag is inflated
/// first, its declared size checked against what `z.len()` compressed bytes can hold, then
/// the element is inflated whole (the buffer grows with the data that comes, never to a size
/// only declared).
pub(crate) fn inflate(o: Order, z: &[u8]) -> Result<Vec<u8>, Bad> {
    let mut dec = flate2::read::ZlibDecoder::new(z);
    let mut head = [0u8; 8];
    let mut got = 0;
    while got < 8 {
        match dec.read(&mut head[got..]) {
            Ok(0) => {
                return Err(bad(
                    0,
                    format!("the zlib data inflates to {got} bytes, less than a tag"),
                ));
            }
            Ok(n) => got += n,
            Err(e) => return Err(bad(0, format!("bad zlib data: {e}"))),
        }
    }
    let first = o.u32(&head, 0);
    let declared = if first >> 16 != 0 {
        0
    } else {
        o.u32(&head, 4) as usize
    };
    let cap = z.len().saturating_mul(MAX_INFLATE_RATIO).saturating_add(64);
    if declared > cap {
        return Err(bad(
            0,
            format!(
                "the compressed element declares {declared} bytes, more than its {} compressed bytes can hold",
                z.len()
            ),
        ));
    }
    let mut out = head.to_vec();
    out.reserve(declared.min(1 << 20));
    dec.take(declared as u64)
        .read_to_end(&mut out)
        .map_err(|e| bad(0, format!("bad zlib data: {e}")))?;
    if out.len() < 8 + declared {
        return Err(bad(
            0,
            format!(
                "the zlib data inflates to {} bytes, its element declares {}",
                out.len(),
                8 + declared
            ),
        ));
    }
    Ok(out)
}
