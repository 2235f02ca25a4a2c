//! Bandit policy improvement (paper §5.1, Figure 1).
//!
//! `π(a) = π₀(a) f*'_+((Q(a) − λ)/η)` with λ fixed by `Σ π = 1`: the maximiser
//! of `E_π[Q] − η D_α(π‖π₀)` over the simplex. Arms with `π₀(a) = 0` stay at 0.

#![deny(clippy::float_cmp)]

pub mod baselines;
pub mod learner;
pub mod regret;

use crate::core::error::{check_distribution, check_finite_vec, check_same_len, Error};
use crate::core::lambda;
use crate::core::ranges;
use crate::core::termination::Termination;

/// One improvement step.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Update {
    /// The new policy π.
    pub policy: Vec<f64>,
    /// The normalising multiplier λ.
    pub lambda: f64,
    /// The dual value `η Σ π₀ f*_+((Q − λ)/η) + λ`, equal to
    /// `E_π[Q] − η D_α(π‖π₀)` at the optimum (strong duality).
    pub dual: f64,
    /// How the λ solve ended; only [`Termination::Converged`] certifies `policy`.
    pub termination: Termination,
}

/// The uniform policy over `k` arms.
pub fn uniform(k: usize) -> Vec<f64> {
    vec![1.0 / k as f64; k]
}

fn check_inputs(pi0: &[f64], q: &[f64], alpha: f64, eta: f64) -> Result<(), Error> {
    ranges::ALPHA.check(alpha)?;
    ranges::SOLVE_ETA.check(eta)?;
    check_vectors(pi0, q)
}

/// `q` non-empty and finite, `pi0` a distribution of the same length.
pub(crate) fn check_vectors(pi0: &[f64], q: &[f64]) -> Result<(), Error> {
    check_finite_vec("q", q)?;
    check_distribution("pi0", pi0)?;
    check_same_len("pi0", pi0, "q", q)
}

/// Writes the improved policy into `out` without validation; `pi0` must sum to 1.
pub(crate) fn improve_into(
    pi0: &[f64],
    q: &[f64],
    alpha: f64,
    eta: f64,
    out: &mut [f64],
) -> lambda::Lambda {
    lambda::solve(pi0, q, alpha, eta, out)
}

/// The policy improvement step from `pi0` with values `q`; the result says
/// how the λ solve ended ([`Update::termination`]), the caller decides what a
/// step that did not converge means (none is known for accepted input; the
/// property tests look for one).
///
/// # Errors
/// α outside [`ranges::ALPHA`], η outside [`ranges::SOLVE_ETA`], `q` empty or
/// non-finite, `pi0` not a distribution or of another length than `q`.
///
/// # Examples
/// ```
/// let u = eppo::bandit::improve(&[0.5, 0.5], &[1.0, 0.0], 1.0, 1.0).unwrap();
/// let e = 1f64.exp();
/// assert!(u.termination.converged());
/// assert!((u.policy[0] - e / (e + 1.0)).abs() < 1e-15);
/// ```
pub fn improve(pi0: &[f64], q: &[f64], alpha: f64, eta: f64) -> Result<Update, Error> {
    check_inputs(pi0, q, alpha, eta)?;
    Ok(step(pi0, q, alpha, eta))
}

/// [`improve`] on inputs already checked.
pub(crate) fn step(pi0: &[f64], q: &[f64], alpha: f64, eta: f64) -> Update {
    let total: f64 = pi0.iter().sum();
    let base: Vec<f64> = pi0.iter().map(|p| p / total).collect();
    let mut policy = vec![0.0; q.len()];
    let l = improve_into(&base, q, alpha, eta, &mut policy);
    Update {
        policy,
        lambda: l.lambda,
        dual: l.dual,
        termination: l.termination,
    }
}

/// Policies `[π₀, π₁, …, π_N]` and the multipliers `[λ₁, …, λ_N]` of the steps.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Trajectory {
    /// `π₀, π₁, …, π_N`.
    pub policies: Vec<Vec<f64>>,
    /// The λ of each step (N values).
    pub lambdas: Vec<f64>,
    /// [`Termination::Converged`] if every step's λ solve converged; else the
    /// first step's that did not, where the trajectory stops (its policy left out).
    pub termination: Termination,
}

/// `iterations` improvement steps with fixed `q` and η, from `pi0` (uniform
/// when `None`), stopping at the first step whose λ solve does not converge.
///
/// # Errors
/// As [`improve`], and `iterations` outside [`ranges::BANDIT_ITERATIONS`].
pub fn iterate(
    pi0: Option<&[f64]>,
    q: &[f64],
    alpha: f64,
    eta: f64,
    iterations: usize,
) -> Result<Trajectory, Error> {
    ranges::BANDIT_ITERATIONS.check(iterations)?;
    let start = pi0.map_or_else(|| uniform(q.len()), <[f64]>::to_vec);
    check_inputs(&start, q, alpha, eta)?;
    Ok(steps(start, q, alpha, eta, iterations))
}

