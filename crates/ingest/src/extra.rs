//! A recording read together with one more named signal of the same file, put on the
//! recording's own time grid: an external model's chainage column beside its four
//! accelerations (`[simulated] chainage`), which the channel map has no quantity for.
//!
//! The recording is read exactly as [`crate::read_recording`] reads it (map, units, signs,
//! resampling); the extra signal is read from the same file in a second pass and linearly
//! interpolated at the grid's instants, whose origin on the file's clock the assembler
//! reports. Outside the signal's own time span, and across a NaN of it, its values are NaN.
//! Only files of named signals have a second signal to name: bogieval's JSON-block MCAP layout
//! is refused with the reason.

use crate::assemble::{self, map};
use crate::registry::{Format, McapRoute};
use crate::source::{Piece, PieceSink, SignalFile};
use crate::{IngestError, ReadOptions, csv, open, registry};
use bogieval_core::{Config, Recording};
use std::path::Path;

/// One more signal of a recording's file, on the recording's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraSignal {
    /// Its name in the file, as asked for.
    pub name: String,
    /// The file's own unit string, if it gives one (the values are not converted).
    pub unit: Option<String>,
    /// One value per sample of the recording (`values[i]` at `i / sample_rate_hz` s), in the
    /// file's unit; NaN where the signal has no value.
    pub values: Vec<f64>,
}

/// Read `path` as a recording under `cfg`'s channel map, and its signal `name` on the
/// recording's grid. `key` names the setting the name came from, for the error when the file
/// has no such signal (`[simulated] chainage`).
pub fn read_recording_and_signal(
    path: &Path,
    cfg: &Config,
    opts: &ReadOptions,
    name: &str,
    key: &str,
) -> Result<(Recording, ExtraSignal), IngestError> {
    let source = path.display().to_string();
    let opened = open(path, &source)?;
    let map = opened.map(&source)?;
    let release = |upto: usize| crate::release_pages(&map, upto);
    let file: Box<dyn SignalFile + '_> = match opened.format {
        Format::Mcap => match registry::mcap_route(&map, &cfg.channels) {
            McapRoute::Signals(open) => open(&map, &source, Some(&release))?,
            McapRoute::Blocks => {
                return Err(IngestError::format(
                    &source,
                    format!(
                        "{key} = \"{name}\" names a signal, but this MCAP file is in bogieval's \
                         block layout, which holds only the four accelerations and the speed"
                    ),
                ));
            }
        },
        Format::Csv => Box::new(csv::open_for_read(&map, &source, cfg)?),
        Format::Signals(fmt) => (fmt.open)(&map, &source, Some(&release))?,
    };
    let (rec, origin_ns) = assemble::read_with_origin(&*file, &source, cfg, opts.strict)?;
    let extra = signal_on_grid(&*file, &source, name, key, origin_ns, &rec)?;
    Ok((rec, extra))
}

/// The distance of the first and the last row, m, of a CSV recording sampled by distance
/// (`[channels] distance_column`; `None` for any other recording): where on the line it ran
/// and which way, for the deterministic route.
pub fn distance_ends(path: &Path, cfg: &Config) -> Result<Option<(f64, f64)>, IngestError> {
    let source = path.display().to_string();
    let opened = open(path, &source)?;
    if !matches!(opened.format, Format::Csv) {
        return Ok(None);
    }
    let map = opened.map(&source)?;
    csv::open_for_read(&map, &source, cfg)?.distance_ends()
}

/// The index of signal `name` in `file`, or the error listing what the file holds.
fn find(file: &dyn SignalFile, source: &str, name: &str, key: &str) -> Result<usize, IngestError> {
    let signals = file.signals();
    let want = name.trim();
    signals.iter().position(|s| s.name == want).ok_or_else(|| {
        let near: Vec<String> = map::nearest(signals, want, 3)
            .into_iter()
            .map(|i| map::describe(&signals[i]))
            .collect();
        IngestError::MissingChannel {
            file: source.to_string(),
            channel: key.to_string(),
            source_name: want.to_string(),
            problem: format!(
                "not found; {}; the file holds {}",
                if near.is_empty() {
                    "no name in the file is close".to_string()
                } else {
                    format!("nearest: {}", near.join(", "))
                },
                map::holdings(signals, 24)
            ),
        }
    })
}

/// Signal `name` of `file` at the instants of `rec`'s grid, which starts at `origin_ns` on
/// the file's clock.
fn signal_on_grid(
    file: &dyn SignalFile,
    source: &str,
    name: &str,
    key: &str,
    origin_ns: i128,
    rec: &Recording,
) -> Result<ExtraSignal, IngestError> {
    let signals = file.signals();
    let want = name.trim();
    let index = find(file, source, name, key)?;
    let mut got = Collect::default();
    let end = file.read(&[index], &mut got)?;
    if let Some(d) = end.damage {
        return Err(IngestError::format(
            source,
            format!(
                "signal `{want}` ({key}): the file is damaged at byte {}: {}",
                d.byte_offset, d.message
            ),
        ));
    }
    if got.t_ns.is_empty() {
        return Err(IngestError::format(
            source,
            format!("signal `{want}` ({key}) holds no samples"),
        ));
    }
    if let Some(k) = got.t_ns.windows(2).position(|w| w[1] <= w[0]) {
        return Err(IngestError::format(
            source,
            format!(
                "signal `{want}` ({key}): its time does not grow at sample {} ({:.6} s after \
                 {:.6} s)",
                k + 1,
                got.t_ns[k + 1] as f64 / 1e9,
                got.t_ns[k] as f64 / 1e9
            ),
        ));
    }
    let dt_ns = 1e9 / rec.sample_rate_hz;
    let values = (0..rec.len())
        .map(|i| interpolate(&got.t_ns, &got.values, origin_ns as f64 + i as f64 * dt_ns))
        .collect();
    Ok(ExtraSignal {
        name: want.to_string(),
        unit: signals[index].unit.clone(),
        values,
    })
}

