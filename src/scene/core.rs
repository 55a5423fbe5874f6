//! Honeycomb cores as datasheets name them: `CELL-FOIL` in inches (`1/8-.001`) or in mm.
//!
//! A core's cell size `D` is the distance across the hexagon's flats and its foil `t` the
//! thickness of one sheet; the hexagon's side is `s = D / sqrt(3)`. Real expanded cores
//! have doubled walls along the ribbon (L) direction, so their relative density is
//! `8 / (3 sqrt 3) t / s = 1.5396 t / s` (Gibson & Ashby, physics.md section 1).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// One inch, m.
pub const INCH: f64 = 0.0254;

/// Relative density of a regular hexagonal core with doubled ribbon walls, per t/s.
pub const RELATIVE_DENSITY_PER_T_OVER_S: f64 = 1.539_600_717_839_002; // 8 / (3 sqrt 3)

/// A honeycomb core's cell and foil.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Core {
    /// Cell size across flats D, m.
    pub cell: f64,
    /// Single foil thickness t, m.
    pub foil: f64,
}

/// Why a core string or size was refused; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    /// The string is not `CELL-FOIL`.
    #[error("core '{0}': expected CELL-FOIL such as 1/8-.001 (inches) or 3.2-0.025mm")]
    Syntax(String),
    /// One of the two numbers could not be read.
    #[error("core '{text}': cannot read the {field} size '{part}'")]
    Number {
        /// The whole string.
        text: String,
        /// `cell` or `foil`.
        field: &'static str,
        /// The part that failed.
        part: String,
    },
    /// A size is zero, negative or not finite.
    #[error("{field} must be positive and finite, got {value} m")]
    NotPositive {
        /// `cell` or `foil`.
        field: &'static str,
        /// The value, m.
        value: f64,
    },
    /// The foil is too thick for the cell.
    #[error("foil ({foil} m) must be much thinner than the cell side ({side} m)")]
    TooThick {
        /// Foil thickness, m.
        foil: f64,
        /// Hexagon side, m.
        side: f64,
    },
}

fn number(text: &str, field: &'static str, part: &str) -> Result<f64, CoreError> {
    let err = || CoreError::Number {
        text: text.into(),
        field,
        part: part.into(),
    };
    let part_t = part.trim();
    if part_t.is_empty() {
        return Err(err());
    }
    if let Some((a, b)) = part_t.split_once('/') {
        let a: f64 = a.trim().parse().map_err(|_| err())?;
        let b: f64 = b.trim().parse().map_err(|_| err())?;
        if b == 0.0 {
            return Err(err());
        }
        Ok(a / b)
    } else {
        part_t.parse().map_err(|_| err())
    }
}

impl Core {
    /// A core from D and t in metres, checked.
    pub fn new(cell: f64, foil: f64) -> Result<Self, CoreError> {
        let c = Self { cell, foil };
        c.validate()?;
        Ok(c)
    }

    /// A core from D and t in millimetres, checked.
    pub fn from_mm(cell_mm: f64, foil_mm: f64) -> Result<Self, CoreError> {
        Self::new(cell_mm * 1e-3, foil_mm * 1e-3)
    }

