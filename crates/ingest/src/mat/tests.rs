//! MAT files built element by element for what the committed scipy files do not hold: cell
//! and struct arrays, a matrix of signals in rows, time found by name or by `--rate`, a
//! time vector that is not uniform, and damage (sizes past the end, bad zlib, deep nesting).

use super::*;
use crate::source::Piece;

/// A little-endian MAT v5 file under construction.
struct Mat {
    file: Vec<u8>,
}

fn pad8(mut b: Vec<u8>) -> Vec<u8> {
    while !b.len().is_multiple_of(8) {
        b.push(0);
    }
    b
}

fn element(ty: u32, payload: &[u8]) -> Vec<u8> {
    let mut e = ty.to_le_bytes().to_vec();
    e.extend((payload.len() as u32).to_le_bytes());
    e.extend(payload);
    pad8(e)
}

/// An `miMATRIX` of class `class` named `name` with dimensions `dims` and parts `body`.
fn matrix(name: &str, class: u32, dims: &[i32], body: &[u8]) -> Vec<u8> {
    let mut inner = element(6, &[class.to_le_bytes(), 0u32.to_le_bytes()].concat());
    let d: Vec<u8> = dims.iter().flat_map(|d| d.to_le_bytes()).collect();
    inner.extend(element(5, &d));
    inner.extend(element(1, name.as_bytes()));
    inner.extend(body);
    element(14, &inner)
}

fn doubles(name: &str, dims: &[i32], v: &[f64]) -> Vec<u8> {
    let b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    matrix(name, 6, dims, &element(9, &b))
}

fn column(name: &str, v: &[f64]) -> Vec<u8> {
    doubles(name, &[v.len() as i32, 1], v)
}

/// A 1x1 struct of `fields` (name, element built with an empty name).
fn structure(name: &str, fields: &[(&str, Vec<u8>)]) -> Vec<u8> {
    struct_array(name, &[1, 1], fields)
}

fn struct_array(name: &str, dims: &[i32], fields: &[(&str, Vec<u8>)]) -> Vec<u8> {
    let width = 16usize;
    let mut names = Vec::new();
    let mut seen = Vec::new();
    for (f, _) in fields {
        if !seen.contains(f) {
            seen.push(*f);
            let mut n = f.as_bytes().to_vec();
            n.resize(width, 0);
            names.extend(n);
        }
    }
    let mut body = Vec::new();
    body.extend(((4u32 << 16) | 5).to_le_bytes());
    body.extend((width as u32).to_le_bytes());
    body.extend(element(1, &names));
    for (_, e) in fields {
        body.extend(e);
    }
    matrix(name, 2, dims, &body)
}

impl Mat {
    fn new() -> Mat {
        let mut file = b"MATLAB 5.0 MAT-file, test".to_vec();
        file.resize(116, b' ');
        file.extend([0; 8]);
        file.extend(0x0100u16.to_le_bytes());
        file.extend(b"IM");
        Mat { file }
    }

    fn var(mut self, e: Vec<u8>) -> Mat {
        self.file.extend(e);
        self
    }

    fn compressed(mut self, e: Vec<u8>) -> Mat {
        use std::io::Write;
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&e).unwrap();
        let z = z.finish().unwrap();
        self.file.extend(15u32.to_le_bytes());
        self.file.extend((z.len() as u32).to_le_bytes());
        self.file.extend(z);
        self
    }
}

/// Every piece read of the wanted signals: (times in s, values) per signal.
#[derive(Default)]
struct Keep(Vec<(Vec<f64>, Vec<f64>, Option<f64>)>);

impl PieceSink for Keep {
    fn piece(&mut self, signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        if self.0.len() <= signal {
            self.0.resize(signal + 1, Default::default());
        }
        let s = &mut self.0[signal];
        match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                for (i, v) in values.iter().enumerate() {
                    s.0.push(t_ns as f64 / 1e9 + i as f64 / rate_hz);
                    s.1.push(*v);
                }
                s.2 = Some(rate_hz);
            }
            Piece::Stamped { t_ns, values } => {
                s.0.extend(t_ns.iter().map(|&t| t as f64 / 1e9));
                s.1.extend(values);
                s.2 = None;
            }
        }
        Ok(())
    }
}

