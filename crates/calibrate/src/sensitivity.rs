//! Elasticities of the simulated outputs to the parameters, by central differences on common
//! random numbers.
//!
//! The elasticity of an output y to a parameter p is `d ln y / d ln p`: the % change of y per
//! % change of p. It is estimated as `(ln y(p e^h) - ln y(p e^-h)) / 2h` with the step `h` in
//! ln p ([`DEFAULT_STEP_LN`], 1 %), every other parameter at its base value. Both runs use the
//! same track realisations (same seeds, same K_eta), so the difference holds no sampling
//! noise and the error is the central difference's, O(h^2) of the curvature.
//!
//! For each group speed and channel: the elasticity of the mean RMS (band-passed like the
//! recordings), of the expected PSD at every compared bin, and the RMS over the bins of the PSD
//! elasticity less its mean over the bins (`psd_shape`): how much the parameter changes the
//! spectrum's shape rather than its level. Stiffness and damping of one suspension can move
//! the RMS alike; they move the shape differently, which is why the fit compares shapes.

use super::evaluate::{Evaluator, Output};
use super::{CalibrateError, Param};
use bogieval_core::channel::PerChannel;
use rayon::prelude::*;
use serde::Serialize;

/// Default step of the central differences, in ln of the parameter (e^0.01: 1 %).
pub const DEFAULT_STEP_LN: f64 = 0.01;

/// The runs at `p e^-h` and `p e^h` of each parameter, every other one at `at`.
pub(crate) fn central_runs(
    ev: &Evaluator,
    at: &[(Param, f64)],
    params: &[Param],
    step_ln: f64,
) -> Result<Vec<[Vec<Output>; 2]>, CalibrateError> {
    let base = |p: Param| {
        at.iter()
            .find(|(q, _)| *q == p)
            .map_or_else(|| ev.start(p), |(_, v)| *v)
    };
    let jobs: Vec<(usize, f64)> = params
        .iter()
        .enumerate()
        .flat_map(|(i, _)| [(i, -step_ln), (i, step_ln)])
        .collect();
    let runs: Vec<Vec<Output>> = jobs
        .par_iter()
        .map(|&(i, h)| {
            let p = params[i];
            let mut values: Vec<(Param, f64)> =
                at.iter().copied().filter(|(q, _)| *q != p).collect();
            values.push((p, base(p) * h.exp()));
            ev.eval(&values)
        })
        .collect::<Result<_, _>>()?;
    let mut it = runs.into_iter();
    Ok(params
        .iter()
        .map(|_| {
            let lo = it.next().expect("two runs per parameter");
            let hi = it.next().expect("two runs per parameter");
            [lo, hi]
        })
        .collect())
}

/// The elasticities of one parameter at one group speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupElasticity {
    /// d ln RMS / d ln p per channel.
    pub rms: PerChannel<f64>,
    /// d ln PSD / d ln p per channel at each of the group's bins.
    pub psd: PerChannel<Vec<f64>>,
    /// RMS over the bins of the PSD elasticity less its mean: the change of shape.
    pub psd_shape: PerChannel<f64>,
}

/// Elasticities of every output to one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamElasticity {
    pub param: Param,
    /// Its config key.
    pub key: String,
    /// The value the derivative is taken at, in the key's unit.
    pub value: f64,
    /// One entry per target (group), in order.
    pub groups: Vec<GroupElasticity>,
}

/// Elasticities of the outputs at `at` (other parameters at the base config) to each of
/// `params`, with step `step_ln`; also the outputs at `at` themselves.
pub fn elasticities(
    ev: &Evaluator,
    at: &[(Param, f64)],
    params: &[Param],
    step_ln: f64,
) -> Result<(Vec<Output>, Vec<ParamElasticity>), CalibrateError> {
    if !(step_ln.is_finite() && step_ln > 0.0 && step_ln <= 0.5) {
        return Err(CalibrateError::Usage(format!(
            "step {step_ln}: expected a step in ln of the parameter between 0 and 0.5 \
             (0.01 is a 1 % step)"
        )));
    }
    let centre = ev.eval(at)?;
    let runs = central_runs(ev, at, params, step_ln)?;
    let out = params
        .iter()
        .zip(runs)
        .map(|(&p, [lo, hi])| {
            let value = at
                .iter()
                .find(|(q, _)| *q == p)
                .map_or_else(|| ev.start(p), |(_, v)| *v);
            let groups = lo
                .iter()
                .zip(&hi)
                .map(|(a, b)| elasticity_of(a, b, step_ln))
                .collect();
            ParamElasticity {
                param: p,
                key: p.key().to_string(),
                value,
                groups,
            }
        })
        .collect();
    Ok((centre, out))
}

