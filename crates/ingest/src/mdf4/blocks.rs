//! MDF4 blocks: the common header (`##XX`, length, link count), links, and the fields of the
//! block types the reader uses (ID, HD, DG, CG, CN, CC, TX/MD), after ASAM's public MDF 4
//! description. Every address and length is checked against the file before it is used.

/// Bytes of a block header: id, reserved, length, link count.
pub(super) const HEADER: usize = 24;

/// A block located in the file: its id, links and data section.
#[derive(Debug, Clone, Copy)]
pub(super) struct Block<'a> {
    pub at: u64,
    pub id: [u8; 2],
    pub links: &'a [u8],
    pub data: &'a [u8],
}

/// Why a block could not be read: a sentence, with the byte offset.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct BadBlock {
    pub at: u64,
    pub message: String,
}

pub(super) fn bad(at: u64, message: impl Into<String>) -> BadBlock {
    BadBlock {
        at,
        message: message.into(),
    }
}

impl<'a> Block<'a> {
    /// Link `i`, 0 when the block has fewer links (a NIL link).
    pub fn link(&self, i: usize) -> u64 {
        self.links
            .get(i * 8..i * 8 + 8)
            .map_or(0, |b| u64::from_le_bytes(b.try_into().unwrap_or_default()))
    }
    pub fn link_count(&self) -> usize {
        self.links.len() / 8
    }
    pub fn u8(&self, off: usize) -> u8 {
        self.data.get(off).copied().unwrap_or(0)
    }
    pub fn u16(&self, off: usize) -> u16 {
        le(self.data, off).map_or(0, |b: [u8; 2]| u16::from_le_bytes(b))
    }
    pub fn u32(&self, off: usize) -> u32 {
        le(self.data, off).map_or(0, |b: [u8; 4]| u32::from_le_bytes(b))
    }
    pub fn u64(&self, off: usize) -> u64 {
        le(self.data, off).map_or(0, |b: [u8; 8]| u64::from_le_bytes(b))
    }
    pub fn f64(&self, off: usize) -> f64 {
        le(self.data, off).map_or(f64::NAN, |b: [u8; 8]| f64::from_le_bytes(b))
    }
    pub fn name(&self) -> String {
        String::from_utf8_lossy(&self.id).into_owned()
    }
}

fn le<const N: usize>(data: &[u8], off: usize) -> Option<[u8; N]> {
    data.get(off..off + N).and_then(|b| b.try_into().ok())
}

/// The block at `at`, which must be one of `ids` (two-letter ids such as `b"DG"`).
pub(super) fn block<'a>(bytes: &'a [u8], at: u64, ids: &[&[u8; 2]]) -> Result<Block<'a>, BadBlock> {
    let want = || {
        ids.iter()
            .map(|i| format!("##{}", String::from_utf8_lossy(&i[..])))
            .collect::<Vec<_>>()
            .join(" or ")
    };
    let start = usize::try_from(at).ok().filter(|&s| s <= bytes.len());
    let Some(start) = start.filter(|&s| bytes.len() - s >= HEADER) else {
        return Err(bad(
            at,
            format!(
                "a link points to byte {at} for a {} block, past the end of the {}-byte file",
                want(),
                bytes.len()
            ),
        ));
    };
    let h = &bytes[start..start + HEADER];
    let id = [h[2], h[3]];
    if &h[..2] != b"##" || !ids.iter().any(|i| **i == id) {
        return Err(bad(
            at,
            format!(
                "expected a {} block, found {:?}",
                want(),
                String::from_utf8_lossy(&h[..4])
            ),
        ));
    }
    let len = u64::from_le_bytes(h[8..16].try_into().unwrap_or_default());
    let n_links = u64::from_le_bytes(h[16..24].try_into().unwrap_or_default());
    let avail = (bytes.len() - start) as u64;
    let links_end = n_links
        .checked_mul(8)
        .and_then(|l| l.checked_add(HEADER as u64));
    match links_end {
        Some(l) if l <= len && len <= avail => {}
        _ if len > avail => {
            return Err(bad(
                at,
                format!(
                    "##{} block of {len} bytes at byte {at}: the file has {avail} bytes from there (cut short?)",
                    String::from_utf8_lossy(&id)
                ),
            ));
        }
        _ => {
            return Err(bad(
                at,
                format!(
                    "##{} block at byte {at}: {n_links} links do not fit in its {len} bytes",
                    String::from_utf8_lossy(&id)
                ),
            ));
        }
    }
    let links_end = links_end.unwrap_or(0) as usize;
    Ok(Block {
        at,
        id,
        links: &bytes[start + HEADER..start + links_end],
        data: &bytes[start + links_end..start + len as usize],
    })
}

