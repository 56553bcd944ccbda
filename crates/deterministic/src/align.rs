//! Finding where the recording ran on the geometry: the offset between the GPS chainage and
//! the geometry's chainage that best matches measured and simulated axle-box signals.
//!
//! Everything happens on a chainage grid of [`STEP_M`] (axle 1's position). For each sequence:
//! - measured: its two band-passed axle-box signals, read at the times axle 1 passes each grid
//!   point of its window (linear interpolation between samples, much finer than the grid);
//! - simulated: the model's axle-box response to the geometry around it, in the frequency
//!   domain at the sequence's mean speed V: the level's FFT times the output phasors
//!   `H_c(2 pi V kappa)` (axle 2 a wheelbase later, `model::freq::output_phasors`) times the
//!   measurement filter's amplitude, over the window plus the search range plus two longest
//!   wavelengths each side (so the FFT's wrap stays outside).
//!
//! For each offset `d` on the grid within +-`deterministic.alignment_window_m` the normalised
//! correlation is `rho(d) = sum m s(d) / sqrt(sum m^2 sum s(d)^2)`, the sums over both axles
//! and every sequence (one common offset), and per sequence alone for the refinement. The peak
//! is located between grid points by a parabola through its three neighbours.
//!
//! **Credible** (else the comparison is refused): the peak correlation is at least
//! `deterministic.min_alignment_correlation` (0.5); no other local maximum farther than
//! `deterministic.alignment_exclusion_m` (5 m) from the peak exceeds
//! `deterministic.max_alignment_sidelobe` (0.8) times the peak (the match is unique, not one of
//! several similar ones); and the peak is not at the edge of the search window (the true offset
//! could lie beyond it). Measured on fixtures: the right track peaks above 0.99 with sidelobes
//! below 0.2 of it; a track of another seed peaks near 0.1 (`tests/deterministic_route.rs`).

use super::profile::Profile;
use bogieval_core::channel::Channel;
use bogieval_model::BogieSystem;
use bogieval_model::freq::output_phasors;
use bogieval_signal::{BandFilter, BandPass};
use realfft::RealFftPlanner;
use rustfft::num_complex::Complex64;
use serde::Serialize;

/// Spacing of the alignment grid, m: a twelfth of the shortest (3 m) wavelength.
pub const STEP_M: f64 = 0.25;

/// One sequence's part of the alignment.
#[derive(Debug, Clone)]
pub struct AlignInput {
    /// Its mean speed over the window, m/s.
    pub speed_mps: f64,
    /// GPS chainage of axle 1 at the first grid point, m.
    pub x_start_m: f64,
    /// Band-passed axle1 and axle2 at grid points `x_start_m + j STEP_M`, m/s^2.
    pub measured: [Vec<f64>; 2],
}

/// The correlation sums of one sequence over the lags `-l_max..=l_max`.
#[derive(Debug, Clone)]
pub struct SequenceSums {
    /// `sum m s(d)` per lag.
    pub cross: Vec<f64>,
    /// `sum m^2`.
    pub measured_energy: f64,
    /// `sum s(d)^2` per lag.
    pub simulated_energy: Vec<f64>,
}

impl SequenceSums {
    /// Normalised correlation per lag.
    pub fn correlation(&self) -> Vec<f64> {
        self.cross
            .iter()
            .zip(&self.simulated_energy)
            .map(|(c, e)| normalised(*c, self.measured_energy, *e))
            .collect()
    }
}

fn normalised(cross: f64, em: f64, es: f64) -> f64 {
    let d = (em * es).sqrt();
    if d > 0.0 { cross / d } else { 0.0 }
}

/// The simulated axle-box signals of one sequence on its extended grid, and the sums.
pub fn sequence_sums(
    inp: &AlignInput,
    profile: &Profile,
    sys: &BogieSystem,
    filter: &BandPass,
    l_max: usize,
    pad: usize,
) -> SequenceSums {
    let sims = model_signals(inp, profile, sys, filter, l_max, pad);
    sums(inp, &sims, l_max, pad)
}

/// The extended grid of a sequence's alignment: its first chainage, m, and its number of
/// points (the window, the search range and `pad` points each side).
pub fn extended_grid(inp: &AlignInput, l_max: usize, pad: usize) -> (f64, usize) {
    let n = inp.measured[0].len();
    let ext = l_max + pad;
    (inp.x_start_m - ext as f64 * STEP_M, n + 2 * ext)
}

