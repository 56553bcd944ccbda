//! Fixtures written to disk, read back with `ingest` and measured with `pipeline::measure`:
//! the sequences sit at the scheduled speeds and their RMS matches the truth file.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::fixture::make::{WriteOptions, make_fixture, write_fixture};
use bogieval::fixture::truth::{Truth, WindowTruth};
use bogieval::fixture::{Effects, FixtureError, FixtureOptions, OutputFormat, SpeedProfile};
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::{Measurement, measure};
use std::path::Path;

/// Two 20 s windows at each of the paper's speeds.
const SHORT: &str = "0-45:117,45-52:117>137,52-97:137";

fn opts(effects: Effects, seed: u64) -> FixtureOptions {
    FixtureOptions {
        profile: SpeedProfile::parse(SHORT).unwrap(),
        seed,
        effects,
        ..FixtureOptions::default()
    }
}

fn write_and_measure(
    dir: &Path,
    name: &str,
    o: &FixtureOptions,
    w: &WriteOptions,
) -> (Truth, Measurement, bogieval::Recording) {
    let cfg = Config::default();
    let path = dir.join(name);
    let written = write_fixture(&cfg, o, &path, w).unwrap();
    let text = std::fs::read_to_string(&written.truth_path).unwrap();
    let truth: Truth = serde_json::from_str(&text).unwrap();
    // The file holds what was computed (JSON's decimal round trip may move the last bit).
    let (a, b) = (truth_windows(&truth), truth_windows(&written.truth));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.t_start_s, y.t_start_s);
        for c in CHANNELS {
            assert!((x.rms_mps2.get(c) - y.rms_mps2.get(c)).abs() <= 1e-12 * y.rms_mps2.get(c));
        }
    }
    assert_eq!(truth.sections.len(), written.truth.sections.len());
    assert_eq!(truth.config_digest, cfg.digest());
    let rec = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
    let m = measure(&rec, &cfg).unwrap();
    (truth, m, rec)
}

fn truth_windows(t: &Truth) -> Vec<&WindowTruth> {
    let mut v: Vec<&WindowTruth> = t.stretches.iter().flat_map(|s| s.windows.iter()).collect();
    v.extend(t.other_windows.iter());
    v.sort_by(|a, b| a.t_start_s.total_cmp(&b.t_start_s));
    v
}

/// Every measured sequence is a truth window (same start within a sample) with RMS within
/// `tol` (relative); returns the worst relative deviation.
fn check_against_truth(t: &Truth, m: &Measurement, tol: f64) -> f64 {
    let tw = truth_windows(t);
    let mut worst: f64 = 0.0;
    for s in &m.sequences {
        let w = tw
            .iter()
            .find(|w| (w.t_start_s - s.t_start_s).abs() < 1.0 / 2048.0)
            .unwrap_or_else(|| panic!("sequence at {} s is not in the truth", s.t_start_s));
        assert!(
            (w.speed_kmh - s.speed_kmh).abs() < 0.5,
            "{} vs {}",
            w.speed_kmh,
            s.speed_kmh
        );
        for c in CHANNELS {
            let (a, b) = (*s.rms.get(c), *w.rms_mps2.get(c));
            let dev = (a - b).abs() / b;
            worst = worst.max(dev);
            assert!(
                dev < tol,
                "sequence at {} s, {c}: measured {a}, truth {b}",
                s.t_start_s
            );
        }
    }
    worst
}

fn speeds_of(m: &Measurement) -> Vec<f64> {
    m.sequences.iter().map(|s| s.speed_kmh).collect()
}

#[test]
fn clean_mcap_reads_back_at_the_scheduled_speeds_with_the_true_rms() {
    let dir = tempfile::tempdir().unwrap();
    let (t, m, rec) = write_and_measure(
        dir.path(),
        "clean.mcap",
        &opts(Effects::default(), 3),
        &WriteOptions::default(),
    );
    assert!(rec.damage.is_none());
    assert_eq!(t.stretches.len(), 2);
    for s in &t.stretches {
        assert_eq!(s.windows.len(), 2, "{s:?}");
    }
    assert_eq!(m.sequences.len(), 4);
    for (v, want) in speeds_of(&m).iter().zip([117.0, 117.0, 137.0, 137.0]) {
        assert!((v - want).abs() < 0.5, "{v} vs {want}");
    }
    let worst = check_against_truth(&t, &m, 0.02);
    println!(
        "clean MCAP: worst RMS deviation from the truth {:.2e}",
        worst
    );
    // Only the 1e-3 m/s^2 quantisation separates file and truth.
    assert!(worst < 2e-3, "{worst}");
}

