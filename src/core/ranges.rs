//! The one table of what every experiment accepts: the range of each
//! parameter and the budgets that bound the work and the output of an
//! accepted input. [`crate::experiment`] checks settings against it, the CLI's
//! help and the page's sliders read it (the page through `catalog()`).
//!
//! ## How the old disagreements were resolved
//! * α: `[−100, 100]` everywhere, the maths functions (`divergence`,
//!   `bandit::improve`) included. Beyond it the updates are ε-greedy /
//!   ε-elimination to machine precision and the trust-region search costs
//!   seconds per iteration.
//! * η, η₀: one range `[1e-6, 1e6]` for the bandit step, the regret schedule and
//!   policy iteration (the policy-iteration solver's range, which the
//!   trust-region search also uses). The λ solve's own domain [`SOLVE_ETA`],
//!   `[1e-9, 1e9]`, is wider so that decaying schedules, floored at its
//!   minimum, never leave it; `bandit::improve` and `bandit::iterate` accept it.
//!
//! ## Budgets
//! | budget | product | limit |
//! |---|---|---|
//! | bandit-run output | arms × (iterations + 1) | 2 000 000 numbers |
//! | regret pulls | runs × horizon | 10⁸ |
//! | regret updates | runs × (horizon / update-every) × arms | 10⁸ |
//! | sampled transitions | runs × iterations × 2·samples (a batch runs on to the start state) | 2·10⁸ |
//! | policy-iteration work | runs × iterations × solves per step (1; 60 with a trust region) × states³ | 10¹⁰ |
//! | policy-iteration output | iterations × states × actions | 2 000 000 |
//! | map size | rows × columns | 256 cells (1024 state-action pairs) |
//! | function-approximation batch | samples × features | 2·10⁷ |
//! | function-approximation work | runs × iterations × samples × features² | 2·10¹¹ |
//! | function-approximation output | iterations × (features + 1) × actions | 2 000 000 |
//! | pendulum evaluation | episodes × 200 steps × features | 2·10⁹ |

use crate::core::error::Error;
use serde::Serialize;

/// The range of a parameter: `name` accepts `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Range<T> {
    /// The parameter, as the user spells it.
    pub name: &'static str,
    /// Smallest accepted value.
    pub min: T,
    /// Largest accepted value.
    pub max: T,
    /// The range in words, for messages.
    pub allowed: &'static str,
}

/// The range of a real parameter.
pub type Real = Range<f64>;
/// The range of an integer parameter.
pub type Count = Range<u64>;

impl Real {
    /// `v` if it is finite and in `[min, max]`.
    ///
    /// # Errors
    /// [`Error::Parameter`] naming the parameter and its range.
    pub fn check(&self, v: f64) -> Result<f64, Error> {
        crate::core::error::check_range(self.name, v, self.min, self.max, self.allowed)
    }
}

impl Count {
    /// `v` if it is in `[min, max]`.
    ///
    /// # Errors
    /// [`Error::Parameter`] naming the parameter and its range.
    pub fn check(&self, v: usize) -> Result<usize, Error> {
        if (self.min..=self.max).contains(&(v as u64)) {
            Ok(v)
        } else {
            Err(Error::Parameter {
                name: self.name,
                value: v as f64,
                allowed: self.allowed,
            })
        }
    }
}

/// A bound on a product of sizes, checked before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Budget {
    /// What is bounded.
    pub name: &'static str,
    /// The product, in the user's names.
    pub product: &'static str,
    /// The largest accepted value of the product.
    pub limit: u64,
}

impl Budget {
    /// Checks `value` (computed with saturating arithmetic) against the limit.
    ///
    /// # Errors
    /// [`Error::Budget`] naming the budget, the product and the limit.
    pub fn check(&self, value: u64) -> Result<(), Error> {
        if value <= self.limit {
            Ok(())
        } else {
            Err(Error::Budget {
                name: self.name,
                product: self.product,
                value,
                limit: self.limit,
            })
        }
    }
}

