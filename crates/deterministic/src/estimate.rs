//! The track from the axle-boxes (`bogieval estimate-track`): the vertical level profile under
//! the recording, from its two axle-box accelerations and the model's wheel-to-track transfer.
//!
//! The wheel follows the rail, so in the 3-120 m band an axle-box acceleration is close to the
//! second time derivative of the level under its wheel; the model says how close (the track's
//! own deflection and the wheelset's dynamics, a few % at 10 Hz). Over each stretch of usable
//! data (the axle-boxes clean, GPS speed known and at least `segmentation.min_speed_kmh`):
//!
//! 1. **Inverting the model.** Both axles together: per frequency the 2 x 2 transfer
//!    `G(w)` from the level under each axle to each axle-box (`model::freq::input_phasors`;
//!    it does not depend on the speed) is inverted, `b = -w^2 G(w)^-1 a`, which turns the two
//!    accelerations into the two levels' second time derivatives. Applied as one FIR filter
//!    per matrix entry (designed on a 2 s grid, Tukey-windowed, run by FFT convolution),
//!    tapered to zero by a raised cosine from `1.5 V_max / lambda_min` to twice that, where the
//!    inverse would amplify the wheel-rail resonances and the rail corrugation.
//!    A recording that carries one axle-box only (`[channels] not_recorded`) is inverted
//!    through that axle's own transfer, `b = -w^2 a / G_cc(w)`, and step 3 takes that axle's
//!    level alone.
//! 2. **Integrating twice.** Trapezoid rule in time; before, between and after the two
//!    integrations a zero-phase 4th-order Butterworth high-pass at `V_min / (3 lambda_max)`
//!    keeps drift and the integration constants out (flat to 5e-4 over the band). Together
//!    with the taper above this is the regularisation outside the band.
//! 3. **Into chainage.** Axle 1's level at its chainage `x(t)`, axle 2's at `x(t) - 2 a_b`
//!    (it runs over the same rail a wheelbase later); on the output grid (0.25 m) the two are
//!    averaged, which halves the noise power.
//! 4. **The band.** A zero-phase 4th-order Butterworth band-pass in the chainage domain at
//!    `1 / (2 lambda_max)` and `2 / lambda_min` (240 m and 1.5 m): flat to 0.4 % over 3-120 m,
//!    nothing left far outside it. The first and last `deterministic.estimate_edge_m` of each
//!    stretch are dropped (the integrations settle there).
//!
//! Then per `deterministic.section_m` (200 m) of chainage the standard deviation of the D1 band
//! (3-25 m, the UIC / EN 13848-5 quantity) against the UIC 518 limits of the config's table,
//! and the profile's PSD against ORE B176 at QN1 and QN2.
//!
//! What it does not know: a level error common to both rails at wavelengths the axle-boxes do
//! not feel (below the band), the absolute chainage (it is the GPS chainage plus
//! `--chainage-start`), and accelerometer noise, which the double integration amplifies at the
//! long wavelengths (the figures are in the README).

use super::DeterministicError;
use bogieval_core::channel::Channel;
use bogieval_core::config::{Config, FilterConfig, FilterKind, Quality};
use bogieval_core::recording::Recording;
use bogieval_measure::segment::chainage::Chainage;
use bogieval_measure::segment::{self, quality};
use bogieval_model::BogieSystem;
use bogieval_model::freq::input_phasors;
use bogieval_model::track::TrackSpec;
use bogieval_signal::convolve::convolve_centered_add;
use bogieval_signal::interp::catmull_rom;
use bogieval_signal::{Band, BandPass, CrossSpectra, high_pass_zero_phase, welch_cross};
use nalgebra::Matrix2;
use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// The inverse is tapered from this multiple of the band top at the highest speed ...
pub const TAPER_START: f64 = 1.5;
/// ... to zero at twice that.
pub const TAPER_END: f64 = 3.0;
/// The time-domain high-pass sits at this fraction of the band bottom at the lowest speed.
pub const HIGH_PASS_FRACTION: f64 = 1.0 / 3.0;
/// Length of the inverse filter's design grid, s.
pub const FIR_S: f64 = 2.0;
/// A section needs at least this share of its length estimated to be judged.
pub const MIN_SECTION_COVERAGE: f64 = 0.9;
/// The D1 band of the section check, m.
pub const D1_M: (f64, f64) = (3.0, 25.0);

