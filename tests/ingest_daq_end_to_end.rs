//! The TDMS and MDF4 test files give the same sequences and RMS as the MCAP recording they
//! were made from (tests/data/formats/generate_daq.py).
//!
//! `through_the_library` runs now: it puts the signals a reader delivers onto a `Recording` by
//! the plainest route (one rate, contiguous blocks, `g` times 9.80665, the first acceleration
//! sample as t = 0) and measures it with `pipeline::measure`, next to the MCAP original.
//! `through_the_cli` runs `bogieval sequences` on the files with a `[channels]` map, through
//! the format registry and the assembler, the route a user's file takes.

mod daq_support;

use bogieval::ingest::mdf4::Mdf4File;
use bogieval::ingest::source::SignalFile;
use bogieval::ingest::tdms::TdmsFile;
use bogieval::recording::SpeedSample;
use bogieval::{Config, PerChannel, Recording};
use daq_support::{Keep, dir};

/// The files that hold the whole source recording, and their channel names (axle1, axle2,
/// frame1, frame2, speed).
const FILES: [(&str, [&str; 5]); 3] = [
    (
        "npt_segments.tdms",
        [
            "Accelerations/AB1_Z",
            "Accelerations/AB2_Z",
            "Accelerations/FR1_Z",
            "Accelerations/FR2_Z",
            "GPS/Speed",
        ],
    ),
    (
        "mdf_plain.mf4",
        ["AB1_Z", "AB2_Z", "FR1_Z", "FR2_Z", "Speed"],
    ),
    ("mdf_dz.mf4", ["AB1_Z", "AB2_Z", "FR1_Z", "FR2_Z", "Speed"]),
];

fn open<'a>(name: &str, bytes: &'a [u8]) -> Box<dyn SignalFile + 'a> {
    if name.ends_with(".tdms") {
        Box::new(TdmsFile::open(bytes, name).unwrap())
    } else {
        Box::new(Mdf4File::open(bytes, name).unwrap())
    }
}

/// The plainest assembly: every acceleration a contiguous run of blocks at one rate.
fn recording(file: &dyn SignalFile, names: &[&str; 5]) -> Recording {
    let idx: Vec<usize> = names
        .iter()
        .map(|n| file.signals().iter().position(|s| s.name == *n).unwrap())
        .collect();
    let mut keep = Keep::default();
    let end = file.read(&idx, &mut keep).unwrap();
    assert_eq!(end.damage, None);
    let factor = |k: usize| match file.signals()[idx[k]].unit.as_deref() {
        Some("g") => 9.80665,
        Some("m/s^2") | Some("km/h") => 1.0,
        u => panic!("unit {u:?}"),
    };
    let (t_accel, _) = keep.series(0);
    let t0 = t_accel[0];
    let rate = file.signals()[idx[0]].rate_hz.unwrap();
    let accel = PerChannel::from_fn(|c| {
        let k = c.index();
        let (t, v) = keep.series(k);
        assert_eq!(t[0], t0, "{}", names[k]);
        v.iter().map(|x| (x * factor(k)) as f32).collect()
    });
    let (t, v) = keep.series(4);
    Recording {
        source: "daq".into(),
        sample_rate_hz: rate,
        t0_abs_ns: t0 as u64,
        accel,
        speed: t
            .iter()
            .zip(&v)
            .map(|(&t, &s)| SpeedSample {
                t_s: (t - t0) as f64 / 1e9,
                speed_kmh: s,
            })
            .collect(),
        ..Default::default()
    }
}

