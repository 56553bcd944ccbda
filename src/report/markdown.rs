//! `report.md`: the report as a Markdown document (GitHub-flavoured tables).
//!
//! Every number has its unit, in the column header or next to it. Text from inputs (file
//! names, reasons, warnings) is escaped so it cannot break a table or start markup.

use super::text::{
    filter_words, fix, group_summary, judgement_words, md, opt, range, scaling_words, signed,
    trim_num, yes_no,
};
use super::{FigurePlace, OutputFile, ReportError, ReportFormat, ValidationReport};
use crate::compare::{GroupComparison, Judgement, Verdict};
use crate::config::Quality;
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
    verdict_summary(s, r)?;
    run_section(s, r)?;
    inputs_section(s, r)?;
    groups_section(s, r)?;
    verdict_section(s, r)?;
    rejected_section(s, r)?;
    warnings_section(s, r)?;
    sequences_section(s, r)?;
    Ok(())
}

fn verdict_summary(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    let failed = v.checks.iter().filter(|c| !c.passed).count();
    let judged = r.comparison.groups.iter().filter(|g| g.is_judged()).count();
    let word = if v.passed { "PASS" } else { "FAIL" };
    writeln!(
        s,
        "**Verdict: {word}**: {} of {} checks against {} failed; {judged} group{} judged, {} not \
         judged.\n",
        failed,
        v.checks.len(),
        v.reference_quality,
        if judged == 1 { "" } else { "s" },
        v.unjudged.len(),
    )?;
    for reason in &v.failed_reasons {
        writeln!(s, "- {}", md(reason))?;
    }
    if !v.failed_reasons.is_empty() {
        writeln!(s)?;
    }
    Ok(())
}

fn run_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let run = &r.run;
    let cmp = &r.comparison.settings;
    writeln!(s, "## Run\n")?;
    writeln!(s, "| item | value |\n|---|---|")?;
    writeln!(s, "| tool | bogieval {} |", md(&run.tool_version))?;
    writeln!(s, "| command | {} |", md(&run.command_line.join(" ")))?;
    writeln!(s, "| time (UTC) | {} |", md(&run.timestamp_utc))?;
    writeln!(
        s,
        "| config digest (SHA-256) | {} |",
        md(&run.config_digest)
    )?;
    writeln!(
        s,
        "| simulation | method {}, {} realisations per level, seeds {}-{} (realisation r uses seed + r) |",
        run.method.name(),
        run.realizations,
        run.seed,
        run.seed + run.realizations.saturating_sub(1) as u64,
    )?;
    writeln!(s, "| track scaling | {} |", md(scaling_words(run.scaling)))?;
    writeln!(
        s,
        "| UIC speed class | {} |",
        match run.speed_class {
            crate::config::SpeedClassRule::Vehicle => "class of the vehicle's top speed",
            crate::config::SpeedClassRule::Run => "class of each group's speed",
        }
    )?;
    writeln!(
        s,
        "| filter | {} |",
        md(&filter_words(
            run.filter_kind,
            run.filter_order,
            &run.band_rule
        ))
    )?;
    let rule = format!(
        "against {}: axle-box |deviation| <= {} %, frame |deviation| <= {} %{}; groups need >= {} sequences",
        cmp.reference_quality,
        trim_num(cmp.axle_threshold_pct),
        trim_num(cmp.frame_threshold_pct),
        if cmp.require_inside {
            ", and the simulation within the measured range"
        } else {
            ""
        },
        cmp.min_sequences,
    );
    writeln!(s, "| verdict rule | {} |", md(&rule))?;
    writeln!(s)
}

