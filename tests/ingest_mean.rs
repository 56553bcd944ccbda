//! A channel as the mean of several signals (`[channels.axle1] source = ["C1 right", "C1
//! left"]`): sample by sample, each signal with its own unit and sign, signals at different
//! rates brought onto the lowest rate's grid first; the recording's warnings say which
//! signals made the channel. Through the assembler, so for every format of named signals (here
//! the in-memory test double and CSV).

mod signals_support;

use bogieval::Config;
use bogieval::channel::Channel;
use bogieval::ingest::{ReadOptions, assemble, read_recording};
use signals_support::{Data, MemSignals};

const NS: i128 = 1_000_000_000;
const G: f64 = 9.80665;

fn wave(rate: f64, secs: f64, f: impl Fn(f64) -> f64) -> Data {
    let n = (rate * secs) as usize;
    Data::Uniform {
        t0_ns: 10 * NS,
        rate_hz: rate,
        values: (0..n).map(|i| f(i as f64 / rate)).collect(),
    }
}

fn axle(t: f64) -> f64 {
    (2.0 * std::f64::consts::PI * 5.0 * t).sin()
        + 0.3 * (2.0 * std::f64::consts::PI * 11.0 * t).cos()
}

fn roll(t: f64) -> f64 {
    0.4 * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
}

/// A file of a right and a left axle-box of axle 1 and the other three channels.
fn file(rate_right: f64, rate_left: f64) -> MemSignals {
    let mut f = MemSignals::new()
        // Right in g; left in m/s^2, mounted upside down.
        .with(
            "C1 right",
            Some("g"),
            wave(rate_right, 4.0, |t| (axle(t) + roll(t)) / G),
        )
        .with(
            "C1 left",
            Some("m/s^2"),
            wave(rate_left, 4.0, |t| -(axle(t) - roll(t))),
        )
        .with("axle2", None, wave(rate_left, 4.0, axle))
        .with("frame1", None, wave(rate_left, 4.0, roll))
        .with("frame2", None, wave(rate_left, 4.0, roll));
    f.start_ns = Some(10 * NS);
    f
}

fn cfg(text: &str) -> Config {
    Config::from_toml_str(text, "map.toml").unwrap_or_else(|e| panic!("{e}"))
}

const MAP: &str = "[channels.axle1]\nsource = [\"C1 right\", \"C1 left\"]\nsign = [1, -1]\n";

#[test]
fn a_left_right_pair_is_averaged_with_each_unit_and_sign() {
    let rec = assemble::read(&file(1024.0, 1024.0), "pair.sig", &cfg(MAP), false).unwrap();
    assert_eq!(rec.sample_rate_hz, 1024.0);
    let a = rec.accel.get(Channel::Axle1);
    assert_eq!(a.len(), 4096);
    let worst = a
        .iter()
        .enumerate()
        .map(|(i, &v)| (v as f64 - axle(i as f64 / 1024.0)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "worst {worst}");
    let note = rec
        .warnings
        .iter()
        .find(|w| w.contains("axle1 is the mean of 2 signals"))
        .unwrap_or_else(|| panic!("{:?}", rec.warnings));
    assert!(
        note.contains("`C1 right` (g, sign +1)") && note.contains("`C1 left` (m/s^2, sign -1)"),
        "{note}"
    );
}

#[test]
fn signals_at_different_rates_are_brought_onto_the_lowest_first() {
    let rec = assemble::read(&file(2048.0, 1024.0), "rates.sig", &cfg(MAP), false).unwrap();
    assert_eq!(rec.sample_rate_hz, 1024.0);
    let a = rec.accel.get(Channel::Axle1);
    // The resampled signal starts half the filter's span inside its data.
    assert!(a.len() > 4000 && a.len() <= 4096, "{}", a.len());
    let t0 = rec.t0_abs_ns as f64 / 1e9;
    let worst = a
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, &v)| (v as f64 - axle(t0 - 10.0 + i as f64 / 1024.0)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "worst {worst}");
    let note = rec
        .warnings
        .iter()
        .find(|w| w.contains("axle1 is the mean"))
        .unwrap();
    assert!(
        note.contains("at 2048 Hz first resampled to 1024 Hz"),
        "{note}"
    );
}

#[test]
fn what_is_refused() {
    // A signal of the mean that is not in the file is named.
    let e = assemble::read(
        &file(1024.0, 1024.0),
        "x.sig",
        &cfg("[channels.axle1]\nsource = [\"C1 right\", \"C1 middle\"]\n"),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`C1 middle`") && e.contains("axle1"), "{e}");
    // One signal twice.
    let e = assemble::read(
        &file(1024.0, 1024.0),
        "x.sig",
        &cfg("[channels.axle1]\nsource = [\"C1 right\", \"C1 right\"]\n"),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("twice"), "{e}");
    // Signs: one, or one per signal; a speed is one signal.
    for (text, key) in [
        (
            "[channels.axle1]\nsource = [\"a\", \"b\"]\nsign = [1, -1, 1]\n",
            "channels.axle1.sign",
        ),
        (
            "[channels.axle1]\nsource = [\"a\", \"b\"]\nsign = [2, 1]\n",
            "channels.axle1.sign",
        ),
        (
            "[channels.axle1]\nsource = [\"a\", \"\"]\n",
            "channels.axle1.source",
        ),
        (
            "[channels.speed]\nsource = [\"v1\", \"v2\"]\n",
            "channels.speed.source",
        ),
    ] {
        let e = Config::from_toml_str(text, "map.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
    // The map round-trips as written.
    let c = cfg(MAP);
    let back = Config::from_toml_str(&c.to_toml(), "back").unwrap();
    assert_eq!(back, c);
    let m = c.channels.axle1.as_ref().unwrap();
    assert_eq!(m.mean_of, ["C1 right", "C1 left"]);
    assert_eq!(m.signs, [1.0, -1.0]);
}

#[test]
fn a_csv_pair_is_averaged_too() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("pair.csv");
    let mut text =
        String::from("time_s,\"C1 right [g]\",\"C1 left [m/s^2]\",axle2,frame1,frame2,speed_kmh\n");
    for i in 0..(40 * 256) {
        let t = i as f64 / 256.0;
        let v = if i % 256 == 0 {
            "117".to_string()
        } else {
            String::new()
        };
        text.push_str(&format!(
            "{t},{:.6},{:.6},{:.6},{:.6},{:.6},{v}\n",
            (axle(t) + roll(t)) / G,
            axle(t) - roll(t),
            axle(t),
            roll(t),
            roll(t)
        ));
    }
    std::fs::write(&p, text).unwrap();
    let c = cfg("[channels.axle1]\nsource = [\"C1 right [g]\", \"C1 left [m/s^2]\"]\n");
    let rec = read_recording(&p, &c, &ReadOptions::default()).unwrap();
    let a = rec.accel.get(Channel::Axle1);
    let worst = a
        .iter()
        .enumerate()
        .map(|(i, &v)| (v as f64 - axle(i as f64 / 256.0)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "worst {worst}");
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.contains("axle1 is the mean of 2 signals")),
        "{:?}",
        rec.warnings
    );
}
