//! From the predictive replicates to the intervals of a comparison: every level's deviation,
//! every measured mean, the equivalent track, and the evidence the verdict's checks are judged
//! on ([`super::interval`] has the formulas).

use super::{
    CompareError, ComparisonConfig, Coverage, GroupCase, GroupComparison, PerChannel, Predictive,
    heterogeneity, interval, rule, select_levels,
};

/// How the simulated means' uncertainty enters the intervals, in words.
pub(super) const SIMULATION_UNCERTAINTY: &str = "each replicate also resamples the R simulated \
realisations with replacement (the same indices for every group, level and channel, since \
realisation r has seed + r everywhere), so the intervals cover the finite number of \
realisations too";

pub(super) fn check_predictive(p: &Predictive, n_cases: usize) -> Result<(), CompareError> {
    let bad = |message: String| Err(CompareError::Predictive { message });
    if p.groups.len() != n_cases {
        return bad(format!(
            "{} groups of replicates for {n_cases} groups",
            p.groups.len()
        ));
    }
    if p.replicates < 2 {
        return bad(format!("{} replicates, at least 2 needed", p.replicates));
    }
    for (i, g) in p.groups.iter().enumerate() {
        if g.relative_means.len() != p.replicates {
            return bad(format!(
                "group {i} has {} replicates, expected {}",
                g.relative_means.len(),
                p.replicates
            ));
        }
        if let Some(b) = g
            .relative_means
            .iter()
            .position(|r| r.iter().any(|(_, v)| !(v.is_finite() && *v > 0.0)))
        {
            return bad(format!(
                "group {i}, replicate {b}: a relative mean that is not a positive number"
            ));
        }
    }
    Ok(())
}

