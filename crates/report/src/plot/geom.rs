//! From a [`Chart`] in data units to a [`Scene`] in plot fractions: ranges, dropped and clipped
//! points, downsampled lines, resolved colours. Fractions run 0..1 from the left and the bottom
//! of the plot area, so the scene does not depend on the final pixel layout.

use super::scale::Scale;
use super::{Chart, PlotError, SpanKind, Style};

/// Reduce a long line to the lowest and highest point of each of `buckets` equal-count buckets
/// (in their original order), plus the first and last point, so that every peak and trough
/// survives: the result always holds the global minimum and maximum of `y`. A line with no
/// more than `2 * buckets` points (or `buckets == 0`) comes back unchanged. Points whose `y` is
/// NaN are never chosen as a bucket's extreme.
pub fn downsample_minmax(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if buckets == 0 || n <= 2 * buckets {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(points[0]);
    let mut last = 0usize;
    for b in 0..buckets {
        let (start, end) = (b * n / buckets, (b + 1) * n / buckets);
        let mut lo: Option<usize> = None;
        let mut hi: Option<usize> = None;
        for (i, p) in points.iter().enumerate().take(end).skip(start) {
            if p.1.is_nan() {
                continue;
            }
            if lo.is_none_or(|j| p.1 < points[j].1) {
                lo = Some(i);
            }
            if hi.is_none_or(|j| p.1 > points[j].1) {
                hi = Some(i);
            }
        }
        let (Some(lo), Some(hi)) = (lo, hi) else {
            continue;
        };
        for i in [lo.min(hi), lo.max(hi)] {
            if i > last {
                out.push(points[i]);
                last = i;
            }
        }
    }
    if last != n - 1 {
        out.push(points[n - 1]);
    }
    out
}

/// A polyline in plot fractions.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Polyline {
    pub pts: Vec<(f64, f64)>,
    pub color: usize,
    pub dashed: bool,
}

/// A marker centre in plot fractions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Mark {
    pub at: (f64, f64),
    pub color: usize,
}

/// A vertical error bar in plot fractions, already clamped to 0..1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Whisker {
    pub x: f64,
    pub lo: f64,
    pub hi: f64,
    /// The centre, when inside the plot.
    pub mid: Option<f64>,
    pub color: usize,
}

/// Everything to draw, in plot fractions, clipped to the plot area.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Scene {
    pub spans: Vec<(f64, f64, SpanKind)>,
    /// Bars as `(x0, x1, y0, y1)`.
    pub bars: Vec<(f64, f64, f64, f64)>,
    /// Horizontal lines as `(y, colour, dashed)`.
    pub hlines: Vec<(f64, usize, bool)>,
    pub whiskers: Vec<Whisker>,
    pub lines: Vec<Polyline>,
    pub marks: Vec<Mark>,
    /// Resolved colour of each series, hline and error bar (for the legend), in chart order.
    pub series_colors: Vec<usize>,
    pub hline_colors: Vec<usize>,
    pub error_bar_colors: Vec<usize>,
}

impl Scene {
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
            && self.bars.is_empty()
            && self.hlines.is_empty()
            && self.whiskers.is_empty()
            && self.lines.is_empty()
            && self.marks.is_empty()
    }
}

/// Half the smallest spacing between distinct bar positions (0.5 for a single bar).
pub(crate) fn bar_half_spacing(chart: &Chart, sx_log: bool) -> f64 {
    let mut xs: Vec<f64> = chart
        .bars
        .iter()
        .map(|b| b.x)
        .filter(|&x| super::scale::accepts(x, sx_log))
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let min_gap = xs
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if min_gap.is_finite() && min_gap > 0.0 {
        0.5 * min_gap
    } else {
        0.5
    }
}

