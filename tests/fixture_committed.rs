//! The committed fixtures (`fixtures/`) and the demo campaign (`recordings/demo/`): each reads
//! back, its sequences match its truth file, and the small twin regenerates byte for byte from
//! the command in `fixtures/README.md`.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::fixture::make::{WriteOptions, make_fixture};
use bogieval::fixture::{FixtureOptions, OutputFormat, SpeedProfile, Truth};
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::{Measurement, measure};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(rel: &str) -> (Truth, Measurement, bogieval::Recording) {
    let cfg = Config::default();
    let path = root().join(rel);
    let truth_path = path.with_extension("truth.json");
    let truth: Truth = serde_json::from_str(&std::fs::read_to_string(&truth_path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", truth_path.display()));
    let rec = read_recording(&path, &cfg, &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{rel}: {e}"));
    let m = measure(&rec, &cfg).unwrap();
    (truth, m, rec)
}

/// Every sequence matches a truth window within `tol`; returns (matched, truth windows).
fn matches(rel: &str, t: &Truth, m: &Measurement, tol: f64) -> (usize, usize) {
    let tw: Vec<_> = t
        .stretches
        .iter()
        .flat_map(|s| s.windows.iter())
        .chain(t.other_windows.iter())
        .collect();
    let mut worst: f64 = 0.0;
    for s in &m.sequences {
        let w = tw
            .iter()
            .find(|w| (w.t_start_s - s.t_start_s).abs() < 0.05)
            .unwrap_or_else(|| panic!("{rel}: sequence at {} s not in the truth", s.t_start_s));
        for c in CHANNELS {
            let dev = (s.rms.get(c) - w.rms_mps2.get(c)).abs() / w.rms_mps2.get(c);
            worst = worst.max(dev);
            assert!(
                dev < tol,
                "{rel}: sequence at {} s, {c}: deviation {dev}",
                s.t_start_s
            );
        }
    }
    println!(
        "{rel}: {} sequences, {} truth windows, worst RMS deviation {worst:.2e}",
        m.sequences.len(),
        tw.len()
    );
    (m.sequences.len(), tw.len())
}

#[test]
fn clean_fixtures_match_their_truth() {
    for rel in [
        "fixtures/clean-qn2.mcap",
        "fixtures/clean-qn1.mcap",
        "fixtures/degraded-qn2-x1.5.mcap",
        "fixtures/twin-117.mcap",
        "fixtures/twin-117-semicolon.csv",
    ] {
        let (t, m, rec) = load(rel);
        assert!(rec.damage.is_none(), "{rel}");
        let (n, nt) = matches(rel, &t, &m, 2e-3);
        assert_eq!(n, nt, "{rel}");
    }
}

#[test]
fn the_degraded_track_is_one_and_a_half_times_the_clean_one() {
    let (t, _, _) = load("fixtures/degraded-qn2-x1.5.mcap");
    assert_eq!(t.quality_scale, 1.5);
    for s in &t.sections {
        assert!((s.peak_mm - 15.0).abs() < 1e-9, "{s:?}");
    }
    let (q1, _, _) = load("fixtures/clean-qn1.mcap");
    assert!(q1.sections.iter().all(|s| (s.peak_mm - 6.0).abs() < 1e-9));
}

#[test]
fn csv_twin_equals_the_mcap_twin() {
    let (_, a, _) = load("fixtures/twin-117.mcap");
    let (_, b, _) = load("fixtures/twin-117-semicolon.csv");
    assert_eq!(a.sequences.len(), 1);
    assert_eq!(a.sequences.len(), b.sequences.len());
    for (x, y) in a.sequences.iter().zip(&b.sequences) {
        assert!((x.t_start_s - y.t_start_s).abs() < 1e-9);
        for c in CHANNELS {
            assert!((x.rms.get(c) - y.rms.get(c)).abs() <= 1e-9 * x.rms.get(c));
        }
    }
}

#[test]
fn damaged_fixtures_lose_sequences_and_say_why() {
    let (t, m, rec) = load("fixtures/truncated-0.6.mcap");
    let d = rec.damage.expect("the cut file reports damage");
    println!(
        "truncated-0.6: {} (last good {} s)",
        d.message, d.last_good_t_s
    );
    let (n, nt) = matches("fixtures/truncated-0.6.mcap", &t, &m, 2e-3);
    assert!(n < nt && n > 0, "{n} of {nt}");

    let (t, m, rec) = load("fixtures/holes-dropouts-gap.mcap");
    assert!(rec.damage.is_none());
    assert_eq!(t.effects.gps_dropouts.len(), 3);
    assert!(t.effects.block_gap.is_some());
    let (n, nt) = matches("fixtures/holes-dropouts-gap.mcap", &t, &m, 2e-3);
    assert_eq!(n, nt);
    // The clean twin of the same schedule has 8 windows; the holes cost some.
    assert!(n < 8, "{n}");
}

#[test]
fn demo_campaign_matches_its_truth() {
    for rel in [
        "recordings/demo/demo-run1.mcap",
        "recordings/demo/demo-run2.mcap",
        "recordings/demo/demo-run3.mcap",
    ] {
        let (t, m, _) = load(rel);
        assert!(t.description.contains("SYNTHETIC"));
        assert!(t.effects.noise_mps2 > 0.0 && t.effects.out_of_band);
        let (n, nt) = matches(rel, &t, &m, 0.02);
        assert!(n >= 3 && n == nt, "{rel}: {n} of {nt}");
    }
}

#[test]
fn the_small_twin_regenerates_byte_for_byte() {
    // fixtures/README.md: bogieval fixture --out fixtures/twin-117.mcap --seed 4 --profile 0-24:117
    let cfg = Config::default();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-24:117").unwrap(),
        seed: 4,
        ..FixtureOptions::default()
    };
    let (bytes, _, _) = make_fixture(
        &cfg,
        &o,
        OutputFormat::Mcap,
        "twin-117.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    let committed = std::fs::read(root().join(Path::new("fixtures/twin-117.mcap"))).unwrap();
    assert!(
        bytes == committed,
        "fixtures/twin-117.mcap is stale (the model, ingest or fixture code changed): \
         regenerate all fixtures with fixtures/generate.sh"
    );
}
