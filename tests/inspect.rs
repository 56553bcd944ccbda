//! `bogieval inspect`: what a file holds and the suggested channel map. The suggestion for a
//! file whose names are unambiguous works without edits (inspect -> config -> read, and
//! `bogieval sequences` on a CSV file exported with its own column names); guesses are
//! marked, ties and unknown units are left for the user, with the reason in the TOML.

mod signals_support;

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::fixture::make::{WriteOptions, write_fixture};
use bogieval::fixture::truth::Truth;
use bogieval::fixture::{Effects, FixtureOptions, SpeedProfile};
use bogieval::ingest::inspect::{Inspection, inspect_path, inspect_signals};
use bogieval::ingest::{ReadOptions, assemble, read_recording};
use signals_support::{Data, MemSignals};
use std::process::Command;

const NS: i128 = 1_000_000_000;

fn tone(rate: f64, secs: f64, amp: f64, offset: f64) -> Data {
    let n = (rate * secs) as usize;
    Data::Uniform {
        t0_ns: 1_750_000_000 * NS,
        rate_hz: rate,
        values: (0..n)
            .map(|i| offset + amp * (i as f64 * 0.05).sin())
            .collect(),
    }
}

/// A DAQ-style file: four vertical accelerations in g among horizontal ones and a
/// temperature, and a GPS speed in km/h, with their own names.
fn daq_file() -> MemSignals {
    let mut f = MemSignals::new();
    for (k, name) in ["AB1", "AB2", "BF1", "BF2"].iter().enumerate() {
        for axis in ["X", "Z"] {
            let amp = if axis == "Z" { 1.0 + k as f64 } else { 0.1 };
            f = f.with(
                &format!("Measurement/{name}_{axis}"),
                Some("g"),
                tone(2048.0, 3.0, amp, 0.0),
            );
        }
    }
    f = f.with(
        "Measurement/Temperature_AB1",
        Some("degC"),
        tone(1.0, 3.0, 1.0, 20.0),
    );
    let t: Vec<i128> = (0..30).map(|i| 1_750_000_000 * NS + i * NS / 10).collect();
    f = f.with(
        "GPS/Speed",
        Some("km/h"),
        Data::Stamped {
            t_ns: t,
            values: vec![117.0; 30],
        },
    );
    f.start_ns = Some(1_750_000_000 * NS);
    f
}

fn cfg_from(ins: &Inspection) -> Config {
    Config::from_toml_str(&ins.suggested_toml, "suggested.toml")
        .unwrap_or_else(|e| panic!("{e}\n{}", ins.suggested_toml))
}

