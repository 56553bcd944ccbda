//! Checks on every configured value, and errors that name the key, the value and the fix.

use super::{Config, FilterKind};
use thiserror::Error;

/// A config that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("config `{path}`: cannot read: {message}")]
    Read { path: String, message: String },
    /// The file is not valid TOML for the config's shape (syntax, type, unknown key), or a
    /// value in it is out of range (the message then holds the key, the value and the line).
    #[error("config `{origin}`: {message}")]
    Parse { origin: String, message: String },
    /// A value is out of range.
    #[error("config key `{key}` = {value}: expected {expected}")]
    Invalid {
        key: String,
        value: String,
        expected: String,
    },
}

fn invalid(key: &str, value: impl std::fmt::Display, expected: &str) -> ConfigError {
    ConfigError::Invalid {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "a finite number > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(key, v, "a finite number >= 0"))
    }
}

fn finite(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(key, v, "a finite number"))
    }
}

/// Upper bounds far above any real use, so a typo in a hand-edited file (an exponent too many)
/// is refused instead of asking for terabytes of memory or hours of work.
pub(crate) const MAX_COMPONENTS: usize = 100_000;
/// Longest synthesised track, m (25 x the paper's 2000 m).
pub(crate) const MAX_TRACK_LENGTH_M: f64 = 50_000.0;
/// Shortest synthesised wavelength, m: the track grid's spacing follows it.
pub(crate) const MIN_TRACK_WAVELENGTH_M: f64 = 0.1;
pub(crate) const MAX_REALIZATIONS: usize = 100_000;
/// Highest integration rate, Hz.
pub(crate) const MAX_INTERNAL_RATE_HZ: f64 = 1.0e6;
/// Sequence length range, s: below 1 s a 20 s recording gives thousands of windows of a few
/// samples; above an hour no constant-speed stretch is that long.
pub(crate) const SEQUENCE_S_RANGE: (f64, f64) = (1.0, 3600.0);

fn at_most(key: &str, v: f64, max: f64, unit: &str) -> Result<(), ConfigError> {
    if v <= max {
        Ok(())
    } else {
        Err(invalid(key, v, &format!("at most {max} {unit}")))
    }
}

/// A `[channels.<name>]` table: a source, a unit bogieval knows for that quantity, a sign of
/// +1 or -1 (accelerations only).
fn validate_map(q: super::Quantity, m: &super::ChannelMap) -> Result<(), ConfigError> {
    use crate::units;
    let table = format!("channels.{}", q.name());
    if m.source.trim().is_empty() {
        return Err(invalid(
            &format!("{table}.source"),
            "\"\"",
            "the signal's name in the file (MCAP topic, TDMS group/channel, MDF4 channel, CSV column)",
        ));
    }
    if let Some(f) = &m.field
        && (f.trim().is_empty() || f.split('.').any(|p| p.trim().is_empty()))
    {
        return Err(invalid(
            &format!("{table}.field"),
            format!("{f:?}"),
            "a dotted path inside the message, e.g. \"linear_acceleration.z\"",
        ));
    }
    if let Some(u) = &m.unit {
        let known = match q {
            super::Quantity::Speed => units::parse_speed_unit(u).is_some(),
            super::Quantity::Accel(_) => units::parse_accel_unit(u).is_some(),
        };
        if !known {
            let spellings = match q {
                super::Quantity::Speed => units::SPEED_SPELLINGS,
                super::Quantity::Accel(_) => units::ACCEL_SPELLINGS,
            };
            return Err(invalid(
                &format!("{table}.unit"),
                format!("{u:?}"),
                &format!("one of {spellings}"),
            ));
        }
    }
    if !m.mean_of.is_empty() {
        if let super::Quantity::Speed = q {
            return Err(invalid(
                &format!("{table}.source"),
                format!("{:?}", m.mean_of),
                "one signal's name (a mean of several signals is for accelerations)",
            ));
        }
        if let Some(n) = m.mean_of.iter().find(|n| n.trim().is_empty()) {
            return Err(invalid(
                &format!("{table}.source"),
                format!("{n:?}"),
                "a list of the signals' names, none empty",
            ));
        }
    }
    if !m.signs.is_empty() {
        let n = m.mean_of.len().max(1);
        if m.signs.len() != n || m.mean_of.is_empty() {
            return Err(invalid(
                &format!("{table}.sign"),
                format!("{:?}", m.signs),
                &format!(
                    "one sign, or a list of {n} (one per signal of `source`) when `source` is a list"
                ),
            ));
        }
        if let Some(s) = m.signs.iter().find(|&&s| s != 1.0 && s != -1.0) {
            return Err(invalid(
                &format!("{table}.sign"),
                s,
                "1 or -1 (-1 for a sensor mounted upside down), for each signal",
            ));
        }
    }
    let sign_ok = match q {
        super::Quantity::Speed => m.sign == 1.0,
        super::Quantity::Accel(_) => m.sign == 1.0 || m.sign == -1.0,
    };
    if !sign_ok {
        let expected = match q {
            super::Quantity::Speed => "1 (a speed has no sign to flip)",
            super::Quantity::Accel(_) => "1 or -1 (-1 for a sensor mounted upside down)",
        };
        return Err(invalid(&format!("{table}.sign"), m.sign, expected));
    }
    Ok(())
}

