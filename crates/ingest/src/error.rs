//! The one error type of the readers and writers.
//!
//! Every message names the file; where it applies also the channel or topic, the time (s from
//! the recording's first acceleration sample, or the logger's clock where no first sample is
//! known yet) or the line and column, what was found and what was expected.

use thiserror::Error;

/// Why a recording or GPS file could not be read or written.
#[derive(Debug, Error)]
pub enum IngestError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },

    /// The file is not in a format bogieval reads, or its structure is broken.
    #[error("{file}: {message}")]
    Format { file: String, message: String },

    /// None of the four acceleration topics is in the MCAP file.
    #[error(
        "no acceleration channels found in {file}: topics present are {present}; expected {expected}"
    )]
    NoChannels {
        file: String,
        present: String,
        expected: String,
    },

    /// One of the four channels is missing (or holds no samples).
    #[error("{file}: channel `{channel}` ({source_name}) {problem}")]
    MissingChannel {
        file: String,
        channel: String,
        /// Topic or column looked for.
        source_name: String,
        /// What is wrong, and what the file holds instead.
        problem: String,
    },

    /// A topic of ours uses a schema or message encoding the reader does not understand.
    #[error("{file}: topic `{topic}`: {found}, expected `{expected}`")]
    Schema {
        file: String,
        topic: String,
        found: String,
        expected: String,
    },

    /// A message's payload is not what the layout says.
    #[error("{file}: topic `{topic}`, message at t = {t_s:.6} s: {found}, expected {expected}")]
    Message {
        file: String,
        topic: String,
        t_s: f64,
        found: String,
        expected: String,
    },

    /// A channel's sample rate differs from the rest of the recording.
    #[error(
        "{file}: channel `{channel}`: sample rate {found_hz} Hz at t = {t_s:.6} s, expected {expected_hz} Hz ({basis})"
    )]
    RateMismatch {
        file: String,
        channel: String,
        t_s: f64,
        found_hz: f64,
        expected_hz: f64,
        basis: String,
    },

    /// A sample rate that cannot be right.
    #[error(
        "{file}: channel `{channel}`: sample rate {found_hz} Hz at t = {t_s:.6} s, expected a positive rate up to {max_hz} Hz"
    )]
    BadRate {
        file: String,
        channel: String,
        t_s: f64,
        found_hz: f64,
        max_hz: f64,
    },

    /// Time went backwards or repeated within a channel.
    #[error(
        "{file}: channel `{channel}`: time {t_s:.6} s is not after the previous {prev_t_s:.6} s (non-monotonic time)"
    )]
    NonMonotonic {
        file: String,
        channel: String,
        t_s: f64,
        prev_t_s: f64,
    },

    /// A gap so long the two sides cannot be one recording.
    #[error(
        "{file}: channel `{channel}`: gap of {gap_s:.3} s at t = {t_s:.6} s, longer than the {limit_s:.0} s one recording may hold; split the file"
    )]
    GapTooLong {
        file: String,
        channel: String,
        t_s: f64,
        gap_s: f64,
        limit_s: f64,
    },

    /// A sample whose time is not on the channel's uniform grid.
    #[error(
        "{file}: channel `{channel}`: sample at t = {t_s:.6} s lies {offset:.3} samples off the {rate_hz} Hz grid; expected a uniform time base"
    )]
    OffGrid {
        file: String,
        channel: String,
        t_s: f64,
        offset: f64,
        rate_hz: f64,
    },

    /// Too few samples to tell the sample rate.
    #[error(
        "{file}: channel `{channel}`: {found} sample(s), expected at least 2 to tell the sample rate"
    )]
    TooFewSamples {
        file: String,
        channel: String,
        found: usize,
    },

    /// The MCAP file is damaged or cut short and strict reading was asked for.
    #[error(
        "{file}: damaged or cut short at byte {byte_offset} ({message}); last good data at t = {last_good_t_s:.6} s (strict reading refuses damaged files)"
    )]
    Damaged {
        file: String,
        byte_offset: u64,
        last_good_t_s: f64,
        message: String,
    },

    /// A problem in a text file (CSV or a GPS CSV) at a line (1-based) and column.
    #[error("{file}: line {line}{}: {found}, expected {expected}", column.as_ref().map(|c| format!(", column {c}")).unwrap_or_default())]
    Text {
        file: String,
        line: usize,
        /// 1-based index and header name, e.g. "3 (`axle2`)".
        column: Option<String>,
        found: String,
        expected: String,
    },

    /// Writing failed.
    #[error("writing {file}: {message}")]
    Write { file: String, message: String },
}

impl IngestError {
    pub(crate) fn io(file: &str, e: impl std::fmt::Display) -> Self {
        IngestError::Io {
            file: file.to_string(),
            message: e.to_string(),
        }
    }

    pub(crate) fn format(file: &str, message: impl Into<String>) -> Self {
        IngestError::Format {
            file: file.to_string(),
            message: message.into(),
        }
    }
}
