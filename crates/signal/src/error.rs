//! Errors of the signal and segmentation code: typed, with the numbers in the message.

use thiserror::Error;

/// Something the filters, spectra or the measurement could not do, and why.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// The band's edges are not finite, not positive, or not in increasing order.
    #[error(
        "band {lo_hz}-{hi_hz} Hz is not a band: expected 0 < low edge < high edge, both finite"
    )]
    BadBand {
        /// Lower edge, Hz.
        lo_hz: f64,
        /// Upper edge, Hz.
        hi_hz: f64,
    },
    /// The band does not fit below the Nyquist frequency of the sample rate.
    #[error(
        "band {lo_hz:.4}-{hi_hz:.4} Hz does not fit in (0, {nyquist_hz} Hz), the range a \
         sample rate of {sample_rate_hz} Hz can represent; raise `filter.wavelength_min_m` \
         or use data sampled faster"
    )]
    BandOutsideNyquist {
        /// Lower edge, Hz.
        lo_hz: f64,
        /// Upper edge, Hz.
        hi_hz: f64,
        /// The sample rate the filter was asked to work at, Hz.
        sample_rate_hz: f64,
        /// Half of it, Hz.
        nyquist_hz: f64,
    },
    /// The Butterworth order is not an even number from 2 to 16.
    #[error("filter order {order}: expected an even order from 2 to 16 (`filter.order`)")]
    BadOrder {
        /// The order asked for.
        order: usize,
    },
    /// A sample rate that is not a positive finite number.
    #[error("sample rate {sample_rate_hz} Hz: expected a positive finite number")]
    BadSampleRate {
        /// The sample rate given, Hz.
        sample_rate_hz: f64,
    },
    /// A Welch estimate was asked of a signal shorter than one segment, or with a bad overlap.
    #[error(
        "Welch PSD: {len} samples with segments of {nfft} and overlap {overlap}: expected \
         nfft >= 2, at least nfft samples and 0 <= overlap < 1"
    )]
    BadWelch {
        /// Number of samples of the signal.
        len: usize,
        /// Segment length asked for.
        nfft: usize,
        /// Overlap fraction asked for.
        overlap: f64,
    },
    /// Spectra that cannot be averaged because their frequency grids differ.
    #[error("cannot average PSDs on different frequency grids ({a} and {b} bins)")]
    PsdGridMismatch {
        /// Bins of the first spectrum.
        a: usize,
        /// Bins of the mismatching spectrum.
        b: usize,
    },
    /// The recording cannot be measured as it is.
    #[error("recording `{source_name}`: {message}")]
    BadRecording {
        /// The recording's source (file name).
        source_name: String,
        /// What is wrong, with the numbers.
        message: String,
    },
}
