//! The fit: named parameters adjusted so the model's RMS and PSD shapes match the campaign's,
//! by Levenberg-Marquardt (the `levenberg-marquardt` crate, MINPACK's algorithm) on the
//! whitened residuals of [`super::objective`].
//!
//! # Coordinates and bounds
//! Parameters are fitted in ln of their value, so every step is a ratio and a value can never
//! turn negative. Bounds `[lo, hi]` (default 0.2x-5x of the start, [`Bounds::around`]) are kept
//! by fitting `u` with `ln p = m + s tanh(u)` (`m`, `s` the middle and half-width of
//! `[ln lo, ln hi]`): the optimiser is unconstrained and the bound is never crossed. The
//! Jacobian is taken by central differences in ln p ([`super::sensitivity`], common random
//! numbers) and carried to `u` by the chain rule.
//!
//! # Identifiability
//! Before fitting, each parameter's column of the whitened Jacobian at the start says how far
//! the residuals move, in standard errors, per unit of ln p. A parameter that would move them
//! by fewer than [`MIN_RANGE_EFFECT`] standard errors (in norm) across its whole range, about
//! the width of its 95 % interval were it fitted alone, does not move the outputs in the band
//! beyond the measurement's noise: it is reported as not identifiable and held at its start,
//! not fitted to noise. The same is asked of the parameters together (the linearised joint
//! interval against the range, dropping the worst and asking again), which catches a parameter
//! whose effect another one mimics. After the fit, pairs whose estimates correlate beyond
//! [`MAX_CORRELATION`] are named: the data cannot separate them.
//!
//! # Uncertainty
//! At the fitted point, with the whitened Jacobian `J` (in ln p), the covariance of ln p is
//! `s^2 (J^T J)^-1`, `s^2 = max(1, chi^2 / (m - n))` (m residuals, n parameters: a fit worse
//! than the measured spread explains widens the intervals accordingly). The 95 % interval is
//! `ln p -/+ t(0.975, m - n) sd`, back in the key's unit, so it is a ratio interval around the
//! value. The correlation matrix is the normalised covariance.

use super::CalibrateError;
use super::data::CampaignData;
use super::evaluate::Evaluator;
use super::objective::{GroupFit, Objective, targets};
use super::params::{Bounds, Param};
use super::sensitivity::{DEFAULT_STEP_LN, central_runs};
use bogieval_compare::student_t_quantile;
use bogieval_core::config::Config;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::DMatrix;
use nalgebra034 as na34;
use serde::Serialize;
use std::cell::RefCell;

/// A parameter moving the whitened residuals by less than this (norm, in standard errors)
/// across its whole range is not identifiable: about 2 x 1.96, the width its 95 % interval
/// would have if it alone were fitted, in units of its ln range.
pub const MIN_RANGE_EFFECT: f64 = 4.0;
/// |correlation| above which two fitted parameters are reported as not separable.
pub const MAX_CORRELATION: f64 = 0.95;
/// chi^2 the optimiser is shown at a parameter set the model refuses (at least 100 times the
/// start's).
pub const PENALTY_CHI2: f64 = 1e12;
/// Most residual evaluations per fitted parameter (plus one) the optimiser may use.
pub const PATIENCE: usize = 60;

/// What to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The parameters to fit, in the order given.
    pub params: Vec<Param>,
    /// Bounds given for some of them (the others get [`Bounds::around`] their start).
    pub bounds: Vec<(Param, Bounds)>,
    /// Step of the central differences in ln p.
    pub step_ln: f64,
}

impl FitOptions {
    /// Refuse options that do not fit together (before any file is read).
    pub fn check(&self) -> Result<(), CalibrateError> {
        for (p, _) in &self.bounds {
            if !self.params.contains(p) {
                return Err(CalibrateError::Usage(format!(
                    "--bounds names `{}`, which --params does not fit",
                    p.key()
                )));
            }
        }
        Ok(())
    }

    /// Fit `params` with default bounds and step.
    pub fn new(params: Vec<Param>) -> FitOptions {
        FitOptions {
            params,
            bounds: Vec::new(),
            step_ln: DEFAULT_STEP_LN,
        }
    }
}

