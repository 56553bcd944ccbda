//! The plain structs the comparison takes: filled from `pipeline::measure` (measured side) and
//! `model::simulate` (simulated side) by a few lines of glue, so `compare` depends on neither.

use bogieval_core::channel::{Channel, ChannelSet, PerChannel};
use bogieval_signal::Band;
use bogieval_simulate::SimulatedLevel;
use serde::{Deserialize, Serialize};

/// One measured 20 s sequence: where it came from and its band-passed RMS per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredSequence {
    /// The recording it was cut from, as the user named it.
    pub source: String,
    /// Its index in that recording's sequence list (the `sequences` listing's index).
    pub index: usize,
    /// Start and end, s from the recording's start.
    pub t_start_s: f64,
    pub t_end_s: f64,
    /// Time-weighted mean speed, km/h.
    pub speed_kmh: f64,
    /// Band-passed RMS acceleration per channel, m/s^2 (NaN for a channel its recording does
    /// not carry).
    pub rms_mps2: PerChannel<f64>,
}

/// The sequences of one speed group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredGroup {
    /// Name shown in reports and test names ("117 km/h").
    pub label: String,
    /// Mean speed of the sequences, km/h.
    pub speed_kmh: f64,
    /// Slowest and fastest sequence speed, km/h.
    pub speed_min_kmh: f64,
    pub speed_max_kmh: f64,
    /// The band the sequences were filtered to (at `speed_kmh`).
    pub band: Band,
    pub sequences: Vec<MeasuredSequence>,
    /// The channels this group judges: every one of its sequences carries them (all four
    /// for recordings of all four).
    #[serde(default)]
    pub channels: ChannelSet,
    /// The channels none of the speed group's recordings carry: named in the reports as not
    /// recorded, never judged.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
}

/// One group's measurement with the simulations of every configured level at its speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupCase {
    pub measured: MeasuredGroup,
    pub simulated: Vec<SimulatedLevel>,
}

/// The sampling distribution of the measured group means under the model: replicates of the
/// campaign's own layout (its sequences at their places along their routes) on model track,
/// made by [`crate::predictive`]. Replicate `b` of every group comes from the same simulated
/// campaign, so the groups' replicates are jointly distributed as the groups' means are (two
/// groups on one route share its sections).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Predictive {
    /// How the replicates were made and what they assume, in words (printed in reports).
    pub method: String,
    /// Number of replicates B (simulated campaigns).
    pub replicates: usize,
    /// Number of model track realisations the sections are drawn from.
    pub pool_tracks: usize,
    /// Seed of the replicates' draws and of the pool (see [`crate::predictive`]).
    pub seed: u64,
    /// Track section length the layout is cut into, m.
    pub section_length_m: f64,
    /// One entry per group, in the order of the cases given to [`super::compare_with`].
    pub groups: Vec<PredictedGroup>,
}

/// One group's replicates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PredictedGroup {
    /// Replicate b's group mean per channel divided by the model's expected steady-state RMS
    /// at the group's speed (so about 1; slightly below it, since the RMS of a finite window
    /// is a biased estimate of the long-run RMS). Not written to reports (B x 4 numbers).
    #[serde(skip)]
    pub relative_means: Vec<PerChannel<f64>>,
    /// Track the group's sequences cover, m (the sum of their lengths).
    pub distance_m: f64,
    /// Distinct track sections the group's sequences lie on.
    pub sections: usize,
    /// Mean length of one of the group's sequences, m (for "how much more" advice).
    pub sequence_length_m: f64,
    /// How the spread of the group mean would shrink with more sequences at the group's
    /// speed on further track; empty when not computed.
    pub growth: Vec<Growth>,
    /// The group's sequences cut into blocks (by recording, by 2000 m section) with the
    /// replicates' between-block spread, for the test of the model's track assumption and
    /// the widening ([`super::heterogeneity`]); empty when not computed.
    #[serde(default)]
    pub blocks: Vec<super::heterogeneity::BlockReplicates>,
}

/// The spread of a group mean with `extra_sequences` more sequences at the group's speed,
/// laid end to end on fresh model track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Growth {
    /// Sequences added to the group's own.
    pub extra_sequences: usize,
    /// Standard deviation of ln(relative mean) over the replicates, per channel.
    pub log_sd: PerChannel<f64>,
}
