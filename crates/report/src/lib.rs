//! Reports of a validation run: Markdown, self-contained HTML, JSON, the sequences CSV, JUnit
//! XML and SVG plots, all from one [`ValidationReport`]. This module formats; the numbers come
//! computed from [`bogieval_compare`] and the pipeline.
//!
//! Every format implements [`ReportFormat`]; [`write_reports`] renders them all into a
//! temporary sibling folder and swaps it in atomically (see [`mod@write`]).
//!
//! A campaign's [`ValidationReport`] is filled by [`assemble::validation_report`]: `run` from
//! [`RunInfo::from_config`] with the command line and a time stamp taken once by the caller;
//! `inputs`, `sequences` and `rejected` from the measured files; `comparison` from
//! [`bogieval_compare::judge()`]; `plots` from the speed tracks, the model's sweep over speed and
//! the PSDs of `bogieval-simulate` (each list may stay empty: its figure is then left out).
//!
//! Owns: the formats and the plots ([`plot`]). Must not compute a statistic or run the model:
//! it lays out what the stages below (compare, deterministic, calibrate) returned. Only the
//! binary sits above it.
//!
//! Units: RMS in m/s^2, speeds in km/h, frequencies in Hz, times in s, deviations in %, track
//! amplitudes in mm. Text reports put the unit in every column header or next to every number;
//! the JSON report puts it in the key (see [`json`]).

pub mod assemble;
pub mod calibration;
mod csv_out;
mod data;
mod deterministic;
pub mod deterministic_plots;
mod doc;
pub mod explain;
mod external;
pub mod html;
pub mod json;
mod junit;
pub mod listing;
mod markdown;
pub mod plot;
pub mod plots;
mod text;
pub mod tornado;
pub mod write;

pub use bogieval_simulate::{GroupPsd, LevelSpectrum, RmsCurve, Spectrum};
pub use csv_out::SequencesCsv;
pub use data::{
    DecidedBy, FinalOutcome, InputFile, PlotData, RejectedWindow, RunInfo, SequenceRow,
    SpeedProfile, ValidationReport,
};
pub use deterministic_plots::estimate_figure;
pub use html::HtmlReport;
pub use json::{JsonReport, SCHEMA_VERSION};
pub use junit::JunitReport;
pub use markdown::MarkdownReport;
pub use plots::{Figure, FigurePlace, PlotFiles};
pub use write::{WrittenReport, write_reports, write_reports_with};

use std::path::PathBuf;
use thiserror::Error;

/// A report that could not be made or written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A format failed to render.
    #[error("cannot render {format}: {message}")]
    Render { format: String, message: String },
    /// A file-system operation failed. The OS error is part of the message and not also the
    /// error's `source`, so an error chain prints it once.
    #[error("cannot {action} `{path}`: {os_error}")]
    Io {
        action: &'static str,
        path: PathBuf,
        os_error: std::io::Error,
    },
    /// The target exists and is not a report folder bogieval wrote.
    #[error(
        "`{path}` exists and is not a bogieval report folder (no report.json with \
         \"generator\": \"bogieval\" and a schema_version); refusing to replace it: \
         choose another output folder or remove it yourself"
    )]
    NotAReportFolder { path: PathBuf },
    /// The target of the JUnit copy is a directory.
    #[error("JUnit copy target `{path}` is a directory; give a file name")]
    JunitTargetIsDir { path: PathBuf },
}

impl ReportError {
    pub(crate) fn render(format: &str, message: impl std::fmt::Display) -> Self {
        ReportError::Render {
            format: format.to_string(),
            message: message.to_string(),
        }
    }
}

/// One rendered file, relative to the report folder (`report.md`, `plots/rms_117kmh.svg`).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// Path relative to the report folder, `/`-separated.
    pub path: String,
    pub bytes: Vec<u8>,
}

/// A report format: turns a [`ValidationReport`] into one or more files.
pub trait ReportFormat: Sync {
    /// Short name for errors ("Markdown report").
    fn name(&self) -> &str;
    /// Render the report. Pure: no clock, no file system.
    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError>;
}

/// The formats bogieval writes by default.
pub fn standard_formats() -> Vec<Box<dyn ReportFormat>> {
    vec![
        Box::new(MarkdownReport),
        Box::new(HtmlReport),
        Box::new(JsonReport),
        Box::new(SequencesCsv),
        Box::new(JunitReport),
        Box::new(PlotFiles),
    ]
}
