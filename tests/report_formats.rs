//! The report formats: Markdown and JSON snapshots, JSON round trip and unit convention, CSV,
//! JUnit.

mod report_common;

use bogieval::report::json::{UNIT_SUFFIXES, render_json};
use bogieval::report::{JunitReport, MarkdownReport, ReportFormat, SequencesCsv};
use report_common::{NASTY_FILE, build_report, check_snapshot};

fn render_one(f: &dyn ReportFormat, r: &bogieval::report::ValidationReport) -> String {
    let out = f.render(r).unwrap();
    assert_eq!(out.len(), 1);
    String::from_utf8(out.into_iter().next().unwrap().bytes).unwrap()
}

#[test]
fn markdown_snapshot() {
    let r = build_report(4, 3, 4);
    let md = render_one(&MarkdownReport, &r);
    check_snapshot("report.md", &md);
}

#[test]
fn json_snapshot() {
    let r = build_report(4, 3, 4);
    check_snapshot("report.json", &render_json(&r).unwrap());
}

#[test]
fn markdown_states_the_verdict_reasons_and_escapes_file_names() {
    let r = build_report(25, 20, 10);
    let md = render_one(&MarkdownReport, &r);
    assert!(
        md.contains(
            "**Verdict: FAIL**: 1 of 8 checks against QN2 failed, 2 inconclusive; 2 groups \
             judged, 1 not judged."
        ),
        "{md}"
    );
    // The failed check's reason, with its numbers and interval.
    assert!(md.contains(
        "- frame1 at 137 km/h: simulated QN2 2.20 m/s² is 35.0 % above the measured mean 1.63 \
         m/s² (95 % interval of the deviation +23.8 to +46.6 %); with campaign-wide 95 % \
         confidence it is at least 22.5 % above, beyond the 20 % limit"
    ));
    // An inconclusive check says what would decide it.
    assert!(md.contains(
        "- axle1 at 137 km/h: simulated QN2 1.60 m/s² is 8.1 % above the measured mean 1.48 \
         m/s² (95 % interval of the deviation -0.2 to +16.8 %) cannot decide against the 10 % \
         limit (a pass must rule out 15 %); about 19 more sequences at 137 km/h"
    ));
    // The rule, in words.
    assert!(md.contains("Rule: interval rule, against QN2"));
    // The unjudged group and why.
    assert!(md.contains("- 98 km/h (98.0 km/h): 2 sequences, fewer than the 3 needed"));
    // The nasty file name never appears raw (it would break the tables).
    assert!(!md.contains(NASTY_FILE));
    assert!(md.contains(r#"run\_2 \<b\>&"x"\|\*'.csv"#));
    // Units in the group table headers.
    assert!(md.contains("| measured mean (m/s²) |") && md.contains("QN2 deviation (%)"));
    // 25 + 20 + 2 sequence rows in the listing.
    let rows = md
        .split("## Sequences")
        .nth(1)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| #"))
        .count();
    assert_eq!(rows, 47);
}

#[test]
fn json_carries_schema_units_and_round_trips_numbers() {
    let r = build_report(25, 20, 10);
    let text = render_json(&r).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["schema_version"], 3);
    assert_eq!(v["generator"], "bogieval");
    // Without a track geometry the statistical verdict decides, and the top repeats it.
    assert_eq!(v["decided_by"], "statistical");
    assert_eq!(v["outcome"], v["comparison"]["verdict"]["outcome"]);
    assert_eq!(v["units"]["suffixes"]["_mps2"], "m/s^2");
    // The effective config as an object, and the seeds.
    assert_eq!(v["run"]["config"]["simulation"]["realizations"], 5);
    assert_eq!(v["run"]["seed"], 0);
    assert_eq!(v["comparison"]["groups"][0]["simulations"][1]["seed"], 0);
    // Numbers read back bit for bit. (serde_json's default float parser is only nearly exact,
    // so the number tokens of the text are parsed with the standard library's exact parser.)
    let exact = number_tokens(&text);
    let has = |x: f64| exact.contains(&x.to_bits());
    let g = &r.comparison.groups[1];
    let jg = &v["comparison"]["groups"][1];
    for (i, ch) in g.channels.iter().enumerate() {
        let jm = &jg["channels"][i]["measured"];
        assert!((jm["mean_mps2"].as_f64().unwrap() - ch.measured.mean_mps2).abs() < 1e-12);
        assert!(has(ch.measured.mean_mps2) && has(ch.measured.sd_mps2.unwrap()));
        assert!(has(ch.levels[1].deviation_pct) && has(ch.levels[1].simulated.mean_mps2));
        let jl = &jg["channels"][i]["levels"][1];
        assert!((jl["deviation_pct"].as_f64().unwrap() - ch.levels[1].deviation_pct).abs() < 1e-9);
    }
    assert!(has(g.equivalent.eta_eq_mean_mm));
    for (i, s) in r.sequences.iter().enumerate() {
        let js = &v["sequences"][i];
        assert!((js["rms_mps2"]["frame2"].as_f64().unwrap() - s.rms_mps2.frame2).abs() < 1e-12);
        assert!(has(s.rms_mps2.frame2) && has(s.band_lo_hz) && has(s.speed_kmh));
        assert_eq!(js["file"].as_str().unwrap(), s.file);
    }
    assert_eq!(v["comparison"]["verdict"]["passed"], false);
    assert_eq!(v["comparison"]["verdict"]["outcome"], "fail");
    assert_eq!(v["outcome"], "fail");
    assert_eq!(
        v["comparison"]["verdict"]["failed_reasons"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    // Every check has its outcome and interval; the failed one its failure as data, the
    // inconclusive ones what would decide.
    let checks = v["comparison"]["verdict"]["checks"].as_array().unwrap();
    for (c, jc) in r.comparison.verdict.checks.iter().zip(checks) {
        assert_eq!(jc["outcome"], c.outcome.name());
        let [lo, hi] = c.deviation_ci95_pct.unwrap();
        assert!(has(lo) && has(hi));
        assert!((jc["deviation_ci95_pct"][0].as_f64().unwrap() - lo).abs() < 1e-12);
        assert_eq!(
            jc["failure"].is_null(),
            c.outcome != bogieval::compare::Outcome::Fail
        );
        assert_eq!(
            jc["more_data"].is_null(),
            c.outcome != bogieval::compare::Outcome::Inconclusive
        );
    }
    let failed = checks.iter().find(|c| c["outcome"] == "fail").unwrap();
    assert_eq!(failed["failure"]["criterion"], "interval_beyond_threshold");
    assert_eq!(failed["failure"]["direction"], "simulation_high");
    let e = &v["comparison"]["groups"][0]["equivalent"];
    assert!(e["eta_eq_mean_ci95_mm"][0].as_f64().unwrap() < e["eta_eq_mean_mm"].as_f64().unwrap());

    // Every number outside the config copy sits under a key with a unit suffix, or under one
    // of the unitless keys (counts, indices, seeds).
    let unitless = [
        "schema_version",
        "n",
        "n_sequences",
        "index",
        "seed",
        "realizations",
        "filter_order",
        "byte_offset",
        "min_sequences",
        "sections",
        "replicates",
        "pool_tracks",
        "extra_sequences",
        "campaign_tail",
        "rule_out_factor",
        // comparison.groups[].heterogeneity: block counts, ratios of spreads, p-values and
        // the excess sd of a log, all dimensionless.
        "blocks",
        "ratio",
        "ratio_ci95",
        "ratio_per_channel",
        "p_value",
        "tau",
        "width_factor",
        // [comparison.deterministic]: a correlation coefficient, dimensionless.
        "min_correlation",
    ];
    let mut bad = Vec::new();
    walk(&v, "", &mut |key, path| {
        if path.starts_with("/run/config/") {
            return;
        }
        let ok = UNIT_SUFFIXES.iter().any(|(s, _)| key.ends_with(s)) || unitless.contains(&key);
        if !ok {
            bad.push(path.to_string());
        }
    });
    bad.dedup();
    assert!(
        bad.is_empty(),
        "numbers without a unit suffix: {:?}",
        &bad[..bad.len().min(10)]
    );
}

/// The bit patterns of every number token in a JSON text, parsed exactly.
fn number_tokens(text: &str) -> std::collections::HashSet<u64> {
    let mut out = std::collections::HashSet::new();
    let b = text.as_bytes();
    let (mut i, mut in_str) = (0, false);
    while i < b.len() {
        let c = b[i];
        if in_str {
            if c == b'\\' {
                i += 1;
            } else if c == b'"' {
                in_str = false;
            }
            i += 1;
        } else if c == b'"' {
            in_str = true;
            i += 1;
        } else if c == b'-' || c.is_ascii_digit() {
            let start = i;
            while i < b.len() && matches!(b[i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9') {
                i += 1;
            }
            out.insert(text[start..i].parse::<f64>().unwrap().to_bits());
        } else {
            i += 1;
        }
    }
    out
}

/// Call `f(unit key, path)` for every number; the unit key is the nearest enclosing object key
/// that is not a channel name or an array index.
fn walk(v: &serde_json::Value, path: &str, f: &mut dyn FnMut(&str, &str)) {
    fn inner(v: &serde_json::Value, path: &str, unit_key: &str, f: &mut dyn FnMut(&str, &str)) {
        match v {
            serde_json::Value::Number(_) => f(unit_key, path),
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    inner(x, &format!("{path}/{i}"), unit_key, f);
                }
            }
            serde_json::Value::Object(o) => {
                for (k, x) in o {
                    let channel = ["axle1", "axle2", "frame1", "frame2"].contains(&k.as_str());
                    let uk = if channel { unit_key } else { k.as_str() };
                    inner(x, &format!("{path}/{k}"), uk, f);
                }
            }
            _ => {}
        }
    }
    inner(v, path, "", f);
}

#[test]
fn csv_has_the_listing_columns_and_round_trips() {
    let r = build_report(25, 20, 10);
    let bytes = SequencesCsv.render(&r).unwrap().remove(0).bytes;
    let mut rd = csv::Reader::from_reader(bytes.as_slice());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "index",
            "file",
            "t_start_s",
            "t_end_s",
            "speed_kmh",
            "speed_spread_kmh",
            "band_lo_hz",
            "band_hi_hz",
            "axle1_rms_mps2",
            "axle2_rms_mps2",
            "frame1_rms_mps2",
            "frame2_rms_mps2",
            "group"
        ]
    );
    let rows: Vec<csv::StringRecord> = rd.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), r.sequences.len());
    for (row, s) in rows.iter().zip(&r.sequences) {
        assert_eq!(&row[1], s.file.as_str());
        assert_eq!(row[2].parse::<f64>().unwrap(), s.t_start_s);
        assert_eq!(row[8].parse::<f64>().unwrap(), s.rms_mps2.axle1);
        assert_eq!(row[11].parse::<f64>().unwrap(), s.rms_mps2.frame2);
        assert_eq!(&row[12], s.group.as_deref().unwrap());
    }
    assert!(rows.iter().any(|row| &row[1] == NASTY_FILE));
}

