//! MDF4 files built block by block for what asammdf does not write: an unsorted data group
//! (two channel groups told apart by record ids) whose records straddle the DT blocks of a DL
//! list, big-endian integers, a virtual master, a group without a master.

use super::*;
use crate::source::Piece;

struct Builder {
    file: Vec<u8>,
}

impl Builder {
    fn new() -> Self {
        // ID block and room for the HD block (written last, at 64).
        let mut file = b"MDF     4.10    test    ".to_vec();
        file.resize(28, 0);
        file.extend_from_slice(&410u16.to_le_bytes());
        file.resize(64 + 24 + 6 * 8 + 32, 0);
        Builder { file }
    }

    fn add(&mut self, id: &str, links: &[u64], data: &[u8]) -> u64 {
        while !self.file.len().is_multiple_of(8) {
            self.file.push(0);
        }
        let at = self.file.len() as u64;
        let len = 24 + links.len() * 8 + data.len();
        self.file.extend_from_slice(format!("##{id}").as_bytes());
        self.file.extend_from_slice(&[0; 4]);
        self.file.extend_from_slice(&(len as u64).to_le_bytes());
        self.file
            .extend_from_slice(&(links.len() as u64).to_le_bytes());
        for l in links {
            self.file.extend_from_slice(&l.to_le_bytes());
        }
        self.file.extend_from_slice(data);
        at
    }

    fn tx(&mut self, s: &str) -> u64 {
        let mut d = s.as_bytes().to_vec();
        d.push(0);
        self.add("TX", &[], &d)
    }

    /// A CN block: (type, sync, data type, byte offset, bits), next, name, conversion.
    #[allow(clippy::too_many_arguments)]
    fn cn(
        &mut self,
        next: u64,
        name: &str,
        cc: u64,
        cn_type: u8,
        sync: u8,
        dt: u8,
        byte: u32,
        bits: u32,
    ) -> u64 {
        let name = self.tx(name);
        let mut d = vec![cn_type, sync, dt, 0];
        d.extend_from_slice(&byte.to_le_bytes());
        d.extend_from_slice(&bits.to_le_bytes());
        d.extend_from_slice(&[0; 12]);
        d.resize(72, 0);
        self.add("CN", &[next, 0, name, 0, cc, 0, 0, 0], &d)
    }

    fn linear(&mut self, a: f64, b: f64) -> u64 {
        let mut d = vec![1, 0, 0, 0, 0, 0, 2, 0];
        d.extend_from_slice(&[0; 16]);
        d.extend_from_slice(&b.to_le_bytes());
        d.extend_from_slice(&a.to_le_bytes());
        self.add("CC", &[0, 0, 0, 0], &d)
    }

    fn cg(
        &mut self,
        next: u64,
        first_cn: u64,
        name: &str,
        record_id: u64,
        cycles: u64,
        bytes: u32,
    ) -> u64 {
        let name = self.tx(name);
        let mut d = record_id.to_le_bytes().to_vec();
        d.extend_from_slice(&cycles.to_le_bytes());
        d.extend_from_slice(&[0; 8]);
        d.extend_from_slice(&bytes.to_le_bytes());
        d.extend_from_slice(&0u32.to_le_bytes());
        self.add("CG", &[next, first_cn, name, 0, 0, 0], &d)
    }

    fn finish(mut self, first_dg: u64, start_ns: u64) -> Vec<u8> {
        let mut hd = b"##HD\0\0\0\0".to_vec();
        hd.extend_from_slice(&((24 + 6 * 8 + 32) as u64).to_le_bytes());
        hd.extend_from_slice(&6u64.to_le_bytes());
        hd.extend_from_slice(&first_dg.to_le_bytes());
        hd.extend_from_slice(&[0; 40]);
        hd.extend_from_slice(&start_ns.to_le_bytes());
        hd.resize(24 + 6 * 8 + 32, 0);
        self.file[64..64 + hd.len()].copy_from_slice(&hd);
        self.file
    }
}

