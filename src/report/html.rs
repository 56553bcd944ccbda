//! `report.html`: the report as one self-contained HTML file.
//!
//! Inline CSS (screen and print), inline SVG figures (the same drawings as `plots/*.svg`, with
//! the XML namespace attributes dropped: the HTML parser places `<svg>` in the SVG namespace
//! itself), no script, no external link, font or image, so it opens offline and prints. Every
//! text from inputs is HTML-escaped. Pass and fail are coloured and also written out, so the
//! report reads the same in black and white.

use super::text::{
    filter_words, fix, group_summary, html as esc, judgement_words, opt, range, scaling_words,
    signed, trim_num, yes_no,
};
use super::{Figure, FigurePlace, OutputFile, ReportError, ReportFormat, ValidationReport};
use crate::compare::{GroupComparison, Judgement, Verdict};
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
  --skip: #57606a; --skip-bg: #eaeef2; --line: #d0d7de; --head: #f6f8fa; }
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
.verdict .word { font-size: 1.6rem; font-weight: 700; letter-spacing: .05em; }
.verdict.pass .word { color: var(--pass); }
.verdict.fail .word { color: var(--fail); }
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
td.skip { color: var(--skip); background: var(--skip-bg) !important; }
.tag { display: inline-block; border-radius: 4px; padding: 0 .45rem; font-size: .85rem; font-weight: 600; }
.tag.pass { color: var(--pass); background: var(--pass-bg); }
.tag.fail { color: var(--fail); background: var(--fail-bg); }
.tag.skip { color: var(--skip); background: var(--skip-bg); }
.wide { overflow-x: auto; }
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
  table { font-size: 8.5pt; }
  figure svg { border: none; }
  tbody tr:nth-child(even) td { background: none; }
  td.pass, td.fail, td.skip, .verdict, .tag { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"#;

/// The whole HTML document.
pub fn render_html(r: &ValidationReport, figures: &[Figure]) -> String {
    let mut s = String::new();
    let _ = write_all(&mut s, r, figures);
    s
}

fn write_all(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    let word = if v.passed { "PASS" } else { "FAIL" };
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
    verdict_box(s, r)?;
    writeln!(
        s,
        "<nav><a href=\"#groups\">Groups</a><a href=\"#overview\">RMS against speed</a>\
         <a href=\"#verdict\">Verdict</a><a href=\"#run\">Run</a><a href=\"#inputs\">Input files</a>\
         <a href=\"#rejected\">Rejected windows</a><a href=\"#warnings\">Warnings</a>\
         <a href=\"#sequences\">Sequences</a><a href=\"#config\">Config</a></nav>"
    )?;
    groups_section(s, r, figures)?;
    overview_section(s, figures)?;
    verdict_section(s, r)?;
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
    let failed = v.checks.iter().filter(|c| !c.passed).count();
    let judged = r.comparison.groups.iter().filter(|g| g.is_judged()).count();
    let (class, word) = if v.passed {
        ("pass", "PASS")
    } else {
        ("fail", "FAIL")
    };
    writeln!(s, "<div class=\"verdict {class}\">")?;
    writeln!(
        s,
        "<span class=\"word\">{word}</span> &nbsp; {failed} of {} checks against {} failed; \
         {judged} group{} judged, {} not judged.",
        v.checks.len(),
        v.reference_quality,
        if judged == 1 { "" } else { "s" },
        v.unjudged.len()
    )?;
    if !v.failed_reasons.is_empty() {
        writeln!(s, "<ul>")?;
        for reason in &v.failed_reasons {
            writeln!(s, "<li>{}</li>", esc(reason))?;
        }
        writeln!(s, "</ul>")?;
    }
    writeln!(s, "</div>")
}

fn figure(s: &mut String, f: &Figure) -> std::fmt::Result {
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
        "<p class=\"note\">Measured: RMS of the band-passed sequences. Simulated: mean ± standard \
         deviation over the realisations. Deviation: 100 (simulated − measured mean) / measured \
         mean. Inside: the simulated mean lies within the measured min–max.</p>"
    )?;
    for (i, g) in r.comparison.groups.iter().enumerate() {
        group_block(s, g, &r.comparison.verdict)?;
        for f in figures.iter().filter(|f| f.place == FigurePlace::Group(i)) {
            figure(s, f)?;
        }
    }
    Ok(())
}

