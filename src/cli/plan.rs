//! `bogieval plan`: how many sequences a campaign needs at one speed.

use super::simulate::Format;
use bogieval::PerChannel;
use bogieval::compare::rule::running_time;
use bogieval::model::TrackMemo;
use bogieval::plan::spread::{Spread, SpreadBetween};
use bogieval::plan::{self, PlanRequest};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Plan a test run: how many 20 s sequences (and minutes, km) at one speed a campaign needs
/// before the verdict can decide.
///
/// Two numbers: the sequences from which a perfect model passes with 90 % probability, and
/// those from which a model off by 1.5 x the tolerance (`comparison.rule_out_factor`) on every
/// channel, low or high, fails with 90 % probability. Computed with the verdict's own
/// machinery: the run replayed on model track (2000 m sections, each scaled by its own peak,
/// eq. 5) thousands of times and judged by the interval rule, so the figures assume real track
/// varies along the line as the model's does. One speed group's four channels are judged
/// together; a campaign at several speeds needs a little more to fail a model (more checks,
/// wider campaign-wide intervals).
///
/// Real track varies more than the model's: with `--spread S` (or `--from report.json`, the
/// spread a previous campaign measured) every replicate's measured mean is also multiplied
/// by a track factor exp(S z - S^2/2) per recording (or per 2000 m block, `--between
/// blocks`) and judged on the interval `validate` widens for it, so the plan answers how many
/// recordings (or km of distinct track) are needed: more sequences on the same few blocks do
/// not help.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The test speed, km/h.
    #[arg(long, value_name = "KMH")]
    speed: f64,
    /// One |deviation| tolerance for every channel, % [default: comparison.axle_threshold_pct
    /// 10 on the axle-boxes, comparison.frame_threshold_pct 20 on the frame]. Below 100 /
    /// comparison.rule_out_factor (66.667 at 1.5): the model 1.5 x the tolerance low must read
    /// more than zero.
    #[arg(long, value_name = "PCT")]
    tolerance: Option<f64>,
    /// Output format: table (the summary and one row per campaign size) or json (the whole
    /// plan; probabilities as fractions, `_pct` in %).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Standard deviation of ln(track level) between blocks beyond the model's own
    /// variation (what `fixture --quality-spread` and the OC bench's `--between` set; 0.2
    /// is track whose blocks differ by about 20 %).
    #[arg(long, value_name = "S", conflicts_with = "from")]
    spread: Option<f64>,
    /// The spread a previous campaign measured: `comparison.groups[].heterogeneity` of its
    /// report.json (the tau of the group nearest `--speed`, at the `--between` level, or the
    /// larger of its levels when `--between` is not given).
    #[arg(long, value_name = "REPORT.json")]
    from: Option<PathBuf>,
    /// Between what the spread lies: recordings (each on its own stretch of line) or
    /// 2000 m blocks of distance along one run [default: recordings].
    #[arg(long, value_enum)]
    between: Option<BetweenArg>,
    /// Also say how many runs of another model (`validate --simulated-runs`) a group needs,
    /// for runs whose RMS values scatter by S (sd of ln RMS between runs at the speed: about
    /// 0.044 for 200 s runs at 117 km/h on QN2 track; a few runs of the model give it): the
    /// fewest that keep their share of the deviation's 95 % interval under a third of the
    /// measured side's half-width at the sequences a perfect model needs to pass.
    #[arg(long, value_name = "S")]
    pub runs_spread: Option<f64>,
    /// Sequences at the speed in each recording, with a spread between recordings (5: a
    /// recording of about 100 s at the speed).
    #[arg(long, value_name = "N", default_value_t = 5)]
    per_recording: usize,
}

/// `--between`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BetweenArg {
    Recordings,
    Blocks,
}

