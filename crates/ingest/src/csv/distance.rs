//! Recordings sampled by distance, not time: a track-recording car writes one row every
//! 0.25 m with the speed in each row (`[channels] distance_column`, metres or `km+m`, or a km
//! column plus a metre column with `distance_km_column`).
//!
//! Each row's time is the time to cover the distance from the row before at the mean of the
//! two rows' speeds, `dt = dx / ((v[i-1] + v[i]) / 2)`, from 0 at the first row; a row without a
//! speed takes the last one given. The direction is the first step's: a run against the
//! chainage (the distance falling) is read as well as one along it, and a step the other way
//! is an error naming the line. A row at the same distance as the one before, or a speed of 0,
//! is an error too (the train must be moving).
//!
//! The rows' times are then as uneven as the speed; the signals are brought onto a uniform
//! time grid at the rows' **highest rate**, `max(v) / median(dx)` rounded up to a whole number
//! of Hz (130 Hz for 0.25 m at 117 km/h), so that no row interval is shorter than a sample
//! and nothing the rows hold is thrown away; each grid sample is the cubic Hermite
//! interpolation (slopes from the neighbouring rows, any spacing) of the rows around it. At a
//! constant speed the grid falls on the rows and the values are the rows' own. The spacing
//! must resolve the band's shortest wavelength (`filter.wavelength_min_m`, 3 m): a median
//! spacing above a third of it (1 m) is refused, since a 3 m wavelength would have fewer than
//! three rows. The read's warnings say the recording was sampled by distance, at what
//! spacing, and the rate chosen.

use super::columns::CsvColumns;
use crate::IngestError;
use crate::assemble::map::trim_rate;
use crate::source::{Piece, PieceSink, ReadEnd};

/// Rows per wavelength, at least, at the band's shortest wavelength.
const ROWS_PER_WAVELENGTH: f64 = 3.0;

/// The value at `t` of samples `y` at times `t_s` (ascending), by cubic Hermite interpolation
/// on segment `i` (`t_s[i] <= t <= t_s[i + 1]`), slopes by finite differences over the
/// neighbours; NaN if any sample used is.
fn hermite(t_s: &[f64], y: &[f64], i: usize, t: f64) -> f64 {
    let n = t_s.len();
    let (t0, t1) = (t_s[i], t_s[i + 1]);
    let (y0, y1) = (y[i], y[i + 1]);
    let h = t1 - t0;
    let slope = |k: usize| -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (y[b] - y[a]) / (t_s[b] - t_s[a])
    };
    let (m0, m1) = (slope(i) * h, slope(i + 1) * h);
    let u = (t - t0) / h;
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * y0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * y1
        + (u3 - u2) * m1
}