/// Fill every interval of the groups from the replicates; return the evidence of each
/// group's reference-level checks for the verdict.
///
/// Each interval is the hull over the sets of replicates of the measured side: the model's
/// own, then (under `comparison.track_spread = "campaign"`) one studentised by each block
/// level's between-block spread ([`super::heterogeneity`]).
pub(super) fn attach_intervals(
    groups: &mut [GroupComparison],
    cases: &[GroupCase],
    p: &Predictive,
    cfg: &ComparisonConfig,
    z_given: Option<&[Vec<PerChannel<f64>>]>,
) -> Vec<Vec<rule::Evidence>> {
    use interval::{PivotSample, bootstrap_indices, simulation_ratios};
    let b = p.replicates;
    // One set of resampling indices per realisation count, shared by all groups and levels.
    let mut index_sets: std::collections::BTreeMap<usize, Vec<Vec<usize>>> = Default::default();
    let mut evidence = Vec::with_capacity(groups.len());
    for (gi, ((g, case), pg)) in groups.iter_mut().zip(cases).zip(&p.groups).enumerate() {
        g.coverage = Some(Coverage {
            distance_m: pg.distance_m,
            sections: pg.sections,
        });
        let judged = bogieval_core::channel::ChannelSet::of(g.channels.iter().map(|c| c.channel));
        let (mut het, studs) =
            heterogeneity::assess(&g.sequences, &pg.blocks, cfg.track_spread, judged);
        // The measured side's replicates: the model's, then each studentised level's.
        let mut ysets: Vec<Vec<PerChannel<f64>>> = vec![pg.relative_means.clone()];
        for st in &studs {
            ysets.push(heterogeneity::widen(&pg.relative_means, st));
        }
        // The measured means' intervals (centred by the model's mean of Y).
        let mut means = PerChannel::from_array([0.0; 4]);
        for ch in &g.channels {
            *means.get_mut(ch.channel) = ch.measured.mean_mps2;
        }
        let ci = heterogeneity::mean_interval_of(&ysets, &means);
        for ch in &mut g.channels {
            ch.mean_ci95_mps2 = Some(*ci.get(ch.channel));
        }
        let mut group_ev: Vec<rule::Evidence> = Vec::new();
        let levels = select_levels(case, cfg, &mut Vec::new()).expect("checked by compare_group");
        for (li, lvl) in levels.iter().enumerate() {
            // The simulated mean's sampling factor Z: given by the caller (another model's
            // runs, [`super::external`]), else the realisations resampled.
            let z = match z_given {
                Some(zs) => zs[gi].clone(),
                None => {
                    let r = lvl.per_realization.len();
                    let idx = index_sets.entry(r).or_insert_with(|| {
                        (0..b).map(|i| bootstrap_indices(p.seed, i, r)).collect()
                    });
                    simulation_ratios(&lvl.per_realization, idx)
                }
            };
            // pivots[c][set]
            let mut pivots: Vec<Vec<PivotSample>> = Vec::with_capacity(4);
            let mut ln_zs = Vec::with_capacity(4);
            for ch in &mut g.channels {
                let c = ch.channel;
                let sets: Vec<PivotSample> = ysets
                    .iter()
                    .map(|y| {
                        PivotSample::new(
                            y.iter()
                                .zip(&z)
                                .map(|(yb, zb)| yb.get(c) / zb.get(c))
                                .collect(),
                        )
                    })
                    .collect();
                let l = &mut ch.levels[li];
                let ratio = l.simulated.mean_mps2 / ch.measured.mean_mps2;
                let v = heterogeneity::hull(sets.iter().map(|s| s.two_sided(rule::CHECK_TAIL)));
                l.deviation_ci95_pct = Some(interval::deviation_interval(ratio, v));
                if lvl.quality == cfg.reference_quality {
                    let m = sets[0].two_sided(rule::CHECK_TAIL);
                    *het.width_factor.get_mut(c) = (v[1] - v[0]) / (m[1] - m[0]);
                }
                pivots.push(sets);
                ln_zs.push(z.iter().map(|zb| zb.get(c).ln()).collect::<Vec<_>>());
            }
            if lvl.quality == cfg.reference_quality {
                let seq_s = g
                    .sequences
                    .iter()
                    .map(|s| s.t_end_s - s.t_start_s)
                    .sum::<f64>()
                    / g.sequences.len() as f64;
                // The equivalent track's intervals: a = (m / s) / V per channel, and the
                // four channels' mean ratio against the mean of V.
                let e = &mut g.equivalent;
                let ratios: Vec<f64> = g
                    .channels
                    .iter()
                    .map(|ch| ch.measured.mean_mps2 / ch.levels[li].simulated.mean_mps2)
                    .collect();
                // `pivots` and `ratios` are in `g.channels` order: the channels judged.
                let k = g.channels.len() as f64;
                let per = PerChannel::from_fn(|c| {
                    let Some(j) = g.channels.iter().position(|ch| ch.channel == c) else {
                        return [f64::NAN; 2];
                    };
                    let [lo, hi] = heterogeneity::hull(
                        pivots[j].iter().map(|s| s.two_sided(rule::CHECK_TAIL)),
                    );
                    [
                        e.eta_adm_ref_mm * ratios[j] / hi,
                        e.eta_adm_ref_mm * ratios[j] / lo,
                    ]
                });
                let [lo, hi] = heterogeneity::hull((0..ysets.len()).map(|set| {
                    let mean_v: Vec<f64> = (0..b)
                        .map(|i| pivots.iter().map(|pv| pv[set].values[i]).sum::<f64>() / k)
                        .collect();
                    PivotSample::new(mean_v).two_sided(rule::CHECK_TAIL)
                }));
                let mean_ratio = ratios.iter().sum::<f64>() / k;
                e.eta_eq_ci95_mm = Some(per);
                e.eta_eq_mean_ci95_mm = Some([
                    e.eta_adm_ref_mm * mean_ratio / hi,
                    e.eta_adm_ref_mm * mean_ratio / lo,
                ]);
                e.sigma_eq_mean_ci95_mm = Some([
                    e.sigma_ref_mm * mean_ratio / hi,
                    e.sigma_ref_mm * mean_ratio / lo,
                ]);
                let judged: Vec<_> = g.channels.iter().map(|ch| ch.channel).collect();
                for (c, (sets, ln_z)) in judged.iter().zip(pivots.drain(..).zip(&ln_zs)) {
                    group_ev.push(rule::Evidence {
                        pivots: sets,
                        log_sd_sim: sd(ln_z),
                        growth: pg
                            .growth
                            .iter()
                            .map(|gr| (gr.extra_sequences, *gr.log_sd.get(*c)))
                            .collect(),
                        sequence_length_m: pg.sequence_length_m,
                        sequence_s: seq_s,
                    });
                }
            }
        }
        g.heterogeneity = Some(het);
        evidence.push(group_ev);
    }
    evidence
}

/// Sample standard deviation (0 for fewer than two values).
fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}
