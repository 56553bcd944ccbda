//! Panel layout in pixels: title, plot rectangle, tick positions and labels, axis labels.
//!
//! There are no font metrics in an SVG written without fontconfig, so text widths are
//! estimated (`text_w`: 0.6 em per character, a little wide for sans-serif digits) and every
//! margin is derived from those estimates: the left margin from the widest y tick label, the
//! number of x ticks from the widest x tick label.

use super::Chart;
use super::scale::{Scale, Tick, ticks};

/// Rendered font sizes, px. (plotters' SVG backend writes `font-size` = requested / 1.24;
/// [`font_request`] compensates.)
pub(crate) const TITLE_PX: f64 = 15.0;
pub(crate) const LABEL_PX: f64 = 13.0;
pub(crate) const TICK_PX: f64 = 12.0;
pub(crate) const LEGEND_PX: f64 = 12.0;
/// Outer margin of a panel, px.
pub(crate) const MARGIN: i32 = 8;
/// Tick mark length (outwards), px.
pub(crate) const TICK_LEN: i32 = 5;
/// Gap between a tick mark and its label, px.
const TICK_GAP: i32 = 3;

/// The size to ask plotters for so that the SVG says `font-size="px"`.
pub(crate) fn font_request(px: f64) -> f64 {
    px * 1.24
}

/// Estimated width of `s` in px at font size `px`.
pub(crate) fn text_w(s: &str, px: f64) -> f64 {
    s.chars().count() as f64 * px * 0.6
}

/// The largest font size up to `px` (at least 8 px) at which `s` fits in `avail` px.
pub(crate) fn fit_font(s: &str, px: f64, avail: f64) -> f64 {
    let w = text_w(s, px);
    if w <= avail || w == 0.0 {
        px
    } else {
        (px * avail / w).max(8.0)
    }
}

/// A pixel rectangle, panel-relative: left, top, right, bottom (y grows downwards).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub l: i32,
    pub t: i32,
    pub r: i32,
    pub b: i32,
}

impl Rect {
    /// Pixel x of plot fraction `f` (0 left, 1 right).
    pub fn fx(&self, f: f64) -> f64 {
        self.l as f64 + f * (self.r - self.l) as f64
    }
    /// Pixel y of plot fraction `f` (0 bottom, 1 top).
    pub fn fy(&self, f: f64) -> f64 {
        self.b as f64 - f * (self.b - self.t) as f64
    }
}

/// Where everything but the data goes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Frame {
    pub plot: Rect,
    pub title_px: f64,
    pub label_px: f64,
    pub y_label_px: f64,
    /// Ticks with their plot fraction.
    pub x_ticks: Vec<(f64, Tick)>,
    pub y_ticks: Vec<(f64, Tick)>,
    /// Top of the x axis label, px.
    pub x_label_y: i32,
    /// Top of the space below the axis label (for a legend), px.
    pub below_y: i32,
}

fn with_frac(scale: &Scale, t: Vec<Tick>) -> Vec<(f64, Tick)> {
    t.into_iter()
        .map(|t| (scale.frac(t.value), t))
        .filter(|(f, _)| (-1e-9..=1.0 + 1e-9).contains(f))
        .collect()
}

fn widest(t: &[(f64, Tick)]) -> f64 {
    t.iter()
        .filter_map(|(_, t)| t.label.as_deref())
        .map(|l| text_w(l, TICK_PX))
        .fold(0.0, f64::max)
}

/// Category ticks from the bar labels: every k-th bar so that labels do not overlap; `None`
/// when some bar has no label or the axis is logarithmic.
fn category_ticks(chart: &Chart, sx: &Scale, plot_w: f64) -> Option<Vec<(f64, Tick)>> {
    if chart.bars.is_empty() || sx.log || chart.bars.iter().any(|b| b.label.is_none()) {
        return None;
    }
    let mut bars: Vec<(f64, &str)> = chart
        .bars
        .iter()
        .filter(|b| sx.accepts(b.x))
        .map(|b| (b.x, b.label.as_deref().unwrap_or("")))
        .collect();
    bars.sort_by(|a, b| a.0.total_cmp(&b.0));
    bars.dedup_by(|a, b| a.0 == b.0);
    let spacing_px = 2.0 * super::geom::bar_half_spacing(chart, false) / (sx.hi - sx.lo) * plot_w;
    let w = bars
        .iter()
        .map(|(_, l)| text_w(l, TICK_PX))
        .fold(0.0, f64::max);
    let k = ((w + 8.0) / spacing_px.max(1e-9)).ceil().max(1.0) as usize;
    let t = bars
        .into_iter()
        .step_by(k)
        .map(|(x, l)| Tick {
            value: x,
            label: Some(l.to_string()),
        })
        .collect();
    Some(with_frac(sx, t))
}

