//! The parameters `sensitivity` and `calibrate` work on: every `[vehicle]` key and the track's
//! amplitude factor `track.amplitude_scale`, with their names, units and physical ranges.
//!
//! A parameter is named on the command line by its config key (`vehicle.suspension_stiffness_n_per_m`),
//! the key without its table (`suspension_stiffness_n_per_m`) or the paper's symbol (`k_b`).
//! Values are in the key's unit (N/m, N s/m, kg, m, kg m^2; the amplitude factor has none).

use super::CalibrateError;
use bogieval_core::config::{Config, VehicleParams};
use serde::Serialize;

/// One parameter of the model that can be varied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// `vehicle.bogie_mass_kg`, m_b.
    BogieMass,
    /// `vehicle.wheelset_mass_kg`, m_w.
    WheelsetMass,
    /// `vehicle.rail_mass_kg`, m_r.
    RailMass,
    /// `vehicle.wheelbase_m`, 2a_b.
    Wheelbase,
    /// `vehicle.bogie_pitch_inertia_kg_m2`, J_b.
    PitchInertia,
    /// `vehicle.suspension_stiffness_n_per_m`, k_b (primary, per wheel).
    SuspensionStiffness,
    /// `vehicle.suspension_damping_n_s_per_m`, c_b (primary, per wheel).
    SuspensionDamping,
    /// `vehicle.rail_stiffness_n_per_m`, k_r (track, per wheel).
    RailStiffness,
    /// `vehicle.rail_damping_n_s_per_m`, c_r (track, per wheel).
    RailDamping,
    /// `vehicle.contact_stiffness_n_per_m`, k_H (linearised Hertz, per wheel).
    ContactStiffness,
    /// `track.amplitude_scale`: the track's amplitude as a multiple of the UIC level.
    AmplitudeScale,
}

impl Param {
    /// Every `[vehicle]` parameter, in the config's order.
    pub const VEHICLE: [Param; 10] = [
        Param::BogieMass,
        Param::WheelsetMass,
        Param::RailMass,
        Param::Wheelbase,
        Param::PitchInertia,
        Param::SuspensionStiffness,
        Param::SuspensionDamping,
        Param::RailStiffness,
        Param::RailDamping,
        Param::ContactStiffness,
    ];

    /// Every parameter: the vehicle's, then the track amplitude.
    pub const ALL: [Param; 11] = {
        let mut all = [Param::AmplitudeScale; 11];
        let mut i = 0;
        while i < Param::VEHICLE.len() {
            all[i] = Param::VEHICLE[i];
            i += 1;
        }
        all
    };

