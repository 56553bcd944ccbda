//! `report.md`: the report as a Markdown document (GitHub-flavoured tables).
//!
//! Every number has its unit, in the column header or next to it. Text from inputs (file
//! names, reasons, warnings) is escaped so it cannot break a table or start markup.

use super::doc::{self, Align, Cell, Status, Table};
use super::text::{group_summary, judgement_words, md, yes_no};
use super::{FigurePlace, OutputFile, ReportError, ReportFormat, ValidationReport};
use bogieval_compare::{GroupComparison, Verdict};
use std::fmt::Write;

/// The Markdown report, `report.md`.
pub struct MarkdownReport;

impl ReportFormat for MarkdownReport {
    fn name(&self) -> &str {
        "Markdown report"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Ok(vec![OutputFile {
            path: "report.md".into(),
            bytes: render_markdown(r).into_bytes(),
        }])
    }
}

/// The whole Markdown text.
pub fn render_markdown(r: &ValidationReport) -> String {
    let mut s = String::new();
    // `write!` to a String cannot fail.
    let _ = write_all(&mut s, r);
    s
}

fn write_all(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "# bogieval validation report\n")?;
    super::deterministic::markdown_section(s, r)?;
    if r.deterministic.is_some() {
        writeln!(s, "## {}\n", super::deterministic::STATISTICAL_TITLE)?;
    }
    verdict_summary(s, r)?;
    run_section(s, r)?;
    inputs_section(s, r)?;
    groups_section(s, r)?;
    verdict_section(s, r)?;
    super::external::markdown_section(s, r)?;
    explain_section(s, r)?;
    rejected_section(s, r)?;
    warnings_section(s, r)?;
    sequences_section(s, r)?;
    Ok(())
}

/// One cell as Markdown: input text escaped with [`md`], our own text as it is.
pub(super) fn cell(c: &Cell) -> String {
    match c {
        Cell::Text(t) | Cell::Code(t) | Cell::Damaged(t) => md(t),
        Cell::Lit(t) => t.clone(),
        Cell::Range(lo, hi) => format!("{lo}-{hi}"),
        Cell::Status(st) => status(*st).to_string(),
        Cell::Lines(ls) => ls.iter().map(|l| md(l)).collect::<Vec<_>>().join("; "),
        Cell::Inline(cs) => cs.iter().map(cell).collect(),
    }
}

fn status(st: Status) -> &'static str {
    match st {
        Status::Pass => "pass",
        Status::Fail => "**FAIL**",
        Status::Inconclusive => "*inconclusive*",
        Status::NotJudged => "not judged",
        Status::NotApplicable => "n/a",
    }
}

/// A GitHub-flavoured table: header, alignment rule, one line per row.
pub(super) fn table(s: &mut String, t: &Table) -> std::fmt::Result {
    let heads: Vec<&str> = t.cols.iter().map(|c| c.head.as_str()).collect();
    writeln!(s, "| {} |", heads.join(" | "))?;
    let mut rule = String::from("|");
    for c in &t.cols {
        rule.push_str(match c.align {
            Align::Left => "---|",
            Align::Right => "---:|",
        });
    }
    writeln!(s, "{rule}")?;
    for row in &t.rows {
        let cells: Vec<String> = row.iter().map(cell).collect();
        writeln!(s, "| {} |", cells.join(" | "))?;
    }
    Ok(())
}

/// A bullet list, one line per item.
pub(super) fn list(s: &mut String, items: &[Cell]) -> std::fmt::Result {
    for it in items {
        writeln!(s, "- {}", cell(it))?;
    }
    Ok(())
}

fn verdict_summary(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    writeln!(
        s,
        "**Verdict: {}**: {}\n",
        doc::verdict_word(v),
        doc::verdict_sentence(r)
    )?;
    let mut items = doc::failed_items(v);
    items.extend(doc::inconclusive_items(v));
    list(s, &items)?;
    if !items.is_empty() {
        writeln!(s)?;
    }
    Ok(())
}

