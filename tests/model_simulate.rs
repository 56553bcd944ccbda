//! Realisation statistics: scaling laws, filtering, thread-count independence, the PSD.

use bogieval::config::{Method, Quality, Scaling};
use bogieval::model::simulate::spec_for;
use bogieval::model::{BogieSystem, FreqResponse, SimRequest, Track, response_psd, simulate};
use bogieval::signal::{Band, BandFilter};
use bogieval::{CHANNELS, Config};
use proptest::prelude::*;
use realfft::RealFftPlanner;

/// A simple zero-phase band-pass for the tests: power gain
/// `1 / (1 + (f_lo / f)^4) / (1 + (f / f_hi)^8)`, applied by FFT (circular).
struct TestFilter {
    band: Band,
}

impl BandFilter for TestFilter {
    fn band(&self) -> Band {
        self.band
    }
    fn power_gain(&self, f_hz: f64) -> f64 {
        if f_hz <= 0.0 {
            return 0.0;
        }
        1.0 / (1.0 + (self.band.lo_hz / f_hz).powi(4)) / (1.0 + (f_hz / self.band.hi_hz).powi(8))
    }
    fn apply(&self, x: &mut [f64], fs: f64) {
        let n = x.len();
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
        let mut spec = fwd.make_output_vec();
        let mut buf = x.to_vec();
        fwd.process(&mut buf, &mut spec).unwrap();
        for (k, s) in spec.iter_mut().enumerate() {
            *s *= self.power_gain(k as f64 * fs / n as f64).sqrt() / n as f64;
        }
        spec[0].im = 0.0;
        if n.is_multiple_of(2) {
            spec.last_mut().unwrap().im = 0.0;
        }
        inv.process(&mut spec, x).unwrap();
    }
}

fn req(speed: f64, q: Quality, r: usize, method: Method) -> SimRequest<'static> {
    SimRequest {
        speed_kmh: speed,
        quality: q,
        realizations: r,
        seed: 100,
        method,
        scaling: Scaling::Peak,
        filter: None,
        memo: None,
    }
}

#[test]
fn qn2_over_qn1_is_ten_sixths_under_peak_scaling() {
    let cfg = Config::default();
    for speed in [60.0, 117.0, 137.0] {
        let a = simulate(&cfg, &req(speed, Quality::QN1, 10, Method::Freq)).unwrap();
        let b = simulate(&cfg, &req(speed, Quality::QN2, 10, Method::Freq)).unwrap();
        for (ra, rb) in a.per_realization.iter().zip(&b.per_realization) {
            for c in CHANNELS {
                let ratio = rb.get(c) / ra.get(c);
                assert!((ratio - 10.0 / 6.0).abs() < 1e-9, "{speed} {c}: {ratio}");
            }
        }
        assert!((b.mean_peak_mm - 10.0).abs() < 1e-9 && (a.mean_peak_mm - 6.0).abs() < 1e-9);
    }
}

#[test]
fn sigma_scaling_reports_uic_sigma_and_no_spread() {
    let cfg = Config::default();
    let mut r = req(117.0, Quality::QN2, 5, Method::Freq);
    r.scaling = Scaling::Sigma;
    let s = simulate(&cfg, &r).unwrap();
    assert!(
        (s.mean_sigma_mm / 1.7 - 1.0).abs() < 0.01,
        "{}",
        s.mean_sigma_mm
    );
    assert_eq!(s.mean_k_eta, 1.0);
    assert_eq!(s.sd.axle1, 0.0);
    // Per realisation the two scalings differ by the sigma-scaled track's peak over eta_adm
    // (same phases): with the default table that peak is above eta_adm, about 1.4 times.
    let p = simulate(&cfg, &req(117.0, Quality::QN2, 5, Method::Freq)).unwrap();
    let sigma_peaks: Vec<f64> = (0..5)
        .map(|i| {
            let mut spec = spec_for(&cfg, 117.0, Quality::QN2, Scaling::Sigma).unwrap();
            spec.scaling = Scaling::Sigma;
            Track::synthesize(&spec, 100 + i).achieved_peak_mm()
        })
        .collect();
    for (i, peak) in sigma_peaks.iter().enumerate() {
        let ratio = s.per_realization[i].frame1 / p.per_realization[i].frame1;
        assert!((ratio - peak / 10.0).abs() < 1e-9, "{ratio} vs {peak}");
    }
    let mean_ratio = s.mean.frame1 / p.mean.frame1;
    assert!(mean_ratio > 1.1 && mean_ratio < 2.0, "{mean_ratio}");
}

#[test]
fn filtered_rms_is_the_sum_with_the_gain() {
    let cfg = Config::default();
    let speed = 117.0;
    let f = TestFilter {
        band: Band::for_speed(speed, 3.0, 120.0),
    };
    let mut r = req(speed, Quality::QN2, 4, Method::Freq);
    let plain = simulate(&cfg, &r).unwrap();
    r.filter = Some(&f);
    let filt = simulate(&cfg, &r).unwrap();
    assert!(filt.filtered && filt.band == f.band());
    // The explicit sum, independently of FreqResponse's own sums.
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(&cfg, speed, Quality::QN2, Scaling::Peak).unwrap();
    let fr = FreqResponse::new(&sys, &spec, speed).unwrap();
    for (i, rms) in filt.per_realization.iter().enumerate() {
        let k = Track::synthesize(&spec, 100 + i as u64).k_eta();
        for c in CHANNELS {
            let ms: f64 = (0..spec.len())
                .map(|j| {
                    let w = speed / 3.6 * spec.omega(j);
                    let g = f.power_gain(w / std::f64::consts::TAU);
                    0.5 * (k * spec.amplitudes_m[j]).powi(2) * fr.h[j][c.index()].norm_sqr() * g
                })
                .sum();
            assert!((rms.get(c) / ms.sqrt() - 1.0).abs() < 1e-12);
            assert!(rms.get(c) < plain.per_realization[i].get(c));
        }
    }
}