/// One stretch of data the estimate was made from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stretch {
    /// Start, s.
    pub t_start_s: f64,
    /// End, s.
    pub t_end_s: f64,
    /// Lowest and highest speed over it, km/h.
    pub speed_min_kmh: f64,
    /// See `speed_min_kmh`.
    pub speed_max_kmh: f64,
    /// The chainage written from it, m (empty when shorter than the two edges).
    pub chainage_from_m: f64,
    /// See `chainage_from_m`.
    pub chainage_to_m: f64,
}

/// One section's standard deviation against the UIC limits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionSd {
    /// Section start, m.
    pub from_m: f64,
    /// Section end, m.
    pub to_m: f64,
    /// Share of the section estimated.
    pub coverage: f64,
    /// Mean speed over it, km/h.
    pub speed_kmh: f64,
    /// Standard deviation of the level in the D1 band (3-25 m), mm.
    pub sd_d1_mm: f64,
    /// UIC class used ("120-160 km/h").
    pub class_label: String,
    /// The class's QN1 limit, mm.
    pub sigma_qn1_mm: f64,
    /// The class's QN2 limit, mm.
    pub sigma_qn2_mm: f64,
    /// `QN1` (within it), `QN2` (within QN2, beyond QN1) or `beyond QN2`.
    pub placement: String,
}

/// The profile's PSD against ORE B176.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfilePsd {
    /// Wavenumber Omega, rad/m.
    pub wavenumber_rad_per_m: Vec<f64>,
    /// The estimate's PSD in the paper's convention (sigma^2 = (1/2 pi) integral Phi dOmega),
    /// m^2/(rad/m).
    pub density_m2_per_rad_per_m: Vec<f64>,
    /// Welch segments averaged.
    pub segments: usize,
    /// Length of each segment, m.
    pub segment_m: f64,
    /// ORE B176 at the UIC sigma of QN1 and QN2 (the class of `reference_speed_kmh`).
    pub reference: Vec<ReferencePsd>,
    /// Speed whose UIC class sets the references, km/h.
    pub reference_speed_kmh: f64,
}

/// ORE B176 at one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferencePsd {
    /// The level.
    pub quality: Quality,
    /// Its UIC sigma (3-25 m), mm.
    pub sigma_mm: f64,
    /// The PSD at `wavenumber_rad_per_m`, m^2/(rad/m).
    pub density_m2_per_rad_per_m: Vec<f64>,
}

/// The estimated track.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatedTrack {
    /// The recording.
    pub recording: String,
    /// Chainage of each point, m (a uniform grid; a jump between pieces is a gap).
    pub chainage_m: Vec<f64>,
    /// Level, m.
    pub level_m: Vec<f64>,
    /// The stretches of data used.
    pub stretches: Vec<Stretch>,
    /// Per section.
    pub sections: Vec<SectionSd>,
    /// The PSD, when some piece is long enough.
    pub psd: Option<ProfilePsd>,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

