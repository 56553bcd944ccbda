//! bogieval: check a bogie vibration model against a measurement campaign.
//!
//! The pipeline (see `DESIGN.md` section 1 in the project's shared notes):
//! recordings are read by [`ingest`], cut into 20 s constant-speed sequences by [`segment`],
//! band-passed to the track wavelengths 3-120 m and reduced to RMS by [`signal`], simulated by
//! [`model`] (the paper's 6-DOF bogie-track model on ORE B176 / UIC 518 track irregularities),
//! compared by [`compare`] and written out by [`report`]. [`fixture`] makes synthetic
//! recordings with known truth from the model.
//!
//! Units: SI throughout (m, s, kg, N, m/s^2) except speeds in km/h where the name says `_kmh`
//! and track irregularity in mm where the name says `_mm`.

pub mod calibrate;
pub mod campaign;
pub mod channel;
pub mod compare;
pub mod config;
pub mod deterministic;
pub mod fixture;
pub mod ingest;
pub mod model;
pub mod oc;
pub mod pipeline;
pub mod plan;
pub mod plot;
pub mod predictive;
pub mod progress;
pub mod recording;
pub mod report;
pub mod segment;
pub mod signal;
pub mod units;

pub use channel::{CHANNELS, Channel, PerChannel};
pub use config::Config;
pub use recording::Recording;
