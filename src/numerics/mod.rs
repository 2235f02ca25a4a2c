//! Portable numerics: table-driven transcendentals with the same bits on every
//! target, seeded random streams, and dense linear algebra.
//!
//! Public: [`fastmath`] (callers that must match the library's bits) and
//! [`random`] (the seeded streams experiments and tests draw from); the
//! linear algebra is the crate's own.

pub mod fastmath;
pub(crate) mod illinois;
pub(crate) mod linalg;
pub mod random;
