//! The campaign's files, read and measured: the inputs expanded to recording files, each file
//! read and measured on its own (in parallel; one unreadable file is reported and the others go
//! on), and the errors of a campaign that cannot be run at all.

use crate::pipeline::{self, Measurement};
use bogieval_core::config::Config;
use bogieval_core::config::Quality;
use bogieval_core::progress::{FileBytes, Progress};
use bogieval_core::recording::Damage;
use bogieval_ingest::{self as ingest, ReadOptions};
use bogieval_model::TrackMemo;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A campaign that cannot be run at all (no report is written).
#[derive(Debug, Error)]
pub enum CampaignError {
    /// An input path does not exist or cannot be listed.
    #[error("input `{path}`: {message}")]
    Input { path: String, message: String },
    /// No input file could be read.
    #[error("no recording could be read:\n{}", .failures.iter().map(|f| format!("  {f}")).collect::<Vec<_>>().join("\n"))]
    NothingRead { failures: Vec<FileFailure> },
    /// The simulation could not be run with this config.
    #[error("simulation at {speed_kmh:.1} km/h, {quality}: {message}")]
    Simulation {
        speed_kmh: f64,
        quality: Quality,
        message: String,
    },
    /// The comparison refused its input.
    #[error("comparison: {0}")]
    Compare(String),
    /// The predictive check could not be run with this config.
    #[error("predictive check: {0}")]
    Predictive(String),
}

/// A file that could not be read or measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FileFailure {
    /// The file, as named.
    pub path: String,
    /// What went wrong (the ingest error's message).
    pub error: String,
}

/// The error with its file named once: an ingest error already starts with the file, a
/// measuring error does not.
impl std::fmt::Display for FileFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.error.contains(&self.path) {
            f.write_str(&self.error)
        } else {
            write!(f, "{}: {}", self.path, self.error)
        }
    }
}

/// What a campaign is run on.
#[derive(Debug, Clone, Default)]
pub struct CampaignOptions {
    /// Recording files, or folders holding them (their `.mcap` and `.csv` files, sorted).
    pub inputs: Vec<PathBuf>,
    /// How files are read (strictness, a separate GPS file).
    pub read: ReadOptions,
    /// The command line, for the report.
    pub command_line: Vec<String>,
    /// The report's time stamp (UTC, RFC 3339); the caller decides so reports can be made
    /// reproducible.
    pub timestamp_utc: String,
}

/// The recording files named by `inputs`: files as given, folders expanded to their files
/// whose extension is a format bogieval reads (`.mcap`, `.csv`, and those of
/// [`ingest::registry::SIGNAL_FORMATS`]; not recursing; sorted by name so runs are
/// reproducible).
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, CampaignError> {
    let mut out = Vec::new();
    for p in inputs {
        let err = |message: String| CampaignError::Input {
            path: p.display().to_string(),
            message,
        };
        let meta = std::fs::metadata(p).map_err(|e| err(e.to_string()))?;
        if !meta.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| err(e.to_string()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| f.is_file() && is_recording_name(f))
            .collect();
        if found.is_empty() {
            return Err(err(format!(
                "folder holds no recording (files named like one: {})",
                ingest::registry::known_formats()
            )));
        }
        found.sort();
        out.extend(found);
    }
    if out.is_empty() {
        return Err(CampaignError::Input {
            path: String::new(),
            message: "no recording named".into(),
        });
    }
    Ok(out)
}

fn is_recording_name(p: &Path) -> bool {
    ingest::registry::is_recording_name(p)
}

/// One file, read and measured.
#[derive(Debug, Clone)]
pub struct FileMeasurement {
    /// The file, as named.
    pub path: String,
    /// `mcap` or `csv`.
    pub format: String,
    /// Where reading stopped early, if it did.
    pub damage: Option<Damage>,
    /// Its sequences and rejected windows.
    pub measurement: Measurement,
}

/// Read and measure one file: streamed when it can be ([`pipeline::measure_path`], memory
/// independent of its length), otherwise read whole and dropped as soon as it is measured.
pub fn measure_file(
    path: &Path,
    cfg: &Config,
    read: &ReadOptions,
) -> Result<FileMeasurement, FileFailure> {
    measure_file_with(path, cfg, read, &|_| {})
}

/// [`measure_file`], telling `read_to` the byte offsets of the file a streamed read gets past
/// (for progress; see [`ingest::stream_recording_with`]).
pub fn measure_file_with(
    path: &Path,
    cfg: &Config,
    read: &ReadOptions,
    read_to: &(dyn Fn(u64) + Sync),
) -> Result<FileMeasurement, FileFailure> {
    let name = path.display().to_string();
    let fail = |error: String| FileFailure {
        path: name.clone(),
        error,
    };
    let format = ingest::format_of(path);
    if let Some((measurement, damage, _)) = pipeline::measure_path_with(path, cfg, read, read_to) {
        return Ok(FileMeasurement {
            path: name,
            format: format.to_string(),
            damage,
            measurement,
        });
    }
    let rec = ingest::read_recording(path, cfg, read).map_err(|e| fail(e.to_string()))?;
    let measurement = pipeline::measure(&rec, cfg).map_err(|e| fail(e.to_string()))?;
    Ok(FileMeasurement {
        path: name,
        format: format.to_string(),
        damage: rec.damage.clone(),
        measurement,
    })
}

/// Read and measure every input file, in parallel (one unreadable file is reported and the
/// others go on), while the model's tracks are synthesised into `memo` (when they do not
/// depend on the speeds found) on whatever the reading leaves idle. Errs when no file could be
/// read. `calibrate` and `sensitivity` measure a campaign with this once and re-run only the
/// model.
pub fn read_files(
    cfg: &Config,
    opts: &CampaignOptions,
    progress: &dyn Progress,
    memo: &TrackMemo,
) -> Result<(Vec<FileMeasurement>, Vec<FileFailure>), CampaignError> {
    let files = expand_inputs(&opts.inputs)?;
    // Counted in bytes, so that one long recording moves as it is read.
    let lens: Vec<u64> = files
        .iter()
        .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
        .collect();
    progress.stage_bytes("reading recordings", lens.iter().sum());
    let (results, ()) = rayon::join(
        || -> Vec<Result<FileMeasurement, FileFailure>> {
            files
                .par_iter()
                .zip(&lens)
                .map(|(f, &len)| {
                    let bytes = FileBytes::new(progress, len);
                    let r = measure_file_with(f, cfg, &opts.read, &|at| bytes.reached(at));
                    bytes.finish();
                    r
                })
                .collect()
        },
        || memo.prewarm(cfg),
    );
    progress.finish();
    let mut measured = Vec::new();
    let mut failures = Vec::new();
    for r in results {
        match r {
            Ok(m) => measured.push(m),
            Err(f) => failures.push(f),
        }
    }
    if measured.is_empty() {
        return Err(CampaignError::NothingRead { failures });
    }
    Ok((measured, failures))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folder_without_recordings_is_refused() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("notes.txt"), "x").unwrap();
        let e = expand_inputs(&[d.path().to_path_buf()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds no recording"), "{e}");
        let e = expand_inputs(&[d.path().join("missing.mcap")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.mcap"), "{e}");
    }
}
