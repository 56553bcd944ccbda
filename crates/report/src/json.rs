//! `report.json`: the whole report, machine-readable, schema version [`SCHEMA_VERSION`].
//!
//! Unit convention: **the unit is in the key**, as a suffix, everywhere; a key without a
//! suffix is a count, a name, a flag or an index. The suffixes, also written into the file
//! under `"units"`:
//!
//! | suffix | unit |
//! |---|---|
//! | `_mps2` | m/s^2 |
//! | `_mps2sq_per_hz` | (m/s^2)^2/Hz |
//! | `_kmh` | km/h |
//! | `_hz` | Hz |
//! | `_s` | s |
//! | `_pct` | % |
//! | `_mm` | mm |
//! | `_m` | m (chainage, offsets, wavelengths, track covered) |
//! | `_km` | km |
//! | `_min` | min |
//! | `_deg` | degrees (phases) |
//! | `_m2_per_rad_per_m` | m^2/(rad/m) (track PSD, the paper's convention) |
//!
//! Objects keyed by channel (`{"axle1":..,"axle2":..,"frame1":..,"frame2":..}`) take the
//! unit of the key that holds them (`"rms_mps2": {"axle1": 0.96, ...}`). Numbers are written
//! with the shortest representation that reads back to the same `f64`; a non-finite number is
//! written as `null`.
//!
//! Top level: `schema_version`, `generator` (`"bogieval"`: how a report folder is recognised
//! before it is replaced), `outcome` (`"pass"`, `"fail"`, `"inconclusive"`, or `"refused"`
//! when a track geometry's comparison could not be made: the outcome the exit code reports),
//! `passed` (the outcome is a pass), `decided_by` (`"statistical"`, or `"deterministic"` when
//! a track geometry was given: the statistical verdict in `comparison` is then context), `units`, `run` (with `config`: the effective config as an object,
//! besides `config_toml` and `config_digest`), `inputs`, `sequences`, `rejected`,
//! `not_recorded` (the channels no recording carries, when some are left out; each input and
//! each group has its own list too),
//! `comparison` (groups, verdict, intervals, settings), `warnings`, `plots`, when the
//! validation failed `explanation` (the single-parameter hints of
//! [`bogieval_calibrate::explain`]), and `deterministic` when a track geometry was given
//! (`validate --track-geometry`: alignment, per-sequence
//! `channels.<ch>.{correlation, rms_deviation_pct}`, transmissibility, verdict). Correlations
//! and coherences are dimensionless and carry no suffix.
//!
//! Schema history: 2 added the suffixes `_m`, `_km`, `_min`, `_deg`, `_m2_per_rad_per_m`, and the three-way verdict (`comparison.verdict.outcome`, `rule`,
//! `rule_text`, `campaign_tail`, `inconclusive_reasons`; per check `outcome`,
//! `deviation_ci95_pct`, `deviation_campaign_ci95_pct`, `rule_out_pct`, `failure`,
//! `more_data`), the intervals of every level's deviation (`deviation_ci95_pct`), of the
//! measured means (`mean_ci95_mps2`) and of the equivalent track (`eta_eq_ci95_mm`,
//! `eta_eq_mean_ci95_mm`, `sigma_eq_mean_ci95_mm`), each group's `coverage`, and
//! `comparison.intervals` (how the intervals were made), and the optional `explanation` and
//! `deterministic`. An interval is `[lo, hi]`, or `null` where none was computed.
//! 3: the top-level `outcome` and `passed` follow the deciding comparison (with a track
//! geometry, the deterministic one: before, they repeated the statistical verdict even when
//! the exit code followed the geometry's comparison), `"refused"` among the outcomes, and
//! `decided_by`.

use super::{OutputFile, ReportError, ReportFormat, ValidationReport};
use serde::Serialize;

/// Version of the JSON layout; raised on any incompatible change.
pub const SCHEMA_VERSION: u32 = 3;

/// Value of `"generator"`.
pub const GENERATOR: &str = "bogieval";

/// Key suffixes and their units, as written under `"units"`.
pub const UNIT_SUFFIXES: [(&str, &str); 12] = [
    ("_mps2", "m/s^2"),
    ("_deg", "degrees"),
    ("_m2_per_rad_per_m", "m^2/(rad/m)"),
    ("_mps2sq_per_hz", "(m/s^2)^2/Hz"),
    ("_kmh", "km/h"),
    ("_hz", "Hz"),
    ("_s", "s"),
    ("_pct", "%"),
    ("_mm", "mm"),
    ("_m", "m"),
    ("_km", "km"),
    ("_min", "min"),
];

/// The JSON report, `report.json`.
pub struct JsonReport;

#[derive(Serialize)]
struct Units {
    convention: &'static str,
    suffixes: std::collections::BTreeMap<&'static str, &'static str>,
}

#[derive(Serialize)]
struct RunJson<'a> {
    #[serde(flatten)]
    run: &'a super::RunInfo,
    config: toml::Table,
}

/// The comparison as written: as it is, or with the external model's names
/// ([`external_comparison`]; its keys then come out sorted, which JSON readers ignore).
#[derive(Serialize)]
#[serde(untagged)]
enum ComparisonJson<'a> {
    AsIs(&'a bogieval_compare::Comparison),
    External(serde_json::Value),
}

