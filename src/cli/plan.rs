//! `bogieval plan`: how many sequences a campaign needs at one speed.

use super::simulate::Format;
use bogieval::PerChannel;
use bogieval::compare::rule::running_time;
use bogieval::model::TrackMemo;
use bogieval::plan::{self, PlanRequest};
use std::path::Path;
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
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let cfg = super::load_config(config)?;
    let mut req = PlanRequest::from_config(&cfg, args.speed);
    if let Some(t) = args.tolerance {
        req.tolerance_pct = PerChannel::from_array([t; 4]);
        req.tolerance_key = Some("--tolerance");
    }
    let pool = bogieval::campaign::predictive_pool(&cfg)?;
    let p = plan::plan(&cfg, &req, &pool, &TrackMemo::new())?;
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
    println!(
        "Plan at {} km/h, tolerance {tol_words}; sequences of {} s end to end on track like the \
         model's.",
        p.speed_kmh, p.sequence_s
    );
    let say = |what: &str, n: Option<usize>| match n {
        Some(n) => println!(
            "  {what}: {n} sequence{} ({}, {:.1} km)",
            if n == 1 { "" } else { "s" },
            running_time(n as f64 * p.sequence_s / 60.0),
            n as f64 * p.speed_kmh / 3.6 * p.sequence_s / 1000.0
        ),
        None => println!(
            "  {what}: more than {} sequences",
            plan::COUNTS[plan::COUNTS.len() - 1]
        ),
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
    println!();
    println!(
        "{:>5} {:>6} {:>7} {:>11} {:>11} | {:>20} | {:>17} | {:>17}",
        "seqs",
        "min",
        "km",
        "±95% axle",
        "±95% frame",
        "perfect pass/inc/fail",
        "low: fail / pass",
        "high: fail / pass"
    );
    for r in &p.rows {
        println!(
            "{:>5} {:>6.1} {:>7.1} {:>10.1}% {:>10.1}% | {:>6.0}%{:>6.0}%{:>6.0}% | {:>8.0}%{:>7.0}% | {:>8.0}%{:>7.0}%",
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
    println!();
    println!("How: {}.", p.method);
    Ok(ExitCode::SUCCESS)
}
