//! The CSV reader on arbitrary bytes (as the file's content), under three maps: the defaults,
//! a DAQ export's names (`AB1_Z` ... with a `Speed` column), and no time column with a rate.
//! The first byte picks the map; the rest is the file. Every column is also read as `inspect`
//! reads it (all signals, through a checking sink).
#![no_main]

use bogieval::Config;
use bogieval::config::ChannelMap;
use bogieval::ingest::IngestError;
use bogieval::ingest::csv::columns::CsvColumns;
use bogieval::ingest::source::{Piece, PieceSink, SignalFile};
use libfuzzer_sys::fuzz_target;

/// Checks what a reader hands over: lengths agree, times are in order per signal, rates sane.
#[derive(Default)]
struct Check(Vec<Option<i128>>);

impl PieceSink for Check {
    fn piece(&mut self, s: usize, p: Piece<'_>) -> Result<(), IngestError> {
        if self.0.len() <= s {
            self.0.resize(s + 1, None);
        }
        let (first, last) = match p {
            Piece::Block { t_ns, rate_hz, values } => {
                assert!(rate_hz.is_finite() && rate_hz > 0.0, "rate {rate_hz}");
                assert!(!values.is_empty());
                let span = ((values.len() - 1) as f64 * 1e9 / rate_hz).round() as i128;
                (t_ns, t_ns + span)
            }
            Piece::Stamped { t_ns, values } => {
                assert_eq!(t_ns.len(), values.len());
                assert!(!t_ns.is_empty());
                assert!(t_ns.windows(2).all(|w| w[0] < w[1]));
                assert!(values.iter().all(|v| !v.is_nan()));
                (t_ns[0], t_ns[t_ns.len() - 1])
            }
        };
        if let Some(prev) = self.0[s] {
            assert!(first > prev, "signal {s}: {first} after {prev}");
        }
        self.0[s] = Some(last);
        Ok(())
    }
}

fn daq_map() -> Config {
    let mut cfg = Config::default();
    let m = |s: &str| {
        Some(ChannelMap {
            source: s.into(),
            field: None,
            unit: None,
            sign: 1.0,
        })
    };
    cfg.channels.axle1 = m("AB1_Z");
    cfg.channels.axle2 = m("AB2_Z");
    cfg.channels.frame1 = m("BF1_Z");
    cfg.channels.frame2 = m("BF2_Z");
    cfg.channels.speed = m("Speed");
    cfg
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, text)) = data.split_first() else {
        return;
    };
    let cfg = match pick % 3 {
        0 => Config::default(),
        1 => daq_map(),
        _ => {
            let mut c = Config::default();
            c.channels.rate_hz = Some(2048.0);
            c
        }
    };
    if let Ok(rec) = bogieval::ingest::csv::read(text, "fuzz.csv", &cfg) {
        // What the reader returns must be self-consistent: four channels of one length.
        let n = rec.accel.axle1.len();
        assert_eq!(rec.accel.axle2.len(), n);
        assert_eq!(rec.accel.frame1.len(), n);
        assert_eq!(rec.accel.frame2.len(), n);
        assert!(rec.sample_rate_hz.is_finite() && rec.sample_rate_hz > 0.0);
        assert!(rec.speed.iter().all(|s| s.speed_kmh.is_finite() && s.t_s.is_finite()));
    }
    if let Ok(f) = CsvColumns::open(text, "fuzz.csv", &cfg.channels) {
        let all: Vec<usize> = (0..f.signals().len()).collect();
        let _ = f.read(&all, &mut Check::default());
    }
});