fn group_block(s: &mut String, g: &GroupComparison, verdict: &Verdict) -> std::fmt::Result {
    let reference = verdict.reference_quality;
    let tag = match &g.judgement {
        Judgement::NotJudged { .. } => "<span class=\"tag skip\">not judged</span>".to_string(),
        Judgement::Judged => {
            let failed = verdict
                .checks
                .iter()
                .filter(|c| c.group == g.label && !c.passed)
                .count();
            if failed == 0 {
                "<span class=\"tag pass\">pass</span>".into()
            } else {
                format!("<span class=\"tag fail\">{failed} failed</span>")
            }
        }
    };
    writeln!(s, "<h3>{} {tag}</h3>", esc(&g.label))?;
    writeln!(
        s,
        "<p>{}; {}.</p>",
        esc(&group_summary(g)),
        esc(&judgement_words(&g.judgement))
    )?;
    let levels: Vec<_> = g
        .channels
        .first()
        .map(|c| c.levels.iter().map(|l| l.quality).collect())
        .unwrap_or_default();
    writeln!(
        s,
        "<div class=\"wide\"><table class=\"group\">\n<thead><tr><th rowspan=\"2\">channel</th><th rowspan=\"2\" class=\"num\">n</th><th colspan=\"4\">measured RMS (m/s²)</th>"
    )?;
    for q in &levels {
        write!(s, "<th colspan=\"2\">{q} simulated</th>")?;
    }
    writeln!(s, "<th rowspan=\"2\">check vs {reference}</th></tr>")?;
    write!(
        s,
        "<tr><th class=\"num\">min–max</th><th class=\"num\">mean</th><th class=\"num\">sd</th><th class=\"num\">95 % CI of mean</th>"
    )?;
    for _ in &levels {
        write!(
            s,
            "<th class=\"num\">mean ± sd (m/s²)</th><th class=\"num\">deviation (%), vs range</th>"
        )?;
    }
    writeln!(s, "</tr></thead>\n<tbody>")?;
    for ch in &g.channels {
        let m = &ch.measured;
        write!(
            s,
            "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
            ch.channel,
            m.n,
            range(m.min_mps2, m.max_mps2, 2).replace('-', "–"),
            fix(m.mean_mps2, 3),
            opt(m.sd_mps2, 3),
            m.ci95_mps2.map_or_else(
                || "n/a".to_string(),
                |[lo, hi]| format!("[{}, {}]", fix(lo, 3), fix(hi, 3))
            ),
        )?;
        for l in &ch.levels {
            write!(
                s,
                "<td class=\"num\">{} ± {}</td><td class=\"num\">{} {}</td>",
                fix(l.simulated.mean_mps2, 3),
                opt(l.simulated.sd_mps2, 3),
                signed(l.deviation_pct, 1),
                if l.inside { "inside" } else { "outside" }
            )?;
        }
        let cell = match &g.judgement {
            Judgement::NotJudged { .. } => "<td class=\"skip\">not judged</td>",
            Judgement::Judged => match verdict.check_for(&g.label, ch.channel) {
                Some(c) if c.passed => "<td class=\"pass\">pass</td>",
                Some(_) => "<td class=\"fail\">FAIL</td>",
                None => "<td>n/a</td>",
            },
        };
        writeln!(s, "{cell}</tr>")?;
    }
    writeln!(s, "</tbody></table></div>")?;

    let scores = g
        .best_fit
        .scores
        .iter()
        .map(|sc| format!("{} {} %", sc.quality, fix(sc.mean_abs_deviation_pct, 1)))
        .collect::<Vec<_>>()
        .join(", ");
    writeln!(
        s,
        "<p>Best-fitting level: <strong>{}</strong> (mean |deviation| over the channels: {}).</p>",
        g.best_fit.quality,
        esc(&scores)
    )?;
    let e = &g.equivalent;
    writeln!(
        s,
        "<p>Equivalent track against {} (UIC class {}, η<sub>adm</sub> {} mm, σ {} mm, {} scaling): \
         η<sub>eq</sub> axle1 {} mm, axle2 {} mm, frame1 {} mm, frame2 {} mm; mean <strong>{} mm</strong>, {} \
         (QN1 {} mm, QN2 {} mm). σ<sub>eq</sub> {} mm, {} (QN1 {} mm, QN2 {} mm).</p>",
        e.reference,
        esc(&e.class_label),
        fix(e.eta_adm_ref_mm, 1),
        fix(e.sigma_ref_mm, 2),
        e.scaling.name(),
        fix(e.eta_eq_mm.axle1, 2),
        fix(e.eta_eq_mm.axle2, 2),
        fix(e.eta_eq_mm.frame1, 2),
        fix(e.eta_eq_mm.frame2, 2),
        fix(e.eta_eq_mean_mm, 2),
        e.eta_placement.describe(),
        fix(e.eta_limit_qn1_mm, 1),
        fix(e.eta_limit_qn2_mm, 1),
        fix(e.sigma_eq_mean_mm, 2),
        e.sigma_placement.describe(),
        fix(e.sigma_limit_qn1_mm, 2),
        fix(e.sigma_limit_qn2_mm, 2),
    )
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
        if v.passed { "pass" } else { "fail" },
        if v.passed { "PASS" } else { "FAIL" },
        v.reference_quality
    )?;
    if !v.checks.is_empty() {
        writeln!(
            s,
            "<div class=\"wide\"><table><thead><tr><th>group</th><th>channel</th><th class=\"num\">measured mean (m/s²)</th><th class=\"num\">measured range (m/s²)</th><th class=\"num\">{} simulated (m/s²)</th><th class=\"num\">deviation (%)</th><th class=\"num\">limit (%)</th><th>inside</th><th>result</th></tr></thead><tbody>",
            v.reference_quality
        )?;
        for c in &v.checks {
            writeln!(
                s,
                "<tr><td class=\"nw\">{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}{}</td>{}</tr>",
                esc(&c.group),
                c.channel,
                fix(c.measured_mean_mps2, 3),
                range(c.measured_min_mps2, c.measured_max_mps2, 2).replace('-', "–"),
                fix(c.simulated_mean_mps2, 3),
                signed(c.deviation_pct, 1),
                trim_num(c.threshold_pct),
                yes_no(c.inside),
                if c.require_inside {
                    ""
                } else {
                    " (not required)"
                },
                if c.passed {
                    "<td class=\"pass\">pass</td>"
                } else {
                    "<td class=\"fail\">FAIL</td>"
                }
            )?;
        }
        writeln!(s, "</tbody></table></div>")?;
    }
    if !v.failed_reasons.is_empty() {
        writeln!(s, "<p>Failed:</p><ul>")?;
        for reason in &v.failed_reasons {
            writeln!(s, "<li>{}</li>", esc(reason))?;
        }
        writeln!(s, "</ul>")?;
    }
    if !v.unjudged.is_empty() {
        writeln!(s, "<p>Not judged:</p><ul>")?;
        for u in &v.unjudged {
            writeln!(
                s,
                "<li>{} ({} km/h): {}</li>",
                esc(&u.group),
                fix(u.speed_kmh, 1),
                esc(&u.reason)
            )?;
        }
        writeln!(s, "</ul>")?;
    }
    writeln!(
        s,
        "<p class=\"note\">Best-fitting level rule: {}.</p>",
        esc(&r.comparison.best_fit_rule)
    )
}