fn names(f: &MatFile) -> Vec<String> {
    f.signals().iter().map(|s| s.name.clone()).collect()
}

fn read_all(f: &MatFile) -> Keep {
    let all: Vec<usize> = (0..f.signals().len()).collect();
    let mut k = Keep::default();
    let end = f.read(&all, &mut k).unwrap();
    assert_eq!(end.damage, None);
    k
}

fn prop<'a>(f: &'a MatFile, key: &str) -> Vec<&'a str> {
    f.properties
        .iter()
        .filter(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .collect()
}

#[test]
fn structs_cells_and_matrices_become_named_signals() {
    let t: Vec<f64> = (0..8).map(|i| i as f64 / 4.0).collect();
    let m: Vec<f64> = (0..16).map(|i| i as f64).collect(); // 2 x 8: signals in rows
    let cells = matrix(
        "c",
        1,
        &[1, 2],
        &[column("", &[1.0, 2.0]), column("", &[3.0, 4.0])].concat(),
    );
    let file = Mat::new()
        .var(structure(
            "sim",
            &[
                ("t", column("", &t)),
                ("acc", structure("", &[("ab1", column("", &[0.5; 8]))])),
                ("rows", doubles("", &[2, 8], &m)),
                ("dt", column("", &[0.25])),
            ],
        ))
        .var(struct_array(
            "runs",
            &[1, 2],
            &[
                ("x", column("", &[1.0, 2.0, 3.0])),
                ("x", column("", &[4.0, 5.0, 6.0])),
            ],
        ))
        .compressed(cells)
        .file;
    let f = MatFile::open(&file, "t.mat", &MatOptions::default()).unwrap();
    assert_eq!(
        names(&f),
        [
            "sim.acc.ab1",
            "sim.rows(1,:)",
            "sim.rows(2,:)",
            "runs(1).x",
            "runs(2).x",
            "c{1}",
            "c{2}"
        ]
    );
    // `sim.t` times the signals of its length in `sim` and below; the others have none.
    assert_eq!(f.signals()[0].rate_hz, Some(4.0));
    assert_eq!(f.signals()[1].rate_hz, Some(4.0));
    assert_eq!(f.signals()[3].rate_hz, None);
    assert!(f.signals()[3].start_unknown);
    assert_eq!(prop(&f, "sim.dt"), ["0.25"]);
    assert_eq!(prop(&f, "compressed variables"), ["1"]);
    assert!(prop(&f, "time variable")[0].starts_with("sim.t: 8 samples"));
    let k = {
        let mut k = Keep::default();
        f.read(&[0, 1, 2], &mut k).unwrap();
        k
    };
    assert_eq!(k.0[0].1, [0.5; 8]);
    // Row 2 of the column-major 2 x 8 matrix: 1, 3, 5, ...
    assert_eq!(
        k.0[2].1,
        (0..8).map(|i| (2 * i + 1) as f64).collect::<Vec<_>>()
    );
    assert_eq!(k.0[1].0, t);
    // An untimed signal is refused with what to set.
    let e = f.read(&[3], &mut Keep::default()).unwrap_err().to_string();
    assert!(
        e.contains("t.mat") && e.contains("runs(1).x") && e.contains("--rate"),
        "{e}"
    );
    // ... and read at `--rate`.
    let opts = MatOptions {
        rate_hz: Some(100.0),
        ..MatOptions::default()
    };
    let f = MatFile::open(&file, "t.mat", &opts).unwrap();
    let k = read_all(&f);
    assert_eq!(k.0[5].1, [1.0, 2.0]);
    assert_eq!(k.0[5].2, Some(100.0));
    assert_eq!(k.0[4].0, [0.0, 0.01, 0.02]);
}

