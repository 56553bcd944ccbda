//! `bogieval plan`: the sequences a campaign needs, computed by the verdict's own machinery.

use serde_json::Value;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

/// `bogieval plan --speed 117 --tolerance PCT --format json`, parsed.
fn plan_json(tolerance: &str) -> Value {
    plan_with(&["--tolerance", tolerance])
}

/// `bogieval plan --speed 117 ARGS --format json`, parsed.
fn plan_with(args: &[&str]) -> Value {
    let out = Command::new(BIN)
        .args(["plan", "--speed", "117"])
        .args(args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn plan_at_117_kmh_is_consistent() {
    let p = plan_json("10");
    let rows = p["rows"].as_array().unwrap();
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    for r in rows {
        // A perfect model is failed with at most the rule's 5 % family-wise rate.
        assert!(f(r, "perfect_fail") <= 0.05, "{r}");
        // A model off by 1.5 x the tolerance passes at most 2.5 % of the time (+ MC noise).
        assert!(f(r, "low_pass") <= 0.04 && f(r, "high_pass") <= 0.04, "{r}");
        let sum = f(r, "perfect_pass") + f(r, "perfect_inconclusive") + f(r, "perfect_fail");
        assert!((sum - 1.0).abs() < 1e-9);
        assert!((f(r, "minutes") - r["sequences"].as_f64().unwrap() / 3.0).abs() < 1e-9);
    }
    // More sequences, narrower intervals (up to Monte Carlo noise).
    let w: Vec<f64> = rows
        .iter()
        .map(|r| r["half_width_pct"]["axle1"].as_f64().unwrap())
        .collect();
    assert!(w.windows(2).all(|p| p[1] <= p[0] * 1.03), "{w:?}");
    assert!(w[0] > 3.0 * w[w.len() - 1]);
    let to_pass = p["to_pass"].as_u64().expect("a pass is reachable");
    let to_fail = p["to_fail"].as_u64().expect("a fail is reachable");
    assert!((5..=60).contains(&to_pass), "{to_pass}");
    assert!(to_fail > to_pass, "{to_fail} vs {to_pass}");
    // The row the summary names reaches the target, and so does every longer one.
    let from = rows
        .iter()
        .position(|r| r["sequences"].as_u64() == Some(to_pass))
        .unwrap();
    assert!(rows[from..].iter().all(|r| f(r, "perfect_pass") >= 0.9));
    assert!(f(&rows[from - 1], "perfect_pass") < 0.9);

    let table = Command::new(BIN)
        .args(["plan", "--speed", "117"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("axle-box 10 %, frame 20 %"), "{text}");
    assert!(
        text.contains("a perfect model passes with 90 % probability from:"),
        "{text}"
    );
}

#[test]
fn plan_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("wide.toml");
    std::fs::write(&cfg, "[comparison]\nframe_threshold_pct = 70\n").unwrap();
    let cfg_path = cfg.to_str().unwrap();
    for (args, words) in [
        (
            vec!["plan", "--speed", "10"],
            vec!["--speed", "10", "min_speed_kmh"],
        ),
        (
            vec!["plan", "--speed", "117", "--tolerance", "0"],
            vec!["--tolerance", "0"],
        ),
        (vec!["plan"], vec!["--speed"]),
        // A model 1.5 T low reads 1 - 1.5 T / 100 of the truth: nothing from T = 66.67 %.
        (
            vec!["plan", "--speed", "117", "--tolerance", "66.7"],
            vec!["--tolerance", "66.7", "below 66.667", "rule_out_factor 1.5"],
        ),
        // The same limit on the config's thresholds, named by their keys.
        (
            vec!["plan", "--speed", "117", "--config", cfg_path],
            vec!["comparison.frame_threshold_pct", "70", "below 66.667"],
        ),
    ] {
        let out = Command::new(BIN).args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!e.contains("panicked"));
        for w in words {
            assert!(e.contains(w), "{args:?}: {e}");
        }
    }
}

/// `validate` does not judge a group of fewer than `comparison.min_sequences` (3) sequences,
/// so the plan does not promise a verdict from fewer: with a wide tolerance (40 %) that one
/// sequence would otherwise pass, the smaller campaigns are inconclusive in every replicate
/// and the plan's pass starts at 3 sequences.
#[test]
fn plan_does_not_judge_fewer_sequences_than_validate_does() {
    let p = plan_json("40");
    let rows = p["rows"].as_array().unwrap();
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    for r in rows {
        let n = r["sequences"].as_u64().unwrap();
        if n < 3 {
            assert_eq!(f(r, "perfect_inconclusive"), 1.0, "{r}");
            for k in ["low_fail", "high_fail", "low_pass", "high_pass"] {
                assert_eq!(f(r, k), 0.0, "{k}: {r}");
            }
        }
    }
    let three = rows.iter().find(|r| r["sequences"] == 3).unwrap();
    assert!(f(three, "perfect_pass") >= 0.9, "{three}");
    assert_eq!(p["to_pass"], 3);
    assert!(p["method"].as_str().unwrap().contains("min_sequences"));
}

/// `bogieval plan | head` ends quietly when the reader closes the pipe: killed by SIGPIPE
/// like other Unix tools, not a panic ("failed printing to stdout") and exit 101. The read
/// end is closed before the plan prints (it computes first), so every line meets a closed pipe.
#[cfg(unix)]
#[test]
fn plan_into_a_closed_pipe_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let mut child = Command::new(BIN)
        .args(["plan", "--speed", "117"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert!(
        out.status.signal() == Some(13) || matches!(out.status.code(), Some(0 | 141)),
        "{:?}: {e}",
        out.status
    );
}

/// The summary names one sequence in the singular and its running time in seconds: with
/// `comparison.min_sequences = 1` and a wide tolerance, one 20 s sequence passes a perfect
/// model (it read "1 sequences (0 min").
#[test]
fn plan_summary_of_one_sequence_reads_well() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("one.toml");
    std::fs::write(&cfg, "[comparison]\nmin_sequences = 1\n").unwrap();
    let out = Command::new(BIN)
        .args(["--config", cfg.to_str().unwrap()])
        .args(["plan", "--speed", "117", "--tolerance", "40"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("passes with 90 % probability from: 1 sequence (20 s, 0.7 km)"),
        "{text}"
    );
    assert!(
        !text.contains(" 1 sequences") && !text.contains("(0 min"),
        "{text}"
    );
}

/// `bogieval plan --tolerance 10 ARGS --format json`, parsed.
fn plan_args_json(args: &[&str]) -> Value {
    plan_with(&[&["--tolerance", "10"], args].concat())
}

/// With track varying between recordings the plan counts recordings: more sequences in each
/// of the same recordings do not make up for too few of them (the group mean's variance is
/// about sigma^2 / n + tau^2 / J).
#[test]
fn plan_with_a_spread_between_recordings_counts_recordings() {
    let homogeneous = plan_json("10");
    assert!(homogeneous.get("spread").is_none());
    assert!(homogeneous["rows"][0].get("recordings").is_none());
    assert!(homogeneous["rows"][0].get("blocks").is_none());

    let recordings_to_pass = |p: &Value| -> u64 {
        let n = p["to_pass"].as_u64().expect("a pass is reachable");
        let row = p["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["sequences"].as_u64() == Some(n))
            .unwrap();
        row["recordings"].as_u64().unwrap()
    };
    let one = plan_args_json(&["--spread", "0.2", "--per-recording", "1"]);
    assert_eq!(one["spread"]["tau"], 0.2);
    assert_eq!(one["spread"]["between"], "recordings");
    let j1 = recordings_to_pass(&one);
    // tau / sqrt(J) must be well below the 15 % the interval has to rule out: tens of
    // recordings, where the model's own spread alone needs 16 sequences.
    assert!((20..=100).contains(&j1), "{j1}");
    let ten = plan_args_json(&["--spread", "0.2", "--per-recording", "10"]);
    let j10 = recordings_to_pass(&ten);
    assert!(j10 * 2 >= j1, "{j10} recordings of 10 vs {j1} of 1");
    assert!(
        ten["to_pass"].as_u64().unwrap() >= 5 * one["to_pass"].as_u64().unwrap(),
        "ten times the sequences per recording barely lowers the recordings needed"
    );
    for r in one["rows"].as_array().unwrap() {
        assert_eq!(r["recordings"], r["blocks"], "{r}");
        assert!(r["perfect_fail"].as_f64().unwrap() <= 0.05, "{r}");
        assert!(r["low_pass"].as_f64().unwrap() <= 0.04, "{r}");
    }
    // A larger spread needs more recordings.
    let wide = plan_args_json(&["--spread", "0.35", "--per-recording", "1"]);
    assert!(
        wide["to_pass"].as_u64().is_none_or(|n| n > j1),
        "{}",
        wide["to_pass"]
    );
    // Between 2000 m blocks: the km count, blocks from the sequences' midpoints.
    let blocks = plan_args_json(&["--spread", "0.2", "--between", "blocks"]);
    let rows = blocks["rows"].as_array().unwrap();
    for r in rows {
        let km = r["km"].as_f64().unwrap();
        let j = r["blocks"].as_u64().unwrap() as f64;
        assert!(
            j <= (km / 2.0).ceil() + 1.0 && j >= (km / 2.0).floor(),
            "{r}"
        );
    }
    let n = blocks["to_pass"].as_u64().expect("a pass is reachable");
    assert!(
        n > homogeneous["to_pass"].as_u64().unwrap(),
        "{n} sequences"
    );
}

/// `--from report.json`: the tau a previous campaign measured, of the group nearest the
/// speed and the level asked for (the keys `validate` writes under
/// `comparison.groups[].heterogeneity`).
#[test]
fn plan_takes_the_spread_a_report_measured() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report.json");
    let group = |label: &str, speed: f64, rec: f64, sec: f64| {
        serde_json::json!({
            "label": label,
            "speed_kmh": speed,
            "heterogeneity": {"tests": [
                {"level": "recordings", "blocks": 6, "tau": rec},
                {"level": "sections", "blocks": 12, "tau": sec}
            ]}
        })
    };
    let v = serde_json::json!({"comparison": {"groups": [
        group("117 km/h", 117.0, 0.25, 0.1),
        group("160 km/h", 160.0, 0.5, 0.5),
    ]}});
    std::fs::write(&report, v.to_string()).unwrap();
    let path = report.to_str().unwrap();
    let p = plan_args_json(&["--from", path, "--per-recording", "2"]);
    assert_eq!(p["spread"]["tau"], 0.25);
    assert_eq!(p["spread"]["between"], "recordings");
    assert!(p["spread"]["source"].as_str().unwrap().contains("117 km/h"));
    let b = plan_args_json(&["--from", path, "--between", "blocks"]);
    assert_eq!(b["spread"]["tau"], 0.1);
    assert_eq!(b["spread"]["between"], "blocks");

    // Refused, with the reason: a report without the tests, a spread beyond 2, --between
    // alone.
    let bare = dir.path().join("bare.json");
    std::fs::write(&bare, r#"{"comparison": {"groups": [{"speed_kmh": 117}]}}"#).unwrap();
    for (args, words) in [
        (
            vec!["--from", bare.to_str().unwrap()],
            vec!["bare.json", "heterogeneity"],
        ),
        (
            vec!["--spread", "3"],
            vec!["--spread", "3", "between 0 and 2"],
        ),
        (vec!["--between", "blocks"], vec!["--between", "--spread"]),
        (
            vec!["--spread", "0.2", "--per-recording", "0"],
            vec!["--per-recording"],
        ),
    ] {
        let out = Command::new(BIN)
            .args(["plan", "--speed", "117"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!e.contains("panicked"), "{e}");
        for w in words {
            assert!(e.contains(w), "{args:?}: {e}");
        }
    }
}

#[test]
fn plan_says_how_many_runs_of_another_model_a_group_needs() {
    let p = plan_with(&["--runs-spread", "0.044"]);
    let runs = &p["runs"];
    let n = runs["runs"].as_u64().unwrap();
    let h = runs["measured_half_width_pct"].as_f64().unwrap();
    let w = runs["runs_half_width_pct"].as_f64().unwrap();
    // The runs' share is under a third of the measured half-width, and one run fewer is not.
    assert!(w <= h / 3.0, "{runs}");
    let t = |df: f64| {
        // Student t 0.975 quantiles for the check (df 5..20 enough here).
        [
            2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
            2.110, 2.101, 2.093, 2.086,
        ][(df as usize) - 5]
    };
    let share = |k: u64| 100.0 * ((t((k - 1) as f64) * 0.044 / (k as f64).sqrt()).exp() - 1.0);
    assert!((share(n) - w).abs() < 0.01, "{runs}");
    assert!(share(n - 1) > h / 3.0, "{runs}");
    // Not a number of runs' scatter: refused.
    let out = Command::new(BIN)
        .args(["plan", "--speed", "117", "--runs-spread", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--runs-spread"));
}
