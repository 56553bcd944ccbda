//! The bad-input corpus, run through the real binary: every damaged, odd or hand-edited input
//! must end with the documented exit code and a message that names the file, the place and the
//! fix, without a panic and without hanging.
//!
//! Small inputs are committed in `tests/bad_inputs/` (see its README for the table); large ones
//! are made here from a synthetic 45 s recording (4 x 2048 Hz, GPS at 1 Hz, 100 km/h: two 20 s
//! sequences), written by `ingest::mcap::write`, `ingest::csv::write` or the `mcap` crate, and
//! then cut or patched byte by byte.
//!
//! Each child process runs under a watchdog: one that has not finished after
//! `watchdog::WATCHDOG_S` is killed and the case fails as a hang. This is a hang check, not a speed
//! assertion.

use bogieval::channel::PerChannel;
use bogieval::ingest::csv::{CsvWriteOptions, write as write_csv};
use bogieval::ingest::mcap::{McapCompression, McapWriteOptions, write as write_mcap};
use bogieval::recording::{Recording, SpeedSample};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The binary run under a watchdog: a child still running after `WATCHDOG_S` is taken as hung.
#[path = "support/watchdog.rs"]
mod watchdog;

/// Sample rate of the synthetic recording, Hz.
const RATE: f64 = 2048.0;
/// Its length, s (two 20 s sequences at 100 km/h).
const DUR_S: usize = 45;
/// Absolute time of its first sample: 2026-12-12 23:59:40 UTC, so that an NMEA log of it
/// crosses midnight.
const T0_NS: u64 = (1_797_120_000 - 20) * 1_000_000_000;
const SPEED_KMH: f64 = 100.0;
const TOPICS: [&str; 4] = [
    "/accel/axle1",
    "/accel/axle2",
    "/accel/frame1",
    "/accel/frame2",
];

// ---------------------------------------------------------------------------------------------
// Running the binary

use watchdog::Out;

/// Run the binary in `dir` with `args` under the watchdog.
fn run_in(dir: &Path, args: &[String]) -> Out {
    watchdog::run_in(dir, args)
}

/// One corpus case: the command, the exit code and the words the output must hold.
struct Case {
    name: String,
    args: Vec<String>,
    code: i32,
    /// Words (case-insensitive) that must appear in the output: the message on stderr, or for
    /// `sequences --format json` the rejected windows' reasons on stdout.
    words: Vec<String>,
    /// Number of sequences `sequences --format json` must list, where the case says.
    sequences: Option<usize>,
}

fn case(name: &str, args: &[&str], code: i32, words: &[&str]) -> Case {
    Case {
        name: name.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        words: words.iter().map(|s| s.to_string()).collect(),
        sequences: None,
    }
}

impl Case {
    fn seqs(mut self, n: usize) -> Case {
        self.sequences = Some(n);
        self
    }
}

