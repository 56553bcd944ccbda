//! Where the leading axle is: chainage along the line from the integrated GPS speed (the
//! deterministic route's position on the measured track, the predictive check's position of
//! each sequence along its recording's route).
//!
//! `x(t) = start + integral of v dt` with v the GPS speed interpolated linearly between the
//! kept samples (the speed track of `segment::speed`: glitches and duplicates dropped), so x is
//! piecewise quadratic in t and exact for a piecewise-linear speed. Before the first sample and
//! after the last the speed is held; across a GPS gap it is interpolated (with a warning: the
//! alignment corrects one common offset, and each sequence's refinement the drift after it).
//! The piece arithmetic is that of the fixtures' speed schedules
//! ([`super::piece::Segment`]).

use super::piece::Segment;
use bogieval_core::recording::SpeedSample;

/// The chainage of axle 1 as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Chainage {
    /// Chainage at the first GPS sample, m.
    start_m: f64,
    /// Linear speed pieces between consecutive GPS samples.
    segments: Vec<Segment>,
    /// Chainage at the start of each segment, m.
    at_start_m: Vec<f64>,
    /// First sample's time and speed (held before it), s and m/s.
    first: (f64, f64),
    /// Last sample's time, speed and chainage (held after it).
    last: (f64, f64, f64),
}

impl Chainage {
    /// The chainage from the kept GPS samples (time order), with `start_m` at the recording's
    /// first sample (t = 0); `None` without samples. A sample not after the one before it (a
    /// repeated time, or NaN) adds nothing and is passed over.
    pub fn from_speed(samples: &[SpeedSample], start_m: f64) -> Option<Chainage> {
        let mut kept: Vec<SpeedSample> = Vec::with_capacity(samples.len());
        for &s in samples {
            match kept.last() {
                Some(p) if s.t_s.partial_cmp(&p.t_s) != Some(std::cmp::Ordering::Greater) => {}
                None if !s.t_s.is_finite() => {}
                _ => kept.push(s),
            }
        }
        let samples = kept.as_slice();
        if samples.is_empty() {
            return None;
        }
        let segments: Vec<Segment> = samples
            .windows(2)
            .map(|w| Segment {
                t0_s: w[0].t_s,
                t1_s: w[1].t_s,
                v0_kmh: w[0].speed_kmh,
                v1_kmh: w[1].speed_kmh,
            })
            .collect();
        let mut at_start_m = Vec::with_capacity(segments.len());
        let mut x = 0.0;
        for s in &segments {
            at_start_m.push(x);
            x += s.distance_m(s.t1_s);
        }
        let f = samples[0];
        let l = samples[samples.len() - 1];
        let mut c = Chainage {
            start_m: 0.0,
            segments,
            at_start_m,
            first: (f.t_s, f.speed_kmh / 3.6),
            last: (l.t_s, l.speed_kmh / 3.6, x),
        };
        // Shift so that x(0) = start_m.
        c.start_m = start_m - c.at(0.0);
        Some(c)
    }

    /// Chainage of axle 1 at `t_s`, m.
    pub fn at(&self, t_s: f64) -> f64 {
        let rel = if t_s <= self.first.0 {
            (t_s - self.first.0) * self.first.1
        } else if t_s >= self.last.0 {
            self.last.2 + (t_s - self.last.0) * self.last.1
        } else {
            let i = self.segments.partition_point(|s| s.t1_s <= t_s);
            self.at_start_m[i] + self.segments[i].distance_m(t_s)
        };
        self.start_m + rel
    }

    /// Chainages at `t_i = t0_s + i / rate_hz`, `i = 0..n`, m: [`Chainage::at`] for each, found
    /// by walking the pieces in time order instead of searching for each.
    pub fn positions(&self, t0_s: f64, rate_hz: f64, n: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(n);
        let mut i = self.segments.partition_point(|s| s.t1_s <= t0_s);
        for k in 0..n {
            let t = t0_s + k as f64 / rate_hz;
            if t <= self.first.0 || t >= self.last.0 {
                out.push(self.at(t));
                continue;
            }
            while self.segments[i].t1_s <= t {
                i += 1;
            }
            out.push(self.start_m + self.at_start_m[i] + self.segments[i].distance_m(t));
        }
        out
    }

