//! Another model's output over the measured run (`validate --simulated FILE`): the simulated
//! side of the deterministic route read from a file instead of computed by the built-in
//! model over a track geometry.
//!
//! The file holds the other model's four accelerations at some rate, and either axle 1's
//! chainage at each of its samples (`[simulated] chainage`, in the recording's frame: the
//! chainage `--chainage-start` and `--chainage-direction` give) or nothing: its time is then
//! the recording's, from its first sample, and its chainage is the recording's GPS chainage
//! at that time. Either way the run becomes the four outputs as functions of axle 1's
//! chainage, which is what the route asks of any simulated side: the outputs at the
//! chainages a sequence's trajectory (shifted by the alignment offset) passes. Between the
//! file's samples they are its Catmull-Rom interpolant (an error below 0.25 % of the
//! amplitude at 12 samples per period: a 3 m wavelength at 117 km/h is a 10.8 Hz component,
//! 24 samples per period at 256 Hz); the file's accelerations are not filtered here, the
//! route band-passes them as it band-passes its own model's.

use bogieval_core::Recording;
use bogieval_core::channel::{Channel, PerChannel};
use bogieval_measure::segment::chainage::Chainage;

/// The other model's run, as functions of axle 1's chainage.
#[derive(Debug, Clone)]
pub struct ExternalRun {
    /// The file it was read from, as the user named it.
    pub source: String,
    /// The file's sample rate (after the assembler's grid), Hz.
    pub rate_hz: f64,
    /// Where the positions came from, for the report.
    pub positions: PositionSource,
    /// Axle 1's chainage at each sample, m: strictly monotonic (rising or falling).
    chainage_m: Vec<f64>,
    /// The four accelerations, m/s^2, one per sample.
    out: PerChannel<Vec<f32>>,
}

/// How the external run's samples were placed along the line.
#[derive(Debug, Clone, PartialEq)]
pub enum PositionSource {
    /// The file's own chainage signal, named so.
    ChainageSignal(String),
    /// The file's time taken as the recording's, placed by the recording's GPS chainage.
    RecordingTime,
}

impl PositionSource {
    /// For the report: "chainage signal `Distance [m]`", "the recording's time".
    pub fn describe(&self) -> String {
        match self {
            PositionSource::ChainageSignal(n) => format!("its chainage signal `{n}`"),
            PositionSource::RecordingTime => {
                "its time, taken as the recording's from its first sample (no chainage signal)"
                    .into()
            }
        }
    }
}

impl ExternalRun {
    /// The run from the file's recording and its chainage signal (on the recording's grid),
    /// m. The samples are kept from the first to the last with a finite chainage; NaN inside
    /// that stretch, or a chainage that stops rising (or falling), is refused with the time.
    pub fn with_chainage(
        rec: Recording,
        name: &str,
        chainage_m: Vec<f64>,
    ) -> Result<ExternalRun, String> {
        let fs = rec.sample_rate_hz;
        let first = chainage_m.iter().position(|x| x.is_finite());
        let last = chainage_m.iter().rposition(|x| x.is_finite());
        let (Some(a), Some(b)) = (first, last) else {
            return Err(format!("chainage signal `{name}` holds no finite value"));
        };
        if b <= a {
            return Err(format!(
                "chainage signal `{name}` has a single sample: the run needs at least two"
            ));
        }
        let x = &chainage_m[a..=b];
        let rising = x[x.len() - 1] > x[0];
        for (k, w) in x.windows(2).enumerate() {
            let t = (a + k + 1) as f64 / fs;
            if !w[1].is_finite() {
                return Err(format!(
                    "chainage signal `{name}` has no value at {t:.3} s (inside its run)"
                ));
            }
            if (w[1] > w[0]) != rising || w[1] == w[0] {
                return Err(format!(
                    "chainage signal `{name}` {} at {t:.3} s ({:.3} m after {:.3} m): axle 1's \
                     chainage must rise all along the run, or fall all along it (a run towards \
                     lower kilometres)",
                    if w[1] == w[0] {
                        "stands still"
                    } else {
                        "turns back"
                    },
                    w[1],
                    w[0]
                ));
            }
        }
        let out = PerChannel::from_fn(|c| rec.accel.get(c)[a..=b].to_vec());
        Ok(ExternalRun {
            source: rec.source,
            rate_hz: fs,
            positions: PositionSource::ChainageSignal(name.to_string()),
            chainage_m: x.to_vec(),
            out,
        })
    }

    /// The run from a file with no chainage signal: its sample i is at the recording's time
    /// `i / rate`, where the recording's GPS chainage places axle 1. The chainage must move:
    /// a stretch at a standstill has no position to compare at and ends the run there.
    pub fn on_recording_time(rec: Recording, chainage: &Chainage) -> Result<ExternalRun, String> {
        let fs = rec.sample_rate_hz;
        let x: Vec<f64> = (0..rec.len()).map(|i| chainage.at(i as f64 / fs)).collect();
        let name = "the recording's GPS chainage";
        let mut run = ExternalRun::with_chainage(rec, name, x)?;
        run.positions = PositionSource::RecordingTime;
        Ok(run)
    }

    /// Chainage span the run covers, m (low, high).
    pub fn span_m(&self) -> (f64, f64) {
        let (a, b) = (
            self.chainage_m[0],
            self.chainage_m[self.chainage_m.len() - 1],
        );
        (a.min(b), a.max(b))
    }

    /// Whether every chainage in `[lo, hi]` m lies on the run.
    pub fn covers(&self, lo: f64, hi: f64) -> bool {
        let (a, b) = self.span_m();
        a <= lo && hi <= b
    }

