//! The deterministic route's figures, and the `estimate-track` figure.
//!
//! - `plots/det_overlay_g<i>_<group>.svg`: per group, one sequence's band-passed measured and
//!   simulated signals over the middle 5 s of its window, one panel per channel;
//! - `plots/det_transmissibility_g<i>_<group>.svg`: per group, |H1| of frame / axle-box with the
//!   model's |T|, and the coherence, for both pairs;
//! - `plots/det_alignment.svg`: the axle-box correlation against the chainage offset.

use super::plots::{Figure, FigurePlace, FigureRef, MEASURED_COLOR, channel_title, slug};
use super::{ReportError, ValidationReport};
use crate::plot::{self, Bar, Chart, HLine, PlotError, Series, Span, SpanKind, Style};
use bogieval_core::channel::CHANNELS;
use bogieval_deterministic::estimate::EstimatedTrack;
use bogieval_deterministic::transmissibility::MIN_COHERENCE;
use bogieval_deterministic::{DeterministicResult, Overlay};

const W: u32 = 1000;
const H: u32 = 700;
/// Colour of the simulated series (vermillion, the QN2 colour elsewhere: here the model).
const SIMULATED_COLOR: usize = 1;

fn overlay_path(i: usize, group: &str) -> String {
    format!("plots/det_overlay_g{}_{}.svg", i + 1, slug(group))
}

fn transmissibility_path(i: usize, group: &str) -> String {
    format!("plots/det_transmissibility_g{}_{}.svg", i + 1, slug(group))
}

const ALIGNMENT_PATH: &str = "plots/det_alignment.svg";

/// The groups of the transmissibility figures, in order.
fn tr_groups(d: &DeterministicResult) -> Vec<&str> {
    let mut g: Vec<&str> = Vec::new();
    for t in &d.transmissibility {
        if !g.contains(&t.group.as_str()) {
            g.push(&t.group);
        }
    }
    g
}

/// The figures [`figures`] draws, without drawing them.
pub fn figure_refs(r: &ValidationReport) -> Vec<FigureRef> {
    let Some(d) = &r.deterministic else {
        return Vec::new();
    };
    let mut out = vec![FigureRef {
        place: FigurePlace::Deterministic,
        path: ALIGNMENT_PATH.into(),
        title: "alignment".into(),
    }];
    for (i, o) in d.overlays.iter().enumerate() {
        out.push(FigureRef {
            place: FigurePlace::Deterministic,
            path: overlay_path(i, &o.group),
            title: format!("measured and simulated signals at {}", o.group),
        });
    }
    for (i, g) in tr_groups(d).into_iter().enumerate() {
        out.push(FigureRef {
            place: FigurePlace::Deterministic,
            path: transmissibility_path(i, g),
            title: format!("transmissibility at {g}"),
        });
    }
    out
}

fn err(what: &str) -> impl FnOnce(PlotError) -> ReportError + '_ {
    move |e| ReportError::render("SVG plots", format!("{what}: {e}"))
}

/// Every deterministic figure, in the order of [`figure_refs`].
pub fn figures(r: &ValidationReport) -> Result<Vec<Figure>, ReportError> {
    let Some(d) = &r.deterministic else {
        return Ok(Vec::new());
    };
    let mut out = vec![alignment_figure(d)?];
    for (i, o) in d.overlays.iter().enumerate() {
        out.push(overlay_figure(i, o, d)?);
    }
    for (i, g) in tr_groups(d).into_iter().enumerate() {
        out.push(transmissibility_figure(i, g, d)?);
    }
    Ok(out)
}

