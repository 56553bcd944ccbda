//! Another model's simulation runs (`validate --simulated-runs DIR`): one file per run, each a
//! simulation at one constant speed on its own synthetic track, in any format bogieval reads.
//! The runs are read with `[simulated.channels]` in place of `[channels]` (the same readers
//! through `bogieval-ingest`), and measured exactly like recordings (`bogieval-measure`: 20 s
//! sequences, the band-pass at their speed, RMS per channel). Then, per speed group of the
//! measured campaign, each run's sequences within the group's speed window are averaged into
//! that run's value: the simulated side `bogieval-compare` judges the group against
//! (`external::compare_runs`, whose module docs give the statistics).
//!
//! Owns: reading and measuring runs, a run's speed, the speed windows. Sits beside
//! `bogieval-simulate` (another source of the simulated side), on core, ingest and measure;
//! the comparison does not import it: the campaign hands its numbers over.
//!
//! Conventions: RMS in m/s^2, speeds in km/h. A run's speed is its speed signal's; a file
//! without one takes `[simulated] speed_kmh`, held over the whole run. A group's window is
//! its mean speed +- `segmentation.group_width_kmh` / 2.

mod read;
mod window;

pub use read::{RunMeasurement, RunsError, SpeedSource, read_runs, runs_config};
pub use window::{GroupRuns, RunAtSpeed, at_groups, window_kmh};

/// The model's name in reports, for runs read from `dir` as the user named it.
pub fn model_name(dir: &str) -> String {
    format!("external: {dir}")
}
