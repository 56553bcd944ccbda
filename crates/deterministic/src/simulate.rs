//! The model run over a track profile along a trajectory, in the time domain.
//!
//! Axle 1 sees `eta(x(t))` and axle 2 `eta(x(t) - 2 a_b)` ([`bogieval_model::drive::axle_inputs`],
//! as the fixtures are driven), sampled at the output rate; the exact discretisation integrates
//! the unchanged LTI model at the internal rate (`simulation.internal_rate_hz` rounded to a
//! whole multiple of the output rate), the input between output samples being their 4-point
//! cubic interpolant with the hold correction ([`bogieval_model::exact::simulate_cubic`]: the
//! same as evaluating the track at the internal rate to 1e-5 on the axle RMS, for an eighth of
//! the track evaluations). The speed varies as the trajectory `x(t)` says: the recording's GPS
//! chainage over each sequence, or a constant speed for `simulate --track-geometry`.
//!
//! A run covers output samples `i0..i0 + n` (sample i at `t = i / fs`) and starts
//! `deterministic.lead_in_s` earlier from rest, with the track faded in by a smoothstep over
//! the first half of the lead-in, so that the start transient (the slowest mode, bogie bounce,
//! decays with a time constant of about 0.15 s) is gone when the span begins. Before the
//! profile's start and past its end the level is held (the lead-in may run there; the span
//! itself is checked against the profile by the caller).

use super::profile::{Profile, span_m};
use bogieval_core::channel::PerChannel;
use bogieval_core::config::Config;
use bogieval_model::{BogieSystem, ModelError};

/// The smoothstep `3 s^2 - 2 s^3` on [0, 1].
fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// The internal rate for output rate `fs`: `simulation.internal_rate_hz` rounded to a whole
/// multiple of `fs`, and the multiple.
pub fn internal_rate(cfg: &Config, fs: f64) -> (f64, usize) {
    let d = (cfg.simulation.internal_rate_hz / fs).round().max(1.0) as usize;
    (fs * d as f64, d)
}

/// Axle 1's chainage at `n` instants `t0_s + i / rate_hz`, m.
pub type Trajectory<'a> = dyn Fn(f64, f64, usize) -> Vec<f64> + Sync + 'a;

/// The four outputs (m/s^2) at output samples `i0..i0 + n` of a run at output rate `fs` along
/// the trajectory `positions` over `profile`.
pub fn simulate_span(
    cfg: &Config,
    sys: &BogieSystem,
    profile: &Profile,
    positions: &Trajectory,
    fs: f64,
    i0: usize,
    n: usize,
) -> Result<PerChannel<Vec<f64>>, ModelError> {
    let (_, d) = internal_rate(cfg, fs);
    let n_lead = (cfg.deterministic.lead_in_s * fs).round() as usize;
    // One more input sample than outputs: it closes the last interval.
    let n_in = n_lead + n + 1;
    let t0 = (i0 as f64 - n_lead as f64) / fs;
    let x = positions(t0, fs, n_in);
    let (mut eta1, mut eta2) =
        bogieval_model::drive::axle_inputs_at(&x, &|x| profile.level_m(x), sys.a_b * 2.0);
    let n_fade = (n_lead / 2).max(1);
    if n_lead > 0 {
        for i in 0..n_fade.min(n_in) {
            let w = smoothstep(i as f64 / n_fade as f64);
            eta1[i] *= w;
            eta2[i] *= w;
        }
    }
    let mut out = bogieval_model::exact::simulate_cubic(sys, &eta1, &eta2, fs, d)?;
    for v in [
        &mut out.axle1,
        &mut out.axle2,
        &mut out.frame1,
        &mut out.frame2,
    ] {
        v.drain(..n_lead.min(v.len()));
        v.truncate(n);
    }
    Ok(out)
}