/// What became of one requested parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Outcome {
    /// Fitted, with its 95 % interval.
    Fitted {
        /// The fitted value, the key's unit.
        value: f64,
        /// 95 % interval, the key's unit.
        ci95: [f64; 2],
        /// Standard error of ln value (about the relative standard error).
        se_ln: f64,
        /// True when the fit ended within 0.1 % of a bound (the data want it beyond).
        at_bound: bool,
    },
    /// Held at its start: it does not move the outputs in the band enough to be fitted.
    NotIdentifiable {
        /// Why, with the numbers.
        reason: String,
    },
}

/// One requested parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedParam {
    pub param: Param,
    pub key: String,
    pub symbol: String,
    pub unit: String,
    /// The config's value, where the fit started.
    pub start: f64,
    pub bounds: Bounds,
    /// Norm of its whitened Jacobian column at the start times ln(hi / lo): how far it can move
    /// the fit across its range, in standard errors.
    pub range_effect: f64,
    pub outcome: Outcome,
}

impl FittedParam {
    /// The value the fitted config holds: the fitted one, else the start.
    pub fn value(&self) -> f64 {
        match self.outcome {
            Outcome::Fitted { value, .. } => value,
            Outcome::NotIdentifiable { .. } => self.start,
        }
    }
}

/// One residual evaluation of the optimiser.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryPoint {
    /// 1-based evaluation number.
    pub evaluation: usize,
    /// chi^2 at the point.
    pub chi2: f64,
    /// The fitted parameters' values there, in [`FitResult::fitted_keys`] order.
    pub values: Vec<f64>,
    /// Whether it was the best point so far.
    pub improved: bool,
}

/// What a fit compared with and how the model was run: every number traces back to these.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSetup {
    /// The recordings used.
    pub files: Vec<String>,
    /// The level the model ran at, its realisations and first seed (the same every run).
    pub quality: bogieval_core::config::Quality,
    pub realizations: usize,
    pub seed: u64,
    /// Step of the central differences of the Jacobian, ln of the parameter.
    pub step_ln: f64,
    /// The groups compared: label, speed, sequences, PSD bins.
    pub groups: Vec<SetupGroup>,
    /// Groups left out, with the reason.
    pub skipped: Vec<String>,
}

/// One compared group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetupGroup {
    pub group: String,
    pub speed_kmh: f64,
    pub n_sequences: usize,
    pub band_lo_hz: f64,
    pub band_hi_hz: f64,
    pub psd_bins: usize,
}

/// The outcome of a calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitResult {
    /// What was compared, and how the model was run.
    pub setup: FitSetup,
    /// Every requested parameter, in the order given.
    pub params: Vec<FittedParam>,
    /// The keys of the fitted ones (not the unidentifiable), in order.
    pub fitted_keys: Vec<String>,
    /// Correlation matrix of the fitted ones' estimates, in `fitted_keys` order.
    pub correlation: Vec<Vec<f64>>,
    /// chi^2 at the start and at the fit.
    pub chi2_start: f64,
    pub chi2_fit: f64,
    /// Number of residuals and degrees of freedom (residuals less fitted parameters).
    pub residuals: usize,
    pub dof: usize,
    /// The factor s^2 = max(1, chi^2 / dof) applied to the covariance.
    pub variance_factor: f64,
    /// The comparison before (start) and after (fitted values).
    pub before: Vec<GroupFit>,
    pub after: Vec<GroupFit>,
    /// Every residual evaluation of the optimiser.
    pub history: Vec<HistoryPoint>,
    /// How the optimiser stopped.
    pub termination: String,
    /// Whether that counts as converged.
    pub converged: bool,
    /// Things the user must know: parameters the data cannot separate, values at a bound.
    pub warnings: Vec<String>,
    /// When `track.amplitude_scale` was fitted: the campaign's equivalent track per group.
    pub equivalent_track: Vec<EquivalentTrackFit>,
}