/// The 2 x 2 inverse `-w^2 G^-1` (track accelerations from axle-box accelerations) on the
/// FIR design grid, tapered, as four real kernels `[[b1<-a1, b1<-a2], [b2<-a1, b2<-a2]]` of
/// length `n` with `h[0]` at index `n / 2`.
fn inverse_kernels(
    sys: &BogieSystem,
    fs: f64,
    n: usize,
    taper_hz: (f64, f64),
) -> Result<[[Vec<f64>; 2]; 2], DeterministicError> {
    let bins = n / 2 + 1;
    let (a1, a2) = (Channel::Axle1.index(), Channel::Axle2.index());
    let per_bin = |k: usize| -> Result<Matrix2<Complex64>, DeterministicError> {
        let f = k as f64 * fs / n as f64;
        let taper = taper_at(f, taper_hz);
        if k == 0 {
            return Ok(Matrix2::identity().map(|x: f64| Complex64::new(x, 0.0)));
        }
        if taper == 0.0 {
            return Ok(Matrix2::zeros());
        }
        let w = TAU * f;
        let p = input_phasors(sys, w)?;
        let g = Matrix2::new(p[a1][0], p[a1][1], p[a2][0], p[a2][1]);
        let inv = g.try_inverse().ok_or_else(|| {
            DeterministicError::Model(bogieval_model::ModelError::IllPosed {
                what: format!("the axle-box transfer is singular at {f:.2} Hz"),
                parameters: "the vehicle parameters".into(),
            })
        })?;
        Ok(inv * Complex64::new(-w * w * taper, 0.0))
    };
    let ms: Vec<Matrix2<Complex64>> = (0..bins).map(per_bin).collect::<Result<_, _>>()?;
    let mut out: [[Vec<f64>; 2]; 2] = Default::default();
    for (i, row) in out.iter_mut().enumerate() {
        for (j, o) in row.iter_mut().enumerate() {
            *o = fir_of(ms.iter().map(|m| m[(i, j)]).collect(), n);
        }
    }
    Ok(out)
}

/// The one-axle inverse `-w^2 / G_cc` (the track acceleration under axle `c` from its own
/// axle-box) for a recording that carries one axle-box only: the other axle's level reaches
/// this axle-box through the bogie frame only, whose suspension is 2 500 times softer than the
/// wheel-rail contact (k_b against k_H), so leaving it out changes the estimate by well under
/// a percent in the band (`tests/estimate_one_axle.rs` measures it against both axles').
fn inverse_kernel_one(
    sys: &BogieSystem,
    fs: f64,
    n: usize,
    taper_hz: (f64, f64),
    c: Channel,
) -> Result<Vec<f64>, DeterministicError> {
    let bins = n / 2 + 1;
    let (ci, input) = (c.index(), usize::from(c == Channel::Axle2));
    let per_bin = |k: usize| -> Result<Complex64, DeterministicError> {
        let f = k as f64 * fs / n as f64;
        let taper = taper_at(f, taper_hz);
        if k == 0 {
            return Ok(Complex64::new(1.0, 0.0));
        }
        if taper == 0.0 {
            return Ok(Complex64::new(0.0, 0.0));
        }
        let w = TAU * f;
        let g = input_phasors(sys, w)?[ci][input];
        if g.norm() == 0.0 {
            return Err(DeterministicError::Model(
                bogieval_model::ModelError::IllPosed {
                    what: format!("the axle-box transfer is zero at {f:.2} Hz"),
                    parameters: "the vehicle parameters".into(),
                },
            ));
        }
        Ok(Complex64::new(-w * w * taper, 0.0) / g)
    };
    let spec: Vec<Complex64> = (0..bins).map(per_bin).collect::<Result<_, _>>()?;
    Ok(fir_of(spec, n))
}

/// The raised-cosine taper of the inverse at `f`, Hz: 1 up to `taper_hz.0`, 0 from `.1`.
fn taper_at(f: f64, taper_hz: (f64, f64)) -> f64 {
    if f <= taper_hz.0 {
        1.0
    } else if f >= taper_hz.1 {
        0.0
    } else {
        0.5 * (1.0 + (PI * (f - taper_hz.0) / (taper_hz.1 - taper_hz.0)).cos())
    }
}

/// The real FIR kernel of length `n` (h[0] at `n / 2`, the outer half Tukey-tapered) of the
/// half spectrum `s` on the design grid.
fn fir_of(mut s: Vec<Complex64>, n: usize) -> Vec<f64> {
    let bins = n / 2 + 1;
    let mut planner = RealFftPlanner::<f64>::new();
    let inv = planner.plan_fft_inverse(n);
    s[0].im = 0.0;
    s[bins - 1].im = 0.0;
    let mut h = inv.make_output_vec();
    inv.process(&mut s, &mut h)
        .expect("buffers sized by the planner");
    // Centre h[0] at n / 2 and taper the outer half (Tukey window, flat middle half).
    let mut c = vec![0.0; n];
    for (m, v) in h.iter().enumerate() {
        let shifted = (m + n / 2) % n;
        let d = (shifted as f64 - (n / 2) as f64).abs() / (n / 2) as f64;
        let w = if d <= 0.5 {
            1.0
        } else {
            0.5 * (1.0 + (PI * (d - 0.5) / 0.5).cos())
        };
        c[shifted] = v / n as f64 * w;
    }
    c
}

