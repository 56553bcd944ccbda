//! Segments built byte by byte for what the committed npTDMS files cannot show: refusals,
//! damage in the metadata, a segment that was never closed, a channel without a time base.

use super::*;
use crate::source::Piece;

/// One little-endian segment; `meta` = None writes no metadata.
fn segment(toc: u32, meta: Option<Vec<u8>>, raw: &[u8]) -> Vec<u8> {
    let meta = meta.unwrap_or_default();
    let mut out = b"TDSm".to_vec();
    out.extend_from_slice(&toc.to_le_bytes());
    out.extend_from_slice(&4713u32.to_le_bytes());
    out.extend_from_slice(&((meta.len() + raw.len()) as u64).to_le_bytes());
    out.extend_from_slice(&(meta.len() as u64).to_le_bytes());
    out.extend_from_slice(&meta);
    out.extend_from_slice(raw);
    out
}

fn string(s: &str) -> Vec<u8> {
    let mut out = (s.len() as u32).to_le_bytes().to_vec();
    out.extend_from_slice(s.as_bytes());
    out
}

/// Metadata of channels `(path, type code, count, wf_increment)`.
fn meta(chans: &[(&str, u32, u64, Option<f64>)]) -> Vec<u8> {
    let mut m = (chans.len() as u32).to_le_bytes().to_vec();
    for &(path, code, count, inc) in chans {
        m.extend(string(path));
        m.extend_from_slice(&20u32.to_le_bytes());
        m.extend_from_slice(&code.to_le_bytes());
        m.extend_from_slice(&1u32.to_le_bytes());
        m.extend_from_slice(&count.to_le_bytes());
        match inc {
            Some(inc) => {
                m.extend_from_slice(&1u32.to_le_bytes());
                m.extend(string("wf_increment"));
                m.extend_from_slice(&10u32.to_le_bytes());
                m.extend_from_slice(&inc.to_le_bytes());
            }
            None => m.extend_from_slice(&0u32.to_le_bytes()),
        }
    }
    m
}

const META_RAW_NEW: u32 = (1 << 1) | (1 << 2) | (1 << 3);

#[derive(Default)]
struct Collect(Vec<(usize, i128, f64, Vec<f64>)>);

impl PieceSink for Collect {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => self.0.push((signal, t_ns, rate_hz, values.to_vec())),
            Piece::Stamped { .. } => panic!("TDMS gives blocks"),
        }
        Ok(())
    }
}

