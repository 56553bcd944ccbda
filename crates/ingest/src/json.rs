//! A small dedicated parser for the acceleration payloads, with serde_json as the fallback.
//!
//! The layout (DESIGN section 2) is `{"t0_ns": <u64>, "rate_hz": <f64>, "values": [f64, ...]}`
//! for a block or `{"value": f64}` for one sample. Typed serde_json parsing of these blocks is
//! the slowest part of reading a recording, so the common case goes through
//! [`parse_fast`]: keys in any order, any JSON whitespace, numbers with signs, fractions and
//! exponents, and the tokens `NaN`, `Infinity`, `-Infinity` that Python's `json` writes. On
//! anything else (string escapes, unknown keys, nested values, `null`, malformed syntax) it
//! gives up and [`parse_accel`] falls back to serde_json, which either handles it or produces
//! the error message (with the offending element).
//!
//! Numbers: a mantissa of at most 19 digits that fits in 2^53 with a decimal exponent within
//! +-22 is converted exactly (one correctly rounded multiply or divide by an exact power of ten,
//! Clinger's fast path); anything else goes through the standard library's correctly rounded
//! parser, so the fast path is correctly rounded. (serde_json without its `float_roundtrip`
//! feature, used on the fallback path, can be an ulp off; the tests bound that.) Samples are
//! stored as `(value * scale) as f32`.

/// The header fields of a parsed acceleration message.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelHeader {
    /// `t0_ns`, when present.
    pub t0_ns: Option<u64>,
    /// `rate_hz`, when present.
    pub rate_hz: Option<f64>,
    /// `value` (one-sample layout), when present, already scaled.
    pub value: Option<f64>,
    /// Whether a `values` array was present (its samples went to the output vector).
    pub has_values: bool,
}

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

struct Cursor<'a> {
    b: &'a [u8],
    i: usize,
}

impl<'a> Cursor<'a> {
    #[inline]
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\n' | b'\r' | b'\t') {
            self.i += 1;
        }
    }

    #[inline]
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    #[inline]
    fn eat(&mut self, c: u8) -> Option<()> {
        self.ws();
        if self.peek() == Some(c) {
            self.i += 1;
            Some(())
        } else {
            None
        }
    }

    /// After an element: `,` (more follow: `false`) or `close` (done: `true`), past
    /// whitespace; `None` for anything else.
    #[inline]
    fn separator(&mut self, close: u8) -> Option<bool> {
        self.ws();
        let c = self.peek()?;
        if c == b',' || c == close {
            self.i += 1;
            Some(c == close)
        } else {
            None
        }
    }

    /// A key without escapes.
    fn key(&mut self) -> Option<&'a [u8]> {
        self.eat(b'"')?;
        let start = self.i;
        while let Some(c) = self.peek() {
            if c == b'"' {
                let k = &self.b[start..self.i];
                self.i += 1;
                return Some(k);
            }
            if c == b'\\' {
                return None;
            }
            self.i += 1;
        }
        None
    }

    /// A JSON number, or the non-standard NaN / Infinity / -Infinity.
    #[inline]
    fn number(&mut self) -> Option<f64> {
        self.ws();
        let rest = &self.b[self.i..];
        let first = *rest.first()?;
        let second = rest.get(1).copied().unwrap_or(0);
        // One rarely taken branch: the signs of samples are random, so a branch on '-' alone
        // would be mispredicted half the time.
        if (first == b'N') | (first == b'I') | ((first == b'-') & (second == b'I')) {
            for (word, v) in [
                (&b"NaN"[..], f64::NAN),
                (b"Infinity", f64::INFINITY),
                (b"-Infinity", f64::NEG_INFINITY),
            ] {
                if rest.starts_with(word) {
                    self.i += word.len();
                    return Some(v);
                }
            }
        }
        let (v, n) = parse_number(rest)?;
        self.i += n;
        Some(v)
    }

    fn uint(&mut self) -> Option<u64> {
        self.ws();
        let start = self.i;
        let mut v: u64 = 0;
        while let Some(c @ b'0'..=b'9') = self.peek() {
            v = v.checked_mul(10)?.checked_add((c - b'0') as u64)?;
            self.i += 1;
        }
        if self.i == start || matches!(self.peek(), Some(b'.' | b'e' | b'E')) {
            return None;
        }
        Some(v)
    }
}

