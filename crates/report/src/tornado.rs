//! Tornado plots of elasticities: per speed group and channel, one bar per parameter for the
//! [`BARS`] largest, sorted by size with the largest first, positive bars up and negative down
//! (a tornado chart stood on its side, so the parameter symbols read along the axis). The
//! elasticity is the % change of the simulated RMS per % change of the parameter. The track
//! amplitude `a_track` is left out: every RMS is proportional to it (elasticity 1 on every
//! channel), and its bar would flatten the others.

use super::ReportError;
use crate::plot::{self, Bar, Chart, HLine};
use bogieval_core::channel::{CHANNELS, PerChannel};

/// One speed group's elasticities: its name, speed and per parameter the symbol and the RMS
/// elasticity per channel.
pub struct TornadoGroup<'a> {
    pub group: &'a str,
    pub speed_kmh: f64,
    pub params: Vec<(&'a str, PerChannel<f64>)>,
}

/// The groups of a sensitivity run, with the RMS elasticity of each parameter.
pub fn groups_of(run: &bogieval_calibrate::sensitivity::SensitivityRun) -> Vec<TornadoGroup<'_>> {
    run.groups
        .iter()
        .map(|g| TornadoGroup {
            group: &g.group,
            speed_kmh: g.speed_kmh,
            params: run
                .params
                .iter()
                .zip(&g.elasticities)
                .map(|(p, e)| (p.symbol.as_str(), e.rms))
                .collect(),
        })
        .collect()
}

/// Bars per panel: the largest elasticities.
pub const BARS: usize = 6;

/// Width of a tornado figure, px: two panels a row, so every bar's symbol fits under it.
pub const WIDTH_PX: u32 = 1000;
/// Height of one row of two panels, px (a group takes two rows).
pub const ROW_PX: u32 = 260;

/// The panels: one per group and channel, row by row.
pub fn charts(groups: &[TornadoGroup]) -> Vec<Chart> {
    let mut out = Vec::new();
    for g in groups {
        for c in CHANNELS {
            let mut ps: Vec<(&str, f64)> = g
                .params
                .iter()
                .filter(|(s, _)| *s != bogieval_calibrate::Param::AmplitudeScale.symbol())
                .map(|(s, e)| (*s, *e.get(c)))
                .collect();
            ps.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            ps.truncate(BARS);
            let bars = ps
                .iter()
                .enumerate()
                .map(|(i, (s, e))| Bar {
                    x: (i + 1) as f64,
                    height: *e,
                    label: Some((*s).to_string()),
                })
                .collect();
            out.push(
                Chart::new(
                    format!("{c} at {:.0} km/h", g.speed_kmh),
                    "parameter",
                    "elasticity of RMS (%/%)",
                )
                .with_bars(bars, "")
                .with_hline(HLine {
                    y: 0.0,
                    label: String::new(),
                    dashed: false,
                    color: Some(6),
                }),
            );
        }
    }
    out
}

/// The whole figure as SVG; `None` without groups.
pub fn svg(groups: &[TornadoGroup]) -> Result<Option<String>, ReportError> {
    if groups.is_empty() {
        return Ok(None);
    }
    let h = (2 * ROW_PX * groups.len() as u32).min(plot::MAX_SIDE_PX);
    plot::render_grid(&charts(groups), 2, WIDTH_PX, h)
        .map(Some)
        .map_err(|e| ReportError::render("tornado plot", e))
}
