//! Tornado plots of elasticities: per speed group and channel, one bar per parameter, sorted by
//! size with the largest first, positive bars up and negative down (a tornado chart stood on
//! its side, so the parameter symbols read along the axis). The elasticity is the % change of
//! the simulated RMS per % change of the parameter.

use super::ReportError;
use crate::channel::{CHANNELS, PerChannel};
use crate::plot::{self, Bar, Chart, HLine};

/// One speed group's elasticities: its name, speed and per parameter the symbol and the RMS
/// elasticity per channel.
pub struct TornadoGroup<'a> {
    pub group: &'a str,
    pub speed_kmh: f64,
    pub params: Vec<(&'a str, PerChannel<f64>)>,
}

/// Width of a tornado figure, px; each group row is [`ROW_PX`] high.
pub const WIDTH_PX: u32 = 1200;
/// Height of one group's row of panels, px.
pub const ROW_PX: u32 = 300;

/// The panels: one per group and channel, row by row.
pub fn charts(groups: &[TornadoGroup]) -> Vec<Chart> {
    let mut out = Vec::new();
    for g in groups {
        for c in CHANNELS {
            let mut ps: Vec<(&str, f64)> = g.params.iter().map(|(s, e)| (*s, *e.get(c))).collect();
            ps.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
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
    let h = (ROW_PX * groups.len() as u32).min(plot::MAX_SIDE_PX);
    plot::render_grid(&charts(groups), 4, WIDTH_PX, h)
        .map(Some)
        .map_err(|e| ReportError::render("tornado plot", e))
}
