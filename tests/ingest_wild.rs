//! Recordings "from the wild" (issue 23): one fixture (`tests/data/wild/source.truth.json`,
//! 60 s at 117 km/h written at 500 Hz) in the shapes real loggers write, made by
//! `tests/data/wild/generate.py`, each with the map that reads it. Each is described by
//! `inspect` with no options, and read through its map gives the fixture's true mean RMS per
//! channel.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::fixture::Truth;
use bogieval::ingest::inspect::inspect_path;
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::measure;
use std::path::PathBuf;
use std::process::Command;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/wild")
}

fn truth() -> Truth {
    let p = dir().join("source.truth.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn map_of(name: &str) -> Config {
    let p = dir().join(name).with_extension("toml");
    Config::load_or_default(Some(&p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The recording's mean RMS per channel against the truth's, within `tol` (relative); returns
/// the worst deviation.
fn mean_rms_as_the_truth(name: &str, cfg: &Config, tol: f64) -> f64 {
    let t = truth();
    assert_eq!(t.stretches.len(), 1);
    let want = &t.stretches[0];
    let rec = read_recording(&dir().join(name), cfg, &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let m = measure(&rec, cfg).unwrap();
    assert_eq!(
        m.sequences.len(),
        want.windows.len(),
        "{name}: the truth's windows"
    );
    let mut worst: f64 = 0.0;
    for c in CHANNELS {
        let mean = m.sequences.iter().map(|s| s.rms.get(c)).sum::<f64>() / m.sequences.len() as f64;
        let w = *want
            .mean_rms_mps2
            .as_ref()
            .expect("a mean per stretch")
            .get(c);
        let dev = (mean - w).abs() / w;
        println!("{name} {c}: mean RMS {mean:.6} m/s^2, truth {w:.6}, deviation {dev:.2e}");
        assert!(
            dev < tol,
            "{name} {c}: {mean} against the truth's {w} ({dev:e})"
        );
        worst = worst.max(dev);
    }
    worst
}

#[test]
fn whitespace_text_with_a_header_and_a_rate_gives_the_truth() {
    let mut cfg = map_of("logger_xyz.txt");
    cfg.channels.rate_hz = Some(500.0);
    mean_rms_as_the_truth("logger_xyz.txt", &cfg, 1e-4);
}

#[test]
fn a_headerless_table_with_time_steps_gives_the_truth() {
    let cfg = map_of("phone_headerless.txt");
    mean_rms_as_the_truth("phone_headerless.txt", &cfg, 1e-4);
}

#[test]
fn a_recording_cars_export_sampled_by_distance_gives_the_truth() {
    let cfg = map_of("car_export.csv");
    mean_rms_as_the_truth("car_export.csv", &cfg, 0.02);
    let rec = read_recording(&dir().join("car_export.csv"), &cfg, &ReadOptions::default()).unwrap();
    // One row every 0.25 m at 117 km/h: 130 rows a second, the grid's rate.
    assert_eq!(rec.sample_rate_hz, 130.0);
    let note = rec
        .warnings
        .iter()
        .find(|w| w.contains("sampled by distance"))
        .unwrap_or_else(|| panic!("{:?}", rec.warnings));
    assert!(
        note.contains("one row every 0.25 m") && note.contains("130 Hz"),
        "{note}"
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("axle1 is the mean of 2 signals"))
    );
}

#[test]
fn distance_sampling_refuses_what_it_cannot_read() {
    let tmp = tempfile::tempdir().unwrap();
    let head = "d,v,a1,a2,f1,f2\n";
    let cfg = || {
        let mut c = Config::default();
        c.channels.distance_column = Some("d".into());
        c.channels.speed_column = "v".into();
        for (q, n) in [
            ("axle1", "a1"),
            ("axle2", "a2"),
            ("frame1", "f1"),
            ("frame2", "f2"),
        ] {
            let m = Some(bogieval::config::ChannelMap {
                source: n.into(),
                field: None,
                unit: None,
                sign: 1.0,
                mean_of: Vec::new(),
                signs: Vec::new(),
            });
            match q {
                "axle1" => c.channels.axle1 = m,
                "axle2" => c.channels.axle2 = m,
                "frame1" => c.channels.frame1 = m,
                _ => c.channels.frame2 = m,
            }
        }
        c
    };
    let err = |rows: &str| {
        let p = tmp.path().join("d.csv");
        std::fs::write(&p, format!("{head}{rows}")).unwrap();
        read_recording(&p, &cfg(), &ReadOptions::default())
            .unwrap_err()
            .to_string()
    };
    // Backwards: the line named, with the hint.
    let e = err("0,100,1,1,1,1\n0.25,100,1,1,1,1\n0.5,100,1,1,1,1\n0.25,100,1,1,1,1\n");
    assert!(
        e.contains("line 5") && e.contains("the distance goes backwards") && e.contains("split it"),
        "{e}"
    );
    // Too coarse for a 3 m wavelength.
    let e = err("0,100,1,1,1,1\n1.5,100,1,1,1,1\n3,100,1,1,1,1\n");
    assert!(
        e.contains("every 1.5 m") && e.contains("1 m or less"),
        "{e}"
    );
    // Standing still.
    let e = err("0,100,1,1,1,1\n0.25,0,1,1,1,1\n0.5,0,1,1,1,1\n");
    assert!(e.contains("line 3") && e.contains("a speed > 0"), "{e}");
    // A run against the chainage is read like one along it.
    let p = tmp.path().join("down.csv");
    let rows: String = (0..4000)
        .map(|k| format!("{},100,1,1,1,1\n", 5000.0 - 0.25 * k as f64))
        .collect();
    std::fs::write(&p, format!("{head}{rows}")).unwrap();
    let rec = read_recording(&p, &cfg(), &ReadOptions::default()).unwrap();
    // 100 km/h over 0.25 m: 111.1 rows a second, the grid at 112 Hz.
    assert_eq!(rec.sample_rate_hz, 112.0);
    assert!(
        (rec.duration_s() - 999.75 / (100.0 / 3.6)).abs() < 0.01,
        "{}",
        rec.duration_s()
    );
    // A km column and a metre column: across the km boundary.
    let p = tmp.path().join("km.csv");
    let rows: String = (0..4000)
        .map(|k| {
            let x = 130_500.0 + 0.25 * k as f64;
            let km = (x / 1000.0).floor();
            format!("{km},{},100,1,1,1,1\n", x - km * 1000.0)
        })
        .collect();
    std::fs::write(&p, format!("km,d,v,a1,a2,f1,f2\n{rows}")).unwrap();
    let mut c = cfg();
    c.channels.distance_km_column = Some("km".into());
    let rec = read_recording(&p, &c, &ReadOptions::default()).unwrap();
    assert_eq!(rec.sample_rate_hz, 112.0);
    assert!(
        (rec.duration_s() - 999.75 / (100.0 / 3.6)).abs() < 0.01,
        "{}",
        rec.duration_s()
    );
}

#[test]
fn the_command_line_reads_whitespace_text_with_rate() {
    let out = Command::new(env!("CARGO_BIN_EXE_bogieval"))
        .arg("sequences")
        .arg(dir().join("logger_xyz.txt"))
        .arg("--config")
        .arg(dir().join("logger_xyz.toml"))
        .args(["--rate", "500", "--format", "json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = j["sequences"].as_array().map(|a| a.len());
    assert_eq!(n, Some(2), "{j}");
}

#[test]
fn inspect_describes_each_shape_with_no_options() {
    let cfg = Config::default();
    for (name, names, unit) in [
        ("logger_xyz.txt", vec!["x", "y", "z", "w", "v_kmh"], None),
        (
            "phone_headerless.txt",
            vec!["1", "2", "3", "4", "5", "6"],
            None,
        ),
    ] {
        let ins = inspect_path(&dir().join(name), &cfg).unwrap_or_else(|e| panic!("{name}: {e}"));
        let got: Vec<&str> = ins.signals.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(got, names, "{name}");
        assert_eq!(ins.format, "CSV (whitespace-separated)", "{name}");
        assert!(
            ins.warnings.iter().any(|w| w.contains(
                "no time column: give `--rate`, a `time_step_column` or a `distance_column`"
            )),
            "{name}: {:?}",
            ins.warnings
        );
        for s in &ins.signals {
            assert_eq!(s.unit.as_deref(), unit, "{name} {}", s.name);
            assert_eq!(s.rate_hz, None, "{name} {}", s.name);
            assert_eq!(s.samples, 30_000, "{name} {}", s.name);
        }
        // The ranges: an acceleration's spans zero, the speed is 117 km/h where given.
        let a = &ins.signals[0];
        assert!(
            a.min.unwrap() < 0.0 && a.max.unwrap() > 0.0,
            "{name}: {a:?}"
        );
        let v = &ins.signals[4];
        assert_eq!((v.min, v.max), (Some(117.0), Some(117.0)), "{name}");
        assert_eq!(v.non_finite, 30_000 - 60, "{name}: NaN where no fix");
        // The text form says so too.
        let text = ins.to_text();
        assert!(text.contains("no time column"), "{text}");
    }
    // With the map and a rate, the same file is timed.
    let mut cfg = map_of("logger_xyz.txt");
    cfg.channels.rate_hz = Some(500.0);
    let ins = inspect_path(&dir().join("logger_xyz.txt"), &cfg).unwrap();
    assert_eq!(ins.signals[0].rate_hz, Some(500.0));
    assert!(
        (ins.duration_s.unwrap() - 59.998).abs() < 1e-9,
        "{:?}",
        ins.duration_s
    );
}

#[test]
fn inspect_describes_a_recording_cars_export() {
    let ins = inspect_path(&dir().join("car_export.csv"), &Config::default()).unwrap();
    assert_eq!(ins.format, "CSV (`,`-separated)");
    let got: Vec<(&str, Option<&str>)> = ins
        .signals
        .iter()
        .map(|s| (s.name.as_str(), s.unit.as_deref()))
        .collect();
    assert_eq!(
        got,
        [
            ("Sijainti [km+m]", Some("m")),
            ("Nopeus [km/h]", Some("km/h")),
            ("C1 oikea [m/s^2]", Some("m/s^2")),
            ("C1 vasen [m/s^2]", Some("m/s^2")),
            ("C2 teli [m/s^2]", Some("m/s^2")),
            ("C3 kori [m/s^2]", Some("m/s^2")),
            ("C4 oikea [m/s^2]", Some("m/s^2")),
            ("C4 vasen [m/s^2]", Some("m/s^2")),
            ("C5 teli [m/s^2]", Some("m/s^2")),
        ]
    );
    let rows = 7799;
    // The location in km+m read as metres, one row every 0.25 m.
    let loc = &ins.signals[0];
    assert_eq!(loc.samples, rows);
    assert_eq!(loc.min, Some(130_663.25));
    assert_eq!(loc.max, Some(130_663.25 + 0.25 * (rows - 1) as f64));
    // The car body's channel was off over 50 m.
    assert_eq!(ins.signals[5].non_finite, 200);
    // The preamble and the coordinates are metadata.
    let prop = |k: &str| {
        ins.properties
            .iter()
            .find(|p| p.key.contains(k))
            .map(|p| p.value.clone())
    };
    assert_eq!(
        prop("Running Date").as_deref(),
        Some("24/10/2022 1:35:38 PM")
    );
    assert!(
        prop("`Leveysaste`").unwrap().contains("61.497810° N"),
        "{:?}",
        ins.properties
    );
    assert!(
        prop("`Pituusaste`").unwrap().contains("° E"),
        "{:?}",
        ins.properties
    );
    assert!(ins.warnings.iter().any(|w| w.contains("no time column")));
}

#[test]
fn inspect_never_fails_on_readable_text() {
    let tmp = tempfile::tempdir().unwrap();
    for (text, says) in [
        // A ragged row in a headerless file: described up to it, the line named.
        (
            "1 2 3\n4 5 6\n7 8\n9 1 2\n",
            "line 3: 2 cells, expected 3 cells as in the first row (line 1",
        ),
        // Metadata lines and no header shaped like the data.
        (
            "Test: run 7\nOperator;someone;else;here\n1;2\n3;4\n",
            "no time column",
        ),
        // A word among the numbers.
        ("a,b\n1,2\n3,x\n5,6\n", "`x` is not a number"),
    ] {
        let p = tmp.path().join("t.txt");
        std::fs::write(&p, text).unwrap();
        let ins = inspect_path(&p, &Config::default()).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert!(
            ins.warnings.iter().any(|w| w.contains(says)),
            "{text:?}: {:?}",
            ins.warnings
        );
        assert!(
            ins.signals.iter().all(|s| s.samples >= 1),
            "{text:?}: {:?}",
            ins.signals
        );
    }
}
