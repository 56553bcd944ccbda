//! The text rules every CSV reader here shares (recordings, GPS files, track geometry): cells,
//! delimiters, numbers with a decimal point or comma, and the wording of what is wrong.

use crate::json::parse_number;

/// A cell without surrounding spaces or quotes.
pub(crate) fn clean(cell: &str) -> &str {
    let c = cell.trim();
    c.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .unwrap_or(c)
        .trim()
}

/// [`clean`] on bytes (ASCII spaces and tabs, and quotes around the whole cell).
pub(crate) fn clean_bytes(cell: &[u8]) -> &[u8] {
    let c = cell.trim_ascii();
    match c {
        [b'"', inner @ .., b'"'] => inner.trim_ascii(),
        _ => c,
    }
}

/// Pick the delimiter from the header line.
pub(crate) fn detect_delimiter(header: &str) -> u8 {
    if header.contains('\t') {
        b'\t'
    } else if header.contains(';') {
        b';'
    } else {
        b','
    }
}

/// The delimiter value that stands for whitespace: cells split by runs of spaces or tabs.
pub(crate) const WHITESPACE: u8 = b' ';

/// Pick a recording's delimiter from a line: [`detect_delimiter`]'s `\t`, `;` or `,` when the
/// line has one, else [`WHITESPACE`] when it has a space between two cells (`x y z`,
/// `0.002 -0.364 9.874`), else `,` (one cell). Only the recording reader splits by
/// whitespace; GPS and geometry files keep [`detect_delimiter`].
pub(crate) fn detect_table_delimiter(line: &str) -> u8 {
    if line.contains(['\t', ';', ',']) {
        return detect_delimiter(line);
    }
    if line.trim().contains(' ') {
        WHITESPACE
    } else {
        b','
    }
}

/// The cells of `line` split by `delim`; with [`WHITESPACE`] by runs of spaces and tabs,
/// leading and trailing ones ignored, a double-quoted cell kept whole (`"C1 right [g]"`).
pub(crate) fn split_cells<'a>(line: &'a [u8], delim: u8, cells: &mut Vec<&'a [u8]>) {
    cells.clear();
    if delim != WHITESPACE {
        let mut from = 0;
        for k in memchr::memchr_iter(delim, line) {
            cells.push(&line[from..k]);
            from = k + 1;
        }
        cells.push(&line[from..]);
        return;
    }
    let blank = |c: u8| c == b' ' || c == b'\t';
    let mut i = 0;
    while i < line.len() {
        while i < line.len() && blank(line[i]) {
            i += 1;
        }
        if i == line.len() {
            break;
        }
        let start = i;
        if line[i] == b'"' {
            i += 1;
            while i < line.len() && line[i] != b'"' {
                i += 1;
            }
            i = (i + 1).min(line.len());
        }
        while i < line.len() && !blank(line[i]) {
            i += 1;
        }
        cells.push(&line[start..i]);
    }
}

/// [`split_cells`] on text, each cell [`clean`]ed.
pub(crate) fn split_clean(line: &str, delim: u8) -> Vec<String> {
    let mut cells = Vec::new();
    split_cells(line.as_bytes(), delim, &mut cells);
    cells
        .iter()
        .map(|c| clean(std::str::from_utf8(c).unwrap_or_default()).to_string())
        .collect()
}

/// The delimiter as named in messages and in the format's name.
pub(crate) fn delimiter_name(delim: u8) -> String {
    if delim == WHITESPACE {
        "whitespace".to_string()
    } else {
        format!("`{}`", (delim as char).escape_default())
    }
}

/// A chainage cell in the `km+m` notation of track-recording cars (`130+0663.25` =
/// 130 km + 663.25 m = 130,663.25 m; `-0+0012.5` = -12.5 m), as metres.
pub(crate) fn parse_km_plus_m(cell: &[u8]) -> Option<f64> {
    let (neg, c) = match cell.first() {
        Some(b'-') => (true, &cell[1..]),
        _ => (false, cell),
    };
    let k = c.iter().position(|&b| b == b'+')?;
    let (km, m) = (&c[..k], &c[k + 1..]);
    if km.is_empty() || !km.iter().all(u8::is_ascii_digit) {
        return None;
    }
    if m.first().is_none_or(|b| !b.is_ascii_digit()) {
        return None;
    }
    let km: f64 = std::str::from_utf8(km).ok()?.parse().ok()?;
    let m = parse_num_bytes(m, false)?;
    if !(m.is_finite() && m >= 0.0) {
        return None;
    }
    let v = km * 1000.0 + m;
    Some(if neg { -v } else { v })
}

