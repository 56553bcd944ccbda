//! Another model's runs as the simulated side (`validate --simulated-runs DIR`): each speed
//! group's measured side as the built-in route makes it (its predictive replicates, with the
//! track-spread widening), against the mean of the other model's runs at the group's speed.
//!
//! # The runs' uncertainty
//! A run is one simulation at constant speed on its own synthetic track: runs are
//! independent, the sequences cut from one run are not (they lie on consecutive stretches of
//! one track, and the longest wavelengths of the band span several). So the run is the unit:
//! run i's value is the mean RMS of its sequences within the group's speed window, `x_i`, the
//! simulated mean is `s = mean(x_i)` over the n runs, and its sampling factor `Z = s / E[s]`
//! is drawn, replicate by replicate, from the t distribution of the mean of the runs on the
//! log scale:
//!
//! `ln Z_b = sqrt(df / chi2_b) sum_i w_bi (ln x_i - mean ln x) / sqrt(n (n - 1))`,
//!
//! with `w_bi` standard normal and `chi2_b` chi-squared with `df = n - 1` degrees of freedom.
//! Per channel `ln Z` is then `t_(n-1) x sd(ln x) / sqrt(n)`, the Student t interval of a
//! mean of n independent values (the spread of the runs and their number), and the four
//! channels keep the runs' correlation (one w per run for all four). A bootstrap over 10 runs
//! would be too narrow: its spread is `sqrt((n - 1) / n)` of the standard error and it ignores
//! that the spread itself is estimated from n values. `Z_b` takes the place of the built-in
//! model's resampled realisations in the pivot `V = Y / Z` ([`crate::interval`]), so the
//! deviation's interval covers the measured mean's sampling spread and the runs' together, and
//! the three-way rule ([`crate::rule`]) judges it unchanged.
//!
//! A group with fewer than [`MIN_RUNS`] runs at its speed is left unjudged, with the speeds to
//! simulate. Not computed for the runs: the best-fitting level (there is one model) and the
//! equivalent track amplitude, which assume the built-in model's track levels.

use super::verdict::Against;
use super::{
    CompareError, Comparison, ComparisonConfig, GroupCase, PerChannel, Predictive, TrackConfig,
    UnjudgedGroup, compare_against, evidence,
};
use bogieval_core::channel::CHANNELS;
use bogieval_model::seeds;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Fewest runs a group is judged with (a t interval needs one degree of freedom).
pub const MIN_RUNS: usize = 2;

/// How the runs' uncertainty enters the intervals, in words (printed in reports).
pub const RUNS_UNCERTAINTY: &str = "the run is the unit (runs are independent, the sequences of \
one run share its track): the simulated mean is the mean of the runs' mean RMS, and each \
replicate draws its sampling factor from the Student t distribution of that mean on the log \
scale (n - 1 degrees of freedom, the runs' spread over sqrt(n)), one draw for the four channels \
so they keep the runs' correlation";

/// One run of the other model, measured: its sequences within a group's speed window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMean {
    /// The run's file, as named.
    pub source: String,
    /// Mean speed of those sequences, km/h.
    pub speed_kmh: f64,
    /// How many sequences it has within the window.
    pub sequences: usize,
    /// Mean band-passed RMS of those sequences per channel, m/s^2.
    pub rms_mps2: PerChannel<f64>,
}

/// The runs at one group's speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunGroup {
    /// The speed window a run's sequences must lie in, `[lo, hi]` km/h.
    pub window_kmh: [f64; 2],
    /// The runs with at least one sequence in it.
    pub runs: Vec<RunMean>,
}

/// Another model's runs, grouped like the measured cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Runs {
    /// The model's name in reports ("external: runs/").
    pub name: String,
    /// One entry per case, in the cases' order.
    pub groups: Vec<RunGroup>,
    /// The speed of every run read, km/h (for the advice of a group without runs).
    pub run_speeds_kmh: Vec<f64>,
}

/// What a comparison against another model's runs records about them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalModel {
    /// Its name in reports ("external: runs/").
    pub name: String,
    /// How the runs' uncertainty entered, in words ([`RUNS_UNCERTAINTY`]).
    pub uncertainty: String,
    /// Fewest runs a group is judged with.
    pub min_runs: usize,
    /// Every measured group with its runs, in the cases' order.
    pub groups: Vec<ExternalGroup>,
}

/// One measured group and the runs at its speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExternalGroup {
    pub label: String,
    pub speed_kmh: f64,
    /// The speed window, `[lo, hi]` km/h.
    pub window_kmh: [f64; 2],
    pub runs: Vec<RunMean>,
    /// Why the group was not compared with the runs; `None` when it was.
    pub not_compared: Option<String>,
}