/// The linear interpolant of `(t, v)` (t strictly increasing, ns) at `at`; NaN outside.
fn interpolate(t: &[i128], v: &[f64], at: f64) -> f64 {
    let first = t[0] as f64;
    let last = t[t.len() - 1] as f64;
    if !(first..=last).contains(&at) {
        return f64::NAN;
    }
    let k = t.partition_point(|&x| (x as f64) <= at);
    if k == t.len() {
        return v[t.len() - 1];
    }
    let (t0, t1) = (t[k - 1] as f64, t[k] as f64);
    let u = (at - t0) / (t1 - t0);
    v[k - 1] + u * (v[k] - v[k - 1])
}

/// The pieces of the one signal read, as time stamps and values.
#[derive(Default)]
struct Collect {
    t_ns: Vec<i128>,
    values: Vec<f64>,
}

impl PieceSink for Collect {
    fn piece(&mut self, _signal: usize, piece: Piece<'_>) -> Result<(), IngestError> {
        match piece {
            Piece::Block {
                t_ns,
                rate_hz,
                values,
            } => {
                let dt = 1e9 / rate_hz;
                for (i, &v) in values.iter().enumerate() {
                    self.t_ns.push(t_ns + (i as f64 * dt).round() as i128);
                    self.values.push(v);
                }
            }
            Piece::Stamped { t_ns, values } => {
                self.t_ns.extend_from_slice(t_ns);
                self.values.extend_from_slice(values);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_inside_and_is_nan_outside() {
        let t = [0i128, 1_000, 3_000];
        let v = [0.0, 10.0, 30.0];
        assert_eq!(interpolate(&t, &v, 500.0), 5.0);
        assert_eq!(interpolate(&t, &v, 2_000.0), 20.0);
        assert_eq!(interpolate(&t, &v, 3_000.0), 30.0);
        assert!(interpolate(&t, &v, -1.0).is_nan());
        assert!(interpolate(&t, &v, 3_001.0).is_nan());
    }

    /// The repo's external-model test files (tests/data/simulated/generate.py): a CSV and an
    /// MDF4 whose axle 1 starts at chainage -8 m and runs at 117 km/h.
    fn simulated(file: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/simulated")
            .join(file)
    }

    fn map(text: &str) -> Config {
        Config::from_toml_str(text, "test").unwrap()
    }

    #[test]
    fn the_chainage_column_lands_on_the_recordings_grid() {
        let csv = map(concat!(
            "[channels]\ntime_column = \"Time [s]\"\n",
            "[channels.axle1]\nsource = \"$Y_WS1_acc_z [g]\"\nunit = \"g\"\n",
            "[channels.axle2]\nsource = \"$Y_WS2_acc_z [g]\"\nunit = \"g\"\n",
            "[channels.frame1]\nsource = \"$Y_BF1_acc_z [g]\"\nunit = \"g\"\n",
            "[channels.frame2]\nsource = \"$Y_BF2_acc_z [g]\"\nunit = \"g\"\n",
        ));
        let mf4 = map(concat!(
            "[channels.axle1]\nsource = \"Axlebox1_AccZ\"\n",
            "[channels.axle2]\nsource = \"Axlebox2_AccZ\"\n",
            "[channels.frame1]\nsource = \"Frame1_AccZ\"\n",
            "[channels.frame2]\nsource = \"Frame2_AccZ\"\n",
        ));
        let v = 117.0 / 3.6;
        for (file, cfg, name) in [
            ("sim_simpack.csv", &csv, "Distance [m]"),
            ("sim_gensys.mf4", &mf4, "Chainage"),
        ] {
            let (rec, x) = read_recording_and_signal(
                &simulated(file),
                cfg,
                &ReadOptions::default(),
                name,
                "[simulated] chainage",
            )
            .unwrap();
            assert_eq!(x.values.len(), rec.len(), "{file}");
            for (i, &s) in x.values.iter().enumerate() {
                let want = -8.0 + v * i as f64 / rec.sample_rate_hz;
                // The CSV writes the chainage to 0.1 mm.
                assert!(
                    (s - want).abs() < 2e-4,
                    "{file}: sample {i}: {s} m, expected {want}"
                );
            }
        }
        let err = read_recording_and_signal(
            &simulated("sim_gensys.mf4"),
            &mf4,
            &ReadOptions::default(),
            "Distance",
            "[simulated] chainage",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("[simulated] chainage") && err.contains("`Chainage` (m, 256 Hz)"),
            "{err}"
        );
    }
}
