//! CSV recordings: the accepted variants and every refused one, with the words of the message.

use bogieval::config::AccelUnit;
use bogieval::ingest::csv as icsv;
use bogieval::ingest::{IngestError, ReadOptions, read_recording};
use bogieval::{Config, Recording};

fn read(text: &str) -> Result<Recording, IngestError> {
    icsv::read(text.as_bytes(), "rec.csv", &Config::default())
}

fn err(text: &str) -> String {
    let e = read(text).unwrap_err().to_string();
    assert!(e.starts_with("rec.csv"), "{e}");
    e
}

/// `n` rows at 100 Hz with the given delimiter; speed every 10th row.
fn rows(n: usize, d: &str) -> String {
    let mut s = format!("time_s{d}axle1{d}axle2{d}frame1{d}frame2{d}speed_kmh\n");
    for i in 0..n {
        let sp = if i % 10 == 0 {
            format!("{}", 50 + i)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "{}{d}{}{d}{}{d}{}{d}{}{d}{sp}\n",
            i as f64 / 100.0,
            i,
            -(i as f64),
            0.5,
            1.25
        ));
    }
    s
}

#[test]
fn comma_semicolon_tab_are_detected() {
    for d in [",", ";", "\t"] {
        let rec = read(&rows(50, d)).unwrap();
        assert_eq!(rec.len(), 50);
        assert_eq!(rec.sample_rate_hz, 100.0);
        assert_eq!(rec.accel.axle1[49], 49.0);
        assert_eq!(rec.accel.axle2[49], -49.0);
        assert_eq!(rec.speed.len(), 5);
        assert_eq!((rec.speed[2].t_s, rec.speed[2].speed_kmh), (0.2, 70.0));
    }
}

#[test]
fn decimal_comma_with_semicolon() {
    let text = rows(30, ";").replace("0.5", "0,5").replace("1.25", "1,25");
    let text = text.replace(";0.2;", ";0,2;");
    let rec = read(&text).unwrap();
    assert_eq!(rec.accel.frame1[3], 0.5);
    assert_eq!(rec.accel.frame2[3], 1.25);
}

#[test]
fn decimal_comma_with_comma_delimiter_is_refused() {
    let text = "time_s,axle1,axle2,frame1,frame2\n0,0,1,5,2,3\n";
    let e = err(text);
    assert!(
        e.contains("line 2: 6 cells; a decimal comma with the `,` delimiter is ambiguous"),
        "{e}"
    );
}

#[test]
fn bom_crlf_and_comments_are_accepted() {
    let text = format!(
        "\u{feff}# logger 7\r\n{}",
        rows(20, ",")
            .replace('\n', "\r\n")
            .replacen("\r\n", "\r\n# mid comment\r\n", 3)
    );
    let rec = read(&text).unwrap();
    assert_eq!(rec.len(), 20);
    assert_eq!(rec.accel.frame2[19], 1.25);
}

#[test]
fn missing_column() {
    let e = err("time_s,axle1,axle2,frame1\n0,1,2,3\n");
    assert!(e.contains("channel `frame2` (column `frame2`) not found in the header on line 1; present are columns `time_s`, `axle1`, `axle2`, `frame1`"), "{e}");
}

#[test]
fn non_numeric_cell_names_line_and_column() {
    let text = rows(10, ",").replace("\n0.05,5,", "\n0.05,five,");
    let e = err(&text);
    assert!(
        e.contains("line 7, column 2 (`axle1`): `five` is not a number, expected a number"),
        "{e}"
    );
}

#[test]
fn time_backwards_and_duplicated() {
    let text = rows(10, ",").replace("\n0.05,", "\n0.03,");
    let e = err(&text);
    assert!(
        e.contains(
            "line 7, column 1 (`time_s`): time goes backwards: 0.03 s after 0.04 s on line 6"
        ),
        "{e}"
    );
    let text = rows(10, ",").replace("\n0.05,", "\n0.04,");
    let e = err(&text);
    assert!(
        e.contains("line 7, column 1 (`time_s`): duplicated time: 0.04 s after 0.04 s on line 6"),
        "{e}"
    );
}

