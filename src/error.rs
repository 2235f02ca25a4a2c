//! The one error type of the crate: every public entry point validates its
//! input and says which parameter is wrong and what it may be.

use std::fmt;

/// Why a computation was refused.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A scalar parameter is NaN, infinite or outside its range.
    Parameter {
        /// The parameter, as the user spells it.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it may be (from the range table of [`crate::ranges`]).
        allowed: &'static str,
    },
    /// A vector is empty, has a non-finite entry, or has the wrong length.
    Vector {
        /// The vector, as the user spells it.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A probability vector does not sum to 1 or has a negative entry.
    NotDistribution {
        /// The vector, as the user spells it.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A name (environment, mode, learner, setting) that is not one of the known ones.
    UnknownName {
        /// What kind of name ("environment", "mode", "setting").
        kind: &'static str,
        /// The name given, printable (control characters escaped).
        name: String,
        /// The names accepted.
        expected: String,
    },
    /// An accepted-looking input whose work or output exceeds a documented budget
    /// ([`crate::ranges::BUDGETS`]), refused before anything is allocated.
    Budget {
        /// The budget's name, e.g. "bandit-run output".
        name: &'static str,
        /// The product that was computed, e.g. "arms × (iterations + 1)".
        product: &'static str,
        /// Its value for this input.
        value: u64,
        /// The limit.
        limit: u64,
    },
    /// A settings object (JSON or JS) that does not have the expected shape.
    Settings(String),
    /// The caller cancelled the run (a progress callback returned `false`).
    Cancelled,
    /// A progress callback failed (threw); the run was stopped.
    Callback(String),
    /// An MDP row or field is malformed.
    Mdp(String),
    /// A numerical method did not reach its tolerance.
    NoConvergence(String),
    /// Writing a file or drawing a figure failed.
    Output(String),
    /// A result is finite but exceeds `f64::MAX`; `ln_value` is its natural
    /// logarithm (a true infinity is returned as `+∞`, not as this error).
    Overflow {
        /// What overflowed.
        quantity: &'static str,
        /// Its natural logarithm.
        ln_value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parameter {
                name,
                value,
                allowed,
            } => write!(
                f,
                "{name} = {value} is not allowed: {name} must be {allowed}"
            ),
            Error::Vector { name, reason } => write!(f, "{name}: {reason}"),
            Error::NotDistribution { name, reason } => {
                write!(f, "{name} is not a probability distribution: {reason}")
            }
            Error::UnknownName {
                kind,
                name,
                expected,
            } => write!(f, "unknown {kind} '{name}': expected {expected}"),
            Error::Budget {
                name,
                product,
                value,
                limit,
            } => write!(
                f,
                "{name} too large: {product} = {value} exceeds the limit of {limit}; lower one of them"
            ),
            Error::Settings(msg) => write!(f, "invalid settings: {msg}"),
            Error::Cancelled => write!(f, "cancelled"),
            Error::Callback(msg) => write!(f, "the progress callback failed: {msg}"),
            Error::Mdp(msg) => write!(f, "invalid MDP: {msg}"),
            Error::NoConvergence(msg) => write!(f, "no convergence: {msg}"),
            Error::Output(msg) => write!(f, "output failed: {msg}"),
            Error::Overflow { quantity, ln_value } => write!(
                f,
                "{quantity} is finite but too large for a double: about 1e{:.0}",
                ln_value / std::f64::consts::LN_10
            ),
        }
    }
}

impl std::error::Error for Error {}

/// Checks that `value` is finite and lies in `[lo, hi]`.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<f64, Error> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::Parameter {
            name,
            value,
            allowed,
        })
    }
}

/// Checks a non-empty vector of finite numbers.
pub(crate) fn check_finite_vec(name: &'static str, v: &[f64]) -> Result<(), Error> {
    if v.is_empty() {
        return Err(Error::Vector {
            name,
            reason: "must not be empty".into(),
        });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::Vector {
            name,
            reason: format!("entry {i} is {}, entries must be finite", v[i]),
        });
    }
    Ok(())
}

/// Tolerance on `|Σp − 1|` for a vector to count as a distribution.
pub const DISTRIBUTION_TOL: f64 = 1e-9;

/// Checks a probability vector: finite, non-negative, summing to 1.
pub(crate) fn check_distribution(name: &'static str, p: &[f64]) -> Result<(), Error> {
    check_finite_vec(name, p)?;
    if let Some(i) = p.iter().position(|&x| x < 0.0) {
        return Err(Error::NotDistribution {
            name,
            reason: format!("entry {i} is {} < 0", p[i]),
        });
    }
    let s: f64 = p.iter().sum();
    if (s - 1.0).abs() > DISTRIBUTION_TOL {
        return Err(Error::NotDistribution {
            name,
            reason: format!("entries sum to {s}, not 1"),
        });
    }
    Ok(())
}

/// The α domain of the maths functions (`divergence`, `bandit::improve`). The
/// experiments accept the narrower [`crate::ranges::ALPHA`].
pub const ALPHA_MAX: f64 = 1000.0;
/// The lower end of the η domain of the maths functions; also the floor of
/// decaying schedules. The experiments accept the narrower [`crate::ranges::ETA`].
pub const ETA_MIN: f64 = 1e-9;
/// The upper end of the η domain of the maths functions.
pub const ETA_MAX: f64 = 1e9;

pub(crate) fn check_alpha(alpha: f64) -> Result<f64, Error> {
    check_range(
        "alpha",
        alpha,
        -ALPHA_MAX,
        ALPHA_MAX,
        "finite, in [-1000, 1000]",
    )
}

pub(crate) fn check_eta(eta: f64) -> Result<f64, Error> {
    check_range("eta", eta, ETA_MIN, ETA_MAX, "finite, in [1e-9, 1e9]")
}
