//! Read any recording bogieval reads (MCAP, TDMS, MDF4, CSV), with no other bogieval crate but
//! `bogieval-core`: first what the file holds as named signals (as `bogieval inspect` shows
//! it, with a suggested channel map), then the four channels assembled onto one grid.
//!
//! ```sh
//! cargo run --release -p bogieval-ingest --example read -- tests/data/formats/source.tdms
//! ```
//! An optional second argument is a config TOML whose `[channels]` map names the file's
//! signals (the defaults read bogieval's own layouts).

use bogieval_core::{CHANNELS, Config};
use bogieval_ingest::{ReadOptions, inspect, read_recording};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: read FILE [CONFIG.toml]");
        return ExitCode::from(2);
    };
    let cfg = match Config::load_or_default(args.get(1).map(Path::new)) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let path = Path::new(path);
    match inspect::inspect_path(path, &cfg) {
        Ok(i) => println!("{}", i.to_text()),
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    }
    match read_recording(path, &cfg, &ReadOptions::default()) {
        Ok(rec) => {
            println!(
                "assembled: {} samples per channel at {} Hz, {} GPS samples",
                rec.len(),
                rec.sample_rate_hz,
                rec.speed.len()
            );
            for c in CHANNELS {
                let x = rec.accel.get(c);
                let finite: Vec<f64> = x
                    .iter()
                    .map(|&v| v as f64)
                    .filter(|v| v.is_finite())
                    .collect();
                let ms = finite.iter().map(|v| v * v).sum::<f64>() / finite.len().max(1) as f64;
                println!("  {c}: RMS {:.4} m/s^2 (unfiltered)", ms.sqrt());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
