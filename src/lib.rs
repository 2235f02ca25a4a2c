//! # eppo — entropic proximal policy optimization with α-divergences
//!
//! Policy updates penalised by an α-divergence (Belousov & Peters, "Entropic
//! Regularization of Markov Decision Processes", Entropy 2019): α moves the
//! update from ε-greedy (α → −∞) through KL (α = 1) and Pearson χ² (α = 2) to
//! ε-elimination (α → +∞); η is the temperature.
//!
//! The folders, from the foundations up: each builds on those above it, and
//! the two foundations use each other (`numerics` reports `core`'s errors,
//! `core`'s solvers use `numerics`' fastmath; the range table also names the
//! MDP size limit of `tabular`):
//!
//! * [`core`]: `f_α`, its conjugate and `D_α(p‖q)` ([`core::divergence`]), the
//!   normaliser λ every update shares ([`core::lambda`]), why a solver stopped,
//!   the error type and the one table of accepted ranges;
//! * [`numerics`]: table-driven `exp`, `ln`, `sin_cos` with the same bits on
//!   every target, seeded random streams, dense linear algebra;
//! * [`bandit`]: the bandit improvement (§5.1, Fig. 1) and the regret
//!   experiment (Figs. 2, 3) with the field's baselines beside the α learner;
//! * [`tabular`]: MDPs, the paper's environments, one policy-iteration step
//!   (eq. 6) with its dual and primal solvers, exact and sampled policy iteration;
//! * [`approx`]: Algorithm 1 with function approximation (LQR, the pendulum);
//! * [`experiment`]: one settings type per experiment, the paper's presets, the
//!   catalog the page reads, and sweeps (the parallel runs are [`core::parallel`]).
//!
//! The maths is pure Rust with no JS or CLI dependency: the `eppo` binary
//! (crates/cli) and the wasm boundary (crates/wasm) are crates of their own.
//!
//! # Quick start
//!
//! One bandit improvement at α = ½ (§5.1): arms worth more than λ gain
//! probability, and the new policy stays close to the uniform one in `D_½`.
//!
//! ```
//! use eppo::bandit::{improve, uniform};
//! use eppo::core::divergence::divergence;
//!
//! let q = [1.0, 0.5, 0.0];
//! let pi0 = uniform(3);
//! let step = improve(&pi0, &q, 0.5, 1.0)?;
//! assert!((step.policy.iter().sum::<f64>() - 1.0).abs() < 1e-12);
//! assert!(step.policy[0] > pi0[0] && step.policy[2] < pi0[2]);
//! let d = divergence(0.5, &step.policy, &pi0)?;
//! assert!(d > 0.0);
//! # Ok::<(), eppo::Error>(())
//! ```
#![forbid(unsafe_code)]
#![deny(clippy::float_cmp)]
// The platforms' exp, ln, sin... differ in the last bit between native and
// wasm: the library uses `fastmath` (clippy.toml lists them).
#![deny(clippy::disallowed_methods)]
#![warn(missing_docs)]

pub mod approx;
pub mod bandit;
#[cfg(feature = "bench")]
pub mod bench;
pub mod core;
pub mod experiment;
pub mod numerics;
pub mod tabular;

pub use crate::core::error::Error;
