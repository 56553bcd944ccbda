//! A track geometry made usable by the model: one level per point of a uniform chainage grid,
//! its gaps, and the wavelength band it was filtered to.
//!
//! The file's points (any spacing) are put on a grid of the file's nominal spacing (the median
//! spacing between points with a level) by cubic Hermite interpolation with finite-difference
//! slopes (on a uniform file without gaps that returns the file's own values at its points).
//! The model then reads the grid by Catmull-Rom interpolation ([`Profile::level_m`]), as the
//! fixtures read their route.
//!
//! A **gap** is a stretch between two points with a level that are more than 1.5 nominal
//! spacings apart (missing rows or empty cells). Gaps up to `deterministic.max_bridged_gap_m`
//! are bridged by the interpolation; longer ones are filled the same way only so that the grid
//! stays continuous, and no sequence that runs over one is compared ([`Profile::check_covers`]).
//! Every gap is listed in the report.

use super::DeterministicError;
use bogieval_ingest::geometry::TrackGeometry;
use bogieval_signal::interp::catmull_rom;
use serde::Serialize;

/// Wavelength bands of the longitudinal level as EN 13848-1 names them, m.
pub const NAMED_BANDS: [(&str, f64, f64); 3] =
    [("D1", 3.0, 25.0), ("D2", 25.0, 70.0), ("D3", 70.0, 150.0)];

/// The wavelength band a geometry file was filtered to.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GeometryBand {
    /// Not filtered: the level as it is (the default).
    Raw,
    /// Filtered to wavelengths `min_m..max_m` (e.g. D1, 3-25 m): the comparison is made only
    /// in this band (intersected with the measurement's).
    Band {
        /// The band's name (`D1`), or the range as given.
        name: String,
        /// Shortest wavelength, m.
        wavelength_min_m: f64,
        /// Longest wavelength, m.
        wavelength_max_m: f64,
    },
}

impl GeometryBand {
    /// Parse `raw`, `D1`, `D2`, `D3` or `LO-HI` (wavelengths in m, e.g. `3-25`).
    pub fn parse(s: &str) -> Result<GeometryBand, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("raw") {
            return Ok(GeometryBand::Raw);
        }
        if let Some((name, lo, hi)) = NAMED_BANDS
            .iter()
            .find(|(n, _, _)| n.eq_ignore_ascii_case(t))
        {
            return Ok(GeometryBand::Band {
                name: name.to_string(),
                wavelength_min_m: *lo,
                wavelength_max_m: *hi,
            });
        }
        let bad = || {
            format!(
                "geometry band `{t}`: expected `raw`, `D1` (3-25 m), `D2` (25-70 m), `D3` \
                 (70-150 m) or wavelengths `LO-HI` in m such as `3-25`"
            )
        };
        let (a, b) = t.trim_end_matches('m').split_once('-').ok_or_else(bad)?;
        let (lo, hi): (f64, f64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(bad());
        }
        Ok(GeometryBand::Band {
            name: format!("{lo}-{hi} m"),
            wavelength_min_m: lo,
            wavelength_max_m: hi,
        })
    }

    /// The band of the comparison: the measurement band `lambda_min_m..lambda_max_m`
    /// intersected with this one; `None` when they do not overlap.
    pub fn comparison_band(&self, lambda_min_m: f64, lambda_max_m: f64) -> Option<(f64, f64)> {
        let (lo, hi) = match self {
            GeometryBand::Raw => (lambda_min_m, lambda_max_m),
            GeometryBand::Band {
                wavelength_min_m,
                wavelength_max_m,
                ..
            } => (
                lambda_min_m.max(*wavelength_min_m),
                lambda_max_m.min(*wavelength_max_m),
            ),
        };
        (lo < hi).then_some((lo, hi))
    }

    /// In words, for reports.
    pub fn describe(&self) -> String {
        match self {
            GeometryBand::Raw => "raw (not filtered)".to_string(),
            GeometryBand::Band {
                name,
                wavelength_min_m,
                wavelength_max_m,
            } => format!("{name}: filtered to wavelengths {wavelength_min_m}-{wavelength_max_m} m"),
        }
    }
}

/// A stretch of the geometry without levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gap {
    /// Chainage of the last point with a level before it, m.
    pub from_m: f64,
    /// Chainage of the first point with a level after it, m.
    pub to_m: f64,
    /// Bridged by interpolation (short enough), or kept out of the comparison.
    pub bridged: bool,
}