#[test]
fn a_daq_file_is_listed_and_its_suggested_map_reads_it_without_edits() {
    let f = daq_file();
    let ins = inspect_signals(&f, "daq.sig", &Config::default()).unwrap();
    assert_eq!(ins.format, "in-memory test signals");
    assert_eq!(
        ins.start_utc.as_deref(),
        Some("2025-06-15T15:06:40.000000Z")
    );
    assert!(
        (ins.duration_s.unwrap() - 2.9995).abs() < 1e-3,
        "{:?}",
        ins.duration_s
    );
    assert_eq!(ins.signals.len(), 10);
    let z = &ins.signals[3];
    assert_eq!(z.name, "Measurement/AB2_Z");
    assert_eq!(
        (z.unit.as_deref(), z.rate_hz, z.samples),
        (Some("g"), Some(2048.0), 6144)
    );
    assert_eq!(z.timing, "uniform");
    assert!((z.max.unwrap() - 2.0).abs() < 1e-3 && (z.min.unwrap() + 2.0).abs() < 1e-3);
    let gps = &ins.signals[9];
    assert_eq!((gps.timing, gps.rate_hz), ("time-stamped", Some(10.0)));
    assert_eq!((gps.start_s, gps.duration_s), (Some(0.0), Some(2.9)));

    // Every acceleration guessed, the vertical channel chosen over the horizontal one; the
    // speed the reader finds anyway (`Speed` is a default name, without its group).
    for (q, want) in [
        ("axle1", "Measurement/AB1_Z"),
        ("axle2", "Measurement/AB2_Z"),
        ("frame1", "Measurement/BF1_Z"),
        ("frame2", "Measurement/BF2_Z"),
        ("speed", "GPS/Speed"),
    ] {
        let s = ins.suggestion.iter().find(|s| s.quantity == q).unwrap();
        assert_eq!(s.source.as_deref(), Some(want), "{q}");
        if q == "speed" {
            assert!(
                s.certain && s.reason.contains("default name"),
                "{}",
                s.reason
            );
        } else {
            assert!(
                !s.certain && s.reason.starts_with("guess:"),
                "{q}: {}",
                s.reason
            );
        }
    }
    let toml = &ins.suggested_toml;
    assert!(
        toml.contains(
            "# axle1: guess: axle-box `ab`, number `1`, vertical `z`, unit g; unit from the file: g"
        ),
        "{toml}"
    );
    assert!(
        toml.contains("[channels.speed]\nsource = \"GPS/Speed\""),
        "{toml}"
    );
    // The suggestion as it is reads the file: the vertical channels, in m/s^2.
    let cfg = cfg_from(&ins);
    let rec = assemble::read(&f, "daq.sig", &cfg, false).unwrap();
    for c in CHANNELS {
        let want = match &f.data[2 * c.index() + 1] {
            Data::Uniform { values, .. } => values[100] * 9.80665,
            _ => unreachable!(),
        };
        assert_eq!(rec.accel.get(c)[100], want as f32, "{c}");
    }
    assert_eq!(rec.speed.len(), 30);
    // The text lists every signal and ends with the map.
    let text = ins.to_text();
    for w in [
        "format    in-memory test signals",
        "start     2025-06-15T15:06:40",
        "rate (Hz)",
        "Measurement/Temperature_AB1",
        "degC",
        "time-stamped",
        "[channels.frame2]",
    ] {
        assert!(text.contains(w), "`{w}` not in:\n{text}");
    }
    let json: serde_json::Value = serde_json::from_str(&ins.to_json()).unwrap();
    assert_eq!(json["signals"][3]["rate_hz"], 2048.0);
    assert_eq!(json["suggestion"][4]["source"], "GPS/Speed");
}

#[test]
fn ties_and_unknown_units_are_left_to_the_user_with_the_reason() {
    let mut f = daq_file();
    // A second frame-1 sensor in another group, and an axle-box 2 signal in volts.
    f = f.with("Right/BF1_Z", Some("g"), tone(2048.0, 3.0, 1.0, 0.0));
    assert_eq!(f.infos[3].name, "Measurement/AB2_Z");
    f.infos[3].unit = Some("V".into());
    let ins = inspect_signals(&f, "daq.sig", &Config::default()).unwrap();
    let frame1 = ins
        .suggestion
        .iter()
        .find(|s| s.quantity == "frame1")
        .unwrap();
    assert!(frame1.source.is_none());
    assert_eq!(frame1.tied, ["Measurement/BF1_Z", "Right/BF1_Z"]);
    let toml = &ins.suggested_toml;
    assert!(toml.contains("# frame1: several signals read as it: Measurement/BF1_Z, Right/BF1_Z; fill in and uncomment:\n# [channels.frame1]"), "{toml}");
    assert!(
        toml.contains("# unit = \"...\"   # the file says \"V\""),
        "{toml}"
    );
    // The suggestion still parses; the read then says what is missing, one by one.
    let mut cfg = cfg_from(&ins);
    let e = assemble::read(&f, "daq.sig", &cfg, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"V\"") && e.contains("[channels.axle2]"), "{e}");
    cfg.channels.axle2.as_mut().unwrap().unit = Some("g".into());
    // A custom map that leaves frame1 out (the tie was not settled): frame1 is not recorded,
    // and the read says so and why.
    let rec = assemble::read(&f, "daq.sig", &cfg, false).unwrap();
    assert!(!rec.recorded.contains(bogieval::Channel::Frame1));
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("`frame1` is not recorded")
                && w.contains("no [channels.frame1] table")),
        "{:?}",
        rec.warnings
    );
    cfg.channels.frame1 = cfg.channels.frame2.clone();
    cfg.channels.frame1.as_mut().unwrap().source = "Right/BF1_Z".into();
    assert!(assemble::read(&f, "daq.sig", &cfg, false).is_ok());
}

