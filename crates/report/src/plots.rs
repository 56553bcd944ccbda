//! `plots/*.svg`: the report's figures, drawn with [`crate::plot`]. The HTML report inlines
//! the same drawings.
//!
//! - `plots/rms_g<i>_<group>.svg`: per group, the per-sequence RMS as bars with the measured
//!   mean and the simulated level means as lines, one panel per channel (the paper's
//!   Figs. 9-10); right of the bars, the measured mean with its 95 % interval from the
//!   predictive check.
//! - `plots/rms_vs_speed.svg`: simulated RMS against speed per level, with each group's
//!   measured mean and its 95 % interval (at the group's speed + 1 km/h) and min-max range
//!   (at - 1 km/h), one panel per channel (the paper's Fig. 6 with the measurements).
//! - `plots/speed_f<i>_<stem>.svg`: speed over time per file (named by the file's stem, `<i>`
//!   its place in the campaign), detected sequences shaded, rejected windows hatched.
//! - `plots/psd_g<i>_<group>.svg`: measured and simulated PSD per channel of a group, log-log,
//!   the analysis band shaded.
//! - `plots/tornado_failed_groups.svg`: when the validation failed, the elasticities of the
//!   failed groups' simulated RMS to each parameter ([`super::explain`]).
//!
//! - with a track geometry, the deterministic route's figures (see
//!   [`super::deterministic_plots`]).
//!
//! A figure whose inputs are empty is left out.

use super::{OutputFile, ReportError, ReportFormat, ValidationReport};
use crate::plot::{self, Bar, Chart, ErrorBar, HLine, Series, Span, SpanKind, Style};
use bogieval_compare::GroupComparison;
use bogieval_core::channel::{CHANNELS, Channel};
use bogieval_core::config::Quality;

/// Where a figure goes in the HTML report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigurePlace {
    /// After the table of group `i` (index into `comparison.groups`).
    Group(usize),
    /// In the RMS-against-speed overview.
    Overview,
    /// With the input files (speed over time).
    Inputs,
    /// In the "what would explain it" section of a failed validation (the tornado plot).
    Explain,
    /// In the deterministic comparison's section.
    Deterministic,
}

/// One drawn figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Path in the report folder (`plots/...svg`).
    pub path: String,
    /// One-line caption, units included.
    pub caption: String,
    pub place: FigurePlace,
    /// The standalone SVG document.
    pub svg: String,
}

/// The SVG plots, `plots/*.svg`.
pub struct PlotFiles;

impl ReportFormat for PlotFiles {
    fn name(&self) -> &str {
        "SVG plots"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Ok(figures(r)?
            .into_iter()
            .map(|f| OutputFile {
                path: f.path,
                bytes: f.svg.into_bytes(),
            })
            .collect())
    }
}

const GRID_W: u32 = 1000;
const GRID_H: u32 = 700;
const WIDE_W: u32 = 1000;
const WIDE_H: u32 = 360;
const RMS_LABEL: &str = "RMS acceleration (m/s²)";

/// Palette indices: measured in black (it must stand out on the sky-blue bars), QN1 blue,
/// QN2 vermillion, in every figure.
pub(super) const MEASURED_COLOR: usize = 6;
/// The measured min-max range beside the interval: bluish green, apart from the levels'
/// blue and vermillion and the interval's black.
const RANGE_COLOR: usize = 2;
fn level_color(q: Quality) -> usize {
    match q {
        Quality::QN1 => 0,
        Quality::QN2 => 1,
    }
}

fn plot_err(what: &str) -> impl FnOnce(plot::PlotError) -> ReportError + '_ {
    move |e| ReportError::render("SVG plots", format!("{what}: {e}"))
}

/// A file-name-safe form of a label ("117 km/h" -> "117_km_h").
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for ch in s.chars() {
        if ch.is_ascii_alphanumeric() || ch == '-' {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    let t = out.trim_end_matches('_');
    let t: String = t.chars().take(40).collect();
    if t.is_empty() { "x".into() } else { t }
}

pub(super) fn channel_title(c: Channel) -> &'static str {
    match c {
        Channel::Axle1 => "axle-box 1",
        Channel::Axle2 => "axle-box 2",
        Channel::Frame1 => "frame above axle 1",
        Channel::Frame2 => "frame above axle 2",
    }
}

fn rms_path(i: usize, label: &str) -> String {
    format!("plots/rms_g{}_{}.svg", i + 1, slug(label))
}

