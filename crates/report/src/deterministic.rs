//! The deterministic comparison's section of the Markdown and HTML reports, and its JUnit
//! suite. Content is decided once here (the neutral [`Table`] and [`Cell`] of `doc`); the two
//! backends' own table, list and figure writers lay it out.

use super::ValidationReport;
use super::doc::{Cell, Col, Status, Table};
use super::plots::{Figure, FigurePlace};
use super::text::{fix, md, signed, trim_num};
use bogieval_core::channel::CHANNELS;
use bogieval_deterministic::{DeterministicOutcome, DeterministicResult};
use std::fmt::Write;

/// "Deterministic verdict: PASS (0 of 28 checks failed)".
fn verdict_sentence(d: &DeterministicResult) -> String {
    let v = &d.verdict;
    match d.outcome() {
        DeterministicOutcome::Refused => v
            .refused_reason
            .as_deref()
            .unwrap_or("nothing could be compared")
            .to_string(),
        _ => format!(
            "{} of {} checks failed ({} sequence(s) compared, {} not)",
            v.failed,
            v.checks,
            d.sequences.len(),
            d.not_compared.len()
        ),
    }
}

/// How the comparison was made, in sentences (our words and numbers; file names as text).
fn method_items(d: &DeterministicResult) -> Vec<Cell> {
    let g = &d.geometry;
    let judged: Vec<&str> = d.verdict.judged_channels.iter().map(|c| c.name()).collect();
    let mut items = base_items(d, &judged);
    if let Some(e) = &d.external {
        // Another model's output, not the built-in model over a geometry.
        items[0] = Cell::Inline(vec![
            Cell::lit("Simulated by another model: "),
            Cell::Code(format!("external: {}", e.file)),
            Cell::Lit(format!(
                " at {} Hz, placed along the line by {}, axle 1 from {} to {} m; the \
                 recording's chainage {} along the run.",
                trim_num(e.rate_hz),
                e.positions,
                fix(e.chainage_from_m, 1),
                fix(e.chainage_to_m, 1),
                match g.chainage_direction {
                    bogieval_deterministic::ChainageDirection::Increasing => "increases",
                    bogieval_deterministic::ChainageDirection::Decreasing => "decreases",
                }
            )),
        ]);
        items[2] = Cell::Lit(format!(
            "Simulation: {}; its signals and the measured ones band-passed alike to the \
             wavelengths {}-{} m ([V / {} m, V / {} m] at each sequence's speed) over the same \
             context, compared over its 20 s window.",
            d.simulation.solver,
            trim_num(d.wavelength_min_m),
            trim_num(d.wavelength_max_m),
            trim_num(d.wavelength_max_m),
            trim_num(d.wavelength_min_m)
        ));
    }
    items
}

