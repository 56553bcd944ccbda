//! A CSV file's columns as named signals ([`SignalFile`]): every column but the time column is
//! a signal named by its header, its samples time-stamped by the time column. This is how a
//! CSV file meets the channel map (`[channels.axle1] source = "AB1_Z"`, `unit`, `sign`) and
//! `bogieval inspect`; without a map, [`super::read`] reads bogieval's own columns as before.
//!
//! The text rules are [`super::read`]'s (header after blank and `#` lines, delimiter from the
//! header, decimal comma with `;`, cells in quotes); an empty cell is no sample (a sparse speed
//! column; in an acceleration column it makes a gap, NaN-filled and flagged). Times are the
//! time column's seconds from its first row, so the file has no absolute start. CSV has no
//! unit metadata: units come from the map, else the defaults.

use super::read::{
    cell_count_problem, clean, detect_delimiter, looks_like_data, parse_num, short,
    time_order_problem,
};
use crate::ingest::IngestError;
use crate::ingest::json::parse_number;
use crate::ingest::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo};

/// Rows gathered per signal before a piece is handed over.
const ROWS_PER_PIECE: usize = 4096;

/// An opened CSV file (see the module docs).
#[derive(Debug)]
pub struct CsvColumns<'a> {
    source: String,
    /// The text after the header row.
    body: &'a [u8],
    /// 1-based line number of the header.
    header_line: usize,
    delim: char,
    decimal_comma: bool,
    names: Vec<String>,
    time: usize,
    /// Column of each signal.
    columns: Vec<usize>,
    signals: Vec<SignalInfo>,
}

/// The next line of `b` from `at`: (line without its end, offset after it).
fn next_line(b: &[u8], at: usize) -> Option<(&[u8], usize)> {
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

fn text<'b>(source: &str, line: &'b [u8], lineno: usize) -> Result<&'b str, IngestError> {
    std::str::from_utf8(line).map_err(|e| IngestError::Text {
        file: source.to_string(),
        line: lineno,
        column: None,
        found: format!("bytes that are not UTF-8 text ({e})"),
        expected: "a text file (UTF-8 or ASCII)".into(),
    })
}

fn skip(l: &str) -> bool {
    l.trim().is_empty() || l.trim_start().starts_with('#')
}

