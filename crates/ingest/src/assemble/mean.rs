//! A channel as the mean of several signals: `[channels.axle1] source = ["C1 right", "C1
//! left"]` averages them sample by sample. The model is planar, so the right and left
//! axle-box of one axle are one axle's vertical motion, and their mean is what it predicts.
//!
//! Each signal is resolved like a channel of its own (its name, its unit from the table's
//! `unit`, else its own unit metadata, else `channels.accel_unit`; its sign from `sign`, one
//! number for all or a list with one per signal), scaled to m/s^2 and placed on a uniform grid
//! of its own rate (`grid::ChannelGrid`: gaps NaN-filled). Signals at different rates are
//! brought onto the grid of the lowest first, by the assembler's band-limited resampler
//! ([`super::resample::Kernel`]); the mean is then taken at every sample where every signal
//! has one (a NaN in any is a NaN in the mean, flagged downstream). The mean is handed on
//! as one more signal of the file, in m/s^2, so it goes through the assembler like any other
//! and works for every format of named signals. The read's warnings (the report's input
//! table) say which signals made the channel, in which unit and with which sign.
//!
//! The mean is formed once its signals are read to the end: a file with a mean channel is
//! read whole (a streaming read holds the other channels until then).

use super::map::{self, describe, table};
use super::resample::Kernel;
use crate::IngestError;
use crate::grid::{ChannelGrid, grid_error};
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo};
use bogieval_core::channel::{CHANNELS, Channel};
use bogieval_core::config::{ChannelMap, Config, Quantity};

/// One signal of a mean.
#[derive(Debug, Clone)]
struct Part {
    /// Index into the inner file's signals.
    signal: usize,
    /// Raw value x factor = m/s^2, the sign included.
    factor: f64,
    /// How it is named and scaled, for the note.
    words: String,
}

/// A channel made of several signals.
#[derive(Debug, Clone)]
struct Mean {
    channel: Channel,
    parts: Vec<Part>,
}

/// A file whose signals are the inner file's and one more per mean channel (see the module
/// docs).
pub(crate) struct MeanFile<'a> {
    inner: &'a dyn SignalFile,
    source: String,
    signals: Vec<SignalInfo>,
    means: Vec<Mean>,
}

/// The name the mean of a channel goes by among the file's signals.
fn mean_name(c: Channel, names: &[String]) -> String {
    format!("mean of {} for {}", names.join(" + "), c.name())
}

/// Wrap `file` when `cfg` maps a channel to several signals: the wrapped file and the config
/// that reads it (the channel's table names the mean, in m/s^2, sign +1). `None` when no
/// channel is a mean.
pub(crate) fn wrap<'a>(
    file: &'a dyn SignalFile,
    cfg: &Config,
    source: &str,
) -> Result<Option<(MeanFile<'a>, Config)>, IngestError> {
    let ch = &cfg.channels;
    if !CHANNELS.iter().any(|&c| {
        ch.map(Quantity::Accel(c))
            .is_some_and(|m| m.mean_of.len() > 1)
    }) {
        return Ok(None);
    }
    let inner = file.signals();
    let mut signals = inner.to_vec();
    let mut means = Vec::new();
    let mut out = cfg.clone();
    for c in CHANNELS {
        let q = Quantity::Accel(c);
        let Some(m) = ch.map(q).filter(|m| m.mean_of.len() > 1) else {
            continue;
        };
        let mut parts = Vec::new();
        for (k, name) in m.mean_of.iter().enumerate() {
            let sign = m.signs.get(k).copied().unwrap_or(m.sign);
            let one = ChannelMap {
                source: name.clone(),
                field: m.field.clone(),
                unit: m.unit.clone(),
                sign,
                mean_of: Vec::new(),
                signs: Vec::new(),
            };
            let mut single = ch.clone();
            *single.map_mut(q) = Some(one.clone());
            let r = map::resolve_one(inner, &single, q, source)?;
            if parts.iter().any(|p: &Part| p.signal == r.signal) {
                return Err(IngestError::format(
                    source,
                    format!(
                        "{}.source names {} twice: a mean is of different signals",
                        table(q),
                        describe(&inner[r.signal])
                    ),
                ));
            }
            parts.push(Part {
                signal: r.signal,
                factor: r.factor,
                words: format!(
                    "{} ({}, sign {})",
                    describe(&inner[r.signal]),
                    r.unit,
                    if sign < 0.0 { "-1" } else { "+1" }
                ),
            });
        }
        let name = mean_name(c, &m.mean_of);
        signals.push(SignalInfo {
            name: name.clone(),
            unit: Some("m/s^2".into()),
            properties: vec![("mean of".into(), m.mean_of.join(", "))],
            ..SignalInfo::default()
        });
        *out.channels.map_mut(q) = Some(ChannelMap {
            source: name,
            field: None,
            unit: Some("m/s^2".into()),
            sign: 1.0,
            mean_of: Vec::new(),
            signs: Vec::new(),
        });
        means.push(Mean { channel: c, parts });
    }
    Ok(Some((
        MeanFile {
            inner: file,
            source: source.to_string(),
            signals,
            means,
        },
        out,
    )))
}

