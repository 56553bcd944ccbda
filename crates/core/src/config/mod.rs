//! Configuration: every number the tool uses, with the paper's values as defaults.
//!
//! A config file is TOML with the sections below; any key left out takes its default, an
//! unknown key is refused. `bogieval config` prints [`DEFAULT_TOML`], the full default file
//! with comments, which a test keeps equal to [`Config::default`]. Every value is checked by
//! [`Config::validate`]; an error names the key, the value and what was expected.

mod deterministic;
mod geometry;
mod simulated;
mod validate;

use crate::channel::Channel;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use deterministic::{DeterministicConfig, DeterministicThresholds};
pub use geometry::{GeometryMap, LevelColumnNames, LevelUnit, TextEncoding};
pub use simulated::{SIMULATED_SPEED_RANGE_KMH, SimulatedConfig};
pub use validate::ConfigError;
pub use validate::edit_distance;

/// The full default configuration file, with a comment on every key.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub vehicle: VehicleParams,
    pub track: TrackConfig,
    pub simulation: SimulationConfig,
    pub channels: ChannelsConfig,
    pub segmentation: SegmentationConfig,
    pub filter: FilterConfig,
    pub comparison: ComparisonConfig,
    pub deterministic: DeterministicConfig,
    /// How a track geometry file names its columns; `None`: `chainage_m`, `level_mm`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geometry: Option<GeometryMap>,
    /// How another model's simulation files name their signals (`[simulated]`); `None`: they
    /// are read with `[channels]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated: Option<SimulatedConfig>,
}

/// The bogie-track model's parameters (the paper's Table 1, Minden-Deutz bogie).
///
/// Stiffnesses and dampings are per wheel, as in the paper: the model uses 2k and 2c per axle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Bogie frame mass m_b, kg.
    pub bogie_mass_kg: f64,
    /// Wheelset (axle) mass m_w, kg.
    pub wheelset_mass_kg: f64,
    /// Equivalent rail mass under one axle m_r, kg.
    pub rail_mass_kg: f64,
    /// Bogie wheelbase 2a_b, m.
    pub wheelbase_m: f64,
    /// Bogie pitch moment of inertia J_b, kg m^2.
    pub bogie_pitch_inertia_kg_m2: f64,
    /// Primary suspension stiffness per wheel k_b, N/m.
    pub suspension_stiffness_n_per_m: f64,
    /// Primary suspension damping per wheel c_b, N s/m.
    pub suspension_damping_n_s_per_m: f64,
    /// Track (rail) vertical stiffness per wheel k_r, N/m.
    pub rail_stiffness_n_per_m: f64,
    /// Track vertical damping per wheel c_r, N s/m.
    pub rail_damping_n_s_per_m: f64,
    /// Linearised Hertz wheel-rail contact stiffness per wheel k_H, N/m.
    pub contact_stiffness_n_per_m: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            bogie_mass_kg: 2700.0,
            wheelset_mass_kg: 1400.0,
            rail_mass_kg: 175.0,
            wheelbase_m: 2.5,
            bogie_pitch_inertia_kg_m2: 1730.0,
            suspension_stiffness_n_per_m: 0.616e6,
            suspension_damping_n_s_per_m: 9.05e3,
            rail_stiffness_n_per_m: 70e6,
            rail_damping_n_s_per_m: 20e3,
            contact_stiffness_n_per_m: 1500e6,
        }
    }
}

impl VehicleParams {
    /// Half the wheelbase a_b, m.
    pub fn half_wheelbase_m(&self) -> f64 {
        0.5 * self.wheelbase_m
    }
}

/// UIC 518 track quality level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Quality {
    /// Quality level QN1 (good track).
    QN1,
    /// Quality level QN2 (poorer track, still in service).
    QN2,
}

impl Quality {
    /// All levels the UIC 518 table defines, in order.
    pub const ALL: [Quality; 2] = [Quality::QN1, Quality::QN2];

    /// Name as written in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Quality::QN1 => "QN1",
            Quality::QN2 => "QN2",
        }
    }
}

