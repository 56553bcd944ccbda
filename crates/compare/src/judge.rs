//! A campaign judged: each speed group's measured sequences beside its simulations, the
//! predictive check replayed over the campaign's own layout (every sequence at its place along
//! its recording's route), and the comparison with its verdict.

use crate::predictive::{self, GroupLayout, Odometer, PredictiveOptions, SequencePlace, TrackPool};
use crate::{Comparison, GroupCase, MeasuredGroup, MeasuredSequence, Predictive};
use bogieval_core::channel::{Channel, ChannelSet, PerChannel};
use bogieval_core::config::Config;
use bogieval_core::progress::Progress;
use bogieval_measure::{CampaignError, FileMeasurement, Pool, Pooled};
use bogieval_signal::{BandFilter, BandPass};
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
    let layouts = group_layouts(measured, pool);
    let pooled = &pool.sequences;
    let mut cases = Vec::new();
    let mut filter_refs: Vec<Option<&dyn BandFilter>> = Vec::new();
    for (g, sim) in pool.groups.iter().zip(sims) {
        for part in channel_parts(&g.members, pooled) {
            filter_refs.push(Some(&sim.filter as &dyn BandFilter));
            let sequences = measured_sequences(pool, &part.members);
            let sp: Vec<f64> = part
                .members
                .iter()
                .map(|&i| pooled[i].seq.speed_kmh)
                .collect();
            cases.push(GroupCase {
                measured: MeasuredGroup {
                    label: if part.split {
                        format!("{} ({})", g.label, part.channels.names())
                    } else {
                        g.label.clone()
                    },
                    speed_kmh: g.speed_kmh,
                    speed_min_kmh: sp.iter().copied().fold(f64::INFINITY, f64::min),
                    speed_max_kmh: sp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    band: sim.band,
                    sequences,
                    channels: part.channels,
                    not_recorded: part.not_recorded.clone(),
                },
                simulated: sim.levels.clone(),
            });
        }
    }
    progress.stage("predictive check", 1);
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

/// Where every sequence of every group of `pool` lies along its recording's route (start from
/// the GPS speed integrated from the recording's first fix, length speed x duration): the
/// layout the predictive check replays, one per part of each group (by the channels its recordings carry: one
/// per group unless its recordings carry different channels).
pub fn group_layouts(measured: &[FileMeasurement], pool: &Pool) -> Vec<GroupLayout> {
    let place = placer(measured, pool);
    let mut out = Vec::new();
    for g in &pool.groups {
        for part in channel_parts(&g.members, &pool.sequences) {
            out.push(GroupLayout {
                speed_kmh: g.speed_kmh,
                places: part.members.iter().map(|&i| place(i)).collect(),
                channels: part.channels,
            });
        }
    }
    out
}

/// The place along its route of pooled sequence `i`.
fn placer<'a>(
    measured: &'a [FileMeasurement],
    pool: &'a Pool,
) -> impl Fn(usize) -> SequencePlace + 'a {
    let file_index: std::collections::HashMap<&str, usize> = measured
        .iter()
        .enumerate()
        .map(|(i, m)| (m.path.as_str(), i))
        .collect();
    let odometers: Vec<Option<Odometer>> = measured
        .iter()
        .map(|m| Odometer::new(&m.measurement.speed_track.samples))
        .collect();
    move |i: usize| {
        let p = &pool.sequences[i];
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
    }
}

/// The pooled sequences `members` as the comparison holds them.
fn measured_sequences(pool: &Pool, members: &[usize]) -> Vec<MeasuredSequence> {
    members
        .iter()
        .map(|&i| {
            let p = &pool.sequences[i];
            MeasuredSequence {
                source: p.file.to_string(),
                index: p.seq.index,
                t_start_s: p.seq.t_start_s,
                t_end_s: p.seq.t_end_s,
                speed_kmh: p.seq.speed_kmh,
                rms_mps2: p.seq.rms,
            }
        })
        .collect()
}

