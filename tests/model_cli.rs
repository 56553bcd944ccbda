//! The model's subcommands end to end: output shapes and exit codes.

use std::process::Command;

fn bogieval(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bogieval"))
        .args(args)
        .output()
        .expect("run bogieval")
}

#[test]
fn simulate_json_has_the_documented_shape() {
    let out = bogieval(&[
        "simulate",
        "--speed",
        "117",
        "--quality",
        "QN2",
        "--realizations",
        "5",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with(r#"{"speed_kmh":117.0,"quality":"QN2","realizations":5,"seed":0,"method":"freq","filtered":false,"band_hz":[0.2708,10.83],"channels":{"axle1":{"rms_mean":"#),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for c in ["axle1", "axle2", "frame1", "frame2"] {
        let ch = &v["channels"][c];
        let (mean, min, max) = (
            ch["rms_mean"].as_f64().unwrap(),
            ch["rms_min"].as_f64().unwrap(),
            ch["rms_max"].as_f64().unwrap(),
        );
        assert!(min <= mean && mean <= max && min > 0.0, "{c}: {ch}");
    }
    assert_eq!(v["eta_adm_mm"], 10.0);
    assert_eq!(v["speed_class"], "120-160 km/h");
    assert!((v["achieved_peak_mm"].as_f64().unwrap() - 10.0).abs() < 1e-9);
}

#[test]
fn simulate_writes_series_csv() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.csv");
    let out = bogieval(&[
        "simulate",
        "--speed",
        "137",
        "--realizations",
        "1",
        "--filtered",
        "--series",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(
        lines.next().unwrap(),
        "time_s,eta1_mm,eta2_mm,axle1,axle2,frame1,frame2"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    // 2000 m + 5 s margin at 137 km/h, 2048 Hz.
    let expect = ((2000.0 / (137.0 / 3.6) + 5.0) * 2048.0) as usize + 1;
    assert!(rows.len().abs_diff(expect) <= 1, "{} rows", rows.len());
    let peak = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    assert!(peak <= 10.0 + 1e-4 && peak > 9.5, "{peak}");
}

#[test]
fn sweep_csv_and_track_json() {
    let out = bogieval(&[
        "sweep",
        "--speeds",
        "100,120",
        "--quality",
        "QN1",
        "--realizations",
        "3",
        "--format",
        "csv",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 3, "{text}");
    assert!(text.starts_with(
        "speed_kmh,quality,method,scaling,filtered,band_lo_hz,band_hi_hz,axle1_rms_mean"
    ));
    let out = bogieval(&[
        "track",
        "--quality",
        "QN1",
        "--length",
        "500",
        "--dx",
        "0.5",
        "--format",
        "json",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["x_m"].as_array().unwrap().len(), 1001);
    assert!((v["achieved_peak_mm"].as_f64().unwrap() - 6.0).abs() < 1e-9);
    assert!(String::from_utf8_lossy(&out.stderr).contains("target eta_adm 6.0 mm"));
}

#[test]
fn bad_input_exits_2_with_a_reason() {
    let out = bogieval(&["simulate", "--quality", "QN3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("QN3"));
    let out = bogieval(&["simulate", "--speed=-3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("speed_kmh"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bogieval(&["sweep", "--speeds", "50:x:10"]);
    assert_eq!(out.status.code(), Some(2));
    let out = bogieval(&["track", "--dx", "0"]);
    assert_eq!(out.status.code(), Some(2));
}