fn ordered(key_lo: &str, lo: f64, key_hi: &str, hi: f64) -> Result<(), ConfigError> {
    if lo < hi {
        Ok(())
    } else {
        Err(invalid(key_lo, lo, &format!("less than `{key_hi}` = {hi}")))
    }
}

impl Config {
    /// Check every value; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let v = &self.vehicle;
        positive("vehicle.bogie_mass_kg", v.bogie_mass_kg)?;
        positive("vehicle.wheelset_mass_kg", v.wheelset_mass_kg)?;
        positive("vehicle.rail_mass_kg", v.rail_mass_kg)?;
        positive("vehicle.wheelbase_m", v.wheelbase_m)?;
        positive(
            "vehicle.bogie_pitch_inertia_kg_m2",
            v.bogie_pitch_inertia_kg_m2,
        )?;
        positive(
            "vehicle.suspension_stiffness_n_per_m",
            v.suspension_stiffness_n_per_m,
        )?;
        non_negative(
            "vehicle.suspension_damping_n_s_per_m",
            v.suspension_damping_n_s_per_m,
        )?;
        positive("vehicle.rail_stiffness_n_per_m", v.rail_stiffness_n_per_m)?;
        non_negative("vehicle.rail_damping_n_s_per_m", v.rail_damping_n_s_per_m)?;
        positive(
            "vehicle.contact_stiffness_n_per_m",
            v.contact_stiffness_n_per_m,
        )?;

        let t = &self.track;
        positive("track.omega_c_rad_per_m", t.omega_c_rad_per_m)?;
        positive("track.omega_r_rad_per_m", t.omega_r_rad_per_m)?;
        if t.components == 0 || t.components > MAX_COMPONENTS {
            return Err(invalid(
                "track.components",
                t.components,
                &format!("from 1 to {MAX_COMPONENTS} components"),
            ));
        }
        positive("track.wavelength_min_m", t.wavelength_min_m)?;
        if t.wavelength_min_m < MIN_TRACK_WAVELENGTH_M {
            return Err(invalid(
                "track.wavelength_min_m",
                t.wavelength_min_m,
                &format!("at least {MIN_TRACK_WAVELENGTH_M} m"),
            ));
        }
        positive("track.wavelength_max_m", t.wavelength_max_m)?;
        ordered(
            "track.wavelength_min_m",
            t.wavelength_min_m,
            "track.wavelength_max_m",
            t.wavelength_max_m,
        )?;
        positive("track.sigma_band_min_m", t.sigma_band_min_m)?;
        positive("track.sigma_band_max_m", t.sigma_band_max_m)?;
        ordered(
            "track.sigma_band_min_m",
            t.sigma_band_min_m,
            "track.sigma_band_max_m",
            t.sigma_band_max_m,
        )?;
        non_negative("track.fade_in_m", t.fade_in_m)?;
        non_negative("track.transient_m", t.transient_m)?;
        positive("track.length_m", t.length_m)?;
        at_most("track.length_m", t.length_m, MAX_TRACK_LENGTH_M, "m")?;
        let start = t.fade_in_m + v.wheelbase_m + t.transient_m;
        if t.length_m <= start + t.wavelength_max_m {
            return Err(invalid(
                "track.length_m",
                t.length_m,
                &format!(
                    "more than fade_in_m + wheelbase_m + transient_m + wavelength_max_m = {:.1} m, \
                     so the RMS covers at least one longest wavelength",
                    start + t.wavelength_max_m
                ),
            ));
        }
        positive("track.vehicle_top_speed_kmh", t.vehicle_top_speed_kmh)?;
        positive("track.amplitude_scale", t.amplitude_scale)?;
        if t.quality_table.is_empty() {
            return Err(invalid(
                "track.quality_table",
                "[]",
                "at least one speed class",
            ));
        }
        let mut prev = 0.0;
        for (i, row) in t.quality_table.iter().enumerate() {
            let k = |f: &str| format!("track.quality_table[{i}].{f}");
            positive(&k("max_speed_kmh"), row.max_speed_kmh)?;
            if row.max_speed_kmh <= prev {
                return Err(invalid(
                    &k("max_speed_kmh"),
                    row.max_speed_kmh,
                    &format!("more than the previous row's {prev} km/h (rows in increasing speed)"),
                ));
            }
            prev = row.max_speed_kmh;
            positive(&k("sigma_qn1_mm"), row.sigma_qn1_mm)?;
            positive(&k("sigma_qn2_mm"), row.sigma_qn2_mm)?;
            positive(&k("peak_qn1_mm"), row.peak_qn1_mm)?;
            positive(&k("peak_qn2_mm"), row.peak_qn2_mm)?;
        }

