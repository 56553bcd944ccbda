//! bogieval: check a bogie vibration model against a measurement campaign.
//!
//! This package is the binary and a thin campaign over the workspace's library crates (see
//! `ARCHITECTURE.md`), lowest layer first: [`bogieval_core`] (channels, units, recording,
//! config), [`bogieval_signal`], [`bogieval_model`], [`bogieval_ingest`],
//! [`bogieval_measure`] (segmentation and the measuring pipeline), [`bogieval_simulate`] (the
//! simulated side), [`bogieval_compare`] (statistics, predictive check, verdict, plan), then
//! [`bogieval_fixture`], [`bogieval_deterministic`], [`bogieval_calibrate`] and
//! [`bogieval_report`] (with the plots). The modules below re-export them under the names the
//! stages have always had, so `bogieval::ingest::...` reads as before.
//!
//! Owns: the command line (`src/cli`) and [`campaign`] (read, measure, simulate, compare,
//! report, in that order) and [`oc`] (the verdict's operating characteristics, campaigns of
//! campaigns). Must hold no domain logic of its own: every number comes from a crate below.
//!
//! Units: SI throughout (m, s, kg, N, m/s^2) except speeds in km/h where the name says `_kmh`
//! and track irregularity in mm where the name says `_mm`.

pub mod campaign;
pub mod external_runs;
pub mod oc;

pub use bogieval_calibrate as calibrate;
pub use bogieval_compare as compare;
pub use bogieval_compare::{plan, predictive};
pub use bogieval_core::{channel, config, progress, recording, units};
pub use bogieval_deterministic as deterministic;
pub use bogieval_external as external;
pub use bogieval_fixture as fixture;
pub use bogieval_ingest as ingest;
pub use bogieval_measure::{pipeline, segment};
pub use bogieval_model as model;
pub use bogieval_report as report;
pub use bogieval_report::plot;
pub use bogieval_signal as signal;

pub use bogieval_core::{CHANNELS, Channel, Config, PerChannel, Recording};