/// The fitted track amplitude as an equivalent isolated-defect amplitude, beside the ratio
/// estimate `validate` gives (`eta_eq = eta_adm measured / simulated`, mean over the channels,
/// at the start values: it holds the vehicle at its start, the fit does not).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EquivalentTrackFit {
    pub group: String,
    /// UIC speed class of the group ("120-160 km/h").
    pub class_label: String,
    /// UIC eta_adm of the reference level in that class, mm.
    pub eta_adm_mm: f64,
    /// Fitted amplitude factor times eta_adm, mm, with its 95 % interval.
    pub eta_eq_fit_mm: f64,
    pub eta_eq_fit_ci95_mm: [f64; 2],
    /// The ratio estimate at the start, mm.
    pub eta_eq_ratio_start_mm: f64,
}

impl FitResult {
    /// The (parameter, value) pairs the fitted config holds, for every requested parameter.
    pub fn values(&self) -> Vec<(Param, f64)> {
        self.params.iter().map(|p| (p.param, p.value())).collect()
    }

    /// `cfg` with the fitted values set.
    pub fn config(&self, cfg: &Config) -> Config {
        let mut out = cfg.clone();
        for (p, v) in self.values() {
            p.set(&mut out, v);
        }
        out
    }
}

/// Offset of the optimiser's coordinate: MINPACK sizes its first trust region by the norm of
/// the start, which would be nil for a start in the middle of its bounds (u = 0).
const U_OFFSET: f64 = 1.0;

/// Bounds in ln p and the tanh map onto them.
#[derive(Debug, Clone, Copy)]
struct Map {
    mid: f64,
    half: f64,
}

impl Map {
    fn new(b: Bounds) -> Map {
        let (l, h) = (b.lo.ln(), b.hi.ln());
        Map {
            mid: 0.5 * (l + h),
            half: 0.5 * (h - l),
        }
    }
    fn ln_p(&self, u: f64) -> f64 {
        self.mid + self.half * (u - U_OFFSET).tanh()
    }
    fn u(&self, ln_p: f64) -> f64 {
        // Keep the start strictly inside, so atanh stays finite.
        let t = ((ln_p - self.mid) / self.half).clamp(-0.999_999, 0.999_999);
        t.atanh() + U_OFFSET
    }
    fn dln_du(&self, u: f64) -> f64 {
        self.half * (1.0 - (u - U_OFFSET).tanh().powi(2))
    }
}

/// The whitened Jacobian in ln p of `params` at `at`, one column per parameter.
fn jacobian(
    ev: &Evaluator,
    obj: &Objective,
    at: &[(Param, f64)],
    params: &[Param],
    step_ln: f64,
) -> Result<DMatrix<f64>, CalibrateError> {
    let runs = central_runs(ev, at, params, step_ln)?;
    let m = obj.len();
    let mut j = DMatrix::zeros(m, params.len());
    for (col, [lo, hi]) in runs.iter().enumerate() {
        let (rl, rh) = (obj.residuals(lo), obj.residuals(hi));
        for i in 0..m {
            j[(i, col)] = (rh[i] - rl[i]) / (2.0 * step_ln);
        }
    }
    Ok(j)
}

struct Problem<'a> {
    ev: &'a Evaluator,
    obj: &'a Objective<'a>,
    params: Vec<Param>,
    maps: Vec<Map>,
    step_ln: f64,
    u: na34::DVector<f64>,
    history: RefCell<Vec<HistoryPoint>>,
    error: RefCell<Option<CalibrateError>>,
    /// Residuals returned where the model refuses a trial point: far worse than the start.
    penalty: Vec<f64>,
    /// Why trial points were refused.
    refused: RefCell<Vec<String>>,
}

impl Problem<'_> {
    fn values_at(&self, u: &na34::DVector<f64>) -> Vec<(Param, f64)> {
        self.params
            .iter()
            .zip(&self.maps)
            .zip(u.iter())
            .map(|((&p, m), &ui)| (p, m.ln_p(ui).exp()))
            .collect()
    }

    fn fail<T>(&self, e: CalibrateError) -> Option<T> {
        self.error.borrow_mut().get_or_insert(e);
        None
    }
}

