//! The TDMS reader on files written by npTDMS and by the generator's own byte writer (checked
//! there with npTDMS's reader): tests/data/formats/generate_daq.py. Every sample is compared
//! with the source recording the files were made from.

mod daq_support;

use bogieval::ingest::source::SignalFile;
use bogieval::ingest::tdms::{TdmsFile, is_tdms};
use daq_support::{Keep, check_file, dir, manifest};

fn open<'a>(bytes: &'a [u8], name: &str) -> TdmsFile<'a> {
    TdmsFile::open(bytes, name).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_tdms_file_gives_the_source_samples() {
    let m = manifest();
    for name in [
        "npt_segments.tdms",
        "hand_incremental.tdms",
        "hand_bigendian.tdms",
    ] {
        let bytes = std::fs::read(dir().join(name)).unwrap();
        assert!(is_tdms(&bytes));
        let f = open(&bytes, name);
        assert_eq!(f.format_name(), "TDMS");
        check_file(&f, &m[name], name);
    }
}

#[test]
fn npt_file_metadata() {
    let bytes = std::fs::read(dir().join("npt_segments.tdms")).unwrap();
    let f = open(&bytes, "npt_segments.tdms");
    let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Accelerations/AB1_Z",
            "Accelerations/AB2_Z",
            "Accelerations/FR1_Z",
            "Accelerations/FR2_Z",
            "GPS/Speed"
        ]
    );
    assert_eq!(
        f.start_ns(),
        manifest()["npt_segments.tdms"]["start_ns"]
            .as_i64()
            .map(i128::from)
    );
    let props = f.properties();
    assert!(
        props.contains(&("name".into(), "bogie run 117 km/h".into())),
        "{props:?}"
    );
    assert!(
        props.contains(&("segments".into(), "25".into())),
        "{props:?}"
    );
    let fr1 = &f.signals()[2];
    assert!(fr1.properties.contains(&("data type".into(), "f32".into())));
    assert!(
        fr1.properties
            .contains(&("NI_ChannelName".into(), "FR1_Z".into()))
    );
}

#[test]
fn channels_progress_together_and_skipped_types_are_listed() {
    let bytes = std::fs::read(dir().join("hand_incremental.tdms")).unwrap();
    let f = open(&bytes, "hand_incremental.tdms");
    // The string and timestamp channels are not signals, but are named.
    assert_eq!(f.signals().len(), 4);
    let props = f.properties();
    assert!(
        props.contains(&("skipped channel".into(), "Log/Note (string)".into())),
        "{props:?}"
    );
    assert!(props.contains(&("skipped channel".into(), "Log/Stamp (timestamp)".into())));
    assert!(f.signals().iter().any(|s| s.name == "Accelerations/FR2'Z"));
    // Read all four: no channel runs further ahead of another than the file's layout makes it
    // (AB2_Z has no data in segment 4 and 4096 values in segment 5, the others 2048 each).
    let mut keep = Keep::default();
    f.read(&[0, 1, 2, 3], &mut keep).unwrap();
    let mut done = [0usize; 4];
    let mut pieces = keep.pieces.clone();
    for &s in &keep.order {
        let p = pieces.get_mut(&s).unwrap().remove(0);
        done[s] += p.values.len();
        let (lo, hi) = (done.iter().min().unwrap(), done.iter().max().unwrap());
        assert!(hi - lo <= 2048 + 4096, "{done:?}");
    }
}

#[test]
fn every_integer_type_big_endian() {
    let bytes = std::fs::read(dir().join("hand_bigendian.tdms")).unwrap();
    let f = open(&bytes, "hand_bigendian.tdms");
    let types = manifest()["hand_bigendian.tdms"]["types"].clone();
    for (kind, vals) in types.as_object().unwrap() {
        let s = f
            .signals()
            .iter()
            .position(|s| s.name == format!("Types/{kind}"))
            .unwrap();
        assert_eq!(f.signals()[s].rate_hz, Some(2.0));
        // Written without `wf_start_time`: no start, said so (not the Unix epoch).
        assert_eq!(f.signals()[s].start_ns, None, "{kind}");
        assert!(f.signals()[s].start_unknown, "{kind}");
        let mut keep = Keep::default();
        f.read(&[s], &mut keep).unwrap();
        let (_, got) = keep.series(0);
        let want: Vec<f64> = vals
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                let t = v.as_str().unwrap();
                match kind.as_str() {
                    "f32" => t.parse::<f32>().unwrap() as f64,
                    "f64" => t.parse::<f64>().unwrap(),
                    k if k.starts_with('u') => t.parse::<u64>().unwrap() as f64,
                    _ => t.parse::<i64>().unwrap() as f64,
                }
            })
            .collect();
        assert_eq!(got, want, "{kind}");
    }
    // Its accelerations have one.
    let ab = f
        .signals()
        .iter()
        .find(|s| s.name == "Accelerations/AB1_Z")
        .unwrap();
    assert!(!ab.start_unknown && ab.start_ns == f.start_ns() && ab.start_ns.is_some());
}

#[test]
fn release_is_told_the_end_of_every_segment() {
    let bytes = std::fs::read(dir().join("npt_segments.tdms")).unwrap();
    let done = std::cell::RefCell::new(Vec::new());
    let release = |upto: usize| done.borrow_mut().push(upto);
    let f = TdmsFile::open_with_release(&bytes, "npt_segments.tdms", Some(&release)).unwrap();
    // at open (its metadata is read; the raw data is not, but given back too), then reading
    for _ in 0..2 {
        let ends = done.take();
        assert_eq!(ends.len(), 25);
        assert!(ends.windows(2).all(|w| w[0] < w[1]));
        assert!(ends[..24].iter().all(|&e| &bytes[e..e + 4] == b"TDSm"));
        assert_eq!(ends[24], bytes.len());
        f.read(&[0, 4], &mut Keep::default()).unwrap();
    }
}
