//! Signal processing: the measurement band, band-pass filters, RMS and spectra.
//!
//! Owns: filters and spectra, in whatever unit the samples have. Must not import any bogieval
//! crate but `bogieval-core` (its filter config): it knows nothing of files, models or verdicts.
//!
//! The band for a run at speed V is the band of track wavelengths the model synthesises,
//! seen at that speed: f = V / lambda, so [V / lambda_max, V / lambda_min]
//! (0.27-10.83 Hz at 117 km/h for 3-120 m).
//!
//! Conventions: frequencies in Hz, sample rates in Hz, accelerations in whatever unit the
//! input has (m/s^2 in bogieval). [`BandPass`] (module [`filter`]) is the zero-phase measurement
//! filter; its `power_gain` is |F|^2 of the complete forward-backward filter, the factor on a
//! power spectrum. [`rms`] is taken about zero. [`psd::welch`] gives a one-sided density whose
//! integral over 0..fs/2 is the variance (see [`psd`]).

mod butterworth;
pub mod convolve;
pub mod csd;
mod error;
pub mod filter;
pub mod interp;
mod plans;
pub mod psd;
mod rms;

pub use butterworth::section_qs;
pub use csd::{CrossSpectra, welch_cross};
pub use error::SignalError;
pub use filter::{BandPass, DEFAULT_DESIGN_RATE_HZ, check_band, high_pass_zero_phase};
pub use psd::{Psd, welch};
pub use rms::{rms, rms_f32, rms_lanes};

use serde::{Deserialize, Serialize};

/// A frequency band, Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Lower edge, Hz.
    pub lo_hz: f64,
    /// Upper edge, Hz.
    pub hi_hz: f64,
}

impl Band {
    /// The band of track wavelengths `wavelength_min_m..wavelength_max_m` at `speed_kmh`.
    pub fn for_speed(speed_kmh: f64, wavelength_min_m: f64, wavelength_max_m: f64) -> Band {
        let v_mps = speed_kmh / 3.6;
        Band {
            lo_hz: v_mps / wavelength_max_m,
            hi_hz: v_mps / wavelength_min_m,
        }
    }
}

/// The measurement filter as seen by whatever must measure like a recording (the model
/// measures simulated runs through the same filter as the recordings).
pub trait BandFilter: Send + Sync {
    /// The band the filter was designed for.
    fn band(&self) -> Band;
    /// Power gain |F(f)|^2 of the complete zero-phase filter (forward and backward pass
    /// together) at `f_hz`: the factor that multiplies a power spectrum.
    fn power_gain(&self, f_hz: f64) -> f64;
    /// Filter `x`, sampled at `sample_rate_hz`, in place and with zero phase.
    fn apply(&self, x: &mut [f64], sample_rate_hz: f64);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_bands() {
        let b = Band::for_speed(117.0, 3.0, 120.0);
        assert!((b.lo_hz - 0.2708).abs() < 1e-4 && (b.hi_hz - 10.833).abs() < 1e-3);
        let b = Band::for_speed(137.0, 3.0, 120.0);
        assert!((b.lo_hz - 0.3171).abs() < 1e-4 && (b.hi_hz - 12.685).abs() < 1e-3);
    }
}