/// The model's band-passed axle-box response to the geometry on a sequence's extended grid
/// ([`extended_grid`]), in the frequency domain at the sequence's mean speed.
pub fn model_signals(
    inp: &AlignInput,
    profile: &Profile,
    sys: &BogieSystem,
    filter: &BandPass,
    l_max: usize,
    pad: usize,
) -> [Vec<f64>; 2] {
    let (x_first, total) = extended_grid(inp, l_max, pad);
    let m = total.next_power_of_two().max(2);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(m);
    let inv = planner.plan_fft_inverse(m);
    let mut level = fwd.make_input_vec();
    for (j, e) in level.iter_mut().take(total).enumerate() {
        *e = profile.level_m(x_first + j as f64 * STEP_M);
    }
    let mean = level[..total].iter().sum::<f64>() / total as f64;
    level[..total].iter_mut().for_each(|e| *e -= mean);
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut level, &mut spec)
        .expect("buffers sized by the planner");
    let v = inp.speed_mps;
    let tau = 2.0 * sys.a_b / v;
    let mut out: [Vec<Complex64>; 2] = [spec.clone(), spec];
    let bins = out[0].len();
    for k in 0..bins {
        let f = v * k as f64 / (m as f64 * STEP_M);
        let g = if k == 0 {
            0.0
        } else {
            filter.power_gain(f).max(0.0).sqrt()
        };
        let h = if g > 1e-9 {
            output_phasors(sys, std::f64::consts::TAU * f, tau).ok()
        } else {
            None
        };
        for (c, o) in out.iter_mut().enumerate() {
            let ch = [Channel::Axle1, Channel::Axle2][c];
            o[k] = match h {
                Some(h) => o[k] * h[ch.index()] * (g / m as f64),
                None => Complex64::new(0.0, 0.0),
            };
        }
    }
    out.map(|mut o| inverse(&*inv, &mut o, total))
}

/// The real signal of the half spectrum `spec` (its DC and Nyquist bins made real, as a real
/// signal's are), its first `total` points.
fn inverse(
    inv: &dyn realfft::ComplexToReal<f64>,
    spec: &mut [Complex64],
    total: usize,
) -> Vec<f64> {
    spec[0].im = 0.0;
    if let Some(last) = spec.last_mut() {
        last.im = 0.0;
    }
    let mut s = inv.make_output_vec();
    inv.process(spec, &mut s)
        .expect("buffers sized by the planner");
    s.truncate(total);
    s
}

/// Signals already on a sequence's extended grid (`total` points from its first chainage),
/// band-passed there in the frequency domain by `filter`'s amplitude at the sequence's mean
/// speed (zero phase, as the measured side's forward-backward filter): another model's
/// axle-box outputs read along the line.
pub fn band_passed_on_grid(
    inp: &AlignInput,
    filter: &BandPass,
    signals: [Vec<f64>; 2],
) -> [Vec<f64>; 2] {
    let total = signals[0].len();
    let m = total.next_power_of_two().max(2);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(m);
    let inv = planner.plan_fft_inverse(m);
    let v = inp.speed_mps;
    signals.map(|sig| {
        let mut buf = fwd.make_input_vec();
        let mean = sig.iter().sum::<f64>() / total as f64;
        for (b, x) in buf.iter_mut().zip(&sig) {
            *b = x - mean;
        }
        let mut spec = fwd.make_output_vec();
        fwd.process(&mut buf, &mut spec)
            .expect("buffers sized by the planner");
        for (k, z) in spec.iter_mut().enumerate() {
            let f = v * k as f64 / (m as f64 * STEP_M);
            let g = if k == 0 {
                0.0
            } else {
                filter.power_gain(f).max(0.0).sqrt()
            };
            *z *= g / m as f64;
        }
        inverse(&*inv, &mut spec, total)
    })
}

/// The correlation sums of a sequence's measured axle-box signals against simulated ones on
/// its extended grid ([`extended_grid`]), over the lags `-l_max..=l_max`.
pub fn sums(inp: &AlignInput, sims: &[Vec<f64>; 2], l_max: usize, pad: usize) -> SequenceSums {
    let n = inp.measured[0].len();
    let lags = 2 * l_max + 1;
    let mut cross = vec![0.0; lags];
    let mut es = vec![0.0; lags];
    let mut em = 0.0;
    for (mc, s) in inp.measured.iter().zip(sims) {
        em += mc.iter().map(|v| v * v).sum::<f64>();
        // Prefix sums of s^2 for the sliding energy.
        let mut cum = vec![0.0; s.len() + 1];
        for (i, v) in s.iter().enumerate() {
            cum[i + 1] = cum[i] + v * v;
        }
        for li in 0..lags {
            // Lag d = (li - l_max) STEP_M: grid point j of the window meets s[j + li + pad].
            let o = li + pad;
            cross[li] += mc.iter().zip(&s[o..o + n]).map(|(a, b)| a * b).sum::<f64>();
            es[li] += cum[o + n] - cum[o];
        }
    }
    SequenceSums {
        cross,
        measured_energy: em,
        simulated_energy: es,
    }
}

