//! The physics core: the paper's bogie-track model (eqs. 7-12) driven by synthesised track
//! irregularities (eqs. 1-6), with three solvers kept in agreement.
//!
//! Owns: physics, track synthesis and the seeds every random draw derives from ([`seeds`]). Must
//! not import files, measurements or verdicts: it sits on `bogieval-core` and `bogieval-signal`
//! (the band-pass through which its responses are measured) only.
//!
//! - [`track`]: ORE B176 / UIC 518 track synthesis (`TrackSpec`, `Track`), FFT evaluation
//!   ([`grid`]).
//! - [`system`]: M, C, K, G and the state-space form (`BogieSystem`), stability check.
//! - [`freq`]: steady-state response per component (the fast path for RMS).
//! - [`exact`]: exact discretisation (the fast path for time series); [`rk4`]: the paper's
//!   Runge-Kutta, the reference.
//! - [`simulate`](mod@simulate): realisations in parallel, statistics, and the expected response PSD.
//!
//! Units: SI (m, s, kg, N, rad), speeds in km/h where the name says `_kmh`, irregularity in mm
//! where the name says `_mm`. Accelerations are vertical, positive upwards, m/s^2, in the
//! channel order axle1, axle2, frame1, frame2. Time `t = 0` is when axle 1 passes `x = 0`.

pub mod drive;
mod error;
pub mod exact;
pub mod freq;
pub mod grid;
pub mod memo;
pub mod rk4;
pub mod seeds;
pub mod simulate;
pub mod system;
pub mod track;

pub use error::ModelError;
pub use exact::simulate_series;
pub use freq::FreqResponse;
pub use memo::{TrackMemo, TrackSummary};
pub use simulate::{
    RunSeries, SimRequest, SimStats, response_psd, response_psd_with_k2, simulate, simulate_run,
};
pub use system::BogieSystem;
pub use track::{Component, Track, TrackSpec};
