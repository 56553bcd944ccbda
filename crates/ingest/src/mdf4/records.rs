//! Records of a data group: splitting the block stream into records (sorted or unsorted, a
//! record may straddle two blocks) and taking a channel's value out of a record.

use super::blocks::{BadBlock, Conversion, bad};
use super::data::Blocks;

/// Where a channel's value sits in its record, how it is stored, and how to convert it.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Field {
    pub byte_offset: usize,
    pub bit_offset: u32,
    pub bit_count: u32,
    /// MDF data type: 0/1 unsigned LE/BE, 2/3 signed LE/BE, 4/5 float LE/BE.
    pub data_type: u8,
    pub conv: Conversion,
    /// Position of the invalidation bit in the record's invalidation bytes, when used.
    pub inval_bit: Option<u32>,
    /// Bytes of data before the invalidation bytes in a record.
    pub data_bytes: usize,
}

impl Field {
    /// Bytes of the record the value occupies, from `byte_offset`.
    pub fn span(&self) -> usize {
        (self.bit_offset + self.bit_count).div_ceil(8) as usize
    }

    /// Whether the reader can take this value out of a record of `data_bytes` bytes; the
    /// reason when not.
    pub fn check(&self, data_bytes: usize, inval_bytes: usize) -> Result<(), String> {
        let ok_bits = match self.data_type {
            0..=3 => (1..=64).contains(&self.bit_count) && self.bit_offset + self.bit_count <= 64,
            4 | 5 => (self.bit_count == 32 || self.bit_count == 64) && self.bit_offset == 0,
            t => return Err(format!("data type {t} is not numeric")),
        };
        if !ok_bits {
            return Err(format!(
                "{} bits at bit offset {} of data type {} cannot be read",
                self.bit_count, self.bit_offset, self.data_type
            ));
        }
        if self.byte_offset + self.span() > data_bytes {
            return Err(format!(
                "its bytes {}..{} lie outside the {data_bytes}-byte record",
                self.byte_offset,
                self.byte_offset + self.span()
            ));
        }
        if let Some(bit) = self.inval_bit
            && bit as usize >= inval_bytes * 8
        {
            return Err(format!(
                "invalidation bit {bit} lies outside the {inval_bytes} invalidation bytes"
            ));
        }
        if let Conversion::Unsupported(_) = self.conv {
            return Err(format!("conversion {}", self.conv.describe()));
        }
        Ok(())
    }

    /// The stored value (before conversion); the record holds it (see [`Field::check`]).
    #[inline]
    pub fn raw(&self, rec: &[u8]) -> f64 {
        let o = self.byte_offset;
        let word = |n: usize| -> [u8; 8] {
            let mut w = [0u8; 8];
            if let Some(src) = rec.get(o..o + n) {
                w[..n].copy_from_slice(src);
            }
            w
        };
        match (self.data_type, self.bit_count, self.bit_offset) {
            (4, 64, 0) => f64::from_le_bytes(word(8)),
            (5, 64, 0) => f64::from_be_bytes(word(8)),
            (4, 32, 0) => f32::from_le_bytes(word(4)[..4].try_into().unwrap_or_default()) as f64,
            (5, 32, 0) => f32::from_be_bytes(word(4)[..4].try_into().unwrap_or_default()) as f64,
            (2, 16, 0) => i16::from_le_bytes([word(2)[0], word(2)[1]]) as f64,
            _ => self.bits(rec),
        }
    }

    fn bits(&self, rec: &[u8]) -> f64 {
        let n = self.span();
        let mut w = [0u8; 8];
        if let Some(src) = rec.get(self.byte_offset..self.byte_offset + n) {
            w[..n].copy_from_slice(src);
        }
        let big = self.data_type % 2 == 1;
        let mut x = if big {
            // The bytes as a big-endian number of n bytes.
            w[..n].iter().fold(0u64, |a, &b| (a << 8) | b as u64)
        } else {
            u64::from_le_bytes(w)
        };
        x >>= self.bit_offset;
        if self.bit_count < 64 {
            x &= (1u64 << self.bit_count) - 1;
        }
        match self.data_type {
            0 | 1 => x as f64,
            2 | 3 => {
                let shift = 64 - self.bit_count;
                ((x << shift) as i64 >> shift) as f64
            }
            _ => {
                if self.bit_count == 32 {
                    f32::from_bits(x as u32) as f64
                } else {
                    f64::from_bits(x)
                }
            }
        }
    }

