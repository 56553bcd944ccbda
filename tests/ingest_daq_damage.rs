//! Cut and damaged copies of the TDMS and MDF4 test files: the readers give the data before
//! the damage (a prefix of what the whole file gives, with the byte offset) or a clear error,
//! and never panic; a flipped byte anywhere gives a value or an error, never a panic or
//! unbounded output.

mod daq_support;

use bogieval::ingest::IngestError;
use bogieval::ingest::mdf4::Mdf4File;
use bogieval::ingest::source::{ReadEnd, SignalFile};
use bogieval::ingest::tdms::TdmsFile;
use daq_support::{Keep, dir};
use proptest::prelude::*;
use std::sync::OnceLock;

fn bytes(name: &str) -> &'static [u8] {
    static FILES: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    let files = FILES.get_or_init(|| {
        [
            "hand_incremental.tdms",
            "hand_bigendian.tdms",
            "npt_segments.tdms",
            "mdf_extra.mf4",
            "mdf_dz.mf4",
            "mdf_plain.mf4",
        ]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(dir().join(n)).unwrap()))
        .collect()
    });
    &files.iter().find(|f| f.0 == name).unwrap().1
}

/// The signal names, what was delivered, and how the read ended.
type Read = (Vec<String>, Keep, ReadEnd);

/// Open and read every signal, or the error.
fn read_all(name: &str, b: &[u8]) -> Result<Read, IngestError> {
    let file: Box<dyn SignalFile + '_> = if name.ends_with(".tdms") {
        Box::new(TdmsFile::open(b, name)?)
    } else {
        Box::new(Mdf4File::open(b, name)?)
    };
    let names = file.signals().iter().map(|s| s.name.clone()).collect();
    let all: Vec<usize> = (0..file.signals().len()).collect();
    let mut keep = Keep::default();
    let end = file.read(&all, &mut keep)?;
    Ok((names, keep, end))
}

fn whole(name: &str) -> &'static Read {
    static WHOLE: OnceLock<Vec<(String, Read)>> = OnceLock::new();
    let w = WHOLE.get_or_init(|| {
        [
            "hand_incremental.tdms",
            "npt_segments.tdms",
            "mdf_extra.mf4",
            "mdf_dz.mf4",
        ]
        .iter()
        .map(|n| (n.to_string(), read_all(n, bytes(n)).unwrap()))
        .collect()
    });
    &w.iter().find(|f| f.0 == name).unwrap().1
}

/// A read of a cut copy must give, per signal, a prefix of the whole file's samples (NaN
/// where the whole file has NaN), and say where it stopped when it lost data.
fn check_cut(name: &str, cut: usize) {
    let b = &bytes(name)[..cut];
    let Ok((names, keep, end)) = read_all(name, b) else {
        return; // a clear error (its wording is tested elsewhere)
    };
    let (full_names, full, _) = whole(name);
    let mut lost = false;
    for (k, n) in names.iter().enumerate() {
        let f = full_names.iter().position(|m| m == n).unwrap();
        let (t, v) = keep.series(k);
        let (ft, fv) = full.series(f);
        assert!(v.len() <= fv.len(), "{name} cut at {cut}: {n}");
        lost |= v.len() < fv.len();
        for i in 0..v.len() {
            assert!(
                v[i] == fv[i] || (v[i].is_nan() && fv[i].is_nan()),
                "{name} cut at {cut}: {n} sample {i}"
            );
            assert_eq!(t[i], ft[i], "{name} cut at {cut}: {n} time of sample {i}");
        }
    }
    if lost && end.damage.is_none() {
        // Only a cut at a segment boundary loses data without damage (TDMS).
        assert!(
            name.ends_with(".tdms"),
            "{name} cut at {cut}: data lost without damage"
        );
    }
    if let Some(d) = &end.damage {
        assert!(d.byte_offset as usize <= cut, "{name} cut at {cut}: {d:?}");
    }
}

#[test]
fn cuts_at_chosen_offsets() {
    for name in [
        "hand_incremental.tdms",
        "npt_segments.tdms",
        "mdf_extra.mf4",
        "mdf_dz.mf4",
    ] {
        let n = bytes(name).len();
        for cut in [0, 3, 27, 28, 100, 1000, n / 3, n / 2, n - 1000, n - 1] {
            check_cut(name, cut.min(n));
        }
    }
    // Cut in the raw data of the 11th of npTDMS's 25 segments: the 10 before are whole, the
    // 11th is read as far as its bytes go, and the damage is at the end of the bytes.
    let name = "npt_segments.tdms";
    let cut = bytes(name).len() * 21 / 50;
    let (_, keep, end) = read_all(name, &bytes(name)[..cut]).unwrap();
    let d = end.damage.expect("damage");
    assert_eq!(d.byte_offset as usize, cut);
    assert!(d.message.contains("cut short"), "{}", d.message);
    // Non-interleaved: each channel's run in the 11th segment is whole or cut, in order.
    let n: Vec<usize> = (0..4).map(|k| keep.series(k).1.len()).collect();
    assert!(
        n.iter().all(|&x| (10 * 4096..=11 * 4096).contains(&x)),
        "{n:?}"
    );
    assert!(
        n.windows(2).all(|w| w[0] >= w[1]) && n[3] < 11 * 4096,
        "{n:?}"
    );
}

#[test]
fn cut_metadata_is_a_clear_error() {
    // asammdf writes the metadata after the data: a cut copy has none.
    let b = bytes("mdf_dz.mf4");
    let e = Mdf4File::open(&b[..b.len() / 2], "cut.mf4")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cut.mf4: damaged MDF file:"), "{e}");
    assert!(e.contains("past the end") || e.contains("cut short"), "{e}");
    let e = TdmsFile::open(&bytes("npt_segments.tdms")[..20], "cut.tdms").unwrap_err();
    assert!(e.to_string().contains("lead-in"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_cuts(which in 0usize..4, frac in 0.0f64..1.0) {
        let name = ["hand_incremental.tdms", "npt_segments.tdms", "mdf_extra.mf4", "mdf_dz.mf4"][which];
        let n = bytes(name).len();
        check_cut(name, ((n as f64) * frac) as usize);
    }

    #[test]
    fn random_flips(which in 0usize..4, frac in 0.0f64..1.0, xor in 1u8..=255, meta in any::<bool>()) {
        let name = ["hand_incremental.tdms", "hand_bigendian.tdms", "mdf_extra.mf4", "mdf_dz.mf4"][which];
        let mut b = bytes(name).to_vec();
        // Half the flips land in the first 4 KB or the last 4 KB, where the metadata is.
        let n = b.len();
        let at = if meta {
            let k = ((8192.min(n) as f64) * frac) as usize;
            if k < 4096 { k } else { n - 1 - (k - 4096) }
        } else {
            ((n as f64) * frac) as usize
        }
        .min(n - 1);
        b[at] ^= xor;
        if let Ok((_, keep, _)) = read_all(name, &b) {
            let total: usize = keep.pieces.values().flatten().map(|p| p.values.len()).sum();
            prop_assert!(total <= 8 * n, "{name}: flip at {at}: {total} samples from {n} bytes");
        }
    }
}
