//! Reading recordings into [`Recording`] (MCAP, TDMS, MDF4, MAT, CSV) and writing them (MCAP, CSV), plus separate GPS files
//! (CSV `time_s, speed_kmh` or NMEA 0183).
//!
//! Owns: formats and the channel map. Must not import physics, signal processing or anything
//! above: it sits on `bogieval-core` alone, so it can be used on its own (see its README and
//! `examples/`).
//!
//! Formats are found by [`registry`] (content first, then extension). bogieval's own MCAP
//! layout has a reader of its own; every format of named signals (TDMS, MDF4, MATLAB MAT, ROS 2
//! and protobuf MCAP, CSV) implements [`source::SignalFile`] and goes through [`assemble`]: the
//! channel map, units, signs, resampling of mixed rates. [`inspect`] says what a file holds
//! and suggests the map.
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
//! aligned by subtracting the recording's start (so too with a CSV recording of timestamps),
//! and with a recording of relative time only (a CSV time column in s) the first fix is taken
//! as the recording's start, with a warning saying so.

pub mod assemble;
mod block_map;
pub mod clock;
pub mod csv;
mod error;
pub mod extra;
pub mod geometry;
pub mod gps;
pub mod grid;
pub mod inspect;
pub mod json;
pub mod mat;
pub mod mcap;
pub mod mdf4;
pub mod nmea;
pub mod registry;
pub mod source;
pub mod tdms;
pub(crate) mod text_decode;

pub use error::IngestError;
pub use grid::{MAX_GAP_S, MAX_RATE_HZ};
pub use mcap::NotStreamed;
pub use registry::{Format, detect_format};

use bogieval_core::config::{Config, Quantity};
use bogieval_core::recording::{Recording, RecordingSink, StreamEnd};
use registry::McapRoute;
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
    /// Refuse a damaged or cut-short file instead of reading it up to the damage.
    pub strict: bool,
    /// A separate GPS file (CSV `time_s, speed_kmh` or NMEA) whose speeds replace the
    /// recording's own.
    pub gps: Option<PathBuf>,
}

/// The format of the file at `path` in lower case for reports (`mcap`, `csv`, `tdms`),
/// `unknown` when it is none bogieval reads or cannot be opened.
pub fn format_of(path: &Path) -> String {
    open(path, "")
        .map(|o| o.format.name().to_ascii_lowercase())
        .unwrap_or_else(|_| "unknown".to_string())
}

/// An opened recording file: its format and its first bytes.
struct Opened {
    file: std::fs::File,
    len: u64,
    format: Format,
}

/// Open `path` and find its format (see [`registry`]).
fn open(path: &Path, source: &str) -> Result<Opened, IngestError> {
    let file = std::fs::File::open(path).map_err(|e| IngestError::io(source, e))?;
    let meta = file.metadata().map_err(|e| IngestError::io(source, e))?;
    if meta.is_dir() {
        return Err(IngestError::io(source, "is a directory"));
    }
    let mut head = [0u8; registry::HEAD_BYTES];
    let head_len = {
        use std::io::Read;
        let mut f = &file;
        let mut n = 0;
        while n < head.len() {
            match f.read(&mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(IngestError::io(source, e)),
            }
        }
        use std::io::Seek;
        (&file)
            .seek(std::io::SeekFrom::Start(0))
            .map_err(|e| IngestError::io(source, e))?;
        n
    };
    let format = detect_format(path, &head[..head_len]).ok_or_else(|| {
        IngestError::format(
            source,
            format!("unknown format: expected {}", registry::known_formats()),
        )
    })?;
    Ok(Opened {
        file,
        len: meta.len(),
        format,
    })
}

impl Opened {
    /// Map the file (binary formats); an empty file is refused.
    fn map(&self, source: &str) -> Result<memmap2::Mmap, IngestError> {
        if self.len == 0 {
            return Err(IngestError::format(
                source,
                format!("empty file, expected {} data", self.format.name()),
            ));
        }
        // Safety: the map is read-only and lives only for the read; a file truncated by another
        // process while mapped is the documented risk of memmap2.
        unsafe { memmap2::Mmap::map(&self.file) }.map_err(|e| IngestError::io(source, e))
    }
}

/// Stream a recording into `sink` without holding it: MCAP (both routes), formats of named
/// signals, CSV; not with a separate GPS file. `Err` means: read it with
/// [`read_recording`] instead (which also gives any error); the sink's state is then to be
/// thrown away.
pub fn stream_recording(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
    sink: &mut dyn RecordingSink,
) -> Result<StreamEnd, NotStreamed> {
    stream_recording_with(path, cfg, opts, sink, &|_| {})
}

