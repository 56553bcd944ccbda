//! Same seed, same bytes (on any thread count); another seed, other data.

use bogieval::Config;
use bogieval::fixture::make::{WriteOptions, make_fixture};
use bogieval::fixture::{Effects, FixtureOptions, OutputFormat, SpeedProfile};

fn opts(seed: u64) -> FixtureOptions {
    FixtureOptions {
        profile: SpeedProfile::parse("0-25:117,25-30:117>137,30-45:137").unwrap(),
        seed,
        effects: Effects {
            noise_mps2: 0.03,
            out_of_band: true,
            gps_noise_kmh: 0.2,
            dropouts: true,
            block_gap: true,
            ..Effects::default()
        },
        ..FixtureOptions::default()
    }
}

fn bytes(seed: u64, format: OutputFormat) -> (Vec<u8>, String) {
    let cfg = Config::default();
    let (b, truth, _) = make_fixture(
        &cfg,
        &opts(seed),
        format,
        "d.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    (b, serde_json::to_string(&truth).unwrap())
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let (a, ta) = bytes(21, OutputFormat::Mcap);
    let (b, tb) = bytes(21, OutputFormat::Mcap);
    assert_eq!(a, b);
    assert_eq!(ta, tb);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (c, tc) = pool.install(|| bytes(21, OutputFormat::Mcap));
    assert_eq!(a, c, "one thread gives other bytes");
    assert_eq!(ta, tc);
    let (d, _) = bytes(21, OutputFormat::Csv);
    let (e, _) = bytes(21, OutputFormat::Csv);
    assert_eq!(d, e);
}

#[test]
fn another_seed_gives_other_data() {
    let cfg = Config::default();
    let (a, ta, ga) = make_fixture(
        &cfg,
        &opts(21),
        OutputFormat::Mcap,
        "d.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    let (b, tb, gb) = make_fixture(
        &cfg,
        &opts(22),
        OutputFormat::Mcap,
        "d.mcap",
        &WriteOptions::default(),
    )
    .unwrap();
    assert_ne!(a, b);
    assert_ne!(ta.sections[0].seed, tb.sections[0].seed);
    // The accelerations themselves differ, not only the noise.
    let clean_diff = ga
        .truth_recording
        .accel
        .axle1
        .iter()
        .zip(&gb.truth_recording.accel.axle1)
        .filter(|(x, y)| (**x - **y).abs() > 1e-3)
        .count();
    assert!(clean_diff > ga.truth_recording.len() / 2, "{clean_diff}");
    // And so does the true RMS of a window (without the holes there is one at 117 km/h).
    let whole = |seed| {
        let mut o = opts(seed);
        o.effects.dropouts = false;
        o.effects.block_gap = false;
        make_fixture(
            &cfg,
            &o,
            OutputFormat::Mcap,
            "d.mcap",
            &WriteOptions::default(),
        )
        .unwrap()
        .1
    };
    let w = |t: &bogieval::fixture::Truth| t.stretches[0].windows[0].rms_mps2.axle1;
    let (wa, wb) = (w(&whole(21)), w(&whole(22)));
    assert!((wa - wb).abs() > 1e-3 * wa, "{wa} {wb}");
    assert_ne!(ta, tb);
}
