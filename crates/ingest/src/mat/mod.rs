//! MATLAB MAT files (`.mat`, level 5: what `save -v6` and `save -v7` write, and
//! `scipy.io.savemat`) as a [`SignalFile`]: the common export of MBS tools and research code.
//!
//! What is read (after MathWorks' "MAT-File Format", see `mat/parse.rs`):
//! - both byte orders (`IM` little-endian, `MI` big-endian), uncompressed variables (read
//!   straight from the file's bytes) and compressed ones (`miCOMPRESSED`, zlib via `flate2`,
//!   inflated at open and held while the file is open: memory is their inflated size);
//! - numeric arrays of every class (`double`, `single`, `int8` ... `uint64`) and `logical`,
//!   whatever type their values are stored in (MATLAB stores a `double` array in `uint8` when
//!   its values fit);
//! - structs, nested, as dotted paths (`sim.acc.ab1`); a struct array's elements as `s(2).x`
//!   and a cell array's cells as `c{3}` (1-based, MATLAB's notation).
//!
//! Signals: a vector (N x 1 or 1 x N, N >= 2) is one signal named by its path. A 2-D matrix
//! is one signal per column, `acc(:,1)` ... `acc(:,4)`, when it has at least as many rows as
//! columns (the time runs down the rows, MATLAB's usual layout), else one per row, `acc(1,:)`.
//! A scalar or a one-row char array is shown as a property of the file (`sim.dt = 0.001`).
//! Complex, sparse, object, function-handle arrays, char arrays of several rows and arrays of
//! more than two dimensions are listed as skipped (`skipped variable`). A MAT file carries no
//! units: the channel map's `unit` gives them (else `channels.accel_unit`, km/h for speed).
//!
//! Time, per signal, in this order:
//! 1. the vector named by `channels.time_column` (exactly, else without regard to case), if it
//!    has the signal's length;
//! 2. else a vector with the signal's length called `t`, `time`, `time_s`, `t_s`, `times`,
//!    `timestamp` or `zeit` (any case) in the signal's own struct or the nearest one above it
//!    (`sim.t` for `sim.acc.ab1`; `gps.t` for `gps.speed`);
//! 3. else `channels.rate_hz` (`--rate`): samples `1 / rate` s apart from 0.
//!
//! A time vector is in s, finite and increasing; a uniform one (within 1 % of a step,
//! the rate snapped to a whole Hz within 1e-6) gives blocks at its rate, any other one
//! time-stamped samples. A vector used as time is not a signal itself (it is listed as a
//! `time variable`). A signal with no time is listed without a rate; reading it is refused
//! with what to set, and `inspect` (which opens the file to describe it) counts its samples
//! 1 s apart, with a warning saying so. The file has no absolute start: times are s from the
//! file's own zero.
//!
//! Not read: MAT v7.3 files (HDF5 inside a 512-byte MAT header). They are refused with advice
//! (save with `-v7` or `-v6`, or export CSV): the pure-Rust HDF5 readers checked for this
//! (`hdf5-rust` 2.0 reads uncompressed chunked datasets only; `rust-hdf5` 0.7, `hdf5-pure` and
//! `hdf5-pure-rust`, the latter with yanked releases, are young single-maintainer crates) do
//! not yet meet the bar of the readers here, and `hdf5-metno` needs the C library. MAT v4
//! files (no text header) are refused too.
//!
//! Damage: every tag's size is checked against the bytes of its enclosing element before
//! anything is read, a compressed variable's declared size against what its compressed bytes
//! can hold before it is inflated, and nesting is bounded. A damaged variable after good ones
//! ends the walk there ([`ReadEnd::damage`], with its byte); a damaged first variable is an
//! error naming the file, the byte and what is wrong.

mod parse;

use crate::IngestError;
use crate::source::{Piece, PieceSink, ReadEnd, SignalFile, SignalInfo, SourceDamage};
use bogieval_core::config::ChannelsConfig;
use parse::{Bad, Data, Entry, Kind, MI_COMPRESSED, MI_MATRIX, Order, Walk, show_dims};

/// Samples per delivered piece at most.
pub const WINDOW: usize = 16_384;

/// The HDF5 signature, at byte 512 of a MAT v7.3 file.
const HDF5_MAGIC: &[u8] = b"\x89HDF\r\n\x1a\n";

/// Last names of a vector taken as a time vector (compared without case).
const TIME_NAMES: &[&str] = &["t", "time", "time_s", "t_s", "times", "timestamp", "zeit"];