fn alignment_figure(d: &DeterministicResult) -> Result<Figure, ReportError> {
    let a = &d.alignment;
    let pts: Vec<(f64, f64)> = a
        .curve_offset_m
        .iter()
        .copied()
        .zip(a.curve_correlation.iter().copied())
        .collect();
    let chart = Chart::new(
        format!(
            "offset {:+.2} m, peak correlation {:.3}",
            a.offset_m, a.peak_correlation
        ),
        "chainage offset (m)",
        "correlation of axle-box signals",
    )
    .with_series(Series::new("measured vs simulated", pts, Style::Line).with_color(MEASURED_COLOR))
    .with_series(
        Series::new(
            if a.credible {
                "offset found"
            } else {
                "best match (not credible)"
            },
            vec![(a.offset_m, a.peak_correlation)],
            Style::Markers,
        )
        .with_color(SIMULATED_COLOR),
    )
    .with_hline(HLine {
        y: a.min_peak_correlation,
        label: format!("credible above {}", a.min_peak_correlation),
        dashed: true,
        color: Some(5),
    });
    let svg = plot::render_svg(&chart, W, 360).map_err(err("alignment"))?;
    Ok(Figure {
        path: ALIGNMENT_PATH.into(),
        caption: format!(
            "Correlation of measured and simulated axle-box signals (both axles, every sequence \
             on the geometry) against the offset added to the GPS chainage, m, searched over \
             +-{} m; the offset found is marked",
            a.window_m
        ),
        place: FigurePlace::Deterministic,
        svg,
    })
}

fn overlay_figure(i: usize, o: &Overlay, d: &DeterministicResult) -> Result<Figure, ReportError> {
    let seq = d.sequences.iter().find(|s| s.index == o.index);
    let charts: Vec<Chart> = CHANNELS
        .iter()
        .map(|&c| {
            let pts = |v: &[f64]| -> Vec<(f64, f64)> {
                o.t_s.iter().copied().zip(v.iter().copied()).collect()
            };
            let title = match seq {
                Some(s) => {
                    let m = s.channels.get(c);
                    format!(
                        "{}: correlation {:.3}, RMS {:+.1} %",
                        channel_title(c),
                        m.correlation,
                        m.rms_deviation_pct
                    )
                }
                None => channel_title(c).to_string(),
            };
            Chart::new(title, "time (s)", "band-passed acceleration (m/s²)")
                .with_series(
                    Series::new("measured", pts(o.measured_mps2.get(c)), Style::Line)
                        .with_color(MEASURED_COLOR),
                )
                .with_series(
                    Series::new(
                        "simulated on the geometry",
                        pts(o.simulated_mps2.get(c)),
                        Style::Dashed,
                    )
                    .with_color(SIMULATED_COLOR),
                )
        })
        .collect();
    let svg = plot::render_grid(&charts, 2, W, H)
        .map_err(err(&format!("overlay of group `{}`", o.group)))?;
    Ok(Figure {
        path: overlay_path(i, &o.group),
        caption: format!(
            "{}: sequence {}, the middle {} s of its window: measured and simulated \
             accelerations (m/s²), both band-passed alike, against time (s)",
            o.group,
            o.index,
            bogieval_deterministic::OVERLAY_S
        ),
        place: FigurePlace::Deterministic,
        svg,
    })
}

fn transmissibility_figure(
    i: usize,
    group: &str,
    d: &DeterministicResult,
) -> Result<Figure, ReportError> {
    let ts: Vec<_> = d
        .transmissibility
        .iter()
        .filter(|t| t.group == group)
        .collect();
    let mut charts = Vec::new();
    for t in &ts {
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            t.freq_hz.iter().copied().zip(v.iter().copied()).collect()
        };
        let span = Span {
            x0: t.band.lo_hz,
            x1: t.band.hi_hz,
            label: format!("band {:.2}-{:.2} Hz", t.band.lo_hz, t.band.hi_hz),
            kind: SpanKind::Accepted,
        };
        charts.push(
            Chart::new(
                format!("{} / {}: |H1| vs model", t.output, t.input),
                "frequency (Hz)",
                "transmissibility (-)",
            )
            .with_log_x(true)
            .with_log_y(true)
            .with_span(span.clone())
            .with_series(
                Series::new(
                    "measured (H1)",
                    pts(&t.measured_magnitude),
                    Style::LineMarkers,
                )
                .with_color(MEASURED_COLOR),
            )
            .with_series(
                Series::new("model", pts(&t.model_magnitude), Style::Dashed)
                    .with_color(SIMULATED_COLOR),
            ),
        );
    }
    for t in &ts {
        let pts: Vec<(f64, f64)> = t
            .freq_hz
            .iter()
            .copied()
            .zip(t.coherence.iter().copied())
            .collect();
        charts.push(
            Chart::new(
                format!("{} / {}: coherence", t.output, t.input),
                "frequency (Hz)",
                "coherence (-)",
            )
            .with_log_x(true)
            .with_y_range(0.0, 1.05)
            .with_span(Span {
                x0: t.band.lo_hz,
                x1: t.band.hi_hz,
                label: String::new(),
                kind: SpanKind::Accepted,
            })
            .with_series(
                Series::new("coherence", pts, Style::LineMarkers).with_color(MEASURED_COLOR),
            )
            .with_hline(HLine {
                y: MIN_COHERENCE,
                label: format!("{MIN_COHERENCE} (bins counted)"),
                dashed: true,
                color: Some(5),
            }),
        );
    }
    let svg = plot::render_grid(&charts, 2, W, H)
        .map_err(err(&format!("transmissibility of group `{group}`")))?;
    Ok(Figure {
        path: transmissibility_path(i, group),
        caption: format!(
            "{group}: frame / axle-box transmissibility from the measured signals (H1 = G_xy / \
             G_xx, Welch, pooled over the group's sequences) against the model's analytic one, \
             and the coherence, against frequency (Hz), log scales; the band shaded"
        ),
        place: FigurePlace::Deterministic,
        svg,
    })
}

