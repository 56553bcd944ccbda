//! Text and JSON for `bogieval sensitivity` and `bogieval calibrate`: the numbers come computed
//! from [`bogieval_calibrate`]; this lays them out, with the unit of every column.
//!
//! JSON follows the report's convention: the unit is in the key (`_kmh`, `_hz`, `_mps2`);
//! elasticities are dimensionless (% per %); parameter values are in the unit named beside them.

use bogieval_calibrate::fit::{FitResult, Outcome, fmt_g};
use bogieval_calibrate::objective::GroupFit;
use bogieval_calibrate::sensitivity::SensitivityRun;
use bogieval_core::channel::CHANNELS;
use serde::Serialize;
use std::fmt::Write;

/// Version of the two JSON layouts; raised on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

#[derive(Serialize)]
struct Doc<'a, T: Serialize> {
    schema_version: u32,
    generator: &'static str,
    kind: &'static str,
    #[serde(flatten)]
    body: &'a T,
}

fn json<T: Serialize>(kind: &'static str, body: &T) -> String {
    let doc = Doc {
        schema_version: SCHEMA_VERSION,
        generator: "bogieval",
        kind,
        body,
    };
    serde_json::to_string_pretty(&doc).expect("plain data serialises") + "\n"
}

/// `sensitivity --format json`.
pub fn sensitivity_json(run: &SensitivityRun) -> String {
    json("sensitivity", run)
}

/// `calibrate --format json`.
pub fn fit_json(fit: &FitResult) -> String {
    json("calibration", fit)
}

fn value_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        fmt_g(v)
    } else {
        format!("{} {unit}", fmt_g(v))
    }
}

/// `sensitivity` as a table per group.
pub fn sensitivity_table(run: &SensitivityRun) -> String {
    let mut s = String::new();
    let _ = sensitivity_into(&mut s, run);
    s
}

fn sensitivity_into(s: &mut String, run: &SensitivityRun) -> std::fmt::Result {
    writeln!(
        s,
        "Elasticities (% change per % change of the parameter) of the simulated band-passed RMS \
         and PSD, level {}, {} realisations from seed {}, frequency-domain solver, central \
         differences with a step of {} in ln (common random numbers).",
        run.quality,
        run.realizations,
        run.seed,
        fmt_g(run.step_ln)
    )?;
    writeln!(s, "Recordings: {}", run.files.join(", "))?;
    writeln!(
        s,
        "RMS columns: elasticity of the mean RMS. PSD shape: RMS over the band's bins of the PSD \
         elasticity less its mean (how much the parameter reshapes the spectrum).\n"
    )?;
    for g in &run.groups {
        writeln!(
            s,
            "{} (band {:.2}-{:.2} Hz, {} PSD bins): simulated RMS axle1 {:.3}, axle2 {:.3}, frame1 \
             {:.3}, frame2 {:.3} m/s^2",
            g.group,
            g.band_lo_hz,
            g.band_hi_hz,
            g.freqs_hz.len(),
            g.rms_mps2.axle1,
            g.rms_mps2.axle2,
            g.rms_mps2.frame1,
            g.rms_mps2.frame2
        )?;
        writeln!(
            s,
            "  {:<38} {:<8} {:>16}  {:>7} {:>7} {:>7} {:>7}   {:>7} {:>7} {:>7} {:>7}",
            "parameter",
            "symbol",
            "value",
            "axle1",
            "axle2",
            "frame1",
            "frame2",
            "PSD a1",
            "a2",
            "f1",
            "f2"
        )?;
        for (p, e) in run.params.iter().zip(&g.elasticities) {
            write!(
                s,
                "  {:<38} {:<8} {:>16} ",
                p.key,
                p.symbol,
                value_unit(p.value, &p.unit)
            )?;
            for c in CHANNELS {
                write!(s, " {:>+7.3}", e.rms.get(c))?;
            }
            write!(s, "  ")?;
            for c in CHANNELS {
                write!(s, " {:>7.3}", e.psd_shape.get(c))?;
            }
            writeln!(s)?;
        }
        writeln!(s)?;
    }
    for k in &run.skipped {
        writeln!(s, "left out: {k}")?;
    }
    Ok(())
}

/// `calibrate` as text: fitted values, correlations, warnings, the deviation table before and
/// after, the equivalent track and the objective's history.
pub fn fit_text(fit: &FitResult) -> String {
    let mut s = String::new();
    let _ = fit_into(&mut s, fit);
    s
}

