//! `report.html`: the report as one self-contained HTML file.
//!
//! Inline CSS (screen and print), inline SVG figures (the same drawings as `plots/*.svg`, with
//! the XML namespace attributes dropped: the HTML parser places `<svg>` in the SVG namespace
//! itself), no script, no external link, font or image, so it opens offline and prints. Every
//! text from inputs is HTML-escaped. Pass and fail are coloured and also written out, so the
//! report reads the same in black and white.

use super::doc::{self, Align, Cell, Col, Status, Table};
use super::text::{group_summary, html as esc, judgement_words};
use super::{Figure, FigurePlace, OutputFile, ReportError, ReportFormat, ValidationReport};
use bogieval_compare::{GroupComparison, Judgement, Outcome, Verdict};
use std::fmt::Write;

/// The HTML report, `report.html`.
pub struct HtmlReport;

impl ReportFormat for HtmlReport {
    fn name(&self) -> &str {
        "HTML report"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        let figures = super::plots::figures(r)?;
        Ok(vec![OutputFile {
            path: "report.html".into(),
            bytes: render_html(r, &figures).into_bytes(),
        }])
    }
}

const CSS: &str = r#"
:root { --pass: #116329; --pass-bg: #dafbe1; --fail: #a40e26; --fail-bg: #ffebe9;
  --inc: #7d4e00; --inc-bg: #fff1c2; --skip: #57606a; --skip-bg: #eaeef2; --line: #d0d7de;
  --head: #f6f8fa; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
  color: #1f2328; margin: 0 auto; padding: 1.5rem 2rem 3rem; max-width: 1180px; line-height: 1.45;
  font-size: 15px; }
