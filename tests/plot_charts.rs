//! The chart kinds bogieval's report draws, built from paper-like data: each renders to
//! well-formed standalone SVG that shows its title, axis labels and legend labels.
//!
//! Set `BOGIEVAL_PLOT_DIR=/some/dir` to also write every example SVG there for a look.

use bogieval::plot::{
    Bar, Chart, ErrorBar, HLine, PlotError, Series, Span, SpanKind, Style, render_grid, render_svg,
};
use quick_xml::Reader;
use quick_xml::events::Event;

/// Parse `svg` as XML: exactly one root `<svg>` element, every tag closed; returns the text
/// content of every `<text>` element, trimmed, entities resolved.
fn parse(svg: &str) -> Vec<String> {
    let mut reader = Reader::from_str(svg);
    let mut depth = 0usize;
    let mut roots = 0usize;
    let mut texts = Vec::new();
    let mut in_text: Option<String> = None;
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => {
                if depth == 0 {
                    roots += 1;
                    assert_eq!(e.name().as_ref(), b"svg", "root element");
                }
                if e.name().as_ref() == b"text" {
                    in_text = Some(String::new());
                }
                depth += 1;
            }
            Event::Empty(_) => assert!(depth > 0, "element outside the root"),
            Event::End(e) => {
                depth -= 1;
                if e.name().as_ref() == b"text" {
                    texts.push(in_text.take().unwrap().trim().to_string());
                }
            }
            Event::Text(t) => {
                let s = t.decode().unwrap();
                if let Some(buf) = in_text.as_mut() {
                    buf.push_str(&s);
                } else {
                    assert!(depth > 0 || s.trim().is_empty(), "text outside the root");
                }
            }
            Event::GeneralRef(r) => {
                let name = r.decode().unwrap();
                let c = match name.as_ref() {
                    "lt" => "<",
                    "gt" => ">",
                    "amp" => "&",
                    "quot" => "\"",
                    "apos" => "'",
                    other => panic!("unexpected entity &{other};"),
                };
                if let Some(buf) = in_text.as_mut() {
                    buf.push_str(c);
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "unclosed elements");
    assert_eq!(roots, 1, "one root element");
    texts
}

/// Check the document shell and that every string in `want` is the content of some `<text>`.
fn check(svg: &str, w: u32, h: u32, want: &[&str]) {
    assert!(svg.starts_with("<svg"), "starts with <svg: {}", &svg[..40]);
    let head = &svg[..svg.find('>').unwrap()];
    assert!(head.contains(&format!("width=\"{w}\"")), "{head}");
    assert!(head.contains(&format!("height=\"{h}\"")), "{head}");
    assert!(head.contains(&format!("viewBox=\"0 0 {w} {h}\"")), "{head}");
    assert!(
        head.contains("xmlns=\"http://www.w3.org/2000/svg\""),
        "{head}"
    );
    let texts = parse(svg);
    for s in want {
        assert!(
            texts.iter().any(|t| t == s),
            "text {s:?} missing; texts: {texts:?}"
        );
    }
}

fn dump(name: &str, svg: &str) {
    if let Ok(dir) = std::env::var("BOGIEVAL_PLOT_DIR") {
        std::fs::write(std::path::Path::new(&dir).join(name), svg).unwrap();
    }
}

/// A small deterministic generator (64-bit LCG), so the examples need no rand dependency.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic vertical alignment like the paper's Fig. 5: 300 cosines of wavelengths
/// 3-120 m with random phases, faded in over the first 100 m, scaled to `peak_mm`.
fn track(peak_mm: f64, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = Lcg(seed);
    let comps: Vec<(f64, f64, f64)> = (0..300)
        .map(|k| {
            let lambda = 3.0 + 117.0 * k as f64 / 299.0;
            let om = 2.0 * std::f64::consts::PI / lambda;
            (
                om,
                1.0 / (om * om + 0.7),
                2.0 * std::f64::consts::PI * rng.next(),
            )
        })
        .collect();
    let raw: Vec<(f64, f64)> = (0..=40_000)
        .map(|i| {
            let x = i as f64 * 0.05;
            let u = (x / 100.0).min(1.0);
            let f = 6.0 * u.powi(5) - 15.0 * u.powi(4) + 10.0 * u.powi(3);
            let s: f64 = comps
                .iter()
                .map(|(om, a, ph)| a * (om * x + ph).cos())
                .sum();
            (x, f * s)
        })
        .collect();
    let max = raw.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    raw.into_iter()
        .map(|(x, y)| (x, y * peak_mm / max))
        .collect()
}

fn track_charts() -> Vec<Chart> {
    [("QN1", 6.0, 1), ("QN2", 10.0, 2)]
        .into_iter()
        .map(|(q, peak, seed)| {
            Chart::new(
                format!("Synthesised vertical alignment, {q}"),
                "distance x (m)",
                "η (mm)",
            )
            .with_series(Series::new(q, track(peak, seed), Style::Line))
        })
        .collect()
}

const CHANNELS: [&str; 4] = ["axle1", "axle2", "frame1", "frame2"];

fn rms_vs_speed() -> Chart {
    let mut c = Chart::new(
        "RMS acceleration against speed",
        "speed (km/h)",
        "RMS acceleration (m/s²)",
    );
    for (i, ch) in CHANNELS.iter().enumerate() {
        let gain = 1.0 + 0.1 * i as f64;
        for (q, level, style) in [("QN1", 0.16, Style::Dashed), ("QN2", 1.0, Style::Line)] {
            let pts = (50..=140)
                .step_by(10)
                .map(|v| {
                    let v = v as f64;
                    (v, level * gain * 1.4 * (v / 137.0).powf(1.8))
                })
                .collect();
            c = c.with_series(Series::new(format!("{ch} {q}"), pts, style).with_color(i));
        }
        for (v, lo, hi, mean) in [(117.0, 0.75, 1.23, 0.96), (137.0, 0.93, 1.93, 1.48)] {
            c = c.with_error_bar(ErrorBar {
                x: v + 1.2 * i as f64 - 1.8,
                lo: lo * gain,
                hi: hi * gain,
                mid: Some(mean * gain),
                label: format!("{ch} measured"),
                color: Some(i),
            });
        }
    }
    c
}

fn group_panels() -> Vec<Chart> {
    let mut rng = Lcg(7);
    CHANNELS
        .iter()
        .map(|ch| {
            let bars: Vec<Bar> = (1..=25)
                .map(|k| Bar {
                    x: k as f64,
                    height: 0.75 + 0.48 * rng.next(),
                    label: Some(k.to_string()),
                })
                .collect();
            let mean = bars.iter().map(|b| b.height).sum::<f64>() / bars.len() as f64;
            Chart::new(
                format!("{ch}, 117 km/h"),
                "sequence",
                "RMS acceleration (m/s²)",
            )
            .with_bars(bars, "measured sequences")
            .with_hline(HLine {
                y: mean,
                label: "measured mean".into(),
                dashed: true,
                color: Some(6),
            })
            .with_hline(HLine {
                y: 0.6,
                label: "simulated QN1".into(),
                dashed: false,
                color: Some(0),
            })
            .with_hline(HLine {
                y: 1.0,
                label: "simulated QN2".into(),
                dashed: false,
                color: Some(1),
            })
        })
        .collect()
}

fn speed_profile() -> Chart {
    let pts: Vec<(f64, f64)> = (0..=18_000)
        .map(|i| {
            let t = i as f64 * 0.1;
            let v = if t < 200.0 {
                117.0 * t / 200.0
            } else if t < 900.0 {
                117.0 + 0.6 * (t * 0.05).sin()
            } else if t < 1100.0 {
                117.0 + 20.0 * (t - 900.0) / 200.0
            } else {
                137.0 + 0.5 * (t * 0.07).cos()
            };
            (t, v)
        })
        .collect();
    let mut c = Chart::new("Speed and detected sequences", "time (s)", "speed (km/h)")
        .with_series(Series::new("GPS speed", pts, Style::Line));
    for k in 0..12 {
        let t0 = 220.0 + 55.0 * k as f64;
        c = c.with_span(Span {
            x0: t0,
            x1: t0 + 20.0,
            label: "sequence".into(),
            kind: SpanKind::Accepted,
        });
    }
    for t0 in [880.0, 1000.0, 1400.0] {
        c = c.with_span(Span {
            x0: t0,
            x1: t0 + 20.0,
            label: "rejected window".into(),
            kind: SpanKind::Rejected,
        });
    }
    c
}

fn psd() -> Chart {
    let mut rng = Lcg(11);
    let f: Vec<f64> = (1..=2000).map(|i| i as f64 * 0.05).collect();
    let model = |f: f64| {
        0.02 / (1.0 + (f / 8.0).powi(4)) * (1.0 + 30.0 / (1.0 + ((f - 9.0) / 1.0).powi(2)))
    };
    let meas = f
        .iter()
        .map(|&f| (f, model(f) * (0.3 + 1.4 * rng.next())))
        .collect();
    let sim = f.iter().map(|&f| (f, model(f))).collect();
    Chart::new(
        "PSD of axle1 acceleration",
        "frequency (Hz)",
        "PSD ((m/s²)²/Hz)",
    )
    .with_series(Series::new("measured", meas, Style::Line))
    .with_series(Series::new("simulated QN2", sim, Style::Line))
    .with_log_x(true)
    .with_log_y(true)
}

#[test]
fn track_panels_render() {
    let svg = render_grid(&track_charts(), 1, 900, 600).unwrap();
    dump("track.svg", &svg);
    check(
        &svg,
        900,
        600,
        &[
            "Synthesised vertical alignment, QN1",
            "Synthesised vertical alignment, QN2",
            "distance x (m)",
            "η (mm)",
            "1000",
        ],
    );
    // 2 x 40 001 points are downsampled to a few thousand per panel.
    assert!(svg.len() < 200_000, "SVG of {} bytes", svg.len());
}

#[test]
fn rms_against_speed_renders_with_legend() {
    let svg = render_svg(&rms_vs_speed(), 900, 600).unwrap();
    dump("rms_speed.svg", &svg);
    check(
        &svg,
        900,
        600,
        &[
            "RMS acceleration against speed",
            "speed (km/h)",
            "RMS acceleration (m/s²)",
            "axle1 QN1",
            "frame2 QN2",
            "axle2 measured",
        ],
    );
}

#[test]
fn group_panels_render_in_a_grid() {
    let svg = render_grid(&group_panels(), 2, 1000, 700).unwrap();
    dump("groups.svg", &svg);
    check(
        &svg,
        1000,
        700,
        &[
            "axle1, 117 km/h",
            "frame2, 117 km/h",
            "sequence",
            "measured sequences",
            "measured mean",
            "simulated QN1",
            "simulated QN2",
        ],
    );
}

#[test]
fn speed_profile_renders_spans_and_legend() {
    let svg = render_svg(&speed_profile(), 900, 400).unwrap();
    dump("speed.svg", &svg);
    check(
        &svg,
        900,
        400,
        &[
            "time (s)",
            "speed (km/h)",
            "GPS speed",
            "sequence",
            "rejected window",
        ],
    );
    // 12 accepted spans + 3 rejected ones (a translucent fill each), plus hatching.
    assert!(
        svg.matches("opacity=\"0.2\"").count() >= 12,
        "accepted fills"
    );
}

#[test]
fn psd_renders_log_log() {
    let svg = render_svg(&psd(), 800, 500).unwrap();
    dump("psd.svg", &svg);
    check(
        &svg,
        800,
        500,
        &[
            "frequency (Hz)",
            "PSD ((m/s²)²/Hz)",
            "measured",
            "simulated QN2",
            "1",
            "10",
        ],
    );
}

#[test]
fn output_is_deterministic() {
    for c in [rms_vs_speed(), speed_profile(), psd()] {
        assert_eq!(render_svg(&c, 700, 450), render_svg(&c.clone(), 700, 450));
    }
    let g = group_panels();
    assert_eq!(render_grid(&g, 2, 800, 600), render_grid(&g, 2, 800, 600));
}

#[test]
fn text_is_escaped() {
    let c = Chart::new("a < b & c > d", "x \"quoted\"", "y 'apos'")
        .with_series(Series::new(
            "s<1>",
            vec![(0.0, 1.0), (1.0, 2.0)],
            Style::Line,
        ))
        .with_series(Series::new(
            "s&2",
            vec![(0.0, 2.0), (1.0, 1.0)],
            Style::Line,
        ));
    let svg = render_svg(&c, 500, 300).unwrap();
    check(
        &svg,
        500,
        300,
        &["a < b & c > d", "x \"quoted\"", "s<1>", "s&2"],
    );
}

#[test]
fn grid_errors_are_clear() {
    assert_eq!(
        render_grid(&[], 2, 800, 600),
        Err(PlotError::EmptyGrid { panels: 0, cols: 2 })
    );
    let e = render_grid(&group_panels(), 0, 800, 600).unwrap_err();
    assert!(e.to_string().contains("0 columns"), "{e}");
    let e = render_svg(&psd(), 60, 40).unwrap_err();
    assert!(matches!(e, PlotError::TooSmall { .. }), "{e}");
    assert!(e.to_string().contains("60x40 px"), "{e}");
}

#[test]
fn legend_only_for_two_or_more_labelled_items() {
    let pts = vec![(0.0, 1.0), (1.0, 2.0), (2.0, 1.5)];
    let one = Chart::new("t", "x (s)", "y (m)").with_series(Series::new(
        "alone",
        pts.clone(),
        Style::Line,
    ));
    assert!(!parse(&render_svg(&one, 500, 300).unwrap()).contains(&"alone".to_string()));
    let two = one
        .clone()
        .with_series(Series::new("", pts.clone(), Style::Markers))
        .with_hline(HLine {
            y: 1.2,
            label: "level".into(),
            dashed: true,
            color: Some(4),
        });
    let texts = parse(&render_svg(&two, 500, 300).unwrap());
    assert!(texts.contains(&"alone".to_string()) && texts.contains(&"level".to_string()));
    // Items sharing a label and look share one entry.
    let dup = two.with_hline(HLine {
        y: 1.8,
        label: "level".into(),
        dashed: true,
        color: Some(4),
    });
    let texts = parse(&render_svg(&dup, 500, 300).unwrap());
    assert_eq!(texts.iter().filter(|t| *t == "level").count(), 1);
    // A different look is a different entry.
    let other = dup.with_hline(HLine {
        y: 1.9,
        label: "level".into(),
        dashed: false,
        color: Some(4),
    });
    let texts = parse(&render_svg(&other, 500, 300).unwrap());
    assert_eq!(texts.iter().filter(|t| *t == "level").count(), 2);
}

#[test]
fn dense_markers_are_drawn_once_per_pixel() {
    let pts: Vec<(f64, f64)> = (0..100_000)
        .map(|i| ((i % 100) as f64, (i % 7) as f64))
        .collect();
    let c = Chart::new("scatter", "x", "y").with_series(Series::new("s", pts, Style::Markers));
    let svg = render_svg(&c, 600, 400).unwrap();
    let circles = svg.matches("<circle").count();
    assert_eq!(circles, 700, "100 x 7 distinct positions");
}