#[test]
fn time_jump_is_a_flagged_gap() {
    let mut text = rows(100, ",");
    text.push_str("3.0,1,1,1,1,\n3.01,2,2,2,2,\n");
    let rec = read(&text).unwrap();
    assert_eq!(rec.len(), 302);
    assert!(rec.accel.axle1[100..300].iter().all(|v| v.is_nan()));
    assert_eq!(rec.flags.len(), 4);
    assert!(
        rec.flags[0]
            .reason
            .starts_with("block gap of 2.000 s (200 samples missing)"),
        "{}",
        rec.flags[0].reason
    );
}

#[test]
fn off_grid_time_is_an_error() {
    let mut text = rows(100, ",");
    text.push_str("1.0049,1,1,1,1,\n");
    let e = err(&text);
    assert!(
        e.contains(
            "line 102, column 1 (`time_s`): time 1.0049 s lies 0.490 samples off the 100 Hz grid"
        ),
        "{e}"
    );
}

#[test]
fn empty_and_headerless() {
    assert_eq!(
        err(""),
        "rec.csv: empty file: expected a header row and data rows"
    );
    assert!(err("# only a comment\n").contains("no header row"));
    let e = err("0,1,2,3,4\n0.01,1,2,3,4\n");
    // A first row of numbers is a table without a header: columns by position.
    assert!(e.contains("channel `time` (column `time_s`) not found among the columns of a file without a header (line 1 is data; columns are named by position, `1`, `2`, ...); present are columns `1`, `2`, `3`, `4`, `5`"), "{e}");
}

#[test]
fn wrong_cell_count() {
    let e = err("time_s;axle1;axle2;frame1;frame2\n0;1;2;3\n");
    assert!(
        e.contains("line 2: 4 cells, expected 5 cells as in the header"),
        "{e}"
    );
}

#[test]
fn unit_g_and_mapped_names() {
    let mut cfg = Config::default();
    cfg.channels.accel_unit = AccelUnit::G;
    cfg.channels.axle1_column = "A1".into();
    cfg.channels.time_column = "t".into();
    let text = rows(10, ",").replacen("time_s,axle1", "\"t\",\"A1\"", 1);
    let rec = icsv::read(text.as_bytes(), "g.csv", &cfg).unwrap();
    assert_eq!(rec.accel.axle1[2], (2.0f64 * 9.80665) as f32);
}

#[test]
fn read_recording_picks_csv_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.txt");
    std::fs::write(&p, rows(40, "\t")).unwrap();
    let rec = read_recording(&p, &Config::default(), &ReadOptions::default()).unwrap();
    assert_eq!(rec.len(), 40);
    let q = dir.path().join("run.dat");
    std::fs::write(&q, rows(4, ",")).unwrap();
    let e = read_recording(&q, &Config::default(), &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("unknown format"), "{e}");
    // Content named .mcap that is not MCAP: a clean format error.
    let m = dir.path().join("run.mcap");
    std::fs::write(&m, rows(4, ",")).unwrap();
    let e = read_recording(&m, &Config::default(), &ReadOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("run.mcap: not a readable MCAP file: Bad magic number"),
        "{e}"
    );
    // An MCAP file named .csv is read as MCAP (content wins).
    let rec = Recording {
        source: "x".into(),
        sample_rate_hz: 100.0,
        accel: bogieval::PerChannel::from_fn(|_| vec![1.0; 50]),
        ..Default::default()
    };
    let mut buf = std::io::Cursor::new(Vec::new());
    bogieval::ingest::mcap::write(&rec, &mut buf, &Default::default()).unwrap();
    let mc = dir.path().join("really_mcap.csv");
    std::fs::write(&mc, buf.into_inner()).unwrap();
    assert_eq!(
        read_recording(&mc, &Config::default(), &ReadOptions::default())
            .unwrap()
            .len(),
        50
    );
}

#[test]
fn absurd_rate_from_times_is_refused() {
    let mut text = String::from("time_s,axle1,axle2,frame1,frame2\n");
    for i in 0..100 {
        text.push_str(&format!("{},1,2,3,4\n", i as f64 * 1e-9));
    }
    let e = err(&text);
    assert!(e.contains("times spaced for a sample rate of 1000000000 Hz, expected a sample rate up to 100000 Hz"), "{e}");
}

