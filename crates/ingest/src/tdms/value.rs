//! TDMS data types: their sizes, property values, and the decoding of numeric raw data to f64.

use super::meta::Stop;

/// Seconds from the TDMS epoch (1904-01-01 00:00 UTC) to the Unix epoch.
pub(super) const TDMS_EPOCH_TO_UNIX_S: i64 = 2_082_844_800;

/// A TDMS data type code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Dtype {
    I8,
    I16,
    I32,
    I64,
    U8,
    U16,
    U32,
    U64,
    F32,
    F64,
    Bool,
    String,
    /// Seconds since 1904 and 2^-64 fractions (16 bytes).
    Timestamp,
    /// Extended float or a complex type: fixed size, not read as a signal.
    Unread {
        code: u32,
        size: usize,
    },
    Unknown(u32),
}

impl Dtype {
    pub fn from_code(code: u32) -> Dtype {
        match code {
            1 => Dtype::I8,
            2 => Dtype::I16,
            3 => Dtype::I32,
            4 => Dtype::I64,
            5 => Dtype::U8,
            6 => Dtype::U16,
            7 => Dtype::U32,
            8 => Dtype::U64,
            9 | 0x19 => Dtype::F32,
            10 | 0x1A => Dtype::F64,
            0x20 => Dtype::String,
            0x21 => Dtype::Bool,
            0x44 => Dtype::Timestamp,
            11 | 0x1B | 0x10_000D => Dtype::Unread { code, size: 16 },
            0x08_000C => Dtype::Unread { code, size: 8 },
            _ => Dtype::Unknown(code),
        }
    }

    /// Bytes per value; `None` for strings (variable) and unknown types.
    pub fn size(self) -> Option<usize> {
        Some(match self {
            Dtype::I8 | Dtype::U8 | Dtype::Bool => 1,
            Dtype::I16 | Dtype::U16 => 2,
            Dtype::I32 | Dtype::U32 | Dtype::F32 => 4,
            Dtype::I64 | Dtype::U64 | Dtype::F64 => 8,
            Dtype::Timestamp => 16,
            Dtype::Unread { size, .. } => size,
            Dtype::String | Dtype::Unknown(_) => return None,
        })
    }

    /// Whether a channel of this type is a signal (a number per sample).
    pub fn numeric(self) -> bool {
        !matches!(
            self,
            Dtype::String | Dtype::Timestamp | Dtype::Unread { .. } | Dtype::Unknown(_)
        )
    }

    pub fn name(self) -> String {
        match self {
            Dtype::I8 => "i8".into(),
            Dtype::I16 => "i16".into(),
            Dtype::I32 => "i32".into(),
            Dtype::I64 => "i64".into(),
            Dtype::U8 => "u8".into(),
            Dtype::U16 => "u16".into(),
            Dtype::U32 => "u32".into(),
            Dtype::U64 => "u64".into(),
            Dtype::F32 => "f32".into(),
            Dtype::F64 => "f64".into(),
            Dtype::Bool => "bool".into(),
            Dtype::String => "string".into(),
            Dtype::Timestamp => "timestamp".into(),
            Dtype::Unread { code, .. } | Dtype::Unknown(code) => format!("type 0x{code:X}"),
        }
    }
}

/// A property value.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Value {
    Int(i64),
    Uint(u64),
    Float(f64),
    Bool(bool),
    Str(String),
    /// ns since the Unix epoch.
    Time(i128),
    /// A value of a type shown only by name (complex, extended float).
    Other(String),
}

impl Value {
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Int(v) => Some(v as f64),
            Value::Uint(v) => Some(v as f64),
            Value::Float(v) => Some(v),
            _ => None,
        }
    }

    /// For display in `inspect`.
    pub fn show(&self) -> String {
        match self {
            Value::Int(v) => v.to_string(),
            Value::Uint(v) => v.to_string(),
            Value::Float(v) => v.to_string(),
            Value::Bool(v) => v.to_string(),
            Value::Str(s) => s.clone(),
            Value::Time(ns) => show_time(*ns),
            Value::Other(s) => s.clone(),
        }
    }
}

/// ns since the Unix epoch as RFC 3339 UTC with the sub-second part when there is one.
pub(crate) fn show_time(ns: i128) -> String {
    let secs = ns.div_euclid(1_000_000_000);
    let frac = ns.rem_euclid(1_000_000_000);
    let whole = crate::clock::rfc3339(secs.clamp(i64::MIN as i128, i64::MAX as i128) as i64);
    if frac == 0 {
        whole
    } else {
        let digits = format!("{frac:09}");
        format!(
            "{}.{}Z",
            whole.trim_end_matches('Z'),
            digits.trim_end_matches('0')
        )
    }
}

/// A TDMS timestamp (16 bytes in the segment's byte order) as ns since the Unix epoch.
pub(super) fn timestamp_ns(b: &[u8], big: bool) -> i128 {
    let (secs, frac) = if big {
        (
            i64::from_be_bytes(b[..8].try_into().unwrap_or_default()),
            u64::from_be_bytes(b[8..16].try_into().unwrap_or_default()),
        )
    } else {
        (
            i64::from_le_bytes(b[8..16].try_into().unwrap_or_default()),
            u64::from_le_bytes(b[..8].try_into().unwrap_or_default()),
        )
    };
    let sub_ns = (frac as u128 * 1_000_000_000) >> 64;
    (secs as i128 - TDMS_EPOCH_TO_UNIX_S as i128) * 1_000_000_000 + sub_ns as i128
}

