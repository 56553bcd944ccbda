//! TDMS and MDF4 reading speed: each reader streams every signal of a file into a sink that
//! only counts and sums (what any consumer must at least do), so the figure is the reader's.
//!
//! - `cargo bench --bench daq`: criterion over the committed test files
//!   (tests/data/formats: npTDMS 25 segments, asammdf plain and transposed-deflate DZ).
//! - `BOGIEVAL_DAQ_FILES=a.tdms:b.mf4 cargo bench --bench daq`: the same over other files too
//!   (the 1 h files of benches/README.md).
//! - `BOGIEVAL_DAQ_STREAM=FILE target/release/deps/daq-*`: read FILE once and print the time
//!   and the samples, no criterion (run it under `/usr/bin/time -v` for the peak memory).
//!   An `.mcap` FILE is read by `ingest::mcap::read` instead, for the comparison.

use bogieval::ingest::IngestError;
use bogieval::ingest::mdf4::Mdf4File;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};
use bogieval::ingest::tdms::TdmsFile;
use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;
use std::path::{Path, PathBuf};

#[derive(Default)]
struct Count {
    samples: u64,
    sum: f64,
}

impl PieceSink for Count {
    fn piece(&mut self, _signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        let values = match piece {
            Piece::Block { values, .. } | Piece::Stamped { values, .. } => values,
        };
        self.samples += values.len() as u64;
        self.sum += values.iter().sum::<f64>();
        Ok(())
    }
}

/// Open `bytes` by the file's extension and stream every signal; `release` is given the
/// byte ranges the reader is done with.
fn stream<'a>(path: &Path, bytes: &'a [u8], release: &'a dyn Fn(usize)) -> Count {
    let name = path.display().to_string();
    let file: Box<dyn SignalFile + '_> = if name.ends_with(".tdms") {
        Box::new(TdmsFile::open_with_release(bytes, &name, Some(release)).unwrap())
    } else {
        Box::new(Mdf4File::open_with_release(bytes, &name, Some(release)).unwrap())
    };
    let all: Vec<usize> = (0..file.signals().len()).collect();
    let mut count = Count::default();
    file.read(&all, &mut count).unwrap();
    count
}

fn map(path: &Path) -> memmap2::Mmap {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // SAFETY: a file the bench made; nothing truncates it while it is mapped.
    unsafe { memmap2::Mmap::map(&f) }.unwrap()
}

fn files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats");
    let mut out: Vec<PathBuf> = ["npt_segments.tdms", "mdf_plain.mf4", "mdf_dz.mf4"]
        .iter()
        .map(|n| dir.join(n))
        .collect();
    if let Ok(extra) = std::env::var("BOGIEVAL_DAQ_FILES") {
        out.extend(
            extra
                .split(':')
                .filter(|s| !s.is_empty())
                .map(PathBuf::from),
        );
    }
    out
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("daq_read");
    g.sample_size(10);
    for path in files() {
        let bytes = map(&path);
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        g.bench_function(name, |b| {
            b.iter(|| black_box(stream(&path, &bytes, &|_| {}).samples))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    if let Ok(file) = std::env::var("BOGIEVAL_DAQ_STREAM") {
        let path = PathBuf::from(file);
        let t = std::time::Instant::now();
        let bytes = map(&path);
        let (samples, what) = if path.extension().is_some_and(|e| e == "mcap") {
            let cfg = bogieval::Config::default();
            let rec = bogieval::ingest::mcap::read(&bytes, "bench", &cfg.channels, false).unwrap();
            (
                rec.len() as u64 * 4 + rec.speed.len() as u64,
                "ingest::mcap::read",
            )
        } else {
            // Give each finished range's pages back, as a streaming reader of a mapped file
            // must for its memory to stay flat (the MCAP stream does the same).
            let release = |upto: usize| {
                let len = upto / 4096 * 4096;
                if len > 0 {
                    // SAFETY: a read-only map of a file; dropped pages are read back if touched.
                    let _ = unsafe {
                        bytes.unchecked_advise_range(memmap2::UncheckedAdvice::DontNeed, 0, len)
                    };
                }
            };
            (stream(&path, &bytes, &release).samples, "SignalFile::read")
        };
        println!(
            "{}: {what}, {samples} samples, {:.1} MB, {:.3} s",
            path.display(),
            bytes.len() as f64 / 1e6,
            t.elapsed().as_secs_f64()
        );
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