impl std::fmt::Display for Quality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Quality {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_uppercase().as_str() {
            "QN1" => Ok(Quality::QN1),
            "QN2" => Ok(Quality::QN2),
            _ => Err(ConfigError::Invalid {
                key: "quality".into(),
                value: s.to_string(),
                expected: "a UIC 518 quality level in the table: QN1 or QN2".into(),
            }),
        }
    }
}

/// Parse a comma-separated list of quality levels (`QN1,QN2`).
pub fn parse_quality_list(s: &str) -> Result<Vec<Quality>, ConfigError> {
    let mut out = Vec::new();
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let q: Quality = part.parse()?;
        if !out.contains(&q) {
            out.push(q);
        }
    }
    if out.is_empty() {
        return Err(ConfigError::Invalid {
            key: "quality".into(),
            value: s.to_string(),
            expected: "at least one of QN1, QN2".into(),
        });
    }
    Ok(out)
}

/// How the synthesised track's amplitude is fixed (DESIGN section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scaling {
    /// Eq. 5: the peak |eta| over the synthesised length equals the UIC isolated-defect limit.
    Peak,
    /// Eq. 3 alone: the 3-25 m standard deviation equals the UIC sigma (K_eta = 1).
    Sigma,
}

impl Scaling {
    /// Name as written in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Scaling::Peak => "peak",
            Scaling::Sigma => "sigma",
        }
    }
}

/// Which UIC 518 speed class sets sigma and eta_adm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpeedClassRule {
    /// The class of the vehicle's top speed, for every run speed (the paper's choice).
    Vehicle,
    /// The class of each run's (sequence's) own speed.
    Run,
}

/// One row of the UIC 518 longitudinal-level table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QualityClass {
    /// Upper speed limit of the class, km/h (inclusive); the class starts above the previous row's.
    pub max_speed_kmh: f64,
    /// Standard deviation of the longitudinal level (3-25 m) at QN1, mm.
    pub sigma_qn1_mm: f64,
    /// Standard deviation of the longitudinal level (3-25 m) at QN2, mm.
    pub sigma_qn2_mm: f64,
    /// Admissible isolated-defect peak at QN1, mm.
    pub peak_qn1_mm: f64,
    /// Admissible isolated-defect peak at QN2, mm.
    pub peak_qn2_mm: f64,
}

impl QualityClass {
    /// UIC sigma (3-25 m) for a level, mm.
    pub fn sigma_mm(&self, q: Quality) -> f64 {
        match q {
            Quality::QN1 => self.sigma_qn1_mm,
            Quality::QN2 => self.sigma_qn2_mm,
        }
    }

    /// UIC isolated-defect peak eta_adm for a level, mm.
    pub fn peak_mm(&self, q: Quality) -> f64 {
        match q {
            Quality::QN1 => self.peak_qn1_mm,
            Quality::QN2 => self.peak_qn2_mm,
        }
    }
}

/// Track irregularity synthesis (eqs. 1-6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackConfig {
    /// ORE B176 PSD constant Omega_c, rad/m.
    pub omega_c_rad_per_m: f64,
    /// ORE B176 PSD constant Omega_r, rad/m.
    pub omega_r_rad_per_m: f64,
    /// Number of harmonic components N.
    pub components: usize,
    /// Shortest synthesised wavelength, m.
    pub wavelength_min_m: f64,
    /// Longest synthesised wavelength, m.
    pub wavelength_max_m: f64,
    /// Shortest wavelength of the band the UIC sigma refers to (Lambda_1), m.
    pub sigma_band_min_m: f64,
    /// Longest wavelength of the band the UIC sigma refers to (Lambda_2), m.
    pub sigma_band_max_m: f64,
    /// Fade-in length L_0 of eq. 6, m.
    pub fade_in_m: f64,
    /// Extra distance after the fade-in (and the wheelbase) before the RMS starts, m.
    pub transient_m: f64,
    /// Synthesised length L, m (the peak of eq. 5 is taken over it).
    pub length_m: f64,
    /// Amplitude scaling: `peak` (eq. 5) or `sigma` (eq. 3 alone).
    pub scaling: Scaling,
    /// Speed class rule: `vehicle` (class of `vehicle_top_speed_kmh`) or `run`.
    pub speed_class: SpeedClassRule,
    /// The vehicle's top speed, km/h; picks the class under the `vehicle` rule.
    pub vehicle_top_speed_kmh: f64,
    /// Factor on the track's amplitude targets (eta_adm under `peak`, the UIC sigma under
    /// `sigma` scaling): 1 is the UIC level; a calibrated campaign's equivalent track is
    /// another (`bogieval calibrate --params track.amplitude_scale`). RMS is linear in it.
    pub amplitude_scale: f64,
    /// The UIC 518 table, rows in increasing speed.
    pub quality_table: Vec<QualityClass>,
}