#[test]
fn junit_has_one_case_per_group_and_channel() {
    let r = build_report(25, 20, 10);
    let xml = String::from_utf8(JunitReport.render(&r).unwrap().remove(0).bytes).unwrap();
    let rep = quick_junit::Report::deserialize_from_str(&xml).unwrap();
    assert_eq!(rep.test_suites.len(), 1);
    let cases = &rep.test_suites[0].test_cases;
    assert_eq!(cases.len(), 12);
    let failures: Vec<_> = cases
        .iter()
        .filter(|c| matches!(c.status, quick_junit::TestCaseStatus::NonSuccess { .. }))
        .collect();
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0].name.as_str(), "137 km/h / frame1");
    match &failures[0].status {
        quick_junit::TestCaseStatus::NonSuccess { message, .. } => {
            let m = message.as_ref().unwrap().as_str();
            assert!(
                m.contains("35.0 % above the measured mean 1.63 m/s²"),
                "{m}"
            );
        }
        _ => unreachable!(),
    }
    // The unjudged group's four channels and the two inconclusive checks are skipped, each
    // with its reason.
    let skipped: Vec<_> = cases
        .iter()
        .filter_map(|c| match &c.status {
            quick_junit::TestCaseStatus::Skipped { message, .. } => {
                Some((c.name.as_str(), message.as_ref().unwrap().as_str()))
            }
            _ => None,
        })
        .collect();
    assert_eq!(skipped.len(), 6);
    let open: Vec<_> = skipped
        .iter()
        .filter(|(_, m)| m.starts_with("inconclusive: "))
        .collect();
    assert_eq!(open.len(), 2);
    assert!(
        open.iter()
            .any(|(n, m)| *n == "137 km/h / axle1" && m.contains("more sequences"))
    );
    assert!(cases.iter().any(|c| c.name.as_str() == "117 km/h / axle1"));
    assert_eq!(rep.tests, 12);
    assert_eq!(rep.failures, 1);
}

