//! One panel: plan it (scales, scene, layout, legend placement), then draw it with plotters
//! elements onto the SVG root at a pixel offset.

use plotters::coord::Shift;
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon, Rectangle, Text};
use plotters::prelude::{DrawingArea, DrawingAreaErrorKind, SVGBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    Color, FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor, RGBColor, ShapeStyle,
    TextStyle, WHITE,
};

use super::geom::{self, Scene};
use super::layout::{
    self, Frame, LABEL_PX, LEGEND_PX, MARGIN, Rect, TICK_LEN, TICK_PX, font_request,
};
use super::legend::{self, GAP, GLYPH_W, Glyph, LegendBox, ROW_H};
use super::palette::{self, Marker};
use super::{Chart, PlotError, SpanKind};

type Root<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// Marker half-size, px.
const MARK_R: i32 = 4;
/// Error-bar cap half-width, px.
const CAP: i32 = 5;
/// Distance between hatch lines of rejected spans, px.
const HATCH: i32 = 7;

/// A panel ready to draw: every layout decision taken, nothing drawn yet.
pub(crate) struct Plan<'a> {
    chart: &'a Chart,
    w: u32,
    h: u32,
    frame: Frame,
    scene: Scene,
    legend: Option<(LegendBox, (i32, i32))>,
}