fn psd_path(i: usize, label: &str) -> String {
    format!("plots/psd_g{}_{}.svg", i + 1, slug(label))
}

const RMS_VS_SPEED_PATH: &str = "plots/rms_vs_speed.svg";

/// The file's stem names its speed plot (`speed_f1_demo-run1.svg` for
/// `recordings/demo/demo-run1.mcap`), not its whole path, which filled the 40 characters of a
/// slug with folder names. The index `f<i>` keeps two files of the same stem apart.
fn speed_path(i: usize, file: &str) -> String {
    let stem = std::path::Path::new(file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(file);
    format!("plots/speed_f{}_{}.svg", i + 1, slug(stem))
}

fn has_psd(g: &GroupComparison, r: &ValidationReport) -> bool {
    r.plots.psds.iter().any(|p| p.group == g.label)
}

/// A figure's place, path and short title, without drawing it (for the Markdown report's
/// links). Lists exactly the figures [`figures`] draws, in the same order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureRef {
    pub place: FigurePlace,
    pub path: String,
    pub title: String,
}

/// The figures [`figures`] would draw, without drawing them.
pub fn figure_refs(r: &ValidationReport) -> Vec<FigureRef> {
    let mut out = Vec::new();
    for (i, g) in r.comparison.groups.iter().enumerate() {
        out.push(FigureRef {
            place: FigurePlace::Group(i),
            path: rms_path(i, &g.label),
            title: format!("RMS per sequence at {}", g.label),
        });
        if has_psd(g, r) {
            out.push(FigureRef {
                place: FigurePlace::Group(i),
                path: psd_path(i, &g.label),
                title: format!("PSD at {}", g.label),
            });
        }
    }
    if !(r.plots.rms_curves.is_empty() && r.comparison.groups.is_empty()) {
        out.push(FigureRef {
            place: FigurePlace::Overview,
            path: RMS_VS_SPEED_PATH.into(),
            title: "RMS against speed".into(),
        });
    }
    if r.explanation.as_ref().is_some_and(|e| !e.groups.is_empty()) {
        out.push(FigureRef {
            place: FigurePlace::Explain,
            path: super::explain::TORNADO_PATH.into(),
            title: "elasticities of the failed groups".into(),
        });
    }
    for (i, p) in r.plots.speed_profiles.iter().enumerate() {
        out.push(FigureRef {
            place: FigurePlace::Inputs,
            path: speed_path(i, &p.file),
            title: format!("speed over time, {}", p.file),
        });
    }
    out.extend(super::deterministic_plots::figure_refs(r));
    out
}

/// Every figure of the report, in a stable order.
pub fn figures(r: &ValidationReport) -> Result<Vec<Figure>, ReportError> {
    let mut out = Vec::new();
    for (i, g) in r.comparison.groups.iter().enumerate() {
        out.push(rms_bars(i, g)?);
        if let Some(f) = psd_figure(i, g, r)? {
            out.push(f);
        }
    }
    if let Some(f) = rms_vs_speed(r)? {
        out.push(f);
    }
    if let Some(f) = super::explain::figure(r)? {
        out.push(f);
    }
    for (i, p) in r.plots.speed_profiles.iter().enumerate() {
        out.push(speed_figure(i, p, r)?);
    }
    out.extend(super::deterministic_plots::figures(r)?);
    Ok(out)
}