/// The method sentences of the built-in model over a geometry.
fn base_items(d: &DeterministicResult, judged: &[&str]) -> Vec<Cell> {
    let g = &d.geometry;
    let a = &d.alignment;
    let t = &d.thresholds;
    vec![
        Cell::Inline(vec![
            Cell::lit("Track geometry "),
            Cell::Code(g.file.clone()),
            Cell::Lit(format!(
                ": spacing {} m, chainage from {} to {} m, {}{}, {} gap(s) ({} bridged); \
                 columns read: {}; the recording's chainage {} along the run.",
                trim_num(g.spacing_m),
                fix(g.chainage_from_m, 1),
                fix(g.chainage_to_m, 1),
                g.band.describe(),
                if g.sides_averaged {
                    ", mean of the two rails"
                } else {
                    ""
                },
                g.gaps.len(),
                g.gaps.iter().filter(|x| x.bridged).count(),
                g.columns,
                match g.chainage_direction {
                    bogieval_deterministic::ChainageDirection::Increasing => "increases",
                    bogieval_deterministic::ChainageDirection::Decreasing => "decreases",
                }
            )),
        ]),
        Cell::Lit(format!(
            "Chainage: --chainage-start {} m plus the integrated GPS speed, aligned by the \
             cross-correlation of measured and simulated axle-box signals over +-{} m (grid {} \
             m): offset {} m at correlation {} (the next peak {}); credible when the peak is at \
             least the configured minimum, unique and not at the window's edge. Each sequence's \
             offset is then refined within a few metres.",
            trim_num(a.chainage_start_m),
            trim_num(a.window_m),
            trim_num(a.step_m),
            signed(a.offset_m, 2),
            fix(a.peak_correlation, 3),
            fix(a.sidelobe_correlation, 3)
        )),
        Cell::Lit(format!(
            "Simulation: {}, {} Hz internal, {} Hz output, {} s lead-in from rest; measured and \
             simulated signals band-passed alike to the wavelengths {}-{} m ([V / {} m, V / {} \
             m] at each sequence's speed) over the same context, compared over its 20 s window.",
            d.simulation.solver,
            trim_num(d.simulation.internal_rate_hz),
            trim_num(d.simulation.output_rate_hz),
            trim_num(d.simulation.lead_in_s),
            trim_num(d.wavelength_min_m),
            trim_num(d.wavelength_max_m),
            trim_num(d.wavelength_max_m),
            trim_num(d.wavelength_min_m)
        )),
        Cell::Lit(format!(
            "Verdict: every judged channel of every compared sequence needs a correlation of at \
             least {} and an |RMS deviation| = |100 (RMS sim - RMS measured) / RMS measured| \
             within {} % (axle-box) or {} % (frame); judged: {}. With a track geometry the exit \
             code follows this verdict; the statistical comparison that follows (against a \
             track quality level) is context and does not set it.",
            trim_num(t.min_correlation),
            trim_num(t.axle_rms_deviation_pct),
            trim_num(t.frame_rms_deviation_pct),
            judged.join(", ")
        )),
    ]
}

/// One row per compared sequence.
fn metrics_table(d: &DeterministicResult) -> Option<Table> {
    if d.sequences.is_empty() {
        return None;
    }
    let mut cols = vec![
        Col::num("#"),
        Col::nowrap("group"),
        Col::num("start (s)"),
        Col::num("speed (km/h)"),
        Col::num("chainage (m)"),
        Col::num("offset (m)"),
    ];
    for c in CHANNELS {
        cols.push(Col::num(format!("{c} corr")));
        cols.push(Col::num(format!("{c} RMS dev (%)")));
    }
    cols.push(Col::left("result"));
    let rows = d
        .sequences
        .iter()
        .map(|s| {
            let mut row = vec![
                Cell::Lit(s.index.to_string()),
                Cell::text(&s.group),
                Cell::Lit(fix(s.t_start_s, 1)),
                Cell::Lit(fix(s.speed_kmh, 1)),
                Cell::range(s.chainage_start_m, s.chainage_end_m, 1),
                Cell::Lit(signed(s.offset_m, 2)),
            ];
            let mut failed = false;
            for c in CHANNELS {
                let m = s.channels.get(c);
                let mark = if m.judged { "" } else { " (not judged)" };
                row.push(Cell::Lit(format!("{}{mark}", fix(m.correlation, 4))));
                row.push(Cell::Lit(signed(m.rms_deviation_pct, 2)));
                failed |= m.judged && !m.passed;
            }
            row.push(Cell::Status(if failed {
                Status::Fail
            } else {
                Status::Pass
            }));
            row
        })
        .collect();
    Some(Table {
        cols,
        rows,
        class: Some("compact"),
    })
}

fn not_compared_table(d: &DeterministicResult) -> Option<Table> {
    if d.not_compared.is_empty() {
        return None;
    }
    Some(Table {
        cols: vec![
            Col::num("#"),
            Col::num("from (s)"),
            Col::num("to (s)"),
            Col::left("why not compared"),
        ],
        rows: d
            .not_compared
            .iter()
            .map(|n| {
                vec![
                    Cell::Lit(n.index.to_string()),
                    Cell::Lit(fix(n.t_start_s, 1)),
                    Cell::Lit(fix(n.t_end_s, 1)),
                    Cell::text(&n.reason),
                ]
            })
            .collect(),
        class: None,
    })
}

