//! Axis scales (linear or log10), automatic ranges, tick positions and tick labels.

use super::PlotError;

/// Values beyond this magnitude are treated like infinities, so that ranges and their padding
/// never overflow.
const MAX_ABS: f64 = 1e300;

/// One axis: the data range `lo..hi` (data units, `lo < hi`, both positive on a log axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

/// Whether a value can be placed on an axis at all.
pub(crate) fn accepts(v: f64, log: bool) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS && (!log || v > 0.0)
}

impl Scale {
    pub fn accepts(&self, v: f64) -> bool {
        accepts(v, self.log)
    }

    fn t(&self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }

    /// Position of `v` along the axis: 0 at `lo`, 1 at `hi`, outside 0..1 beyond them.
    /// Only meaningful for values the scale accepts.
    pub fn frac(&self, v: f64) -> f64 {
        let (a, b) = (self.t(self.lo), self.t(self.hi));
        (self.t(v) - a) / (b - a)
    }

    /// Like [`Scale::frac`], but a value the scale cannot place (non-positive on a log axis)
    /// goes to the bottom of the axis; used for bar bases and error-bar ends.
    pub fn frac_clamped_low(&self, v: f64) -> f64 {
        if self.accepts(v) {
            self.frac(v)
        } else if v.is_nan() {
            f64::NAN
        } else if v > 0.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    }

    /// An explicit range, checked.
    pub fn explicit(axis: &'static str, lo: f64, hi: f64, log: bool) -> Result<Scale, PlotError> {
        let err = |reason| PlotError::InvalidRange {
            axis,
            lo,
            hi,
            reason,
        };
        if !(accepts(lo, false) && accepts(hi, false)) {
            return Err(err("bounds must be finite numbers"));
        }
        if lo >= hi {
            return Err(err("lower bound must be below the upper bound"));
        }
        if log && lo <= 0.0 {
            return Err(err("a log axis needs a positive lower bound"));
        }
        if (!log && !(hi - lo).is_finite()) || (log && (hi / lo).log10() < 1e-9) {
            return Err(err("range too wide or too narrow to draw"));
        }
        if !log && (hi - lo) <= 1e-12 * lo.abs().max(hi.abs()) {
            return Err(err("range too narrow to draw"));
        }
        Ok(Scale { lo, hi, log })
    }

    /// An automatic range over `values` (all of which the axis accepts): padded by `pad`
    /// of the span on each side, from zero when `zero_base` (linear axes only), widened around
    /// the value when all values are (nearly) equal, 0..1 (1..10 on a log axis) when empty.
    pub fn auto(values: &[f64], log: bool, zero_base: bool, pad: f64) -> Scale {
        let mut it = values.iter().copied().filter(|&v| accepts(v, log));
        let Some(first) = it.next() else {
            return if log {
                Scale {
                    lo: 1.0,
                    hi: 10.0,
                    log,
                }
            } else {
                Scale {
                    lo: 0.0,
                    hi: 1.0,
                    log,
                }
            };
        };
        let (mut mn, mut mx) = it.fold((first, first), |(a, b), v| (a.min(v), b.max(v)));
        if log {
            let (mut a, mut b) = (mn.log10(), mx.log10());
            if b - a < 1e-9 {
                // A factor of two either side of a single value.
                a -= std::f64::consts::LOG10_2;
                b += std::f64::consts::LOG10_2;
            }
            let p = pad * (b - a);
            return Scale {
                lo: 10f64.powf(a - p),
                hi: 10f64.powf(b + p),
                log,
            };
        }
        if zero_base {
            mn = mn.min(0.0);
            mx = mx.max(0.0);
        }
        if mx - mn <= 1e-9 * mn.abs().max(mx.abs()) {
            if zero_base && mn == 0.0 && mx == 0.0 {
                return Scale {
                    lo: 0.0,
                    hi: 1.0,
                    log,
                };
            }
            let c = 0.5 * (mn + mx);
            let d = if c == 0.0 { 1.0 } else { 0.1 * c.abs() };
            return Scale {
                lo: c - d,
                hi: c + d,
                log,
            };
        }
        let span = mx - mn;
        let lo = if zero_base && mn == 0.0 {
            0.0
        } else {
            mn - pad * span
        };
        let hi = if zero_base && mx == 0.0 {
            0.0
        } else {
            mx + pad * span
        };
        Scale { lo, hi, log }
    }
}

/// A tick: position in data units and its label (`None` for a minor tick: grid line only).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub value: f64,
    pub label: Option<String>,
}

