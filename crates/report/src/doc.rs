//! The neutral document model shared by the Markdown and HTML reports, and the content of
//! every section the two have in common.
//!
//! Each section's content (which columns, which numbers, how many decimals, which unit) is
//! decided here, once; `markdown.rs` and `html.rs` only lay the cells out and escape them
//! (`md()` and `html()` of [`super::text`]). What truly differs between the formats (the HTML
//! figures, navigation and CSS, the two-row HTML header of a group table) stays in the
//! backends.
//!
//! Cell kinds: [`Cell::Text`] comes from inputs and is escaped by the backend; [`Cell::Lit`] is
//! our own text or a formatted number and is written as it is (it must hold no markup
//! character of either format).

use super::ValidationReport;
use super::text::{filter_words, fix, opt, scaling_words, signed, trim_num, yes_no};
use bogieval_compare::{Check, GroupComparison, Judgement, Outcome, Verdict};
use bogieval_core::config::SpeedClassRule;

/// Outcome of one check, coloured in HTML and written out in both formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Pass,
    Fail,
    Inconclusive,
    NotJudged,
    /// No check exists for this cell.
    NotApplicable,
}

/// One piece of text in a table cell or list item.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Text from inputs (file names, reasons, warnings): escaped by the backend.
    Text(String),
    /// Our own words or a formatted number: written as it is.
    Lit(String),
    /// A file name or command: escaped, and set as code in HTML.
    Code(String),
    /// A range `lo-hi` of formatted numbers: a hyphen in Markdown, an en dash in HTML.
    Range(String, String),
    /// A pass / fail / not-judged result.
    Status(Status),
    /// Several input texts: joined by "; " in Markdown, by line breaks in HTML.
    Lines(Vec<String>),
    /// A damage description (input text): HTML puts a "damaged" tag before it.
    Damaged(String),
    /// Pieces written one after the other.
    Inline(Vec<Cell>),
}

impl Cell {
    pub fn lit(s: impl Into<String>) -> Cell {
        Cell::Lit(s.into())
    }

    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// `range(lo, hi, decimals)` as a [`Cell::Range`].
    pub fn range(lo: f64, hi: f64, decimals: usize) -> Cell {
        Cell::Range(fix(lo, decimals), fix(hi, decimals))
    }
}

/// Horizontal alignment of a column: numbers right, words left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    Left,
    Right,
}

/// One column: its header (our words, with the unit) and layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Col {
    pub head: String,
    pub align: Align,
    /// Keep the cells on one line (HTML); numbers always are.
    pub nowrap: bool,
}

impl Col {
    pub fn left(head: &str) -> Col {
        Col {
            head: head.to_string(),
            align: Align::Left,
            nowrap: false,
        }
    }

    pub fn num(head: impl Into<String>) -> Col {
        Col {
            head: head.into(),
            align: Align::Right,
            nowrap: false,
        }
    }

    pub fn nowrap(head: &str) -> Col {
        Col {
            nowrap: true,
            ..Col::left(head)
        }
    }
}

/// A table with a one-row header.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub cols: Vec<Col>,
    pub rows: Vec<Vec<Cell>>,
    /// HTML table class (`compact`), if any.
    pub class: Option<&'static str>,
}

/// The status of a check's outcome.
pub fn check_status(c: &Check) -> Status {
    match c.outcome {
        Outcome::Pass => Status::Pass,
        Outcome::Fail => Status::Fail,
        Outcome::Inconclusive => Status::Inconclusive,
    }
}

/// "1 of 8 checks against QN2 failed, 3 inconclusive; 2 groups judged, 1 not judged."
pub fn verdict_sentence(r: &ValidationReport) -> String {
    let v = &r.comparison.verdict;
    let count = |o: Outcome| v.checks.iter().filter(|c| c.outcome == o).count();
    let judged = r.comparison.groups.iter().filter(|g| g.is_judged()).count();
    let inconclusive = count(Outcome::Inconclusive);
    format!(
        "{} of {} checks against {} failed{}; {judged} group{} judged, {} not judged.",
        count(Outcome::Fail),
        v.checks.len(),
        v.against(),
        if inconclusive > 0 {
            format!(", {inconclusive} inconclusive")
        } else {
            String::new()
        },
        if judged == 1 { "" } else { "s" },
        v.unjudged.len(),
    ) + &not_recorded_words(r)
}

