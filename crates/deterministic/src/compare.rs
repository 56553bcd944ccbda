//! Signal against signal: the per-sequence metrics and the deterministic verdict.
//!
//! For each sequence and channel, over the sequence's 20 s window of the band-passed signals
//! (measured and simulated filtered alike, each over the same context):
//! - correlation: Pearson's coefficient `sum (m - m_mean)(s - s_mean) / sqrt(sum (m - m_mean)^2
//!   sum (s - s_mean)^2)`;
//! - RMS deviation: `100 (RMS_sim - RMS_measured) / RMS_measured`, %, RMS about zero as the
//!   pipeline takes it.
//!
//! The verdict (`[comparison.deterministic]`): pass when every judged channel of every
//! compared sequence has a correlation of at least `min_correlation` (0.8) and an |RMS
//! deviation| within its limit (axle-box 10 %, frame 20 %); fail otherwise. On a track
//! estimated from the same recording's axle-boxes only the frame channels are judged: the
//! axle-boxes made the track.

use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::DeterministicThresholds;
use bogieval_signal::rms;
use serde::Serialize;

/// Pearson's correlation coefficient of two equally long signals (0 when either is constant).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return f64::NAN;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a[..n].iter().zip(&b[..n]) {
        let (p, q) = (x - ma, y - mb);
        sab += p * q;
        saa += p * p;
        sbb += q * q;
    }
    let d = (saa * sbb).sqrt();
    if d > 0.0 { sab / d } else { 0.0 }
}

/// One channel of one sequence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelMetrics {
    /// Correlation coefficient of the band-passed measured and simulated signals.
    pub correlation: f64,
    /// RMS of the band-passed measurement over the window, m/s^2.
    pub rms_measured_mps2: f64,
    /// RMS of the band-passed simulation over the window, m/s^2.
    pub rms_simulated_mps2: f64,
    /// 100 (simulated - measured) / measured, %.
    pub rms_deviation_pct: f64,
    /// The |RMS deviation| limit of the channel, %.
    pub limit_pct: f64,
    /// Whether this channel counts for the verdict.
    pub judged: bool,
    /// Whether it meets both thresholds (also computed when not judged).
    pub passed: bool,
}

/// The metrics of one channel's window.
pub fn channel_metrics(
    measured: &[f64],
    simulated: &[f64],
    channel: Channel,
    t: &DeterministicThresholds,
    judged: bool,
) -> ChannelMetrics {
    let rm = rms(measured);
    let rs = rms(simulated);
    let correlation = correlation(measured, simulated);
    let dev = 100.0 * (rs - rm) / rm;
    let limit = t.limit_pct(channel);
    ChannelMetrics {
        correlation,
        rms_measured_mps2: rm,
        rms_simulated_mps2: rs,
        rms_deviation_pct: dev,
        limit_pct: limit,
        judged,
        passed: correlation >= t.min_correlation && dev.abs() <= limit,
    }
}

/// One compared sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceComparison {
    /// The sequence's number (as in the sequence listing).
    pub index: usize,
    /// Its speed group's label.
    pub group: String,
    /// Window start, s.
    pub t_start_s: f64,
    /// Window end, s.
    pub t_end_s: f64,
    /// Mean speed, km/h.
    pub speed_kmh: f64,
    /// Aligned chainage of axle 1 at the window's start, m.
    pub chainage_start_m: f64,
    /// Aligned chainage of axle 1 at the window's end, m.
    pub chainage_end_m: f64,
    /// The offset used for this sequence (the common one, refined), m.
    pub offset_m: f64,
    /// The axle-box correlation at this sequence's own refined offset.
    pub alignment_correlation: f64,
    /// Per channel.
    pub channels: PerChannel<ChannelMetrics>,
}

/// A sequence that could not be compared, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotCompared {
    /// The sequence's number.
    pub index: usize,
    /// Window start, s.
    pub t_start_s: f64,
    /// Window end, s.
    pub t_end_s: f64,
    /// Why, with the numbers.
    pub reason: String,
}

/// The deterministic verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeterministicVerdict {
    /// `pass`, `fail`, or `refused` (no credible alignment or nothing to compare).
    pub outcome: DeterministicOutcome,
    /// The channels judged.
    pub judged_channels: Vec<Channel>,
    /// Judged (sequence, channel) checks.
    pub checks: usize,
    /// Of which failed.
    pub failed: usize,
    /// Each failed check in words, with its numbers.
    pub failed_reasons: Vec<String>,
    /// Why the comparison was refused, when it was.
    pub refused_reason: Option<String>,
}

/// How the deterministic comparison ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DeterministicOutcome {
    /// Every judged check met both thresholds.
    Pass,
    /// At least one did not.
    Fail,
    /// Nothing could be compared (no credible alignment, no sequence on the geometry).
    Refused,
}