#[test]
fn noise_and_out_of_band_content_stay_within_two_percent() {
    let dir = tempfile::tempdir().unwrap();
    let e = Effects {
        noise_mps2: 0.05,
        out_of_band: true,
        gps_noise_kmh: 0.2,
        ..Effects::default()
    };
    let (t, m, _) = write_and_measure(
        dir.path(),
        "noisy.mcap",
        &opts(e.clone(), 3),
        &WriteOptions::default(),
    );
    assert!(m.sequences.len() >= 3, "{}", m.sequences.len());
    let worst = check_against_truth(&t, &m, 0.02);
    println!(
        "noise 0.05 m/s^2 + drift + corrugation: worst RMS deviation {:.2e}",
        worst
    );
    // The raw (unfiltered) signal is far from the truth: the band-pass did the work.
    let cfg = Config::default();
    let g = bogieval::fixture::generate::generate(&cfg, &opts(e, 3), "x").unwrap();
    let raw =
        |v: &[f32]| (v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    let raw_axle = raw(&g.recording.accel.axle1);
    let clean_axle = raw(&g.truth_recording.accel.axle1);
    assert!(raw_axle > 1.5 * clean_axle, "{raw_axle} {clean_axle}");
}

#[test]
fn csv_and_mcap_twins_give_the_same_sequences_and_rms() {
    let dir = tempfile::tempdir().unwrap();
    let o = opts(Effects::default(), 8);
    let (tm, mm, _) = write_and_measure(dir.path(), "twin-mcap.mcap", &o, &WriteOptions::default());
    let csv = WriteOptions {
        delimiter: b';',
        decimal_comma: true,
        ..WriteOptions::default()
    };
    let (tc, mc, _) = write_and_measure(dir.path(), "twin-csv.csv", &o, &csv);
    let text = std::fs::read_to_string(dir.path().join("twin-csv.csv")).unwrap();
    let row = text.lines().nth(2049).unwrap();
    assert!(row.starts_with("1;") && row.contains(','), "{row}");
    assert_eq!(tm.stretches, tc.stretches);
    assert_eq!(mm.sequences.len(), mc.sequences.len());
    assert_eq!(mm.sequences.len(), 4);
    for (a, b) in mm.sequences.iter().zip(&mc.sequences) {
        assert!((a.t_start_s - b.t_start_s).abs() < 1e-9);
        assert!((a.speed_kmh - b.speed_kmh).abs() < 1e-9);
        for c in CHANNELS {
            let (x, y) = (*a.rms.get(c), *b.rms.get(c));
            assert!((x - y).abs() <= 1e-9 * x, "{c}: {x} vs {y}");
        }
    }
}

#[test]
fn a_truncated_file_reads_with_damage_and_fewer_sequences() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(Effects::default(), 3);
    o.truncate = Some(0.6);
    let (t, m, rec) = write_and_measure(dir.path(), "cut.mcap", &o, &WriteOptions::default());
    let d = rec.damage.as_ref().expect("a damage report");
    println!(
        "cut file: {} ; last good t = {} s",
        d.message, d.last_good_t_s
    );
    assert!(d.last_good_t_s < 0.7 * t.duration_s && d.last_good_t_s > 0.4 * t.duration_s);
    assert_eq!(
        t.effects.written_bytes,
        (t.effects.full_bytes as f64 * 0.6).floor() as u64
    );
    let n_truth = truth_windows(&t).len();
    assert!(
        m.sequences.len() < n_truth,
        "{} vs {}",
        m.sequences.len(),
        n_truth
    );
    assert!(!m.sequences.is_empty());
    check_against_truth(&t, &m, 0.02);
}