impl LeastSquaresProblem<f64, na34::Dyn, na34::Dyn> for Problem<'_> {
    type ResidualStorage = na34::storage::Owned<f64, na34::Dyn>;
    type JacobianStorage = na34::storage::Owned<f64, na34::Dyn, na34::Dyn>;
    type ParameterStorage = na34::storage::Owned<f64, na34::Dyn>;

    fn set_params(&mut self, u: &na34::DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> na34::DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<na34::DVector<f64>> {
        let values = self.values_at(&self.u);
        let evaluated = self.ev.eval(&values).map(|out| self.obj.residuals(&out));
        let r = match evaluated {
            Ok(r) if r.iter().all(|x| x.is_finite()) => r,
            // A parameter set the model refuses (or that gives no finite misfit) counts as a
            // very poor fit, so the optimiser steps back instead of stopping.
            other => {
                let why = match other {
                    Err(e) => e.to_string(),
                    Ok(_) => "the misfit is not finite".into(),
                };
                self.refused.borrow_mut().push(why);
                self.penalty.clone()
            }
        };
        let chi2: f64 = r.iter().map(|x| x * x).sum();
        let mut h = self.history.borrow_mut();
        let improved = h.iter().all(|p| chi2 < p.chi2);
        let evaluation = h.len() + 1;
        h.push(HistoryPoint {
            evaluation,
            chi2,
            values: values.iter().map(|v| v.1).collect(),
            improved,
        });
        Some(na34::DVector::from_vec(r))
    }

    fn jacobian(&self) -> Option<na34::DMatrix<f64>> {
        let values = self.values_at(&self.u);
        let j = match jacobian(self.ev, self.obj, &values, &self.params, self.step_ln) {
            Ok(j) => j,
            Err(e) => return self.fail(e),
        };
        let mut ju = na34::DMatrix::zeros(j.nrows(), j.ncols());
        for c in 0..j.ncols() {
            let d = self.maps[c].dln_du(self.u[c]);
            for r in 0..j.nrows() {
                ju[(r, c)] = j[(r, c)] * d;
            }
        }
        Some(ju)
    }
}

