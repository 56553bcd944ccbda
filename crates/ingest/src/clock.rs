//! Civil (UTC) dates and times for the clocks files carry: days since the Unix epoch and back,
//! and ISO 8601 text for reports. Proleptic Gregorian calendar, no leap seconds (as Unix time).

/// Days from 1970-01-01 to a civil date (`m` 1-12, `d` 1-31).
pub(crate) fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// The civil date `(year, month 1-12, day 1-31)` of a day number since 1970-01-01 (the inverse
/// of [`days_from_civil`]).
pub(crate) fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// `ns` since the Unix epoch as ISO 8601 UTC with microseconds: `2025-06-15T10:00:00.000000Z`.
pub fn format_utc_ns(ns: i128) -> String {
    const DAY_NS: i128 = 86_400_000_000_000;
    let days = ns.div_euclid(DAY_NS);
    let rem = ns.rem_euclid(DAY_NS);
    let (y, m, d) = civil_from_days(days as i64);
    let s = rem / 1_000_000_000;
    let us = rem % 1_000_000_000 / 1000;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{us:06}Z",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// Seconds since 1970 as `YYYY-MM-DDThh:mm:ssZ` (RFC 3339, proleptic Gregorian calendar): TDMS
/// time stamps and the reports' run time.
pub fn rfc3339(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let tod = secs.rem_euclid(86_400);
    let (year, month, day) = civil_from_days(days);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        tod / 3600,
        tod % 3600 / 60,
        tod % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_known_dates() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339(1_797_163_199), "2026-12-13T11:59:59Z");
        assert_eq!(rfc3339(-1), "1969-12-31T23:59:59Z");
    }

    #[test]
    fn civil_days() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11017);
        assert_eq!(
            days_from_civil(2024, 2, 29) + 1,
            days_from_civil(2024, 3, 1)
        );
    }

    #[test]
    fn days_round_trip() {
        for z in (-800_000..800_000).step_by(997) {
            let (y, m, d) = civil_from_days(z);
            assert!((1..=12).contains(&m) && (1..=31).contains(&d), "{z}");
            assert_eq!(days_from_civil(y, m, d), z);
        }
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_783), (2024, 3, 1));
    }

    #[test]
    fn iso_text() {
        assert_eq!(format_utc_ns(0), "1970-01-01T00:00:00.000000Z");
        let t = (days_from_civil(2025, 6, 15) * 86_400 + 36_000) as i128 * 1_000_000_000 + 1_500;
        assert_eq!(format_utc_ns(t), "2025-06-15T10:00:00.000001Z");
        assert_eq!(format_utc_ns(-1_000_000_000), "1969-12-31T23:59:59.000000Z");
    }
}