impl DeterministicOutcome {
    /// "PASS", "FAIL" or "REFUSED".
    pub fn word(self) -> &'static str {
        match self {
            DeterministicOutcome::Pass => "PASS",
            DeterministicOutcome::Fail => "FAIL",
            DeterministicOutcome::Refused => "REFUSED",
        }
    }
}

/// The verdict over the compared sequences.
pub fn verdict(
    sequences: &[SequenceComparison],
    judged: &[Channel],
    t: &DeterministicThresholds,
) -> DeterministicVerdict {
    let mut checks = 0;
    let mut failed_reasons = Vec::new();
    for s in sequences {
        for c in CHANNELS.iter().filter(|c| judged.contains(c)) {
            let m = s.channels.get(*c);
            checks += 1;
            if !m.passed {
                let mut why = Vec::new();
                if m.correlation.is_nan() || m.correlation < t.min_correlation {
                    why.push(format!(
                        "correlation {:.3} below {}",
                        m.correlation, t.min_correlation
                    ));
                }
                if m.rms_deviation_pct.is_nan() || m.rms_deviation_pct.abs() > m.limit_pct {
                    why.push(format!(
                        "RMS deviation {:+.1} % beyond +-{} % (simulated {:.3} m/s², measured \
                         {:.3} m/s²)",
                        m.rms_deviation_pct, m.limit_pct, m.rms_simulated_mps2, m.rms_measured_mps2
                    ));
                }
                failed_reasons.push(format!(
                    "sequence {} ({:.1}-{:.1} s, {:.1} km/h) {c}: {}",
                    s.index,
                    s.t_start_s,
                    s.t_end_s,
                    s.speed_kmh,
                    why.join(", ")
                ));
            }
        }
    }
    let (outcome, refused_reason) = if checks == 0 {
        (
            DeterministicOutcome::Refused,
            Some("no sequence could be compared on the geometry".to_string()),
        )
    } else if failed_reasons.is_empty() {
        (DeterministicOutcome::Pass, None)
    } else {
        (DeterministicOutcome::Fail, None)
    };
    DeterministicVerdict {
        outcome,
        judged_channels: judged.to_vec(),
        checks,
        failed: failed_reasons.len(),
        failed_reasons,
        refused_reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_and_deviation_of_a_scaled_copy() {
        let m: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.05).sin()).collect();
        let s: Vec<f64> = m.iter().map(|v| 0.7 * v).collect();
        let t = DeterministicThresholds::default();
        let c = channel_metrics(&m, &s, Channel::Frame1, &t, true);
        assert!((c.correlation - 1.0).abs() < 1e-12);
        assert!((c.rms_deviation_pct + 30.0).abs() < 1e-9);
        assert!(!c.passed && c.limit_pct == 20.0);
        let neg: Vec<f64> = m.iter().map(|v| -v).collect();
        assert!((correlation(&m, &neg) + 1.0).abs() < 1e-12);
        assert_eq!(correlation(&m, &vec![1.0; 1000]), 0.0);
    }

    #[test]
    fn verdict_counts_judged_channels_only() {
        let t = DeterministicThresholds::default();
        let good = ChannelMetrics {
            correlation: 0.99,
            rms_measured_mps2: 1.0,
            rms_simulated_mps2: 1.01,
            rms_deviation_pct: 1.0,
            limit_pct: 10.0,
            judged: true,
            passed: true,
        };
        let bad = ChannelMetrics {
            correlation: 0.5,
            passed: false,
            ..good
        };
        let s = SequenceComparison {
            index: 3,
            group: "117 km/h".into(),
            t_start_s: 20.0,
            t_end_s: 40.0,
            speed_kmh: 117.0,
            chainage_start_m: 650.0,
            chainage_end_m: 1300.0,
            offset_m: 0.0,
            alignment_correlation: 0.99,
            channels: PerChannel::from_array([bad, good, good, good]),
        };
        let v = verdict(std::slice::from_ref(&s), &CHANNELS, &t);
        assert_eq!(
            (v.outcome, v.checks, v.failed),
            (DeterministicOutcome::Fail, 4, 1)
        );
        assert!(
            v.failed_reasons[0].contains("sequence 3")
                && v.failed_reasons[0].contains("correlation 0.500")
        );
        let v = verdict(&[s], &[Channel::Frame1, Channel::Frame2], &t);
        assert_eq!((v.outcome, v.checks), (DeterministicOutcome::Pass, 2));
        assert_eq!(
            verdict(&[], &CHANNELS, &t).outcome,
            DeterministicOutcome::Refused
        );
    }
}