/// " Not recorded: axle2, frame2 (...)." for a campaign that leaves channels out, else "".
fn not_recorded_words(r: &ValidationReport) -> String {
    if r.not_recorded.is_empty() && r.inputs.iter().all(|f| f.not_recorded.is_empty()) {
        return String::new();
    }
    let names =
        |v: &[bogieval_core::Channel]| v.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ");
    let mut s = String::new();
    if !r.not_recorded.is_empty() {
        let kept = bogieval_core::ChannelSet::ALL
            .iter()
            .filter(|c| !r.not_recorded.contains(c));
        s.push_str(&format!(
            " Not recorded: {} (no recording carries {}; not judged, the verdict is over {}).",
            names(&r.not_recorded),
            if r.not_recorded.len() == 1 {
                "it"
            } else {
                "them"
            },
            kept.map(|c| c.name()).collect::<Vec<_>>().join(", ")
        ));
    }
    // Recordings that leave out a channel others carry (a mixed campaign).
    let per: Vec<String> = r
        .inputs
        .iter()
        .filter(|f| f.not_recorded.iter().any(|c| !r.not_recorded.contains(c)))
        .map(|f| format!("{} does not carry {}", f.path, names(&f.not_recorded)))
        .collect();
    if !per.is_empty() {
        s.push_str(&format!(
            " Recordings with fewer channels: {}; each channel is judged on the recordings \
             that carry it.",
            per.join("; ")
        ));
    }
    s
}

/// An RMS or amplitude cell: "n/r" (not recorded) for NaN, the value otherwise.
fn fix_or_nr(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        "n/r".to_string()
    } else {
        fix(v, decimals)
    }
}

/// "PASS", "FAIL" or "INCONCLUSIVE".
pub fn verdict_word(v: &Verdict) -> &'static str {
    v.outcome.word()
}

/// The verdict's failed reasons, one list item each.
pub fn failed_items(v: &Verdict) -> Vec<Cell> {
    v.failed_reasons.iter().map(Cell::text).collect()
}

/// The verdict's inconclusive reasons (with what would decide), one list item each.
pub fn inconclusive_items(v: &Verdict) -> Vec<Cell> {
    v.inconclusive_reasons.iter().map(Cell::text).collect()
}

/// `[lo, hi]` % as "-8.1 to +15.3", or "n/a".
pub fn pct_interval(ci: Option<[f64; 2]>) -> String {
    ci.map_or_else(
        || "n/a".to_string(),
        |[lo, hi]| format!("{} to {}", signed(lo, 1), signed(hi, 1)),
    )
}

/// The groups not judged: "group (speed km/h): reason".
pub fn unjudged_items(v: &Verdict) -> Vec<Cell> {
    v.unjudged
        .iter()
        .map(|u| {
            Cell::Inline(vec![
                Cell::text(&u.group),
                Cell::Lit(format!(" ({} km/h): ", fix(u.speed_kmh, 1))),
                Cell::text(&u.reason),
            ])
        })
        .collect()
}

/// Every warning of the run, one list item each.
pub fn warning_items(r: &ValidationReport) -> Vec<Cell> {
    r.all_warnings().map(Cell::text).collect()
}

