//! The whole pipeline at sample rates other than 2048 Hz, and with channels at different
//! rates: segmentation, the band-pass designed at the recording's rate and the PSD grid give
//! the true in-band RMS.
//!
//! 1. Fixtures made at other `simulation.output_rate_hz` (1000, 1706.67 and 5000 Hz) and read
//!    back from MCAP give their truth, and their truth is the 2048 Hz fixture's (the same run
//!    measured at another rate: the in-band RMS does not depend on the sample rate).
//! 2. A fixture at 5120 Hz whose channels are handed over at 5120, 2560, 2048 and 1706.67 Hz
//!    (brought there by an independent route: ideal band-limited resampling by FFT) streams
//!    through the assembler, which resamples them to 1706.67 Hz, and through the streaming
//!    measurement, to the 5120 Hz truth.

mod signals_support;

use bogieval::channel::CHANNELS;
use bogieval::fixture::make::{WriteOptions, make_fixture, write_fixture};
use bogieval::fixture::truth::{Truth, WindowTruth};
use bogieval::fixture::{Effects, FixtureOptions, OutputFormat, SpeedProfile};
use bogieval::ingest::assemble;
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::{Measurement, Streamer, measure};
use bogieval::{Config, Recording};
use realfft::RealFftPlanner;
use signals_support::{Data, MemSignals};

/// Two 20 s windows at each of the paper's speeds.
const SHORT: &str = "0-45:117,45-52:117>137,52-97:137";

fn opts(seed: u64) -> FixtureOptions {
    FixtureOptions {
        profile: SpeedProfile::parse(SHORT).unwrap(),
        seed,
        effects: Effects::default(),
        ..FixtureOptions::default()
    }
}

fn at_rate(fs: f64) -> Config {
    let mut cfg = Config::default();
    cfg.simulation.output_rate_hz = fs;
    cfg.simulation.internal_rate_hz = fs * (16384.0 / fs).ceil();
    cfg
}

fn windows(t: &Truth) -> Vec<&WindowTruth> {
    let mut v: Vec<&WindowTruth> = t.stretches.iter().flat_map(|s| s.windows.iter()).collect();
    v.extend(t.other_windows.iter());
    v.sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
    v
}

/// Every measured sequence matches a truth window (start within `dt` s) in speed and RMS
/// (relative `tol`); the worst RMS deviation.
fn against(t: &Truth, m: &Measurement, dt: f64, tol: f64) -> f64 {
    let tw = windows(t);
    assert_eq!(
        m.sequences.len(),
        tw.len(),
        "sequences against truth windows"
    );
    let mut worst: f64 = 0.0;
    for s in &m.sequences {
        let w = tw
            .iter()
            .find(|w| (w.t_start_s - s.t_start_s).abs() <= dt)
            .unwrap_or_else(|| panic!("sequence at {} s is not in the truth", s.t_start_s));
        assert!((w.speed_kmh - s.speed_kmh).abs() < 0.5);
        for c in CHANNELS {
            let (a, b) = (*s.rms.get(c), *w.rms_mps2.get(c));
            let dev = (a - b).abs() / b;
            worst = worst.max(dev);
            assert!(dev < tol, "{} s, {c}: {a} against {b}", s.t_start_s);
        }
    }
    worst
}

#[test]
fn fixtures_at_other_rates_give_their_truth_and_the_2048_hz_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (_, base, _) = make_fixture(
        &Config::default(),
        &opts(5),
        OutputFormat::Mcap,
        "base.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    for fs in [1000.0, 5120.0 / 3.0, 5000.0] {
        let cfg = at_rate(fs);
        let path = dir.path().join(format!("r{}.mcap", fs.round()));
        let w = write_fixture(&cfg, &opts(5), &path, &WriteOptions::default()).unwrap();
        let rec = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
        assert!(
            (rec.sample_rate_hz - fs).abs() < 1e-9 * fs,
            "{}",
            rec.sample_rate_hz
        );
        let m = measure(&rec, &cfg).unwrap();
        assert_eq!(m.sequences.len(), 4);
        let psd = m.sequences[0].psd.as_ref().unwrap();
        // The PSD grid follows the rate: segments of the power of two nearest 4 s.
        let df = psd.axle1.df_hz();
        let nfft = bogieval::pipeline::psd_nfft(fs, 20 * fs as usize).unwrap();
        assert!((df - fs / nfft as f64).abs() < 1e-9, "{df}");
        let file = against(&w.truth, &m, 1.5 / fs, 2e-3);
        // The same run at 2048 Hz: the same windows and in-band RMS.
        let cross = {
            let a = windows(&w.truth);
            let b = windows(&base);
            assert_eq!(a.len(), b.len());
            let mut worst: f64 = 0.0;
            for (x, y) in a.iter().zip(&b) {
                // The segmenter places a window after a ramp to within some ms of the other
                // rate's.
                assert!(
                    (x.t_start_s - y.t_start_s).abs() < 0.05,
                    "{fs} Hz: window at {} s, at 2048 Hz {} s",
                    x.t_start_s,
                    y.t_start_s
                );
                for c in CHANNELS {
                    let d = (x.rms_mps2.get(c) - y.rms_mps2.get(c)).abs() / y.rms_mps2.get(c);
                    worst = worst.max(d);
                }
            }
            worst
        };
        println!(
            "{fs:.2} Hz: file against its truth {file:.1e}, truth against the 2048 Hz truth {cross:.1e}"
        );
        assert!(cross < 5e-3, "{fs} Hz: {cross}");
    }
}