const fn range<T>(name: &'static str, min: T, max: T, allowed: &'static str) -> Range<T> {
    Range {
        name,
        min,
        max,
        allowed,
    }
}

const fn budget(name: &'static str, product: &'static str, limit: u64) -> Budget {
    Budget {
        name,
        product,
        limit,
    }
}

/// The divergence's α in every experiment.
pub const ALPHA: Real = range("alpha", -100.0, 100.0, "finite, in [-100, 100]");
/// The bandit step size η.
pub const ETA: Real = range("eta", 1e-6, 1e6, "finite, in [1e-6, 1e6]");
/// The η of the λ solve (`bandit::improve`, `bandit::iterate`): wider than
/// [`ETA`] because a decaying schedule `η₀ aⁱ` is floored at its minimum, not at [`ETA`]'s.
pub const SOLVE_ETA: Real = range("eta", 1e-9, 1e9, "finite, in [1e-9, 1e9]");
/// The initial temperature η₀ of a schedule `η_i = η₀ aⁱ`.
pub const ETA0: Real = range("eta0", 1e-6, 1e6, "finite, in [1e-6, 1e6]");
/// The schedule's decay `a`.
pub const DECAY: Real = range("decay", 0.01, 1.0, "finite, in [0.01, 1]");
/// The trust region's ε in `D_α(ρ‖ρ₀) ≤ ε`.
pub const EPSILON: Real = range("epsilon", 1e-9, 100.0, "finite, in [1e-9, 100]");
/// The regret experiment's reward noise (standard deviation).
pub const NOISE: Real = range("noise", 0.0, 100.0, "finite, in [0, 100]");
/// Probability that an environment's intended move happens.
pub const SUCCESS: Real = range("success", 0.0, 1.0, "finite, in [0, 1]");
/// Arms of a bandit (the length of Q).
pub const ARMS: Count = range("arms", 1, 1000, "an integer in [1, 1000]");
/// Arms of the regret experiment (a single arm has no regret).
pub const REGRET_ARMS: Count = range("arms", 2, 1000, "an integer in [2, 1000]");
/// Length of a distribution given to `divergence`.
pub const LENGTH: Count = range("length", 1, 1_000_000, "an integer in [1, 1000000]");
/// Steps of `bandit-run`.
pub const BANDIT_ITERATIONS: Count = range("iterations", 0, 100_000, "an integer in [0, 100000]");
/// Steps per regret run.
pub const HORIZON: Count = range("horizon", 1, 1_000_000, "an integer in [1, 1000000]");
/// Independent regret runs.
pub const REGRET_RUNS: Count = range("runs", 1, 100_000, "an integer in [1, 100000]");
/// Steps between the regret learner's policy updates.
pub const UPDATE_EVERY: Count = range("update-every", 1, 1_000_000, "an integer in [1, 1000000]");
/// Policy iterations per run.
pub const ITERATIONS: Count = range("iterations", 1, 10_000, "an integer in [1, 10000]");
/// Independent policy-iteration runs.
pub const RUNS: Count = range("runs", 1, 1000, "an integer in [1, 1000]");
/// Transitions per sampled policy iteration.
pub const SAMPLES: Count = range("samples", 10, 10_000_000, "an integer in [10, 10000000]");
/// Threads of the native runs (0: all cores).
pub const THREADS: Count = range("threads", 0, 1024, "an integer in [0, 1024]");
/// One-step transitions per function-approximation iteration.
pub const FA_SAMPLES: Count = range("samples", 10, 1_000_000, "an integer in [10, 1000000]");
/// Random Fourier features of the pendulum's critic and actor.
pub const FA_FEATURES: Count = range("features", 1, 1000, "an integer in [1, 1000]");
/// Episodes of the pendulum's evaluation on gymnasium's Pendulum-v1
/// protocol (`eppo fa --evaluate`).
pub const EVALUATE: Count = range("evaluate", 1, 100_000, "an integer in [1, 100000]");
/// The function-approximation trust region's ε (and its floor `epsilon_min`).
pub const FA_EPSILON: Real = range("epsilon", 1e-6, 10.0, "finite, in [1e-6, 10]");
/// The restart probability per step of the function-approximation tasks.
pub const RESTART: Real = range("restart", 0.0, 0.5, "finite, in [0, 0.5]");
/// The Gaussian actor's initial variance.
pub const INITIAL_VARIANCE: Real = range("initial_variance", 1e-6, 1e6, "finite, in [1e-6, 1e6]");
/// The floor on the Gaussian actor's covariance eigenvalues.
pub const VARIANCE_FLOOR: Real = range("variance_floor", 1e-9, 1e3, "finite, in [1e-9, 1e3]");
/// The softmax actor's ridge toward its previous parameters.
pub const SOFTMAX_RIDGE: Real = range("softmax_ridge", 1e-12, 1.0, "finite, in [1e-12, 1]");
/// The bandit baselines' real options (`eppo regret --learner`), by JSON name.
pub const LEARNER_REALS: [Real; 9] = [
    range("ucb_c", 0.0, 1e6, "finite, in [0, 1e6]"),
    range("prior_mean", -1e6, 1e6, "finite, in [-1e6, 1e6]"),
    range("prior_sd", 1e-6, 1e6, "finite, in [1e-6, 1e6]"),
    range("epsilon", 0.0, 1.0, "finite, in [0, 1]"),
    range("epsilon_c", 0.0, 1e6, "finite, in [0, 1e6]"),
    range("reward_bound", 1e-6, 1e6, "finite, in [1e-6, 1e6]"),
    range("tsallis_rate", 1e-3, 100.0, "finite, in [0.001, 100]"),
    range("kl_c", 0.0, 1e6, "finite, in [0, 1e6]"),
    range("tau", 1e-6, 1e6, "finite, in [1e-6, 1e6]"),
];
/// The critic's trust-region search range for the standardised η (the
/// rewards divided by their spread): wider than the accepted η, since it is
/// in other units.
pub const CRITIC_TRUST_ETA: Real = range("eta", 1e-8, 1e8, "finite, in [1e-8, 1e8]");