fn elasticity_of(lo: &Output, hi: &Output, h: f64) -> GroupElasticity {
    let d = |a: f64, b: f64| (b.ln() - a.ln()) / (2.0 * h);
    let rms = PerChannel::from_fn(|c| d(*lo.rms_mps2.get(c), *hi.rms_mps2.get(c)));
    let psd = PerChannel::from_fn(|c| {
        lo.psd
            .get(c)
            .iter()
            .zip(hi.psd.get(c))
            .map(|(&a, &b)| if a > 0.0 && b > 0.0 { d(a, b) } else { 0.0 })
            .collect::<Vec<f64>>()
    });
    let psd_shape = PerChannel::from_fn(|c| {
        let e = psd.get(c);
        if e.is_empty() {
            return 0.0;
        }
        let m = e.iter().sum::<f64>() / e.len() as f64;
        (e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / e.len() as f64).sqrt()
    });
    GroupElasticity {
        rms,
        psd,
        psd_shape,
    }
}

/// A parameter as the sensitivity listing names it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamInfo {
    pub key: String,
    pub symbol: String,
    pub unit: String,
    /// What it is.
    pub describe: String,
    /// The value the elasticities are taken at, in `unit`.
    pub value: f64,
}

/// One speed group of a sensitivity run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSensitivity {
    pub group: String,
    pub speed_kmh: f64,
    pub band_lo_hz: f64,
    pub band_hi_hz: f64,
    /// The PSD bins the PSD elasticities are at, Hz.
    pub freqs_hz: Vec<f64>,
    /// The simulated mean RMS at the base values, m/s^2.
    pub rms_mps2: PerChannel<f64>,
    /// One entry per parameter, in [`SensitivityRun::params`] order.
    pub elasticities: Vec<GroupElasticity>,
}

/// Elasticities of a campaign's simulated outputs to the parameters (`bogieval sensitivity`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityRun {
    /// The level the model runs at.
    pub quality: bogieval_core::config::Quality,
    /// Realisations and the first seed of the runs (the same for every run).
    pub realizations: usize,
    pub seed: u64,
    /// Step of the central differences, ln of the parameter.
    pub step_ln: f64,
    /// The recordings.
    pub files: Vec<String>,
    pub params: Vec<ParamInfo>,
    pub groups: Vec<GroupSensitivity>,
    /// Groups left out, with the reason.
    pub skipped: Vec<String>,
}

/// The elasticities of every group of `data` to `params` under `cfg`.
pub fn run(
    cfg: &bogieval_core::Config,
    data: &super::CampaignData,
    params: &[Param],
    step_ln: f64,
) -> Result<SensitivityRun, CalibrateError> {
    let ev = Evaluator::new(
        cfg,
        super::objective::targets(data),
        data.sample_rate_hz,
        data.quality,
    );
    let (centre, el) = elasticities(&ev, &[], params, step_ln)?;
    let groups = data
        .groups
        .iter()
        .zip(&centre)
        .enumerate()
        .map(|(i, (g, out))| GroupSensitivity {
            group: g.label.clone(),
            speed_kmh: g.speed_kmh,
            band_lo_hz: g.band.lo_hz,
            band_hi_hz: g.band.hi_hz,
            freqs_hz: g.freqs_hz.clone(),
            rms_mps2: out.rms_mps2,
            elasticities: el.iter().map(|pe| pe.groups[i].clone()).collect(),
        })
        .collect();
    Ok(SensitivityRun {
        quality: data.quality,
        realizations: cfg.simulation.realizations,
        seed: cfg.simulation.seed,
        step_ln,
        files: data.files.clone(),
        params: el
            .iter()
            .map(|pe| ParamInfo {
                key: pe.key.clone(),
                symbol: pe.param.symbol().to_string(),
                unit: pe.param.unit().to_string(),
                describe: pe.param.describe().to_string(),
                value: pe.value,
            })
            .collect(),
        groups,
        skipped: data.skipped.clone(),
    })
}
