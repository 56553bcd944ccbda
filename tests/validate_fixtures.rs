//! The committed fixtures through `bogieval validate`, the way CI uses the tool: recordings
//! whose right answer is known because the model made them (`fixtures/README.md`).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn validate(name: &str, extra: &[&str]) -> (Output, Option<Value>, tempfile::TempDir) {
    validate_path(&format!("fixtures/{name}"), extra)
}

/// `validate` on a path relative to the repository root, with 50 realisations: the output,
/// the report's JSON if one was written, and the folder holding it.
fn validate_path(name: &str, extra: &[&str]) -> (Output, Option<Value>, tempfile::TempDir) {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("report");
    let path: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
    let mut args = vec![
        // Fixtures on model track: the model-only intervals are exact for them (the default
        // track-spread widening leaves their two-section groups inconclusive; README, "Track that
        // varies more than the model's").
        "validate",
        "--track-spread",
        "model",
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

/// The clean QN2 campaign is never failed at QN2 (10 + 9 sequences: the 117 km/h group
/// passes, the 137 km/h one cannot rule out 1.5 x the axle limit), every 95 % interval of a
/// QN2 deviation covers 0 (the model made it), and each deviation lies within the sampling
/// spread the fixture itself implies: the realisations' sd of the simulated RMS, shrunk by
/// the number of independent 2000 m track sections the group's sequences cover (two sigma).
/// Under the paper's rule it passes, as it always did.
#[test]
fn clean_qn2_is_not_failed_and_its_intervals_cover_the_truth() {
    let (out, json, _t) = validate("clean-qn2.mcap", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{stdout}");
    let json = json.unwrap();
    assert_ne!(json["comparison"]["verdict"]["outcome"], "fail");
    assert_eq!(groups(&json).len(), 2);
    for g in groups(&json) {
        let n = g["n_sequences"].as_f64().unwrap();
        let speed_mps = g["speed_kmh"].as_f64().unwrap() / 3.6;
        let sections = (n * 20.0 * speed_mps / 2000.0).max(1.0);
        // The predictive check laid the sequences end to end along the route (the fixture
        // runs each speed without a gap): their length, over one section more at most than
        // they fill.
        let cov = &g["coverage"];
        let d = cov["distance_m"].as_f64().unwrap();
        assert!((d / (n * 20.0 * speed_mps) - 1.0).abs() < 0.01, "{d}");
        let used = cov["sections"].as_f64().unwrap();
        assert!(
            used >= sections.ceil() && used <= sections.ceil() + 1.0,
            "{used}"
        );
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
            let ci = l["deviation_ci95_pct"].as_array().unwrap();
            let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
            assert!(
                lo < 0.0 && 0.0 < hi && lo < dev && dev < hi,
                "{lo} {dev} {hi}"
            );
        }
        assert_eq!(g["best_fit"]["quality"], "QN2");
    }
    let (out, _, _t) = validate("clean-qn2.mcap", &["--rule", "paper"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("(paper rule): PASS"), "{stdout}");
}

/// No committed model-made recording of a perfect model is failed by the default rule: each
/// passes or cannot decide (exit 0 or 3), and `--inconclusive` maps the latter.
#[test]
fn committed_perfect_model_recordings_pass_or_are_inconclusive() {
    let cases: [(&str, &[&str]); 6] = [
        ("fixtures/clean-qn1.mcap", &["--reference", "QN1"]),
        ("fixtures/holes-dropouts-gap.mcap", &[]),
        ("fixtures/truncated-0.6.mcap", &[]),
        ("fixtures/twin-117.mcap", &[]),
        ("fixtures/twin-117-semicolon.csv", &[]),
        ("recordings/demo", &[]),
    ];
    let mut mapped = false;
    for (path, extra) in cases {
        let (out, json, _t) = validate_path(path, extra);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{path}: {stdout}");
        if out.status.code() != Some(3) {
            continue;
        }
        assert!(stdout.contains("INCONCLUSIVE"), "{path}: {stdout}");
        assert_eq!(
            json.unwrap()["comparison"]["verdict"]["outcome"],
            "inconclusive"
        );
        if mapped {
            continue;
        }
        mapped = true;
        for (map, code) in [("pass", 0), ("fail", 1)] {
            let mut a = extra.to_vec();
            a.extend(["--inconclusive", map]);
            let (o, json, _t) = validate_path(path, &a);
            assert_eq!(o.status.code(), Some(code), "{path} --inconclusive {map}");
            // The report still says what the campaign is.
            assert_eq!(
                json.unwrap()["comparison"]["verdict"]["outcome"],
                "inconclusive"
            );
        }
    }
    assert!(
        mapped,
        "no committed recording was inconclusive: test the mapping elsewhere"
    );
}

/// The README's first command, `validate recordings/demo` with the default configuration,
/// passes (exit 0) with a margin: every check's campaign-wide 95 % interval stays at least
/// 0.5 percentage points inside the limit a pass must rule out (1.1 with the default
/// track-spread widening, 6 with the model-only intervals) (`benches/demo_oc.rs` measures
/// how often campaigns of the demo's layout do so with other seeds).
#[test]
fn the_demo_campaign_passes_with_a_margin() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("report");
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/demo");
    let out = Command::new(BIN)
        .args(["validate", demo.to_str().unwrap(), "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("(interval rule): PASS"), "{stdout}");
    let json: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["comparison"]["verdict"]["outcome"], "pass");
    let checks = json["comparison"]["verdict"]["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 4, "one group of four channels");
    for c in checks {
        let ci = c["deviation_campaign_ci95_pct"].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        let k = c["rule_out_pct"].as_f64().unwrap();
        assert!(
            lo.abs().max(hi.abs()) <= k - 0.5,
            "{}: campaign interval {lo} to {hi} against +-{k}",
            c["channel"]
        );
        assert!(
            lo < 0.0 && 0.0 < hi,
            "{}: {lo} to {hi} misses 0",
            c["channel"]
        );
    }
    assert_eq!(groups(&json).len(), 1);
    assert!(groups(&json)[0]["n_sequences"].as_u64().unwrap() >= 30);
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
    // Every deviation is within its threshold; 4 correlated sequences per speed cannot rule
    // out 1.5 x the limits, so the campaign may be inconclusive, but never failed.
    assert!(matches!(out.status.code(), Some(0 | 3)));
}

/// A file cut short gives the sequences before the cut and says where it stopped; `--strict`
/// refuses it.
#[test]
fn truncated_fixture_keeps_what_came_before_the_cut() {
    let (out, json, _t) = validate("truncated-0.6.mcap", &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{stderr}");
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