impl Default for TrackConfig {
    fn default() -> Self {
        let row = |v, s1, s2, p1, p2| QualityClass {
            max_speed_kmh: v,
            sigma_qn1_mm: s1,
            sigma_qn2_mm: s2,
            peak_qn1_mm: p1,
            peak_qn2_mm: p2,
        };
        TrackConfig {
            omega_c_rad_per_m: 0.8246,
            omega_r_rad_per_m: 0.0206,
            components: 300,
            wavelength_min_m: 3.0,
            wavelength_max_m: 120.0,
            sigma_band_min_m: 3.0,
            sigma_band_max_m: 25.0,
            fade_in_m: 100.0,
            transient_m: 50.0,
            length_m: 2000.0,
            scaling: Scaling::Peak,
            speed_class: SpeedClassRule::Vehicle,
            vehicle_top_speed_kmh: 140.0,
            amplitude_scale: 1.0,
            quality_table: vec![
                row(80.0, 2.3, 2.6, 12.0, 16.0),
                row(120.0, 1.8, 2.1, 8.0, 12.0),
                row(160.0, 1.4, 1.7, 6.0, 10.0),
                row(200.0, 1.2, 1.5, 5.0, 9.0),
                row(300.0, 1.0, 1.3, 4.0, 8.0),
            ],
        }
    }
}

impl TrackConfig {
    /// The UIC class that applies to a run at `run_speed_kmh` under the configured rule.
    /// Speeds above the last row use the last row.
    pub fn class_for(&self, run_speed_kmh: f64) -> &QualityClass {
        let v = match self.speed_class {
            SpeedClassRule::Vehicle => self.vehicle_top_speed_kmh,
            SpeedClassRule::Run => run_speed_kmh,
        };
        self.quality_table
            .iter()
            .find(|r| v <= r.max_speed_kmh)
            .or(self.quality_table.last())
            .expect("validated config has a non-empty quality table")
    }

    /// Human-readable name of a class ("120-160 km/h").
    pub fn class_label(&self, class: &QualityClass) -> String {
        let lo = self
            .quality_table
            .iter()
            .take_while(|r| r.max_speed_kmh < class.max_speed_kmh)
            .last()
            .map(|r| r.max_speed_kmh);
        match lo {
            Some(lo) => format!("{lo:.0}-{:.0} km/h", class.max_speed_kmh),
            None => format!("<= {:.0} km/h", class.max_speed_kmh),
        }
    }
}

/// Solver for the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Steady-state response per harmonic component (fast, exact for the LTI model).
    Freq,
    /// Exact discretisation (matrix exponential, first-order hold), time series.
    Exact,
    /// Classical fourth-order Runge-Kutta, time series (the paper's method).
    Rk4,
}

impl Method {
    /// Name as written in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Freq => "freq",
            Method::Exact => "exact",
            Method::Rk4 => "rk4",
        }
    }
}

/// How simulations are run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// Solver: `freq`, `exact` or `rk4`.
    pub method: Method,
    /// Track realisations per speed and quality level.
    pub realizations: usize,
    /// Seed of the first realisation; realisation r uses seed + r.
    pub seed: u64,
    /// Rate of the time series the time-domain solvers output, Hz.
    pub output_rate_hz: f64,
    /// Internal integration rate of the time-domain solvers, Hz (a multiple of the output rate).
    pub internal_rate_hz: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            method: Method::Freq,
            realizations: 100,
            seed: 0,
            output_rate_hz: 2048.0,
            internal_rate_hz: 16384.0,
        }
    }
}

