//! A CSV file's columns as named signals ([`SignalFile`]): every column but the time column is
//! a signal named by its header cell. This is the one CSV reader: with or without a
//! `[channels]` table, a CSV file goes through [`crate::assemble`] like every other
//! format of named signals (`source`, `unit` and `sign` from the map; without a table the
//! `*_column` keys and the default names).
//!
//! What a file may hold (see `csv/layout.rs` for how the parts are found): metadata lines
//! before the header, a units row under it (each column's unit, unless the map gives one; a
//! header cell `AB1_Z [g]` gives one too), then data rows. The time is a column of seconds
//! (`channels.time_column`, else a column named `time`, `t`, `Zeit`, `timestamp`, ... or whose
//! first cell is a timestamp; in s unless its unit says `ms`, `us`, `min`, `h`), a column of
//! timestamps (`csv/time.rs`; the file then has an absolute start), or no column at all, the
//! rows then `1 / rate` apart with the rate from `channels.rate_hz` (`--rate`) or a `Sample
//! rate` metadata line. Rows are put on the grid of the rate their times give (snapped to a
//! whole number of Hz within 1e-4, else refined as the rows come), each row within 0.2 samples
//! of its sample; whole samples skipped are a gap (NaN-filled and flagged downstream), and
//! the data goes on as uniform blocks. An empty cell is no sample: in a speed column (the
//! mapped one, or any in a speed unit), no GPS update on that row; in an acceleration column,
//! a NaN (flagged). A row of empty cells in a file without a time column keeps its place.
//!
//! One pass, flat memory: the text is cut into batches of whole lines (about 1 MB) that are
//! parsed in parallel (rayon) while the previous batch goes on to the assembler, their buffers
//! used again, the mapped file's pages given back behind the read; only the wanted columns are
//! parsed. Every error names the line (and column), as the first bad line in the file.

use super::layout::{self, Layout, names_any, rate_from};
use super::read::{
    cell_count_problem, clean_bytes, delimiter_name, is_coordinate, parse_km_plus_m,
    parse_num_bytes, short, split_cells,
};
use super::time::{Clock, RATE_PROBE_ROWS, estimate_rate, parse_timestamp};
use crate::IngestError;
use crate::assemble::map::{self, names_tried, table, trim_rate};
use crate::clock::format_utc_ns;
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo, SourceDamage};
use bogieval_core::channel::CHANNELS;
use bogieval_core::config::{ChannelsConfig, Quantity};
use bogieval_core::units;

/// Bytes of text per batch (cut at a line end).
const BATCH_BYTES: usize = 1 << 20;

/// Header cells that name a time column when `channels.time_column` is not in the header
/// (compared without case, a bracketed unit after them ignored).
const TIME_NAMES: &[&str] = &[
    "time",
    "t",
    "zeit",
    "timestamp",
    "time stamp",
    "datetime",
    "date/time",
    "date time",
    "time_s",
    "zeit_s",
    "abs time",
    "absolute time",
    "relative time",
    "time_abs",
    "time_rel",
    "date",
];

/// How the rows are timed.
#[derive(Debug, Clone, PartialEq)]
enum Timing {
    /// A column of times in a unit (`to_s`: value x to_s = s).
    Seconds { col: usize, to_s: f64 },
    /// A column of timestamps.
    Stamps { col: usize },
    /// No time column: rows `1 / rate_hz` apart.
    Rows { rate_hz: f64 },
    /// A column of time steps (`channels.time_step_column`, `to_s`: value x to_s = s), each
    /// row's time the sum of the steps up to it.
    Steps { col: usize, to_s: f64 },
    /// Rows by distance (`channels.distance_column`, m or km+m; `km`: a column of whole km
    /// beside it): each row's time from the distance and the speed (`csv/distance.rs`).
    Distance { col: usize, km: Option<usize> },
}

/// An opened CSV file (see the module docs).
pub struct CsvColumns<'a> {
    source: String,
    bytes: &'a [u8],
    layout: Layout,
    timing: Timing,
    /// Column of each signal.
    columns: Vec<usize>,
    signals: Vec<SignalInfo>,
    /// The column the map reads the speed from, if any (its cells must be finite).
    speed_col: Option<usize>,
    /// Columns read as sparse samples (an empty cell is no sample): the speed column, and
    /// any column whose unit is a speed unit.
    sparse: Vec<bool>,
    /// Columns of `km+m` chainages (`130+0663.25`), read as metres.
    chainage: Vec<bool>,
    /// No time column, time step column or rate: opened to describe, the rows 1 s apart.
    untimed: bool,
    /// The band's shortest wavelength, m (`filter.wavelength_min_m`), for the spacing check of
    /// a recording sampled by distance; set by a read under a whole config.
    pub(crate) min_wavelength_m: Option<f64>,
    properties: Vec<(String, String)>,
    start_ns: Option<i128>,
    warnings: Vec<String>,
    /// Whether a read's warnings carry the metadata lines (a read for a report; `inspect`
    /// shows them as the file's properties instead).
    pub(crate) note_metadata: bool,
    /// Called with a byte offset once the text before it is read for good (a memory-mapped
    /// file gives those pages back: 1 MB of CSV text is only about 25 000 rows).
    release: Option<&'a (dyn Fn(usize) + Sync)>,
}

impl std::fmt::Debug for CsvColumns<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvColumns")
            .field("source", &self.source)
            .field("layout", &self.layout)
            .field("timing", &self.timing)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

/// A header cell's unit in brackets at its end (`AB1_Z [g]`, `Time (s)`), if it is one.
fn header_unit(cell: &str) -> Option<&str> {
    let c = cell.trim_end();
    let open = match c.chars().last()? {
        ']' => '[',
        ')' => '(',
        _ => return None,
    };
    let i = c.rfind(open)?;
    let inner = &c[i + 1..c.len() - 1];
    (i > 0 && units::is_known_unit(inner)).then_some(inner.trim())
}

fn is_time_name(cell: &str) -> bool {
    let base = match header_unit(cell) {
        Some(_) => cell[..cell.rfind(['[', '(']).unwrap_or(cell.len())].trim(),
        None => cell.trim(),
    };
    let b = base.to_lowercase();
    TIME_NAMES.contains(&b.as_str()) || b.starts_with("time ")
}

fn label(names: &[String], i: usize) -> String {
    format!("{} (`{}`)", i + 1, names[i])
}

impl<'a> CsvColumns<'a> {
    /// Open the CSV text `bytes` (named `source`), finding its parts by the names `cfg`'s
    /// channel map looks for (see the module docs).
    pub fn open(bytes: &'a [u8], source: &str, cfg: &ChannelsConfig) -> Result<Self, IngestError> {
        Self::open_with(bytes, source, cfg, false)
    }

