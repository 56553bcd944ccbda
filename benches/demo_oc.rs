//! Does the demo campaign's layout decide, or was its PASS the luck of its seeds? Campaigns
//! laid out like `recordings/demo` (the same schedules, track level and measurement effects,
//! read from its truth files; see `bogieval::oc::layout`) with other route seeds, judged as
//! `bogieval validate recordings/demo` judges the demo, with the model perfect (it made them).
//!
//! ```sh
//! cargo bench --bench demo_oc                        # 40 campaigns, the figures of benches/README.md
//! cargo bench --bench demo_oc -- --campaigns 20 --profiles '0-15:100>117,15-300:117|0-300:137'
//! ```
//!
//! Options: `--campaigns N` (40); `--offset S` (10000): campaign i gives each recording its
//! demo seed + S + i; `--demo DIR` (recordings/demo); `--profiles 'P1|P2|...'` replaces the
//! recordings' schedules (one per recording, the rest of the layout kept; entries beyond the
//! demo's recordings repeat its last one with seed + 1000 k), to try a layout before it is
//! written. Prints one line per campaign and the share that passes; exits 1
//! when under 95 % pass (the demo's promise), so it can be run as a check.

use bogieval::Config;
use bogieval::compare::Outcome;
use bogieval::fixture::SpeedProfile;
use bogieval::model::TrackMemo;
use bogieval::oc::layout;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let mut campaigns = 40u64;
    let mut offset = 10_000u64;
    let mut demo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("recordings/demo");
    let mut profiles: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--campaigns" => campaigns = val().parse().expect("--campaigns N"),
            "--offset" => offset = val().parse().expect("--offset S"),
            "--demo" => demo = PathBuf::from(val()),
            "--profiles" => profiles = Some(val()),
            "--bench" => {}
            other => panic!("unknown option {other}"),
        }
    }
    let mut truths: Vec<PathBuf> = std::fs::read_dir(&demo)
        .unwrap_or_else(|e| panic!("{}: {e}", demo.display()))
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.to_string_lossy().ends_with(".truth.json"))
        .collect();
    truths.sort();
    let refs: Vec<&std::path::Path> = truths.iter().map(PathBuf::as_path).collect();
    let mut lay = layout::layout_from_truths(&refs).expect("the demo's truth files");
    if let Some(p) = profiles {
        let list: Vec<&str> = p.split('|').collect();
        assert!(
            list.len() >= lay.len(),
            "one --profiles entry per recording at least"
        );
        // More entries than recordings: the last recording again, its seed + 1000 k.
        let last = lay.last().expect("a recording").clone();
        for k in lay.len()..list.len() {
            let mut r = last.clone();
            r.name = format!("extra-{k}.mcap");
            r.options.seed += 1000 * (k + 1 - lay.len()) as u64;
            lay.push(r);
        }
        for (r, text) in lay.iter_mut().zip(list) {
            r.options.profile = SpeedProfile::parse(text).expect("--profiles");
        }
    }
    for r in &lay {
        println!(
            "layout: {} seed {} profile {} ({:.0} s)",
            r.name,
            r.options.seed,
            r.options.profile,
            r.options.profile.duration_s()
        );
    }

    let cfg = Config::default();
    let memo = TrackMemo::new();
    memo.prewarm(&cfg);
    let pool = bogieval::campaign::predictive_pool(&cfg).expect("default config");
    let t0 = Instant::now();
    let (mut pass, mut fail, mut inconclusive) = (0u64, 0u64, 0u64);
    let mut margins = Vec::new();
    println!("| shift | sequences | verdict | smallest margin | tightest check |");
    println!("|---:|---:|---|---:|---|");
    // The committed demo itself (its own seeds), for comparison; not counted.
    let own = layout::run_layout(&cfg, &lay, 0, &memo, &pool).expect("the demo's own seeds");
    println!(
        "| 0 (the demo) | {} | {:?} | {:+.1} pp | {} |",
        own.sequences, own.result.outcome, own.margin_pp, own.tightest
    );
    for i in 0..campaigns {
        let shift = offset + i;
        let r = layout::run_layout(&cfg, &lay, shift, &memo, &pool)
            .unwrap_or_else(|e| panic!("shift {shift}: {e}"));
        match r.result.outcome {
            Outcome::Pass => pass += 1,
            Outcome::Fail => fail += 1,
            Outcome::Inconclusive => inconclusive += 1,
        }
        margins.push(r.margin_pp);
        println!(
            "| +{shift} | {} | {:?} | {:+.1} pp | {} |",
            r.sequences, r.result.outcome, r.margin_pp, r.tightest
        );
    }
    margins.sort_by(f64::total_cmp);
    let q = |p| bogieval::compare::interval::quantile_sorted(&margins, p);
    let share = 100.0 * pass as f64 / campaigns.max(1) as f64;
    println!(
        "{campaigns} campaigns: PASS {pass} ({share:.1} %), FAIL {fail}, INCONCLUSIVE \
         {inconclusive}; smallest margin to the rule-out limit: min {:+.1} pp, 5 % {:+.1} pp, \
         median {:+.1} pp; {:.1} s per campaign",
        q(0.0),
        q(0.05),
        q(0.5),
        t0.elapsed().as_secs_f64() / campaigns.max(1) as f64
    );
    if share < 95.0 {
        eprintln!("under 95 % of the demo-shaped campaigns pass");
        std::process::exit(1);
    }
}