/// Unit of the acceleration values in a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelUnit {
    /// Metres per second squared.
    #[serde(rename = "m/s2")]
    MetresPerSecond2,
    /// Standard gravity, 9.80665 m/s^2.
    #[serde(rename = "g")]
    G,
}

impl AccelUnit {
    /// Factor that turns a value in this unit into m/s^2.
    pub fn to_mps2(self) -> f64 {
        match self {
            AccelUnit::MetresPerSecond2 => 1.0,
            AccelUnit::G => 9.80665,
        }
    }
}

/// Where the channels are found in a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelsConfig {
    /// MCAP topic of the axle-box 1 acceleration.
    pub axle1_topic: String,
    /// MCAP topic of the axle-box 2 acceleration.
    pub axle2_topic: String,
    /// MCAP topic of the frame acceleration above axle 1.
    pub frame1_topic: String,
    /// MCAP topic of the frame acceleration above axle 2.
    pub frame2_topic: String,
    /// MCAP topic of the GPS speed.
    pub speed_topic: String,
    /// CSV header of the time column (s).
    pub time_column: String,
    /// CSV header of the axle-box 1 column.
    pub axle1_column: String,
    /// CSV header of the axle-box 2 column.
    pub axle2_column: String,
    /// CSV header of the frame-above-axle-1 column.
    pub frame1_column: String,
    /// CSV header of the frame-above-axle-2 column.
    pub frame2_column: String,
    /// CSV header of the speed column (km/h), sparse.
    pub speed_column: String,
    /// Unit of the acceleration values: `m/s2` or `g`.
    pub accel_unit: AccelUnit,
    /// Added to GPS times (separate GPS files) to put them on the recording's clock, s.
    pub gps_time_offset_s: f64,
    /// Sample rate, Hz, of a CSV file without a time column (rows `1 / rate_hz` s apart; the
    /// command-line `--rate` sets it). Unset: such a file needs a `Sample rate` line before its
    /// header. A file with a time column takes its rate from the times.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// CSV column holding each row's time step (the time since the previous row, as phone
    /// loggers write `dt_ms`), accumulated into the rows' times; it takes the place of a time
    /// column. Unset: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_step_column: Option<String>,
    /// Unit of `time_step_column`: `s` or `ms`. Unset: the column's own unit (units row or
    /// `dt [ms]`), else s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_step_unit: Option<String>,
    /// CSV column of the distance along the track of a recording sampled by distance (a
    /// track-recording car's row every 0.25 m): metres, or the `km+m` notation (`130+0663.25`
    /// = 130,663.25 m); with `distance_km_column` the metres within the km. The time comes from
    /// the distance and the speed column (each row's speed). Unset: the rows are timed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_column: Option<String>,
    /// CSV column of whole km, when the distance is a km column plus a metre column
    /// (`distance_column`). Unset: `distance_column` alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_km_column: Option<String>,
    /// The acceleration channels the recordings do not carry (`not_recorded = ["axle2",
    /// "frame2"]`, for a campaign that instrumented one axle-box and the frame above it):
    /// they are not looked for and not judged, and the reports name them. Empty: all four are
    /// recorded, except that under a custom map (a `[channels.<accel>]` table for some
    /// acceleration) a channel without a table whose default names are not in the file is
    /// taken as not recorded too, with a warning. At least one acceleration must remain.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
    /// Channel map of axle-box 1 (`[channels.axle1]`); overrides the shorthand keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axle1: Option<ChannelMap>,
    /// Channel map of axle-box 2 (`[channels.axle2]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axle2: Option<ChannelMap>,
    /// Channel map of the frame above axle 1 (`[channels.frame1]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame1: Option<ChannelMap>,
    /// Channel map of the frame above axle 2 (`[channels.frame2]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame2: Option<ChannelMap>,
    /// Channel map of the GPS speed (`[channels.speed]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<ChannelMap>,
}