impl<'a> Plan<'a> {
    /// Plan `chart` in a `w` x `h` px panel with at least `min_left` px left of the plot.
    pub fn new(chart: &'a Chart, w: u32, h: u32, min_left: i32) -> Result<Plan<'a>, PlotError> {
        let too_small = |(pw, ph): (i32, i32)| PlotError::TooSmall {
            width_px: w,
            height_px: h,
            plot_w_px: pw,
            plot_h_px: ph,
        };
        let (sx, sy) = geom::scales(chart)?;
        let frame = layout::frame(chart, &sx, &sy, w, h, 0, min_left).map_err(too_small)?;
        let buckets = 2 * (frame.plot.r - frame.plot.l).max(1) as usize;
        let scene = geom::scene(chart, &sx, &sy, buckets);
        let entries = legend::entries(chart, &scene);
        if entries.len() < 2 {
            return Ok(Plan {
                chart,
                w,
                h,
                frame,
                scene,
                legend: None,
            });
        }
        let boxed = LegendBox::boxed(entries.clone(), frame.plot.b - frame.plot.t - 12);
        if let Some(pos) = legend::free_corner(&scene, frame.plot, &boxed) {
            return Ok(Plan {
                chart,
                w,
                h,
                frame,
                scene,
                legend: Some((boxed, pos)),
            });
        }
        // No free corner: the legend goes below the x axis label, centred.
        let avail = w as i32 - 2 * MARGIN;
        let flow = LegendBox::below(entries, avail);
        let frame =
            layout::frame(chart, &sx, &sy, w, h, flow.h + 6, min_left).map_err(too_small)?;
        let pos = (MARGIN + (avail - flow.w).max(0) / 2, frame.below_y + 4);
        Ok(Plan {
            chart,
            w,
            h,
            frame,
            scene,
            legend: Some((flow, pos)),
        })
    }

    /// Left edge of the plot area, px from the panel's left.
    pub fn plot_left(&self) -> i32 {
        self.frame.plot.l
    }

    /// Draw the panel with its top-left corner at `origin` (px) of `root`.
    pub fn draw(&self, root: &Root, origin: (i32, i32)) -> DrawResult {
        let pen = Pen { root, origin };
        let p = self.frame.plot;
        self.draw_spans(&pen, p)?;
        self.draw_grid(&pen, p)?;
        self.draw_data(&pen, p)?;
        pen.rect((p.l, p.t), (p.r, p.b), stroke(palette::INK, 1.0, 1))?;
        self.draw_axes(&pen, p)?;
        if self.scene.is_empty() {
            pen.text(
                "no data",
                ((p.l + p.r) / 2, (p.t + p.b) / 2),
                LABEL_PX,
                palette::MUTED,
                (HPos::Center, VPos::Center),
                false,
                false,
            )?;
        }
        if let Some((lb, pos)) = &self.legend {
            draw_legend(&pen, lb, *pos)?;
        }
        Ok(())
    }

    fn draw_spans(&self, pen: &Pen, p: Rect) -> DrawResult {
        for &(a, b, kind) in &self.scene.spans {
            let (x0, x1) = (round(p.fx(a)), round(p.fx(b)).max(round(p.fx(a)) + 1));
            span_box(pen, kind, (x0, p.t), (x1, p.b))?;
        }
        Ok(())
    }

    fn draw_grid(&self, pen: &Pen, p: Rect) -> DrawResult {
        for minor in [true, false] {
            let color = if minor {
                palette::GRID_MINOR
            } else {
                palette::GRID
            };
            for (f, t) in &self.frame.x_ticks {
                if t.label.is_none() == minor {
                    let x = round(p.fx(*f));
                    pen.line(&[(x, p.t), (x, p.b)], stroke(color, 1.0, 1))?;
                }
            }
            for (f, t) in &self.frame.y_ticks {
                if t.label.is_none() == minor {
                    let y = round(p.fy(*f));
                    pen.line(&[(p.l, y), (p.r, y)], stroke(color, 1.0, 1))?;
                }
            }
        }
        Ok(())
    }

    fn draw_data(&self, pen: &Pen, p: Rect) -> DrawResult {
        let sc = &self.scene;
        for &(x0, x1, y0, y1) in &sc.bars {
            let (l, r) = (round(p.fx(x0)), round(p.fx(x1)));
            let (t, b) = (round(p.fy(y1)), round(p.fy(y0)));
            pen.rect(
                (l, t),
                (r.max(l + 1), b.max(t + 1)),
                fill(palette::BAR, 1.0),
            )?;
        }
        // Solid reference lines first, so that a dashed one at nearly the same height (a
        // measured mean next to a simulated level) still shows through its gaps.
        let hlines = sc
            .hlines
            .iter()
            .filter(|h| !h.2)
            .chain(sc.hlines.iter().filter(|h| h.2));
        for &(y, color, dashed) in hlines {
            let y = round(p.fy(y));
            let style = stroke(palette::color(color), 1.0, 2);
            if dashed {
                pen.dashed(&[(p.l, y), (p.r, y)], style)?;
            } else {
                pen.line(&[(p.l, y), (p.r, y)], style)?;
            }
        }
        for w in &sc.whiskers {
            let x = round(p.fx(w.x));
            let (top, bot) = (round(p.fy(w.hi)), round(p.fy(w.lo)));
            let style = stroke(palette::color(w.color), 1.0, 2);
            pen.line(&[(x, top), (x, bot)], style)?;
            pen.line(&[(x - CAP, top), (x + CAP, top)], style)?;
            pen.line(&[(x - CAP, bot), (x + CAP, bot)], style)?;
            if let Some(m) = w.mid {
                pen.marker((x, round(p.fy(m))), w.color)?;
            }
        }
        for line in &sc.lines {
            let mut px: Vec<(i32, i32)> = Vec::with_capacity(line.pts.len());
            for &(fx, fy) in &line.pts {
                let q = (round(p.fx(fx)), round(p.fy(fy)));
                match px.as_slice() {
                    [.., b] if *b == q => {}
                    // Straight horizontal or vertical runs keep only their ends (extremes are
                    // kept: the middle point must lie between its neighbours).
                    [.., a, b] if straight(*a, *b, q) => *px.last_mut().unwrap() = q,
                    _ => px.push(q),
                }
            }
            // Dense, wiggly lines (a track profile, a measured PSD) at 1 px so that their
            // detail stays visible; smooth ones at 2 px.
            let travel: i64 = px.windows(2).map(|w| (w[1].1 - w[0].1).abs() as i64).sum();
            let width = if travel > 6 * (p.r - p.l) as i64 {
                1
            } else {
                2
            };
            let style = stroke(palette::color(line.color), 1.0, width);
            if line.dashed {
                pen.dashed(&px, style)?;
            } else {
                pen.line(&px, style)?;
            }
        }
        // A marker exactly on top of an earlier one of the same colour adds nothing but bytes
        // (dense scatter); draw each pixel position once per colour, in order.
        let mut seen = std::collections::HashSet::new();
        for m in &sc.marks {
            let q = (round(p.fx(m.at.0)), round(p.fy(m.at.1)));
            if seen.insert((q, m.color)) {
                pen.marker(q, m.color)?;
            }
        }
        Ok(())
    }

    fn draw_axes(&self, pen: &Pen, p: Rect) -> DrawResult {
        let ink = stroke(palette::INK, 1.0, 1);
        let f = &self.frame;
        for (fr, t) in &f.x_ticks {
            let x = round(p.fx(*fr));
            let len = if t.label.is_some() { TICK_LEN } else { 3 };
            pen.line(&[(x, p.b), (x, p.b + len)], ink)?;
            if let Some(l) = &t.label {
                pen.text(
                    l,
                    (x, layout::x_tick_label_y(&p)),
                    TICK_PX,
                    palette::INK,
                    (HPos::Center, VPos::Top),
                    false,
                    false,
                )?;
            }
        }
        for (fr, t) in &f.y_ticks {
            let y = round(p.fy(*fr));
            let len = if t.label.is_some() { TICK_LEN } else { 3 };
            pen.line(&[(p.l - len, y), (p.l, y)], ink)?;
            if let Some(l) = &t.label {
                pen.text(
                    l,
                    (layout::y_tick_label_x(&p), y),
                    TICK_PX,
                    palette::INK,
                    (HPos::Right, VPos::Center),
                    false,
                    false,
                )?;
            }
        }
        let c = self.chart;
        if !c.x_label.is_empty() {
            pen.text(
                &c.x_label,
                ((p.l + p.r) / 2, f.x_label_y),
                f.label_px,
                palette::INK,
                (HPos::Center, VPos::Top),
                false,
                false,
            )?;
        }
        if !c.y_label.is_empty() {
            pen.text(
                &c.y_label,
                (MARGIN + round(f.y_label_px * 0.65), (p.t + p.b) / 2),
                f.y_label_px,
                palette::INK,
                (HPos::Center, VPos::Center),
                false,
                true,
            )?;
        }
        if !c.title.is_empty() {
            pen.text(
                &c.title,
                (self.w as i32 / 2, MARGIN),
                f.title_px,
                palette::INK,
                (HPos::Center, VPos::Top),
                true,
                false,
            )?;
        }
        debug_assert!(p.b <= self.h as i32);
        Ok(())
    }
}

fn draw_legend(pen: &Pen, lb: &LegendBox, (bx, by): (i32, i32)) -> DrawResult {
    if lb.framed {
        pen.rect((bx, by), (bx + lb.w, by + lb.h), fill(WHITE, 0.9))?;
        pen.rect(
            (bx, by),
            (bx + lb.w, by + lb.h),
            stroke(RGBColor(0xBB, 0xBB, 0xBB), 1.0, 1),
        )?;
    }
    for (e, &(ox, oy)) in lb.entries.iter().zip(&lb.offsets) {
        let (gx, cy) = (bx + ox, by + oy + ROW_H / 2);
        let mid = (gx + GLYPH_W / 2, cy);
        let line = [(gx + 1, cy), (gx + GLYPH_W - 1, cy)];
        match e.glyph {
            Glyph::Line { color, dashed } => {
                let s = stroke(palette::color(color), 1.0, 2);
                if dashed {
                    pen.dashed(&line, s)?;
                } else {
                    pen.line(&line, s)?;
                }
            }
            Glyph::LineMarker { color } => {
                pen.line(&line, stroke(palette::color(color), 1.0, 2))?;
                pen.marker(mid, color)?;
            }
            Glyph::Marker { color } => pen.marker(mid, color)?,
            Glyph::Bar => pen.rect(
                (gx + 7, cy - 6),
                (gx + GLYPH_W - 7, cy + 6),
                fill(palette::BAR, 1.0),
            )?,
            Glyph::Span(kind) => {
                span_box(pen, kind, (gx + 2, cy - 7), (gx + GLYPH_W - 2, cy + 7))?;
            }
            Glyph::Whisker { color, mid: m } => {
                let s = stroke(palette::color(color), 1.0, 2);
                let x = mid.0;
                pen.line(&[(x, cy - 6), (x, cy + 6)], s)?;
                pen.line(&[(x - CAP, cy - 6), (x + CAP, cy - 6)], s)?;
                pen.line(&[(x - CAP, cy + 6), (x + CAP, cy + 6)], s)?;
                if m {
                    pen.marker(mid, color)?;
                }
            }
        }
        pen.text(
            &e.label,
            (gx + GLYPH_W + GAP, cy),
            LEGEND_PX,
            palette::INK,
            (HPos::Left, VPos::Center),
            false,
            false,
        )?;
    }
    Ok(())
}

/// A shaded span rectangle; rejected ones are hatched with `/` lines.
fn span_box(pen: &Pen, kind: SpanKind, (x0, t): (i32, i32), (x1, b): (i32, i32)) -> DrawResult {
    match kind {
        SpanKind::Accepted => pen.rect((x0, t), (x1, b), fill(palette::SPAN_ACCEPTED, 0.2)),
        SpanKind::Rejected => {
            pen.rect((x0, t), (x1, b), fill(palette::SPAN_REJECTED, 0.12))?;
            let style = stroke(palette::SPAN_REJECTED, 0.6, 1);
            // Lines x + y = c, clipped to the rectangle; c on a fixed grid so that adjacent
            // spans hatch in phase.
            let c0 = (x0 + t).div_euclid(HATCH) * HATCH;
            let mut c = c0;
            while c <= x1 + b {
                let (xa, xb) = ((c - b).max(x0), (c - t).min(x1));
                if xa < xb {
                    pen.line(&[(xa, c - xa), (xb, c - xb)], style)?;
                }
                c += HATCH;
            }
            Ok(())
        }
    }
}

/// Whether `b` lies on the straight horizontal or vertical segment from `a` to `c`.
fn straight(a: (i32, i32), b: (i32, i32), c: (i32, i32)) -> bool {
    let between = |a: i32, b: i32, c: i32| (a <= b && b <= c) || (a >= b && b >= c);
    (a.1 == b.1 && b.1 == c.1 && between(a.0, b.0, c.0))
        || (a.0 == b.0 && b.0 == c.0 && between(a.1, b.1, c.1))
}

fn round(v: f64) -> i32 {
    v.round() as i32
}

fn stroke(c: RGBColor, alpha: f64, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: rgba(c, alpha),
        filled: false,
        stroke_width: width,
    }
}