/// `bandit-run` prints every policy.
pub const BANDIT_OUTPUT: Budget = budget("bandit-run output", "arms × (iterations + 1)", 2_000_000);
/// Pulls of the regret experiment.
pub const REGRET_PULLS: Budget = budget("regret experiment", "runs × horizon", 100_000_000);
/// Per-step work of the baselines that look at every arm every step.
pub const REGRET_ARM_STEPS: Budget = budget(
    "regret experiment",
    "runs × horizon × arms (every learner but the α learner)",
    1_000_000_000,
);
/// Policy updates of the regret experiment, each `O(arms)`.
pub const REGRET_UPDATES: Budget = budget(
    "regret experiment",
    "runs × (horizon / update-every) × arms",
    100_000_000,
);
/// Transitions drawn by sampled policy iteration.
pub const SAMPLED_TRANSITIONS: Budget = budget(
    "sampled policy iteration",
    "runs × iterations × samples",
    200_000_000,
);
/// Dense solves of policy iteration, each `O(states³)`: one solve per step
/// with a schedule, up to [`crate::tabular::step::MAX_TRUST_EVALS`] with a trust region.
pub const PI_WORK: Budget = budget(
    "policy iteration",
    "runs × iterations × solves per step (1, or 60 with a trust region) × states³",
    10_000_000_000,
);
/// The first run is printed in full: policy, ρ and V per iteration.
pub const PI_OUTPUT: Budget = budget(
    "policy-iteration output",
    "iterations × states × actions",
    2_000_000,
);
/// A grid map, checked before it is parsed (4 actions per cell, at most
/// [`crate::tabular::mdp::MAX_PAIRS`] pairs).
pub const MAP_CELLS: Budget = budget(
    "map",
    "rows × columns",
    (crate::tabular::mdp::MAX_PAIRS / 4) as u64,
);

