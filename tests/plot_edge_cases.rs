//! Degenerate and hostile inputs: every one gives well-formed SVG or a clear `PlotError`,
//! never a panic; long lines keep their extremes; explicit ranges clip.

use bogieval::plot::{
    Bar, Chart, ErrorBar, HLine, PlotError, Series, Span, SpanKind, Style, downsample_minmax,
    render_grid, render_svg,
};
use proptest::prelude::*;
use quick_xml::Reader;
use quick_xml::events::Event;

/// Well-formed XML with one `<svg>` root; returns the `points` of every `<polyline>` with
/// the given stroke colour, as pixel pairs.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(i32, i32)>> {
    assert!(svg.starts_with("<svg"));
    let mut reader = Reader::from_str(svg);
    let (mut depth, mut roots) = (0usize, 0usize);
    let mut out = Vec::new();
    loop {
        let ev = reader.read_event().expect("well-formed XML");
        let empty = matches!(ev, Event::Empty(_));
        match ev {
            Event::Start(e) | Event::Empty(e) => {
                if depth == 0 {
                    roots += 1;
                    assert_eq!(e.name().as_ref(), b"svg");
                }
                if !empty {
                    depth += 1;
                }
                if e.name().as_ref() == b"polyline" {
                    let attr = |n: &str| {
                        e.try_get_attribute(n)
                            .unwrap()
                            .map(|a| String::from_utf8(a.value.to_vec()).unwrap())
                    };
                    if attr("stroke").as_deref() == Some(stroke) {
                        let pts = attr("points").unwrap();
                        out.push(
                            pts.split_whitespace()
                                .map(|p| {
                                    let (x, y) = p.split_once(',').unwrap();
                                    (x.parse().unwrap(), y.parse().unwrap())
                                })
                                .collect(),
                        );
                    }
                }
            }
            Event::End(_) => depth -= 1,
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!((depth, roots), (0, 1), "balanced, one root");
    out
}

const BLUE: &str = "#0072B2";

fn well_formed(svg: &str) {
    polylines(svg, BLUE);
}

fn line(points: Vec<(f64, f64)>) -> Chart {
    Chart::new("t", "x (m)", "y (mm)").with_series(Series::new("s", points, Style::Line))
}

#[test]
fn no_series_draws_axes_and_says_no_data() {
    let svg = render_svg(&Chart::new("empty", "x (m)", "y (mm)"), 600, 400).unwrap();
    well_formed(&svg);
    assert!(svg.contains("no data") && svg.contains("empty"));
    let svg = render_svg(&Chart::default(), 600, 400).unwrap();
    well_formed(&svg);
}

#[test]
fn one_point_and_all_equal() {
    let svg = render_svg(&line(vec![(3.0, 7.0)]), 600, 400).unwrap();
    well_formed(&svg);
    assert!(svg.contains("<circle"), "a lone point is shown as a marker");
    assert!(!svg.contains("no data"));
    let flat: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 2.5)).collect();
    let svg = render_svg(&line(flat), 600, 400).unwrap();
    assert_eq!(polylines(&svg, BLUE).len(), 1);
    let same_x: Vec<(f64, f64)> = (0..10).map(|i| (1.0, i as f64)).collect();
    well_formed(&render_svg(&line(same_x), 600, 400).unwrap());
    let zeros = vec![(0.0, 0.0); 5];
    well_formed(&render_svg(&line(zeros).with_log_y(false), 600, 400).unwrap());
}

#[test]
fn nan_and_inf_break_the_line() {
    let mut pts: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i as f64).sin())).collect();
    pts[20].1 = f64::NAN;
    pts[35].0 = f64::INFINITY;
    let svg = render_svg(&line(pts), 600, 400).unwrap();
    let pl = polylines(&svg, BLUE);
    assert_eq!(pl.len(), 3, "two gaps, three pieces: {pl:?}");
    let all_bad = vec![(f64::NAN, 1.0), (1.0, f64::NEG_INFINITY)];
    let svg = render_svg(&line(all_bad), 600, 400).unwrap();
    assert!(svg.contains("no data"));
}

#[test]
fn non_positive_values_are_dropped_on_log_axes() {
    let pts = vec![
        (1.0, -1.0),
        (2.0, 0.0),
        (3.0, 10.0),
        (4.0, 100.0),
        (5.0, -3.0),
    ];
    let svg = render_svg(&line(pts.clone()).with_log_y(true), 600, 400).unwrap();
    assert_eq!(polylines(&svg, BLUE).len(), 1);
    assert!(
        svg.contains(">\n10\n<") || svg.contains("100"),
        "decade labels"
    );
    let neg = vec![(1.0, -1.0), (2.0, -2.0)];
    let svg = render_svg(&line(neg).with_log_y(true).with_log_x(true), 600, 400).unwrap();
    assert!(svg.contains("no data"));
    // Bars and error bars on a log y axis: bases and non-positive ends clip to the bottom.
    let c = Chart::new("log bars", "sequence", "RMS (m/s²)")
        .with_bars(
            vec![
                Bar {
                    x: 1.0,
                    height: 0.5,
                    label: None,
                },
                Bar {
                    x: 2.0,
                    height: -1.0,
                    label: None,
                },
            ],
            "bars",
        )
        .with_error_bar(ErrorBar {
            x: 1.5,
            lo: -1.0,
            hi: 2.0,
            mid: Some(0.0),
            label: "e".into(),
            color: None,
        })
        .with_log_y(true);
    well_formed(&render_svg(&c, 600, 400).unwrap());
}