/// [`stream_recording`], telling `read_to` now and then the byte offset of the file the read
/// has got past (for a progress bar): the readers say it as they give the file's pages back,
/// every few MB. Offsets may come from another thread and, across a file's parts, out of order.
pub fn stream_recording_with(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
    sink: &mut dyn RecordingSink,
    read_to: &(dyn Fn(u64) + Sync),
) -> Result<StreamEnd, NotStreamed> {
    if opts.gps.is_some() {
        return Err(NotStreamed("a separate GPS file"));
    }
    let source = path.display().to_string();
    let opened = open(path, &source).map_err(|_| NotStreamed("cannot open"))?;
    let map = opened.map(&source).map_err(|_| NotStreamed("cannot map"))?;
    let release = |upto: usize| {
        release_pages(&map, upto);
        read_to(upto as u64);
    };
    let release_all = || release_pages(&map, map.len());
    match opened.format {
        Format::Mcap => {
            if !map.starts_with(::mcap::MAGIC) {
                return Err(NotStreamed("not MCAP"));
            }
            match registry::mcap_route(&map, &cfg.channels) {
                McapRoute::Blocks => {
                    let bm = block_map::BlockMap::new(&cfg.channels);
                    if bm.scales() {
                        let mut scaled = block_map::Scaled {
                            inner: sink,
                            factor: bm.factor,
                            buf: Default::default(),
                        };
                        let s = &mut scaled;
                        mcap::stream(&map, &source, &bm.channels, opts.strict, s, &release)
                    } else {
                        mcap::stream(&map, &source, &bm.channels, opts.strict, sink, &release)
                    }
                }
                McapRoute::Signals(open) => {
                    let f = open(&map, &source, Some(&release))
                        .map_err(|_| NotStreamed("cannot open"))?;
                    assemble::stream(&*f, &source, cfg, opts.strict, sink, &release_all)
                }
            }
        }
        Format::Csv => {
            let f = csv::open_for_read(&map, &source, cfg)
                .map_err(|_| NotStreamed("cannot open"))?
                .releasing(&release);
            assemble::stream(&f, &source, cfg, opts.strict, sink, &|| {})
        }
        Format::Signals(fmt) => {
            let f = fmt
                .open_in(&map, &source, &cfg.channels, false, Some(&release))
                .map_err(|_| NotStreamed("cannot open"))?;
            assemble::stream(&*f, &source, cfg, opts.strict, sink, &release_all)
        }
    }
}

/// Give the pages of `map` before byte `upto` back to the operating system: a streaming read
/// is done with them, and a mapped file's pages otherwise stay resident as it is read.
pub(crate) fn release_pages(map: &memmap2::Mmap, upto: usize) {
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
    let opened = open(path, &source)?;
    let mut signals_read = false;
    let mut rec = match opened.format {
        Format::Mcap => {
            let map = opened.map(&source)?;
            match registry::mcap_route(&map, &cfg.channels) {
                McapRoute::Blocks => {
                    let bm = block_map::BlockMap::new(&cfg.channels);
                    let mut rec = mcap::read(&map, &source, &bm.channels, opts.strict)?;
                    bm.apply(&mut rec);
                    rec
                }
                McapRoute::Signals(open) => {
                    signals_read = true;
                    let release = |upto: usize| release_pages(&map, upto);
                    let f = open(&map, &source, Some(&release))?;
                    assemble::read(&*f, &source, cfg, opts.strict)?
                }
            }
        }
        Format::Csv => {
            signals_read = true;
            let map = opened.map(&source)?;
            let f = csv::open_for_read(&map, &source, cfg)?;
            assemble::read(&f, &source, cfg, opts.strict)?
        }
        Format::Signals(fmt) => {
            signals_read = true;
            let map = opened.map(&source)?;
            let release = |upto: usize| release_pages(&map, upto);
            let f = fmt.open_in(&map, &source, &cfg.channels, false, Some(&release))?;
            assemble::read(&*f, &source, cfg, opts.strict)?
        }
    };
    if let Some(gps_path) = &opts.gps {
        gps::merge_into(&mut rec, gps_path, cfg)?;
    }
    if rec.speed.is_empty() {
        if signals_read {
            rec.warnings.push(assemble::no_speed_warning(&source));
        } else {
            let what = format!(
                "no messages on `{}` (set [channels.speed] source, or `channels.speed_topic`, if the speed has another topic)",
                cfg.channels
                    .map(Quantity::Speed)
                    .map_or(cfg.channels.speed_topic.as_str(), |m| m.source.trim())
            );
            rec.warnings.push(format!(
                "{source}: no GPS speed: {what}; without speed no sequence can be found: give a separate GPS log (`--gps FILE`, CSV or NMEA)"
            ));
        }
    }
    Ok(rec)
}
