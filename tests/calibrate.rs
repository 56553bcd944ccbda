//! `sensitivity` and `calibrate` end to end, on a 20 min campaign made by the model with a
//! perturbed vehicle (primary stiffness x1.3 and damping x0.7, bogie mass x1.1, track
//! stiffness x0.5): the fit recovers the truth, says what it cannot pin down, and the config
//! it writes passes the validation the default model fails; the sensitivities agree with a
//! direct two-run difference through `validate` and with the physics.

use bogieval::Config;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn bogieval() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bogieval"))
}

/// The perturbed vehicle: the truth the fit must find.
const TRUTH: [(&str, f64); 4] = [
    ("vehicle.suspension_stiffness_n_per_m", 616000.0 * 1.3),
    ("vehicle.suspension_damping_n_s_per_m", 9050.0 * 0.7),
    ("vehicle.bogie_mass_kg", 2700.0 * 1.1),
    ("vehicle.rail_stiffness_n_per_m", 70e6 * 0.5),
];

/// 20 minutes: 5 at each of 100, 120, 140 and 160 km/h with 10 s ramps.
const PROFILE: &str = "0-300:100,300-310:100>120,310-600:120,600-610:120>140,610-900:140,\
                       900-910:140>160,910-1200:160";

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The campaign, made once for all tests of this file.
fn campaign() -> &'static (tempfile::TempDir, PathBuf) {
    static C: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    C.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut toml = String::from("[vehicle]\n");
        for (k, v) in TRUTH {
            toml.push_str(&format!("{} = {v:?}\n", k.trim_start_matches("vehicle.")));
        }
        let cfg = dir.path().join("perturbed.toml");
        std::fs::write(&cfg, toml).unwrap();
        let rec = dir.path().join("perturbed.mcap");
        ok(&bogieval()
            .arg("--config")
            .arg(&cfg)
            .args(["fixture", "--seed", "21", "--profile", PROFILE, "--out"])
            .arg(&rec)
            .output()
            .unwrap());
        (dir, rec)
    })
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

fn param<'a>(fit: &'a Value, key: &str) -> &'a Value {
    fit["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["key"] == key)
        .unwrap_or_else(|| panic!("{key} in {fit}"))
}

/// The simulated QN2 mean RMS per group and channel of a validate report.
fn simulated(report_dir: &Path) -> Vec<(String, String, f64)> {
    let r = json(&std::fs::read_to_string(report_dir.join("report.json")).unwrap());
    let mut out = Vec::new();
    for g in r["comparison"]["groups"].as_array().unwrap() {
        for c in g["channels"].as_array().unwrap() {
            let l = c["levels"]
                .as_array()
                .unwrap()
                .iter()
                .find(|l| l["quality"] == "QN2")
                .unwrap();
            out.push((
                g["label"].as_str().unwrap().to_string(),
                c["channel"].as_str().unwrap().to_string(),
                l["simulated"]["mean_mps2"].as_f64().unwrap(),
            ));
        }
    }
    out
}

fn validate(rec: &Path, config: Option<&Path>, out: &Path) -> Output {
    let mut cmd = bogieval();
    if let Some(c) = config {
        cmd.arg("--config").arg(c);
    }
    // The campaign is a fixture on model track, for which the model-only intervals are exact;
    // with its few 2000 m sections per group the track-spread widening would leave the 100
    // km/h group inconclusive even for the fitted model.
    cmd.arg("validate")
        .arg(rec)
        .arg("--out")
        .arg(out)
        .args(["--track-spread", "model"]);
    cmd.output().unwrap()
}

