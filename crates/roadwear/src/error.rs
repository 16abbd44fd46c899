//! The library's one error type.

/// Everything the library can refuse, with the values that broke it.
#[non_exhaustive]
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter outside its valid range.
    #[error("invalid `{name}`: got {value}, expected {expected}")]
    InvalidParameter {
        /// The parameter's name as the user writes it (TOML key or flag).
        name: String,
        /// What was given.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// A road profile that cannot be used as it is.
    #[error("invalid profile: {reason}")]
    InvalidProfile {
        /// What is wrong with it.
        reason: String,
    },
    /// The vehicle tips over statically: its roll stiffness is below the overturning moment gradient.
    #[error(
        "vehicle unstable in roll: total roll stiffness {roll_stiffness_nm_per_rad:.0} N·m/rad is below m_s·g·(h−h1) = {required_nm_per_rad:.0} N·m/rad"
    )]
    UnstableRoll {
        /// Combined suspension, bar and tyre roll stiffness, N·m/rad.
        roll_stiffness_nm_per_rad: f64,
        /// The overturning gradient it must exceed, N·m/rad.
        required_nm_per_rad: f64,
    },
    /// A run that cannot be carried out or blew up: the vehicle cannot start on the
    /// road, a force or deflection grew past a physical bound, a criterion came out
    /// non-finite. The input was well-formed; the run says why it has no answer.
    #[error("run failed: {reason}")]
    RunFailed {
        /// What happened, where.
        reason: String,
    },
    /// A numerical failure (singular matrix, non-finite state).
    #[error("numerical failure: {reason}")]
    Numerical {
        /// What failed.
        reason: String,
    },
}

/// Shorthand for results carrying [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::InvalidParameter`] from displayable parts.
    pub fn param(name: &str, value: impl std::fmt::Display, expected: &str) -> Self {
        Error::InvalidParameter {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// An [`Error::RunFailed`].
    pub fn run_failed(reason: impl Into<String>) -> Self {
        Error::RunFailed {
            reason: reason.into(),
        }
    }

    /// An [`Error::InvalidProfile`].
    pub fn profile(reason: impl Into<String>) -> Self {
        Error::InvalidProfile {
            reason: reason.into(),
        }
    }
}
