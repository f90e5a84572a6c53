//! The crate's error type: bad input, named by field.

use std::path::PathBuf;

use thiserror::Error;

/// A number as messages show it: Rust's shortest round-trip digits, in exponent form
/// at 1e16 and beyond or below 1e-5 in magnitude, so that `1e300` reads `1e300`, not
/// 301 digits (plain `{}` of an `f64` never uses an exponent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_finite() && x != 0.0 && !(1e-5..1e16).contains(&x.abs()) {
            std::fmt::LowerExp::fmt(&x, f)
        } else {
            std::fmt::Display::fmt(&x, f)
        }
    }
}

/// A parameter that fails validation, with the path of the field that holds it.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid `{field}` = {value}: {reason}")]
pub struct ParamError {
    /// Where the value sits, e.g. `class[1].accel_bound` or `--planner-speed`.
    pub field: String,
    /// The offending value, as the user wrote it (or `missing`).
    pub value: String,
    /// What is wrong and how to fix it.
    pub reason: String,
}

impl ParamError {
    pub(crate) fn new(field: &str, value: impl ToString, reason: impl Into<String>) -> Self {
        Self {
            field: field.to_owned(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Errors of the design crate: all of them are bad input (exit code 2 in the CLI).
///
/// Outcomes such as "no gains satisfy (9)" are not errors: see
/// [`NoDesign`](crate::NoDesign) and [`Verdict`](crate::Verdict).
#[derive(Debug, Error)]
pub enum DesignError {
    /// A value failed validation.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A configuration file could not be read.
    #[error("cannot read `{path}`: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error: in the message, not `source()`, so that a printed chain
        /// shows it once.
        error: std::io::Error,
    },
    /// A configuration file is not valid TOML for a team.
    #[error("`{path}` is not a valid team file: {message}")]
    Parse {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
}

#[cfg(test)]
mod tests {
    use super::Shown;

    #[test]
    fn numbers_show_in_exponent_form_only_at_extreme_magnitudes() {
        let shown = |x: f64| Shown(x).to_string();
        assert_eq!(shown(5.0), "5");
        assert_eq!(shown(0.1), "0.1");
        assert_eq!(shown(-12.5), "-12.5");
        assert_eq!(shown(123456789012345.0), "123456789012345");
        assert_eq!(shown(1e16), "1e16");
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(-2.5e-300), "-2.5e-300");
        assert_eq!(shown(0.00001), "0.00001");
        assert_eq!(shown(1e-6), "1e-6");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
        // Width and precision pass through.
        assert_eq!(format!("{:>6}", Shown(2.5)), "   2.5");
        assert_eq!(format!("{:.2}", Shown(1e300)), "1.00e300");
    }
}