/// The run information: (item, value) pairs.
pub fn run_items(r: &ValidationReport) -> Vec<(&'static str, Cell)> {
    let run = &r.run;
    let mut items = vec![
        ("tool", Cell::Text(format!("bogieval {}", run.tool_version))),
        ("command", Cell::Code(run.command_line.join(" "))),
        ("time (UTC)", Cell::text(&run.timestamp_utc)),
        (
            "config digest (SHA-256)",
            Cell::Code(run.config_digest.clone()),
        ),
        (
            "simulation",
            Cell::Inline(vec![
                Cell::Lit(format!(
                    "method {}, {} realisations per level, seeds ",
                    run.method.name(),
                    run.realizations
                )),
                Cell::Range(
                    run.seed.to_string(),
                    (run.seed + run.realizations.saturating_sub(1) as u64).to_string(),
                ),
                Cell::lit(" (realisation r uses seed + r)"),
            ]),
        ),
        ("track scaling", Cell::text(scaling_words(run.scaling))),
        (
            "UIC speed class",
            Cell::lit(match run.speed_class {
                SpeedClassRule::Vehicle => "class of the vehicle's top speed",
                SpeedClassRule::Run => "class of each group's speed",
            }),
        ),
        (
            "filter",
            Cell::Text(filter_words(
                run.filter_kind,
                run.filter_order,
                &run.band_rule,
            )),
        ),
        (
            "verdict rule",
            Cell::Text(r.comparison.verdict.rule_text.clone()),
        ),
    ];
    if let Some(m) = &r.comparison.intervals {
        items.push((
            "intervals",
            Cell::Text(format!("{}; {}", m.method, m.simulation_uncertainty)),
        ));
    }
    items
}

/// The input files, or `None` when there are none.
pub fn inputs_table(r: &ValidationReport) -> Option<Table> {
    if r.inputs.is_empty() {
        return None;
    }
    let cols = vec![
        Col::left("file"),
        Col::left("format"),
        Col::num("sample rate (Hz)"),
        Col::num("duration (s)"),
        Col::num("sequences"),
        Col::left("damage"),
        Col::left("warnings"),
    ];
    let rows = r
        .inputs
        .iter()
        .map(|f| {
            let damage = match &f.damage {
                Some(d) => Cell::Damaged(format!(
                    "read stopped at byte {} (last good data at {} s): {}",
                    d.byte_offset,
                    fix(d.last_good_t_s, 3),
                    d.message
                )),
                None => Cell::lit("none"),
            };
            let warnings = if f.warnings.is_empty() {
                Cell::lit("none")
            } else {
                Cell::Lines(f.warnings.clone())
            };
            vec![
                Cell::Code(f.path.clone()),
                Cell::text(&f.format),
                Cell::Lit(fix(f.sample_rate_hz, 1)),
                Cell::Lit(fix(f.duration_s, 1)),
                Cell::Lit(f.n_sequences.to_string()),
                damage,
                warnings,
            ]
        })
        .collect();
    Some(Table {
        cols,
        rows,
        class: None,
    })
}

/// The rejected windows, or `None` when there are none.
pub fn rejected_table(r: &ValidationReport) -> Option<Table> {
    if r.rejected.is_empty() {
        return None;
    }
    let cols = vec![
        Col::nowrap("file"),
        Col::num("from (s)"),
        Col::num("to (s)"),
        Col::left("channel"),
        Col::left("reason"),
    ];
    let rows = r
        .rejected
        .iter()
        .map(|w| {
            vec![
                Cell::Code(w.file.clone()),
                Cell::Lit(fix(w.t_start_s, 2)),
                Cell::Lit(fix(w.t_end_s, 2)),
                Cell::lit(w.channel.map_or("all", |c| c.name())),
                Cell::text(&w.reason),
            ]
        })
        .collect();
    Some(Table {
        cols,
        rows,
        class: None,
    })
}

