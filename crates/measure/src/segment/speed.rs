//! The speed track: GPS samples cleaned, split at gaps, interpolated linearly.
//!
//! Cleaning, in order: samples with a non-finite or negative speed or time are dropped; the
//! rest are put in time order (stable); a sample at the same time as the previous kept one is
//! dropped; a sample whose speed differs from the previous kept one by more than
//! `max_speed_jump_mps2` times the time between them is dropped as an impossible jump (a GPS
//! glitch). The comparison is always with the last *kept* sample, so a glitch of any length is
//! dropped; it is only made within a piece (across a gap any change is possible).
//!
//! A gap of more than `max_gps_gap_s` between kept samples breaks the track into pieces; the
//! speed is known only inside a piece, from its first to its last sample.

use bogieval_core::config::SegmentationConfig;
use bogieval_core::recording::SpeedSample;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// One stretch of continuous speed: GPS samples no more than `max_gps_gap_s` apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedPiece {
    /// Time of the piece's first GPS sample, s.
    pub t_start_s: f64,
    /// Time of its last GPS sample, s.
    pub t_end_s: f64,
}

/// What became of the GPS samples (for the report), and the samples that were kept.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedTrack {
    /// GPS samples in the recording.
    pub samples_in: usize,
    /// Samples kept.
    pub samples_used: usize,
    /// Samples dropped for a non-finite or negative speed or time.
    pub dropped_invalid: usize,
    /// Samples dropped for repeating the previous sample's time.
    pub dropped_duplicate_time: usize,
    /// Samples dropped as impossible jumps (steeper than `max_speed_jump_mps2`).
    pub dropped_jumps: usize,
    /// The pieces of continuous speed, in time order.
    pub pieces: Vec<SpeedPiece>,
    /// The kept samples, in time order (for plots).
    #[serde(skip)]
    pub samples: Vec<SpeedSample>,
    /// Index ranges into `samples` of each piece, parallel to `pieces`.
    #[serde(skip)]
    pub piece_ranges: Vec<Range<usize>>,
}

/// Clean the GPS samples and split them into pieces; warnings say what was dropped and what
/// to do about it.
pub fn build_track(raw: &[SpeedSample], cfg: &SegmentationConfig) -> (SpeedTrack, Vec<String>) {
    let mut warnings = Vec::new();
    let mut track = SpeedTrack {
        samples_in: raw.len(),
        ..SpeedTrack::default()
    };
    let mut valid: Vec<SpeedSample> = raw
        .iter()
        .copied()
        .filter(|s| s.t_s.is_finite() && s.speed_kmh.is_finite() && s.speed_kmh >= 0.0)
        .collect();
    track.dropped_invalid = raw.len() - valid.len();
    if track.dropped_invalid > 0 {
        warnings.push(format!(
            "dropped {} GPS speed sample(s) with a non-finite or negative speed or time",
            track.dropped_invalid
        ));
    }
    if valid.windows(2).any(|w| w[1].t_s < w[0].t_s) {
        valid.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        warnings.push(
            "GPS speed samples were not in time order; they were sorted (check the GPS clock \
             and `channels.gps_time_offset_s`)"
                .to_string(),
        );
    }
    let max_jump_kmh_per_s = cfg.max_speed_jump_mps2 * 3.6;
    let mut first_jump_t = None;
    let mut kept: Vec<SpeedSample> = Vec::with_capacity(valid.len());
    for s in valid {
        if let Some(last) = kept.last() {
            let dt = s.t_s - last.t_s;
            if dt <= 0.0 {
                track.dropped_duplicate_time += 1;
                continue;
            }
            let steep = (s.speed_kmh - last.speed_kmh).abs() > max_jump_kmh_per_s * dt;
            if dt <= cfg.max_gps_gap_s && steep {
                track.dropped_jumps += 1;
                first_jump_t.get_or_insert(s.t_s);
                continue;
            }
        }
        kept.push(s);
    }
    if track.dropped_duplicate_time > 0 {
        warnings.push(format!(
            "dropped {} GPS speed sample(s) repeating the time of the previous one",
            track.dropped_duplicate_time
        ));
    }
    if let Some(t) = first_jump_t {
        warnings.push(format!(
            "dropped {} GPS speed sample(s) as impossible jumps (speed change steeper than {} \
             m/s^2), the first at t = {t:.1} s; raise `segmentation.max_speed_jump_mps2` if the \
             vehicle really changes speed that fast",
            track.dropped_jumps, cfg.max_speed_jump_mps2
        ));
    }
    let mut start = 0;
    for i in 1..=kept.len() {
        if i == kept.len() || kept[i].t_s - kept[i - 1].t_s > cfg.max_gps_gap_s {
            if i > start {
                track.pieces.push(SpeedPiece {
                    t_start_s: kept[start].t_s,
                    t_end_s: kept[i - 1].t_s,
                });
                track.piece_ranges.push(start..i);
            }
            start = i;
        }
    }
    track.samples_used = kept.len();
    track.samples = kept;
    (track, warnings)
}