/// A zero-phase 4th-order Butterworth band-pass in the chainage domain, for wavelengths
/// `lambda_min_m..lambda_max_m` on a grid of `dx_m` (the band's "Hz" are cycles per m).
fn wavelength_band_pass(
    cfg: &Config,
    lambda_min_m: f64,
    lambda_max_m: f64,
    dx_m: f64,
) -> Result<BandPass, DeterministicError> {
    let band = Band {
        lo_hz: 1.0 / lambda_max_m,
        hi_hz: 1.0 / lambda_min_m,
    };
    let butterworth = FilterConfig {
        kind: FilterKind::Butterworth,
        order: 4,
        ..cfg.filter.clone()
    };
    Ok(BandPass::with_design_rate(band, &butterworth, 1.0 / dx_m)?)
}

/// Integrate in time by the trapezoid rule (from 0 at the first sample).
fn integrate(x: &mut [f64], fs: f64) {
    let h = 0.5 / fs;
    let mut acc = 0.0;
    let mut prev = x.first().copied().unwrap_or(0.0);
    for v in x.iter_mut().skip(1) {
        let cur = *v;
        acc += h * (prev + cur);
        prev = cur;
        *v = acc;
    }
    if let Some(v) = x.first_mut() {
        *v = 0.0;
    }
}

/// The sample ranges usable for the estimate: the recorded axle-boxes clean, speed known and at least
/// `min_speed_kmh`.
fn usable_ranges(
    rec: &Recording,
    cfg: &Config,
    chainage: &Chainage,
) -> Vec<std::ops::Range<usize>> {
    let fs = rec.sample_rate_hz;
    let n = rec.len();
    let (track, _) = segment::speed::build_track(&rec.speed, &cfg.segmentation);
    let mut ok = vec![false; n];
    for p in &track.pieces {
        let a = (p.t_start_s * fs).ceil().max(0.0) as usize;
        let b = ((p.t_end_s * fs).floor() as usize + 1).min(n);
        ok[a.min(n)..b.max(a.min(n))]
            .iter_mut()
            .for_each(|v| *v = true);
    }
    for bad in quality::bad_stretches(rec, n, &cfg.segmentation) {
        ok[bad.range.start.min(n)..bad.range.end.min(n)]
            .iter_mut()
            .for_each(|v| *v = false);
    }
    let vmin = cfg.segmentation.min_speed_kmh / 3.6;
    let step = (0.1 * fs).max(1.0) as usize;
    for i in (0..n).step_by(step) {
        let t = i as f64 / fs;
        if chainage.mean_speed_mps(t, t + step as f64 / fs) < vmin {
            ok[i..(i + step).min(n)].iter_mut().for_each(|v| *v = false);
        }
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if ok[i] {
            let s = i;
            while i < n && ok[i] {
                i += 1;
            }
            out.push(s..i);
        } else {
            i += 1;
        }
    }
    out
}