/// The peak of a correlation curve on the lag grid within `lo..=hi`: `(index, offset of the
/// parabola's vertex from it in lags (-0.5..0.5), the vertex's value)`.
pub fn peak(rho: &[f64], lo: usize, hi: usize) -> (usize, f64, f64) {
    let (mut best, mut bv) = (lo, f64::NEG_INFINITY);
    for (i, &r) in rho.iter().enumerate().take(hi + 1).skip(lo) {
        if r > bv {
            (best, bv) = (i, r);
        }
    }
    if best > 0 && best + 1 < rho.len() {
        let (a, b, c) = (rho[best - 1], rho[best], rho[best + 1]);
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            let frac = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
            return (best, frac, b - 0.5 * den * frac * frac);
        }
    }
    (best, 0.0, bv)
}

/// The alignment of a recording on a geometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alignment {
    /// Chainage of the recording's first sample before alignment (`--chainage-start`), m.
    pub chainage_start_m: f64,
    /// Search range either side of the GPS chainage, m.
    pub window_m: f64,
    /// Grid of the search, m.
    pub step_m: f64,
    /// The offset found: true chainage = GPS chainage + this, m.
    pub offset_m: f64,
    /// Correlation at the peak (both axle-boxes, every sequence used).
    pub peak_correlation: f64,
    /// The lowest peak correlation a credible alignment may have.
    pub min_peak_correlation: f64,
    /// The highest other local maximum beyond the exclusion distance.
    pub sidelobe_correlation: f64,
    /// Sequences whose axle-box signals entered the search.
    pub sequences_used: usize,
    /// Whether the alignment is credible (see the module docs).
    pub credible: bool,
    /// Why not, when it is not.
    pub reason: Option<String>,
    /// The correlation against the offset (for the plot), m and unitless.
    pub curve_offset_m: Vec<f64>,
    /// See `curve_offset_m`.
    pub curve_correlation: Vec<f64>,
}

/// The credibility thresholds.
pub struct Credibility {
    /// Lowest peak correlation.
    pub min_correlation: f64,
    /// Highest sidelobe as a fraction of the peak.
    pub max_sidelobe: f64,
    /// Half-width of the peak in the sidelobe test, m.
    pub exclusion_m: f64,
}

/// The sums of every sequence used, added one sequence at a time (in time order): what the
/// common offset needs, whatever the recording's length (`2 (2 l_max + 1) + 1` numbers). The
/// streamed route adds each sequence's sums as its data are complete and drops them; the
/// refinement recomputes a sequence's own sums when it is compared.
#[derive(Debug, Clone)]
pub struct SumsTotal {
    cross: Vec<f64>,
    simulated_energy: Vec<f64>,
    measured_energy: f64,
    count: usize,
}

impl SumsTotal {
    /// Nothing added yet, over the lags `-l_max..=l_max`.
    pub fn new(l_max: usize) -> SumsTotal {
        SumsTotal {
            cross: vec![0.0; 2 * l_max + 1],
            simulated_energy: vec![0.0; 2 * l_max + 1],
            measured_energy: 0.0,
            count: 0,
        }
    }

    /// Add one sequence's sums.
    pub fn add(&mut self, s: &SequenceSums) {
        self.measured_energy += s.measured_energy;
        for i in 0..self.cross.len() {
            self.cross[i] += s.cross[i];
            self.simulated_energy[i] += s.simulated_energy[i];
        }
        self.count += 1;
    }

    /// Sequences added.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The alignment from the sums added (see [`combine`]).
    pub fn alignment(
        &self,
        l_max: usize,
        chainage_start_m: f64,
        window_m: f64,
        crit: &Credibility,
    ) -> Alignment {
        alignment_of(self, l_max, chainage_start_m, window_m, crit)
    }
}

/// Combine the sequences' sums into one alignment.
pub fn combine(
    sums: &[SequenceSums],
    l_max: usize,
    chainage_start_m: f64,
    window_m: f64,
    crit: &Credibility,
) -> Alignment {
    let mut total = SumsTotal::new(l_max);
    for s in sums {
        total.add(s);
    }
    total.alignment(l_max, chainage_start_m, window_m, crit)
}