/// [`iterate`] from `start` on inputs already checked.
pub(crate) fn steps(
    start: Vec<f64>,
    q: &[f64],
    alpha: f64,
    eta: f64,
    iterations: usize,
) -> Trajectory {
    let total: f64 = start.iter().sum();
    let mut current: Vec<f64> = start.iter().map(|p| p / total).collect();
    let mut policies = Vec::with_capacity(iterations + 1);
    let mut lambdas = Vec::with_capacity(iterations);
    let mut termination = Termination::Converged;
    policies.push(start);
    for _ in 0..iterations {
        let mut next = vec![0.0; q.len()];
        let l = improve_into(&current, q, alpha, eta, &mut next);
        if !l.termination.converged() {
            termination = l.termination;
            break;
        }
        lambdas.push(l.lambda);
        current.clone_from(&next);
        policies.push(next);
    }
    Trajectory {
        policies,
        lambdas,
        termination,
    }
}

/// The shape of a policy, read from its probabilities alone (the shapes of
/// the paper's Fig. 1, Sec. 5.1: large negative α gives ε-greedy policies,
/// large positive α ε-elimination policies, small α weighs by value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// One arm holds at least [`DETERMINISTIC`] of the mass: converged, or nearly.
    NearlyDeterministic,
    /// One arm dominates; the others share nearly equal small mass.
    EpsilonGreedy,
    /// Some arms are exactly 0; the survivors share nearly equal mass.
    EpsilonElimination,
    /// Probabilities follow the values: neither of the above.
    ValueWeighted,
    /// All arms equal (e.g. the uniform start).
    Uniform,
}

impl Regime {
    /// A label for people.
    pub fn label(self) -> &'static str {
        match self {
            Regime::NearlyDeterministic => "nearly deterministic",
            Regime::EpsilonGreedy => "ε-greedy-like",
            Regime::EpsilonElimination => "ε-elimination-like",
            Regime::ValueWeighted => "value-weighted",
            Regime::Uniform => "uniform",
        }
    }
}

/// One arm with at least this probability: nearly deterministic.
pub const DETERMINISTIC: f64 = 0.99;
/// ε-elimination: the middle survivors' spread `(max − min)` is within this
/// fraction of their largest.
const SURVIVOR_SPREAD: f64 = 0.25;
/// ε-greedy: the dominant arm is at least this multiple of the next ...
const GREEDY_LEAD: f64 = 1.5;
/// ... the other arms' spread is within this fraction of the dominant arm ...
const GREEDY_SPREAD: f64 = 0.1;
/// ... and they span less than this ratio (one decade: "nearly equal" on the
/// log scale on which the α < 1 weights separate arms).
const GREEDY_RATIO: f64 = 10.0;
/// All arms within this relative spread: uniform.
const UNIFORM_SPREAD: f64 = 0.01;

/// Classifies a policy by shape, in this order:
/// - nearly deterministic if one arm holds ≥ [`DETERMINISTIC`];
/// - ε-elimination if some arms are exactly 0 and the survivors are nearly
///   equal (spread ≤ 25% of their largest), leaving out the largest survivor
///   (which, at the end, may pull ahead: α ≥ 1 spends long deciding between the
///   two best arms) and the smallest (which may be on its way out: elimination
///   is one by one);
/// - uniform if all arms are within 1%;
/// - ε-greedy if no arm is 0, the largest is ≥ 1.5 × the next, and the rest
///   are nearly equal: spread ≤ 10% of the largest and ratio max/min ≤ 10;
/// - value-weighted otherwise.
pub fn regime(policy: &[f64]) -> Regime {
    let range = |v: &[f64]| {
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        (min, max)
    };
    let mut sorted: Vec<f64> = policy.iter().copied().filter(|&p| p > 0.0).collect();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let Some(&top) = sorted.first() else {
        return Regime::ValueWeighted;
    };
    if top >= DETERMINISTIC {
        return Regime::NearlyDeterministic;
    }
    if sorted.len() < policy.len() {
        let middle = if sorted.len() > 2 {
            &sorted[1..sorted.len() - 1]
        } else {
            &[]
        };
        let (min, max) = range(middle);
        if middle.is_empty() || max - min <= SURVIVOR_SPREAD * max {
            return Regime::EpsilonElimination;
        }
        return Regime::ValueWeighted;
    }
    let (min, max) = range(&sorted);
    if max - min <= UNIFORM_SPREAD * max {
        return Regime::Uniform;
    }
    if sorted.len() >= 3 && top >= GREEDY_LEAD * sorted[1] {
        let (min, max) = range(&sorted[1..]);
        if max - min <= GREEDY_SPREAD * top && max <= GREEDY_RATIO * min {
            return Regime::EpsilonGreedy;
        }
    }
    Regime::ValueWeighted
}
