//! The frame / axle-box transmissibility: measured by the H1 estimator with its coherence,
//! against the model's analytic one.
//!
//! Input x = the axle-box acceleration, output y = the frame acceleration above the same axle
//! (frame1 / axle1, frame2 / axle2). Measured: Welch cross spectra of each sequence's
//! unfiltered 20 s window (segments as the pipeline's PSDs: 4 s, half overlap), pooled over a
//! speed group's sequences, `H1 = G_xy / G_xx`, coherence `|G_xy|^2 / (G_xx G_yy)`. The
//! analytic one: both outputs are responses to the one track, axle 2 a wheelbase later, so the
//! ratio of their phasors `T = H_frame(w) / H_axle(w)` at the group's speed
//! (`model::freq::output_phasors`) is what H1 estimates when the model is right and the
//! signals are clean. It needs no track: it checks the suspension between the axle-box and
//! the frame on its own.
//!
//! Against another model's file (`validate --simulated`) the model's curve is the H1 of its own
//! outputs over the same windows, pooled alike.
//!
//! The summary figure `magnitude_deviation_pct` is the RMS over the band's bins with coherence
//! of at least [`MIN_COHERENCE`] of `100 (|H1| / |T| - 1)`.

use bogieval_core::channel::Channel;
use bogieval_model::BogieSystem;
use bogieval_model::freq::output_phasors;
use bogieval_signal::{Band, CrossSpectra};
use rustfft::num_complex::Complex64;
use serde::Serialize;

/// Bins with a lower coherence do not enter the summary deviation.
pub const MIN_COHERENCE: f64 = 0.9;

/// Highest frequency kept, as a multiple of the band's top.
pub const KEEP_ABOVE_BAND: f64 = 1.5;

/// The axle-box / frame pairs.
pub const PAIRS: [(Channel, Channel); 2] = [
    (Channel::Axle1, Channel::Frame1),
    (Channel::Axle2, Channel::Frame2),
];

/// The transmissibility of one pair in one speed group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transmissibility {
    /// The speed group.
    pub group: String,
    /// The group's mean speed, km/h.
    pub speed_kmh: f64,
    /// Input channel (axle-box).
    pub input: Channel,
    /// Output channel (frame).
    pub output: Channel,
    /// The comparison band at this speed, Hz.
    pub band: Band,
    /// Welch segments pooled.
    pub segments: usize,
    /// Bin frequencies, Hz (from the first bin above 0 up to 1.5 x the band top).
    pub freq_hz: Vec<f64>,
    /// |H1|, (m/s^2)/(m/s^2).
    pub measured_magnitude: Vec<f64>,
    /// Phase of H1, degrees.
    pub measured_phase_deg: Vec<f64>,
    /// Coherence, 0..1.
    pub coherence: Vec<f64>,
    /// |T| of the model.
    pub model_magnitude: Vec<f64>,
    /// Phase of T, degrees.
    pub model_phase_deg: Vec<f64>,
    /// Bins in the band with coherence >= [`MIN_COHERENCE`].
    pub bins_used: usize,
    /// RMS of 100 (|H1| / |T| - 1) over those bins, % (NaN when there are none).
    pub magnitude_deviation_pct: f64,
}

/// Measured against model for one pooled pair.
pub fn transmissibility(
    sys: &BogieSystem,
    group: &str,
    speed_kmh: f64,
    band: Band,
    (input, output): (Channel, Channel),
    pooled: &CrossSpectra,
) -> Transmissibility {
    let v = speed_kmh / 3.6;
    let tau = 2.0 * sys.a_b / v;
    let model = |_: usize, f: f64| {
        output_phasors(sys, std::f64::consts::TAU * f, tau)
            .map(|h| h[output.index()] / h[input.index()])
            .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
    };
    build(group, speed_kmh, band, (input, output), pooled, &model)
}

/// Measured against another model's simulated signals (`validate --simulated`): the model's
/// curve is the H1 of its own outputs, pooled over the same windows (`simulated`, the same
/// bins), since a file gives the responses and not the model's frequency response.
pub fn transmissibility_against(
    group: &str,
    speed_kmh: f64,
    band: Band,
    pair: (Channel, Channel),
    pooled: &CrossSpectra,
    simulated: &CrossSpectra,
) -> Transmissibility {
    let h = simulated.h1();
    let model = |k: usize, _: f64| {
        h.get(k)
            .copied()
            .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
    };
    build(group, speed_kmh, band, pair, pooled, &model)
}

/// The measured H1 of `pooled` against `model(bin, f)`.
fn build(
    group: &str,
    speed_kmh: f64,
    band: Band,
    (input, output): (Channel, Channel),
    pooled: &CrossSpectra,
    model: &dyn Fn(usize, f64) -> Complex64,
) -> Transmissibility {
    let h1 = pooled.h1();
    let coh = pooled.coherence();
    let keep: Vec<usize> = (0..pooled.freqs_hz.len())
        .filter(|&k| pooled.freqs_hz[k] > 0.0 && pooled.freqs_hz[k] <= KEEP_ABOVE_BAND * band.hi_hz)
        .collect();
    let mut t = Transmissibility {
        group: group.to_string(),
        speed_kmh,
        input,
        output,
        band,
        segments: pooled.segments,
        freq_hz: Vec::with_capacity(keep.len()),
        measured_magnitude: Vec::with_capacity(keep.len()),
        measured_phase_deg: Vec::with_capacity(keep.len()),
        coherence: Vec::with_capacity(keep.len()),
        model_magnitude: Vec::with_capacity(keep.len()),
        model_phase_deg: Vec::with_capacity(keep.len()),
        bins_used: 0,
        magnitude_deviation_pct: f64::NAN,
    };
    let mut sq = 0.0;
    for k in keep {
        let f = pooled.freqs_hz[k];
        let model = model(k, f);
        t.freq_hz.push(f);
        t.measured_magnitude.push(h1[k].norm());
        t.measured_phase_deg.push(h1[k].arg().to_degrees());
        t.coherence.push(coh[k]);
        t.model_magnitude.push(model.norm());
        t.model_phase_deg.push(model.arg().to_degrees());
        if f >= band.lo_hz && f <= band.hi_hz && coh[k] >= MIN_COHERENCE {
            let d = 100.0 * (h1[k].norm() / model.norm() - 1.0);
            if d.is_finite() {
                sq += d * d;
                t.bins_used += 1;
            }
        }
    }
    if t.bins_used > 0 {
        t.magnitude_deviation_pct = (sq / t.bins_used as f64).sqrt();
    }
    t
}