#[test]
fn the_fit_recovers_the_vehicle_and_its_config_passes_where_the_default_fails() {
    let (dir, rec) = campaign();
    let fitted = dir.path().join("fitted.toml");
    let out = ok(&bogieval()
        .arg("calibrate")
        .arg(rec)
        .args([
            "--params",
            "k_b,c_b,m_b,k_r,k_H,a_track",
            "--format",
            "json",
            "--out",
        ])
        .arg(&fitted)
        .output()
        .unwrap());
    let fit = json(&out);
    for (key, truth) in TRUTH {
        let p = param(&fit, key);
        assert_eq!(p["outcome"]["status"], "fitted", "{p}");
        let v = p["outcome"]["value"].as_f64().unwrap();
        let ci = p["outcome"]["ci95"].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        assert!(
            lo <= truth && truth <= hi,
            "{key}: truth {truth} outside [{lo}, {hi}]"
        );
        // The suspension and the frame mass within 5 %; the track stiffness moves every
        // channel's shape alike at the top of the band (like a track spectrum a little off the
        // ORE shape), so 20 minutes pin it only to about 10 %: its interval says so.
        let tol = if key.contains("rail_stiffness") {
            0.2
        } else {
            0.05
        };
        assert!((v / truth - 1.0).abs() < tol, "{key}: {v} vs {truth}");
    }
    // The contact stiffness does not move the outputs in the band: not fitted to noise.
    let kh = param(&fit, "vehicle.contact_stiffness_n_per_m");
    assert_eq!(kh["outcome"]["status"], "not_identifiable", "{kh}");
    let warnings = fit["warnings"].to_string();
    assert!(
        warnings.contains("contact_stiffness_n_per_m") && warnings.contains("not identifiable"),
        "{warnings}"
    );
    // The track amplitude is the fixture's (eq. 5 per section), within the sampling of K_eta.
    let a = param(&fit, "track.amplitude_scale")["outcome"]["value"]
        .as_f64()
        .unwrap();
    assert!((a - 1.0).abs() < 0.06, "{a}");
    assert!(!fit["equivalent_track"].as_array().unwrap().is_empty());
    // The objective fell and its history is there.
    let (c0, c1) = (
        fit["chi2_start"].as_f64().unwrap(),
        fit["chi2_fit"].as_f64().unwrap(),
    );
    assert!(c1 < 0.01 * c0, "{c0} -> {c1}");
    assert!(fit["history"].as_array().unwrap().len() >= 3);

    // The written config is complete, commented, and holds exactly the fitted values.
    let text = std::fs::read_to_string(&fitted).unwrap();
    assert!(text.starts_with("# bogieval configuration FITTED by `bogieval calibrate`"));
    assert!(text.contains("perturbed.mcap") && text.contains("# fitted; 95 % interval"));
    let cfg = Config::load_or_default(Some(&fitted)).unwrap();
    for (key, _) in TRUTH {
        let v = param(&fit, key)["outcome"]["value"].as_f64().unwrap();
        let got = match key {
            "vehicle.suspension_stiffness_n_per_m" => cfg.vehicle.suspension_stiffness_n_per_m,
            "vehicle.suspension_damping_n_s_per_m" => cfg.vehicle.suspension_damping_n_s_per_m,
            "vehicle.bogie_mass_kg" => cfg.vehicle.bogie_mass_kg,
            _ => cfg.vehicle.rail_stiffness_n_per_m,
        };
        // (serde_json's default float parsing may be one unit in the last place off.)
        assert!((got / v - 1.0).abs() < 1e-14, "{key}: {got} vs {v}");
    }
    assert!((cfg.track.amplitude_scale / a - 1.0).abs() < 1e-14);

    // The default model fails the campaign; the fitted config passes it, and its simulation is
    // the one the fit ended with.
    let d = validate(rec, None, &dir.path().join("rep-default"));
    assert_eq!(
        d.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&d.stdout)
    );
    let report = std::fs::read_to_string(dir.path().join("rep-default/report.md")).unwrap();
    let section = report
        .split("## What would explain it (a hint, not a fit)")
        .nth(1)
        .expect("the section is in the report of a failed validation");
    // The truth moved the primary suspension: it is among the proposed explanations.
    assert!(
        section.contains("(k_b)") && section.contains("(c_b)"),
        "{section}"
    );
    let rj = json(&std::fs::read_to_string(dir.path().join("rep-default/report.json")).unwrap());
    assert!(!rj["explanation"]["hints"].as_array().unwrap().is_empty());
    assert!(
        dir.path()
            .join("rep-default/plots/tornado_failed_groups.svg")
            .exists()
    );
    let f = validate(rec, Some(&fitted), &dir.path().join("rep-fitted"));
    assert_eq!(
        f.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&f.stdout)
    );
    let rj = json(&std::fs::read_to_string(dir.path().join("rep-fitted/report.json")).unwrap());
    assert!(
        rj.get("explanation").is_none(),
        "no hints for a passed validation"
    );
    assert_eq!(rj["comparison"]["verdict"]["outcome"], "pass");
    // The HTML verdict box: green PASS without the hint section; red FAIL with it.
    let html = |d: &str| std::fs::read_to_string(dir.path().join(d).join("report.html")).unwrap();
    let (passed, failed) = (html("rep-fitted"), html("rep-default"));
    assert!(passed.contains("<div class=\"verdict pass\">"));
    assert!(
        passed.contains(".verdict.pass { background: var(--pass-bg); border-color: var(--pass); }")
    );
    assert!(passed.contains("--pass: #116329;"), "green");
    assert!(!passed.contains("What would explain it"));
    assert!(failed.contains("<div class=\"verdict fail\">"));
    assert!(failed.contains("--fail: #a40e26;"), "red");
    assert!(failed.contains("What would explain it (a hint, not a fit)"));
    let after = fit["after"].as_array().unwrap();
    for (group, channel, sim) in simulated(&dir.path().join("rep-fitted")) {
        let g = after.iter().find(|g| g["group"] == group.as_str()).unwrap();
        let c = g["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["channel"] == channel.as_str())
            .unwrap();
        let fit_sim = c["simulated_mps2"].as_f64().unwrap();
        assert!(
            (sim / fit_sim - 1.0).abs() < 1e-9,
            "{group} {channel}: {sim} vs {fit_sim}"
        );
    }
}