fn rms_bars(i: usize, g: &GroupComparison) -> Result<Figure, ReportError> {
    // The channels the group judges (a channel not recorded has no bars).
    let charts: Vec<Chart> = CHANNELS
        .iter()
        .filter(|&&c| g.try_channel(c).is_some())
        .map(|&c| {
            let ch = g.channel(c);
            let bars = g
                .sequences
                .iter()
                .enumerate()
                .map(|(k, s)| Bar {
                    x: (k + 1) as f64,
                    height: *s.rms_mps2.get(c),
                    label: Some((k + 1).to_string()),
                })
                .collect();
            let mut chart = Chart::new(
                format!("{} at {:.0} km/h", channel_title(c), g.speed_kmh),
                "sequence",
                RMS_LABEL,
            )
            .with_bars(bars, "measured sequences")
            .with_hline(HLine {
                y: ch.measured.mean_mps2,
                label: format!("measured mean {:.2} m/s²", ch.measured.mean_mps2),
                dashed: false,
                color: Some(MEASURED_COLOR),
            });
            if let Some([lo, hi]) = ch.mean_ci95_mps2 {
                // Room for the interval right of the last bar.
                let n = g.sequences.len() as f64;
                chart = chart.with_x_range(0.4, n + 1.6).with_error_bar(ErrorBar {
                    x: n + 1.0,
                    lo,
                    hi,
                    mid: Some(ch.measured.mean_mps2),
                    label: format!("95 % interval of the mean {lo:.2}-{hi:.2} m/s²"),
                    color: Some(MEASURED_COLOR),
                });
            }
            for l in &ch.levels {
                chart = chart.with_hline(HLine {
                    y: l.simulated.mean_mps2,
                    label: format!(
                        "{} simulated {:.2} m/s² ({:+.1} %)",
                        l.quality, l.simulated.mean_mps2, l.deviation_pct
                    ),
                    dashed: true,
                    color: Some(level_color(l.quality)),
                });
            }
            chart
        })
        .collect();
    let svg = plot::render_grid(&charts, 2, GRID_W, GRID_H)
        .map_err(plot_err(&format!("RMS bars of group `{}`", g.label)))?;
    Ok(Figure {
        path: rms_path(i, &g.label),
        caption: format!(
            "{}: RMS of each of the {} sequences (bars, m/s²), their mean with its 95 % interval (right of the bars; predictive check, neighbouring sequences share track) and the simulated level means",
            g.label, g.n_sequences
        ),
        place: FigurePlace::Group(i),
        svg,
    })
}

fn psd_figure(
    i: usize,
    g: &GroupComparison,
    r: &ValidationReport,
) -> Result<Option<Figure>, ReportError> {
    if !has_psd(g, r) {
        return Ok(None);
    }
    let psds: Vec<_> = r.plots.psds.iter().filter(|p| p.group == g.label).collect();
    let charts: Vec<Chart> = CHANNELS
        .iter()
        .filter(|c| !g.not_recorded.contains(c))
        .filter_map(|&c| psds.iter().find(|p| p.channel == c).map(|p| (c, p)))
        .map(|(c, p)| {
            let pts = |s: &super::Spectrum| -> Vec<(f64, f64)> {
                s.freq_hz
                    .iter()
                    .copied()
                    .zip(s.density_mps2sq_per_hz.iter().copied())
                    .collect()
            };
            let mut chart = Chart::new(
                format!("{} at {:.0} km/h", channel_title(c), g.speed_kmh),
                "frequency (Hz)",
                "PSD ((m/s²)²/Hz)",
            )
            .with_log_x(true)
            .with_log_y(true)
            .with_span(Span {
                x0: g.band.lo_hz,
                x1: g.band.hi_hz,
                label: format!("band {:.2}-{:.2} Hz", g.band.lo_hz, g.band.hi_hz),
                kind: SpanKind::Accepted,
            })
            .with_series(
                Series::new(
                    "measured (Welch, mean of sequences)",
                    pts(&p.measured),
                    Style::Line,
                )
                .with_color(MEASURED_COLOR),
            );
            for l in &p.simulated {
                chart = chart.with_series(
                    Series::new(
                        format!("{} simulated", l.quality),
                        pts(&l.spectrum),
                        Style::Dashed,
                    )
                    .with_color(level_color(l.quality)),
                );
            }
            chart
        })
        .collect();
    if charts.is_empty() {
        return Ok(None);
    }
    let svg = plot::render_grid(&charts, 2, GRID_W, GRID_H)
        .map_err(plot_err(&format!("PSD of group `{}`", g.label)))?;
    Ok(Some(Figure {
        path: psd_path(i, &g.label),
        caption: format!(
            "{}: measured and simulated power spectral density ((m/s²)²/Hz) against frequency (Hz), log-log; the analysis band shaded",
            g.label
        ),
        place: FigurePlace::Group(i),
        svg,
    }))
}

