//! `bogieval inspect`: what a recording file holds (format, start, duration, every signal with
//! its rate, unit, sample count and value range) and a suggested `[channels]` map.
//!
//! A CSV or whitespace table is described whatever a read would refuse (`inspect/table.rs`):
//! with no time column and no rate, row by row with what is missing; up to a bad row, with
//! the line named. Formats of named signals (and CSV, column by column) are read through
//! [`SignalFile`] in one pass, keeping only counts and extremes, so memory does not grow with
//! the file; bogieval's own MCAP layout is read message by message (`inspect/blocks.rs`). Values are
//! shown in the file's own units (as written, before any map); times in s from the file's
//! start (its absolute start time when it has one, else its first sample). A signal the file
//! gives no start time while others have one (a TDMS channel without `wf_start_time`) is shown
//! with "no start time" and left out of the file's start and duration, rather than placed at
//! the Unix epoch.
//!
//! The suggestion ([`suggest`]) takes a signal the channel map would find anyway (by its
//! default name) as certain and otherwise guesses from names and unit metadata, marking every
//! guess in the TOML it writes.

mod blocks;
pub mod suggest;
mod table;

use super::IngestError;
use super::assemble::map::trim_rate;
use super::clock::format_utc_ns;
use super::registry::{self, Format, McapRoute};
use super::source::{Piece, PieceSink, SignalFile, SignalInfo};
use bogieval_core::config::Config;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

pub use suggest::Suggested;

/// A `key = value` metadata item.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Property {
    pub key: String,
    pub value: String,
}

fn props(v: Vec<(String, String)>) -> Vec<Property> {
    v.into_iter()
        .map(|(key, value)| Property { key, value })
        .collect()
}

/// One signal as found in the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalSummary {
    /// The name a map's `source` matches.
    pub name: String,
    /// The path inside the message (MCAP), for a map's `field`.
    pub field: Option<String>,
    /// The file's unit string, as written.
    pub unit: Option<String>,
    /// Sample rate, Hz: the file's nominal rate, else measured from the time stamps.
    pub rate_hz: Option<f64>,
    /// `uniform` (a rate and a start) or `time-stamped` (a time per sample).
    pub timing: &'static str,
    /// Samples read.
    pub samples: u64,
    /// Time of the first sample, s from the file's start; `None` when the signal has no start
    /// time (`no_start_time`).
    pub start_s: Option<f64>,
    /// The file gives this signal no start time while other signals have one (a TDMS channel
    /// without `wf_start_time`): it cannot be placed on the file's clock, so it has no
    /// `start_s` and is left out of the file's start and duration.
    pub no_start_time: bool,
    /// Time from the first to the last sample, s.
    pub duration_s: Option<f64>,
    /// Smallest and largest finite value, in the file's unit.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// NaN or infinite values.
    pub non_finite: u64,
    /// Other metadata of the signal.
    pub properties: Vec<Property>,
}

/// What a file holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// The file, as named.
    pub file: String,
    pub format: String,
    /// Absolute start, ISO 8601 UTC, when the file has one.
    pub start_utc: Option<String>,
    /// From the earliest to the latest sample of any signal with a start time, s.
    pub duration_s: Option<f64>,
    pub properties: Vec<Property>,
    pub signals: Vec<SignalSummary>,
    /// One entry per quantity (`axle1` ... `frame2`, `speed`).
    pub suggestion: Vec<Suggested>,
    /// The suggestion as a `[channels]` config section.
    pub suggested_toml: String,
    /// Damage found, topics that could not be read, ...
    pub warnings: Vec<String>,
}

/// Counts and extremes of one signal.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tally {
    pub samples: u64,
    pub non_finite: u64,
    pub min: f64,
    pub max: f64,
    pub first_ns: Option<i128>,
    pub last_ns: Option<i128>,
    /// The rate of its blocks, Hz (the last block's).
    pub block_rate: Option<f64>,
}

impl Tally {
    pub fn new() -> Tally {
        Tally {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            ..Tally::default()
        }
    }

    pub fn values(&mut self, v: &[f64]) {
        self.samples += v.len() as u64;
        for &x in v {
            if x.is_finite() {
                self.min = self.min.min(x);
                self.max = self.max.max(x);
            } else {
                self.non_finite += 1;
            }
        }
    }

    pub fn times(&mut self, first: i128, last: i128) {
        self.first_ns = Some(self.first_ns.map_or(first, |f| f.min(first)));
        self.last_ns = Some(self.last_ns.map_or(last, |l| l.max(last)));
    }