#[test]
fn dropouts_and_a_block_gap_cost_sequences_and_are_recorded() {
    let cfg = Config::default();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-150:117").unwrap(),
        seed: 4,
        effects: Effects {
            dropouts: true,
            block_gap: true,
            ..Effects::default()
        },
        ..FixtureOptions::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let (t, m, rec) = write_and_measure(dir.path(), "holes.mcap", &o, &WriteOptions::default());
    assert_eq!(t.effects.gps_dropouts.len(), 3);
    let gap = t.effects.block_gap.expect("gap recorded");
    assert!((gap.t_end_s - gap.t_start_s - 2.0).abs() < 1e-9);
    // The reader found the gap.
    assert!(
        rec.flags
            .iter()
            .any(|f| f.t_start_s < gap.t_end_s && f.t_end_s > gap.t_start_s),
        "{:?}",
        rec.flags
    );
    // No sequence crosses a hole.
    let holes: Vec<_> = t
        .effects
        .gps_dropouts
        .iter()
        .chain(std::iter::once(&gap))
        .collect();
    for s in &m.sequences {
        for h in &holes {
            assert!(
                s.t_end_s <= h.t_start_s + 1.0 || s.t_start_s >= h.t_end_s - 1.0,
                "{s:?} crosses {h:?}"
            );
        }
    }
    // A clean 150 s run holds 7 windows; the holes take some.
    let clean = FixtureOptions {
        effects: Effects::default(),
        ..o.clone()
    };
    let (_, _, g_clean) = make_fixture(
        &cfg,
        &clean,
        OutputFormat::Mcap,
        "c.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    let n_clean = measure(&g_clean.truth_recording, &cfg)
        .unwrap()
        .sequences
        .len();
    assert_eq!(n_clean, 7);
    assert!(
        m.sequences.len() < n_clean && m.sequences.len() >= 2,
        "{}",
        m.sequences.len()
    );
    check_against_truth(&t, &m, 0.02);
}

#[test]
fn existing_files_are_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = Config::default();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-10:117").unwrap(),
        ..FixtureOptions::default()
    };
    let p = dir.path().join("f.mcap");
    write_fixture(&cfg, &o, &p, &WriteOptions::default()).unwrap();
    let before = std::fs::read(&p).unwrap();
    let e = write_fixture(
        &cfg,
        &FixtureOptions {
            seed: 99,
            ..o.clone()
        },
        &p,
        &WriteOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, FixtureError::Exists { .. }), "{e}");
    assert!(e.to_string().contains("--force"));
    assert_eq!(std::fs::read(&p).unwrap(), before);
    let force = WriteOptions {
        force: true,
        ..WriteOptions::default()
    };
    write_fixture(
        &cfg,
        &FixtureOptions {
            seed: 99,
            ..o.clone()
        },
        &p,
        &force,
    )
    .unwrap();
    assert_ne!(std::fs::read(&p).unwrap(), before);
    // Only the two files, no temporaries.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    let e = write_fixture(
        &cfg,
        &o,
        &dir.path().join("f.txt"),
        &WriteOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains(".mcap or .csv"), "{e}");
}

#[test]
fn a_csv_with_a_block_gap_reads_back_like_the_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-110:117").unwrap(),
        seed: 12,
        effects: Effects {
            block_gap: true,
            ..Effects::default()
        },
        ..FixtureOptions::default()
    };
    let (tm, mm, rm) = write_and_measure(dir.path(), "gap-m.mcap", &o, &WriteOptions::default());
    let (tc, mc, rc) = write_and_measure(dir.path(), "gap-c.csv", &o, &WriteOptions::default());
    let gap = tm.effects.block_gap.unwrap();
    for rec in [&rm, &rc] {
        assert!(
            rec.flags
                .iter()
                .any(|f| f.t_start_s < gap.t_end_s && f.t_end_s > gap.t_start_s),
            "{}: {:?}",
            rec.source,
            rec.flags
        );
    }
    assert_eq!(mm.sequences.len(), mc.sequences.len());
    assert!(mm.sequences.len() >= 3);
    for s in mm.sequences.iter().chain(&mc.sequences) {
        assert!(
            s.t_end_s <= gap.t_start_s || s.t_start_s >= gap.t_end_s,
            "{s:?} crosses {gap:?}"
        );
    }
    check_against_truth(&tm, &mm, 2e-3);
    check_against_truth(&tc, &mc, 2e-3);
}