/// Whether `head` (the first 15 bytes are enough) starts a MAT file of level 5 or 7.3: the
/// text `MATLAB 5.0 MAT-file` (or `7.3`). A v7.3 file is sent to [`MatFile::open`] too, which
/// refuses it with advice.
pub fn is_mat(head: &[u8]) -> bool {
    head.starts_with(b"MATLAB ") && head.get(11..15) == Some(b"MAT-")
}

/// How [`MatFile::open`] times the signals (see the module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MatOptions {
    /// The time vector's path (`channels.time_column`), looked for first.
    pub time_variable: Option<String>,
    /// Sample rate, Hz, of signals with no time vector (`channels.rate_hz`, `--rate`).
    pub rate_hz: Option<f64>,
    /// Opened to describe the file (`inspect`): a signal with no time is counted with its
    /// samples 1 s apart (with a warning) instead of being refused.
    pub describe: bool,
}

impl MatOptions {
    /// The options a channel map gives: its `time_column` and `rate_hz`.
    pub fn from_channels(cfg: &ChannelsConfig, describe: bool) -> MatOptions {
        MatOptions {
            time_variable: Some(cfg.time_column.trim().to_string()).filter(|s| !s.is_empty()),
            rate_hz: cfg.rate_hz,
            describe,
        }
    }
}

/// A signal's time base.
#[derive(Debug, Clone, PartialEq)]
enum Timebase {
    Uniform {
        t0_ns: i128,
        rate_hz: f64,
    },
    /// A time vector that is not uniform: its values, s.
    Stamped(Series),
    None,
}

/// A run of values: `len` values of `data` from value `start`, `stride` apart.
#[derive(Debug, Clone, PartialEq)]
struct Series {
    data: Data,
    start: usize,
    stride: usize,
    len: usize,
}

/// One candidate signal found by the walk.
struct Candidate {
    name: String,
    series: Series,
    entry: usize,
}

/// A MAT file opened over its bytes (a memory map or a buffer).
pub struct MatFile<'a> {
    bytes: &'a [u8],
    source: String,
    order: Order,
    /// The inflated compressed variables (buffer `k + 1` of [`Data::buf`]).
    inflated: Vec<Vec<u8>>,
    signals: Vec<SignalInfo>,
    series: Vec<Series>,
    times: Vec<Timebase>,
    properties: Vec<(String, String)>,
    start_ns: Option<i128>,
    damage: Option<SourceDamage>,
    describe: bool,
    release: Option<&'a dyn Fn(usize)>,
}

impl std::fmt::Debug for MatFile<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MatFile")
            .field("source", &self.source)
            .field("signals", &self.signals)
            .finish_non_exhaustive()
    }
}