/// Append the decimal digits from `b[i]` on to `m`; returns where they end, or `None` past
/// `room` digits.
#[inline(always)]
fn digit_run(b: &[u8], mut i: usize, m: &mut u64, room: usize) -> Option<usize> {
    let start = i;
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *m = *m * 10 + d as u64;
        i += 1;
        if i - start > room {
            return None;
        }
    }
    Some(i)
}

/// The body of a `values` array from `i` on, as long as every element is a short plain
/// number (`-?D+(.D+)?`, at most 15 digits) followed by `,` (optionally `, `): each is
/// appended to `out` as `(v * scale) as f32`, with the value [`parse_number`] would give.
/// Returns where it stopped and whether the array ended there: `(just after the ], true)`, or
/// `(start of the first element it left to the general loop, false)` for anything else
/// (whitespace, an exponent, NaN, a malformed element, ...).
fn values_short(b: &[u8], mut i: usize, scale: f64, out: &mut Vec<f32>) -> (usize, bool) {
    loop {
        let start = i;
        let neg = b.get(i) == Some(&b'-');
        i += neg as usize;
        let int_start = i;
        let mut m: u64 = 0;
        let Some(e) = digit_run(b, i, &mut m, 15) else {
            return (start, false);
        };
        i = e;
        let n_int = i - int_start;
        if n_int == 0 || (n_int > 1 && b[int_start] == b'0') {
            return (start, false);
        }
        let mut n_frac = 0;
        if b.get(i) == Some(&b'.') {
            i += 1;
            let f_start = i;
            let Some(e) = digit_run(b, i, &mut m, 15 - n_int) else {
                return (start, false);
            };
            i = e;
            n_frac = i - f_start;
            if n_frac == 0 {
                return (start, false);
            }
        }
        // At most 15 digits: m < 2^53 and the quotient by an exact power of ten rounds once,
        // as in `parse_number`; the sign without a branch (it is random sample to sample).
        // (Through i64: m < 2^53, and the signed conversion is one instruction.)
        let v = m as i64 as f64 / POW10[n_frac];
        let v = f64::from_bits(v.to_bits() | ((neg as u64) << 63));
        match b.get(i) {
            Some(b',') => {
                out.push((v * scale) as f32);
                i += 1;
                if b.get(i) == Some(&b' ') {
                    i += 1;
                }
            }
            Some(b']') => {
                out.push((v * scale) as f32);
                return (i + 1, true);
            }
            _ => return (start, false),
        }
    }
}

