//! Where the parts of a CSV export are: metadata lines (the preamble), the header row, a
//! units row, the first data row.
//!
//! Lines are read from the start, blank lines and `#` comments skipped, up to the first *data
//! line* (every non-empty cell a number, a timestamp, a `km+m` chainage or a `61.4978° N`
//! coordinate) or [`SCAN_LINES`] lines. When the data line is the first line (no preamble, no
//! header), the file is **headerless**: its columns are named by position, `1`, `2`, ...
//! from 1, and every row must have as many cells as that first one. Else, of the lines
//! before it:
//! - the **header** is the first that names the four acceleration columns the channel map
//!   looks for (a table's `source`, else the `*_column` keys and the defaults); when none does
//!   (a map not written yet, as for `bogieval inspect`, or a column missing), it is the last
//!   line with as many cells as the data line, not counting a units row right above the data;
//! - a **units row** is the line right after the header if it is not data (`s;g;g;km/h`,
//!   `[s];[m/s²]`, empty cells allowed);
//! - every line before the header is **metadata**: `key;value`, `key: value` or `key = value`
//!   (`Sample rate;2048`, `Start;2025-06-15 10:00:00`, a test's name), kept as it is written
//!   and shown by `inspect` and in the report; a `Sample rate` (`Sampling rate`, `Rate`, `fs`,
//!   with or without `Hz`) or `Sample interval` (`dt`, `Increment`, in s) gives the rate of a
//!   file without a time column.
//!
//! Text before the data that is not UTF-8 is read as Latin-1 (Windows exports write `m/s²`
//! and `µs` so); the data rows must be ASCII or UTF-8.

use super::read::{
    clean, detect_table_delimiter, is_coordinate, parse_km_plus_m, parse_num, split_clean,
};
use super::time::parse_timestamp;
use crate::IngestError;
use bogieval_core::units;

/// Lines looked at, at most, for the header.
pub(crate) const SCAN_LINES: usize = 1000;

/// One line of the text before the data.
#[derive(Debug, Clone)]
pub(crate) struct Line {
    /// 1-based line number.
    pub no: usize,
    pub text: String,
    /// Byte offset of the line's start (after a BOM) and after the line.
    pub start: usize,
    pub end: usize,
}

/// The parts found (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub delim: u8,
    pub decimal_comma: bool,
    pub header: Line,
    /// The header's cells, cleaned.
    pub names: Vec<String>,
    /// Whether the header was found by the mapped names (else by the layout).
    pub by_names: bool,
    /// The file has no header: its first line that is not a comment is data. The columns are
    /// then named by position, `1`, `2`, ... (`header` is the first data line, whose cells
    /// set the count every row must have).
    pub headerless: bool,
    /// The units row and its cells, cleaned.
    pub units: Option<(Line, Vec<String>)>,
    /// Metadata before the header: (key, value), in file order, and the lines they span.
    pub metadata: Vec<(String, String)>,
    /// Byte offset where the data starts, and the number of the line before it.
    pub body: usize,
    pub body_after_line: usize,
    /// The first data line's cells, cleaned (for telling a timestamp column), if any.
    pub first_data: Option<Vec<String>>,
}

/// The next line of `b` from `at`: (line without its end, offset after it).
pub(crate) fn next_line(b: &[u8], at: usize) -> Option<(&[u8], usize)> {
    if at >= b.len() {
        return None;
    }
    let end = b[at..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |k| at + k);
    let mut line = &b[at..end];
    if line.last() == Some(&b'\r') {
        line = &line[..line.len() - 1];
    }
    Some((line, end + 1))
}

/// A blank line or a `#` comment.
pub(crate) fn skipped(l: &str) -> bool {
    l.trim().is_empty() || l.trim_start().starts_with('#')
}

fn cells(l: &str, delim: u8) -> Vec<String> {
    split_clean(l, delim)
}

