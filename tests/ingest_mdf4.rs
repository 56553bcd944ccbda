//! The MDF4 reader on files written by asammdf (tests/data/formats/generate_daq.py): plain
//! (DT blocks in a DL list), transposed-deflate DZ blocks behind HL/DL, invalidation bits, an
//! irregular master, a name in two channel groups. Every sample is compared with the source
//! recording the files were made from.

mod daq_support;

use bogieval::ingest::mdf4::{Mdf4File, is_mdf4};
use bogieval::ingest::source::SignalFile;
use daq_support::{Keep, check_file, dir, manifest};

fn open<'a>(bytes: &'a [u8], name: &str) -> Mdf4File<'a> {
    Mdf4File::open(bytes, name).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_mdf4_file_gives_the_source_samples() {
    let m = manifest();
    for name in [
        "mdf_plain.mf4",
        "mdf_dz.mf4",
        "mdf_dz_small.mf4",
        "mdf_extra.mf4",
    ] {
        let bytes = std::fs::read(dir().join(name)).unwrap();
        assert!(is_mdf4(&bytes), "{name}");
        let f = open(&bytes, name);
        assert_eq!(f.format_name(), "MDF 4.10");
        assert_eq!(f.start_ns(), m[name]["start_ns"].as_i64().map(i128::from));
        if name == "mdf_extra.mf4" {
            continue; // its invalid samples are NaN: see below
        }
        check_file(&f, &m[name], name);
    }
}

#[test]
fn groups_conversions_and_reading_order() {
    let bytes = std::fs::read(dir().join("mdf_dz.mf4")).unwrap();
    let f = open(&bytes, "mdf_dz.mf4");
    let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["AB1_Z", "AB2_Z", "FR1_Z", "FR2_Z", "Speed"]);
    let fr2 = &f.signals()[3];
    assert!(
        fr2.properties
            .contains(&("data type".into(), "i16 LE".into())),
        "{fr2:?}"
    );
    assert!(
        fr2.properties
            .contains(&("conversion".into(), "linear: 0.001 x + 0".into()))
    );
    assert!(
        f.signals()[4]
            .properties
            .contains(&("channel group".into(), "GNSS".into()))
    );
    // The GNSS group (smaller) comes first, then the accelerations together.
    let mut keep = Keep::default();
    f.read(&[0, 4, 3], &mut keep).unwrap();
    let first_accel = keep.order.iter().position(|&s| s != 1).unwrap();
    assert!(keep.order[..first_accel].iter().all(|&s| s == 1));
    assert!(keep.order[first_accel..].iter().all(|&s| s != 1));
    // the two acceleration channels alternate piece by piece
    for w in keep.order[first_accel..].chunks(2) {
        assert_eq!(w, [0, 2]);
    }
}

#[test]
fn invalid_samples_stamped_masters_and_repeated_names() {
    let m = &manifest()["mdf_extra.mf4"];
    let bytes = std::fs::read(dir().join("mdf_extra.mf4")).unwrap();
    let f = open(&bytes, "mdf_extra.mf4");
    let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
    let want: Vec<&str> = m["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, want);
    // AB1_Z: NaN exactly at the flagged samples, the source elsewhere.
    let src = daq_support::source();
    let mut keep = Keep::default();
    let end = f.read(&[0], &mut keep).unwrap();
    assert!(
        end.warnings
            .iter()
            .any(|w| w.contains("5 sample(s) flagged invalid")),
        "{end:?}"
    );
    let (_, v) = keep.series(0);
    let bad: Vec<usize> = m["invalid"]["AB1_Z"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(v.len(), 4096);
    for (i, x) in v.iter().enumerate() {
        if bad.contains(&i) {
            assert!(x.is_nan(), "sample {i}");
        } else {
            assert_eq!(*x, src["/accel/axle1"][i], "sample {i}");
        }
    }
    // The irregular group: no rate, stamped pieces at the master's times.
    for name in ["Receiver/Temp", "Speed"] {
        let s = names.iter().position(|n| *n == name).unwrap();
        assert_eq!(f.signals()[s].rate_hz, None, "{name}");
        let mut keep = Keep::default();
        f.read(&[s], &mut keep).unwrap();
        assert!(keep.pieces[&0].iter().all(|p| p.rate.is_none()));
        let (t, _) = keep.series(0);
        let start = m["start_ns"].as_i64().unwrap() as i128;
        let want: Vec<i128> = m["stamped"][name]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| start + (x.as_f64().unwrap() * 1e9).round() as i128)
            .collect();
        assert_eq!(t, want, "{name}");
    }
}

#[test]
fn release_is_told_the_end_of_every_data_block() {
    let bytes = std::fs::read(dir().join("mdf_dz.mf4")).unwrap();
    let done = std::cell::RefCell::new(Vec::new());
    let release = |upto: usize| done.borrow_mut().push(upto);
    let f = Mdf4File::open_with_release(&bytes, "mdf_dz.mf4", Some(&release)).unwrap();
    // at open, the first block of each data group (for the rates)
    assert_eq!(done.take().len(), 2);
    f.read(&[0, 4], &mut Keep::default()).unwrap();
    // 11 DZ blocks of accelerations behind HL/DL, 1 of GNSS; after each end (and the padding
    // to 8 bytes) the next block starts
    let ends = done.take();
    assert_eq!(ends.len(), 12, "{ends:?}");
    for e in ends {
        let next = e.next_multiple_of(8);
        assert_eq!(&bytes[next..next + 2], b"##", "{e}");
    }
}