#[test]
fn the_mapped_time_vector_and_a_stamped_one() {
    let tt = [0.0, 0.1, 0.25, 0.3];
    let file = Mat::new()
        .var(column("clock", &tt))
        .var(column("x", &[1.0, 2.0, 3.0, 4.0]))
        .var(column("time", &[0.0, 1.0, 2.0, 3.0]))
        .file;
    // By name, `time` wins; mapped, `clock` does (and is not uniform).
    let f = MatFile::open(&file, "t.mat", &MatOptions::default()).unwrap();
    assert_eq!(names(&f), ["clock", "x"]);
    assert_eq!(f.signals()[1].rate_hz, Some(1.0));
    let opts = MatOptions {
        time_variable: Some("CLOCK".into()),
        ..MatOptions::default()
    };
    let f = MatFile::open(&file, "t.mat", &opts).unwrap();
    assert_eq!(names(&f), ["x", "time"]);
    let k = read_all(&f);
    assert_eq!(k.0[0].0, tt);
    assert_eq!(k.0[0].2, None);
    // A mapped time vector that goes backwards is an error naming it.
    let bad = Mat::new()
        .var(column("clock", &[0.0, 0.2, 0.1]))
        .var(column("x", &[1.0, 2.0, 3.0]))
        .file;
    let e = MatFile::open(&bad, "t.mat", &opts).unwrap_err().to_string();
    assert!(e.contains("`clock`") && e.contains("not increasing"), "{e}");
}

#[test]
fn big_endian_and_narrow_storage() {
    // A double array stored as int16 values, big-endian, as MATLAB may write it.
    let mut file = b"MATLAB 5.0 MAT-file, be".to_vec();
    file.resize(116, b' ');
    file.extend([0; 8]);
    file.extend(0x0100u16.to_be_bytes());
    file.extend(b"MI");
    let be = |ty: u32, p: &[u8]| {
        let mut e = ty.to_be_bytes().to_vec();
        e.extend((p.len() as u32).to_be_bytes());
        e.extend(p);
        pad8(e)
    };
    let mut inner = be(6, &[6u32.to_be_bytes(), [0; 4]].concat());
    inner.extend(be(5, &[3i32.to_be_bytes(), 1i32.to_be_bytes()].concat()));
    inner.extend(be(1, b"v"));
    inner.extend(be(
        3,
        &[
            (-2i16).to_be_bytes(),
            7i16.to_be_bytes(),
            300i16.to_be_bytes(),
        ]
        .concat(),
    ));
    file.extend(be(14, &inner));
    let opts = MatOptions {
        rate_hz: Some(2.0),
        ..MatOptions::default()
    };
    let f = MatFile::open(&file, "be.mat", &opts).unwrap();
    assert_eq!(prop(&f, "byte order"), ["big-endian"]);
    assert!(
        f.signals()[0]
            .properties
            .contains(&("stored as".into(), "int16".into()))
    );
    assert_eq!(read_all(&f).0[0].1, [-2.0, 7.0, 300.0]);
}

#[test]
fn v73_v4_and_damaged_headers_are_refused_with_the_reason() {
    let err = |b: &[u8]| {
        MatFile::open(b, "x.mat", &MatOptions::default())
            .unwrap_err()
            .to_string()
    };
    let mut v73 = b"MATLAB 7.3 MAT-file, Platform: GLNXA64".to_vec();
    v73.resize(512, b' ');
    v73.extend(HDF5_MAGIC);
    let e = err(&v73);
    assert!(
        e.contains("x.mat") && e.contains("v7.3") && e.contains("-v7"),
        "{e}"
    );
    let e = err(&[0u8; 200]);
    assert!(e.contains("not a MAT v5 file") && e.contains("v4"), "{e}");
    let mut m = Mat::new().var(column("x", &[1.0, 2.0])).file;
    m[126..128].copy_from_slice(b"XX");
    assert!(err(&m).contains("byte-order mark"), "{}", err(&m));
    let e = err(&m[..100]);
    assert!(e.contains("128-byte"), "{e}");
}