    /// The first time axle 1 is at chainage `x_m`, s; `None` where it never gets there (the
    /// speed held at 0 beyond the GPS samples).
    pub fn time_at(&self, x_m: f64) -> Option<f64> {
        let rel = x_m - self.start_m;
        if rel <= 0.0 {
            return (self.first.1 > 0.0).then(|| self.first.0 + rel / self.first.1);
        }
        if rel >= self.last.2 {
            return if rel == self.last.2 {
                Some(self.last.0)
            } else {
                (self.last.1 > 0.0).then(|| self.last.0 + (rel - self.last.2) / self.last.1)
            };
        }
        // The last segment starting before rel holds it; the next starts at or after rel, so
        // a standstill at rel (segments starting exactly there) is not chosen: first arrival.
        let i = self
            .at_start_m
            .partition_point(|&a| a < rel)
            .saturating_sub(1);
        Some(self.segments[i].time_at_m(rel - self.at_start_m[i]))
    }

    /// Mean speed over `[t0_s, t1_s]`, m/s.
    pub fn mean_speed_mps(&self, t0_s: f64, t1_s: f64) -> f64 {
        (self.at(t1_s) - self.at(t0_s)) / (t1_s - t0_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t_s: f64, speed_kmh: f64) -> SpeedSample {
        SpeedSample { t_s, speed_kmh }
    }

    #[test]
    fn integrates_linear_pieces_exactly_and_inverts() {
        let c = Chainage::from_speed(&[s(1.0, 36.0), s(11.0, 72.0), s(21.0, 72.0)], 100.0).unwrap();
        // t = 0 is before the first sample: the first speed (10 m/s) held.
        assert!((c.at(0.0) - 100.0).abs() < 1e-12);
        assert!((c.at(1.0) - 110.0).abs() < 1e-12);
        // Ramp 10 -> 20 m/s over 10 s: 150 m.
        assert!((c.at(11.0) - 260.0).abs() < 1e-9);
        assert!((c.at(21.0) - 460.0).abs() < 1e-9);
        assert!((c.at(31.0) - 660.0).abs() < 1e-9);
        for t in [-3.0, 0.5, 4.2, 11.0, 17.3, 40.0] {
            let x = c.at(t);
            assert!((c.time_at(x).unwrap() - t).abs() < 1e-9, "{t}");
        }
        assert!((c.mean_speed_mps(11.0, 21.0) - 20.0).abs() < 1e-12);
        let walked = c.positions(-2.0, 10.0, 400);
        for (k, x) in walked.iter().enumerate() {
            assert_eq!(*x, c.at(-2.0 + k as f64 / 10.0), "{k}");
        }
        assert!(Chainage::from_speed(&[], 0.0).is_none());
        // Repeated and NaN times add nothing.
        let d = Chainage::from_speed(
            &[
                s(1.0, 36.0),
                s(1.0, 90.0),
                s(f64::NAN, 50.0),
                s(11.0, 72.0),
                s(21.0, 72.0),
            ],
            100.0,
        )
        .unwrap();
        assert_eq!(
            d,
            Chainage::from_speed(&[s(1.0, 36.0), s(11.0, 72.0), s(21.0, 72.0)], 100.0).unwrap()
        );
    }

    #[test]
    fn standing_still_keeps_the_first_arrival() {
        let c = Chainage::from_speed(
            &[s(0.0, 36.0), s(10.0, 0.0), s(20.0, 0.0), s(30.0, 36.0)],
            0.0,
        )
        .unwrap();
        let x10 = c.at(10.0);
        assert!((x10 - 50.0).abs() < 1e-9);
        assert!((c.at(20.0) - x10).abs() < 1e-12);
        assert!((c.time_at(x10).unwrap() - 10.0).abs() < 1e-6);
        assert!(c.time_at(x10 + 1.0).unwrap() > 20.0);
    }
}
