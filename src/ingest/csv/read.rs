//! CSV reader: a line parser (no quoting beyond quotes around a whole cell), streaming.

use crate::channel::{CHANNELS, Channel, PerChannel};
use crate::config::ChannelsConfig;
use crate::ingest::IngestError;
use crate::ingest::grid::{
    AssembleError, ChannelGrid, GridError, MAX_GAP_S, MAX_RATE_HZ, assemble,
};
use crate::recording::{Recording, SpeedSample};
use std::io::{BufRead, BufReader, Read};

/// The columns found in the header, 0-based.
struct Columns {
    time: usize,
    accel: [usize; 4],
    speed: Option<usize>,
    names: Vec<String>,
}

/// A cell without surrounding spaces or quotes.
pub(crate) fn clean(cell: &str) -> &str {
    let c = cell.trim();
    c.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .unwrap_or(c)
        .trim()
}

fn column_name(cfg: &ChannelsConfig, c: Channel) -> &str {
    match c {
        Channel::Axle1 => &cfg.axle1_column,
        Channel::Axle2 => &cfg.axle2_column,
        Channel::Frame1 => &cfg.frame1_column,
        Channel::Frame2 => &cfg.frame2_column,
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

/// Read a CSV recording. `source` names the file in messages.
pub fn read(
    reader: impl Read,
    source: &str,
    cfg: &ChannelsConfig,
) -> Result<Recording, IngestError> {
    let mut r = BufReader::with_capacity(1 << 16, reader);
    let mut line = String::new();
    let mut lineno = 0usize;
    let file = source.to_string();
    let text_err =
        |line: usize, column: Option<String>, found: String, expected: String| IngestError::Text {
            file: file.clone(),
            line,
            column,
            found,
            expected,
        };
    // Header: first line that is neither blank nor a comment.
    let header = loop {
        line.clear();
        let n = r
            .read_line(&mut line)
            .map_err(|e| IngestError::io(source, e))?;
        if n == 0 {
            return Err(if lineno == 0 {
                IngestError::format(source, "empty file: expected a header row and data rows")
            } else {
                IngestError::format(
                    source,
                    "no header row: the file holds only comments or blank lines",
                )
            });
        }
        lineno += 1;
        let l = if lineno == 1 {
            line.trim_start_matches('\u{feff}')
        } else {
            &line
        };
        let l = l.trim_end_matches(['\n', '\r']);
        if l.trim().is_empty() || l.trim_start().starts_with('#') {
            continue;
        }
        break l.to_string();
    };
    let delim = detect_delimiter(&header) as char;
    let decimal_comma = delim == ';';
    let names: Vec<String> = header.split(delim).map(|c| clean(c).to_string()).collect();
    let find = |want: &str| {
        names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(want.trim()))
    };
    let expected_cols = {
        let mut v = vec![cfg.time_column.clone()];
        v.extend(CHANNELS.map(|c| column_name(cfg, c).to_string()));
        v
    };
    if looks_like_data(&names, decimal_comma) {
        return Err(text_err(
            lineno,
            None,
            format!("no header row (`{}` looks like data)", short(&header)),
            format!("a header naming the columns {}", expected_cols.join(", ")),
        ));
    }
    let present = names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let missing = |what: &str, name: &str| IngestError::MissingChannel {
        file: file.clone(),
        channel: what.to_string(),
        source_name: format!("column `{name}`"),
        problem: format!("not found in the header on line {lineno}; present are columns {present}"),
    };
    let time = find(&cfg.time_column).ok_or_else(|| missing("time", &cfg.time_column))?;
    let mut accel = [0usize; 4];
    for c in CHANNELS {
        let name = column_name(cfg, c);
        accel[c.index()] = find(name).ok_or_else(|| missing(c.name(), name))?;
    }
    let cols = Columns {
        time,
        accel,
        speed: find(&cfg.speed_column),
        names,
    };
    let scale = cfg.accel_unit.to_mps2();
    let col_label = |i: usize| format!("{} (`{}`)", i + 1, cols.names[i]);

    let mut grids: PerChannel<ChannelGrid> = PerChannel::from_fn(|_| ChannelGrid::new());
    let mut speed: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, usize)> = None;
    let mut first_t: Option<f64> = None;
    let mut rows = 0usize;
    let mut owned = String::new();
    loop {
        owned.clear();
        let n = r
            .read_line(&mut owned)
            .map_err(|e| IngestError::io(source, e))?;
        if n == 0 {
            break;
        }
        lineno += 1;
        let l = owned.trim_end_matches(['\n', '\r']);
        if l.trim().is_empty() || l.trim_start().starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = l.split(delim).collect();
        if cells.len() != cols.names.len() {
            let (found, expected) = cell_count_problem(l, cells.len(), cols.names.len(), delim);
            return Err(text_err(lineno, None, found, expected));
        }
        let num = |i: usize| -> Result<f64, IngestError> {
            let cell = clean(cells[i]);
            parse_num(cell, decimal_comma).ok_or_else(|| {
                text_err(
                    lineno,
                    Some(col_label(i)),
                    format!("`{}` is not a number", short(cell)),
                    if decimal_comma {
                        "a number (decimal point or decimal comma)".to_string()
                    } else {
                        "a number".to_string()
                    },
                )
            })
        };
        let t = num(cols.time)?;
        if !t.is_finite() {
            return Err(text_err(
                lineno,
                Some(col_label(cols.time)),
                format!("time `{t}`"),
                "a finite time in s".into(),
            ));
        }
        if let Some((pt, pl)) = prev
            && let Some(found) = time_order_problem(t, pt, pl)
        {
            return Err(text_err(
                lineno,
                Some(col_label(cols.time)),
                found,
                "times increasing from row to row".into(),
            ));
        }
        prev = Some((t, lineno));
        let t0 = *first_t.get_or_insert(t);
        let t_ns = ((t - t0) * 1e9).round() as i128;
        for c in CHANNELS {
            let i = cols.accel[c.index()];
            let v = num(i)?;
            grids
                .get_mut(c)
                .push_point(t_ns, (v * scale) as f32)
                .map_err(|e| match e {
                    GridError::OffGrid {
                        offset, rate_hz, ..
                    } => text_err(
                        lineno,
                        Some(col_label(cols.time)),
                        format!("time {t} s lies {offset:.3} samples off the {rate_hz} Hz grid"),
                        "uniformly spaced times (gaps of whole samples are flagged)".into(),
                    ),
                    GridError::GapTooLong { gap_s, .. } => text_err(
                        lineno,
                        Some(col_label(cols.time)),
                        format!("a gap of {gap_s:.3} s before time {t} s"),
                        format!(
                            "gaps shorter than {MAX_GAP_S:.0} s in one recording; split the file"
                        ),
                    ),
                    GridError::BadRate { found_hz, .. } => text_err(
                        lineno,
                        Some(col_label(cols.time)),
                        format!("times spaced for a sample rate of {found_hz} Hz"),
                        format!("a sample rate up to {MAX_RATE_HZ} Hz"),
                    ),
                    other => text_err(
                        lineno,
                        Some(col_label(cols.time)),
                        format!("{other:?}"),
                        "a uniform time base".into(),
                    ),
                })?;
        }
        if let Some(si) = cols.speed {
            let cell = clean(cells[si]);
            if !cell.is_empty() {
                let v = num(si)?;
                if !v.is_finite() {
                    return Err(text_err(
                        lineno,
                        Some(col_label(si)),
                        format!("speed `{}`", short(cell)),
                        "a finite speed (leave the cell empty where the GPS had no update)".into(),
                    ));
                }
                speed.push((t - t0, v));
            }
        }
        rows += 1;
    }
    if rows < 2 {
        return Err(IngestError::TooFewSamples {
            file,
            channel: "all".into(),
            found: rows,
        });
    }
    let asm = assemble(grids).map_err(|e| match e {
        AssembleError::Grid(c, GridError::TooFewSamples { found }) => IngestError::TooFewSamples {
            file: file.clone(),
            channel: c.name().to_string(),
            found,
        },
        AssembleError::Grid(c, GridError::BadRate { found_hz, .. }) => IngestError::BadRate {
            file: file.clone(),
            channel: c.name().to_string(),
            t_s: 0.0,
            found_hz,
            max_hz: MAX_RATE_HZ,
        },
        AssembleError::Grid(
            c,
            GridError::OffGrid {
                t_ns,
                offset,
                rate_hz,
            },
        ) => IngestError::OffGrid {
            file: file.clone(),
            channel: c.name().to_string(),
            t_s: t_ns as f64 / 1e9,
            offset,
            rate_hz,
        },
        other => IngestError::format(
            source,
            format!("cannot put the channels on one grid: {other:?}"),
        ),
    })?;
    let offset_s = asm.t0_ns as f64 / 1e9;
    Ok(Recording {
        source: source.to_string(),
        sample_rate_hz: asm.rate_hz,
        t0_abs_ns: 0,
        accel: asm.accel,
        speed: speed
            .into_iter()
            .map(|(t, v)| SpeedSample {
                t_s: t - offset_s,
                speed_kmh: v,
            })
            .collect(),
        flags: asm.flags,
        warnings: asm
            .warnings
            .into_iter()
            .map(|w| format!("{source}: {w}"))
            .collect(),
        damage: None,
    })
}

/// Whether a header row's cells are all numbers or empty (then it is data, not a header).
pub(crate) fn looks_like_data(names: &[String], decimal_comma: bool) -> bool {
    names
        .iter()
        .all(|n| n.is_empty() || parse_num(n, decimal_comma).is_some())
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

/// A time `t` (s) at or before the previous row's `pt` (on line `pl`): what is wrong.
pub(crate) fn time_order_problem(t: f64, pt: f64, pl: usize) -> Option<String> {
    if t > pt {
        return None;
    }
    let what = if t == pt {
        "duplicated time"
    } else {
        "time goes backwards"
    };
    Some(format!("{what}: {t} s after {pt} s on line {pl}"))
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

pub(crate) fn short(s: &str) -> String {
    if s.len() > 40 {
        format!("{}...", crate::ingest::prefix(s, 40))
    } else {
        s.to_string()
    }
}
