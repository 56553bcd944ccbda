//! MATLAB MAT files written by scipy.io.savemat (and one big-endian file written byte by
//! byte) from `mat_source.mcap` (tests/data/formats/generate_mat.py): every sample read as
//! the source holds it, `inspect` listing the variables, `sequences` and `validate` through
//! the channel map with the source's RMS, v7.3 refused with advice on every command, a wrong
//! map answered with the names the file holds.

mod daq_support;

use bogieval::ingest::mat::{MatFile, MatOptions};
use bogieval::ingest::source::SignalFile;
use daq_support::{Keep, dir, source_at};

fn manifest() -> serde_json::Value {
    let text = std::fs::read_to_string(dir().join("mat_manifest.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_bogieval"))
}

/// Run the binary; (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn path(name: &str) -> String {
    dir().join(name).to_str().unwrap().to_string()
}

#[test]
fn every_sample_is_the_sources() {
    let m = manifest();
    let g = m["g"].as_f64().unwrap();
    let rate = m["rate_hz"].as_f64().unwrap();
    let src = source_at("mat_source.mcap");
    let mut files = 0;
    for name in ["mat_mbs.mat", "mat_v6.mat", "mat_bigendian.mat"] {
        let entry = &m[name];
        let bytes = std::fs::read(dir().join(name)).unwrap();
        let opts = MatOptions {
            time_variable: Some(entry["time"].as_str().unwrap().to_string()),
            ..MatOptions::default()
        };
        let f = MatFile::open(&bytes, name, &opts).unwrap();
        let n = entry["samples"].as_u64().unwrap() as usize;
        for s in entry["signals"].as_array().unwrap() {
            let sig = s["name"].as_str().unwrap();
            let k = f
                .signals()
                .iter()
                .position(|i| i.name == sig)
                .unwrap_or_else(|| panic!("{name}: no `{sig}` in {:?}", f.signals()));
            assert_eq!(f.signals()[k].rate_hz, Some(rate), "{name} {sig}");
            assert_eq!(f.signals()[k].samples, Some(n as u64), "{name} {sig}");
            let mut keep = Keep::default();
            let end = f.read(&[k], &mut keep).unwrap();
            assert_eq!(end.damage, None);
            let (t, v) = keep.series(0);
            assert_eq!(v.len(), n, "{name} {sig}");
            assert_eq!(t[0], 0);
            assert_eq!(t[n - 1], ((n - 1) as f64 * 1e9 / rate).round() as i128);
            let topic = format!("/accel/{}", s["channel"].as_str().unwrap());
            let scale = s["scale"].as_f64().unwrap();
            for (i, (&got, &x)) in v.iter().zip(&src[&topic][..n]).enumerate() {
                let want = x * scale;
                let tol = match s["stored"].as_str().unwrap() {
                    "f64" => 1e-12 * want.abs().max(1.0),
                    "f32" => 1e-6 * want.abs().max(1.0),
                    // int16 counts of 1 mm/s^2: within half a count
                    "i16" => 0.5 + 1e-9,
                    o => panic!("{o}"),
                };
                assert!(
                    (got - want).abs() <= tol,
                    "{name} {sig} sample {i}: {got} vs {want}"
                );
            }
        }
        files += 1;
    }
    assert_eq!(files, 3);
    assert!((g - 9.80665).abs() < 1e-12);
}