        let s = &self.simulation;
        if s.realizations == 0 || s.realizations > MAX_REALIZATIONS {
            return Err(invalid(
                "simulation.realizations",
                s.realizations,
                &format!("from 1 to {MAX_REALIZATIONS}"),
            ));
        }
        positive("simulation.output_rate_hz", s.output_rate_hz)?;
        positive("simulation.internal_rate_hz", s.internal_rate_hz)?;
        at_most(
            "simulation.internal_rate_hz",
            s.internal_rate_hz,
            MAX_INTERNAL_RATE_HZ,
            "Hz",
        )?;
        let ratio = s.internal_rate_hz / s.output_rate_hz;
        if ratio < 1.0 || (ratio - ratio.round()).abs() > 1e-9 {
            return Err(invalid(
                "simulation.internal_rate_hz",
                s.internal_rate_hz,
                &format!(
                    "a whole multiple (1, 2, 4, ...) of simulation.output_rate_hz = {}",
                    s.output_rate_hz
                ),
            ));
        }

        finite(
            "channels.gps_time_offset_s",
            self.channels.gps_time_offset_s,
        )?;
        if let Some(r) = self.channels.rate_hz
            && !(r.is_finite() && r > 0.0 && r <= crate::recording::MAX_RATE_HZ)
        {
            return Err(invalid(
                "channels.rate_hz",
                r,
                &format!(
                    "a sample rate > 0 and <= {} Hz",
                    crate::recording::MAX_RATE_HZ
                ),
            ));
        }
        if let Some(c) = &self.channels.time_step_column
            && c.trim().is_empty()
        {
            return Err(invalid(
                "channels.time_step_column",
                "\"\"",
                "a column name (or leave the key out)",
            ));
        }
        for (key, v) in [
            ("channels.distance_column", &self.channels.distance_column),
            (
                "channels.distance_km_column",
                &self.channels.distance_km_column,
            ),
        ] {
            if v.as_ref().is_some_and(|c| c.trim().is_empty()) {
                return Err(invalid(key, "\"\"", "a column name (or leave the key out)"));
            }
        }
        if self.channels.distance_km_column.is_some() && self.channels.distance_column.is_none() {
            return Err(invalid(
                "channels.distance_km_column",
                format!(
                    "{:?}",
                    self.channels.distance_km_column.as_deref().unwrap_or("")
                ),
                "a km column beside `channels.distance_column`, the metres within the km",
            ));
        }
        if let Some(u) = &self.channels.time_step_unit
            && !matches!(u.trim(), "s" | "ms")
        {
            return Err(invalid(
                "channels.time_step_unit",
                format!("{u:?}"),
                "\"s\" or \"ms\"",
            ));
        }
        for (key, name) in [
            ("channels.axle1_topic", &self.channels.axle1_topic),
            ("channels.axle2_topic", &self.channels.axle2_topic),
            ("channels.frame1_topic", &self.channels.frame1_topic),
            ("channels.frame2_topic", &self.channels.frame2_topic),
            ("channels.speed_topic", &self.channels.speed_topic),
            ("channels.time_column", &self.channels.time_column),
            ("channels.axle1_column", &self.channels.axle1_column),
            ("channels.axle2_column", &self.channels.axle2_column),
            ("channels.frame1_column", &self.channels.frame1_column),
            ("channels.frame2_column", &self.channels.frame2_column),
            ("channels.speed_column", &self.channels.speed_column),
        ] {
            if name.trim().is_empty() {
                return Err(invalid(key, "\"\"", "a non-empty name"));
            }
        }
        for q in super::Quantity::ALL {
            if let Some(m) = self.channels.map(q) {
                validate_map(q, m)?;
            }
        }
        let missing = &self.channels.not_recorded;
        if crate::CHANNELS.iter().all(|c| missing.contains(c)) {
            return Err(invalid(
                "channels.not_recorded",
                format!("{missing:?}"),
                "at most three of the four accelerations: a recording without acceleration has nothing to judge",
            ));
        }
        if let Some(c) = missing
            .iter()
            .find(|&&c| self.channels.map(super::Quantity::Accel(c)).is_some())
        {
            return Err(invalid(
                "channels.not_recorded",
                format!("{missing:?}"),
                &format!(
                    "no channel that also has a [channels.{c}] table: is `{c}` recorded or not?"
                ),
            ));
        }

