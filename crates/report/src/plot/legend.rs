//! Legend entries, their size, and where the legend goes: into the first plot corner that no
//! data crosses (tested on a coarse occupancy grid of the drawn scene), else below the x axis.

use super::geom::Scene;
use super::layout::{LEGEND_PX, Rect, text_w};
use super::{Chart, SpanKind, Style};

/// What the legend shows beside a label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Glyph {
    Line { color: usize, dashed: bool },
    LineMarker { color: usize },
    Marker { color: usize },
    Bar,
    Span(SpanKind),
    Whisker { color: usize, mid: bool },
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub label: String,
    pub glyph: Glyph,
}

/// Row height, glyph width and padding of legend entries, px.
pub(crate) const ROW_H: i32 = 18;
pub(crate) const GLYPH_W: i32 = 26;
pub(crate) const GAP: i32 = 6;
pub(crate) const PAD: i32 = 6;
/// Horizontal space between entries when they flow in rows below the plot, px.
const FLOW_SPACING: i32 = 16;

/// The legend entries of a chart, deduplicated, in drawing order of their kinds.
pub(crate) fn entries(chart: &Chart, scene: &Scene) -> Vec<Entry> {
    let mut out: Vec<Entry> = Vec::new();
    let mut add = |label: &str, glyph| {
        let e = Entry {
            label: label.to_string(),
            glyph,
        };
        if !label.is_empty() && !out.contains(&e) {
            out.push(e);
        }
    };
    for (s, &color) in chart.series.iter().zip(&scene.series_colors) {
        let glyph = match s.style {
            Style::Line => Glyph::Line {
                color,
                dashed: false,
            },
            Style::Dashed => Glyph::Line {
                color,
                dashed: true,
            },
            Style::Markers => Glyph::Marker { color },
            Style::LineMarkers => Glyph::LineMarker { color },
        };
        add(&s.label, glyph);
    }
    if !chart.bars.is_empty() {
        add(&chart.bars_label, Glyph::Bar);
    }
    for (h, &color) in chart.hlines.iter().zip(&scene.hline_colors) {
        add(
            &h.label,
            Glyph::Line {
                color,
                dashed: h.dashed,
            },
        );
    }
    for (e, &color) in chart.error_bars.iter().zip(&scene.error_bar_colors) {
        add(
            &e.label,
            Glyph::Whisker {
                color,
                mid: e.mid.is_some(),
            },
        );
    }
    for kind in [SpanKind::Accepted, SpanKind::Rejected] {
        for s in chart.spans.iter().filter(|s| s.kind == kind) {
            add(&s.label, Glyph::Span(kind));
        }
    }
    out
}

fn entry_w(e: &Entry) -> i32 {
    GLYPH_W + GAP + text_w(&e.label, LEGEND_PX).ceil() as i32
}

/// Where each entry goes, relative to the legend's top-left corner, and the legend's size.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendBox {
    pub entries: Vec<Entry>,
    /// Top-left of each entry's row, relative to the box.
    pub offsets: Vec<(i32, i32)>,
    pub w: i32,
    pub h: i32,
    /// Draw a framed white box behind it (inside the plot); no frame below the plot.
    pub framed: bool,
}

impl LegendBox {
    /// A boxed legend in as many columns as needed to stay within `max_h` px.
    pub fn boxed(entries: Vec<Entry>, max_h: i32) -> LegendBox {
        let n = entries.len() as i32;
        let rows_fit = ((max_h - 2 * PAD) / ROW_H).max(1);
        let cols = ((n + rows_fit - 1) / rows_fit).max(1);
        let rows = ((n + cols - 1) / cols).max(1);
        let mut col_w = vec![0; cols as usize];
        for (i, e) in entries.iter().enumerate() {
            let c = i / rows as usize;
            col_w[c] = col_w[c].max(entry_w(e));
        }
        let mut offsets = Vec::with_capacity(entries.len());
        for i in 0..entries.len() {
            let (c, r) = (i / rows as usize, i as i32 % rows);
            let x = PAD + col_w[..c].iter().map(|w| w + FLOW_SPACING).sum::<i32>();
            offsets.push((x, PAD + r * ROW_H));
        }
        let w = 2 * PAD + col_w.iter().sum::<i32>() + FLOW_SPACING * (cols - 1);
        LegendBox {
            entries,
            offsets,
            w,
            h: 2 * PAD + rows * ROW_H,
            framed: true,
        }
    }