#[test]
fn default_names_are_certain_and_fields_are_suggested() {
    let mut f = MemSignals::new();
    for n in ["axle1", "axle2", "frame1", "frame2"] {
        f = f.with(n, None, tone(1000.0, 2.0, 1.0, 0.0));
    }
    let ins = inspect_signals(&f, "d.sig", &Config::default()).unwrap();
    for s in &ins.suggestion[..4] {
        assert!(s.certain && s.reason.contains("default name"), "{s:?}");
    }
    assert!(ins.suggested_toml.contains("# speed: no signal reads as it by name; fill in and uncomment (or give a GPS log with --gps):"));
    // An IMU message: the vertical linear acceleration, not the rotation.
    let mut f = MemSignals::new();
    for (topic, path) in [
        ("/bogie/axlebox1/imu", "linear_acceleration.x"),
        ("/bogie/axlebox1/imu", "linear_acceleration.z"),
        ("/bogie/axlebox1/imu", "angular_velocity.z"),
        ("/gps/fix", "speed"),
    ] {
        f = f.with(topic, None, tone(400.0, 1.0, 1.0, 0.0));
        f.infos.last_mut().unwrap().field = Some(path.into());
    }
    let ins = inspect_signals(&f, "imu.sig", &Config::default()).unwrap();
    let a1 = &ins.suggestion[0];
    assert_eq!(
        (a1.source.as_deref(), a1.field.as_deref()),
        (Some("/bogie/axlebox1/imu"), Some("linear_acceleration.z"))
    );
    assert!(
        ins.suggested_toml
            .contains("field = \"linear_acceleration.z\"")
    );
    let sp = &ins.suggestion[4];
    assert_eq!(
        (sp.source.as_deref(), sp.field.as_deref()),
        (Some("/gps/fix"), Some("speed"))
    );
}

fn bogieval() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bogieval"))
}

/// A fixture exported as CSV with a DAQ's column names.
fn daq_csv(dir: &std::path::Path) -> (std::path::PathBuf, Truth) {
    let mut cfg = Config::default();
    for (k, n) in ["AB1_Z", "AB2_Z", "BF1_Z", "BF2_Z"].iter().enumerate() {
        match k {
            0 => cfg.channels.axle1_column = n.to_string(),
            1 => cfg.channels.axle2_column = n.to_string(),
            2 => cfg.channels.frame1_column = n.to_string(),
            _ => cfg.channels.frame2_column = n.to_string(),
        }
    }
    cfg.channels.speed_column = "GPS_Speed".into();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-45:117").unwrap(),
        seed: 4,
        effects: Effects::default(),
        ..FixtureOptions::default()
    };
    let path = dir.join("export.csv");
    let w = write_fixture(&cfg, &o, &path, &WriteOptions::default()).unwrap();
    (path, w.truth)
}

#[test]
fn a_csv_export_reads_through_the_suggested_map_as_through_its_columns() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = daq_csv(dir.path());
    let ins = inspect_path(&path, &Config::default()).unwrap();
    assert!(ins.format.starts_with("CSV"), "{}", ins.format);
    assert_eq!(ins.signals.len(), 5);
    assert_eq!(ins.signals[0].name, "AB1_Z");
    // The CSV reader puts the rows on the time column's grid itself and hands over blocks.
    assert_eq!(ins.signals[0].timing, "uniform");
    assert!(ins.properties.iter().any(|p| p.key == "time column"));
    assert!((ins.signals[0].rate_hz.unwrap() - 2048.0).abs() < 1e-6);
    assert!(ins.start_utc.is_none());
    let cfg = cfg_from(&ins);
    let via_map = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
    // The same file through bogieval's own CSV reader, columns named by the shorthand keys.
    let mut legacy = Config::default();
    legacy.channels.axle1_column = "AB1_Z".into();
    legacy.channels.axle2_column = "AB2_Z".into();
    legacy.channels.frame1_column = "BF1_Z".into();
    legacy.channels.frame2_column = "BF2_Z".into();
    legacy.channels.speed_column = "GPS_Speed".into();
    let own = read_recording(&path, &legacy, &ReadOptions::default()).unwrap();
    assert_eq!(via_map.sample_rate_hz, own.sample_rate_hz);
    for c in CHANNELS {
        assert_eq!(via_map.accel.get(c), own.accel.get(c), "{c}");
    }
    assert_eq!(via_map.speed, own.speed);
    assert_eq!(via_map.flags, own.flags);
}

