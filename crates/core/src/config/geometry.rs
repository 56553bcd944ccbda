//! `[geometry]`: how a track geometry file names its columns, for files in the layout a
//! recording car exports (a km and a metre column, left and right rails, flag columns,
//! headers in the local language and encoding). Without the table the reader takes
//! `chainage_m` and `level_mm` (or `level_left_mm` and `level_right_mm`), UTF-8.

use serde::{Deserialize, Serialize};

/// The column map of a track geometry file (`[geometry]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryMap {
    /// Header of the chainage column, m (with `km`, the metres within the kilometre).
    pub chainage: String,
    /// Header of a kilometre column added to `chainage` (km x 1000 m + m), if the file
    /// splits the chainage in two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub km: Option<String>,
    /// Header of the level column, or of the two rails' columns (then averaged).
    pub level: LevelColumnNames,
    /// Unit of the level columns.
    #[serde(default)]
    pub unit: LevelUnit,
    /// Text encoding of the file.
    #[serde(default)]
    pub encoding: TextEncoding,
}

/// One level column, or two averaged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LevelColumnNames {
    /// One column.
    One(String),
    /// Several columns (exactly two are accepted: left and right rail).
    Many(Vec<String>),
}

impl LevelColumnNames {
    /// The names, in order.
    pub fn names(&self) -> Vec<&str> {
        match self {
            LevelColumnNames::One(s) => vec![s.as_str()],
            LevelColumnNames::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

/// Unit of a geometry file's level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum LevelUnit {
    /// Millimetres (EN 13848 exports).
    #[default]
    #[serde(rename = "mm")]
    Mm,
    /// Metres.
    #[serde(rename = "m")]
    M,
}

impl LevelUnit {
    /// Millimetres per unit.
    pub fn to_mm(self) -> f64 {
        match self {
            LevelUnit::Mm => 1.0,
            LevelUnit::M => 1000.0,
        }
    }

    /// The unit's name as the config spells it.
    pub fn name(self) -> &'static str {
        match self {
            LevelUnit::Mm => "mm",
            LevelUnit::M => "m",
        }
    }
}

/// Text encoding of a geometry file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum TextEncoding {
    /// UTF-8 (a byte-order mark is skipped).
    #[default]
    #[serde(rename = "utf-8")]
    Utf8,
    /// GBK (Chinese exports), as the WHATWG Encoding Standard defines it.
    #[serde(rename = "gbk")]
    Gbk,
    /// Windows-1252 (Western European exports).
    #[serde(rename = "windows-1252")]
    Windows1252,
    /// UTF-16, little-endian unless a byte-order mark says big-endian.
    #[serde(rename = "utf-16")]
    Utf16,
}

impl TextEncoding {
    /// The encoding's name as the config spells it.
    pub fn name(self) -> &'static str {
        match self {
            TextEncoding::Utf8 => "utf-8",
            TextEncoding::Gbk => "gbk",
            TextEncoding::Windows1252 => "windows-1252",
            TextEncoding::Utf16 => "utf-16",
        }
    }
}

impl GeometryMap {
    /// Check the map: names not empty, one or two level columns, no column named twice.
    pub fn validate(&self) -> Result<(), super::ConfigError> {
        let bad = |key: &str, value: String, expected: &str| super::ConfigError::Invalid {
            key: format!("geometry.{key}"),
            value,
            expected: expected.to_string(),
        };
        if self.chainage.trim().is_empty() {
            return Err(bad(
                "chainage",
                "\"\"".into(),
                "the header of the chainage column (m), e.g. \"chainage_m\"",
            ));
        }
        if let Some(km) = &self.km
            && km.trim().is_empty()
        {
            return Err(bad(
                "km",
                "\"\"".into(),
                "the header of a kilometre column, or leave the key out",
            ));
        }
        let levels = self.level.names();
        if !(1..=2).contains(&levels.len()) || levels.iter().any(|n| n.trim().is_empty()) {
            return Err(bad(
                "level",
                format!("{levels:?}"),
                "one column header, or two (left and right rail, averaged)",
            ));
        }
        let mut all = vec![self.chainage.as_str()];
        all.extend(self.km.as_deref());
        all.extend(levels.iter().copied());
        for (i, a) in all.iter().enumerate() {
            if all[..i].iter().any(|b| b.trim() == a.trim()) {
                return Err(bad(
                    "level",
                    format!("{a:?}"),
                    "a different column for each of chainage, km and level",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Config, DEFAULT_TOML};
    use super::*;

    /// The commented `[geometry]` block of the default file, uncommented, is a valid map with
    /// every key; the default config has none (so its digest is unchanged).
    #[test]
    fn the_documented_block_parses_and_round_trips() {
        let start = DEFAULT_TOML.find("# [geometry]").expect("documented");
        let block: String = DEFAULT_TOML[start..]
            .lines()
            .filter_map(|l| l.strip_prefix("# "))
            .filter(|l| l.starts_with('[') || l.contains(" = "))
            .map(|l| format!("{l}\n"))
            .collect();
        let c = Config::from_toml_str(&block, "doc").unwrap();
        let g = c.geometry.clone().expect("a map");
        assert_eq!(g.chainage, "chainage_m");
        assert_eq!(g.km.as_deref(), Some("km"));
        assert_eq!(g.level.names(), vec!["level_mm"]);
        assert_eq!((g.unit, g.encoding), (LevelUnit::Mm, TextEncoding::Utf8));
        let back = Config::from_toml_str(&c.to_toml(), "back").unwrap();
        assert_eq!(back, c);
        assert!(Config::default().geometry.is_none());
        assert!(!Config::default().to_toml().contains("[geometry]"));
    }

    #[test]
    fn bad_maps_are_refused_with_the_key() {
        let t = "[geometry]\nchainage = \"Meters\"\nkm = \"里程\"\nlevel = [\"左高程(mm)\", \"右高程(mm)\"]\nunit = \"m\"\nencoding = \"gbk\"\n";
        let g = Config::from_toml_str(t, "ok").unwrap().geometry.unwrap();
        assert_eq!(g.level.names().len(), 2);
        assert_eq!((g.unit, g.encoding), (LevelUnit::M, TextEncoding::Gbk));
        for (text, key) in [
            (
                "[geometry]\nchainage = \"c\"\nlevel = [\"a\", \"b\", \"d\"]\n",
                "geometry.level",
            ),
            (
                "[geometry]\nchainage = \"\"\nlevel = \"a\"\n",
                "geometry.chainage",
            ),
            (
                "[geometry]\nchainage = \"c\"\nlevel = \"c\"\n",
                "geometry.level",
            ),
        ] {
            let e = Config::from_toml_str(text, "t").unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
        for text in [
            "[geometry]\nchainage = \"c\"\nlevel = \"a\"\nencoding = \"latin1\"\n",
            "[geometry]\nchainage = \"c\"\nlevel = \"a\"\nunit = \"cm\"\n",
            "[geometry]\nlevel = \"a\"\n",
        ] {
            assert!(Config::from_toml_str(text, "t").is_err(), "{text}");
        }
    }
}