/// Parse one JSON number at the start of `b`; returns the value and the bytes used.
/// `None` on anything that is not a JSON number.
#[inline]
pub fn parse_number(b: &[u8]) -> Option<(f64, usize)> {
    #[inline(always)]
    fn digits(b: &[u8], mut i: usize, mant: &mut u64) -> usize {
        while i < b.len() {
            let d = b[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            // Wraps only past 19 digits, where the slow path takes over.
            *mant = mant.wrapping_mul(10).wrapping_add(d as u64);
            i += 1;
        }
        i
    }
    let neg = b.first() == Some(&b'-');
    let int_start = neg as usize;
    let mut mant: u64 = 0;
    let mut i = digits(b, int_start, &mut mant);
    let int_len = i - int_start;
    if int_len == 0 || (int_len > 1 && b[int_start] == b'0') {
        return None;
    }
    let mut ndig = int_len;
    let mut exp: i32 = 0;
    if i < b.len() && b[i] == b'.' {
        let f_start = i + 1;
        i = digits(b, f_start, &mut mant);
        let flen = i - f_start;
        if flen == 0 {
            return None;
        }
        ndig += flen;
        exp = -(flen.min(100_000) as i32);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        let mut eneg = false;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            eneg = b[i] == b'-';
            i += 1;
        }
        let e_start = i;
        let mut e: i32 = 0;
        while i < b.len() && b[i].is_ascii_digit() {
            e = e.saturating_mul(10).saturating_add((b[i] - b'0') as i32);
            i += 1;
        }
        if i == e_start {
            return None;
        }
        exp = exp.saturating_add(if eneg { -e } else { e });
    }
    // Clinger's fast path: an exact mantissa times or over an exact power of ten rounds once.
    if ndig <= 19 && mant < (1u64 << 53) && (-22..=22).contains(&exp) {
        let m = mant as f64;
        let v = if exp >= 0 {
            m * POW10[exp as usize]
        } else {
            m / POW10[(-exp) as usize]
        };
        // The sign without a branch (it is random from sample to sample).
        let v = f64::from_bits(v.to_bits() | ((neg as u64) << 63));
        return Some((v, i));
    }
    // The bytes scanned are ASCII digits, signs, '.', 'e'/'E', so this is valid UTF-8.
    let s = std::str::from_utf8(&b[..i]).ok()?;
    s.parse::<f64>().ok().map(|v| (v, i))
}

/// The fast path: `None` when the payload needs the general parser. Samples of `values` are
/// appended to `out` as `(v * scale) as f32`; `value` is returned scaled.
pub fn parse_fast(bytes: &[u8], scale: f64, out: &mut Vec<f32>) -> Option<AccelHeader> {
    let mark = out.len();
    let r = parse_fast_inner(bytes, scale, out);
    if r.is_none() {
        out.truncate(mark);
    }
    r
}

fn parse_fast_inner(bytes: &[u8], scale: f64, out: &mut Vec<f32>) -> Option<AccelHeader> {
    let mut c = Cursor { b: bytes, i: 0 };
    let mut h = AccelHeader::default();
    c.eat(b'{')?;
    c.ws();
    if c.peek() == Some(b'}') {
        c.i += 1;
    } else {
        loop {
            let key = c.key()?;
            c.eat(b':')?;
            match key {
                b"t0_ns" if h.t0_ns.is_none() => h.t0_ns = Some(c.uint()?),
                b"rate_hz" if h.rate_hz.is_none() => h.rate_hz = Some(c.number()?),
                b"value" if h.value.is_none() => h.value = Some(c.number()? * scale),
                b"values" if !h.has_values => {
                    h.has_values = true;
                    c.eat(b'[')?;
                    c.ws();
                    if c.peek() == Some(b']') {
                        c.i += 1;
                    } else {
                        let (at, ended) = values_short(bytes, c.i, scale, out);
                        c.i = at;
                        // What the short path left: element by element.
                        if !ended {
                            loop {
                                let v = c.number()?;
                                out.push((v * scale) as f32);
                                if c.separator(b']')? {
                                    break;
                                }
                            }
                        }
                    }
                }
                _ => return None,
            }
            if c.separator(b'}')? {
                break;
            }
        }
    }
    c.ws();
    if c.i != bytes.len() {
        return None;
    }
    Some(h)
}

