//! What a calibration takes from the measurement, computed once: per speed group the mean RMS
//! of every channel and the shape of every channel's band PSD, each with the covariance of its
//! estimate from the spread of the group's sequences.
//!
//! # RMS
//! The measured value of channel c is the log of the group mean, `ln mean_s rms_sc`; its
//! covariance over the channels is that of the relative deviations `rms_sc / mean_c - 1`
//! across the sequences, divided by n. Neighbouring sequences ride on related track (one
//! track section, one survey), so their deviations are not independent: the covariance is
//! multiplied by `(1 + rho) / (1 - rho)`, the AR(1) effective-sample-size factor, with `rho`
//! the lag-1 autocorrelation (time order, clamped to 0..0.9) of the sequences' mean deviation
//! over the channels.
//!
//! Those are the correlations between the channels. The standard error of each channel's log
//! mean is the verdict's own: the predictive check on the campaign's layout gives the 95 %
//! interval of the measured mean that `validate` reports (`mean_ci95_mps2`), widened by the
//! campaign's between-block spread under `comparison.track_spread = "campaign"` and
//! model-only under `"model"` ([`bogieval_compare::judge::measured_mean_intervals`]); its
//! width in ln over 2 x 1.96 replaces the diagonal (the correlations are kept). So a campaign
//! whose recordings differ more than model track would make them weights its group means
//! less and gets wider intervals, as its verdict does.
//!
//! # PSD shape
//! Bins of the sequences' Welch PSDs (see [`bogieval_measure::pipeline`]: 0.25 Hz at 2048 Hz) that lie
//! inside the group's band by at least [`EDGE_BINS`] bins at each edge, where the Hann window's
//! leakage from outside the band cannot reach. Per sequence and channel the log spectrum over
//! those bins has its own mean taken off, `z_sck = ln P_sck - mean_k ln P_sck`: what is left is
//! the shape (the level, which the RMS already carries and which varies with the track from
//! sequence to sequence, drops out, and so does the constant bias of the log of a Welch
//! estimate). The measured shape is the mean of `z` over the sequences, with its 4 x 4
//! covariance over the channels per bin, divided by n. Neighbouring Welch bins overlap (Hann
//! window): their errors are correlated, which [`GroupData::shape_weight`] accounts for.
//!
//! Both covariances are shrunk a little toward their diagonal (a group has few sequences for a
//! 4 x 4 estimate; see [`shrinkage`]) and floored (see [`RMS_FLOOR`], [`SHAPE_FLOOR`]).

use super::CalibrateError;
use bogieval_compare::RmsStats;
use bogieval_core::channel::{CHANNELS, PerChannel};
use bogieval_core::config::{Config, Quality};
use bogieval_measure::{FileFailure, FileMeasurement, Pool, Pooled};
use bogieval_signal::Band;
use nalgebra::{Matrix4, Vector4};

/// Bins kept clear of each band edge (the Hann window's main lobe is two bins wide each side).
pub const EDGE_BINS: f64 = 2.0;
/// Fewest PSD bins a group needs for its shape to count.
pub const MIN_SHAPE_BINS: usize = 4;
/// Floor on the relative standard error of a measured group mean RMS (0.2 %): below it, the
/// filter's and the solver's own small differences would dominate.
pub const RMS_FLOOR: f64 = 2e-3;
/// Floor on the standard error of a measured log-PSD shape value (0.01 in ln, 1 %).
pub const SHAPE_FLOOR: f64 = 1e-2;

/// The shrinkage toward the diagonal for a covariance from `n` samples: 5 / n, at least 0.1,
/// at most 1 (diagonal only below 5 sequences, where a 4 x 4 estimate is singular).
pub fn shrinkage(n: usize) -> f64 {
    (5.0 / n.max(1) as f64).clamp(0.1, 1.0)
}

/// A measured 4-vector (one value per channel, [`CHANNELS`] order) and the covariance of its
/// estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// The measured values.
    pub value: Vector4<f64>,
    /// Their covariance (already shrunk, floored and inflated).
    pub cov: Matrix4<f64>,
}

