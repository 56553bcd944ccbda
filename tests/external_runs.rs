//! `validate --simulated-runs DIR`: another model's runs as the simulated side. The runs are
//! written at run time by `tests/data/external/generate.sh` (this project's model through
//! `bogieval fixture`, in an MBS export's shape: `Time [s]`, `$Y_...` columns in g) and judged
//! against two model-made recordings at 117 km/h; the two committed short runs check the
//! format and the `[simulated] speed_kmh` fallback through the library.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    out
}

fn generate(dir: &Path, runs: usize, duration_s: u32, speed: u32, scale: f64, seed0: u64) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/external/generate.sh");
    let out = Command::new("bash")
        .arg(&script)
        .args([
            s(dir),
            &runs.to_string(),
            &duration_s.to_string(),
            &speed.to_string(),
            &scale.to_string(),
            &seed0.to_string(),
        ])
        .env("BOGIEVAL", BIN)
        .output()
        .expect("bash runs");
    assert!(
        out.status.success(),
        "generate.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Two 300 s recordings at 117 km/h on QN2 track (model-made, seeds 1 and 2).
fn recordings() -> &'static (tempfile::TempDir, Vec<PathBuf>) {
    static R: OnceLock<(tempfile::TempDir, Vec<PathBuf>)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let recs: Vec<PathBuf> = (1..=2)
            .map(|seed| {
                let p = dir.path().join(format!("rec{seed}.mcap"));
                let o = run(&[
                    "fixture",
                    "--out",
                    s(&p),
                    "--profile",
                    "0-300:117",
                    "--seed",
                    &seed.to_string(),
                ]);
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                p
            })
            .collect();
        (dir, recs)
    })
}

/// Ten runs of 200 s at 117 km/h on QN2 track (seeds 101-110, other than the recordings').
fn ten_runs() -> &'static tempfile::TempDir {
    static R: OnceLock<tempfile::TempDir> = OnceLock::new();
    R.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        generate(dir.path(), 10, 200, 117, 1.0, 100);
        dir
    })
}

/// `validate` of the two recordings against the runs in `runs` (with their runs.toml, or
/// `config`); exit code, stdout, stderr, report folder.
fn validate(runs: &Path, config: Option<&Path>, extra: &[&str]) -> (i32, String, String, PathBuf) {
    let (_, recs) = recordings();
    let out = tempfile::tempdir().unwrap().keep().join("report");
    let cfg = config.map_or_else(|| runs.join("runs.toml"), Path::to_path_buf);
    let mut args = vec![
        "validate",
        s(&recs[0]),
        s(&recs[1]),
        "--config",
        s(&cfg),
        "--simulated-runs",
        s(runs),
        "--out",
        s(&out),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

fn report_json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

fn checks(j: &Value) -> Vec<Value> {
    j["comparison"]["verdict"]["checks"]
        .as_array()
        .unwrap()
        .clone()
}

#[test]
fn ten_runs_of_the_same_model_pass_within_ten_percent() {
    let runs = ten_runs().path();
    let (code, stdout, stderr, out) = validate(runs, None, &[]);
    assert!(code == 0 || code == 3, "exit {code}: {stdout}\n{stderr}");
    let j = report_json(&out);
    let cs = checks(&j);
    assert_eq!(cs.len(), 4, "{stdout}");
    for c in &cs {
        assert_ne!(c["outcome"], "fail", "{c}");
        let d = c["deviation_pct"].as_f64().unwrap();
        assert!(d.abs() <= 10.0, "{}: {d} %", c["channel"]);
        // The checks name the model, not a quality level.
        assert_eq!(c["quality"], "external");
    }
    let name = format!("external: {}", runs.display());
    assert_eq!(j["comparison"]["external"]["name"], name.as_str());
    let groups = j["comparison"]["external"]["groups"].as_array().unwrap();
    assert_eq!(groups[0]["runs"].as_array().unwrap().len(), 10);
    // Each 200 s run gives the sequences a recording of 200 s would.
    for r in groups[0]["runs"].as_array().unwrap() {
        assert!(r["sequences"].as_u64().unwrap() >= 8, "{r}");
    }
    assert!(j["comparison"]["groups"][0]["best_fit"].is_null());
    // Every report names the model where it names the level.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&format!("against {name}")), "{md}");
    assert!(md.contains(&format!("{name} simulated")));
    assert!(md.contains("## The external model's runs"));
    assert!(!md.contains("Best-fitting level"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains(&format!("against {name}")));
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert!(junit.contains(&format!("bogieval validation against {name}")));
    assert!(
        stdout.contains(&format!("verdict against {name}")),
        "{stdout}"
    );
}

#[test]
fn runs_scaled_by_0_7_fail() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path(), 10, 200, 117, 0.7, 100);
    let (code, stdout, stderr, out) = validate(dir.path(), None, &[]);
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    let cs = checks(&report_json(&out));
    let mut d: Vec<f64> = cs
        .iter()
        .map(|c| c["deviation_pct"].as_f64().unwrap())
        .collect();
    d.sort_by(f64::total_cmp);
    let median = 0.5 * (d[1] + d[2]);
    assert!(
        (-40.0..=-20.0).contains(&median),
        "median deviation {median} %"
    );
    assert!(cs.iter().any(|c| c["outcome"] == "fail"));
    assert!(stdout.contains("FAIL"));
}

#[test]
fn runs_at_the_wrong_speed_leave_the_group_unjudged_with_the_speed_to_simulate() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path(), 3, 60, 90, 1.0, 300);
    let (code, stdout, stderr, out) = validate(dir.path(), None, &[]);
    // Nothing judged: inconclusive.
    assert_eq!(code, 3, "{stdout}\n{stderr}");
    let j = report_json(&out);
    assert!(checks(&j).is_empty());
    let unjudged = j["comparison"]["verdict"]["unjudged"].as_array().unwrap();
    assert_eq!(unjudged.len(), 1);
    let reason = unjudged[0]["reason"].as_str().unwrap();
    for want in [
        "no run of external:",
        "the runs are at 90.0 km/h",
        "at 117 km/h",
    ] {
        assert!(reason.contains(want), "{want}: {reason}");
    }
    assert!(
        stdout.contains("not judged: no run of external"),
        "{stdout}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("the runs are at 90.0 km/h"));
}