/// Run every case; print a line per case; fail listing every case that went wrong.
fn run_cases(dir: &Path, cases: &[Case]) {
    let mut failures = Vec::new();
    for c in cases {
        let out = run_in(dir, &c.args);
        let mut wrong = Vec::new();
        if out.stderr.contains("panicked") || out.stdout.contains("panicked") {
            wrong.push("panicked".to_string());
        }
        if out.code != c.code {
            wrong.push(format!("exit code {}, expected {}", out.code, c.code));
        }
        let all_lc = format!("{}\n{}", out.stderr, out.stdout).to_lowercase();
        for w in &c.words {
            if !all_lc.contains(&w.to_lowercase()) {
                wrong.push(format!("output lacks `{w}`"));
            }
        }
        if let Some(n) = c.sequences {
            match serde_json::from_str::<serde_json::Value>(&out.stdout) {
                Ok(v) => {
                    let got = v["sequences"].as_array().map(|a| a.len());
                    if got != Some(n) {
                        wrong.push(format!("{got:?} sequences, expected {n}"));
                    }
                }
                Err(e) => wrong.push(format!("stdout is not the JSON listing: {e}")),
            }
        }
        let first_err = out.stderr.lines().next().unwrap_or("").to_string();
        if wrong.is_empty() {
            println!("ok   {:<28} exit {} | {first_err}", c.name, out.code);
        } else {
            println!("FAIL {:<28} exit {} | {first_err}", c.name, out.code);
            failures.push(format!(
                "{}: {}\n  command: bogieval {}\n  stderr: {}",
                c.name,
                wrong.join("; "),
                c.args.join(" "),
                out.stderr.trim_end().replace('\n', "\n          ")
            ));
        }
    }
    println!(
        "{} of {} cases right",
        cases.len() - failures.len(),
        cases.len()
    );
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// The committed corpus folder.
fn corpus(name: &str) -> String {
    s(&Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad_inputs")
        .join(name))
}

// ---------------------------------------------------------------------------------------------
// The synthetic recording

/// A deterministic acceleration: two in-band tones plus LCG noise, m/s^2. No flat line, no
/// clipping.
fn signal(ch: usize, i: usize) -> f32 {
    let t = i as f64 / RATE;
    let mut x = (i as u64 ^ (ch as u64) << 40).wrapping_mul(6364136223846793005);
    x = x.wrapping_add(1442695040888963407);
    x ^= x >> 29;
    let noise = (x % 10_000) as f64 / 10_000.0 - 0.5;
    let tau = std::f64::consts::TAU;
    (0.3 * (tau * 1.3 * t + ch as f64).sin() + 0.2 * (tau * 5.1 * t).sin() + 0.05 * noise) as f32
}

fn recording(speed_kmh: f64) -> Recording {
    let n = DUR_S * RATE as usize;
    Recording {
        source: "synthetic".into(),
        sample_rate_hz: RATE,
        t0_abs_ns: T0_NS,
        accel: PerChannel::from_fn(|c| (0..n).map(|i| signal(c.index(), i)).collect()),
        speed: (0..=DUR_S)
            .map(|k| SpeedSample {
                t_s: k as f64,
                speed_kmh,
            })
            .collect(),
        ..Recording::default()
    }
}

fn mcap_bytes(rec: &Recording, compression: McapCompression, chunked: bool) -> Vec<u8> {
    let opts = McapWriteOptions {
        compression,
        chunked,
        chunk_size: 64 * 1024,
        block_len_samples: 2048,
        ..McapWriteOptions::default()
    };
    let mut out = Cursor::new(Vec::new());
    write_mcap(rec, &mut out, &opts).expect("write MCAP");
    out.into_inner()
}

fn csv_text(rec: &Recording) -> String {
    let mut out = Vec::new();
    write_csv(rec, &mut out, &CsvWriteOptions::default()).expect("write CSV");
    String::from_utf8(out).unwrap()
}

/// One MCAP message for the hand-built files.
#[derive(Clone)]
struct Msg {
    topic: String,
    log_time: u64,
    payload: String,
}

fn block_payload(t0_ns: u64, rate: f64, values: &str) -> String {
    format!("{{\"t0_ns\":{t0_ns},\"rate_hz\":{rate:?},\"values\":[{values}]}}")
}

fn values(ch: usize, start: usize, len: usize) -> String {
    (start..start + len)
        .map(|i| format!("{:.4}", signal(ch, i)))
        .collect::<Vec<_>>()
        .join(",")
}

/// The recording as messages: one 1 s block per channel per second, then the GPS speed.
/// `blocks[b][c]` is the block `b` of channel `c`; `speed[k]` the fix at k s.
struct Msgs {
    t0_ns: u64,
    blocks: Vec<[Option<Msg>; 4]>,
    speed: Vec<Option<Msg>>,
}

fn msgs(t0_ns: u64, speed_kmh: f64) -> Msgs {
    let per = RATE as usize;
    let blocks = (0..DUR_S)
        .map(|b| {
            let t = t0_ns + b as u64 * 1_000_000_000;
            std::array::from_fn(|c| {
                Some(Msg {
                    topic: TOPICS[c].into(),
                    log_time: t,
                    payload: block_payload(t, RATE, &values(c, b * per, per)),
                })
            })
        })
        .collect();
    let speed = (0..=DUR_S)
        .map(|k| {
            Some(Msg {
                topic: "/gps/speed".into(),
                log_time: t0_ns + k as u64 * 1_000_000_000,
                payload: format!("{{\"speed_kmh\":{speed_kmh:?}}}"),
            })
        })
        .collect();
    Msgs {
        t0_ns,
        blocks,
        speed,
    }
}

impl Msgs {
    fn block_mut(&mut self, b: usize, c: usize) -> &mut Msg {
        self.blocks[b][c].as_mut().unwrap()
    }

    /// Every message in log-time order (stable, so blocks come before the fix at their start).
    fn ordered(&self) -> Vec<Msg> {
        let mut all: Vec<Msg> = Vec::new();
        for (b, row) in self.blocks.iter().enumerate() {
            all.extend(row.iter().flatten().cloned());
            if let Some(Some(m)) = self.speed.get(b) {
                all.push(m.clone());
            }
        }
        all.extend(self.speed.iter().skip(self.blocks.len()).flatten().cloned());
        all.sort_by_key(|m| m.log_time);
        let _ = self.t0_ns;
        all
    }

    fn build(&self, schema_encoding: &str) -> Vec<u8> {
        let mut w = mcap::WriteOptions::new()
            .chunk_size(Some(64 * 1024))
            .create(Cursor::new(Vec::new()))
            .unwrap();
        let accel = w
            .add_schema("bogie.AccelBlock", schema_encoding, b"{}")
            .unwrap();
        let speed = w.add_schema("bogie.Speed", schema_encoding, b"{}").unwrap();
        let mut ids: BTreeMap<String, u16> = BTreeMap::new();
        for (seq, m) in self.ordered().iter().enumerate() {
            let schema = if m.topic.starts_with("/gps") {
                speed
            } else {
                accel
            };
            let id = *ids.entry(m.topic.clone()).or_insert_with(|| {
                w.add_channel(schema, &m.topic, "json", &BTreeMap::new())
                    .unwrap()
            });
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: seq as u32,
                    log_time: m.log_time,
                    publish_time: m.log_time,
                },
                m.payload.as_bytes(),
            )
            .unwrap();
        }
        w.finish().unwrap();
        w.into_inner().into_inner()
    }
}

