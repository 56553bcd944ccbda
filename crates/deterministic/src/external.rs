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

use super::align::{self, AlignInput, Alignment, STEP_M};
use super::direction::{mirror_back, mirrored_options};
use super::route::{self, Setup};
use super::simulate::{Simulated, Trajectory};
use super::{
    ChainageDirection, DeterministicError, DeterministicOptions, DeterministicResult, GeometryBand,
    GeometryInfo, SimulationInfo,
};
use bogieval_core::Recording;
use bogieval_core::channel::{CHANNELS, Channel, PerChannel};
use bogieval_core::config::Config;
use bogieval_measure::segment::{self, chainage::Chainage};
use bogieval_signal::BandPass;
use serde::Serialize;

/// What the report says of the external run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExternalInfo {
    /// The file, as the user named it.
    pub file: String,
    /// Its sample rate, Hz.
    pub rate_hz: f64,
    /// How its samples were placed along the line, in words.
    pub positions: String,
    /// Axle 1's chainage span it covers, m (in the recording's frame).
    pub chainage_from_m: f64,
    /// See `chainage_from_m`.
    pub chainage_to_m: f64,
    /// RMS of each output over the whole file, m/s^2 (unfiltered).
    pub rms_mps2: PerChannel<f64>,
}

/// What the external run is placed by.
#[derive(Debug, Clone)]
pub enum ExternalInput {
    /// The file's recording and its chainage signal (name, values on the file's grid, m).
    Chainage(Recording, String, Vec<f64>),
    /// The file's recording alone: its time is the recording's.
    Time(Recording),
}

/// The deterministic route with another model's output as the simulated side, on a recording
/// held whole: the same alignment, band-pass, windows, metrics and verdict as against the
/// built-in model over a geometry ([`super::run`]); the transmissibility is set against the
/// other model's own, from its outputs over the same windows.
pub fn run_external(
    cfg: &Config,
    rec: &Recording,
    input: ExternalInput,
    opts: &DeterministicOptions,
) -> Result<DeterministicResult, DeterministicError> {
    let decreasing = opts.direction == ChainageDirection::Decreasing;
    // A run towards lower kilometres runs on the mirrored line, as against a geometry.
    let frame = if decreasing {
        mirrored_options(opts)
    } else {
        opts.clone()
    };
    let bad = |m: String| DeterministicError::Geometry(format!("--simulated: {m}"));
    let run = match input {
        ExternalInput::Chainage(sim, name, mut x) => {
            if decreasing {
                x.iter_mut().for_each(|v| *v = -*v);
            }
            ExternalRun::with_chainage(sim, &name, x).map_err(bad)?
        }
        ExternalInput::Time(sim) => {
            let (track, _) = segment::speed::build_track(&rec.speed, &cfg.segmentation);
            let chainage = Chainage::from_speed(&track.samples, frame.chainage_start_m)
                .ok_or(DeterministicError::NoSpeed)?;
            ExternalRun::on_recording_time(sim, &chainage).map_err(bad)?
        }
    };
    let fs = rec.sample_rate_hz;
    let lam = route::comparison_band(cfg, &frame)?;
    let mut notes = vec![format!(
        "The simulated signals are another model's: `{}` ({} Hz), placed along the line by {}; \
         its four accelerations are read at the chainages the recording's axle 1 passes \
         (shifted by the alignment), Catmull-Rom between the file's samples, then band-passed \
         and compared exactly as the built-in model's would be. The built-in model is not run.",
        run.source,
        trim(run.rate_hz),
        run.positions.describe()
    )];
    if let GeometryBand::Band { .. } = frame.band {
        notes.push(format!(
            "Compared only in the band of wavelengths {}-{} m (--geometry-band).",
            lam.0, lam.1
        ));
    }
    let mut su = Setup::with(cfg, lam, CHANNELS.to_vec(), notes)?;
    su.external = true;
    route::judge_recorded(&mut su, rec.recorded);
    let (lo, hi) = run.span_m();
    let info = ExternalInfo {
        file: run.source.clone(),
        rate_hz: run.rate_hz,
        positions: run.positions.describe(),
        chainage_from_m: lo,
        chainage_to_m: hi,
        rms_mps2: run.rms(),
    };
    let base = |alignment: Alignment| DeterministicResult {
        recording: rec.source.clone(),
        geometry: GeometryInfo {
            file: format!("external: {}", run.source),
            spacing_m: (hi - lo) / (run.len() - 1).max(1) as f64,
            chainage_from_m: lo,
            chainage_to_m: hi,
            sides_averaged: false,
            columns: run.positions.describe(),
            chainage_direction: ChainageDirection::Increasing,
            resampled: false,
            band: frame.band.clone(),
            estimated_from: None,
            gaps: Vec::new(),
        },
        wavelength_min_m: lam.0,
        wavelength_max_m: lam.1,
        alignment_offset_m: alignment.offset_m,
        alignment,
        simulation: SimulationInfo {
            solver: format!(
                "external: {} (another model's output, read from the file; not run here)",
                run.source
            ),
            internal_rate_hz: run.rate_hz,
            output_rate_hz: fs,
            lead_in_s: 0.0,
        },
        external: Some(info.clone()),
        thresholds: cfg.comparison.deterministic.clone(),
        sequences: Vec::new(),
        not_compared: Vec::new(),
        transmissibility: Vec::new(),
        overlays: Vec::new(),
        verdict: super::compare::verdict(&[], &su.judged, &cfg.comparison.deterministic),
        notes: su.notes.clone(),
        warnings: Vec::new(),
    };
    let refused = |a: &Alignment| {
        format!(
            "no credible alignment of `{}` on the simulation `{}`: {}",
            rec.source,
            run.source,
            a.reason.as_deref().unwrap_or("")
        )
    };
    let r = super::run_on(cfg, rec, &su, &run, &frame, (lo, hi), &base, &refused)?;
    Ok(if decreasing {
        let mut r = mirror_back(r, opts);
        if let Some(e) = &mut r.external {
            (e.chainage_from_m, e.chainage_to_m) = (-e.chainage_to_m, -e.chainage_from_m);
        }
        r
    } else {
        r
    })
}

fn trim(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl Simulated for ExternalRun {
    fn covers(&self, from_m: f64, to_m: f64) -> Result<(), String> {
        let (lo, hi) = self.span_m();
        if self.covers(from_m, to_m) {
            Ok(())
        } else {
            Err(format!(
                "(axles from {from_m:.1} to {to_m:.1} m) is not covered by the simulation `{}`, \
                 which runs from {lo:.1} to {hi:.1} m",
                self.source
            ))
        }
    }

    fn on_line(&self, from_m: f64, to_m: f64) -> bool {
        self.covers(from_m, to_m)
    }

    fn alignment_signals(
        &self,
        inp: &AlignInput,
        filter: &BandPass,
        l_max: usize,
        pad: usize,
    ) -> [Vec<f64>; 2] {
        let (x_first, total) = align::extended_grid(inp, l_max, pad);
        let x: Vec<f64> = (0..total).map(|j| x_first + j as f64 * STEP_M).collect();
        let out = self.at_chainages(&x);
        align::band_passed_on_grid(inp, filter, [out.axle1, out.axle2])
    }

    fn span(
        &self,
        positions: &Trajectory,
        fs: f64,
        i0: usize,
        n: usize,
    ) -> Result<PerChannel<Vec<f64>>, DeterministicError> {
        Ok(self.at_chainages(&positions(i0 as f64 / fs, fs, n)))
    }
}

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
            recorded: bogieval_core::channel::ChannelSet::ALL,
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