fn run_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let run = &r.run;
    let cmp = &r.comparison.settings;
    writeln!(s, "<h2 id=\"run\">Run</h2>\n<table><tbody>")?;
    let row = |s: &mut String, k: &str, v: String| writeln!(s, "<tr><th>{k}</th><td>{v}</td></tr>");
    row(s, "tool", format!("bogieval {}", esc(&run.tool_version)))?;
    row(
        s,
        "command",
        format!("<code>{}</code>", esc(&run.command_line.join(" "))),
    )?;
    row(s, "time (UTC)", esc(&run.timestamp_utc))?;
    row(
        s,
        "config digest (SHA-256)",
        format!("<code>{}</code>", esc(&run.config_digest)),
    )?;
    row(
        s,
        "simulation",
        format!(
            "method {}, {} realisations per level, seeds {}–{} (realisation r uses seed + r)",
            run.method.name(),
            run.realizations,
            run.seed,
            run.seed + run.realizations.saturating_sub(1) as u64
        ),
    )?;
    row(s, "track scaling", esc(scaling_words(run.scaling)))?;
    row(
        s,
        "UIC speed class",
        match run.speed_class {
            crate::config::SpeedClassRule::Vehicle => "class of the vehicle's top speed".into(),
            crate::config::SpeedClassRule::Run => "class of each group's speed".into(),
        },
    )?;
    row(
        s,
        "filter",
        esc(&filter_words(
            run.filter_kind,
            run.filter_order,
            &run.band_rule,
        )),
    )?;
    row(
        s,
        "verdict rule",
        esc(&format!(
            "against {}: axle-box |deviation| <= {} %, frame |deviation| <= {} %{}; groups need >= {} sequences",
            cmp.reference_quality,
            trim_num(cmp.axle_threshold_pct),
            trim_num(cmp.frame_threshold_pct),
            if cmp.require_inside {
                ", and the simulation within the measured range"
            } else {
                ""
            },
            cmp.min_sequences
        )),
    )?;
    writeln!(s, "</tbody></table>")
}