    /// The physical value, NaN when the record marks it invalid.
    #[inline]
    pub fn value(&self, rec: &[u8]) -> (f64, bool) {
        if let Some(bit) = self.inval_bit {
            let byte = rec
                .get(self.data_bytes + bit as usize / 8)
                .copied()
                .unwrap_or(0);
            if byte >> (bit % 8) & 1 == 1 {
                return (f64::NAN, false);
            }
        }
        (self.conv.apply(self.raw(rec)), true)
    }
}

/// A channel group's record as the splitter needs it.
#[derive(Debug, Clone)]
pub(super) struct RecordKind {
    pub record_id: u64,
    /// Bytes after the record id: data plus invalidation bytes; `None` for a VLSD group
    /// (a u32 length, then that many bytes).
    pub len: Option<usize>,
}

/// Walk the records of one data group. `f(group, record)` is called with the index into
/// `kinds` and the record's bytes after its id; it returns `false` to stop. `release` is told
/// the end of each data block when its records are done. The result is the damage that
/// stopped the walk, if any.
pub(super) fn walk(
    bytes: &[u8],
    data_link: u64,
    rec_id_size: u8,
    kinds: &[RecordKind],
    release: Option<&dyn Fn(usize)>,
    f: &mut dyn FnMut(usize, &[u8]) -> bool,
) -> Option<BadBlock> {
    let mut blocks = match Blocks::new(bytes, data_link) {
        Ok(b) => b,
        Err(e) => return Some(e),
    };
    let id_size = rec_id_size as usize;
    if !matches!(id_size, 0 | 1 | 2 | 4 | 8) {
        return Some(bad(
            data_link,
            format!("record id size {id_size}, expected 0, 1, 2, 4 or 8"),
        ));
    }
    if id_size == 0 && kinds.iter().any(|k| k.len == Some(0)) {
        return Some(bad(
            data_link,
            "records of 0 bytes (a channel group with no data bytes)",
        ));
    }
    if id_size == 0 && kinds.len() != 1 {
        return Some(bad(
            data_link,
            format!(
                "{} channel groups share a data group without record ids",
                kinds.len()
            ),
        ));
    }
    // A record split across two blocks is put together here.
    let mut carry: Vec<u8> = Vec::new();
    let mut offset = 0u64; // bytes of record data before the current block
    loop {
        let block = match blocks.next_block() {
            Ok(Some(b)) => b,
            Ok(None) => break,
            Err(e) => return Some(e),
        };
        let (end, data) = block;
        let done = || {
            if let Some(r) = release {
                r(end);
            }
        };
        let mut pos = 0;
        if !carry.is_empty() {
            // Complete the record carried over from the previous block: first its header
            // (id, and a VLSD length), byte by byte, then the rest.
            let need = loop {
                match record_len(&carry, id_size, kinds) {
                    Ok(Some(n)) => break Some(n),
                    Ok(None) if pos < data.len() => {
                        carry.push(data[pos]);
                        pos += 1;
                    }
                    Ok(None) => break None,
                    Err(m) => return Some(bad(offset, m)),
                }
            };
            let Some(need) = need else {
                offset += data.len() as u64;
                continue;
            };
            let take = need.saturating_sub(carry.len()).min(data.len() - pos);
            carry.extend_from_slice(&data[pos..pos + take]);
            pos += take;
            if carry.len() < need {
                offset += data.len() as u64;
                continue;
            }
            let (g, body) = split(&carry, id_size, kinds);
            if !f(g, body) {
                done();
                return None;
            }
            carry.clear();
        }
        while pos < data.len() {
            let rest = &data[pos..];
            match record_len(rest, id_size, kinds) {
                Ok(Some(n)) if n <= rest.len() => {
                    let (g, body) = split(&rest[..n], id_size, kinds);
                    if !f(g, body) {
                        done();
                        return None;
                    }
                    pos += n;
                }
                Ok(_) => {
                    carry.extend_from_slice(rest);
                    break;
                }
                Err(m) => return Some(bad(offset + pos as u64, m)),
            }
        }
        offset += data.len() as u64;
        done();
    }
    if !carry.is_empty() {
        return Some(bad(
            offset,
            format!(
                "the record data ends {} bytes into a record (cut short?)",
                carry.len()
            ),
        ));
    }
    None
}