/// What a calibration compares for one speed group.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupData {
    /// The group's name ("117 km/h").
    pub label: String,
    /// Mean speed of its sequences, km/h: the simulated speed.
    pub speed_kmh: f64,
    /// The measurement band at that speed, Hz.
    pub band: Band,
    /// The channels every one of its sequences carries: only these are fitted (a channel
    /// not recorded has a residual of 0 and no PSD shape is compared).
    pub recorded: bogieval_core::channel::ChannelSet,
    /// Its sequences' per-channel RMS statistics, m/s^2 (NaN for a channel not recorded).
    pub rms: PerChannel<RmsStats>,
    /// ln of the mean RMS per channel, with its covariance.
    pub rms_block: Block,
    /// Lag-1 autocorrelation of the sequences' deviations used for `rms_block` (0..0.9).
    pub rms_rho: f64,
    /// The 95 % interval of the measured mean RMS over the mean, per channel, that sets
    /// `rms_block`'s standard errors (the verdict's, see the module docs).
    pub rms_ci95_rel: PerChannel<[f64; 2]>,
    /// The PSD bins compared, Hz (empty when the group has no usable PSD).
    pub freqs_hz: Vec<f64>,
    /// The Welch segment length of the measured PSDs, samples (`None` without a PSD).
    pub psd_nfft: Option<usize>,
    /// Mean measured PSD at those bins, per channel, (m/s^2)^2/Hz.
    pub psd_mean: PerChannel<Vec<f64>>,
    /// Per bin: the measured log-shape over the channels with its covariance.
    pub shape: Vec<Block>,
    /// Lag-1 correlation of the shape errors between neighbouring bins (0..0.9).
    pub shape_rho: f64,
    /// Factor on the whitened shape residuals, `sqrt((1 - rho) / (1 + rho))`: the AR(1)
    /// correction that keeps correlated bins from counting as independent evidence.
    pub shape_weight: f64,
}

/// The measured side of a calibration: every usable group, read and measured once.
#[derive(Debug, Clone)]
pub struct CampaignData {
    /// The files used, as named.
    pub files: Vec<String>,
    /// Files that could not be read (the others were used).
    pub failures: Vec<FileFailure>,
    /// The sample rate the simulated measurement chain uses, Hz.
    pub sample_rate_hz: f64,
    /// The track level the model is run at (`comparison.reference_quality`).
    pub quality: Quality,
    /// The groups compared.
    pub groups: Vec<GroupData>,
    /// Groups left out, with the reason.
    pub skipped: Vec<String>,
    /// Sequences in the compared groups.
    pub n_sequences: usize,
}

