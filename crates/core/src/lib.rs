//! The vocabulary every stage of bogieval shares: the four channels ([`channel`]), units and
//! their factors to SI ([`units`]), the in-memory recording ([`recording`]), the configuration
//! with its defaults and validation ([`config`]) and the progress callback ([`progress`]).
//!
//! Owns: types and conventions, no algorithm. Must not import any other bogieval crate: every
//! other crate imports it.
//!
//! Units: SI throughout (m, s, kg, N, m/s^2) except speeds in km/h where the name says `_kmh`
//! and track irregularity in mm where the name says `_mm`.

pub mod channel;
pub mod config;
pub mod progress;
pub mod recording;
pub mod units;

pub use channel::{CHANNELS, Channel, ChannelSet, PerChannel};
pub use config::Config;
pub use recording::Recording;
