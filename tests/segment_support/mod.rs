//! Synthetic recordings for the segmentation and pipeline tests: accelerations from a function
//! of time per channel, GPS samples from a speed profile at a fixed rate, with gaps.
#![allow(dead_code)]

use bogieval::channel::{Channel, PerChannel};
use bogieval::recording::{Recording, SpeedSample};

/// A recording of `dur_s` at `fs` Hz; GPS at `gps_hz` from `speed(t)`, no GPS sample strictly
/// inside any of `gps_gaps`; accelerations `accel(channel, t)`.
pub fn recording(
    fs: f64,
    dur_s: f64,
    speed: impl Fn(f64) -> f64,
    gps_hz: f64,
    gps_gaps: &[(f64, f64)],
    accel: impl Fn(Channel, f64) -> f64,
) -> Recording {
    let n = (dur_s * fs).round() as usize;
    let accel = PerChannel::from_fn(|c| {
        (0..n)
            .map(|i| accel(c, i as f64 / fs) as f32)
            .collect::<Vec<f32>>()
    });
    let m = (dur_s * gps_hz).round() as usize;
    let speed = (0..=m)
        .map(|k| k as f64 / gps_hz)
        .filter(|t| !gps_gaps.iter().any(|(a, b)| t > a && t < b))
        .map(|t| SpeedSample {
            t_s: t,
            speed_kmh: speed(t),
        })
        .collect();
    Recording {
        source: "synthetic".into(),
        sample_rate_hz: fs,
        accel,
        speed,
        ..Recording::default()
    }
}

/// A deterministic broadband-ish signal with no repeated consecutive values: three tones per
/// channel, distinct per channel.
pub fn busy(c: Channel, t: f64) -> f64 {
    let k = c.index() as f64;
    let w = 2.0 * std::f64::consts::PI;
    (w * (1.1 + 0.3 * k) * t).sin() + 0.5 * (w * (4.7 + k) * t).sin() + 0.2 * (w * 37.0 * t).sin()
}

/// Piecewise-linear profile through `(t, v)` knots (constant outside).
pub fn profile(knots: &[(f64, f64)]) -> impl Fn(f64) -> f64 + '_ {
    move |t| {
        if t <= knots[0].0 {
            return knots[0].1;
        }
        for w in knots.windows(2) {
            let ((t0, v0), (t1, v1)) = (w[0], w[1]);
            if t <= t1 {
                return v0 + (v1 - v0) * (t - t0) / (t1 - t0);
            }
        }
        knots[knots.len() - 1].1
    }
}

/// True when every time in `0..dur_s` (checked every `step_s`) lies in a sequence window or a
/// rejected stretch, to within `tol_s`.
pub fn covered(
    seg: &bogieval::segment::Segmentation,
    dur_s: f64,
    step_s: f64,
    tol_s: f64,
) -> Option<f64> {
    let mut t = 0.5 * step_s;
    while t < dur_s {
        let inside = seg
            .sequences
            .iter()
            .map(|s| (s.t_start_s, s.t_end_s))
            .chain(seg.rejected.iter().map(|r| (r.t_start_s, r.t_end_s)))
            .any(|(a, b)| t >= a - tol_s && t <= b + tol_s);
        if !inside {
            return Some(t);
        }
        t += step_s;
    }
    None
}

/// Knots of a speed profile from `v0`: each step `(dt, v, hold)` holds the last speed for `dt`
/// s, or ramps to `v` over at least `dt` s and never steeper than 1.5 m/s^2 (so no GPS sample
/// is an impossible jump).
pub fn knots_from(steps: &[(f64, f64, bool)], v0: f64) -> Vec<(f64, f64)> {
    let mut knots = vec![(0.0, v0)];
    for &(dt, v, hold) in steps {
        let (t, last) = *knots.last().unwrap();
        if hold {
            knots.push((t + dt, last));
        } else {
            let dt = dt.max((v - last).abs() / 3.6 / 1.5);
            knots.push((t + dt, v));
        }
    }
    knots
}