/// Whether a line is data: every non-empty cell a number (a decimal comma with `;` or tab), a
/// timestamp, a `km+m` chainage or a coordinate with a degree sign (`61.4978° N`), and at
/// least one a number, a timestamp or a chainage.
fn is_data(l: &str) -> bool {
    let delim = detect_table_delimiter(l);
    let comma = delim == b';' || delim == b'\t';
    let mut any = false;
    for c in cells(l, delim) {
        if c.is_empty() || is_coordinate(&c) {
            continue;
        }
        if parse_num(&c, comma).is_none()
            && parse_timestamp(c.as_bytes()).is_none()
            && parse_km_plus_m(c.as_bytes()).is_none()
        {
            return false;
        }
        any = true;
    }
    any
}

/// Whether a row of cells reads as units: at least one a unit bogieval knows, or in brackets.
fn is_units_row(cells: &[String]) -> bool {
    cells.iter().any(|c| {
        units::is_known_unit(c) || (c.len() >= 2 && c.starts_with('[') && c.ends_with(']'))
    })
}

/// A metadata line as (key, value).
fn key_value(l: &str) -> (String, String) {
    let l = l.trim();
    for sep in ['\t', ';', ','] {
        if let Some((k, v)) = l.split_once(sep) {
            let rest: Vec<&str> = v.split(sep).map(clean).filter(|c| !c.is_empty()).collect();
            return (
                clean(k).trim_end_matches(':').trim().to_string(),
                rest.join(" "),
            );
        }
    }
    for sep in [':', '='] {
        if let Some((k, v)) = l.split_once(sep) {
            return (clean(k).to_string(), clean(v).to_string());
        }
    }
    (clean(l).to_string(), String::new())
}

/// Whether the cell names one of `names` (ignoring case).
pub(crate) fn names_any(cell: &str, names: &[String]) -> bool {
    names.iter().any(|n| cell.eq_ignore_ascii_case(n.trim()))
}

/// Find the parts of `bytes` (see the module docs). `accel_names` are the names the map looks
/// each of the four accelerations up by; `expected` lists the columns for messages. `lenient`
/// (for `inspect`, which describes what it can): lines above the data of which none is shaped
/// like it are all metadata, and the table is read as headerless instead of refused.
pub(crate) fn find(
    bytes: &[u8],
    source: &str,
    accel_names: &[Vec<String>; 4],
    expected: &str,
    lenient: bool,
) -> Result<Layout, IngestError> {
    let mut at = 0;
    let mut no = 0;
    let mut before: Vec<Line> = Vec::new();
    let mut data: Option<Line> = None;
    while let Some((raw, next)) = next_line(bytes, at) {
        no += 1;
        let start = if no == 1 && raw.starts_with("\u{feff}".as_bytes()) {
            at + 3
        } else {
            at
        };
        at = next;
        let text = match std::str::from_utf8(raw) {
            Ok(t) => t.to_string(),
            Err(_) => raw.iter().map(|&b| b as char).collect(),
        };
        let text = if no == 1 {
            text.trim_start_matches('\u{feff}').to_string()
        } else {
            text
        };
        if skipped(&text) {
            if no >= SCAN_LINES {
                break;
            }
            continue;
        }
        let line = Line {
            no,
            text,
            start,
            end: next,
        };
        if is_data(&line.text) {
            data = Some(line);
            break;
        }
        before.push(line);
        if no >= SCAN_LINES {
            break;
        }
    }
    if before.is_empty() || lenient {
        let Some(d) = data.clone() else {
            return Err(if no == 0 {
                IngestError::format(source, "empty file: expected a header row and data rows")
            } else {
                IngestError::format(
                    source,
                    "no header row: the file holds only comments or blank lines",
                )
            });
        };
        if before.is_empty() {
            return Ok(headerless(d, Vec::new()));
        }
    }
    let split = |l: &Line| cells(&l.text, detect_table_delimiter(&l.text));
    // By the mapped names.
    let named = before.iter().position(|l| {
        let c = split(l);
        accel_names
            .iter()
            .all(|names| c.iter().any(|cell| names_any(cell, names)))
    });
    let data_cells = data.as_ref().map(|d| split(d).len());
    let header_at = match named {
        Some(i) => i,
        None => {
            // By the layout: the last line shaped like the data, a units row above the data
            // not counted.
            let mut end = before.len();
            if end >= 2 && is_units_row(&split(&before[end - 1])) {
                end -= 1;
            }
            let shaped = (0..end)
                .rev()
                .find(|&i| data_cells.is_none_or(|n| split(&before[i]).len() == n));
            match shaped {
                Some(i) => i,
                None if lenient => {
                    let d = data.expect("no data line means every line fits");
                    let metadata = before.iter().map(|l| key_value(&l.text)).collect();
                    return Ok(headerless(d, metadata));
                }
                None => {
                    let d = data.as_ref().expect("no data line means every line fits");
                    let (a, b) = (before[0].no, before[before.len() - 1].no);
                    return Err(IngestError::Text {
                        file: source.to_string(),
                        line: d.no,
                        column: None,
                        found: format!(
                            "no header row above the data: line{} {} hold{} no row of {} cells naming the columns",
                            if a == b { "" } else { "s" },
                            if a == b {
                                a.to_string()
                            } else {
                                format!("{a}-{b}")
                            },
                            if a == b { "s" } else { "" },
                            data_cells.unwrap_or(0),
                        ),
                        expected: format!(
                            "a header row naming the columns {expected} right above the data (or above its units row), after the metadata lines"
                        ),
                    });
                }
            }
        }
    };
    let header = before[header_at].clone();
    // The header's delimiter, unless it is a one-cell line (then the data's).
    let mut delim = detect_table_delimiter(&header.text);
    if let Some(d) = &data
        && cells(&header.text, delim).len() == 1
    {
        delim = detect_table_delimiter(&d.text);
    }
    let names = cells(&header.text, delim);
    let units = before
        .get(header_at + 1)
        .map(|l| (l.clone(), cells(&l.text, delim)));
    let last_before = units.as_ref().map_or(&header, |(l, _)| l);
    let metadata = before[..header_at]
        .iter()
        .map(|l| key_value(&l.text))
        .collect();
    Ok(Layout {
        delim,
        decimal_comma: delim == b';' || delim == b'\t',
        by_names: named.is_some(),
        headerless: false,
        body: last_before.end.min(bytes.len()),
        body_after_line: last_before.no,
        first_data: data.map(|d| cells(&d.text, delim)),
        header,
        names,
        units,
        metadata,
    })
}

