//! The regret experiment's learners: which arm each plays and what it keeps
//! of the rewards. The α learner is the paper's (§5.1); the others are the
//! field's baselines, whose rules are [`crate::bandit::baselines`].

use crate::bandit::baselines as rule;
use crate::bandit::improve_into;
use crate::core::ranges;
use crate::numerics::fastmath;
use crate::numerics::random::{categorical, cumulative, Gauss, Stream};
use serde::{Deserialize, Serialize};

/// A learner's name (`--learner`, JSON `learner`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum LearnerName {
    /// The α-divergence policy update (paper §5.1).
    #[default]
    Alpha,
    /// UCB1 (Auer, Cesa-Bianchi and Fischer 2002).
    Ucb,
    /// Gaussian Thompson sampling.
    Thompson,
    /// ε-greedy on sample means (Sutton and Barto §2.2).
    EpsilonGreedy,
    /// Exp3 (Auer, Cesa-Bianchi, Freund and Schapire 2002).
    Exp3,
    /// Tsallis-INF (Zimmert and Seldin 2021).
    TsallisInf,
    /// KL-UCB for Gaussian rewards (Garivier and Cappé 2011).
    KlUcb,
    /// Boltzmann exploration on sample means.
    Softmax,
}

impl LearnerName {
    /// Every learner, in the order the page and the figures list them.
    pub const ALL: [LearnerName; 8] = [
        LearnerName::Alpha,
        LearnerName::Ucb,
        LearnerName::Thompson,
        LearnerName::EpsilonGreedy,
        LearnerName::Exp3,
        LearnerName::TsallisInf,
        LearnerName::KlUcb,
        LearnerName::Softmax,
    ];

    /// The name as the CLI and JSON spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            LearnerName::Alpha => "alpha",
            LearnerName::Ucb => "ucb",
            LearnerName::Thompson => "thompson",
            LearnerName::EpsilonGreedy => "epsilon-greedy",
            LearnerName::Exp3 => "exp3",
            LearnerName::TsallisInf => "tsallis-inf",
            LearnerName::KlUcb => "kl-ucb",
            LearnerName::Softmax => "softmax",
        }
    }

    /// The learner's options (JSON names), besides the protocol's.
    pub fn options(self) -> &'static [&'static str] {
        match self {
            LearnerName::Alpha => &["alpha", "eta0", "decay", "update_every"],
            LearnerName::Ucb => &["ucb_c"],
            LearnerName::Thompson => &["prior_mean", "prior_sd"],
            LearnerName::EpsilonGreedy => &["epsilon", "epsilon_c"],
            LearnerName::Exp3 => &["reward_bound"],
            LearnerName::TsallisInf => &["reward_bound", "tsallis_rate"],
            LearnerName::KlUcb => &["kl_c"],
            LearnerName::Softmax => &["tau"],
        }
    }

    /// What the learner does, in one line (the page's learner choices).
    pub fn describe(self) -> &'static str {
        match self {
            LearnerName::Alpha => "every update_every steps, the α-divergence step from the current policy with the sample means as values; η decays",
            LearnerName::Ucb => "each arm once, then the largest Q̂ + c·√(ln t / n): optimism in the face of uncertainty",
            LearnerName::Thompson => "draws each arm's mean from its Gaussian posterior and plays the largest draw",
            LearnerName::EpsilonGreedy => "the best sample mean, except an arm uniformly at random with probability ε (or ε_t = min(1, c/t))",
            LearnerName::Exp3 => "exponential weights on importance-weighted rewards, mixed with γ uniform exploration: made for adversarial rewards",
            LearnerName::TsallisInf => "follows the regularised leader with the ½-Tsallis entropy, the α = ½ divergence from uniform, on importance-weighted losses",
            LearnerName::KlUcb => "each arm once, then the largest mean still within ln t of the data in KL divergence (Gaussian: a tighter UCB)",
            LearnerName::Softmax => "plays arm a with probability ∝ exp(Q̂(a)/τ), on sample means",
        }
    }
}