// ---------------------------------------------------------------------------------------------
// MCAP byte surgery

const OP_CHUNK: u8 = 0x06;
const OP_FOOTER: u8 = 0x02;

/// (offset of the record's opcode, opcode, offset of its body, body length) of every
/// top-level record.
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((at, op, at + 9, len));
        at += 9 + len;
    }
    out
}

/// Flip one byte in the middle of the records of the `k`-th chunk; returns the offset.
fn flip_in_chunk(bytes: &mut [u8], k: usize) -> usize {
    let (_, _, body, len) = records(bytes)
        .into_iter()
        .filter(|r| r.1 == OP_CHUNK)
        .nth(k)
        .expect("file has that chunk");
    // Body: start u64, end u64, uncompressed size u64, crc u32, compression string, records.
    let clen = u32::from_le_bytes(bytes[body + 28..body + 32].try_into().unwrap()) as usize;
    let data = body + 32 + clen + 8;
    let at = data + (body + len - data) / 2;
    bytes[at] ^= 0x55;
    at
}

/// Point the footer's summary offset past the end of the file.
fn bad_summary_offset(bytes: &mut [u8]) {
    let (_, op, body, _) = *records(bytes).last().unwrap();
    assert_eq!(op, OP_FOOTER);
    let bogus = (bytes.len() as u64 + 12345).to_le_bytes();
    bytes[body..body + 8].copy_from_slice(&bogus);
}

// ---------------------------------------------------------------------------------------------
// NMEA

fn nmea_line(body: &str) -> String {
    let cs = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{cs:02X}\r\n")
}

/// An RMC sentence at `t_ns` (UTC, ns since the epoch) with status `status`.
fn rmc(t_ns: u64, speed_kmh: f64, status: &str) -> String {
    let secs = t_ns / 1_000_000_000;
    let day = secs / 86400;
    let tod = secs % 86400;
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = day as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let knots = speed_kmh / 1.852;
    nmea_line(&format!(
        "GPRMC,{:02}{:02}{:02}.00,{status},5212.345,N,00830.123,E,{knots:.3},90.0,{d:02}{m:02}{:02},,,A",
        tod / 3600,
        tod / 60 % 60,
        tod % 60,
        y % 100
    ))
}

fn nmea_log(status: &str) -> Vec<String> {
    (0..=DUR_S)
        .map(|k| rmc(T0_NS + k as u64 * 1_000_000_000, SPEED_KMH, status))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The corpus

/// The folder a test writes its generated inputs to: a temporary one, or
/// `$BOGIEVAL_KEEP_CORPUS/<test>` (kept) to look at the files afterwards.
struct Setup {
    _tmp: Option<tempfile::TempDir>,
    dir: PathBuf,
}

impl Setup {
    fn new(test: &str) -> Setup {
        if let Some(keep) = std::env::var_os("BOGIEVAL_KEEP_CORPUS") {
            let dir = PathBuf::from(keep).join(test);
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            return Setup { _tmp: None, dir };
        }
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_path_buf();
        Setup {
            _tmp: Some(tmp),
            dir,
        }
    }

    fn put(&self, name: &str, bytes: impl AsRef<[u8]>) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        s(&p)
    }
}

fn seq_args(file: &str) -> Vec<String> {
    vec![
        "sequences".into(),
        "--format".into(),
        "json".into(),
        file.into(),
    ]
}

fn seq_case(name: &str, file: &str, code: i32, words: &[&str]) -> Case {
    let a = seq_args(file);
    let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
    case(name, &a, code, words)
}

