//! The paper's presets and the catalog: everything the page reads instead of
//! copying (defaults, presets, ranges, budgets).

use crate::approx::{self, TaskName};
use crate::bandit::learner::LearnerName;
use crate::bandit::regret::{Protocol, ProtocolSizes, LEARNER_DEFAULTS};
use crate::core::ranges::{self};
use crate::tabular::envs::{EnvName, Preset};
use serde::Serialize;

use super::*;

/// Figure 1: α per row.
pub const FIG1_ALPHAS: [f64; 9] = [-50.0, -10.0, -1.0, 0.0, 0.5, 1.0, 2.0, 10.0, 50.0];
/// Figure 1: iterations per column.
pub const FIG1_ITERATIONS: [usize; 5] = [1, 2, 3, 4, 10];
/// Figures 2 and 3: the α sweep (Fig. 2 draws [`FIG2_ALPHAS`] of it).
pub const SWEEP_ALPHAS: [f64; 13] = [
    -10.0, -5.0, -3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0,
];
/// Figure 2's learners (with UCB1).
pub const FIG2_ALPHAS: [f64; 7] = [-10.0, -1.0, 0.0, 0.5, 1.0, 2.0, 10.0];
/// Figure 2's baselines panel: the field's learners beside UCB1 (all but the
/// α learner and UCB).
pub const FIG2_BASELINES: &[LearnerName] = LearnerName::ALL.split_at(2).1;
/// Sutton and Barto's Figure 2.2: ε-greedy's ε per curve.
pub const SB_EPSILONS: [f64; 3] = [0.0, 0.01, 0.1];
/// Sutton and Barto's Figure 2.4: UCB's c (against ε-greedy 0.1).
pub const SB_UCB_C: f64 = 2.0;
/// Figure 3: the horizons at which regret is read.
pub const FIG3_HORIZONS: [usize; 4] = [50, 200, 500, 1000];
/// Figure 4: α per curve, sampled mode, the paper's Appendix B settings.
pub const FIG4_ALPHAS: [f64; 6] = [-1.0, 0.0, 0.5, 1.0, 2.0, 10.0];
/// Figure A1's α.
pub const FIGA1_ALPHA: f64 = 0.5;
/// The trust region `D_α(ρ‖ρ₀) ≤ ε` the page offers first.
pub const TRUST_REGION_EPSILON: f64 = 0.1;

/// Every experiment's defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Defaults {
    /// `divergence`.
    pub divergence: Divergence,
    /// `armValues`.
    pub arms: Arms,
    /// `banditStep`.
    pub bandit_step: BanditStep,
    /// `banditRun`.
    pub bandit_run: BanditRun,
    /// `regret`.
    pub regret: Regret,
    /// `PolicyIteration`, `learningCurve`.
    pub policy_iteration: PolicyIteration,
    /// `faRun`, `FaRun`: every task's published defaults, by task name.
    pub function_approximation: std::collections::BTreeMap<&'static str, approx::Settings>,
    /// The pendulum swing-up's constants (its time step and torque bound, for the page's animation).
    pub pendulum: approx::tasks::Pendulum,
}

/// Figure 2's preset: the learners and the protocol.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2 {
    /// α of each α-learner.
    pub alphas: Vec<f64>,
    /// Whether UCB1 is drawn too.
    pub ucb: bool,
    /// The baselines panel's learners.
    pub baselines: Vec<LearnerName>,
    /// The protocol.
    pub regret: Regret,
}

/// Sutton and Barto's testbed preset (their Figs. 2.2 and 2.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuttonBarto {
    /// ε-greedy's ε per curve (Fig. 2.2).
    pub epsilons: Vec<f64>,
    /// UCB's c (Fig. 2.4).
    pub ucb_c: f64,
    /// The protocol.
    pub regret: Regret,
}

/// A learner as the page lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnerInfo {
    /// Its name.
    pub name: LearnerName,
    /// What it does, in one line.
    pub describe: &'static str,
    /// Its options (JSON names).
    pub options: &'static [&'static str],
}

/// The paper's presets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Presets {
    /// Figure 1 (at α = −10, as the page opens it).
    pub fig1: BanditRun,
    /// Figure 1's rows: one α each.
    pub fig1_alphas: Vec<f64>,
    /// Figure 2.
    pub fig2: Fig2,
    /// Sutton and Barto's testbed.
    pub sutton_barto: SuttonBarto,
    /// The regret protocols' sizes, by name.
    pub protocols: std::collections::BTreeMap<&'static str, ProtocolSizes>,
    /// The regret experiment's learners.
    pub learners: Vec<LearnerInfo>,
    /// The baselines' options' defaults, by JSON name.
    pub learner_defaults: std::collections::BTreeMap<&'static str, f64>,
    /// Figure 4, per environment (α = 0.5).
    pub fig4: Vec<PolicyIteration>,
    /// Figure 4's curves: one α each.
    pub fig4_alphas: Vec<f64>,
    /// Figure A1's α.
    pub fig_a1_alpha: f64,
    /// The trust region's ε that the page offers first.
    pub epsilon: f64,
    /// Appendix B, per environment name.
    pub appendix_b: std::collections::BTreeMap<&'static str, Preset>,
}

