//! The three solvers agree: the time-domain RMS (exact discretisation and RK4) over the RMS
//! window equals the frequency-domain RMS of the same realisation over the same window.

use bogieval::Config;
use bogieval::config::{Method, Quality, Scaling};
use bogieval::model::simulate::{series_rms, simulate_run, spec_for};
use bogieval::model::{BogieSystem, FreqResponse, Track};
use bogieval::{CHANNELS, PerChannel};

/// A shorter track keeps the time-domain runs fast.
fn short_config(length_m: f64) -> Config {
    let mut cfg = Config::default();
    cfg.track.length_m = length_m;
    cfg
}

fn window_x(cfg: &Config, speed_kmh: f64, run_window: (usize, usize)) -> (f64, f64) {
    let v = speed_kmh / 3.6;
    let fs = cfg.simulation.output_rate_hz;
    (
        v * run_window.0 as f64 / fs,
        v * (run_window.1 - 1) as f64 / fs,
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn check_agree(cfg: &Config, speed: f64, seed: u64, method: Method, tol: f64) -> PerChannel<f64> {
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(cfg, speed, Quality::QN2, Scaling::Peak).unwrap();
    let track = Track::synthesize(&spec, seed);
    let mut run = simulate_run(cfg, &sys, &track, speed, method, 0.0).unwrap();
    let td = series_rms(&mut run, None);
    let (x1, x2) = window_x(cfg, speed, run.window);
    let fr = FreqResponse::new(&sys, &spec, speed).unwrap();
    let fd = fr.windowed_rms(&track, x1, x2, None);
    let ss = fr.steady_rms(&spec, track.k_eta(), None);
    let mut err = PerChannel::default();
    for c in CHANNELS {
        let e = rel(*td.get(c), *fd.get(c));
        println!(
            "{speed} km/h seed {seed} {} {c}: time {:.5} windowed {:.5} steady {:.5} rel {e:.2e}",
            method.name(),
            td.get(c),
            fd.get(c),
            ss.get(c)
        );
        assert!(
            e < tol,
            "{speed} km/h seed {seed} {c}: {} vs {}",
            td.get(c),
            fd.get(c)
        );
        *err.get_mut(c) = e;
    }
    err
}

#[test]
fn exact_agrees_with_frequency_domain() {
    let cfg = short_config(700.0);
    for speed in [50.0, 117.0, 137.0] {
        for seed in [0, 11] {
            check_agree(&cfg, speed, seed, Method::Exact, 0.01);
        }
    }
}

#[test]
fn rk4_agrees_with_frequency_domain() {
    let cfg = short_config(500.0);
    for speed in [50.0, 117.0, 137.0] {
        check_agree(&cfg, speed, 3, Method::Rk4, 0.01);
    }
}

/// RMS of one realisation at 117 km/h, axle 1 and frame 1, against the windowed reference.
fn rel_errors(cfg: &Config, method: Method) -> (f64, f64) {
    let speed = 117.0;
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(cfg, speed, Quality::QN1, Scaling::Peak).unwrap();
    let track = Track::synthesize(&spec, 5);
    let mut run = simulate_run(cfg, &sys, &track, speed, method, 0.0).unwrap();
    let td = series_rms(&mut run, None);
    let (x1, x2) = window_x(cfg, speed, run.window);
    let fd = FreqResponse::new(&sys, &spec, speed)
        .unwrap()
        .windowed_rms(&track, x1, x2, None);
    (td.axle1 / fd.axle1 - 1.0, td.frame1 / fd.frame1 - 1.0)
}

#[test]
fn rk4_step_converges() {
    // Step 1/16384 s (the default) against 1/32768 s: the RMS has converged.
    let mut cfg = short_config(400.0);
    let (a16, f16) = rel_errors(&cfg, Method::Rk4);
    cfg.simulation.internal_rate_hz = 32768.0;
    let (a32, f32) = rel_errors(&cfg, Method::Rk4);
    println!("rk4 axle1 {a16:.2e} -> {a32:.2e}, frame1 {f16:.2e} -> {f32:.2e}");
    assert!((a16 - a32).abs() < 1e-4 && (f16 - f32).abs() < 1e-4);
    // At 4096 Hz RK4 reads the axle high by about 0.1%: the step matters there.
    cfg.simulation.internal_rate_hz = 4096.0;
    let (a4, _) = rel_errors(&cfg, Method::Rk4);
    assert!(a4 > a16 && a4 < 0.01, "{a4}");
}

#[test]
fn corrected_hold_is_accurate_at_low_internal_rates() {
    let mut cfg = short_config(400.0);
    for (rate, tol) in [(2048.0, 0.005), (4096.0, 5e-4), (16384.0, 5e-5)] {
        cfg.simulation.internal_rate_hz = rate;
        let (a, f) = rel_errors(&cfg, Method::Exact);
        println!("exact at {rate} Hz: axle1 {a:.2e} frame1 {f:.2e}");
        assert!(a.abs() < tol && f.abs() < 1e-4, "{rate}: {a} {f}");
    }
}

#[test]
fn outputs_have_no_content_to_alias_above_100_hz() {
    // Sample picking at the output rate is exact sampling when the outputs carry nothing
    // above the band: check the series' power above 100 Hz over the RMS window.
    use realfft::RealFftPlanner;
    let cfg = short_config(600.0);
    let speed = 137.0;
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(&cfg, speed, Quality::QN2, Scaling::Peak).unwrap();
    let track = Track::synthesize(&spec, 2);
    let run = simulate_run(&cfg, &sys, &track, speed, Method::Exact, 0.0).unwrap();
    let fs = run.rate_hz;
    for c in CHANNELS {
        let y = &run.out.get(c)[run.window.0..run.window.1];
        // Hann window against leakage from the window edges.
        let n = y.len();
        let mut buf: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| v * (std::f64::consts::PI * i as f64 / n as f64).sin().powi(2))
            .collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let mut spec_out = fft.make_output_vec();
        fft.process(&mut buf, &mut spec_out).unwrap();
        let total: f64 = spec_out.iter().map(|z| z.norm_sqr()).sum();
        let k100 = (100.0 * n as f64 / fs) as usize;
        let high: f64 = spec_out[k100..].iter().map(|z| z.norm_sqr()).sum();
        println!("{c}: power above 100 Hz {:.2e}", high / total);
        assert!(high / total < 1e-8, "{c}: {}", high / total);
    }
}