#[test]
fn mcap_corpus() {
    let st = Setup::new("mcap");
    let rec = recording(SPEED_KMH);
    let zstd = mcap_bytes(&rec, McapCompression::Zstd, true);
    let lz4 = mcap_bytes(&rec, McapCompression::Lz4, true);
    let plain = mcap_bytes(&rec, McapCompression::None, true);
    let mut cases = Vec::new();

    let f = st.put("base.mcap", &zstd);
    cases.push(seq_case("mcap: intact (control)", &f, 0, &[]).seqs(2));
    let f = st.put("empty.mcap", b"");
    cases.push(seq_case(
        "mcap: empty file",
        &f,
        2,
        &["empty.mcap", "empty file"],
    ));
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    let f = st.put("random.mcap", &random);
    cases.push(seq_case(
        "mcap: random bytes",
        &f,
        2,
        &["random.mcap", "not a readable mcap"],
    ));
    let mut magic = zstd.clone();
    magic[1..5].copy_from_slice(b"XXXX");
    let f = st.put("magic.mcap", &magic);
    cases.push(seq_case(
        "mcap: wrong magic",
        &f,
        2,
        &["magic.mcap", "magic"],
    ));

    for (name, keep, n) in [
        ("cut10", zstd.len() / 10, 0),
        ("cut50", zstd.len() / 2, 1),
        ("cut99", zstd.len() * 99 / 100, 2),
        ("short1", zstd.len() - 1, 2),
    ] {
        let f = st.put(&format!("{name}.mcap"), &zstd[..keep]);
        let file = format!("{name}.mcap");
        let mut words = vec![file.as_str(), "cut short at byte", "read up to t ="];
        if n == 0 {
            words.push("no constant-speed sequence");
        }
        cases.push(seq_case(&format!("mcap: {name}"), &f, 0, &words).seqs(n));
        let mut strict = seq_args(&f);
        strict.insert(1, "--strict".into());
        cases.push(Case {
            name: format!("mcap: {name} --strict"),
            args: strict,
            code: 2,
            words: vec![file.clone(), "strict".into(), "byte".into()],
            sequences: None,
        });
    }

    // validate on a cut file: the report is written for the data before the cut, and the
    // terminal says where the file stopped. One sequence is left, too few to judge: the
    // campaign cannot decide (exit 3).
    let cut50 = s(&st.dir.join("cut50.mcap"));
    cases.push(case(
        "mcap: cut50, validate",
        &[
            "validate",
            "--realizations",
            "2",
            "--out",
            "rep-cut50",
            &cut50,
        ],
        3,
        &["cut50.mcap", "cut short at byte", "read up to t = 22.000 s"],
    ));
    cases.push(seq_case(
        "mcap: no such file",
        "missing.mcap",
        2,
        &["missing.mcap", "cannot read", "no such file"],
    ));
    cases.push(seq_case("mcap: a folder", ".", 2, &["is a directory"]));
    cases.push(case(
        "mcap: --gps file missing",
        &["sequences", "--gps", "missing.nmea", &cut50],
        2,
        &["missing.nmea", "no such file"],
    ));

    for (name, bytes) in [("zstd", &zstd), ("lz4", &lz4), ("plain", &plain)] {
        let mut b = bytes.clone();
        let at = flip_in_chunk(&mut b, 3);
        let file = format!("flip-{name}.mcap");
        let f = st.put(&file, &b);
        // The damaged chunk (the 4th, from 2 s) is skipped with a warning that says where and
        // which times it held; its blocks become a flagged gap, the rest of the file is read.
        cases.push(
            seq_case(
                &format!("mcap: flipped byte, {name} chunk"),
                &f,
                0,
                &[
                    &file,
                    "the chunk at byte",
                    "messages from t = 2.000",
                    "is damaged",
                    "was skipped",
                ],
            )
            .seqs(2),
        );
        let mut strict = seq_args(&f);
        strict.insert(1, "--strict".into());
        cases.push(Case {
            name: format!("mcap: flipped {name} --strict"),
            args: strict,
            code: 2,
            words: vec![file.clone(), "strict".into()],
            sequences: None,
        });
        let _ = at;
    }

    let mut b = zstd.clone();
    bad_summary_offset(&mut b);
    let f = st.put("summary.mcap", &b);
    cases.push(seq_case("mcap: bad summary offset", &f, 0, &[]).seqs(2));

    let m = msgs(T0_NS, SPEED_KMH);
    let f = st.put("schema.mcap", m.build("protobuf"));
    cases.push(seq_case(
        "mcap: schema not jsonschema",
        &f,
        2,
        &["schema.mcap", "/accel/axle1", "protobuf", "jsonschema"],
    ));

    let mut m = msgs(T0_NS, SPEED_KMH);
    let b = m.block_mut(10, 1);
    *b = Msg {
        payload: block_payload(b.log_time, 1024.0, &values(1, 10 * 2048, 1024)),
        ..b.clone()
    };
    let f = st.put("rate.mcap", m.build("jsonschema"));
    cases.push(seq_case(
        "mcap: block at another rate",
        &f,
        2,
        &["rate.mcap", "axle2", "1024 Hz", "2048 Hz", "t ="],
    ));

    let mut m = msgs(T0_NS, SPEED_KMH);
    for c in 0..4 {
        let b = m.block_mut(30, c);
        let t = b.log_time - 250_000_000;
        *b = Msg {
            log_time: t,
            payload: block_payload(t, RATE, &values(c, 30 * 2048, 2048)),
            ..b.clone()
        };
    }
    let f = st.put("overlap.mcap", m.build("jsonschema"));
    cases.push(
        seq_case(
            "mcap: overlapping blocks",
            &f,
            0,
            &[
                "overlap.mcap",
                "overlapping blocks",
                "the first at t = 29.750 s",
                "block overlap of 0.250 s",
            ],
        )
        .seqs(1),
    );

    let mut m = msgs(T0_NS, SPEED_KMH);
    for b in 10..12 {
        m.blocks[b] = [None, None, None, None];
    }
    let f = st.put("gap.mcap", m.build("jsonschema"));
    // 0-10 s and 12-45 s: only the second stretch holds a 20 s window, and the report says why
    // the first one was not used.
    cases.push(
        seq_case(
            "mcap: 2 s block gap",
            &f,
            0,
            &["2.000 s of NaN (missing data)"],
        )
        .seqs(1),
    );

    let mut m = msgs(T0_NS, SPEED_KMH);
    let b = m.block_mut(5, 0);
    b.payload = b.payload.replacen("[", "[0.1,\"oops\",", 1);
    let f = st.put("string.mcap", m.build("jsonschema"));
    cases.push(seq_case(
        "mcap: string in values",
        &f,
        2,
        &["string.mcap", "/accel/axle1", "t = 5.0"],
    ));

    let mut m = msgs(T0_NS, SPEED_KMH);
    let b = m.block_mut(5, 2);
    b.payload = b.payload.replacen("[", "[NaN,Infinity,-Infinity,", 1);
    b.payload = b
        .payload
        .replacen(&format!(",{}]", values(2, 5 * 2048 + 2045, 3)), "]", 1);
    let f = st.put("nan.mcap", m.build("jsonschema"));
    // 0-5 s unusable, NaN at 5 s: the window 6-26 s and the rest give one sequence.
    cases.push(
        seq_case(
            "mcap: NaN and Inf",
            &f,
            0,
            &["non-finite values (NaN/Inf) in `frame1`"],
        )
        .seqs(1),
    );

    let mut m = msgs(T0_NS, SPEED_KMH);
    m.blocks[DUR_S - 1][1] = None;
    m.blocks[DUR_S - 2][1] = None;
    m.blocks[DUR_S - 1][3] = None;
    let f = st.put("lengths.mcap", m.build("jsonschema"));
    cases.push(
        seq_case(
            "mcap: channels of different length",
            &f,
            0,
            &["lengths.mcap", "trimmed", "axle1"],
        )
        .seqs(2),
    );

    let mut m = msgs(T0_NS, SPEED_KMH);
    m.speed = vec![];
    let f = st.put("nogps.mcap", m.build("jsonschema"));
    cases.push(
        seq_case(
            "mcap: no GPS channel",
            &f,
            0,
            &["nogps.mcap", "no GPS speed", "/gps/speed", "--gps"],
        )
        .seqs(0),
    );
    cases.push(case(
        "mcap: no GPS, validate",
        &["validate", "--realizations", "2", "--out", "rep-nogps", &f],
        2,
        &["nogps.mcap", "no GPS speed", "no constant-speed sequence"],
    ));

    let mut m = msgs(T0_NS, SPEED_KMH);
    m.blocks = vec![];
    let f = st.put("gpsonly.mcap", m.build("jsonschema"));
    cases.push(seq_case(
        "mcap: GPS only",
        &f,
        2,
        &["gpsonly.mcap", "no acceleration channels", "/gps/speed"],
    ));

    let m = msgs(T0_NS, 0.0);
    let f = st.put("standstill.mcap", m.build("jsonschema"));
    cases.push(
        seq_case(
            "mcap: speed always zero",
            &f,
            0,
            &["no constant-speed sequence", "min_speed_kmh"],
        )
        .seqs(0),
    );
    cases.push(case(
        "mcap: speed zero, validate",
        &[
            "validate",
            "--realizations",
            "2",
            "--out",
            "rep-standstill",
            &f,
        ],
        2,
        &["no constant-speed sequence", "segmentation"],
    ));

    let m = msgs(u64::MAX - 50_000_000_000, SPEED_KMH);
    let f = st.put("huge-t.mcap", m.build("jsonschema"));
    cases.push(seq_case("mcap: huge timestamps", &f, 0, &[]).seqs(2));

    run_cases(&st.dir, &cases);
}

