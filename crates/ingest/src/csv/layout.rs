//! Where the parts of a CSV export are: metadata lines (the preamble), the header row, a
//! units row, the first data row.
//!
//! Lines are read from the start, blank lines and `#` comments skipped, up to the first *data
//! line* (every non-empty cell a number or a timestamp) or [`SCAN_LINES`] lines. Of the lines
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

use super::read::{clean, detect_delimiter, parse_num};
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
    /// Byte offset after the line.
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
    l.split(delim as char)
        .map(|c| clean(c).to_string())
        .collect()
}

/// Whether a line is data: every non-empty cell a number (a decimal comma with `;` or tab) or
/// a timestamp, and at least one not empty.
fn is_data(l: &str) -> bool {
    let delim = detect_delimiter(l);
    let comma = delim != b',';
    let mut any = false;
    for c in l.split(delim as char).map(clean) {
        if c.is_empty() {
            continue;
        }
        if parse_num(c, comma).is_none() && parse_timestamp(c.as_bytes()).is_none() {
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
/// each of the four accelerations up by; `expected` lists the columns for messages.
pub(crate) fn find(
    bytes: &[u8],
    source: &str,
    accel_names: &[Vec<String>; 4],
    expected: &str,
) -> Result<Layout, IngestError> {
    let mut at = 0;
    let mut no = 0;
    let mut before: Vec<Line> = Vec::new();
    let mut data: Option<Line> = None;
    while let Some((raw, next)) = next_line(bytes, at) {
        no += 1;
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
    if before.is_empty() {
        return Err(match data {
            None if no == 0 => {
                IngestError::format(source, "empty file: expected a header row and data rows")
            }
            None => IngestError::format(
                source,
                "no header row: the file holds only comments or blank lines",
            ),
            Some(d) => IngestError::Text {
                file: source.to_string(),
                line: d.no,
                column: None,
                found: format!(
                    "no header row (`{}` looks like data)",
                    super::read::short(&d.text)
                ),
                expected: format!("a header naming the columns {expected}"),
            },
        });
    }
    let split = |l: &Line| cells(&l.text, detect_delimiter(&l.text));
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
    let delim = detect_delimiter(&header.text);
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
        decimal_comma: delim != b',',
        by_names: named.is_some(),
        body: last_before.end.min(bytes.len()),
        body_after_line: last_before.no,
        first_data: data.map(|d| cells(&d.text, delim)),
        header,
        names,
        units,
        metadata,
    })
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
        let l = find(text.as_bytes(), "x.csv", &names(), "...").unwrap();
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
        let l = find(text.as_bytes(), "x.csv", &names(), "...").unwrap();
        assert!(!l.by_names);
        assert_eq!(l.header.no, 2);
        assert_eq!(l.units.unwrap().0.no, 3);
        assert_eq!(l.metadata.len(), 1);
    }

    #[test]
    fn what_is_refused() {
        let e = find(b"", "x.csv", &names(), "a, b")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.csv: empty file: expected a header row and data rows");
        let e = find(b"# c\n\n", "x.csv", &names(), "a, b")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no header row: the file holds only comments"),
            "{e}"
        );
        let e = find(b"1;2\n3;4\n", "x.csv", &names(), "a, b")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1: no header row (`1;2` looks like data)"),
            "{e}"
        );
        let e = find(
            b"Sample rate;2048\nStart;now\n1;2;3\n",
            "x.csv",
            &names(),
            "a, b",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("line 3: no header row above the data: lines 1-2 hold no row of 3 cells"),
            "{e}"
        );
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