/// Compare every case's measured side (with `predictive`, the replicates the built-in route
/// makes for the same cases) against the runs at its speed, and judge. Each case must hold
/// the built-in simulation of `cfg.reference_quality` (its metadata is kept; its numbers are
/// replaced by the runs'). See the module docs.
pub fn compare_runs(
    cases: &[GroupCase],
    predictive: &Predictive,
    runs: &Runs,
    cfg: &ComparisonConfig,
    track: &TrackConfig,
) -> Result<Comparison, CompareError> {
    evidence::check_predictive(predictive, cases.len())?;
    if runs.groups.len() != cases.len() {
        return Err(CompareError::Predictive {
            message: format!(
                "{} groups of runs for {} groups",
                runs.groups.len(),
                cases.len()
            ),
        });
    }
    let one = ComparisonConfig {
        qualities: vec![cfg.reference_quality],
        ..cfg.clone()
    };
    let mut sub_cases = Vec::new();
    let mut sub_pred = Predictive {
        groups: Vec::new(),
        ..predictive.clone()
    };
    let mut z = Vec::new();
    let mut groups = Vec::new();
    let mut left_out = Vec::new();
    for (i, (case, rg)) in cases.iter().zip(&runs.groups).enumerate() {
        let g = &case.measured;
        for r in &rg.runs {
            if let Some((c, v)) = r
                .rms_mps2
                .iter()
                .find(|(_, v)| !(v.is_finite() && **v > 0.0))
            {
                return Err(CompareError::BadRun {
                    source_file: r.source.clone(),
                    group: g.label.clone(),
                    channel: c,
                    value: *v,
                });
            }
        }
        let not_compared = (rg.runs.len() < MIN_RUNS).then(|| no_runs_reason(g, rg, runs));
        groups.push(ExternalGroup {
            label: g.label.clone(),
            speed_kmh: g.speed_kmh,
            window_kmh: rg.window_kmh,
            runs: rg.runs.clone(),
            not_compared: not_compared.clone(),
        });
        if let Some(reason) = not_compared {
            left_out.push(UnjudgedGroup {
                group: g.label.clone(),
                speed_kmh: g.speed_kmh,
                n_sequences: g.sequences.len(),
                reason,
            });
            continue;
        }
        let reference = case
            .simulated
            .iter()
            .find(|l| l.quality == cfg.reference_quality)
            .ok_or(CompareError::MissingLevel {
                group: g.label.clone(),
                speed_kmh: g.speed_kmh,
                quality: cfg.reference_quality,
            })?;
        let level = super::SimulatedLevel {
            speed_kmh: g.speed_kmh,
            per_realization: rg.runs.iter().map(|r| r.rms_mps2).collect(),
            ..reference.clone()
        };
        sub_cases.push(GroupCase {
            measured: g.clone(),
            simulated: vec![level],
        });
        sub_pred.groups.push(predictive.groups[i].clone());
        z.push(run_factors(
            &rg.runs,
            predictive.replicates,
            predictive.seed,
            i,
        ));
    }
    let against = Against::Runs {
        name: runs.name.clone(),
    };
    let mut c = compare_against(&sub_cases, Some(&sub_pred), &one, track, Some(&z), &against)?;
    for g in &mut c.groups {
        // The built-in model's provenance does not describe the runs.
        g.simulations.clear();
    }
    if let Some(iv) = &mut c.intervals {
        iv.simulation_uncertainty = RUNS_UNCERTAINTY.to_string();
    }
    let v = &mut c.verdict;
    if v.checks.is_empty() && !left_out.is_empty() {
        // The fallback words of the verdict speak of too few sequences; say what is missing.
        let why = format!(
            "no group could be judged against {}: {}",
            runs.name,
            left_out
                .iter()
                .map(|u| u.reason.clone())
                .collect::<Vec<_>>()
                .join("; ")
        );
        for reasons in [&mut v.failed_reasons, &mut v.inconclusive_reasons] {
            if reasons
                .iter()
                .any(|r| r.starts_with("no group could be judged"))
            {
                reasons.retain(|r| !r.starts_with("no group could be judged"));
                reasons.push(why.clone());
            }
        }
    }
    v.unjudged.extend(left_out);
    v.unjudged
        .sort_by(|a, b| a.speed_kmh.total_cmp(&b.speed_kmh));
    c.external = Some(ExternalModel {
        name: runs.name.clone(),
        uncertainty: RUNS_UNCERTAINTY.to_string(),
        min_runs: MIN_RUNS,
        groups,
    });
    Ok(c)
}

