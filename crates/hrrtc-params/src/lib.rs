//! The planner's tunable parameters, each one type with one range check.
//!
//! A parameter reaches hrrtc from four places: a command-line flag, a TOML
//! file, the protocol's `set_params`, and code that builds the core's
//! settings. Each of them turns a plain number into one of these types with
//! [`Alpha::new`] (or `FromStr`, or serde), so a range is written and checked
//! once, here, and a value of the type is in range wherever it goes. The
//! wire keeps plain numbers (PROTOCOL.md section 10); the protocol's
//! validation calls the same constructors and reports their error under its
//! own error code.
//!
//! This crate sits below every other hrrtc crate and depends on none.

use std::fmt;
use std::str::FromStr;

/// Why a number is not a value of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{name} must be a finite number, got {value}")]
    NotFinite { name: &'static str, value: f64 },
    #[error("{name} must lie in [{min}, {max}], got {value}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// A flag or file value that is not a number at all; clap and the TOML
    /// reader show the text beside this message, so it is not repeated.
    #[error("{name} must be a number")]
    NotANumber { name: &'static str },
}

/// A real parameter with a closed range: the newtype, its range, its one
/// check, and its conversions for flags (`FromStr`), files and the wire
/// (serde, as a plain number).
macro_rules! bounded {
    ($(#[$doc:meta])* $ty:ident, $name:literal, $min:expr, $max:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, PartialOrd, serde::Serialize, serde::Deserialize)]
        #[serde(try_from = "f64", into = "f64")]
        pub struct $ty(f64);

        impl $ty {
            /// The name of the parameter, as flags, files and the protocol
            /// spell it.
            pub const NAME: &'static str = $name;
            /// The closed range of its values.
            pub const RANGE: (f64, f64) = ($min, $max);
            /// The one range check of this parameter.
            pub fn new(value: f64) -> Result<$ty, ParamError> {
                let (min, max) = Self::RANGE;
                if !value.is_finite() {
                    Err(ParamError::NotFinite { name: $name, value })
                } else if (min..=max).contains(&value) {
                    Ok($ty(value))
                } else {
                    Err(ParamError::OutOfRange { name: $name, value, min, max })
                }
            }

            pub fn get(self) -> f64 {
                self.0
            }
        }

        impl TryFrom<f64> for $ty {
            type Error = ParamError;
            fn try_from(value: f64) -> Result<Self, ParamError> {
                $ty::new(value)
            }
        }

        impl From<$ty> for f64 {
            fn from(v: $ty) -> f64 {
                v.0
            }
        }

        impl FromStr for $ty {
            type Err = ParamError;
            fn from_str(s: &str) -> Result<Self, ParamError> {
                let value = s
                    .trim()
                    .parse::<f64>()
                    .map_err(|_| ParamError::NotANumber { name: $name })?;
                $ty::new(value)
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                fmt::Display::fmt(&self.0, f)
            }
        }
    };
}

bounded!(
    /// α, the authority-sharing parameter of Algorithm 2 (paper, section
    /// III): outside contact, the probability that an iteration is a machine
    /// (random) one. α = 1 is BiRRT; α = 0 takes only the operator's
    /// configurations.
    Alpha,
    "alpha",
    0.0,
    1.0
);

bounded!(
    /// The ellipse's area per newton of ‖f_u‖ (m²/N; paper, section II-C:
    /// "the surface of 𝓔 is made proportional to the force"). Wide, but
    /// inside what the planner's single-precision geometry represents.
    /// The core's default is in `hrrtc_core::contact::EllipseParams`.
    EllipseGain,
    "ellipse_gain",
    1e-9,
    1e3
);

bounded!(
    /// The ellipse's smallest area (m²); 0 lets a zero force give a point.
    EllipseMinArea,
    "ellipse_min_area",
    0.0,
    1e6
);

bounded!(
    /// The ellipse's largest area (m²).
    EllipseMaxArea,
    "ellipse_max_area",
    1e-12,
    1e6
);

impl Default for Alpha {
    fn default() -> Self {
        Alpha::DEFAULT
    }
}

impl Alpha {
    /// The default α, 0.1: the value the daemon, the demo and the claims
    /// of docs/RESULTS.md use.
    pub const DEFAULT: Alpha = Alpha(0.1);

    /// Algorithm 2, line 7: a draw a ~ U(0, 1) is a machine iteration when
    /// a ≤ α.
    pub fn is_machine(self, a: f64) -> bool {
        a <= self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_takes_its_closed_range_and_nothing_else() {
        for a in [0.0, 0.1, 0.5, 1.0] {
            assert_eq!(Alpha::new(a).unwrap().get(), a);
        }
        for a in [-1e-12, 1.0 + 1e-12, -1.0, 2.0] {
            assert!(matches!(
                Alpha::new(a),
                Err(ParamError::OutOfRange { name: "alpha", .. })
            ));
        }
        for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                Alpha::new(a),
                Err(ParamError::NotFinite { name: "alpha", .. })
            ));
        }
    }

    #[test]
    fn flags_files_and_the_wire_use_the_same_check() {
        assert_eq!("0.25".parse::<Alpha>().unwrap().get(), 0.25);
        assert!(matches!(
            "1.5".parse::<Alpha>(),
            Err(ParamError::OutOfRange { .. })
        ));
        assert_eq!(
            "abc".parse::<Alpha>(),
            Err(ParamError::NotANumber { name: "alpha" })
        );
        let a: Alpha = serde_json::from_str("0.75").unwrap();
        assert_eq!(a.get(), 0.75);
        assert!(serde_json::from_str::<Alpha>("1.01").is_err());
        assert_eq!(serde_json::to_string(&a).unwrap(), "0.75");
    }

    #[test]
    fn the_machine_draw_is_a_at_most_alpha() {
        let a = Alpha::new(0.3).unwrap();
        assert!(a.is_machine(0.3) && a.is_machine(0.0) && !a.is_machine(0.300001));
        assert!(!Alpha::new(0.0).unwrap().is_machine(1e-300));
        assert!(Alpha::new(1.0).unwrap().is_machine(1.0));
    }

    #[test]
    fn the_ellipse_ranges_are_the_protocols() {
        assert!(EllipseGain::new(0.0).is_err());
        assert!(EllipseMinArea::new(0.0).is_ok());
        assert!(EllipseMaxArea::new(0.0).is_err());
    }
}
