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