        let g = &self.segmentation;
        positive("segmentation.sequence_s", g.sequence_s)?;
        let (lo, hi) = SEQUENCE_S_RANGE;
        if !(lo..=hi).contains(&g.sequence_s) {
            return Err(invalid(
                "segmentation.sequence_s",
                g.sequence_s,
                &format!("from {lo} to {hi} s"),
            ));
        }
        positive("segmentation.speed_band_kmh", g.speed_band_kmh)?;
        non_negative("segmentation.min_speed_kmh", g.min_speed_kmh)?;
        positive("segmentation.max_gps_gap_s", g.max_gps_gap_s)?;
        positive("segmentation.max_speed_jump_mps2", g.max_speed_jump_mps2)?;
        positive("segmentation.group_width_kmh", g.group_width_kmh)?;
        positive("segmentation.clip_level_mps2", g.clip_level_mps2)?;
        positive("segmentation.flat_line_s", g.flat_line_s)?;

        let f = &self.filter;
        if f.kind == FilterKind::Butterworth
            && (f.order == 0 || !f.order.is_multiple_of(2) || f.order > 16)
        {
            return Err(invalid(
                "filter.order",
                f.order,
                "an even order from 2 to 16",
            ));
        }
        positive("filter.wavelength_min_m", f.wavelength_min_m)?;
        positive("filter.wavelength_max_m", f.wavelength_max_m)?;
        ordered(
            "filter.wavelength_min_m",
            f.wavelength_min_m,
            "filter.wavelength_max_m",
            f.wavelength_max_m,
        )?;
        non_negative("filter.margin_s", f.margin_s)?;

        let c = &self.comparison;
        if c.qualities.is_empty() {
            return Err(invalid(
                "comparison.qualities",
                "[]",
                "at least one of \"QN1\", \"QN2\"",
            ));
        }
        if !c.qualities.contains(&c.reference_quality) {
            return Err(invalid(
                "comparison.reference_quality",
                c.reference_quality,
                "one of the levels listed in comparison.qualities",
            ));
        }
        for (key, pct) in [
            ("comparison.axle_threshold_pct", c.axle_threshold_pct),
            ("comparison.frame_threshold_pct", c.frame_threshold_pct),
        ] {
            if !(pct.is_finite() && pct > 0.0 && pct <= 1000.0) {
                return Err(invalid(key, pct, "a percentage > 0 and <= 1000"));
            }
        }
        if c.min_sequences == 0 {
            return Err(invalid("comparison.min_sequences", 0, "at least 1"));
        }
        if !(c.rule_out_factor.is_finite() && (1.0..=10.0).contains(&c.rule_out_factor)) {
            return Err(invalid(
                "comparison.rule_out_factor",
                c.rule_out_factor,
                "a factor from 1 (pass needs the interval within the threshold) to 10",
            ));
        }
        if !(200..=1_000_000).contains(&c.replicates) {
            return Err(invalid(
                "comparison.replicates",
                c.replicates,
                "from 200 (fewer leave the 2.5 % tails to a handful of replicates) to 1000000",
            ));
        }
        if !(16..=100_000).contains(&c.pool_tracks) {
            return Err(invalid(
                "comparison.pool_tracks",
                c.pool_tracks,
                "from 16 to 100000 track realisations",
            ));
        }
        c.deterministic.validate()?;
        if let Some(g) = &self.geometry {
            g.validate()?;
        }
        if let Some(s) = &self.simulated {
            s.validate()?;
        }
        self.deterministic.validate()
    }
}