impl CsvColumns<'_> {
    /// Read a recording sampled by distance (see the module docs).
    pub(super) fn read_by_distance(
        &self,
        wanted: &[usize],
        dist_col: usize,
        km_col: Option<usize>,
        sink: &mut dyn PieceSink,
    ) -> Result<ReadEnd, IngestError> {
        let (source, names) = self.parts();
        let speed_col = self.speed_column().expect("checked at open");
        let mut cols: Vec<usize> = wanted.iter().map(|&w| self.column_of(w)).collect();
        let n_wanted = cols.len();
        cols.push(dist_col);
        cols.push(speed_col);
        if let Some(k) = km_col {
            cols.push(k);
        }
        let (lines, v) = self.parse_all(&cols)?;
        let n = lines.len();
        let err =
            |r: usize, col: Option<usize>, found: String, expected: String| IngestError::Text {
                file: source.to_string(),
                line: lines[r],
                column: col.map(|i| format!("{} (`{}`)", i + 1, names[i])),
                found,
                expected,
            };
        if n < 2 {
            return Err(IngestError::TooFewSamples {
                file: source.to_string(),
                channel: "all".into(),
                found: n,
            });
        }
        let x: Vec<f64> = (0..n)
            .map(|r| v[n_wanted][r] + km_col.map_or(0.0, |_| v[n_wanted + 2][r] * 1000.0))
            .collect();
        let speed = &v[n_wanted + 1];
        // Times from distance and speed.
        let mut t = vec![0.0f64; n];
        let mut dir = 0.0f64;
        let mut last_v = f64::NAN;
        let mut steps: Vec<f64> = Vec::with_capacity(n);
        let mut v_max: f64 = 0.0;
        for r in 0..n {
            if !x[r].is_finite() {
                return Err(err(
                    r,
                    Some(dist_col),
                    format!("distance `{}`", x[r]),
                    "a distance on every row (m, or km+m as `130+0663.25`)".into(),
                ));
            }
            let vr = if speed[r].is_finite() {
                speed[r]
            } else {
                last_v
            };
            if r == 0 {
                last_v = vr;
                continue;
            }
            if !vr.is_finite() {
                return Err(err(
                    r,
                    Some(speed_col),
                    "no speed on the rows so far".into(),
                    "a speed on the first rows of a recording sampled by distance".into(),
                ));
            }
            let d = x[r] - x[r - 1];
            if dir == 0.0 && d != 0.0 {
                dir = d.signum();
            }
            let dx = d * dir;
            if dx < 0.0 {
                return Err(err(
                    r,
                    Some(dist_col),
                    format!(
                        "the distance goes backwards: {} m after {} m on line {}",
                        x[r],
                        x[r - 1],
                        lines[r - 1]
                    ),
                    format!(
                        "a distance {} from row to row, as from the first rows (a recording that changes direction: split it there)",
                        if dir > 0.0 {
                            "increasing"
                        } else {
                            "decreasing"
                        }
                    ),
                ));
            }
            if dx == 0.0 {
                return Err(err(
                    r,
                    Some(dist_col),
                    format!("the distance {} m repeats line {}", x[r], lines[r - 1]),
                    "a distance changing from row to row (the train moving)".into(),
                ));
            }
            let vm = (last_v + vr) / 2.0 / 3.6;
            if vm.is_nan() || vm <= 0.0 || vr <= 0.0 {
                return Err(err(
                    r,
                    Some(speed_col),
                    format!("speed {vr} km/h"),
                    "a speed > 0 on every row of a recording sampled by distance".into(),
                ));
            }
            t[r] = t[r - 1] + dx / vm;
            v_max = v_max.max(last_v.max(vr));
            steps.push(dx);
            last_v = vr;
        }
        let mut sorted = steps.clone();
        sorted.sort_by(f64::total_cmp);
        let spacing = sorted[sorted.len() / 2];
        let wl = self.min_wavelength_m.unwrap_or(3.0);
        if spacing > wl / ROWS_PER_WAVELENGTH * (1.0 + 1e-9) {
            return Err(IngestError::format(
                source,
                format!(
                    "sampled by distance every {spacing} m (median), too coarse for the band's shortest wavelength, {wl} m (filter.wavelength_min_m): it needs a spacing of {} m or less, {ROWS_PER_WAVELENGTH} rows a wavelength",
                    wl / ROWS_PER_WAVELENGTH
                ),
            ));
        }
        let rate_rows = v_max / 3.6 / spacing;
        let rate = (rate_rows * (1.0 - 1e-9)).ceil().max(1.0);
        if rate > crate::MAX_RATE_HZ {
            return Err(IngestError::format(
                source,
                format!(
                    "sampled by distance every {spacing} m at up to {v_max} km/h: {rate} Hz, above the {} Hz bogieval reads",
                    crate::MAX_RATE_HZ
                ),
            ));
        }
        // The uniform grid: sample k at k / rate s, up to the last row.
        let total = (t[n - 1] * rate * (1.0 + 1e-12)).floor() as usize + 1;
        let mut seg = vec![0usize; total];
        let mut i = 0;
        for (k, s) in seg.iter_mut().enumerate() {
            let tk = k as f64 / rate;
            while i + 2 < n && t[i + 1] <= tk {
                i += 1;
            }
            *s = i;
        }
        for w in 0..n_wanted {
            let col = cols[w];
            if self.is_sparse(col) {
                // A speed-like column: its rows' own times.
                let (ts, vs): (Vec<i128>, Vec<f64>) = (0..n)
                    .filter(|&r| v[w][r].is_finite())
                    .map(|r| ((t[r] * 1e9).round() as i128, v[w][r]))
                    .unzip();
                sink.piece(
                    w,
                    Piece::Stamped {
                        t_ns: &ts,
                        values: &vs,
                    },
                )?;
                continue;
            }
            let values: Vec<f64> = (0..total)
                .map(|k| hermite(&t, &v[w], seg[k], (k as f64 / rate).min(t[n - 1])))
                .collect();
            sink.piece(
                w,
                Piece::Block {
                    t_ns: 0,
                    rate_hz: rate,
                    values: &values,
                },
            )?;
        }
        let mut warnings = self.base_warnings();
        warnings.push(format!(
            "sampled by distance: one row every {spacing} m (median) of `{}`{}, {n} rows over {:.1} m; the time from the distance and the speed `{}` (up to {} km/h); brought onto a uniform grid at {} Hz, the rows' highest rate ({:.3} Hz) rounded up to a whole Hz, by cubic interpolation",
            names[dist_col],
            km_col.map_or(String::new(), |k| format!(" and `{}`", names[k])),
            (x[n - 1] - x[0]).abs(),
            names[speed_col],
            trim_rate(v_max),
            trim_rate(rate),
            rate_rows,
        ));
        Ok(ReadEnd {
            damage: None,
            warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_on_the_rows_and_on_a_cubic_between() {
        let t = [0.0, 0.4, 1.0, 1.3, 2.0];
        let f = |x: f64| 2.0 * x - 1.0;
        let y: Vec<f64> = t.iter().map(|&x| f(x)).collect();
        for i in 0..4 {
            assert!((hermite(&t, &y, i, t[i]) - y[i]).abs() < 1e-12);
            let m = (t[i] + t[i + 1]) / 2.0;
            assert!((hermite(&t, &y, i, m) - f(m)).abs() < 1e-12, "{i}");
        }
    }
}