impl<'a> MatFile<'a> {
    /// Walk the file's variables and find each signal's time (see the module docs). `source`
    /// names the file in messages.
    pub fn open(
        bytes: &'a [u8],
        source: &str,
        opts: &MatOptions,
    ) -> Result<MatFile<'a>, IngestError> {
        Self::open_with_release(bytes, source, opts, None)
    }

    /// [`Self::open`], calling `release(upto)` once the reader is done with the bytes before
    /// `upto` (after open when every variable was compressed, and after a read), so the caller
    /// can give a memory map's pages back.
    pub fn open_with_release(
        bytes: &'a [u8],
        source: &str,
        opts: &MatOptions,
        release: Option<&'a dyn Fn(usize)>,
    ) -> Result<MatFile<'a>, IngestError> {
        let order = header(bytes, source)?;
        let mut file = MatFile {
            bytes,
            source: source.to_string(),
            order,
            inflated: Vec::new(),
            signals: Vec::new(),
            series: Vec::new(),
            times: Vec::new(),
            properties: Vec::new(),
            start_ns: None,
            damage: None,
            describe: opts.describe,
            release,
        };
        let text = String::from_utf8_lossy(&bytes[..116]);
        file.properties.push((
            "header".into(),
            text.trim_end_matches(['\0', ' ']).to_string(),
        ));
        file.properties.push((
            "byte order".into(),
            match order {
                Order::Little => "little-endian",
                Order::Big => "big-endian",
            }
            .into(),
        ));
        let entries = file.walk()?;
        file.signals_from(&entries, opts)?;
        if entries.iter().all(|e| match &e.kind {
            Kind::Numeric { data, .. } => data.buf != 0,
            _ => true,
        }) && let Some(r) = release
        {
            r(bytes.len());
        }
        Ok(file)
    }

    fn buf(&self, k: usize) -> &[u8] {
        if k == 0 {
            self.bytes
        } else {
            &self.inflated[k - 1]
        }
    }

    /// Walk the top-level variables into entries.
    fn walk(&mut self) -> Result<Vec<Entry>, IngestError> {
        let b = self.bytes;
        let o = self.order;
        let mut out = Vec::new();
        let mut at = 128;
        let mut variables = 0usize;
        let mut compressed = 0usize;
        while at < b.len() {
            let kept = out.len();
            let result: Result<usize, (usize, Bad, bool)> = (|| {
                let top = parse::top_level(o, b, at).map_err(|e| (0, e, false))?;
                match top.ty {
                    MI_MATRIX => {
                        let mut w = Walk {
                            order: o,
                            buf: 0,
                            out: &mut out,
                        };
                        w.matrix(b, at, b.len(), None, 0)
                            .map_err(|e| (0, e, false))?;
                    }
                    MI_COMPRESSED => {
                        let z = &b[top.data..top.data + top.len];
                        let inner = parse::inflate(o, z).map_err(|e| (0, e, true))?;
                        let buf = self.inflated.len() + 1;
                        let mut w = Walk {
                            order: o,
                            buf,
                            out: &mut out,
                        };
                        w.matrix(&inner, 0, inner.len(), None, 0)
                            .map_err(|e| (buf, e, true))?;
                        self.inflated.push(inner);
                        compressed += 1;
                    }
                    t => {
                        return Err((
                            0,
                            parse::Bad {
                                at,
                                message: format!(
                                    "expected a variable (miMATRIX, type 14, or miCOMPRESSED, type 15), found an element of type {t}"
                                ),
                            },
                            false,
                        ));
                    }
                }
                Ok(top.next)
            })();
            match result {
                Ok(next) => {
                    variables += 1;
                    at = next;
                }
                Err((_, e, z)) => {
                    out.truncate(kept);
                    let message = if z {
                        format!(
                            "compressed variable at byte {at}: byte {} of its inflated data: {}",
                            e.at, e.message
                        )
                    } else {
                        format!("variable at byte {at}: byte {}: {}", e.at, e.message)
                    };
                    if variables == 0 {
                        return Err(IngestError::format(
                            &self.source,
                            format!("damaged MAT file: {message}; nothing before it to read"),
                        ));
                    }
                    self.damage = Some(SourceDamage {
                        byte_offset: at as u64,
                        message,
                    });
                    break;
                }
            }
            if b.len() - at < 8 && b[at..].iter().all(|&c| c == 0) {
                break;
            }
        }
        self.properties
            .push(("variables".into(), variables.to_string()));
        if compressed > 0 {
            self.properties
                .push(("compressed variables".into(), compressed.to_string()));
        }
        Ok(out)
    }

    /// The signals of the walk's entries and their time bases.
    fn signals_from(&mut self, entries: &[Entry], opts: &MatOptions) -> Result<(), IngestError> {
        let mut cands: Vec<Candidate> = Vec::new();
        for (k, e) in entries.iter().enumerate() {
            match &e.kind {
                Kind::Numeric { data, .. } => {
                    let long: Vec<usize> = e.dims.iter().copied().filter(|&d| d > 1).collect();
                    let series = |start, stride, len| Series {
                        data: *data,
                        start,
                        stride,
                        len,
                    };
                    match long.len() {
                        _ if data.count == 0 => {}
                        0 => {
                            let v = data.mi.get(self.order, self.buf(data.buf), data.offset);
                            self.properties.push((e.path.clone(), format!("{v}")));
                        }
                        1 => cands.push(Candidate {
                            name: e.path.clone(),
                            series: series(0, 1, data.count),
                            entry: k,
                        }),
                        2 if e.dims.len() == 2 => {
                            let (rows, cols) = (e.dims[0], e.dims[1]);
                            if rows >= cols {
                                for c in 0..cols {
                                    cands.push(Candidate {
                                        name: format!("{}(:,{})", e.path, c + 1),
                                        series: series(c * rows, 1, rows),
                                        entry: k,
                                    });
                                }
                            } else {
                                for r in 0..rows {
                                    cands.push(Candidate {
                                        name: format!("{}({},:)", e.path, r + 1),
                                        series: series(r, rows, cols),
                                        entry: k,
                                    });
                                }
                            }
                        }
                        _ => self.properties.push((
                            "skipped variable".into(),
                            format!(
                                "{} ({}, more than two dimensions)",
                                e.path,
                                show_dims(&e.dims)
                            ),
                        )),
                    }
                }
                Kind::Text(t) => self.properties.push((e.path.clone(), format!("'{t}'"))),
                Kind::Skipped(why) => self.properties.push((
                    "skipped variable".into(),
                    format!("{} ({why}, {})", e.path, show_dims(&e.dims)),
                )),
            }
        }
        // The time vectors: the mapped one, and the time-named ones.
        let wanted = opts.time_variable.as_deref();
        let mapped = wanted.and_then(|w| {
            cands
                .iter()
                .position(|c| c.name == w)
                .or_else(|| cands.iter().position(|c| c.name.eq_ignore_ascii_case(w)))
        });
        let named = |c: &Candidate| {
            let last = c.name.rsplit('.').next().unwrap_or(&c.name);
            TIME_NAMES.iter().any(|n| last.eq_ignore_ascii_case(n))
        };
        let mut time_of: Vec<Option<Result<Timebase, String>>> = vec![None; cands.len()];
        let mut timebase = |k: usize, this: &MatFile| -> Result<Timebase, String> {
            time_of[k]
                .get_or_insert_with(|| this.time_vector(&cands[k].series))
                .clone()
        };
        if let Some(m) = mapped
            && let Err(why) = timebase(m, self)
        {
            return Err(IngestError::format(
                &self.source,
                format!(
                    "time variable `{}` (channels.time_column) {why}",
                    cands[m].name
                ),
            ));
        }
        // The time-named vectors by (struct, length), for the nearest-struct search.
        let mut by_scope: std::collections::HashMap<(&str, usize), Vec<usize>> =
            std::collections::HashMap::new();
        for (j, t) in cands.iter().enumerate() {
            if named(t) {
                by_scope
                    .entry((parent(&t.name), t.series.len))
                    .or_default()
                    .push(j);
            }
        }
        let mut chosen: Vec<Option<usize>> = vec![None; cands.len()];
        for (k, c) in cands.iter().enumerate() {
            if Some(k) == mapped {
                continue;
            }
            if let Some(m) = mapped
                && cands[m].series.len == c.series.len
            {
                chosen[k] = Some(m);
                continue;
            }
            // The nearest time-named vector of the same length, from the signal's own struct up
            // (not a column of the signal's own matrix).
            let mut scope = parent(&c.name);
            loop {
                let found = by_scope
                    .get(&(scope, c.series.len))
                    .into_iter()
                    .flatten()
                    .copied()
                    .find(|&j| j != k && cands[j].entry != c.entry && timebase(j, self).is_ok());
                if found.is_some() {
                    chosen[k] = found;
                    break;
                }
                if scope.is_empty() {
                    break;
                }
                scope = parent(scope);
            }
        }
        let mut users = vec![0usize; cands.len()];
        for j in chosen.iter().flatten() {
            users[*j] += 1;
        }
        let is_time: Vec<bool> = (0..cands.len())
            .map(|j| Some(j) == mapped || users[j] > 0)
            .collect();
        for (j, c) in cands.iter().enumerate() {
            if !is_time[j] {
                continue;
            }
            let what = match timebase(j, self) {
                Ok(Timebase::Uniform { rate_hz, .. }) => {
                    format!("uniform at {} Hz", crate::assemble::map::trim_rate(rate_hz))
                }
                Ok(_) => "time-stamped".into(),
                Err(e) => e,
            };
            let (a, z) = (
                self.value(&c.series, 0),
                self.value(&c.series, c.series.len - 1),
            );
            self.properties.push((
                "time variable".into(),
                format!(
                    "{}: {} samples, {a} to {z} s, {what}, the time of {} signal(s)",
                    c.name, c.series.len, users[j]
                ),
            ));
        }
        let mut untimed = 0usize;
        for (k, c) in cands.iter().enumerate() {
            if is_time[k] {
                continue;
            }
            let e = &entries[c.entry];
            let Kind::Numeric {
                class,
                logical,
                data,
            } = &e.kind
            else {
                continue;
            };
            let class_name = if *logical {
                "logical"
            } else {
                parse::class_name(*class)
            };
            let mut properties = vec![
                ("class".to_string(), class_name.to_string()),
                ("dimensions".to_string(), show_dims(&e.dims)),
            ];
            if data.mi.name() != class_name {
                properties.push(("stored as".into(), data.mi.name().into()));
            }
            let (time, said) = match chosen[k] {
                Some(j) => (
                    timebase(j, self).unwrap_or(Timebase::None),
                    cands[j].name.clone(),
                ),
                None => match opts.rate_hz {
                    Some(r) if r.is_finite() && r > 0.0 => (
                        Timebase::Uniform {
                            t0_ns: 0,
                            rate_hz: r,
                        },
                        format!(
                            "channels.rate_hz (--rate) = {} Hz, from 0",
                            crate::assemble::map::trim_rate(r)
                        ),
                    ),
                    _ => {
                        untimed += 1;
                        (
                            Timebase::None,
                            format!(
                                "none: no time vector of {} samples (name it with `channels.time_column`) and no `--rate`",
                                c.series.len
                            ),
                        )
                    }
                },
            };
            properties.push(("time".into(), said));
            let (rate_hz, start_ns) = match &time {
                Timebase::Uniform { t0_ns, rate_hz } => (Some(*rate_hz), Some(*t0_ns)),
                Timebase::Stamped(s) => (None, Some(secs_to_ns(self.value(s, 0)))),
                Timebase::None => (None, None),
            };
            self.signals.push(SignalInfo {
                name: c.name.clone(),
                field: None,
                unit: None,
                rate_hz,
                samples: Some(c.series.len as u64),
                start_ns,
                start_unknown: start_ns.is_none(),
                properties,
            });
            self.series.push(c.series.clone());
            self.times.push(time);
        }
        if untimed > 0 && opts.describe {
            self.properties.push((
                "untimed signals".into(),
                format!("{untimed}: `inspect` counts their samples 1 s apart"),
            ));
        }
        Ok(())
    }

    /// Value `i` of a series.
    fn value(&self, s: &Series, i: usize) -> f64 {
        let d = &s.data;
        let at = d.offset + (s.start + i * s.stride) * d.mi.size();
        d.mi.get(self.order, self.buf(d.buf), at)
    }

    /// The time base a vector gives, or why it gives none.
    fn time_vector(&self, s: &Series) -> Result<Timebase, String> {
        if s.len < 2 {
            return Err(format!(
                "has {} value(s), at least 2 are needed for a time",
                s.len
            ));
        }
        let t0 = self.value(s, 0);
        let t_last = self.value(s, s.len - 1);
        let mut prev = f64::NEG_INFINITY;
        for i in 0..s.len {
            let t = self.value(s, i);
            // Beyond 1e10 s the ns would not fit the clock's range of use.
            if !t.is_finite() || t.abs() > 1e10 {
                return Err(format!("is not a time in s: value {} is {t}", i + 1));
            }
            if t <= prev {
                return Err(format!(
                    "is not increasing: value {} ({t} s) is not after value {} ({prev} s)",
                    i + 1,
                    i
                ));
            }
            prev = t;
        }
        let mut rate = (s.len - 1) as f64 / (t_last - t0);
        if (rate - rate.round()).abs() <= 1e-6 * rate && rate.round() > 0.0 {
            rate = rate.round();
        }
        let uniform = rate.is_finite()
            && rate <= bogieval_core::recording::MAX_RATE_HZ
            && (0..s.len).all(|i| (self.value(s, i) - t0 - i as f64 / rate).abs() <= 0.01 / rate);
        Ok(if uniform {
            Timebase::Uniform {
                t0_ns: secs_to_ns(t0),
                rate_hz: rate,
            }
        } else {
            Timebase::Stamped(s.clone())
        })
    }
}