/// The x and y scales of a chart: explicit ranges checked, automatic ones fitted to the data.
pub(crate) fn scales(chart: &Chart) -> Result<(Scale, Scale), PlotError> {
    let (lx, ly) = (chart.log_x, chart.log_y);
    let ok = |v: f64, log| super::scale::accepts(v, log);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for s in &chart.series {
        for &(x, y) in &s.points {
            if ok(x, lx) && ok(y, ly) {
                xs.push(x);
                ys.push(y);
            }
        }
    }
    let half = bar_half_spacing(chart, lx);
    for b in &chart.bars {
        if ok(b.x, lx) && b.height.is_finite() {
            xs.extend([b.x - half, b.x + half].into_iter().filter(|&v| ok(v, lx)));
            if ok(b.height, ly) {
                ys.push(b.height);
            }
        }
    }
    ys.extend(chart.hlines.iter().map(|h| h.y).filter(|&y| ok(y, ly)));
    for s in &chart.spans {
        xs.extend([s.x0, s.x1].into_iter().filter(|&v| ok(v, lx)));
    }
    for e in &chart.error_bars {
        if ok(e.x, lx) {
            xs.push(e.x);
            ys.extend(
                [Some(e.lo), Some(e.hi), e.mid]
                    .into_iter()
                    .flatten()
                    .filter(|&v| ok(v, ly)),
            );
        }
    }
    let zero_base = !chart.bars.is_empty() && !ly;
    let sx = match chart.x_range {
        Some((lo, hi)) => Scale::explicit("x", lo, hi, lx)?,
        None => Scale::auto(
            &xs,
            lx,
            false,
            if chart.bars.is_empty() { 0.03 } else { 0.0 },
        ),
    };
    let sy = match chart.y_range {
        Some((lo, hi)) => Scale::explicit("y", lo, hi, ly)?,
        None => Scale::auto(&ys, ly, zero_base, 0.06),
    };
    Ok((sx, sy))
}