/// A run at constant `speed_kmh` over `profile` (`simulate --track-geometry`), axle 1 from
/// chainage `from_m` to `to_m`, plus `margin_s` of run on each side where the profile allows
/// (for a filter's start-up), at the config's output rate. The series covers the margins;
/// `window` is the requested stretch. `eta1`/`eta2` are the levels under the axles at the
/// output samples.
pub fn constant_speed_run(
    cfg: &Config,
    sys: &BogieSystem,
    profile: &Profile,
    speed_kmh: f64,
    (from_m, to_m): (f64, f64),
    margin_s: f64,
) -> Result<bogieval_model::RunSeries, super::DeterministicError> {
    let bad = |m: String| super::DeterministicError::Geometry(m);
    if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
        return Err(bad(format!("speed {speed_kmh} km/h: expected a speed > 0")));
    }
    let v = speed_kmh / 3.6;
    let fs = cfg.simulation.output_rate_hz;
    let lo = (profile.x0_m + 2.0 * sys.a_b).max(from_m - v * margin_s);
    let hi = profile.end_m().min(to_m + v * margin_s);
    if !(from_m >= profile.x0_m + 2.0 * sys.a_b && to_m <= profile.end_m() && from_m < to_m) {
        return Err(bad(format!(
            "run {}: both axles must stay on the geometry ({}, axle 2 a wheelbase of {} m \
             behind axle 1)",
            span_m(from_m, to_m, 1),
            span_m(profile.x0_m, profile.end_m(), 1),
            2.0 * sys.a_b
        )));
    }
    if let Err(why) = profile.check_covers(lo - 2.0 * sys.a_b, hi) {
        return Err(bad(format!("the run {why}")));
    }
    let n = ((hi - lo) / v * fs).floor() as usize + 1;
    let positions =
        |t0: f64, r: f64, m: usize| (0..m).map(|k| lo + v * (t0 + k as f64 / r)).collect();
    let out = simulate_span(cfg, sys, profile, &positions, fs, 0, n)?;
    let x: Vec<f64> = positions(0.0, fs, n);
    let i0 = ((from_m - lo) / v * fs).ceil() as usize;
    let i1 = (((to_m - lo) / v * fs).floor() as usize + 1).min(n);
    Ok(bogieval_model::RunSeries {
        rate_hz: fs,
        eta1: x.iter().map(|&x| profile.level_m(x)).collect(),
        eta2: x
            .iter()
            .map(|&x| profile.level_m(x - 2.0 * sys.a_b))
            .collect(),
        out,
        window: (i0, i1),
    })
}

/// The simulated side of a sequence: where it is known, and its four outputs along an aligned
/// trajectory. Both routes compare every sequence against one of these; today it is
/// [`ModelOverGeometry`] (the model run over the geometry), and simulated signals read from a
/// file could stand in for it without touching the route.
pub trait Simulated: Sync {
    /// `Ok` when the simulated side is known for axle 1 from `from_m` to `to_m` (chainage, m,
    /// aligned), else why not (a sentence that follows "its filter context").
    fn covers(&self, from_m: f64, to_m: f64) -> Result<(), String>;

    /// Whether a sequence whose axles run from `from_m` to `to_m` (GPS chainage, m, before
    /// alignment) lies on the simulated side's stretch of line, and so enters the alignment.
    fn on_line(&self, from_m: f64, to_m: f64) -> bool;

    /// The band-passed axle-box signals (axle1, axle2) on a sequence's extended alignment
    /// grid ([`super::align::extended_grid`]).
    fn alignment_signals(
        &self,
        inp: &super::align::AlignInput,
        filter: &bogieval_signal::BandPass,
        l_max: usize,
        pad: usize,
    ) -> [Vec<f64>; 2];

    /// The four outputs (m/s^2) at output samples `i0..i0 + n` at rate `fs`, axle 1 along
    /// `positions` (aligned chainage).
    fn span(
        &self,
        positions: &Trajectory,
        fs: f64,
        i0: usize,
        n: usize,
    ) -> Result<PerChannel<Vec<f64>>, super::DeterministicError>;
}

/// The model run over a geometry ([`simulate_span`]).
pub struct ModelOverGeometry<'a> {
    /// The simulation and deterministic settings.
    pub cfg: &'a Config,
    /// The bogie.
    pub sys: &'a BogieSystem,
    /// The geometry.
    pub profile: &'a Profile,
}

impl Simulated for ModelOverGeometry<'_> {
    fn covers(&self, from_m: f64, to_m: f64) -> Result<(), String> {
        self.profile.check_covers(from_m, to_m)
    }

    fn on_line(&self, from_m: f64, to_m: f64) -> bool {
        from_m >= self.profile.x0_m && to_m <= self.profile.end_m()
    }

    fn alignment_signals(
        &self,
        inp: &super::align::AlignInput,
        filter: &bogieval_signal::BandPass,
        l_max: usize,
        pad: usize,
    ) -> [Vec<f64>; 2] {
        super::align::model_signals(inp, self.profile, self.sys, filter, l_max, pad)
    }

    fn span(
        &self,
        positions: &Trajectory,
        fs: f64,
        i0: usize,
        n: usize,
    ) -> Result<PerChannel<Vec<f64>>, super::DeterministicError> {
        Ok(simulate_span(
            self.cfg,
            self.sys,
            self.profile,
            positions,
            fs,
            i0,
            n,
        )?)
    }
}