/// Turn a TOML error into one line that names the place and, for an unknown key, suggests the
/// nearest known one.
pub(crate) fn explain_toml_error(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().to_string();
    let mut out = msg.clone();
    if let Some((unknown, tail)) = msg
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split_once('`'))
    {
        let known: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
        out = match known
            .iter()
            .min_by_key(|k| edit_distance(unknown, k))
            .filter(|k| edit_distance(unknown, k) <= unknown.len().max(3) / 2)
        {
            Some(best) => format!("unknown key `{unknown}`; did you mean `{best}`?"),
            None => format!(
                "unknown key `{unknown}`; known keys here: {}",
                known.join(", ")
            ),
        };
    }
    if let Some(span) = e.span() {
        let start = span.start.min(text.len());
        let line_no = text[..start].matches('\n').count() + 1;
        let line = text.lines().nth(line_no - 1).unwrap_or("").trim();
        out = format!("line {line_no} (`{line}`): {out}");
    }
    out
}

/// Put the file (and the line, where the key is written in it) on an out-of-range value's
/// error, so a hand-edited file's mistake can be found.
pub(crate) fn locate_invalid(e: ConfigError, text: &str, origin: &str) -> ConfigError {
    let ConfigError::Invalid { key, .. } = &e else {
        return e;
    };
    let leaf = key.rsplit('.').next().unwrap_or(key);
    let leaf = leaf.split('[').next().unwrap_or(leaf);
    let at = text.lines().enumerate().find(|(_, l)| {
        l.trim_start()
            .strip_prefix(leaf)
            .is_some_and(|rest| rest.trim_start().starts_with('='))
    });
    let place = match at {
        Some((i, l)) => format!("line {} (`{}`): ", i + 1, l.trim()),
        None => String::new(),
    };
    ConfigError::Parse {
        origin: origin.to_string(),
        message: format!("{place}{e}"),
    }
}