/// One quantity bogieval reads from a recording: an acceleration channel or the speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// One of the four vertical accelerations.
    Accel(Channel),
    /// The GPS ground speed.
    Speed,
}

impl Quantity {
    /// The five quantities, accelerations in [`crate::CHANNELS`] order, then speed.
    pub const ALL: [Quantity; 5] = [
        Quantity::Accel(Channel::Axle1),
        Quantity::Accel(Channel::Axle2),
        Quantity::Accel(Channel::Frame1),
        Quantity::Accel(Channel::Frame2),
        Quantity::Speed,
    ];

    /// The name of its `[channels.<name>]` table (`axle1` ... `frame2`, `speed`).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Accel(c) => c.name(),
            Quantity::Speed => "speed",
        }
    }
}

/// Where one quantity is found in a recording, and how its values are turned into bogieval's
/// units. The same keys serve every format:
///
/// ```toml
/// [channels.axle1]
/// source = "/bogie/axlebox1/imu"    # MCAP topic, TDMS "group/channel", MDF4 channel, CSV column
/// field = "linear_acceleration.z"   # MCAP only: path inside the decoded message
/// unit = "g"                        # else the file's own unit metadata, else m/s^2 (km/h)
/// sign = -1                         # a sensor mounted upside down
/// ```
///
/// An acceleration may be the mean of several signals, sample by sample (the right and left
/// axle-box of one axle: the model is planar): `source = ["C1 right", "C1 left"]`, with
/// `sign` one number for all or a list with one per signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawChannelMap", into = "RawChannelMap")]
pub struct ChannelMap {
    /// The signal's name in the file: MCAP topic, TDMS `group/channel`, MDF4 channel name
    /// (`group/channel` where a name repeats), CSV column header.
    pub source: String,
    /// MCAP only: the path of the value inside the decoded message (`linear_acceleration.z`,
    /// `values`); an array field is a block of samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The unit of the values in the file (see [`crate::units`]): overrides the file's own
    /// unit metadata; without either, m/s^2 for accelerations and km/h for speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// +1, or -1 for a sensor mounted upside down (accelerations only); for a mean with a
    /// list of signs, 1.
    pub sign: f64,
    /// The signals a channel is the mean of, when `source` is a list (`source` is then the
    /// first); empty for one signal.
    pub mean_of: Vec<String>,
    /// One sign per signal of `mean_of`, when `sign` is a list; empty otherwise (`sign` then
    /// applies to every signal).
    pub signs: Vec<f64>,
}

/// A channel map as written: `source` and `sign` one value or a list.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannelMap {
    source: OneOrMany<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    field: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    unit: Option<String>,
    #[serde(default = "plus_one")]
    sign: OneOrMany<f64>,
}

/// One value, or a list of them.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
enum OneOrMany<T> {
    One(T),
    Many(Vec<T>),
}

fn plus_one() -> OneOrMany<f64> {
    OneOrMany::One(1.0)
}

impl From<RawChannelMap> for ChannelMap {
    fn from(r: RawChannelMap) -> ChannelMap {
        let (source, mean_of) = match r.source {
            OneOrMany::One(s) => (s, Vec::new()),
            // An empty list keeps an empty `source`, which validation refuses.
            OneOrMany::Many(v) => (v.first().cloned().unwrap_or_default(), v),
        };
        let (sign, signs) = match r.sign {
            OneOrMany::One(s) => (s, Vec::new()),
            OneOrMany::Many(v) => (1.0, v),
        };
        ChannelMap {
            source,
            field: r.field,
            unit: r.unit,
            sign,
            mean_of,
            signs,
        }
    }
}

impl From<ChannelMap> for RawChannelMap {
    fn from(m: ChannelMap) -> RawChannelMap {
        RawChannelMap {
            source: if m.mean_of.is_empty() {
                OneOrMany::One(m.source)
            } else {
                OneOrMany::Many(m.mean_of)
            },
            field: m.field,
            unit: m.unit,
            sign: if m.signs.is_empty() {
                OneOrMany::One(m.sign)
            } else {
                OneOrMany::Many(m.signs)
            },
        }
    }
}