/// The full length (id included) of the record starting `b`: `Ok(None)` when `b` is too
/// short to tell.
fn record_len(b: &[u8], id_size: usize, kinds: &[RecordKind]) -> Result<Option<usize>, String> {
    if b.len() < id_size {
        return Ok(None);
    }
    let k = kind_of(b, id_size, kinds)?;
    match kinds[k].len {
        Some(n) => Ok(Some(id_size + n)),
        None => {
            let Some(l) = b.get(id_size..id_size + 4) else {
                return Ok(None);
            };
            let l = u32::from_le_bytes(l.try_into().unwrap_or_default()) as usize;
            Ok(Some(id_size + 4 + l))
        }
    }
}

fn kind_of(b: &[u8], id_size: usize, kinds: &[RecordKind]) -> Result<usize, String> {
    if id_size == 0 {
        return Ok(0);
    }
    let mut w = [0u8; 8];
    w[..id_size].copy_from_slice(&b[..id_size]);
    let id = u64::from_le_bytes(w);
    kinds
        .iter()
        .position(|k| k.record_id == id)
        .ok_or_else(|| format!("record id {id} belongs to no channel group of the data group"))
}

fn split<'b>(rec: &'b [u8], id_size: usize, kinds: &[RecordKind]) -> (usize, &'b [u8]) {
    let k = kind_of(rec, id_size, kinds).unwrap_or(0);
    (k, &rec[id_size..])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(data_type: u8, byte_offset: usize, bit_offset: u32, bit_count: u32) -> Field {
        Field {
            byte_offset,
            bit_offset,
            bit_count,
            data_type,
            conv: Conversion::Identity,
            inval_bit: None,
            data_bytes: 8,
        }
    }

    #[test]
    fn integers_of_any_width_and_order() {
        let rec = [0x34, 0x12, 0xFF, 0xFF, 0x12, 0x34, 0x80, 0x00];
        assert_eq!(field(0, 0, 0, 16).raw(&rec), 0x1234 as f64);
        assert_eq!(field(1, 4, 0, 16).raw(&rec), 0x1234 as f64);
        assert_eq!(field(2, 2, 0, 16).raw(&rec), -1.0);
        assert_eq!(field(3, 6, 0, 16).raw(&rec), -32768.0);
        // 4 bits at bit 4 of byte 0 (0x34 -> 3), a 12-bit signed value (0x234 -> 564)
        assert_eq!(field(0, 0, 4, 4).raw(&rec), 3.0);
        assert_eq!(field(2, 0, 0, 12).raw(&rec), 0x234 as f64);
        assert_eq!(field(2, 2, 0, 12).raw(&rec), -1.0);
        assert!(field(0, 7, 0, 16).check(8, 0).is_err());
        assert!(field(6, 0, 0, 8).check(8, 0).is_err());
    }

    #[test]
    fn invalidation_bit_gives_nan() {
        let mut f = field(4, 0, 0, 32);
        f.data_bytes = 4;
        f.inval_bit = Some(9);
        let mut rec = 1.5f32.to_le_bytes().to_vec();
        rec.extend_from_slice(&[0x00, 0x02]);
        assert!(f.value(&rec).0.is_nan());
        rec[5] = 0;
        assert_eq!(f.value(&rec), (1.5, true));
    }
}
