//! A campaign judged: each speed group's measured sequences beside its simulations, the
//! predictive check replayed over the campaign's own layout (every sequence at its place along
//! its recording's route), and the comparison with its verdict.

use crate::predictive::{self, GroupLayout, Odometer, PredictiveOptions, SequencePlace, TrackPool};
use crate::{Comparison, GroupCase, MeasuredGroup, MeasuredSequence, Predictive};
use bogieval_core::config::Config;
use bogieval_core::progress::Progress;
use bogieval_measure::{CampaignError, FileMeasurement, Pool};
use bogieval_signal::BandFilter;
use bogieval_simulate::SimulatedGroup;

/// Judge the pooled groups of `measured` against their simulations (`sims`, one per group in
/// `pool.groups` order), with the predictive check on `track_pool` as the "predictive check"
/// stage of `progress`.
pub fn judge(
    cfg: &Config,
    measured: &[FileMeasurement],
    pool: &Pool,
    sims: &[SimulatedGroup],
    track_pool: &TrackPool,
    progress: &dyn Progress,
) -> Result<Comparison, CampaignError> {
    let (cases, prediction) = prepare(cfg, measured, pool, sims, track_pool, progress)?;
    crate::compare_with(&cases, Some(&prediction), &cfg.comparison, &cfg.track)
        .map_err(|e| CampaignError::Compare(e.to_string()))
}

/// What [`judge()`] compares: each group's measured sequences beside its simulations, and the
/// predictive replicates of the campaign's layout (one entry per group). Another model's runs
/// are judged on the same ([`crate::external::compare_runs`]).
pub fn prepare(
    cfg: &Config,
    measured: &[FileMeasurement],
    pool: &Pool,
    sims: &[SimulatedGroup],
    track_pool: &TrackPool,
    progress: &dyn Progress,
) -> Result<(Vec<GroupCase>, Predictive), CampaignError> {
    let pooled = &pool.sequences;
    // Where every sequence lies along its recording's route, for the predictive check.
    let file_index: std::collections::HashMap<&str, usize> = measured
        .iter()
        .enumerate()
        .map(|(i, m)| (m.path.as_str(), i))
        .collect();
    let odometers: Vec<Option<Odometer>> = measured
        .iter()
        .map(|m| Odometer::new(&m.measurement.speed_track.samples))
        .collect();

    let mut cases = Vec::new();
    let mut layouts = Vec::new();
    for (g, sim) in pool.groups.iter().zip(sims) {
        layouts.push(GroupLayout {
            speed_kmh: g.speed_kmh,
            places: g
                .members
                .iter()
                .map(|&i| {
                    let p = &pooled[i];
                    let route = file_index[p.file];
                    let duration = p.seq.t_end_s - p.seq.t_start_s;
                    SequencePlace {
                        route,
                        x_start_m: odometers[route]
                            .as_ref()
                            .map_or(p.seq.t_start_s * p.seq.speed_kmh / 3.6, |o| {
                                o.at(p.seq.t_start_s)
                            }),
                        length_m: p.seq.speed_kmh / 3.6 * duration,
                    }
                })
                .collect(),
        });
        let sequences = g
            .members
            .iter()
            .map(|&i| {
                let p = &pooled[i];
                MeasuredSequence {
                    source: p.file.to_string(),
                    index: p.seq.index,
                    t_start_s: p.seq.t_start_s,
                    t_end_s: p.seq.t_end_s,
                    speed_kmh: p.seq.speed_kmh,
                    rms_mps2: p.seq.rms,
                }
            })
            .collect();
        let sp = &g.speeds_kmh;
        cases.push(GroupCase {
            measured: MeasuredGroup {
                label: g.label.clone(),
                speed_kmh: g.speed_kmh,
                speed_min_kmh: sp.iter().copied().fold(f64::INFINITY, f64::min),
                speed_max_kmh: sp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                band: sim.band,
                sequences,
            },
            simulated: sim.levels.clone(),
        });
    }
    progress.stage("predictive check", 1);
    let filter_refs: Vec<Option<&dyn BandFilter>> = sims
        .iter()
        .map(|s| Some(&s.filter as &dyn BandFilter))
        .collect();
    let prediction = predictive::predict(
        cfg,
        &layouts,
        &filter_refs,
        track_pool,
        &PredictiveOptions::from_config(cfg),
    )
    .map_err(|e| CampaignError::Predictive(e.to_string()))?;
    progress.step();
    progress.finish();
    Ok((cases, prediction))
}

/// The predictive check's track pool for a config ([`TrackPool`]: the reference level,
/// `comparison.pool_tracks` realisations, seeds derived from `simulation.seed`). It depends
/// on the config only, so callers running many campaigns with one config build it once.
pub fn predictive_pool(cfg: &Config) -> Result<TrackPool, CampaignError> {
    TrackPool::new(
        cfg,
        cfg.comparison.reference_quality,
        cfg.comparison.pool_tracks,
        cfg.simulation.seed,
    )
    .map_err(|e| CampaignError::Predictive(e.to_string()))
}