/// Whether a cell is a geographic coordinate written with a degree sign and a hemisphere
/// (`61.4978° N`, `23°45.6' E`, `N 61.4978°`): kept as metadata, never read as data.
pub(crate) fn is_coordinate(cell: &str) -> bool {
    let c = cell.trim();
    c.contains('\u{b0}')
        && (c.ends_with(['N', 'S', 'E', 'W']) || c.starts_with(['N', 'S', 'E', 'W']))
        && c.chars().any(|ch| ch.is_ascii_digit())
}

/// What is wrong with a row of `cells` cells where the header has `expected`, with a hint at
/// the likely cause (found, expected).
pub(crate) fn cell_count_problem(
    line: &str,
    cells: usize,
    expected: usize,
    delim: char,
) -> (String, String) {
    let other = ['\t', ';', ',']
        .into_iter()
        .find(|&d| d != delim && line.split(d).count() == expected);
    let hint = if let Some(d) = other {
        format!(
            "; this line is split by `{}` but the header by `{}`: use one delimiter throughout",
            d.escape_default(),
            delim.escape_default()
        )
    } else if delim == ',' && cells > expected {
        "; a decimal comma with the `,` delimiter is ambiguous: export with `;` as the delimiter or use decimal points".to_string()
    } else {
        String::new()
    };
    (
        format!("{cells} cells{hint}"),
        format!("{expected} cells as in the header"),
    )
}

/// A number, with a decimal comma where allowed; `NaN`/`inf` as the standard library reads them.
pub(crate) fn parse_num(cell: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma && cell.contains(',') {
        if cell.contains('.') {
            return None;
        }
        cell.replacen(',', ".", 1).parse().ok()
    } else {
        cell.parse().ok()
    }
}

/// [`parse_num`] on a cleaned cell's bytes, fast: one scan for a decimal comma (swapped for a
/// point in a stack copy), then one parse by the JSON reader's number parser (correctly
/// rounded, as the standard library's), the standard library for the rest (`NaN`, `inf`, `+1`,
/// `1.`).
#[inline]
pub(crate) fn parse_num_bytes(cell: &[u8], decimal_comma: bool) -> Option<f64> {
    if decimal_comma
        && cell.len() <= 64
        && let Some(k) = cell.iter().position(|&c| c == b',')
    {
        // One decimal comma and no point (`1.234,5` and `1,2,3` are not numbers). Cells are
        // short: a plain loop beats memchr's set-up here.
        if cell[..k].contains(&b'.') || cell[k + 1..].iter().any(|&c| c == b',' || c == b'.') {
            return None;
        }
        let mut buf = [0u8; 64];
        let b = &mut buf[..cell.len()];
        b.copy_from_slice(cell);
        b[k] = b'.';
        return parse_whole(b);
    }
    parse_whole(cell)
}

/// The whole cell as a number, or `None`.
#[inline]
fn parse_whole(cell: &[u8]) -> Option<f64> {
    if let Some((v, n)) = parse_number(cell)
        && n == cell.len()
    {
        return Some(v);
    }
    std::str::from_utf8(cell).ok()?.parse().ok()
}

/// A cell quoted in a message: at most 40 bytes of it.
pub(crate) fn short(s: &str) -> String {
    if s.len() > 40 {
        format!("{}...", crate::prefix(s, 40))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_parse_reads_every_cell_as_the_plain_one() {
        // Random short cells of number characters, with and without decimal commas.
        let alphabet = b"0123456789,.-+eE";
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let len = (next() % 12) as usize;
            let cell: String = (0..len)
                .map(|_| alphabet[(next() % alphabet.len() as u64) as usize] as char)
                .collect();
            for comma in [false, true] {
                let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
                assert_eq!(
                    parse_num_bytes(cell.as_bytes(), comma).map(bits),
                    parse_num(&cell, comma).map(bits),
                    "`{cell}`, decimal comma {comma}"
                );
            }
        }
    }

    #[test]
    fn numbers_as_cells_hold_them() {
        for (cell, comma, want) in [
            ("1.5", false, Some(1.5)),
            ("-0,25", true, Some(-0.25)),
            ("-0,25", false, None),
            ("1.234,5", true, None),
            ("1,2,3", true, None),
            ("NaN", false, Some(f64::NAN)),
            ("1e999", false, Some(f64::INFINITY)),
            ("+2", true, Some(2.0)),
            ("", false, None),
            ("x", true, None),
        ] {
            let got = parse_num_bytes(cell.as_bytes(), comma);
            let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
            assert_eq!(got.map(bits), want.map(bits), "{cell}");
            if want.is_some_and(|v| !v.is_nan()) {
                assert_eq!(got, parse_num(cell, comma), "{cell}");
            }
        }
        assert_eq!(clean_bytes(b" \"a b\" "), b"a b");
        assert_eq!(clean(" \" x \" "), "x");
    }
}