fn fit_into(s: &mut String, fit: &FitResult) -> std::fmt::Result {
    let u = &fit.setup;
    writeln!(
        s,
        "Fitted against {} of: {}. Model: level {}, {} realisations from seed {} (the same in \
         every run), frequency-domain solver, measured through the recordings' band-pass; \
         Jacobian by central differences with a step of {} in ln.",
        u.groups
            .iter()
            .map(|g| format!(
                "{} ({} sequences, band {:.2}-{:.2} Hz, {} PSD bins)",
                g.group, g.n_sequences, g.band_lo_hz, g.band_hi_hz, g.psd_bins
            ))
            .collect::<Vec<_>>()
            .join(", "),
        u.files.join(", "),
        u.quality,
        u.realizations,
        u.seed,
        fmt_g(u.step_ln)
    )?;
    for k in &u.skipped {
        writeln!(s, "left out: {k}")?;
    }
    writeln!(s)?;
    writeln!(
        s,
        "{:<38} {:<8} {:>14} {:>14} {:>31} {:>9}",
        "parameter", "symbol", "start", "fitted", "95 % interval", "change"
    )?;
    for p in &fit.params {
        match &p.outcome {
            Outcome::Fitted {
                value,
                ci95,
                at_bound,
                ..
            } => writeln!(
                s,
                "{:<38} {:<8} {:>14} {:>14} {:>31} {:>+8.1}%{}",
                p.key,
                p.symbol,
                fmt_g(p.start),
                fmt_g(*value),
                format!("[{}, {}] {}", fmt_g(ci95[0]), fmt_g(ci95[1]), p.unit),
                100.0 * (value / p.start - 1.0),
                if *at_bound { "  AT BOUND" } else { "" }
            )?,
            Outcome::NotIdentifiable { .. } => writeln!(
                s,
                "{:<38} {:<8} {:>14} {:>14}   not identifiable: kept at its start",
                p.key,
                p.symbol,
                fmt_g(p.start),
                "-"
            )?,
        }
    }
    if fit.fitted_keys.len() > 1 {
        writeln!(s, "\nCorrelation of the estimates:")?;
        let names: Vec<&str> = fit
            .params
            .iter()
            .filter(|p| matches!(p.outcome, Outcome::Fitted { .. }))
            .map(|p| p.symbol.as_str())
            .collect();
        write!(s, "  {:<8}", "")?;
        for n in &names {
            write!(s, " {n:>7}")?;
        }
        writeln!(s)?;
        for (n, row) in names.iter().zip(&fit.correlation) {
            write!(s, "  {n:<8}")?;
            for r in row {
                write!(s, " {r:>+7.3}")?;
            }
            writeln!(s)?;
        }
    }
    writeln!(
        s,
        "\nchi^2 {:.1} at the start, {:.1} fitted ({} residuals, {} degrees of freedom{}); {} \
         evaluations, optimiser: {}.",
        fit.chi2_start,
        fit.chi2_fit,
        fit.residuals,
        fit.dof,
        if fit.variance_factor > 1.0 {
            format!(
                "; intervals widened by sqrt(chi^2 / dof) = {:.2}",
                fit.variance_factor.sqrt()
            )
        } else {
            String::new()
        },
        fit.history.len(),
        fit.termination
    )?;
    deviation_table(s, &fit.before, &fit.after)?;
    if !fit.equivalent_track.is_empty() {
        writeln!(s, "\nEquivalent track (fitted amplitude x UIC eta_adm):")?;
        for e in &fit.equivalent_track {
            writeln!(
                s,
                "  {:<12} eta_eq {:.2} mm [{:.2}, {:.2}] (UIC class {}, eta_adm {:.1} mm); the \
                 ratio estimate at the start model: {:.2} mm",
                e.group,
                e.eta_eq_fit_mm,
                e.eta_eq_fit_ci95_mm[0],
                e.eta_eq_fit_ci95_mm[1],
                e.class_label,
                e.eta_adm_mm,
                e.eta_eq_ratio_start_mm
            )?;
        }
    }
    if !fit.history.is_empty() {
        writeln!(
            s,
            "\nObjective history (evaluation: chi^2, * = best so far):"
        )?;
        let items: Vec<String> = fit
            .history
            .iter()
            .map(|h| {
                format!(
                    "{}: {}{}",
                    h.evaluation,
                    fmt_g(h.chi2),
                    if h.improved { "*" } else { "" }
                )
            })
            .collect();
        for chunk in items.chunks(6) {
            writeln!(s, "  {}", chunk.join("  "))?;
        }
    }
    for w in &fit.warnings {
        writeln!(s, "\nwarning: {w}")?;
    }
    Ok(())
}

/// The measured mean against the simulated one before and after, per group and channel.
fn deviation_table(s: &mut String, before: &[GroupFit], after: &[GroupFit]) -> std::fmt::Result {
    writeln!(
        s,
        "\nDeviation of the simulated mean RMS from the measured mean (%), inside the measured \
         range, and log-spectral distance of the PSD shapes (dB), before -> after:"
    )?;
    writeln!(
        s,
        "  {:<12} {:<7} {:>10} {:>9} {:>6} {:>8}  {:>9} {:>6} {:>8}",
        "group", "channel", "meas m/s^2", "dev %", "inside", "LSD dB", "dev %", "inside", "LSD dB"
    )?;
    let lsd = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |d| format!("{d:.2}"));
    let yes = |b: bool| if b { "yes" } else { "no" };
    for (b, a) in before.iter().zip(after) {
        for (cb, ca) in b.channels.iter().zip(&a.channels) {
            writeln!(
                s,
                "  {:<12} {:<7} {:>10.3} {:>+9.1} {:>6} {:>8}  {:>+9.1} {:>6} {:>8}",
                b.group,
                cb.channel.name(),
                cb.measured_mps2,
                cb.deviation_pct,
                yes(cb.inside),
                lsd(cb.lsd_db),
                ca.deviation_pct,
                yes(ca.inside),
                lsd(ca.lsd_db)
            )?;
        }
    }
    Ok(())
}