/// Fit `opts.params` of `cfg` to `data` (see the module docs).
pub fn fit(
    cfg: &Config,
    data: &CampaignData,
    opts: &FitOptions,
) -> Result<FitResult, CalibrateError> {
    opts.check()?;
    let ev = Evaluator::new(cfg, targets(data), data.sample_rate_hz, data.quality);
    let start_out = ev.eval(&[])?;
    let mc: Vec<f64> = start_out.iter().map(|o| o.mc_rel_se).collect();
    let obj = Objective::new(data, &mc)?;
    let start_values: Vec<(Param, f64)> = opts.params.iter().map(|&p| (p, ev.start(p))).collect();
    let mut entries = Vec::with_capacity(opts.params.len());
    for &(p, v) in &start_values {
        if !(v.is_finite() && v > 0.0) {
            return Err(CalibrateError::Usage(format!(
                "`{}` is {v} in the config: a fit works on ratios and needs a positive start",
                p.key()
            )));
        }
        let b = opts
            .bounds
            .iter()
            .find(|(q, _)| *q == p)
            .map_or_else(|| Bounds::around(v), |(_, b)| *b);
        if !(b.lo < v && v < b.hi) {
            return Err(CalibrateError::Usage(format!(
                "`{}` starts at {v} {}, outside its bounds {}..{}: the start must lie inside",
                p.key(),
                p.unit(),
                b.lo,
                b.hi
            )));
        }
        entries.push((p, v, b));
    }

    // Screen: how far can each parameter move the residuals across its range, alone and
    // together with the others?
    let j0 = jacobian(&ev, &obj, &[], &opts.params, opts.step_ln)?;
    let effects: Vec<f64> = entries
        .iter()
        .enumerate()
        .map(|(i, e)| j0.column(i).norm() * (e.2.hi / e.2.lo).ln())
        .collect();
    let joint = joint_screen(&j0, &entries, &effects);
    let mut fitted: Vec<usize> = Vec::new();
    let mut params_out: Vec<FittedParam> = Vec::new();
    for (i, &(p, v, b)) in entries.iter().enumerate() {
        let effect = effects[i];
        let range = format!("{}..{} {}", fmt_g(b.lo), fmt_g(b.hi), p.unit());
        let outcome = if effect < MIN_RANGE_EFFECT {
            Outcome::NotIdentifiable {
                reason: format!(
                    "changing it anywhere in {range} moves the compared RMS and PSD shapes by \
                     {effect:.2} standard errors of the measurement (at least \
                     {MIN_RANGE_EFFECT} are needed to narrow it within its range): the data in \
                     the band cannot pin it down; kept at {}",
                    fmt_g(v)
                ),
            }
        } else if let Some(others) = &joint[i] {
            Outcome::NotIdentifiable {
                reason: format!(
                    "it moves the fit by {effect:.1} standard errors across {range}, but in \
                     the same way as {others}: together its 95 % interval would span its whole \
                     range; kept at {}",
                    fmt_g(v)
                ),
            }
        } else {
            fitted.push(i);
            // Filled in after the fit.
            Outcome::Fitted {
                value: v,
                ci95: [v, v],
                se_ln: 0.0,
                at_bound: false,
            }
        };
        params_out.push(FittedParam {
            param: p,
            key: p.key().to_string(),
            symbol: p.symbol().to_string(),
            unit: p.unit().to_string(),
            start: v,
            bounds: b,
            range_effect: effect,
            outcome,
        });
    }
    let chi2_start = obj.chi2(&start_out);
    let fit_params: Vec<Param> = fitted.iter().map(|&i| entries[i].0).collect();
    let maps: Vec<Map> = fitted.iter().map(|&i| Map::new(entries[i].2)).collect();
    let u0: Vec<f64> = fitted
        .iter()
        .zip(&maps)
        .map(|(&i, m)| m.u(entries[i].1.ln()))
        .collect();

    let mut warnings = Vec::new();
    if cfg.simulation.method != bogieval_core::config::Method::Freq {
        warnings.push(format!(
            "the fit ran the frequency-domain solver; the config's simulation.method = \
             \"{}\", which validate will use with the fitted file, agrees with it within about \
             1 % on RMS",
            cfg.simulation.method.name()
        ));
    }
    let (values, termination, converged, history) = if fit_params.is_empty() {
        (Vec::new(), "nothing to fit".to_string(), true, Vec::new())
    } else {
        let problem = Problem {
            ev: &ev,
            obj: &obj,
            params: fit_params.clone(),
            maps: maps.clone(),
            step_ln: opts.step_ln,
            u: na34::DVector::from_vec(u0),
            history: RefCell::new(Vec::new()),
            error: RefCell::new(None),
            penalty: {
                let r0 = obj.residuals(&start_out);
                let c0: f64 = r0.iter().map(|x| x * x).sum();
                let f = (PENALTY_CHI2.max(100.0 * c0) / c0.max(f64::MIN_POSITIVE)).sqrt();
                r0.iter().map(|x| x * f).collect()
            },
            refused: RefCell::new(Vec::new()),
        };
        let (problem, report) = LevenbergMarquardt::new()
            .with_ftol(1e-10)
            .with_xtol(1e-10)
            .with_gtol(1e-10)
            .with_patience(PATIENCE)
            .with_stepbound(1.0)
            .minimize(problem);
        if let Some(e) = problem.error.borrow_mut().take() {
            return Err(e);
        }
        let refused = problem.refused.borrow();
        if let Some(first) = refused.first() {
            warnings.push(format!(
                "the model refused {} trial point(s) of the optimiser, which stepped back from \
                 them; the first: {first}",
                refused.len()
            ));
        }
        drop(refused);
        let values: Vec<(Param, f64)> = problem.values_at(&problem.u);
        (
            values,
            format!("{:?}", report.termination),
            report.termination.was_successful(),
            problem.history.into_inner(),
        )
    };
    if !converged {
        warnings.push(format!(
            "the optimiser stopped without converging ({termination}) after {} evaluations: \
             the values are the best found, not a minimum",
            history.len()
        ));
    }

    // Uncertainty at the fitted point.
    let fit_out = ev.eval(&values)?;
    let chi2_fit = obj.chi2(&fit_out);
    let m = obj.n_informative();
    let n = fit_params.len();
    let dof = m.saturating_sub(n).max(1);
    let variance_factor = (chi2_fit / dof as f64).max(1.0);
    let mut correlation: Vec<Vec<f64>> = Vec::new();
    if n > 0 {
        let j = jacobian(&ev, &obj, &values, &fit_params, opts.step_ln)?;
        let jtj = j.transpose() * &j;
        let cov = jtj
            .clone()
            .pseudo_inverse(1e-12 * jtj.norm())
            .map_err(|e| CalibrateError::NoData(format!("J^T J cannot be inverted: {e}")))?
            * variance_factor;
        let t = student_t_quantile(0.975, dof as f64);
        for (k, &i) in fitted.iter().enumerate() {
            let (p, _, b) = entries[i];
            let value = values[k].1;
            let se = cov[(k, k)].max(0.0).sqrt();
            let at_bound = value <= b.lo * 1.001 || value >= b.hi / 1.001;
            if at_bound {
                warnings.push(format!(
                    "`{}` ended at the edge of its bounds {}..{} {}: the data want it beyond \
                     them (widen --bounds, or look for what else is wrong)",
                    p.key(),
                    fmt_g(b.lo),
                    fmt_g(b.hi),
                    p.unit()
                ));
            }
            params_out[i].outcome = Outcome::Fitted {
                value,
                ci95: [value * (-t * se).exp(), value * (t * se).exp()],
                se_ln: se,
                at_bound,
            };
        }
        correlation = (0..n)
            .map(|a| {
                (0..n)
                    .map(|b| {
                        let d = (cov[(a, a)] * cov[(b, b)]).sqrt();
                        if d > 0.0 { cov[(a, b)] / d } else { 0.0 }
                    })
                    .collect()
            })
            .collect();
        for a in 0..n {
            for b in a + 1..n {
                let r: f64 = correlation[a][b];
                if r.abs() > MAX_CORRELATION {
                    warnings.push(format!(
                        "the data cannot separate `{}` and `{}`: their estimates correlate at \
                         {r:+.3}, so the campaign fixes a combination of them, not each one; \
                         fix one of them (leave it out of --params) or add speeds or channels \
                         that tell them apart",
                        fit_params[a].key(),
                        fit_params[b].key()
                    ));
                }
            }
        }
    }
    for p in &params_out {
        if let Outcome::NotIdentifiable { reason } = &p.outcome {
            warnings.push(format!("`{}` is not identifiable: {reason}", p.key));
        }
    }

    let equivalent_track = equivalent(cfg, data, &params_out, &obj.summary(&start_out));
    let setup = FitSetup {
        files: data.files.clone(),
        quality: data.quality,
        realizations: cfg.simulation.realizations,
        seed: cfg.simulation.seed,
        step_ln: opts.step_ln,
        groups: data
            .groups
            .iter()
            .map(|g| SetupGroup {
                group: g.label.clone(),
                speed_kmh: g.speed_kmh,
                n_sequences: g.rms.axle1.n,
                band_lo_hz: g.band.lo_hz,
                band_hi_hz: g.band.hi_hz,
                psd_bins: g.shape.len(),
            })
            .collect(),
        skipped: data.skipped.clone(),
    };
    Ok(FitResult {
        setup,
        equivalent_track,
        fitted_keys: fit_params.iter().map(|p| p.key().to_string()).collect(),
        params: params_out,
        correlation,
        chi2_start,
        chi2_fit,
        residuals: m,
        dof,
        variance_factor,
        before: obj.summary(&start_out),
        after: obj.summary(&fit_out),
        history,
        termination,
        converged,
        warnings,
    })
}

