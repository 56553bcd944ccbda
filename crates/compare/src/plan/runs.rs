//! How many runs of another model (`validate --simulated-runs`) a group needs, so that the
//! runs' own uncertainty stays a small part of the deviation's interval.
//!
//! The simulated mean of n runs whose values scatter by s (standard deviation of ln RMS; about
//! 0.044 for 200 s runs at 117 km/h on QN2 track, falling about as 1 / sqrt(run length)) has a
//! 95 % half-width of `exp(t_(n-1, 0.975) s / sqrt(n)) - 1`, which adds to the measured side's
//! half-width h in quadrature. Below h / 3 it widens the interval by at most 5.4 %
//! (sqrt(1 + 1/9) = 1.054): the plan asks for the fewest runs that keep it there.

use crate::stats::student_t_quantile;
use serde::Serialize;

/// Largest number of runs looked at.
pub const MAX_RUNS: usize = 1000;

/// The runs a group needs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunsPlan {
    /// The runs' scatter, sd of ln RMS.
    pub spread: f64,
    /// The measured side's 95 % half-width planned for, %.
    pub measured_half_width_pct: f64,
    /// Fewest runs whose share is at most a third of it; `None` within [`MAX_RUNS`].
    pub runs: Option<usize>,
    /// The runs' 95 % half-width at that number, %.
    pub runs_half_width_pct: Option<f64>,
}

/// The runs' 95 % half-width, %, for `n` runs scattering by `spread` (sd of ln).
pub fn runs_half_width_pct(spread: f64, n: usize) -> f64 {
    let t = student_t_quantile(0.975, (n - 1) as f64);
    100.0 * ((t * spread / (n as f64).sqrt()).exp() - 1.0)
}

/// Fewest runs (at least 2) whose half-width is at most a third of `measured_half_width_pct`.
pub fn runs_needed(spread: f64, measured_half_width_pct: f64) -> RunsPlan {
    let limit = measured_half_width_pct / 3.0;
    let runs = (2..=MAX_RUNS).find(|&n| runs_half_width_pct(spread, n) <= limit);
    RunsPlan {
        spread,
        measured_half_width_pct,
        runs,
        runs_half_width_pct: runs.map(|n| runs_half_width_pct(spread, n)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worked_numbers_of_the_readme() {
        // s = 0.044: 8 runs for a 12 % measured half-width, 14 for 8 %.
        let p = runs_needed(0.044, 12.0);
        assert_eq!(p.runs, Some(8));
        assert!(
            (p.runs_half_width_pct.unwrap() - 3.75).abs() < 0.01,
            "{p:?}"
        );
        assert!(runs_half_width_pct(0.044, 7) > 4.0);
        let p = runs_needed(0.044, 8.0);
        assert_eq!(p.runs, Some(14));
        assert!((runs_half_width_pct(0.044, 2) - 48.0).abs() < 1.0);
    }

    #[test]
    fn more_scatter_needs_more_runs_and_none_is_said_when_out_of_reach() {
        let a = runs_needed(0.05, 10.0).runs.unwrap();
        let b = runs_needed(0.10, 10.0).runs.unwrap();
        assert!(b > 3 * a, "{a} {b}");
        assert_eq!(runs_needed(5.0, 0.1).runs, None);
    }
}