/// Ticks for `scale`, at most about `max_major` labelled ones. `integer` keeps the step of a
/// linear axis at 1 or more (category axes); `minor` adds unlabelled ticks between the
/// labelled ones of a log axis.
pub(crate) fn ticks(scale: &Scale, max_major: usize, integer: bool, minor: bool) -> Vec<Tick> {
    let max_major = max_major.max(2);
    if scale.log {
        let mut t = log_ticks(scale, max_major);
        if !minor {
            t.retain(|t| t.label.is_some());
        }
        t
    } else {
        linear_ticks(scale, max_major, integer)
    }
}

fn nice_step(raw: f64, integer: bool) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    // 2.5 only where it is not a category axis (no half categories) or above 10.
    let mults: &[f64] = if integer && mag < 10.0 {
        &[1.0, 2.0, 5.0, 10.0]
    } else {
        &[1.0, 2.0, 2.5, 5.0, 10.0]
    };
    let step = mults
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    if integer { step.max(1.0) } else { step }
}

fn linear_ticks(scale: &Scale, max_major: usize, integer: bool) -> Vec<Tick> {
    let span = scale.hi - scale.lo;
    let mut n = max_major;
    let mut out = Vec::new();
    // A coarse step can leave fewer than two ticks in the range; refine until there are two.
    for _ in 0..4 {
        let step = nice_step(span / n as f64, integer);
        let k0 = (scale.lo / step - 1e-9).ceil() as i64;
        let k1 = (scale.hi / step + 1e-9).floor() as i64;
        out = (k0..=k1)
            .map(|k| {
                let v = k as f64 * step;
                if v.abs() < 1e-9 * step { 0.0 } else { v }
            })
            .collect::<Vec<_>>();
        if out.len() >= 2 || integer && step <= 1.0 {
            let fmt = LinearFormat::new(scale, step);
            return out
                .into_iter()
                .map(|value| Tick {
                    value,
                    label: Some(fmt.format(value)),
                })
                .collect();
        }
        n *= 2;
    }
    let fmt = LinearFormat::new(scale, span / 2.0);
    out.into_iter()
        .map(|value| Tick {
            value,
            label: Some(fmt.format(value)),
        })
        .collect()
}

/// Fixed decimals for ordinary magnitudes, scientific notation for very large or small ones.
struct LinearFormat {
    decimals: usize,
    sci: Option<usize>,
}

impl LinearFormat {
    fn new(scale: &Scale, step: f64) -> Self {
        let maxabs = scale.lo.abs().max(scale.hi.abs());
        // The fewest decimals that write the step exactly (0.25 needs two, 2.5 one).
        let decimals = (0..12)
            .find(|&d| {
                let s = step * 10f64.powi(d);
                (s - s.round()).abs() < 1e-6 * s.max(1.0)
            })
            .unwrap_or(12) as usize;
        if maxabs >= 1e6 || decimals > 4 {
            let digits = (maxabs.log10().floor() - (step.log10() + 1e-9).floor()).clamp(0.0, 6.0);
            LinearFormat {
                decimals,
                sci: Some(digits as usize),
            }
        } else {
            LinearFormat {
                decimals,
                sci: None,
            }
        }
    }

    fn format(&self, v: f64) -> String {
        match self.sci {
            // Zero as "0" (never "0.00e0" or "-0"), else with the axis' decimals.
            Some(_) if v == 0.0 => "0".to_string(),
            None if v == 0.0 => format!("{:.*}", self.decimals, 0.0),
            Some(p) => format!("{v:.p$e}"),
            None => format!("{v:.*}", self.decimals),
        }
    }
}

fn log_ticks(scale: &Scale, max_major: usize) -> Vec<Tick> {
    let (a, b) = (scale.lo.log10(), scale.hi.log10());
    let (d0, d1) = (a.floor() as i32 - 1, b.ceil() as i32 + 1);
    let in_range = |v: f64| v >= scale.lo * (1.0 - 1e-9) && v <= scale.hi * (1.0 + 1e-9);
    let candidates = |mults: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| mults.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| in_range(*v))
            .collect()
    };
    const ALL: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    let decades = candidates(&[1.0]);
    let (major, minor_mults): (Vec<f64>, &[f64]) = if decades.len() >= 2 {
        let stride = decades.len().div_ceil(max_major);
        let major = decades.into_iter().step_by(stride).collect();
        let minor: &[f64] = if stride == 1 && b - a <= 8.0 {
            &ALL[1..]
        } else {
            &[]
        };
        (major, minor)
    } else {
        let m125 = candidates(&[1.0, 2.0, 5.0]);
        if m125.len() >= 2 {
            (m125, &[3.0, 4.0, 6.0, 7.0, 8.0, 9.0])
        } else {
            (candidates(&ALL), &[])
        }
    };
    let mut out: Vec<Tick> = major
        .iter()
        .map(|&v| Tick {
            value: v,
            label: Some(format_log(v)),
        })
        .collect();
    out.extend(candidates(minor_mults).into_iter().map(|v| Tick {
        value: v,
        label: None,
    }));
    out
}

