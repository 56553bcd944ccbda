//! The misfit between the model's outputs and the measurement, as a vector of whitened
//! residuals (what the least-squares fit minimises) and as the tables a person reads.
//!
//! Per group (in the order of [`CampaignData::groups`]):
//! - 4 RMS residuals: `L^-1 (ln sim_c - ln measured mean_c)`, with `L` the Cholesky factor of
//!   the measured covariance ([`super::data`]) plus the model's own realisation noise (the
//!   spread of K_eta over the realisations, the same on every channel);
//! - 4 shape residuals per PSD bin: `w L_k^-1 (zeta_ck - m_ck)`, where
//!   `zeta_ck = ln P_sim,ck - mean_k ln P_sim,ck` is the model's log-PSD shape, `m_ck` the
//!   measured one, `L_k` the Cholesky factor of its covariance and `w` the group's
//!   [`GroupData::shape_weight`].
//!
//! The sum of their squares is the objective, chi^2 (dimensionless: each residual is a
//! difference in units of its standard error). The log-spectral distance of a channel,
//! `LSD = sqrt(mean_k (zeta_ck - m_ck)^2)` in dB (times 10 / ln 10), is the shape misfit in
//! the unit people read.

use super::CalibrateError;
use super::data::{CampaignData, GroupData};
use super::evaluate::{Output, Target};
use bogieval_compare::deviation_pct;
use bogieval_core::channel::{CHANNELS, Channel};
use nalgebra::{Matrix4, Vector4};
use serde::Serialize;

/// dB per unit of natural log of a power ratio.
pub const DB_PER_NEPER_POWER: f64 = 10.0 / std::f64::consts::LN_10;

/// How the model compares with one channel of one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelFit {
    pub channel: Channel,
    /// Measured mean RMS, m/s^2.
    pub measured_mps2: f64,
    /// Simulated mean RMS, m/s^2.
    pub simulated_mps2: f64,
    /// 100 (simulated - measured) / measured, %.
    pub deviation_pct: f64,
    /// Whether the simulated mean lies within the measured min..max.
    pub inside: bool,
    /// Log-spectral distance of the PSD shapes over the compared bins, dB; `None` without a
    /// PSD.
    pub lsd_db: Option<f64>,
}

/// One group's comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupFit {
    pub group: String,
    pub speed_kmh: f64,
    /// Number of PSD bins compared.
    pub psd_bins: usize,
    pub channels: Vec<ChannelFit>,
    /// This group's share of chi^2 from the RMS residuals.
    pub chi2_rms: f64,
    /// This group's share of chi^2 from the shape residuals.
    pub chi2_shape: f64,
}

struct Whitening {
    rms: Matrix4<f64>,
    shape: Vec<Matrix4<f64>>,
    weight: f64,
}

/// The objective of one campaign (see the module docs).
pub struct Objective<'a> {
    data: &'a CampaignData,
    whitening: Vec<Whitening>,
}

fn inverse_cholesky(cov: &Matrix4<f64>, what: &str) -> Result<Matrix4<f64>, CalibrateError> {
    cov.cholesky()
        .and_then(|c| c.l().try_inverse())
        .ok_or_else(|| {
            CalibrateError::NoData(format!(
                "{what}: its covariance is not positive definite ({cov:?})"
            ))
        })
}

/// The targets the model must be run at for `data`: each group's speed and PSD bins.
pub fn targets(data: &CampaignData) -> Vec<Target> {
    data.groups
        .iter()
        .map(|g| Target {
            speed_kmh: g.speed_kmh,
            freqs_hz: g.freqs_hz.clone(),
            welch_nfft: g.psd_nfft,
        })
        .collect()
}

/// The model's log-shape of one channel at the bins: ln P less its mean over the bins.
fn model_shape(psd: &[f64]) -> Vec<f64> {
    let logs: Vec<f64> = psd.iter().map(|p| p.max(f64::MIN_POSITIVE).ln()).collect();
    let m = logs.iter().sum::<f64>() / logs.len().max(1) as f64;
    logs.into_iter().map(|l| l - m).collect()
}

