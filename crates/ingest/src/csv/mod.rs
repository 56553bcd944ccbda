//! CSV recordings (DESIGN section 2), as data acquisition software exports them.
//!
//! One reader, [`columns::CsvColumns`]: a file's columns are named signals and go through
//! [`crate::assemble`] like every other format's, with or without a `[channels]`
//! table. What it accepts, in order down the file (`csv/layout.rs`): metadata lines (`Sample
//! rate;2048`, `Start;2025-06-15 10:00:00`, a test's name), the header row (found by the
//! column names the map looks for), a units row (`s;g;g;g;g;km/h`), data rows. Lines starting
//! with `#` and blank lines are skipped anywhere. The delimiter is detected from the header:
//! tab if it has one, else `;` if it has one, else `,` if it has one, else whitespace (runs of
//! spaces or tabs, as loggers write `x y z`) when it has a space between cells. With `;` or
//! tab a decimal comma is accepted (`0,125`); with `,` it cannot be told from the delimiter,
//! so a row with more cells than the header is refused as ambiguous. A UTF-8 BOM and CRLF
//! line ends are accepted. A file whose first line is data has no header: its columns are
//! named by position, `1`, `2`, ... from 1. Cells may be double-quoted (`"C1 right [g]"`);
//! a column of coordinates with a degree sign (`61.4978° N`) is kept as metadata, not read; a
//! column of `km+m` chainages (`130+0663.25` = 130,663.25 m) is read as metres.
//!
//! Time (`csv/time.rs`): a time column in s (or the unit its units row gives), or timestamps
//! (`2025-06-15 10:00:00.000488`, ISO 8601), or none with a sample rate from
//! `channels.rate_hz` (`--rate`) or a metadata line. The sample rate comes from the times'
//! spacing; a jump is a gap (NaN-filled and flagged), a time at or before the previous row's
//! is an error naming the line. Times in the recording are s from the first row's. The speed
//! column (km/h unless its unit says otherwise) is sparse: an empty cell means no GPS update
//! on that row.

pub mod columns;
mod distance;
pub(crate) mod layout;
pub(crate) mod read;
pub(crate) mod time;
mod write;

pub use write::{CsvWriteOptions, write};

use crate::IngestError;
use bogieval_core::config::Config;
use bogieval_core::recording::Recording;
use columns::CsvColumns;

/// Open CSV text for a read under `cfg`: [`CsvColumns::open`], then [`CsvColumns::check`].
pub fn open_for_read<'a>(
    bytes: &'a [u8],
    source: &str,
    cfg: &Config,
) -> Result<CsvColumns<'a>, IngestError> {
    let mut f = CsvColumns::open(bytes, source, &cfg.channels)?;
    f.check(&cfg.channels)?;
    f.note_metadata = true;
    f.min_wavelength_m = Some(cfg.filter.wavelength_min_m);
    Ok(f)
}

/// Read a whole CSV recording from its text (`source` names it in messages) under `cfg`'s
/// channel map: the reader of [`crate::read_recording`], for text in memory.
pub fn read(bytes: &[u8], source: &str, cfg: &Config) -> Result<Recording, IngestError> {
    let f = open_for_read(bytes, source, cfg)?;
    crate::assemble::read(&f, source, cfg, false)
}