/// Clip the segment `a`-`b` to the unit square (Liang-Barsky); `None` when it misses.
fn clip_segment(a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    const E: f64 = 1e-9;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 + E),
        (dx, 1.0 + E - a.0),
        (-dy, a.1 + E),
        (dy, 1.0 + E - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    // Unclipped ends stay bit-exact, so that consecutive segments still join.
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Clip a polyline (plot fractions) to the unit square, splitting it where it leaves.
fn clip_polyline(pts: &[(f64, f64)], out: &mut Vec<Vec<(f64, f64)>>) {
    if pts.len() == 1 {
        let p = pts[0];
        if (0.0..=1.0).contains(&p.0) && (0.0..=1.0).contains(&p.1) {
            out.push(vec![p]);
        }
        return;
    }
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1]) {
            Some((a, b)) => {
                if cur.last() != Some(&a) {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
}

fn inside(f: f64) -> bool {
    (-1e-9..=1.0 + 1e-9).contains(&f)
}

/// Build the scene. `buckets` is the downsampling budget per line (about twice the plot width
/// in px).
pub(crate) fn scene(chart: &Chart, sx: &Scale, sy: &Scale, buckets: usize) -> Scene {
    let mut sc = Scene::default();
    let mut auto = 0usize;
    let mut pick = |c: Option<usize>| {
        c.unwrap_or_else(|| {
            auto += 1;
            auto - 1
        })
    };

    for s in &chart.spans {
        let (a, b) = (sx.frac_clamped_low(s.x0), sx.frac_clamped_low(s.x1));
        if a.is_nan() || b.is_nan() {
            continue;
        }
        let (a, b) = (a.min(b).clamp(0.0, 1.0), a.max(b).clamp(0.0, 1.0));
        if b > a {
            sc.spans.push((a, b, s.kind));
        }
    }

    let half = bar_half_spacing(chart, sx.log);
    for bar in &chart.bars {
        if !sx.accepts(bar.x) || bar.height.is_nan() {
            continue;
        }
        let x0 = sx.frac_clamped_low(bar.x - 0.8 * half).clamp(0.0, 1.0);
        let x1 = sx.frac_clamped_low(bar.x + 0.8 * half).clamp(0.0, 1.0);
        let base = sy.frac_clamped_low(0.0).clamp(0.0, 1.0);
        let top = sy.frac_clamped_low(bar.height).clamp(0.0, 1.0);
        if x1 > x0 && top != base {
            sc.bars.push((x0, x1, base.min(top), base.max(top)));
        }
    }

    // Automatic colours go to series first, then hlines, then error bars (module docs).
    let series_colors: Vec<usize> = chart.series.iter().map(|s| pick(s.color)).collect();
    for h in &chart.hlines {
        let c = pick(h.color);
        sc.hline_colors.push(c);
        if sy.accepts(h.y) && inside(sy.frac(h.y)) {
            sc.hlines.push((sy.frac(h.y).clamp(0.0, 1.0), c, h.dashed));
        }
    }
    for e in &chart.error_bars {
        let c = pick(e.color);
        sc.error_bar_colors.push(c);
        if !sx.accepts(e.x) || !inside(sx.frac(e.x)) {
            continue;
        }
        let (lo, hi) = (sy.frac_clamped_low(e.lo), sy.frac_clamped_low(e.hi));
        if lo.is_nan() || hi.is_nan() || lo.max(hi) < 0.0 || lo.min(hi) > 1.0 {
            continue;
        }
        let mid = e
            .mid
            .filter(|&m| sy.accepts(m) && inside(sy.frac(m)))
            .map(|m| sy.frac(m).clamp(0.0, 1.0));
        sc.whiskers.push(Whisker {
            x: sx.frac(e.x).clamp(0.0, 1.0),
            lo: lo.min(hi).clamp(0.0, 1.0),
            hi: lo.max(hi).clamp(0.0, 1.0),
            mid,
            color: c,
        });
    }

    for (s, &color) in chart.series.iter().zip(&series_colors) {
        let ok = |p: &(f64, f64)| sx.accepts(p.0) && sy.accepts(p.1);
        let to_frac = |p: &(f64, f64)| (sx.frac(p.0), sy.frac(p.1));
        if matches!(s.style, Style::Markers | Style::LineMarkers) {
            sc.marks.extend(
                s.points
                    .iter()
                    .filter(|p| ok(p))
                    .map(to_frac)
                    .filter(|f| inside(f.0) && inside(f.1))
                    .map(|at| Mark { at, color }),
            );
        }
        if s.style == Style::Markers {
            continue;
        }
        let valid = s.points.iter().filter(|p| ok(p)).count();
        let mut pieces = Vec::new();
        for run in s.points.split(|p| !ok(p)).filter(|r| !r.is_empty()) {
            let share = (buckets as u128 * run.len() as u128 / valid.max(1) as u128) as usize;
            let reduced = downsample_minmax(run, share.max(1));
            let fr: Vec<(f64, f64)> = reduced.iter().map(to_frac).collect();
            clip_polyline(&fr, &mut pieces);
        }
        for pts in pieces {
            if pts.len() == 1 {
                // A lone point of a line (between gaps) is still data: show it as a marker.
                sc.marks.push(Mark { at: pts[0], color });
            } else {
                sc.lines.push(Polyline {
                    pts,
                    color,
                    dashed: s.style == Style::Dashed,
                });
            }
        }
    }
    sc.series_colors = series_colors;
    sc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_keeps_extremes_and_ends() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let x = i as f64;
                (x, (x * 0.01).sin() + if i == 4321 { 5.0 } else { 0.0 })
            })
            .collect();
        let d = downsample_minmax(&pts, 100);
        assert!(d.len() <= 202, "{}", d.len());
        assert_eq!(d[0], pts[0]);
        assert_eq!(*d.last().unwrap(), pts[9999]);
        assert!(d.contains(&pts[4321]));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "order kept");
        let short = &pts[..150];
        assert_eq!(downsample_minmax(short, 100), short.to_vec());
    }

    #[test]
    fn clip_splits_where_the_line_leaves() {
        let mut out = Vec::new();
        clip_polyline(&[(0.5, 0.5), (0.5, 2.0), (0.6, 0.5)], &mut out);
        assert_eq!(out.len(), 2);
        assert!(
            out.iter()
                .flatten()
                .all(|p| p.1 <= 1.0 + 1e-9 && p.1 >= -1e-9)
        );
        let mut out = Vec::new();
        clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], &mut out);
        assert!(out.is_empty());
        // A line wholly inside stays one piece, bit for bit.
        let pts: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64 / 99.0, 0.5 + 0.4 * (i as f64 * 0.37).sin()))
            .collect();
        let mut out = Vec::new();
        clip_polyline(&pts, &mut out);
        assert_eq!(out, vec![pts]);
    }
}
