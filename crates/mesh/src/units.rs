//! Length units of a mesh's coordinates.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The length unit of a mesh's coordinates.
///
/// Everything inside bodymark computes in the mesh's own units; [`Units::to_metres`] converts
/// lengths for reports. Serialised as `"m"`, `"cm"`, `"mm"`, `"in"` or `"unknown"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum Units {
    /// Metres.
    #[serde(rename = "m")]
    Metres,
    /// Centimetres.
    #[serde(rename = "cm")]
    Centimetres,
    /// Millimetres.
    #[serde(rename = "mm")]
    Millimetres,
    /// Inches.
    #[serde(rename = "in")]
    Inches,
    /// Not known.
    #[default]
    #[serde(rename = "unknown")]
    Unknown,
}

impl Units {
    /// Metres per unit, or `None` for [`Units::Unknown`].
    pub fn to_metres(self) -> Option<f64> {
        match self {
            Units::Metres => Some(1.0),
            Units::Centimetres => Some(0.01),
            Units::Millimetres => Some(0.001),
            Units::Inches => Some(0.0254),
            Units::Unknown => None,
        }
    }

    /// The short name used in files: `m`, `cm`, `mm`, `in`, `unknown`.
    pub fn as_str(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Centimetres => "cm",
            Units::Millimetres => "mm",
            Units::Inches => "in",
            Units::Unknown => "unknown",
        }
    }

    /// All known units (without `Unknown`).
    pub const KNOWN: [Units; 4] = [
        Units::Metres,
        Units::Centimetres,
        Units::Millimetres,
        Units::Inches,
    ];
}

impl fmt::Display for Units {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Units {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "metre" | "metres" | "meter" | "meters" => Ok(Units::Metres),
            "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => {
                Ok(Units::Centimetres)
            }
            "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => {
                Ok(Units::Millimetres)
            }
            "in" | "inch" | "inches" => Ok(Units::Inches),
            "unknown" | "" => Ok(Units::Unknown),
            other => Err(format!(
                "unknown unit '{other}': expected one of m, cm, mm, in, unknown"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_print_round_trip() {
        for u in Units::KNOWN.into_iter().chain([Units::Unknown]) {
            assert_eq!(u.as_str().parse::<Units>().unwrap(), u);
            let j = serde_json::to_string(&u).unwrap();
            assert_eq!(j, format!("\"{}\"", u.as_str()));
        }
        assert!("furlong".parse::<Units>().is_err());
        assert_eq!(Units::Millimetres.to_metres(), Some(0.001));
    }
}