fn inputs_section(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"inputs\">Input files</h2>")?;
    if r.inputs.is_empty() {
        writeln!(s, "<p>None.</p>")?;
    } else {
        writeln!(
            s,
            "<div class=\"wide\"><table><thead><tr><th>file</th><th>format</th><th class=\"num\">sample rate (Hz)</th><th class=\"num\">duration (s)</th><th class=\"num\">sequences</th><th>damage</th><th>warnings</th></tr></thead><tbody>"
        )?;
        for f in &r.inputs {
            let damage = match &f.damage {
                Some(d) => format!(
                    "<span class=\"tag fail\">damaged</span> read stopped at byte {} (last good data at {} s): {}",
                    d.byte_offset,
                    fix(d.last_good_t_s, 3),
                    esc(&d.message)
                ),
                None => "none".into(),
            };
            let warnings = if f.warnings.is_empty() {
                "none".to_string()
            } else {
                f.warnings
                    .iter()
                    .map(|w| esc(w))
                    .collect::<Vec<_>>()
                    .join("<br>")
            };
            writeln!(
                s,
                "<tr><td><code>{}</code></td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{damage}</td><td>{warnings}</td></tr>",
                esc(&f.path),
                esc(&f.format),
                fix(f.sample_rate_hz, 1),
                fix(f.duration_s, 1),
                f.n_sequences
            )?;
        }
        writeln!(s, "</tbody></table></div>")?;
    }
    for f in figures.iter().filter(|f| f.place == FigurePlace::Inputs) {
        figure(s, f)?;
    }
    Ok(())
}

fn rejected_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"rejected\">Rejected windows</h2>")?;
    if r.rejected.is_empty() {
        return writeln!(s, "<p>None.</p>");
    }
    writeln!(
        s,
        "<div class=\"wide\"><table><thead><tr><th>file</th><th class=\"num\">from (s)</th><th class=\"num\">to (s)</th><th>channel</th><th>reason</th></tr></thead><tbody>"
    )?;
    for w in &r.rejected {
        writeln!(
            s,
            "<tr><td class=\"nw\"><code>{}</code></td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td></tr>",
            esc(&w.file),
            fix(w.t_start_s, 2),
            fix(w.t_end_s, 2),
            w.channel.map_or("all", |c| c.name()),
            esc(&w.reason)
        )?;
    }
    writeln!(s, "</tbody></table></div>")
}

fn warnings_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"warnings\">Warnings</h2>")?;
    let ws: Vec<_> = r.all_warnings().collect();
    if ws.is_empty() {
        return writeln!(s, "<p>None.</p>");
    }
    writeln!(s, "<ul>")?;
    for w in ws {
        writeln!(s, "<li>{}</li>", esc(w))?;
    }
    writeln!(s, "</ul>")
}

fn sequences_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "<h2 id=\"sequences\">Sequences</h2>")?;
    if r.sequences.is_empty() {
        return writeln!(s, "<p>None.</p>");
    }
    writeln!(
        s,
        "<div class=\"wide\"><table class=\"compact\"><thead><tr><th class=\"num\">#</th><th>file</th><th class=\"num\">start (s)</th><th class=\"num\">end (s)</th><th class=\"num\">speed (km/h)</th><th class=\"num\">spread (km/h)</th><th class=\"num\">band (Hz)</th><th class=\"num\">axle1 (m/s²)</th><th class=\"num\">axle2 (m/s²)</th><th class=\"num\">frame1 (m/s²)</th><th class=\"num\">frame2 (m/s²)</th><th>group</th></tr></thead><tbody>"
    )?;
    for q in &r.sequences {
        writeln!(
            s,
            "<tr><td class=\"num\">{}</td><td class=\"nw\"><code>{}</code></td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"nw\">{}</td></tr>",
            q.index,
            esc(&q.file),
            fix(q.t_start_s, 2),
            fix(q.t_end_s, 2),
            fix(q.speed_kmh, 1),
            fix(q.speed_spread_kmh, 2),
            range(q.band_lo_hz, q.band_hi_hz, 2).replace('-', "–"),
            fix(q.rms_mps2.axle1, 3),
            fix(q.rms_mps2.axle2, 3),
            fix(q.rms_mps2.frame1, 3),
            fix(q.rms_mps2.frame2, 3),
            q.group.as_deref().map_or_else(|| "none".to_string(), esc),
        )?;
    }
    writeln!(s, "</tbody></table></div>")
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
