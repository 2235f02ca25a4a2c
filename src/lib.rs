//! # eppo — entropic proximal policy optimization with α-divergences
//!
//! Policy updates penalised by an α-divergence (Belousov & Peters, "Entropic
//! Regularization of Markov Decision Processes", Entropy 2019): α moves the
//! update from ε-greedy (α → −∞) through KL (α = 1) and Pearson χ² (α = 2) to
//! ε-elimination (α → +∞); η is the step size.
//!
//! * [`divergence`]: `f_α`, its derivatives and conjugate, `D_α(p‖q)`;
//! * [`lambda`]: the normalising multiplier λ shared by all updates;
//! * [`bandit`]: the bandit policy improvement and its iteration;
//! * [`regret`]: the paper's regret experiment and UCB1;
//! * [`mdp`]: tabular MDPs, long-run distributions, gains, the optimal gain;
//! * [`envs`]: the paper's chain, cliffwalking and frozenlake, and grid worlds;
//! * [`dual`]: one policy-iteration step's problem (eq. 6) and its certificates;
//! * [`primal`]: its interior-point Newton solve in the weights ρ/ρ₀;
//! * [`policy_iteration`]: exact and sampled policy iteration with temperature control;
//! * [`sampling`]: seeded portable randomness; [`linalg`]: dense solves;
//! * [`termination`]: why a solver stopped;
//! * `figures` (native only): the paper's figures as SVG.
//!
//! The maths is pure Rust; only the `wasm` module (built for wasm32) touches JS.

pub mod bandit;
#[cfg(feature = "bench")]
pub mod bench;
pub mod divergence;
pub mod dual;
pub mod envs;
pub mod error;
#[cfg(not(target_arch = "wasm32"))]
pub mod figures;
pub mod lambda;
pub mod linalg;
pub mod mdp;
pub mod policy_iteration;
pub mod primal;
pub mod regret;
pub mod sampling;
pub mod termination;

#[cfg(target_arch = "wasm32")]
mod wasm;

pub use error::Error;
