//! The deterministic route through the binary: `fixture --track-out`, `validate
//! --track-geometry` (exit codes, report.json keys and units, the report sections, JUnit),
//! `estimate-track` and a validation on the estimated track.

use bogieval::report::json::UNIT_SUFFIXES;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_bogieval");

fn run(args: &[&str]) -> Output {
    let out = Command::new(BIN).args(args).output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The default 3-minute fixture with its track, made once.
fn fixture() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static F: OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("fx.mcap");
        let track = dir.path().join("fx.track.csv");
        let out = run(&["fixture", "--out", s(&rec), "--track-out", s(&track)]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("track: "));
        (dir, rec, track)
    })
}

fn validate(rec: &Path, track: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        // Fixtures on model track: the model-only intervals are exact for them (the default
        // track-spread widening leaves their two-section groups inconclusive; README, "Track that
        // varies more than the model's").
        "validate",
        "--track-spread",
        "model",
        s(rec),
        "--track-geometry",
        s(track),
        "--realizations",
        "5",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    (
        o.status.code().unwrap(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn json(dir: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

/// Every numeric leaf under `v` whose key has no unit suffix and is not a known unitless key.
fn unitless_numbers(v: &Value, key: &str, path: &str, bad: &mut Vec<String>) {
    // Correlations, coherences and magnitude ratios are dimensionless; the rest are counts.
    const UNITLESS: [&str; 8] = [
        "index",
        "coherence",
        "measured_magnitude",
        "model_magnitude",
        "segments",
        "bins_used",
        "sequences_used",
        "checks",
    ];
    match v {
        Value::Number(_) => {
            let ok = UNIT_SUFFIXES.iter().any(|(s, _)| key.ends_with(s))
                || UNITLESS.contains(&key)
                || key.ends_with("correlation")
                || key == "failed";
            if !ok {
                bad.push(path.to_string());
            }
        }
        Value::Array(a) => a.iter().for_each(|x| unitless_numbers(x, key, path, bad)),
        // Objects keyed by channel take the unit of the key that holds them.
        Value::Object(m) => m.iter().for_each(|(k, x)| {
            let channel = ["axle1", "axle2", "frame1", "frame2"].contains(&k.as_str());
            let inner = if channel && matches!(x, Value::Number(_) | Value::Array(_)) {
                key
            } else {
                k
            };
            unitless_numbers(x, inner, &format!("{path}/{k}"), bad)
        }),
        _ => {}
    }
}

#[test]
fn validate_on_the_fixtures_own_track_passes_with_the_documented_report() {
    let (dir, rec, track) = fixture();
    let out = dir.path().join("rep");
    let (code, stdout, stderr) = validate(rec, track, &out, &[]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(
        stdout.contains("deterministic verdict: PASS (0 of 32 checks failed)"),
        "{stdout}"
    );
    // The table's header has a line of its own, after the counts, and its rows line up
    // under it.
    let lines: Vec<&str> = stdout.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("8 sequence(s) compared, 0 not"))
        .expect("the counts line");
    assert!(!lines[at].contains("channel"), "{stdout}");
    let header = lines[at + 1];
    assert!(header.trim_start().starts_with("channel"), "{stdout}");
    let col = header.find("min corr").unwrap() + "min corr".len();
    for row in &lines[at + 2..at + 6] {
        assert!(row.trim_start().starts_with("axle") || row.trim_start().starts_with("frame"));
        assert_eq!(row.as_bytes()[col], b' ', "{row}\n{header}");
        assert!(row.as_bytes()[col - 1].is_ascii_digit(), "{row}\n{header}");
    }
    let v = json(&out);
    let d = &v["deterministic"];
    assert!(d["alignment_offset_m"].as_f64().unwrap().abs() < 0.05);
    assert_eq!(d["verdict"]["outcome"], "pass");
    let seqs = d["sequences"].as_array().unwrap();
    assert_eq!(seqs.len(), 8);
    for sq in seqs {
        for c in ["axle1", "axle2", "frame1", "frame2"] {
            let ch = &sq["channels"][c];
            assert!(ch["correlation"].as_f64().unwrap() >= 0.99);
            assert!(ch["rms_deviation_pct"].as_f64().unwrap().abs() <= 1.0);
        }
    }
    let mut bad = Vec::new();
    unitless_numbers(d, "deterministic", "/deterministic", &mut bad);
    bad.dedup();
    assert!(bad.is_empty(), "numbers without a unit suffix: {bad:?}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Deterministic comparison on the track geometry"));
    // The statistical verdict that follows has its own heading, after the deterministic
    // section, in both documents.
    let heading = "Statistical comparison against the track quality levels (context";
    let (det, stat, box_) = (
        md.find("## Deterministic comparison").unwrap(),
        md.find(&format!("## {heading}"))
            .expect("a statistical heading in report.md"),
        md.find("**Verdict: ").unwrap(),
    );
    assert!(det < stat && stat < box_, "{md}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let (det, stat, box_) = (
        html.find("<h2 id=\"deterministic\">").unwrap(),
        html.find(&format!("<h2 id=\"statistical\">{heading}"))
            .expect("in report.html"),
        html.rfind("<div class=\"verdict ").unwrap(),
    );
    assert!(det < stat && stat < box_);
    assert!(
        md.contains("**Deterministic verdict: PASS**: 0 of 32 checks failed"),
        "{md}"
    );
    assert!(
        md.contains("plots/det_alignment.svg")
            && md.contains("plots/det_transmissibility_g1_117_km_h.svg")
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("id=\"deterministic\"") && html.contains("href=\"#deterministic\""));
    for f in [
        "det_alignment.svg",
        "det_overlay_g1_117_km_h.svg",
        "det_transmissibility_g2_137_km_h.svg",
    ] {
        assert!(out.join("plots").join(f).exists(), "{f}");
    }
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert!(
        junit.contains("bogieval deterministic comparison on")
            && junit.contains("sequence 2 / frame1")
    );
}

/// A degraded track (QN2 x 1.5) under a right model: the statistical comparison against QN2
/// fails, the comparison on the track itself passes, and every output says what the exit code
/// says (report.json's top level, the HTML title, JUnit without a failure), with the
/// statistical result kept as context.
#[test]
fn with_a_geometry_every_output_follows_the_deciding_comparison() {
    let (dir, _, _) = fixture();
    let rec = dir.path().join("deg.mcap");
    let track = dir.path().join("deg.track.csv");
    let o = run(&[
        "fixture",
        "--out",
        s(&rec),
        "--track-out",
        s(&track),
        "--seed",
        "3",
        "--quality-scale",
        "1.5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("rep_deg");
    let (code, stdout, stderr) = validate(&rec, &track, &out, &[]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let v = json(&out);
    assert_eq!(v["schema_version"], 3);
    assert_eq!(v["outcome"], "pass");
    assert_eq!(v["passed"], true);
    assert_eq!(v["decided_by"], "deterministic");
    assert_eq!(v["deterministic"]["verdict"]["outcome"], "pass");
    assert_eq!(v["comparison"]["verdict"]["outcome"], "fail", "the context");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("<title>bogieval validation report: PASS on the track geometry</title>"),
        "{}",
        &html[..400]
    );
    let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap();
    assert!(!junit.contains("<failure"), "{junit}");
    assert!(
        junit.contains("context only (the comparison on the track geometry sets the result)"),
        "{junit}"
    );
    // Without the geometry the same recording fails, and the report says so at the top.
    let plain = dir.path().join("rep_deg_plain");
    let o = run(&[
        // Fixtures on model track: the model-only intervals are exact for them (the default
        // track-spread widening leaves their two-section groups inconclusive; README, "Track that
        // varies more than the model's").
        "validate",
        "--track-spread",
        "model",
        s(&rec),
        "--realizations",
        "5",
        "--out",
        s(&plain),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let v = json(&plain);
    assert_eq!(v["outcome"], "fail");
    assert_eq!(v["decided_by"], "statistical");
    assert!(
        std::fs::read_to_string(plain.join("junit.xml"))
            .unwrap()
            .contains("<failure")
    );
}

#[test]
fn shifted_scaled_and_foreign_tracks_through_the_binary() {
    let (dir, rec, track) = fixture();
    // Chainage shifted by 30 m: found again.
    let out = dir.path().join("rep_shift");
    let (code, stdout, _) = validate(rec, track, &out, &["--chainage-start", "30"]);
    assert_eq!(code, 0, "{stdout}");
    let off = json(&out)["deterministic"]["alignment_offset_m"]
        .as_f64()
        .unwrap();
    assert!((off + 30.0).abs() < 0.5, "{off}");
    // The track scaled by 0.7: about -30 % on every channel, exit 1.
    let text = std::fs::read_to_string(track).unwrap();
    let scaled: String = text
        .lines()
        .map(|l| match l.split_once(',') {
            Some((x, e)) if !l.starts_with('#') && x != "chainage_m" => {
                format!("{x},{}\n", e.parse::<f64>().unwrap() * 0.7)
            }
            _ => format!("{l}\n"),
        })
        .collect();
    let scaled_path = dir.path().join("scaled.csv");
    std::fs::write(&scaled_path, scaled).unwrap();
    let out = dir.path().join("rep_scaled");
    let (code, stdout, _) = validate(rec, &scaled_path, &out, &[]);
    assert_eq!(code, 1, "{stdout}");
    let d = json(&out)["deterministic"].clone();
    for sq in d["sequences"].as_array().unwrap() {
        let dev = sq["channels"]["frame2"]["rms_deviation_pct"]
            .as_f64()
            .unwrap();
        assert!((dev + 30.0).abs() < 1.0, "{dev}");
    }
    // A track of another route: refused, exit 2, the report still written.
    let other_rec = dir.path().join("other.mcap");
    let other = dir.path().join("other.track.csv");
    let o = run(&[
        "fixture",
        "--out",
        s(&other_rec),
        "--track-out",
        s(&other),
        "--seed",
        "9",
        "--profile",
        "0-60:117",
    ]);
    assert!(o.status.success());
    let out = dir.path().join("rep_other");
    let (code, stdout, _) = validate(rec, &other, &out, &[]);
    assert_eq!(code, 2, "{stdout}");
    assert!(
        stdout.contains("deterministic verdict: REFUSED: no credible alignment"),
        "{stdout}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Deterministic verdict: REFUSED"));
    // A geometry at negative chainage, beside none of the recording: refused, and the ranges
    // read "from -12.5 m to -10.0 m" (not "-12.5--10.0 m").
    let neg = dir.path().join("negative.track.csv");
    let rows: String = (0..=10)
        .map(|i| format!("{},{}\n", -12.5 + 0.25 * i as f64, 0.1 * i as f64))
        .collect();
    std::fs::write(&neg, format!("chainage_m,level_mm\n{rows}")).unwrap();
    let out = dir.path().join("rep_negative");
    let (code, stdout, _) = validate(rec, &neg, &out, &[]);
    assert_eq!(code, 2, "{stdout}");
    assert!(
        stdout.contains(
            "no sequence lies on the geometry: the recording's GPS chainage runs from 0.0 m to "
        ) && stdout.contains("the geometry from -12.5 m to -10.0 m"),
        "{stdout}"
    );
    // A broken geometry file: refused before the campaign runs, no report.
    let bad =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs/geometry-non-numeric.csv");
    let out = dir.path().join("rep_bad");
    let (code, _, stderr) = validate(rec, &bad, &out, &[]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("line 4") && stderr.contains("`abc`"),
        "{stderr}"
    );
    assert!(!out.exists());
    // One geometry, two recordings: a usage error.
    let (code, _, stderr) = validate(rec, track, &dir.path().join("rep_two"), &[s(&other_rec)]);
    assert_eq!(code, 2);
    assert!(stderr.contains("aligns one recording"), "{stderr}");
    // A filtered geometry: compared in its band, and the report says so.
    let out = dir.path().join("rep_d1");
    let (code, stdout, _) = validate(rec, track, &out, &["--geometry-band", "D1"]);
    assert!(code == 0 || code == 1, "{stdout}");
    let d = json(&out)["deterministic"].clone();
    assert_eq!(d["wavelength_max_m"].as_f64().unwrap(), 25.0);
    assert!(
        d["notes"][0]
            .as_str()
            .unwrap()
            .contains("compared only in the band of wavelengths 3-25 m")
    );
}

#[test]
fn estimate_track_then_validate_the_suspension_on_it() {
    let (dir, rec, _) = fixture();
    let est = dir.path().join("estimated.csv");
    let plot = dir.path().join("estimated.svg");
    let o = run(&[
        "estimate-track",
        s(rec),
        "--out",
        s(&est),
        "--plot",
        s(&plot),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("sd D1 (mm)") && stdout.contains("QN2"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&est).unwrap();
    assert!(
        text.starts_with("# bogieval estimated_from: "),
        "{}",
        &text[..200]
    );
    assert!(text.contains("\nchainage_m,level_mm\n"));
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("ORE B176, QN1") && svg.contains("UIC QN2"));
    // Refuses to overwrite.
    let o = run(&["estimate-track", s(rec), "--out", s(&est)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    // The suspension validated on the campaign's own track.
    let out = dir.path().join("rep_est");
    let (code, stdout, _) = validate(rec, &est, &out, &[]);
    assert_eq!(code, 0, "{stdout}");
    let d = json(&out)["deterministic"].clone();
    assert_eq!(
        d["verdict"]["judged_channels"],
        serde_json::json!(["frame1", "frame2"])
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("no assumed track quality level"), "{md}");
    assert!(md.contains("(not judged)"));
}

/// `--rate` reaches the commands that read recordings beyond `sequences` and `validate`: a
/// CSV export without a time column (the rows 1/rate apart) gives `estimate-track` the same
/// profile as the same rows with their times, and the deterministic route reads it too.
#[test]
fn rate_reaches_estimate_track_and_the_deterministic_route() {
    let dir = tempfile::tempdir().unwrap();
    let timed = dir.path().join("timed.csv");
    let track = dir.path().join("timed.track.csv");
    let o = run(&[
        "fixture",
        "--out",
        s(&timed),
        "--profile",
        "0-60:117",
        "--track-out",
        s(&track),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&timed).unwrap();
    assert!(text.starts_with("time_s,"), "{}", &text[..100]);
    let untimed: String = text
        .lines()
        .map(|l| format!("{}\n", l.split_once(',').expect("a delimiter").1))
        .collect();
    let bare = dir.path().join("untimed.csv");
    std::fs::write(&bare, untimed).unwrap();
    let profile = |rec: &Path, name: &str, extra: &[&str]| {
        let est = dir.path().join(name);
        let mut args = vec!["estimate-track", s(rec), "--out", s(&est)];
        args.extend_from_slice(extra);
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        (o.status.code(), err, std::fs::read_to_string(&est).ok())
    };
    // Without a rate the file cannot be timed, and the error says how to give one.
    let (code, err, _) = profile(&bare, "none.csv", &[]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--rate HZ"), "{err}");
    let (code, err, want) = profile(&timed, "want.csv", &[]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err, got) = profile(&bare, "got.csv", &["--rate", "2048"]);
    assert_eq!(code, Some(0), "{err}");
    let data = |t: &str| {
        let k = t.find("\nchainage_m,level_mm\n").expect("a header");
        t[k..].to_string()
    };
    let (want, got) = (data(&want.unwrap()), data(&got.unwrap()));
    assert!(want.lines().count() > 1000, "{want}");
    assert_eq!(got, want);
    // A rate that is no rate is refused as the config key would be.
    let (code, err, _) = profile(&bare, "bad.csv", &["--rate", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("rate_hz"), "{err}");
    // The deterministic route on the untimed file.
    let out = dir.path().join("rep_rate");
    let (code, stdout, err) = validate(&bare, &track, &out, &["--rate", "2048"]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    let d = json(&out)["deterministic"].clone();
    assert!(!d["sequences"].as_array().unwrap().is_empty());
    for seq in d["sequences"].as_array().unwrap() {
        for c in ["axle1", "axle2", "frame1", "frame2"] {
            assert!(seq["channels"][c]["correlation"].as_f64().unwrap() > 0.99);
        }
    }
    // The other commands that read recordings take it too.
    for cmd in ["sensitivity", "calibrate"] {
        let o = run(&[cmd, "--help"]);
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("--rate <HZ>"),
            "{cmd}"
        );
    }
}
