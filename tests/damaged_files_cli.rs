//! Damaged copies of every format's test files (MCAP of JSON blocks, JSON of another layout,
//! ROS 2 and protobuf; TDMS; MDF4; MAT; CSV), run through the real binary: `inspect`, `sequences`
//! and `validate` must end with exit code 0, 1, 2 or 3, never a panic, an abort (a signal) or
//! a hang, and a refusal (exit 2, bad input) names the file.
//!
//! The copies are made here from the committed files: 16 bytes overwritten with 0xFF or 0x00
//! across the header and the first records (for MCAP at every field of the first records and
//! of the first chunk's header: a chunk header of 0xFF made mcap's `MessageStream` reserve
//! 257 TB and abort), at points spread over the file, and the file cut at many lengths.
//! `BOGIEVAL_DAMAGE_SWEEP=full` adds every 4th byte of the first 600 and 60 points across the
//! file (minutes; run by hand after a reader change).
//!
//! Each child runs under a watchdog, as in `bad_inputs.rs`: one still running after
//! `watchdog::WATCHDOG_S` is killed and the case fails as a hang (a hang check, not a speed test).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The binary run under a watchdog: a child still running after `WATCHDOG_S` is taken as hung.
#[path = "support/watchdog.rs"]
mod watchdog;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats")
}

use watchdog::Out;

/// Run the binary in `cwd` with `args` under the watchdog.
fn run(cwd: &Path, args: &[&str]) -> Out {
    watchdog::run_in(cwd, args)
}

/// The map that reads a committed file: its `.toml` beside it (the CSV files), else the map
/// `inspect` suggests for the intact file.
fn map_for(name: &str, tmp: &Path) -> PathBuf {
    let committed = dir().join(name).with_extension("toml");
    if committed.exists() {
        return committed;
    }
    let file = dir().join(name);
    let out = run(tmp, &["inspect", file.to_str().unwrap()]);
    assert_eq!(out.code, 0, "inspect {name}: {}", out.stderr);
    let at = out
        .stdout
        .find("# Suggested channel map")
        .unwrap_or_else(|| panic!("inspect {name} suggests no map:\n{}", out.stdout));
    let p = tmp.join(format!("{name}.toml"));
    std::fs::write(&p, &out.stdout[at..]).unwrap();
    p
}

/// Byte offsets of the first `n` records of an MCAP file (after the magic), and of every field
/// of the first chunk's header.
fn mcap_fields(b: &[u8], n: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut at = 8;
    let mut chunk_seen = false;
    for _ in 0..n {
        if at + 9 > b.len() {
            break;
        }
        out.extend([at, at + 1]);
        if b[at] == 0x06 && !chunk_seen {
            chunk_seen = true;
            // start, end, uncompressed size, crc, compression length and string, compressed size
            out.extend([9, 17, 25, 33, 37, 41, 45].map(|k| at + k));
        }
        let len = u64::from_le_bytes(b[at + 1..at + 9].try_into().unwrap()) as usize;
        at += 9 + len;
    }
    out
}

/// One damaged copy: a name for messages and its bytes.
struct Damaged {
    what: String,
    bytes: Vec<u8>,
    /// Whether `validate` runs on it too (it costs a model run, so on a share of the cases).
    validate: bool,
}

fn damaged_copies(name: &str, b: &[u8], full: bool) -> Vec<Damaged> {
    let len = b.len();
    let mut writes: Vec<usize> = (0..64).step_by(8).chain((64..512).step_by(64)).collect();
    if name.ends_with(".mcap") {
        writes.extend(mcap_fields(b, 6));
    } else {
        writes.extend([768, 1024, 1536, 2048, 3072, 4096]);
    }
    let spread = if full { 60 } else { 8 };
    writes.extend((1..spread).map(|k| len * k / spread));
    if full {
        writes.extend((0..600).step_by(4));
    }
    writes.retain(|&o| o < len);
    writes.sort_unstable();
    writes.dedup();
    let mut out = Vec::new();
    for (k, &o) in writes.iter().enumerate() {
        // 0xFF everywhere (lengths near 2^64), 0x00 at every other place (zero lengths).
        let fills: &[u8] = if full || k % 2 == 0 {
            &[0xFF, 0x00]
        } else {
            &[0xFF]
        };
        for &fill in fills {
            let mut d = b.to_vec();
            let end = (o + 16).min(len);
            d[o..end].fill(fill);
            out.push(Damaged {
                what: format!("16 bytes of {fill:#04x} at byte {o}"),
                bytes: d,
                validate: full || (k % 6 == 0 && fill == 0xFF),
            });
        }
    }
    let mut cuts = vec![0, 4, 8, 9, 16, 40, 100, 300, 1000];
    cuts.extend([len / 4, len / 2, len * 3 / 4, len - 1]);
    cuts.retain(|&c| c < len);
    for (k, &c) in cuts.iter().enumerate() {
        out.push(Damaged {
            what: format!("cut to {c} bytes"),
            bytes: b[..c].to_vec(),
            validate: full || k % 4 == 0,
        });
    }
    out
}

