//! Portable numerics: table-driven transcendentals with the same bits on every
//! target, seeded random streams, and dense linear algebra.

pub mod fastmath;
pub mod linalg;
pub mod random;