/// Minor log ticks (2..9 per decade) only where a decade gets enough room to show them.
fn minor_ok(s: &Scale, len_px: i32) -> bool {
    s.log && len_px as f64 / (s.hi / s.lo).log10() >= 90.0
}

/// Lay out a panel of `w` x `h` px, leaving `below_h` px under the x axis label for a legend
/// and at least `min_left` px left of the plot (so that panels of a grid column line up).
/// Returns the plot size it would leave when that is too small.
pub(crate) fn frame(
    chart: &Chart,
    sx: &Scale,
    sy: &Scale,
    w: u32,
    h: u32,
    below_h: i32,
    min_left: i32,
) -> Result<Frame, (i32, i32)> {
    let (w, h) = (w as i32, h as i32);
    let title_px = fit_font(&chart.title, TITLE_PX, (w - 2 * MARGIN) as f64);
    let top = if chart.title.is_empty() {
        MARGIN + 6
    } else {
        MARGIN + (title_px * 1.3).ceil() as i32 + 6
    };
    let label_px = fit_font(&chart.x_label, LABEL_PX, (w - 2 * MARGIN) as f64);
    let x_label_h = if chart.x_label.is_empty() {
        0
    } else {
        4 + (label_px * 1.3).ceil() as i32
    };
    let tick_label_h = (TICK_PX * 1.3).ceil() as i32;
    let bottom = TICK_LEN + TICK_GAP + tick_label_h + x_label_h + MARGIN + below_h;
    let plot_h = h - top - bottom;
    if plot_h < 30 {
        return Err((w - 2 * MARGIN, plot_h));
    }

    let y_ticks = with_frac(
        sy,
        ticks(sy, (plot_h / 32) as usize, false, minor_ok(sy, plot_h)),
    );
    let y_label_px = fit_font(&chart.y_label, LABEL_PX, plot_h as f64);
    let y_label_w = if chart.y_label.is_empty() {
        0
    } else {
        (y_label_px * 1.3).ceil() as i32 + 6
    };
    let left =
        (MARGIN + y_label_w + widest(&y_ticks).ceil() as i32 + TICK_GAP + TICK_LEN).max(min_left);

    let integer = !chart.bars.is_empty();
    let mut right = MARGIN + 10;
    let mut x_ticks = Vec::new();
    for _ in 0..2 {
        let plot_w = w - left - right;
        if plot_w < 40 {
            return Err((plot_w, plot_h));
        }
        x_ticks = match category_ticks(chart, sx, plot_w as f64) {
            Some(t) => t,
            None => {
                let mut n = (plot_w / 80).max(2) as usize;
                let mut t = with_frac(sx, ticks(sx, n, integer, minor_ok(sx, plot_w)));
                // Fewer ticks until the widest label fits with room to spare.
                for _ in 0..6 {
                    let majors = t.iter().filter(|(_, t)| t.label.is_some()).count();
                    if majors <= 2 || (widest(&t) + 14.0) * majors as f64 <= plot_w as f64 {
                        break;
                    }
                    n = (n * 2 / 3).max(2);
                    t = with_frac(sx, ticks(sx, n, integer, minor_ok(sx, plot_w)));
                }
                t
            }
        };
        // A label centred on the right end must not leave the panel.
        let need = MARGIN + (widest(&x_ticks) / 2.0).ceil() as i32;
        if need <= right {
            break;
        }
        right = need;
    }
    let plot = Rect {
        l: left,
        t: top,
        r: w - right,
        b: h - bottom,
    };
    if plot.r - plot.l < 40 {
        return Err((plot.r - plot.l, plot_h));
    }
    let x_label_y = plot.b + TICK_LEN + TICK_GAP + tick_label_h + 4;
    Ok(Frame {
        plot,
        title_px,
        label_px,
        y_label_px,
        x_ticks,
        y_ticks,
        x_label_y,
        below_y: x_label_y + x_label_h,
    })
}

/// Pixel y (panel-relative) of the top of tick labels below the plot.
pub(crate) fn x_tick_label_y(plot: &Rect) -> i32 {
    plot.b + TICK_LEN + TICK_GAP
}

/// Pixel x of the right edge of y tick labels.
pub(crate) fn y_tick_label_x(plot: &Rect) -> i32 {
    plot.l - TICK_LEN - TICK_GAP
}