/// Levenshtein distance, for key suggestions (and the nearest signal names in a file).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Config::from_toml_str(text, "t.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn negative_mass_names_key_and_value() {
        let e = err("[vehicle]\nbogie_mass_kg = -5.0\n");
        assert!(
            e.contains("vehicle.bogie_mass_kg") && e.contains("-5"),
            "{e}"
        );
    }

    #[test]
    fn amplitude_factor_must_be_positive() {
        let e = err("[track]\namplitude_scale = 0.0\n");
        assert!(e.contains("track.amplitude_scale"), "{e}");
    }

    #[test]
    fn nan_is_refused() {
        let e = err("[vehicle]\nrail_stiffness_n_per_m = nan\n");
        assert!(
            e.contains("vehicle.rail_stiffness_n_per_m") && e.contains("NaN"),
            "{e}"
        );
    }

    #[test]
    fn wavelength_order_is_checked() {
        let e = err("[track]\nwavelength_min_m = 120.0\nwavelength_max_m = 3.0\n");
        assert!(
            e.contains("track.wavelength_min_m") && e.contains("less than"),
            "{e}"
        );
    }

    #[test]
    fn absurd_sizes_are_refused_before_any_work() {
        // Each of these once aborted on a failed allocation or ran for minutes.
        for (text, key) in [
            ("[track]\ncomponents = 1000000000\n", "track.components"),
            ("[track]\nlength_m = 1e12\n", "track.length_m"),
            (
                "[track]\nwavelength_min_m = 1e-9\n",
                "track.wavelength_min_m",
            ),
            (
                "[simulation]\nrealizations = 1000000000\n",
                "simulation.realizations",
            ),
            (
                "[simulation]\ninternal_rate_hz = 1.6384e12\n",
                "simulation.internal_rate_hz",
            ),
            (
                "[segmentation]\nsequence_s = 1e-6\n",
                "segmentation.sequence_s",
            ),
            (
                "[channels]\ntime_step_unit = \"us\"\n",
                "channels.time_step_unit",
            ),
            (
                "[channels]\ntime_step_column = \" \"\n",
                "channels.time_step_column",
            ),
        ] {
            let e = err(text);
            assert!(e.contains(key) && e.contains("line 2"), "{text}: {e}");
        }
        assert!(Config::default().validate().is_ok());
    }

    #[test]
    fn zero_components_refused() {
        let e = err("[track]\ncomponents = 0\n");
        assert!(e.contains("track.components"), "{e}");
    }

    #[test]
    fn unknown_key_suggests_nearest() {
        let e = err("[vehicle]\nbogie_mas_kg = 2700.0\n");
        assert!(
            e.contains("bogie_mas_kg") && e.contains("did you mean `bogie_mass_kg`"),
            "{e}"
        );
    }

    #[test]
    fn wrong_type_is_named() {
        let e = err("[simulation]\nrealizations = \"many\"\n");
        assert!(e.contains("t.toml") && e.contains("realizations"), "{e}");
    }

    #[test]
    fn reference_must_be_simulated() {
        let e = err("[comparison]\nqualities = [\"QN1\"]\nreference_quality = \"QN2\"\n");
        assert!(e.contains("comparison.reference_quality"), "{e}");
    }

    #[test]
    fn verdict_keys_are_checked() {
        for (text, key) in [
            (
                "[comparison]\nrule_out_factor = 0.9\n",
                "comparison.rule_out_factor",
            ),
            (
                "[comparison]\nrule_out_factor = nan\n",
                "comparison.rule_out_factor",
            ),
            ("[comparison]\nreplicates = 50\n", "comparison.replicates"),
            ("[comparison]\npool_tracks = 4\n", "comparison.pool_tracks"),
        ] {
            let e = err(text);
            assert!(e.contains(key) && e.contains("line 2"), "{text}: {e}");
        }
        let e = err("[comparison]\nrule = \"strict\"\n");
        assert!(e.contains("strict") && e.contains("interval"), "{e}");
        let c = Config::from_toml_str("[comparison]\nrule = \"paper\"\n", "t.toml").unwrap();
        assert_eq!(c.comparison.rule, crate::config::VerdictRule::Paper);
    }

    #[test]
    fn unknown_quality_refused() {
        let e = err("[comparison]\nreference_quality = \"QN3\"\n");
        assert!(e.contains("QN3"), "{e}");
    }

    #[test]
    fn channel_map_reads_and_is_checked() {
        let cfg = Config::from_toml_str(
            "[channels.axle1]\nsource = \"/imu/ab1\"\nfield = \"linear_acceleration.z\"\nunit = \"g\"\nsign = -1\n[channels.speed]\nsource = \"GPS/Speed\"\nunit = \"m/s\"\n",
            "t.toml",
        )
        .unwrap();
        let m = cfg.channels.axle1.as_ref().unwrap();
        assert_eq!(m.source, "/imu/ab1");
        assert_eq!(m.field.as_deref(), Some("linear_acceleration.z"));
        assert_eq!(m.sign, -1.0);
        assert_eq!(cfg.channels.speed.as_ref().unwrap().sign, 1.0);
        assert!(cfg.channels.frame1.is_none());
        // The shorthand keys stay beside the tables.
        assert_eq!(cfg.channels.axle2_topic, "/accel/axle2");

        let e = err("[channels.frame2]\nsource = \"x\"\nunit = \"furlong\"\n");
        assert!(
            e.contains("channels.frame2.unit") && e.contains("mg"),
            "{e}"
        );
        let e = err("[channels.speed]\nsource = \"x\"\nunit = \"g\"\n");
        assert!(
            e.contains("channels.speed.unit") && e.contains("km/h"),
            "{e}"
        );
        let e = err("[channels.axle1]\nsource = \"x\"\nsign = 2\n");
        assert!(e.contains("channels.axle1.sign") && e.contains("-1"), "{e}");
        let e = err("[channels.speed]\nsource = \"x\"\nsign = -1\n");
        assert!(e.contains("channels.speed.sign"), "{e}");
        let e = err("[channels.axle1]\nsource = \" \"\n");
        assert!(e.contains("channels.axle1.source"), "{e}");
        let e = err("[channels.axle1]\nsource = \"x\"\nfield = \"a..z\"\n");
        assert!(e.contains("channels.axle1.field"), "{e}");
        let e = err("[channels.axle1]\nsource = \"x\"\nscale = 2\n");
        assert!(e.contains("unknown") && e.contains("scale"), "{e}");
    }

    #[test]
    fn edit_distance_basics() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
    }
}
