//! The report's section on another model's runs (`validate --simulated-runs DIR`): the runs at
//! each group's speed, how their uncertainty entered, and with `--compare-builtin` the
//! external and the built-in model side by side per group and channel. The numbers come from
//! `bogieval_compare::external`; this lays them out for Markdown and HTML.

use super::ValidationReport;
use super::doc::{Cell, Col, Table, check_status, pct_interval};
use super::text::{fix, signed};
use bogieval_compare::Comparison;
use bogieval_compare::external::ExternalModel;
use bogieval_core::channel::CHANNELS;

/// Section title.
pub const TITLE: &str = "The external model's runs";
/// Title of the side-by-side section.
pub const SIDE_BY_SIDE_TITLE: &str = "External and built-in model side by side";

/// The runs of every group, one row per group and run (a group without runs: one row with
/// the reason).
pub fn runs_table(e: &ExternalModel) -> Table {
    let mut cols = vec![
        Col::nowrap("group"),
        Col::left("speed window (km/h)"),
        Col::left("run"),
        Col::num("speed (km/h)"),
        Col::num("sequences"),
    ];
    for c in CHANNELS {
        cols.push(Col::num(format!("{c} RMS (m/s²)")));
    }
    let mut rows = Vec::new();
    for g in &e.groups {
        let window = Cell::range(g.window_kmh[0], g.window_kmh[1], 1);
        if g.runs.is_empty() {
            let mut row = vec![
                Cell::text(&g.label),
                window.clone(),
                Cell::lit("none"),
                Cell::lit("n/a"),
                Cell::lit("0"),
            ];
            row.extend(CHANNELS.iter().map(|_| Cell::lit("n/a")));
            rows.push(row);
        }
        for r in &g.runs {
            let mut row = vec![
                Cell::text(&g.label),
                window.clone(),
                Cell::text(&r.source),
                Cell::lit(fix(r.speed_kmh, 1)),
                Cell::lit(r.sequences.to_string()),
            ];
            row.extend(
                CHANNELS
                    .iter()
                    .map(|c| Cell::lit(fix(*r.rms_mps2.get(*c), 3))),
            );
            rows.push(row);
        }
    }
    Table {
        cols,
        rows,
        class: Some("compact"),
    }
}

/// The sentences under the runs table: how the runs' uncertainty entered, and each group left
/// out with its reason.
pub fn runs_notes(e: &ExternalModel) -> Vec<String> {
    let mut out = vec![format!(
        "Simulated side: {}, at least {} runs per group. Uncertainty: {}.",
        e.name, e.min_runs, e.uncertainty
    )];
    for g in &e.groups {
        if let Some(why) = &g.not_compared {
            out.push(format!("Group {}: not judged: {why}.", g.label));
        }
    }
    out
}

/// Both models per group and channel: the external model's check (which decides) and the
/// built-in reference level's.
pub fn side_by_side_table(external: &Comparison, builtin: &Comparison) -> Table {
    let (ev, bv) = (&external.verdict, &builtin.verdict);
    let cols = vec![
        Col::nowrap("group"),
        Col::left("channel"),
        Col::num("measured mean (m/s²)"),
        Col::num(format!("{} simulated (m/s²)", ev.against())),
        Col::num("deviation (%), 95 % interval"),
        Col::left("external check"),
        Col::num(format!("{} simulated (m/s²)", bv.against())),
        Col::num("deviation (%), 95 % interval"),
        Col::left("built-in check"),
    ];
    let mut rows = Vec::new();
    for g in &builtin.groups {
        for ch in &g.channels {
            let c = ch.channel;
            let ext = ev.check_for(&g.label, c);
            let ext_group = external.groups.iter().find(|x| x.label == g.label);
            let ext_level = ext_group.and_then(|x| x.channel(c).levels.first());
            let blt = bv.check_for(&g.label, c);
            let blt_level = ch.level(bv.reference_quality);
            let level_cells = |l: Option<&bogieval_compare::LevelComparison>| match l {
                Some(l) => (
                    Cell::lit(fix(l.simulated.mean_mps2, 3)),
                    Cell::lit(format!(
                        "{} ({})",
                        signed(l.deviation_pct, 1),
                        pct_interval(l.deviation_ci95_pct)
                    )),
                ),
                None => (Cell::lit("n/a"), Cell::lit("n/a")),
            };
            // A group the runs did not reach, or one with too few sequences: not judged.
            let status = |chk: Option<&bogieval_compare::Check>| {
                Cell::Status(chk.map_or(super::doc::Status::NotJudged, check_status))
            };
            let (es, ed) = level_cells(ext_level);
            let (bs, bd) = level_cells(blt_level);
            rows.push(vec![
                Cell::text(&g.label),
                Cell::lit(c.to_string()),
                Cell::lit(fix(ch.measured.mean_mps2, 3)),
                es,
                ed,
                status(ext),
                bs,
                bd,
                status(blt),
            ]);
        }
    }
    Table {
        cols,
        rows,
        class: None,
    }
}

/// The sentence under the side-by-side table: both verdicts and which decides.
pub fn side_by_side_sentence(external: &Comparison, builtin: &Comparison) -> String {
    format!(
        "Verdict against {}: {} (this decides the exit code). Verdict against the built-in \
         model at {}: {} (reference).",
        external.verdict.against(),
        external.verdict.outcome.word(),
        builtin.verdict.against(),
        builtin.verdict.outcome.word()
    )
}

/// The section in Markdown (nothing without runs).
pub fn markdown_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    use super::markdown::table;
    use super::text::md;
    use std::fmt::Write;
    let Some(e) = &r.comparison.external else {
        return Ok(());
    };
    writeln!(s, "## {TITLE}\n")?;
    table(s, &runs_table(e))?;
    writeln!(s)?;
    for n in runs_notes(e) {
        writeln!(s, "{}\n", md(&n))?;
    }
    if let Some(b) = &r.builtin_reference {
        writeln!(s, "## {SIDE_BY_SIDE_TITLE}\n")?;
        table(s, &side_by_side_table(&r.comparison, b))?;
        writeln!(s)?;
        writeln!(s, "{}\n", md(&side_by_side_sentence(&r.comparison, b)))?;
    }
    Ok(())
}

/// The section in HTML (nothing without runs).
pub fn html_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    use super::html::table;
    use super::text::html as esc;
    use std::fmt::Write;
    let Some(e) = &r.comparison.external else {
        return Ok(());
    };
    writeln!(s, "<h2 id=\"external\">{TITLE}</h2>")?;
    table(s, &runs_table(e))?;
    for n in runs_notes(e) {
        writeln!(s, "<p>{}</p>", esc(&n))?;
    }
    if let Some(b) = &r.builtin_reference {
        writeln!(s, "<h2 id=\"side-by-side\">{SIDE_BY_SIDE_TITLE}</h2>")?;
        table(s, &side_by_side_table(&r.comparison, b))?;
        writeln!(
            s,
            "<p>{}</p>",
            esc(&side_by_side_sentence(&r.comparison, b))
        )?;
    }
    Ok(())
}
