//! Track geometry in recording-car shapes (`tests/data/geometry/`, made by its `generate.py`
//! from one fixture's `--track-out` track): read through a `[geometry]` map, each gives the
//! same deterministic verdict and correlations as the same track written as
//! `chainage_m,level_mm`; so does the track on a reversed chainage axis (c' = 10000 - c) with
//! `--chainage-start 10000 --chainage-direction decreasing`.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/geometry")
        .join(name)
}

/// The fixture `generate.py` made its track from, made again (same seed, same bytes).
fn fixture() -> &'static (tempfile::TempDir, PathBuf) {
    static F: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("g.mcap");
        let track = dir.path().join("track.csv");
        let out = Command::new(BIN)
            .args(["fixture", "--out", rec.to_str().unwrap(), "--seed", "11"])
            .args([
                "--profile",
                "0-45:117",
                "--track-out",
                track.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            std::fs::read(&track).unwrap(),
            std::fs::read(data("track.csv")).unwrap(),
            "tests/data/geometry/track.csv is stale: rerun tests/data/geometry/generate.py"
        );
        (dir, rec)
    })
}

/// `validate --track-geometry` with an optional map: exit code and report.json.
fn validate(geometry: &str, map: Option<&str>, extra: &[&str]) -> (i32, String, Value) {
    let (_, rec) = fixture();
    let out_dir = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(BIN);
    if let Some(m) = map {
        cmd.args(["--config", data(m).to_str().unwrap()]);
    }
    let out = cmd
        .args(["validate", rec.to_str().unwrap(), "--track-geometry"])
        .arg(data(geometry))
        .args(["--realizations", "5", "--out"])
        .arg(out_dir.path())
        .args(extra)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{geometry}: {stderr}");
    let json = std::fs::read(out_dir.path().join("report.json"))
        .unwrap_or_else(|e| panic!("{geometry}: no report ({e}): {stdout}\n{stderr}"));
    (
        out.status.code().unwrap(),
        stdout,
        serde_json::from_slice(&json).unwrap(),
    )
}

/// Per sequence and channel: correlation and RMS deviation.
fn metrics(j: &Value) -> Vec<(f64, f64)> {
    let seqs = j["deterministic"]["sequences"]
        .as_array()
        .expect("sequences");
    let mut v = Vec::new();
    for s in seqs {
        for c in ["axle1", "axle2", "frame1", "frame2"] {
            let m = &s["channels"][c];
            v.push((
                m["correlation"].as_f64().unwrap(),
                m["rms_deviation_pct"].as_f64().unwrap(),
            ));
        }
    }
    v
}

fn same(label: &str, a: &(i32, String, Value), b: &(i32, String, Value)) {
    assert_eq!(a.0, b.0, "{label}: exit code\n{}\n{}", a.1, b.1);
    let (da, db) = (&a.2["deterministic"], &b.2["deterministic"]);
    assert_eq!(da["verdict"], db["verdict"], "{label}: verdict");
    let (ma, mb) = (metrics(&a.2), metrics(&b.2));
    assert!(!ma.is_empty() && ma.len() == mb.len(), "{label}");
    for ((ca, pa), (cb, pb)) in ma.iter().zip(&mb) {
        assert!((ca - cb).abs() < 1e-6, "{label}: correlation {ca} vs {cb}");
        assert!(
            (pa - pb).abs() < 1e-4,
            "{label}: RMS deviation {pa} vs {pb} %"
        );
    }
    let (oa, ob) = (
        da["alignment"]["offset_m"].as_f64().unwrap(),
        db["alignment"]["offset_m"].as_f64().unwrap(),
    );
    assert!((oa - ob).abs() < 1e-9, "{label}: offset {oa} vs {ob}");
}

