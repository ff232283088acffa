//! Errors for misuse and bad input.
//!
//! Numerical outcomes (no stabilizing Riccati solution, a zero on the unit circle) are not
//! errors: they are status values returned by the solvers ([`crate::riccati::DareFailure`],
//! [`crate::control::inverse::InverseFailure`]). An [`enum@Error`] means the input itself is wrong.

use thiserror::Error;

/// Why the library did not answer, one variant per failure family: a value it cannot use, a
/// request over a documented limit, or a valid request whose computation has no answer.
/// Read any of them through [`Error::field`], [`Error::value`] and [`Error::reason`]; match
/// the variant for the family (more may come: the enum is `non_exhaustive`).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A named parameter has a value the model cannot use.
    #[error("invalid value {value} for `{field}`: {reason}")]
    InvalidParameter {
        /// Path of the parameter, e.g. `vehicle.mass` or `fins.f_b`.
        field: String,
        /// The offending value, formatted for people.
        value: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// Values each of which is fine, asking together for more work or memory than one of the
    /// documented limits of [`crate::sizing`] allows (fewer points or samples, or a split
    /// into shards, would do).
    #[error("invalid value {value} for `{field}`: {reason}")]
    TooLarge {
        /// The parameter named as the one to reduce, e.g. `samples` or `duration`.
        field: String,
        /// Its value, formatted for people.
        value: String,
        /// The work it asks for and the limit.
        reason: String,
    },
    /// A valid request whose computation has no answer: the design it builds on (the nominal
    /// LQR gain, the Kalman filter) has no stabilizing solution. Not a bad value: the same
    /// request at another design point may have one.
    #[error("{design}: {reason}")]
    NoSolution {
        /// The design point, e.g. `f = 2 Hz, d_cg = 0.4 m`.
        design: String,
        /// What has no solution, and the solver's status.
        reason: String,
    },
    /// Writing what a computation hands out as it goes (a sweep's records) failed.
    #[error("the output could not be written: {reason}")]
    Output {
        /// The writer's error.
        reason: String,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            field: field.into(),
            value: shown(value),
            reason: reason.into(),
        }
    }
}

impl Error {
    /// Shorthand for [`Error::TooLarge`]: `field` is the parameter to reduce.
    pub(crate) fn too_large(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::TooLarge {
            field: field.into(),
            value: shown(value),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::NoSolution`] at `design`.
    pub(crate) fn no_solution(design: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::NoSolution {
            design: design.into(),
            reason: reason.into(),
        }
    }

    /// The path of the parameter at fault, e.g. `vehicle.mass`; `design` for
    /// [`Error::NoSolution`].
    pub fn field(&self) -> &str {
        match self {
            Error::InvalidParameter { field, .. } | Error::TooLarge { field, .. } => field,
            Error::NoSolution { .. } => "design",
            Error::Output { .. } => "output",
        }
    }

    /// The offending value, formatted for people (the design point for
    /// [`Error::NoSolution`]).
    pub fn value(&self) -> &str {
        match self {
            Error::InvalidParameter { value, .. } | Error::TooLarge { value, .. } => value,
            Error::NoSolution { design, .. } => design,
            Error::Output { .. } => "",
        }
    }

    /// Why the value is rejected, or what has no solution.
    pub fn reason(&self) -> &str {
        match self {
            Error::InvalidParameter { reason, .. }
            | Error::TooLarge { reason, .. }
            | Error::NoSolution { reason, .. }
            | Error::Output { reason } => reason,
        }
    }

    /// The same error with its field inside `prefix` (`noise.sway_force_n` within
    /// `feedback` is `feedback.noise.sway_force_n`); a [`Error::NoSolution`] unchanged.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Error::InvalidParameter {
                field,
                value,
                reason,
            } => Error::InvalidParameter {
                field: format!("{prefix}.{field}"),
                value,
                reason,
            },
            Error::TooLarge {
                field,
                value,
                reason,
            } => Error::TooLarge {
                field: format!("{prefix}.{field}"),
                value,
                reason,
            },
            other => other,
        }
    }
}

/// A value for a message: printable, and short (a number printed in full can run to hundreds
/// of digits, a text to any length).
fn shown(value: impl ToString) -> String {
    let value = printable(&value.to_string());
    match value.parse::<f64>() {
        Ok(x) if value.len() > 24 => format_value(x),
        _ if value.chars().count() > 60 => {
            format!(
                "{}… ({} characters)",
                value.chars().take(40).collect::<String>(),
                value.chars().count()
            )
        }
        _ => value,
    }
}

/// Result alias for the library.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite, naming `field` otherwise.
pub fn check_finite(field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(field, value, "must be a finite number"))
    }
}

/// Checks that `value` is finite and strictly positive, naming `field` otherwise.
pub fn check_positive(field: &str, value: f64) -> Result<()> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, value, "must be positive"))
    }
}

/// A number for an error message: plain when moderate, in exponent form when very large or
/// very small (so 1e308 prints as `1e308`, not as 309 digits).
pub fn format_value(value: f64) -> String {
    let a = value.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// Text for a one-line message: control characters (newlines, NUL, escape sequences) are
/// written as escapes (`\n`, `\u{0}`), so a value from a file or an option cannot break the
/// line or drive the terminal.
pub fn printable(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
