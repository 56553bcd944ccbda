//! CSV recordings (DESIGN section 2).
//!
//! A header row names the columns (`channels.time_column`, the four channel columns and
//! optionally `channels.speed_column`, matched without regard to case, surrounding spaces or
//! quotes); lines starting with `#` and blank lines are skipped anywhere. The delimiter is
//! detected from the header: tab if it has one, else `;` if it has one, else `,`. With `;` a
//! decimal comma is accepted (`0,125`); with `,` it cannot be told from the delimiter, so a row
//! with more cells than the header is refused as ambiguous. A UTF-8 BOM and CRLF line ends are
//! accepted.
//!
//! Time: the time column is in s; the sample rate comes from its spacing (see
//! `ingest::grid`), a jump is a gap (NaN-filled and flagged), a time at or before the previous
//! row's is an error naming the line. Times in the recording are s from the first row's.
//! The speed column (km/h) is sparse: an empty cell means no GPS update on that row.

pub mod columns;
pub(crate) mod read;
mod write;

pub use read::read;
pub use write::{CsvWriteOptions, write};
