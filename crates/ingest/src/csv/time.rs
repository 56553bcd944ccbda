//! Time in CSV exports: timestamps as text, the sample rate from a column of times, and the
//! clock that puts every row on its sample of the grid (or says, with the line, why it cannot).
//!
//! Timestamps: `YYYY-MM-DD hh:mm:ss[.ffffff]` with `T` or a space between date and time, `/`
//! also accepted between the date's parts, seconds optional, any number of fraction digits (to
//! the ns; a decimal comma too, as ISO 8601 allows), and an optional zone (`Z`, `+02:00`,
//! `+0200`, `-05`); also the German `DD.MM.YYYY hh:mm:ss,fff` of DIAdem and Dewesoft exports.
//! A time without a zone is taken as UTC. Hand-written rather than a date crate's: the format
//! is fixed, the civil-day arithmetic is `ingest::clock`'s, and this runs once per row of a
//! file of millions of rows.

use crate::clock::days_from_civil;
use crate::grid::{MAX_GAP_S, MAX_RATE_HZ};

/// `n` ASCII digits at `b[at..]` as a number.
fn digits(b: &[u8], at: usize, n: usize) -> Option<i64> {
    let d = b.get(at..at + n)?;
    let mut v = 0i64;
    for &c in d {
        if !c.is_ascii_digit() {
            return None;
        }
        v = v * 10 + (c - b'0') as i64;
    }
    Some(v)
}

/// A timestamp cell (see the module docs) as ns since the Unix epoch; `None` when the cell is
/// not one.
pub(crate) fn parse_timestamp(cell: &[u8]) -> Option<i64> {
    let b = cell;
    // The date, year first or (German) day first.
    let (y, mo, d, mut i) = if b.get(4).is_some_and(|&c| c == b'-' || c == b'/') {
        let sep = b[4];
        if b.get(7) != Some(&sep) {
            return None;
        }
        (digits(b, 0, 4)?, digits(b, 5, 2)?, digits(b, 8, 2)?, 10)
    } else if b.get(2) == Some(&b'.') && b.get(5) == Some(&b'.') {
        (digits(b, 6, 4)?, digits(b, 3, 2)?, digits(b, 0, 2)?, 10)
    } else {
        return None;
    };
    if !(1..=12).contains(&mo) || d < 1 || d > days_in_month(y, mo) {
        return None;
    }
    if !matches!(b.get(i), Some(b'T' | b't' | b' ')) {
        return None;
    }
    i += 1;
    while b.get(i) == Some(&b' ') {
        i += 1;
    }
    let h = digits(b, i, 2)?;
    if b.get(i + 2) != Some(&b':') {
        return None;
    }
    let mi = digits(b, i + 3, 2)?;
    i += 5;
    let mut s = 0;
    let mut frac_ns = 0i64;
    if b.get(i) == Some(&b':') {
        s = digits(b, i + 1, 2)?;
        i += 3;
        if matches!(b.get(i), Some(b'.' | b',')) {
            i += 1;
            let start = i;
            let mut scale = 100_000_000i64;
            while let Some(&c) = b.get(i).filter(|c| c.is_ascii_digit()) {
                frac_ns += (c - b'0') as i64 * scale;
                scale /= 10;
                i += 1;
            }
            if i == start {
                return None;
            }
        }
    }
    // A leap second (60) is refused: Unix time has none.
    if h > 23 || mi > 59 || s > 59 {
        return None;
    }
    let offset_s = match &b[i..] {
        [] => 0,
        [b'Z' | b'z'] => 0,
        [sign @ (b'+' | b'-'), rest @ ..] => {
            let (oh, om) = match rest.len() {
                2 => (digits(rest, 0, 2)?, 0),
                4 => (digits(rest, 0, 2)?, digits(rest, 2, 2)?),
                5 if rest[2] == b':' => (digits(rest, 0, 2)?, digits(rest, 3, 2)?),
                _ => return None,
            };
            if oh > 23 || om > 59 {
                return None;
            }
            let o = oh * 3600 + om * 60;
            if *sign == b'+' { o } else { -o }
        }
        _ => return None,
    };
    let secs = days_from_civil(y, mo, d) * 86_400 + h * 3600 + mi * 60 + s - offset_s;
    secs.checked_mul(1_000_000_000)?.checked_add(frac_ns)
}

fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// Rows of times the rate is estimated from, at most.
pub(crate) const RATE_PROBE_ROWS: usize = 4096;

/// The sample rate of rows at times `ns` (ascending, in ns): the median interval of the
/// first 64, their span, snapped to a whole number of Hz when within 1e-4 of it (loggers run
/// at whole rates; times written with few decimals blur the estimate), as the grid does for
/// one-sample layouts; a rate that is not whole is refined over all of `ns`, rows placed by
/// the first estimate. Returns the rate and whether it was snapped; `None` for fewer than two
/// rows.
pub(crate) fn estimate_rate(ns: &[i64]) -> Option<(f64, bool)> {
    let first = &ns[..ns.len().min(64)];
    if first.len() < 2 {
        return None;
    }
    let mut diffs: Vec<i128> = first
        .windows(2)
        .map(|w| w[1] as i128 - w[0] as i128)
        .collect();
    diffs.sort_unstable();
    let dt_med = diffs[diffs.len() / 2] as f64;
    if dt_med <= 0.0 {
        return None;
    }
    let span = (first[first.len() - 1] as i128 - first[0] as i128) as f64;
    let k = (span / dt_med).round();
    let rate = k * 1e9 / span;
    let snapped = rate.round();
    if snapped > 0.0 && (rate - snapped).abs() <= 1e-4 * rate {
        return Some((snapped, true));
    }
    // Refine over the longer span, each row placed by the estimate so far.
    let mut rate = rate;
    let mut m = first.len();
    while m < ns.len() {
        m = (m * 8).min(ns.len());
        let span = (ns[m - 1] as i128 - ns[0] as i128) as f64;
        let k = (span * rate / 1e9).round();
        if k > 0.0 {
            rate = k * 1e9 / span;
        }
    }
    Some((rate, false))
}

/// What is wrong with a row's time, in the words of [`super::read`]'s messages: (found,
/// expected). `t` shows a time as the file has it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TimeProblem {
    Order {
        t: String,
        prev: String,
        prev_line: usize,
        equal: bool,
    },
    OffGrid {
        t: String,
        offset: f64,
        rate_hz: f64,
    },
    GapTooLong {
        t: String,
        gap_s: f64,
    },
    BadRate {
        found_hz: f64,
    },
}

impl TimeProblem {
    pub(crate) fn words(&self) -> (String, String) {
        match self {
            TimeProblem::Order {
                t,
                prev,
                prev_line,
                equal,
            } => (
                format!(
                    "{}: {t} after {prev} on line {prev_line}",
                    if *equal {
                        "duplicated time"
                    } else {
                        "time goes backwards"
                    }
                ),
                "times increasing from row to row".into(),
            ),
            TimeProblem::OffGrid { t, offset, rate_hz } => (
                format!(
                    "time {t} lies {offset:.3} samples off the {} Hz grid",
                    super::super::assemble::map::trim_rate(*rate_hz)
                ),
                "uniformly spaced times (gaps of whole samples are flagged)".into(),
            ),
            TimeProblem::GapTooLong { t, gap_s } => (
                format!("a gap of {gap_s:.3} s before time {t}"),
                format!("gaps shorter than {MAX_GAP_S:.0} s in one recording; split the file"),
            ),
            TimeProblem::BadRate { found_hz } => (
                format!("times spaced for a sample rate of {found_hz} Hz"),
                format!("a sample rate up to {MAX_RATE_HZ} Hz"),
            ),
        }
    }
}

/// Rows between two refinements of a rate that is not a whole number of Hz.
const REFINE_ROWS: i64 = 1024;

