//! An in-memory file of named signals: a test double of a format reader (TDMS, MDF4, ...)
//! for the parts after the format boundary. It holds whole signals and delivers them through
//! the real `SignalFile` contract: pieces of each signal in time order, the signals
//! interleaved in time windows of a chosen length (as TDMS segments or MDF4 records would),
//! or one signal after another (as separate MDF4 data groups would), optionally cut short
//! with a damage report.
#![allow(dead_code)]

use bogieval::Recording;
use bogieval::channel::CHANNELS;
use bogieval::ingest::IngestError;
use bogieval::ingest::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo, SourceDamage};

/// One signal's samples.
#[derive(Debug, Clone)]
pub enum Data {
    /// `values[i]` at `t0_ns + i / rate_hz`.
    Uniform {
        t0_ns: i128,
        rate_hz: f64,
        values: Vec<f64>,
    },
    /// `values[i]` at `t_ns[i]`.
    Stamped { t_ns: Vec<i128>, values: Vec<f64> },
}

impl Data {
    fn len(&self) -> usize {
        match self {
            Data::Uniform { values, .. } | Data::Stamped { values, .. } => values.len(),
        }
    }

    fn time(&self, i: usize) -> i128 {
        match self {
            Data::Uniform { t0_ns, rate_hz, .. } => {
                t0_ns + (i as f64 * 1e9 / rate_hz).round() as i128
            }
            Data::Stamped { t_ns, .. } => t_ns[i],
        }
    }

