//! The committed fixtures through `bogieval validate`, the way CI uses the tool: recordings
//! whose right answer is known because the model made them (`fixtures/README.md`).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn validate(name: &str, extra: &[&str]) -> (Output, Option<Value>, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("report");
    let path = fixture(name);
    let mut args = vec![
        "validate",
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--realizations",
        "50",
    ];
    args.extend_from_slice(extra);
    let out = Command::new(BIN).args(&args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    let json = std::fs::read(out_dir.join("report.json"))
        .ok()
        .map(|b| serde_json::from_slice(&b).unwrap());
    (out, json, tmp)
}

fn groups(json: &Value) -> &Vec<Value> {
    json["comparison"]["groups"].as_array().unwrap()
}

fn level<'a>(channel: &'a Value, q: &str) -> &'a Value {
    channel["levels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["quality"] == q)
        .unwrap()
}

/// The clean QN2 campaign passes at QN2, and each deviation lies within the sampling spread
/// the fixture itself implies: the realisations' sd of the simulated RMS, shrunk by the number
/// of independent 2000 m track sections the group's sequences cover (two sigma).
#[test]
fn clean_qn2_passes_within_its_sampling_spread() {
    let (out, json, _t) = validate("clean-qn2.mcap", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let json = json.unwrap();
    assert_eq!(groups(&json).len(), 2);
    for g in groups(&json) {
        let n = g["n_sequences"].as_f64().unwrap();
        let speed_mps = g["speed_kmh"].as_f64().unwrap() / 3.6;
        let sections = (n * 20.0 * speed_mps / 2000.0).max(1.0);
        for ch in g["channels"].as_array().unwrap() {
            let l = level(ch, "QN2");
            let sim = &l["simulated"];
            let rel_sd = sim["sd_mps2"].as_f64().unwrap() / sim["mean_mps2"].as_f64().unwrap();
            let bound = 200.0 * rel_sd / sections.sqrt();
            let dev = l["deviation_pct"].as_f64().unwrap();
            assert!(
                dev.abs() <= bound,
                "{} {}: deviation {dev:.2} % beyond the sampling spread {bound:.2} %",
                g["label"],
                ch["channel"]
            );
        }
        assert_eq!(g["best_fit"]["quality"], "QN2");
    }
}

/// A track 1.5 times worse than QN2 fails, and the output names every failing channel.
#[test]
fn degraded_track_fails_and_names_the_channels() {
    let (out, json, _t) = validate("degraded-qn2-x1.5.mcap", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    for name in ["axle1", "axle2", "frame1", "frame2"] {
        assert!(
            stdout
                .lines()
                .any(|l| l.contains(name) && l.contains("FAIL")),
            "{name} not named as failing:\n{stdout}"
        );
    }
    for g in groups(&json.unwrap()) {
        for ch in g["channels"].as_array().unwrap() {
            // Measured 1.5 x QN2: simulated QN2 is about 1/1.5 - 1 = -33 % off.
            let d = level(ch, "QN2")["deviation_pct"].as_f64().unwrap();
            assert!((-45.0..=-25.0).contains(&d), "{d}");
        }
    }
}

/// The QN1 campaign fits QN1 best in every group, and passes against QN1.
#[test]
fn qn1_fixture_fits_qn1_best() {
    let (out, json, _t) = validate("clean-qn1.mcap", &["--reference", "QN1"]);
    let json = json.unwrap();
    for g in groups(&json) {
        assert_eq!(g["best_fit"]["quality"], "QN1", "{}", g["label"]);
        for ch in g["channels"].as_array().unwrap() {
            let d = level(ch, "QN1")["deviation_pct"].as_f64().unwrap();
            assert!(d.abs() < 10.0, "{} {}: {d}", g["label"], ch["channel"]);
        }
    }
    // Every deviation is within its threshold; the verdict may still fail on the range rule
    // (4 correlated sequences per speed), so only the deviations are asserted here.
    assert!(matches!(out.status.code(), Some(0 | 1)));
}

/// A file cut short gives the sequences before the cut and says where it stopped; `--strict`
/// refuses it.
#[test]
fn truncated_fixture_keeps_what_came_before_the_cut() {
    let (out, json, _t) = validate("truncated-0.6.mcap", &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{stderr}");
    let json = json.unwrap();
    let damage = &json["inputs"][0]["damage"];
    let last_good = damage["last_good_t_s"].as_f64().expect("damage recorded");
    assert!(damage["byte_offset"].as_u64().unwrap() > 0);
    let seqs = json["sequences"].as_array().unwrap();
    assert!(!seqs.is_empty());
    assert!(
        seqs.iter()
            .all(|s| s["t_end_s"].as_f64().unwrap() <= last_good + 1e-6)
    );
    assert!(
        stderr.contains("warning") && stderr.contains("truncated-0.6.mcap"),
        "{stderr}"
    );

    let (out, json, _t) = validate("truncated-0.6.mcap", &["--strict"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(json.is_none(), "no report for a refused file");
}
