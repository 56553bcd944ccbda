//! Units of the quantities a recording carries, as files and channel maps spell them.
//!
//! Accelerations are converted to m/s^2 and speeds to km/h (the units of every
//! [`crate::Recording`]); a unit is a factor: value in the unit x factor = value in m/s^2 (or
//! km/h). Spellings are matched case-sensitively where case carries meaning (`g` the gravity
//! unit, `G` accepted for it as DAQ software writes it; `mg` milli-g, never "mega-g"), with the
//! spaces, `^`, brackets and Unicode superscripts that DAQ exports put in them ignored (`[g]`,
//! `(m/s²)`, `m/s**2`, `m/s/s`). Time units (`s`, `ms`, `us`/`µs`, `min`, `h`) are for the
//! relative time columns of CSV exports.

/// Standard gravity, m/s^2 (the conventional value, CGPM 1901).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// An acceleration unit and its factor to m/s^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelUnit {
    /// The canonical spelling (`m/s^2`, `g`, `mg`, `mm/s^2`).
    pub name: &'static str,
    /// Value in this unit x `to_mps2` = value in m/s^2.
    pub to_mps2: f64,
}

/// A speed unit and its factor to km/h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedUnit {
    /// The canonical spelling (`km/h`, `m/s`, `knots`).
    pub name: &'static str,
    /// Value in this unit x `to_kmh` = value in km/h.
    pub to_kmh: f64,
}

/// The acceleration units bogieval knows, canonical spelling first.
pub const ACCEL_UNITS: [AccelUnit; 4] = [
    AccelUnit {
        name: "m/s^2",
        to_mps2: 1.0,
    },
    AccelUnit {
        name: "g",
        to_mps2: STANDARD_GRAVITY_MPS2,
    },
    AccelUnit {
        name: "mg",
        to_mps2: STANDARD_GRAVITY_MPS2 * 1e-3,
    },
    AccelUnit {
        name: "mm/s^2",
        to_mps2: 1e-3,
    },
];

/// The speed units bogieval knows, canonical spelling first.
pub const SPEED_UNITS: [SpeedUnit; 4] = [
    SpeedUnit {
        name: "km/h",
        to_kmh: 1.0,
    },
    SpeedUnit {
        name: "m/s",
        to_kmh: 3.6,
    },
    SpeedUnit {
        name: "knots",
        to_kmh: 1.852,
    },
    SpeedUnit {
        name: "mph",
        to_kmh: 1.609344,
    },
];

/// A time unit and its factor to s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeUnit {
    /// The canonical spelling (`s`, `ms`, `us`, `min`, `h`).
    pub name: &'static str,
    /// Value in this unit x `to_s` = value in s.
    pub to_s: f64,
}

/// The time units bogieval knows, canonical spelling first.
pub const TIME_UNITS: [TimeUnit; 6] = [
    TimeUnit {
        name: "s",
        to_s: 1.0,
    },
    TimeUnit {
        name: "ms",
        to_s: 1e-3,
    },
    TimeUnit {
        name: "us",
        to_s: 1e-6,
    },
    TimeUnit {
        name: "ns",
        to_s: 1e-9,
    },
    TimeUnit {
        name: "min",
        to_s: 60.0,
    },
    TimeUnit {
        name: "h",
        to_s: 3600.0,
    },
];

/// The spelling with spaces, `^`, `*`, brackets and superscript digits folded: `m/s²`,
/// `m/s^2`, `m s^-2`, `[m/s2]` and `m/(s^2)` all become `m/s2`; `m/s/s` too.
fn fold(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.trim().chars() {
        match ch {
            ' ' | '^' | '*' | '\u{b7}' | '[' | ']' | '(' | ')' | '{' | '}' | '"' | '\'' => {}
            '\u{b2}' => out.push('2'),
            '\u{207b}' => out.push('-'),
            _ => out.push(ch),
        }
    }
    // "m s-2" and "ms-2" (SI exponent form) are m/s^2; so is "mm s-2".
    if let Some(base) = out.strip_suffix("s-2") {
        return format!("{base}/s2");
    }
    if let Some(base) = out.strip_suffix("/s/s") {
        return format!("{base}/s2");
    }
    out
}

/// The acceleration unit a spelling names, or `None` when it names none.
pub fn parse_accel_unit(s: &str) -> Option<AccelUnit> {
    let f = fold(s);
    let canonical = match f.as_str() {
        "m/s2" | "m/sec2" | "M/S2" | "mps2" | "ms2" => "m/s^2",
        "g" | "G" | "gn" | "g0" | "g_n" => "g",
        "mg" | "mG" => "mg",
        "mm/s2" | "mm/sec2" => "mm/s^2",
        _ => return None,
    };
    ACCEL_UNITS.iter().copied().find(|u| u.name == canonical)
}

/// The speed unit a spelling names, or `None` when it names none.
pub fn parse_speed_unit(s: &str) -> Option<SpeedUnit> {
    let f = fold(s).to_ascii_lowercase();
    let canonical = match f.as_str() {
        "km/h" | "kmh" | "kph" | "km/hr" | "kmph" | "kmh-1" | "km/std" => "km/h",
        "m/s" | "mps" | "m/sec" | "ms-1" => "m/s",
        "kn" | "kt" | "kts" | "knot" | "knots" => "knots",
        "mph" | "mi/h" => "mph",
        _ => return None,
    };
    SPEED_UNITS.iter().copied().find(|u| u.name == canonical)
}

