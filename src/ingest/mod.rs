//! Reading recordings into [`Recording`] and writing them (MCAP, CSV), plus separate GPS files
//! (CSV `time_s, speed_kmh` or NMEA 0183).
//!
//! Conventions (see `recording` for the time base): accelerations are converted to m/s^2
//! (`channels.accel_unit = "g"` multiplies by 9.80665) and stored as f32; speeds are km/h
//! (`speed_mps` and NMEA knots are converted). Every time in a [`Recording`] is s from its first
//! acceleration sample, on a uniform grid; block gaps are NaN-filled and listed in `flags`;
//! gaps longer than [`grid::MAX_GAP_S`] are errors. Nothing is dropped silently: a discarded
//! overlap, a trimmed channel end or skipped GPS sentences come with a warning.
//!
//! A separate GPS file's times, plus `channels.gps_time_offset_s`, are put on the recording's
//! time base: a GPS CSV's `time_s` is taken as s from the recording's first sample; NMEA times
//! are UTC, so with an MCAP recording (absolute `log_time`, ns since the Unix epoch) they are
//! aligned by subtracting the recording's start, and with a CSV recording (relative time only)
//! the first fix is taken as the recording's start, with a warning saying so.

pub mod csv;
mod error;
pub mod geometry;
pub mod gps;
pub(crate) mod grid;
pub mod json;
pub mod mcap;
pub mod nmea;
pub mod source;

pub use error::IngestError;
pub use grid::MAX_GAP_S;

use crate::config::Config;
use crate::recording::{Recording, RecordingSink, StreamEnd};
use std::path::{Path, PathBuf};

/// The first `max` bytes of `s`, cut at a character boundary (for quoting bad input).
pub(crate) fn prefix(s: &str, max: usize) -> &str {
    let mut end = max.min(s.len());
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

/// Options for [`read_recording`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadOptions {
    /// Refuse a damaged or cut-short MCAP file instead of reading it up to the damage.
    pub strict: bool,
    /// A separate GPS file (CSV `time_s, speed_kmh` or NMEA) whose speeds replace the
    /// recording's own.
    pub gps: Option<PathBuf>,
}

/// The formats [`read_recording`] tells apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Mcap,
    Csv,
}

/// Pick the format by content (the MCAP magic) and then by extension.
pub fn detect_format(path: &Path, head: &[u8]) -> Option<Format> {
    if head.starts_with(::mcap::MAGIC) {
        return Some(Format::Mcap);
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("mcap") => Some(Format::Mcap),
        Some("csv" | "txt" | "tsv") => Some(Format::Csv),
        _ => None,
    }
}

/// Stream a recording into `sink` without holding it (see [`mcap::stream`]): MCAP files
/// without a separate GPS file. `Err` means: read it with [`read_recording`] instead (which
/// also gives any error); the sink's state is then to be thrown away.
pub fn stream_recording(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
    sink: &mut dyn RecordingSink,
) -> Result<StreamEnd, mcap::NotStreamed> {
    if opts.gps.is_some() {
        return Err(mcap::NotStreamed("a separate GPS file"));
    }
    let source = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|_| mcap::NotStreamed("cannot open"))?;
    let mut head = [0u8; 8];
    {
        use std::io::Read;
        (&file)
            .read_exact(&mut head)
            .map_err(|_| mcap::NotStreamed("shorter than the MCAP magic"))?;
    }
    if detect_format(path, &head) != Some(Format::Mcap) || !head.starts_with(::mcap::MAGIC) {
        return Err(mcap::NotStreamed("not MCAP"));
    }
    // Safety: as in `read_recording`.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|_| mcap::NotStreamed("cannot map"))?;
    let release = |upto: usize| release_pages(&map, upto);
    mcap::stream(&map, &source, &cfg.channels, opts.strict, sink, &release)
}

/// Give the pages of `map` before byte `upto` back to the operating system: a streaming read
/// is done with them, and a mapped file's pages otherwise stay resident as it is read.
fn release_pages(map: &memmap2::Mmap, upto: usize) {
    const PAGE: usize = 4096;
    let len = upto / PAGE * PAGE;
    #[cfg(unix)]
    if len > 0 {
        // Safety: the map is a read-only mapping of a file; MADV_DONTNEED on it only drops
        // clean pages, which are read from the file again if touched (nothing is lost).
        // Failure only means the pages stay resident.
        let _ = unsafe { map.unchecked_advise_range(memmap2::UncheckedAdvice::DontNeed, 0, len) };
    }
    #[cfg(not(unix))]
    let _ = (map, len);
}

/// Read a recording from a file, merging a separate GPS file when `opts.gps` names one.
pub fn read_recording(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
) -> Result<Recording, IngestError> {
    let source = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| IngestError::io(&source, e))?;
    let meta = file.metadata().map_err(|e| IngestError::io(&source, e))?;
    if meta.is_dir() {
        return Err(IngestError::io(&source, "is a directory"));
    }
    let mut head = [0u8; 8];
    let head_len = {
        use std::io::Read;
        let mut f = &file;
        let mut n = 0;
        while n < head.len() {
            match f.read(&mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(IngestError::io(&source, e)),
            }
        }
        n
    };
    let format = detect_format(path, &head[..head_len]).ok_or_else(|| {
        IngestError::format(
            &source,
            "unknown format: expected an MCAP file (magic bytes) or a .csv/.txt/.tsv file",
        )
    })?;
    let mut rec = match format {
        Format::Mcap => {
            if meta.len() == 0 {
                return Err(IngestError::format(
                    &source,
                    "empty file, expected MCAP data",
                ));
            }
            // Safety: the map is read-only and lives only for this call; a file truncated by
            // another process while mapped is the documented risk of memmap2.
            let map =
                unsafe { memmap2::Mmap::map(&file) }.map_err(|e| IngestError::io(&source, e))?;
            mcap::read(&map, &source, &cfg.channels, opts.strict)?
        }
        Format::Csv => {
            let f = std::fs::File::open(path).map_err(|e| IngestError::io(&source, e))?;
            csv::read(f, &source, &cfg.channels)?
        }
    };
    if let Some(gps_path) = &opts.gps {
        gps::merge_into(&mut rec, gps_path, cfg)?;
    }
    if rec.speed.is_empty() {
        let what = match format {
            Format::Mcap => format!(
                "no messages on `{}` (set `channels.speed_topic` if the speed has another topic)",
                cfg.channels.speed_topic
            ),
            Format::Csv => format!(
                "no `{}` column, or every cell of it empty (set `channels.speed_column` if it has another name)",
                cfg.channels.speed_column
            ),
        };
        rec.warnings.push(format!(
            "{source}: no GPS speed: {what}; without speed no sequence can be found: give a separate GPS log (`--gps FILE`, CSV or NMEA)"
        ));
    }
    Ok(rec)
}