/// A 1-2-5 style log tick label: plain decimals from 0.001 to 99999, else `2e-5`, `1e6`.
fn format_log(v: f64) -> String {
    let e = (v.log10() + 1e-9).floor();
    let m = (v / 10f64.powf(e)).round();
    if (-3.0..=4.0).contains(&e) {
        let decimals = (-e).max(0.0) as usize;
        format!("{:.*}", decimals, m * 10f64.powf(e))
    } else {
        format!("{m}e{e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &[Tick]) -> Vec<String> {
        t.iter().filter_map(|t| t.label.clone()).collect()
    }

    #[test]
    fn linear_ticks_are_round() {
        let s = Scale {
            lo: -0.3,
            hi: 2100.0,
            log: false,
        };
        assert_eq!(
            labels(&ticks(&s, 6, false, true)),
            ["0", "500", "1000", "1500", "2000"]
        );
        let s = Scale {
            lo: 0.0,
            hi: 1.3,
            log: false,
        };
        assert_eq!(
            labels(&ticks(&s, 7, false, true)),
            ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2"]
        );
        let s = Scale {
            lo: -10.4,
            hi: 10.4,
            log: false,
        };
        assert_eq!(
            labels(&ticks(&s, 5, false, true)),
            ["-10", "-5", "0", "5", "10"]
        );
    }

    #[test]
    fn tiny_and_huge_use_scientific() {
        let s = Scale {
            lo: 0.0,
            hi: 3e-6,
            log: false,
        };
        let l = labels(&ticks(&s, 4, false, true));
        assert_eq!(l[0], "0");
        assert!(l[1].contains('e'), "{l:?}");
        let s = Scale {
            lo: 0.0,
            hi: 3e7,
            log: false,
        };
        assert!(labels(&ticks(&s, 4, false, true))[1].contains('e'));
    }

    #[test]
    fn integer_ticks_for_categories() {
        let s = Scale {
            lo: -0.5,
            hi: 2.5,
            log: false,
        };
        assert_eq!(labels(&ticks(&s, 20, true, true)), ["0", "1", "2"]);
    }

    #[test]
    fn log_ticks_decades_and_125() {
        let s = Scale {
            lo: 0.05,
            hi: 200.0,
            log: true,
        };
        assert_eq!(
            labels(&ticks(&s, 8, false, true)),
            ["0.1", "1", "10", "100"]
        );
        let s = Scale {
            lo: 1.5,
            hi: 8.0,
            log: true,
        };
        assert_eq!(labels(&ticks(&s, 8, false, true)), ["2", "5"]);
        let s = Scale {
            lo: 1e-9,
            hi: 1e3,
            log: true,
        };
        let l = labels(&ticks(&s, 4, false, true));
        assert!(l.len() <= 4 && l.contains(&"1e-9".to_string()), "{l:?}");
    }

    #[test]
    fn auto_ranges_never_degenerate() {
        for (vals, log, zero) in [
            (vec![], false, false),
            (vec![], true, false),
            (vec![3.0], false, false),
            (vec![0.0, 0.0], false, false),
            (vec![0.0], false, true),
            (vec![5.0, 5.0], true, false),
            (vec![-1e300, 1e300], false, false),
            (vec![f64::NAN, f64::INFINITY], false, false),
        ] {
            let s = Scale::auto(&vals, log, zero, 0.05);
            assert!(s.lo < s.hi && (s.hi - s.lo).is_finite(), "{vals:?}: {s:?}");
            assert!(!log || s.lo > 0.0);
        }
        let s = Scale::auto(&[0.5, 1.2], false, true, 0.05);
        assert_eq!(s.lo, 0.0);
        assert!(s.hi > 1.2);
    }

    #[test]
    fn explicit_ranges_are_checked() {
        assert!(Scale::explicit("x", 1.0, 1.0, false).is_err());
        assert!(Scale::explicit("x", 2.0, 1.0, false).is_err());
        assert!(Scale::explicit("x", f64::NAN, 1.0, false).is_err());
        assert!(Scale::explicit("y", 0.0, 1.0, true).is_err());
        assert!(Scale::explicit("y", 0.1, 1.0, true).is_ok());
    }
}