    /// [`CsvColumns::open`] for a description (`inspect`): what a read would refuse for want
    /// of a map or a rate is taken as it is instead. Lines above the data of which none is
    /// shaped like it are metadata over a headerless table; a file with no time column, no
    /// time step column and no rate is read row by row ([`CsvColumns::untimed`]), its rows
    /// numbered as if 1 s apart.
    pub fn open_to_describe(
        bytes: &'a [u8],
        source: &str,
        cfg: &ChannelsConfig,
    ) -> Result<Self, IngestError> {
        Self::open_with(bytes, source, cfg, true)
    }

    /// Whether the rows have no time (opened by [`CsvColumns::open_to_describe`] with no time
    /// column, time step column or rate).
    pub fn untimed(&self) -> bool {
        self.untimed
    }

    fn open_with(
        bytes: &'a [u8],
        source: &str,
        cfg: &ChannelsConfig,
        describe: bool,
    ) -> Result<Self, IngestError> {
        let accel_names = CHANNELS.map(|c| names_tried(cfg, Quantity::Accel(c)));
        let mut expected = vec![cfg.time_column.clone()];
        for c in CHANNELS {
            let q = Quantity::Accel(c);
            expected.push(
                cfg.map(q)
                    .map_or(cfg.column(q), |m| m.source.trim())
                    .to_string(),
            );
        }
        let l = layout::find(bytes, source, &accel_names, &expected.join(", "), describe)?;
        let mut untimed = false;
        let names = &l.names;
        let unit_row = l.units.as_ref().map(|(_, u)| u);
        let unit_of = |i: usize| -> Option<(String, usize)> {
            if let Some(u) = unit_row.and_then(|u| u.get(i)).filter(|u| !u.is_empty()) {
                return Some((u.clone(), l.units.as_ref().expect("a units row").0.no));
            }
            header_unit(&names[i]).map(|u| (u.to_string(), l.header.no))
        };
        let mut warnings = Vec::new();
        let mut properties = vec![(
            "header".to_string(),
            if l.headerless {
                format!(
                    "none: line {} is data, so the {} columns are named by position, `1` to `{}`",
                    l.header.no,
                    names.len(),
                    names.len()
                )
            } else if l.by_names {
                format!("line {}, found by the map's column names", l.header.no)
            } else {
                format!(
                    "line {}, the row above the data (the map's column names are not all in the file)",
                    l.header.no
                )
            },
        )];
        let meta_rate = l
            .metadata
            .iter()
            .find_map(|(k, v)| rate_from(k, v).map(|r| (r, k.clone(), v.clone())));
        let time_col = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(cfg.time_column.trim()))
            .or_else(|| names.iter().position(|n| is_time_name(n)))
            .or_else(|| {
                let first = l.first_data.as_ref()?;
                (0..names.len()).find(|&i| {
                    first
                        .get(i)
                        .is_some_and(|c| parse_timestamp(c.as_bytes()).is_some())
                })
            });
        // A column a `[channels]` key names: by its header cell, with or without its unit.
        let keyed =
            |key: &str, what: &str, want: Option<&str>| -> Result<Option<usize>, IngestError> {
                let Some(want) = want.map(str::trim) else {
                    return Ok(None);
                };
                // Without a bracketed unit at the end, known or not (`Location [km+m]`).
                let base = |n: &str| -> String {
                    let t = n.trim_end();
                    match (t.ends_with([']', ')']), t.rfind(['[', '('])) {
                        (true, Some(i)) if i > 0 => t[..i].trim().to_string(),
                        _ => t.to_string(),
                    }
                };
                match names.iter().position(|n| {
                    n.eq_ignore_ascii_case(want) || base(n).eq_ignore_ascii_case(want)
                }) {
                    Some(i) => Ok(Some(i)),
                    None => Err(IngestError::MissingChannel {
                        file: source.to_string(),
                        channel: what.into(),
                        source_name: format!("column `{want}`, from channels.{key}"),
                        problem: format!(
                            "not found {}; present are columns {}",
                            header_where(&l),
                            present(names)
                        ),
                    }),
                }
            };
        let step_col = keyed(
            "time_step_column",
            "time step",
            cfg.time_step_column.as_deref(),
        )?;
        let dist_col = keyed(
            "distance_column",
            "distance",
            cfg.distance_column.as_deref(),
        )?;
        let km_col = keyed(
            "distance_km_column",
            "distance (km)",
            cfg.distance_km_column.as_deref(),
        )?;
        let timing = match (step_col, time_col) {
            _ if dist_col.is_some() => {
                let col = dist_col.expect("matched");
                properties.push((
                    "distance column".into(),
                    format!(
                        "`{}`{}: sampled by distance, the time from the distance and each row's speed",
                        names[col],
                        km_col.map_or(String::new(), |k| format!(
                            " (m within the km of `{}`)",
                            names[k]
                        ))
                    ),
                ));
                Timing::Distance { col, km: km_col }
            }
            (Some(col), _) => {
                let (to_s, unit) = match cfg.time_step_unit.as_deref().map(str::trim) {
                    Some("ms") => (1e-3, "ms, from channels.time_step_unit"),
                    Some(_) => (1.0, "s, from channels.time_step_unit"),
                    None => match unit_of(col) {
                        None => (1.0, "s"),
                        Some((u, line)) => match units::parse_time_unit(&u) {
                            Some(t) => (t.to_s, t.name),
                            None => {
                                return Err(IngestError::Text {
                                    file: source.to_string(),
                                    line,
                                    column: Some(label(names, col)),
                                    found: format!("unit `{}` for the time step column", short(&u)),
                                    expected: format!(
                                        "a time unit: {}, or `channels.time_step_unit`",
                                        units::TIME_SPELLINGS
                                    ),
                                });
                            }
                        },
                    },
                };
                if let Some(r) = cfg.rate_hz {
                    warnings.push(format!(
                        "channels.rate_hz (--rate) = {} Hz is not used: the file's time steps, column `{}`, give the times",
                        trim_rate(r),
                        names[col]
                    ));
                }
                properties.push((
                    "time step column".into(),
                    format!(
                        "`{}`, each row's step in {unit}, accumulated into the time",
                        names[col]
                    ),
                ));
                Timing::Steps { col, to_s }
            }
            (None, Some(col)) => {
                let stamps = l
                    .first_data
                    .as_ref()
                    .and_then(|d| d.get(col))
                    .is_some_and(|c| parse_timestamp(c.as_bytes()).is_some());
                if let Some(r) = cfg.rate_hz {
                    warnings.push(format!(
                        "channels.rate_hz (--rate) = {} Hz is not used: the file has a time column, `{}`, which gives the rate",
                        trim_rate(r),
                        names[col]
                    ));
                }
                if stamps {
                    properties.push((
                        "time column".into(),
                        format!("`{}`, timestamps (UTC where they give no zone)", names[col]),
                    ));
                    Timing::Stamps { col }
                } else {
                    let (to_s, unit) = match unit_of(col) {
                        None => (1.0, "s".to_string()),
                        Some((u, line)) => match units::parse_time_unit(&u) {
                            Some(t) => (t.to_s, t.name.to_string()),
                            None => {
                                return Err(IngestError::Text {
                                    file: source.to_string(),
                                    line,
                                    column: Some(label(names, col)),
                                    found: format!("unit `{}` for the time column", short(&u)),
                                    expected: format!("a time unit: {}", units::TIME_SPELLINGS),
                                });
                            }
                        },
                    };
                    properties.push((
                        "time column".into(),
                        format!("`{}`, {unit} from the first row's", names[col]),
                    ));
                    Timing::Seconds { col, to_s }
                }
            }
            (None, None) => {
                let rate = match (cfg.rate_hz, &meta_rate) {
                    (Some(r), Some((m, k, v))) => {
                        if (r - m).abs() > 1e-9 * r {
                            warnings.push(format!(
                                "channels.rate_hz (--rate) = {} Hz overrides the file's `{k}` = `{v}`",
                                trim_rate(r)
                            ));
                        }
                        properties.push((
                            "sample rate".into(),
                            format!("{} Hz, from channels.rate_hz (--rate)", trim_rate(r)),
                        ));
                        r
                    }
                    (Some(r), None) => {
                        properties.push((
                            "sample rate".into(),
                            format!("{} Hz, from channels.rate_hz (--rate)", trim_rate(r)),
                        ));
                        r
                    }
                    (None, Some((m, k, v))) => {
                        properties.push((
                            "sample rate".into(),
                            format!("{} Hz, from the metadata `{k}` = `{v}`", trim_rate(*m)),
                        ));
                        *m
                    }
                    (None, None) if describe => {
                        untimed = true;
                        1.0
                    }
                    (None, None) => {
                        return Err(IngestError::MissingChannel {
                            file: source.to_string(),
                            channel: "time".into(),
                            source_name: format!("column `{}`", cfg.time_column),
                            problem: format!(
                                "not found {}; present are columns {}; set `channels.time_column` to the time column's name, or for a file without one give its sample rate (`--rate HZ`, `channels.rate_hz`, or a `Sample rate` line before the header)",
                                header_where(&l),
                                present(names)
                            ),
                        });
                    }
                };
                if !(rate.is_finite() && rate > 0.0 && rate <= crate::MAX_RATE_HZ) {
                    return Err(IngestError::format(
                        source,
                        format!(
                            "sample rate {rate} Hz, expected a rate > 0 and <= {} Hz",
                            crate::MAX_RATE_HZ
                        ),
                    ));
                }
                Timing::Rows { rate_hz: rate }
            }
        };
        if let Some((u, _)) = &l.units {
            properties.push(("units row".into(), u.no.to_string()));
        }
        let tcol = match timing {
            Timing::Seconds { col, .. }
            | Timing::Stamps { col }
            | Timing::Steps { col, .. }
            | Timing::Distance { col, .. } => Some(col),
            Timing::Rows { .. } => None,
        };
        let km_excluded = match timing {
            Timing::Distance { km, .. } => km,
            _ => None,
        };
        let first_cell = |i: usize| l.first_data.as_ref().and_then(|d| d.get(i));
        let coordinate: Vec<usize> = (0..names.len())
            .filter(|&i| first_cell(i).is_some_and(|c| is_coordinate(c)))
            .collect();
        for &i in &coordinate {
            properties.push((
                format!("column {} (`{}`)", i + 1, names[i]),
                format!(
                    "coordinates (first row `{}`), kept as metadata, not read as a signal",
                    short(first_cell(i).map_or("", |c| c.as_str()))
                ),
            ));
        }
        let chainage: Vec<bool> = (0..names.len())
            .map(|i| {
                first_cell(i).is_some_and(|c| {
                    parse_num_bytes(c.as_bytes(), false).is_none()
                        && parse_km_plus_m(c.as_bytes()).is_some()
                })
            })
            .collect();
        let columns: Vec<usize> = (0..names.len())
            .filter(|&i| {
                Some(i) != tcol
                    && Some(i) != km_excluded
                    && !names[i].is_empty()
                    && !coordinate.contains(&i)
            })
            .collect();
        let rate = match timing {
            Timing::Rows { rate_hz } if !untimed => Some(rate_hz),
            _ => None,
        };
        let signals: Vec<SignalInfo> = columns
            .iter()
            .map(|&i| SignalInfo {
                name: names[i].clone(),
                unit: unit_of(i)
                    .map(|(u, _)| u)
                    .or_else(|| chainage[i].then(|| "m".to_string())),
                rate_hz: rate,
                properties: if chainage[i] {
                    vec![
                        ("column".into(), (i + 1).to_string()),
                        ("notation".into(), "km+m chainage, read as m".into()),
                    ]
                } else {
                    vec![("column".into(), (i + 1).to_string())]
                },
                ..SignalInfo::default()
            })
            .collect();
        let speed_col = map::lookup(&signals, cfg, Quantity::Speed, source)
            .ok()
            .flatten()
            .map(|s| columns[s]);
        if matches!(timing, Timing::Distance { .. }) && speed_col.is_none() {
            return Err(IngestError::MissingChannel {
                file: source.to_string(),
                channel: "speed".into(),
                source_name: format!(
                    "the speed column (`{}`, or `[channels.speed] source`)",
                    cfg.speed_column
                ),
                problem: format!(
                    "not found {}; a recording sampled by distance (channels.distance_column) takes its time from each row's speed; present are columns {}",
                    header_where(&l),
                    present(names)
                ),
            });
        }
        let sparse = (0..names.len())
            .map(|i| {
                Some(i) == speed_col
                    || unit_of(i).is_some_and(|(u, _)| units::parse_speed_unit(&u).is_some())
            })
            .collect();
        let start_ns = match timing {
            Timing::Stamps { col } => l
                .first_data
                .as_ref()
                .and_then(|d| d.get(col))
                .and_then(|c| parse_timestamp(c.as_bytes()))
                .map(i128::from),
            _ => None,
        };
        let mut props = properties;
        props.extend(l.metadata.iter().cloned());
        Ok(CsvColumns {
            source: source.to_string(),
            bytes,
            layout: l,
            timing,
            columns,
            signals,
            speed_col,
            sparse,
            chainage,
            untimed,
            min_wavelength_m: None,
            properties: props,
            start_ns,
            warnings,
            note_metadata: false,
            release: None,
        })
    }

    /// Call `release` with a byte offset of the file as a read gets past it (see the field).
    pub fn releasing(mut self, release: &'a (dyn Fn(usize) + Sync)) -> Self {
        self.release = Some(release);
        self
    }

    /// The metadata lines before the header, (key, value) as written.
    pub fn metadata(&self) -> &[(String, String)] {
        &self.layout.metadata
    }

    /// The metadata as one note for the report's input table.
    fn metadata_note(&self) -> String {
        let items: Vec<String> = self
            .layout
            .metadata
            .iter()
            .map(|(k, v)| {
                if v.is_empty() {
                    format!("`{k}`")
                } else {
                    format!("`{k}` = `{v}`")
                }
            })
            .collect();
        format!(
            "metadata before the header (line {}): {}",
            self.layout.header.no,
            items.join("; ")
        )
    }

    /// Check what a read under `cfg` needs that [`CsvColumns::open`] leaves to the map, in the
    /// CSV's own words (with the line): every acceleration column named in the header, and the
    /// unit of each mapped column one bogieval knows for its quantity (unless the map's `unit`
    /// says it).
    pub fn check(&self, cfg: &ChannelsConfig) -> Result<(), IngestError> {
        let names = &self.layout.names;
        for q in Quantity::ALL {
            // A channel not recorded, by the map's word or left out of a custom map: the
            // channel map's resolution says so (`assemble::map::resolve`).
            if let Quantity::Accel(c) = q
                && (cfg.is_not_recorded(c) || (cfg.is_custom_map() && cfg.map(q).is_none()))
            {
                continue;
            }
            let found = map::lookup(&self.signals, cfg, q, &self.source);
            let tried = names_tried(cfg, q);
            if let Quantity::Accel(_) = q
                && found.is_err()
                && !names.iter().any(|n| names_any(n, &tried))
            {
                let want = cfg.map(q).map_or(cfg.column(q), |m| m.source.trim());
                let from = if cfg.map(q).is_some() {
                    format!(", from {}", table(q))
                } else {
                    String::new()
                };
                let near = map::nearest(&self.signals, want, 3);
                let near = if near.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; nearest: {}",
                        near.iter()
                            .map(|&i| format!("`{}`", self.signals[i].name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                return Err(IngestError::MissingChannel {
                    file: self.source.clone(),
                    channel: q.name().to_string(),
                    source_name: format!("column `{want}`{from}"),
                    problem: format!(
                        "not found {}; present are columns {}{near}",
                        header_where(&self.layout),
                        present(names)
                    ),
                });
            }
            let Ok(Some(s)) = found else { continue };
            let info = &self.signals[s];
            let Some(u) = info.unit.as_deref() else {
                continue;
            };
            if cfg.map(q).is_some_and(|m| m.unit.is_some()) {
                continue;
            }
            let (ok, kind, spellings) = match q {
                Quantity::Speed => (
                    units::parse_speed_unit(u).is_some(),
                    "a speed unit",
                    units::SPEED_SPELLINGS,
                ),
                Quantity::Accel(_) => (
                    units::parse_accel_unit(u).is_some(),
                    "an acceleration unit",
                    units::ACCEL_SPELLINGS,
                ),
            };
            if !ok {
                let col = self.columns[s];
                let line = match &self.layout.units {
                    Some((l, cells)) if cells.get(col).is_some_and(|c| !c.is_empty()) => l.no,
                    _ => self.layout.header.no,
                };
                return Err(IngestError::Text {
                    file: self.source.clone(),
                    line,
                    column: Some(label(names, col)),
                    found: format!(
                        "unit `{}` (the column is read as `{}`), which bogieval does not know",
                        short(u),
                        q.name()
                    ),
                    expected: format!(
                        "{kind}: {spellings}; if the values are in one of these, say which with `unit = \"...\"` in {}",
                        table(q)
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Where the column names come from, for messages.
fn header_where(l: &Layout) -> String {
    if l.headerless {
        format!(
            "among the columns of a file without a header (line {} is data; columns are named by position, `1`, `2`, ...)",
            l.header.no
        )
    } else {
        format!("in the header on line {}", l.header.no)
    }
}

fn present(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A problem on a line of a batch, before the batch's first line number is known.
#[derive(Debug)]
struct LineError {
    /// 0-based line in the batch.
    rel: usize,
    column: Option<usize>,
    found: String,
    expected: String,
    /// The bad line is the file's last, has no line end and fails at its end (too few cells,
    /// or its last cell is not a number): a file cut short in the middle of a row, whose
    /// length in bytes this is.
    cut: Option<usize>,
}

/// One batch of lines, parsed.
#[derive(Debug, Default)]
struct Parsed {
    /// Lines in the batch.
    lines: usize,
    /// 0-based line in the batch of each row.
    row_line: Vec<u32>,
    /// Each row's time, ns (empty for [`Timing::Rows`]; for [`Timing::Steps`] filled from
    /// `dt` once the batches before are summed).
    t: Vec<i64>,
    /// Each row's time step, s ([`Timing::Steps`] only).
    dt: Vec<f64>,
    /// Per wanted column, per row (NaN for an empty cell).
    v: Vec<Vec<f64>>,
    /// The first bad line; the rows before it are in the batch.
    err: Option<LineError>,
}

/// `p` ended at its first bad line: the rows before it kept, the error set.
fn stop(mut p: Parsed, e: LineError) -> Parsed {
    let n = p.row_line.len();
    p.t.truncate(n);
    p.dt.truncate(n);
    for v in &mut p.v {
        v.truncate(n);
    }
    p.err = Some(e);
    p
}

/// A cell's bytes quoted in a message.
fn quote(cell: &[u8]) -> String {
    short(&String::from_utf8_lossy(cell))
}

/// The next `n` batches of whole lines of `body` from byte `at`, each about [`BATCH_BYTES`],
/// and the offset after them. Cut as the read goes, not ahead: looking at the whole file's
/// batch ends first would map all of its pages at once (a whole large folio per touch).
fn batches(body: &[u8], mut at: usize, n: usize) -> (Vec<&[u8]>, usize) {
    let mut out = Vec::with_capacity(n);
    while at < body.len() && out.len() < n {
        let mut end = (at + BATCH_BYTES).min(body.len());
        if end < body.len() {
            end = memchr::memchr(b'\n', &body[end..]).map_or(body.len(), |k| end + k + 1);
        }
        out.push(&body[at..end]);
        at = end;
    }
    (out, at)
}

impl CsvColumns<'_> {
    /// The file's name and its column names, for `csv/distance.rs`.
    pub(super) fn parts(&self) -> (&str, &[String]) {
        (&self.source, &self.layout.names)
    }

    pub(super) fn column_of(&self, w: usize) -> usize {
        self.columns[w]
    }

    pub(super) fn is_sparse(&self, col: usize) -> bool {
        self.sparse[col]
    }

    pub(super) fn speed_column(&self) -> Option<usize> {
        self.speed_col
    }

    pub(super) fn base_warnings(&self) -> Vec<String> {
        let mut w = self.warnings.clone();
        if self.note_metadata && !self.layout.metadata.is_empty() {
            w.push(self.metadata_note());
        }
        w
    }

    /// Parse the whole body for the columns `cols` (one batch), the error as the read's.
    pub(super) fn parse_all(
        &self,
        cols: &[usize],
    ) -> Result<(Vec<usize>, Vec<Vec<f64>>), IngestError> {
        let body = &self.bytes[self.layout.body..];
        let mut p = self.parse(body, cols, Parsed::default());
        if let Some(e) = p.err.take() {
            let line = self.layout.body_after_line + e.rel + 1;
            return Err(IngestError::Text {
                file: self.source.clone(),
                line,
                column: e.column.map(|i| label(&self.layout.names, i)),
                found: e.found,
                expected: e.expected,
            });
        }
        let lines = p
            .row_line
            .iter()
            .map(|&r| self.layout.body_after_line + r as usize + 1)
            .collect();
        Ok((lines, p.v))
    }

    fn decimal_comma(&self) -> bool {
        self.layout.decimal_comma
    }

    /// Parse one batch: the cells of the wanted columns `cols` of every data row, into `p`
    /// (a spent batch whose buffers are used again: a read allocates a bounded number).
    fn parse(&self, text: &[u8], cols: &[usize], mut p: Parsed) -> Parsed {
        let ncells = self.layout.names.len();
        let delim = self.layout.delim;
        let comma = self.decimal_comma();
        p.lines = 0;
        p.row_line.clear();
        p.t.clear();
        p.err = None;
        p.v.resize_with(cols.len(), Vec::new);
        for v in &mut p.v {
            v.clear();
        }
        let bad_utf8 = std::str::from_utf8(text).err().map(|e| e.valid_up_to());
        let (tcol, to_s, stamps) = match self.timing {
            Timing::Seconds { col, to_s } => (Some(col), to_s, false),
            Timing::Stamps { col } => (Some(col), 1.0, true),
            Timing::Rows { .. } => (None, 1.0, false),
            Timing::Steps { .. } | Timing::Distance { .. } => (None, 1.0, false),
        };
        let steps = match self.timing {
            Timing::Steps { col, to_s } => Some((col, to_s)),
            _ => None,
        };
        p.dt.clear();
        let mut cells: Vec<&[u8]> = Vec::with_capacity(ncells + 1);
        let mut at = 0;
        let mut rel = 0usize;
        let number_expected = if comma {
            "a number (decimal point or decimal comma)"
        } else {
            "a number"
        };
        let err = |rel, column, found: String, expected: &str| LineError {
            rel,
            column,
            found,
            expected: expected.to_string(),
            cut: None,
        };
        // Where the line that ends the text has no line end and fails at its end, the file
        // was cut in the middle of it (batches end after a line end, but the last).
        let cut_here = |mut e: LineError, at_end: bool, line_len: usize| {
            if at_end {
                e.cut = Some(line_len);
            }
            e
        };
        while at < text.len() {
            let end = memchr::memchr(b'\n', &text[at..]).map_or(text.len(), |k| at + k);
            let unterminated = end == text.len();
            let mut line = &text[at..end];
            let line_start = at;
            at = end + 1;
            let this = rel;
            rel += 1;
            p.lines = rel;
            if line.last() == Some(&b'\r') {
                line = &line[..line.len() - 1];
            }
            if let Some(bad) = bad_utf8
                && bad < line_start + line.len() + 1
            {
                let e = std::str::from_utf8(&text[line_start..end]).unwrap_err();
                return stop(
                    p,
                    err(
                        this,
                        None,
                        format!("bytes that are not UTF-8 text ({e})"),
                        "a text file (UTF-8 or ASCII)",
                    ),
                );
            }
            // Blank lines and comments are skipped; a line of delimiters only (a tab-separated
            // row of empty cells) is a row.
            let trimmed = line.trim_ascii_start();
            if trimmed.first() == Some(&b'#')
                || (trimmed.is_empty() && memchr::memchr(delim, line).is_none())
            {
                continue;
            }
            split_cells(line, delim, &mut cells);
            if cells.is_empty() {
                // A line of blanks in a whitespace-separated file.
                continue;
            }
            if cells.len() != ncells {
                let l = String::from_utf8_lossy(line);
                let (found, expected) = if unterminated && cells.len() < ncells {
                    (
                        format!("{} cells", cells.len()),
                        format!("{ncells} cells as in the header"),
                    )
                } else if self.layout.headerless {
                    (
                        format!("{} cells", cells.len()),
                        format!(
                            "{ncells} cells as in the first row (line {}; the file has no header)",
                            self.layout.header.no
                        ),
                    )
                } else {
                    cell_count_problem(&l, cells.len(), ncells, delim as char)
                };
                let e = err(this, None, found, &expected);
                let cut = unterminated && cells.len() < ncells;
                return stop(p, cut_here(e, cut, end - line_start));
            }
            if let Some(tc) = tcol {
                let cell = clean_bytes(cells[tc]);
                let ns = if stamps {
                    match parse_timestamp(cell) {
                        Some(ns) => ns,
                        None => {
                            return stop(
                                p,
                                err(
                                    this,
                                    Some(tc),
                                    format!("`{}` is not a timestamp", quote(cell)),
                                    "a timestamp as on the first row (`YYYY-MM-DD hh:mm:ss.ffffff`)",
                                ),
                            );
                        }
                    }
                } else {
                    let Some(t) = parse_num_bytes(cell, comma) else {
                        return stop(
                            p,
                            err(
                                this,
                                Some(tc),
                                format!("`{}` is not a number", quote(cell)),
                                number_expected,
                            ),
                        );
                    };
                    let ns = t * to_s * 1e9;
                    if !(ns.is_finite() && ns.abs() < 9.2e18) {
                        return stop(
                            p,
                            err(this, Some(tc), format!("time `{t}`"), "a finite time in s"),
                        );
                    }
                    ns.round() as i64
                };
                p.t.push(ns);
            }
            if let Some((sc, to_s)) = steps {
                let cell = clean_bytes(cells[sc]);
                match parse_num_bytes(cell, comma).map(|v| v * to_s) {
                    Some(dt) if dt.is_finite() && dt >= 0.0 => p.dt.push(dt),
                    _ => {
                        return stop(
                            p,
                            err(
                                this,
                                Some(sc),
                                format!("time step `{}`", quote(cell)),
                                "a time step >= 0 (the time since the previous row)",
                            ),
                        );
                    }
                }
            }
            for (k, &c) in cols.iter().enumerate() {
                let cell = clean_bytes(cells[c]);
                let parsed = if self.chainage[c] {
                    parse_km_plus_m(cell).or_else(|| parse_num_bytes(cell, comma))
                } else {
                    parse_num_bytes(cell, comma)
                };
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    match parsed {
                        Some(v) => v,
                        None => {
                            let e = err(
                                this,
                                Some(c),
                                format!("`{}` is not a number", quote(cell)),
                                number_expected,
                            );
                            let cut = unterminated && c + 1 == ncells;
                            return stop(p, cut_here(e, cut, end - line_start));
                        }
                    }
                };
                // `NaN` in the speed column is no GPS update, as an empty cell (a
                // whitespace-separated file has no empty cells).
                if Some(c) == self.speed_col && v.is_infinite() {
                    return stop(
                        p,
                        err(
                            this,
                            Some(c),
                            format!("speed `{}`", quote(cell)),
                            "a finite speed (leave the cell empty, or write `NaN`, where the GPS had no update)",
                        ),
                    );
                }
                p.v[k].push(v);
            }
            p.row_line.push(this as u32);
        }
        p
    }
}

/// The sequential half of a read: rows onto the grid, blocks and speed samples to the sink.
struct Feed<'s> {
    source: &'s str,
    names: &'s [String],
    /// Per wanted signal: whether it is read sparsely (the speed column).
    sparse: Vec<bool>,
    tcol: Option<usize>,
    stamps: bool,
    rate_hz: f64,
    clock: Option<Clock>,
    /// Line number of the line before the next batch.
    line_base: usize,
    /// Data rows so far (the next row's sample in [`Timing::Rows`]).
    rows: usize,
    /// The current run of contiguous samples: its first sample and values per signal.
    run_k0: i64,
    run_len: usize,
    run: Vec<Vec<f64>>,
    sp_t: Vec<Vec<i128>>,
    sp_v: Vec<Vec<f64>>,
    /// The file's last line, cut short: its line number, length in bytes and what is wrong.
    cut: Option<(usize, usize, String)>,
}

impl Feed<'_> {
    fn text_err(
        &self,
        line: usize,
        column: Option<usize>,
        found: String,
        expected: String,
    ) -> IngestError {
        IngestError::Text {
            file: self.source.to_string(),
            line,
            column: column.map(|i| label(self.names, i)),
            found,
            expected,
        }
    }

    fn show(&self) -> impl Fn(i64) -> String + use<> {
        let stamps = self.stamps;
        move |ns: i64| {
            if stamps {
                format_utc_ns(ns as i128)
            } else {
                format!("{} s", ns as f64 / 1e9)
            }
        }
    }

    /// Hand over the run and the speed samples gathered.
    fn flush(&mut self, sink: &mut dyn PieceSink) -> Result<(), IngestError> {
        if self.run_len > 0 {
            let clock = self.clock.as_ref().expect("a clock once rows are placed");
            let t_ns = clock.time_of(self.run_k0);
            for (w, vals) in self.run.iter_mut().enumerate() {
                if self.sparse[w] {
                    continue;
                }
                sink.piece(
                    w,
                    Piece::Block {
                        t_ns,
                        rate_hz: self.rate_hz,
                        values: vals,
                    },
                )?;
                vals.clear();
            }
            self.run_k0 += self.run_len as i64;
            self.run_len = 0;
        }
        for w in 0..self.sparse.len() {
            if !self.sp_t[w].is_empty() {
                sink.piece(
                    w,
                    Piece::Stamped {
                        t_ns: &self.sp_t[w],
                        values: &self.sp_v[w],
                    },
                )?;
                self.sp_t[w].clear();
                self.sp_v[w].clear();
            }
        }
        Ok(())
    }

    /// Set the clock from the first rows' times (the rate probe).
    fn start_clock(&mut self, p: &[Parsed]) -> Result<(), IngestError> {
        if self.clock.is_some() {
            return Ok(());
        }
        if self.tcol.is_none() {
            self.clock = Some(Clock::new(0, self.rate_hz, true).expect("checked at open"));
            return Ok(());
        }
        let mut probe: Vec<i64> = Vec::new();
        let mut last_line = self.line_base;
        let mut base = self.line_base;
        'all: for b in p {
            for (r, &t) in b.t.iter().enumerate() {
                if probe.last().is_some_and(|&l| t <= l) || probe.len() >= RATE_PROBE_ROWS {
                    break 'all;
                }
                probe.push(t);
                last_line = base + b.row_line[r] as usize + 1;
            }
            base += b.lines;
        }
        let Some(&t0) = probe.first() else {
            return Ok(());
        };
        // Fewer than two rows in order: the next row's order error (or too few rows) says it.
        let (rate, exact) = estimate_rate(&probe).unwrap_or((1.0, true));
        let clock = Clock::new(t0, rate, exact).map_err(|e| {
            let (found, expected) = e.words();
            self.text_err(last_line, self.tcol, found, expected)
        })?;
        self.rate_hz = rate;
        self.clock = Some(clock);
        Ok(())
    }

    /// Put a batch's rows on the grid and hand them over.
    fn feed(&mut self, p: &mut Parsed, sink: &mut dyn PieceSink) -> Result<(), IngestError> {
        let show = self.show();
        let n = p.row_line.len();
        for r in 0..n {
            let line = self.line_base + p.row_line[r] as usize + 1;
            let (k, t_ns) = match self.tcol {
                Some(tc) => {
                    let clock = self.clock.as_mut().expect("started");
                    let k = clock.place(p.t[r], line, &show).map_err(|e| {
                        let (found, expected) = e.words();
                        IngestError::Text {
                            file: self.source.to_string(),
                            line,
                            column: Some(label(self.names, tc)),
                            found,
                            expected,
                        }
                    })?;
                    (k, p.t[r] as i128)
                }
                None => {
                    let k = self.rows as i64;
                    (k, self.clock.as_ref().expect("started").time_of(k))
                }
            };
            self.rows += 1;
            if self.run_len > 0 && k != self.run_k0 + self.run_len as i64 {
                self.flush(sink)?;
            }
            if self.run_len == 0 {
                self.run_k0 = k;
            }
            for (w, col) in p.v.iter().enumerate() {
                let v = col[r];
                if self.sparse[w] {
                    if !v.is_nan() {
                        self.sp_t[w].push(t_ns);
                        self.sp_v[w].push(v);
                    }
                } else {
                    self.run[w].push(v);
                }
            }
            self.run_len += 1;
        }
        self.flush(sink)?;
        if let Some(e) = p.err.take() {
            let line = self.line_base + e.rel + 1;
            if let Some(len) = e.cut {
                let at = e
                    .column
                    .map(|c| format!(", column {}", label(self.names, c)))
                    .unwrap_or_default();
                self.cut = Some((
                    line,
                    len,
                    format!("{}{at}, expected {}", e.found, e.expected),
                ));
                self.line_base += p.lines;
                return Ok(());
            }
            return Err(self.text_err(line, e.column, e.found, e.expected));
        }
        self.line_base += p.lines;
        Ok(())
    }
}

impl CsvColumns<'_> {
    /// The distance of the first and of the last row, m, of a recording sampled by distance
    /// (`None` for one sampled by time): where on the line it ran, and which way.
    pub fn distance_ends(&self) -> Result<Option<(f64, f64)>, IngestError> {
        let Timing::Distance { col, km } = self.timing else {
            return Ok(None);
        };
        let mut cols = vec![col];
        cols.extend(km);
        let (_, v) = self.parse_all(&cols)?;
        let at = |r: usize| v[0][r] + km.map_or(0.0, |_| v[1][r] * 1000.0);
        let n = v[0].len();
        let finite: Vec<usize> = (0..n).filter(|&r| at(r).is_finite()).collect();
        Ok(match (finite.first(), finite.last()) {
            (Some(&a), Some(&b)) => Some((at(a), at(b))),
            _ => None,
        })
    }
}

impl SignalFile for CsvColumns<'_> {
    fn format_name(&self) -> String {
        format!(
            "CSV ({}-separated{})",
            delimiter_name(self.layout.delim),
            if self.decimal_comma() {
                ", decimal comma accepted"
            } else {
                ""
            }
        )
    }

    crate::source::metadata_accessors!();

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        if let Timing::Distance { col, km } = self.timing {
            return self.read_by_distance(wanted, col, km, sink);
        }
        let cols: Vec<usize> = wanted.iter().map(|&w| self.columns[w]).collect();
        let (tcol, stamps, rate_hz) = match self.timing {
            Timing::Seconds { col, .. } | Timing::Steps { col, .. } => (Some(col), false, 0.0),
            Timing::Stamps { col } => (Some(col), true, 0.0),
            Timing::Rows { rate_hz } => (None, false, rate_hz),
            Timing::Distance { .. } => unreachable!("read by distance above"),
        };
        let stepped = matches!(self.timing, Timing::Steps { .. });
        // The time so far of a file of time steps, s.
        let mut elapsed = 0.0f64;
        let mut sum_steps = |round: &mut [Parsed]| -> Result<(), IngestError> {
            if !stepped {
                return Ok(());
            }
            for p in round {
                p.t.clear();
                for &dt in &p.dt {
                    elapsed += dt;
                    let ns = elapsed * 1e9;
                    if ns >= 9.2e18 {
                        return Err(IngestError::format(
                            &self.source,
                            "the time steps add up to more than 292 years",
                        ));
                    }
                    p.t.push(ns.round() as i64);
                }
            }
            Ok(())
        };
        let mut feed = Feed {
            source: &self.source,
            names: &self.layout.names,
            sparse: cols.iter().map(|&c| self.sparse[c]).collect(),
            tcol,
            stamps,
            rate_hz,
            clock: None,
            line_base: self.layout.body_after_line,
            rows: 0,
            run_k0: 0,
            run_len: 0,
            run: vec![Vec::new(); cols.len()],
            sp_t: vec![Vec::new(); cols.len()],
            sp_v: vec![Vec::new(); cols.len()],
            cut: None,
        };
        let body = &self.bytes[self.layout.body..];
        let per_round = (2 * rayon::current_num_threads()).max(2);
        // Round k + 1 is parsed (in parallel) while round k is fed to the sink; the batches
        // of round k - 1 lend their buffers.
        let parse_round = |round: &[&[u8]], spare: &mut Vec<Parsed>| -> Vec<Parsed> {
            use rayon::prelude::*;
            let bufs: Vec<Parsed> = round
                .iter()
                .map(|_| spare.pop().unwrap_or_default())
                .collect();
            round
                .par_iter()
                .zip(bufs)
                .map(|(b, p)| self.parse(b, &cols, p))
                .collect()
        };
        let mut spare: Vec<Parsed> = Vec::new();
        let (first, mut cut) = batches(body, 0, per_round);
        let mut current = parse_round(&first, &mut spare);
        sum_steps(&mut current)?;
        let mut fed_to = cut;
        feed.start_clock(&current)?;
        while !current.is_empty() {
            let (round, after) = batches(body, cut, per_round);
            cut = after;
            let mut next: Vec<Parsed> = Vec::new();
            let mut lend = std::mem::take(&mut spare);
            let fed = rayon::in_place_scope(|s| {
                if !round.is_empty() {
                    s.spawn(|_| next = parse_round(&round, &mut lend));
                }
                let mut r = Ok(());
                for p in &mut current {
                    r = feed.feed(p, sink);
                    if r.is_err() {
                        break;
                    }
                }
                r
            });
            fed?;
            if let Some(release) = self.release {
                release(self.layout.body + fed_to);
            }
            fed_to = cut;
            spare = lend;
            spare.append(&mut current);
            current = next;
            sum_steps(&mut current)?;
        }
        if feed.rows < 2 {
            return Err(IngestError::TooFewSamples {
                file: self.source.clone(),
                channel: "all".into(),
                found: feed.rows,
            });
        }
        let mut warnings = self.warnings.clone();
        if self.note_metadata && !self.layout.metadata.is_empty() {
            warnings.push(self.metadata_note());
        }
        // A last row cut short is damage (the rows before it are used, with a warning; a
        // strict read refuses the file), as a file of any other format cut in a record.
        let damage = feed.cut.map(|(line, len, what)| SourceDamage {
            byte_offset: (self.bytes.len() - len) as u64,
            message: format!("line {line}, the last, stops without a line end: {what}"),
        });
        Ok(ReadEnd { damage, warnings })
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
                Piece::Stamped { t_ns, values } => self.0.push((s, t_ns.to_vec(), values.to_vec())),
                Piece::Block {
                    t_ns,
                    rate_hz,
                    values,
                } => self.0.push((
                    s,
                    (0..values.len())
                        .map(|i| t_ns + (i as f64 * 1e9 / rate_hz).round() as i128)
                        .collect(),
                    values.to_vec(),
                )),
            }
            Ok(())
        }
    }

    fn cfg(time: &str) -> ChannelsConfig {
        ChannelsConfig {
            time_column: time.into(),
            ..ChannelsConfig::default()
        }
    }

    #[test]
    fn columns_are_signals_on_the_time_columns_grid() {
        let text = "# exported\r\nTime;AB1_Z;Speed\r\n10,0;0,5;\r\n10,5;-0,25;120,5\r\n";
        let mut c = cfg("time");
        c.speed_column = "Speed".into();
        let f = CsvColumns::open(text.as_bytes(), "x.csv", &c).unwrap();
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["AB1_Z", "Speed"]);
        let mut k = Keep::default();
        f.read(&[1, 0], &mut k).unwrap();
        assert_eq!(k.0.len(), 2);
        assert_eq!(
            k.0[0],
            (1, vec![10_000_000_000, 10_500_000_000], vec![0.5, -0.25])
        );
        assert_eq!(k.0[1], (0, vec![10_500_000_000], vec![120.5]));
    }

    #[test]
    fn bad_rows_name_line_and_column() {
        let f = CsvColumns::open(b"t,a\n0,1\n1,x\n", "x.csv", &cfg("t")).unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("`a`") && e.contains("`x`"),
            "{e}"
        );
        let f = CsvColumns::open(b"t,a\n1,1\n0,1\n", "x.csv", &cfg("t")).unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("backwards"), "{e}");
        let e = CsvColumns::open(b"x,a\n1,1\n", "x.csv", &cfg("time_s"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`time_s`") && e.contains("`x`, `a`"), "{e}");
        let e = CsvColumns::open(b"1,2\n", "x.csv", &cfg("t"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("file without a header"), "{e}");
    }

    #[test]
    fn rows_without_a_time_column_at_a_given_rate() {
        let text = "Sample rate;4 Hz\nA;B\n[g];[km/h]\n1;\n2;50\n3;\n";
        let f = CsvColumns::open(text.as_bytes(), "x.csv", &cfg("time_s")).unwrap();
        assert_eq!(f.signals()[0].unit.as_deref(), Some("[g]"));
        assert_eq!(f.signals()[0].rate_hz, Some(4.0));
        let mut k = Keep::default();
        f.read(&[0, 1], &mut k).unwrap();
        assert_eq!(
            k.0[0],
            (0, vec![0, 250_000_000, 500_000_000], vec![1.0, 2.0, 3.0])
        );
        // `B` is in km/h: read as a speed, an empty cell no sample.
        assert_eq!(k.0[1], (1, vec![250_000_000], vec![50.0]));
        assert!(
            f.properties()
                .iter()
                .any(|(k, v)| k == "sample rate" && v.contains("`Sample rate`"))
        );
    }

    #[test]
    fn timestamps_give_an_absolute_start() {
        let text = "timestamp,a\n2025-06-15 10:00:00.000,1\n2025-06-15 10:00:00.250,2\n2025-06-15T10:00:00.5,3\n2025-06-15 10:00:01.250,4\n";
        let f = CsvColumns::open(text.as_bytes(), "x.csv", &cfg("time_s")).unwrap();
        let t0 = parse_timestamp(b"2025-06-15 10:00:00").unwrap() as i128;
        assert_eq!(f.start_ns(), Some(t0));
        let mut k = Keep::default();
        f.read(&[0], &mut k).unwrap();
        // Two blocks: a gap of two samples at 4 Hz.
        assert_eq!(
            k.0[0],
            (
                0,
                vec![t0, t0 + 250_000_000, t0 + 500_000_000],
                vec![1.0, 2.0, 3.0]
            )
        );
        assert_eq!(k.0[1], (0, vec![t0 + 1_250_000_000], vec![4.0]));
    }

    #[test]
    fn whitespace_text_with_a_header_at_a_given_rate() {
        let text = "x y z\n0.002 -0.364  9.874\n\t-0.093 -0.325 9.561\n";
        let mut c = cfg("time_s");
        c.rate_hz = Some(500.0);
        let f = CsvColumns::open(text.as_bytes(), "x.txt", &c).unwrap();
        assert_eq!(f.format_name(), "CSV (whitespace-separated)");
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["x", "y", "z"]);
        let mut k = Keep::default();
        f.read(&[2, 0], &mut k).unwrap();
        assert_eq!(k.0[0], (0, vec![0, 2_000_000], vec![9.874, 9.561]));
        assert_eq!(k.0[1], (1, vec![0, 2_000_000], vec![0.002, -0.093]));
    }

    #[test]
    fn a_headerless_table_has_columns_by_position() {
        let text = "# phone log\n0.1 0.2 0.3 2\n0.4 0.5 0.6 2\n0.7 0.8 0.9 2\n";
        let mut c = cfg("time_s");
        c.rate_hz = Some(500.0);
        let f = CsvColumns::open(text.as_bytes(), "p.txt", &c).unwrap();
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["1", "2", "3", "4"]);
        assert!(
            f.properties()[0].1.contains("named by position"),
            "{:?}",
            f.properties()
        );
        let mut k = Keep::default();
        f.read(&[1], &mut k).unwrap();
        assert_eq!(k.0[0].2, [0.2, 0.5, 0.8]);
        // A ragged row names its line and the first row's count.
        let text = "0.1 0.2 0.3\n0.4 0.5 0.6\n0.7 0.8\n0.1 0.2 0.3\n";
        let f = CsvColumns::open(text.as_bytes(), "p.txt", &c).unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(
            e.contains("line 3")
                && e.contains("2 cells")
                && e.contains("3 cells as in the first row (line 1"),
            "{e}"
        );
        // A map looking for a name gets told the columns are by position.
        let e = CsvColumns::open(text.as_bytes(), "p.txt", &cfg("time_s"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("without a header") && e.contains("`1`, `2`, `3`"),
            "{e}"
        );
    }

    #[test]
    fn a_recording_cars_export_keeps_its_preamble_and_coordinates_as_metadata() {
        let text = "\"Running Date\",\"24/10/2022 1:35:38 PM\"\n\"Location [km+m]\",\"Latitude\",\"Longitude\",\"Speed [km/h]\",\"C1 right [m/s^2]\"\n\"130+0663.25\",\"61.4978° N\",\"23.7610° E\",\"80.5\",\"0.25\"\n\"130+0663.50\",\"61.4978° N\",\"23.7610° E\",\"NaN\",\"NaN\"\n";
        let mut c = cfg("time_s");
        c.rate_hz = Some(4.0);
        let f = CsvColumns::open(text.as_bytes(), "car.csv", &c).unwrap();
        assert_eq!(
            f.metadata(),
            [(
                "Running Date".to_string(),
                "24/10/2022 1:35:38 PM".to_string()
            )]
        );
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            ["Location [km+m]", "Speed [km/h]", "C1 right [m/s^2]"]
        );
        assert!(
            f.properties()
                .iter()
                .any(|(k, v)| k.contains("`Latitude`") && v.contains("61.4978° N")),
            "{:?}",
            f.properties()
        );
        let mut k = Keep::default();
        f.read(&[0, 1, 2], &mut k).unwrap();
        assert_eq!(k.0[0].2, [130_663.25, 130_663.5]);
        let acc = k.0.iter().find(|p| p.0 == 2).unwrap();
        assert!(acc.2[0] == 0.25 && acc.2[1].is_nan());
        // The speed's NaN is no GPS update.
        let sp = k.0.iter().find(|p| p.0 == 1).unwrap();
        assert_eq!(sp.2, [80.5]);
        assert_eq!(super::parse_km_plus_m(b"130+0663.25"), Some(130_663.25));
        assert_eq!(super::parse_km_plus_m(b"-0+0012.5"), Some(-12.5));
        assert_eq!(super::parse_km_plus_m(b"1e3+5"), None);
        assert_eq!(super::parse_km_plus_m(b"+5"), None);
    }

    #[test]
    fn time_steps_are_summed_into_the_time() {
        // A headerless phone log `ax ay az dt_ms`.
        let text = "0.1 0.2 0.3 0\n0.4 0.5 0.6 2.5\n0.7 0.8 0.9 2.5\n1.0 1.1 1.2 5\n";
        let mut c = cfg("time_s");
        c.time_step_column = Some("4".into());
        c.time_step_unit = Some("ms".into());
        let f = CsvColumns::open(text.as_bytes(), "p.txt", &c).unwrap();
        let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["1", "2", "3"]);
        let mut k = Keep::default();
        f.read(&[0], &mut k).unwrap();
        // 400 Hz from the steps; the 5 ms step is one sample skipped (a gap).
        assert_eq!(
            k.0[0],
            (0, vec![0, 2_500_000, 5_000_000], vec![0.1, 0.4, 0.7])
        );
        assert_eq!(k.0[1], (0, vec![10_000_000], vec![1.0]));
        // A negative step names its line.
        let f = CsvColumns::open(b"t a dt\n0 1 1\n0 1 -1\n", "p.txt", &{
            let mut c = cfg("x");
            c.time_step_column = Some("dt".into());
            c
        })
        .unwrap();
        let e = f.read(&[0], &mut Keep::default()).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("time step `-1`"), "{e}");
        // A missing step column is named with the columns there are.
        let mut c = cfg("x");
        c.time_step_column = Some("dt_ms".into());
        let e = CsvColumns::open(b"a b\n1 2\n", "p.txt", &c)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`dt_ms`") && e.contains("`a`, `b`"), "{e}");
    }
}