/// A learner with its options, checked: what a run plays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum Learner {
    /// The α update: every `update_every` steps, η multiplied by `decay` after each.
    Alpha {
        /// The divergence's α.
        alpha: f64,
        /// η of the first update.
        eta0: f64,
        /// η's factor per update.
        decay: f64,
        /// Steps between updates.
        update_every: usize,
    },
    /// UCB1 with the bonus `c·√(ln t / n_a)`, t the pulls so far.
    Ucb {
        /// The bonus' factor (UCB1: √2).
        c: f64,
    },
    /// Thompson sampling with the prior `N(μ₀, σ₀²)` and the protocol's noise.
    Thompson {
        /// μ₀.
        prior_mean: f64,
        /// σ₀.
        prior_sd: f64,
    },
    /// ε-greedy with a fixed ε, or `ε_t = min(1, c/t)`: one of the two is given.
    EpsilonGreedy {
        /// The fixed ε.
        epsilon: Option<f64>,
        /// The schedule's c.
        epsilon_c: Option<f64>,
    },
    /// Exp3 on rewards mapped from `[−b, b]` to `[0, 1]`.
    Exp3 {
        /// b.
        reward_bound: f64,
    },
    /// Tsallis-INF on the losses `1 − x`, x the reward mapped from `[−b, b]`
    /// to `[0, 1]`, with the learning rate `η_t = c/√t`.
    TsallisInf {
        /// b.
        reward_bound: f64,
        /// c.
        rate: f64,
    },
    /// KL-UCB with the budget `ln t + c ln ln t`.
    KlUcb {
        /// c.
        c: f64,
    },
    /// Softmax with temperature τ.
    Softmax {
        /// τ.
        tau: f64,
    },
}

/// One run's learner state: the statistics every learner keeps (pulls,
/// sample means, reward sums) and its own (policy, weights, losses).
pub(crate) struct Player {
    learner: Learner,
    /// `c²` of UCB (exactly 2 for UCB1, so that its bonus is `√(2 ln t / n)`).
    ucb_c2: f64,
    noise: f64,
    /// Exp3's uniform share γ for the horizon.
    gamma: f64,
    estimate: Vec<f64>,
    pulls: Vec<u32>,
    sum: Vec<f64>,
    /// The policy played (α, ε-greedy, Exp3, Tsallis-INF, softmax).
    policy: Vec<f64>,
    next: Vec<f64>,
    cdf: Vec<f64>,
    /// Exp3's log-weights, or Tsallis-INF's cumulative loss estimates.
    stats: Vec<f64>,
    /// Thompson's draws, and each arm's posterior mean and standard deviation.
    draws: Vec<f64>,
    posterior: Vec<(f64, f64)>,
    /// The α learner's current η; Tsallis-INF's η_t.
    eta: f64,
}

impl Player {
    /// A player of `learner` on `arms` arms; `ucb_c2` is `c²` of UCB's bonus.
    pub(crate) fn new(
        learner: Learner,
        ucb_c2: f64,
        arms: usize,
        noise: f64,
        horizon: usize,
    ) -> Self {
        Player {
            learner,
            ucb_c2,
            noise,
            gamma: rule::exp3_gamma(arms, horizon),
            estimate: vec![0.0; arms],
            pulls: vec![0; arms],
            sum: vec![0.0; arms],
            policy: vec![0.0; arms],
            next: vec![0.0; arms],
            cdf: vec![0.0; arms],
            stats: vec![0.0; arms],
            draws: vec![0.0; arms],
            posterior: vec![(0.0, 0.0); arms],
            eta: 0.0,
        }
    }

    /// Back to the start of a run: nothing pulled, the uniform policy.
    pub(crate) fn reset(&mut self) {
        let k = self.estimate.len() as f64;
        self.estimate.fill(0.0);
        self.pulls.fill(0);
        self.sum.fill(0.0);
        self.stats.fill(0.0);
        self.policy.fill(1.0 / k);
        cumulative(&self.policy, &mut self.cdf);
        if let Learner::Alpha { eta0, .. } = self.learner {
            self.eta = eta0;
        }
        for a in 0..self.posterior.len() {
            self.update_posterior(a);
        }
    }

    /// Thompson's posterior of arm `a` from its pulls and reward sum.
    fn update_posterior(&mut self, a: usize) {
        if let Learner::Thompson {
            prior_mean,
            prior_sd,
        } = self.learner
        {
            let (var0, noise_var) = (prior_sd * prior_sd, self.noise * self.noise);
            let (pulls, sum) = (u64::from(self.pulls[a]), self.sum[a]);
            let (m, v) = rule::gaussian_posterior(prior_mean, var0, noise_var, pulls, sum);
            self.posterior[a] = (m, v.sqrt());
        }
    }