/// `x` (at `fs`) resampled to `n_out` samples over the same span, by keeping the spectrum
/// below the new Nyquist frequency (ideal band-limited resampling).
fn fft_resample(x: &[f32], n_out: usize) -> Vec<f64> {
    let n = x.len();
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n_out);
    let mut input: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut input, &mut spec).unwrap();
    let mut out_spec = inv.make_input_vec();
    let keep = out_spec.len().min(spec.len());
    out_spec[..keep].copy_from_slice(&spec[..keep]);
    let last = out_spec.len() - 1;
    if n_out.is_multiple_of(2) {
        out_spec[last].im = 0.0;
        out_spec[last].re = 0.0;
    }
    out_spec[0].im = 0.0;
    let mut out = inv.make_output_vec();
    inv.process(&mut out_spec, &mut out).unwrap();
    out.iter().map(|v| v / n as f64).collect()
}

#[test]
fn channels_at_four_rates_meet_on_one_grid_with_the_true_rms() {
    let fs = 5120.0;
    let cfg = at_rate(fs);
    let (_, truth, g) = make_fixture(
        &cfg,
        &opts(8),
        OutputFormat::Mcap,
        "mixed.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    let rec: &Recording = &g.recording;
    // A whole number of samples at every rate: a multiple of 15 at 5120 Hz.
    let n = rec.len() / 15 * 15;
    let t0: i128 = 1_750_000_000_000_000_000;
    let rates = [5120.0, 2560.0, 2048.0, 5120.0 / 3.0];
    let mut f = MemSignals::new();
    for c in CHANNELS {
        let r = rates[c.index()];
        let x = &rec.accel.get(c)[..n];
        let values = if r == fs {
            x.iter().map(|&v| f64::from(v)).collect()
        } else {
            fft_resample(x, (n as f64 * r / fs).round() as usize)
        };
        f = f.with(
            c.name(),
            Some("m/s^2"),
            Data::Uniform {
                t0_ns: t0,
                rate_hz: r,
                values,
            },
        );
    }
    let (t, v): (Vec<i128>, Vec<f64>) = rec
        .speed
        .iter()
        .map(|s| (t0 + (s.t_s * 1e9).round() as i128, s.speed_kmh))
        .unzip();
    f = f.with("speed", Some("km/h"), Data::Stamped { t_ns: t, values: v });
    f.start_ns = Some(t0);

    let mut streamer = Streamer::new(&cfg);
    let end = assemble::stream(&f, "mixed", &cfg, false, &mut streamer, &|| {}).expect("streams");
    let warnings = end.warnings.clone();
    let m = streamer.finish("mixed".into(), end).unwrap();
    assert!((m.sample_rate_hz - 5120.0 / 3.0).abs() < 1e-9);
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("resampled to 1706.667 Hz")),
        "{warnings:?}"
    );
    assert_eq!(m.sequences.len(), 4, "{:?}", m.rejected);
    // The resampled channels start half their filter's span (9 ms) after the first sample,
    // so a window at the start of the file begins that much later; a window after a ramp may
    // be placed some ms apart at another rate (as for the fixtures above).
    let worst = against(&truth, &m, 0.05, 2e-3);
    println!(
        "four rates met at 1706.67 Hz: worst RMS deviation from the 5120 Hz truth {worst:.1e}"
    );
    // The whole read gives the same.
    let whole = assemble::read(&f, "mixed", &cfg, false).unwrap();
    let mw = measure(&whole, &cfg).unwrap();
    assert_eq!(mw.sequences, m.sequences);
}
