//! The in-memory form of one recording, whatever file format it came from.
//!
//! Time base: every time in a [`Recording`] is in seconds from its first acceleration sample
//! (sample 0 is at t = 0). The absolute time of sample 0 on the logger's clock is kept in
//! `t0_abs_ns` for reports. Samples lie on a uniform grid `t_i = i / sample_rate_hz`; stretches
//! where the logger did not deliver data (block gaps) are filled with NaN and listed in
//! `flags`, so the grid stays uniform and nothing is silently bridged.

use crate::channel::{Channel, ChannelSet, PerChannel};
use serde::Serialize;

/// Highest sample rate accepted, Hz: far above any accelerometer logger, low enough that a gap
/// of `bogieval_ingest::MAX_GAP_S` (the longest gap bridged) still fits in memory.
pub const MAX_RATE_HZ: f64 = 100_000.0;

/// One GPS speed sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedSample {
    /// Time, s from the recording's first acceleration sample (may be negative when the GPS
    /// started first).
    pub t_s: f64,
    /// Ground speed, km/h.
    pub speed_kmh: f64,
}

/// A stretch of the recording that no sequence may use, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flag {
    /// Start of the stretch, s from the recording's start.
    pub t_start_s: f64,
    /// End of the stretch, s from the recording's start.
    pub t_end_s: f64,
    /// The channel concerned, or `None` when all are.
    pub channel: Option<Channel>,
    /// What is wrong, in words a test engineer understands ("block gap of 2.000 s").
    pub reason: String,
}

/// Where reading stopped early because the file was damaged or cut short.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Damage {
    /// Byte offset in the file at which the damage was found.
    pub byte_offset: u64,
    /// Time of the last good data, s from the recording's start.
    pub last_good_t_s: f64,
    /// What the reader reported.
    pub message: String,
}

/// One recording: up to four vertical accelerations on a common uniform time grid, plus GPS
/// speed.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Recording {
    /// The file it came from, as the user named it.
    pub source: String,
    /// Sample rate shared by the four channels, Hz (read from the data, not assumed).
    pub sample_rate_hz: f64,
    /// Absolute time of sample 0 on the logger's clock, ns (MCAP `log_time`), or 0 when the
    /// format has only relative time.
    pub t0_abs_ns: u64,
    /// Accelerations in m/s^2, one vector per channel, all the same length. NaN marks samples
    /// the logger did not deliver. A channel not in [`Recording::recorded`] holds zeros (its
    /// vector keeps the common length, so every array of four keeps its shape); nothing may
    /// judge it.
    #[serde(skip)]
    pub accel: PerChannel<Vec<f32>>,
    /// The channels the recording carries (all four unless the channel map says otherwise,
    /// `[channels] not_recorded`); at least one.
    pub recorded: ChannelSet,
    /// GPS speed samples in time order.
    pub speed: Vec<SpeedSample>,
    /// Stretches no sequence may use.
    pub flags: Vec<Flag>,
    /// Things the user should know that did not stop the read.
    pub warnings: Vec<String>,
    /// Set when the file was damaged or cut short and reading stopped there.
    pub damage: Option<Damage>,
}

impl Recording {
    /// Number of samples per channel.
    pub fn len(&self) -> usize {
        let c = self.recorded.iter().next().unwrap_or(Channel::Axle1);
        self.accel.get(c).len()
    }

    /// The channels the recording does not carry, in [`crate::CHANNELS`] order.
    pub fn not_recorded(&self) -> Vec<Channel> {
        self.recorded.missing().collect()
    }

    /// True when the recording holds no acceleration samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Duration covered by the acceleration samples, s.
    pub fn duration_s(&self) -> f64 {
        if self.sample_rate_hz > 0.0 {
            self.len() as f64 / self.sample_rate_hz
        } else {
            0.0
        }
    }
}

/// Where a streaming reader delivers a recording while it reads it, so the data can be
/// measured and dropped as it comes instead of held whole. Calls come in this order:
/// `begin` once, then any mix of the others; a flag comes before the samples it covers.
pub trait RecordingSink: Send {
    /// The shared sample rate of the four channels, Hz, before the first sample.
    fn begin(&mut self, sample_rate_hz: f64);
    /// The channels the recording carries, before `begin`; not called for a recording of all
    /// four. The samples of the others are zeros and must not be judged.
    fn recorded(&mut self, _channels: ChannelSet) {}
    /// The next samples of the four channels, m/s^2, all equally long, sample 0 at t = 0.
    fn samples(&mut self, x: &PerChannel<&[f32]>);
    /// A stretch no sequence may use.
    fn flag(&mut self, f: &Flag);
    /// GPS samples, in time order, s from the first acceleration sample.
    fn speed(&mut self, s: &[SpeedSample]);
    /// Work on what was delivered so far; the reader calls this while it parses the next
    /// batch, so both run at once.
    fn work(&mut self);
}

/// What a streaming reader knows once the file is read.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamEnd {
    /// Samples per channel in the recording (the common length of the four).
    pub len: usize,
    /// The reader's warnings, as [`Recording::warnings`] would hold them.
    pub warnings: Vec<String>,
    /// Where reading stopped early, as [`Recording::damage`].
    pub damage: Option<Damage>,
}
