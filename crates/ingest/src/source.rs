//! The ingest boundary for file formats that hold named signals (TDMS, MDF4, and any later
//! format): a format module says what signals a file holds ([`SignalFile::signals`]) and
//! streams the data of the ones asked for ([`SignalFile::read`]) as [`Piece`]s, in raw file
//! units and on the file's own clock. Everything after that is the same for every format and
//! lives outside the format modules: the channel map picks the signals, units and signs are
//! applied, channels at different rates are resampled to one grid, the samples go onto the
//! uniform grid of a [`bogieval_core::Recording`] (or a [`bogieval_core::recording::RecordingSink`]).
//!
//! A format module knows its bytes, not bogieval's channels: it never sees the channel map,
//! never converts units, never resamples.
//!
//! Time: `t_ns` values are ns on the file's clock (absolute since the Unix epoch when the file
//! has an absolute start time, else from the file's own zero); a signal with no time
//! information at all starts at 0.

use crate::IngestError;

/// What a format reader knows about one signal in a file before reading its data.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SignalInfo {
    /// The name a channel map's `source` matches: TDMS `group/channel`, MDF4 channel name
    /// (`group/channel` where a name repeats across channel groups), MCAP topic, CSV column.
    pub name: String,
    /// MCAP only: the path of this signal's value inside the decoded message
    /// (`linear_acceleration.z`; an array field such as `values` is a block of samples), as a
    /// channel map's `field` names it; `None` in formats whose signals are plain channels.
    pub field: Option<String>,
    /// The file's own unit string, as written (`g`, `m/s^2`, `km/h`), if any.
    pub unit: Option<String>,
    /// Nominal sample rate, Hz, of a uniformly sampled signal; `None` for a time-stamped one
    /// (irregular GPS, a master channel that is not a uniform ramp).
    pub rate_hz: Option<f64>,
    /// Number of samples, when the file says so without reading the data.
    pub samples: Option<u64>,
    /// Time of the first sample on the file's clock, ns, when known without reading the data.
    pub start_ns: Option<i128>,
    /// The file gives this signal no start time of its own (a TDMS channel without
    /// `wf_start_time`): its samples are timed from 0, which says nothing about where they sit
    /// against the file's other signals. `bogieval inspect` shows it apart (no start, not in
    /// the file's start and duration) instead of placing it at the Unix epoch.
    pub start_unknown: bool,
    /// Other metadata worth showing in `bogieval inspect` (`key`, `value`), in file order.
    pub properties: Vec<(String, String)>,
}

/// A piece of one signal's data, in raw file units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece<'a> {
    /// Uniformly sampled values: the first at `t_ns`, then one every `1 / rate_hz` s.
    Block {
        t_ns: i128,
        rate_hz: f64,
        values: &'a [f64],
    },
    /// Time-stamped values, `t_ns[i]` the time of `values[i]` (equal lengths).
    Stamped { t_ns: &'a [i128], values: &'a [f64] },
}

/// Where [`SignalFile::read`] delivers the data.
pub trait PieceSink {
    /// The next piece of signal `signal` (an index into the `wanted` slice given to
    /// [`SignalFile::read`], not into [`SignalFile::signals`]). Pieces of one signal come in
    /// time order. An `Err` stops the read and is returned by it.
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError>;
}

/// How a read ended.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadEnd {
    /// Where the file was found damaged or cut short and reading stopped (or skipped), with
    /// the byte offset; `None` for a file read to its end.
    pub damage: Option<SourceDamage>,
    /// What the user should know that did not stop the read (a segment whose declared length
    /// runs past the end of the file, an unknown data type skipped, ...), worded for them,
    /// without the file's name (the caller puts it in front) and without the damage (the
    /// caller words [`ReadEnd::damage`] with the time it read up to).
    pub warnings: Vec<String>,
}

/// Damage found while reading.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceDamage {
    /// Byte offset in the file at which the damage was found.
    pub byte_offset: u64,
    /// What is wrong, in words ("segment 12 declares 65536 bytes of raw data, 1022 remain").
    pub message: String,
}

/// The three accessors of [`SignalFile`] that every format reader answers from its fields
/// `start_ns`, `properties` and `signals`, filled when it opened the file: written once here
/// and invoked inside each reader's `impl SignalFile`.
macro_rules! metadata_accessors {
    () => {
        fn start_ns(&self) -> Option<i128> {
            self.start_ns
        }

        fn properties(&self) -> Vec<(String, String)> {
            self.properties.clone()
        }

        fn signals(&self) -> &[$crate::source::SignalInfo] {
            &self.signals
        }
    };
}
pub(crate) use metadata_accessors;

/// A file of named signals, opened and its metadata read.
///
/// Readers take bytes (a memory map of the file, or a buffer in tests), never a path.
/// `read` streams: it holds no more than a bounded amount of data at a time, whatever the
/// file's length, and delivers the wanted signals so that they progress together in time where
/// the file's layout allows (TDMS segments, MDF4 records); where they cannot (signals in
/// separate MDF4 data groups), it reads the smaller groups first.
pub trait SignalFile {
    /// The format's name for reports and `inspect` (`TDMS`, `MDF 4.10`).
    fn format_name(&self) -> String;
    /// Absolute start time of the file, ns since the Unix epoch, if the file has one.
    fn start_ns(&self) -> Option<i128>;
    /// File-level metadata worth showing (`key`, `value`), in file order.
    fn properties(&self) -> Vec<(String, String)>;
    /// Every signal the file holds that carries numeric data, in file order.
    fn signals(&self) -> &[SignalInfo];
    /// Stream the data of the signals `wanted` (indices into [`SignalFile::signals`]) into
    /// `sink`, in one pass. A damaged or cut-short file gives the data before the damage and
    /// says where in [`ReadEnd::damage`]; an `Err` is for a file that cannot be read at all.
    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError>;
}