    /// Checks both sizes are positive and the foil thinner than a fifth of the side.
    pub fn validate(&self) -> Result<(), CoreError> {
        for (field, value) in [("cell", self.cell), ("foil", self.foil)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(CoreError::NotPositive { field, value });
            }
        }
        if self.foil > 0.2 * self.side() {
            return Err(CoreError::TooThick {
                foil: self.foil,
                side: self.side(),
            });
        }
        Ok(())
    }

    /// Hexagon side s = D / sqrt(3), m.
    pub fn side(&self) -> f64 {
        self.cell / 3f64.sqrt()
    }

    /// Relative density rho*/rho_s = 1.5396 t/s of the core with doubled ribbon walls.
    pub fn relative_density(&self) -> f64 {
        RELATIVE_DENSITY_PER_T_OVER_S * self.foil / self.side()
    }

    /// Wierzbicki's mean crush stress 16.56 sigma_0 (t/D)^(5/3), Pa, for flow stress `sigma0` (Pa).
    pub fn wierzbicki_plateau(&self, sigma0: f64) -> f64 {
        16.56 * sigma0 * (self.foil / self.cell).powf(5.0 / 3.0)
    }

    /// The datasheet name in inches, such as `1/8-.001` (cell as a fraction where it is one).
    pub fn name(&self) -> String {
        let c = self.cell / INCH;
        let f = self.foil / INCH;
        let mut cell = format!("{c:.4}");
        for den in [2u32, 4, 8, 16, 32, 64] {
            let num = c * den as f64;
            if (num - num.round()).abs() < 1e-6 && num.round() >= 1.0 {
                let (mut a, mut b) = (num.round() as u32, den);
                while a % 2 == 0 && b % 2 == 0 {
                    a /= 2;
                    b /= 2;
                }
                cell = if b == 1 {
                    format!("{a}")
                } else {
                    format!("{a}/{b}")
                };
                break;
            }
        }
        let foil = format!("{f:.4}");
        let foil = foil.trim_end_matches('0');
        let foil = foil.strip_prefix('0').unwrap_or(foil);
        format!("{cell}-{foil}")
    }
}

impl FromStr for Core {
    type Err = CoreError;

    /// Parses `CELL-FOIL`: inches by default (`1/8-.001`, `0.125-0.001`), millimetres with a
    /// trailing `mm` (`3.2-0.025mm`). Each number may be a fraction `a/b`.
    fn from_str(text: &str) -> Result<Self, CoreError> {
        let t = text.trim();
        let (body, scale) = match t.strip_suffix("mm") {
            Some(b) => (b, 1e-3),
            None => (t.strip_suffix("in").unwrap_or(t), INCH),
        };
        if let Some(rest) = body.strip_prefix('-') {
            return Err(CoreError::NotPositive {
                field: "cell",
                value: -number(text, "cell", rest.split('-').next().unwrap_or("")).unwrap_or(0.0)
                    * scale,
            });
        }
        let parts: Vec<&str> = body.split('-').collect();
        if parts.len() == 3 && parts[1].trim().is_empty() {
            // CELL--FOIL: a negative foil.
            let f = number(text, "foil", parts[2])?;
            return Err(CoreError::NotPositive {
                field: "foil",
                value: -f * scale,
            });
        }
        if parts.len() != 2 {
            return Err(CoreError::Syntax(text.into()));
        }
        let cell = number(text, "cell", parts[0])? * scale;
        let foil = number(text, "foil", parts[1])? * scale;
        Core::new(cell, foil)
    }
}

impl fmt::Display for Core {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (D {:.3} mm, t {:.4} mm)",
            self.name(),
            self.cell * 1e3,
            self.foil * 1e3
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_datasheet_names() {
        let c: Core = "1/8-.001".parse().unwrap();
        assert!((c.cell - 3.175e-3).abs() < 1e-12);
        assert!((c.foil - 2.54e-5).abs() < 1e-12);
        assert_eq!(c.name(), "1/8-.001");
        let c: Core = "3/16-.0007".parse().unwrap();
        assert_eq!(c.name(), "3/16-.0007");
        let c: Core = "3.2-0.025mm".parse().unwrap();
        assert!((c.cell - 3.2e-3).abs() < 1e-12 && (c.foil - 2.5e-5).abs() < 1e-12);
        // Relative density of 1/8-.001: 1.54 * 0.0254 / 1.833 = 0.0213.
        let c: Core = "1/8-.001".parse().unwrap();
        assert!((c.relative_density() - 0.02133).abs() < 1e-4);
    }

    #[test]
    fn refuses_bad_cores_naming_the_field() {
        let e = "1/8".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("CELL-FOIL"), "{e}");
        let e = "1/8-abc".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("foil"), "{e}");
        let e = "x-.001".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("cell"), "{e}");
        let e = "-1/8-.001".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("cell must be positive"), "{e}");
        let e = "1/8--.001".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("foil must be positive"), "{e}");
        let e = "0-.001".parse::<Core>().unwrap_err().to_string();
        assert!(e.contains("cell must be positive"), "{e}");
        assert!(Core::from_mm(3.0, 1.0).is_err());
    }
}