/// The geometry on a uniform grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The file it came from.
    pub source: String,
    /// Chainage of grid point 0, m.
    pub x0_m: f64,
    /// Grid spacing, m.
    pub dx_m: f64,
    /// Level at `x0_m + i dx_m`, m (gaps filled by interpolation).
    pub eta_m: Vec<f64>,
    /// Every gap, in chainage order.
    pub gaps: Vec<Gap>,
    /// Whether the file's spacing was irregular (resampled onto the grid).
    pub resampled: bool,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

/// Cubic Hermite interpolation through `(xs, ys)` (increasing xs) at `x`, slopes by finite
/// differences (Catmull-Rom for uniform points); ends held.
fn hermite(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let i = xs.partition_point(|&v| v <= x) - 1;
    let slope = |k: usize| -> f64 {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        (ys[b] - ys[a]) / (xs[b] - xs[a])
    };
    let h = xs[i + 1] - xs[i];
    let u = (x - xs[i]) / h;
    let (m0, m1) = (slope(i) * h, slope(i + 1) * h);
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * ys[i]
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * ys[i + 1]
        + (u3 - u2) * m1
}

impl Profile {
    /// Put a geometry on its uniform grid and find its gaps (see the module docs).
    pub fn from_geometry(
        g: &TrackGeometry,
        max_bridged_gap_m: f64,
    ) -> Result<Profile, DeterministicError> {
        let (xs, ys): (Vec<f64>, Vec<f64>) = g
            .chainage_m
            .iter()
            .zip(&g.level_m)
            .filter(|(_, y)| y.is_finite())
            .map(|(x, y)| (*x, *y))
            .unzip();
        if xs.len() < 2 {
            return Err(DeterministicError::Geometry(format!(
                "{}: fewer than 2 points with a level",
                g.source
            )));
        }
        let mut spacings: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        spacings.sort_by(f64::total_cmp);
        let dx = spacings[spacings.len() / 2];
        let mut gaps = Vec::new();
        let mut irregular = false;
        for w in xs.windows(2) {
            let s = w[1] - w[0];
            if s > 1.5 * dx {
                gaps.push(Gap {
                    from_m: w[0],
                    to_m: w[1],
                    bridged: s <= max_bridged_gap_m,
                });
            } else if (s - dx).abs() > 0.01 * dx {
                irregular = true;
            }
        }
        let x0 = xs[0];
        let n = ((xs[xs.len() - 1] - x0) / dx + 1e-6).floor() as usize + 1;
        let eta_m: Vec<f64> = (0..n)
            .map(|i| hermite(&xs, &ys, x0 + i as f64 * dx))
            .collect();
        let mut warnings = g.warnings.clone();
        if irregular {
            warnings.push(format!(
                "{}: irregular spacing around {dx} m: resampled onto a {dx} m grid by cubic \
                 interpolation",
                g.source
            ));
        }
        if dx > 0.5 {
            warnings.push(format!(
                "{}: spacing {dx} m resolves wavelengths down to about {:.1} m only; the \
                 band's 3 m wavelengths need 0.5 m or less",
                g.source,
                6.0 * dx
            ));
        }
        let unbridged = gaps.iter().filter(|g| !g.bridged).count();
        if !gaps.is_empty() {
            warnings.push(format!(
                "{}: {} gap(s) in the geometry, {} bridged by interpolation (up to {} m), {} \
                 kept out of the comparison",
                g.source,
                gaps.len(),
                gaps.len() - unbridged,
                max_bridged_gap_m,
                unbridged
            ));
        }
        Ok(Profile {
            source: g.source.clone(),
            x0_m: x0,
            dx_m: dx,
            eta_m,
            gaps,
            resampled: irregular,
            warnings,
        })
    }

    /// Chainage of the last grid point, m.
    pub fn end_m(&self) -> f64 {
        self.x0_m + (self.eta_m.len() - 1) as f64 * self.dx_m
    }

    /// The level at chainage `x_m`, m (Catmull-Rom on the grid; the end values beyond the
    /// ends).
    pub fn level_m(&self, x_m: f64) -> f64 {
        catmull_rom(&self.eta_m, (x_m - self.x0_m) / self.dx_m)
    }

