//! End-to-end checks of `bogieval validate` on a recording made by the model itself at QN2:
//! against QN2 it must pass with small deviations, against QN1 it must fail with deviations
//! near 100 (6/10 - 1) % = -40 % (peak scaling: RMS is linear in eta_adm, 6 mm vs 10 mm in the
//! 120-160 km/h class), and every number in `report.json` must follow from the others by the
//! arithmetic DESIGN section 7 states.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

/// Profile of the test campaign: 200 s at 117 km/h, a ramp, 190 s at 137 km/h (about 9
/// sequences per speed, several 2000 m track sections each).
const PROFILE: &str = "0-200:117,200-210:117>137,210-400:137";

fn run(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    out
}

/// The QN2 recording, generated once for all tests of this file.
fn recording() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, path) = DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("qn2.mcap");
        let out = run(&[
            "fixture",
            "--out",
            path.to_str().unwrap(),
            "--profile",
            PROFILE,
            "--quality",
            "QN2",
            "--seed",
            "7",
        ]);
        assert!(
            out.status.success(),
            "fixture failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        (dir, path)
    });
    path
}

fn validate(reference: &str, out_dir: &Path) -> (i32, Value, String) {
    let out = run(&[
        // Fixtures on model track: the model-only intervals are exact for them (the default
        // track-spread widening leaves their two-section groups inconclusive; README, "Track that
        // varies more than the model's").
        "validate",
        "--track-spread",
        "model",
        recording().to_str().unwrap(),
        "--reference",
        reference,
        "--realizations",
        "50",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let json: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    (
        out.status.code().unwrap(),
        json,
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

fn level<'a>(channel: &'a Value, q: &str) -> &'a Value {
    channel["levels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["quality"] == q)
        .unwrap()
}

#[test]
fn qn2_recording_passes_against_qn2_and_fails_against_qn1() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, json, stdout) = validate("QN2", &tmp.path().join("qn2"));
    assert_eq!(code, 0, "expected a pass:\n{stdout}");
    assert!(stdout.contains("PASS"), "{stdout}");
    let groups = json["comparison"]["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2, "two speed groups expected");
    for g in groups {
        assert!(g["n_sequences"].as_u64().unwrap() >= 7, "{}", g["label"]);
        for ch in g["channels"].as_array().unwrap() {
            let qn2 = level(ch, "QN2")["deviation_pct"].as_f64().unwrap();
            // The campaign mean scatters around the ensemble mean by the sampling spread of a
            // few 2000 m sections (the realisations' sd is about 9 %, over ~3 sections).
            assert!(
                qn2.abs() < 8.0,
                "{} {}: QN2 deviation {qn2}",
                g["label"],
                ch["channel"]
            );
        }
    }

    let (code, json, stdout) = validate("QN1", &tmp.path().join("qn1"));
    assert_eq!(code, 1, "expected a failure:\n{stdout}");
    assert!(stdout.contains("FAIL"), "{stdout}");
    for g in json["comparison"]["groups"].as_array().unwrap() {
        for ch in g["channels"].as_array().unwrap() {
            let d = level(ch, "QN1")["deviation_pct"].as_f64().unwrap();
            let d2 = level(ch, "QN2")["deviation_pct"].as_f64().unwrap();
            // (1 + d1/100) / (1 + d2/100) = 6/10 exactly when the realisations are shared.
            let ratio = (1.0 + d / 100.0) / (1.0 + d2 / 100.0);
            assert!((ratio - 0.6).abs() < 1e-6, "QN1/QN2 ratio {ratio}");
            assert!(
                (d + 40.0).abs() < 6.0,
                "QN1 deviation {d}, expected near -40 %"
            );
        }
    }
    assert_eq!(json["comparison"]["verdict"]["passed"], false);
}

/// Recompute every figure of the comparison from the report's own per-sequence and
/// per-check numbers, by the formulas of DESIGN section 7.
#[test]
fn deviation_arithmetic_matches_report_json() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, json, _) = validate("QN2", &tmp.path().join("r"));
    let seqs = json["sequences"].as_array().unwrap();
    let checks = json["comparison"]["verdict"]["checks"].as_array().unwrap();
    let mut n_checks = 0;
    for g in json["comparison"]["groups"].as_array().unwrap() {
        let label = g["label"].as_str().unwrap();
        let members: Vec<&Value> = seqs.iter().filter(|s| s["group"] == label).collect();
        assert_eq!(members.len() as u64, g["n_sequences"].as_u64().unwrap());
        for ch in g["channels"].as_array().unwrap() {
            let name = ch["channel"].as_str().unwrap();
            let v: Vec<f64> = members
                .iter()
                .map(|s| s["rms_mps2"][name].as_f64().unwrap())
                .collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let min = v.iter().copied().fold(f64::INFINITY, f64::min);
            let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let m = &ch["measured"];
            assert!((m["mean_mps2"].as_f64().unwrap() - mean).abs() < 1e-12);
            assert!((m["sd_mps2"].as_f64().unwrap() - sd).abs() < 1e-12);
            assert_eq!(m["min_mps2"].as_f64().unwrap(), min);
            assert_eq!(m["max_mps2"].as_f64().unwrap(), max);
            for l in ch["levels"].as_array().unwrap() {
                let sim = l["simulated"]["mean_mps2"].as_f64().unwrap();
                let dev = 100.0 * (sim - mean) / mean;
                assert!((l["deviation_pct"].as_f64().unwrap() - dev).abs() < 1e-9);
                assert_eq!(l["inside"].as_bool().unwrap(), min <= sim && sim <= max);
            }
            let c = checks
                .iter()
                .find(|c| c["group"] == label && c["channel"] == name)
                .unwrap();
            let limit = if name.starts_with("axle") { 10.0 } else { 20.0 };
            assert_eq!(c["threshold_pct"].as_f64().unwrap(), limit);
            let dev = c["deviation_pct"].as_f64().unwrap();
            let inside = c["inside"].as_bool().unwrap();
            assert_eq!(c["passed"].as_bool().unwrap(), dev.abs() <= limit && inside);
            n_checks += 1;
        }
    }
    assert_eq!(checks.len(), n_checks);
    let all = checks.iter().all(|c| c["passed"] == true);
    assert_eq!(
        json["comparison"]["verdict"]["passed"].as_bool().unwrap(),
        all
    );

    // The JUnit file has one test case per group and channel, failures where checks failed.
    let junit = std::fs::read_to_string(tmp.path().join("r").join("junit.xml")).unwrap();
    assert_eq!(junit.matches("<testcase").count(), n_checks);
    let failed = checks.iter().filter(|c| c["passed"] == false).count();
    assert_eq!(junit.matches("<failure").count(), failed);
}

#[test]
fn unreadable_file_is_reported_and_the_others_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("broken.mcap");
    std::fs::write(&bad, b"not an mcap file at all").unwrap();
    let out_dir = tmp.path().join("rep");
    let out = run(&[
        // Fixtures on model track: the model-only intervals are exact for them (the default
        // track-spread widening leaves their two-section groups inconclusive; README, "Track that
        // varies more than the model's").
        "validate",
        "--track-spread",
        "model",
        recording().to_str().unwrap(),
        bad.to_str().unwrap(),
        "--realizations",
        "20",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("broken.mcap"), "{stderr}");
    let json: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["inputs"].as_array().unwrap().len(), 1);
    assert!(
        json["warnings"][0]
            .as_str()
            .unwrap()
            .contains("broken.mcap")
    );
}