/// The 95 % interval of every group's measured mean relative to the mean, per channel, as
/// [`judge`] reports it (`mean_ci95_mps2` over the mean): the predictive check on the
/// campaign's layout through each group's band-pass (designed at the pool's sample rate),
/// widened by the campaign's own between-block spread under `comparison.track_spread =
/// "campaign"` ([`crate::heterogeneity::relative_mean_interval`]). One entry per group of
/// `pool.groups`. What `calibrate` weights the group means by.
pub fn measured_mean_intervals(
    cfg: &Config,
    measured: &[FileMeasurement],
    pool: &Pool,
    track_pool: &TrackPool,
) -> Result<Vec<PerChannel<[f64; 2]>>, CampaignError> {
    let filters = pool
        .groups
        .iter()
        .map(|g| {
            let band = bogieval_signal::Band::for_speed(
                g.speed_kmh,
                cfg.filter.wavelength_min_m,
                cfg.filter.wavelength_max_m,
            );
            BandPass::with_design_rate(band, &cfg.filter, pool.sample_rate_hz)
                .map_err(|e| CampaignError::Predictive(format!("group `{}`: {e}", g.label)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<Option<&dyn BandFilter>> =
        filters.iter().map(|f| Some(f as &dyn BandFilter)).collect();
    let mut opts = PredictiveOptions::from_config(cfg);
    opts.growth = false;
    // One layout per whole group (calibrate weights the group means, whatever channels its
    // recordings carry).
    let place = placer(measured, pool);
    let layouts: Vec<GroupLayout> = pool
        .groups
        .iter()
        .map(|g| GroupLayout {
            speed_kmh: g.speed_kmh,
            places: g.members.iter().map(|&i| place(i)).collect(),
            channels: g.members.iter().fold(ChannelSet::EMPTY, |a, &i| {
                a.union(pool.sequences[i].recorded)
            }),
        })
        .collect();
    let prediction = predictive::predict(cfg, &layouts, &refs, track_pool, &opts)
        .map_err(|e| CampaignError::Predictive(e.to_string()))?;
    Ok(pool
        .groups
        .iter()
        .zip(&prediction.groups)
        .zip(&layouts)
        .map(|((g, pg), layout)| {
            crate::heterogeneity::relative_mean_interval(
                &measured_sequences(pool, &g.members),
                &pg.relative_means,
                &pg.blocks,
                cfg.comparison.track_spread,
                layout.channels,
            )
        })
        .collect())
}

/// The channels of one speed group that are judged on the same sequences.
struct ChannelPart {
    /// The channels.
    channels: ChannelSet,
    /// The group's members (indices into the pool) that carry them, in group order.
    members: Vec<usize>,
    /// True when the group has more than one part (its recordings carry different subsets).
    split: bool,
    /// The channels none of the group's members carry.
    not_recorded: Vec<Channel>,
}

/// Split a speed group by the channels its recordings carry: each channel is judged on the
/// sequences that carry it, and channels carried by the same sequences are judged together
/// (one part, one predictive layout). A campaign whose recordings all carry the same
/// channels gives one part with every member.
fn channel_parts(members: &[usize], pooled: &[Pooled]) -> Vec<ChannelPart> {
    let union = members
        .iter()
        .fold(ChannelSet::EMPTY, |a, &i| a.union(pooled[i].recorded));
    let not_recorded: Vec<Channel> = union.missing().collect();
    let mut parts: Vec<(ChannelSet, Vec<usize>)> = Vec::new();
    for c in union.iter() {
        let carriers: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| pooled[i].recorded.contains(c))
            .collect();
        match parts.iter_mut().find(|p| p.1 == carriers) {
            Some(p) => p.0.insert(c),
            None => parts.push((ChannelSet::of([c]), carriers)),
        }
    }
    let split = parts.len() > 1;
    parts
        .into_iter()
        .map(|(channels, members)| ChannelPart {
            channels,
            members,
            split,
            not_recorded: not_recorded.clone(),
        })
        .collect()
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