fn alignment_of(
    total: &SumsTotal,
    l_max: usize,
    chainage_start_m: f64,
    window_m: f64,
    crit: &Credibility,
) -> Alignment {
    let lags = 2 * l_max + 1;
    let (cross, es, em) = (&total.cross, &total.simulated_energy, total.measured_energy);
    let rho: Vec<f64> = (0..lags).map(|i| normalised(cross[i], em, es[i])).collect();
    let curve_offset_m: Vec<f64> = (0..lags)
        .map(|i| (i as f64 - l_max as f64) * STEP_M)
        .collect();
    let mut a = Alignment {
        chainage_start_m,
        window_m,
        step_m: STEP_M,
        offset_m: 0.0,
        peak_correlation: 0.0,
        min_peak_correlation: crit.min_correlation,
        sidelobe_correlation: 0.0,
        sequences_used: total.count,
        credible: false,
        reason: None,
        curve_offset_m,
        curve_correlation: rho.clone(),
    };
    if total.count == 0 || em <= 0.0 {
        a.reason = Some(
            "no sequence's axle-box signals lie on the geometry (check --chainage-start and \
             the geometry's chainage range)"
                .into(),
        );
        return a;
    }
    let (i, frac, v) = peak(&rho, 0, lags - 1);
    a.offset_m = (i as f64 + frac - l_max as f64) * STEP_M;
    a.peak_correlation = v;
    let excl = (crit.exclusion_m / STEP_M).ceil() as usize;
    a.sidelobe_correlation = (1..lags.saturating_sub(1))
        .filter(|&k| k.abs_diff(i) > excl && rho[k] >= rho[k - 1] && rho[k] >= rho[k + 1])
        .map(|k| rho[k])
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0);
    let at_edge = i <= 1 || i + 2 >= lags;
    a.reason = if v < crit.min_correlation {
        Some(format!(
            "the best correlation of measured and simulated axle-box signals is {v:.3} at {:+.2} \
             m, below the {} a credible alignment needs",
            a.offset_m, crit.min_correlation
        ))
    } else if a.sidelobe_correlation > crit.max_sidelobe * v {
        Some(format!(
            "the peak correlation {v:.3} at {:+.2} m is not unique: another peak more than {} m \
             away reaches {:.3} (limit {} of the peak)",
            a.offset_m, crit.exclusion_m, a.sidelobe_correlation, crit.max_sidelobe
        ))
    } else if at_edge {
        Some(format!(
            "the best match ({v:.3}) lies at the edge of the +-{window_m} m search window, at \
             {:+.2} m: the true offset may lie beyond it (widen \
             deterministic.alignment_window_m or correct --chainage-start)",
            a.offset_m
        ))
    } else {
        None
    };
    a.credible = a.reason.is_none();
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabolic_peak_between_grid_points() {
        // Samples of 1 - (x - 3.3)^2 at integers: the peak at 3.3.
        let rho: Vec<f64> = (0..8).map(|i| 1.0 - (i as f64 - 3.3).powi(2)).collect();
        let (i, frac, v) = peak(&rho, 0, 7);
        assert_eq!(i, 3);
        assert!((i as f64 + frac - 3.3).abs() < 1e-12);
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }

    fn sums(curve: &[f64]) -> SequenceSums {
        SequenceSums {
            cross: curve.to_vec(),
            measured_energy: 1.0,
            simulated_energy: vec![1.0; curve.len()],
        }
    }

    #[test]
    fn credibility_rules() {
        let crit = Credibility {
            min_correlation: 0.5,
            max_sidelobe: 0.8,
            exclusion_m: 5.0,
        };
        let l_max = 40;
        let mut c: Vec<f64> = (0..81).map(|i| 0.1 * ((i as f64) * 0.7).sin()).collect();
        c[50] = 0.95;
        let a = combine(&[sums(&c)], l_max, 0.0, 10.0, &crit);
        assert!(a.credible, "{:?}", a.reason);
        assert!((a.offset_m - 2.5).abs() < 0.2, "{}", a.offset_m);
        // Too low.
        c[50] = 0.3;
        let a = combine(&[sums(&c)], l_max, 0.0, 10.0, &crit);
        assert!(!a.credible && a.reason.unwrap().contains("below the 0.5"));
        // Not unique.
        c[50] = 0.9;
        c[10] = 0.85;
        let a = combine(&[sums(&c)], l_max, 0.0, 10.0, &crit);
        assert!(!a.credible && a.reason.unwrap().contains("not unique"));
        // At the edge.
        c[10] = 0.0;
        c[50] = 0.0;
        c[80] = 0.9;
        let a = combine(&[sums(&c)], l_max, 0.0, 10.0, &crit);
        assert!(
            !a.credible && a.reason.as_deref().unwrap().contains("edge"),
            "{:?}",
            a
        );
        let a = combine(&[], l_max, 0.0, 10.0, &crit);
        assert!(!a.credible && a.reason.unwrap().contains("no sequence"));
    }
}