fn fill(c: RGBColor, alpha: f64) -> ShapeStyle {
    ShapeStyle {
        color: rgba(c, alpha),
        filled: true,
        stroke_width: 0,
    }
}

fn rgba(c: RGBColor, alpha: f64) -> RGBAColor {
    if alpha >= 1.0 {
        c.to_rgba()
    } else {
        c.mix(alpha)
    }
}

/// Draws in panel-relative pixels onto the root.
struct Pen<'r, 'a> {
    root: &'r Root<'a>,
    origin: (i32, i32),
}

impl Pen<'_, '_> {
    fn at(&self, (x, y): (i32, i32)) -> (i32, i32) {
        (x + self.origin.0, y + self.origin.1)
    }

    fn line(&self, pts: &[(i32, i32)], style: ShapeStyle) -> DrawResult {
        let pts: Vec<(i32, i32)> = pts.iter().map(|&p| self.at(p)).collect();
        self.root.draw(&PathElement::new(pts, style))
    }

    fn dashed(&self, pts: &[(i32, i32)], style: ShapeStyle) -> DrawResult {
        let pts: Vec<(i32, i32)> = pts.iter().map(|&p| self.at(p)).collect();
        self.root.draw(&DashedPathElement::new(pts, 7, 4, style))
    }

    fn rect(&self, a: (i32, i32), b: (i32, i32), style: ShapeStyle) -> DrawResult {
        self.root
            .draw(&Rectangle::new([self.at(a), self.at(b)], style))
    }

