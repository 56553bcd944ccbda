//! The assembler: a file of named signals (the in-memory test double of a format reader) and
//! the channel map -> a recording. Map resolution and its errors, units, signs, time-stamped
//! channels, speed at any rate, damage, mixed rates, and the streaming read against the whole
//! read over random ways of cutting the file into pieces.

mod signals_support;

use bogieval::config::ChannelMap;
use bogieval::ingest::assemble::{self, Collector};
use bogieval::recording::{Recording, StreamEnd};
use bogieval::{CHANNELS, Config};
use proptest::prelude::*;
use signals_support::{Data, Delivery, MemSignals};

const NS: i128 = 1_000_000_000;

fn sine(rate: f64, n: usize, f_hz: f64, amp: f64, t0_ns: i128) -> Data {
    Data::Uniform {
        t0_ns,
        rate_hz: rate,
        values: (0..n)
            .map(|i| amp * (2.0 * std::f64::consts::PI * f_hz * i as f64 / rate).sin())
            .collect(),
    }
}

fn speed(rate: f64, seconds: f64, kmh: f64, t0_ns: i128) -> Data {
    let n = (rate * seconds) as usize;
    Data::Stamped {
        t_ns: (0..n)
            .map(|i| t0_ns + (i as f64 * 1e9 / rate) as i128)
            .collect(),
        values: vec![kmh; n],
    }
}

/// Four channels at 2048 Hz named `names`, 4 s, and a 10 Hz speed named `speed_name`.
fn four(names: [&str; 4], unit: Option<&str>, speed_name: &str) -> MemSignals {
    let mut f = MemSignals::new();
    for (k, n) in names.iter().enumerate() {
        f = f.with(
            n,
            unit,
            sine(2048.0, 8192, 3.0 + k as f64, 1.0 + k as f64, 0),
        );
    }
    f.with(speed_name, Some("km/h"), speed(10.0, 4.0, 100.0, 0))
}

/// Four channels in g named as a DAQ names them, in a group, and a speed.
fn daq_named() -> MemSignals {
    let names = ["AB1_Z", "AB2_Z", "BF1_Z", "BF2_Z"].map(|n| format!("Measurement/{n}"));
    four(names.each_ref().map(|n| n.as_str()), Some("g"), "GPS/Speed")
}

fn map(source: &str) -> Option<ChannelMap> {
    Some(ChannelMap {
        source: source.into(),
        field: None,
        unit: None,
        sign: 1.0,
        mean_of: Vec::new(),
        signs: Vec::new(),
    })
}

fn read(f: &MemSignals, cfg: &Config) -> Result<Recording, String> {
    assemble::read(f, "t.sig", cfg, false).map_err(|e| e.to_string())
}

fn raw(f: &MemSignals, k: usize) -> Vec<f64> {
    match &f.data[k] {
        Data::Uniform { values, .. } | Data::Stamped { values, .. } => values.clone(),
    }
}

#[test]
fn default_names_need_no_map() {
    let f = four(
        ["axle1", "axle2", "Frame1", "/accel/frame2"],
        None,
        "speed_kmh",
    );
    let rec = read(&f, &Config::default()).unwrap();
    assert_eq!(rec.sample_rate_hz, 2048.0);
    assert_eq!(rec.len(), 8192);
    for c in CHANNELS {
        let want = raw(&f, c.index());
        for (a, b) in rec.accel.get(c).iter().zip(&want) {
            assert_eq!(*a, *b as f32);
        }
    }
    assert_eq!(rec.speed.len(), 40);
    assert_eq!(rec.speed[1].t_s, 0.1);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
}