/// Function approximation: one batch holds `samples × features` feature
/// differences (8 bytes each), allocated before the dual is built.
pub const FA_BATCH: Budget = budget(
    "function-approximation batch",
    "samples × features",
    20_000_000,
);
/// Function approximation: building the critic's Hessian costs
/// `samples × features²` per Newton step (about 2.5·10⁹ per second natively).
pub const FA_WORK: Budget = budget(
    "function approximation",
    "runs × iterations × samples × features²",
    200_000_000_000,
);
/// Function approximation: the first run's actor parameters are printed per iteration.
pub const FA_OUTPUT: Budget = budget(
    "function-approximation output",
    "iterations × (features + 1) × actions",
    2_000_000,
);

/// The pendulum's evaluation: each of its 200-step episodes evaluates the
/// features once per step (about 10⁹ features per second natively).
pub const FA_EVALUATION: Budget = budget(
    "pendulum evaluation",
    "episodes × 200 steps × features",
    2_000_000_000,
);

/// Every budget, for the catalog and the README.
pub const BUDGETS: [Budget; 12] = [
    BANDIT_OUTPUT,
    REGRET_PULLS,
    REGRET_ARM_STEPS,
    REGRET_UPDATES,
    SAMPLED_TRANSITIONS,
    PI_WORK,
    PI_OUTPUT,
    MAP_CELLS,
    FA_BATCH,
    FA_WORK,
    FA_OUTPUT,
    FA_EVALUATION,
];

/// Every range, for the catalog (keyed by name there, so [`FA_EPSILON`], an
/// `epsilon` of its own, is listed in the catalog's function-approximation part,
/// and [`SOLVE_ETA`], no setting of the page, is not listed).
pub const REALS: [Real; 11] = [
    ALPHA,
    ETA,
    ETA0,
    DECAY,
    EPSILON,
    NOISE,
    SUCCESS,
    RESTART,
    INITIAL_VARIANCE,
    VARIANCE_FLOOR,
    SOFTMAX_RIDGE,
];
/// Every integer range, for the catalog (keyed by purpose, since names repeat).
pub const COUNTS: [(&str, Count); 14] = [
    ("arms", ARMS),
    ("regret_arms", REGRET_ARMS),
    ("length", LENGTH),
    ("bandit_iterations", BANDIT_ITERATIONS),
    ("horizon", HORIZON),
    ("regret_runs", REGRET_RUNS),
    ("update_every", UPDATE_EVERY),
    ("iterations", ITERATIONS),
    ("runs", RUNS),
    ("samples", SAMPLES),
    ("fa_samples", FA_SAMPLES),
    ("fa_features", FA_FEATURES),
    ("fa_evaluate", EVALUATE),
    ("threads", THREADS),
];

/// Saturating product of sizes.
pub fn product(factors: &[u64]) -> u64 {
    factors.iter().fold(1u64, |p, &f| p.saturating_mul(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The words of each range say the numbers of the range.
    #[test]
    fn allowed_texts_match_the_numbers() {
        for r in REALS.iter().chain([&SOLVE_ETA]) {
            let (lo, hi) = (format!("{:e}", r.min), format!("{:e}", r.max));
            let text = r.allowed.replace(' ', "");
            let parse = |s: &str| s.parse::<f64>().unwrap();
            let inner = text.split('[').nth(1).unwrap().trim_end_matches(']');
            let (a, b) = inner.split_once(',').unwrap();
            assert_eq!(format!("{:e}", parse(a)), lo, "{}", r.name);
            assert_eq!(format!("{:e}", parse(b)), hi, "{}", r.name);
        }
        for (_, c) in COUNTS {
            assert_eq!(c.allowed, format!("an integer in [{}, {}]", c.min, c.max));
        }
    }

    #[test]
    fn budgets_refuse_past_the_limit() {
        assert!(BANDIT_OUTPUT.check(2_000_000).is_ok());
        assert!(matches!(
            BANDIT_OUTPUT.check(product(&[1000, 100_001])),
            Err(Error::Budget {
                limit: 2_000_000,
                ..
            })
        ));
        assert_eq!(product(&[u64::MAX, 2]), u64::MAX);
    }
}