#[test]
fn recording_car_shapes_give_the_plain_files_verdict() {
    let plain = validate("track.csv", None, &[]);
    assert_eq!(plain.0, 0, "the model made the recording: {}", plain.1);
    assert_eq!(
        plain.2["deterministic"]["geometry"]["chainage_direction"],
        "increasing"
    );
    for (file, map, words) in [
        (
            "car_gbk_desc.csv",
            "car_gbk_desc.toml",
            "`Meters` + 1000 x km `里程`",
        ),
        (
            "de_windows1252.csv",
            "de_windows1252.toml",
            "mean of `Höhe links [mm]`",
        ),
        ("utf16_m.csv", "utf16_m.toml", "`Level (m)` in m, utf-16"),
    ] {
        let r = validate(file, Some(map), &[]);
        same(file, &plain, &r);
        let cols = r.2["deterministic"]["geometry"]["columns"]
            .as_str()
            .unwrap();
        assert!(cols.contains(words), "{file}: {cols}");
        assert!(
            r.1.contains(words),
            "{file}: the terminal names the columns: {}",
            r.1
        );
    }
    let desc = validate("car_gbk_desc.csv", Some("car_gbk_desc.toml"), &[]);
    let cols = desc.2["deterministic"]["geometry"]["columns"]
        .as_str()
        .unwrap();
    assert!(
        cols.contains("gbk") && cols.contains("descending"),
        "{cols}"
    );
}

#[test]
fn a_falling_chainage_with_decreasing_direction_gives_the_same_verdict() {
    let plain = validate("track.csv", None, &[]);
    let rev = validate(
        "car_gbk_reversed.csv",
        Some("car_gbk_reversed.toml"),
        &[
            "--chainage-start",
            "10000",
            "--chainage-direction",
            "decreasing",
        ],
    );
    let (dp, dr) = (&plain.2["deterministic"], &rev.2["deterministic"]);
    assert_eq!(plain.0, rev.0, "{}\n{}", plain.1, rev.1);
    assert_eq!(dp["verdict"], dr["verdict"]);
    let (ma, mb) = (metrics(&plain.2), metrics(&rev.2));
    assert_eq!(ma.len(), mb.len());
    for ((ca, pa), (cb, pb)) in ma.iter().zip(&mb) {
        assert!((ca - cb).abs() < 1e-6, "correlation {ca} vs {cb}");
        assert!((pa - pb).abs() < 1e-4, "RMS deviation {pa} vs {pb} %");
    }
    assert_eq!(dr["geometry"]["chainage_direction"], "decreasing");
    // Chainages are reported in the file's terms: c' = 10000 - c, and the offset flips.
    let (sp, sr) = (&dp["sequences"][0], &dr["sequences"][0]);
    let c = sp["chainage_start_m"].as_f64().unwrap();
    let c2 = sr["chainage_start_m"].as_f64().unwrap();
    assert!((c2 - (10000.0 - c)).abs() < 1e-6, "{c} -> {c2}");
    let (o, o2) = (
        dp["alignment"]["offset_m"].as_f64().unwrap(),
        dr["alignment"]["offset_m"].as_f64().unwrap(),
    );
    assert!((o + o2).abs() < 1e-9, "offset {o} vs {o2}");
    // Without the direction the reversed file does not line up.
    let wrong = validate(
        "car_gbk_reversed.csv",
        Some("car_gbk_reversed.toml"),
        &["--chainage-start", "10000"],
    );
    assert_ne!(wrong.0, 0, "{}", wrong.1);
}

#[test]
fn map_mistakes_get_clear_errors() {
    let (_, rec) = fixture();
    let run = |geometry: &str, map: &str| {
        let out = Command::new(BIN)
            .args(["--config", data(map).to_str().unwrap()])
            .args(["validate", rec.to_str().unwrap(), "--track-geometry"])
            .arg(data(geometry))
            .args(["--out", "/nonexistent/never-written"])
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    // The GBK file read as Windows-1252 decodes (every byte is a character there) but its
    // header has none of the map's names: the error lists what it has.
    let (code, e) = run("car_gbk_desc.csv", "de_windows1252.toml");
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("no column `Meter` (geometry.chainage)") && e.contains("the file has"),
        "{e}"
    );
    // The Windows-1252 file read as GBK decodes ("ö" and the next byte form a GBK pair), but
    // not into the map's names.
    let (code, e) = run("de_windows1252.csv", "car_gbk_desc.toml");
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("no column `Meters`") && e.contains("`Km`, `Meter`"),
        "{e}"
    );
    // The GBK file read as UTF-8: the header's first byte is no UTF-8, and its line is named.
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("utf8.toml");
    std::fs::write(
        &map,
        "[geometry]\nchainage = \"Meters\"\nlevel = \"x\"\nencoding = \"utf-8\"\n",
    )
    .unwrap();
    let (code, e) = run("car_gbk_desc.csv", map.to_str().unwrap());
    assert_eq!(code, Some(2), "{e}");
    assert!(e.contains("line 1") && e.contains("not valid utf-8"), "{e}");
}