impl ChannelsConfig {
    /// True when the config names `c` in `not_recorded`.
    pub fn is_not_recorded(&self, c: Channel) -> bool {
        self.not_recorded.contains(&c)
    }

    /// True when the config has a `[channels.<accel>]` table for some acceleration: a custom
    /// map, under which a channel without a table and without a signal of its default names
    /// is not recorded (see [`ChannelsConfig::not_recorded`]).
    pub fn is_custom_map(&self) -> bool {
        crate::CHANNELS
            .iter()
            .any(|&c| self.map(Quantity::Accel(c)).is_some())
    }

    /// The `[channels.<name>]` table of a quantity, if the config has one.
    pub fn map(&self, q: Quantity) -> Option<&ChannelMap> {
        match q {
            Quantity::Accel(Channel::Axle1) => self.axle1.as_ref(),
            Quantity::Accel(Channel::Axle2) => self.axle2.as_ref(),
            Quantity::Accel(Channel::Frame1) => self.frame1.as_ref(),
            Quantity::Accel(Channel::Frame2) => self.frame2.as_ref(),
            Quantity::Speed => self.speed.as_ref(),
        }
    }

    /// The `[channels.<name>]` table of a quantity, to set.
    pub fn map_mut(&mut self, q: Quantity) -> &mut Option<ChannelMap> {
        match q {
            Quantity::Accel(Channel::Axle1) => &mut self.axle1,
            Quantity::Accel(Channel::Axle2) => &mut self.axle2,
            Quantity::Accel(Channel::Frame1) => &mut self.frame1,
            Quantity::Accel(Channel::Frame2) => &mut self.frame2,
            Quantity::Speed => &mut self.speed,
        }
    }

    /// The shorthand MCAP topic key of a quantity (`axle1_topic`, ...).
    pub fn topic(&self, q: Quantity) -> &str {
        match q {
            Quantity::Accel(Channel::Axle1) => &self.axle1_topic,
            Quantity::Accel(Channel::Axle2) => &self.axle2_topic,
            Quantity::Accel(Channel::Frame1) => &self.frame1_topic,
            Quantity::Accel(Channel::Frame2) => &self.frame2_topic,
            Quantity::Speed => &self.speed_topic,
        }
    }

    /// The shorthand CSV column key of a quantity (`axle1_column`, ...).
    pub fn column(&self, q: Quantity) -> &str {
        match q {
            Quantity::Accel(Channel::Axle1) => &self.axle1_column,
            Quantity::Accel(Channel::Axle2) => &self.axle2_column,
            Quantity::Accel(Channel::Frame1) => &self.frame1_column,
            Quantity::Accel(Channel::Frame2) => &self.frame2_column,
            Quantity::Speed => &self.speed_column,
        }
    }
}

impl Default for ChannelsConfig {
    fn default() -> Self {
        ChannelsConfig {
            axle1_topic: "/accel/axle1".into(),
            axle2_topic: "/accel/axle2".into(),
            frame1_topic: "/accel/frame1".into(),
            frame2_topic: "/accel/frame2".into(),
            speed_topic: "/gps/speed".into(),
            time_column: "time_s".into(),
            axle1_column: "axle1".into(),
            axle2_column: "axle2".into(),
            frame1_column: "frame1".into(),
            frame2_column: "frame2".into(),
            speed_column: "speed_kmh".into(),
            accel_unit: AccelUnit::MetresPerSecond2,
            gps_time_offset_s: 0.0,
            rate_hz: None,
            time_step_column: None,
            time_step_unit: None,
            distance_column: None,
            distance_km_column: None,
            not_recorded: Vec::new(),
            axle1: None,
            axle2: None,
            frame1: None,
            frame2: None,
            speed: None,
        }
    }
}