    /// Ok when the geometry holds levels over `[from_m, to_m]` with no gap longer than the
    /// bridged limit; else why not.
    pub fn check_covers(&self, from_m: f64, to_m: f64) -> Result<(), String> {
        if from_m < self.x0_m - 1e-9 || to_m > self.end_m() + 1e-9 {
            return Err(format!(
                "runs over chainage {}, outside the geometry ({})",
                span_m(from_m, to_m, 1),
                span_m(self.x0_m, self.end_m(), 1)
            ));
        }
        if let Some(g) = self
            .gaps
            .iter()
            .find(|g| !g.bridged && g.to_m > from_m && g.from_m < to_m)
        {
            return Err(format!(
                "runs over the geometry gap {}",
                span_m(g.from_m, g.to_m, 2)
            ));
        }
        Ok(())
    }
}

/// A stretch of chainage in words, "from -12.5 m to -10.2 m", with `decimals` places:
/// chainage can be negative, and "-12.5--10.2 m" reads badly.
pub(crate) fn span_m(from_m: f64, to_m: f64, decimals: usize) -> String {
    format!("from {from_m:.decimals$} m to {to_m:.decimals$} m")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geo(x: &[f64], y: &[f64]) -> TrackGeometry {
        TrackGeometry {
            columns: String::new(),
            source: "g.csv".into(),
            chainage_m: x.to_vec(),
            level_m: y.to_vec(),
            sides_averaged: false,
            provenance: Vec::new(),
            warnings: Vec::new(),
        }
    }

    #[test]
    fn uniform_file_keeps_its_values_and_finds_gaps() {
        let x: Vec<f64> = (0..400).map(|i| i as f64 * 0.25).collect();
        let mut y: Vec<f64> = x.iter().map(|x| (0.7 * x).sin() * 1e-3).collect();
        y[100] = f64::NAN; // one missing sample: bridged
        for v in &mut y[200..220] {
            *v = f64::NAN; // 5 m: not bridged
        }
        let p = Profile::from_geometry(&geo(&x, &y), 0.5).unwrap();
        assert_eq!(p.dx_m, 0.25);
        assert_eq!(p.eta_m.len(), 400);
        assert_eq!(p.eta_m[37], y[37]);
        assert_eq!(p.gaps.len(), 2);
        assert!(p.gaps[0].bridged && !p.gaps[1].bridged);
        assert!((p.eta_m[100] - (0.7f64 * 25.0).sin() * 1e-3).abs() < 1e-5);
        assert!(p.check_covers(10.0, 40.0).is_ok());
        let e = p.check_covers(40.0, 60.0).unwrap_err();
        assert!(e.contains("gap from 49.75 m to 55.00 m"), "{e}");
        let e = p.check_covers(-5.0, 10.0).unwrap_err();
        assert!(
            e.contains(
                "chainage from -5.0 m to 10.0 m, outside the geometry (from 0.0 m to 99.8 m)"
            ),
            "{e}"
        );
        assert!((p.level_m(12.1) - (0.7f64 * 12.1).sin() * 1e-3).abs() < 2e-6);
    }

    #[test]
    fn irregular_spacing_is_resampled() {
        let x: Vec<f64> = (0..300)
            .map(|i| i as f64 * 0.25 + if i % 2 == 1 { 0.05 } else { 0.0 })
            .collect();
        let y: Vec<f64> = x.iter().map(|x| (0.5 * x).cos()).collect();
        let p = Profile::from_geometry(&geo(&x, &y), 0.5).unwrap();
        assert!(p.resampled && p.warnings.iter().any(|w| w.contains("irregular")));
        for i in [10usize, 111, 240] {
            let xi = p.x0_m + i as f64 * p.dx_m;
            assert!((p.eta_m[i] - (0.5 * xi).cos()).abs() < 1e-3, "{i}");
        }
    }

    #[test]
    fn bands_parse_and_intersect() {
        assert_eq!(GeometryBand::parse("raw").unwrap(), GeometryBand::Raw);
        let d1 = GeometryBand::parse("d1").unwrap();
        assert_eq!(d1.comparison_band(3.0, 120.0), Some((3.0, 25.0)));
        let b = GeometryBand::parse("10-200").unwrap();
        assert_eq!(b.comparison_band(3.0, 120.0), Some((10.0, 120.0)));
        assert!(
            GeometryBand::parse("200-300")
                .unwrap()
                .comparison_band(3.0, 120.0)
                .is_none()
        );
        for bad in ["D4", "25-3", "x", "3-"] {
            let e = GeometryBand::parse(bad).unwrap_err();
            assert!(e.contains("`D1` (3-25 m)"), "{e}");
        }
    }
}