/// Estimate the track under `rec` (see the module docs), with axle 1 at `chainage_start_m` at
/// the recording's first sample.
pub fn estimate_track(
    cfg: &Config,
    rec: &Recording,
    chainage_start_m: f64,
) -> Result<EstimatedTrack, DeterministicError> {
    let axles: Vec<Channel> = [Channel::Axle1, Channel::Axle2]
        .into_iter()
        .filter(|&c| rec.recorded.contains(c))
        .collect();
    if axles.is_empty() {
        return Err(DeterministicError::Recording {
            source_name: rec.source.clone(),
            message: format!(
                "the track estimate needs an axle-box channel (axle1 or axle2): the recording \
                 carries {} only",
                rec.recorded.names()
            ),
        });
    }
    let fs = rec.sample_rate_hz;
    let d = &cfg.deterministic;
    let sys = BogieSystem::new(&cfg.vehicle)?;
    let (track, _) = segment::speed::build_track(&rec.speed, &cfg.segmentation);
    let chainage = Chainage::from_speed(&track.samples, chainage_start_m)
        .ok_or(DeterministicError::NoSpeed)?;
    let (lam_min, lam_max) = (cfg.filter.wavelength_min_m, cfg.filter.wavelength_max_m);
    let dx = d.estimate_dx_m;
    let wheelbase = 2.0 * sys.a_b;
    let fir_n = ((FIR_S * fs).round() as usize).next_power_of_two();
    let chainage_band = wavelength_band_pass(cfg, 0.5 * lam_min, 2.0 * lam_max, dx)?;
    let mut out = EstimatedTrack {
        recording: rec.source.clone(),
        chainage_m: Vec::new(),
        level_m: Vec::new(),
        stretches: Vec::new(),
        sections: Vec::new(),
        psd: None,
        warnings: Vec::new(),
    };
    let mut pieces: Vec<(usize, usize)> = Vec::new();
    for r in usable_ranges(rec, cfg, &chainage) {
        let t0 = r.start as f64 / fs;
        let t1 = (r.end - 1) as f64 / fs;
        let speeds: Vec<f64> = (0..=20)
            .map(|k| {
                let t = t0 + (t1 - t0) * k as f64 / 20.0;
                chainage.mean_speed_mps(t, (t + 0.1).min(t1.max(t + 1e-3)))
            })
            .collect();
        let vmin = speeds.iter().cloned().fold(f64::INFINITY, f64::min);
        let vmax = speeds.iter().cloned().fold(0.0, f64::max);
        let (x0, x1) = (
            chainage.at(t0) + d.estimate_edge_m,
            chainage.at(t1) - wheelbase - d.estimate_edge_m,
        );
        let mut st = Stretch {
            t_start_s: t0,
            t_end_s: t1,
            speed_min_kmh: vmin * 3.6,
            speed_max_kmh: vmax * 3.6,
            chainage_from_m: x0,
            chainage_to_m: x1,
        };
        let k0 = (x0 / dx).ceil() as i64;
        let k1 = (x1 / dx).floor() as i64;
        if k1 - k0 < 2 || vmin <= 0.0 || r.len() < fir_n {
            st.chainage_to_m = st.chainage_from_m;
            out.stretches.push(st);
            continue;
        }
        let taper = (TAPER_START * vmax / lam_min, TAPER_END * vmax / lam_min);
        let taper = (taper.0.min(0.45 * fs), taper.1.min(0.5 * fs));
        let lane_of = |c: Channel| -> Vec<f64> {
            rec.accel.get(c)[r.clone()]
                .iter()
                .map(|&v| f64::from(v))
                .collect()
        };
        // Track accelerations under each recorded axle: b_i = K_i1 * a1 + K_i2 * a2 with both
        // axle-boxes, b = K * a with one; then the accelerations are dropped.
        let mut e: Vec<Vec<f64>> = if axles.len() == 2 {
            let kern = inverse_kernels(&sys, fs, fir_n, taper)?;
            let a: [Vec<f64>; 2] = [Channel::Axle1, Channel::Axle2].map(lane_of);
            kern.iter()
                .map(|kr| {
                    let mut b = vec![0.0; r.len()];
                    for (aj, kij) in a.iter().zip(kr) {
                        convolve_centered_add(aj, kij, fir_n / 2, &mut b);
                    }
                    b
                })
                .collect()
        } else {
            let kern = inverse_kernel_one(&sys, fs, fir_n, taper, axles[0])?;
            let mut b = vec![0.0; r.len()];
            convolve_centered_add(&lane_of(axles[0]), &kern, fir_n / 2, &mut b);
            vec![b]
        };
        let f_hp = HIGH_PASS_FRACTION * vmin / lam_max;
        for b in &mut e {
            high_pass_zero_phase(b, f_hp, 4, fs)?;
            integrate(b, fs);
            high_pass_zero_phase(b, f_hp, 4, fs)?;
            integrate(b, fs);
            high_pass_zero_phase(b, f_hp, 4, fs)?;
        }
        let at = |lane: &[f64], t: f64| catmull_rom(lane, t * fs - r.start as f64);
        let mut level: Vec<f64> = (k0..=k1)
            .map(|k| {
                let x = k as f64 * dx;
                let t1 = chainage.time_at(x).unwrap_or(t0);
                let t2 = chainage.time_at(x + wheelbase).unwrap_or(t0);
                match axles.as_slice() {
                    [Channel::Axle1] => at(&e[0], t1),
                    [_] => at(&e[0], t2),
                    _ => 0.5 * (at(&e[0], t1) + at(&e[1], t2)),
                }
            })
            .collect();
        chainage_band.try_apply(&mut level, 1.0 / dx)?;
        let start = out.chainage_m.len();
        out.chainage_m.extend((k0..=k1).map(|k| k as f64 * dx));
        out.level_m.extend(level);
        pieces.push((start, out.chainage_m.len()));
        out.stretches.push(st);
    }
    if pieces.is_empty() {
        return Err(DeterministicError::Recording {
            source_name: rec.source.clone(),
            message: format!(
                "no stretch of usable data long enough for the estimate: it needs its
                 axle-boxes clean, GPS speed of at least {} km/h, and more than 2 x {} m \
                 (deterministic.estimate_edge_m) of run",
                cfg.segmentation.min_speed_kmh, d.estimate_edge_m
            ),
        });
    }
    out.sections = sections(cfg, &out, &pieces, &chainage)?;
    out.psd = profile_psd(cfg, &out, &pieces, &chainage);
    if out.psd.is_none() {
        out.warnings.push(
            "no estimated piece is long enough for a PSD (256 m): the PSD plot is left out".into(),
        );
    }
    Ok(out)
}

