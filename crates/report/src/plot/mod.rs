//! Small SVG charts: data in, a standalone SVG string out.
//!
//! This module knows nothing about bogieval's other modules: callers turn their results into a
//! [`Chart`] (lines, markers, category bars, horizontal reference lines, shaded x spans, vertical
//! error bars) and get back SVG text to write to a file or inline into HTML. Drawing goes
//! through `plotters`' SVG backend; the layout (margins, ticks, legend) is computed here so it
//! is predictable without font metrics.
//!
//! # Conventions
//! - **Units live in the labels.** Values are plain `f64` in whatever unit the caller chose;
//!   `x_label`/`y_label` say which, e.g. `"speed (km/h)"`, `"RMS acceleration (m/s²)"`.
//! - **Bad points are skipped, never fatal.** NaN, ±inf and values beyond ±1e300 are dropped;
//!   on a log axis every non-positive value is dropped too. A line series breaks at a dropped
//!   point (a gap), it does not bridge it. Error bars on a log y axis with a non-positive `lo`
//!   are clipped at the bottom of the axis; hlines, bars and spans follow the same rule
//!   (dropped when they cannot be placed, clipped when they partly can).
//! - **Ranges.** Automatic ranges cover every drawable value with a little padding; the y axis
//!   starts at zero when the chart has bars (linear axis); degenerate data (one point, all
//!   values equal) gets a range around the value; no data at all gets 0..1 (1..10 on a log
//!   axis) and a "no data" note. Explicit ranges must be finite with `lo < hi` (and `lo > 0` on
//!   a log axis) or [`render_svg`] returns [`PlotError::InvalidRange`]; data outside them is
//!   clipped at the frame.
//! - **Long lines are downsampled** to about two points per pixel column with
//!   [`downsample_minmax`] (each bucket keeps its lowest and highest point), so a 40 000-point
//!   track keeps its peaks and the SVG stays small.
//! - **Colours** are indices into the Okabe-Ito palette ([`palette`]), safe for the common
//!   colour-vision deficiencies; markers also change shape with the colour index. `None` takes
//!   the next palette colour in drawing order (series, then hlines, then error bars).
//! - **Legend** whenever the chart has two or more distinct labelled items (items with an empty
//!   label get no entry; items sharing label and look share one). It goes into a plot corner
//!   that no data crosses, else below the x axis.
//! - **Output** starts with `<svg`, carries `width`, `height` and `viewBox` (so it scales when
//!   inlined), and is byte-for-byte deterministic for the same input.
//!
//! # Example
//! ```
//! use bogieval_report::plot::{Chart, HLine, Series, Style, render_svg};
//!
//! let simulated: Vec<(f64, f64)> = (5..=14).map(|v| {
//!     let v = 10.0 * v as f64;
//!     (v, 1.4 * (v / 137.0).powf(1.8))
//! }).collect();
//! let chart = Chart::new("axle 1", "speed (km/h)", "RMS acceleration (m/s²)")
//!     .with_series(Series::new("simulated QN2", simulated, Style::Line))
//!     .with_hline(HLine { y: 0.96, label: "measured mean, 117 km/h".into(), dashed: true, color: None });
//! let svg = render_svg(&chart, 800, 500)?;
//! assert!(svg.starts_with("<svg") && svg.contains("simulated QN2"));
//! # Ok::<(), bogieval_report::plot::PlotError>(())
//! ```

mod draw;
mod geom;
mod layout;
mod legend;
pub mod palette;
mod scale;

pub use geom::downsample_minmax;

use plotters::prelude::*;
use thiserror::Error;

