//! The simulated side of the comparison: the built-in model run for each speed group of a
//! campaign at every quality level through the recordings' own band-pass ([`group`]), the
//! group's measured and simulated PSDs ([`spectra`]) and the RMS-against-speed curves
//! ([`curves`]).
//!
//! Owns: what the campaign asks of the model. Must not import the comparison, the routes or
//! the reports: they take what it returns. It sits on `bogieval-core`, `bogieval-signal`,
//! `bogieval-model` and `bogieval-measure` (the pooled groups it simulates).

pub mod curves;
pub mod group;
pub mod spectra;

pub use curves::{RmsCurve, rms_curves};
pub use group::{
    SimulatedGroup, SimulatedLevel, band_pass, simulate_group, simulate_groups, simulate_level,
    simulate_through,
};
pub use spectra::{GroupPsd, LevelSpectrum, Spectrum, group_psds, pool_psds};
