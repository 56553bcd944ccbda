//! `validate --simulated FILE`: another model's output over the measured run, compared signal
//! against signal by the deterministic route.
//!
//! The files are tests/data/simulated/ (written by its generate.py): a 70 s fixture at
//! 117 km/h and the same 6-DOF model implemented a second time, in Python and in the frequency
//! domain, over the fixture's own track, exported as a SIMPACK-like CSV (g, `$Y_...`), a MAT v5
//! struct and an MDF4 file, each with axle 1's chainage, starting 8 m before the recording.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn data(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/simulated")
        .join(file)
}

/// `validate` on the recording with `args`, its exit code and its report.json.
fn validate(dir: &Path, args: &[&str]) -> (i32, serde_json::Value, String) {
    let out = dir.join("out");
    let o = Command::new(BIN)
        .arg("validate")
        .arg(data("recording.mcap"))
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let code = o.status.code().unwrap_or(-1);
    let json = std::fs::read_to_string(out.join("report.json"))
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(serde_json::Value::Null);
    (code, json, text)
}

/// `validate` with `--config cfg --simulated sim`.
fn with_simulated(dir: &Path, cfg: &Path, sim: &Path) -> (i32, serde_json::Value, String) {
    validate(
        dir,
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--simulated",
            sim.to_str().unwrap(),
        ],
    )
}

/// Every compared sequence's (correlation, RMS deviation %) per channel.
fn metrics(report: &serde_json::Value) -> Vec<(String, f64, f64)> {
    let mut v = Vec::new();
    for s in report["deterministic"]["sequences"].as_array().unwrap() {
        for c in ["axle1", "axle2", "frame1", "frame2"] {
            let m = &s["channels"][c];
            v.push((
                c.to_string(),
                m["correlation"].as_f64().unwrap(),
                m["rms_deviation_pct"].as_f64().unwrap(),
            ));
        }
    }
    v
}