#[test]
fn csv_corpus() {
    let st = Setup::new("csv");
    let rec = recording(SPEED_KMH);
    let mut rec = rec;
    // A CSV row holds a speed only where there are samples: the fix at 45 s has none.
    rec.speed.pop();
    let text = csv_text(&rec);
    let mut cases = Vec::new();
    let f = st.put("base.csv", &text);
    cases.push(seq_case("csv: intact (control)", &f, 0, &[]).seqs(2));
    let f = st.put("bom.csv", format!("\u{feff}{text}"));
    cases.push(seq_case("csv: UTF-8 BOM", &f, 0, &[]).seqs(2));
    let f = st.put("crlf.csv", text.replace('\n', "\r\n"));
    cases.push(seq_case("csv: CRLF line ends", &f, 0, &[]).seqs(2));
    let semi = text.replace(',', ";").replace('.', ",");
    let f = st.put("semicolon-comma.csv", semi);
    cases.push(seq_case("csv: `;` with decimal comma", &f, 0, &[]).seqs(2));
    // As DAQ software exports it: metadata lines before the header, a units row under it.
    let (head, rows) = text.split_once('\n').unwrap();
    let daq = format!(
        "Test,bad-inputs corpus\nStart,2026-12-12 23:59:40\n\n{head}\ns,m/s^2,m/s^2,m/s^2,m/s^2,km/h\n{rows}"
    );
    let f = st.put("metadata-units.csv", daq);
    cases.push(seq_case("csv: metadata lines and a units row", &f, 0, &[]).seqs(2));
    let f = corpus("csv-no-time-no-rate.csv");
    cases.push(case(
        "csv: no time column, `--rate` given",
        &["sequences", "--format", "json", "--rate", "2048", &f],
        0,
        &["metadata before the header", "`Test` = `run 7`"],
    ));

    for (name, words) in [
        ("csv-empty.csv", &["csv-empty.csv", "empty file"][..]),
        (
            "csv-no-header.csv",
            &["csv-no-header.csv", "line 1", "header"],
        ),
        (
            "csv-missing-column.csv",
            &[
                "csv-missing-column.csv",
                "frame2",
                "not found in the header",
            ],
        ),
        (
            "csv-non-numeric.csv",
            &[
                "csv-non-numeric.csv",
                "line 4",
                "column 3 (`axle2`)",
                "not a number",
            ],
        ),
        (
            "csv-time-backwards.csv",
            &["csv-time-backwards.csv", "line 5", "backwards"],
        ),
        (
            "csv-duplicate-time.csv",
            &["csv-duplicate-time.csv", "line 4", "duplicated time"],
        ),
        (
            "csv-mixed-delimiters.csv",
            &["csv-mixed-delimiters.csv", "line 4", "delimiter"],
        ),
        (
            "csv-infinite-speed.csv",
            &[
                "csv-infinite-speed.csv",
                "line 4",
                "column 6 (`speed_kmh`)",
                "1e999",
                "finite speed",
            ],
        ),
        (
            "csv-decimal-comma.csv",
            &["csv-decimal-comma.csv", "line 2", "ambiguous", "`;`"],
        ),
        (
            "csv-unknown-unit.csv",
            &[
                "csv-unknown-unit.csv",
                "line 2, column 3 (`axle2`)",
                "unit `gee`",
                "an acceleration unit",
                "[channels.axle2]",
            ],
        ),
        (
            "csv-preamble-no-header.csv",
            &[
                "csv-preamble-no-header.csv",
                "line 5",
                "no header row above the data",
                "lines 1-3",
            ],
        ),
        (
            "csv-timestamp-backwards.csv",
            &[
                "csv-timestamp-backwards.csv",
                "line 5, column 1 (`timestamp`)",
                "time goes backwards",
                "2026-05-04T08:00:00.000500Z",
                "on line 4",
            ],
        ),
        (
            "csv-no-time-no-rate.csv",
            &[
                "csv-no-time-no-rate.csv",
                "`time_s`",
                "line 2",
                "--rate",
                "sample rate",
            ],
        ),
    ] {
        cases.push(seq_case(&format!("csv: {name}"), &corpus(name), 2, words));
    }
    run_cases(&st.dir, &cases);
}