/// The sequences, or `None` when there are none.
pub fn sequences_table(r: &ValidationReport) -> Option<Table> {
    if r.sequences.is_empty() {
        return None;
    }
    let mut cols = vec![
        Col::num("#"),
        Col::nowrap("file"),
        Col::num("start (s)"),
        Col::num("end (s)"),
        Col::num("speed (km/h)"),
        Col::num("spread (km/h)"),
        Col::num("band (Hz)"),
    ];
    for c in bogieval_core::channel::CHANNELS {
        cols.push(Col::num(format!("{} (m/s²)", c.name())));
    }
    cols.push(Col::nowrap("group"));
    let rows = r
        .sequences
        .iter()
        .map(|q| {
            let mut row = vec![
                Cell::Lit(q.index.to_string()),
                Cell::Code(q.file.clone()),
                Cell::Lit(fix(q.t_start_s, 2)),
                Cell::Lit(fix(q.t_end_s, 2)),
                Cell::Lit(fix(q.speed_kmh, 1)),
                Cell::Lit(fix(q.speed_spread_kmh, 2)),
                Cell::range(q.band_lo_hz, q.band_hi_hz, 2),
            ];
            for c in bogieval_core::channel::CHANNELS {
                row.push(Cell::Lit(fix_or_nr(*q.rms_mps2.get(c), 3)));
            }
            row.push(
                q.group
                    .as_ref()
                    .map_or_else(|| Cell::lit("none"), Cell::text),
            );
            row
        })
        .collect();
    Some(Table {
        cols,
        rows,
        class: Some("compact"),
    })
}

/// The verdict's checks (HTML shows them as a table), or `None` when there are none.
pub fn checks_table(v: &Verdict) -> Option<Table> {
    if v.checks.is_empty() {
        return None;
    }
    let q = v.against();
    let interval_rule = v.rule == bogieval_core::config::VerdictRule::Interval;
    let mut cols = vec![
        Col::nowrap("group"),
        Col::left("channel"),
        Col::num("measured mean (m/s²)"),
        Col::num("measured range (m/s²)"),
        Col::num(format!("{q} simulated (m/s²)")),
        Col::num("deviation (%)"),
        Col::num("95 % interval (%)"),
    ];
    if interval_rule {
        cols.push(Col::num("campaign-wide 95 % (%)"));
    }
    cols.push(Col::num("limit (%)"));
    if interval_rule {
        cols.push(Col::num("pass rules out (%)"));
    } else {
        cols.push(Col::left("inside"));
    }
    cols.push(Col::left("result"));
    let rows = v
        .checks
        .iter()
        .map(|c| {
            let mut row = vec![
                Cell::text(&c.group),
                Cell::Lit(c.channel.to_string()),
                Cell::Lit(fix(c.measured_mean_mps2, 3)),
                Cell::range(c.measured_min_mps2, c.measured_max_mps2, 2),
                Cell::Lit(fix(c.simulated_mean_mps2, 3)),
                Cell::Lit(signed(c.deviation_pct, 1)),
                Cell::Lit(pct_interval(c.deviation_ci95_pct)),
            ];
            if interval_rule {
                row.push(Cell::Lit(pct_interval(c.deviation_campaign_ci95_pct)));
            }
            row.push(Cell::Lit(trim_num(c.threshold_pct)));
            if interval_rule {
                row.push(Cell::Lit(
                    c.rule_out_pct
                        .map_or_else(|| "n/a".into(), |p| format!("±{}", trim_num(p))),
                ));
            } else {
                row.push(Cell::Lit(format!(
                    "{}{}",
                    yes_no(c.inside),
                    if c.require_inside {
                        ""
                    } else {
                        " (not required)"
                    }
                )));
            }
            row.push(Cell::Status(check_status(c)));
            row
        })
        .collect();
    Some(Table {
        cols,
        rows,
        class: None,
    })
}

/// One simulated level of a channel row.
pub struct LevelCells {
    /// "mean ± sd", m/s^2.
    pub simulated: String,
    /// Signed deviation, %.
    pub deviation: String,
    /// Its 95 % interval, "lo to hi" %, or "n/a".
    pub deviation_ci: String,
    pub inside: bool,
}

/// One channel of a group table, formatted once for both formats.
pub struct ChannelRow {
    pub channel: String,
    pub n: String,
    /// Measured min-max, m/s^2 (a [`Cell::Range`]).
    pub range: Cell,
    pub mean: String,
    pub sd: String,
    /// "[lo, hi]" 95 % interval of the mean (predictive check), m/s^2, or "n/a".
    pub ci95: String,
    pub levels: Vec<LevelCells>,
    pub check: Status,
}

