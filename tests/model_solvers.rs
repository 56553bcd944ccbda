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
    (v * run_window.0 as f64 / fs, v * (run_window.1 - 1) as f64 / fs)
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
        assert!(e < tol, "{speed} km/h seed {seed} {c}: {} vs {}", td.get(c), fd.get(c));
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