#[test]
fn tables_pick_signals_by_name_group_and_unit_and_sign() {
    let f = daq_named();
    let mut cfg = Config::default();
    cfg.channels.axle1 = map("AB1_Z"); // the channel's name without its group
    cfg.channels.axle2 = map("Measurement/AB2_Z");
    cfg.channels.frame1 = map("measurement/bf1_z"); // case does not matter
    cfg.channels.frame2 = map("BF2_Z");
    cfg.channels.frame2.as_mut().unwrap().sign = -1.0;
    cfg.channels.frame1.as_mut().unwrap().unit = Some("mg".into()); // overrides the file
    cfg.channels.speed = map("GPS/Speed");
    let rec = read(&f, &cfg).unwrap();
    let g = 9.80665;
    for (c, factor) in CHANNELS.iter().zip([g, g, g * 1e-3, -g]) {
        let want = raw(&f, c.index());
        for (a, b) in rec.accel.get(*c).iter().zip(&want) {
            assert_eq!(*a, (b * factor) as f32, "{c}");
        }
    }
    assert_eq!(rec.speed[0].speed_kmh, 100.0);
}

#[test]
fn speed_units_and_irregular_gps() {
    let mut f = four(["axle1", "axle2", "frame1", "frame2"], None, "unused");
    // Irregular fixes, 1 to 10 Hz, in m/s.
    let t: Vec<i128> = [0.0, 0.1, 0.35, 1.35, 1.4, 2.9]
        .iter()
        .map(|s| (s * 1e9) as i128)
        .collect();
    let v = vec![10.0, 10.5, f64::NAN, 11.0, 11.0, 12.0];
    f = f.with("gnss", Some("m/s"), Data::Stamped { t_ns: t, values: v });
    let mut cfg = Config::default();
    cfg.channels.speed = map("gnss");
    let rec = read(&f, &cfg).unwrap();
    let kmh: Vec<f64> = rec.speed.iter().map(|s| s.speed_kmh).collect();
    assert_eq!(kmh.len(), 5);
    for (a, b) in kmh.iter().zip([36.0, 37.8, 39.6, 39.6, 43.2]) {
        assert!((a - b).abs() < 1e-12, "{kmh:?}");
    }
    assert_eq!(rec.speed[2].t_s, 1.35);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("1 speed sample(s)") && w.contains("`gnss`")),
        "{:?}",
        rec.warnings
    );
    // The unit may be given; knots.
    cfg.channels.speed.as_mut().unwrap().unit = Some("knots".into());
    let rec = read(&f, &cfg).unwrap();
    assert!((rec.speed[0].speed_kmh - 18.52).abs() < 1e-12);
}

