//! The report section "What would explain it" of a failed validation: per failed check the
//! smallest single-parameter changes that would bring it within tolerance, from the
//! sensitivities ([`bogieval_calibrate::explain`]), and a tornado plot of the failed groups'
//! elasticities. Labelled as a hint, not a fit. The content is decided here once; the Markdown
//! and HTML backends lay it out.

use super::doc::{Cell, Col, Table};
use super::plots::{Figure, FigurePlace};
use super::text::{fix, signed};
use super::{ReportError, ValidationReport, tornado};
use bogieval_calibrate::explain::Explanation;
use bogieval_calibrate::fit::fmt_g;

/// The section's title.
pub const TITLE: &str = "What would explain it (a hint, not a fit)";

/// The tornado plot's path in the report folder.
pub const TORNADO_PATH: &str = "plots/tornado_failed_groups.svg";

/// What the section is and is not, in our words (no markup characters).
pub fn intro(e: &Explanation) -> String {
    format!(
        "For each failed check, the smallest change of one model parameter that would bring it \
         within tolerance, estimated from the elasticity of the simulated RMS to that parameter \
         (central differences with a {} % step on the same track realisations, level {}) and \
         checked by one more model run at the proposed value (only changes with which the model \
         then passes the check are shown). Each change is taken alone with \
         every other parameter held, and different checks may ask for different changes: this \
         points at where to look, it is not a calibration. To fit parameters to the campaign, \
         run bogieval calibrate with the recordings and the parameters in question.",
        fix(100.0 * e.step_ln.exp_m1(), 0),
        e.quality
    )
}

/// One row per proposed change; `None` when no check has one.
pub fn table(e: &Explanation) -> Option<Table> {
    let cols = vec![
        Col::nowrap("group"),
        Col::left("channel"),
        Col::num("deviation (%)"),
        Col::left("parameter"),
        Col::num("elasticity (%/%)"),
        Col::num("change"),
        Col::num("value now"),
        Col::num("proposed"),
        Col::num("model there: deviation (%)"),
    ];
    let mut rows = Vec::new();
    for h in &e.hints {
        for c in &h.candidates {
            let unit = if c.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", c.unit)
            };
            rows.push(vec![
                Cell::text(&h.check.group),
                Cell::Lit(h.check.channel.to_string()),
                Cell::Lit(signed(h.deviation_pct, 1)),
                Cell::Inline(vec![
                    Cell::Code(c.key.clone()),
                    Cell::Lit(format!(" ({})", c.symbol)),
                ]),
                Cell::Lit(signed(c.elasticity, 3)),
                Cell::Lit(format!("x{}", fix(c.factor, 3))),
                Cell::Lit(format!("{}{unit}", fmt_g(c.value))),
                Cell::Lit(format!("{}{unit}", fmt_g(c.proposed))),
                Cell::Lit(signed(c.checked_deviation_pct, 1)),
            ]);
        }
    }
    (!rows.is_empty()).then_some(Table {
        cols,
        rows,
        class: Some("compact"),
    })
}

/// Per parameter proposed anywhere: for how many of the failed checks, and the range of its
/// factors ("k_b: 4 of 9 failed checks, x1.25 to x1.40"), most checks first.
pub fn summary(e: &Explanation) -> Vec<Cell> {
    let mut per: Vec<(String, String, usize, f64, f64)> = Vec::new();
    for h in &e.hints {
        for c in &h.candidates {
            match per.iter_mut().find(|p| p.0 == c.key) {
                Some(p) => {
                    p.2 += 1;
                    p.3 = p.3.min(c.factor);
                    p.4 = p.4.max(c.factor);
                }
                None => per.push((c.key.clone(), c.symbol.clone(), 1, c.factor, c.factor)),
            }
        }
    }
    per.sort_by_key(|p| std::cmp::Reverse(p.2));
    let n = e.hints.len();
    per.into_iter()
        .map(|(key, symbol, k, lo, hi)| {
            let range = if (hi / lo - 1.0).abs() < 5e-4 {
                format!("x{}", fix(lo, 3))
            } else {
                format!("x{} to x{}", fix(lo, 3), fix(hi, 3))
            };
            Cell::Inline(vec![
                Cell::Code(key),
                Cell::Lit(format!(" ({symbol}): {k} of {n} failed checks, {range}")),
            ])
        })
        .collect()
}

/// The failed checks no single parameter can explain, one item each.
pub fn unexplained(e: &Explanation) -> Vec<Cell> {
    e.hints
        .iter()
        .filter_map(|h| {
            h.note.as_ref().map(|n| {
                Cell::Inline(vec![
                    Cell::text(&h.check.group),
                    Cell::Lit(format!(
                        ", {} ({} %): ",
                        h.check.channel,
                        signed(h.deviation_pct, 1)
                    )),
                    Cell::text(n),
                ])
            })
        })
        .collect()
}

/// The tornado plot of the failed groups, when the report has an explanation.
pub fn figure(r: &ValidationReport) -> Result<Option<Figure>, ReportError> {
    let Some(e) = &r.explanation else {
        return Ok(None);
    };
    let groups: Vec<tornado::TornadoGroup> = e
        .groups
        .iter()
        .map(|g| tornado::TornadoGroup {
            group: &g.group,
            speed_kmh: g.speed_kmh,
            params: g.params.iter().map(|(s, p)| (s.as_str(), *p)).collect(),
        })
        .collect();
    Ok(tornado::svg(&groups)?.map(|svg| Figure {
        path: TORNADO_PATH.into(),
        caption: format!(
            "Elasticity of the simulated {} RMS (% per %) to the parameters that move it most, per \
             failed group and channel, largest first (the track amplitude, elasticity 1 \
             everywhere, left out)",
            e.quality
        ),
        place: FigurePlace::Explain,
        svg,
    }))
}