    /// Index of the first sample at or after `t`.
    fn index_at(&self, t: i128) -> usize {
        let (mut lo, mut hi) = (0, self.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.time(mid) < t {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// How pieces are cut.
#[derive(Debug, Clone)]
pub enum Delivery {
    /// Time windows of these lengths (s), cycled; every signal's samples in a window form one
    /// piece (split further into pieces of at most `max_piece` samples).
    Windows {
        lengths_s: Vec<f64>,
        max_piece: usize,
    },
    /// Each signal whole, one after another, in pieces of `piece` samples.
    Sequential { piece: usize },
}

/// The test double.
#[derive(Debug, Clone)]
pub struct MemSignals {
    pub infos: Vec<SignalInfo>,
    pub data: Vec<Data>,
    pub start_ns: Option<i128>,
    pub delivery: Delivery,
    /// Stop delivering at this time (ns, file clock) and report damage.
    pub cut_at_ns: Option<i128>,
}

/// A signal's metadata.
pub fn info(name: &str, unit: Option<&str>, data: &Data) -> SignalInfo {
    let (rate, start) = match data {
        Data::Uniform { t0_ns, rate_hz, .. } => (Some(*rate_hz), Some(*t0_ns)),
        Data::Stamped { t_ns, .. } => (None, t_ns.first().copied()),
    };
    SignalInfo {
        name: name.to_string(),
        field: None,
        unit: unit.map(String::from),
        rate_hz: rate,
        samples: Some(data.len() as u64),
        start_ns: start,
        start_unknown: false,
        properties: Vec::new(),
    }
}

impl MemSignals {
    /// An empty file delivering in windows of 0.5 s.
    pub fn new() -> MemSignals {
        MemSignals {
            infos: Vec::new(),
            data: Vec::new(),
            start_ns: None,
            delivery: Delivery::Windows {
                lengths_s: vec![0.5],
                max_piece: usize::MAX,
            },
            cut_at_ns: None,
        }
    }

    /// Add a signal.
    pub fn with(mut self, name: &str, unit: Option<&str>, data: Data) -> MemSignals {
        self.infos.push(info(name, unit, &data));
        self.data.push(data);
        self
    }

    /// The four channels and the speed of `rec` (m/s^2 and km/h), named `names[0..5]`,
    /// starting at `t0_ns` on the file's clock. Values are multiplied by `scale[k]` (to put
    /// them in another unit; 1 for none).
    pub fn from_recording(
        rec: &Recording,
        names: [&str; 5],
        units: [Option<&str>; 5],
        scale: [f64; 5],
        t0_ns: i128,
    ) -> MemSignals {
        let mut f = MemSignals::new();
        for c in CHANNELS {
            let k = c.index();
            let values = rec
                .accel
                .get(c)
                .iter()
                .map(|&v| f64::from(v) * scale[k])
                .collect();
            f = f.with(
                names[k],
                units[k],
                Data::Uniform {
                    t0_ns,
                    rate_hz: rec.sample_rate_hz,
                    values,
                },
            );
        }
        let t_ns = rec
            .speed
            .iter()
            .map(|s| t0_ns + (s.t_s * 1e9).round() as i128)
            .collect();
        let values = rec.speed.iter().map(|s| s.speed_kmh * scale[4]).collect();
        f.with(names[4], units[4], Data::Stamped { t_ns, values })
    }

    fn end_ns(&self) -> i128 {
        self.data
            .iter()
            .filter(|d| d.len() > 0)
            .map(|d| d.time(d.len() - 1))
            .max()
            .unwrap_or(0)
    }

    fn begin_ns(&self) -> i128 {
        self.data
            .iter()
            .filter(|d| d.len() > 0)
            .map(|d| d.time(0))
            .min()
            .unwrap_or(0)
    }

    /// Deliver samples `a..b` of signal `s` (wanted index `w`), in pieces of at most `max`.
    fn deliver(
        &self,
        s: usize,
        w: usize,
        a: usize,
        b: usize,
        max: usize,
        sink: &mut dyn PieceSink,
    ) -> Result<(), IngestError> {
        let mut i = a;
        while i < b {
            let j = b.min(i.saturating_add(max.max(1)));
            match &self.data[s] {
                Data::Uniform {
                    rate_hz, values, ..
                } => sink.piece(
                    w,
                    Piece::Block {
                        t_ns: self.data[s].time(i),
                        rate_hz: *rate_hz,
                        values: &values[i..j],
                    },
                )?,
                Data::Stamped { t_ns, values } => sink.piece(
                    w,
                    Piece::Stamped {
                        t_ns: &t_ns[i..j],
                        values: &values[i..j],
                    },
                )?,
            }
            i = j;
        }
        Ok(())
    }
}

impl Default for MemSignals {
    fn default() -> Self {
        MemSignals::new()
    }
}

impl SignalFile for MemSignals {
    fn format_name(&self) -> String {
        "in-memory test signals".into()
    }

    fn start_ns(&self) -> Option<i128> {
        self.start_ns
    }

    fn properties(&self) -> Vec<(String, String)> {
        vec![("made by".into(), "tests/signals_support".into())]
    }

    fn signals(&self) -> &[SignalInfo] {
        &self.infos
    }

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let stop = self.cut_at_ns.unwrap_or(i128::MAX);
        let limit = |s: usize| self.data[s].index_at(stop);
        match &self.delivery {
            Delivery::Sequential { piece } => {
                for (w, &s) in wanted.iter().enumerate() {
                    self.deliver(s, w, 0, limit(s), *piece, sink)?;
                }
            }
            Delivery::Windows {
                lengths_s,
                max_piece,
            } => {
                let mut t = self.begin_ns();
                let end = self.end_ns().min(stop);
                let mut done = vec![0usize; wanted.len()];
                let mut k = 0;
                while t <= end {
                    let len_ns = (lengths_s[k % lengths_s.len()] * 1e9).max(1.0) as i128;
                    k += 1;
                    let next = t + len_ns;
                    for (w, &s) in wanted.iter().enumerate() {
                        let upto = self.data[s].index_at(next.min(stop)).min(limit(s));
                        if upto > done[w] {
                            self.deliver(s, w, done[w], upto, *max_piece, sink)?;
                            done[w] = upto;
                        }
                    }
                    t = next;
                }
                for (w, &s) in wanted.iter().enumerate() {
                    let upto = limit(s);
                    if upto > done[w] {
                        self.deliver(s, w, done[w], upto, *max_piece, sink)?;
                    }
                }
            }
        }
        Ok(ReadEnd {
            damage: self.cut_at_ns.map(|t| SourceDamage {
                byte_offset: 4096,
                message: format!("test cut at {} ns", t),
            }),
            warnings: Vec::new(),
        })
    }
}