/// Two channel groups in one data group: `fast` (record id 1: f64 time, u16 big-endian
/// counts, linear 0.5 x - 1) at 10 Hz and `slow` (record id 2: f64 time, i32 LE) at 2 Hz, 2 s,
/// in two DT blocks that split a record.
fn unsorted() -> Vec<u8> {
    let mut b = Builder::new();
    let cc = b.linear(0.5, -1.0);
    let fast_v = b.cn(0, "Level", cc, 0, 0, 1, 8, 16);
    let fast_t = b.cn(fast_v, "t", 0, 2, 1, 4, 0, 64);
    let slow_v = b.cn(0, "Count", 0, 0, 0, 2, 8, 32);
    let slow_t = b.cn(slow_v, "t", 0, 2, 1, 4, 0, 64);
    let slow = b.cg(0, slow_t, "slow", 2, 4, 12);
    let fast = b.cg(slow, fast_t, "fast", 1, 20, 10);
    let mut records = Vec::new();
    for i in 0..20u32 {
        records.push(1u8);
        records.extend_from_slice(&(i as f64 / 10.0).to_le_bytes());
        records.extend_from_slice(&(i as u16 * 3).to_be_bytes());
        if i % 5 == 0 {
            records.push(2u8);
            records.extend_from_slice(&(i as f64 / 10.0).to_le_bytes());
            records.extend_from_slice(&(-(i as i32) * 1000).to_le_bytes());
        }
    }
    let split = 100; // inside the 9th record
    let dt1 = b.add("DT", &[], &records[..split]);
    let dt2 = b.add("DT", &[], &records[split..]);
    let mut dl = vec![0u8, 0, 0, 0];
    dl.extend_from_slice(&2u32.to_le_bytes());
    dl.extend_from_slice(&0u64.to_le_bytes());
    dl.extend_from_slice(&(split as u64).to_le_bytes());
    let dl = b.add("DL", &[0, dt1, dt2], &dl);
    let dg = b.add("DG", &[0, fast, dl, 0], &[1, 0, 0, 0, 0, 0, 0, 0]);
    b.finish(dg, 1_000_000_000_000)
}

/// A delivered piece: signal, times (one for a block), values, rate (a block's).
type Got = (usize, Vec<i128>, Vec<f64>, Option<f64>);

#[derive(Default)]
struct Collect(Vec<Got>);

impl PieceSink for Collect {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        self.0.push(match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => (signal, vec![t_ns], values.to_vec(), Some(rate_hz)),
            Piece::Stamped { t_ns, values } => (signal, t_ns.to_vec(), values.to_vec(), None),
        });
        Ok(())
    }
}

#[test]
fn unsorted_records_across_blocks_with_big_endian_counts() {
    let bytes = unsorted();
    let f = Mdf4File::open(&bytes, "u.mf4").unwrap();
    let names: Vec<&str> = f.signals().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["Level", "Count"]);
    assert_eq!(
        f.signals()[0].rate_hz.map(|r| (r * 1e9).round() / 1e9),
        Some(10.0)
    );
    assert_eq!(
        f.signals()[1].rate_hz.map(|r| (r * 1e9).round() / 1e9),
        Some(2.0)
    );
    assert_eq!(f.signals()[0].samples, Some(20));
    assert_eq!(f.start_ns(), Some(1_000_000_000_000));
    let mut c = Collect::default();
    let end = f.read(&[1, 0], &mut c).unwrap();
    assert_eq!(end, ReadEnd::default());
    let level: Vec<f64> =
        c.0.iter()
            .filter(|p| p.0 == 1)
            .flat_map(|p| p.2.clone())
            .collect();
    assert_eq!(
        level,
        (0..20)
            .map(|i| 0.5 * (3 * i) as f64 - 1.0)
            .collect::<Vec<_>>()
    );
    let count: Vec<f64> =
        c.0.iter()
            .filter(|p| p.0 == 0)
            .flat_map(|p| p.2.clone())
            .collect();
    assert_eq!(count, [0.0, -5000.0, -10000.0, -15000.0]);
    let slow = c.0.iter().find(|p| p.0 == 0).unwrap();
    assert_eq!(slow.1, [1_000_000_000_000]);
}