#[test]
fn nmea_corpus() {
    let st = Setup::new("nmea");
    let mut m = msgs(T0_NS, SPEED_KMH);
    m.speed = vec![];
    let rec = st.put("nogps.mcap", m.build("jsonschema"));
    let with_gps = |name: &str, lines: &[String], code: i32, words: &[&str], n: Option<usize>| {
        let g = st.put(name, lines.concat());
        Case {
            name: format!("nmea: {name}"),
            args: vec![
                "sequences".into(),
                "--format".into(),
                "json".into(),
                "--gps".into(),
                g,
                rec.clone(),
            ],
            code,
            words: words.iter().map(|s| s.to_string()).collect(),
            sequences: n,
        }
    };
    let mut cases = Vec::new();
    // The log crosses midnight (23:59:40 to 00:00:25 UTC) and the date rolls over with it.
    let good = nmea_log("A");
    assert!(good[0].contains(",121226,") && good[DUR_S].contains(",131226,"));
    cases.push(with_gps("midnight.nmea", &good, 0, &[], Some(2)));

    let mut bad_cs = good.clone();
    for l in bad_cs.iter_mut().step_by(7) {
        let n = l.len();
        l.replace_range(n - 4..n - 2, "00");
    }
    cases.push(with_gps(
        "checksums.nmea",
        &bad_cs,
        0,
        &["checksums.nmea", "checksum", "line 1"],
        Some(2),
    ));
    let all_bad: Vec<String> = good.iter().map(|l| l.replacen('*', "*Z", 1)).collect();
    cases.push(with_gps(
        "all-bad.nmea",
        &all_bad,
        2,
        &["all-bad.nmea", "no GPS speed", "line 1", "checksum"],
        None,
    ));

    let mut cut = good.clone();
    for l in cut.iter_mut().skip(3).step_by(10) {
        *l = format!("{}\r\n", &l[..20]);
    }
    cases.push(with_gps(
        "cut-short.nmea",
        &cut,
        0,
        &["cut-short.nmea", "line 4"],
        Some(2),
    ));
    cases.push(with_gps(
        "no-fix.nmea",
        &nmea_log("V"),
        2,
        &["no-fix.nmea", "46 without a fix"],
        None,
    ));
    // Found by the `nmea_parse` fuzz target: a non-ASCII byte inside the checksum panicked
    // on a string slice.
    cases.push(Case {
        name: "nmea: non-ASCII checksum (fuzz)".into(),
        args: vec![
            "sequences".into(),
            "--gps".into(),
            corpus("nmea-fuzz-non-ascii-checksum.nmea"),
            rec.clone(),
        ],
        code: 2,
        words: vec![
            "nmea-fuzz-non-ascii-checksum.nmea".into(),
            "no GPS speed".into(),
            "line 1".into(),
            "not ASCII".into(),
        ],
        sequences: None,
    });
    // Also found by `nmea_parse`: a speed field `...E1226` parsed to an infinite speed.
    cases.push(Case {
        name: "nmea: infinite speed (fuzz)".into(),
        args: vec![
            "sequences".into(),
            "--gps".into(),
            corpus("nmea-fuzz-infinite-speed.nmea"),
            rec.clone(),
        ],
        code: 2,
        words: vec![
            "nmea-fuzz-infinite-speed.nmea".into(),
            "no GPS speed".into(),
            "2 bad sentences".into(),
            "line 4".into(),
        ],
        sequences: None,
    });
    run_cases(&st.dir, &cases);
}