#[test]
fn sensitivities_agree_with_a_direct_two_run_difference_and_with_the_physics() {
    let (dir, rec) = campaign();
    let out = ok(&bogieval()
        .arg("sensitivity")
        .arg(rec)
        .args(["--params", "k_b,k_H", "--format", "json"])
        .output()
        .unwrap());
    let s = json(&out);
    let groups = s["groups"].as_array().unwrap();
    let el = |g: &Value, i: usize, what: &str, c: &str| -> Value {
        g["elasticities"][i][what][c].clone()
    };

    // The direct route: two validate runs with k_b up and down by 5 %.
    let h = 0.05f64;
    let mut sims = Vec::new();
    for sign in [-1.0, 1.0] {
        let cfg = dir.path().join(format!("kb{sign}.toml"));
        std::fs::write(
            &cfg,
            format!(
                "[vehicle]\nsuspension_stiffness_n_per_m = {:?}\n",
                616000.0 * (sign * h).exp()
            ),
        )
        .unwrap();
        let r = dir.path().join(format!("rep-kb{sign}"));
        validate(rec, Some(&cfg), &r);
        sims.push(simulated(&r));
    }
    for ((group, channel, lo), (_, _, hi)) in sims[0].iter().zip(&sims[1]) {
        let direct = (hi.ln() - lo.ln()) / (2.0 * h);
        let g = groups
            .iter()
            .find(|g| g["group"] == group.as_str())
            .unwrap();
        let e = el(g, 0, "rms", channel).as_f64().unwrap();
        // Same tracks both ways; the 1 % and 5 % steps differ by the curvature only.
        assert!(
            (e - direct).abs() < 0.01,
            "{group} {channel}: {e} vs {direct}"
        );
    }

    for g in groups {
        // A stiffer primary suspension raises the frame's response near its bounce frequency
        // (sqrt(4 k_b / m_b) / 2 pi = 4.8 Hz) and its RMS. Checked on frame 1, over the leading
        // axle; over the trailing one, at these speeds the pitch mode (which stiffening also
        // moves up) dominates near 4.8 Hz, so its sign there says nothing about bounce.
        let f: Vec<f64> = g["freqs_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let bounce = (4.0 * 616000.0f64 / 2700.0).sqrt() / std::f64::consts::TAU;
        let k = (0..f.len())
            .min_by(|&a, &b| (f[a] - bounce).abs().total_cmp(&(f[b] - bounce).abs()))
            .unwrap();
        let kb = el(g, 0, "psd", "frame1")[k].as_f64().unwrap();
        assert!(
            kb > 0.0,
            "{}: k_b PSD elasticity {kb} at {} Hz",
            g["group"],
            f[k]
        );
        assert!(el(g, 0, "rms", "frame1").as_f64().unwrap() > 0.0, "{g}");
        // The contact stiffness barely moves anything in the band.
        for c in ["axle1", "axle2", "frame1", "frame2"] {
            let e = el(g, 1, "rms", c).as_f64().unwrap();
            assert!(e.abs() < 0.005, "k_H {c}: {e}");
        }
    }
}

#[test]
fn bad_requests_are_refused_with_exit_2_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let taken = dir.path().join("taken.toml");
    std::fs::write(&taken, "").unwrap();
    let cases: [(&[&str], &str); 3] = [
        (
            &["--params", "k_x", "--out", "x.toml"],
            "unknown parameter `k_x`",
        ),
        (
            &["--params", "k_b", "--bounds", "c_b=1:2", "--out", "x.toml"],
            "--params does not fit",
        ),
        (
            &["--params", "k_b", "--out", taken.to_str().unwrap()],
            "pass --force",
        ),
    ];
    for (args, want) in cases {
        let out = bogieval()
            .current_dir(dir.path())
            .arg("calibrate")
            .arg("fixtures/does-not-matter.mcap")
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // A campaign without a group of enough sequences (one 20 s sequence): both commands say
    // why, in their own terms (sensitivity does not speak of calibrating).
    let one = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/twin-117.mcap");
    for cmd in ["sensitivity", "calibrate"] {
        let mut c = bogieval();
        c.current_dir(dir.path()).arg(cmd).arg(&one);
        if cmd == "calibrate" {
            c.args(["--params", "k_b", "--out", "fit.toml"]);
        }
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("1 sequence(s), fewer than the 3 a group needs")
                && !err.contains("calibrate against")
                && !err.contains("panicked"),
            "{cmd}: {err}"
        );
    }
}