/// Run every command on every damaged copy of `names`, two cases at a time, and fail with the
/// list of cases that panicked, aborted, hung or refused the file without naming it.
fn check(names: &[&str]) {
    let full = std::env::var("BOGIEVAL_DAMAGE_SWEEP").is_ok_and(|v| v == "full");
    let tmp = tempfile::tempdir().unwrap();
    let failures = Mutex::new(Vec::<String>::new());
    let mut runs = 0usize;
    for name in names {
        let map = map_for(name, tmp.path());
        let b = std::fs::read(dir().join(name)).unwrap();
        let cases = damaged_copies(name, &b, full);
        runs += cases.len();
        let next = Mutex::new(cases.into_iter().enumerate());
        std::thread::scope(|s| {
            for w in 0..2 {
                let (next, failures, map) = (&next, &failures, &map);
                let work = tmp.path().join(format!("w{w}"));
                std::fs::create_dir_all(&work).unwrap();
                s.spawn(move || {
                    loop {
                        let Some((k, case)) = next.lock().unwrap().next() else {
                            break;
                        };
                        // The copy keeps the extension: the format is found by content, but a
                        // cut to nothing is recognised by its name.
                        let file_name = format!("damaged-{k}-{name}");
                        let file = work.join(&file_name);
                        std::fs::write(&file, &case.bytes).unwrap();
                        let f = file.to_str().unwrap();
                        let m = map.to_str().unwrap();
                        let out_dir = work.join("report");
                        let o = out_dir.to_str().unwrap();
                        let mut commands: Vec<Vec<&str>> = vec![
                            vec!["inspect", f, "--config", m],
                            vec!["sequences", f, "--config", m],
                        ];
                        if name.ends_with(".mcap") && (full || k % 2 == 0) {
                            // Without a map the route is chosen by reading the first messages.
                            commands.push(vec!["inspect", f]);
                            commands.push(vec!["sequences", f]);
                        }
                        if case.validate {
                            commands.push(vec![
                                "validate",
                                f,
                                "--config",
                                m,
                                "--out",
                                o,
                                "--realizations",
                                "2",
                                "--quality",
                                "QN2",
                            ]);
                        }
                        for args in &commands {
                            let out = run(&work, args);
                            let said = format!("{}{}", out.stdout, out.stderr);
                            let bad = if !(0..=3).contains(&out.code) {
                                Some(format!("exit code {}", out.code))
                            } else if said.contains("panicked") {
                                Some("a panic".to_string())
                            } else if out.code == 2 && !out.stderr.contains(&file_name) {
                                // 2 is bad input; 1 and 3 are verdicts on what was read.
                                Some(format!("exit {} without naming the file", out.code))
                            } else {
                                None
                            };
                            if let Some(why) = bad {
                                let tail: String = out
                                    .stderr
                                    .lines()
                                    .rev()
                                    .take(4)
                                    .collect::<Vec<_>>()
                                    .join(" | ");
                                failures.lock().unwrap().push(format!(
                                    "{name}, {}: `{}`: {why}: {tail}",
                                    case.what, args[0]
                                ));
                            }
                        }
                    }
                });
            }
        });
    }
    let failures = failures.into_inner().unwrap();
    assert!(runs > 40 * names.len(), "only {runs} damaged copies");
    assert!(
        failures.is_empty(),
        "{} of the runs on damaged copies failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn damaged_mcap_of_json_blocks_and_json() {
    check(&["source.mcap", "json_other.mcap"]);
}

#[test]
fn damaged_mcap_of_ros2_and_protobuf() {
    check(&["ros2_blocks.mcap", "ros2_imu.mcap", "protobuf.mcap"]);
}

#[test]
fn damaged_tdms() {
    check(&[
        "npt_segments.tdms",
        "hand_bigendian.tdms",
        "hand_incremental.tdms",
    ]);
}

#[test]
fn damaged_mdf4() {
    check(&["mdf_dz_small.mf4", "mdf_plain.mf4", "mdf_extra.mf4"]);
}

#[test]
fn damaged_mat() {
    // Compressed (one zlib variable), uncompressed, and big-endian hand-written.
    check(&["mat_mbs.mat", "mat_v6.mat", "mat_bigendian.mat"]);
}

#[test]
fn damaged_csv() {
    check(&["csv_iso.csv", "csv_catman.csv", "csv_diadem.csv"]);
}

/// The case of the issue: the first chunk header of the protobuf test file overwritten with
/// 0xFF (its uncompressed size then reads about 2^64). Every command answers the same way: the
/// chunk is skipped with a warning that gives its byte, and the rest of the file is read.
#[test]
fn a_chunk_header_of_0xff_is_skipped_on_every_command() {
    let b = std::fs::read(dir().join("protobuf.mcap")).unwrap();
    let chunk = mcap_fields(&b, 6)
        .into_iter()
        .find(|&o| b[o] == 0x06)
        .unwrap();
    let mut d = b.clone();
    d[chunk + 9..chunk + 9 + 32].fill(0xFF);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad-chunk.mcap");
    std::fs::write(&file, &d).unwrap();
    let f = file.to_str().unwrap();
    let map = map_for("protobuf.mcap", tmp.path());
    let m = map.to_str().unwrap();
    let o = tmp.path().join("report");
    let byte = format!("byte {chunk}");
    for args in [
        vec!["inspect", f],
        vec!["inspect", f, "--config", m],
        vec!["sequences", f],
        vec!["sequences", f, "--config", m],
        vec!["validate", f, "--config", m, "--out", o.to_str().unwrap()],
    ] {
        let out = run(tmp.path(), &args);
        let said = format!("{}{}", out.stdout, out.stderr);
        assert!((0..=3).contains(&out.code), "{args:?}: {}", out.code);
        assert!(
            said.contains(&byte) && said.contains("skipped"),
            "{args:?} does not say the chunk at {byte} was skipped:\n{said}"
        );
    }
}