/// s to ns on the file's clock.
fn secs_to_ns(t: f64) -> i128 {
    (t * 1e9).round() as i128
}

/// The struct path above `name` (`sim.acc` for `sim.acc.ab1`, `` for `t`).
fn parent(name: &str) -> &str {
    name.rfind('.').map_or("", |k| &name[..k])
}

/// Check the 128-byte header and give the byte order; v7.3 and v4 files are refused here.
fn header(b: &[u8], source: &str) -> Result<Order, IngestError> {
    let v73_advice = "save it in MATLAB with `save(file, '-v7')` (or `-v6`, uncompressed) or export the signals to CSV";
    if b.starts_with(b"MATLAB 7.3") || b.get(512..520) == Some(HDF5_MAGIC) {
        return Err(IngestError::format(
            source,
            format!("a MAT v7.3 file (HDF5 inside), which bogieval does not read: {v73_advice}"),
        ));
    }
    if !b.starts_with(b"MATLAB") {
        return Err(IngestError::format(
            source,
            format!(
                "not a MAT v5 file: it starts with {:?}, expected the text `MATLAB 5.0 MAT-file` (a MAT v4 file, `save -v4`, is not read either: save with `-v7` or `-v6`)",
                String::from_utf8_lossy(&b[..b.len().min(16)])
            ),
        ));
    }
    if b.len() < 128 {
        return Err(IngestError::format(
            source,
            format!(
                "cut short: {} bytes, less than the 128-byte MAT header",
                b.len()
            ),
        ));
    }
    let order = match &b[126..128] {
        b"IM" => Order::Little,
        b"MI" => Order::Big,
        m => {
            return Err(IngestError::format(
                source,
                format!(
                    "damaged MAT header: byte-order mark {:?} at byte 126, expected `IM` or `MI`",
                    String::from_utf8_lossy(m)
                ),
            ));
        }
    };
    match order.u16(b, 124) {
        0x0100 => Ok(order),
        0x0200 => Err(IngestError::format(
            source,
            format!(
                "a MAT v7.3 file (version 0x0200 in its header), which bogieval does not read: {v73_advice}"
            ),
        )),
        v => Err(IngestError::format(
            source,
            format!(
                "damaged MAT header: version {v:#06x} at byte 124, expected 0x0100 (MAT v5, v6, v7)"
            ),
        )),
    }
}