/// The time unit a spelling names (a CSV time column's unit), or `None` when it names none.
/// Case matters where it carries meaning (`ms` milliseconds, never "Ms"); `µs` and `μs` (micro
/// sign and Greek mu) are `us`.
pub fn parse_time_unit(s: &str) -> Option<TimeUnit> {
    let f = fold(s);
    let canonical = match f.as_str() {
        "s" | "S" | "sec" | "secs" | "second" | "seconds" | "Sec" | "Sekunden" => "s",
        "ms" | "msec" | "millisecond" | "milliseconds" => "ms",
        "us" | "\u{b5}s" | "\u{3bc}s" | "usec" | "microsecond" | "microseconds" => "us",
        "ns" | "nsec" | "nanosecond" | "nanoseconds" => "ns",
        "min" | "mins" | "minute" | "minutes" => "min",
        "h" | "hr" | "hour" | "hours" => "h",
        _ => return None,
    };
    TIME_UNITS.iter().copied().find(|u| u.name == canonical)
}

/// Whether a spelling names any unit bogieval knows (acceleration, speed or time): how a CSV
/// reader tells a units row from a row of names.
pub fn is_known_unit(s: &str) -> bool {
    parse_accel_unit(s).is_some() || parse_speed_unit(s).is_some() || parse_time_unit(s).is_some()
}

/// The accepted time spellings, for error messages.
pub const TIME_SPELLINGS: &str = "s (sec), ms, us (\u{b5}s), ns, min, h";

/// The accepted acceleration spellings, for error messages.
pub const ACCEL_SPELLINGS: &str = "m/s^2 (m/s2, m/s\u{b2}, m s-2), g, mg, mm/s^2";

/// The accepted speed spellings, for error messages.
pub const SPEED_SPELLINGS: &str = "km/h (kmh, kph), m/s, knots (kn, kt), mph";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accel_spellings_fold_to_one_unit() {
        for s in [
            "m/s^2",
            "m/s2",
            "m/s\u{b2}",
            "m s^-2",
            "m s-2",
            " m/s^2 ",
            "m\u{b7}s\u{207b}\u{b2}",
        ] {
            assert_eq!(parse_accel_unit(s).map(|u| u.name), Some("m/s^2"), "{s}");
        }
        assert_eq!(parse_accel_unit("g").unwrap().to_mps2, 9.80665);
        assert_eq!(parse_accel_unit("G").unwrap().name, "g");
        assert!((parse_accel_unit("mg").unwrap().to_mps2 - 9.80665e-3).abs() < 1e-15);
        assert_eq!(parse_accel_unit("mm/s\u{b2}").unwrap().to_mps2, 1e-3);
        for s in ["", "m/s", "km/h", "Mg", "gram", "V"] {
            assert_eq!(parse_accel_unit(s), None, "{s}");
        }
        // As DAQ exports write them: in brackets, with `**`, as m/s/s, in parentheses.
        for s in [
            "[m/s\u{b2}]",
            "(m/s^2)",
            "m/s**2",
            "m/s/s",
            "m/(s^2)",
            "[m/s2]",
        ] {
            assert_eq!(parse_accel_unit(s).map(|u| u.name), Some("m/s^2"), "{s}");
        }
        assert_eq!(parse_accel_unit("[g]").unwrap().name, "g");
        // As names end in it (`accel_ms2`, `AB1_mps2`).
        for s in ["ms2", "mps2"] {
            assert_eq!(parse_accel_unit(s).map(|u| u.name), Some("m/s^2"), "{s}");
        }
        assert_eq!(parse_accel_unit("(mg)").unwrap().name, "mg");
    }

    #[test]
    fn time_spellings() {
        assert_eq!(parse_time_unit("s").unwrap().to_s, 1.0);
        assert_eq!(parse_time_unit("[s]").unwrap().name, "s");
        assert_eq!(parse_time_unit("sec").unwrap().name, "s");
        assert_eq!(parse_time_unit("ms").unwrap().to_s, 1e-3);
        assert_eq!(parse_time_unit("\u{b5}s").unwrap().name, "us");
        assert_eq!(parse_time_unit("\u{3bc}s").unwrap().name, "us");
        assert_eq!(parse_time_unit("min").unwrap().to_s, 60.0);
        for s in ["", "g", "m/s", "Ms", "days"] {
            assert_eq!(parse_time_unit(s), None, "{s}");
        }
        assert!(is_known_unit("km/h") && is_known_unit("[g]") && is_known_unit("ms"));
        assert!(!is_known_unit("AB1_Z") && !is_known_unit("Time") && !is_known_unit("V"));
    }

    #[test]
    fn speed_spellings() {
        assert_eq!(parse_speed_unit("km/h").unwrap().to_kmh, 1.0);
        assert_eq!(parse_speed_unit("KM/H").unwrap().name, "km/h");
        assert_eq!(parse_speed_unit("m/s").unwrap().to_kmh, 3.6);
        assert_eq!(parse_speed_unit("kn").unwrap().to_kmh, 1.852);
        assert_eq!(parse_speed_unit("knots").unwrap().name, "knots");
        assert_eq!(parse_speed_unit("mph").unwrap().to_kmh, 1.609344);
        for s in ["", "g", "m/s^2", "mi"] {
            assert_eq!(parse_speed_unit(s), None, "{s}");
        }
        assert_eq!(parse_speed_unit("[km/h]").unwrap().name, "km/h");
        assert_eq!(parse_speed_unit("km h-1").unwrap().name, "km/h");
    }
}
