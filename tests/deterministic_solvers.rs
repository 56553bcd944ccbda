//! Independent routes for the deterministic comparison:
//! - the time-domain model on a measured track (exact solver along the chainage, band-pass
//!   with margins) against the frequency-domain response to the same profile (its FFT times
//!   the model's output phasors and the filter's zero-phase amplitude), signal by signal, and
//!   against the RMS that the profile's Welch spectrum predicts through the same transfer;
//! - the transmissibility estimated from a fixture's signals (H1, Welch) against the model's
//!   analytic frame / axle-box ratio.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::deterministic::simulate::constant_speed_run;
use bogieval::deterministic::{self, DeterministicOptions, Profile};
use bogieval::fixture::FixtureOptions;
use bogieval::fixture::generate::generate;
use bogieval::fixture::make::track_csv;
use bogieval::ingest::geometry::read_geometry;
use bogieval::model::BogieSystem;
use bogieval::model::freq::output_phasors;
use bogieval::model::simulate::series_rms;
use bogieval::signal::interp::catmull_rom;
use bogieval::signal::{Band, BandFilter, BandPass, welch_cross};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;
use std::f64::consts::TAU;

/// The track under a fixture, as a geometry file holds it (0.25 m).
fn measured_track() -> Profile {
    let cfg = Config::default();
    let o = FixtureOptions {
        profile: bogieval::fixture::SpeedProfile::parse("0-160:117").unwrap(),
        seed: 5,
        ..FixtureOptions::default()
    };
    let g = generate(&cfg, &o, "t.mcap").unwrap();
    let csv = track_csv(&cfg, &o, &g, "t.mcap", 0.25);
    let geo = read_geometry(&csv[..], "t.csv").unwrap();
    Profile::from_geometry(&geo, 0.5).unwrap()
}