impl SignalFile for MatFile<'_> {
    fn format_name(&self) -> String {
        "MAT".into()
    }

    crate::source::metadata_accessors!();

    fn read(&self, wanted: &[usize], sink: &mut dyn PieceSink) -> Result<ReadEnd, IngestError> {
        let mut end = ReadEnd {
            damage: self.damage.clone(),
            warnings: Vec::new(),
        };
        for &s in wanted {
            let info = self.signals.get(s).ok_or_else(|| {
                IngestError::format(
                    &self.source,
                    format!("signal {s} asked for, the file has {}", self.signals.len()),
                )
            })?;
            if self.times[s] == Timebase::None {
                if self.describe {
                    continue;
                }
                return Err(IngestError::format(
                    &self.source,
                    format!(
                        "variable `{}` ({} samples) has no time: the file has no time vector of its length named by `channels.time_column` or called t, time or time_s beside it; name its time vector with `channels.time_column`, or give the sample rate with `--rate HZ` (`channels.rate_hz`)",
                        info.name, self.series[s].len
                    ),
                ));
            }
        }
        let untimed: Vec<&str> = wanted
            .iter()
            .filter(|&&s| self.times[s] == Timebase::None)
            .map(|&s| self.signals[s].name.as_str())
            .collect();
        if let Some(first) = untimed.first() {
            end.warnings.push(format!(
                "`{first}` and {} more signal(s) have no time (no time vector of their length, no `--rate`): their samples are counted 1 s apart here, a placeholder; name the time vector with `channels.time_column` or give `--rate HZ`",
                untimed.len() - 1
            ));
        }
        let longest = wanted
            .iter()
            .map(|&s| self.series[s].len)
            .max()
            .unwrap_or(0);
        let mut values: Vec<f64> = Vec::with_capacity(WINDOW.min(longest));
        let mut stamps: Vec<i128> = Vec::new();
        let mut from = 0;
        while from < longest {
            for (k, &s) in wanted.iter().enumerate() {
                let series = &self.series[s];
                if from >= series.len {
                    continue;
                }
                let to = (from + WINDOW).min(series.len);
                values.clear();
                values.extend((from..to).map(|i| self.value(series, i)));
                match &self.times[s] {
                    Timebase::Uniform { t0_ns, rate_hz } => sink.piece(
                        k,
                        Piece::Block {
                            t_ns: t0_ns + (from as f64 * 1e9 / rate_hz).round() as i128,
                            rate_hz: *rate_hz,
                            values: &values,
                        },
                    )?,
                    Timebase::Stamped(t) => {
                        stamps.clear();
                        stamps.extend((from..to).map(|i| secs_to_ns(self.value(t, i))));
                        sink.piece(
                            k,
                            Piece::Stamped {
                                t_ns: &stamps,
                                values: &values,
                            },
                        )?
                    }
                    Timebase::None => sink.piece(
                        k,
                        Piece::Block {
                            t_ns: from as i128 * 1_000_000_000,
                            rate_hz: 1.0,
                            values: &values,
                        },
                    )?,
                }
            }
            from += WINDOW;
        }
        if let Some(r) = self.release {
            r(self.bytes.len());
        }
        Ok(end)
    }
}

#[cfg(test)]
mod tests;
