//! Settings of the deterministic route (DESIGN section 10): the model run over a known or
//! estimated track and compared signal against signal.
//!
//! `[deterministic]` holds how the route works (alignment, simulation lead-in, gaps, the track
//! estimate); `[comparison.deterministic]` holds the verdict's thresholds.

use super::ConfigError;
use serde::{Deserialize, Serialize};

fn invalid(key: &str, value: impl std::fmt::Display, expected: &str) -> ConfigError {
    ConfigError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(invalid(key, v, what))
    }
}

/// How the deterministic route aligns, simulates and estimates (`[deterministic]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeterministicConfig {
    /// The recording's chainage is searched this far either side of the GPS chainage for the
    /// best match of measured and simulated axle-box signals, m.
    pub alignment_window_m: f64,
    /// A credible alignment has a peak correlation of at least this.
    pub min_alignment_correlation: f64,
    /// ... and no other correlation maximum farther than `alignment_exclusion_m` from the peak
    /// above this fraction of the peak.
    pub max_alignment_sidelobe: f64,
    /// Half-width of the peak's neighbourhood in the sidelobe test, m.
    pub alignment_exclusion_m: f64,
    /// Each sequence's own offset is refined within this distance of the common one, m (0 keeps
    /// the common offset): takes up the slow drift of a GPS-integrated chainage.
    pub refine_window_m: f64,
    /// The simulation of a sequence starts this long before its filter context, from rest,
    /// with the track faded in over the first half, s.
    pub lead_in_s: f64,
    /// Gaps in the geometry up to this long are bridged by interpolation; longer ones keep
    /// every sequence that runs over them out of the comparison, m.
    pub max_bridged_gap_m: f64,
    /// Spacing of the estimated track profile, m.
    pub estimate_dx_m: f64,
    /// Length of the sections whose standard deviation is checked against the UIC limits, m.
    pub section_m: f64,
    /// The estimate is not written within this distance of the ends of each stretch of
    /// usable data (the double integration is not settled there), m.
    pub estimate_edge_m: f64,
}

impl Default for DeterministicConfig {
    fn default() -> Self {
        DeterministicConfig {
            alignment_window_m: 100.0,
            min_alignment_correlation: 0.5,
            max_alignment_sidelobe: 0.8,
            alignment_exclusion_m: 5.0,
            refine_window_m: 5.0,
            lead_in_s: 3.0,
            max_bridged_gap_m: 0.5,
            estimate_dx_m: 0.25,
            section_m: 200.0,
            estimate_edge_m: 100.0,
        }
    }
}

impl DeterministicConfig {
    /// Check every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = |s: &str| format!("deterministic.{s}");
        in_range(
            &k("alignment_window_m"),
            self.alignment_window_m,
            0.0,
            100_000.0,
            "a distance from 0 to 100000 m",
        )?;
        in_range(
            &k("min_alignment_correlation"),
            self.min_alignment_correlation,
            0.0,
            1.0,
            "a correlation from 0 to 1",
        )?;
        in_range(
            &k("max_alignment_sidelobe"),
            self.max_alignment_sidelobe,
            0.0,
            1.0,
            "a fraction of the peak from 0 to 1",
        )?;
        in_range(
            &k("alignment_exclusion_m"),
            self.alignment_exclusion_m,
            0.0,
            1000.0,
            "a distance from 0 to 1000 m",
        )?;
        in_range(
            &k("refine_window_m"),
            self.refine_window_m,
            0.0,
            1000.0,
            "a distance from 0 to 1000 m",
        )?;
        in_range(
            &k("lead_in_s"),
            self.lead_in_s,
            0.0,
            600.0,
            "a time from 0 to 600 s",
        )?;
        in_range(
            &k("max_bridged_gap_m"),
            self.max_bridged_gap_m,
            0.0,
            100.0,
            "a distance from 0 to 100 m",
        )?;
        in_range(
            &k("estimate_dx_m"),
            self.estimate_dx_m,
            0.01,
            1.0,
            "a spacing from 0.01 to 1 m (the 3 m wavelengths need 0.5 m or less)",
        )?;
        in_range(
            &k("section_m"),
            self.section_m,
            10.0,
            100_000.0,
            "a length from 10 to 100000 m",
        )?;
        in_range(
            &k("estimate_edge_m"),
            self.estimate_edge_m,
            0.0,
            10_000.0,
            "a distance from 0 to 10000 m",
        )
    }
}

/// The deterministic verdict's thresholds (`[comparison.deterministic]`): every judged sequence
/// and channel must meet both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeterministicThresholds {
    /// Lowest correlation coefficient of measured and simulated band-passed signals.
    pub min_correlation: f64,
    /// Largest |RMS deviation| of an axle-box channel, %.
    pub axle_rms_deviation_pct: f64,
    /// Largest |RMS deviation| of a frame channel, %.
    pub frame_rms_deviation_pct: f64,
}

impl Default for DeterministicThresholds {
    fn default() -> Self {
        DeterministicThresholds {
            min_correlation: 0.8,
            axle_rms_deviation_pct: 10.0,
            frame_rms_deviation_pct: 20.0,
        }
    }
}

impl DeterministicThresholds {
    /// Check every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        in_range(
            "comparison.deterministic.min_correlation",
            self.min_correlation,
            -1.0,
            1.0,
            "a correlation from -1 to 1",
        )?;
        for (key, v) in [
            (
                "comparison.deterministic.axle_rms_deviation_pct",
                self.axle_rms_deviation_pct,
            ),
            (
                "comparison.deterministic.frame_rms_deviation_pct",
                self.frame_rms_deviation_pct,
            ),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1000.0) {
                return Err(invalid(key, v, "a percentage > 0 and <= 1000"));
            }
        }
        Ok(())
    }

    /// The |RMS deviation| limit of a channel, %.
    pub fn limit_pct(&self, c: crate::channel::Channel) -> f64 {
        if c.is_axle() {
            self.axle_rms_deviation_pct
        } else {
            self.frame_rms_deviation_pct
        }
    }
}