    pub fn piece(&mut self, p: &Piece<'_>) {
        match *p {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                if values.is_empty() {
                    return;
                }
                self.values(values);
                let span = ((values.len() - 1) as f64 * 1e9 / rate_hz).round() as i128;
                self.times(t_ns, t_ns + span);
                self.block_rate = Some(rate_hz);
            }
            Piece::Stamped { t_ns, values } => {
                if let (Some(&a), Some(&b)) = (t_ns.first(), t_ns.last()) {
                    self.values(values);
                    self.times(a, b);
                }
            }
        }
    }

    /// The summary, times from `base_ns`; `None` for a signal that cannot be placed on the
    /// file's clock.
    pub fn summary(&self, info: &SignalInfo, base_ns: Option<i128>) -> SignalSummary {
        let span_s = match (self.first_ns, self.last_ns) {
            (Some(a), Some(b)) => Some((b - a) as f64 / 1e9),
            _ => None,
        };
        let measured = span_s
            .filter(|&s| s > 0.0 && self.samples >= 2)
            .map(|s| (self.samples - 1) as f64 / s);
        let uniform = info.rate_hz.is_some() || self.block_rate.is_some();
        SignalSummary {
            name: info.name.clone(),
            field: info.field.clone(),
            unit: info.unit.clone().filter(|u| !u.trim().is_empty()),
            rate_hz: info.rate_hz.or(self.block_rate).or(measured),
            timing: if uniform { "uniform" } else { "time-stamped" },
            samples: self.samples,
            start_s: base_ns
                .zip(self.first_ns)
                .map(|(b, t)| (t - b) as f64 / 1e9),
            no_start_time: base_ns.is_none(),
            duration_s: span_s,
            min: (self.min <= self.max).then_some(self.min),
            max: (self.min <= self.max).then_some(self.max),
            non_finite: self.non_finite,
            properties: props(info.properties.clone()),
        }
    }
}

/// Samples tallied between two calls of `release`.
const RELEASE_SAMPLES: u64 = 1 << 22;

struct Tallies<'r> {
    t: Vec<Tally>,
    since: u64,
    release: &'r dyn Fn(),
}

impl PieceSink for Tallies<'_> {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        let before = self.t[signal].samples;
        self.t[signal].piece(&piece);
        self.since += self.t[signal].samples - before;
        if self.since >= RELEASE_SAMPLES {
            (self.release)();
            self.since = 0;
        }
        Ok(())
    }
}

/// Inspect a file of named signals (read whole, in one pass).
pub fn inspect_signals(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
) -> Result<Inspection, IngestError> {
    inspect_signals_releasing(file, source, cfg, &|| {})
}

/// [`inspect_signals`], calling `release` now and then (a memory-mapped file gives its pages
/// back there, so the file's size does not count).
fn inspect_signals_releasing(
    file: &dyn SignalFile,
    source: &str,
    cfg: &Config,
    release: &dyn Fn(),
) -> Result<Inspection, IngestError> {
    let infos = file.signals();
    let all: Vec<usize> = (0..infos.len()).collect();
    let mut t = Tallies {
        t: vec![Tally::new(); infos.len()],
        since: 0,
        release,
    };
    let end = file.read(&all, &mut t)?;
    let mut warnings: Vec<String> = end.warnings;
    if let Some(d) = &end.damage {
        warnings.push(format!(
            "damaged or cut short at byte {} ({}): the figures cover the data before it",
            d.byte_offset, d.message
        ));
    }
    Ok(assemble_inspection(
        source,
        file.format_name(),
        file.start_ns(),
        props(file.properties()),
        infos,
        &t.t,
        warnings,
        cfg,
    ))
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble_inspection(
    source: &str,
    format: String,
    start_ns: Option<i128>,
    properties: Vec<Property>,
    infos: &[SignalInfo],
    tallies: &[Tally],
    warnings: Vec<String>,
    cfg: &Config,
) -> Inspection {
    // A signal without a start time of its own is timed from 0: beside signals that have one
    // it would sit at the Unix epoch, so the file's span and the times shown are those of the
    // others. When no signal has a start time, all share the one clock from 0.
    let timed = |i: &SignalInfo, t: &Tally| !i.start_unknown && t.first_ns.is_some();
    let any_timed = infos.iter().zip(tallies).any(|(i, t)| timed(i, t));
    let placed = |i: &SignalInfo| !(any_timed && i.start_unknown);
    let spans = || {
        infos
            .iter()
            .zip(tallies)
            .filter(|(i, _)| placed(i))
            .map(|(_, t)| t)
    };
    let first = spans().filter_map(|t| t.first_ns).min();
    let last = spans().filter_map(|t| t.last_ns).max();
    let base = start_ns.or(first).unwrap_or(0);
    let signals: Vec<SignalSummary> = infos
        .iter()
        .zip(tallies)
        .map(|(i, t)| t.summary(i, placed(i).then_some(base)))
        .collect();
    let mut warnings = warnings;
    let unplaced: Vec<&str> = signals
        .iter()
        .filter(|g| g.no_start_time)
        .map(|g| g.name.as_str())
        .collect();
    if let Some(first_name) = unplaced.first() {
        let (more, verb) = match unplaced.len() {
            1 => (String::new(), "carries"),
            n => (format!(" and {} more", n - 1), "carry"),
        };
        warnings.push(format!(
            "`{first_name}`{more} {verb} no start time, unlike the other signals: they are shown without one and left out of the file's start and duration"
        ));
    }
    let suggestion = suggest::suggest(infos, &signals, cfg);
    let suggested_toml = suggest::to_toml(source, &suggestion, infos);
    Inspection {
        file: source.to_string(),
        format,
        start_utc: start_ns.map(format_utc_ns),
        duration_s: match (first, last) {
            (Some(a), Some(b)) => Some((b - a) as f64 / 1e9),
            _ => None,
        },
        properties,
        signals,
        suggestion,
        suggested_toml,
        warnings,
    }
}

/// Inspect the file at `path` (any format bogieval reads).
pub fn inspect_path(path: &Path, cfg: &Config) -> Result<Inspection, IngestError> {
    let source = path.display().to_string();
    let opened = super::open(path, &source)?;
    let map = opened.map(&source)?;
    let release = || super::release_pages(&map, map.len());
    let release_upto = |upto: usize| super::release_pages(&map, upto);
    match opened.format {
        Format::Mcap => match registry::mcap_route(&map, &cfg.channels) {
            McapRoute::Blocks => {
                let ours = blocks::inspect(&map, &source, cfg, &release);
                // A JSON file in another layout than ours (no topic the map names): what the
                // generic reader makes of it is what the user needs to write a map.
                match registry::MCAP_SIGNALS {
                    Some(open) if ours.signals.is_empty() => {
                        match open(&map, &source, Some(&release_upto)) {
                            Ok(f) => inspect_signals_releasing(&*f, &source, cfg, &release),
                            Err(_) => Ok(ours),
                        }
                    }
                    _ => Ok(ours),
                }
            }
            McapRoute::Signals(open) => {
                let f = open(&map, &source, Some(&release_upto))?;
                inspect_signals_releasing(&*f, &source, cfg, &release)
            }
        },
        Format::Csv => {
            let upto = |u: usize| super::release_pages(&map, u);
            table::inspect_table(&map, &source, cfg, &upto)
        }
        Format::Signals(fmt) => {
            let f = fmt.open_in(&map, &source, &cfg.channels, true, Some(&release_upto))?;
            inspect_signals_releasing(&*f, &source, cfg, &release)
        }
    }
}

fn num(v: Option<f64>, decimals: usize) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.decimals$}"))
}