    /// The full config key (`vehicle.bogie_mass_kg`).
    pub fn key(self) -> &'static str {
        match self {
            Param::BogieMass => "vehicle.bogie_mass_kg",
            Param::WheelsetMass => "vehicle.wheelset_mass_kg",
            Param::RailMass => "vehicle.rail_mass_kg",
            Param::Wheelbase => "vehicle.wheelbase_m",
            Param::PitchInertia => "vehicle.bogie_pitch_inertia_kg_m2",
            Param::SuspensionStiffness => "vehicle.suspension_stiffness_n_per_m",
            Param::SuspensionDamping => "vehicle.suspension_damping_n_s_per_m",
            Param::RailStiffness => "vehicle.rail_stiffness_n_per_m",
            Param::RailDamping => "vehicle.rail_damping_n_s_per_m",
            Param::ContactStiffness => "vehicle.contact_stiffness_n_per_m",
            Param::AmplitudeScale => "track.amplitude_scale",
        }
    }

    /// The key inside its table (`bogie_mass_kg`).
    pub fn field(self) -> &'static str {
        let k = self.key();
        &k[k.find('.').map_or(0, |i| i + 1)..]
    }

    /// The config table holding it (`vehicle`, `track`).
    pub fn table(self) -> &'static str {
        let k = self.key();
        &k[..k.find('.').unwrap_or(0)]
    }

    /// The paper's symbol (`m_b`, `k_b`); `a_track` for the amplitude factor.
    pub fn symbol(self) -> &'static str {
        match self {
            Param::BogieMass => "m_b",
            Param::WheelsetMass => "m_w",
            Param::RailMass => "m_r",
            Param::Wheelbase => "2a_b",
            Param::PitchInertia => "J_b",
            Param::SuspensionStiffness => "k_b",
            Param::SuspensionDamping => "c_b",
            Param::RailStiffness => "k_r",
            Param::RailDamping => "c_r",
            Param::ContactStiffness => "k_H",
            Param::AmplitudeScale => "a_track",
        }
    }

    /// What it is, in a few words.
    pub fn describe(self) -> &'static str {
        match self {
            Param::BogieMass => "bogie frame mass",
            Param::WheelsetMass => "wheelset mass",
            Param::RailMass => "rail mass under one axle",
            Param::Wheelbase => "bogie wheelbase",
            Param::PitchInertia => "bogie pitch inertia",
            Param::SuspensionStiffness => "primary suspension stiffness per wheel",
            Param::SuspensionDamping => "primary suspension damping per wheel",
            Param::RailStiffness => "track stiffness per wheel",
            Param::RailDamping => "track damping per wheel",
            Param::ContactStiffness => "wheel-rail contact stiffness per wheel",
            Param::AmplitudeScale => "track amplitude / UIC level",
        }
    }

    /// Its unit (empty for the amplitude factor).
    pub fn unit(self) -> &'static str {
        match self {
            Param::BogieMass | Param::WheelsetMass | Param::RailMass => "kg",
            Param::Wheelbase => "m",
            Param::PitchInertia => "kg m^2",
            Param::SuspensionStiffness | Param::RailStiffness | Param::ContactStiffness => "N/m",
            Param::SuspensionDamping | Param::RailDamping => "N s/m",
            Param::AmplitudeScale => "",
        }
    }

    /// Its value in `cfg`.
    pub fn get(self, cfg: &Config) -> f64 {
        if self == Param::AmplitudeScale {
            return cfg.track.amplitude_scale;
        }
        *vehicle_field(self, &cfg.vehicle)
    }

    /// Set its value in `cfg`.
    pub fn set(self, cfg: &mut Config, value: f64) {
        if self == Param::AmplitudeScale {
            cfg.track.amplitude_scale = value;
            return;
        }
        *vehicle_field_mut(self, &mut cfg.vehicle) = value;
    }

    /// Parse one name: full key, bare key or symbol (case-insensitive).
    pub fn parse(name: &str) -> Result<Param, CalibrateError> {
        let n = name.trim();
        let found = Param::ALL.into_iter().find(|p| {
            n.eq_ignore_ascii_case(p.key())
                || n.eq_ignore_ascii_case(p.field())
                || n.eq_ignore_ascii_case(p.symbol())
        });
        found.ok_or_else(|| CalibrateError::UnknownParam {
            name: n.to_string(),
            known: Param::ALL
                .iter()
                .map(|p| format!("{} ({})", p.key(), p.symbol()))
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Parse a comma-separated list; duplicates are refused.
    pub fn parse_list(list: &str) -> Result<Vec<Param>, CalibrateError> {
        let mut out: Vec<Param> = Vec::new();
        for part in list.split(',').filter(|p| !p.trim().is_empty()) {
            let p = Param::parse(part)?;
            if out.contains(&p) {
                return Err(CalibrateError::Usage(format!(
                    "parameter `{}` is named twice",
                    p.key()
                )));
            }
            out.push(p);
        }
        if out.is_empty() {
            return Err(CalibrateError::Usage(format!(
                "no parameter named in `{list}`: give config keys such as \
                 vehicle.suspension_stiffness_n_per_m or symbols such as k_b"
            )));
        }
        Ok(out)
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

fn vehicle_field(p: Param, v: &VehicleParams) -> &f64 {
    match p {
        Param::BogieMass => &v.bogie_mass_kg,
        Param::WheelsetMass => &v.wheelset_mass_kg,
        Param::RailMass => &v.rail_mass_kg,
        Param::Wheelbase => &v.wheelbase_m,
        Param::PitchInertia => &v.bogie_pitch_inertia_kg_m2,
        Param::SuspensionStiffness => &v.suspension_stiffness_n_per_m,
        Param::SuspensionDamping => &v.suspension_damping_n_s_per_m,
        Param::RailStiffness => &v.rail_stiffness_n_per_m,
        Param::RailDamping => &v.rail_damping_n_s_per_m,
        Param::ContactStiffness => &v.contact_stiffness_n_per_m,
        Param::AmplitudeScale => unreachable!("not a vehicle parameter"),
    }
}

fn vehicle_field_mut(p: Param, v: &mut VehicleParams) -> &mut f64 {
    match p {
        Param::BogieMass => &mut v.bogie_mass_kg,
        Param::WheelsetMass => &mut v.wheelset_mass_kg,
        Param::RailMass => &mut v.rail_mass_kg,
        Param::Wheelbase => &mut v.wheelbase_m,
        Param::PitchInertia => &mut v.bogie_pitch_inertia_kg_m2,
        Param::SuspensionStiffness => &mut v.suspension_stiffness_n_per_m,
        Param::SuspensionDamping => &mut v.suspension_damping_n_s_per_m,
        Param::RailStiffness => &mut v.rail_stiffness_n_per_m,
        Param::RailDamping => &mut v.rail_damping_n_s_per_m,
        Param::ContactStiffness => &mut v.contact_stiffness_n_per_m,
        Param::AmplitudeScale => unreachable!("not a vehicle parameter"),
    }
}

/// Default bounds relative to the start value: the fit stays within 0.2x to 5x of it.
pub const DEFAULT_BOUND_FACTOR: f64 = 5.0;

/// The range a fitted parameter may take, in its unit; both ends > 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    /// Lower end, the parameter's unit.
    pub lo: f64,
    /// Upper end, the parameter's unit.
    pub hi: f64,
}

impl Bounds {
    /// The default range around a start value: positive, and 0.2x to 5x of it.
    pub fn around(start: f64) -> Bounds {
        Bounds {
            lo: start / DEFAULT_BOUND_FACTOR,
            hi: start * DEFAULT_BOUND_FACTOR,
        }
    }
}

/// Parse `K1=lo:hi,K2=lo:hi` (values in each key's unit) into bounds for named parameters.
pub fn parse_bounds(text: &str) -> Result<Vec<(Param, Bounds)>, CalibrateError> {
    let mut out: Vec<(Param, Bounds)> = Vec::new();
    for part in text.split(',').filter(|p| !p.trim().is_empty()) {
        let bad = |why: &str| {
            CalibrateError::Usage(format!(
                "--bounds `{}`: {why} (expected KEY=LO:HI, e.g. k_b=3e5:1.2e6)",
                part.trim()
            ))
        };
        let (name, range) = part.split_once('=').ok_or_else(|| bad("no `=`"))?;
        let p = Param::parse(name)?;
        let (lo, hi) = range.split_once(':').ok_or_else(|| bad("no `:`"))?;
        let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad("not a number"));
        let b = Bounds {
            lo: num(lo)?,
            hi: num(hi)?,
        };
        if !(b.lo.is_finite() && b.hi.is_finite() && b.lo > 0.0 && b.lo < b.hi) {
            return Err(bad("need 0 < LO < HI, both finite"));
        }
        if out.iter().any(|(q, _)| *q == p) {
            return Err(bad("this parameter has bounds twice"));
        }
        out.push((p, b));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_reads_and_writes_its_own_key() {
        for p in Param::ALL {
            let mut cfg = Config::default();
            let before = p.get(&cfg);
            p.set(&mut cfg, before * 1.5);
            assert_eq!(p.get(&cfg), before * 1.5, "{p}");
            // The key names the value that changed in the serialised config.
            let table = cfg.to_toml().parse::<toml::Table>().unwrap();
            let v = table[p.table()][p.field()].as_float().unwrap();
            assert_eq!(v, before * 1.5, "{p}");
            for q in Param::ALL.into_iter().filter(|q| *q != p) {
                assert_eq!(q.get(&cfg), q.get(&Config::default()), "{p} moved {q}");
            }
        }
    }

    #[test]
    fn names_parse_by_key_field_and_symbol() {
        assert_eq!(Param::parse("k_b").unwrap(), Param::SuspensionStiffness);
        assert_eq!(
            Param::parse("vehicle.suspension_damping_n_s_per_m").unwrap(),
            Param::SuspensionDamping
        );
        assert_eq!(
            Param::parse("amplitude_scale").unwrap(),
            Param::AmplitudeScale
        );
        let e = Param::parse("k_x").unwrap_err().to_string();
        assert!(
            e.contains("k_x") && e.contains("vehicle.bogie_mass_kg"),
            "{e}"
        );
        assert!(Param::parse_list("k_b,K_B").is_err());
        assert_eq!(Param::parse_list("m_b, k_r").unwrap().len(), 2);
    }

    #[test]
    fn bounds_parse_and_refuse_nonsense() {
        let b = parse_bounds("k_b=3e5:1.2e6,c_b=1000:20000").unwrap();
        assert_eq!(b[0].0, Param::SuspensionStiffness);
        assert_eq!((b[0].1.lo, b[0].1.hi), (3e5, 1.2e6));
        for bad in [
            "k_b=1:0.5",
            "k_b=-1:2",
            "k_b=1",
            "k_b:1:2",
            "k_b=a:2",
            "k_b=1:2,k_b=1:3",
        ] {
            assert!(parse_bounds(bad).is_err(), "{bad}");
        }
    }
}
