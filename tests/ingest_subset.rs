//! A recording with a subset of the four channels (issue 23): `tests/data/wild/two_channel.csv`
//! carries only axle1 and frame1 of the fixture of `tests/data/wild/source.truth.json` (made by
//! `tests/data/wild/generate.py`). Its map says the other two are not recorded; they are not
//! judged, and every report names them.

use bogieval::Config;
use bogieval::channel::{Channel, ChannelSet};
use bogieval::fixture::Truth;
use bogieval::ingest::inspect::inspect_path;
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::measure;
use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/wild")
}

fn file() -> PathBuf {
    dir().join("two_channel.csv")
}

fn map() -> Config {
    Config::load_or_default(Some(&dir().join("two_channel.toml"))).unwrap()
}

fn truth() -> Truth {
    let p = dir().join("source.truth.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

const CARRIED: [Channel; 2] = [Channel::Axle1, Channel::Frame1];
const LEFT_OUT: [Channel; 2] = [Channel::Axle2, Channel::Frame2];

/// The recording read under `cfg` gives the truth's mean RMS on axle1 and frame1 within 1e-4,
/// and nothing for the other two.
fn gives_the_truth(cfg: &Config) {
    let rec = read_recording(&file(), cfg, &ReadOptions::default()).unwrap();
    assert_eq!(rec.recorded, ChannelSet::of(CARRIED));
    assert_eq!(rec.not_recorded(), LEFT_OUT);
    // The channels left out hold zeros and no flag.
    for c in LEFT_OUT {
        assert!(rec.accel.get(c).iter().all(|&v| v == 0.0));
        assert_eq!(rec.accel.get(c).len(), rec.len());
    }
    assert!(
        rec.flags
            .iter()
            .all(|f| f.channel.is_none_or(|c| rec.recorded.contains(c)))
    );
    let m = measure(&rec, cfg).unwrap();
    assert_eq!(m.not_recorded, LEFT_OUT);
    let t = truth();
    let want = &t.stretches[0];
    assert_eq!(m.sequences.len(), want.windows.len());
    for c in CARRIED {
        let mean = m.sequences.iter().map(|s| s.rms.get(c)).sum::<f64>() / m.sequences.len() as f64;
        let w = *want.mean_rms_mps2.as_ref().unwrap().get(c);
        let dev = (mean - w).abs() / w;
        println!("{c}: mean RMS {mean:.6} m/s^2, truth {w:.6}, deviation {dev:.2e}");
        assert!(dev < 1e-4, "{c}: {mean} against {w}");
    }
    for c in LEFT_OUT {
        assert!(m.sequences.iter().all(|s| s.rms.get(c).is_nan()), "{c}");
    }
}

#[test]
fn a_map_that_says_not_recorded_reads_the_two_channels() {
    gives_the_truth(&map());
}

#[test]
fn a_custom_map_that_leaves_channels_out_reads_the_two_channels() {
    let cfg = Config::from_toml_str(
        "[channels.axle1]\nsource = \"axle1\"\n[channels.frame1]\nsource = \"frame1\"\n",
        "custom.toml",
    )
    .unwrap();
    gives_the_truth(&cfg);
    let rec = read_recording(&file(), &cfg, &ReadOptions::default()).unwrap();
    for c in LEFT_OUT {
        assert!(
            rec.warnings
                .iter()
                .any(|w| w.contains(&format!("`{c}` is not recorded"))),
            "{c}: {:?}",
            rec.warnings
        );
    }
}

#[test]
fn the_default_map_still_needs_every_channel() {
    let e = read_recording(&file(), &Config::default(), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("channel `axle2`") && e.contains("not found"),
        "{e}"
    );
}

#[test]
fn a_subset_without_acceleration_is_refused() {
    let e = Config::from_toml_str(
        "[channels]\nnot_recorded = [\"axle1\", \"axle2\", \"frame1\", \"frame2\"]\n",
        "none.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("channels.not_recorded") && e.contains("at most three"),
        "{e}"
    );
    // A channel both mapped and said not recorded.
    let e = Config::from_toml_str(
        "[channels]\nnot_recorded = [\"axle2\"]\n[channels.axle2]\nsource = \"a2\"\n",
        "both.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("is `axle2` recorded or not?"), "{e}");
}

#[test]
fn the_streamed_measurement_is_the_whole_reads() {
    let cfg = map();
    let rec = read_recording(&file(), &cfg, &ReadOptions::default()).unwrap();
    let whole = measure(&rec, &cfg).unwrap();
    let (streamed, _, _) = bogieval::pipeline::measure_path(&file(), &cfg, &ReadOptions::default())
        .expect("a CSV streams");
    assert_eq!(streamed.not_recorded, whole.not_recorded);
    assert_eq!(streamed.sequences.len(), whole.sequences.len());
    for (a, b) in streamed.sequences.iter().zip(&whole.sequences) {
        for c in CARRIED {
            assert_eq!(a.rms.get(c), b.rms.get(c));
        }
        for c in LEFT_OUT {
            assert!(a.rms.get(c).is_nan() && b.rms.get(c).is_nan());
        }
    }
}

#[test]
fn inspect_describes_it_with_no_options() {
    let ins = inspect_path(&file(), &Config::default()).unwrap();
    let got: Vec<&str> = ins.signals.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(got, ["axle1", "frame1", "speed_kmh"]);
    assert_eq!(ins.signals[0].rate_hz, Some(500.0));
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn sequences_and_validate_name_the_channels_not_recorded() {
    let f = file().display().to_string();
    let cfg = dir().join("two_channel.toml").display().to_string();
    let (code, out, err) = run(&["sequences", &f, "--config", &cfg]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("not recorded: axle2, frame2"), "{out}");
    assert!(!out.contains("NaN"), "{out}");
    let (code, out, err) = run(&["sequences", &f, "--config", &cfg, "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["not_recorded"], serde_json::json!(["axle2", "frame2"]));

    let tmp = tempfile::tempdir().unwrap();
    let rep = tmp.path().join("r");
    let rep_s = rep.display().to_string();
    let (code, _, err) = run(&["validate", &f, "--config", &cfg, "--out", &rep_s]);
    assert!(code == 0 || code == 3, "exit {code}: {err}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("report.json")).unwrap()).unwrap();
    let both = serde_json::json!(["axle2", "frame2"]);
    assert_eq!(j["not_recorded"], both, "campaign");
    assert_eq!(j["inputs"][0]["not_recorded"], both, "recording");
    for g in j["comparison"]["groups"].as_array().unwrap() {
        assert_eq!(g["not_recorded"], both, "group");
        let judged: Vec<&str> = g["channels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["channel"].as_str().unwrap())
            .collect();
        assert_eq!(judged, ["axle1", "frame1"]);
    }
    let junit = std::fs::read_to_string(rep.join("junit.xml")).unwrap();
    for c in LEFT_OUT {
        assert!(
            junit.contains(&format!("not recorded: no recording carries {c}")),
            "{junit}"
        );
    }
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(md.contains("Not recorded: axle2, frame2"), "{md}");
    let html = std::fs::read_to_string(rep.join("report.html")).unwrap();
    assert!(html.contains("Not recorded: axle2, frame2"));
}

#[test]
fn a_campaign_with_different_subsets_judges_each_channel_where_it_is_recorded() {
    // The same run twice, once whole and once with only axle1 and frame1: four sequences
    // carry axle1 and frame1, two carry axle2 and frame2.
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full.csv");
    let text = std::fs::read_to_string(dir().join("logger_xyz.txt")).unwrap();
    let mut out = String::from("time_s,axle1,axle2,frame1,frame2,speed_kmh\n");
    for (i, l) in text.lines().skip(1).enumerate() {
        let c: Vec<&str> = l.split_whitespace().collect();
        let v = if c[4] == "NaN" { "" } else { c[4] };
        out.push_str(&format!(
            "{},{},{},{},{},{v}\n",
            i as f64 / 500.0,
            c[0],
            c[1],
            c[2],
            c[3]
        ));
    }
    std::fs::write(&full, out).unwrap();
    let cfg = tmp.path().join("c.toml");
    // A custom map: the full file has axle2 and frame2 by their default names.
    std::fs::write(
        &cfg,
        "[channels.axle1]\nsource = \"axle1\"\n[channels.frame1]\nsource = \"frame1\"\n\
         [comparison]\nmin_sequences = 2\nreplicates = 200\npool_tracks = 16\n",
    )
    .unwrap();
    let rep = tmp.path().join("r");
    let (code, _, err) = run(&[
        "validate",
        &full.display().to_string(),
        &file().display().to_string(),
        "--config",
        &cfg.display().to_string(),
        "--out",
        &rep.display().to_string(),
    ]);
    assert!((0..=3).contains(&code) && code != 2, "exit {code}: {err}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("report.json")).unwrap()).unwrap();
    assert!(
        j.get("not_recorded").is_none(),
        "every channel is recorded somewhere"
    );
    assert!(j["inputs"][0].get("not_recorded").is_none());
    assert_eq!(
        j["inputs"][1]["not_recorded"],
        serde_json::json!(["axle2", "frame2"])
    );
    let groups = j["comparison"]["groups"].as_array().unwrap();
    let summary: Vec<(String, usize, Vec<String>)> = groups
        .iter()
        .map(|g| {
            (
                g["label"].as_str().unwrap().to_string(),
                g["n_sequences"].as_u64().unwrap() as usize,
                g["channels"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c["channel"].as_str().unwrap().to_string())
                    .collect(),
            )
        })
        .collect();
    assert_eq!(
        summary,
        [
            (
                "117 km/h (axle1, frame1)".to_string(),
                4,
                vec!["axle1".into(), "frame1".into()]
            ),
            (
                "117 km/h (axle2, frame2)".to_string(),
                2,
                vec!["axle2".into(), "frame2".into()]
            ),
        ]
    );
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(md.contains("does not carry axle2, frame2"), "{md}");
}

#[test]
fn sensitivity_calibrate_and_estimate_track_use_the_recorded_channels() {
    // Two copies of the recording: four sequences at 117 km/h, enough for a group.
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a.csv"), tmp.path().join("b.csv"));
    std::fs::copy(file(), &a).unwrap();
    std::fs::copy(file(), &b).unwrap();
    let cfg = tmp.path().join("c.toml");
    std::fs::write(
        &cfg,
        "[channels]\nnot_recorded = [\"axle2\", \"frame2\"]\n\
         [comparison]\nreplicates = 200\npool_tracks = 16\n",
    )
    .unwrap();
    let (a, b, cfg) = (
        a.display().to_string(),
        b.display().to_string(),
        cfg.display().to_string(),
    );
    let (code, out, err) = run(&["sensitivity", &a, &b, "--config", &cfg]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("117 km/h"), "{out}");
    let fitted = tmp.path().join("fit.toml").display().to_string();
    let (code, out, err) = run(&[
        "calibrate",
        &a,
        &b,
        "--config",
        &cfg,
        "--params",
        "vehicle.suspension_damping_n_s_per_m",
        "--out",
        &fitted,
    ]);
    assert_eq!(code, 0, "{err}");
    // Two channels of one group: two residuals, one degree of freedom.
    assert!(out.contains("2 residuals, 1 degrees of freedom"), "{out}");
    let rows: Vec<&str> = out.lines().filter(|l| l.contains("117 km/h  ")).collect();
    assert!(rows.iter().any(|l| l.contains("axle1")), "{out}");
    assert!(
        rows.iter()
            .all(|l| !l.contains("axle2") && !l.contains("frame2")),
        "{out}"
    );
    assert!(out.contains("axle2, frame2 not recorded"), "{out}");
    // The track estimate runs on the one axle-box (tests/estimate_one_axle.rs measures it).
    let t = tmp.path().join("t.csv");
    let (code, _, err) = run(&[
        "estimate-track",
        &a,
        "--config",
        &cfg,
        "--out",
        &t.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&t).unwrap();
    assert!(
        text.lines().filter(|l| !l.starts_with('#')).count() > 100,
        "{text}"
    );
}