#[test]
fn another_implementation_of_the_model_passes_in_every_export_shape() {
    for (file, map) in [
        ("sim_simpack.csv", "sim_simpack.toml"),
        ("sim_matlab.mat", "sim_matlab.toml"),
        ("sim_gensys.mf4", "sim_gensys.toml"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let cfg = data(map);
        let sim = data(file);
        let (code, report, text) = with_simulated(dir.path(), &cfg, &sim);
        assert_eq!(code, 0, "{file}: {text}");
        let d = &report["deterministic"];
        assert_eq!(d["verdict"]["outcome"], "pass", "{file}: {text}");
        assert!(
            d["external"]["file"].as_str().unwrap().ends_with(file),
            "{file}: {}",
            d["external"]
        );
        let m = metrics(&report);
        assert_eq!(m.len(), 12, "{file}: three sequences, four channels");
        for (c, corr, dev) in m {
            assert!(corr >= 0.98, "{file} {c}: correlation {corr}");
            assert!(dev.abs() <= 3.0, "{file} {c}: RMS deviation {dev} %");
        }
        assert!(text.contains("external: "), "{file}: {text}");
        // The frame / axle-box transmissibility against the other model's own outputs.
        let t = d["transmissibility"].as_array().unwrap();
        assert_eq!(t.len(), 2, "{file}: one group, two pairs");
        for p in t {
            assert!(p["bins_used"].as_u64().unwrap() > 10, "{file}: {p}");
            let dev = p["magnitude_deviation_pct"].as_f64().unwrap();
            assert!(dev < 2.0, "{file}: transmissibility {dev} %");
        }
    }
}

/// The CSV with every acceleration scaled by `k`, rows after `keep_s` dropped, and the
/// chainage column dropped when `chainage` is false.
fn scaled_csv(dir: &Path, k: f64, keep_s: f64, chainage: bool) -> PathBuf {
    let text = std::fs::read_to_string(data("sim_simpack.csv")).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let mut row: Vec<String> = Vec::new();
        if i == 0 {
            row = cells.iter().map(|s| s.to_string()).collect();
        } else {
            let t: f64 = cells[0].parse().unwrap();
            if t > keep_s {
                break;
            }
            row.push(cells[0].into());
            row.push(cells[1].into());
            for c in &cells[2..] {
                row.push(format!("{:.6e}", c.parse::<f64>().unwrap() * k));
            }
        }
        if !chainage {
            row.remove(1);
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    let p = dir.join("sim.csv");
    std::fs::write(&p, out).unwrap();
    p
}

#[test]
fn the_same_run_at_seventy_percent_fails_by_about_thirty_percent() {
    let dir = tempfile::tempdir().unwrap();
    let sim = scaled_csv(dir.path(), 0.7, f64::INFINITY, true);
    let cfg = data("sim_simpack.toml");
    let (code, report, text) = with_simulated(dir.path(), &cfg, &sim);
    assert_eq!(code, 1, "{text}");
    assert_eq!(report["deterministic"]["verdict"]["outcome"], "fail");
    let mut devs: Vec<f64> = metrics(&report).iter().map(|m| m.2).collect();
    devs.sort_by(f64::total_cmp);
    let median = devs[devs.len() / 2];
    assert!(
        (median + 30.0).abs() < 1.5,
        "median RMS deviation {median} %"
    );
    // The shape is unchanged: the correlations stay.
    assert!(metrics(&report).iter().all(|m| m.1 >= 0.98));
}

#[test]
fn sequences_the_simulation_does_not_cover_are_listed_not_compared() {
    let dir = tempfile::tempdir().unwrap();
    // The simulation ends 40 s in: the recording's last sequence lies beyond it.
    let sim = scaled_csv(dir.path(), 1.0, 40.0, true);
    let cfg = data("sim_simpack.toml");
    let (code, report, text) = with_simulated(dir.path(), &cfg, &sim);
    let d = &report["deterministic"];
    let not = d["not_compared"].as_array().unwrap();
    assert!(!not.is_empty(), "{text}");
    for n in not {
        let why = n["reason"].as_str().unwrap();
        assert!(why.contains("not covered by the simulation"), "{why}");
    }
    assert!(!d["sequences"].as_array().unwrap().is_empty(), "{text}");
    assert_eq!(code, 0, "{text}");
}

#[test]
fn without_a_chainage_signal_the_files_time_is_the_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let sim = scaled_csv(dir.path(), 1.0, f64::INFINITY, false);
    // The map without `chainage`: the simulation's t = 0 is the recording's first sample,
    // but it started 8 m before the recording, so the alignment finds that shift.
    let map = std::fs::read_to_string(data("sim_simpack.toml"))
        .unwrap()
        .replace("chainage = \"Distance [m]\"\n", "");
    let cfg = dir.path().join("map.toml");
    std::fs::write(&cfg, map).unwrap();
    let (code, report, text) = with_simulated(dir.path(), &cfg, &sim);
    assert_eq!(code, 0, "{text}");
    let offset = report["deterministic"]["alignment"]["offset_m"]
        .as_f64()
        .unwrap();
    assert!((offset - 8.0).abs() < 0.3, "offset {offset} m: {text}");
    for (c, corr, dev) in metrics(&report) {
        assert!(corr >= 0.98 && dev.abs() <= 3.0, "{c}: {corr} {dev}");
    }
}

#[test]
fn a_wrong_map_names_what_the_file_holds() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::fs::read_to_string(data("sim_simpack.toml"))
        .unwrap()
        .replace("$Y_WS2_acc_z [g]", "$Y_WS2_acc [g]");
    let cfg = dir.path().join("map.toml");
    std::fs::write(&cfg, map).unwrap();
    let sim = data("sim_simpack.csv");
    let (code, _, text) = with_simulated(dir.path(), &cfg, &sim);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("$Y_WS2_acc [g]") && text.contains("$Y_WS2_acc_z [g]"),
        "{text}"
    );
    // A chainage signal the file does not have.
    let map = std::fs::read_to_string(data("sim_simpack.toml"))
        .unwrap()
        .replace("Distance [m]", "Distance");
    std::fs::write(&cfg, map).unwrap();
    let (code, _, text) = with_simulated(dir.path(), &cfg, &sim);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("[simulated] chainage") && text.contains("Distance [m]"),
        "{text}"
    );
}
