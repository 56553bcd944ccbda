//! The deterministic route on fixtures whose track is known: the model over the fixture's own
//! track reproduces the recording; a shifted chainage is found again; a scaled track shows as
//! a scaled RMS and fails; a foreign track is refused; the track estimated from the axle-boxes
//! recovers the fixture's, degrades gracefully with accelerometer noise, and validates the
//! frame channels.

use bogieval::Config;
use bogieval::channel::{CHANNELS, Channel};
use bogieval::deterministic::estimate::{EstimatedTrack, estimate_track};
use bogieval::deterministic::{self, DeterministicOptions, DeterministicOutcome, GeometryBand};
use bogieval::fixture::generate::{Generated, generate};
use bogieval::fixture::make::track_csv;
use bogieval::fixture::{Effects, FixtureOptions};
use bogieval::ingest::geometry::{ESTIMATED_FROM_KEY, TrackGeometry, read_geometry};
use bogieval::signal::{Band, BandPass};
use std::sync::OnceLock;

/// The default 3-minute fixture (117 and 137 km/h, 8 sequences) and its exact track.
fn fixture(seed: u64, noise: f64) -> (Generated, TrackGeometry) {
    let cfg = Config::default();
    let o = FixtureOptions {
        seed,
        effects: Effects {
            noise_mps2: noise,
            ..Effects::default()
        },
        ..FixtureOptions::default()
    };
    let g = generate(&cfg, &o, "fx.mcap").unwrap();
    let csv = track_csv(&cfg, &o, &g, "fx.mcap", 0.25);
    let geo = read_geometry(&csv[..], "fx.track.csv").unwrap();
    (g, geo)
}

fn clean() -> &'static (Generated, TrackGeometry) {
    static F: OnceLock<(Generated, TrackGeometry)> = OnceLock::new();
    F.get_or_init(|| fixture(1, 0.0))
}

fn opts(chainage_start_m: f64) -> DeterministicOptions {
    DeterministicOptions {
        chainage_start_m,
        band: GeometryBand::Raw,
        ..DeterministicOptions::default()
    }
}

#[test]
fn the_fixtures_own_track_reproduces_every_channel() {
    let cfg = Config::default();
    let (g, geo) = clean();
    let r = deterministic::run(&cfg, &g.recording, geo, &opts(0.0)).unwrap();
    assert!(r.alignment.credible, "{:?}", r.alignment.reason);
    assert!(
        r.alignment_offset_m.abs() < 0.05,
        "{}",
        r.alignment_offset_m
    );
    assert_eq!(r.sequences.len(), 8, "not compared: {:?}", r.not_compared);
    for s in &r.sequences {
        for c in CHANNELS {
            let m = s.channels.get(c);
            assert!(
                m.correlation >= 0.99 && m.rms_deviation_pct.abs() <= 1.0,
                "sequence {} {c}: correlation {}, RMS deviation {} %",
                s.index,
                m.correlation,
                m.rms_deviation_pct
            );
        }
    }
    assert_eq!(r.outcome(), DeterministicOutcome::Pass);
    assert_eq!(r.verdict.checks, 32);
    let worst = r
        .sequences
        .iter()
        .flat_map(|s| CHANNELS.map(|c| s.channels.get(c).rms_deviation_pct.abs()))
        .fold(0.0, f64::max);
    println!("own track: worst |RMS deviation| {worst:.4} %");
}

#[test]
fn a_shifted_chainage_is_found_within_half_a_metre() {
    let cfg = Config::default();
    let (g, geo) = clean();
    for start in [-63.4, 41.9] {
        let r = deterministic::run(&cfg, &g.recording, geo, &opts(start)).unwrap();
        assert!(r.alignment.credible, "{start}: {:?}", r.alignment.reason);
        // GPS chainage = true + start, so the offset to add is -start.
        let err = r.alignment_offset_m + start;
        println!(
            "start {start} m: offset {:+.3} m (error {err:+.3} m), peak {:.4}, sidelobe {:.3}",
            r.alignment_offset_m, r.alignment.peak_correlation, r.alignment.sidelobe_correlation
        );
        assert!(err.abs() < 0.5, "{start}: {}", r.alignment_offset_m);
        assert!(r.alignment.sidelobe_correlation < 0.5 * r.alignment.peak_correlation);
        assert_eq!(r.outcome(), DeterministicOutcome::Pass);
    }
}

#[test]
fn a_track_scaled_by_0_7_reads_30_percent_low_and_fails() {
    let cfg = Config::default();
    let (g, geo) = clean();
    let mut scaled = geo.clone();
    scaled.level_m.iter_mut().for_each(|e| *e *= 0.7);
    let r = deterministic::run(&cfg, &g.recording, &scaled, &opts(0.0)).unwrap();
    assert!(r.alignment.credible);
    for s in &r.sequences {
        for c in CHANNELS {
            let m = s.channels.get(c);
            assert!(
                (m.rms_deviation_pct + 30.0).abs() < 1.0,
                "{}",
                m.rms_deviation_pct
            );
            assert!(m.correlation > 0.99);
        }
    }
    assert_eq!(r.outcome(), DeterministicOutcome::Fail);
    assert_eq!(r.verdict.failed, r.verdict.checks);
}