/// Ranges and budgets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// Real parameters, by name.
    pub reals: std::collections::BTreeMap<&'static str, ranges::Real>,
    /// Integer parameters, by purpose.
    pub counts: std::collections::BTreeMap<&'static str, ranges::Count>,
    /// The work and output budgets.
    pub budgets: Vec<ranges::Budget>,
    /// The function-approximation trust region's ε (named `epsilon` too).
    pub fa_epsilon: ranges::Real,
    /// The regret baselines' real options, by JSON name.
    pub learners: std::collections::BTreeMap<&'static str, ranges::Real>,
}

/// Everything the page reads instead of copying: defaults, presets, ranges.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Catalog {
    /// Every experiment's defaults.
    pub defaults: Defaults,
    /// The paper's presets.
    pub presets: Presets,
    /// Ranges and budgets.
    pub ranges: Limits,
}

/// The catalog.
pub fn catalog() -> Catalog {
    Catalog {
        defaults: Defaults {
            divergence: Divergence::default(),
            arms: Arms::default(),
            bandit_step: BanditStep::default(),
            bandit_run: BanditRun::default(),
            regret: Regret::default(),
            policy_iteration: PolicyIteration::default(),
            function_approximation: TaskName::ALL
                .iter()
                .map(|&t| (t.as_str(), approx::Settings::for_task(t)))
                .collect(),
            pendulum: approx::tasks::Pendulum::default(),
        },
        presets: Presets {
            fig1: BanditRun::fig1(-10.0),
            fig1_alphas: FIG1_ALPHAS.to_vec(),
            fig2: Fig2 {
                alphas: FIG2_ALPHAS.to_vec(),
                ucb: true,
                baselines: FIG2_BASELINES.to_vec(),
                regret: Regret::paper(Some(1.0), Protocol::Paper.sizes().runs, 0),
            },
            sutton_barto: SuttonBarto {
                epsilons: SB_EPSILONS.to_vec(),
                ucb_c: SB_UCB_C,
                regret: Regret {
                    protocol: Protocol::SuttonBarto,
                    ..Regret::default()
                },
            },
            protocols: Protocol::ALL
                .iter()
                .map(|&p| (p.as_str(), p.sizes()))
                .collect(),
            learners: LearnerName::ALL
                .iter()
                .map(|&name| LearnerInfo {
                    name,
                    describe: name.describe(),
                    options: name.options(),
                })
                .collect(),
            learner_defaults: LEARNER_DEFAULTS.into_iter().collect(),
            fig4: EnvName::ALL
                .iter()
                .map(|&n| PolicyIteration::fig4(n, FIGA1_ALPHA))
                .collect(),
            fig4_alphas: FIG4_ALPHAS.to_vec(),
            fig_a1_alpha: FIGA1_ALPHA,
            epsilon: TRUST_REGION_EPSILON,
            appendix_b: EnvName::ALL
                .iter()
                .map(|&n| (n.as_str(), n.preset()))
                .collect(),
        },
        ranges: Limits {
            reals: ranges::REALS.iter().map(|r| (r.name, *r)).collect(),
            counts: ranges::COUNTS.into_iter().collect(),
            budgets: ranges::BUDGETS.to_vec(),
            fa_epsilon: ranges::FA_EPSILON,
            learners: ranges::LEARNER_REALS.iter().map(|r| (r.name, *r)).collect(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_presets_pass_their_checks() {
        Divergence::default().check().unwrap();
        Arms::default().check().unwrap();
        BanditStep::default().check().unwrap();
        BanditRun::default().check().unwrap();
        BanditRun::fig1(-50.0).check().unwrap();
        Regret::default().check().unwrap();
        let c = catalog();
        c.presets.fig2.regret.check().unwrap();
        c.presets.sutton_barto.regret.check().unwrap();
        for l in &c.presets.learners {
            // Each learner's options are named in the ranges (the α learner's in the main table).
            for o in l.options {
                assert!(
                    c.ranges.learners.contains_key(o)
                        || c.ranges.reals.contains_key(o)
                        || c.ranges.counts.contains_key(o),
                    "{o}"
                );
            }
            Regret::with_learner(l.name, 10, 0).check().unwrap();
        }
        PolicyIteration::default().check().unwrap();
        for n in EnvName::ALL {
            PolicyIteration::fig4(n, 0.5).check().unwrap();
            PolicyIteration::exact(n, 0.5).check().unwrap();
        }
    }

    #[test]
    fn budgets_are_checked_before_allocating() {
        let mut big = BanditRun {
            iterations: 100_000,
            ..BanditRun::default()
        };
        big.step.q = vec![0.0; 1000];
        assert!(matches!(big.check(), Err(Error::Budget { .. })));
        let map = PolicyIteration {
            env: Env {
                map: Some(vec!["F".repeat(2000); 2000]),
                ..Env::default()
            },
            ..PolicyIteration::default()
        };
        assert!(matches!(
            map.check(),
            Err(Error::Budget { name: "map", .. })
        ));
    }
}