#[test]
fn a_missing_signal_lists_the_nearest_names_and_what_the_file_holds() {
    let f = daq_named();
    let mut cfg = Config::default();
    cfg.channels.axle1 = map("Measurement/AB1-Z");
    let e = read(&f, &cfg).unwrap_err();
    for w in [
        "t.sig",
        "channel `axle1`",
        "signal `Measurement/AB1-Z`, from [channels.axle1]",
        "not found",
        "nearest: `Measurement/AB1_Z`",
        "the file holds 5 signal(s)",
        "`GPS/Speed` (km/h)",
        "`Measurement/BF2_Z` (g, 2048 Hz)",
        "bogieval inspect t.sig",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // Without a table, the defaults are named in the error.
    let e = read(&f, &Config::default()).unwrap_err();
    for w in [
        "channel `axle1`",
        "no [channels.axle1] table",
        "`/accel/axle1` or `axle1`",
        "not found",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // A name far from every signal says so.
    cfg.channels.axle1 = map("zzzzzzzzzzzzzz");
    let e = read(&f, &cfg).unwrap_err();
    assert!(e.contains("no name in the file is close"), "{e}");
}

#[test]
fn an_ambiguous_name_lists_the_candidates() {
    let f = four(["A/AB1_Z", "B/AB1_Z", "frame1", "frame2"], None, "speed");
    let mut cfg = Config::default();
    cfg.channels.axle1 = map("AB1_Z");
    cfg.channels.axle2 = map("A/AB1_Z");
    let e = read(&f, &cfg).unwrap_err();
    for w in [
        "channel `axle1`",
        "is ambiguous",
        "2 signals",
        "`A/AB1_Z`, `B/AB1_Z`",
        "full name",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // Fields: a message with several numeric fields needs `field`.
    let mut f = MemSignals::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let d = sine(1000.0, 4000, 2.0, 1.0 + k as f64, 0);
        f = f.with("/imu", None, d);
        f.infos.last_mut().unwrap().field = Some(format!("linear_acceleration.{axis}"));
    }
    for n in ["axle2", "frame1", "frame2"] {
        f = f.with(n, None, sine(1000.0, 4000, 2.0, 1.0, 0));
    }
    cfg.channels.axle1 = map("/imu");
    cfg.channels.axle2 = None;
    let e = read(&f, &cfg).unwrap_err();
    assert!(
        e.contains("is ambiguous")
            && e.contains("field `linear_acceleration.z`")
            && e.contains("set `field`"),
        "{e}"
    );
    cfg.channels.axle1.as_mut().unwrap().field = Some("linear_acceleration.z".into());
    let rec = read(&f, &cfg).unwrap();
    assert_eq!(rec.accel.axle1[1], raw(&f, 2)[1] as f32);
    // A wrong field is found near the right ones.
    cfg.channels.axle1.as_mut().unwrap().field = Some("linear_acceleration.w".into());
    let e = read(&f, &cfg).unwrap_err();
    assert!(
        e.contains("not found") && e.contains("nearest: `/imu` field"),
        "{e}"
    );
}

#[test]
fn units_from_the_file_and_their_errors() {
    let f = four(
        ["axle1", "axle2", "frame1", "frame2"],
        Some("m/s\u{b2}"),
        "speed",
    );
    let rec = read(&f, &Config::default()).unwrap();
    assert_eq!(rec.accel.axle2[5], raw(&f, 1)[5] as f32);
    // An unknown unit in the file is an error naming the signal and the fix...
    let f = four(["axle1", "axle2", "frame1", "frame2"], Some("V"), "speed");
    let e = read(&f, &Config::default()).unwrap_err();
    for w in [
        "signal `axle1`",
        "mapped to axle1",
        "\"V\"",
        "m/s^2",
        "unit = ",
        "[channels.axle1]",
    ] {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
    // ... unless the map says the unit.
    let mut cfg = Config::default();
    for (q, n) in [("axle1", 0), ("axle2", 1), ("frame1", 2), ("frame2", 3)] {
        let m = Some(ChannelMap {
            source: q.into(),
            field: None,
            unit: Some("g".into()),
            sign: 1.0,
            mean_of: Vec::new(),
            signs: Vec::new(),
        });
        match n {
            0 => cfg.channels.axle1 = m,
            1 => cfg.channels.axle2 = m,
            2 => cfg.channels.frame1 = m,
            _ => cfg.channels.frame2 = m,
        }
    }
    let rec = read(&f, &cfg).unwrap();
    assert_eq!(rec.accel.frame1[7], (raw(&f, 2)[7] * 9.80665) as f32);
    // A speed mapped to an acceleration signal is caught by its unit.
    let f = four(["axle1", "axle2", "frame1", "frame2"], Some("g"), "x");
    cfg = Config::default();
    cfg.channels.speed = map("frame2");
    let e = read(&f, &cfg).unwrap_err();
    assert!(e.contains("\"g\"") && e.contains("not a speed unit"), "{e}");
    // Without any unit: channels.accel_unit, m/s^2 by default.
    let f = four(["axle1", "axle2", "frame1", "frame2"], None, "speed");
    cfg = Config::default();
    cfg.channels.accel_unit = bogieval::config::AccelUnit::G;
    let rec = read(&f, &cfg).unwrap();
    assert_eq!(rec.accel.axle1[9], (raw(&f, 0)[9] * 9.80665) as f32);
}

#[test]
fn time_stamped_channels_at_any_rate_and_gaps() {
    // One sample per stamp at 1000 Hz, with 0.5 s missing from axle2.
    let mut f = MemSignals::new();
    for (k, n) in ["axle1", "axle2", "frame1", "frame2"].iter().enumerate() {
        let (t, v): (Vec<i128>, Vec<f64>) = (0..3000)
            .filter(|&i| k != 1 || !(1000..1500).contains(&i))
            .map(|i| (5 * NS + i as i128 * 1_000_000, i as f64))
            .unzip();
        f = f.with(n, None, Data::Stamped { t_ns: t, values: v });
    }
    let rec = read(&f, &Config::default()).unwrap();
    assert_eq!(rec.sample_rate_hz, 1000.0);
    assert_eq!(rec.len(), 3000);
    assert!(rec.accel.axle2[1000..1500].iter().all(|v| v.is_nan()));
    assert_eq!(rec.accel.axle2[1500], 1500.0);
    assert!(
        rec.flags
            .iter()
            .any(|g| g.reason.contains("block gap of 0.500 s") && (g.t_start_s - 1.0).abs() < 1e-9),
        "{:?}",
        rec.flags
    );
}

#[test]
fn damage_keeps_the_data_before_it_and_strict_refuses() {
    let mut f = four(["axle1", "axle2", "frame1", "frame2"], None, "speed");
    f.cut_at_ns = Some(3 * NS);
    let rec = read(&f, &Config::default()).unwrap();
    assert_eq!(rec.len(), 3 * 2048);
    let d = rec.damage.as_ref().unwrap();
    assert_eq!((d.byte_offset, d.last_good_t_s), (4096, 3.0));
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("damaged or cut short at byte 4096"))
    );
    let e = assemble::read(&f, "t.sig", &Config::default(), true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("byte 4096") && e.contains("strict"), "{e}");
    // Cut before one channel has any data: an error, with the damage.
    f.cut_at_ns = Some(0);
    let e = read(&f, &Config::default()).unwrap_err();
    assert!(
        e.contains("has no samples") && e.contains("damaged at byte 4096"),
        "{e}"
    );
}

#[test]
fn mixed_rates_meet_at_the_lowest_and_say_so() {
    let mut f = MemSignals::new();
    let rates = [5120.0, 2560.0, 2048.0, 51200.0];
    for (k, n) in ["axle1", "axle2", "frame1", "frame2"].iter().enumerate() {
        let r = rates[k];
        f = f.with(
            n,
            None,
            sine(r, (r * 6.0) as usize, 7.0, 1.0, NS / 1000 * k as i128),
        );
    }
    f = f.with("speed", None, speed(1.0, 6.0, 80.0, 0));
    let rec = read(&f, &Config::default()).unwrap();
    assert_eq!(rec.sample_rate_hz, 2048.0);
    // frame1 is at the common rate: its samples are its own.
    let own = raw(&f, 2);
    let lead = rec.accel.frame1.iter().take_while(|v| v.is_nan()).count();
    assert_eq!(rec.accel.frame1[lead], own[0] as f32);
    assert_eq!(rec.accel.frame1[lead + 100], own[100] as f32);
    // The others are the same 7 Hz sine on the common grid, whose sample `lead` is frame1's
    // first, at 2 ms on the file's clock.
    for c in [
        bogieval::Channel::Axle1,
        bogieval::Channel::Axle2,
        bogieval::Channel::Frame2,
    ] {
        let start_s = 1e-3 * c.index() as f64;
        let mut worst: f64 = 0.0;
        let mut n = 0;
        for (i, &v) in rec.accel.get(c).iter().enumerate() {
            if v.is_nan() {
                continue;
            }
            let t = 2e-3 + (i as f64 - lead as f64) / 2048.0 - start_s;
            let want = (2.0 * std::f64::consts::PI * 7.0 * t).sin();
            worst = worst.max((f64::from(v) - want).abs());
            n += 1;
        }
        assert!(n > 12_000, "{c}: {n}");
        assert!(worst < 2e-5, "{c}: worst deviation {worst}");
    }
    let note = rec
        .warnings
        .iter()
        .find(|w| w.contains("channels at different rates"))
        .unwrap_or_else(|| panic!("{:?}", rec.warnings));
    for w in [
        "`axle1` (`axle1` from 5120 Hz)",
        "`frame2` (`frame2` from 51200 Hz)",
        "resampled to 2048 Hz",
        "anti-alias",
        "512 Hz",
        "100 dB",
        "km/h",
    ] {
        assert!(note.contains(w), "`{w}` not in: {note}");
    }
    // No trim warning for the filter's span: the note says it.
    assert!(
        !rec.warnings.iter().any(|w| w.contains("trimmed")),
        "{:?}",
        rec.warnings
    );
}

/// Stream `f` into a collector and build the recording from it.
fn streamed(f: &MemSignals, cfg: &Config) -> Option<(Recording, StreamEnd)> {
    let mut col = Collector::new();
    let end = assemble::stream(f, "t.sig", cfg, false, &mut col, &|| {}).ok()?;
    let rec = col.into_recording("t.sig", 0, end.clone());
    Some((rec, end))
}

fn same(a: &Recording, b: &Recording) {
    assert_eq!(a.sample_rate_hz, b.sample_rate_hz);
    for c in CHANNELS {
        let (x, y) = (a.accel.get(c), b.accel.get(c));
        assert_eq!(x.len(), y.len(), "{c}");
        assert!(
            x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{c} differs"
        );
    }
    assert_eq!(a.flags, b.flags);
    assert_eq!(a.speed, b.speed);
    assert_eq!(a.warnings, b.warnings);
    assert_eq!(a.damage, b.damage);
}

/// Mixed rates, a gap, late starts, NaN values and a clipped stretch.
fn awkward(cut: bool) -> MemSignals {
    let mut f = MemSignals::new();
    let rates = [2048.0, 2000.0, 5120.0 / 3.0, 2048.0];
    for (k, n) in ["axle1", "axle2", "frame1", "frame2"].iter().enumerate() {
        let r = rates[k];
        let mut d = sine(
            r,
            (r * 8.0) as usize,
            5.0 + k as f64,
            2.0,
            (k as i128) * NS / 7,
        );
        if let Data::Uniform { values, .. } = &mut d {
            if k == 1 {
                values[3000..3100].fill(600.0); // clipping, on a resampled channel
            }
            if k == 3 {
                values[5000] = f64::NAN;
            }
        }
        f = f.with(n, None, d);
    }
    // A gap in axle1: the same channel as time stamps on its grid, 0.25 s missing.
    if let Data::Uniform { values, .. } = f.data[0].clone() {
        let (t, v): (Vec<i128>, Vec<f64>) = values
            .iter()
            .enumerate()
            .filter(|(i, _)| !(4096..4608).contains(i))
            .map(|(i, &v)| ((i as f64 * 1e9 / 2048.0).round() as i128, v))
            .unzip();
        f.data[0] = Data::Stamped { t_ns: t, values: v };
        f.infos[0].rate_hz = None;
    }
    f = f.with("speed", None, speed(2.0, 8.0, 90.0, -NS));
    if cut {
        f.cut_at_ns = Some(6 * NS + 12345);
    }
    f
}

#[test]
fn streaming_gives_the_whole_read_on_an_awkward_file() {
    for cut in [false, true] {
        let f = awkward(cut);
        let whole = read(&f, &Config::default()).unwrap();
        let (s, end) = streamed(&f, &Config::default()).expect("streams");
        same(&s, &whole);
        assert_eq!(end.len, whole.len());
        assert!(
            whole
                .flags
                .iter()
                .any(|g| g.reason.contains("clipping in `axle2` at its own rate"))
        );
        assert!(whole.flags.iter().any(|g| g.reason.contains("block gap")));
        assert!(whole.flags.iter().any(|g| g.reason.contains("non-finite")));
        assert!(whole.flags.iter().any(|g| g.reason.contains("starts")));
        assert_eq!(whole.damage.is_some(), cut);
    }
}

#[test]
fn streaming_gives_up_where_only_a_whole_read_is_right() {
    // Speed out of time order: the whole read sorts it (with a warning).
    let mut f = four(["axle1", "axle2", "frame1", "frame2"], None, "speed");
    if let Data::Stamped { t_ns, .. } = &mut f.data[4] {
        t_ns.swap(3, 4);
    }
    f.delivery = Delivery::Sequential { piece: 1000 };
    assert!(streamed(&f, &Config::default()).is_none());
    let rec = read(&f, &Config::default()).unwrap();
    assert!(rec.speed.windows(2).all(|w| w[0].t_s <= w[1].t_s));
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("not in time order; sorted"))
    );
    // A time-stamped channel whose rate is not a whole number of Hz.
    let mut f = four(["axle1", "axle2", "frame1", "frame2"], None, "speed");
    f.data[1] = Data::Stamped {
        t_ns: (0..4000)
            .map(|i| (i as f64 * 1e9 / 1234.567) as i128)
            .collect(),
        values: vec![0.5; 4000],
    };
    assert!(streamed(&f, &Config::default()).is_none());
    let rec = read(&f, &Config::default()).unwrap();
    assert!(
        (rec.sample_rate_hz - 1234.567).abs() < 0.01,
        "{}",
        rec.sample_rate_hz
    );
}