#[test]
fn a_record_id_of_no_group_is_damage_and_the_data_before_it_stands() {
    let mut bytes = unsorted();
    // The first DT block's data starts after its header: corrupt the 3rd record's id.
    let dt1 = bytes.windows(4).position(|w| w == b"##DT").unwrap();
    let third = dt1 + 24 + 11 + 13 + 11;
    assert_eq!(bytes[third], 1);
    bytes[third] = 9;
    let f = Mdf4File::open(&bytes, "u.mf4").unwrap();
    let mut c = Collect::default();
    let end = f.read(&[0], &mut c).unwrap();
    let level: Vec<f64> = c.0.iter().flat_map(|p| p.2.clone()).collect();
    assert_eq!(level, [-1.0, 0.5]);
    let d = end.damage.unwrap();
    assert!(d.message.contains("record id 9"), "{}", d.message);
    assert!(d.message.contains("`fast`, `slow`"), "{}", d.message);
}

#[test]
fn virtual_masters_and_groups_without_time() {
    let mut b = Builder::new();
    let cc = b.linear(0.25, 0.0);
    let v = b.cn(0, "x", 0, 0, 0, 0, 0, 8);
    let m = b.cn(v, "cycle", cc, 3, 1, 0, 0, 0);
    let cg1 = b.cg(0, m, "counted", 0, 4, 1);
    let dt = b.add("DT", &[], &[1, 2, 3, 4]);
    let dg1 = b.add("DG", &[0, cg1, dt, 0], &[0; 8]);
    let w = b.cn(0, "y", 0, 0, 0, 0, 0, 8);
    let cg2 = b.cg(0, w, "untimed", 0, 2, 1);
    let dt2 = b.add("DT", &[], &[7, 8]);
    let dg2 = b.add("DG", &[0, cg2, dt2, 0], &[0; 8]);
    // link the first DG to the second
    let pos = dg1 as usize + 24;
    b.file[pos..pos + 8].copy_from_slice(&dg2.to_le_bytes());
    let bytes = b.finish(dg1, 0);
    let f = Mdf4File::open(&bytes, "v.mf4").unwrap();
    assert_eq!(f.signals()[0].rate_hz, Some(4.0));
    let mut c = Collect::default();
    f.read(&[0], &mut c).unwrap();
    assert_eq!(c.0, [(0, vec![0], vec![1.0, 2.0, 3.0, 4.0], Some(4.0))]);
    let e = f
        .read(&[1], &mut Collect::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`untimed` has no time base"), "{e}");
}

#[test]
fn uniform_ramps_and_irregular_times() {
    let t: Vec<f64> = (0..100).map(|i| 3.0 + i as f64 / 2048.0).collect();
    assert!((uniform_rate(&t).unwrap() - 2048.0).abs() < 1e-9);
    let mut j = t.clone();
    j[50] += 0.3 / 2048.0;
    assert_eq!(uniform_rate(&j), None);
    assert_eq!(uniform_rate(&t[..1]), None);
    // a subnormal step would be an infinite rate
    assert_eq!(uniform_rate(&[0.0, 5e-324, 1e-323]), None);
}

#[test]
fn mdf3_and_other_bytes_are_refused() {
    let mut v3 = b"MDF     3.30    TEST".to_vec();
    v3.resize(128, 0);
    let e = Mdf4File::open(&v3, "old.mdf").unwrap_err().to_string();
    assert!(
        e.contains("MDF version 3.30") && e.contains("MDF 4 only"),
        "{e}"
    );
    assert!(!is_mdf4(&v3) && is_mdf(&v3[..8]));
    assert!(is_mdf4(b"MDF     4.10    ") && is_mdf4(b"UnFinMF 4.20"));
    let e = Mdf4File::open(b"TDSm", "x.mf4").unwrap_err().to_string();
    assert!(e.contains("not an MDF file"), "{e}");
}

#[test]
fn records_of_no_bytes_are_damage_not_a_hang() {
    let mut b = Builder::new();
    let t = b.cn(0, "t", 0, 3, 1, 0, 0, 0);
    let cg = b.cg(0, t, "empty", 0, 5, 0);
    let dt = b.add("DT", &[], &[0; 16]);
    let dg = b.add("DG", &[0, cg, dt, 0], &[0; 8]);
    let bytes = b.finish(dg, 0);
    let f = Mdf4File::open(&bytes, "z.mf4").unwrap();
    assert!(f.signals().is_empty());
    let d = walk(
        &bytes,
        dt,
        0,
        &[RecordKind {
            record_id: 0,
            len: Some(0),
        }],
        None,
        &mut |_, _| true,
    );
    assert!(d.unwrap().message.contains("records of 0 bytes"));
}
