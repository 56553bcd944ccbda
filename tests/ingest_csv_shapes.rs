//! CSV files in the shapes data acquisition software exports (`tests/data/formats/csv_*.csv`,
//! written by `generate_csv.py` from `source.mcap` with Python's own formatting): a DIAdem-like
//! header + units row with decimal commas in Windows-1252, a catman/Dewesoft-like block of
//! metadata lines over a header without a time column, and ISO timestamps. Each, read through
//! its map, holds the source's samples (to the decimals it was written with) and gives the
//! source's sequences and RMS, streamed and whole.

use bogieval::Config;
use bogieval::channel::CHANNELS;
use bogieval::ingest::inspect::inspect_path;
use bogieval::ingest::{ReadOptions, read_recording};
use bogieval::pipeline::{measure, measure_path};
use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats")
}

fn expected() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join("expected_csv.json")).unwrap())
        .unwrap()
}

fn map_of(name: &str) -> Config {
    let p = dir().join(name.replace(".csv", ".toml"));
    Config::load_or_default(Some(&p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const TOPICS: [&str; 4] = [
    "/accel/axle1",
    "/accel/axle2",
    "/accel/frame1",
    "/accel/frame2",
];

#[test]
fn every_shape_holds_the_source_and_gives_its_sequences() {
    let ex = expected();
    let src_path = dir().join("source.mcap");
    let cfg0 = Config::default();
    let src = read_recording(&src_path, &cfg0, &ReadOptions::default()).unwrap();
    let m0 = measure(&src, &cfg0).unwrap();
    assert_eq!(m0.sequences.len(), 2, "the source's two 20 s sequences");
    assert_eq!(src.len(), ex["samples"].as_u64().unwrap() as usize);
    for (name, e) in ex["files"].as_object().unwrap() {
        let cfg = map_of(name);
        let path = dir().join(name);
        let rec = read_recording(&path, &cfg, &ReadOptions::default())
            .unwrap_or_else(|err| panic!("{name}: {err}"));
        assert_eq!(rec.sample_rate_hz, 2048.0, "{name}");
        assert_eq!(rec.len(), src.len(), "{name}");
        assert!(rec.flags.is_empty(), "{name}: {:?}", rec.flags);
        // Each column against the source: the written decimals' half step, in m/s^2.
        for (k, c) in CHANNELS.into_iter().enumerate() {
            let col = e["columns"]
                .as_object()
                .unwrap()
                .values()
                .find(|v| v[0] == TOPICS[k])
                .unwrap();
            let (scale, step) = (col[1].as_f64().unwrap(), col[2].as_f64().unwrap());
            let tol = step / scale * 1.001 + 1e-6;
            let worst = rec
                .accel
                .get(c)
                .iter()
                .zip(src.accel.get(c))
                .map(|(a, b)| (a - b).abs() as f64)
                .fold(0.0, f64::max);
            assert!(worst <= tol, "{name} {c}: worst {worst} > {tol}");
        }
        assert_eq!(rec.speed.len(), src.speed.len(), "{name}: 1 Hz GPS");
        for (a, b) in rec.speed.iter().zip(&src.speed) {
            assert!(
                (a.t_s - b.t_s).abs() < 1e-6 && (a.speed_kmh - b.speed_kmh).abs() < 1e-4,
                "{name}: {a:?} {b:?}"
            );
        }
        if let Some(start) = e.get("start_utc") {
            let ins = inspect_path(&path, &cfg).unwrap();
            assert_eq!(ins.start_utc.as_deref(), start.as_str(), "{name}");
        }
        let m = measure(&rec, &cfg).unwrap();
        let (streamed, _, _) = measure_path(&path, &cfg, &ReadOptions::default())
            .unwrap_or_else(|| panic!("{name}: not streamed"));
        for mm in [&m, &streamed] {
            assert_eq!(mm.sequences.len(), m0.sequences.len(), "{name}");
            for (s, s0) in mm.sequences.iter().zip(&m0.sequences) {
                assert_eq!(
                    (s.t_start_s, s.speed_kmh),
                    (s0.t_start_s, s0.speed_kmh),
                    "{name}"
                );
                for c in CHANNELS {
                    let dev = (s.rms.get(c) - s0.rms.get(c)).abs() / s0.rms.get(c);
                    assert!(dev < 1e-6, "{name} {c} at {} s: {dev:e}", s.t_start_s);
                }
            }
        }
        for (s, w) in m.sequences.iter().zip(&streamed.sequences) {
            assert_eq!(s.rms, w.rms, "{name}: streamed = whole");
        }
        println!("{name}: {} sequences as the source", m.sequences.len());
    }
}

#[test]
fn inspect_keeps_the_metadata_and_suggests_a_map_that_reads_the_file() {
    let path = dir().join("csv_catman.csv");
    let ins = inspect_path(&path, &Config::default()).unwrap();
    let get = |k: &str| {
        ins.properties
            .iter()
            .find(|p| p.key == k)
            .map(|p| p.value.as_str())
    };
    assert_eq!(get("Test"), Some("Minden-Deutz bogie, run 7"));
    assert_eq!(get("Start"), Some("2026-05-04 08:00:00"));
    assert!(
        get("sample rate")
            .unwrap()
            .contains("2048 Hz, from the metadata `Sample rate`")
    );
    assert_eq!(ins.signals.len(), 5);
    assert_eq!(ins.signals[2].unit.as_deref(), Some("[mg]"));
    // The speed column is sparse: 50 fixes, not a sample per row.
    assert_eq!(ins.signals[4].samples, 50);
    let rec = read_recording(&path, &map_of("csv_catman.csv"), &ReadOptions::default()).unwrap();
    assert_eq!(rec.len(), 102_400);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("`Test` = `Minden-Deutz bogie, run 7`")),
        "the metadata goes to the report's input table: {:?}",
        rec.warnings
    );
    // The DIAdem-like export's names are plain enough for the suggested map to read it.
    let path = dir().join("csv_diadem.csv");
    let ins = inspect_path(&path, &Config::default()).unwrap();
    let cfg = Config::from_toml_str(&ins.suggested_toml, "suggested")
        .unwrap_or_else(|e| panic!("{e}\n{}", ins.suggested_toml));
    let rec = read_recording(&path, &cfg, &ReadOptions::default()).unwrap();
    let want = read_recording(&path, &map_of("csv_diadem.csv"), &ReadOptions::default()).unwrap();
    assert_eq!(rec.accel, want.accel);
    assert_eq!(rec.speed, want.speed);
}

/// A CSV at a rate that is not a whole number of Hz (5120/3 Hz), its times as our writer
/// gives them and rounded to the microsecond as exporters do: streamed (not read whole first),
/// with the MCAP twin's sequences and RMS.
#[test]
fn a_rate_that_is_not_whole_streams_with_the_twins_sequences() {
    use bogieval::fixture::make::{WriteOptions, write_fixture};
    use bogieval::fixture::{Effects, FixtureOptions, SpeedProfile};
    let fs = 5120.0 / 3.0;
    let mut cfg = Config::default();
    cfg.simulation.output_rate_hz = fs;
    cfg.simulation.internal_rate_hz = fs * (16384.0 / fs).ceil();
    let o = FixtureOptions {
        profile: SpeedProfile::parse("0-45:117").unwrap(),
        seed: 11,
        effects: Effects::default(),
        ..FixtureOptions::default()
    };
    let tmp = tempfile::tempdir().unwrap();
    let mcap = tmp.path().join("twin.mcap");
    let csv = tmp.path().join("twin-csv.csv");
    write_fixture(&cfg, &o, &mcap, &WriteOptions::default()).unwrap();
    write_fixture(&cfg, &o, &csv, &WriteOptions::default()).unwrap();
    // The same rows, times to the microsecond.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut us = String::new();
    for (i, line) in text.lines().enumerate() {
        match line.split_once(',') {
            Some((t, rest)) if i > 0 => {
                us.push_str(&format!("{:.6},{rest}\n", t.parse::<f64>().unwrap()))
            }
            _ => us.push_str(&format!("{line}\n")),
        }
    }
    let csv_us = tmp.path().join("twin-us.csv");
    std::fs::write(&csv_us, us).unwrap();
    let ro = ReadOptions::default();
    let m0 = measure(&read_recording(&mcap, &cfg, &ro).unwrap(), &cfg).unwrap();
    assert_eq!(m0.sequences.len(), 2);
    for path in [&csv, &csv_us] {
        let (m, _, _) = measure_path(path, &cfg, &ro).expect("streamed");
        assert!(
            (m.sample_rate_hz - fs).abs() < 1e-6 * fs,
            "{}",
            m.sample_rate_hz
        );
        assert_eq!(m.sequences.len(), m0.sequences.len());
        for (s, s0) in m.sequences.iter().zip(&m0.sequences) {
            assert!((s.t_start_s - s0.t_start_s).abs() < 1e-3);
            for c in CHANNELS {
                let dev = (s.rms.get(c) - s0.rms.get(c)).abs() / s0.rms.get(c);
                assert!(dev < 1e-5, "{} {c}: {dev:e}", path.display());
            }
        }
    }
}

/// Each shape cut in the middle of a row (a logger or an export that stopped) gives the rows
/// before the cut, the first sequence as the source's, and the damage with the line and byte;
/// `--strict` refuses it. An intact last row without a line end is no damage.
#[test]
fn a_shape_cut_in_a_row_is_read_up_to_the_cut() {
    let cfg0 = Config::default();
    let src = read_recording(&dir().join("source.mcap"), &cfg0, &ReadOptions::default()).unwrap();
    let m0 = measure(&src, &cfg0).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    for name in ["csv_diadem.csv", "csv_catman.csv", "csv_iso.csv"] {
        let cfg = map_of(name);
        let bytes = std::fs::read(dir().join(name)).unwrap();
        // 60 % of the file, then into the middle of that row: after its second delimiter.
        let mut cut = bytes.len() * 6 / 10;
        while bytes[cut] != b'\n' {
            cut += 1;
        }
        let delims = |b: &u8| matches!(b, b';' | b'\t' | b',');
        let row = &bytes[cut + 1..];
        let second = row
            .iter()
            .enumerate()
            .filter(|(_, b)| delims(b))
            .nth(1)
            .unwrap()
            .0;
        let cut = cut + 1 + second + 2;
        let path = tmp.path().join(name);
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let line = bytes[..cut].iter().filter(|&&b| b == b'\n').count() + 1;
        let rec = read_recording(&path, &cfg, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let d = rec
            .damage
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: no damage"));
        let row_start = bytes[..cut].iter().rposition(|&b| b == b'\n').unwrap() + 1;
        assert_eq!(d.byte_offset, row_start as u64, "{name}");
        assert!(
            d.message.contains(&format!("line {line}, the last")),
            "{name}: {}",
            d.message
        );
        assert!(
            (29.0..31.0).contains(&d.last_good_t_s),
            "{name}: {}",
            d.last_good_t_s
        );
        assert!(
            rec.warnings.iter().any(|w| w.contains("cut short")),
            "{name}: {:?}",
            rec.warnings
        );
        let m = measure(&rec, &cfg).unwrap();
        assert_eq!(m.sequences.len(), 1, "{name}");
        assert_eq!(
            m.sequences[0].t_start_s, m0.sequences[0].t_start_s,
            "{name}"
        );
        for c in CHANNELS {
            let (a, b) = (*m.sequences[0].rms.get(c), *m0.sequences[0].rms.get(c));
            assert!((a - b).abs() <= 1e-6 * b, "{name} {c}: {a} against {b}");
        }
        let (streamed, _, _) = measure_path(&path, &cfg, &ReadOptions::default())
            .unwrap_or_else(|| panic!("{name}: not streamed"));
        assert_eq!(streamed.sequences, m.sequences, "{name}");
        let strict = ReadOptions {
            strict: true,
            ..ReadOptions::default()
        };
        let e = read_recording(&path, &cfg, &strict)
            .expect_err(name)
            .to_string();
        assert!(
            e.contains("strict") && e.contains(&format!("line {line}")),
            "{name}: {e}"
        );
        // The same file with that row complete but no line end after it is intact.
        let end = cut
            + bytes[cut..]
                .iter()
                .position(|&b| b == b'\n' || b == b'\r')
                .unwrap();
        std::fs::write(&path, &bytes[..end]).unwrap();
        let rec = read_recording(&path, &cfg, &strict).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(rec.damage.is_none(), "{name}");
    }
}