/// Why a chart could not be drawn. Degenerate data is not an error (it is drawn as best it
/// can be); these are caller mistakes.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlotError {
    /// An explicit axis range that cannot be drawn.
    #[error("{axis} range {lo}..{hi}: {reason}")]
    InvalidRange {
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// Requested lower bound.
        lo: f64,
        /// Requested upper bound.
        hi: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The canvas (or one grid panel) leaves no room for the plot area.
    #[error(
        "panel of {width_px}x{height_px} px is too small for title, axes and legend (plot area would be {plot_w_px}x{plot_h_px} px, need at least 40x30 px)"
    )]
    TooSmall {
        /// Panel width, px.
        width_px: u32,
        /// Panel height, px.
        height_px: u32,
        /// Width left for the plot area, px (may be negative).
        plot_w_px: i32,
        /// Height left for the plot area, px (may be negative).
        plot_h_px: i32,
    },
    /// A canvas side beyond [`MAX_SIDE_PX`] (a unit mix-up, not a chart).
    #[error("canvas of {width_px}x{height_px} px is too large: at most {MAX_SIDE_PX} px a side")]
    TooLarge {
        /// Requested width, px.
        width_px: u32,
        /// Requested height, px.
        height_px: u32,
    },
    /// [`render_grid`] was called with no charts or zero columns.
    #[error("grid of {panels} panels in {cols} columns: need at least one panel and one column")]
    EmptyGrid {
        /// Number of charts passed.
        panels: usize,
        /// Number of columns requested.
        cols: usize,
    },
    /// The plotters backend reported an error (not expected for the in-memory SVG backend).
    #[error("SVG drawing failed: {0}")]
    Backend(String),
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Solid line through the points in order.
    #[default]
    Line,
    /// Dashed line through the points in order.
    Dashed,
    /// One marker per point, no line.
    Markers,
    /// Solid line with a marker at every point (use for short series).
    LineMarkers,
}

/// One named set of (x, y) points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// Points in the chart's x and y units, drawn in this order.
    pub points: Vec<(f64, f64)>,
    /// Line, dashed line, markers or both.
    pub style: Style,
    /// Palette index ([`palette::color`]); `None` for the next automatic colour.
    pub color: Option<usize>,
}

impl Series {
    /// A series with the given label, points and style and an automatic colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Series {
            label: label.into(),
            points,
            style,
            color: None,
        }
    }

    /// Set the palette index.
    pub fn with_color(mut self, color: usize) -> Self {
        self.color = Some(color);
        self
    }
}

/// One category bar from the axis base (0 on a linear axis) to `height`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Bar {
    /// Category position on the x axis, e.g. the sequence index. Bars are 80 % as wide as the
    /// smallest spacing between bar positions (1 when there is a single bar).
    pub x: f64,
    /// Bar top in y units (negative bars hang down from 0).
    pub height: f64,
    /// Tick label under the bar, e.g. the sequence number. Used as the x tick labels when
    /// every bar has one (every k-th bar if they would overlap); numeric ticks otherwise.
    pub label: Option<String>,
}

/// A horizontal reference line across the whole plot (a measured mean, a simulated level).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HLine {
    /// Height in y units.
    pub y: f64,
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Palette index; `None` for the next automatic colour.
    pub color: Option<usize>,
}

/// Whether a [`Span`] marks something kept or something thrown away.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpanKind {
    /// Light green fill (a detected sequence).
    #[default]
    Accepted,
    /// Light vermillion fill with diagonal hatching (a rejected window).
    Rejected,
}

/// A shaded vertical band over the x interval `x0..x1`, full plot height, behind the data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Span {
    /// Start in x units.
    pub x0: f64,
    /// End in x units (the order of `x0` and `x1` does not matter).
    pub x1: f64,
    /// Legend text. Spans with the same label and kind share one legend entry, so give all
    /// accepted spans one label ("detected sequence") rather than one each.
    pub label: String,
    /// Accepted or rejected.
    pub kind: SpanKind,
}

/// A vertical error bar from `lo` to `hi` at `x`, with caps and an optional centre marker.
/// Several bars at one x (four channels at one measured speed) overlap: offset their `x` by a
/// little (e.g. ±1 km/h) to show them side by side.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ErrorBar {
    /// Position in x units.
    pub x: f64,
    /// Bottom in y units (e.g. the group minimum).
    pub lo: f64,
    /// Top in y units (e.g. the group maximum).
    pub hi: f64,
    /// Centre marker in y units (e.g. the group mean); `None` for none.
    pub mid: Option<f64>,
    /// Legend text; error bars sharing label and colour share one entry.
    pub label: String,
    /// Palette index; `None` for the next automatic colour.
    pub color: Option<usize>,
}

