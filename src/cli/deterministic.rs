//! The deterministic route's options on `validate`, and its summary on the terminal.

use anyhow::{Context, bail};
use bogieval::campaign;
use bogieval::channel::CHANNELS;
use bogieval::config::Config;
use bogieval::deterministic::external::ExternalInput;
use bogieval::deterministic::{
    self, ChainageDirection, DeterministicOptions, DeterministicOutcome, DeterministicResult,
    GeometryBand,
};
use bogieval::ingest::geometry::{TrackGeometry, read_geometry_file_with};
use bogieval::ingest::{ReadOptions, read_recording};
use std::path::{Path, PathBuf};

/// `--track-geometry` (or `--simulated`) and their companions.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("signal_route").args(["track_geometry", "simulated"])))]
pub struct GeometryArgs {
    /// Track geometry of the line: CSV `chainage_m,level_mm` (or `level_left_mm,level_right_mm`,
    /// averaged; other layouts and encodings through the config's [geometry] map), any
    /// spacing, rows in any order, gaps allowed, as a track recording car or `bogieval
    /// estimate-track` writes it. The model then also runs over this track along the
    /// recording's chainage and is compared with it signal against signal (correlation, RMS
    /// deviation, transmissibility; thresholds in [comparison.deterministic]); the exit code
    /// then follows that comparison. One recording at a time.
    #[arg(long, value_name = "FILE.csv")]
    pub track_geometry: Option<PathBuf>,
    /// Another model's output over this run, signal against signal in place of the built-in
    /// model over a geometry: a file in any format bogieval reads (CSV, MAT, MDF4, TDMS, MCAP)
    /// holding the other model's four accelerations, mapped by the config's
    /// [simulated.channels] (the keys of [channels]). `[simulated] chainage` names the signal
    /// holding axle 1's chainage, m, in the recording's frame (--chainage-start,
    /// --chainage-direction); without it the file's time is the recording's, from its first
    /// sample. Then the deterministic route as with --track-geometry: alignment by
    /// cross-correlation, the same band-pass and windows, correlation and RMS deviation per
    /// sequence and channel; the exit code follows it. One recording at a time.
    #[arg(long, value_name = "FILE", conflicts_with = "track_geometry")]
    pub simulated: Option<PathBuf>,
    /// The band the geometry was filtered to: `raw` (not filtered), `D1` (3-25 m), `D2`
    /// (25-70 m), `D3` (70-150 m) or wavelengths `LO-HI` in m; the comparison is then made in
    /// that band only [default: raw].
    #[arg(long, value_name = "BAND", requires = "signal_route")]
    pub geometry_band: Option<String>,
    /// Chainage of axle 1 at the recording's first sample, m; the chainage then grows with the
    /// integrated GPS speed, and the alignment searches +-deterministic.alignment_window_m
    /// (100 m) around it [default: 0].
    #[arg(
        long,
        value_name = "M",
        allow_hyphen_values = true,
        requires = "signal_route"
    )]
    pub chainage_start: Option<f64>,
    /// Whether the recording's chainage grows (`increasing`) or falls (`decreasing`: a train
    /// running towards lower kilometres) with the distance run from --chainage-start
    /// [default: increasing].
    #[arg(long, value_name = "DIR", requires = "signal_route")]
    pub chainage_direction: Option<String>,
}

impl GeometryArgs {
    /// The route's options, when a geometry is given.
    pub fn options(&self) -> anyhow::Result<DeterministicOptions> {
        let band = match &self.geometry_band {
            Some(b) => GeometryBand::parse(b).map_err(anyhow::Error::msg)?,
            None => GeometryBand::Raw,
        };
        let chainage_start_m = self.chainage_start.unwrap_or(0.0);
        if !chainage_start_m.is_finite() {
            bail!("--chainage-start {chainage_start_m}: expected a chainage in m");
        }
        let direction = match &self.chainage_direction {
            Some(d) => ChainageDirection::parse(d)
                .map_err(|e| anyhow::anyhow!("--chainage-direction: {e}"))?,
            None => ChainageDirection::Increasing,
        };
        Ok(DeterministicOptions {
            chainage_start_m,
            band,
            direction,
        })
    }

