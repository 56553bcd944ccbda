//! Reading and measuring the runs of a folder.

use bogieval_core::config::Config;
use bogieval_core::recording::SpeedSample;
use bogieval_ingest::{self as ingest, ReadOptions};
use bogieval_measure::pipeline::{self, Measurement};
use rayon::prelude::*;
use std::path::Path;
use thiserror::Error;

/// Runs that cannot be used. Unlike a campaign's recordings, where one bad file is reported
/// and the others go on, a run that cannot be read stops the comparison: the runs are the
/// model's answer, and one missing would change it.
#[derive(Debug, Error)]
pub enum RunsError {
    /// The folder cannot be listed or holds no file in a format bogieval reads.
    #[error("--simulated-runs `{path}`: {message}")]
    Folder { path: String, message: String },
    /// One run could not be read or measured.
    #[error("simulation run {message}")]
    Run { path: String, message: String },
}

/// Where a run's speed came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedSource {
    /// Its own speed signal.
    Signal,
    /// `[simulated] speed_kmh`, km/h, for a file without one.
    Config(f64),
}

/// One run, read and measured.
#[derive(Debug, Clone)]
pub struct RunMeasurement {
    /// The file, as named.
    pub path: String,
    /// Its format (`csv`, `mcap`, ...).
    pub format: String,
    /// Where its speed came from.
    pub speed: SpeedSource,
    /// Its sequences, measured like a recording's.
    pub measurement: Measurement,
}

/// The config runs are read with: `cfg` with `[simulated.channels]` in place of `[channels]`
/// (unchanged without a `[simulated]` table).
pub fn runs_config(cfg: &Config) -> Config {
    let mut c = cfg.clone();
    if let Some(s) = &cfg.simulated {
        c.channels = s.channels.clone();
    }
    c
}

/// Read and measure every run in `dir` (its files in a format bogieval reads, sorted by name),
/// in parallel. Errs on the first run that cannot be read, has no speed (neither a signal nor
/// `[simulated] speed_kmh`) or yields no sequence.
pub fn read_runs(dir: &Path, cfg: &Config) -> Result<Vec<RunMeasurement>, RunsError> {
    let name = dir.display().to_string();
    if !dir.is_dir() {
        return Err(RunsError::Folder {
            path: name,
            message: "not a folder (one file per run is read from a folder)".into(),
        });
    }
    let files =
        bogieval_measure::expand_inputs(&[dir.to_path_buf()]).map_err(|e| RunsError::Folder {
            path: name.clone(),
            message: match e {
                bogieval_measure::CampaignError::Input { message, .. } => message,
                other => other.to_string(),
            },
        })?;
    let rcfg = runs_config(cfg);
    let speed_kmh = cfg.simulated.as_ref().and_then(|s| s.speed_kmh);
    let out: Vec<Result<RunMeasurement, RunsError>> = files
        .par_iter()
        .map(|f| read_run(f, &rcfg, speed_kmh))
        .collect();
    out.into_iter().collect()
}

fn read_run(
    path: &Path,
    cfg: &Config,
    speed_kmh: Option<f64>,
) -> Result<RunMeasurement, RunsError> {
    let name = path.display().to_string();
    let fail = |message: String| RunsError::Run {
        path: name.clone(),
        message: if message.contains(&name) {
            message
        } else {
            format!("`{name}`: {message}")
        },
    };
    let mut rec = ingest::read_recording(path, cfg, &ReadOptions::default())
        .map_err(|e| fail(format!("{e} (read with [simulated.channels])")))?;
    let speed = if !rec.speed.is_empty() {
        SpeedSource::Signal
    } else if let Some(v) = speed_kmh {
        // A run at constant speed: one sample a second over the whole run, so the
        // segmentation sees an unbroken speed track.
        let n = rec.duration_s().ceil() as usize + 1;
        rec.speed = (0..n)
            .map(|i| SpeedSample {
                t_s: i as f64,
                speed_kmh: v,
            })
            .collect();
        // The reader's "no speed" warning no longer holds.
        rec.warnings
            .retain(|w| !(w.contains("speed") && w.contains("no sequence")));
        SpeedSource::Config(v)
    } else {
        return Err(fail(
            "no speed signal; give the run's speed as `[simulated] speed_kmh` (a run is \
             simulated at one constant speed), or map its speed signal in \
             [simulated.channels.speed]"
                .into(),
        ));
    };
    let measurement = pipeline::measure(&rec, cfg).map_err(|e| fail(e.to_string()))?;
    if measurement.sequences.is_empty() {
        let why = measurement
            .rejected
            .iter()
            .map(|r| r.reason.clone())
            .take(3)
            .collect::<Vec<_>>()
            .join("; ");
        return Err(fail(format!(
            "{:.1} s at {}: no {} s constant-speed sequence{}",
            measurement.duration_s,
            match speed {
                SpeedSource::Signal => "its speed signal".to_string(),
                SpeedSource::Config(v) => format!("{v} km/h ([simulated] speed_kmh)"),
            },
            cfg.segmentation.sequence_s,
            if why.is_empty() {
                String::new()
            } else {
                format!(" ({why})")
            }
        )));
    }
    Ok(RunMeasurement {
        path: name,
        format: ingest::format_of(path).to_string(),
        speed,
        measurement,
    })
}