#[test]
fn inspect_lists_the_variables() {
    let (code, out, err) = run(&["inspect", &path("mat_mbs.mat"), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["format"], "MAT");
    let names: Vec<&str> = j["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for want in [
        "sim.acc.ab1",
        "sim.acc.ab2",
        "sim.acc.fr1",
        "sim.acc.fr2",
        "sim.v",
        "sim.step",
    ] {
        assert!(names.contains(&want), "{want} not in {names:?}");
    }
    // The time vector is the time, not a signal; scalars and text are properties.
    assert!(!names.contains(&"sim.t"), "{names:?}");
    let props = j["properties"].as_array().unwrap();
    let has = |k: &str, v: &str| {
        props
            .iter()
            .any(|p| p["key"] == k && p["value"].as_str().unwrap().contains(v))
    };
    assert!(has("time variable", "sim.t: 6656 samples"), "{props:?}");
    assert!(has("sim.dt", "0.00390625"), "{props:?}");
    assert!(has("sim.model", "bogie6dof"), "{props:?}");
    assert!(has("compressed variables", "1"), "{props:?}");
    for s in j["signals"].as_array().unwrap() {
        assert_eq!(s["rate_hz"], 256.0, "{s}");
        assert_eq!(s["samples"], 6656, "{s}");
    }
    // The suggestion finds the four accelerations by name.
    let toml = j["suggested_toml"].as_str().unwrap();
    assert!(toml.contains("source = \"sim.acc.fr2\""), "{toml}");
    // A matrix, one signal per column.
    let (code, out, err) = run(&["inspect", &path("mat_v6.mat")]);
    assert_eq!(code, 0, "{err}");
    for c in 1..=4 {
        assert!(out.contains(&format!("acc(:,{c})")), "{out}");
    }
}

/// `sequences --format json` RMS per sequence and channel.
fn rms(file: &str, cfg: Option<&str>) -> Vec<[f64; 4]> {
    let mut args = vec!["sequences", file, "--format", "json"];
    if let Some(c) = cfg {
        args.extend(["--config", c]);
    }
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{file}: {err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    j["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| ["axle1", "axle2", "frame1", "frame2"].map(|c| s["rms"][c].as_f64().unwrap()))
        .collect()
}

#[test]
fn sequences_and_validate_read_a_mat_recording_like_any_other() {
    let want = rms(&path("mat_source.mcap"), None);
    assert_eq!(want.len(), 1, "the source holds one 20 s sequence");
    for (name, map) in [
        ("mat_mbs.mat", "mat_mbs.toml"),
        ("mat_v6.mat", "mat_v6.toml"),
    ] {
        let got = rms(&path(name), Some(&path(map)));
        assert_eq!(got.len(), want.len(), "{name}");
        for (a, b) in got.iter().zip(&want) {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-4 * b[c],
                    "{name} channel {c}: {} vs {}",
                    a[c],
                    b[c]
                );
            }
        }
    }
    // validate, the one sequence judged (min_sequences 1), its measured RMS the source's.
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("c.toml");
    let map = std::fs::read_to_string(dir().join("mat_mbs.toml")).unwrap();
    std::fs::write(&cfg, format!("[comparison]\nmin_sequences = 1\n\n{map}")).unwrap();
    let out = tmp.path().join("report");
    let (code, stdout, err) = run(&[
        "validate",
        &path("mat_mbs.mat"),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--realizations",
        "4",
        "--quality",
        "QN2",
    ]);
    // 0 pass, 1 fail, 3 inconclusive: a verdict on what was read (2 would be bad input).
    assert!([0, 1, 3].contains(&code), "exit {code}: {err}{stdout}");
    assert!(
        stdout.contains("117 km/h       axle1"),
        "the group is judged: {stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let text = report.to_string();
    assert!(text.contains("mat_mbs.mat"), "the report names the file");
    let measured = find_number(&report, "axle1", want[0][0]);
    assert!(
        measured,
        "report.json holds axle1's measured RMS {}",
        want[0][0]
    );
}

/// Whether some field named `key` anywhere in `v` holds `x` (within 1e-4 relative), or an
/// object under it holds it as `measured`/`mean`.
fn find_number(v: &serde_json::Value, key: &str, x: f64) -> bool {
    let close = |y: &serde_json::Value| y.as_f64().is_some_and(|y| (y - x).abs() <= 1e-4 * x);
    match v {
        serde_json::Value::Object(m) => m.iter().any(|(k, y)| {
            (k == key && (close(y) || y.as_object().is_some_and(|o| o.values().any(close))))
                || find_number(y, key, x)
        }),
        serde_json::Value::Array(a) => a.iter().any(|y| find_number(y, key, x)),
        _ => false,
    }
}

#[test]
fn v73_is_refused_with_advice_on_every_command() {
    let f = path("mat_v73.mat");
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("r");
    for args in [
        vec!["inspect", f.as_str()],
        vec!["sequences", f.as_str()],
        vec!["validate", f.as_str(), "--out", o.to_str().unwrap()],
    ] {
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("mat_v73.mat") && err.contains("v7.3") && err.contains("-v7"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn a_wrong_map_names_what_the_file_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("c.toml");
    let map = std::fs::read_to_string(dir().join("mat_mbs.toml"))
        .unwrap()
        .replace("sim.acc.ab1", "sim.acc.ab9");
    std::fs::write(&cfg, map).unwrap();
    let (code, _, err) = run(&[
        "sequences",
        &path("mat_mbs.mat"),
        "--config",
        cfg.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("mat_mbs.mat") && err.contains("sim.acc.ab9") && err.contains("sim.acc.ab1"),
        "{err}"
    );
}

#[test]
fn without_a_time_vector_the_rate_comes_from_the_command_line() {
    // mat_v6.mat with its time vector renamed (`time` -> `tick`): no time by name, so
    // `--rate 256` gives it, and without it the read is refused with what to set.
    let mut b = std::fs::read(dir().join("mat_v6.mat")).unwrap();
    // The name is a small element: tag (int8, 4 bytes) and the 4 bytes in its second word.
    let at = b
        .windows(8)
        .position(|w| w == b"\x01\x00\x04\x00time")
        .expect("the name `time` in the file");
    b[at + 4..at + 8].copy_from_slice(b"tick");
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("no_time.mat");
    std::fs::write(&file, &b).unwrap();
    let cfg = tmp.path().join("c.toml");
    let map = std::fs::read_to_string(dir().join("mat_v6.toml"))
        .unwrap()
        .replace("time_column = \"time\"", "");
    std::fs::write(&cfg, map).unwrap();
    let f = file.to_str().unwrap();
    let c = cfg.to_str().unwrap();
    let (code, _, err) = run(&["sequences", f, "--config", c]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no time") && err.contains("--rate"), "{err}");
    let (code, out, err) = run(&[
        "sequences",
        f,
        "--config",
        c,
        "--rate",
        "256",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let want = rms(&path("mat_source.mcap"), None);
    let a = &j["sequences"][0]["rms"];
    assert!(
        (a["axle1"].as_f64().unwrap() - want[0][0]).abs() <= 1e-4 * want[0][0],
        "{a}"
    );
}
