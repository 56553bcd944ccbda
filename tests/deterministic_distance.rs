//! A recording sampled by distance carries its own chainage: the deterministic route starts
//! where its first row is and runs the way its rows go, with no --chainage-start.
//!
//! `tests/data/wild/car_export.csv` (tests/data/wild/generate.py) is the fixture of seed 23,
//! `0-60:117`, sampled every 0.25 m from chainage 130+0663.25; the geometry is that fixture's
//! own track (`--track-out`) moved to the same chainage.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn wild(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/wild")
        .join(file)
}

/// The fixture's track at the car export's chainage (+130,663.25 m).
fn line_geometry(dir: &Path) -> PathBuf {
    let track = dir.join("track.csv");
    let st = Command::new(BIN)
        .args(["fixture", "--seed", "23", "--profile", "0-60:117", "--out"])
        .arg(dir.join("f.mcap"))
        .arg("--track-out")
        .arg(&track)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let mut out = String::new();
    for line in std::fs::read_to_string(&track).unwrap().lines() {
        match line.split_once(',') {
            Some((x, level)) if !line.starts_with('#') && x != "chainage_m" => {
                let x: f64 = x.parse().unwrap();
                out.push_str(&format!("{:.3},{level}\n", x + 130_663.25));
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    let line = dir.join("line.csv");
    std::fs::write(&line, out).unwrap();
    line
}

fn validate(dir: &Path, geometry: &Path, extra: &[&str]) -> (i32, serde_json::Value, String) {
    let out = dir.join(format!("out{}", extra.len()));
    let o = Command::new(BIN)
        .arg("validate")
        .arg(wild("car_export.csv"))
        .arg("--config")
        .arg(wild("car_export.toml"))
        .arg("--track-geometry")
        .arg(geometry)
        .args(extra)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    let json = std::fs::read_to_string(out.join("report.json"))
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(serde_json::Value::Null);
    (o.status.code().unwrap_or(-1), json, text)
}

#[test]
fn the_distance_column_places_the_recording_on_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let line = line_geometry(dir.path());
    let (code, report, text) = validate(dir.path(), &line, &[]);
    assert_eq!(code, 0, "{text}");
    let d = &report["deterministic"];
    assert_eq!(d["verdict"]["outcome"], "pass", "{text}");
    let a = &d["alignment"];
    assert_eq!(a["chainage_start_m"].as_f64().unwrap(), 130_663.25);
    assert!(a["offset_m"].as_f64().unwrap().abs() < 0.5, "{a}");
    assert!(a["peak_correlation"].as_f64().unwrap() > 0.99, "{a}");
    assert!(!d["sequences"].as_array().unwrap().is_empty());
    let notes = d["notes"].to_string();
    assert!(
        notes.contains("sampled by distance") && notes.contains("130663.25"),
        "{notes}"
    );

    // An explicit start overrides it: at 0 m nothing lies on the geometry, refused.
    let (code, report, text) = validate(dir.path(), &line, &["--chainage-start", "0"]);
    assert_ne!(code, 0, "{text}");
    let d = &report["deterministic"];
    assert_eq!(d["verdict"]["outcome"], "refused", "{text}");
}