fn gaps_table(d: &DeterministicResult) -> Option<Table> {
    if d.geometry.gaps.is_empty() {
        return None;
    }
    Some(Table {
        cols: vec![
            Col::num("from (m)"),
            Col::num("to (m)"),
            Col::num("length (m)"),
            Col::left("handling"),
        ],
        rows: d
            .geometry
            .gaps
            .iter()
            .map(|g| {
                vec![
                    Cell::Lit(fix(g.from_m, 2)),
                    Cell::Lit(fix(g.to_m, 2)),
                    Cell::Lit(fix(g.to_m - g.from_m, 2)),
                    Cell::lit(if g.bridged {
                        "bridged by interpolation"
                    } else {
                        "no sequence over it is compared"
                    }),
                ]
            })
            .collect(),
        class: None,
    })
}

fn transmissibility_table(d: &DeterministicResult) -> Option<Table> {
    if d.transmissibility.is_empty() {
        return None;
    }
    Some(Table {
        cols: vec![
            Col::nowrap("group"),
            Col::left("pair"),
            Col::num("band (Hz)"),
            Col::num("Welch segments"),
            Col::num("bins with coherence >= 0.9"),
            Col::num("magnitude deviation, RMS (%)"),
        ],
        rows: d
            .transmissibility
            .iter()
            .map(|t| {
                vec![
                    Cell::text(&t.group),
                    Cell::Lit(format!("{} / {}", t.output, t.input)),
                    Cell::range(t.band.lo_hz, t.band.hi_hz, 2),
                    Cell::Lit(t.segments.to_string()),
                    Cell::Lit(t.bins_used.to_string()),
                    Cell::Lit(fix(t.magnitude_deviation_pct, 1)),
                ]
            })
            .collect(),
        class: None,
    })
}

/// The section's tables with their titles, in order (absent ones left out).
fn tables(d: &DeterministicResult) -> Vec<(&'static str, Table)> {
    [
        ("Sequences", metrics_table(d)),
        ("Not compared", not_compared_table(d)),
        (TRANSMISSIBILITY_TITLE, transmissibility_table(d)),
        ("Gaps in the geometry", gaps_table(d)),
    ]
    .into_iter()
    .filter_map(|(title, t)| t.map(|t| (title, t)))
    .collect()
}

/// Title of the transmissibility table.
const TRANSMISSIBILITY_TITLE: &str = "Frame / axle-box transmissibility";

/// What the transmissibility table's deviation is.
const TRANSMISSIBILITY_NOTE: &str = "Magnitude deviation: the RMS over the band's bins with \
coherence of at least 0.9 of 100 (|H1| / |T| - 1), H1 the measured frame / axle-box estimate, T \
the model's analytic ratio at the group's speed; it needs no track and is not part of the \
verdict.";

/// Failed checks, notes and warnings as list items.
fn items(texts: &[String]) -> Vec<Cell> {
    texts.iter().map(Cell::text).collect()
}

/// The heading over the statistical verdict when a deterministic comparison comes first, so
/// the second verdict box is not read as part of the deterministic section.
/// The heading of the deterministic section: it decides the exit code.
pub const DETERMINISTIC_TITLE: &str =
    "Deterministic comparison on the track geometry (it sets the exit code)";

pub const STATISTICAL_TITLE: &str = "Statistical comparison against the track quality levels (context: it does not set the exit code)";

/// The section in Markdown (nothing without a geometry).
pub fn markdown_section(s: &mut String, r: &ValidationReport) -> std::fmt::Result {
    use super::markdown::{list, table};
    let Some(d) = &r.deterministic else {
        return Ok(());
    };
    writeln!(s, "## {DETERMINISTIC_TITLE}\n")?;
    writeln!(
        s,
        "**Deterministic verdict: {}**: {}\n",
        d.outcome().word(),
        md(&verdict_sentence(d))
    )?;
    list(s, &method_items(d))?;
    writeln!(s)?;
    for (head, texts) in [("", &d.notes), ("Failed:\n\n", &d.verdict.failed_reasons)] {
        if !texts.is_empty() {
            write!(s, "{head}")?;
            list(s, &items(texts))?;
            writeln!(s)?;
        }
    }
    for (title, t) in tables(d) {
        writeln!(s, "### {title}\n")?;
        table(s, &t)?;
        writeln!(s)?;
        if title == TRANSMISSIBILITY_TITLE {
            writeln!(s, "{TRANSMISSIBILITY_NOTE}\n")?;
        }
    }
    if !d.warnings.is_empty() {
        writeln!(s, "Warnings:\n")?;
        list(s, &items(&d.warnings))?;
        writeln!(s)?;
    }
    super::markdown::figure_links(s, &super::plots::figure_refs(r), FigurePlace::Deterministic)
}

