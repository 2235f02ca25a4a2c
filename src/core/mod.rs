//! The update's core: the α-divergence, the normaliser λ, why a solver stopped,
//! the crate's error, the one table of accepted ranges, the temperature η per iteration, and how many-run
//! experiments execute (threads, observer, cancel flag).

pub mod divergence;
pub mod error;
pub mod lambda;
pub mod parallel;
pub(crate) mod primal;
pub mod ranges;
pub mod temperature;
pub mod termination;