    /// Check the options and read the geometry (or the other model's file) before anything
    /// runs, when one is given: a bad file is refused before the campaign is read.
    pub fn prepare(
        &self,
        recordings: &[PathBuf],
        cfg: &Config,
    ) -> anyhow::Result<Option<Prepared>> {
        let (flag, what) = match (&self.track_geometry, &self.simulated) {
            (Some(_), _) => ("--track-geometry", "aligns one recording on the line"),
            (None, Some(_)) => (
                "--simulated",
                "compares one recording with another model's run",
            ),
            (None, None) => return Ok(None),
        };
        let opts = self.options()?;
        let files = campaign::expand_inputs(recordings)?;
        if files.len() != 1 {
            bail!(
                "{flag} {what}, got {} ({}): run validate once per recording",
                files.len(),
                files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        let mut opts = opts;
        let own = own_chainage(&files[0], cfg, self)?;
        if let Some((start, direction, _)) = &own {
            opts.chainage_start_m = *start;
            opts.direction = *direction;
        }
        let side = match (&self.track_geometry, &self.simulated) {
            (Some(geometry), _) => {
                Side::Geometry(read_geometry_file_with(geometry, cfg.geometry.as_ref())?)
            }
            (None, Some(sim)) => Side::External(read_simulated(sim, cfg)?),
            (None, None) => unreachable!("returned above"),
        };
        Ok(Some(Prepared {
            recording: files[0].clone(),
            side,
            opts,
            own_chainage: own.map(|(_, _, note)| note),
        }))
    }
}

/// A recording sampled by distance (`[channels] distance_column`) carries its own chainage:
/// unless --chainage-start or --chainage-direction is given, the route starts where its first
/// row is and runs the way its rows go. Returns the start (m), the direction and the note
/// saying so.
fn own_chainage(
    recording: &Path,
    cfg: &Config,
    args: &GeometryArgs,
) -> anyhow::Result<Option<(f64, ChainageDirection, String)>> {
    let Some(column) = &cfg.channels.distance_column else {
        return Ok(None);
    };
    if args.chainage_start.is_some() || args.chainage_direction.is_some() {
        return Ok(None);
    }
    let Some((first, last)) = bogieval::ingest::extra::distance_ends(recording, cfg)? else {
        return Ok(None);
    };
    let direction = if last < first {
        ChainageDirection::Decreasing
    } else {
        ChainageDirection::Increasing
    };
    let note = format!(
        "The recording was sampled by distance: its chainage is its own, the column `{column}` \
         from {first:.2} to {last:.2} m (so --chainage-start {first:.2} and \
         --chainage-direction {}); the alignment then refines it within its window.",
        direction.name()
    );
    Ok(Some((first, direction, note)))
}

/// Read another model's output over the run: its four accelerations through
/// `[simulated.channels]` (else `[channels]`), and its chainage signal when `[simulated]
/// chainage` names one.
fn read_simulated(path: &Path, cfg: &Config) -> anyhow::Result<ExternalInput> {
    let mut sim_cfg = cfg.clone();
    let chainage = cfg.simulated.as_ref().and_then(|s| {
        sim_cfg.channels = s.channels.clone();
        s.chainage.clone()
    });
    let read = ReadOptions::default();
    let input = match chainage {
        Some(name) => {
            let (rec, x) = bogieval::ingest::extra::read_recording_and_signal(
                path,
                &sim_cfg,
                &read,
                &name,
                "[simulated] chainage",
            )?;
            ExternalInput::Chainage(rec, x.name, x.values)
        }
        None => ExternalInput::Time(read_recording(path, &sim_cfg, &read)?),
    };
    let rec = match &input {
        ExternalInput::Chainage(r, ..) | ExternalInput::Time(r) => r,
    };
    if let Some(d) = &rec.damage {
        bail!(
            "--simulated {}: the file is damaged ({}): a simulation must be whole",
            path.display(),
            d.message
        );
    }
    Ok(input)
}

/// The simulated side: the built-in model over a geometry, or another model's file.
enum Side {
    Geometry(TrackGeometry),
    External(ExternalInput),
}

/// What `validate` runs the route on.
pub struct Prepared {
    recording: PathBuf,
    side: Side,
    opts: DeterministicOptions,
    /// Said when the chainage came from the recording's own distance column.
    own_chainage: Option<String>,
}

impl Prepared {
    /// Run the route on the recording: against a geometry streamed (memory flat in its
    /// length, `deterministic::streamed`), or read whole when it cannot be streamed; against
    /// another model's file on the recording read whole.
    pub fn run(&self, cfg: &Config, read: &ReadOptions) -> anyhow::Result<DeterministicResult> {
        let mut r = self.run_route(cfg, read)?;
        if let Some(n) = &self.own_chainage {
            r.notes.insert(0, n.clone());
        }
        Ok(r)
    }

    fn run_route(&self, cfg: &Config, read: &ReadOptions) -> anyhow::Result<DeterministicResult> {
        let geometry = match &self.side {
            Side::Geometry(g) => g,
            Side::External(input) => {
                let rec = read_recording(&self.recording, cfg, read)?;
                return deterministic::external::run_external(cfg, &rec, input.clone(), &self.opts)
                    .with_context(|| {
                        format!(
                            "deterministic comparison of `{}` with another model's run",
                            self.recording.display()
                        )
                    });
            }
        };
        let context = || {
            format!(
                "deterministic comparison of `{}` on `{}`",
                self.recording.display(),
                geometry.source
            )
        };
        if let Some(r) =
            deterministic::streamed::run_file(cfg, &self.recording, read, geometry, &self.opts)
        {
            return Ok(r.with_context(context)?.result);
        }
        let rec = read_recording(&self.recording, cfg, read)?;
        deterministic::run(cfg, &rec, geometry, &self.opts).with_context(context)
    }
}

/// The deterministic comparison in a few lines.
pub fn print_summary(d: &DeterministicResult) {
    println!(
        "deterministic comparison on {} ({}, wavelengths {}-{} m): alignment offset {:+.2} m \
         (correlation {:.3}, chainage start {} m, {})",
        d.geometry.file,
        d.geometry.band.describe(),
        d.wavelength_min_m,
        d.wavelength_max_m,
        d.alignment.offset_m,
        d.alignment.peak_correlation,
        d.alignment.chainage_start_m,
        d.geometry.chainage_direction.name()
    );
    println!("  geometry columns: {}", d.geometry.columns);
    for n in &d.notes {
        println!("  {n}");
    }
    if !d.sequences.is_empty() {
        println!(
            "{} sequence(s) compared, {} not:",
            d.sequences.len(),
            d.not_compared.len()
        );
        println!(
            "  {:<7} {:>9} {:>9} {:>11} {:>7}  judged",
            "channel", "min corr", "mean corr", "max |dev| %", "limit"
        );
        for c in CHANNELS {
            let corr: Vec<f64> = d
                .sequences
                .iter()
                .map(|s| s.channels.get(c).correlation)
                .collect();
            let dev = d
                .sequences
                .iter()
                .map(|s| s.channels.get(c).rms_deviation_pct.abs())
                .fold(0.0, f64::max);
            println!(
                "  {:<7} {:>9.3} {:>9.3} {:>11.1} {:>7.0}  {}",
                c.name(),
                corr.iter().cloned().fold(f64::INFINITY, f64::min),
                corr.iter().sum::<f64>() / corr.len() as f64,
                dev,
                d.thresholds.limit_pct(c),
                if d.verdict.judged_channels.contains(&c) {
                    "yes"
                } else {
                    "no"
                }
            );
        }
    }
    let v = &d.verdict;
    match d.outcome() {
        DeterministicOutcome::Refused => println!(
            "deterministic verdict: REFUSED: {}",
            v.refused_reason.as_deref().unwrap_or("")
        ),
        o => println!(
            "deterministic verdict: {} ({} of {} checks failed); the exit code follows it",
            o.word(),
            v.failed,
            v.checks
        ),
    }
    for r in v.failed_reasons.iter().take(10) {
        println!("  - {r}");
    }
    if v.failed_reasons.len() > 10 {
        println!("  ... {} more in the report", v.failed_reasons.len() - 10);
    }
}