/// The report with only its unjudged 98 km/h group left, as a verdict of `outcome` says.
fn nothing_judged(outcome: bogieval::compare::Outcome) -> bogieval::report::ValidationReport {
    let mut r = build_report(25, 20, 4);
    let cases: Vec<_> = r
        .comparison
        .groups
        .iter()
        .filter(|g| !g.is_judged())
        .cloned()
        .collect();
    r.comparison.groups = cases;
    let v = &mut r.comparison.verdict;
    v.checks.clear();
    v.outcome = outcome;
    v.passed = false;
    let why = "no group could be judged: every group has fewer than 3 sequences".to_string();
    v.failed_reasons.clear();
    v.inconclusive_reasons.clear();
    if outcome == bogieval::compare::Outcome::Fail {
        v.rule = bogieval::config::VerdictRule::Paper;
        v.failed_reasons.push(why);
    } else {
        v.inconclusive_reasons.push(why);
    }
    r
}

#[test]
fn junit_fails_when_no_group_is_judged_under_the_paper_rule() {
    let r = nothing_judged(bogieval::compare::Outcome::Fail);
    let xml = String::from_utf8(JunitReport.render(&r).unwrap().remove(0).bytes).unwrap();
    let rep = quick_junit::Report::deserialize_from_str(&xml).unwrap();
    assert_eq!(rep.tests, 5);
    assert_eq!(rep.failures, 1);
    assert!(xml.contains("campaign / judged groups"));
}