/// The equivalent track per group when the amplitude factor was fitted (empty otherwise).
fn equivalent(
    cfg: &Config,
    data: &CampaignData,
    params: &[FittedParam],
    before: &[GroupFit],
) -> Vec<EquivalentTrackFit> {
    let Some((a, ci)) = params.iter().find_map(|p| match p.outcome {
        Outcome::Fitted { value, ci95, .. } if p.param == Param::AmplitudeScale => {
            Some((value, ci95))
        }
        _ => None,
    }) else {
        return Vec::new();
    };
    let start_a = cfg.track.amplitude_scale;
    data.groups
        .iter()
        .zip(before)
        .map(|(g, b)| {
            let class = cfg.track.class_for(g.speed_kmh);
            let eta = class.peak_mm(data.quality);
            let ratio = b
                .channels
                .iter()
                .map(|c| c.measured_mps2 / c.simulated_mps2)
                .sum::<f64>()
                / b.channels.len() as f64;
            EquivalentTrackFit {
                group: g.label.clone(),
                class_label: cfg.track.class_label(class),
                eta_adm_mm: eta,
                eta_eq_fit_mm: a * eta,
                eta_eq_fit_ci95_mm: [ci[0] * eta, ci[1] * eta],
                eta_eq_ratio_start_mm: start_a * eta * ratio,
            }
        })
        .collect()
}