#[test]
fn filtered_time_domain_matches_filtered_frequency_domain() {
    // The exact solver's series through the test filter (whole run, margin past L) against
    // the windowed frequency-domain RMS with the gain.
    use bogieval::model::simulate::{series_rms, simulate_run};
    let mut cfg = Config::default();
    cfg.track.length_m = 800.0;
    let speed = 117.0;
    let f = TestFilter {
        band: Band::for_speed(speed, 3.0, 120.0),
    };
    let sys = BogieSystem::new(&cfg.vehicle).unwrap();
    let spec = spec_for(&cfg, speed, Quality::QN2, Scaling::Peak).unwrap();
    let track = Track::synthesize(&spec, 4);
    let v = speed / 3.6;
    let mut run = simulate_run(
        &cfg,
        &sys,
        &track,
        speed,
        Method::Exact,
        v * cfg.filter.margin_s,
    )
    .unwrap();
    let td = series_rms(&mut run, Some(&f));
    let fs = cfg.simulation.output_rate_hz;
    let (x1, x2) = (
        v * run.window.0 as f64 / fs,
        v * (run.window.1 - 1) as f64 / fs,
    );
    let fd = FreqResponse::new(&sys, &spec, speed)
        .unwrap()
        .windowed_rms(&track, x1, x2, Some(&f));
    for c in CHANNELS {
        let e = td.get(c) / fd.get(c) - 1.0;
        println!(
            "{c}: time {:.5} freq {:.5} rel {e:.2e}",
            td.get(c),
            fd.get(c)
        );
        assert!(e.abs() < 0.01, "{c}: {e}");
    }
}

#[test]
fn result_is_independent_of_thread_count() {
    let cfg = Config::default();
    let mut cfg_short = cfg.clone();
    cfg_short.track.length_m = 400.0;
    for (c, m, n) in [(&cfg, Method::Freq, 16), (&cfg_short, Method::Exact, 3)] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| simulate(c, &req(137.0, Quality::QN2, n, m)).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.per_realization, b.per_realization);
        assert_eq!(a.mean, b.mean);
        assert_eq!(a.sd, b.sd);
    }
}

#[test]
fn response_psd_integrates_to_mean_square() {
    let mut cfg = Config::default();
    cfg.simulation.realizations = 20;
    cfg.simulation.seed = 100;
    let speed = 117.0;
    let band = Band::for_speed(speed, 3.0, 120.0);
    let n = 20_000;
    let df = (band.hi_hz - band.lo_hz) / n as f64;
    let freqs: Vec<f64> = (0..=n).map(|i| band.lo_hz + i as f64 * df).collect();
    let psd = response_psd(&cfg, speed, Quality::QN2, &freqs, None).unwrap();
    let s = simulate(&cfg, &req(speed, Quality::QN2, 20, Method::Freq)).unwrap();
    for c in CHANNELS {
        let p = psd.get(c);
        let integral: f64 = (0..n).map(|i| 0.5 * (p[i] + p[i + 1]) * df).sum();
        let ms: f64 = s
            .per_realization
            .iter()
            .map(|r| r.get(c).powi(2))
            .sum::<f64>()
            / 20.0;
        assert!(
            (integral / ms - 1.0).abs() < 0.02,
            "{c}: {integral} vs {ms}"
        );
    }
    let outside = response_psd(&cfg, speed, Quality::QN2, &[0.1, 20.0], None).unwrap();
    assert_eq!(outside.axle1, vec![0.0, 0.0]);
}

#[test]
fn bad_requests_are_errors() {
    let cfg = Config::default();
    let e = simulate(&cfg, &req(117.0, Quality::QN1, 0, Method::Freq)).unwrap_err();
    assert!(e.to_string().contains("realizations"), "{e}");
    let e = simulate(&cfg, &req(-5.0, Quality::QN1, 1, Method::Freq)).unwrap_err();
    assert!(e.to_string().contains("speed_kmh"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]
    /// RMS is linear in eta_adm (DESIGN section 7 relies on it for eta_eq).
    #[test]
    fn rms_is_linear_in_eta_adm(factor in 0.05f64..20.0, speed in 40.0f64..160.0) {
        let cfg = Config::default();
        let mut scaled = cfg.clone();
        for row in &mut scaled.track.quality_table {
            row.peak_qn2_mm *= factor;
        }
        let a = simulate(&cfg, &req(speed, Quality::QN2, 3, Method::Freq)).unwrap();
        let b = simulate(&scaled, &req(speed, Quality::QN2, 3, Method::Freq)).unwrap();
        for c in CHANNELS {
            prop_assert!((b.mean.get(c) / a.mean.get(c) / factor - 1.0).abs() < 1e-10);
        }
    }
}