/// The `estimate-track` figure: the profile, its PSD against ORE B176 at QN1 and QN2, and the
/// per-section standard deviations against the UIC limits.
pub fn estimate_figure(est: &EstimatedTrack) -> Result<String, PlotError> {
    let mut charts = Vec::new();
    // The profile, broken at gaps (a NaN between pieces).
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(est.chainage_m.len() + 8);
    for (k, (&x, &e)) in est.chainage_m.iter().zip(&est.level_m).enumerate() {
        if k > 0 && x - est.chainage_m[k - 1] > 1.5 * (est.chainage_m[1] - est.chainage_m[0]) {
            pts.push((x, f64::NAN));
        }
        pts.push((x, e * 1e3));
    }
    charts.push(
        Chart::new(
            format!("estimated level, {}", est.recording),
            "chainage (m)",
            "level (mm)",
        )
        .with_series(Series::new("", pts, Style::Line).with_color(MEASURED_COLOR)),
    );
    if let Some(p) = &est.psd {
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            p.wavenumber_rad_per_m
                .iter()
                .copied()
                .zip(v.iter().copied())
                .collect()
        };
        let mut c = Chart::new(
            "PSD of the level against ORE B176",
            "wavenumber Ω (rad/m)",
            "Φ (m²/(rad/m))",
        )
        .with_log_x(true)
        .with_log_y(true)
        .with_span(Span {
            x0: std::f64::consts::TAU / 120.0,
            x1: std::f64::consts::TAU / 3.0,
            label: "3-120 m".into(),
            kind: SpanKind::Accepted,
        })
        .with_series(
            Series::new(
                "estimate (Welch)",
                pts(&p.density_m2_per_rad_per_m),
                Style::Line,
            )
            .with_color(MEASURED_COLOR),
        );
        for r in &p.reference {
            c = c.with_series(
                Series::new(
                    format!("ORE B176, {} (σ {} mm)", r.quality, r.sigma_mm),
                    pts(&r.density_m2_per_rad_per_m),
                    Style::Dashed,
                )
                .with_color(match r.quality {
                    bogieval_core::config::Quality::QN1 => 0,
                    bogieval_core::config::Quality::QN2 => 1,
                }),
            );
        }
        charts.push(c);
    }
    if !est.sections.is_empty() {
        let bars = est
            .sections
            .iter()
            .map(|s| Bar {
                x: 0.5 * (s.from_m + s.to_m),
                height: s.sd_d1_mm,
                label: None,
            })
            .collect();
        let s0 = &est.sections[0];
        charts.push(
            Chart::new(
                "standard deviation per section, D1 (3-25 m)",
                "section centre (m)",
                "standard deviation (mm)",
            )
            .with_bars(bars, "estimate")
            .with_hline(HLine {
                y: s0.sigma_qn1_mm,
                label: format!("UIC QN1 {} mm ({})", s0.sigma_qn1_mm, s0.class_label),
                dashed: true,
                color: Some(0),
            })
            .with_hline(HLine {
                y: s0.sigma_qn2_mm,
                label: format!("UIC QN2 {} mm", s0.sigma_qn2_mm),
                dashed: true,
                color: Some(1),
            }),
        );
    }
    plot::render_grid(&charts, 1, W, 330 * charts.len() as u32)
}