#[test]
fn a_foreign_track_or_an_offset_beyond_the_window_is_refused() {
    let cfg = Config::default();
    let (g, _) = clean();
    let (_, other) = fixture(9, 0.0);
    let r = deterministic::run(&cfg, &g.recording, &other, &opts(0.0)).unwrap();
    println!(
        "foreign track: peak {:.3} at {:+.2} m",
        r.alignment.peak_correlation, r.alignment.offset_m
    );
    assert!(!r.alignment.credible);
    assert!(r.alignment.peak_correlation < 0.3);
    assert_eq!(r.outcome(), DeterministicOutcome::Refused);
    let why = r.verdict.refused_reason.unwrap();
    assert!(
        why.contains("no credible alignment") && why.contains("below the 0.5"),
        "{why}"
    );
    assert!(r.sequences.is_empty());
    // The right track, but 150 m off with a 100 m window: nothing credible inside it.
    let (_, geo) = clean();
    let r = deterministic::run(&cfg, &g.recording, geo, &opts(150.0)).unwrap();
    assert_eq!(r.outcome(), DeterministicOutcome::Refused);
    // ... and found with a wider window.
    let mut wide = cfg.clone();
    wide.deterministic.alignment_window_m = 200.0;
    let r = deterministic::run(&wide, &g.recording, geo, &opts(150.0)).unwrap();
    assert!(
        (r.alignment_offset_m + 150.0).abs() < 0.5,
        "{}",
        r.alignment_offset_m
    );
}

/// Correlation and sd ratio of the estimate against the true track, both band-passed to the
/// 3-120 m band by the measurement filter in the chainage domain, over the estimate's pieces.
fn against_truth(cfg: &Config, est: &EstimatedTrack, truth: &TrackGeometry) -> (f64, f64) {
    let dx = 0.25;
    let band = Band {
        lo_hz: 1.0 / cfg.filter.wavelength_max_m,
        hi_hz: 1.0 / cfg.filter.wavelength_min_m,
    };
    let f = BandPass::with_design_rate(band, &cfg.filter, 1.0 / dx).unwrap();
    let x0 = truth.chainage_m[0];
    let mut pieces = Vec::new();
    let mut start = 0;
    for i in 1..=est.chainage_m.len() {
        if i == est.chainage_m.len() || est.chainage_m[i] - est.chainage_m[i - 1] > 1.5 * dx {
            pieces.push(start..i);
            start = i;
        }
    }
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for p in pieces {
        let mut e = est.level_m[p.clone()].to_vec();
        let mut t: Vec<f64> = est.chainage_m[p]
            .iter()
            .map(|x| truth.level_m[((x - x0) / dx).round() as usize])
            .collect();
        f.try_apply(&mut e, 1.0 / dx).unwrap();
        f.try_apply(&mut t, 1.0 / dx).unwrap();
        for (a, b) in e.iter().zip(&t) {
            sab += a * b;
            saa += a * a;
            sbb += b * b;
        }
    }
    (sab / (saa * sbb).sqrt(), (saa / sbb).sqrt())
}

#[test]
fn the_estimated_track_recovers_the_fixtures_in_band_and_degrades_gracefully() {
    let cfg = Config::default();
    let (g, truth) = clean();
    let est = estimate_track(&cfg, &g.recording, 0.0).unwrap();
    let (corr, sd_ratio) = against_truth(&cfg, &est, truth);
    println!(
        "noise 0: {} points, correlation {corr:.4}, sd ratio {sd_ratio:.4}",
        est.chainage_m.len()
    );
    assert!(corr >= 0.98, "{corr}");
    assert!((sd_ratio - 1.0).abs() <= 0.03, "{sd_ratio}");
    assert!(est.sections.len() >= 25);
    assert!(est.psd.is_some());
    // Accelerometer noise (white, per sample): the double integration amplifies it at the
    // long wavelengths, so the estimate degrades smoothly with the noise level.
    let mut last = corr;
    for noise in [0.05, 0.2, 0.5] {
        let (gn, _) = fixture(1, noise);
        let e = estimate_track(&cfg, &gn.recording, 0.0).unwrap();
        let (c, r) = against_truth(&cfg, &e, truth);
        println!("noise {noise} m/s^2: correlation {c:.4}, sd ratio {r:.4}");
        assert!(c <= last + 1e-3, "{noise}: {c} after {last}");
        if noise <= 0.05 {
            assert!(c >= 0.98 && (r - 1.0).abs() <= 0.03, "{noise}: {c} {r}");
        }
        if noise <= 0.2 {
            assert!(c >= 0.9, "{noise}: {c}");
        }
        last = c;
    }
}

#[test]
fn the_estimated_track_validates_the_frame_channels() {
    let cfg = Config::default();
    let (g, _) = clean();
    let est = estimate_track(&cfg, &g.recording, 0.0).unwrap();
    let geo = TrackGeometry {
        columns: String::new(),
        source: "estimated.csv".into(),
        chainage_m: est.chainage_m.clone(),
        level_m: est.level_m.clone(),
        sides_averaged: false,
        provenance: vec![(ESTIMATED_FROM_KEY.to_string(), "fx.mcap".to_string())],
        warnings: Vec::new(),
    };
    let r = deterministic::run(&cfg, &g.recording, &geo, &opts(0.0)).unwrap();
    assert!(r.alignment.credible, "{:?}", r.alignment.reason);
    assert_eq!(
        r.verdict.judged_channels,
        vec![Channel::Frame1, Channel::Frame2]
    );
    assert!(
        r.notes[0].contains("no assumed track quality level"),
        "{}",
        r.notes[0]
    );
    assert!(r.sequences.len() >= 4, "{:?}", r.not_compared);
    for s in &r.sequences {
        for c in CHANNELS {
            let m = s.channels.get(c);
            println!(
                "sequence {} {c}: correlation {:.4}, RMS deviation {:+.2} % (judged {})",
                s.index, m.correlation, m.rms_deviation_pct, m.judged
            );
            assert_eq!(m.judged, !c.is_axle());
        }
    }
    assert_eq!(r.outcome(), DeterministicOutcome::Pass);
}