fn rms_vs_speed(r: &ValidationReport) -> Result<Option<Figure>, ReportError> {
    let groups = &r.comparison.groups;
    if r.plots.rms_curves.is_empty() && groups.is_empty() {
        return Ok(None);
    }
    let charts: Vec<Chart> = CHANNELS
        .iter()
        .map(|&c| {
            let mut chart = Chart::new(channel_title(c), "speed (km/h)", RMS_LABEL);
            for curve in &r.plots.rms_curves {
                let pts = curve
                    .speed_kmh
                    .iter()
                    .copied()
                    .zip(curve.rms_mps2.get(c).iter().copied())
                    .collect();
                chart = chart.with_series(
                    Series::new(format!("{} simulated", curve.quality), pts, Style::Line)
                        .with_color(level_color(curve.quality)),
                );
            }
            for g in groups {
                let Some(ch) = g.try_channel(c) else {
                    continue;
                };
                let m = &ch.measured;
                let has_ci = ch.mean_ci95_mps2.is_some();
                chart = chart.with_error_bar(ErrorBar {
                    x: g.speed_kmh - if has_ci { 1.0 } else { 0.0 },
                    lo: m.min_mps2,
                    hi: m.max_mps2,
                    mid: Some(m.mean_mps2),
                    label: "measured mean and min-max range".into(),
                    color: Some(RANGE_COLOR),
                });
                if let Some([lo, hi]) = ch.mean_ci95_mps2 {
                    chart = chart.with_error_bar(ErrorBar {
                        x: g.speed_kmh + 1.0,
                        lo,
                        hi,
                        mid: Some(m.mean_mps2),
                        label: "measured mean and its 95 % interval".into(),
                        color: Some(MEASURED_COLOR),
                    });
                }
            }
            chart
        })
        .collect();
    let svg =
        plot::render_grid(&charts, 2, GRID_W, GRID_H).map_err(plot_err("RMS against speed"))?;
    Ok(Some(Figure {
        path: RMS_VS_SPEED_PATH.into(),
        caption: "RMS acceleration (m/s²) against speed (km/h): simulated curves per level; each measured group's mean with its 95 % interval (black, right) and its min-max range (green, left)".into(),
        place: FigurePlace::Overview,
        svg,
    }))
}

fn speed_figure(
    i: usize,
    p: &super::SpeedProfile,
    r: &ValidationReport,
) -> Result<Figure, ReportError> {
    let pts = p
        .t_s
        .iter()
        .copied()
        .zip(p.speed_kmh.iter().copied())
        .collect();
    let mut chart = Chart::new(p.file.clone(), "time (s)", "speed (km/h)")
        .with_series(Series::new("GPS speed", pts, Style::Line).with_color(MEASURED_COLOR));
    // Contiguous sequences merge into one shaded stretch; a marker per sequence (at its middle
    // and mean speed) keeps them countable.
    let marks: Vec<(f64, f64)> = r
        .sequences
        .iter()
        .filter(|s| s.file == p.file)
        .map(|s| (0.5 * (s.t_start_s + s.t_end_s), s.speed_kmh))
        .collect();
    if !marks.is_empty() {
        chart = chart.with_series(
            Series::new("sequence (middle, mean speed)", marks, Style::Markers).with_color(1),
        );
    }
    for s in r.sequences.iter().filter(|s| s.file == p.file) {
        chart = chart.with_span(Span {
            x0: s.t_start_s,
            x1: s.t_end_s,
            label: "detected sequence".into(),
            kind: SpanKind::Accepted,
        });
    }
    for w in r.rejected.iter().filter(|w| w.file == p.file) {
        chart = chart.with_span(Span {
            x0: w.t_start_s,
            x1: w.t_end_s,
            label: "rejected window".into(),
            kind: SpanKind::Rejected,
        });
    }
    let svg = plot::render_svg(&chart, WIDE_W, WIDE_H)
        .map_err(plot_err(&format!("speed profile of `{}`", p.file)))?;
    Ok(Figure {
        path: speed_path(i, &p.file),
        caption: format!(
            "{}: speed (km/h) over time (s), detected sequences shaded (one marker each), rejected windows hatched",
            p.file
        ),
        place: FigurePlace::Inputs,
        svg,
    })
}

#[cfg(test)]
mod tests {
    use super::{slug, speed_path};

    #[test]
    fn speed_plots_are_named_by_the_file_stem() {
        assert_eq!(
            speed_path(0, "recordings/demo/demo-run1.mcap"),
            "plots/speed_f1_demo-run1.svg"
        );
        assert_eq!(
            speed_path(1, "/work/main/fixtures/degraded-qn2-x1.5.mcap"),
            "plots/speed_f2_degraded-qn2-x1_5.svg"
        );
        // The same stem in two folders: two names.
        assert_ne!(speed_path(0, "a/run.mcap"), speed_path(1, "b/run.mcap"));
        assert_eq!(speed_path(2, "run"), "plots/speed_f3_run.svg");
    }

    #[test]
    fn slugs_are_file_name_safe() {
        assert_eq!(slug("117 km/h"), "117_km_h");
        assert_eq!(slug("run_2 <b>&\"x\"|*'.csv"), "run_2_b_x_csv");
        assert_eq!(slug("///"), "x");
    }
}