#[derive(Serialize)]
struct Document<'a> {
    schema_version: u32,
    generator: &'static str,
    /// The outcome the validation ends with, for scripts: the deciding comparison's
    /// (`comparison.verdict.outcome`, or with a track geometry `deterministic.verdict`).
    outcome: super::FinalOutcome,
    /// `outcome == "pass"`.
    passed: bool,
    /// `"statistical"` or `"deterministic"`: which comparison `outcome` is.
    decided_by: super::DecidedBy,
    units: Units,
    run: RunJson<'a>,
    inputs: &'a [super::InputFile],
    sequences: &'a [super::SequenceRow],
    rejected: &'a [super::RejectedWindow],
    /// The channels no recording carries (absent when all four are recorded somewhere).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    not_recorded: &'a [bogieval_core::Channel],
    /// The deciding comparison; against another model's runs, its checks and levels name
    /// the model `"external"` in place of a quality level ([`external_comparison`]).
    comparison: ComparisonJson<'a>,
    /// With `--compare-builtin`: the built-in model's comparison of the same groups.
    #[serde(skip_serializing_if = "Option::is_none")]
    builtin_reference: Option<&'a bogieval_compare::Comparison>,
    warnings: &'a [String],
    plots: &'a super::PlotData,
    /// Only when the validation failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    explanation: Option<&'a bogieval_calibrate::explain::Explanation>,
    #[serde(skip_serializing_if = "Option::is_none")]
    deterministic: Option<&'a bogieval_deterministic::DeterministicResult>,
}

/// The JSON text.
pub fn render_json(r: &ValidationReport) -> Result<String, ReportError> {
    let config: toml::Table = toml::from_str(&r.run.config_toml)
        .map_err(|e| ReportError::render("JSON report", format!("effective config: {e}")))?;
    let (outcome, decided_by) = r.decision();
    let doc = Document {
        schema_version: SCHEMA_VERSION,
        generator: GENERATOR,
        outcome,
        passed: outcome == super::FinalOutcome::Pass,
        decided_by,
        units: Units {
            convention: "the unit of a number is the suffix of its key; keys without a suffix \
                         are counts, names, flags, indices or dimensionless ratios \
                         (correlations, coherences, transmissibilities)",
            suffixes: UNIT_SUFFIXES.into_iter().collect(),
        },
        run: RunJson {
            run: &r.run,
            config,
        },
        inputs: &r.inputs,
        sequences: &r.sequences,
        rejected: &r.rejected,
        not_recorded: &r.not_recorded,
        comparison: match r.comparison.external {
            None => ComparisonJson::AsIs(&r.comparison),
            Some(_) => ComparisonJson::External(external_comparison(&r.comparison)?),
        },
        builtin_reference: r.builtin_reference.as_ref(),
        warnings: &r.warnings,
        plots: &r.plots,
        explanation: r.explanation.as_ref(),
        deterministic: r.deterministic.as_ref(),
    };
    let mut s =
        serde_json::to_string_pretty(&doc).map_err(|e| ReportError::render("JSON report", e))?;
    s.push('\n');
    Ok(s)
}

/// The comparison as JSON. Against another model's runs (`comparison.external` set) the checks,
/// the verdict's reference and the levels name the model `"external"` instead of a quality
/// level, and the best fit and the equivalent track, which assume the built-in model's track
/// levels, are `null`.
fn external_comparison(c: &bogieval_compare::Comparison) -> Result<serde_json::Value, ReportError> {
    use serde_json::Value;
    let mut v = serde_json::to_value(c).map_err(|e| ReportError::render("JSON report", e))?;
    let external = || Value::String("external".into());
    if let Some(verdict) = v.get_mut("verdict") {
        verdict["reference_quality"] = external();
        if let Some(checks) = verdict.get_mut("checks").and_then(Value::as_array_mut) {
            for chk in checks {
                chk["quality"] = external();
            }
        }
    }
    if let Some(groups) = v.get_mut("groups").and_then(Value::as_array_mut) {
        for g in groups {
            g["best_fit"] = Value::Null;
            g["equivalent"] = Value::Null;
            if let Some(chs) = g.get_mut("channels").and_then(Value::as_array_mut) {
                for ch in chs {
                    if let Some(ls) = ch.get_mut("levels").and_then(Value::as_array_mut) {
                        for l in ls {
                            l["quality"] = external();
                        }
                    }
                }
            }
        }
    }
    if let Some(s) = v.get_mut("settings") {
        s["qualities"] = Value::Array(vec![external()]);
        s["reference_quality"] = external();
    }
    Ok(v)
}

impl ReportFormat for JsonReport {
    fn name(&self) -> &str {
        "JSON report"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Ok(vec![OutputFile {
            path: "report.json".into(),
            bytes: render_json(r)?.into_bytes(),
        }])
    }
}

/// Whether `text` is a report.json bogieval wrote (any schema version).
pub fn is_bogieval_report_json(text: &str) -> bool {
    match serde_json::from_str::<serde_json::Value>(text) {
        Ok(v) => {
            v.get("generator").and_then(|g| g.as_str()) == Some(GENERATOR)
                && v.get("schema_version").and_then(|n| n.as_u64()).is_some()
        }
        Err(_) => false,
    }
}