#[test]
fn explicit_ranges_are_checked_and_clip() {
    let c = line(vec![(0.0, 0.0), (1.0, 1.0)]).with_y_range(1.0, 1.0);
    let e = render_svg(&c, 600, 400).unwrap_err();
    assert!(
        matches!(e, PlotError::InvalidRange { axis: "y", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("y range 1..1"), "{e}");
    let c = line(vec![(1.0, 1.0)])
        .with_log_x(true)
        .with_x_range(-1.0, 10.0);
    let e = render_svg(&c, 600, 400).unwrap_err();
    assert!(e.to_string().contains("positive lower bound"), "{e}");
    let c = line(vec![(1.0, 1.0)]).with_x_range(f64::NAN, 1.0);
    assert!(render_svg(&c, 600, 400).is_err());

    // A line far outside the chosen range stays inside the frame.
    let pts: Vec<(f64, f64)> = (0..200)
        .map(|i| (i as f64, 50.0 * (i as f64 * 0.1).sin()))
        .collect();
    let c = line(pts)
        .with_x_range(20.0, 120.0)
        .with_y_range(-10.0, 10.0);
    let svg = render_svg(&c, 600, 400).unwrap();
    let all: Vec<(i32, i32)> = polylines(&svg, BLUE).into_iter().flatten().collect();
    assert!(!all.is_empty());
    let (ymin, ymax) = (
        all.iter().map(|p| p.1).min().unwrap(),
        all.iter().map(|p| p.1).max().unwrap(),
    );
    let (xmin, xmax) = (
        all.iter().map(|p| p.0).min().unwrap(),
        all.iter().map(|p| p.0).max().unwrap(),
    );
    // The frame is the first unfilled rect drawn in the ink colour.
    let frame = svg
        .lines()
        .find(|l| l.starts_with("<rect") && l.contains("stroke=\"#222222\""))
        .unwrap();
    let num = |k: &str| -> i32 {
        let s = &frame[frame.find(&format!(" {k}=\"")).unwrap() + k.len() + 3..];
        s[..s.find('"').unwrap()].parse().unwrap()
    };
    let (fx, fy, fw, fh) = (num("x"), num("y"), num("width"), num("height"));
    assert!(
        ymin >= fy && ymax <= fy + fh,
        "y {ymin}..{ymax} in {fy}+{fh}"
    );
    assert!(
        xmin >= fx && xmax <= fx + fw,
        "x {xmin}..{xmax} in {fx}+{fw}"
    );
    assert!(
        ymin <= fy + 1 && ymax >= fy + fh - 1,
        "clipped at the frame"
    );
}

#[test]
fn downsampling_keeps_the_peaks_of_a_long_line() {
    // 200 000 points of small noise with one spike up and one down.
    let mut state = 1u64;
    let mut pts: Vec<(f64, f64)> = (0..200_000)
        .map(|i| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
            (i as f64 * 0.01, ((state >> 40) as f64 / 16_777_216.0) - 0.5)
        })
        .collect();
    pts[123_457].1 = 9.0;
    pts[77_777].1 = -7.0;

    let d = downsample_minmax(&pts, 1000);
    assert!(d.len() <= 2002, "{} points", d.len());
    assert!(d.contains(&pts[123_457]) && d.contains(&pts[77_777]));

    let full = render_svg(&line(pts.clone()), 800, 400).unwrap();
    let shown: Vec<(i32, i32)> = polylines(&full, BLUE).into_iter().flatten().collect();
    assert!(shown.len() < 6000, "{} points drawn", shown.len());
    // The same chart with only the extremes and the ends: identical ranges, so the spikes
    // must reach exactly the same pixel rows.
    let sparse = vec![pts[0], pts[77_777], pts[123_457], pts[199_999]];
    let reference = render_svg(&line(sparse), 800, 400).unwrap();
    let refpts: Vec<(i32, i32)> = polylines(&reference, BLUE).into_iter().flatten().collect();
    let ys = |v: &[(i32, i32)]| {
        (
            v.iter().map(|p| p.1).min().unwrap(),
            v.iter().map(|p| p.1).max().unwrap(),
        )
    };
    assert_eq!(ys(&shown), ys(&refpts));
}

#[test]
fn odd_bars_spans_hlines_and_error_bars() {
    let c = Chart::new("odd", "x", "y")
        .with_bars(
            vec![Bar {
                x: 0.0,
                height: 0.0,
                label: Some("only".into()),
            }],
            "",
        )
        .with_span(Span {
            x0: 5.0,
            x1: -5.0,
            label: "reversed".into(),
            kind: SpanKind::Accepted,
        })
        .with_span(Span {
            x0: f64::NAN,
            x1: 1.0,
            label: "nan".into(),
            kind: SpanKind::Rejected,
        })
        .with_span(Span {
            x0: 0.0,
            x1: f64::INFINITY,
            label: "to the end".into(),
            kind: SpanKind::Rejected,
        })
        .with_hline(HLine {
            y: f64::NAN,
            label: "nan line".into(),
            dashed: true,
            color: Some(99),
        })
        .with_error_bar(ErrorBar {
            x: 0.0,
            lo: 3.0,
            hi: -3.0,
            mid: Some(f64::NAN),
            label: "swapped".into(),
            color: None,
        });
    well_formed(&render_svg(&c, 500, 300).unwrap());
    // Negative bars hang from zero.
    let c = Chart::new("neg", "sequence", "y").with_bars(
        (0..5)
            .map(|i| Bar {
                x: i as f64,
                height: -(i as f64),
                label: None,
            })
            .collect(),
        "bars",
    );
    well_formed(&render_svg(&c, 500, 300).unwrap());
}

#[test]
fn extreme_magnitudes() {
    for pts in [
        vec![(0.0, -1e300), (1.0, 1e300)],
        vec![(0.0, 1e-300), (1.0, 2e-300)],
        vec![(1e15, 1.0), (1e15 + 1.0, 2.0)],
        vec![(0.0, 1.0), (1.0, 1.0 + 1e-13)],
        vec![(0.0, f64::MAX), (1.0, f64::MIN)],
    ] {
        well_formed(&render_svg(&line(pts.clone()), 500, 300).unwrap());
        well_formed(&render_svg(&line(pts).with_log_y(true), 500, 300).unwrap());
    }
}

#[test]
fn tiny_canvas_is_an_error_not_a_panic() {
    for (w, h) in [(0, 0), (1, 1), (100, 40), (60, 500)] {
        match render_svg(&line(vec![(0.0, 1.0), (1.0, 2.0)]), w, h) {
            Err(PlotError::TooSmall { .. }) => {}
            other => panic!("{w}x{h}: {other:?}"),
        }
    }
    assert!(matches!(
        render_svg(&line(vec![(0.0, 1.0)]), 100_000, 600),
        Err(PlotError::TooLarge { .. })
    ));
    // Too many panels for the canvas.
    let charts = vec![line(vec![(0.0, 1.0)]); 30];
    assert!(matches!(
        render_grid(&charts, 10, 300, 200),
        Err(PlotError::TooSmall { .. })
    ));
}

fn special() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e3..1e3f64,
        Just(0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e-300),
        Just(5.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Whatever the numbers, the result is well-formed SVG or a typed error.
    #[test]
    fn never_panics(
        pts in proptest::collection::vec((special(), special()), 0..40),
        bars in proptest::collection::vec((special(), special()), 0..6),
        hl in proptest::collection::vec(special(), 0..3),
        eb in proptest::collection::vec((special(), special(), special()), 0..4),
        sp in proptest::collection::vec((special(), special(), any::<bool>()), 0..4),
        style in 0usize..4,
        log_x in any::<bool>(),
        log_y in any::<bool>(),
        range in proptest::option::of((special(), special())),
    ) {
        let style = [Style::Line, Style::Dashed, Style::Markers, Style::LineMarkers][style];
        let mut c = Chart::new("p", "x", "y")
            .with_series(Series::new("a", pts.clone(), style))
            .with_series(Series::new("b", pts.into_iter().rev().collect(), Style::Line))
            .with_bars(bars.into_iter().map(|(x, h)| Bar { x, height: h, label: Some("b".into()) }).collect(), "bars")
            .with_log_x(log_x)
            .with_log_y(log_y);
        for y in hl {
            c = c.with_hline(HLine { y, label: "h".into(), dashed: true, color: None });
        }
        for (x, lo, hi) in eb {
            c = c.with_error_bar(ErrorBar { x, lo, hi, mid: Some(lo), label: "e".into(), color: None });
        }
        for (x0, x1, rej) in sp {
            let kind = if rej { SpanKind::Rejected } else { SpanKind::Accepted };
            c = c.with_span(Span { x0, x1, label: "s".into(), kind });
        }
        c.y_range = range;
        match render_svg(&c, 400, 300) {
            Ok(svg) => well_formed(&svg),
            Err(PlotError::InvalidRange { .. }) => prop_assert!(range.is_some()),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}