fn i16s(v: &[i16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn integers_across_segments_with_a_reused_index() {
    let mut f = segment(
        META_RAW_NEW,
        Some(meta(&[("/'g'/'c'", 2, 3, Some(0.5))])),
        &i16s(&[1, -2, 3]),
    );
    // metadata naming the object again with index 0 ("as before"), then raw data only
    let mut m = 1u32.to_le_bytes().to_vec();
    m.extend(string("/'g'/'c'"));
    m.extend_from_slice(&0u32.to_le_bytes());
    m.extend_from_slice(&0u32.to_le_bytes());
    f.extend(segment((1 << 1) | (1 << 3), Some(m), &i16s(&[4, 5, 6])));
    f.extend(segment(1 << 3, None, &i16s(&[7, 8, 9, 10, 11, 12])));
    let t = TdmsFile::open(&f, "t.tdms").unwrap();
    assert_eq!(t.signals().len(), 1);
    assert_eq!(t.signals()[0].name, "g/c");
    assert_eq!(t.signals()[0].rate_hz, Some(2.0));
    assert_eq!(t.signals()[0].samples, Some(12));
    let mut c = Collect::default();
    let end = t.read(&[0], &mut c).unwrap();
    assert_eq!(end, ReadEnd::default());
    let all: Vec<f64> = c.0.iter().flat_map(|p| p.3.clone()).collect();
    assert_eq!(
        all,
        (1..=12)
            .map(|v| if v == 2 { -2.0 } else { v as f64 })
            .collect::<Vec<_>>()
    );
    // two chunks in the last segment: times continue at 0.5 s per sample
    let times: Vec<i128> = c.0.iter().map(|p| p.1).collect();
    assert_eq!(times, [0, 1_500_000_000, 3_000_000_000, 4_500_000_000]);
}

#[test]
fn daqmx_raw_data_is_refused_with_the_channel() {
    let mut m = 1u32.to_le_bytes().to_vec();
    m.extend(string("/'Dev1'/'ai0'"));
    m.extend_from_slice(&0x1269u32.to_le_bytes());
    m.extend_from_slice(&[0u8; 40]);
    let f = segment(META_RAW_NEW | (1 << 7), Some(m), &[0u8; 8]);
    let e = TdmsFile::open(&f, "daq.tdms").unwrap_err().to_string();
    assert!(e.contains("DAQmx raw data") && e.contains("ai0"), "{e}");
    assert!(e.starts_with("daq.tdms:"), "{e}");
}

#[test]
fn index_files_and_other_bytes_are_refused() {
    let e = TdmsFile::open(b"TDSh\0\0\0\0", "x.tdms_index").unwrap_err();
    assert!(e.to_string().contains("index file"), "{e}");
    let e = TdmsFile::open(b"PK\x03\x04", "x.tdms").unwrap_err();
    assert!(e.to_string().contains("not a TDMS file"), "{e}");
    assert!(!is_tdms(b"TDSh") && is_tdms_index(b"TDSh") && is_tdms(b"TDSm\x0e\0\0\0"));
}

#[test]
fn a_channel_without_wf_increment_is_listed_but_not_read() {
    let f = segment(
        META_RAW_NEW,
        Some(meta(&[("/'g'/'c'", 10, 2, None)])),
        &[0u8; 16],
    );
    let t = TdmsFile::open(&f, "t.tdms").unwrap();
    assert_eq!(t.signals()[0].rate_hz, None);
    let e = t.read(&[0], &mut Collect::default()).unwrap_err();
    assert!(e.to_string().contains("wf_increment"), "{e}");
}

#[test]
fn an_increment_without_a_finite_rate_is_no_time_base() {
    // Found by the tdms_read fuzz target: a subnormal wf_increment gave an infinite rate.
    for inc in [1e-320, 0.0, -0.5, f64::NAN] {
        let f = segment(
            META_RAW_NEW,
            Some(meta(&[("/'g'/'c'", 10, 2, Some(inc))])),
            &[0u8; 16],
        );
        let t = TdmsFile::open(&f, "t.tdms").unwrap();
        assert_eq!(t.signals()[0].rate_hz, None, "{inc}");
        let e = t.read(&[0], &mut Collect::default()).unwrap_err();
        assert!(
            e.to_string().contains("no usable wf_increment"),
            "{inc}: {e}"
        );
    }
}

#[test]
fn a_segment_never_closed_is_read_to_the_end_with_a_warning() {
    let mut f = segment(
        META_RAW_NEW,
        Some(meta(&[("/'g'/'c'", 2, 2, Some(1.0))])),
        &i16s(&[1, 2]),
    );
    let mut last = segment(1 << 3, None, &i16s(&[3, 4, 5]));
    last[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
    f.extend(last);
    let t = TdmsFile::open(&f, "t.tdms").unwrap();
    assert_eq!(t.signals()[0].samples, Some(5));
    let mut c = Collect::default();
    let end = t.read(&[0], &mut c).unwrap();
    let all: Vec<f64> = c.0.iter().flat_map(|p| p.3.clone()).collect();
    assert_eq!(all, [1.0, 2.0, 3.0, 4.0, 5.0]);
    assert!(
        end.warnings.iter().any(|w| w.contains("never closed")),
        "{end:?}"
    );
    assert!(
        end.warnings.iter().any(|w| w.contains("partial chunk")),
        "{end:?}"
    );
}

#[test]
fn damage_in_a_later_segment_keeps_the_data_before_it() {
    let mut f = segment(
        META_RAW_NEW,
        Some(meta(&[("/'g'/'c'", 2, 2, Some(1.0))])),
        &i16s(&[1, 2]),
    );
    let good = f.len();
    f.extend(segment(
        META_RAW_NEW,
        Some(meta(&[("/'g'/'c'", 2, 2, Some(1.0))])),
        &i16s(&[3, 4]),
    ));
    f[good + 28 + 4] = 0xEE; // the path length of the second segment's object: far too long
    let t = TdmsFile::open(&f, "t.tdms").unwrap();
    let mut c = Collect::default();
    let end = t.read(&[0], &mut c).unwrap();
    let all: Vec<f64> = c.0.iter().flat_map(|p| p.3.clone()).collect();
    assert_eq!(all, [1.0, 2.0]);
    let d = end.damage.unwrap();
    assert_eq!(d.byte_offset as usize, good + 32);
    assert!(d.message.contains("object path"), "{}", d.message);
    // the same damage in the first segment leaves nothing to read
    let e = TdmsFile::open(&f[good..], "t.tdms").unwrap_err();
    assert!(e.to_string().contains("nothing before it"), "{e}");
}