    fn marker(&self, (x, y): (i32, i32), color: usize) -> DrawResult {
        let style = fill(palette::color(color), 1.0);
        let r = MARK_R;
        match palette::marker(color) {
            Marker::Circle => self.root.draw(&Circle::new(self.at((x, y)), r, style)),
            Marker::Square => self.rect((x - r, y - r), (x + r, y + r), style),
            Marker::Triangle => self.root.draw(&Polygon::new(
                vec![
                    self.at((x, y - r - 1)),
                    self.at((x + r + 1, y + r)),
                    self.at((x - r - 1, y + r)),
                ],
                style,
            )),
            Marker::Diamond => self.root.draw(&Polygon::new(
                vec![
                    self.at((x, y - r - 1)),
                    self.at((x + r + 1, y)),
                    self.at((x, y + r + 1)),
                    self.at((x - r - 1, y)),
                ],
                style,
            )),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn text(
        &self,
        s: &str,
        at: (i32, i32),
        px: f64,
        color: RGBColor,
        (h, v): (HPos, VPos),
        bold: bool,
        rotate: bool,
    ) -> DrawResult {
        let weight = if bold {
            FontStyle::Bold
        } else {
            FontStyle::Normal
        };
        let mut font = FontDesc::new(FontFamily::SansSerif, font_request(px), weight);
        if rotate {
            font = font.transform(FontTransform::Rotate270);
        }
        let style = TextStyle {
            font,
            color: color.to_backend_color(),
            pos: Pos::new(h, v),
        };
        self.root
            .draw(&Text::new(s.to_string(), self.at(at), style))
    }
}