/// The section in HTML (nothing without a geometry).
pub fn html_section(s: &mut String, r: &ValidationReport, figures: &[Figure]) -> std::fmt::Result {
    use super::html::{figure, list, table};
    use super::text::html as esc;
    let Some(d) = &r.deterministic else {
        return Ok(());
    };
    let class = match d.outcome() {
        DeterministicOutcome::Pass => "pass",
        _ => "fail",
    };
    writeln!(
        s,
        "<h2 id=\"deterministic\">{DETERMINISTIC_TITLE}</h2>\n\
         <div class=\"verdict {class}\"><span class=\"word\">{}</span> &nbsp; {}</div>",
        d.outcome().word(),
        esc(&verdict_sentence(d))
    )?;
    list(s, &method_items(d))?;
    for (head, texts) in [
        ("", &d.notes),
        ("<p>Failed:</p>", &d.verdict.failed_reasons),
    ] {
        if !texts.is_empty() {
            write!(s, "{head}")?;
            list(s, &items(texts))?;
        }
    }
    for (title, t) in tables(d) {
        writeln!(s, "<h3>{title}</h3>")?;
        table(s, &t)?;
        if title == TRANSMISSIBILITY_TITLE {
            writeln!(s, "<p class=\"note\">{TRANSMISSIBILITY_NOTE}</p>")?;
        }
    }
    if !d.warnings.is_empty() {
        writeln!(s, "<p>Warnings:</p>")?;
        list(s, &items(&d.warnings))?;
    }
    for f in figures
        .iter()
        .filter(|f| f.place == FigurePlace::Deterministic)
    {
        figure(s, f)?;
    }
    Ok(())
}

/// The deterministic checks as a JUnit suite: one case per compared sequence and channel
/// (not-judged channels skipped), or one failing case when the comparison was refused.
pub fn junit_suite(d: &DeterministicResult) -> quick_junit::TestSuite {
    use quick_junit::{NonSuccessKind, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new(match &d.external {
        Some(e) => format!(
            "bogieval deterministic comparison with external: {}",
            e.file
        ),
        None => format!("bogieval deterministic comparison on {}", d.geometry.file),
    });
    for sq in &d.sequences {
        for c in CHANNELS {
            let m = sq.channels.get(c);
            let status = if !m.judged {
                let mut st = TestCaseStatus::skipped();
                st.set_message("not judged: the track was estimated from this channel");
                st
            } else if m.passed {
                TestCaseStatus::success()
            } else {
                let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
                st.set_message(format!(
                    "correlation {} (min {}), RMS deviation {} % (limit {} %)",
                    fix(m.correlation, 4),
                    trim_num(d.thresholds.min_correlation),
                    signed(m.rms_deviation_pct, 2),
                    trim_num(m.limit_pct)
                ));
                st
            };
            let mut tc = TestCase::new(format!("sequence {} / {c}", sq.index), status);
            tc.set_classname(format!("bogieval.deterministic.{}", sq.group));
            suite.add_test_case(tc);
        }
    }
    if d.outcome() == DeterministicOutcome::Refused {
        let mut st = TestCaseStatus::non_success(NonSuccessKind::Failure);
        st.set_message(d.verdict.refused_reason.clone().unwrap_or_default());
        let mut tc = TestCase::new("deterministic / alignment", st);
        tc.set_classname("bogieval.deterministic");
        suite.add_test_case(tc);
    }
    suite
}
