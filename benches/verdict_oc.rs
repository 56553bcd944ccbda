//! Operating characteristics of the verdict: Monte Carlo over campaigns the model makes
//! itself (see `bogieval::oc`), the table of the README's "How often the verdict is right".
//!
//! ```sh
//! cargo bench --bench verdict_oc                      # the README's table: 100 campaigns a row
//! cargo bench --bench verdict_oc -- --campaigns 20 --minutes 3,20 --scales 1,1.35
//! cargo bench --bench verdict_oc -- --minutes 20 --recordings 6 --between 0.2   # heterogeneous
//! cargo bench --bench verdict_oc -- --minutes 20 --within 0.3 --no-header
//! ```
//!
//! Options: `--campaigns N` per row (100), `--minutes LIST` (3,7,20,60), `--scales LIST` of
//! track amplitude factors (1,1.35,0.75), `--seed S`: campaign i of every row uses fixture
//! seed S + i (10000); the rows of one length share their tracks, scaled (see
//! `oc::run_campaigns`). The config is the default one. Each campaign is made in memory (no
//! file), so the figures are those of `bogieval fixture` + `bogieval validate` without the
//! MCAP round trip (which the fixture tests show to be lossless to 1e-5). A 60 min campaign
//! holds about 1.2 GB while it is made, so campaigns run one after another (each uses every
//! core). The last column is the wall time per recording (all its scales judged).
//!
//! Track that varies more than the model's (`oc::Heterogeneity`): `--recordings N` splits
//! each campaign into N recordings of the two-speed schedule, `--between S` multiplies
//! recording i's track amplitude by exp(S z_i - S^2/2), `--within S` is the fixture's
//! `--quality-spread S` (each 2000 m section its own such factor). `--track-spread model`
//! judges with the model-only intervals; `--no-header` leaves the table head out (to append
//! rows).

use bogieval::Config;
use bogieval::model::TrackMemo;
use bogieval::oc::{self, RowSummary};
use std::time::Instant;

fn list(s: &str) -> Vec<f64> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse()
                .unwrap_or_else(|_| panic!("not a number: {v}"))
        })
        .collect()
}

fn main() {
    let mut campaigns = 100usize;
    let mut minutes = vec![3.0, 7.0, 20.0, 60.0];
    let mut scales = vec![1.0, 1.35, 0.75];
    let mut seed = 10_000u64;
    let mut het = oc::Heterogeneity::default();
    let mut header = true;
    let mut cfg = Config::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--campaigns" => campaigns = val().parse().expect("--campaigns N"),
            "--minutes" => minutes = list(&val()),
            "--scales" => scales = list(&val()),
            "--seed" => seed = val().parse().expect("--seed S"),
            "--recordings" => het.recordings = val().parse().expect("--recordings N"),
            "--between" => het.between_recordings = val().parse().expect("--between S"),
            "--within" => het.within_recordings = val().parse().expect("--within S"),
            "--track-spread" => {
                cfg.comparison.track_spread = match val().as_str() {
                    "model" => bogieval::config::TrackSpread::Model,
                    "campaign" => bogieval::config::TrackSpread::Campaign,
                    v => panic!("--track-spread campaign|model, not {v}"),
                }
            }
            "--no-header" => header = false,
            "--bench" => {}
            other => panic!("unknown option {other}"),
        }
    }
    let memo = TrackMemo::new();
    memo.prewarm(&cfg);
    let pool = bogieval::campaign::predictive_pool(&cfg).expect("default config");
    let t_all = Instant::now();
    if header {
        println!(
            "| campaign | track | truth (track amplitude) | true deviation | campaigns | PASS | \
             FAIL | INCONCLUSIVE | checks covering the truth | median 95 % half-width | paper \
             rule FAIL | s per campaign |"
        );
        println!("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    }
    let track = match cfg.comparison.track_spread {
        bogieval::config::TrackSpread::Model => {
            format!("{} (model-only intervals)", het.describe())
        }
        _ => het.describe(),
    };
    for &m in &minutes {
        let t0 = Instant::now();
        // results[k][i]: scale k, campaign i.
        let mut results: Vec<Vec<oc::CampaignResult>> = vec![Vec::new(); scales.len()];
        for i in 0..campaigns as u64 {
            let r = oc::run_heterogeneous(&cfg, m, &het, &scales, seed + i, &memo, &pool)
                .unwrap_or_else(|e| panic!("{m} min seed {}: {e}", seed + i));
            for (k, c) in r.into_iter().enumerate() {
                results[k].push(c);
            }
        }
        let per = t0.elapsed().as_secs_f64() / campaigns.max(1) as f64;
        for (k, &s) in scales.iter().enumerate() {
            let r = RowSummary::of(&results[k]);
            let pct = |n| RowSummary::pct(n, r.campaigns);
            println!(
                "| {m} min | {track} | x{s} | {:+.1} % | {} | {:.0} % | {:.0} % | {:.0} % | {:.1} % ({} of {}) | {:.1} pp | {:.0} % | {:.2} |",
                100.0 * (1.0 / s - 1.0),
                r.campaigns,
                pct(r.pass),
                pct(r.fail),
                pct(r.inconclusive),
                RowSummary::pct(r.covered, r.checks),
                r.covered,
                r.checks,
                r.median_half_width_pct,
                pct(r.paper_fail),
                per,
            );
        }
    }
    eprintln!("total {:.0} s", t_all.elapsed().as_secs_f64());
}