/// Read one property value of type `code`; `Err(None)` for a type whose size is unknown.
pub(super) fn read_value<'a>(
    code: u32,
    big: bool,
    take: &mut dyn FnMut(usize) -> Result<&'a [u8], Stop>,
) -> Result<Value, Option<Stop>> {
    let dtype = Dtype::from_code(code);
    if dtype == Dtype::String {
        let n = take(4)?;
        let n = if big {
            u32::from_be_bytes(n.try_into().unwrap_or_default())
        } else {
            u32::from_le_bytes(n.try_into().unwrap_or_default())
        };
        let s = take(n as usize)?;
        return Ok(Value::Str(String::from_utf8_lossy(s).into_owned()));
    }
    let size = dtype.size().ok_or(None)?;
    let b = take(size)?;
    Ok(match dtype {
        Dtype::Timestamp => Value::Time(timestamp_ns(b, big)),
        Dtype::Bool => Value::Bool(b[0] != 0),
        Dtype::Unread { .. } => Value::Other(format!("({} value)", dtype.name())),
        Dtype::I8 | Dtype::I16 | Dtype::I32 | Dtype::I64 => {
            Value::Int(decode_one(dtype, big, b) as i64)
        }
        Dtype::U64 => Value::Uint(u64_of(b, big)),
        Dtype::U8 | Dtype::U16 | Dtype::U32 => Value::Uint(decode_one(dtype, big, b) as u64),
        _ => Value::Float(decode_one(dtype, big, b)),
    })
}

fn u64_of(b: &[u8], big: bool) -> u64 {
    let a: [u8; 8] = b[..8].try_into().unwrap_or_default();
    if big {
        u64::from_be_bytes(a)
    } else {
        u64::from_le_bytes(a)
    }
}

fn decode_one(dtype: Dtype, big: bool, b: &[u8]) -> f64 {
    let mut out = Vec::with_capacity(1);
    decode(dtype, big, b, 0, 1, &mut out);
    out.first().copied().unwrap_or(f64::NAN)
}

/// Append `n` values of `dtype` to `out`, the first at `data[0]`, one every `stride` bytes
/// (`stride` 0: packed). `data` must hold them (the caller bounds `n`).
pub(super) fn decode(
    dtype: Dtype,
    big: bool,
    data: &[u8],
    stride: usize,
    n: usize,
    out: &mut Vec<f64>,
) {
    macro_rules! run {
        ($t:ty, $conv:expr) => {{
            const S: usize = std::mem::size_of::<$t>();
            let stride = if stride == 0 { S } else { stride };
            let need = if n == 0 { 0 } else { (n - 1) * stride + S };
            let data = &data[..need.min(data.len())];
            if stride == S && !big {
                out.extend(data.chunks_exact(S).take(n).map(|c| {
                    let v = <$t>::from_le_bytes(c.try_into().unwrap_or_default());
                    $conv(v)
                }));
            } else {
                out.extend(
                    (0..n)
                        .filter_map(|i| data.get(i * stride..i * stride + S))
                        .map(|c| {
                            let a = c.try_into().unwrap_or_default();
                            let v = if big {
                                <$t>::from_be_bytes(a)
                            } else {
                                <$t>::from_le_bytes(a)
                            };
                            $conv(v)
                        }),
                );
            }
        }};
    }
    match dtype {
        Dtype::I8 => run!(i8, |v: i8| v as f64),
        Dtype::I16 => run!(i16, |v: i16| v as f64),
        Dtype::I32 => run!(i32, |v: i32| v as f64),
        Dtype::I64 => run!(i64, |v: i64| v as f64),
        Dtype::U8 => run!(u8, |v: u8| v as f64),
        Dtype::Bool => run!(u8, |v: u8| if v != 0 { 1.0 } else { 0.0 }),
        Dtype::U16 => run!(u16, |v: u16| v as f64),
        Dtype::U32 => run!(u32, |v: u32| v as f64),
        Dtype::U64 => run!(u64, |v: u64| v as f64),
        Dtype::F32 => run!(f32, |v: f32| v as f64),
        Dtype::F64 => run!(f64, |v: f64| v),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_from_1904() {
        // 1970-01-01 00:00:00.5 UTC: seconds = the epoch difference, fractions = 2^63.
        let mut b = Vec::new();
        b.extend_from_slice(&(1u64 << 63).to_le_bytes());
        b.extend_from_slice(&TDMS_EPOCH_TO_UNIX_S.to_le_bytes());
        assert_eq!(timestamp_ns(&b, false), 500_000_000);
        let mut be = Vec::new();
        be.extend_from_slice(&TDMS_EPOCH_TO_UNIX_S.to_be_bytes());
        be.extend_from_slice(&(1u64 << 63).to_be_bytes());
        assert_eq!(timestamp_ns(&be, true), 500_000_000);
        assert_eq!(show_time(500_000_000), "1970-01-01T00:00:00.5Z");
        assert_eq!(show_time(-1_000_000_000), "1969-12-31T23:59:59Z");
    }

    #[test]
    fn strided_and_big_endian_decoding() {
        let mut out = Vec::new();
        let data: Vec<u8> = [1i16, -2, 3].iter().flat_map(|v| v.to_be_bytes()).collect();
        decode(Dtype::I16, true, &data, 0, 3, &mut out);
        assert_eq!(out, [1.0, -2.0, 3.0]);
        out.clear();
        // every other f32 of [1, 9, 2, 9, 3]
        let data: Vec<u8> = [1f32, 9.0, 2.0, 9.0, 3.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        decode(Dtype::F32, false, &data, 8, 3, &mut out);
        assert_eq!(out, [1.0, 2.0, 3.0]);
    }
}