impl<'a> Objective<'a> {
    /// The objective for `data`, with the model's realisation noise `mc_rel_se` per group (the
    /// relative standard error of a simulated mean, [`Output::mc_rel_se`]) added to the RMS
    /// covariance on every channel alike.
    pub fn new(data: &'a CampaignData, mc_rel_se: &[f64]) -> Result<Objective<'a>, CalibrateError> {
        let mut whitening = Vec::with_capacity(data.groups.len());
        for (g, &mc) in data.groups.iter().zip(mc_rel_se) {
            let cov = g.rms_block.cov + Matrix4::repeat(mc * mc);
            let rms = inverse_cholesky(&cov, &format!("group `{}` RMS", g.label))?;
            let shape = g
                .shape
                .iter()
                .zip(&g.freqs_hz)
                .map(|(b, f)| {
                    inverse_cholesky(&b.cov, &format!("group `{}` PSD at {f} Hz", g.label))
                })
                .collect::<Result<Vec<_>, _>>()?;
            whitening.push(Whitening {
                rms,
                shape,
                weight: g.shape_weight,
            });
        }
        Ok(Objective { data, whitening })
    }

    /// The campaign data it compares with.
    pub fn data(&self) -> &CampaignData {
        self.data
    }

    /// Number of residuals.
    pub fn len(&self) -> usize {
        self.data.groups.iter().map(|g| 4 + 4 * g.shape.len()).sum()
    }

    /// Number of residuals that carry information: those of channels not recorded are held
    /// at 0 and do not count towards the degrees of freedom.
    pub fn n_informative(&self) -> usize {
        self.data
            .groups
            .iter()
            .map(|g| g.recorded.len() + 4 * g.shape.len())
            .sum()
    }

    /// True when there is no residual (never for data from [`CampaignData`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The whitened residuals of `outputs` (one per group, in order).
    pub fn residuals(&self, outputs: &[Output]) -> Vec<f64> {
        let mut r = Vec::with_capacity(self.len());
        for ((g, w), out) in self.data.groups.iter().zip(&self.whitening).zip(outputs) {
            // A channel the group's recordings do not carry: residual 0 (no information).
            let d = Vector4::from_fn(|i, _| {
                if g.recorded.contains(CHANNELS[i]) {
                    out.rms_mps2.get(CHANNELS[i]).ln() - g.rms_block.value[i]
                } else {
                    0.0
                }
            });
            r.extend((w.rms * d).iter());
            if g.shape.is_empty() {
                continue;
            }
            let zeta: [Vec<f64>; 4] =
                std::array::from_fn(|i| model_shape(out.psd.get(CHANNELS[i])));
            for (j, (b, wk)) in g.shape.iter().zip(&w.shape).enumerate() {
                let d = Vector4::from_fn(|i, _| zeta[i][j]) - b.value;
                r.extend((wk * d * w.weight).iter());
            }
        }
        r
    }

    /// chi^2: the sum of the squared residuals.
    pub fn chi2(&self, outputs: &[Output]) -> f64 {
        self.residuals(outputs).iter().map(|x| x * x).sum()
    }

    /// The per-group, per-channel comparison a person reads.
    pub fn summary(&self, outputs: &[Output]) -> Vec<GroupFit> {
        let r = self.residuals(outputs);
        let mut at = 0;
        self.data
            .groups
            .iter()
            .zip(outputs)
            .map(|(g, out)| {
                let n_rms = 4;
                let n_shape = 4 * g.shape.len();
                let sq = |s: &[f64]| s.iter().map(|x| x * x).sum::<f64>();
                let chi2_rms = sq(&r[at..at + n_rms]);
                let chi2_shape = sq(&r[at + n_rms..at + n_rms + n_shape]);
                at += n_rms + n_shape;
                GroupFit {
                    group: g.label.clone(),
                    speed_kmh: g.speed_kmh,
                    psd_bins: g.shape.len(),
                    channels: CHANNELS
                        .iter()
                        .filter(|&&c| g.recorded.contains(c))
                        .map(|&c| channel_fit(g, out, c))
                        .collect(),
                    chi2_rms,
                    chi2_shape,
                }
            })
            .collect()
    }
}

fn channel_fit(g: &GroupData, out: &Output, c: Channel) -> ChannelFit {
    let m = g.rms.get(c);
    let sim = *out.rms_mps2.get(c);
    let lsd_db = (!g.shape.is_empty()).then(|| {
        let zeta = model_shape(out.psd.get(c));
        let i = c.index();
        let ms = g
            .shape
            .iter()
            .zip(&zeta)
            .map(|(b, z)| (z - b.value[i]).powi(2))
            .sum::<f64>()
            / g.shape.len() as f64;
        ms.sqrt() * DB_PER_NEPER_POWER
    });
    ChannelFit {
        channel: c,
        measured_mps2: m.mean_mps2,
        simulated_mps2: sim,
        deviation_pct: deviation_pct(sim, m.mean_mps2),
        inside: m.contains(sim),
        lsd_db,
    }
}