#[test]
fn damage_is_an_error_or_a_stop_never_a_panic() {
    let good = Mat::new()
        .var(column("t", &[0.0, 1.0, 2.0]))
        .var(column("x", &[1.0, 2.0, 3.0]))
        .file;
    let second = 128 + column("t", &[0.0, 1.0, 2.0]).len();
    // The second variable's size overwritten: the first is kept, the damage said with its byte.
    let mut d = good.clone();
    d[second + 4..second + 8].fill(0xFF);
    let f = MatFile::open(&d, "d.mat", &MatOptions::default()).unwrap();
    assert_eq!(f.damage.as_ref().unwrap().byte_offset, second as u64);
    assert!(f.damage.as_ref().unwrap().message.contains("declares"));
    // The first one's: an error that names the byte.
    let mut d = good.clone();
    d[132..136].fill(0xFF);
    let e = MatFile::open(&d, "d.mat", &MatOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("d.mat") && e.contains("byte 128"), "{e}");
    // Bad zlib data, and a compressed element that declares far more than it can hold.
    let mut z = Mat::new().compressed(column("x", &[1.0; 64])).file;
    z[140..150].fill(0x55);
    let e = MatFile::open(&z, "z.mat", &MatOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("zlib") || e.contains("inflate"), "{e}");
    let mut inner = column("x", &[1.0; 4]);
    inner[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
    let e = MatFile::open(
        &Mat::new().compressed(inner).file,
        "z.mat",
        &MatOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("more than its"), "{e}");
    // Structs nested deeper than the bound.
    let mut deep = column("", &[1.0, 2.0]);
    for _ in 0..40 {
        deep = structure("", &[("a", deep)]);
    }
    let e = MatFile::open(&Mat::new().var(deep).file, "n.mat", &MatOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("nested"), "{e}");
    // Every byte flipped in turn: open and read end without a panic.
    let file = Mat::new()
        .var(structure(
            "s",
            &[
                ("t", column("", &[0.0, 0.5, 1.0])),
                ("v", column("", &[3.0, 4.0, 5.0])),
            ],
        ))
        .compressed(column("w", &[1.0, 2.0, 3.0]))
        .file;
    for at in 0..file.len() {
        for x in [0xFFu8, 0x00, 0x80] {
            let mut d = file.clone();
            d[at] = x;
            if let Ok(f) = MatFile::open(&d, "f.mat", &MatOptions::default()) {
                let all: Vec<usize> = (0..f.signals().len()).collect();
                let _ = f.read(&all, &mut Keep::default());
            }
        }
    }
}

/// Random damage to the committed files (a scipy-written compressed one and the big-endian
/// one written byte by byte): 1 to 4 bytes xor-ed or set to 0xFF, now and then a cut, 1500
/// times each, fixed seed. Open and a read of every signal end with a value or an error.
#[test]
fn random_damage_to_the_committed_files_never_panics() {
    use rand::{RngExt, SeedableRng};
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/formats/");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let mut opened = 0;
    for name in ["mat_bigendian.mat", "mat_mbs.mat"] {
        let good = std::fs::read(format!("{dir}{name}")).unwrap();
        for _ in 0..1500 {
            let mut d = good.clone();
            for _ in 0..rng.random_range(1..=4) {
                // Most edits in the headers and tags near the start, where the sizes are.
                let at = if rng.random_range(0..4) == 0 {
                    rng.random_range(0..d.len())
                } else {
                    rng.random_range(0..d.len().min(400))
                };
                d[at] = if rng.random_range(0..2) == 0 {
                    0xFF
                } else {
                    d[at] ^ rng.random_range(1..=255u8)
                };
            }
            if rng.random_range(0..5) == 0 {
                d.truncate(rng.random_range(0..d.len()));
            }
            let opts = MatOptions {
                rate_hz: Some(256.0),
                ..MatOptions::default()
            };
            if let Ok(f) = MatFile::open(&d, name, &opts) {
                opened += 1;
                let all: Vec<usize> = (0..f.signals().len()).collect();
                let _ = f.read(&all, &mut Keep::default());
            }
        }
    }
    // The edits are not all fatal: a share of the files still opens (and is read).
    assert!(opened > 100, "{opened} of 3000 damaged files opened");
}
