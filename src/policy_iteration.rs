//! Entropic proximal policy iteration (paper §3, Algorithm 1, Figure 4).
//!
//! Each iteration takes the state-action distribution ρ₀ of the current
//! policy, minimises the dual of [`crate::dual`] and sets `π(a|s) ∝ ρ(s, a)`.
//! * exact mode: ρ₀ = μ₀(s)π₀(a|s) with μ₀ the long-run distribution of π₀ and
//!   the true model; at the optimum ρ is stationary (the flow certificate);
//! * sampled mode: N transitions from the start state under π₀, the empirical
//!   model of the batch, and the weighted maximum-likelihood fit
//!   `π(a|s) ∝ Σ_{t: s_t = s, a_t = a} w_t`; states without samples keep π₀.
//!
//! `average_reward` is always the exact gain of the new policy under the true model.

use crate::dual::{Dual, Pair};
use crate::error::{check_alpha, check_range, Error};
use crate::mdp::{Mdp, Outcome};
use crate::sampling::{categorical, stream};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How η is chosen at iteration `i`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Temperature {
    /// `η_i = η₀ aⁱ` (a = 1: fixed η).
    Schedule { eta0: f64, decay: f64 },
    /// `D_α(ρ‖ρ₀) ≤ ε` with η optimised.
    TrustRegion { epsilon: f64 },
}

/// Exact (model known) or sampled (Algorithm 1 as written).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    Exact,
    Sampled { samples: usize },
}

/// The range η may take, in schedules and in the trust-region search.
pub const ETA_RANGE: (f64, f64) = (1e-6, 1e6);

/// A run's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Config {
    pub alpha: f64,
    pub temperature: Temperature,
    pub mode: Mode,
    pub seed: u64,
}

impl Config {
    /// # Errors
    /// Names the parameter out of range.
    pub fn validate(&self) -> Result<(), Error> {
        check_alpha(self.alpha)?;
        match self.temperature {
            Temperature::Schedule { eta0, decay } => {
                check_range(
                    "eta0",
                    eta0,
                    ETA_RANGE.0,
                    ETA_RANGE.1,
                    "finite, in [1e-6, 1e6]",
                )?;
                check_range("decay", decay, 0.01, 1.0, "finite, in [0.01, 1]")?;
            }
            Temperature::TrustRegion { epsilon } => {
                check_range("epsilon", epsilon, 1e-9, 100.0, "finite, in [1e-9, 100]")?;
            }
        }
        if let Mode::Sampled { samples } = self.mode {
            if !(10..=10_000_000).contains(&samples) {
                return Err(Error::Parameter {
                    name: "samples",
                    value: samples as f64,
                    allowed: "an integer in [10, 10000000]",
                });
            }
        }
        Ok(())
    }
}

/// What one iteration did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iteration {
    pub eta: f64,
    pub lambda: f64,
    /// V per state (0 for states the dual did not involve).
    pub values: Vec<f64>,
    /// The new policy, flat `S × A`.
    pub policy: Vec<f64>,
    /// The new state-action distribution ρ, flat `S × A`.
    pub rho: Vec<f64>,
    /// `D_α(ρ‖ρ₀)`: the size of the step.
    pub divergence: f64,
    /// The exact gain of the new policy under the true model.
    pub average_reward: f64,
    pub newton_steps: u32,
    /// `max_s |Σ_a ρ(s, a) − Σ_{s', a} ρ(s', a) P(s|s', a)|` under the dual's model.
    pub flow_residual: f64,
    /// `|Σ ρ − 1|`.
    pub normalization_residual: f64,
    pub converged: bool,
}

/// A running policy iteration: state that lives across animation frames.
#[derive(Debug, Clone)]
pub struct Runner {
    mdp: Mdp,
    cfg: Config,
    policy: Vec<f64>,
    values: Vec<f64>,
    iteration: usize,
    rng: ChaCha8Rng,
}

impl Runner {
    /// Starts from the uniform policy.
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn new(mdp: Mdp, cfg: Config) -> Result<Runner, Error> {
        cfg.validate()?;
        Ok(Runner {
            policy: mdp.uniform_policy(),
            values: vec![0.0; mdp.states()],
            iteration: 0,
            rng: stream(cfg.seed, 0),
            mdp,
            cfg,
        })
    }