/// The simulated levels of a group, in table order.
pub fn group_levels(g: &GroupComparison) -> Vec<bogieval_core::config::Quality> {
    g.channels
        .first()
        .map(|c| c.levels.iter().map(|l| l.quality).collect())
        .unwrap_or_default()
}

/// The names of a group table's simulated columns: its levels ("QN1", "QN2"), or the other
/// model's name when the checks are taken against another model's runs (its one column).
pub fn group_level_names(g: &GroupComparison, verdict: &Verdict) -> Vec<String> {
    match &verdict.external_model {
        Some(name) => group_levels(g).iter().map(|_| name.clone()).collect(),
        None => group_levels(g).iter().map(|q| q.to_string()).collect(),
    }
}

/// The channel rows of a group table.
pub fn channel_rows(g: &GroupComparison, verdict: &Verdict) -> Vec<ChannelRow> {
    g.channels
        .iter()
        .map(|ch| {
            let m = &ch.measured;
            ChannelRow {
                channel: ch.channel.to_string(),
                n: m.n.to_string(),
                range: Cell::range(m.min_mps2, m.max_mps2, 2),
                mean: fix(m.mean_mps2, 3),
                sd: opt(m.sd_mps2, 3),
                ci95: ch.mean_ci95_mps2.map_or_else(
                    || "n/a".to_string(),
                    |[lo, hi]| format!("[{}, {}]", fix(lo, 3), fix(hi, 3)),
                ),
                levels: ch
                    .levels
                    .iter()
                    .map(|l| LevelCells {
                        simulated: format!(
                            "{} ± {}",
                            fix(l.simulated.mean_mps2, 3),
                            opt(l.simulated.sd_mps2, 3)
                        ),
                        deviation: signed(l.deviation_pct, 1),
                        deviation_ci: pct_interval(l.deviation_ci95_pct),
                        inside: l.inside,
                    })
                    .collect(),
                check: match &g.judgement {
                    Judgement::NotJudged { .. } => Status::NotJudged,
                    Judgement::Judged => verdict
                        .check_for(&g.label, ch.channel)
                        .map_or(Status::NotApplicable, check_status),
                },
            }
        })
        .collect()
}

