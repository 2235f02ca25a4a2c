//! # eppo — entropic proximal policy optimization with α-divergences
//!
//! Policy updates penalised by an α-divergence (Belousov & Peters, "Entropic
//! Regularization of Markov Decision Processes", Entropy 2019): α moves the
//! update from ε-greedy (α → −∞) through KL (α = 1) and Pearson χ² (α = 2) to
//! ε-elimination (α → +∞); η is the temperature.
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
//! * [`approx`]: Algorithm 1 with function approximation (features, critic, actors, LQR, pendulum);
//! * [`fastmath`]: table-driven `exp`, `ln`, `ln_1p`, `exp_m1` and `sin_cos`, the same bits on every target;
//! * [`termination`]: why a solver stopped;
//! * [`parallel`]: independent runs over threads, merged in run order;
//! * [`sweep`]: grids of settings as JSON Lines, split into shards;
//! * [`ranges`]: the one table of accepted ranges and work budgets;
//! * [`settings`]: one typed settings struct per experiment, shared by the CLI,
//!   the wasm boundary, the figures and the benchmarks, and its [`settings::catalog`].
//!
//! The maths is pure Rust; only the `wasm` module (built for wasm32) touches JS.
//! The figures (plotting) live in the `eppo` binary, not in this library.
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
pub mod divergence;
pub mod dual;
pub mod envs;
pub mod error;
pub mod fastmath;
pub mod lambda;
pub mod linalg;
pub mod mdp;
pub mod parallel;
pub mod policy_iteration;
pub mod primal;
pub mod ranges;
pub mod regret;
pub mod sampling;
pub mod settings;
pub mod sweep;
pub mod termination;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::Error;
