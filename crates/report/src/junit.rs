//! `junit.xml`: the verdict as JUnit XML, for CI systems.
//!
//! One test suite; one test case per group and channel, named `<group> / <channel>`
//! (`117 km/h / axle1`), class name `bogieval.<group>`. A judged check that passed is a
//! success, a failed one a failure whose message is the check's reason (with the deviation,
//! its interval and the numbers), an inconclusive one is skipped with its reason (what would
//! decide it); the channels of a group left unjudged are skipped with the reason. When no
//! group could be judged, one more test case, `campaign / judged groups`, says so: a failure
//! under the paper's rule, skipped (inconclusive) under the interval rule, so a CI run cannot
//! go green on nothing. A channel the recordings do not carry is a skipped test case of its
//! group (`117 km/h / axle2`) with the message `not recorded: ...` and the property
//! `not_recorded`. With a track geometry the deterministic comparison's suite (one case
//! per compared sequence and channel) decides, and a statistical failure is skipped as
//! context, with its reason.

use super::text::{fix, signed, trim_num, yes_no};
use super::{OutputFile, ReportError, ReportFormat, ValidationReport};
use bogieval_compare::{FailCriterion, Judgement, Outcome};
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};

/// The JUnit report, `junit.xml`.
pub struct JunitReport;

/// The JUnit XML text.
pub fn render_junit(r: &ValidationReport) -> Result<String, ReportError> {
    let v = &r.comparison.verdict;
    let mut suite = TestSuite::new(format!("bogieval validation against {}", v.against()));
    for g in &r.comparison.groups {
        for ch in &g.channels {
            let name = format!("{} / {}", g.label, ch.channel);
            let status = match &g.judgement {
                Judgement::NotJudged { reason } => {
                    let mut s = TestCaseStatus::skipped();
                    s.set_message(format!("not judged: {reason}"));
                    s
                }
                Judgement::Judged => match v.check_for(&g.label, ch.channel) {
                    Some(c) if c.outcome == Outcome::Pass => TestCaseStatus::success(),
                    Some(c) if c.outcome == Outcome::Inconclusive => {
                        let mut s = TestCaseStatus::skipped();
                        s.set_message(format!(
                            "inconclusive: {}",
                            c.reason.clone().unwrap_or_default()
                        ));
                        s
                    }
                    Some(c) => {
                        let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                        s.set_message(c.reason.clone().unwrap_or_default());
                        s.set_type(match c.failure.map(|f| f.criterion) {
                            Some(FailCriterion::IntervalBeyondThreshold) => {
                                "deviation beyond the limit"
                            }
                            Some(FailCriterion::OutsideMeasuredRange) => "outside measured range",
                            _ => "deviation",
                        });
                        s.set_description(format!(
                            "deviation {} % (95 % interval {} %, limit {} %), simulated {} {} \
                             m/s², measured mean {} m/s², range {}-{} m/s², inside: {}",
                            signed(c.deviation_pct, 2),
                            super::doc::pct_interval(c.deviation_ci95_pct),
                            trim_num(c.threshold_pct),
                            v.against(),
                            fix(c.simulated_mean_mps2, 3),
                            fix(c.measured_mean_mps2, 3),
                            fix(c.measured_min_mps2, 3),
                            fix(c.measured_max_mps2, 3),
                            yes_no(c.inside),
                        ));
                        s
                    }
                    None => {
                        let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
                        s.set_message("judged group without a check (internal inconsistency)");
                        s
                    }
                },
            };
            let status = if r.deterministic.is_some() {
                context_only(status)
            } else {
                status
            };
            let mut tc = TestCase::new(name, status);
            tc.set_classname(format!("bogieval.{}", g.label));
            suite.add_test_case(tc);
        }
        for c in &g.not_recorded {
            let mut tc = TestCase::new(format!("{} / {c}", g.label), not_recorded_status(*c));
            tc.set_classname(format!("bogieval.{}", g.label));
            tc.add_property(quick_junit::Property::new("not_recorded", c.name()));
            suite.add_test_case(tc);
        }
    }
    if r.comparison.groups.is_empty() {
        for c in &r.not_recorded {
            let mut tc = TestCase::new(format!("campaign / {c}"), not_recorded_status(*c));
            tc.set_classname("bogieval.campaign");
            tc.add_property(quick_junit::Property::new("not_recorded", c.name()));
            suite.add_test_case(tc);
        }
    }
    if v.checks.is_empty() {
        let s = if v.outcome == Outcome::Fail {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_message(v.failed_reasons.join("; "));
            s
        } else {
            let mut s = TestCaseStatus::skipped();
            s.set_message(format!(
                "inconclusive: {}",
                v.inconclusive_reasons.join("; ")
            ));
            s
        };
        let s = if r.deterministic.is_some() {
            context_only(s)
        } else {
            s
        };
        let mut tc = TestCase::new("campaign / judged groups", s);
        tc.set_classname("bogieval.campaign");
        suite.add_test_case(tc);
    }
    let mut report = Report::new("bogieval");
    report.add_test_suite(suite);
    if let Some(d) = &r.deterministic {
        report.add_test_suite(super::deterministic::junit_suite(d));
    }
    report
        .to_string()
        .map_err(|e| ReportError::render("JUnit report", e))
}

/// A channel no recording carries: skipped, with the reason.
fn not_recorded_status(c: bogieval_core::Channel) -> TestCaseStatus {
    let mut s = TestCaseStatus::skipped();
    s.set_message(format!(
        "not recorded: no recording carries {c} (its channel map leaves it out); not judged"
    ));
    s
}

/// With a track geometry the deterministic suite decides and the statistical checks are
/// context: a statistical failure is skipped with its reason, so a CI reading the JUnit file
/// agrees with the exit code.
fn context_only(status: TestCaseStatus) -> TestCaseStatus {
    match status {
        TestCaseStatus::NonSuccess {
            message,
            description,
            ..
        } => {
            let mut s = TestCaseStatus::skipped();
            s.set_message(format!(
                "context only (the comparison on the track geometry sets the result): \
                 statistical check failed: {}",
                message.as_deref().unwrap_or_default()
            ));
            if let Some(d) = description {
                s.set_description(d);
            }
            s
        }
        other => other,
    }
}

impl ReportFormat for JunitReport {
    fn name(&self) -> &str {
        "JUnit report"
    }

    fn render(&self, r: &ValidationReport) -> Result<Vec<OutputFile>, ReportError> {
        Ok(vec![OutputFile {
            path: "junit.xml".into(),
            bytes: render_junit(r)?.into_bytes(),
        }])
    }
}
