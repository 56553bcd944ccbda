//! `[simulated]`: how another model's simulation files name their signals (`validate
//! --simulated-runs DIR`, and the deterministic `--simulated FILE`). The table's `channels`
//! has exactly the keys of `[channels]` (the same type: shorthand keys and
//! `[simulated.channels.<q>]` maps with `source`, `field`, `unit`, `sign`), read by the same
//! readers; `speed_kmh` is the constant speed of runs whose files hold no speed signal, and
//! `chainage` names axle 1's chainage signal in a simulation over a measured run. Without the
//! table a simulation file is read with `[channels]`.

use super::ChannelsConfig;
use super::validate::ConfigError;
use serde::{Deserialize, Serialize};

/// Slowest and fastest constant speed a run may be given, km/h (a typo guard: 0.1 km/h
/// is no test run, and no rail vehicle runs at 1000 km/h).
pub const SIMULATED_SPEED_RANGE_KMH: (f64, f64) = (1.0, 600.0);

/// The map of a simulation file (`[simulated]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SimulatedConfig {
    /// Where the four accelerations (and the speed) are in a simulation file: the keys of
    /// `[channels]`, with its defaults.
    pub channels: ChannelsConfig,
    /// Speed of a run whose file has no speed signal, km/h (a run is simulated at one constant
    /// speed). Unset: every run must carry a speed signal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Name of the signal holding axle 1's chainage, m, in a simulation over a measured run
    /// (`--simulated FILE`). Unset: the simulation's time is the recording's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chainage: Option<String>,
}

impl SimulatedConfig {
    /// Check the table; errors name the key under `simulated.`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // The channel map is checked by the very checks of `[channels]`, on a config that
        // differs from the default in its channels only, with the key moved under `simulated.`.
        let probe = super::Config {
            channels: self.channels.clone(),
            ..super::Config::default()
        };
        probe.validate().map_err(|e| match e {
            ConfigError::Invalid {
                key,
                value,
                expected,
            } => ConfigError::Invalid {
                key: format!("simulated.{key}"),
                value,
                expected,
            },
            other => other,
        })?;
        if let Some(v) = self.speed_kmh {
            let (lo, hi) = SIMULATED_SPEED_RANGE_KMH;
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(ConfigError::Invalid {
                    key: "simulated.speed_kmh".into(),
                    value: v.to_string(),
                    expected: format!("a speed from {lo} to {hi} km/h"),
                });
            }
        }
        if let Some(c) = &self.chainage
            && c.trim().is_empty()
        {
            return Err(ConfigError::Invalid {
                key: "simulated.chainage".into(),
                value: "\"\"".into(),
                expected: "the name of axle 1's chainage signal (or leave the key out)".into(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{AccelUnit, Config, DEFAULT_TOML};

    /// The commented `[simulated]` block of the default file, uncommented, parses; the default
    /// config has no such table (so its digest is unchanged).
    #[test]
    fn the_documented_block_parses_and_round_trips() {
        let start = DEFAULT_TOML.find("# [simulated]").expect("documented");
        let block: String = DEFAULT_TOML[start..]
            .lines()
            .take_while(|l| l.starts_with('#'))
            .filter_map(|l| l.strip_prefix("# "))
            .filter(|l| l.starts_with('[') || l.contains(" = "))
            .map(|l| format!("{}\n", l.split(" #").next().unwrap_or(l)))
            .collect();
        let c = Config::from_toml_str(&block, "doc").unwrap();
        let s = c.simulated.clone().expect("a table");
        assert_eq!(s.speed_kmh, Some(117.0));
        assert_eq!(s.chainage.as_deref(), Some("Distance [m]"));
        assert_eq!(s.channels.time_column, "Time [s]");
        let a1 = s.channels.axle1.as_ref().expect("axle1 map");
        assert_eq!(a1.source, "$Y_AXLEBOX_1_ACC_Z");
        assert_eq!(a1.unit.as_deref(), Some("g"));
        // The shorthand keys left out take [channels]' defaults.
        assert_eq!(s.channels.accel_unit, AccelUnit::MetresPerSecond2);
        let back = Config::from_toml_str(&c.to_toml(), "back").unwrap();
        assert_eq!(back, c);
        assert!(Config::default().simulated.is_none());
        assert!(!Config::default().to_toml().contains("[simulated"));
    }

    #[test]
    fn bad_values_are_refused_with_the_key() {
        for (text, key) in [
            ("[simulated]\nspeed_kmh = 0.0\n", "simulated.speed_kmh"),
            ("[simulated]\nspeed_kmh = 1e9\n", "simulated.speed_kmh"),
            ("[simulated]\nchainage = \" \"\n", "simulated.chainage"),
            (
                "[simulated.channels]\ntime_column = \"\"\n",
                "simulated.channels.time_column",
            ),
            (
                "[simulated.channels.axle1]\nsource = \"a\"\nunit = \"furlong\"\n",
                "simulated.channels.axle1.unit",
            ),
        ] {
            let e = Config::from_toml_str(text, "t").unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
        assert!(Config::from_toml_str("[simulated]\nspeeds = 3\n", "t").is_err());
    }
}