/// Cutting recordings into constant-speed sequences (DESIGN section 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentationConfig {
    /// Length of one sequence, s.
    pub sequence_s: f64,
    /// Largest max - min of the speed over a sequence, km/h.
    pub speed_band_kmh: f64,
    /// Lowest mean speed of a sequence, km/h.
    pub min_speed_kmh: f64,
    /// A GPS gap longer than this breaks the speed track, s.
    pub max_gps_gap_s: f64,
    /// GPS speed changes steeper than this are impossible and dropped, m/s^2.
    pub max_speed_jump_mps2: f64,
    /// Sequences within this speed width form one group, km/h.
    pub group_width_kmh: f64,
    /// |a| at or above this counts as clipping, m/s^2 (the sensor's range).
    pub clip_level_mps2: f64,
    /// A channel that does not change for this long is a flat line (dead sensor), s.
    pub flat_line_s: f64,
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        SegmentationConfig {
            sequence_s: 20.0,
            speed_band_kmh: 2.0,
            min_speed_kmh: 30.0,
            max_gps_gap_s: 3.0,
            max_speed_jump_mps2: 2.0,
            group_width_kmh: 4.0,
            clip_level_mps2: 490.0,
            flat_line_s: 0.5,
        }
    }
}

/// Kind of band-pass filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    /// Butterworth high-pass + low-pass from biquad sections, forward and backward.
    Butterworth,
    /// Ideal band-pass by FFT (for comparison).
    Fft,
}

/// The band-pass applied before the RMS (DESIGN section 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterConfig {
    /// Filter kind: `butterworth` or `fft`.
    pub kind: FilterKind,
    /// Order of each of the high-pass and low-pass Butterworth filters (even).
    pub order: usize,
    /// Shortest track wavelength of the band, m (sets f_hi = V / lambda_min).
    pub wavelength_min_m: f64,
    /// Longest track wavelength of the band, m (sets f_lo = V / lambda_max).
    pub wavelength_max_m: f64,
    /// Surrounding data used on each side of a sequence so filter start-up stays out, s.
    pub margin_s: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            kind: FilterKind::Butterworth,
            order: 4,
            wavelength_min_m: 3.0,
            wavelength_max_m: 120.0,
            margin_s: 5.0,
        }
    }
}

/// How the verdict is reached (see the `bogieval-compare` crate for both rules in full).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VerdictRule {
    /// Each deviation with a 95 % interval from the predictive check; pass, fail or
    /// inconclusive (the default).
    Interval,
    /// The paper's: |deviation| within the threshold and (with `require_inside`) the
    /// simulation within the measured min..max; pass or fail.
    Paper,
}

impl VerdictRule {
    /// Name as written in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            VerdictRule::Interval => "interval",
            VerdictRule::Paper => "paper",
        }
    }
}

/// What the measured means' intervals assume about how the campaign's track varies (see
/// the `heterogeneity` module of `bogieval-compare`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackSpread {
    /// The default: the spread of the measured RMS between the campaign's blocks
    /// (recordings, and 2000 m sections within them) is compared with the model track's,
    /// and where it is larger the intervals widen by the excess (studentised by the
    /// replicates, so honest with few blocks; never narrower than the model's).
    Campaign,
    /// The model's own spread only: the intervals assume real track varies between
    /// recordings and along the line as the model's independent 2000 m sections do. The
    /// test of that assumption is still reported.
    Model,
}

impl TrackSpread {
    /// Name as written in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            TrackSpread::Campaign => "campaign",
            TrackSpread::Model => "model",
        }
    }
}