/// The same 40 rows at 100 Hz as DAQ software may write them.
fn daq_rows(head: &str, time: impl Fn(usize) -> String, d: &str) -> String {
    let mut s = head.to_string();
    for i in 0..40 {
        s.push_str(&format!("{}{d}{i}{d}1{d}2{d}3\n", time(i)));
    }
    s
}

#[test]
fn units_from_a_units_row_or_the_header_cell() {
    // Time in ms, axle1 in g from the units row.
    let text = daq_rows(
        "time_s;axle1;axle2;frame1;frame2\nms;g;m/s^2;m/s^2;m/s^2\n",
        |i| format!("{}", i * 10),
        ";",
    );
    let rec = read(&text).unwrap();
    assert_eq!(rec.sample_rate_hz, 100.0);
    assert_eq!(rec.accel.axle1[3], (3.0 * 9.80665f64) as f32);
    assert_eq!(rec.accel.axle2[3], 1.0);
    // Units in brackets in the header cells; the time column found by its name.
    let text = daq_rows(
        "Time [s],axle1 (mg),axle2,frame1,frame2\n",
        |i| format!("{}", i as f64 / 100.0),
        ",",
    );
    let mut cfg = Config::default();
    cfg.channels.axle1_column = "axle1 (mg)".into();
    let rec = icsv::read(text.as_bytes(), "b.csv", &cfg).unwrap();
    assert_eq!(rec.accel.axle1[2], (2.0 * 9.80665e-3f64) as f32);
    // A time unit bogieval does not know: the line and the column.
    let text = daq_rows(
        "time_s;axle1;axle2;frame1;frame2\nfortnights;g;g;g;g\n",
        |i| i.to_string(),
        ";",
    );
    let e = err(&text);
    assert!(
        e.contains("line 2, column 1 (`time_s`): unit `fortnights` for the time column, expected a time unit"),
        "{e}"
    );
}

#[test]
fn rows_without_a_time_column() {
    let head = "Sample interval: 10 ms\naxle1;axle2;frame1;frame2\n";
    let mut text = head.to_string();
    for i in 0..40 {
        text.push_str(&format!("{i};1;2;3\n"));
    }
    let rec = read(&text).unwrap();
    assert_eq!((rec.sample_rate_hz, rec.len()), (100.0, 40));
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("metadata before the header (line 2): `Sample interval` = `10 ms`")),
        "{:?}",
        rec.warnings
    );
    // channels.rate_hz (--rate) wins over the file's, and says so.
    let mut cfg = Config::default();
    cfg.channels.rate_hz = Some(200.0);
    let rec = icsv::read(text.as_bytes(), "r.csv", &cfg).unwrap();
    assert_eq!(rec.sample_rate_hz, 200.0);
    assert!(
        rec.warnings.iter().any(|w| w.contains(
            "channels.rate_hz (--rate) = 200 Hz overrides the file's `Sample interval` = `10 ms`"
        )),
        "{:?}",
        rec.warnings
    );
    // A tab-separated row of empty cells holds its place (a dropout), as NaN, flagged.
    let mut tabbed = String::from("Sample rate\t100\naxle1\taxle2\tframe1\tframe2\n");
    for i in 0..40 {
        tabbed.push_str(&if i == 20 {
            "\t\t\t\n".to_string()
        } else {
            format!("{i}\t1\t2\t3\n")
        });
    }
    let rec = read(&tabbed).unwrap();
    assert_eq!(rec.len(), 40);
    assert!(rec.accel.axle1[20].is_nan() && rec.accel.axle1[21] == 21.0);
    assert!(!rec.flags.is_empty());
    // With a time column the rate is the times': channels.rate_hz is not used, and said so.
    let rec = icsv::read(rows(40, ",").as_bytes(), "t.csv", &cfg).unwrap();
    assert_eq!(rec.sample_rate_hz, 100.0);
    assert!(rec.warnings.iter().any(|w| w.contains("is not used")));
}