#[test]
fn inspect_then_sequences_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (path, truth) = daq_csv(dir.path());
    let out = bogieval().arg("inspect").arg(&path).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("AB1_Z") && text.contains("[channels.axle1]"),
        "{text}"
    );
    let json = bogieval()
        .args(["inspect", "--format", "json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(json.status.success());
    let ins: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let toml = ins["suggested_toml"].as_str().unwrap();
    let cfg_path = dir.path().join("map.toml");
    std::fs::write(&cfg_path, toml).unwrap();
    let seq = bogieval()
        .arg("--config")
        .arg(&cfg_path)
        .args(["sequences", "--format", "json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        seq.status.success(),
        "{}",
        String::from_utf8_lossy(&seq.stderr)
    );
    let listing: serde_json::Value = serde_json::from_slice(&seq.stdout).unwrap();
    let seqs = listing["sequences"].as_array().unwrap();
    let want: Vec<_> = truth
        .stretches
        .iter()
        .flat_map(|s| s.windows.iter())
        .collect();
    assert_eq!(seqs.len(), want.len());
    assert!(!seqs.is_empty());
    for (s, w) in seqs.iter().zip(want) {
        for c in CHANNELS {
            let a = s["rms"][c.name()].as_f64().unwrap();
            let b = *w.rms_mps2.get(c);
            assert!((a - b).abs() < 2e-3 * b, "{c}: {a} against {b}");
        }
    }
    // A file bogieval does not read: exit 2 with the formats it knows.
    let junk = dir.path().join("x.bin");
    std::fs::write(&junk, b"\x00\x01 not a recording").unwrap();
    let bad = bogieval().arg("inspect").arg(&junk).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(
        e.contains("unknown format") && e.contains("MCAP") && e.contains("CSV"),
        "{e}"
    );
}

#[test]
fn our_mcap_layout_is_inspected_topic_by_topic() {
    let path = std::path::Path::new("tests/data/mcap/chunked_zstd.mcap");
    let ins = inspect_path(path, &Config::default()).unwrap();
    assert_eq!(ins.format, "MCAP");
    let names: Vec<&str> = ins.signals.iter().map(|s| s.name.as_str()).collect();
    for t in [
        "/accel/axle1",
        "/accel/axle2",
        "/accel/frame1",
        "/accel/frame2",
        "/gps/speed",
    ] {
        assert!(names.contains(&t), "{names:?}");
    }
    let a1 = ins
        .signals
        .iter()
        .find(|s| s.name == "/accel/axle1")
        .unwrap();
    assert_eq!(a1.rate_hz, Some(2048.0));
    assert!(a1.samples > 0 && a1.min.is_some());
    assert!(
        ins.suggestion.iter().all(|s| s.certain),
        "{:?}",
        ins.suggestion
    );
    // The suggestion reads the file as the defaults do.
    let cfg = cfg_from(&ins);
    let a = read_recording(path, &cfg, &ReadOptions::default()).unwrap();
    let b = read_recording(path, &Config::default(), &ReadOptions::default()).unwrap();
    assert_eq!(a.accel.axle1, b.accel.axle1);
    assert_eq!(a.speed, b.speed);
}

#[test]
fn our_mcap_layout_under_other_topic_names_reads_through_the_tables() {
    use bogieval::ingest::mcap::{self as imcap, McapWriteOptions};
    let cfg = Config::default();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-45:117").unwrap(),
        seed: 2,
        effects: Effects::default(),
        ..FixtureOptions::default()
    };
    let g = bogieval::fixture::generate::generate(&cfg, &o, "t").unwrap();
    let mut topics = cfg.channels.clone();
    topics.axle1_topic = "/bogie/ab1".into();
    topics.axle2_topic = "/bogie/ab2".into();
    topics.frame1_topic = "/bogie/bf1".into();
    topics.frame2_topic = "/bogie/bf2".into();
    topics.speed_topic = "/gnss/speed".into();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("renamed.mcap");
    let mut file = std::fs::File::create(&path).unwrap();
    let w = McapWriteOptions {
        channels: topics.clone(),
        ..McapWriteOptions::default()
    };
    imcap::write(&g.recording, &mut file, &w).unwrap();
    drop(file);
    // The default topics are not there; the suggestion finds the renamed ones.
    let e = read_recording(&path, &cfg, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/accel/axle1"), "{e}");
    let ins = inspect_path(&path, &cfg).unwrap();
    let mut mapped = cfg_from(&ins);
    let rec = read_recording(&path, &mapped, &ReadOptions::default()).unwrap();
    let mut shorthand = cfg.clone();
    shorthand.channels = topics;
    let want = read_recording(&path, &shorthand, &ReadOptions::default()).unwrap();
    assert_eq!(rec.accel, want.accel);
    assert_eq!(rec.speed, want.speed);
    // A unit and a sign in a table apply to the JSON blocks too, streamed or not.
    let t = mapped.channels.axle1.as_mut().unwrap();
    t.unit = Some("g".into());
    t.sign = -1.0;
    let rec = read_recording(&path, &mapped, &ReadOptions::default()).unwrap();
    for (a, b) in rec.accel.axle1.iter().zip(&want.accel.axle1).take(1000) {
        assert_eq!(*a, (f64::from(*b) * -9.80665) as f32);
    }
    assert_eq!(rec.accel.axle2, want.accel.axle2);
    let whole = bogieval::pipeline::measure(&rec, &mapped).unwrap();
    let (streamed, _, _) =
        bogieval::pipeline::measure_path(&path, &mapped, &ReadOptions::default()).expect("streams");
    assert!(!whole.sequences.is_empty());
    assert_eq!(streamed.sequences, whole.sequences);
}

/// A TDMS file whose `Types/...` channels have no `wf_start_time` beside accelerations that
/// have one: the file's start and duration are the accelerations' (2 s, not the 56 years back
/// to 1970 that placing the others at the epoch gave), the others say "no start time".
#[test]
fn signals_without_a_start_time_are_shown_apart_not_at_the_epoch() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats");
    let ins = inspect_path(&dir.join("hand_bigendian.tdms"), &Config::default()).unwrap();
    assert_eq!(
        ins.start_utc.as_deref(),
        Some("2026-05-04T08:00:00.000000Z")
    );
    let d = ins.duration_s.unwrap();
    assert!((d - 4095.0 / 2048.0).abs() < 1e-6, "{d}");
    let mut without = 0;
    for g in &ins.signals {
        if g.name.starts_with("Types/") {
            assert!(g.no_start_time && g.start_s.is_none(), "{g:?}");
            // What is known of it still is.
            assert_eq!((g.samples, g.duration_s), (5, Some(2.0)), "{}", g.name);
            without += 1;
        } else {
            assert!(!g.no_start_time && g.start_s == Some(0.0), "{g:?}");
        }
    }
    assert_eq!(without, 10);
    assert!(
        ins.warnings
            .iter()
            .any(|w| w.contains("`Types/i8` and 9 more carry no start time")),
        "{:?}",
        ins.warnings
    );
    let text = ins.to_text();
    assert!(text.contains("duration  2.000 s"), "{text}");
    let row = text.lines().find(|l| l.starts_with("Types/u8 ")).unwrap();
    assert!(
        row.contains("no start time") && !row.contains("-17"),
        "{row}"
    );
    let json: serde_json::Value = serde_json::from_str(&ins.to_json()).unwrap();
    let u8_row = &json["signals"][6];
    assert_eq!(u8_row["name"], "Types/u8");
    assert_eq!(u8_row["no_start_time"], true);
    assert!(u8_row["start_s"].is_null());
    assert_eq!(json["signals"][0]["no_start_time"], false);

    // When no signal has a start time, all are timed from the first sample, as before.
    let mut f = daq_file();
    f.start_ns = None;
    for i in &mut f.infos {
        i.start_unknown = true;
    }
    let ins = inspect_signals(&f, "daq.sig", &Config::default()).unwrap();
    assert!(
        ins.signals
            .iter()
            .all(|g| !g.no_start_time && g.start_s == Some(0.0))
    );
    assert!((ins.duration_s.unwrap() - 2.9995).abs() < 1e-3);
}

/// The committed test files of every format (tests/data/formats, written by the formats' own
/// writers) whose names and unit metadata say what each signal is: `inspect`'s suggestion for
/// each, as it is, reads the file into the source recording's sequences and RMS. Left out, as
/// no suggestion can read them without edits (`expected_mcap.json` says how each was written):
/// - `protobuf.mcap`: its frames are stored in g with no unit anywhere (protobuf carries none,
///   the names are `/sensors/frame1` `samples`), and frame2 upside down; its speed, in knots,
///   is read right through the unit its name gives (see the next test);
/// - `ros2_blocks.mcap`: axle1 is stored upside down (a `sign` nothing in the file gives), and
///   the speed `/gps/speed` `data` is in m/s with no unit in the file or the name;
/// - `ros2_imu.mcap`: only axle1 (upside down) and frame1, and the speed `twist.linear.x` in
///   m/s with no unit in the file or the name.
#[test]
fn the_suggested_map_of_each_format_test_file_reads_it_without_edits() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats");
    let cfg = Config::default();
    let read = |name: &str, cfg: &Config| {
        let rec = read_recording(&dir.join(name), cfg, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        bogieval::pipeline::measure(&rec, cfg).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let want = read("source.mcap", &cfg);
    assert_eq!(want.sequences.len(), 2);
    for name in [
        "npt_segments.tdms",
        "mdf_plain.mf4",
        "mdf_dz.mf4",
        "json_other.mcap",
        "csv_diadem.csv",
        "csv_catman.csv",
        "csv_iso.csv",
    ] {
        let ins = inspect_path(&dir.join(name), &cfg).unwrap_or_else(|e| panic!("{name}: {e}"));
        for s in &ins.suggestion {
            assert!(
                s.signal.is_some() && s.tied.is_empty(),
                "{name}: nothing suggested for {}:\n{}",
                s.quantity,
                ins.suggested_toml
            );
        }
        let got = read(name, &cfg_from(&ins));
        assert_eq!(got.sequences.len(), want.sequences.len(), "{name}");
        for (a, b) in got.sequences.iter().zip(&want.sequences) {
            assert_eq!(a.t_start_s, b.t_start_s, "{name}");
            for c in CHANNELS {
                let (x, y) = (*a.rms.get(c), *b.rms.get(c));
                // f32 storage, g and mg conversions and the exporters' decimals: 1e-6
                assert!((x - y).abs() <= 1e-6 * y, "{name} {c}: {x} against {y}");
            }
        }
    }
}

/// `protobuf.mcap`'s speed is `/gnss` `ground.speed_knots`, with no unit in the file: the
/// suggestion takes knots from the name, so the speed reads as the source's (117 km/h, not
/// the 63 the values are in knots). Its axle-boxes read as the source's; its frames, stored in
/// g with nothing that says so, read 1/9.80665 of them (why the file cannot join the test
/// above).
#[test]
fn a_unit_in_a_field_name_reads_protobufs_speed_in_knots() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats");
    let path = dir.join("protobuf.mcap");
    let ins = inspect_path(&path, &Config::default()).unwrap();
    let speed = ins
        .suggestion
        .iter()
        .find(|s| s.quantity == "speed")
        .unwrap();
    assert_eq!(
        (speed.field.as_deref(), speed.unit_from_name),
        (Some("ground.speed_knots"), Some("knots"))
    );
    assert!(
        ins.suggested_toml
            .contains("unit from the name: knots (a guess; the file gives none)"),
        "{}",
        ins.suggested_toml
    );
    let cfg = cfg_from(&ins);
    let got = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
    let want = read_recording(
        &dir.join("source.mcap"),
        &Config::default(),
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(got.speed.len(), want.speed.len());
    for (a, b) in got.speed.iter().zip(&want.speed) {
        // knots in f64 and back: rounding only.
        assert!(
            (a.speed_kmh - b.speed_kmh).abs() <= 1e-9 * b.speed_kmh,
            "{a:?} against {b:?}"
        );
    }
    assert!(
        want.speed
            .iter()
            .all(|s| (s.speed_kmh - 117.0).abs() < 1e-9)
    );
    let (m_got, m_want) = (
        bogieval::pipeline::measure(&got, &cfg).unwrap(),
        bogieval::pipeline::measure(&want, &Config::default()).unwrap(),
    );
    assert_eq!(m_got.sequences.len(), m_want.sequences.len());
    assert!(!m_want.sequences.is_empty());
    for (a, b) in m_got.sequences.iter().zip(&m_want.sequences) {
        assert_eq!(a.t_start_s, b.t_start_s);
        for c in CHANNELS {
            let (x, y) = (*a.rms.get(c), *b.rms.get(c));
            let y = if c.is_axle() { y } else { y / 9.80665 };
            assert!((x - y).abs() <= 1e-6 * y, "{c}: {x} against {y}");
        }
    }
}