impl Inspection {
    /// The inspection as text for a terminal: a summary, a table of the signals, the
    /// suggested map.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "file      {}", self.file);
        let _ = writeln!(s, "format    {}", self.format);
        let _ = writeln!(
            s,
            "start     {}",
            self.start_utc
                .as_deref()
                .unwrap_or("(no absolute time in the file; times from its first sample)")
        );
        let _ = writeln!(s, "duration  {} s", num(self.duration_s, 3));
        for p in &self.properties {
            let _ = writeln!(s, "          {} = {}", p.key, p.value);
        }
        let _ = writeln!(s);
        let head = [
            "signal",
            "field",
            "unit",
            "rate (Hz)",
            "timing",
            "samples",
            "from (s)",
            "to (s)",
            "min",
            "max",
        ];
        let rows: Vec<[String; 10]> = self
            .signals
            .iter()
            .map(|g| {
                let to = match (g.start_s, g.duration_s) {
                    (Some(a), Some(d)) => Some(a + d),
                    _ => None,
                };
                let from = if g.no_start_time {
                    "no start time".to_string()
                } else {
                    num(g.start_s, 3)
                };
                [
                    g.name.clone(),
                    g.field.clone().unwrap_or_else(|| "-".into()),
                    g.unit.clone().unwrap_or_else(|| "-".into()),
                    g.rate_hz.map_or("-".into(), trim_rate),
                    g.timing.to_string(),
                    g.samples.to_string(),
                    from,
                    num(to, 3),
                    num(g.min, 4),
                    num(g.max, 4),
                ]
            })
            .collect();
        let mut width = head.map(|h| h.chars().count());
        for r in &rows {
            for (w, c) in width.iter_mut().zip(r) {
                *w = (*w).max(c.chars().count());
            }
        }
        let line = |cells: &[String]| {
            let mut l = String::new();
            for (k, (c, w)) in cells.iter().zip(width).enumerate() {
                // Words left, numbers right.
                if k < 5 {
                    let _ = write!(l, "{c:<w$}  ");
                } else {
                    let _ = write!(l, "{c:>w$}  ");
                }
            }
            l.trim_end().to_string()
        };
        let _ = writeln!(s, "{}", line(&head.map(String::from)));
        for r in &rows {
            let _ = writeln!(s, "{}", line(r));
        }
        if self.signals.is_empty() {
            let _ = writeln!(s, "(no numeric signals)");
        }
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        let _ = writeln!(s);
        s.push_str(&self.suggested_toml);
        s
    }

    /// The inspection as JSON (the fields of [`Inspection`]).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an inspection serialises") + "\n"
    }
}