/// Per-section standard deviation of the D1 band against the UIC limits.
fn sections(
    cfg: &Config,
    est: &EstimatedTrack,
    pieces: &[(usize, usize)],
    chainage: &Chainage,
) -> Result<Vec<SectionSd>, DeterministicError> {
    let dx = cfg.deterministic.estimate_dx_m;
    let len = cfg.deterministic.section_m;
    let d1 = wavelength_band_pass(cfg, D1_M.0, D1_M.1, dx)?;
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in pieces {
        let mut v = est.level_m[a..b].to_vec();
        d1.try_apply(&mut v, 1.0 / dx)?;
        pts.extend(est.chainage_m[a..b].iter().copied().zip(v));
    }
    let first = (pts[0].0 / len).floor() as i64;
    let last = (pts[pts.len() - 1].0 / len).floor() as i64;
    let mut out = Vec::new();
    for k in first..=last {
        let (from, to) = (k as f64 * len, (k + 1) as f64 * len);
        let vals: Vec<f64> = pts
            .iter()
            .filter(|(x, _)| *x >= from && *x < to)
            .map(|(_, v)| *v)
            .collect();
        let coverage = vals.len() as f64 * dx / len;
        if coverage < MIN_SECTION_COVERAGE {
            continue;
        }
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64).sqrt();
        let speed_kmh = match (chainage.time_at(from), chainage.time_at(to)) {
            (Some(a), Some(b)) if b > a => len / (b - a) * 3.6,
            _ => f64::NAN,
        };
        let class = cfg.track.class_for(speed_kmh);
        let (q1, q2) = (class.sigma_mm(Quality::QN1), class.sigma_mm(Quality::QN2));
        let sd_mm = sd * 1e3;
        out.push(SectionSd {
            from_m: from,
            to_m: to,
            coverage: coverage.min(1.0),
            speed_kmh,
            sd_d1_mm: sd_mm,
            class_label: cfg.track.class_label(class),
            sigma_qn1_mm: q1,
            sigma_qn2_mm: q2,
            placement: if sd_mm <= q1 {
                "QN1".into()
            } else if sd_mm <= q2 {
                "QN2".into()
            } else {
                "beyond QN2".into()
            },
        });
    }
    Ok(out)
}