fn run_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Run\n")?;
    let t = Table {
        cols: vec![doc::Col::left("item"), doc::Col::left("value")],
        rows: doc::run_items(r)
            .into_iter()
            .map(|(k, v)| vec![Cell::lit(k), v])
            .collect(),
        class: None,
    };
    table(s, &t)?;
    writeln!(s)
}

/// "## title", then the table and a blank line, or "None." when there is no table.
fn table_section(s: &mut String, title: &str, t: Option<Table>) -> std::fmt::Result {
    writeln!(s, "## {title}\n")?;
    match t {
        Some(t) => table(s, &t)?,
        None => writeln!(s, "None.")?,
    }
    writeln!(s)
}

fn inputs_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    table_section(s, "Input files", doc::inputs_table(r))
}

fn groups_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Groups\n")?;
    if r.comparison.groups.is_empty() {
        return writeln!(s, "No groups of constant-speed sequences were found.\n");
    }
    writeln!(
        s,
        "Measured: RMS of the band-passed sequences; the 95 % interval of the mean comes from \
         the predictive check (the campaign replayed on model track; neighbouring sequences \
         share track, so they are not independent). Simulated: mean ± standard deviation over \
         the realisations. Deviation: 100 (simulated - measured mean) / measured mean, with \
         its 95 % interval (both sides' uncertainty). Inside: the simulated mean lies within \
         the measured min-max.\n"
    )?;
    let refs = super::plots::figure_refs(r);
    for (i, g) in r.comparison.groups.iter().enumerate() {
        group_table(
            s,
            g,
            &r.comparison.verdict,
            r.comparison.intervals.as_ref().map(|m| m.section_length_m),
        )?;
        figure_links(s, &refs, FigurePlace::Group(i))?;
    }
    figure_links(s, &refs, FigurePlace::Overview)?;
    figure_links(s, &refs, FigurePlace::Inputs)?;
    Ok(())
}

/// "Figures: [title](plots/...svg), ..." for the figures of one place.
pub(super) fn figure_links(
    s: &mut String,
    refs: &[super::plots::FigureRef],
    place: FigurePlace,
) -> std::fmt::Result {
    let links: Vec<String> = refs
        .iter()
        .filter(|f| f.place == place)
        .map(|f| format!("[{}]({})", md(&f.title), f.path))
        .collect();
    if links.is_empty() {
        return Ok(());
    }
    let what = match place {
        FigurePlace::Group(_) => "Figures",
        FigurePlace::Overview => "RMS against speed, all groups",
        FigurePlace::Inputs => "Speed over time",
        FigurePlace::Explain => "Tornado plot",
        FigurePlace::Deterministic => "Figures",
    };
    writeln!(s, "{what}: {}.\n", links.join(", "))
}