    /// An unframed legend below the plot: a grid of equal columns no wider than `max_w` px
    /// in total, with the entries spread evenly over the rows.
    pub fn below(entries: Vec<Entry>, max_w: i32) -> LegendBox {
        let n = entries.len().max(1) as i32;
        let col_w = entries.iter().map(entry_w).max().unwrap_or(0) + FLOW_SPACING;
        let fit = (max_w / col_w.max(1)).clamp(1, n);
        let rows = (n + fit - 1) / fit;
        let cols = (n + rows - 1) / rows;
        let offsets = (0..entries.len() as i32)
            .map(|i| ((i % cols) * col_w, (i / cols) * ROW_H))
            .collect();
        LegendBox {
            entries,
            offsets,
            w: cols * col_w - FLOW_SPACING,
            h: rows * ROW_H,
            framed: false,
        }
    }
}

/// Cells of `CELL` px over the plot area, marked where something is drawn.
struct Occupancy {
    rect: Rect,
    cols: usize,
    rows: usize,
    cells: Vec<bool>,
}

const CELL: i32 = 4;

impl Occupancy {
    fn new(rect: Rect) -> Self {
        let cols = ((rect.r - rect.l) / CELL + 1).max(1) as usize;
        let rows = ((rect.b - rect.t) / CELL + 1).max(1) as usize;
        Occupancy {
            rect,
            cols,
            rows,
            cells: vec![false; cols * rows],
        }
    }

    /// Mark the pixel box `x0..=x1`, `y0..=y1` (any order, clipped).
    fn mark_box(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let cx = |x: f64| ((x - self.rect.l as f64) / CELL as f64).floor();
        let cy = |y: f64| ((y - self.rect.t as f64) / CELL as f64).floor();
        let (a, b) = (cx(x0.min(x1)).max(0.0), cx(x0.max(x1)));
        let (c, d) = (cy(y0.min(y1)).max(0.0), cy(y0.max(y1)));
        let (b, d) = (b.min(self.cols as f64 - 1.0), d.min(self.rows as f64 - 1.0));
        if !(a <= b && c <= d) {
            return;
        }
        for r in c as usize..=d as usize {
            for col in a as usize..=b as usize {
                self.cells[r * self.cols + col] = true;
            }
        }
    }

    /// Mark the cells a segment of half-width `halfw` px covers. Only its part inside the grid
    /// can mark a cell, so it is clipped first (Liang-Barsky): a segment to a point far outside
    /// the plot (an explicit range that cuts the data) is walked in about as many steps as one
    /// across the plot, not one step per 2 px of its length.
    fn mark_segment(&mut self, p: (f64, f64), q: (f64, f64), halfw: f64) {
        let (xl, xr) = (self.rect.l as f64 - halfw, self.rect.r as f64 + halfw);
        let (yt, yb) = (self.rect.t as f64 - halfw, self.rect.b as f64 + halfw);
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (den, num) in [
            (-dx, p.0 - xl),
            (dx, xr - p.0),
            (-dy, p.1 - yt),
            (dy, yb - p.1),
        ] {
            if den == 0.0 {
                if num < 0.0 {
                    return; // parallel to this edge and outside it
                }
            } else if den < 0.0 {
                t0 = t0.max(num / den);
            } else {
                t1 = t1.min(num / den);
            }
        }
        let a = (p.0 + t0 * dx, p.1 + t0 * dy);
        let b = (p.0 + t1 * dx, p.1 + t1 * dy);
        // Empty after clipping, or an end that is not finite (its clipped point is NaN).
        if t0 > t1 || ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
            return;
        }
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = (len / 2.0).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            self.mark_box(x - halfw, y - halfw, x + halfw, y + halfw);
        }
    }

    fn count(&self, x0: i32, y0: i32, x1: i32, y1: i32) -> usize {
        let l = ((x0 - self.rect.l) / CELL).max(0) as usize;
        let r = (((x1 - self.rect.l) / CELL).max(0) as usize).min(self.cols - 1);
        let t = ((y0 - self.rect.t) / CELL).max(0) as usize;
        let b = (((y1 - self.rect.t) / CELL).max(0) as usize).min(self.rows - 1);
        (t..=b)
            .flat_map(|row| (l..=r).map(move |c| (row, c)))
            .filter(|&(row, c)| self.cells[row * self.cols + c])
            .count()
    }
}