/// The comparison and the verdict (DESIGN section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComparisonConfig {
    /// The verdict rule: `interval` (default) or `paper`.
    pub rule: VerdictRule,
    /// Quality levels simulated for the comparison.
    pub qualities: Vec<Quality>,
    /// The level the verdict is taken against.
    pub reference_quality: Quality,
    /// Largest |deviation| of an axle-box channel for a pass, %.
    pub axle_threshold_pct: f64,
    /// Largest |deviation| of a frame channel for a pass, %.
    pub frame_threshold_pct: f64,
    /// Under the paper's rule: whether the simulation must also lie within the measured
    /// min..max.
    pub require_inside: bool,
    /// Fewest sequences a group needs to be judged.
    pub min_sequences: usize,
    /// Under the interval rule a check passes only when its 95 % interval lies within
    /// +-`rule_out_factor` x threshold: the campaign must rule out a deviation that large.
    pub rule_out_factor: f64,
    /// Replicated campaigns of the predictive check (the intervals' Monte Carlo size).
    pub replicates: usize,
    /// Model track realisations the predictive check draws its sections from.
    pub pool_tracks: usize,
    /// Whose track spread the intervals assume: `campaign` (the default: widened by the
    /// campaign's between-block spread where it exceeds the model's) or `model`.
    pub track_spread: TrackSpread,
    /// Thresholds of the deterministic route's verdict (`[comparison.deterministic]`).
    pub deterministic: DeterministicThresholds,
}

impl Default for ComparisonConfig {
    fn default() -> Self {
        ComparisonConfig {
            rule: VerdictRule::Interval,
            qualities: vec![Quality::QN1, Quality::QN2],
            reference_quality: Quality::QN2,
            axle_threshold_pct: 10.0,
            frame_threshold_pct: 20.0,
            require_inside: true,
            min_sequences: 3,
            rule_out_factor: 1.5,
            replicates: 4000,
            pool_tracks: 512,
            track_spread: TrackSpread::Campaign,
            deterministic: DeterministicThresholds::default(),
        }
    }
}

impl Config {
    /// Parse and validate a config from TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            message: validate::explain_toml_error(&e, text),
        })?;
        cfg.validate()
            .map_err(|e| validate::locate_invalid(e, text, origin))?;
        Ok(cfg)
    }

    /// Read, parse and validate a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Config::from_toml_str(&text, &path.display().to_string())
    }

    /// The default config, or the given file's.
    pub fn load_or_default(path: Option<&Path>) -> Result<Config, ConfigError> {
        match path {
            Some(p) => Config::load(p),
            None => Ok(Config::default()),
        }
    }

    /// The effective config as TOML (for reports and digests).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises to TOML")
    }

    /// SHA-256 of the effective config's TOML, hex: names the exact config in reports.
    pub fn digest(&self) -> String {
        use sha2::{Digest, Sha256};
        let h = Sha256::digest(self.to_toml().as_bytes());
        h.iter().map(|b| format!("{b:02x}")).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commented_default_file_equals_default() {
        let parsed = Config::from_toml_str(DEFAULT_TOML, "default.toml").unwrap();
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn effective_config_round_trips() {
        let c = Config::default();
        let back = Config::from_toml_str(&c.to_toml(), "roundtrip").unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn partial_file_takes_defaults() {
        let c = Config::from_toml_str("[vehicle]\nbogie_mass_kg = 3000.0\n", "t").unwrap();
        assert_eq!(c.vehicle.bogie_mass_kg, 3000.0);
        assert_eq!(c.vehicle.wheelset_mass_kg, 1400.0);
        assert_eq!(c.track, TrackConfig::default());
    }

    #[test]
    fn paper_class_is_120_to_160() {
        let t = TrackConfig::default();
        let c = t.class_for(117.0);
        assert_eq!((c.sigma_qn1_mm, c.peak_qn2_mm), (1.4, 10.0));
        assert_eq!(t.class_label(c), "120-160 km/h");
        let mut run = t.clone();
        run.speed_class = SpeedClassRule::Run;
        assert_eq!(run.class_for(117.0).peak_qn2_mm, 12.0);
        assert_eq!(run.class_for(80.0).peak_qn2_mm, 16.0);
        assert_eq!(run.class_for(350.0).peak_qn2_mm, 8.0);
    }

    #[test]
    fn quality_lists_parse() {
        assert_eq!(
            parse_quality_list("qn1, QN2,QN1").unwrap(),
            vec![Quality::QN1, Quality::QN2]
        );
        let e = parse_quality_list("QN3").unwrap_err().to_string();
        assert!(e.contains("QN3") && e.contains("QN1 or QN2"), "{e}");
    }
}