/// Everything one panel shows. Build it with [`Chart::new`] and the `with_*` methods, or fill
/// the public fields directly.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    /// Panel title, above the plot; empty for none.
    pub title: String,
    /// X axis label with its unit, e.g. `"distance x (m)"`.
    pub x_label: String,
    /// Y axis label with its unit, e.g. `"vertical alignment η (mm)"`.
    pub y_label: String,
    /// Lines and markers, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Category bars, drawn behind lines and markers.
    pub bars: Vec<Bar>,
    /// Legend text for the bars as a whole (e.g. "measured sequences"); empty for none.
    pub bars_label: String,
    /// Horizontal reference lines, drawn over the bars.
    pub hlines: Vec<HLine>,
    /// Shaded x intervals, drawn behind everything.
    pub spans: Vec<Span>,
    /// Vertical error bars, drawn under the series.
    pub error_bars: Vec<ErrorBar>,
    /// Logarithmic (base 10) x axis.
    pub log_x: bool,
    /// Logarithmic (base 10) y axis.
    pub log_y: bool,
    /// Explicit x range `(lo, hi)` in x units; `None` for automatic.
    pub x_range: Option<(f64, f64)>,
    /// Explicit y range `(lo, hi)` in y units; `None` for automatic.
    pub y_range: Option<(f64, f64)>,
}

impl Chart {
    /// An empty chart with a title and axis labels (labels carry their units).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Chart::default()
        }
    }

    /// Add a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Add category bars and the legend text for them (empty for none).
    pub fn with_bars(mut self, bars: Vec<Bar>, label: impl Into<String>) -> Self {
        self.bars.extend(bars);
        self.bars_label = label.into();
        self
    }

    /// Add a horizontal reference line.
    pub fn with_hline(mut self, hline: HLine) -> Self {
        self.hlines.push(hline);
        self
    }

    /// Add a shaded x span.
    pub fn with_span(mut self, span: Span) -> Self {
        self.spans.push(span);
        self
    }

    /// Add a vertical error bar.
    pub fn with_error_bar(mut self, error_bar: ErrorBar) -> Self {
        self.error_bars.push(error_bar);
        self
    }

    /// Use a log10 x axis.
    pub fn with_log_x(mut self, log: bool) -> Self {
        self.log_x = log;
        self
    }

    /// Use a log10 y axis.
    pub fn with_log_y(mut self, log: bool) -> Self {
        self.log_y = log;
        self
    }

    /// Fix the x range, x units.
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range, y units.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// The largest canvas side accepted, px.
pub const MAX_SIDE_PX: u32 = 16_384;

/// Render one chart as a standalone SVG document of `width_px` x `height_px` pixels.
pub fn render_svg(chart: &Chart, width_px: u32, height_px: u32) -> Result<String, PlotError> {
    render_grid(std::slice::from_ref(chart), 1, width_px, height_px)
}

/// Render several charts as panels of one SVG document, row by row in `cols` columns (the
/// paper's Figs. 9 and 10 are four panels in two columns). Each panel gets an equal share of
/// `width_px` x `height_px`; cells after the last chart stay blank.
pub fn render_grid(
    charts: &[Chart],
    cols: usize,
    width_px: u32,
    height_px: u32,
) -> Result<String, PlotError> {
    if charts.is_empty() || cols == 0 {
        return Err(PlotError::EmptyGrid {
            panels: charts.len(),
            cols,
        });
    }
    if width_px > MAX_SIDE_PX || height_px > MAX_SIDE_PX {
        return Err(PlotError::TooLarge {
            width_px,
            height_px,
        });
    }
    let cols = cols.min(charts.len());
    let rows = charts.len().div_ceil(cols);
    let panel_w = width_px / cols as u32;
    let panel_h = height_px / rows as u32;
    // Plan every panel before drawing anything, so errors come back before any output; then
    // plan again with one left margin per grid column, so that stacked plots line up.
    let plans = charts
        .iter()
        .map(|c| draw::Plan::new(c, panel_w, panel_h, 0))
        .collect::<Result<Vec<_>, _>>()?;
    let mut col_left = vec![0; cols];
    for (i, p) in plans.iter().enumerate() {
        col_left[i % cols] = col_left[i % cols].max(p.plot_left());
    }
    let plans = if plans
        .iter()
        .enumerate()
        .all(|(i, p)| p.plot_left() == col_left[i % cols])
    {
        plans
    } else {
        charts
            .iter()
            .enumerate()
            .map(|(i, c)| draw::Plan::new(c, panel_w, panel_h, col_left[i % cols]))
            .collect::<Result<Vec<_>, _>>()?
    };

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width_px, height_px)).into_drawing_area();
        root.fill(&WHITE).map_err(backend_err)?;
        for (i, plan) in plans.iter().enumerate() {
            let (r, c) = ((i / cols) as i32, (i % cols) as i32);
            let origin = (c * panel_w as i32, r * panel_h as i32);
            plan.draw(&root, origin).map_err(backend_err)?;
        }
        root.present().map_err(backend_err)?;
    }
    Ok(svg)
}

fn backend_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Backend(e.to_string())
}