#[test]
fn junit_skips_the_campaign_case_when_no_group_is_judged_under_the_interval_rule() {
    let r = nothing_judged(bogieval::compare::Outcome::Inconclusive);
    let xml = String::from_utf8(JunitReport.render(&r).unwrap().remove(0).bytes).unwrap();
    let rep = quick_junit::Report::deserialize_from_str(&xml).unwrap();
    assert_eq!(rep.tests, 5);
    assert_eq!(rep.failures, 0);
    let campaign = rep.test_suites[0]
        .test_cases
        .iter()
        .find(|c| c.name.as_str() == "campaign / judged groups")
        .unwrap();
    match &campaign.status {
        quick_junit::TestCaseStatus::Skipped { message, .. } => {
            assert!(
                message
                    .as_ref()
                    .unwrap()
                    .contains("inconclusive: no group could be judged")
            )
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn run_info_from_the_effective_config() {
    let cfg = bogieval::Config::default();
    let run = bogieval::report::RunInfo::from_config(
        &cfg,
        vec!["bogieval".into(), "validate".into()],
        "2026-12-13T10:00:00Z".into(),
    );
    assert_eq!(run.tool_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(run.config_digest, cfg.digest());
    assert_eq!(run.realizations, cfg.simulation.realizations);
    assert_eq!(run.band_rule, "[V / 120 m, V / 3 m]");
    // The full effective config goes into the JSON as an object.
    let mut r = build_report(4, 3, 4);
    r.run = run;
    let v: serde_json::Value = serde_json::from_str(&render_json(&r).unwrap()).unwrap();
    assert_eq!(v["run"]["config"]["vehicle"]["bogie_mass_kg"], 2700.0);
    assert_eq!(v["passed"], false);
}