fn group_table(
    s: &mut String,
    g: &GroupComparison,
    verdict: &Verdict,
    section_m: Option<f64>,
) -> std::fmt::Result {
    let reference = md(&verdict.against());
    writeln!(s, "### {}\n", md(&g.label))?;
    writeln!(
        s,
        "{}{}; {}.\n",
        md(&group_summary(g)),
        md(&doc::coverage_words(g, section_m)),
        md(&judgement_words(&g.judgement))
    )?;
    let levels: Vec<String> = doc::group_level_names(g, verdict)
        .iter()
        .map(|q| md(q))
        .collect();
    let mut head = String::from(
        "| channel | n | measured min-max (m/s²) | measured mean (m/s²) | sd (m/s²) | 95 % interval of mean (m/s²) |",
    );
    let mut rule = String::from("|---|---:|---:|---:|---:|---:|");
    for q in &levels {
        write!(
            head,
            " {q} simulated (m/s²) | {q} deviation (%) | {q} 95 % interval (%) | {q} inside |"
        )?;
        rule.push_str("---:|---:|---:|---|");
    }
    write!(head, " check vs {reference} |")?;
    rule.push_str("---|");
    writeln!(s, "{head}\n{rule}")?;
    for ch in doc::channel_rows(g, verdict) {
        let mut row = format!(
            "| {} | {} | {} | {} | {} | {} |",
            ch.channel,
            ch.n,
            cell(&ch.range),
            ch.mean,
            ch.sd,
            ch.ci95
        );
        for l in &ch.levels {
            write!(
                row,
                " {} | {} | {} | {} |",
                l.simulated,
                l.deviation,
                l.deviation_ci,
                yes_no(l.inside)
            )?;
        }
        writeln!(s, "{row} {} |", status(ch.check))?;
    }
    writeln!(s)?;
    if let Some(h) = doc::heterogeneity_sentence(g) {
        writeln!(s, "{}\n", md(&h))?;
    }

    if verdict.external_model.is_some() {
        // One model, whose track is not a built-in level: no best fit, no equivalent track.
        return Ok(());
    }
    writeln!(
        s,
        "Best-fitting level: **{}** (mean |deviation| over the channels: {}).\n",
        g.best_fit.quality,
        doc::best_fit_scores(g)
    )?;
    let n = doc::Notation {
        eta_adm: "eta_adm",
        sigma: "sigma",
        eta_eq: "eta_eq",
        sigma_eq: "sigma_eq",
        strong: ("", ""),
        escape: md,
    };
    writeln!(s, "{}\n", doc::equivalent_sentence(g, &n))
}

fn verdict_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    writeln!(s, "## Verdict\n")?;
    writeln!(
        s,
        "**{}** against {}.\n",
        doc::verdict_word(v),
        md(&v.against())
    )?;
    writeln!(s, "Rule: {}.\n", md(&v.rule_text))?;
    let failed = doc::failed_items(v);
    let inconclusive = doc::inconclusive_items(v);
    if v.passed {
        writeln!(s, "Every check passed.\n")?;
    }
    if !failed.is_empty() {
        writeln!(s, "Failed:\n")?;
        list(s, &failed)?;
        writeln!(s)?;
    }
    if !inconclusive.is_empty() {
        writeln!(s, "Inconclusive, and what would decide:\n")?;
        list(s, &inconclusive)?;
        writeln!(s)?;
    }
    let unjudged = doc::unjudged_items(v);
    if !unjudged.is_empty() {
        writeln!(s, "Not judged:\n")?;
        list(s, &unjudged)?;
        writeln!(s)?;
    }
    if v.external_model.is_some() {
        return Ok(());
    }
    writeln!(
        s,
        "Best-fitting level rule: {}.\n",
        md(&r.comparison.best_fit_rule)
    )
}

fn explain_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let Some(e) = &r.explanation else {
        return Ok(());
    };
    writeln!(s, "## {}\n", super::explain::TITLE)?;
    writeln!(s, "{}\n", super::explain::intro(e))?;
    let summary = super::explain::summary(e);
    if !summary.is_empty() {
        writeln!(s, "Parameters proposed:\n")?;
        list(s, &summary)?;
        writeln!(s)?;
    }
    match super::explain::table(e) {
        Some(t) => table(s, &t)?,
        None => writeln!(
            s,
            "No single parameter within 0.2x-5x explains a failed check."
        )?,
    }
    writeln!(s)?;
    let rest = super::explain::unexplained(e);
    if !rest.is_empty() {
        writeln!(s, "Not explained by one parameter:\n")?;
        list(s, &rest)?;
        writeln!(s)?;
    }
    figure_links(s, &super::plots::figure_refs(r), FigurePlace::Explain)
}

fn rejected_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    table_section(s, "Rejected windows", doc::rejected_table(r))
}

fn warnings_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Warnings\n")?;
    let items = doc::warning_items(r);
    if items.is_empty() {
        writeln!(s, "None.")?;
    }
    list(s, &items)?;
    writeln!(s)
}

fn sequences_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Sequences\n")?;
    match doc::sequences_table(r) {
        Some(t) => table(s, &t),
        None => writeln!(s, "None."),
    }
}
