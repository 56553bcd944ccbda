//! NMEA 0183 and GPS CSV files, and merging them into a recording.

use bogieval::ingest::{IngestError, ReadOptions, gps, nmea, read_recording};
use bogieval::{Config, PerChannel, Recording};

/// `$body*hh` with the right checksum.
fn s(body: &str) -> String {
    let c = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{c:02X}")
}

fn rmc(time: &str, status: &str, knots: &str, date: &str) -> String {
    s(&format!(
        "GPRMC,{time},{status},4807.038,N,01131.000,E,{knots},084.4,{date},003.1,W,A"
    ))
}

fn parse(text: &str) -> Result<nmea::GpsLog, IngestError> {
    nmea::parse(text.as_bytes(), "log.nmea")
}

#[test]
fn rmc_speed_in_knots_and_time() {
    let text = [
        rmc("120000.00", "A", "10.0", "150324"),
        rmc("120001.50", "A", "20.0", "150324"),
    ]
    .join("\r\n");
    let log = parse(&text).unwrap();
    assert_eq!(log.samples.len(), 2);
    assert!((log.samples[0].speed_kmh - 18.52).abs() < 1e-12);
    // 2024-03-15 12:00:00 UTC
    assert_eq!(log.samples[0].t_utc_s, 1_710_504_000.0);
    assert_eq!(log.samples[1].t_utc_s - log.samples[0].t_utc_s, 1.5);
    assert!(log.has_date && log.warnings.is_empty());
}

#[test]
fn bad_checksum_is_counted_and_skipped() {
    let good = rmc("120000", "A", "10.0", "150324");
    let mut bad = rmc("120001", "A", "11.0", "150324");
    bad.replace_range(bad.len() - 2.., "00");
    let log = parse(&[good.clone(), bad, good.replace("120000", "120002")].join("\n")).unwrap();
    // the third line's checksum no longer matches either (time changed): two bad.
    assert_eq!(log.samples.len(), 1);
    assert_eq!(log.bad_sentences, 2);
    assert!(
        log.warnings[0].contains("2 bad NMEA sentence(s) skipped"),
        "{:?}",
        log.warnings
    );
    assert!(
        log.warnings[0].contains("the first on line 2: checksum 00 in the sentence, computed"),
        "{:?}",
        log.warnings
    );
}

#[test]
fn cut_sentence_is_counted() {
    let good = rmc("120000", "A", "10.0", "150324");
    let cut = &good[..30];
    let log = parse(&format!("{good}\n{cut}\n")).unwrap();
    assert_eq!(log.samples.len(), 1);
    assert_eq!(log.bad_sentences, 1);
    assert!(
        log.warnings[0].contains("line 2: no `*hh` checksum (sentence cut short?)"),
        "{:?}",
        log.warnings
    );
}

#[test]
fn status_v_is_skipped() {
    let text = [
        rmc("120000", "V", "", "150324"),
        rmc("120001", "A", "5.0", "150324"),
    ]
    .join("\n");
    let log = parse(&text).unwrap();
    assert_eq!(log.samples.len(), 1);
    assert_eq!(log.no_fix, 1);
    assert!(log.warnings.iter().any(|w| w.contains("1 sentence(s) without a GPS fix (RMC status V or mode N) skipped")));
}