#[test]
fn config_corpus() {
    let st = Setup::new("config");
    let mut cases = Vec::new();
    for (name, words) in [
        (
            "config-unknown-key.toml",
            &[
                "config-unknown-key.toml",
                "line 3",
                "bogie_mas_kg",
                "did you mean `bogie_mass_kg`",
            ][..],
        ),
        (
            "config-wrong-type.toml",
            &[
                "config-wrong-type.toml",
                "line 2",
                "bogie_mass_kg",
                "invalid type",
                "heavy",
            ],
        ),
        (
            "config-negative-stiffness.toml",
            &[
                "config-negative-stiffness.toml",
                "line 2",
                "suspension_stiffness_n_per_m",
                "-616000",
                "> 0",
            ],
        ),
        (
            "config-unknown-quality.toml",
            &[
                "config-unknown-quality.toml",
                "line 2",
                "QN3",
                "`QN1` or `QN2`",
            ],
        ),
        (
            "config-threshold-range.toml",
            &[
                "config-threshold-range.toml",
                "line 2",
                "frame_threshold_pct",
                "5000",
                "<= 1000",
            ],
        ),
        (
            "config-syntax.toml",
            &["config-syntax.toml", "line 1", "[vehicle"],
        ),
    ] {
        cases.push(case(
            &format!("config: {name}"),
            &["--config", &corpus(name), "config"],
            2,
            words,
        ));
    }
    // Sizes that once aborted on a failed allocation or ran for minutes are refused at once.
    for (name, text, key) in [
        (
            "config-huge-track.toml",
            "[track]\nlength_m = 1e12\n",
            "track.length_m",
        ),
        (
            "config-tiny-wavelength.toml",
            "[track]\nwavelength_min_m = 1e-9\n",
            "track.wavelength_min_m",
        ),
        (
            "config-many-components.toml",
            "[track]\ncomponents = 1000000000\n",
            "track.components",
        ),
        (
            "config-tiny-sequence.toml",
            "[segmentation]\nsequence_s = 1e-6\n",
            "segmentation.sequence_s",
        ),
    ] {
        let f = st.put(name, text);
        cases.push(case(
            &format!("config: {name}"),
            &["--config", &f, "validate", "--out", "r", "nothing.mcap"],
            2,
            &[name, "line 2", key],
        ));
    }
    cases.push(case(
        "fixture: 1e8 s schedule",
        &["fixture", "--out", "f.mcap", "--profile", "0-100000000:100"],
        2,
        &["--profile", "100000000", "6 h"],
    ));
    cases.push(case(
        "config: --quality QN3",
        &["validate", "--quality", "QN3", "--out", "r", "nothing.mcap"],
        2,
        &["QN3", "QN1"],
    ));
    run_cases(&st.dir, &cases);
}

/// Files below `dir`, as paths relative to it, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p.clone());
            }
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
        }
    }
    out.sort();
    out
}