impl<'a> CsvColumns<'a> {
    /// Open the CSV text `bytes` (named `source`); `time_column` names the time column
    /// (`channels.time_column`, matched without regard to case).
    pub fn open(bytes: &'a [u8], source: &str, time_column: &str) -> Result<Self, IngestError> {
        let mut at = 0;
        let mut lineno = 0;
        let header = loop {
            let Some((line, next)) = next_line(bytes, at) else {
                return Err(IngestError::format(
                    source,
                    if lineno == 0 {
                        "empty file: expected a header row and data rows"
                    } else {
                        "no header row: the file holds only comments or blank lines"
                    },
                ));
            };
            lineno += 1;
            at = next;
            let l = text(source, line, lineno)?;
            let l = if lineno == 1 {
                l.trim_start_matches('\u{feff}')
            } else {
                l
            };
            if !skip(l) {
                break l;
            }
        };
        let delim = detect_delimiter(header) as char;
        let decimal_comma = delim == ';';
        let names: Vec<String> = header.split(delim).map(|c| clean(c).to_string()).collect();
        if looks_like_data(&names, decimal_comma) {
            return Err(IngestError::Text {
                file: source.to_string(),
                line: lineno,
                column: None,
                found: format!("no header row (`{}` looks like data)", short(header)),
                expected: format!("a header naming the columns, `{time_column}` among them"),
            });
        }
        let time = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(time_column.trim()))
            .ok_or_else(|| IngestError::MissingChannel {
                file: source.to_string(),
                channel: "time".into(),
                source_name: format!("column `{time_column}`"),
                problem: format!(
                    "not found in the header on line {lineno}; present are columns {} (set `channels.time_column` to the time column's name)",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
        let columns: Vec<usize> = (0..names.len())
            .filter(|&i| i != time && !names[i].is_empty())
            .collect();
        let signals = columns
            .iter()
            .map(|&i| SignalInfo {
                name: names[i].clone(),
                properties: vec![("column".into(), (i + 1).to_string())],
                ..SignalInfo::default()
            })
            .collect();
        Ok(CsvColumns {
            source: source.to_string(),
            body: &bytes[at.min(bytes.len())..],
            header_line: lineno,
            delim,
            decimal_comma,
            names,
            time,
            columns,
            signals,
        })
    }

    fn err(&self, line: usize, col: Option<usize>, found: String, expected: &str) -> IngestError {
        IngestError::Text {
            file: self.source.clone(),
            line,
            column: col.map(|i| format!("{} (`{}`)", i + 1, self.names[i])),
            found,
            expected: expected.to_string(),
        }
    }

    fn number(&self, cell: &str, line: usize, col: usize) -> Result<f64, IngestError> {
        // The JSON reader's number parser first (correctly rounded, as the standard
        // library's, and faster); anything it does not take whole goes the usual way.
        if let Some((v, n)) = parse_number(cell.as_bytes())
            && n == cell.len()
        {
            return Ok(v);
        }
        parse_num(cell, self.decimal_comma).ok_or_else(|| {
            self.err(
                line,
                Some(col),
                format!("`{}` is not a number", short(cell)),
                if self.decimal_comma {
                    "a number (decimal point or decimal comma)"
                } else {
                    "a number"
                },
            )
        })
    }
}

impl SignalFile for CsvColumns<'_> {
    fn format_name(&self) -> String {
        format!(
            "CSV (`{}`-separated{})",
            self.delim.escape_default(),
            if self.decimal_comma {
                ", decimal comma accepted"
            } else {
                ""
            }
        )
    }

    fn start_ns(&self) -> Option<i128> {
        None
    }

    fn properties(&self) -> Vec<(String, String)> {
        vec![
            ("header line".into(), self.header_line.to_string()),
            ("time column".into(), self.names[self.time].clone()),
        ]
    }

    fn signals(&self) -> &[SignalInfo] {
        &self.signals
    }

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let cols: Vec<usize> = wanted.iter().map(|&w| self.columns[w]).collect();
        let mut t_buf: Vec<Vec<i128>> = vec![Vec::new(); wanted.len()];
        let mut v_buf: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
        let flush = |t_buf: &mut Vec<Vec<i128>>,
                     v_buf: &mut Vec<Vec<f64>>,
                     sink: &mut dyn PieceSink|
         -> Result<(), IngestError> {
            for (k, (t, v)) in t_buf.iter_mut().zip(v_buf.iter_mut()).enumerate() {
                if !t.is_empty() {
                    sink.piece(k, Piece::Stamped { t_ns: t, values: v })?;
                    t.clear();
                    v.clear();
                }
            }
            Ok(())
        };
        let mut lineno = self.header_line;
        let mut at = 0;
        let mut prev: Option<(f64, usize)> = None;
        let mut t_first: Option<f64> = None;
        let mut rows = 0usize;
        let mut cells: Vec<&str> = Vec::with_capacity(self.names.len());
        while let Some((line, next)) = next_line(self.body, at) {
            at = next;
            lineno += 1;
            let l = text(&self.source, line, lineno)?;
            if skip(l) {
                continue;
            }
            cells.clear();
            cells.extend(l.split(self.delim));
            if cells.len() != self.names.len() {
                let (found, expected) =
                    cell_count_problem(l, cells.len(), self.names.len(), self.delim);
                return Err(self.err(lineno, None, found, &expected));
            }
            let t = self.number(clean(cells[self.time]), lineno, self.time)?;
            if !t.is_finite() {
                return Err(self.err(
                    lineno,
                    Some(self.time),
                    format!("time `{t}`"),
                    "a finite time in s",
                ));
            }
            if let Some((pt, pl)) = prev
                && let Some(found) = time_order_problem(t, pt, pl)
            {
                return Err(self.err(
                    lineno,
                    Some(self.time),
                    found,
                    "times increasing from row to row",
                ));
            }
            prev = Some((t, lineno));
            let t0 = *t_first.get_or_insert(t);
            let t_ns = ((t - t0) * 1e9).round() as i128;
            for (k, &c) in cols.iter().enumerate() {
                let cell = clean(cells[c]);
                if cell.is_empty() {
                    continue;
                }
                let v = self.number(cell, lineno, c)?;
                t_buf[k].push(t_ns);
                v_buf[k].push(v);
            }
            rows += 1;
            if rows.is_multiple_of(ROWS_PER_PIECE) {
                flush(&mut t_buf, &mut v_buf, sink)?;
            }
        }
        flush(&mut t_buf, &mut v_buf, sink)?;
        Ok(ReadEnd::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Keep(Vec<(usize, Vec<i128>, Vec<f64>)>);

    impl PieceSink for Keep {
        fn piece(&mut self, s: usize, p: Piece<'_>) -> Result<(), IngestError> {
            match p {
                Piece::Stamped { t_ns, values } => {
                    self.0.push((s, t_ns.to_vec(), values.to_vec()));
                    Ok(())
                }
                Piece::Block { .. } => unreachable!("CSV gives time stamps"),
            }
        }
    }

    #[test]
    fn columns_are_signals_stamped_by_the_time_column() {
        let text = "# exported\r\nTime;AB1_Z;Speed\r\n10,0;0,5;\r\n10,5;-0,25;120,5\r\n";
        let f = CsvColumns::open(text.as_bytes(), "x.csv", "time").unwrap();
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["AB1_Z", "Speed"]);
        let mut k = Keep::default();
        f.read(&[1, 0], &mut k).unwrap();
        assert_eq!(k.0.len(), 2);
        assert_eq!(k.0[0], (0, vec![500_000_000], vec![120.5]));
        assert_eq!(k.0[1], (1, vec![0, 500_000_000], vec![0.5, -0.25]));
    }

    #[test]
    fn bad_rows_name_line_and_column() {
        let f = CsvColumns::open(b"t,a\n0,1\n1,x\n", "x.csv", "t").unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("`a`") && e.contains("`x`"),
            "{e}"
        );
        let f = CsvColumns::open(b"t,a\n1,1\n0,1\n", "x.csv", "t").unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("backwards"), "{e}");
        let e = CsvColumns::open(b"x,a\n1,1\n", "x.csv", "time_s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`time_s`") && e.contains("`x`, `a`"), "{e}");
        let e = CsvColumns::open(b"1,2\n", "x.csv", "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("looks like data"), "{e}");
    }
}