    /// The four outputs (m/s^2) at axle-1 chainages `x` (m); outside the run the end values
    /// are held (callers check [`ExternalRun::covers`] first).
    pub fn at_chainages(&self, x: &[f64]) -> PerChannel<Vec<f64>> {
        let pos: Vec<f64> = x.iter().map(|&x| self.position(x)).collect();
        PerChannel::from_fn(|c| pos.iter().map(|&p| self.value(c, p)).collect())
    }

    /// Fractional sample index at chainage `x`, m.
    fn position(&self, x: f64) -> f64 {
        let s = &self.chainage_m;
        let n = s.len();
        let rising = s[n - 1] > s[0];
        // First sample at or beyond x in the run's direction.
        let k = if rising {
            s.partition_point(|&v| v < x)
        } else {
            s.partition_point(|&v| v > x)
        };
        if k == 0 {
            return 0.0;
        }
        if k >= n {
            return (n - 1) as f64;
        }
        let (a, b) = (s[k - 1], s[k]);
        (k - 1) as f64 + (x - a) / (b - a)
    }

    /// Channel `c` at fractional sample `pos`: Catmull-Rom through the four samples around it.
    fn value(&self, c: Channel, pos: f64) -> f64 {
        let v = self.out.get(c);
        let n = v.len() as isize;
        let i = pos.floor() as isize;
        let at = |j: isize| f64::from(v[j.clamp(0, n - 1) as usize]);
        let window = [at(i - 1), at(i), at(i + 1), at(i + 2)];
        bogieval_signal::interp::catmull_rom(&window, 1.0 + (pos - i as f64))
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.chainage_m.len()
    }

    /// True when the run holds no samples (never, once made).
    pub fn is_empty(&self) -> bool {
        self.chainage_m.is_empty()
    }

    /// RMS of each output over the whole run, m/s^2 (for the report's description).
    pub fn rms(&self) -> PerChannel<f64> {
        PerChannel::from_fn(|c| {
            let v = self.out.get(c);
            (v.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(n: usize, fs: f64, f: impl Fn(f64) -> f32) -> Recording {
        let v: Vec<f32> = (0..n).map(|i| f(i as f64 / fs)).collect();
        Recording {
            source: "sim.csv".into(),
            sample_rate_hz: fs,
            t0_abs_ns: 0,
            accel: PerChannel::from_fn(|_| v.clone()),
            speed: Vec::new(),
            flags: Vec::new(),
            warnings: Vec::new(),
            damage: None,
        }
    }

    #[test]
    fn a_sinusoid_in_chainage_is_read_back_at_any_chainage() {
        // 10 Hz at 256 Hz, 30 m/s from -8 m: a 3 m wavelength along the line.
        let fs = 256.0;
        let v = 30.0;
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let rec = recording(2560, fs, |t| (w * t).sin() as f32);
        let x: Vec<f64> = (0..2560).map(|i| -8.0 + v * i as f64 / fs).collect();
        let run = ExternalRun::with_chainage(rec, "Distance [m]", x).unwrap();
        assert_eq!(run.span_m(), (-8.0, -8.0 + v * 2559.0 / fs));
        let xs: Vec<f64> = (0..500).map(|k| 10.0 + 0.137 * k as f64).collect();
        let got = run.at_chainages(&xs);
        for (k, &x) in xs.iter().enumerate() {
            let want = (w * (x + 8.0) / v).sin();
            assert!(
                (got.axle1[k] - want).abs() < 3e-3,
                "at {x} m: {} vs {want}",
                got.axle1[k]
            );
        }
    }

    #[test]
    fn a_falling_chainage_is_a_run_towards_lower_kilometres() {
        let fs = 100.0;
        let rec = recording(100, fs, |t| t as f32);
        let x: Vec<f64> = (0..100).map(|i| 500.0 - i as f64).collect();
        let run = ExternalRun::with_chainage(rec, "s", x).unwrap();
        assert_eq!(run.span_m(), (401.0, 500.0));
        assert!(run.covers(410.0, 490.0) && !run.covers(300.0, 490.0));
        // Chainage 450.5 m is half way between samples 49 and 50 (0.49 s and 0.50 s).
        let got = run.at_chainages(&[450.5]);
        assert!((got.frame2[0] - 0.495).abs() < 1e-6, "{}", got.frame2[0]);
    }

    #[test]
    fn a_chainage_that_turns_back_or_stops_is_refused_with_the_time() {
        let fs = 10.0;
        let mut x: Vec<f64> = (0..50).map(f64::from).collect();
        x[20] = 18.5;
        let err = ExternalRun::with_chainage(recording(50, fs, |_| 0.0), "s", x).unwrap_err();
        assert!(err.contains("turns back at 2.000 s"), "{err}");
        let mut x: Vec<f64> = (0..50).map(f64::from).collect();
        x[31] = 30.0;
        let err = ExternalRun::with_chainage(recording(50, fs, |_| 0.0), "s", x).unwrap_err();
        assert!(err.contains("stands still at 3.100 s"), "{err}");
        let mut x = vec![f64::NAN; 50];
        x[3] = 1.0;
        let err = ExternalRun::with_chainage(recording(50, fs, |_| 0.0), "s", x).unwrap_err();
        assert!(err.contains("single sample"), "{err}");
    }

    #[test]
    fn leading_and_trailing_samples_without_chainage_are_dropped() {
        let fs = 10.0;
        let mut x: Vec<f64> = (0..50).map(f64::from).collect();
        x[0] = f64::NAN;
        x[49] = f64::NAN;
        let run = ExternalRun::with_chainage(recording(50, fs, |t| t as f32), "s", x).unwrap();
        assert_eq!(run.len(), 48);
        assert_eq!(run.span_m(), (1.0, 48.0));
    }
}
