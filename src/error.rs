//! One typed error for the whole core.
//!
//! Every fallible function of the library returns [`Result<T>`]. The variants name the problem
//! precisely enough to be shown to a user as they are (the CLI prints `Display`; the browser glue
//! converts the error once into a JavaScript exception with the same text).

use std::fmt;

/// Everything that can go wrong in altfuse's core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter is outside its valid range (e.g. a variance ≤ 0, dt ≤ 0, a NaN).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as it appears in the JSON (e.g. `filter.gpsVar[0]`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// What the valid range is.
        reason: String,
    },
    /// An input quantity is outside the range a model is defined for.
    #[error("{quantity} = {value} is out of range: {range}")]
    OutOfRange {
        /// What was out of range (e.g. `geopotential altitude (m)`).
        quantity: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, in words.
        range: String,
    },
    /// A covariance or innovation variance is not positive definite, so the step cannot proceed.
    #[error("numerical failure: {0}")]
    NotPositiveDefinite(String),
    /// A numerical result came out non-finite (NaN or ±∞); the run is stopped rather than
    /// producing silent NaN.
    #[error("numerical failure: {0} became non-finite")]
    NonFinite(String),
    /// The temperature-compensation calibration table cannot determine the coefficients.
    #[error("calibration: {0}")]
    Calibration(String),
    /// The parameter JSON could not be read.
    #[error("parameters: {0}")]
    Params(String),
    /// A flight log holds no height measurement at all (the fusion names the files).
    #[error("nothing to fuse: {0}")]
    NothingToFuse(String),
    /// A plot could not be drawn (backend failure or an empty range).
    #[error("plot: {0}")]
    Plot(String),
    /// An input table (CSV) is malformed; names the source, line and column where known.
    #[error("{0}")]
    Input(InputError),
}

/// Where in an input file a problem is, and what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file name (or `<stdin>`, `<upload>`).
    pub source: String,
    /// 1-based line number, when known.
    pub line: Option<u64>,
    /// The column's header name, when known.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ", line {line}")?;
        }
        if let Some(col) = &self.column {
            write!(f, ", column `{col}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn param(
        name: impl Into<String>,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// Shorthand for an [`Error::Input`] error.
    pub fn input(
        source: impl Into<String>,
        line: Option<u64>,
        column: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        Error::Input(InputError {
            source: source.into(),
            line,
            column: column.map(str::to_owned),
            message: message.into(),
        })
    }
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and strictly positive; names it otherwise.
pub(crate) fn check_positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::param(
            name,
            value,
            "must be a finite number greater than 0",
        ))
    }
}

/// Checks that `value` is finite; names it otherwise.
pub(crate) fn check_finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::param(name, value, "must be a finite number"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_error_names_file_line_and_column() {
        let e = Error::input("log.csv", Some(12), Some("Alt"), "not a number: `abc`");
        assert_eq!(
            e.to_string(),
            "log.csv, line 12, column `Alt`: not a number: `abc`"
        );
    }

    #[test]
    fn checks_reject_nan_zero_and_negative() {
        assert!(check_positive("x", 0.0).is_err());
        assert!(check_positive("x", -1.0).is_err());
        assert!(check_positive("x", f64::NAN).is_err());
        assert!(check_positive("x", f64::INFINITY).is_err());
        assert_eq!(check_positive("x", 2.5), Ok(2.5));
        assert!(check_finite("x", f64::NEG_INFINITY).is_err());
        let msg = check_positive("filter.baroVar", -3.0)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("filter.baroVar") && msg.contains("-3"),
            "{msg}"
        );
    }
}