/// Where a piece of an inner signal goes.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// To the outer sink as signal `w` of the wanted list.
    Direct(usize),
    /// Into part `k` of the mean at `m` (an index into the wanted means).
    Part { m: usize, k: usize },
}

struct Split<'s> {
    source: &'s str,
    targets: Vec<Vec<Target>>,
    grids: Vec<Vec<ChannelGrid>>,
    /// The means being made: (outer wanted index, mean).
    means: Vec<(usize, &'s Mean)>,
    sink: &'s mut dyn PieceSink,
    scaled: Vec<f32>,
}

impl PieceSink for Split<'_> {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        for &t in &self.targets[signal] {
            match t {
                Target::Direct(w) => self.sink.piece(w, piece)?,
                Target::Part { m, k } => {
                    let (_, mean) = self.means[m];
                    let f = mean.parts[k].factor;
                    let g = &mut self.grids[m][k];
                    let c = mean.channel;
                    match piece {
                        Piece::Block {
                            t_ns,
                            rate_hz,
                            values,
                        } => {
                            self.scaled.clear();
                            self.scaled.extend(values.iter().map(|&v| (v * f) as f32));
                            g.push_block(t_ns, rate_hz, &self.scaled)
                                .map_err(|e| grid_error(self.source, c, e, t_ns))?;
                        }
                        Piece::Stamped { t_ns, values } => {
                            for (&t, &v) in t_ns.iter().zip(values) {
                                g.push_point(t, (v * f) as f32)
                                    .map_err(|e| grid_error(self.source, c, e, t))?;
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// The mean of the parts' grids on the grid of the lowest rate: (first sample's time, ns;
/// rate, Hz; values, m/s^2), and the rates that were resampled.
fn combine(grids: &[ChannelGrid]) -> (i128, f64, Vec<f64>, Vec<f64>) {
    let rates: Vec<f64> = grids.iter().map(ChannelGrid::rate_hz).collect();
    let rate = rates.iter().copied().fold(f64::INFINITY, f64::min);
    let same = |r: f64| (r - rate).abs() <= 1e-6 * rate;
    let t_ref = grids
        .iter()
        .filter(|g| same(g.rate_hz()))
        .map(ChannelGrid::start_ns)
        .min()
        .expect("the lowest rate is some part's");
    let mut resampled = Vec::new();
    // Each part as a function of the output index j (time t_ref + j / rate): its value, or
    // None outside its data.
    let mut columns: Vec<(i64, Vec<f64>)> = Vec::new();
    for g in grids {
        let x = g.front(g.total_len());
        if same(g.rate_hz()) {
            let off = ((g.start_ns() - t_ref) as f64 * rate / 1e9).round() as i64;
            columns.push((off, x.iter().map(|&v| f64::from(v)).collect()));
            continue;
        }
        resampled.push(g.rate_hz());
        let k = Kernel::design(g.rate_hz(), rate);
        let (back, taps) = (k.lookback(), k.taps());
        // Output j sits at input position (t_ref + j / rate - start) x rate_in.
        let pos = |j: i64| ((t_ref - g.start_ns()) as f64 / 1e9 + j as f64 / rate) * g.rate_hz();
        let mut j = ((back as f64 / g.rate_hz() - (t_ref - g.start_ns()) as f64 / 1e9) * rate)
            .ceil() as i64;
        while pos(j) < back as f64 {
            j += 1;
        }
        let first = j;
        let mut v = Vec::new();
        loop {
            let p = pos(j);
            let i = p.floor() as usize;
            if i + taps - back > x.len() {
                break;
            }
            v.push(k.eval(&x[i - back..], p - i as f64));
            j += 1;
        }
        columns.push((first, v));
    }
    let from = columns.iter().map(|(o, _)| *o).max().unwrap_or(0);
    let to = columns
        .iter()
        .map(|(o, v)| o + v.len() as i64)
        .min()
        .unwrap_or(0);
    let n = columns.len() as f64;
    let values: Vec<f64> = (from..to.max(from))
        .map(|j| {
            columns
                .iter()
                .map(|(o, v)| v[(j - o) as usize])
                .sum::<f64>()
                / n
        })
        .collect();
    let t0 = t_ref + (from as f64 * 1e9 / rate).round() as i128;
    (t0, rate, values, resampled)
}

impl SignalFile for MeanFile<'_> {
    fn format_name(&self) -> String {
        self.inner.format_name()
    }

    fn start_ns(&self) -> Option<i128> {
        self.inner.start_ns()
    }

    fn properties(&self) -> Vec<(String, String)> {
        self.inner.properties()
    }

    fn signals(&self) -> &[SignalInfo] {
        &self.signals
    }

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let n_inner = self.inner.signals().len();
        let mut inner_wanted: Vec<usize> = Vec::new();
        let mut targets: Vec<Vec<Target>> = Vec::new();
        let mut add = |s: usize, t: Target| match inner_wanted.iter().position(|&w| w == s) {
            Some(k) => targets[k].push(t),
            None => {
                inner_wanted.push(s);
                targets.push(vec![t]);
            }
        };
        let mut means: Vec<(usize, &Mean)> = Vec::new();
        for (w, &s) in wanted.iter().enumerate() {
            if s < n_inner {
                add(s, Target::Direct(w));
                continue;
            }
            let mean = &self.means[s - n_inner];
            for (k, p) in mean.parts.iter().enumerate() {
                add(p.signal, Target::Part { m: means.len(), k });
            }
            means.push((w, mean));
        }
        let source = self.source.clone();
        let grids = means
            .iter()
            .map(|(_, m)| m.parts.iter().map(|_| ChannelGrid::new()).collect())
            .collect();
        let mut split = Split {
            source: &source,
            targets,
            grids,
            means,
            sink,
            scaled: Vec::new(),
        };
        let mut end = self.inner.read(&inner_wanted, &mut split)?;
        let Split {
            grids, means, sink, ..
        } = split;
        for ((w, mean), mut g) in means.into_iter().zip(grids) {
            for (p, grid) in mean.parts.iter().zip(&mut g) {
                grid.finish()
                    .map_err(|e| grid_error(&source, mean.channel, e, 0))?;
                if grid.total_len() == 0 {
                    return Err(IngestError::TooFewSamples {
                        file: source.clone(),
                        channel: format!(
                            "{} (its signal {})",
                            mean.channel.name(),
                            describe(&self.inner.signals()[p.signal])
                        ),
                        found: 0,
                    });
                }
            }
            let (t0, rate, values, resampled) = combine(&g);
            sink.piece(
                w,
                Piece::Block {
                    t_ns: t0,
                    rate_hz: rate,
                    values: &values,
                },
            )?;
            let words: Vec<&str> = mean.parts.iter().map(|p| p.words.as_str()).collect();
            let onto = if resampled.is_empty() {
                String::new()
            } else {
                format!(
                    "; the signals at {} Hz first resampled to {} Hz, the lowest",
                    resampled
                        .iter()
                        .map(|&r| map::trim_rate(r))
                        .collect::<Vec<_>>()
                        .join(", "),
                    map::trim_rate(rate)
                )
            };
            end.warnings.push(format!(
                "{} is the mean of {} signals, sample by sample: {}{onto}",
                mean.channel.name(),
                mean.parts.len(),
                words.join(", ")
            ));
        }
        Ok(end)
    }
}
