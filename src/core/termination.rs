//! Why an iterative solver stopped, kept as data (argmin's `TerminationReason`)
//! so that no result can stop early without saying so.

use serde::{Deserialize, Serialize};

/// How a solve ended. Only [`Termination::Converged`] certifies a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The tolerance was reached.
    Converged,
    /// The iteration cap was reached before the tolerance.
    IterationCap,
    /// No step along the search direction decreased the objective.
    LineSearchFailed,
    /// A value became NaN or infinite.
    NotFinite,
    /// The caller cancelled the computation.
    Cancelled,
}

impl Termination {
    /// Whether the result is certified.
    pub fn converged(self) -> bool {
        self == Termination::Converged
    }
}