/// The tau of `report` for the group nearest `speed_kmh`: at `level` ("recordings" or
/// "sections"), or the larger of the levels. Returns tau, the level's name and the group.
fn tau_from_report(
    path: &Path,
    speed_kmh: f64,
    level: Option<&str>,
) -> anyhow::Result<(f64, String, String)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("`{}`: cannot read it: {e}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("`{}`: not JSON: {e}", path.display()))?;
    let groups = v
        .pointer("/comparison/groups")
        .and_then(|g| g.as_array())
        .ok_or_else(|| {
            anyhow::anyhow!(
                "`{}`: no comparison.groups: expected the report.json of `bogieval validate`",
                path.display()
            )
        })?;
    let mut best: Option<(f64, &serde_json::Value)> = None;
    for g in groups {
        if g.pointer("/heterogeneity/tests").is_none() {
            continue;
        }
        if let Some(s) = g.get("speed_kmh").and_then(|s| s.as_f64())
            && best.is_none_or(|(d, _)| (s - speed_kmh).abs() < d)
        {
            best = Some(((s - speed_kmh).abs(), g));
        }
    }
    let Some((_, g)) = best else {
        anyhow::bail!(
            "`{}`: no group has comparison.groups[].heterogeneity (written by validate from \
             the track-spread component on; a group in one recording and one 2000 m section \
             has nothing to measure it from)",
            path.display()
        );
    };
    let label = g
        .get("label")
        .and_then(|l| l.as_str())
        .unwrap_or("?")
        .to_string();
    let tests = g
        .pointer("/heterogeneity/tests")
        .and_then(|t| t.as_array())
        .cloned()
        .unwrap_or_default();
    let found = tests
        .iter()
        .filter_map(|t| {
            let lv = t.get("level")?.as_str()?;
            let tau = t.get("tau")?.as_f64()?;
            (level.is_none_or(|l| l == lv)).then(|| (tau, lv.to_string()))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match found {
        Some((tau, lv)) => Ok((tau, lv, label)),
        None => anyhow::bail!(
            "`{}`: group `{label}` has no heterogeneity test between {} (its sequences lie in \
             one block at that level); try the other --between",
            path.display(),
            level.unwrap_or("blocks")
        ),
    }
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let cfg = super::load_config(config)?;
    let mut req = PlanRequest::from_config(&cfg, args.speed);
    if let Some(t) = args.tolerance {
        req.tolerance_pct = PerChannel::from_array([t; 4]);
        req.tolerance_key = Some("--tolerance");
    }
    let between = args.between.map(|b| match b {
        BetweenArg::Recordings => SpreadBetween::Recordings,
        BetweenArg::Blocks => SpreadBetween::Blocks,
    });
    req.spread = match (args.spread, &args.from) {
        (Some(tau), _) => Some(Spread {
            tau,
            between: between.unwrap_or(SpreadBetween::Recordings),
            sequences_per_recording: args.per_recording,
            source: format!("--spread {tau}"),
        }),
        (None, Some(path)) => {
            let level = between.map(|b| match b {
                SpreadBetween::Recordings => "recordings",
                SpreadBetween::Blocks => "sections",
            });
            let (tau, lv, label) = tau_from_report(path, args.speed, level)?;
            Some(Spread {
                tau,
                between: if lv == "sections" {
                    SpreadBetween::Blocks
                } else {
                    SpreadBetween::Recordings
                },
                sequences_per_recording: args.per_recording,
                source: format!(
                    "measured by `{}`, group {label}, between {}",
                    path.display(),
                    if lv == "sections" {
                        "track sections"
                    } else {
                        "recordings"
                    }
                ),
            })
        }
        (None, None) => None,
    };
    if req.spread.is_none() && args.between.is_some() {
        anyhow::bail!("--between needs --spread S or --from report.json");
    }
    let pool = bogieval::campaign::predictive_pool(&cfg)?;
    let mut p = plan::plan(&cfg, &req, &pool, &TrackMemo::new())?;
    if let Some(s) = args.runs_spread {
        if !(s.is_finite() && s > 0.0 && s < 2.0) {
            anyhow::bail!(
                "--runs-spread {s}: expected the runs' sd of ln RMS, above 0 and below 2"
            );
        }
        // The measured half-width where a perfect model passes (else the largest campaign
        // planned), on the tighter channel.
        let row = p
            .to_pass
            .and_then(|n| p.rows.iter().find(|r| r.sequences == n))
            .or(p.rows.last());
        if let Some(r) = row {
            let h = r
                .half_width_pct
                .iter()
                .map(|(_, &h)| h)
                .fold(f64::INFINITY, f64::min);
            p.runs = Some(plan::runs::runs_needed(s, h));
        }
    }
    if args.format == Format::Json {
        println!("{}", serde_json::to_string_pretty(&p)?);
        return Ok(ExitCode::SUCCESS);
    }
    let tol = &p.tolerance_pct;
    let tol_words = if tol.iter().all(|(_, &t)| t == tol.axle1) {
        format!("{} % on every channel", tol.axle1)
    } else {
        format!("axle-box {} %, frame {} %", tol.axle1, tol.frame1)
    };
    match &p.spread {
        None => println!(
            "Plan at {} km/h, tolerance {tol_words}; sequences of {} s end to end on track like \
             the model's.",
            p.speed_kmh, p.sequence_s
        ),
        Some(sp) => println!(
            "Plan at {} km/h, tolerance {tol_words}; sequences of {} s; track varying by tau = \
             {} in ln between {}{} beyond the model's ({}).",
            p.speed_kmh,
            p.sequence_s,
            sp.tau,
            sp.between.words(),
            match sp.between {
                SpreadBetween::Recordings => format!(
                    ", {} sequence{} per recording",
                    sp.sequences_per_recording,
                    if sp.sequences_per_recording == 1 {
                        ""
                    } else {
                        "s"
                    }
                ),
                SpreadBetween::Blocks => String::new(),
            },
            sp.source
        ),
    }
    let last = p.rows.last().map_or(0, |r| r.sequences);
    let say = |what: &str, n: Option<usize>| match n {
        Some(n) => {
            let row = p.rows.iter().find(|r| r.sequences == n);
            let recs = match row.and_then(|r| r.recordings) {
                Some(j) => format!("{j} recording{} of ", if j == 1 { "" } else { "s" }),
                None => String::new(),
            };
            let blocks = match (row.and_then(|r| r.recordings), row.and_then(|r| r.blocks)) {
                (None, Some(j)) => format!(", {j} blocks of 2000 m"),
                _ => String::new(),
            };
            println!(
                "  {what}: {recs}{n} sequence{} ({}, {:.1} km{blocks})",
                if n == 1 { "" } else { "s" },
                running_time(n as f64 * p.sequence_s / 60.0),
                n as f64 * p.speed_kmh / 3.6 * p.sequence_s / 1000.0
            )
        }
        None => match p.rows.last().and_then(|r| r.recordings) {
            Some(j) => println!("  {what}: more than {j} recordings ({last} sequences)"),
            None => println!("  {what}: more than {last} sequences"),
        },
    };
    say(
        &format!(
            "a perfect model passes with {:.0} % probability from",
            100.0 * p.target
        ),
        p.to_pass,
    );
    say(
        &format!(
            "a model off by {} x the tolerance fails with {:.0} % probability from",
            p.off_factor,
            100.0 * p.target
        ),
        p.to_fail,
    );
    if let Some(r) = &p.runs {
        match (r.runs, r.runs_half_width_pct) {
            (Some(n), Some(w)) => println!(
                "  another model's runs scattering by {} (sd of ln RMS): {n} runs at the speed \
                 (their mean +-{w:.1} %, under a third of the measured +-{:.1} %)",
                r.spread, r.measured_half_width_pct
            ),
            _ => println!(
                "  another model's runs scattering by {}: more than {} runs would be needed \
                 against the measured +-{:.1} %",
                r.spread,
                plan::runs::MAX_RUNS,
                r.measured_half_width_pct
            ),
        }
    }
    println!();
    print_rows(&p);
    println!();
    println!("How: {}.", p.method);
    Ok(ExitCode::SUCCESS)
}

/// One row per campaign size; with a spread, the recordings and blocks first.
fn print_rows(p: &plan::Plan) {
    let spread = p.spread.is_some();
    let w = if spread { 6 } else { 5 };
    let lead = |a: String, b: String| {
        if spread {
            format!("{a:>5} {b:>5} ")
        } else {
            String::new()
        }
    };
    println!(
        "{}{:>w$} {:>6} {:>7} {:>11} {:>11} | {:>20} | {:>17} | {:>17}",
        lead("recs".into(), "blks".into()),
        "seqs",
        "min",
        "km",
        "±95% axle",
        "±95% frame",
        "perfect pass/inc/fail",
        "low: fail / pass",
        "high: fail / pass"
    );
    let or_dash = |v: Option<usize>| v.map_or("-".to_string(), |j| j.to_string());
    for r in &p.rows {
        println!(
            "{}{:>w$} {:>6.1} {:>7.1} {:>10.1}% {:>10.1}% | {:>6.0}%{:>6.0}%{:>6.0}% | {:>8.0}%{:>7.0}% | {:>8.0}%{:>7.0}%",
            lead(or_dash(r.recordings), or_dash(r.blocks)),
            r.sequences,
            r.minutes,
            r.km,
            r.half_width_pct.axle1,
            r.half_width_pct.frame1,
            100.0 * r.perfect_pass,
            100.0 * r.perfect_inconclusive,
            100.0 * r.perfect_fail,
            100.0 * r.low_fail,
            100.0 * r.low_pass,
            100.0 * r.high_fail,
            100.0 * r.high_pass,
        );
    }
}