fn occupancy(scene: &Scene, rect: Rect) -> Occupancy {
    let mut occ = Occupancy::new(rect);
    let (px, py) = (|f: f64| rect.fx(f), |f: f64| rect.fy(f));
    for &(x0, x1, y0, y1) in &scene.bars {
        occ.mark_box(px(x0), py(y0), px(x1), py(y1));
    }
    for &(y, _, _) in &scene.hlines {
        occ.mark_box(rect.l as f64, py(y) - 2.0, rect.r as f64, py(y) + 2.0);
    }
    for w in &scene.whiskers {
        occ.mark_box(px(w.x) - 6.0, py(w.hi) - 2.0, px(w.x) + 6.0, py(w.lo) + 2.0);
    }
    for line in &scene.lines {
        for s in line.pts.windows(2) {
            occ.mark_segment((px(s[0].0), py(s[0].1)), (px(s[1].0), py(s[1].1)), 1.5);
        }
    }
    for m in &scene.marks {
        let (x, y) = (px(m.at.0), py(m.at.1));
        occ.mark_box(x - 5.0, y - 5.0, x + 5.0, y + 5.0);
    }
    occ
}

/// The top-left corner (absolute px within the panel) of the first plot corner where `lb`
/// covers no data, trying upper right, upper left, lower right, lower left.
pub(crate) fn free_corner(scene: &Scene, plot: Rect, lb: &LegendBox) -> Option<(i32, i32)> {
    const INSET: i32 = 6;
    if lb.w + 2 * INSET > plot.r - plot.l || lb.h + 2 * INSET > plot.b - plot.t {
        return None;
    }
    let occ = occupancy(scene, plot);
    let (left, right) = (plot.l + INSET, plot.r - INSET - lb.w);
    let (top, bottom) = (plot.t + INSET, plot.b - INSET - lb.h);
    [(right, top), (left, top), (right, bottom), (left, bottom)]
        .into_iter()
        .find(|&(x, y)| occ.count(x - 2, y - 2, x + lb.w + 2, y + lb.h + 2) == 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::geom::Polyline;

    #[test]
    fn corner_avoids_a_line_in_the_upper_right() {
        let plot = Rect {
            l: 50,
            t: 20,
            r: 550,
            b: 420,
        };
        let scene = Scene {
            lines: vec![Polyline {
                pts: vec![(0.0, 0.0), (0.5, 0.2), (1.0, 1.0)],
                color: 0,
                dashed: false,
            }],
            ..Scene::default()
        };
        let e = |l: &str| Entry {
            label: l.into(),
            glyph: Glyph::Bar,
        };
        let lb = LegendBox::boxed(vec![e("one"), e("two")], 400);
        let (x, y) = free_corner(&scene, plot, &lb).expect("a free corner");
        assert!(x < 300 && y < 100, "upper left expected, got {x},{y}");
    }

    #[test]
    fn a_segment_far_outside_is_clipped_not_walked() {
        // Found by plot_edge_cases' proptest: a line to a point 1e300 px away walked 5e299
        // steps (a hang). Clipped, it marks what a segment across the plot marks.
        let rect = Rect {
            l: 0,
            t: 0,
            r: 400,
            b: 300,
        };
        let mut far = Occupancy::new(rect);
        far.mark_segment((10.0, 150.0), (1e300, 150.0), 1.5);
        let mut across = Occupancy::new(rect);
        across.mark_segment((10.0, 150.0), (401.5, 150.0), 1.5);
        assert_eq!(far.cells, across.cells);
        assert_eq!(far.count(0, 0, 400, 300), across.count(0, 0, 400, 300));
        assert!(far.count(12, 148, 400, 152) > 90);
        // Wholly outside, parallel to an edge, or with a non-finite end: nothing marked.
        let mut none = Occupancy::new(rect);
        none.mark_segment((-50.0, -50.0), (-50.0, 1e300), 1.5);
        none.mark_segment((500.0, 10.0), (900.0, 10.0), 1.5);
        none.mark_segment((10.0, 10.0), (f64::INFINITY, 10.0), 1.5);
        none.mark_segment((10.0, 10.0), (f64::NAN, 10.0), 1.5);
        assert_eq!(none.count(0, 0, 400, 300), 0);
    }

    #[test]
    fn below_balances_rows() {
        let e = |l: &str| Entry {
            label: l.into(),
            glyph: Glyph::Bar,
        };
        // Four entries of about 160 px in 480 px: two rows of two, not three and one.
        let lb = LegendBox::below(vec![e("simulated QN2"); 4], 480);
        assert_eq!(lb.h, 2 * ROW_H, "{lb:?}");
        assert!(lb.w <= 480);
        assert_eq!(lb.offsets[2].1, ROW_H);
        assert_eq!(lb.offsets[1].1, 0);
    }
}