#[test]
fn a_wrong_map_is_refused_naming_the_file_and_its_signals() {
    let runs = ten_runs().path();
    let text = std::fs::read_to_string(runs.join("runs.toml"))
        .unwrap()
        .replace("$Y_FR2_ACC_Z [g]", "$Y_FRAME2_ACC_Z");
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("wrong.toml");
    std::fs::write(&cfg, text).unwrap();
    let (code, stdout, stderr, _) = validate(runs, Some(&cfg), &[]);
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    for want in [
        "simulation run",
        "run_01.csv",
        "$Y_FRAME2_ACC_Z",
        "$Y_FR2_ACC_Z [g]",
        "$Y_AB1_ACC_Z [g]",
        "[simulated.channels]",
    ] {
        assert!(stderr.contains(want), "{want}: {stderr}");
    }
}

#[test]
fn compare_builtin_shows_both_models_and_the_external_decides() {
    let runs = ten_runs().path();
    let (code, stdout, _, out) = validate(runs, None, &["--compare-builtin"]);
    assert!(code == 0 || code == 3, "{stdout}");
    let j = report_json(&out);
    let builtin = &j["builtin_reference"];
    assert_eq!(builtin["verdict"]["checks"].as_array().unwrap().len(), 4);
    assert_eq!(builtin["verdict"]["checks"][0]["quality"], "QN2");
    assert!(builtin.get("external").is_none());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("## External and built-in model side by side"),
        "{md}"
    );
    assert!(md.contains("(this decides the exit code)"));
    assert!(md.contains("QN2 simulated (m/s²)"));
    assert!(
        stdout.contains("built-in model against QN2 (reference"),
        "{stdout}"
    );
}

/// The committed runs (no speed column, so `[simulated] speed_kmh`) read and measure through
/// the library, in m/s^2 from g.
#[test]
fn committed_runs_read_with_the_map_and_the_configured_speed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/external/committed");
    let cfg = bogieval::Config::load(&dir.join("runs.toml")).unwrap();
    let runs = bogieval::external::read_runs(&dir, &cfg).unwrap();
    assert_eq!(runs.len(), 2);
    for r in &runs {
        assert_eq!(r.speed, bogieval::external::SpeedSource::Config(117.0));
        assert_eq!(r.format, "csv");
        assert!(!r.measurement.sequences.is_empty(), "{}", r.path);
        for q in &r.measurement.sequences {
            assert!((q.speed_kmh - 117.0).abs() < 1e-9);
            // About 0.6 m/s^2 on the axle-boxes at 117 km/h on QN2 track (0.06 if the g had
            // not been converted).
            for (c, v) in q.rms.iter() {
                assert!((0.3..2.0).contains(v), "{}: {c} {v}", r.path);
            }
        }
    }
    // Without the speed the runs cannot be placed: the error says what to set.
    let mut no_speed = cfg.clone();
    no_speed.simulated.as_mut().unwrap().speed_kmh = None;
    let e = bogieval::external::read_runs(&dir, &no_speed)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("run_01.csv") && e.contains("[simulated] speed_kmh"),
        "{e}"
    );
    // A folder without runs.
    let empty = tempfile::tempdir().unwrap();
    let e = bogieval::external::read_runs(empty.path(), &cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--simulated-runs"), "{e}");
}