fn inputs_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Input files\n")?;
    if r.inputs.is_empty() {
        return writeln!(s, "None.\n");
    }
    writeln!(
        s,
        "| file | format | sample rate (Hz) | duration (s) | sequences | damage | warnings |\n|---|---|---:|---:|---:|---|---|"
    )?;
    for f in &r.inputs {
        let damage = match &f.damage {
            Some(d) => md(&format!(
                "read stopped at byte {} (last good data at {:.3} s): {}",
                d.byte_offset, d.last_good_t_s, d.message
            )),
            None => "none".into(),
        };
        let warnings = if f.warnings.is_empty() {
            "none".to_string()
        } else {
            f.warnings
                .iter()
                .map(|w| md(w))
                .collect::<Vec<_>>()
                .join("; ")
        };
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            md(&f.path),
            md(&f.format),
            fix(f.sample_rate_hz, 1),
            fix(f.duration_s, 1),
            f.n_sequences,
            damage,
            warnings
        )?;
    }
    writeln!(s)
}

fn groups_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Groups\n")?;
    if r.comparison.groups.is_empty() {
        return writeln!(s, "No groups of constant-speed sequences were found.\n");
    }
    writeln!(
        s,
        "Measured: RMS of the band-passed sequences. Simulated: mean ± standard deviation over \
         the realisations. Deviation: 100 (simulated - measured mean) / measured mean. Inside: \
         the simulated mean lies within the measured min-max.\n"
    )?;
    let refs = super::plots::figure_refs(r);
    for (i, g) in r.comparison.groups.iter().enumerate() {
        group_table(s, g, &r.comparison.verdict)?;
        figure_links(s, &refs, FigurePlace::Group(i))?;
    }
    figure_links(s, &refs, FigurePlace::Overview)?;
    figure_links(s, &refs, FigurePlace::Inputs)?;
    Ok(())
}

/// "Figures: [title](plots/...svg), ..." for the figures of one place.
fn figure_links(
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
    };
    writeln!(s, "{what}: {}.\n", links.join(", "))
}

