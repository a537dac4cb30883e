//! Errors of the simulator crate.

use thiserror::Error;

/// A configuration or input value that is outside what the simulator accepts.
///
/// Every variant names the offending field, so that the CLI, the Python bindings and any other
/// front end can report exactly what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A numeric value outside its documented range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Dotted name of the field, e.g. `a2` (a CPG parameter) or `terrain.density`.
        field: String,
        /// The value that was given.
        value: f64,
        /// Human-readable allowed range, e.g. `[0.01, 0.15]`.
        allowed: String,
    },
    /// A value that is not a finite number (NaN or infinite).
    #[error("{field} must be a finite number, got {value}")]
    NotFinite {
        /// Dotted name of the field.
        field: String,
        /// The value that was given.
        value: f64,
    },
    /// Any other invalid value (wrong length, unknown name, inconsistent settings).
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted name of the field.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

impl ConfigError {
    /// Checks that `value` is finite and within `[lo, hi]`.
    pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if !value.is_finite() {
            return Err(ConfigError::NotFinite {
                field: field.to_string(),
                value,
            });
        }
        if value < lo || value > hi {
            return Err(ConfigError::OutOfRange {
                field: field.to_string(),
                value,
                allowed: format!("[{lo}, {hi}]"),
            });
        }
        Ok(())
    }

    /// The same error with its field inside `prefix` (`waypoints` becomes `task.waypoints`).
    pub fn within(self, prefix: &str) -> ConfigError {
        let at = |f: String| format!("{prefix}.{f}");
        match self {
            ConfigError::OutOfRange {
                field,
                value,
                allowed,
            } => ConfigError::OutOfRange {
                field: at(field),
                value,
                allowed,
            },
            ConfigError::NotFinite { field, value } => ConfigError::NotFinite {
                field: at(field),
                value,
            },
            ConfigError::Invalid { field, message } => ConfigError::Invalid {
                field: at(field),
                message,
            },
        }
    }

    /// Builds an [`ConfigError::Invalid`] error.
    pub fn invalid(field: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            field: field.to_string(),
            message: message.into(),
        }
    }
}