/// "QN1 4.2 %, QN2 12.0 %": each level's mean |deviation| over the channels.
pub fn best_fit_scores(g: &GroupComparison) -> String {
    g.best_fit
        .scores
        .iter()
        .map(|sc| format!("{} {} %", sc.quality, fix(sc.mean_abs_deviation_pct, 1)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// How a backend writes the symbols and the emphasis of the equivalent-track sentence.
pub struct Notation {
    pub eta_adm: &'static str,
    pub sigma: &'static str,
    pub eta_eq: &'static str,
    pub sigma_eq: &'static str,
    /// Around the mean eta_eq and its unit.
    pub strong: (&'static str, &'static str),
    /// The backend's escaping of input text (the class label).
    pub escape: fn(&str) -> String,
}

/// " (95 % interval lo-hi mm)" or nothing.
fn mm_interval(ci: Option<[f64; 2]>, decimals: usize) -> String {
    ci.map_or_else(String::new, |[lo, hi]| {
        format!(
            " (95 % interval {}-{} mm)",
            fix(lo, decimals),
            fix(hi, decimals)
        )
    })
}

/// The track a group covers, as the predictive check laid it out: "the sequences cover
/// 2.6 km of track on 2 sections of 2000 m", or nothing without one.
pub fn coverage_words(g: &GroupComparison, section_m: Option<f64>) -> String {
    match (g.coverage, section_m) {
        (Some(c), Some(l)) => format!(
            "; the sequences cover {} km of track on {} section{} of {} m",
            fix(c.distance_m / 1000.0, 1),
            c.sections,
            if c.sections == 1 { "" } else { "s" },
            trim_num(l)
        ),
        _ => String::new(),
    }
}

/// The test of the model's track assumption for a group, in one sentence: the between-block
/// spread against model track's at each block level, and what it did to the intervals; `None`
/// without a predictive check.
pub fn heterogeneity_sentence(g: &GroupComparison) -> Option<String> {
    use bogieval_compare::heterogeneity::{describe_test, fmt_p};
    use bogieval_core::config::TrackSpread;
    let h = g.heterogeneity.as_ref()?;
    let mut s = String::from("Track spread: ");
    if h.tests.is_empty() {
        s.push_str(
            "the sequences lie in one recording and one 2000 m section, so the campaign cannot \
             tell whether its track varies more than model track; the intervals assume it \
             does not",
        );
    } else {
        let mut parts = Vec::new();
        for (i, t) in h.tests.iter().enumerate() {
            if i == 0 {
                parts.push(describe_test(g.speed_kmh, t));
            } else {
                parts.push(format!(
                    "between {} ({} blocks) {} x (95 %: {}-{}, {})",
                    t.level.words(),
                    t.blocks,
                    fix(t.ratio, 2),
                    fix(t.ratio_ci95[0], 2),
                    fix(t.ratio_ci95[1], 2),
                    fmt_p(t.p_value)
                ));
            }
        }
        s.push_str(&parts.join("; "));
        let widest = h
            .width_factor
            .iter()
            .map(|(_, f)| *f)
            .fold(1.0f64, f64::max);
        s.push_str(&match h.track_spread {
            TrackSpread::Model => {
                ". The intervals assume model track (comparison.track_spread = \"model\")"
                    .to_string()
            }
            TrackSpread::Campaign if h.widened() => format!(
                ". The 95 % intervals of the deviations were widened for it, up to {} x the \
                 model-only width{}",
                fix(widest, 2),
                if h.strongest().is_some_and(|t| t.ratio < 1.0) {
                    " (so few blocks cannot rule out a larger spread)"
                } else {
                    ""
                }
            ),
            TrackSpread::Campaign => {
                ". The 95 % intervals are the model-only ones (no excess to widen for)".to_string()
            }
        });
    }
    s.push('.');
    Some(s)
}

/// The equivalent track of a group in one sentence, amplitudes in mm: eta_eq per channel and
/// its mean, sigma_eq, their 95 % intervals, and where they fall against the UIC QN1 and QN2
/// limits.
pub fn equivalent_sentence(g: &GroupComparison, n: &Notation) -> String {
    let e = &g.equivalent;
    format!(
        "Equivalent track against {} (UIC class {}, {} {} mm, {} {} mm, {} scaling): \
         {} axle1 {} mm, axle2 {} mm, frame1 {} mm, frame2 {} mm; mean {}{} mm{}{}, {} \
         (QN1 {} mm, QN2 {} mm). {} {} mm{}, {} (QN1 {} mm, QN2 {} mm).",
        e.reference,
        (n.escape)(&e.class_label),
        n.eta_adm,
        fix(e.eta_adm_ref_mm, 1),
        n.sigma,
        fix(e.sigma_ref_mm, 2),
        e.scaling.name(),
        n.eta_eq,
        fix_or_nr(e.eta_eq_mm.axle1, 2),
        fix_or_nr(e.eta_eq_mm.axle2, 2),
        fix_or_nr(e.eta_eq_mm.frame1, 2),
        fix_or_nr(e.eta_eq_mm.frame2, 2),
        n.strong.0,
        fix(e.eta_eq_mean_mm, 2),
        n.strong.1,
        mm_interval(e.eta_eq_mean_ci95_mm, 2),
        e.eta_placement.describe(),
        fix(e.eta_limit_qn1_mm, 1),
        fix(e.eta_limit_qn2_mm, 1),
        n.sigma_eq,
        fix(e.sigma_eq_mean_mm, 2),
        mm_interval(e.sigma_eq_mean_ci95_mm, 2),
        e.sigma_placement.describe(),
        fix(e.sigma_limit_qn1_mm, 2),
        fix(e.sigma_limit_qn2_mm, 2),
    )
}