/// Speed statistics of a window of a piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSpeed {
    /// Lowest speed in the window, km/h.
    pub min_kmh: f64,
    /// Highest speed in the window, km/h.
    pub max_kmh: f64,
    /// Time-weighted mean speed, km/h.
    pub mean_kmh: f64,
}

/// Linear interpolation of the speed at `t` within `s` (times increasing, `s[0].t_s <= t <=
/// s[last].t_s`).
fn speed_at(s: &[SpeedSample], t: f64) -> f64 {
    let j = s.partition_point(|p| p.t_s <= t);
    if j == 0 {
        return s[0].speed_kmh;
    }
    if j == s.len() {
        return s[j - 1].speed_kmh;
    }
    let (a, b) = (s[j - 1], s[j]);
    a.speed_kmh + (b.speed_kmh - a.speed_kmh) * (t - a.t_s) / (b.t_s - a.t_s)
}

/// Min, max and time-weighted mean of the linearly interpolated speed over `[t0, t1]`
/// (`t0 < t1`, both inside the piece `s`). The extremes of a piecewise-linear function lie at
/// the window's ends or at the GPS samples inside; the mean is the exact trapezoid integral.
pub fn window_speed(s: &[SpeedSample], t0: f64, t1: f64) -> WindowSpeed {
    let v0 = speed_at(s, t0);
    let v1 = speed_at(s, t1);
    let (mut lo, mut hi) = (v0.min(v1), v0.max(v1));
    let a = s.partition_point(|p| p.t_s <= t0);
    let b = s.partition_point(|p| p.t_s < t1);
    let (mut t_prev, mut v_prev, mut area) = (t0, v0, 0.0);
    for p in &s[a..b] {
        lo = lo.min(p.speed_kmh);
        hi = hi.max(p.speed_kmh);
        area += 0.5 * (v_prev + p.speed_kmh) * (p.t_s - t_prev);
        (t_prev, v_prev) = (p.t_s, p.speed_kmh);
    }
    area += 0.5 * (v_prev + v1) * (t1 - t_prev);
    WindowSpeed {
        min_kmh: lo,
        max_kmh: hi,
        mean_kmh: area / (t1 - t0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t_s: f64, speed_kmh: f64) -> SpeedSample {
        SpeedSample { t_s, speed_kmh }
    }

    #[test]
    fn window_statistics_of_a_ramp_and_a_peak() {
        let track = [s(0.0, 100.0), s(10.0, 110.0), s(20.0, 100.0)];
        let w = window_speed(&track, 0.0, 20.0);
        assert_eq!((w.min_kmh, w.max_kmh), (100.0, 110.0));
        assert!((w.mean_kmh - 105.0).abs() < 1e-12);
        let w = window_speed(&track, 5.0, 10.0);
        assert_eq!((w.min_kmh, w.max_kmh), (105.0, 110.0));
        assert!((w.mean_kmh - 107.5).abs() < 1e-12);
    }

    #[test]
    fn cleaning_drops_glitches_and_splits_at_gaps() {
        let cfg = SegmentationConfig::default();
        let raw = [
            s(0.0, 100.0),
            s(1.0, 100.2),
            s(2.0, 160.0), // glitch: 60 km/h in 1 s
            s(3.0, 100.4),
            s(3.0, 100.5), // same time
            s(f64::NAN, 100.0),
            s(4.0, -1.0),
            s(10.0, 50.0), // after a 7 s gap: a new piece, any speed
            s(11.0, 50.0),
        ];
        let (t, w) = build_track(&raw, &cfg);
        assert_eq!(t.samples_used, 5);
        assert_eq!(
            (t.dropped_invalid, t.dropped_duplicate_time, t.dropped_jumps),
            (2, 1, 1)
        );
        assert_eq!(t.pieces.len(), 2);
        assert_eq!((t.pieces[0].t_start_s, t.pieces[0].t_end_s), (0.0, 3.0));
        assert_eq!((t.pieces[1].t_start_s, t.pieces[1].t_end_s), (10.0, 11.0));
        assert_eq!(t.piece_ranges, vec![0..3, 3..5]);
        assert!(
            w.iter()
                .any(|m| m.contains("impossible jumps") && m.contains("t = 2.0 s"))
        );
    }
}
