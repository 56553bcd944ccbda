//! Cutting a recording into constant-speed sequences (DESIGN section 3).
//!
//! Conventions: times in s from the recording's first sample (sample i is at t = i / fs);
//! speeds in km/h; a window is a half-open range of sample indices `i0..i0 + N` with
//! N = round(`sequence_s` * fs), covering `[i0 / fs, (i0 + N) / fs)`.
//!
//! Steps: the GPS samples become a speed track (see [`speed`]); the unusable stretches of the
//! accelerations are found (see [`quality`]); then each piece of the track is scanned from its
//! start for `sequence_s` windows, greedily and without overlap. A candidate window is tried
//! every [`SCAN_STEP_S`]; it is a sequence when max - min of the speed over it is at most
//! `speed_band_kmh`, its time-weighted mean speed is at least `min_speed_kmh`, and it touches no
//! unusable stretch. Everything not used is listed in [`Segmentation::rejected`] with its time
//! and a reason that says what to change: stretches without speed, runs of windows failing the
//! speed test (merged into one entry per run), windows that pass the speed test but hold bad
//! data, and the remainders too short for a sequence.
//!
//! The same steps run while a file is still being read ([`Segmenter`]); [`segment`] is the
//! one-push case.

pub mod chainage;
mod group;
pub mod piece;
pub mod quality;
mod scan;
pub mod speed;
pub mod stream;

pub use group::{group, label as group_label};
pub use speed::{SpeedPiece, SpeedTrack};
pub use stream::{Reordered, Segmenter};

use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::Config;
use bogieval_core::recording::Recording;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Candidate windows are tried this often along a piece of the speed track, s (a search
/// resolution, finer than any GPS, not a threshold).
pub const SCAN_STEP_S: f64 = 0.1;

/// One constant-speed sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    /// 1-based number, in time order (as reports number them).
    pub index: usize,
    /// Start of the window, s.
    pub t_start_s: f64,
    /// End of the window, s.
    pub t_end_s: f64,
    /// Time-weighted mean speed over the window, km/h.
    pub speed_kmh: f64,
    /// Max - min of the speed over the window, km/h.
    pub speed_spread_kmh: f64,
    /// Sample indices of the window.
    pub window: Range<usize>,
    /// Sample indices to filter: the window plus up to `filter.margin_s` on each side, within
    /// the recording and clean data, so filter start-up stays out of the window.
    pub context: Range<usize>,
}

/// Why a stretch was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectKind {
    /// No speed there (no GPS, or a GPS gap).
    NoSpeed,
    /// The speed was not constant enough, or too low.
    Speed,
    /// The speed was fine but the data was not (flag, NaN, clipping, flat line).
    Data,
    /// Too short for a sequence between other uses and the end of the speed track.
    TooShort,
}

/// A stretch of the recording not used for a sequence, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejected {
    /// Start, s.
    pub t_start_s: f64,
    /// End, s.
    pub t_end_s: f64,
    /// The kind of reason.
    pub kind: RejectKind,
    /// The reason in words, with the numbers, the limit and the config key to change.
    pub reason: String,
}

/// The result of [`segment`].
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Segmentation {
    /// The sequences, in time order.
    pub sequences: Vec<Sequence>,
    /// Everything not used, in time order.
    pub rejected: Vec<Rejected>,
    /// Things the user should know (dropped GPS samples, ...).
    pub warnings: Vec<String>,
    /// What became of the GPS samples.
    pub speed_track: SpeedTrack,
}

/// Cut `rec` into sequences under `cfg.segmentation` (margins from `cfg.filter.margin_s`).
///
/// Never fails: a recording that cannot be segmented (no sample rate, no GPS) gives no
/// sequences and says why in `rejected` and `warnings`.
pub fn segment(rec: &Recording, cfg: &Config) -> Segmentation {
    let fs = rec.sample_rate_hz;
    let mut out = Segmentation::default();
    let lens: Vec<usize> = CHANNELS.iter().map(|c| rec.accel.get(*c).len()).collect();
    let len = *lens.iter().min().unwrap_or(&0);
    if lens.iter().any(|l| *l != len) {
        out.warnings.push(format!(
            "channels have different lengths ({lens:?} samples); only the first {len} samples \
             are used"
        ));
    }
    if !(fs.is_finite() && fs > 0.0) {
        out.warnings.push(format!(
            "sample rate {fs} Hz is not a positive number: no sequence can be cut"
        ));
        return out;
    }
    let mut seg = Segmenter::new(fs, cfg);
    seg.set_recorded(rec.recorded);
    seg.push_samples(&PerChannel::from_fn(|c| &rec.accel.get(c)[..len]));
    for f in &rec.flags {
        seg.push_flag(f);
    }
    seg.push_speed(&rec.speed);
    seg.finish(len)
        .expect("nothing is decided before finish in one push");
    let done = seg.into_segmentation();
    out.warnings.extend(done.warnings);
    out.sequences = done.sequences;
    out.rejected = done.rejected;
    out.speed_track = done.speed_track;
    out
}
