//! The fitted configuration: the complete config the fit started from with the fitted values
//! set, a header saying what was fitted, from what and when, and a comment on every fitted
//! key. It loads back with [`Config::load`] to exactly the config the fit evaluated (TOML keeps
//! every f64 bit for bit), so `validate --config FITTED.toml` reproduces the fit's simulation.

use super::CalibrateError;
use super::fit::{FitResult, Outcome, fmt_g};
use bogieval_core::config::Config;
use std::fmt::Write;
use std::path::Path;

/// Where a fit came from, for the header of the fitted file.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// bogieval's version.
    pub tool_version: String,
    /// When the fit was made, RFC 3339 UTC.
    pub timestamp_utc: String,
    /// The command line.
    pub command_line: Vec<String>,
    /// The recordings, as named.
    pub files: Vec<String>,
    /// Sequences and group labels compared.
    pub n_sequences: usize,
    pub groups: Vec<String>,
}

/// The fitted config file's text (see the module docs).
pub fn fitted_toml(start: &Config, fit: &FitResult, prov: &Provenance) -> String {
    let cfg = fit.config(start);
    let mut s = String::new();
    // `write!` to a String cannot fail.
    let _ = header(&mut s, start, fit, prov);
    for line in cfg.to_toml().lines() {
        s.push_str(line);
        if let Some(c) = key_comment(line, &s, fit) {
            s.push_str(&c);
        }
        s.push('\n');
    }
    s
}

fn header(s: &mut String, start: &Config, fit: &FitResult, prov: &Provenance) -> std::fmt::Result {
    writeln!(
        s,
        "# bogieval configuration FITTED by `bogieval calibrate` (bogieval {}) at {}.",
        prov.tool_version, prov.timestamp_utc
    )?;
    writeln!(s, "# Command: {}", prov.command_line.join(" "))?;
    writeln!(
        s,
        "# From {} sequence(s) in {} speed group(s) ({}) of: {}.",
        prov.n_sequences,
        prov.groups.len(),
        prov.groups.join(", "),
        prov.files.join(", ")
    )?;
    writeln!(
        s,
        "# Compared: the mean band-passed RMS of every channel and the band PSD shapes, against \
         level {} ({} realisations from seed {}); chi^2 {:.1} at the start, {:.1} fitted \
         ({} residuals).",
        start.comparison.reference_quality,
        start.simulation.realizations,
        start.simulation.seed,
        fit.chi2_start,
        fit.chi2_fit,
        fit.residuals
    )?;
    writeln!(s, "# Fitted values with 95 % intervals:")?;
    for p in &fit.params {
        match &p.outcome {
            Outcome::Fitted { value, ci95, .. } => writeln!(
                s,
                "#   {} = {} {} [{}, {}] (start {})",
                p.key,
                fmt_g(*value),
                p.unit,
                fmt_g(ci95[0]),
                fmt_g(ci95[1]),
                fmt_g(p.start)
            )?,
            Outcome::NotIdentifiable { .. } => writeln!(
                s,
                "#   {} not identifiable from these data: kept at {} {}",
                p.key,
                fmt_g(p.start),
                p.unit
            )?,
        }
    }
    for w in &fit.warnings {
        writeln!(s, "# Warning: {w}")?;
    }
    writeln!(
        s,
        "# Every other key is the configuration the fit started from. Use with --config.\n"
    )
}

/// The comment for a `key = value` line of a fitted key, given the text so far (for the
/// table it is in).
fn key_comment(line: &str, so_far: &str, fit: &FitResult) -> Option<String> {
    let (key, _) = line.split_once(" = ")?;
    let table = so_far
        .lines()
        .rev()
        .find(|l| l.starts_with('['))?
        .trim_matches(|c| c == '[' || c == ']');
    let p = fit
        .params
        .iter()
        .find(|p| p.param.table() == table && p.param.field() == key.trim())?;
    Some(match &p.outcome {
        Outcome::Fitted { ci95, .. } => format!(
            "  # fitted; 95 % interval [{}, {}]; was {}",
            fmt_g(ci95[0]),
            fmt_g(ci95[1]),
            fmt_g(p.start)
        ),
        Outcome::NotIdentifiable { .. } => "  # not identifiable from the data: not fitted".into(),
    })
}

/// Write the fitted file atomically; an existing file is replaced only with `force`.
pub fn write(path: &Path, text: &str, force: bool) -> Result<(), CalibrateError> {
    use bogieval_fixture::FixtureError;
    bogieval_fixture::output::write_atomic(path, text.as_bytes(), force).map_err(|e| {
        CalibrateError::Write {
            path: path.display().to_string(),
            message: match e {
                FixtureError::Exists { .. } => {
                    "exists: refusing to overwrite it (pass --force to replace it)".into()
                }
                FixtureError::Io { message, .. } => message,
                other => other.to_string(),
            },
        }
    })
}