h1 { font-size: 1.7rem; margin: 0 0 .3rem; }
h2 { font-size: 1.3rem; border-bottom: 2px solid var(--line); padding-bottom: .2rem; margin-top: 2.2rem; }
h3 { font-size: 1.1rem; margin: 1.6rem 0 .4rem; }
.verdict { border-radius: 8px; padding: 1rem 1.3rem; margin: 1rem 0 1.4rem; border: 2px solid; }
.verdict.pass { background: var(--pass-bg); border-color: var(--pass); }
.verdict.fail { background: var(--fail-bg); border-color: var(--fail); }
.verdict.inconclusive { background: var(--inc-bg); border-color: var(--inc); }
.verdict .word { font-size: 1.6rem; font-weight: 700; letter-spacing: .05em; }
.verdict.pass .word { color: var(--pass); }
.verdict.fail .word { color: var(--fail); }
.verdict.inconclusive .word { color: var(--inc); }
.verdict ul { margin: .4rem 0 0; }
nav { font-size: .92rem; margin-bottom: 1rem; }
nav a { margin-right: .9rem; color: #0550ae; }
table { border-collapse: collapse; margin: .5rem 0 1rem; font-size: .9rem; }
th, td { border: 1px solid var(--line); padding: .28rem .55rem; vertical-align: top; }
table.group, table.compact { font-size: .86rem; }
td.nw { white-space: nowrap; }
table.group th, table.group td, table.compact th, table.compact td { padding: .25rem .45rem; }
th { background: var(--head); text-align: left; font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
td.num { white-space: nowrap; }
tbody tr:nth-child(even) td { background: #fbfcfd; }
td.pass { color: var(--pass); background: var(--pass-bg) !important; font-weight: 600; }
td.fail { color: var(--fail); background: var(--fail-bg) !important; font-weight: 700; }
td.inconclusive { color: var(--inc); background: var(--inc-bg) !important; font-weight: 600; }
td.skip { color: var(--skip); background: var(--skip-bg) !important; }
.tag { display: inline-block; border-radius: 4px; padding: 0 .45rem; font-size: .85rem; font-weight: 600; }
.tag.pass { color: var(--pass); background: var(--pass-bg); }
.tag.fail { color: var(--fail); background: var(--fail-bg); }
.tag.inconclusive { color: var(--inc); background: var(--inc-bg); }
.tag.skip { color: var(--skip); background: var(--skip-bg); }
.wide { overflow-x: auto; }
/* A group table (about 1230 px with two levels, wider with more) may take the window's width,
   centred on the text column, and scrolls inside its box only when the window is narrower
   still; one narrower than the column stays where the column starts. */
.wide.bleed { width: max-content; min-width: 100%; max-width: calc(100vw - 3rem);
  position: relative; left: 50%; transform: translateX(-50%); }
.note { color: #57606a; font-size: .88rem; }
figure { margin: 1rem 0 1.6rem; }
figure svg { display: block; max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { font-size: .88rem; color: #57606a; margin-top: .3rem; }
pre { background: var(--head); border: 1px solid var(--line); padding: .7rem; overflow-x: auto; font-size: .82rem; }
code { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; font-size: .88em; }
footer { margin-top: 3rem; font-size: .8rem; color: #57606a; }
@media print {
  @page { size: A4; margin: 14mm 12mm; }
  body { max-width: none; padding: 0; font-size: 10pt; }
  nav { display: none; }
  h2 { break-after: avoid; }
  h3 { break-after: avoid; }
  figure, .verdict, table.group { break-inside: avoid; }
  thead { display: table-header-group; }
  .wide { overflow: visible; }
  .wide.bleed { width: auto; max-width: none; left: 0; transform: none; }
  table { font-size: 8.5pt; }
  figure svg { border: none; }
  tbody tr:nth-child(even) td { background: none; }
  td.pass, td.fail, td.inconclusive, td.skip, .verdict, .tag { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"#;

/// The whole HTML document.
pub fn render_html(r: &ValidationReport, figures: &[Figure]) -> String {
    let mut s = String::new();
    let _ = write_all(&mut s, r, figures);
    s
}

fn write_all(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    let (outcome, by) = r.decision();
    let word = match by {
        super::DecidedBy::Statistical => outcome.word().to_string(),
        super::DecidedBy::Deterministic => format!("{} on the track geometry", outcome.word()),
    };
    writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>bogieval validation report: {word}</title>\n<style>{CSS}</style>\n</head>\n<body>"
    )?;
    writeln!(s, "<h1>bogieval validation report</h1>")?;
    writeln!(
        s,
        "<p class=\"note\">{} &middot; bogieval {} &middot; config <code>{}</code></p>",
        esc(&r.run.timestamp_utc),
        esc(&r.run.tool_version),
        esc(short_digest(&r.run.config_digest)),
    )?;
    super::deterministic::html_section(s, r, figures)?;
    if r.deterministic.is_some() {
        writeln!(
            s,
            "<h2 id=\"statistical\">{}</h2>",
            super::deterministic::STATISTICAL_TITLE
        )?;
    }
    verdict_box(s, r)?;
    writeln!(
        s,
        "<nav>{}<a href=\"#groups\">Groups</a><a href=\"#overview\">RMS against speed</a>\
         <a href=\"#verdict\">Verdict</a>{}<a href=\"#run\">Run</a><a href=\"#inputs\">Input files</a>\
         <a href=\"#rejected\">Rejected windows</a><a href=\"#warnings\">Warnings</a>\
         <a href=\"#sequences\">Sequences</a><a href=\"#config\">Config</a></nav>",
        if r.deterministic.is_some() {
            "<a href=\"#deterministic\">Deterministic</a>"
        } else {
            ""
        },
        if r.explanation.is_some() {
            "<a href=\"#explain\">What would explain it</a>"
        } else {
            ""
        }
    )?;
    groups_section(s, r, figures)?;
    overview_section(s, figures)?;
    verdict_section(s, r)?;
    super::external::html_section(s, r)?;
    explain_section(s, r, figures)?;
    run_section(s, r)?;
    inputs_section(s, r, figures)?;
    rejected_section(s, r)?;
    warnings_section(s, r)?;
    sequences_section(s, r)?;
    writeln!(
        s,
        "<h2 id=\"config\">Effective config</h2>\n<p>SHA-256 <code>{}</code></p>\n<pre>{}</pre>",
        esc(&r.run.config_digest),
        esc(&r.run.config_toml)
    )?;
    writeln!(
        s,
        "<footer>Written by bogieval {}. Units: RMS accelerations in m/s², speeds in km/h, \
         frequencies in Hz, times in s, deviations in %, track amplitudes in mm.</footer>\n</body>\n</html>",
        esc(&r.run.tool_version)
    )
}

fn short_digest(d: &str) -> &str {
    d.get(..12).unwrap_or(d)
}

fn verdict_box(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    let class = v.outcome.name();
    writeln!(s, "<div class=\"verdict {class}\">")?;
    writeln!(
        s,
        "<span class=\"word\">{}</span> &nbsp; {}",
        doc::verdict_word(v),
        esc(&doc::verdict_sentence(r))
    )?;
    let mut items = doc::failed_items(v);
    items.extend(doc::inconclusive_items(v));
    if !items.is_empty() {
        list(s, &items)?;
    }
    writeln!(s, "</div>")
}

/// One cell's content as HTML: input text escaped with [`esc`], our own text as it is.
pub(super) fn cell(c: &Cell) -> String {
    match c {
        Cell::Text(t) => esc(t),
        Cell::Lit(t) => t.clone(),
        Cell::Code(t) => format!("<code>{}</code>", esc(t)),
        Cell::Range(lo, hi) => format!("{lo}–{hi}"),
        Cell::Status(st) => status_word(*st).to_string(),
        Cell::Lines(ls) => ls.iter().map(|l| esc(l)).collect::<Vec<_>>().join("<br>"),
        Cell::Damaged(t) => format!("<span class=\"tag fail\">damaged</span> {}", esc(t)),
        Cell::Inline(cs) => cs.iter().map(cell).collect(),
    }
}

fn status_word(st: Status) -> &'static str {
    match st {
        Status::Pass => "pass",
        Status::Fail => "FAIL",
        Status::Inconclusive => "inconclusive",
        Status::NotJudged => "not judged",
        Status::NotApplicable => "n/a",
    }
}

/// A result cell, coloured by its class and written out.
fn status_td(st: Status) -> String {
    let class = match st {
        Status::Pass => " class=\"pass\"",
        Status::Fail => " class=\"fail\"",
        Status::Inconclusive => " class=\"inconclusive\"",
        Status::NotJudged => " class=\"skip\"",
        Status::NotApplicable => "",
    };
    format!("<td{class}>{}</td>", status_word(st))
}

fn td(col: &Col, c: &Cell) -> String {
    if let Cell::Status(st) = c {
        return status_td(*st);
    }
    let class = match (col.align, col.nowrap) {
        (Align::Right, _) => " class=\"num\"",
        (Align::Left, true) => " class=\"nw\"",
        (Align::Left, false) => "",
    };
    format!("<td{class}>{}</td>", cell(c))
}

/// A table in a horizontally scrolling box.
pub(super) fn table(s: &mut String, t: &Table) -> std::fmt::Result {
    let class = t
        .class
        .map(|c| format!(" class=\"{c}\""))
        .unwrap_or_default();
    write!(s, "<div class=\"wide\"><table{class}><thead><tr>")?;
    for c in &t.cols {
        match c.align {
            Align::Right => write!(s, "<th class=\"num\">{}</th>", c.head)?,
            Align::Left => write!(s, "<th>{}</th>", c.head)?,
        }
    }
    writeln!(s, "</tr></thead><tbody>")?;
    for row in &t.rows {
        s.push_str("<tr>");
        for (c, v) in t.cols.iter().zip(row) {
            s.push_str(&td(c, v));
        }
        writeln!(s, "</tr>")?;
    }
    writeln!(s, "</tbody></table></div>")
}

/// A bullet list.
pub(super) fn list(s: &mut String, items: &[Cell]) -> std::fmt::Result {
    writeln!(s, "<ul>")?;
    for it in items {
        writeln!(s, "<li>{}</li>", cell(it))?;
    }
    writeln!(s, "</ul>")
}

pub(super) fn figure(s: &mut String, f: &Figure) -> std::fmt::Result {
    writeln!(
        s,
        "<figure>\n{}\n<figcaption>{} (also <code>{}</code>)</figcaption>\n</figure>",
        inline_svg(&f.svg),
        esc(&f.caption),
        esc(&f.path)
    )
}

/// The SVG for inlining: without the XML prolog and namespace declarations (HTML's parser
/// supplies the SVG namespace), so the page holds no URL at all.
pub fn inline_svg(svg: &str) -> String {
    let body = match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    };
    let end = body.find('>').unwrap_or(body.len());
    let (tag, rest) = body.split_at(end);
    let mut out = String::with_capacity(body.len());
    let mut t = tag;
    // Drop every xmlns / xmlns:prefix attribute from the opening tag.
    while let Some(i) = t.find(" xmlns") {
        out.push_str(&t[..i]);
        let after = &t[i + 1..];
        // Skip `xmlns...="..."`: up to the second quote.
        let end = after
            .find('"')
            .and_then(|q| after[q + 1..].find('"').map(|q2| q + 1 + q2 + 1));
        match end {
            Some(k) => t = &after[k..],
            None => {
                t = "";
                break;
            }
        }
    }
    out.push_str(t);
    out.push_str(rest);
    out
}

fn groups_section(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"groups\">Groups</h2>")?;
    if r.comparison.groups.is_empty() {
        return writeln!(
            s,
            "<p>No groups of constant-speed sequences were found.</p>"
        );
    }
    writeln!(
        s,
        "<p class=\"note\">Measured: RMS of the band-passed sequences; the 95 % interval of the \
         mean comes from the predictive check (the campaign replayed on model track; \
         neighbouring sequences share track, so they are not independent). Simulated: mean ± \
         standard deviation over the realisations. Deviation: 100 (simulated − measured mean) / \
         measured mean, with its 95 % interval (both sides' uncertainty). Inside: the simulated \
         mean lies within the measured min–max.</p>"
    )?;
    let section_m = r.comparison.intervals.as_ref().map(|m| m.section_length_m);
    for (i, g) in r.comparison.groups.iter().enumerate() {
        group_block(s, g, &r.comparison.verdict, section_m)?;
        for f in figures.iter().filter(|f| f.place == FigurePlace::Group(i)) {
            figure(s, f)?;
        }
    }
    Ok(())
}

fn group_block(
    s: &mut String,
    g: &GroupComparison,
    verdict: &Verdict,
    section_m: Option<f64>,
) -> std::fmt::Result {
    let reference = esc(&verdict.against());
    let tag = match &g.judgement {
        Judgement::NotJudged { .. } => "<span class=\"tag skip\">not judged</span>".to_string(),
        Judgement::Judged => {
            let of = |o: Outcome| {
                verdict
                    .checks
                    .iter()
                    .filter(|c| c.group == g.label && c.outcome == o)
                    .count()
            };
            let (failed, open) = (of(Outcome::Fail), of(Outcome::Inconclusive));
            let mut t = String::new();
            if failed > 0 {
                t.push_str(&format!("<span class=\"tag fail\">{failed} failed</span>"));
            }
            if open > 0 {
                t.push_str(&format!(
                    " <span class=\"tag inconclusive\">{open} inconclusive</span>"
                ));
            }
            if t.is_empty() {
                t.push_str("<span class=\"tag pass\">pass</span>");
            }
            t
        }
    };
    writeln!(s, "<h3>{} {tag}</h3>", esc(&g.label))?;
    writeln!(
        s,
        "<p>{}{}; {}.</p>",
        esc(&group_summary(g)),
        esc(&doc::coverage_words(g, section_m)),
        esc(&judgement_words(&g.judgement))
    )?;
    let levels: Vec<String> = doc::group_level_names(g, verdict)
        .iter()
        .map(|q| esc(q))
        .collect();
    writeln!(
        s,
        "<div class=\"wide bleed\"><table class=\"group\">\n<thead><tr><th rowspan=\"2\">channel</th><th rowspan=\"2\" class=\"num\">n</th><th colspan=\"4\">measured RMS (m/s²)</th>"
    )?;
    for q in &levels {
        write!(s, "<th colspan=\"3\">{q} simulated</th>")?;
    }
    writeln!(s, "<th rowspan=\"2\">check vs {reference}</th></tr>")?;
    write!(
        s,
        "<tr><th class=\"num\">min–max</th><th class=\"num\">mean</th><th class=\"num\">sd</th><th class=\"num\">95 % interval of mean</th>"
    )?;
    for _ in &levels {
        write!(
            s,
            "<th class=\"num\">mean ± sd (m/s²)</th><th class=\"num\">deviation (%), vs range</th><th class=\"num\">95 % interval (%)</th>"
        )?;
    }
    writeln!(s, "</tr></thead>\n<tbody>")?;
    for ch in doc::channel_rows(g, verdict) {
        write!(
            s,
            "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
            ch.channel,
            ch.n,
            cell(&ch.range),
            ch.mean,
            ch.sd,
            ch.ci95,
        )?;
        for l in &ch.levels {
            write!(
                s,
                "<td class=\"num\">{}</td><td class=\"num\">{} {}</td><td class=\"num\">{}</td>",
                l.simulated,
                l.deviation,
                if l.inside { "inside" } else { "outside" },
                l.deviation_ci,
            )?;
        }
        writeln!(s, "{}</tr>", status_td(ch.check))?;
    }
    writeln!(s, "</tbody></table></div>")?;
    if let Some(h) = doc::heterogeneity_sentence(g) {
        writeln!(s, "<p>{}</p>", esc(&h))?;
    }

    if verdict.external_model.is_some() {
        // One model, whose track is not a built-in level: no best fit, no equivalent track.
        return Ok(());
    }
    writeln!(
        s,
        "<p>Best-fitting level: <strong>{}</strong> (mean |deviation| over the channels: {}).</p>",
        g.best_fit.quality,
        esc(&doc::best_fit_scores(g))
    )?;
    let n = doc::Notation {
        eta_adm: "η<sub>adm</sub>",
        sigma: "σ",
        eta_eq: "η<sub>eq</sub>",
        sigma_eq: "σ<sub>eq</sub>",
        strong: ("<strong>", "</strong>"),
        escape: esc,
    };
    writeln!(s, "<p>{}</p>", doc::equivalent_sentence(g, &n))
}

fn overview_section(s: &mut String, figures: &[Figure]) -> std::fmt::Result {
    let figs: Vec<_> = figures
        .iter()
        .filter(|f| f.place == FigurePlace::Overview)
        .collect();
    writeln!(s, "<h2 id=\"overview\">RMS against speed</h2>")?;
    if figs.is_empty() {
        return writeln!(s, "<p>No simulated speed curves or groups to plot.</p>");
    }
    for f in figs {
        figure(s, f)?;
    }
    Ok(())
}

fn verdict_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    writeln!(s, "<h2 id=\"verdict\">Verdict</h2>")?;
    writeln!(
        s,
        "<p><span class=\"tag {}\">{}</span> against {}.</p>",
        v.outcome.name(),
        doc::verdict_word(v),
        esc(&v.against())
    )?;
    writeln!(s, "<p>Rule: {}.</p>", esc(&v.rule_text))?;
    if let Some(t) = doc::checks_table(v) {
        table(s, &t)?;
    }
    let failed = doc::failed_items(v);
    if !failed.is_empty() {
        write!(s, "<p>Failed:</p>")?;
        list(s, &failed)?;
    }
    let inconclusive = doc::inconclusive_items(v);
    if !inconclusive.is_empty() {
        write!(s, "<p>Inconclusive, and what would decide:</p>")?;
        list(s, &inconclusive)?;
    }
    let unjudged = doc::unjudged_items(v);
    if !unjudged.is_empty() {
        write!(s, "<p>Not judged:</p>")?;
        list(s, &unjudged)?;
    }
    if v.external_model.is_some() {
        return Ok(());
    }
    writeln!(
        s,
        "<p class=\"note\">Best-fitting level rule: {}.</p>",
        esc(&r.comparison.best_fit_rule)
    )
}

fn explain_section(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    let Some(e) = &r.explanation else {
        return Ok(());
    };
    writeln!(
        s,
        "<h2 id=\"explain\">{}</h2>\n<p class=\"note\">{}</p>",
        esc(super::explain::TITLE),
        esc(&super::explain::intro(e))
    )?;
    let summary = super::explain::summary(e);
    if !summary.is_empty() {
        write!(s, "<p>Parameters proposed:</p>")?;
        list(s, &summary)?;
    }
    match super::explain::table(e) {
        Some(t) => table(s, &t)?,
        None => writeln!(
            s,
            "<p>No single parameter within 0.2x-5x explains a failed check.</p>"
        )?,
    }
    let rest = super::explain::unexplained(e);
    if !rest.is_empty() {
        write!(s, "<p>Not explained by one parameter:</p>")?;
        list(s, &rest)?;
    }
    for f in figures.iter().filter(|f| f.place == FigurePlace::Explain) {
        figure(s, f)?;
    }
    Ok(())
}

fn run_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"run\">Run</h2>\n<table><tbody>")?;
    for (k, v) in doc::run_items(r) {
        writeln!(s, "<tr><th>{k}</th><td>{}</td></tr>", cell(&v))?;
    }
    writeln!(s, "</tbody></table>")
}

/// "<h2>", then the table, or "None." when there is no table.
fn table_section(s: &mut String, id: &str, title: &str, t: Option<Table>) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"{id}\">{title}</h2>")?;
    match t {
        Some(t) => table(s, &t),
        None => writeln!(s, "<p>None.</p>"),
    }
}

fn inputs_section(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    table_section(s, "inputs", "Input files", doc::inputs_table(r))?;
    for f in figures.iter().filter(|f| f.place == FigurePlace::Inputs) {
        figure(s, f)?;
    }
    Ok(())
}

fn rejected_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    table_section(s, "rejected", "Rejected windows", doc::rejected_table(r))
}

fn warnings_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"warnings\">Warnings</h2>")?;
    let items = doc::warning_items(r);
    if items.is_empty() {
        return writeln!(s, "<p>None.</p>");
    }
    list(s, &items)
}

fn sequences_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    table_section(s, "sequences", "Sequences", doc::sequences_table(r))
}

#[cfg(test)]
mod tests {
    use super::inline_svg;

    #[test]
    fn namespaces_are_dropped_from_inlined_svg() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"5\" viewBox=\"0 0 10 5\" xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\"><rect x=\"0\"/></svg>";
        assert_eq!(
            inline_svg(svg),
            "<svg width=\"10\" height=\"5\" viewBox=\"0 0 10 5\"><rect x=\"0\"/></svg>"
        );
    }
}