/// The text of a TX block, or the text content of an MD block (its XML tags dropped; for a
/// comment the `<TX>` element's text), `None` for a NIL link.
pub(super) fn text(bytes: &[u8], at: u64) -> Result<Option<String>, BadBlock> {
    if at == 0 {
        return Ok(None);
    }
    let b = block(bytes, at, &[b"TX", b"MD"])?;
    let raw = b.data.split(|&c| c == 0).next().unwrap_or_default();
    let s = String::from_utf8_lossy(raw).into_owned();
    if &b.id == b"TX" {
        return Ok(Some(s));
    }
    // MD: prefer the <TX> element, else all text outside tags.
    let inner = match (s.find("<TX>"), s.find("</TX>")) {
        (Some(a), Some(z)) if a + 4 <= z => s[a + 4..z].to_string(),
        _ => {
            let mut out = String::new();
            let mut in_tag = false;
            for c in s.chars() {
                match c {
                    '<' => in_tag = true,
                    '>' => in_tag = false,
                    c if !in_tag => out.push(c),
                    _ => {}
                }
            }
            out
        }
    };
    Ok(Some(unescape_xml(inner.trim())))
}

fn unescape_xml(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// A channel's value conversion (CC block), as far as the reader applies it.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Conversion {
    Identity,
    /// phys = a x + b
    Linear {
        a: f64,
        b: f64,
    },
    /// phys = (p1 x^2 + p2 x + p3) / (p4 x^2 + p5 x + p6)
    Rational([f64; 6]),
    /// Any other CC type: the channel is not read.
    Unsupported(u8),
}

impl Conversion {
    #[inline]
    pub fn apply(&self, x: f64) -> f64 {
        match *self {
            Conversion::Identity => x,
            Conversion::Linear { a, b } => a * x + b,
            Conversion::Rational(p) => {
                (p[0] * x * x + p[1] * x + p[2]) / (p[3] * x * x + p[4] * x + p[5])
            }
            Conversion::Unsupported(_) => f64::NAN,
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Conversion::Identity => "identity".into(),
            Conversion::Linear { a, b } => format!("linear: {a} x + {b}"),
            Conversion::Rational(p) => format!(
                "rational: ({} x^2 + {} x + {}) / ({} x^2 + {} x + {})",
                p[0], p[1], p[2], p[3], p[4], p[5]
            ),
            Conversion::Unsupported(t) => format!("type {t} ({}), not read", cc_type_name(*t)),
        }
    }
}

fn cc_type_name(t: u8) -> &'static str {
    match t {
        3 => "algebraic",
        4 => "table with interpolation",
        5 => "table without interpolation",
        6 => "value range to value",
        7 => "value to text",
        8 => "value range to text",
        9 => "text to value",
        10 => "text to text",
        11 => "bitfield text",
        _ => "unknown",
    }
}

/// The conversion of the CC block at `at` (NIL: identity) and its unit.
pub(super) fn conversion(bytes: &[u8], at: u64) -> Result<(Conversion, Option<String>), BadBlock> {
    if at == 0 {
        return Ok((Conversion::Identity, None));
    }
    let b = block(bytes, at, &[b"CC"])?;
    let unit = text(bytes, b.link(1))?;
    let kind = b.u8(0);
    let n = b.u16(6) as usize;
    let val = |i: usize| b.f64(24 + 8 * i);
    let conv = match kind {
        0 => Conversion::Identity,
        1 if n >= 2 => Conversion::Linear {
            a: val(1),
            b: val(0),
        },
        2 if n >= 6 => Conversion::Rational([val(0), val(1), val(2), val(3), val(4), val(5)]),
        1 | 2 => {
            return Err(bad(
                at,
                format!("##CC block at byte {at}: type {kind} with {n} parameters"),
            ));
        }
        t => Conversion::Unsupported(t),
    };
    Ok((conv, unit))
}
