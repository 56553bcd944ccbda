//! `bogieval fixture` end to end: files written, bad input refused with exit code 2.

use std::process::Command;

fn bogieval() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bogieval"))
}

#[test]
fn writes_the_recording_and_its_truth_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let ok = bogieval()
        .args([
            "fixture",
            "--profile",
            "0-6:117",
            "--seed",
            "3",
            "--delimiter",
            ";",
            "--decimal-comma",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(
        stdout.contains("run.csv") && stdout.contains("truth"),
        "{stdout}"
    );
    assert!(dir.path().join("run.truth.json").exists());
    let header = std::fs::read_to_string(&out).unwrap();
    assert!(
        header.starts_with("time_s;axle1;axle2;frame1;frame2;speed_kmh"),
        "{}",
        &header[..60]
    );

    let again = bogieval()
        .args(["fixture", "--profile", "0-6:117", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");

    let forced = bogieval()
        .args(["fixture", "--profile", "0-6:117", "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(forced.status.success());
}

#[test]
fn bad_options_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    for (args, needle) in [
        (
            vec!["--profile", "0-60:117,70-100:117"],
            "gap in the schedule",
        ),
        (vec!["--profile", "0-60:117,60-90:137"], "insert a ramp"),
        (vec!["--quality", "QN3"], "QN3"),
        (vec!["--truncate", "1.5"], "--truncate"),
        (vec!["--quality-scale", "0"], "--quality-scale"),
        (vec!["--delimiter", "|"], "--delimiter"),
        (vec!["--profile", "0-5:117", "--dropouts"], "at least 24 s"),
    ] {
        let o = bogieval()
            .arg("fixture")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists());
    }
    let o = bogieval()
        .args(["fixture", "--out"])
        .arg(dir.path().join("x.txt"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".mcap or .csv"));
}
