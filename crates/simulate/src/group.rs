//! A speed group simulated as the campaign compares it: every quality level at the group's mean
//! speed, through the recordings' own band-pass.

use bogieval_core::channel::PerChannel;
use bogieval_core::config::{Config, Quality};
use bogieval_core::config::{Method, Scaling};
use bogieval_measure::CampaignError;
use bogieval_model::{self as model, SimRequest, TrackMemo};
use bogieval_signal::{Band, BandPass};
use serde::{Deserialize, Serialize};

/// The simulation of one track quality level at one group's speed: the RMS per channel of each
/// realisation, measured through the same band-pass as the recordings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatedLevel {
    pub quality: Quality,
    /// Simulated speed, km/h (the group's mean speed).
    pub speed_kmh: f64,
    /// Seed of realisation 0; realisation r used `seed + r`.
    pub seed: u64,
    pub method: Method,
    pub scaling: Scaling,
    /// UIC 518 sigma (3-25 m) of this level in the speed class used, mm.
    pub sigma_uic_mm: f64,
    /// UIC 518 isolated-defect limit eta_adm of this level in the speed class used, mm.
    pub eta_adm_mm: f64,
    /// The speed class used ("120-160 km/h").
    pub class_label: String,
    /// RMS per channel of each realisation, m/s^2 (the number of realisations is its length).
    pub per_realization: Vec<PerChannel<f64>>,
}

/// One group's simulations: the band and its filter, the levels for the comparison, and each
/// level's mean K_eta^2 (for the model PSD without synthesising the tracks again).
pub struct SimulatedGroup {
    /// The wavelength band at the group's speed, Hz.
    pub band: Band,
    /// The recordings' band-pass for it, designed at their sample rate.
    pub filter: BandPass,
    /// One simulation per `comparison.qualities` level, in that order.
    pub levels: Vec<SimulatedLevel>,
    /// Each level's mean K_eta^2 over the realisations used (1/mm^2 scale of the PSD).
    pub k_eta_sq: Vec<(Quality, f64)>,
}

/// Simulate one level at a group's speed as the campaign compares it: the config's
/// realisations, seed and solver, measured through the recordings' band-pass (designed at
/// their sample rate), tracks from `memo`.
pub fn simulate_level(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<model::SimStats, CampaignError> {
    let (_, filter) = band_pass(cfg, speed_kmh, quality, sample_rate_hz)?;
    simulate_through(cfg, speed_kmh, quality, &filter, memo)
}

/// The wavelength band of `[filter]` at `speed_kmh` and the recordings' band-pass for it,
/// designed at their sample rate; a design failure is reported against the level it was for.
pub fn band_pass(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    sample_rate_hz: f64,
) -> Result<(Band, BandPass), CampaignError> {
    let band = Band::for_speed(
        speed_kmh,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    let filter = BandPass::with_design_rate(band, &cfg.filter, sample_rate_hz).map_err(|e| {
        CampaignError::Simulation {
            speed_kmh,
            quality,
            message: e.to_string(),
        }
    })?;
    Ok((band, filter))
}

/// [`simulate_level`] through a band-pass already designed.
pub fn simulate_through(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    filter: &BandPass,
    memo: &TrackMemo,
) -> Result<model::SimStats, CampaignError> {
    let mut req = SimRequest::from_config(cfg, speed_kmh, quality);
    req.filter = Some(filter);
    req.memo = Some(memo);
    model::simulate(cfg, &req).map_err(|e| CampaignError::Simulation {
        speed_kmh,
        quality,
        message: e.to_string(),
    })
}

/// Simulate one group speed at every level, through the recordings' band-pass.
pub fn simulate_group(
    cfg: &Config,
    speed_kmh: f64,
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<SimulatedGroup, CampaignError> {
    let (band, filter) = band_pass(
        cfg,
        speed_kmh,
        cfg.comparison.reference_quality,
        sample_rate_hz,
    )?;
    let mut levels = Vec::new();
    let mut k_eta_sq = Vec::new();
    for &quality in &cfg.comparison.qualities {
        let s = simulate_through(cfg, speed_kmh, quality, &filter, memo)?;
        k_eta_sq.push((quality, s.mean_k_eta_sq));
        levels.push(SimulatedLevel {
            quality,
            speed_kmh,
            seed: s.seed,
            method: s.method,
            scaling: s.scaling,
            sigma_uic_mm: s.sigma_uic_mm,
            eta_adm_mm: s.eta_adm_mm,
            class_label: s.class_label,
            per_realization: s.per_realization,
        });
    }
    Ok(SimulatedGroup {
        band,
        filter,
        levels,
        k_eta_sq,
    })
}

/// Simulate every group of `pool` at its mean speed (in parallel; the groups' speeds mostly
/// share UIC classes, so `memo` synthesises their tracks once), as the "simulating" stage of
/// `progress`. One result per group, in `pool.groups` order.
pub fn simulate_groups(
    cfg: &Config,
    pool: &bogieval_measure::Pool,
    memo: &TrackMemo,
    progress: &dyn bogieval_core::progress::Progress,
) -> Vec<Result<SimulatedGroup, CampaignError>> {
    use rayon::prelude::*;
    progress.stage("simulating", pool.groups.len() as u64);
    let sims = pool
        .groups
        .par_iter()
        .map(|g| {
            let r = simulate_group(cfg, g.speed_kmh, pool.sample_rate_hz, memo);
            progress.step();
            r
        })
        .collect();
    progress.finish();
    sims
}