/// A tmpfs of `size` mounted on `at` (options `opts`), unmounted on drop; `None` where mount
/// is not allowed here.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: &Path, opts: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(at).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
            .arg(at)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(at.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn output_corpus() {
    let st = Setup::new("output");
    let rec = st.put(
        "rec.mcap",
        mcap_bytes(&recording(SPEED_KMH), McapCompression::Zstd, true),
    );
    let validate = |out: &str| -> Vec<String> {
        ["validate", "--realizations", "2", "--out", out, &rec]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    // The recording has 2 sequences, fewer than comparison.min_sequences: the report is
    // written and the verdict is "inconclusive" (exit 3).
    let ok = run_in(&st.dir, &validate("rep"));
    assert_eq!(ok.code, 3, "{}", ok.stderr);
    assert!(!ok.stderr.contains("panicked"));
    let first = listing(&st.dir.join("rep"));
    assert!(first.contains(&"report.json".to_string()), "{first:?}");

    let mut cases = Vec::new();
    st.put("plain-file", "not a folder");
    cases.push(Case {
        name: "out: under a regular file".into(),
        args: validate("plain-file/rep"),
        code: 2,
        words: vec!["plain-file".into(), "not a directory".into()],
        sequences: None,
    });
    std::fs::create_dir(st.dir.join("mine")).unwrap();
    st.put("mine/notes.txt", "my notes");
    cases.push(Case {
        name: "out: existing non-report folder".into(),
        args: validate("mine"),
        code: 2,
        words: vec![
            "mine".into(),
            "not a bogieval report folder".into(),
            "choose another output folder".into(),
        ],
        sequences: None,
    });
    // Read-only: root ignores chmod, so a read-only tmpfs stands in for a folder we may not
    // write.
    let ro = Tmpfs::mount(&st.dir.join("ro"), "size=1m,ro");
    match &ro {
        Some(_) => cases.push(Case {
            name: "out: read-only folder".into(),
            args: validate("ro/rep"),
            code: 2,
            words: vec!["ro/.rep.tmp".into(), "read-only".into()],
            sequences: None,
        }),
        None => println!("skipped `out: read-only folder`: cannot mount a read-only tmpfs here"),
    }
    // Disk full: a 64 KiB tmpfs holds a stand-in old report, too small for the new one.
    let full = Tmpfs::mount(&st.dir.join("full"), "size=64k");
    if full.is_some() {
        std::fs::create_dir(st.dir.join("full/rep")).unwrap();
        st.put(
            "full/rep/report.json",
            r#"{"generator": "bogieval", "schema_version": 1, "note": "stand-in old report"}"#,
        );
        cases.push(Case {
            name: "out: disk full".into(),
            args: validate("full/rep"),
            code: 2,
            words: vec!["full/".into(), "no space left".into()],
            sequences: None,
        });
    } else {
        println!("skipped `out: disk full`: cannot mount a 64 KiB tmpfs here");
    }
    run_cases(&st.dir, &cases);

    // Nothing half-written is left anywhere, and what was there is untouched.
    assert_eq!(
        std::fs::read_to_string(st.dir.join("mine/notes.txt")).unwrap(),
        "my notes"
    );
    assert_eq!(listing(&st.dir.join("mine")), ["notes.txt"]);
    if full.is_some() {
        assert_eq!(listing(&st.dir.join("full")), ["rep", "rep/report.json"]);
        assert!(
            std::fs::read_to_string(st.dir.join("full/rep/report.json"))
                .unwrap()
                .contains("stand-in old report"),
            "the old report on the full disk was changed"
        );
    }
    if ro.is_some() {
        assert!(listing(&st.dir.join("ro")).is_empty());
    }
    drop(full);
    drop(ro);

    // An existing report is replaced whole: a stray file in it disappears, no temporary or
    // set-aside folder stays behind.
    st.put("rep/stray.txt", "left from before");
    let again = run_in(&st.dir, &validate("rep"));
    assert_eq!(again.code, 3, "{}", again.stderr);
    assert!(!again.stderr.contains("panicked"));
    assert_eq!(listing(&st.dir.join("rep")), first);
    let names: Vec<String> = listing(&st.dir)
        .into_iter()
        .filter(|p| !p.contains('/'))
        .collect();
    assert!(
        !names.iter().any(|n| n.starts_with('.')),
        "temporary folders left: {names:?}"
    );
}

/// A file that cannot be read is named once in every line about it (the ingest error already
/// starts with the file; it read "bad.csv: bad.csv: channel ..."), alone (nothing read, exit 2)
/// and beside a readable file (an error line and the warning that it was not used).
#[test]
fn an_unreadable_file_is_named_once() {
    let st = Setup::new("named-once");
    st.put("bad.csv", "time_s,axle1\n0,abc\n");
    st.put(
        "rec.mcap",
        mcap_bytes(&recording(SPEED_KMH), McapCompression::Zstd, true),
    );
    let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let named_once = |err: &str| {
        let lines: Vec<&str> = err.lines().filter(|l| l.contains("bad.csv")).collect();
        assert!(!lines.is_empty(), "{err}");
        for l in lines {
            assert_eq!(l.matches("bad.csv").count(), 1, "{l}");
        }
    };
    let alone = run_in(&st.dir, &args(&["validate", "--out", "r1", "bad.csv"]));
    assert_eq!(alone.code, 2, "{}", alone.stderr);
    assert!(alone.stderr.contains("no recording could be read"));
    named_once(&alone.stderr);
    let both = run_in(
        &st.dir,
        &args(&[
            "validate",
            "--realizations",
            "2",
            "--out",
            "r2",
            "bad.csv",
            "rec.mcap",
        ]),
    );
    assert!(!both.stderr.contains("panicked"), "{}", both.stderr);
    assert!(
        both.stderr.contains("error: bad.csv: ")
            && both
                .stderr
                .contains("the file was not used, the other files were"),
        "{}",
        both.stderr
    );
    named_once(&both.stderr);
}