    /// As [`Runner::new`], with the samples of run `run` drawn from stream `run`.
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn for_run(mdp: Mdp, cfg: Config, run: u64) -> Result<Runner, Error> {
        let mut r = Runner::new(mdp, cfg)?;
        r.rng = stream(cfg.seed, run);
        Ok(r)
    }

    pub fn mdp(&self) -> &Mdp {
        &self.mdp
    }
    pub fn policy(&self) -> &[f64] {
        &self.policy
    }
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// One policy iteration.
    ///
    /// # Errors
    /// A singular long-run distribution (reported, never NaN).
    pub fn step(&mut self) -> Result<Iteration, Error> {
        let dual = match self.cfg.mode {
            Mode::Exact => self.exact_pairs()?,
            Mode::Sampled { samples } => self.sampled_pairs(samples),
        };
        let alpha = self.cfg.alpha;
        let (eta, sol) = match self.cfg.temperature {
            Temperature::Schedule { eta0, decay } => {
                let eta = (eta0 * decay.powi(self.iteration as i32)).max(ETA_RANGE.0);
                (eta, dual.solve(alpha, eta, &self.values))
            }
            Temperature::TrustRegion { epsilon } => {
                dual.solve_trust_region(alpha, epsilon, &self.values, ETA_RANGE)
            }
        };
        let (s_n, a_n) = (self.mdp.states(), self.mdp.actions());
        let mut rho = vec![0.0; s_n * a_n];
        for (p, &r) in dual.pairs().iter().zip(&sol.rho) {
            rho[p.state * a_n + p.action] = r;
        }
        // Flow balance of ρ under the dual's model, recomputed from ρ itself.
        let mut flow = vec![0.0; s_n];
        for (p, &r) in dual.pairs().iter().zip(&sol.rho) {
            flow[p.state] += r;
            for &(q, t) in &p.next {
                flow[t] -= r * q;
            }
        }
        let flow_residual = flow.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let normalization_residual = (sol.rho.iter().sum::<f64>() - 1.0).abs();
        for s in 0..s_n {
            let row = &rho[s * a_n..(s + 1) * a_n];
            let total: f64 = row.iter().sum();
            if total > 0.0 {
                for a in 0..a_n {
                    self.policy[s * a_n + a] = rho[s * a_n + a] / total;
                }
            }
        }
        self.values = sol.values;
        self.iteration += 1;
        Ok(Iteration {
            eta,
            lambda: sol.lambda,
            values: self.values.clone(),
            policy: self.policy.clone(),
            divergence: dual.divergence(alpha, &sol.rho),
            rho,
            average_reward: self.mdp.gain(&self.policy)?,
            newton_steps: sol.newton_steps,
            flow_residual,
            normalization_residual,
            converged: sol.converged,
        })
    }

    /// ρ₀ = μ₀ π₀ with the true model.
    fn exact_pairs(&self) -> Result<Dual, Error> {
        let mu = self.mdp.stationary(&self.policy)?;
        let a_n = self.mdp.actions();
        let mut pairs = Vec::new();
        for (s, &m) in mu.iter().enumerate() {
            for a in 0..a_n {
                let base = m * self.policy[s * a_n + a];
                if base > 0.0 {
                    pairs.push(Pair {
                        state: s,
                        action: a,
                        base,
                        reward: self.mdp.rewards()[s * a_n + a],
                        next: self
                            .mdp
                            .outcomes(s, a)
                            .iter()
                            .map(|o| (o.p, o.next))
                            .collect(),
                    });
                }
            }
        }
        normalise(&mut pairs);
        Ok(Dual::new(self.mdp.states(), pairs))
    }