#[test]
fn time_domain_on_a_measured_track_equals_the_frequency_domain_response() {
    let cfg = Config::default();
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let profile = measured_track();
    let speed = 117.0;
    let v = speed / 3.6;
    let fs = cfg.simulation.output_rate_hz;
    let band = Band::for_speed(speed, 3.0, 120.0);
    let filter = BandPass::with_design_rate(band, &cfg.filter, fs).unwrap();
    let (from, to) = (600.0, 2600.0);
    // Time domain: the deterministic route's run, filtered over its margins.
    let mut run = constant_speed_run(&cfg, &sys, &profile, speed, (from, to), 5.0).unwrap();
    let rms_time = series_rms(&mut run, Some(&filter as &dyn BandFilter));
    let x_first = (from - v * 5.0).max(profile.x0_m + cfg.vehicle.wheelbase_m);

    // Frequency domain: FFT of the profile over a long stretch around the run.
    let dx = profile.dx_m;
    let (a, b) = (from - 400.0, to + 400.0);
    let i0 = ((a - profile.x0_m) / dx).round() as usize;
    let n = (((b - a) / dx) as usize).next_power_of_two();
    let mut buf: Vec<Complex64> = (0..n)
        .map(|j| Complex64::new(profile.eta_m[i0 + j], 0.0))
        .collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let tau = cfg.vehicle.wheelbase_m / v;
    let mut out: Vec<Vec<f64>> = Vec::new();
    for c in CHANNELS {
        let mut s = buf.clone();
        for (k, z) in s.iter_mut().enumerate() {
            // Signed wavenumber of bin k, cycles/m.
            let kk = if k <= n / 2 {
                k as f64
            } else {
                k as f64 - n as f64
            };
            let f = v * kk / (n as f64 * dx);
            let g = filter.power_gain(f.abs()).sqrt();
            let h = output_phasors(&sys, TAU * f.abs(), tau).unwrap()[c.index()];
            *z *= if f >= 0.0 { h } else { h.conj() } * (g / n as f64);
        }
        planner.plan_fft_inverse(n).process(&mut s);
        out.push(s.iter().map(|z| z.re).collect());
    }
    // Compare on the chainage grid inside the window.
    let x0 = profile.x0_m + i0 as f64 * dx;
    for c in CHANNELS {
        let time = run.out.get(c);
        let (mut sab, mut saa, mut sbb, mut n_pts) = (0.0, 0.0, 0.0, 0);
        let mut x = from;
        while x <= to {
            let pos = (x - x_first) / v * fs;
            let td = catmull_rom(time, pos);
            let fd = out[c.index()][((x - x0) / dx).round() as usize];
            sab += td * fd;
            saa += td * td;
            sbb += fd * fd;
            n_pts += 1;
            x += dx;
        }
        let corr = sab / (saa * sbb).sqrt();
        let ratio = (saa / sbb).sqrt();
        println!(
            "{c}: time domain RMS {:.5} ({:.5} on the grid), frequency domain {:.5}, correlation \
             {corr:.6}, ratio {ratio:.5} over {n_pts} points",
            rms_time.get(c),
            (saa / n_pts as f64).sqrt(),
            (sbb / n_pts as f64).sqrt()
        );
        assert!(corr > 0.9999, "{c}: {corr}");
        assert!((ratio - 1.0).abs() < 3e-3, "{c}: {ratio}");
    }

    // The RMS the profile's Welch spectrum predicts: sum G(kappa) |H(2 pi V kappa)|^2 |F|^2 dk.
    let seg =
        &profile.eta_m[((from - profile.x0_m) / dx) as usize..((to - profile.x0_m) / dx) as usize];
    let psd = welch_cross(seg, seg, 1.0 / dx, 1024, 0.5).unwrap();
    let dk = psd.freqs_hz[1];
    for c in CHANNELS {
        let ms: f64 = psd
            .freqs_hz
            .iter()
            .zip(&psd.gxx)
            .skip(1)
            .map(|(&kappa, &g)| {
                let f = v * kappa;
                let h = output_phasors(&sys, TAU * f, tau).unwrap()[c.index()];
                g * h.norm_sqr() * filter.power_gain(f) * dk
            })
            .sum();
        let dev = ms.sqrt() / rms_time.get(c) - 1.0;
        println!(
            "{c}: RMS from the profile's spectrum {:.5} vs time domain {:.5} ({:+.2} %)",
            ms.sqrt(),
            rms_time.get(c),
            100.0 * dev
        );
        assert!(dev.abs() < 0.05, "{c}: {dev}");
    }
}

#[test]
fn measured_transmissibility_matches_the_models_on_a_fixture() {
    let cfg = Config::default();
    let o = FixtureOptions {
        seed: 3,
        ..FixtureOptions::default()
    };
    let g = generate(&cfg, &o, "fx.mcap").unwrap();
    let csv = track_csv(&cfg, &o, &g, "fx.mcap", 0.25);
    let geo = read_geometry(&csv[..], "fx.csv").unwrap();
    let r = deterministic::run(&cfg, &g.recording, &geo, &DeterministicOptions::default()).unwrap();
    assert_eq!(r.transmissibility.len(), 4);
    for t in &r.transmissibility {
        println!(
            "{} {}/{}: {} segments, {} coherent bins, RMS magnitude deviation {:.2} %",
            t.group, t.output, t.input, t.segments, t.bins_used, t.magnitude_deviation_pct
        );
        assert!(t.bins_used >= 30, "{}", t.bins_used);
        assert!(
            t.magnitude_deviation_pct < 3.0,
            "{}",
            t.magnitude_deviation_pct
        );
        for k in 0..t.freq_hz.len() {
            let f = t.freq_hz[k];
            if f >= t.band.lo_hz && f <= t.band.hi_hz && t.coherence[k] >= 0.95 {
                let d = (t.measured_phase_deg[k] - t.model_phase_deg[k] + 540.0) % 360.0 - 180.0;
                assert!(d.abs() < 6.0, "{f} Hz: phase {d} degrees");
            }
        }
    }
}
