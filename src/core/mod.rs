//! The update's core: the α-divergence, the normaliser λ, why a solver stopped,
//! the crate's error, and the one table of accepted ranges.

pub mod divergence;
pub mod error;
pub mod lambda;
pub mod ranges;
pub mod termination;