/// Puts rows on the grid `t0 + k / rate`: each row's time must lie within 0.2 samples of a
/// sample after the previous row's; whole samples skipped are a gap.
///
/// A rate that is not a whole number of Hz is only known to the precision of the first rows'
/// times (about 3e-8 for 4096 rows of 5120/3 Hz written to the microsecond), which puts rows
/// hours in off their sample; so the rate rows are placed by is refined from the span every
/// [`REFINE_ROWS`] rows, as the grid does for one-sample layouts, while the rate handed on
/// (`rate_hz`, fixed before the first block) stays the first estimate. The recording's time
/// axis is then off the file's by that estimate's error (0.1 ms an hour in that case).
#[derive(Debug, Clone)]
pub(crate) struct Clock {
    pub t0_ns: i64,
    pub rate_hz: f64,
    /// The rate rows are placed by.
    place_hz: f64,
    /// Whether `rate_hz` is exact (a whole number, or given), so never refined.
    exact: bool,
    /// The last row's sample, time and line.
    last: Option<(i64, i64, usize)>,
}

impl Clock {
    /// A clock at `rate_hz`, exact (given, or snapped to a whole number) or not (refined).
    pub(crate) fn new(t0_ns: i64, rate_hz: f64, exact: bool) -> Result<Clock, TimeProblem> {
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ) {
            return Err(TimeProblem::BadRate { found_hz: rate_hz });
        }
        Ok(Clock {
            t0_ns,
            rate_hz,
            place_hz: rate_hz,
            exact,
            last: None,
        })
    }

    /// The sample of a row at `ns` on `line`; `show` writes a time as the file has it.
    pub(crate) fn place(
        &mut self,
        ns: i64,
        line: usize,
        show: impl Fn(i64) -> String,
    ) -> Result<i64, TimeProblem> {
        if let Some((_, pns, pline)) = self.last
            && ns <= pns
        {
            return Err(TimeProblem::Order {
                t: show(ns),
                prev: show(pns),
                prev_line: pline,
                equal: ns == pns,
            });
        }
        let pos = (ns as i128 - self.t0_ns as i128) as f64 * self.place_hz / 1e9;
        let k = pos.round();
        let off = pos - k;
        let k = k as i64;
        if off.abs() > 0.2 || self.last.is_some_and(|(pk, _, _)| k <= pk) {
            return Err(TimeProblem::OffGrid {
                t: show(ns),
                offset: off,
                rate_hz: self.place_hz,
            });
        }
        if !self.exact && k > 0 && k % REFINE_ROWS == 0 && ns > self.t0_ns {
            self.place_hz = k as f64 * 1e9 / (ns as i128 - self.t0_ns as i128) as f64;
        }
        if let Some((pk, _, _)) = self.last {
            let gap_s = (k as i128 - pk as i128 - 1) as f64 / self.rate_hz;
            if gap_s > MAX_GAP_S {
                return Err(TimeProblem::GapTooLong { t: show(ns), gap_s });
            }
        }
        self.last = Some((k, ns, line));
        Ok(k)
    }

    /// The time of sample `k`, ns.
    pub(crate) fn time_of(&self, k: i64) -> i128 {
        self.t0_ns as i128 + (k as f64 * 1e9 / self.rate_hz).round() as i128
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ts(s: &str) -> Option<i64> {
        parse_timestamp(s.as_bytes())
    }

    #[test]
    fn timestamps_as_exporters_write_them() {
        let base = days_from_civil(2025, 6, 15) * 86_400 * 1_000_000_000 + 36_000_000_000_000;
        for s in [
            "2025-06-15T10:00:00",
            "2025-06-15 10:00:00",
            "2025-06-15 10:00",
            "2025/06/15 10:00:00.000",
            "2025-06-15T10:00:00Z",
            "2025-06-15T12:00:00+02:00",
            "2025-06-15T12:00:00+0200",
            "2025-06-15T05:00:00-05",
            "15.06.2025 10:00:00,000",
        ] {
            assert_eq!(ts(s), Some(base), "{s}");
        }
        assert_eq!(ts("2025-06-15 10:00:00.000488"), Some(base + 488_000));
        assert_eq!(ts("2025-06-15T10:00:00,5"), Some(base + 500_000_000));
        assert_eq!(
            ts("2025-06-15T10:00:00.123456789"),
            Some(base + 123_456_789)
        );
        assert_eq!(
            ts("2024-02-29 00:00:00"),
            Some(days_from_civil(2024, 2, 29) * 86_400_000_000_000)
        );
        for s in [
            "",
            "0.5",
            "2025-06-15",
            "2025-13-01 00:00:00",
            "2025-02-29 00:00:00",
            "2025-06-15 24:00:00",
            "2025-06-15 10:00:60",
            "2025-06-15 10:00:00.",
            "2025-06-15 10:00:00 UTC",
            "2025-06-15x10:00:00",
            "15.06.25 10:00:00",
            "2025-06-15T10:00:00+2",
            "1e5",
        ] {
            assert_eq!(ts(s), None, "{s}");
        }
    }

    #[test]
    fn timestamps_agree_with_the_report_clock() {
        use crate::clock::format_utc_ns;
        for k in 0..2000i64 {
            let ns = -2_000_000_000_000_000_000 + k * 2_345_678_901_234_567;
            let ns = ns / 1000 * 1000;
            let text = format_utc_ns(ns as i128);
            assert_eq!(ts(&text), Some(ns), "{text}");
        }
    }

    #[test]
    fn rates_from_times() {
        let at = |rate: f64, n: usize, round_ns: i64| -> Vec<i64> {
            (0..n)
                .map(|i| ((i as f64 * 1e9 / rate) / round_ns as f64).round() as i64 * round_ns)
                .collect()
        };
        assert_eq!(estimate_rate(&at(2048.0, 64, 1000)), Some((2048.0, true)));
        assert_eq!(estimate_rate(&at(100.0, 3, 1)), Some((100.0, true)));
        let (r, snapped) = estimate_rate(&at(5120.0 / 3.0, 4096, 1000)).unwrap();
        assert!(!snapped && (r - 5120.0 / 3.0).abs() < 2e-3, "{r}");
        let (r, _) = estimate_rate(&at(5120.0 / 3.0, 4096, 1)).unwrap();
        assert!((r - 5120.0 / 3.0).abs() < 1e-5, "{r}");
        assert_eq!(estimate_rate(&[5]), None);
        assert_eq!(estimate_rate(&[5, 5, 5]), None);
    }

    #[test]
    fn the_clock_names_what_is_wrong() {
        let show = |ns: i64| format!("{} s", ns as f64 / 1e9);
        let mut c = Clock::new(0, 100.0, true).unwrap();
        assert_eq!(c.place(0, 2, show), Ok(0));
        assert_eq!(c.place(10_000_000, 3, show), Ok(1));
        assert_eq!(c.place(40_000_000, 4, show), Ok(4));
        let e = c.place(30_000_000, 5, show).unwrap_err();
        assert_eq!(
            e.words().0,
            "time goes backwards: 0.03 s after 0.04 s on line 4"
        );
        let e = c.place(40_000_000, 5, show).unwrap_err();
        assert!(e.words().0.starts_with("duplicated time"), "{e:?}");
        let e = c.place(54_900_000, 5, show).unwrap_err();
        assert_eq!(
            e.words().0,
            "time 0.0549 s lies 0.490 samples off the 100 Hz grid"
        );
        let e = c.place(4_000_000_000_000, 5, show).unwrap_err();
        assert!(e.words().0.starts_with("a gap of 3999.950 s"), "{e:?}");
        assert!(Clock::new(0, 1e9, true).is_err());
        assert_eq!(c.time_of(3), 30_000_000);
    }

    #[test]
    fn a_rate_that_is_not_whole_holds_for_four_hours_of_microsecond_times() {
        let rate = 5120.0 / 3.0;
        let t = |i: i64| ((i as f64 * 1e6 / rate).round() as i64) * 1000;
        let probe: Vec<i64> = (0..RATE_PROBE_ROWS as i64).map(t).collect();
        let (est, snapped) = estimate_rate(&probe).unwrap();
        assert!(!snapped && (est - rate).abs() < 1e-6 * rate, "{est}");
        let mut c = Clock::new(0, est, snapped).unwrap();
        let show = |ns: i64| format!("{ns}");
        let n = (4.0 * 3600.0 * rate) as i64;
        for i in 0..n {
            assert_eq!(c.place(t(i), i as usize, show), Ok(i), "row {i}");
        }
        // Without the refinement the first estimate's error puts the end off its sample.
        let mut fixed = Clock::new(0, est, true).unwrap();
        let ends_off = (0..n).any(|i| fixed.place(t(i), 0, show).is_err());
        assert!(ends_off, "estimate {est} Hz, true {rate} Hz");
    }
}
