//! A piece of piecewise-linear speed: the arithmetic shared by the fixtures' speed schedules
//! (`bogieval_fixture::profile`) and the chainage integrated from GPS speed
//! ([`super::chainage`]). Times in s, speeds in km/h, distances in m.

/// One segment: speed linear in time from `v0_kmh` at `t0_s` to `v1_kmh` at `t1_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start, s.
    pub t0_s: f64,
    /// End, s.
    pub t1_s: f64,
    /// Speed at the start, km/h.
    pub v0_kmh: f64,
    /// Speed at the end, km/h (equal to `v0_kmh` for a constant-speed segment).
    pub v1_kmh: f64,
}

impl Segment {
    /// True when the speed does not change over the segment.
    pub fn is_constant(&self) -> bool {
        self.v0_kmh == self.v1_kmh
    }

    /// Speed at `t_s` (inside the segment), km/h.
    pub fn speed_kmh(&self, t_s: f64) -> f64 {
        let u = ((t_s - self.t0_s) / (self.t1_s - self.t0_s)).clamp(0.0, 1.0);
        self.v0_kmh + (self.v1_kmh - self.v0_kmh) * u
    }

    /// The time at which the distance run since the segment's start is `d_m` (clamped to the
    /// segment), s: the root of `(v0 tau + slope tau^2 / 2) / 3.6 = d`.
    pub fn time_at_m(&self, d_m: f64) -> f64 {
        let span = self.t1_s - self.t0_s;
        let d = (3.6 * d_m).clamp(0.0, 3.6 * self.distance_m(self.t1_s));
        let slope = (self.v1_kmh - self.v0_kmh) / span;
        let tau = if slope.abs() < 1e-12 {
            if self.v0_kmh > 0.0 {
                d / self.v0_kmh
            } else {
                0.0
            }
        } else {
            // Stable form of (-v0 + sqrt(v0^2 + 2 slope d)) / slope.
            let disc = (self.v0_kmh * self.v0_kmh + 2.0 * slope * d).max(0.0);
            2.0 * d / (self.v0_kmh + disc.sqrt()).max(f64::MIN_POSITIVE)
        };
        self.t0_s + tau.clamp(0.0, span)
    }

    /// Distance run from the segment's start to `t_s` (clamped to the segment), m.
    pub fn distance_m(&self, t_s: f64) -> f64 {
        let tau = (t_s - self.t0_s).clamp(0.0, self.t1_s - self.t0_s);
        let slope = (self.v1_kmh - self.v0_kmh) / (self.t1_s - self.t0_s);
        (self.v0_kmh * tau + 0.5 * slope * tau * tau) / 3.6
    }
}