#[test]
fn without_speed_the_stream_warns_as_the_whole_read_does() {
    let f = four(["axle1", "axle2", "frame1", "frame2"], None, "not_a_speed");
    let (rec, _) = streamed(&f, &Config::default()).unwrap();
    assert!(rec.speed.is_empty());
    let w = rec.warnings.join("\n");
    assert!(
        w.contains("no GPS speed") && w.contains("[channels.speed]") && w.contains("--gps"),
        "{w}"
    );
}

#[test]
fn rates_far_apart_are_refused() {
    let mut f = four(["axle1", "axle2", "frame1", "frame2"], None, "speed");
    f.data[3] = sine(1.0, 4, 0.1, 1.0, 0);
    f.infos[3].rate_hz = Some(1.0);
    let e = read(&f, &Config::default()).unwrap_err();
    assert!(
        e.contains("channel `axle1`")
            && e.contains("2048 Hz")
            && e.contains("`frame2`")
            && e.contains("1024 times"),
        "{e}"
    );
    assert!(streamed(&f, &Config::default()).is_none());
}

/// What an adversarial reader may hand over: pieces with any times, rates and values.
#[derive(Debug, Clone)]
enum Wild {
    Block {
        t_ms: i64,
        rate: f64,
        values: Vec<f64>,
    },
    Stamped {
        t_ms: Vec<i64>,
        values: Vec<f64>,
    },
}