fn group_table(s: &mut String, g: &GroupComparison, verdict: &Verdict) -> std::fmt::Result {
    let reference = verdict.reference_quality;
    writeln!(s, "### {}\n", md(&g.label))?;
    writeln!(
        s,
        "{}; {}.\n",
        md(&group_summary(g)),
        md(&judgement_words(&g.judgement))
    )?;
    let levels: Vec<Quality> = g
        .channels
        .first()
        .map(|c| c.levels.iter().map(|l| l.quality).collect())
        .unwrap_or_default();
    let mut head = String::from(
        "| channel | n | measured min-max (m/s²) | measured mean (m/s²) | sd (m/s²) | 95 % CI of mean (m/s²) |",
    );
    let mut rule = String::from("|---|---:|---:|---:|---:|---:|");
    for q in &levels {
        write!(
            head,
            " {q} simulated (m/s²) | {q} deviation (%) | {q} inside |"
        )?;
        rule.push_str("---:|---:|---|");
    }
    write!(head, " check vs {reference} |")?;
    rule.push_str("---|");
    writeln!(s, "{head}\n{rule}")?;
    for ch in &g.channels {
        let m = &ch.measured;
        let mut row = format!(
            "| {} | {} | {} | {} | {} | {} |",
            ch.channel,
            m.n,
            range(m.min_mps2, m.max_mps2, 2),
            fix(m.mean_mps2, 3),
            opt(m.sd_mps2, 3),
            m.ci95_mps2.map_or_else(
                || "n/a".to_string(),
                |[lo, hi]| format!("[{}, {}]", fix(lo, 3), fix(hi, 3))
            ),
        );
        for l in &ch.levels {
            write!(
                row,
                " {} ± {} | {} | {} |",
                fix(l.simulated.mean_mps2, 3),
                opt(l.simulated.sd_mps2, 3),
                signed(l.deviation_pct, 1),
                yes_no(l.inside)
            )?;
        }
        let check = match &g.judgement {
            Judgement::NotJudged { .. } => "not judged",
            Judgement::Judged => match verdict.check_for(&g.label, ch.channel) {
                Some(c) if c.passed => "pass",
                Some(_) => "**FAIL**",
                None => "n/a",
            },
        };
        write!(row, " {check} |")?;
        writeln!(s, "{row}")?;
    }
    writeln!(s)?;

    let scores = g
        .best_fit
        .scores
        .iter()
        .map(|sc| format!("{} {} %", sc.quality, fix(sc.mean_abs_deviation_pct, 1)))
        .collect::<Vec<_>>()
        .join(", ");
    writeln!(
        s,
        "Best-fitting level: **{}** (mean |deviation| over the channels: {scores}).\n",
        g.best_fit.quality
    )?;
    let e = &g.equivalent;
    writeln!(
        s,
        "Equivalent track against {} (UIC class {}, eta_adm {} mm, sigma {} mm, {} scaling): \
         eta_eq axle1 {} mm, axle2 {} mm, frame1 {} mm, frame2 {} mm; mean {} mm, {} \
         (QN1 {} mm, QN2 {} mm). sigma_eq {} mm, {} (QN1 {} mm, QN2 {} mm).\n",
        e.reference,
        md(&e.class_label),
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

fn verdict_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    let v = &r.comparison.verdict;
    writeln!(s, "## Verdict\n")?;
    writeln!(
        s,
        "**{}** against {}.\n",
        if v.passed { "PASS" } else { "FAIL" },
        v.reference_quality
    )?;
    if v.failed_reasons.is_empty() {
        writeln!(s, "Every check passed.\n")?;
    } else {
        writeln!(s, "Failed:\n")?;
        for reason in &v.failed_reasons {
            writeln!(s, "- {}", md(reason))?;
        }
        writeln!(s)?;
    }
    if !v.unjudged.is_empty() {
        writeln!(s, "Not judged:\n")?;
        for u in &v.unjudged {
            writeln!(
                s,
                "- {} ({} km/h): {}",
                md(&u.group),
                fix(u.speed_kmh, 1),
                md(&u.reason)
            )?;
        }
        writeln!(s)?;
    }
    writeln!(
        s,
        "Best-fitting level rule: {}.\n",
        md(&r.comparison.best_fit_rule)
    )
}

fn rejected_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Rejected windows\n")?;
    if r.rejected.is_empty() {
        return writeln!(s, "None.\n");
    }
    writeln!(
        s,
        "| file | from (s) | to (s) | channel | reason |\n|---|---:|---:|---|---|"
    )?;
    for w in &r.rejected {
        writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            md(&w.file),
            fix(w.t_start_s, 2),
            fix(w.t_end_s, 2),
            w.channel.map_or("all", |c| c.name()),
            md(&w.reason)
        )?;
    }
    writeln!(s)
}

fn warnings_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Warnings\n")?;
    let mut any = false;
    for w in r.all_warnings() {
        writeln!(s, "- {}", md(w))?;
        any = true;
    }
    if !any {
        writeln!(s, "None.")?;
    }
    writeln!(s)
}

fn sequences_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    writeln!(s, "## Sequences\n")?;
    if r.sequences.is_empty() {
        return writeln!(s, "None.");
    }
    writeln!(
        s,
        "| # | file | start (s) | end (s) | speed (km/h) | spread (km/h) | band (Hz) | axle1 (m/s²) | axle2 (m/s²) | frame1 (m/s²) | frame2 (m/s²) | group |\n|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"
    )?;
    for q in &r.sequences {
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            q.index,
            md(&q.file),
            fix(q.t_start_s, 2),
            fix(q.t_end_s, 2),
            fix(q.speed_kmh, 1),
            fix(q.speed_spread_kmh, 2),
            range(q.band_lo_hz, q.band_hi_hz, 2),
            fix(q.rms_mps2.axle1, 3),
            fix(q.rms_mps2.axle2, 3),
            fix(q.rms_mps2.frame1, 3),
            fix(q.rms_mps2.frame2, 3),
            q.group.as_deref().map_or_else(|| "none".to_string(), md),
        )?;
    }
    Ok(())
}