/// The Welch PSD of the estimated pieces in the paper's convention, with ORE B176 at QN1 and
/// QN2 for the UIC class of the mean speed.
fn profile_psd(
    cfg: &Config,
    est: &EstimatedTrack,
    pieces: &[(usize, usize)],
    chainage: &Chainage,
) -> Option<ProfilePsd> {
    let dx = cfg.deterministic.estimate_dx_m;
    let longest = pieces.iter().map(|(a, b)| b - a).max()?;
    let want = ((512.0 / dx) as usize).next_power_of_two();
    let mut nfft = want;
    while nfft > longest {
        nfft /= 2;
    }
    if (nfft as f64) * dx < 256.0 {
        return None;
    }
    let mut pooled: Option<CrossSpectra> = None;
    for &(a, b) in pieces.iter().filter(|(a, b)| b - a >= nfft) {
        let v = &est.level_m[a..b];
        let s = welch_cross(v, v, 1.0 / dx, nfft, 0.5).ok()?;
        match &mut pooled {
            None => pooled = Some(s),
            Some(p) => p.add(&s).ok()?,
        }
    }
    let p = pooled?;
    let (lam_min, lam_max) = (cfg.filter.wavelength_min_m, cfg.filter.wavelength_max_m);
    let keep: Vec<usize> = (0..p.freqs_hz.len())
        .filter(|&k| p.freqs_hz[k] >= 0.5 / lam_max && p.freqs_hz[k] <= 2.0 / lam_min)
        .collect();
    let omega: Vec<f64> = keep.iter().map(|&k| TAU * p.freqs_hz[k]).collect();
    // One-sided density per cycle/m equals Phi(2 pi kappa) under sigma^2 = (1/2 pi) int Phi dOmega.
    let density = keep.iter().map(|&k| p.gxx[k]).collect();
    let (t0, t1) = (
        chainage.time_at(est.chainage_m[0]).unwrap_or(0.0),
        chainage
            .time_at(est.chainage_m[est.chainage_m.len() - 1])
            .unwrap_or(1.0),
    );
    let speed = chainage.mean_speed_mps(t0, t1.max(t0 + 1e-3)) * 3.6;
    let reference = Quality::ALL
        .iter()
        .filter_map(|&q| {
            let spec = TrackSpec::from_config(&cfg.track, speed, q).ok()?;
            Some(ReferencePsd {
                quality: q,
                sigma_mm: spec.sigma_uic_mm,
                density_m2_per_rad_per_m: omega.iter().map(|&w| spec.psd(w)).collect(),
            })
        })
        .collect();
    Some(ProfilePsd {
        wavenumber_rad_per_m: omega,
        density_m2_per_rad_per_m: density,
        segments: p.segments,
        segment_m: nfft as f64 * dx,
        reference,
        reference_speed_kmh: speed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_integrates_a_cosine() {
        let fs = 1000.0;
        let w = TAU * 2.0;
        let mut x: Vec<f64> = (0..5000).map(|i| (w * i as f64 / fs).cos()).collect();
        integrate(&mut x, fs);
        for i in [100usize, 2500, 4999] {
            let want = (w * i as f64 / fs).sin() / w;
            assert!((x[i] - want).abs() < 1e-5, "{i}");
        }
    }

    #[test]
    fn inverse_kernels_undo_the_axle_box_transfer_in_band() {
        let sys = BogieSystem::new(&bogieval_core::config::VehicleParams::default()).unwrap();
        let fs = 2048.0;
        let n = 4096;
        let k = inverse_kernels(&sys, fs, n, (20.0, 40.0)).unwrap();
        // At 5 Hz: sum over j of K_ij(w) G_jl(w) = -w^2 delta_il.
        let f = 5.0;
        let w = TAU * f;
        let resp = |h: &[f64]| -> Complex64 {
            h.iter()
                .enumerate()
                .map(|(m, v)| v * Complex64::from_polar(1.0, -w * (m as f64 - (n / 2) as f64) / fs))
                .sum()
        };
        let p = input_phasors(&sys, w).unwrap();
        let g = Matrix2::new(p[0][0], p[0][1], p[1][0], p[1][1]);
        let kr = Matrix2::from_fn(|i, j| resp(&k[i][j]));
        let want = Matrix2::identity() * Complex64::new(-w * w, 0.0);
        assert!((kr * g - want).norm() < 1e-3 * w * w, "{}", kr * g);
    }
}