/// A reader that delivers the given pieces as they are, in order.
struct WildFile {
    infos: Vec<bogieval::ingest::source::SignalInfo>,
    pieces: Vec<(usize, Wild)>,
}

impl bogieval::ingest::source::SignalFile for WildFile {
    fn format_name(&self) -> String {
        "wild".into()
    }
    fn start_ns(&self) -> Option<i128> {
        None
    }
    fn properties(&self) -> Vec<(String, String)> {
        Vec::new()
    }
    fn signals(&self) -> &[bogieval::ingest::source::SignalInfo] {
        &self.infos
    }
    fn read(
        &self,
        wanted: &[usize],
        sink: &mut dyn bogieval::ingest::source::PieceSink,
    ) -> Result<bogieval::ingest::source::ReadEnd, bogieval::ingest::IngestError> {
        use bogieval::ingest::source::Piece;
        for (s, p) in &self.pieces {
            let Some(w) = wanted.iter().position(|x| x == s) else {
                continue;
            };
            match p {
                Wild::Block { t_ms, rate, values } => sink.piece(
                    w,
                    Piece::Block {
                        t_ns: *t_ms as i128 * 1_000_000,
                        rate_hz: *rate,
                        values,
                    },
                )?,
                Wild::Stamped { t_ms, values } => {
                    let t: Vec<i128> = t_ms.iter().map(|&t| t as i128 * 1_000_000).collect();
                    sink.piece(w, Piece::Stamped { t_ns: &t, values })?
                }
            }
        }
        Ok(Default::default())
    }
}

