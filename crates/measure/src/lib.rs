//! The measured side of a campaign: recordings cut into 20 s constant-speed sequences
//! ([`segment`], DESIGN section 3), each band-passed and reduced to RMS and PSD per channel
//! ([`pipeline`]), the campaign's files read and measured in parallel ([`files`]) and their
//! sequences pooled into speed groups ([`pool()`]).
//!
//! Owns: segmentation, the measuring pipeline, reading a campaign's files. Must not import the
//! simulated side, the comparison, the routes or the reports: it sits below all of them, on
//! `bogieval-core`, `bogieval-signal`, `bogieval-model` (the track memo warmed while files are
//! read) and `bogieval-ingest`.

pub mod files;
pub mod pipeline;
pub mod pool;
pub mod segment;

pub use files::{
    CampaignError, CampaignOptions, FileFailure, FileMeasurement, expand_inputs, measure_file,
    read_files,
};
pub use pool::{Pool, PoolGroup, Pooled, pool};