/// Four recordings whose track amplitudes differ (x0.7, 1.3, 0.85, 1.2: far more than model
/// track varies between recordings): `calibrate` weights the group means by the verdict's
/// widened uncertainty, so its interval of the track amplitude is much wider than under
/// `comparison.track_spread = "model"`, around the same estimate.
#[test]
fn a_campaign_whose_recordings_differ_gets_wider_calibrate_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let mut recs = Vec::new();
    for (i, q) in ["0.7", "1.3", "0.85", "1.2"].iter().enumerate() {
        let rec = dir.path().join(format!("r{i}.mcap"));
        ok(&bogieval()
            .args([
                "fixture",
                "--seed",
                &(51 + i).to_string(),
                "--quality-scale",
                q,
            ])
            .args([
                "--profile",
                "0-150:100,150-160:100>140,160-300:140",
                "--out",
            ])
            .arg(&rec)
            .output()
            .unwrap());
        recs.push(rec);
    }
    let model = dir.path().join("model.toml");
    std::fs::write(&model, "[comparison]\ntrack_spread = \"model\"\n").unwrap();
    let fit = |config: Option<&Path>, out: &str| -> Value {
        let mut cmd = bogieval();
        if let Some(c) = config {
            cmd.arg("--config").arg(c);
        }
        json(&ok(&cmd
            .arg("calibrate")
            .args(&recs)
            .args(["--params", "k_b,a_track", "--format", "json", "--out"])
            .arg(dir.path().join(out))
            .output()
            .unwrap()))
    };
    let campaign = fit(None, "campaign.toml");
    let model_only = fit(Some(&model), "model.toml.fitted");
    let get = |f: &Value, key: &str| {
        let o = &param(f, key)["outcome"];
        assert_eq!(o["status"], "fitted", "{o}");
        let ci = o["ci95"].as_array().unwrap();
        (
            o["value"].as_f64().unwrap(),
            ci[0].as_f64().unwrap(),
            ci[1].as_f64().unwrap(),
        )
    };
    let (a_c, lo_c, hi_c) = get(&campaign, "track.amplitude_scale");
    let (a_m, lo_m, hi_m) = get(&model_only, "track.amplitude_scale");
    // The recordings' amplitudes spread by about 25 %: the widened interval says so.
    assert!(
        (hi_c / lo_c).ln() > 3.0 * (hi_m / lo_m).ln(),
        "campaign [{lo_c}, {hi_c}] vs model [{lo_m}, {hi_m}]"
    );
    assert!(lo_c <= 1.0 && 1.0 <= hi_c, "[{lo_c}, {hi_c}]");
    // The same estimate: one speed group's weight against another's changes little.
    assert!((a_c / a_m - 1.0).abs() < 0.02, "{a_c} vs {a_m}");
    let (k_c, _, _) = get(&campaign, "vehicle.suspension_stiffness_n_per_m");
    let (k_m, _, _) = get(&model_only, "vehicle.suspension_stiffness_n_per_m");
    assert!((k_c / k_m - 1.0).abs() < 0.01, "{k_c} vs {k_m}");
}
