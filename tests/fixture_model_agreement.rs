//! The fixture's time-domain path (route of independently scaled sections, cubic read-out at
//! 16384 Hz, exact discretisation, decimation, band-pass) against the model's frequency-domain
//! solver through the same band-pass: over a long run the mean window RMS converges to the
//! model's mean over realisations.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::config::{Method, Quality};
use bogieval::fixture::generate::generate;
use bogieval::fixture::make::measure_truth;
use bogieval::fixture::{FixtureOptions, SpeedProfile};
use bogieval::model::{SimRequest, simulate};
use bogieval::signal::{Band, BandPass};

#[test]
fn a_long_run_converges_to_the_frequency_domain_model() {
    let cfg = Config::default();
    // 1200 s at 117 km/h: 39 km of track, 20 independently scaled sections, 59 windows.
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-1200:117").unwrap(),
        seed: 31,
        ..FixtureOptions::default()
    };
    let g = generate(&cfg, &o, "long.mcap").unwrap();
    let m = measure_truth(&cfg, &g).unwrap();
    assert!(m.sequences.len() >= 58, "{}", m.sequences.len());
    let n = m.sequences.len() as f64;
    let band = Band::for_speed(
        117.0,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    let filter =
        BandPass::with_design_rate(band, &cfg.filter, cfg.simulation.output_rate_hz).unwrap();
    let req = SimRequest {
        speed_kmh: 117.0,
        quality: Quality::QN2,
        realizations: 100,
        seed: 0,
        method: Method::Freq,
        scaling: cfg.track.scaling,
        filter: Some(&filter),
        memo: None,
    };
    let sim = simulate(&cfg, &req).unwrap();
    for c in CHANNELS {
        let fixture_mean = m.sequences.iter().map(|s| *s.rms.get(c)).sum::<f64>() / n;
        let model = *sim.mean.get(c);
        let dev = fixture_mean / model - 1.0;
        println!(
            "{c}: fixture mean over {n} windows {fixture_mean:.4}, model {model:.4} +- {:.4} m/s^2 ({:+.1} %)",
            sim.sd.get(c),
            100.0 * dev
        );
        // The model's spread over 2000 m realisations is about 9 %; over 20 sections the
        // campaign mean scatters by about 2 %, so 6 % is three standard deviations.
        assert!(dev.abs() < 0.06, "{c}: {dev}");
    }
}