#[test]
fn midnight_rollover() {
    // With dates: the date carries the day.
    let text = [
        rmc("235959.50", "A", "1", "311224"),
        rmc("000000.50", "A", "1", "010125"),
    ]
    .join("\n");
    let log = parse(&text).unwrap();
    assert_eq!(log.samples[1].t_utc_s - log.samples[0].t_utc_s, 1.0);
    // Without a date on the second: the time of day falling past midnight moves to the next day.
    let text = [
        rmc("235959.50", "A", "1", "311224"),
        rmc("000000.50", "A", "1", ""),
    ]
    .join("\n");
    let log = parse(&text).unwrap();
    assert_eq!(log.samples[1].t_utc_s - log.samples[0].t_utc_s, 1.0);
    // GGA time + VTG speed only (no dates at all).
    let text = [
        s("GPGGA,235959.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
        s("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,A"),
        s("GPGGA,000000.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
        s("GPVTG,054.7,T,034.4,M,005.5,N,011.2,K,A"),
    ]
    .join("\n");
    let log = parse(&text).unwrap();
    assert!(!log.has_date);
    assert_eq!(log.samples.len(), 2);
    assert_eq!(log.samples[1].t_utc_s - log.samples[0].t_utc_s, 1.0);
    assert_eq!(log.samples[1].speed_kmh, 11.2);
}

#[test]
fn vtg_after_rmc_is_redundant_and_before_any_time_is_counted() {
    let text = [
        s("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,A"),
        rmc("120000", "A", "5.5", "150324"),
        s("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,A"),
        s("GNVTG,054.7,T,034.4,M,005.5,N,,K,A"),
    ]
    .join("\n");
    let log = parse(&text).unwrap();
    assert_eq!(log.samples.len(), 1);
    assert_eq!(log.untimed, 1);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("1 VTG sentence(s) before any RMC/GGA time skipped"))
    );
}

#[test]
fn no_speed_at_all_is_an_error() {
    let e = parse("hello\n").unwrap_err().to_string();
    assert!(
        e.starts_with("log.nmea: no GPS speed in the NMEA log (1 lines, 1 bad sentences"),
        "{e}"
    );
}

fn small_recording(t0_abs_ns: u64) -> Recording {
    Recording {
        source: "r".into(),
        sample_rate_hz: 100.0,
        t0_abs_ns,
        accel: PerChannel::from_fn(|_| vec![0.0; 1000]),
        ..Default::default()
    }
}

#[test]
fn gps_csv_with_offset_merges() {
    let dir = tempfile::tempdir().unwrap();
    let gp = dir.path().join("speed.csv");
    std::fs::write(&gp, "# gps\ntime_s;speed_kmh\n1,5;100\n2,5;101\n3,5;\n").unwrap();
    let mut cfg = Config::default();
    cfg.channels.gps_time_offset_s = -0.5;
    let v = gps::read_gps(&gp, &cfg).unwrap();
    assert_eq!(v.len(), 2);
    assert_eq!((v[0].t_s, v[0].speed_kmh), (1.0, 100.0));
    // Merge via read_recording with a CSV recording.
    let rp = dir.path().join("rec.csv");
    let mut text = String::from("time_s,axle1,axle2,frame1,frame2\n");
    for i in 0..500 {
        text.push_str(&format!("{},1,2,3,4\n", i as f64 / 100.0));
    }
    std::fs::write(&rp, text).unwrap();
    let rec = read_recording(
        &rp,
        &cfg,
        &ReadOptions {
            strict: false,
            gps: Some(gp),
        },
    )
    .unwrap();
    assert_eq!(rec.speed.len(), 2);
    assert_eq!(rec.speed[1].t_s, 2.0);
}

#[test]
fn gps_csv_time_backwards_names_line() {
    let e = gps::read_gps_csv(
        "time_s,speed_kmh\n1,5\n0.5,6\n".as_bytes(),
        "g.csv",
        "time_s",
        "speed_kmh",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("g.csv: line 3, column 1 (`time_s`): time 0.5 s not after 1 s on line 2"),
        "{e}"
    );
}

#[test]
fn nmea_merges_on_absolute_time() {
    let dir = tempfile::tempdir().unwrap();
    let gp = dir.path().join("log.nmea");
    std::fs::write(
        &gp,
        [
            rmc("120002", "A", "10", "150324"),
            rmc("120003", "A", "11", "150324"),
        ]
        .join("\n"),
    )
    .unwrap();
    let cfg = Config::default();
    // A recording that started at 2024-03-15 12:00:00 UTC.
    let mut rec = small_recording(1_710_504_000 * 1_000_000_000);
    gps::merge_into(&mut rec, &gp, &cfg).unwrap();
    assert_eq!(rec.speed[0].t_s, 2.0);
    assert_eq!(rec.speed[1].t_s, 3.0);
    // Without absolute time the first fix is the start, with a warning.
    let mut rec = small_recording(0);
    gps::merge_into(&mut rec, &gp, &cfg).unwrap();
    assert_eq!(rec.speed[0].t_s, 0.0);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("first GPS fix is taken as its start"))
    );
}