/// Why a group was not compared: the runs within its window, the speeds the runs have, and
/// what to simulate.
fn no_runs_reason(g: &super::MeasuredGroup, rg: &RunGroup, runs: &Runs) -> String {
    let [lo, hi] = rg.window_kmh;
    let mut speeds: Vec<String> = Vec::new();
    let mut sorted = runs.run_speeds_kmh.clone();
    sorted.sort_by(f64::total_cmp);
    for s in sorted {
        let t = format!("{s:.1}");
        if !speeds.contains(&t) {
            speeds.push(t);
        }
    }
    let have = if speeds.is_empty() {
        "no run was read".to_string()
    } else {
        format!("the runs are at {} km/h", speeds.join(", "))
    };
    let found = match rg.runs.len() {
        0 => "no run".to_string(),
        1 => "1 run".to_string(),
        n => format!("{n} runs"),
    };
    let missing = MIN_RUNS - rg.runs.len();
    format!(
        "{found} of {} within {lo:.1}-{hi:.1} km/h (the group's speed window), {MIN_RUNS} \
         needed; {have}: simulate at least {missing} more run{} at {:.0} km/h",
        runs.name,
        if missing == 1 { "" } else { "s" },
        g.speed_kmh
    )
}

/// The runs' sampling factor `Z_b` per channel for `b` replicates (see the module docs), from
/// the stream `seeds::derive(seed, "external-runs-<group>", b)`.
fn run_factors(runs: &[RunMean], b: usize, seed: u64, group: usize) -> Vec<PerChannel<f64>> {
    let n = runs.len();
    let df = n - 1;
    let ln: Vec<PerChannel<f64>> = runs.iter().map(|r| r.rms_mps2.map(|_, v| v.ln())).collect();
    let mean = PerChannel::from_fn(|c| ln.iter().map(|x| *x.get(c)).sum::<f64>() / n as f64);
    let dev: Vec<PerChannel<f64>> = ln
        .iter()
        .map(|x| PerChannel::from_fn(|c| x.get(c) - mean.get(c)))
        .collect();
    let scale = 1.0 / ((n * df) as f64).sqrt();
    let stream = format!("external-runs-{group}");
    (0..b)
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(seeds::derive(seed, &stream, k as u64));
            let mut sum = [0.0f64; 4];
            for d in &dev {
                let w = normal(&mut rng);
                for c in CHANNELS {
                    sum[c.index()] += w * d.get(c);
                }
            }
            let chi2: f64 = (0..df).map(|_| normal(&mut rng).powi(2)).sum();
            let t = (df as f64 / chi2).sqrt();
            PerChannel::from_fn(|c| (t * scale * sum[c.index()]).exp())
        })
        .collect()
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random_range(0.0..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::student_t_quantile;

    fn run(v: [f64; 4]) -> RunMean {
        RunMean {
            source: "r".into(),
            speed_kmh: 117.0,
            sequences: 10,
            rms_mps2: PerChannel::from_array(v),
        }
    }

    /// The draws' quantiles are the t interval's: `exp(t_(n-1, 0.975) sd(ln x) / sqrt(n))`.
    #[test]
    fn factors_follow_the_t_interval_of_the_runs() {
        let xs = [1.0, 1.1, 0.9, 1.05, 0.95, 1.2, 0.85, 1.0, 1.02, 0.98];
        let runs: Vec<RunMean> = xs.iter().map(|&x| run([x, 2.0 * x, x, x])).collect();
        let z = run_factors(&runs, 40_000, 7, 0);
        let ln: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
        let m = ln.iter().sum::<f64>() / 10.0;
        let sd = (ln.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 9.0).sqrt();
        let expect = student_t_quantile(0.975, 9.0) * sd / 10f64.sqrt();
        let mut a: Vec<f64> = z.iter().map(|p| p.axle1.ln()).collect();
        a.sort_by(f64::total_cmp);
        let q = crate::interval::quantile_sorted(&a, 0.975);
        assert!((q / expect - 1.0).abs() < 0.03, "{q} vs {expect}");
        // Channels scaled alike move together (the same w for every channel).
        assert!(z.iter().all(|p| (p.axle1 - p.axle2).abs() < 1e-12));
        // Same seed, same draws; another group, other draws.
        assert_eq!(run_factors(&runs, 5, 7, 0), run_factors(&runs, 5, 7, 0));
        assert_ne!(run_factors(&runs, 5, 7, 0), run_factors(&runs, 5, 7, 1));
    }

    #[test]
    fn identical_runs_have_no_spread() {
        let runs = vec![run([1.0; 4]), run([1.0; 4]), run([1.0; 4])];
        assert!(
            run_factors(&runs, 50, 1, 0)
                .iter()
                .all(|p| p.iter().all(|(_, v)| (*v - 1.0).abs() < 1e-12))
        );
    }
}