/// The joint screen at the start: with `J^T J` of the parameters that pass the single screen,
/// a parameter whose linearised 95 % interval (2 x 1.96 sd of ln p) would exceed its ln range
/// is not identifiable together with the others; the worst is dropped and the rest checked
/// again. `Some(names)` for each one dropped: the parameters it is most correlated with.
fn joint_screen(
    j0: &DMatrix<f64>,
    entries: &[(Param, f64, Bounds)],
    effects: &[f64],
) -> Vec<Option<String>> {
    let mut out = vec![None; entries.len()];
    let mut keep: Vec<usize> = (0..entries.len())
        .filter(|&i| effects[i] >= MIN_RANGE_EFFECT)
        .collect();
    while keep.len() > 1 {
        let j = DMatrix::from_fn(j0.nrows(), keep.len(), |r, c| j0[(r, keep[c])]);
        let jtj = j.transpose() * &j;
        let Ok(cov) = jtj.clone().pseudo_inverse(1e-12 * jtj.norm()) else {
            break;
        };
        // Width of the 95 % interval relative to the range, per kept parameter.
        let width = |k: usize| {
            let (_, _, b) = entries[keep[k]];
            2.0 * 1.96 * cov[(k, k)].max(0.0).sqrt() / (b.hi / b.lo).ln()
        };
        let worst = (0..keep.len())
            .max_by(|a, b| width(*a).total_cmp(&width(*b)))
            .expect("non-empty");
        if width(worst) <= 1.0 {
            break;
        }
        let corr = |a: usize, b: usize| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt();
        let mut partners: Vec<(usize, f64)> = (0..keep.len())
            .filter(|&k| k != worst)
            .map(|k| (k, corr(worst, k)))
            .collect();
        partners.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let names: Vec<String> = partners
            .iter()
            .take(2)
            .map(|(k, r)| format!("`{}` (correlation {r:+.2})", entries[keep[*k]].0.key()))
            .collect();
        out[keep[worst]] = Some(names.join(" and "));
        keep.remove(worst);
    }
    out
}

/// A number with 6 significant digits, trailing zeros dropped (`616000`, `801299`, `1.02084`);
/// exponent form beyond 1e7 and below 1e-3 (`1.5e9`).
pub fn fmt_g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() >= 1e7 || v.abs() < 1e-3 {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').expect("exponent form");
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let decimals = (5 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_map_stays_inside_and_inverts() {
        let m = Map::new(Bounds { lo: 2.0, hi: 50.0 });
        for ln_p in [1.0, 2.0, 3.5] {
            assert!((m.ln_p(m.u(ln_p)) - ln_p).abs() < 1e-12);
        }
        for u in [-40.0, -3.0, 0.0, 3.0, 40.0] {
            let p = m.ln_p(u).exp();
            assert!(
                (2.0 * (1.0 - 1e-12)..=50.0 * (1.0 + 1e-12)).contains(&p),
                "{p}"
            );
        }
        // d ln p / du by a difference.
        let (u, h) = (0.7, 1e-6);
        let fd = (m.ln_p(u + h) - m.ln_p(u - h)) / (2.0 * h);
        assert!((fd - m.dln_du(u)).abs() < 1e-8);
    }

    #[test]
    fn short_numbers() {
        assert_eq!(fmt_g(616000.0), "616000");
        assert_eq!(fmt_g(801299.2484823485), "801299");
        assert_eq!(fmt_g(6333.172637906065), "6333.17");
        assert_eq!(fmt_g(1.0208427949024166), "1.02084");
        assert_eq!(fmt_g(1.5e9), "1.5e9");
        assert_eq!(fmt_g(3.2965623782e7), "3.29656e7");
        assert_eq!(fmt_g(0.2), "0.2");
    }
}