#[test]
fn through_the_library() {
    let cfg = Config::default();
    let src = std::fs::read(dir().join("source.mcap")).unwrap();
    let original = bogieval::ingest::mcap::read(&src, "source.mcap", &cfg.channels, false).unwrap();
    let want = bogieval::pipeline::measure(&original, &cfg).unwrap();
    assert_eq!(want.sequences.len(), 2, "the source has two 20 s sequences");
    for (name, names) in FILES {
        let bytes = std::fs::read(dir().join(name)).unwrap();
        let file = open(name, &bytes);
        let rec = recording(file.as_ref(), &names);
        assert_eq!(rec.len(), original.len(), "{name}");
        let got = bogieval::pipeline::measure(&rec, &cfg).unwrap();
        assert_eq!(got.sequences.len(), want.sequences.len(), "{name}");
        for (a, b) in got.sequences.iter().zip(&want.sequences) {
            assert_eq!(a.t_start_s, b.t_start_s, "{name}");
            assert!((a.speed_kmh - b.speed_kmh).abs() < 1e-9, "{name}");
            for c in bogieval::CHANNELS {
                let (x, y) = (*a.rms.get(c), *b.rms.get(c));
                // f32 storage (and the g conversion) leave about 1e-7 relative
                assert!((x - y).abs() <= 2e-6 * y, "{name} {c:?}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn through_the_cli() {
    let bin = env!("CARGO_BIN_EXE_bogieval");
    let run = |file: &std::path::Path, cfg: Option<&std::path::Path>| -> serde_json::Value {
        let mut cmd = std::process::Command::new(bin);
        cmd.arg("sequences").arg(file).args(["--format", "json"]);
        if let Some(c) = cfg {
            cmd.arg("--config").arg(c);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let want = run(&dir().join("source.mcap"), None);
    let tmp = tempfile::tempdir().unwrap();
    for (name, names) in FILES {
        let cfg = tmp.path().join(format!("{name}.toml"));
        let keys = ["axle1", "axle2", "frame1", "frame2", "speed"];
        let map: String = keys
            .iter()
            .zip(names)
            .map(|(k, n)| format!("[channels.{k}]\nsource = \"{n}\"\n"))
            .collect();
        std::fs::write(&cfg, map).unwrap();
        let got = run(&dir().join(name), Some(&cfg));
        let (a, b) = (
            got["sequences"].as_array().unwrap(),
            want["sequences"].as_array().unwrap(),
        );
        assert_eq!(a.len(), b.len(), "{name}");
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x["t_start_s"], y["t_start_s"], "{name}");
            for c in ["axle1", "axle2", "frame1", "frame2"] {
                let (p, q) = (x["rms"][c].as_f64().unwrap(), y["rms"][c].as_f64().unwrap());
                assert!((p - q).abs() <= 2e-6 * q, "{name} {c}: {p} vs {q}");
            }
        }
    }
}

/// `bogieval sequences` on a cut file says where it was cut once, whatever the format (the
/// reader's warning and the pipeline's used to say it twice; a cut MCAP of named signals,
/// three times, one with the file named twice): a TDMS cut at 60 %, the committed cut MCAP
/// fixture and a cut MCAP of JSON signals, in the table and in JSON.
#[test]
fn a_cut_file_is_warned_about_once() {
    let bin = env!("CARGO_BIN_EXE_bogieval");
    let tmp = tempfile::tempdir().unwrap();
    let cut = |name: &str, out: &str| {
        let b = std::fs::read(dir().join(name)).unwrap();
        let p = tmp.path().join(out);
        std::fs::write(&p, &b[..b.len() * 6 / 10]).unwrap();
        p
    };
    let map = |pairs: &[(&str, &str, Option<&str>)]| -> String {
        pairs
            .iter()
            .map(|(k, n, f)| {
                let field = f.map(|f| format!("field = \"{f}\"\n")).unwrap_or_default();
                format!("[channels.{k}]\nsource = \"{n}\"\n{field}")
            })
            .collect()
    };
    let keys = ["axle1", "axle2", "frame1", "frame2", "speed"];
    let tdms: Vec<_> = keys
        .iter()
        .zip(FILES[0].1)
        .map(|(k, n)| (*k, n, None))
        .collect();
    let json_topics = [
        "/rig/axle1",
        "/rig/axle2",
        "/rig/frame1",
        "/rig/frame2",
        "/rig/gnss",
    ];
    let json_fields = ["accel.z", "values", "values", "values", "gnss.speed_kmh"];
    let json: Vec<_> = keys
        .iter()
        .zip(json_topics.iter().zip(json_fields))
        .map(|(k, (n, f))| (*k, *n, Some(f)))
        .collect();
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/truncated-0.6.mcap");
    let cases = [
        (cut("npt_segments.tdms", "cut.tdms"), Some(map(&tdms))),
        (fixture, None),
        (cut("json_other.mcap", "cut-json.mcap"), Some(map(&json))),
    ];
    for (file, config) in &cases {
        let name = file.file_name().unwrap().to_str().unwrap();
        for format in ["table", "json"] {
            let mut cmd = std::process::Command::new(bin);
            if let Some(c) = config {
                let p = tmp.path().join(format!("{name}.toml"));
                std::fs::write(&p, c).unwrap();
                cmd.arg("--config").arg(p);
            }
            let out = cmd
                .arg("sequences")
                .arg(file)
                .args(["--format", format])
                .output()
                .unwrap();
            let (so, se) = (
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr),
            );
            assert!(out.status.success(), "{name}: {se}");
            // The table prints the warnings; JSON carries them and stderr repeats them.
            let said: Vec<String> = if format == "table" {
                so.lines().chain(se.lines()).map(String::from).collect()
            } else {
                let v: serde_json::Value = serde_json::from_str(&so).unwrap();
                let listed = v["warnings"].as_array().unwrap().len();
                assert_eq!(
                    se.lines().filter(|l| l.starts_with("warning: ")).count(),
                    listed,
                    "{name}: {se}"
                );
                se.lines().map(String::from).collect()
            };
            let damage: Vec<&String> = said.iter().filter(|l| l.contains("at byte")).collect();
            assert_eq!(damage.len(), 1, "{name} ({format}): {said:#?}");
            assert!(damage[0].contains("read up to t ="), "{}", damage[0]);
            for l in &said {
                assert!(l.matches(name).count() <= 1, "{name} named twice: {l}");
            }
        }
    }
}
