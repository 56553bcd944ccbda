//! Where a campaign's sequences lie along the track: the layout the predictive check replays.

use bogieval_core::channel::ChannelSet;
use bogieval_core::recording::SpeedSample;
use bogieval_measure::segment::chainage::Chainage;

/// One sequence's place: which route (recording) it was measured on and the stretch of that
/// route its leading axle covered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequencePlace {
    /// Index of the route (one per recording: different recordings are taken to run on
    /// different, independent track).
    pub route: usize,
    /// Start of the window along the route, m.
    pub x_start_m: f64,
    /// Length of the window, m (speed x duration).
    pub length_m: f64,
}

/// One speed group: its simulated speed and its sequences' places.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupLayout {
    /// The speed the group is simulated at (its mean speed), km/h.
    pub speed_kmh: f64,
    /// The group's sequences.
    pub places: Vec<SequencePlace>,
    /// The channels the group judges (its sequences all carry them): the test of the track
    /// assumption averages these channels' log block means.
    pub channels: ChannelSet,
}

impl GroupLayout {
    /// `n` windows of `length_m` each, end to end on route 0 from x = 0: a run at constant
    /// speed (what `bogieval plan` lays out).
    pub fn contiguous(speed_kmh: f64, n: usize, length_m: f64) -> GroupLayout {
        GroupLayout {
            speed_kmh,
            channels: ChannelSet::ALL,
            places: (0..n)
                .map(|i| SequencePlace {
                    route: 0,
                    x_start_m: i as f64 * length_m,
                    length_m,
                })
                .collect(),
        }
    }

    /// Total length of the group's windows, m.
    pub fn distance_m(&self) -> f64 {
        self.places.iter().map(|p| p.length_m).sum()
    }
}

/// Distance run along a recording's route, m, from the GPS speed: the speed is taken as linear
/// between kept samples (across a GPS gap too) and constant before the first and after the
/// last, and integrated from the first sample's time (x = 0 there).
#[derive(Debug, Clone, PartialEq)]
pub struct Odometer {
    chainage: Chainage,
    /// The chainage at the first fix, m (chainage 0 is the recording's t = 0).
    origin_m: f64,
}

impl Odometer {
    /// The odometer of a speed track (samples in time order, as the segmenter keeps them);
    /// `None` without samples.
    pub fn new(samples: &[SpeedSample]) -> Option<Odometer> {
        let first = samples.iter().find(|s| s.t_s.is_finite())?;
        let chainage = Chainage::from_speed(samples, 0.0)?;
        let origin_m = chainage.at(first.t_s);
        Some(Odometer { chainage, origin_m })
    }

    /// Distance at time `t` (s on the recording's clock), m; negative before the first sample.
    pub fn at(&self, t: f64) -> f64 {
        self.chainage.at(t) - self.origin_m
    }
}

/// One piece of a window that lies on one track section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    /// Index of the section among the layout's distinct sections.
    pub section: usize,
    /// Start and end inside the section, m from its start.
    pub a_m: f64,
    pub b_m: f64,
}

/// The windows of one group cut at section boundaries.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CutWindows {
    /// The pieces of window i are `pieces[starts[i]..starts[i + 1]]`.
    pub pieces: Vec<Piece>,
    pub starts: Vec<usize>,
    /// Each window's length, m.
    pub lengths_m: Vec<f64>,
}

/// Distinct sections `(route, k)` of a layout, numbered in order of first use.
#[derive(Debug, Default)]
pub(crate) struct Sections {
    ids: std::collections::HashMap<(usize, i64), usize>,
}

impl Sections {
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    fn id(&mut self, route: usize, k: i64) -> usize {
        let n = self.ids.len();
        *self.ids.entry((route, k)).or_insert(n)
    }

    /// Cut every window of `places` at the multiples of `section_m`.
    pub fn cut(&mut self, places: &[SequencePlace], section_m: f64) -> CutWindows {
        let mut pieces = Vec::with_capacity(places.len() * 2);
        let mut starts = Vec::with_capacity(places.len() + 1);
        let mut lengths_m = Vec::with_capacity(places.len());
        for p in places {
            starts.push(pieces.len());
            lengths_m.push(p.length_m);
            let (x1, x2) = (p.x_start_m, p.x_start_m + p.length_m);
            let mut k = (x1 / section_m).floor() as i64;
            loop {
                let s0 = k as f64 * section_m;
                let a = x1.max(s0) - s0;
                let b = x2.min(s0 + section_m) - s0;
                if b > a {
                    pieces.push(Piece {
                        section: self.id(p.route, k),
                        a_m: a,
                        b_m: b,
                    });
                }
                if x2 <= s0 + section_m {
                    break;
                }
                k += 1;
            }
        }
        starts.push(pieces.len());
        CutWindows {
            pieces,
            starts,
            lengths_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometer_integrates_a_ramp_exactly() {
        // 0 to 36 km/h (10 m/s) over 10 s, then constant: 50 m, then 10 m/s.
        let s = |t: f64, v: f64| SpeedSample {
            t_s: t,
            speed_kmh: v,
        };
        let o = Odometer::new(&[s(0.0, 0.0), s(10.0, 36.0), s(20.0, 36.0)]).unwrap();
        assert!((o.at(10.0) - 50.0).abs() < 1e-12);
        assert!((o.at(5.0) - 12.5).abs() < 1e-12);
        assert!((o.at(15.0) - 100.0).abs() < 1e-12);
        assert!((o.at(25.0) - 200.0).abs() < 1e-12);
        assert!(Odometer::new(&[]).is_none());
    }

    #[test]
    fn windows_are_cut_at_section_ends_and_sections_shared() {
        let places = [
            SequencePlace {
                route: 0,
                x_start_m: 1500.0,
                length_m: 650.0,
            },
            SequencePlace {
                route: 0,
                x_start_m: 2150.0,
                length_m: 650.0,
            },
            SequencePlace {
                route: 1,
                x_start_m: 0.0,
                length_m: 100.0,
            },
        ];
        let mut s = Sections::default();
        let w = s.cut(&places, 2000.0);
        assert_eq!(w.starts, vec![0, 2, 3, 4]);
        assert_eq!(
            w.pieces[0],
            Piece {
                section: 0,
                a_m: 1500.0,
                b_m: 2000.0
            }
        );
        assert_eq!(
            w.pieces[1],
            Piece {
                section: 1,
                a_m: 0.0,
                b_m: 150.0
            }
        );
        assert_eq!(
            w.pieces[2],
            Piece {
                section: 1,
                a_m: 150.0,
                b_m: 800.0
            }
        );
        assert_eq!(w.pieces[3].section, 2, "another route is another section");
        assert_eq!(s.len(), 3);
    }
}