    /// The arm of step `t` (0-based: `t` pulls made so far).
    pub(crate) fn choose(&mut self, t: usize, rng: &mut Stream, gauss: &mut Gauss) -> usize {
        match self.learner {
            Learner::Alpha { .. } => categorical(&self.cdf, rng),
            Learner::Ucb { .. } => self.ucb_choice(t),
            Learner::KlUcb { c } => {
                let (sigma, budget) = (self.noise, rule::kl_ucb_budget(t as u64, c));
                argmax(
                    self.estimate
                        .iter()
                        .zip(&self.pulls)
                        .map(|(&m, &n)| rule::kl_ucb_gaussian(m, u64::from(n), budget, sigma)),
                )
            }
            Learner::Thompson { .. } => {
                for (d, &(m, sd)) in self.draws.iter_mut().zip(&self.posterior) {
                    *d = m + sd * gauss.sample(rng);
                }
                argmax(self.draws.iter().copied())
            }
            Learner::EpsilonGreedy { epsilon, epsilon_c } => {
                let e = match (epsilon, epsilon_c) {
                    (_, Some(c)) => rule::epsilon_schedule(c, t as u64 + 1),
                    (e, None) => e.unwrap_or(0.0),
                };
                rule::epsilon_greedy_policy(&self.estimate, e, &mut self.policy);
                self.draw(rng)
            }
            Learner::Exp3 { .. } => {
                rule::exp3_policy(&self.stats, self.gamma, &mut self.policy);
                self.draw(rng)
            }
            Learner::TsallisInf { rate, .. } => {
                self.eta = rule::tsallis_inf_eta(rate, t as u64 + 1);
                // The rate's range keeps the solve converging (a test sweeps it);
                // weights short of 1e-13 are still within the bracket's last
                // bisection of the root, and are played normalised.
                if !rule::tsallis_inf_policy(&self.stats, self.eta, &mut self.policy).converged() {
                    let total: f64 = self.policy.iter().sum();
                    self.policy.iter_mut().for_each(|w| *w /= total);
                }
                self.draw(rng)
            }
            Learner::Softmax { tau } => {
                rule::softmax_policy(&self.estimate, tau, &mut self.policy);
                self.draw(rng)
            }
        }
    }

    fn draw(&mut self, rng: &mut Stream) -> usize {
        cumulative(&self.policy, &mut self.cdf);
        categorical(&self.cdf, rng)
    }

    /// Learns from `reward` of arm `a` at step `t`.
    pub(crate) fn observe(&mut self, t: usize, a: usize, reward: f64) {
        self.pulls[a] += 1;
        self.sum[a] += reward;
        self.estimate[a] += (reward - self.estimate[a]) / f64::from(self.pulls[a]);
        self.update_posterior(a);
        match self.learner {
            Learner::Alpha {
                alpha,
                decay,
                update_every,
                ..
            } if (t + 1).is_multiple_of(update_every) => {
                // A step whose λ solve did not converge is not taken: the policy stays.
                let l = improve_into(
                    &self.policy,
                    &self.estimate,
                    alpha,
                    self.eta,
                    &mut self.next,
                );
                if l.termination.converged() {
                    std::mem::swap(&mut self.policy, &mut self.next);
                    cumulative(&self.policy, &mut self.cdf);
                }
                // η is floored so that the schedule never leaves the λ solve's range.
                self.eta = fastmath::max(self.eta * decay, ranges::SOLVE_ETA.min);
            }
            Learner::Exp3 { reward_bound } => {
                let x = rule::unit_reward(reward, -reward_bound, reward_bound);
                rule::exp3_update(&mut self.stats, a, x, self.policy[a], self.gamma);
            }
            Learner::TsallisInf { reward_bound, .. } => {
                let loss = 1.0 - rule::unit_reward(reward, -reward_bound, reward_bound);
                rule::tsallis_inf_update(&mut self.stats, &self.policy, self.eta, a, loss);
            }
            _ => {}
        }
    }

    fn ucb_choice(&self, t: usize) -> usize {
        if let Some(a) = self.pulls.iter().position(|&n| n == 0) {
            return a;
        }
        let log_t = self.ucb_c2 * fastmath::ln(t as f64);
        argmax(
            self.estimate
                .iter()
                .zip(&self.pulls)
                .map(|(&m, &n)| m + (log_t / f64::from(n)).sqrt()),
        )
    }
}

/// The index of the largest value, the first on ties (0 if all are NaN or −∞).
fn argmax(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (a, u) in values.enumerate() {
        if u > best.1 {
            best = (a, u);
        }
    }
    best.0
}