/// The general path with serde_json: accepts any valid JSON object (unknown keys ignored) and
/// says what is wrong otherwise (`values[17] is a string ("abc")`). The error is `(found,
/// expected)`.
pub fn parse_serde(
    bytes: &[u8],
    scale: f64,
    out: &mut Vec<f32>,
) -> Result<AccelHeader, (String, String)> {
    use serde_json::Value;
    let v: Value = serde_json::from_slice(bytes).map_err(|e| {
        (
            format!("payload is not valid JSON ({e})"),
            "a JSON object like {\"t0_ns\":..,\"rate_hz\":..,\"values\":[..]} or {\"value\":..}"
                .to_string(),
        )
    })?;
    let Value::Object(map) = v else {
        return Err((
            format!("payload is a JSON {}", kind(&v)),
            "a JSON object".into(),
        ));
    };
    let mut h = AccelHeader::default();
    let num = |name: &str, v: &Value| -> Result<f64, (String, String)> {
        v.as_f64().ok_or_else(|| {
            (
                format!("`{name}` is {} ({})", kind(v), short(v)),
                "a number".to_string(),
            )
        })
    };
    if let Some(t) = map.get("t0_ns") {
        h.t0_ns = Some(match t.as_u64() {
            Some(u) => u,
            None => match t.as_f64() {
                Some(f) if f >= 0.0 && f.fract() == 0.0 && f < 1.8e19 => f as u64,
                _ => {
                    return Err((
                        format!("`t0_ns` is {} ({})", kind(t), short(t)),
                        "a non-negative integer (ns)".into(),
                    ));
                }
            },
        });
    }
    if let Some(r) = map.get("rate_hz") {
        h.rate_hz = Some(num("rate_hz", r)?);
    }
    if let Some(x) = map.get("value") {
        h.value = Some(num("value", x)? * scale);
    }
    if let Some(vals) = map.get("values") {
        let Value::Array(arr) = vals else {
            return Err((
                format!("`values` is {} ({})", kind(vals), short(vals)),
                "an array of numbers".into(),
            ));
        };
        h.has_values = true;
        out.reserve(arr.len());
        for (i, x) in arr.iter().enumerate() {
            match x.as_f64() {
                Some(f) => out.push((f * scale) as f32),
                None => {
                    return Err((
                        format!("`values[{i}]` is {} ({})", kind(x), short(x)),
                        "a number".into(),
                    ));
                }
            }
        }
    }
    Ok(h)
}

/// Fast path first, then serde_json.
pub fn parse_accel(
    bytes: &[u8],
    scale: f64,
    out: &mut Vec<f32>,
) -> Result<AccelHeader, (String, String)> {
    match parse_fast(bytes, scale, out) {
        Some(h) => Ok(h),
        None => parse_serde(bytes, scale, out),
    }
}

/// `{"speed_kmh": v}` or `{"speed_mps": v}` -> km/h.
pub fn parse_speed(data: &[u8]) -> Result<f64, (String, String)> {
    let expected =
        || "a JSON object {\"speed_kmh\": number} or {\"speed_mps\": number}".to_string();
    let v: serde_json::Value = serde_json::from_slice(data)
        .map_err(|e| (format!("payload is not valid JSON ({e})"), expected()))?;
    if let Some(x) = v.get("speed_kmh") {
        return x
            .as_f64()
            .ok_or_else(|| (format!("`speed_kmh` is {x}"), "a number".into()));
    }
    if let Some(x) = v.get("speed_mps") {
        return x
            .as_f64()
            .map(|m| m * 3.6)
            .ok_or_else(|| (format!("`speed_mps` is {x}"), "a number".into()));
    }
    Err((format!("payload {v} has neither field"), expected()))
}