/// One group's data, from its sequences (time order).
fn group_data(
    label: &str,
    speed_kmh: f64,
    seqs: &[Pooled],
    cfg: &Config,
    fs: f64,
    mean_ci95_rel: PerChannel<[f64; 2]>,
    notes: &mut Vec<String>,
) -> GroupData {
    let n = seqs.len();
    let band = Band::for_speed(
        speed_kmh,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    let rms = PerChannel::from_fn(|c| {
        let v: Vec<f64> = seqs.iter().map(|s| *s.seq.rms.get(c)).collect();
        RmsStats::of(&v).expect("a group has sequences")
    });
    // A channel some sequence does not carry enters as ln 1 with no spread: its residual is
    // held at 0 (see `objective`), so it adds nothing to the fit.
    let recorded = seqs
        .iter()
        .fold(bogieval_core::channel::ChannelSet::ALL, |a, s| {
            a.intersection(s.recorded)
        });
    let means: [f64; 4] = CHANNELS.map(|c| {
        if recorded.contains(c) {
            rms.get(c).mean_mps2
        } else {
            1.0
        }
    });
    let dev: Vec<[f64; 4]> = seqs
        .iter()
        .map(|s| {
            std::array::from_fn(|i| {
                if recorded.contains(CHANNELS[i]) {
                    s.seq.rms.get(CHANNELS[i]) / means[i] - 1.0
                } else {
                    0.0
                }
            })
        })
        .collect();
    let k = recorded.len().max(1) as f64;
    let common: Vec<f64> = dev.iter().map(|d| d.iter().sum::<f64>() / k).collect();
    let rms_rho = lag1(&[common]);
    let mut cov = covariance_of_mean(&dev, n);
    cov *= (1.0 + rms_rho) / (1.0 - rms_rho);
    let cov = with_standard_errors(&cov, &mean_ci95_rel);
    let rms_block = Block {
        value: Vector4::from_fn(|i, _| means[i].ln()),
        cov: floored(cov, RMS_FLOOR),
    };

    let mut out = GroupData {
        label: label.to_string(),
        speed_kmh,
        band,
        recorded,
        rms,
        rms_block,
        rms_rho,
        rms_ci95_rel: mean_ci95_rel,
        freqs_hz: Vec::new(),
        psd_nfft: None,
        psd_mean: PerChannel::default(),
        shape: Vec::new(),
        shape_rho: 0.0,
        shape_weight: 1.0,
    };
    // PSD bins must also lie where the model's track has content.
    let track = Band::for_speed(
        speed_kmh,
        cfg.track.wavelength_min_m,
        cfg.track.wavelength_max_m,
    );
    let psd_band = Band {
        lo_hz: band.lo_hz.max(track.lo_hz),
        hi_hz: band.hi_hz.min(track.hi_hz),
    };
    let shape = if recorded.is_all() {
        shape_data(seqs, psd_band)
    } else {
        Err(format!(
            "{} not recorded",
            bogieval_core::channel::ChannelSet::of(recorded.missing()).names()
        ))
    };
    match shape {
        Ok((freqs, mean, shape, rho)) => {
            let df = freqs.get(1).zip(freqs.first()).map_or(0.0, |(b, a)| b - a);
            out.psd_nfft = (df > 0.0).then(|| (fs / df).round() as usize);
            out.freqs_hz = freqs;
            out.psd_mean = mean;
            out.shape = shape;
            out.shape_rho = rho;
            out.shape_weight = ((1.0 - rho) / (1.0 + rho)).sqrt();
        }
        Err(why) => notes.push(format!(
            "group `{label}`: its PSD shape is not compared ({why}); its RMS is"
        )),
    }
    out
}

type ShapeData = (Vec<f64>, PerChannel<Vec<f64>>, Vec<Block>, f64);

fn shape_data(seqs: &[Pooled], band: Band) -> Result<ShapeData, String> {
    let psds: Vec<_> = seqs.iter().filter_map(|s| s.seq.psd.as_ref()).collect();
    if psds.len() != seqs.len() {
        return Err("a sequence is too short for a Welch PSD".into());
    }
    let grid = &psds[0].axle1;
    let same = psds
        .iter()
        .all(|p| CHANNELS.iter().all(|&c| p.get(c).freqs_hz == grid.freqs_hz));
    if !same {
        return Err("its sequences' PSDs are on different frequency grids".into());
    }
    let df = grid.df_hz();
    let bins: Vec<usize> = (0..grid.freqs_hz.len())
        .filter(|&k| {
            let f = grid.freqs_hz[k];
            f > 0.0 && f >= band.lo_hz + EDGE_BINS * df && f <= band.hi_hz - EDGE_BINS * df
        })
        .collect();
    if bins.len() < MIN_SHAPE_BINS {
        return Err(format!(
            "{} bins of {df} Hz inside the band {:.2}-{:.2} Hz, fewer than {MIN_SHAPE_BINS}",
            bins.len(),
            band.lo_hz,
            band.hi_hz
        ));
    }
    // z[s][c][j]: the log spectrum of sequence s, channel c, at bin j, less its mean over j.
    let mut z: Vec<[Vec<f64>; 4]> = Vec::with_capacity(psds.len());
    for p in &psds {
        let mut per = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for (i, c) in CHANNELS.iter().enumerate() {
            let d = &p.get(*c).density;
            if bins.iter().any(|&k| !(d[k] > 0.0 && d[k].is_finite())) {
                return Err(format!("{c} has a PSD bin that is zero or not finite"));
            }
            let logs: Vec<f64> = bins.iter().map(|&k| d[k].ln()).collect();
            let m = logs.iter().sum::<f64>() / logs.len() as f64;
            per[i] = logs.into_iter().map(|l| l - m).collect();
        }
        z.push(per);
    }
    let n = z.len();
    let nb = bins.len();
    let mean_shape: [Vec<f64>; 4] = std::array::from_fn(|i| {
        (0..nb)
            .map(|j| z.iter().map(|s| s[i][j]).sum::<f64>() / n as f64)
            .collect()
    });
    // Errors about the mean shape: their covariance per bin, and their correlation along the bins.
    let err: Vec<[Vec<f64>; 4]> = z
        .iter()
        .map(|s| std::array::from_fn(|i| (0..nb).map(|j| s[i][j] - mean_shape[i][j]).collect()))
        .collect();
    let runs: Vec<Vec<f64>> = err.iter().flat_map(|s| s.iter().cloned()).collect();
    let rho = lag1(&runs);
    let shape = (0..nb)
        .map(|j| {
            let dev: Vec<[f64; 4]> = err
                .iter()
                .map(|s| std::array::from_fn(|i| s[i][j]))
                .collect();
            Block {
                value: Vector4::from_fn(|i, _| mean_shape[i][j]),
                cov: floored(covariance_of_mean(&dev, n), SHAPE_FLOOR),
            }
        })
        .collect();
    let freqs = bins.iter().map(|&k| grid.freqs_hz[k]).collect();
    let mean = PerChannel::from_fn(|c| {
        bins.iter()
            .map(|&k| psds.iter().map(|p| p.get(c).density[k]).sum::<f64>() / n as f64)
            .collect()
    });
    Ok((freqs, mean, shape, rho))
}

/// The covariance of the mean of `n` deviation 4-vectors (about their own mean), shrunk toward
/// its diagonal by [`shrinkage`].
fn covariance_of_mean(dev: &[[f64; 4]], n: usize) -> Matrix4<f64> {
    let mean: [f64; 4] = std::array::from_fn(|i| dev.iter().map(|d| d[i]).sum::<f64>() / n as f64);
    let mut s = Matrix4::zeros();
    if n >= 2 {
        for d in dev {
            let v = Vector4::from_fn(|i, _| d[i] - mean[i]);
            s += v * v.transpose();
        }
        s /= (n - 1) as f64 * n as f64;
    }
    let lambda = shrinkage(n);
    let diag = Matrix4::from_diagonal(&s.diagonal());
    s * (1.0 - lambda) + diag * lambda
}

/// `cov`'s correlations with the standard errors of the log means that the 95 % intervals
/// `ci_rel` (over the mean) give: `(ln hi - ln lo) / (2 x 1.96)` per channel. A channel whose
/// sequences do not vary (zero variance) keeps no correlation with the others.
fn with_standard_errors(cov: &Matrix4<f64>, ci_rel: &PerChannel<[f64; 2]>) -> Matrix4<f64> {
    let z = bogieval_compare::student_t_quantile(0.975, 1e9);
    let se: [f64; 4] = std::array::from_fn(|i| {
        let [lo, hi] = *ci_rel.get(CHANNELS[i]);
        (hi.ln() - lo.ln()).max(0.0) / (2.0 * z)
    });
    Matrix4::from_fn(|i, j| {
        let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
        let r = if i == j {
            1.0
        } else if d > 0.0 {
            cov[(i, j)] / d
        } else {
            0.0
        };
        r * se[i] * se[j]
    })
}

/// `cov` with `floor^2` added to its diagonal.
fn floored(cov: Matrix4<f64>, floor: f64) -> Matrix4<f64> {
    cov + Matrix4::identity() * (floor * floor)
}

/// The lag-1 autocorrelation of several series pooled (each about zero mean), clamped to
/// 0..0.9; 0 when there is nothing to correlate.
fn lag1(runs: &[Vec<f64>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for r in runs {
        let m = r.iter().sum::<f64>() / r.len().max(1) as f64;
        for w in r.windows(2) {
            num += (w[0] - m) * (w[1] - m);
        }
        den += r.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
    }
    if den > 0.0 {
        (num / den).clamp(0.0, 0.9)
    } else {
        0.0
    }
}

impl CampaignData {
    /// The calibration data of measured files: pooled and grouped as `validate` does
    /// ([`bogieval_measure::pool()`]); groups with fewer than `comparison.min_sequences` (and at
    /// least 3) sequences are left out, with the reason.
    pub fn from_measurements(
        cfg: &Config,
        measured: &[FileMeasurement],
        failures: Vec<FileFailure>,
    ) -> Result<CampaignData, CalibrateError> {
        let pool: Pool = bogieval_measure::pool(cfg, measured);
        let track_pool = bogieval_compare::predictive_pool(cfg)?;
        let intervals =
            bogieval_compare::judge::measured_mean_intervals(cfg, measured, &pool, &track_pool)?;
        let need = cfg.comparison.min_sequences.max(3);
        let mut groups = Vec::new();
        let mut skipped = Vec::new();
        let mut n_sequences = 0;
        for (g, ci) in pool.groups.iter().zip(intervals) {
            if g.members.len() < need {
                skipped.push(format!(
                    "group `{}` ({:.1} km/h): {} sequence(s), fewer than the {need} a group needs \
                     (comparison.min_sequences, at least 3)",
                    g.label,
                    g.speed_kmh,
                    g.members.len()
                ));
                continue;
            }
            let seqs: Vec<Pooled> = g.members.iter().map(|&i| pool.sequences[i]).collect();
            n_sequences += seqs.len();
            groups.push(group_data(
                &g.label,
                g.speed_kmh,
                &seqs,
                cfg,
                pool.sample_rate_hz,
                ci,
                &mut skipped,
            ));
        }
        if groups.is_empty() {
            return Err(CalibrateError::NoData(if skipped.is_empty() {
                "no constant-speed sequence was found in the recordings (see `bogieval \
                 sequences FILE` for the rejected windows and their reasons)"
                    .to_string()
            } else {
                format!("no group can be used: {}", skipped.join("; "))
            }));
        }
        Ok(CampaignData {
            files: measured.iter().map(|m| m.path.clone()).collect(),
            failures,
            sample_rate_hz: pool.sample_rate_hz,
            quality: cfg.comparison.reference_quality,
            groups,
            skipped,
            n_sequences,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag1_of_alternating_and_smooth_series() {
        let alt: Vec<f64> = (0..40)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(lag1(&[alt]), 0.0, "negative correlation is clamped to 0");
        let smooth: Vec<f64> = (0..200).map(|k| (k as f64 / 15.0).sin()).collect();
        assert!(lag1(&[smooth]) > 0.85);
        assert_eq!(lag1(&[vec![1.0]]), 0.0);
    }

    #[test]
    fn standard_errors_come_from_the_intervals_and_correlations_from_the_sequences() {
        let cov = Matrix4::from_fn(|i, j| if i == j { 4.0 } else { 2.0 });
        // ln-width 2 x 1.96 x 0.05 on every channel: se 0.05, correlation 0.5 kept.
        let w = (1.96f64 * 0.05).exp();
        let ci = PerChannel::from_array([[1.0 / w, w]; 4]);
        let c = with_standard_errors(&cov, &ci);
        assert!((c[(0, 0)].sqrt() / 0.05 - 1.0).abs() < 1e-3, "{c}");
        assert!((c[(0, 1)] / c[(0, 0)] - 0.5).abs() < 1e-12);
        // A wider interval on one channel: its se grows, the others' stay.
        let mut wide = ci;
        wide.frame1 = [1.0 / (w * w), w * w];
        let c2 = with_standard_errors(&cov, &wide);
        assert!((c2[(2, 2)] / c[(2, 2)] - 4.0).abs() < 1e-9);
        assert_eq!(c2[(0, 0)], c[(0, 0)]);
    }

    #[test]
    fn covariance_of_mean_is_the_sample_covariance_over_n() {
        // Two channels that move together, two that alternate: shrinkage keeps the diagonal.
        let dev: Vec<[f64; 4]> = (0..50)
            .map(|k| {
                let a = (k as f64 * 0.7).sin();
                [a, a, if k % 2 == 0 { 0.1 } else { -0.1 }, 0.0]
            })
            .collect();
        let c = covariance_of_mean(&dev, 50);
        let var0: f64 = {
            let m = dev.iter().map(|d| d[0]).sum::<f64>() / 50.0;
            dev.iter().map(|d| (d[0] - m).powi(2)).sum::<f64>() / 49.0 / 50.0
        };
        assert!((c[(0, 0)] / var0 - 1.0).abs() < 1e-12);
        assert!(
            (c[(0, 1)] / (0.9 * var0) - 1.0).abs() < 1e-12,
            "shrunk by 0.1"
        );
        assert_eq!(c[(3, 3)], 0.0);
        assert_eq!(shrinkage(50), 0.1);
        assert_eq!(shrinkage(4), 1.0);
    }
}