fn wild_piece() -> impl Strategy<Value = (usize, Wild)> {
    let value = prop_oneof![
        8 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ];
    let rate = prop_oneof![
        4 => Just(100.0f64),
        2 => Just(250.0),
        1 => Just(0.05),
        1 => Just(-1.0),
        1 => Just(f64::NAN),
        1 => Just(1e7),
        1 => 1.0f64..200_000.0,
    ];
    let block = (
        -2000i64..20_000,
        rate,
        prop::collection::vec(value.clone(), 0..300),
    )
        .prop_map(|(t_ms, rate, values)| Wild::Block { t_ms, rate, values });
    let stamped = (
        prop::collection::vec(-2000i64..20_000, 0..40),
        prop::collection::vec(value, 0..40),
    )
        .prop_map(|(t_ms, values)| Wild::Stamped { t_ms, values });
    (0usize..5, prop_oneof![block, stamped])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Whatever a reader hands over, the assembler answers with a recording or an error,
    /// never a panic, and where the stream and the whole read both answer, they agree.
    #[test]
    fn any_reader_output_gets_an_answer(pieces in prop::collection::vec(wild_piece(), 0..40)) {
        let infos = ["axle1", "axle2", "frame1", "frame2", "speed"]
            .iter()
            .map(|n| bogieval::ingest::source::SignalInfo { name: n.to_string(), ..Default::default() })
            .collect();
        let f = WildFile { infos, pieces };
        let cfg = Config::default();
        let whole = assemble::read(&f, "w", &cfg, false);
        let mut col = Collector::new();
        let s = assemble::stream(&f, "w", &cfg, false, &mut col, &|| {});
        if let (Ok(w), Ok(end)) = (&whole, s) {
            let mut streamed = col.into_recording("w", 0, end);
            // A stream without speed says so at its end; the whole read leaves that warning to
            // `read_recording`, which may first merge a `--gps` log (a rare draw with no speed
            // piece in a readable file hit this: it is the documented split, not a mismatch).
            if w.speed.is_empty() {
                streamed.warnings.retain(|m| !m.contains(": no GPS speed: "));
            }
            same(&streamed, w);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// However the file is cut into pieces, the streamed recording is the whole read's, bit
    /// for bit.
    #[test]
    fn any_chunking_streams_to_the_whole_read(
        lengths in prop::collection::vec(0.001f64..1.5, 1..6),
        max_piece in prop::sample::select(vec![1usize, 7, 100, 4096, usize::MAX]),
        sequential in any::<bool>(),
        cut in any::<bool>(),
    ) {
        let mut f = awkward(cut);
        let whole = read(&f, &Config::default()).unwrap();
        f.delivery = if sequential {
            Delivery::Sequential { piece: max_piece.min(1 << 20) }
        } else {
            Delivery::Windows { lengths_s: lengths, max_piece }
        };
        let (s, _) = streamed(&f, &Config::default()).expect("streams");
        same(&s, &whole);
        let again = read(&f, &Config::default()).unwrap();
        same(&again, &whole);
    }
}