    /// The empirical model of `samples` transitions from the start state.
    fn sampled_pairs(&mut self, samples: usize) -> Dual {
        let (s_n, a_n) = (self.mdp.states(), self.mdp.actions());
        // counts[(s, a)] -> (n, Σ r, next-state counts)
        let mut count = vec![0u32; s_n * a_n];
        let mut reward = vec![0.0; s_n * a_n];
        let mut next: Vec<Vec<(usize, u32)>> = vec![Vec::new(); s_n * a_n];
        let mut cdf_a = vec![0.0; a_n];
        let mut s = self.mdp.start();
        for _ in 0..samples {
            crate::sampling::cumulative(&self.policy[s * a_n..(s + 1) * a_n], &mut cdf_a);
            let a = categorical(&cdf_a, &mut self.rng);
            let o = pick_outcome(self.mdp.outcomes(s, a), &mut self.rng);
            let i = s * a_n + a;
            count[i] += 1;
            reward[i] += o.reward;
            match next[i].iter_mut().find(|e| e.0 == o.next) {
                Some(e) => e.1 += 1,
                None => next[i].push((o.next, 1)),
            }
            s = o.next;
        }
        let mut pairs = Vec::new();
        for i in 0..s_n * a_n {
            if count[i] > 0 {
                let n = f64::from(count[i]);
                pairs.push(Pair {
                    state: i / a_n,
                    action: i % a_n,
                    base: n / samples as f64,
                    reward: reward[i] / n,
                    next: next[i]
                        .iter()
                        .map(|&(t, c)| (f64::from(c) / n, t))
                        .collect(),
                });
            }
        }
        normalise(&mut pairs);
        Dual::new(s_n, pairs)
    }
}

/// Draws one outcome of a row (probabilities summing to 1).
fn pick_outcome(outs: &[Outcome], rng: &mut impl Rng) -> Outcome {
    let u = rng.random::<f64>();
    let mut acc = 0.0;
    for o in outs {
        acc += o.p;
        if u < acc {
            return *o;
        }
    }
    // u rounded past the total: the last outcome with mass.
    *outs
        .iter()
        .rev()
        .find(|o| o.p > 0.0)
        .unwrap_or(&outs[outs.len() - 1])
}

/// Makes the base masses sum to 1 exactly (up to rounding).
fn normalise(pairs: &mut [Pair]) {
    let total: f64 = pairs.iter().map(|p| p.base).sum();
    for p in pairs {
        p.base /= total;
    }
}

/// Summary of several runs: per iteration, the mean gain and its 95% half-width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Runs {
    /// The first run in full.
    pub first: Vec<Iteration>,
    pub mean_average_reward: Vec<f64>,
    pub ci95: Vec<f64>,
}

/// Runs `runs` independent runs of `iterations` each (run `r` samples from
/// stream `r` of the seed).
///
/// # Errors
/// An invalid configuration, `iterations` outside [1, 10000], `runs` outside
/// [1, 1000], or a step's error.
pub fn run(mdp: &Mdp, cfg: Config, iterations: usize, runs: usize) -> Result<Runs, Error> {
    run_with_progress(mdp, cfg, iterations, runs, |_| true)
}

/// As [`run`], calling `progress(runs_done)` after each run; `false` cancels.
///
/// # Errors
/// As [`run`], or [`Error::Cancelled`].
pub fn run_with_progress(
    mdp: &Mdp,
    cfg: Config,
    iterations: usize,
    runs: usize,
    mut progress: impl FnMut(usize) -> bool,
) -> Result<Runs, Error> {
    if !(1..=10_000).contains(&iterations) {
        return Err(Error::Parameter {
            name: "iterations",
            value: iterations as f64,
            allowed: "an integer in [1, 10000]",
        });
    }
    if !(1..=1000).contains(&runs) {
        return Err(Error::Parameter {
            name: "runs",
            value: runs as f64,
            allowed: "an integer in [1, 1000]",
        });
    }
    let mut first = Vec::new();
    let mut gains = vec![Vec::with_capacity(runs); iterations];
    for r in 0..runs {
        let mut runner = Runner::for_run(mdp.clone(), cfg, r as u64)?;
        for g in gains.iter_mut() {
            let it = runner.step()?;
            g.push(it.average_reward);
            if r == 0 {
                first.push(it);
            }
        }
        if !progress(r + 1) {
            return Err(Error::Cancelled);
        }
    }
    let (mean, ci95) = gains.iter().map(|g| mean_ci95(g)).unzip();
    Ok(Runs {
        first,
        mean_average_reward: mean,
        ci95,
    })
}

/// Mean and `1.96·sd/√n` (0 for one sample).
pub fn mean_ci95(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    if x.len() < 2 {
        return (mean, 0.0);
    }
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, 1.96 * (var / n).sqrt())
}