/// The layout of a table without a header from its first data line `d`: the columns by
/// position, from 1.
fn headerless(d: Line, metadata: Vec<(String, String)>) -> Layout {
    let delim = detect_table_delimiter(&d.text);
    let first = cells(&d.text, delim);
    Layout {
        delim,
        decimal_comma: delim == b';' || delim == b'\t',
        by_names: false,
        headerless: true,
        names: (1..=first.len()).map(|i| i.to_string()).collect(),
        units: None,
        metadata,
        body: d.start,
        body_after_line: d.no - 1,
        first_data: Some(first),
        header: d,
    }
}

/// The sample rate a metadata item gives, Hz: `Sample rate`, `Sampling rate`, `Samplerate`,
/// `Sample frequency`, `Rate`, `fs` (a number, `Hz` or `kHz` after it allowed), or a `Sample
/// interval`, `Interval`, `dt`, `Increment` in s (`ms` after it allowed).
pub(crate) fn rate_from(key: &str, value: &str) -> Option<f64> {
    let k: String = key
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric())
        .collect();
    let v = value.trim();
    let (num, unit) = match v.find(|c: char| c.is_alphabetic() || c == '[' || c == '(') {
        Some(i) => (v[..i].trim(), v[i..].trim()),
        None => (v, ""),
    };
    let x = parse_num(num, true)?;
    if !(x.is_finite() && x > 0.0) {
        return None;
    }
    let rate_keys = [
        "samplerate",
        "samplingrate",
        "samplefrequency",
        "samplingfrequency",
        "rate",
        "fs",
        "abtastrate",
        "abtastfrequenz",
    ];
    let interval_keys = [
        "sampleinterval",
        "samplinginterval",
        "interval",
        "dt",
        "increment",
        "xincrement",
        "wfincrement",
        "abtastintervall",
    ];
    let unit = unit.trim_matches(|c| c == '[' || c == ']' || c == '(' || c == ')');
    let rate = if rate_keys.contains(&k.as_str()) {
        match unit {
            "" | "Hz" | "hz" | "S/s" | "1/s" => Some(x),
            "kHz" | "khz" | "kS/s" => Some(x * 1e3),
            _ => None,
        }
    } else if interval_keys.contains(&k.as_str()) {
        let s = units::parse_time_unit(if unit.is_empty() { "s" } else { unit })?;
        Some(1.0 / (x * s.to_s))
    } else {
        None
    };
    // A subnormal interval or a rate near f64's limit would give an infinite rate.
    rate.filter(|r| r.is_finite() && *r > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> [Vec<String>; 4] {
        ["AB1_Z", "AB2_Z", "BF1_Z", "BF2_Z"].map(|n| vec![n.to_string()])
    }

    #[test]
    fn preamble_header_units() {
        let text = "DIAdem export\r\nSample rate;2048 Hz\r\nStart: 2025-06-15 10:00:00\r\n\r\nTime;AB1_Z;AB2_Z;BF1_Z;BF2_Z;Speed\r\n# units\r\ns;m/s^2;m/s^2;g;g;km/h\r\n0;0,5;1;2;3;\r\n";
        let l = find(text.as_bytes(), "x.csv", &names(), "...", false).unwrap();
        assert!(l.by_names);
        assert_eq!(l.header.no, 5);
        assert_eq!(l.names[1], "AB1_Z");
        let (u, cells) = l.units.unwrap();
        assert_eq!(u.no, 7);
        assert_eq!(cells[3], "g");
        assert_eq!(l.body_after_line, 7);
        assert_eq!(
            l.metadata,
            [
                ("DIAdem export".to_string(), String::new()),
                ("Sample rate".to_string(), "2048 Hz".to_string()),
                ("Start".to_string(), "2025-06-15 10:00:00".to_string()),
            ]
        );
        assert_eq!(&text.as_bytes()[l.body..l.body + 5], b"0;0,5");
        assert_eq!(rate_from("Sample rate", "2048 Hz"), Some(2048.0));
    }

    #[test]
    fn by_layout_when_the_names_are_not_there() {
        let text = "Test;run 7\nTime;A;B\n[s];[g];[g]\n0;1;2\n";
        let l = find(text.as_bytes(), "x.csv", &names(), "...", false).unwrap();
        assert!(!l.by_names);
        assert_eq!(l.header.no, 2);
        assert_eq!(l.units.unwrap().0.no, 3);
        assert_eq!(l.metadata.len(), 1);
    }

    #[test]
    fn what_is_refused() {
        let e = find(b"", "x.csv", &names(), "a, b", false)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.csv: empty file: expected a header row and data rows");
        let e = find(b"# c\n\n", "x.csv", &names(), "a, b", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no header row: the file holds only comments"),
            "{e}"
        );
        // A first row of numbers: no header, the columns by position.
        let l = find(b"# c\n1;2\n3;4\n", "x.csv", &names(), "a, b", false).unwrap();
        assert!(l.headerless && l.names == ["1", "2"] && l.header.no == 2);
        assert_eq!(l.body, 4);
        let e = find(
            b"Sample rate;2048\nStart;now\n1;2;3\n",
            "x.csv",
            &names(),
            "a, b",
            false,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 3: no header row above the data: lines 1-2 hold no row of 3 cells"),
            "{e}"
        );
        // For `inspect`: the lines above are metadata, the table headerless.
        let l = find(
            b"Sample rate;2048\nStart;now\n1;2;3\n",
            "x.csv",
            &names(),
            "a, b",
            true,
        )
        .unwrap();
        assert!(l.headerless && l.names.len() == 3 && l.metadata.len() == 2);
    }

    #[test]
    fn rates_in_metadata() {
        assert_eq!(rate_from("Sampling rate", "2,048 kHz"), Some(2048.0));
        assert_eq!(rate_from("fs", "1706.67"), Some(1706.67));
        assert_eq!(rate_from("Sample interval", "0.5 ms"), Some(2000.0));
        assert_eq!(rate_from("dt", "0.001"), Some(1000.0));
        assert_eq!(rate_from("Start", "2025"), None);
        assert_eq!(rate_from("Sample rate", "fast"), None);
        assert_eq!(rate_from("Sample rate", "-5"), None);
        // rates that would be infinite: no rate
        assert_eq!(rate_from("Sample interval", "1e-320"), None);
        assert_eq!(rate_from("Sample rate", "1e306 kHz"), None);
    }
}
