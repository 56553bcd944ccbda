//! The HTML report and the SVG plots on a paper-like report (25 and 20 sequences at 117 and
//! 137 km/h, plus an unjudged group of 2).
//!
//! Set `REPORT_PREVIEW_DIR=/some/folder` to also write the whole report folder there (for
//! looking at it in a browser).

mod report_common;

use bogieval::report::plots::{figure_refs, figures};
use bogieval::report::{FigurePlace, HtmlReport, ReportFormat, write_reports};
use report_common::{NASTY_FILE, build_report};

fn html_of(r: &bogieval::report::ValidationReport) -> String {
    String::from_utf8(HtmlReport.render(r).unwrap().remove(0).bytes).unwrap()
}

#[test]
fn html_is_self_contained_and_inlines_every_figure() {
    let r = build_report(25, 20, 60);
    let html = html_of(&r);
    assert!(html.starts_with("<!DOCTYPE html>"));
    for banned in [
        "http://", "https://", "<script", "<link", "@import", "url(", " src=", "<img", "<iframe",
    ] {
        assert!(!html.contains(banned), "HTML contains `{banned}`");
    }
    let figs = figures(&r).unwrap();
    // The Markdown's figure links list exactly the drawn figures.
    let refs = figure_refs(&r);
    assert_eq!(
        refs.iter().map(|f| (&f.path, f.place)).collect::<Vec<_>>(),
        figs.iter().map(|f| (&f.path, f.place)).collect::<Vec<_>>()
    );
    // 3 groups of RMS bars, 2 groups with PSDs, RMS against speed, 1 speed profile.
    assert_eq!(figs.len(), 7);
    assert_eq!(
        figs.iter()
            .filter(|f| matches!(f.place, FigurePlace::Group(_)))
            .count(),
        5
    );
    assert_eq!(html.matches("<svg").count(), figs.len());
    assert_eq!(html.matches("</svg>").count(), figs.len());
    assert_eq!(html.matches("<figure>").count(), figs.len());
    // Print CSS and the coloured verdict.
    assert!(html.contains("@media print"));
    assert!(html.contains("<div class=\"verdict fail\">"));
    assert!(html.contains("<td class=\"fail\">FAIL</td>"));
    assert!(html.contains("<td class=\"inconclusive\">inconclusive</td>"));
    assert!(html.contains("<td class=\"pass\">pass</td>"));
    assert!(html.contains("<td class=\"skip\">not judged</td>"));
    // Tables balanced.
    assert_eq!(
        html.matches("<table").count(),
        html.matches("</table>").count()
    );
}

#[test]
fn html_escapes_text_from_inputs() {
    let r = build_report(4, 3, 8);
    let html = html_of(&r);
    assert!(!html.contains(NASTY_FILE), "raw file name in HTML");
    assert!(!html.contains("<b>"));
    assert!(html.contains("run_2 &lt;b&gt;&amp;&quot;x&quot;|*&#39;.csv"));
    // The reasons with their numbers are there, escaped text intact.
    assert!(html.contains("frame1 at 137 km/h: simulated QN2 2.20 m/s² is 35.0 % above"));
}

#[test]
fn an_inconclusive_campaign_has_its_own_colour_and_words() {
    // 4 and 3 sequences cannot rule out 1.5 x the limits: the campaign is inconclusive.
    let r = build_report(4, 3, 8);
    assert_eq!(
        r.comparison.verdict.outcome,
        bogieval::compare::Outcome::Inconclusive
    );
    let html = html_of(&r);
    assert!(html.contains("<div class=\"verdict inconclusive\">"));
    assert!(html.contains("<span class=\"word\">INCONCLUSIVE</span>"));
    assert!(html.contains(".verdict.inconclusive { background: var(--inc-bg)"));
    assert!(html.contains("Inconclusive, and what would decide:"));
    assert!(html.contains("<title>bogieval validation report: INCONCLUSIVE</title>"));
}

#[test]
fn plot_files_are_standalone_svg() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("paper");
    let r = build_report(25, 20, 60);
    let w = write_reports(&dir, &r, None).unwrap();
    let svgs: Vec<_> = w
        .files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    assert_eq!(svgs.len(), 7);
    for p in &svgs {
        assert!(p.starts_with(dir.join("plots")));
        let text = std::fs::read_to_string(p).unwrap();
        assert!(
            text.contains("<svg") && text.contains("viewBox"),
            "{}",
            p.display()
        );
        assert!(
            text.contains("xmlns=\"http://www.w3.org/2000/svg\""),
            "{}",
            p.display()
        );
    }
    let names: Vec<String> = svgs
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.contains(&"rms_g1_117_km_h.svg".to_string()),
        "{names:?}"
    );
    assert!(names.contains(&"rms_vs_speed.svg".to_string()));
    assert!(dir.join("report.html").is_file());
    if let Ok(preview) = std::env::var("REPORT_PREVIEW_DIR") {
        let w = write_reports(std::path::Path::new(&preview), &r, None).unwrap();
        eprintln!("preview written to {}", w.dir.display());
    }
}

/// Every group table sits in a box that scrolls sideways and may take the window's width
/// (in Chromium at 1400 px the last column, "check vs QN2", was cut off at the 1180 px text
/// column); the page's style gives that box its overflow and its width.
#[test]
fn group_tables_scroll_inside_a_box_that_may_be_wider_than_the_text() {
    let r = build_report(25, 20, 60);
    let html = html_of(&r);
    let groups = html.matches("<table class=\"group\">").count();
    assert_eq!(groups, r.comparison.groups.len());
    assert_eq!(
        html.matches("<div class=\"wide bleed\"><table class=\"group\">")
            .count(),
        groups
    );
    let style = &html[html.find("<style>").unwrap()..html.find("</style>").unwrap()];
    assert!(style.contains(".wide { overflow-x: auto; }"), "{style}");
    let bleed = &style[style.find(".wide.bleed {").unwrap()..];
    let bleed = &bleed[..bleed.find('}').unwrap()];
    for rule in [
        "width: max-content",
        "max-width: calc(100vw - 3rem)",
        "min-width: 100%",
    ] {
        assert!(bleed.contains(rule), "{bleed}");
    }
}