fn kind(v: &serde_json::Value) -> &'static str {
    use serde_json::Value;
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn short(v: &serde_json::Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!("{}...", crate::prefix(&s, 40))
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_any_order_and_whitespace() {
        let mut out = Vec::new();
        let h = parse_fast(
            b" { \"values\" : [ 1.5 , -2e-3,3E2 ] ,\n\"rate_hz\":2048.0, \"t0_ns\": 17 } ",
            1.0,
            &mut out,
        )
        .unwrap();
        assert_eq!(h.t0_ns, Some(17));
        assert_eq!(h.rate_hz, Some(2048.0));
        assert_eq!(out, vec![1.5, -0.002, 300.0]);
    }

    #[test]
    fn the_short_array_path_matches_serde_on_random_arrays() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let forms = |rng: &mut rand_chacha::ChaCha8Rng| -> String {
            let digits = |rng: &mut rand_chacha::ChaCha8Rng, n: usize| -> String {
                (0..n)
                    .map(|_| char::from(b'0' + rng.random_range(0..10u8)))
                    .collect()
            };
            let sign = if rng.random_range(0..2) == 0 { "-" } else { "" };
            match rng.random_range(0..8) {
                0 => {
                    let n = rng.random_range(1..4);
                    format!("{sign}0.{}", digits(rng, n))
                }
                1 => format!("{sign}{}", rng.random_range(0..100_000u32)),
                2 => format!("{sign}1{}.{}", digits(rng, 7), digits(rng, 9)),
                3 => format!(
                    "{sign}{}e{}",
                    rng.random_range(1..99u32),
                    rng.random_range(-5..5)
                ),
                4 => format!("{sign}0.{}", digits(rng, 17)),
                5 => format!("{sign}{}.{}", rng.random_range(1..999u32), digits(rng, 3)),
                6 => format!("{sign}0"),
                _ => format!("{sign}{}.{}", rng.random_range(0..10u32), digits(rng, 12)),
            }
        };
        for case in 0..2000 {
            let n = rng.random_range(0..40);
            let seps = [",", ", ", " ,", ",  "];
            let mut body = String::new();
            for k in 0..n {
                if k > 0 {
                    let j = if rng.random_range(0..10) == 0 {
                        rng.random_range(1..4)
                    } else {
                        0
                    };
                    body.push_str(seps[j]);
                }
                body.push_str(&forms(&mut rng));
            }
            let payload = format!(r#"{{"t0_ns":5,"rate_hz":100.0,"values":[{body}]}}"#);
            let scale = if case % 3 == 0 { 9.80665 } else { 1.0 };
            let mut fast = Vec::new();
            let h = parse_fast(payload.as_bytes(), scale, &mut fast).expect("plain JSON");
            assert!(h.has_values);
            let mut slow = Vec::new();
            parse_serde(payload.as_bytes(), scale, &mut slow).unwrap();
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "{payload}");
        }
        // Malformed arrays are still refused by the fast parser.
        for bad in ["[1,]", "[1,,2]", "[01]", "[1.]", "[-]", "[1 2]"] {
            let payload = format!(r#"{{"rate_hz":1.0,"values":{bad}}}"#);
            assert!(
                parse_fast(payload.as_bytes(), 1.0, &mut Vec::new()).is_none(),
                "{bad}"
            );
        }
    }

    #[test]
    fn unusual_input_falls_back() {
        let mut out = Vec::new();
        assert!(parse_fast(br#"{"t0_ns":1,"extra":"x","values":[1]}"#, 1.0, &mut out).is_none());
        assert!(out.is_empty());
        let h = parse_accel(
            br#"{"t0_ns":1,"extra":"x","rate_hz":10,"values":[1]}"#,
            1.0,
            &mut out,
        )
        .unwrap();
        assert_eq!(h.t0_ns, Some(1));
        assert_eq!(out, vec![1.0]);
    }

    #[test]
    fn string_in_values_is_named() {
        let mut out = Vec::new();
        let e = parse_accel(
            br#"{"t0_ns":1,"rate_hz":10,"values":[1,"abc"]}"#,
            1.0,
            &mut out,
        )
        .unwrap_err();
        assert!(e.0.contains("`values[1]` is a string (\"abc\")"), "{e:?}");
    }

    #[test]
    fn numbers_match_std() {
        for s in [
            "0",
            "-0.0",
            "1e22",
            "1e23",
            "123456789012345678901",
            "4.9e-324",
            "0.1",
            "2.2250738585072014e-308",
        ] {
            let (v, n) = parse_number(s.as_bytes()).unwrap();
            assert_eq!(n, s.len());
            assert_eq!(v.to_bits(), s.parse::<f64>().unwrap().to_bits(), "{s}");
        }
        assert!(parse_number(b"01").is_none());
        assert!(parse_number(b"1.").is_none());
        assert!(parse_number(b".5").is_none());
    }
}
