//! The physics core: the paper's bogie-track model (eqs. 7-12) driven by synthesised track
//! irregularities (eqs. 1-6), with three solvers kept in agreement.
//!
//! - [`track`]: ORE B176 / UIC 518 track synthesis (`TrackSpec`, `Track`).
//! - [`system`]: M, C, K, G and the state-space form (`BogieSystem`).
//!
//! Units: SI (m, s, kg, N, rad), speeds in km/h where the name says `_kmh`, irregularity in mm
//! where the name says `_mm`. Accelerations are vertical, positive upwards, m/s^2.

mod error;
pub mod exact;
pub mod freq;
pub mod grid;
pub mod system;
pub mod track;

pub use error::ModelError;
pub use freq::FreqResponse;
pub use system::BogieSystem;
pub use track::{Component, Track, TrackSpec};
