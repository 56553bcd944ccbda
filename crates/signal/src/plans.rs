//! Per-thread caches of FFT plans and Hann windows: planning a length costs more than
//! transforming it once, and the pipeline transforms the same lengths for every sequence.

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::cell::RefCell;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::Arc;

thread_local! {
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
    static HANN: RefCell<HashMap<usize, Arc<Vec<f64>>>> = RefCell::new(HashMap::new());
}

/// A forward real FFT of length `n` (cached per thread by the planner).
pub fn forward(n: usize) -> Arc<dyn RealToComplex<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// An inverse real FFT of length `n` (unnormalised).
pub fn inverse(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

/// The periodic Hann window of length `n`: w[k] = 0.5 - 0.5 cos(2 pi k / n).
pub fn hann(n: usize) -> Arc<Vec<f64>> {
    HANN.with(|h| {
        h.borrow_mut()
            .entry(n)
            .or_insert_with(|| {
                Arc::new(
                    (0..n)
                        .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
                        .collect(),
                )
            })
            .clone()
    })
}
