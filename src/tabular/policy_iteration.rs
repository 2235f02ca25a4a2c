//! Entropic proximal policy iteration (paper §3, Algorithm 1, Figure 4).
//!
//! Each iteration takes the state-action distribution ρ₀ of the current
//! policy, minimises the dual of [`crate::tabular::step`] and sets `π(a|s) ∝ ρ(s, a)`.
//! * exact mode: ρ₀ = μ₀(s)π₀(a|s) with μ₀ the long-run distribution of π₀ and
//!   the true model; at the optimum ρ is stationary (the flow certificate);
//! * sampled mode: N transitions from the start state under π₀, continued
//!   to the end of the cycle in progress (see `Runner::sampled_pairs`), the
//!   empirical model of the batch, and a policy fit chosen by [`Fit`]: the proximal
//!   update `π(a|s) ∝ π₀(a|s) w(s, a)` with the known π₀ (the default), or the
//!   weighted maximum-likelihood fit `π(a|s) ∝ Σ_{t: s_t = s, a_t = a} w_t` of
//!   Algorithm 1; states without samples keep π₀.
//!
//! A step whose dual solve did not converge is not applied: the policy stays
//! the last certified one and the [`Iteration`] says so (`applied: false` and
//! the solver's [`Termination`]).
//!
//! `average_reward` is always the exact gain of the new policy under the true model.

use crate::core::error::Error;
use crate::core::parallel::Execution;
use crate::core::ranges;
use crate::core::temperature::{Step, Temperature};
use crate::core::termination::Termination;
use crate::numerics::random::{categorical, Stream};
use crate::tabular::mdp::{Mdp, Outcome};
use crate::tabular::step::{Dual, Pair, Solution};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Exact (model known) or sampled (Algorithm 1 as written).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Mode {
    /// ρ₀ = μ₀π₀ with the true model.
    Exact,
    /// The empirical model of `samples` transitions from the start state,
    /// continued until the process is back at the start state.
    Sampled {
        /// Transitions per iteration before the batch runs on to the start
        /// state (at most as many again).
        samples: usize,
    },
}

/// How the sampled mode turns the dual's weights into a policy.
///
/// The dual of a batch gives, for each sampled pair, the weight
/// `w(s, a) = ρ(s, a)/ρ₀(s, a) = f*'_+((A_V(s, a) − λ)/η)` (paper §3, the
/// closed form of ρ).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Fit {
    /// The proximal update itself, `π(a|s) ∝ π₀(a|s) w(s, a)`, with the known
    /// π₀ rather than its empirical estimate. An action not sampled in a
    /// visited state gets the π₀-weighted mean weight of the state's sampled
    /// actions, `w̄(s) = Σ_{a sampled} π₀(a|s) w(s, a) / Σ_{a sampled} π₀(a|s)`.
    /// With it the unsampled action keeps exactly its prior probability
    /// `π(a|s) = π₀(a|s)`, and the sampled actions share the rest in
    /// proportion to `π₀ w`: the batch says nothing about that action, and the
    /// proximal step with no evidence is no step. (An unweighted mean would
    /// move its probability by an amount set by which other actions happened
    /// to be sampled.) States with no samples keep π₀.
    #[default]
    Proximal,
    /// The weighted maximum-likelihood fit of Algorithm 1,
    /// `π(a|s) ∝ Σ_{t: s_t = s, a_t = a} w_t`: it multiplies the weights by the
    /// batch's empirical action frequencies, so an action not sampled in a
    /// visited state gets probability 0 for good.
    Ml,
}

/// Policy iteration checked against [`crate::core::ranges`], the presets
/// filled in: what the solver takes. Built only by
/// [`crate::experiment::PolicyIteration::check`] (or `check_on` for an MDP of one's own).
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    pub(crate) mdp: Mdp,
    pub(crate) alpha: f64,
    pub(crate) temperature: Temperature,
    pub(crate) mode: Mode,
    pub(crate) fit: Fit,
    pub(crate) seed: u64,
    pub(crate) iterations: usize,
    pub(crate) runs: usize,
}

impl Checked {
    /// The MDP being solved.
    pub fn mdp(&self) -> &Mdp {
        &self.mdp
    }
    /// The divergence's α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// How η is chosen per iteration.
    pub fn temperature(&self) -> Temperature {
        self.temperature
    }
    /// Exact or sampled.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The sampled mode's policy fit.
    pub fn fit(&self) -> Fit {
        self.fit
    }
    /// Seed of the sampled mode's streams.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Iterations per run.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Independent runs.
    pub fn runs(&self) -> usize {
        self.runs
    }
}

/// What one iteration did. When the step was not applied (`applied: false`),
/// the policy, ρ (the current ρ₀), values, λ and residuals are those of the
/// policy kept in force, the divergence is 0, and `termination` says why the
/// solve failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iteration {
    /// The temperature η used.
    pub eta: f64,
    /// The normalising multiplier λ.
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
    /// Newton steps of the solve.
    pub newton_steps: u32,
    /// Evaluations of the dual (λ-solves over the pairs): the work of the step.
    pub evaluations: u32,
    /// `max_s |Σ_a ρ(s, a) − Σ_{s', a} ρ(s', a) P(s|s', a)|` under the dual's model.
    pub flow_residual: f64,
    /// `|Σ ρ − 1|`.
    pub normalization_residual: f64,
    /// `termination.converged()`.
    pub converged: bool,
    /// Why the dual solve stopped.
    pub termination: Termination,
    /// Whether the new policy replaced the old one (only a converged solve is applied).
    pub applied: bool,
}

/// A running policy iteration: state that lives across animation frames.
#[derive(Debug, Clone)]
pub struct Runner {
    cfg: Checked,
    policy: Vec<f64>,
    values: Vec<f64>,
    /// λ of the last applied step.
    lambda: f64,
    /// Where the next dual solve starts: the last solve's V, converged or not
    /// (a start is not a result: an unconverged solve's progress is kept).
    warm: Vec<f64>,
    /// η of the last trust-region search (its next search starts there).
    eta: f64,
    iteration: usize,
    rng: Stream,
}

impl Runner {
    /// Run `run` from the uniform policy, its samples drawn from stream
    /// `run` of the seed.
    pub fn new(cfg: &Checked, run: u64) -> Runner {
        let mdp = &cfg.mdp;
        Runner {
            policy: mdp.uniform_policy(),
            values: vec![0.0; mdp.states()],
            lambda: 0.0,
            warm: vec![0.0; mdp.states()],
            eta: 1.0,
            iteration: 0,
            rng: Stream::new(cfg.seed, run),
            cfg: cfg.clone(),
        }
    }

    /// The MDP being solved.
    pub fn mdp(&self) -> &Mdp {
        &self.cfg.mdp
    }
    /// The current policy, flat `S × A`.
    pub fn policy(&self) -> &[f64] {
        &self.policy
    }
    /// Iterations done so far.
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
        let (eta, sol) = match self.cfg.temperature.at(self.iteration) {
            Step::Eta(eta) => {
                // No V to start from yet: see `Dual::solve_cold`. (A sampled
                // batch's ρ₀ need not be stationary under its model when its
                // last cycle did not close, so r = 1 is not always feasible
                // there, and sampled runs keep the V-first order.)
                let cold = self.iteration == 0 && self.cfg.mode == Mode::Exact;
                let sol = if cold {
                    dual.solve_cold(alpha, eta)
                } else {
                    dual.solve(alpha, eta, &self.warm)
                };
                (eta, sol)
            }
            Step::TrustRegion(epsilon) => {
                // The trust region searches the η a schedule may have: [`ranges::ETA`].
                let search = (ranges::ETA.min, ranges::ETA.max);
                dual.solve_trust_region(alpha, epsilon, &self.warm, search, self.eta)
            }
        };
        self.iteration += 1;
        if sol.values.iter().all(|v| v.is_finite()) {
            self.warm.clone_from(&sol.values);
        }
        let applied = sol.converged() && !dual.pairs().is_empty();
        let (rho_pairs, divergence) = if applied {
            self.apply(&dual, &sol);
            self.values.clone_from(&sol.values);
            self.lambda = sol.lambda;
            self.eta = eta;
            (sol.rho.clone(), dual.divergence(alpha, &sol.rho))
        } else {
            let base: Vec<f64> = dual.pairs().iter().map(|p| p.base).collect();
            (base, 0.0)
        };
        let (s_n, a_n) = (self.cfg.mdp.states(), self.cfg.mdp.actions());
        let mut rho = vec![0.0; s_n * a_n];
        for (p, &r) in dual.pairs().iter().zip(&rho_pairs) {
            rho[p.state * a_n + p.action] = r;
        }
        // Flow balance of ρ under the dual's model, recomputed from ρ itself.
        let (flow_residual, normalization_residual) = dual.residuals(&rho_pairs);
        Ok(Iteration {
            eta,
            lambda: self.lambda,
            values: self.values.clone(),
            policy: self.policy.clone(),
            divergence,
            rho,
            average_reward: self.cfg.mdp.gain(&self.policy)?,
            newton_steps: sol.newton_steps,
            evaluations: sol.evaluations,
            flow_residual,
            normalization_residual,
            converged: applied,
            termination: sol.termination,
            applied,
        })
    }

    /// The new policy from a converged solve: ρ's rows in exact mode (where
    /// ρ = ρ₀ w over every pair with π₀ > 0), the chosen [`Fit`] in sampled mode.
    fn apply(&mut self, dual: &Dual, sol: &Solution) {
        let a_n = self.cfg.mdp.actions();
        let proximal =
            matches!(self.cfg.mode, Mode::Sampled { .. }) && self.cfg.fit == Fit::Proximal;
        // Per pair: the weight to multiply π₀ by (proximal) or ρ itself.
        let mut score = vec![f64::NAN; self.policy.len()];
        for (p, &r) in dual.pairs().iter().zip(&sol.rho) {
            score[p.state * a_n + p.action] = if proximal { r / p.base } else { r };
        }
        for (s, row) in self.policy.chunks_mut(a_n).enumerate() {
            let sc = &mut score[s * a_n..(s + 1) * a_n];
            if sc.iter().all(|x| x.is_nan()) {
                continue; // no sample in s: keep π₀
            }
            if proximal {
                // Unsampled actions: the π₀-weighted mean weight of the sampled ones.
                let (mut num, mut den) = (0.0, 0.0);
                for (&w, &p0) in sc.iter().zip(row.iter()) {
                    if !w.is_nan() {
                        num += p0 * w;
                        den += p0;
                    }
                }
                let mean = num / den;
                for (w, &p0) in sc.iter_mut().zip(row.iter()) {
                    *w = p0 * if w.is_nan() { mean } else { *w };
                }
            } else {
                for w in sc.iter_mut() {
                    if w.is_nan() {
                        *w = 0.0;
                    }
                }
            }
            let total: f64 = sc.iter().sum();
            if total > 0.0 {
                for (x, &w) in row.iter_mut().zip(sc.iter()) {
                    *x = w / total;
                }
            }
        }
    }

    /// ρ₀ = μ₀ π₀ with the true model.
    fn exact_pairs(&self) -> Result<Dual, Error> {
        let mu = self.cfg.mdp.stationary(&self.policy)?;
        let a_n = self.cfg.mdp.actions();
        let mut pairs = Vec::new();
        for (s, &m) in mu.iter().enumerate() {
            for a in 0..a_n {
                let base = m * self.policy[s * a_n + a];
                if base > 0.0 {
                    pairs.push(Pair {
                        state: s,
                        action: a,
                        base,
                        reward: self.cfg.mdp.rewards()[s * a_n + a],
                        next: self
                            .cfg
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
        Ok(Dual::new(self.cfg.mdp.states(), pairs))
    }

    /// The empirical model of a batch: `samples` transitions from the start
    /// state, then on until the process is back at the start state (at most
    /// `samples` more), so that the batch is a union of whole cycles from the
    /// start state to itself.
    ///
    /// Why whole cycles: the dual's gradient in V is the flow balance of ρ
    /// under the batch's model P̂, and a trajectory `s₀ … s_N` has flow
    /// `Σ_a n(s, a) − Σ_{s', a} n(s', a) P̂(s|s', a) = [s = s₀] − [s = s_N]`:
    /// unless `s_N = s₀`, ρ = ρ₀ is not feasible, and even as η → ∞ the step
    /// must move mass to balance it, with V shifts of order `η/(N ρ₀(s))`
    /// (ρ₀(s_N) can be 1/N). On cliffwalking (η₀ = 50) that pull, not the
    /// advantages, steered the early policies; runs that then never sampled
    /// the goal ended at −1: at α ∈ {0, 1}, 34 of 400 runs below 97% of the
    /// optimum, against 7 of 400 with whole cycles. A cycle's frequencies are
    /// also the renewal-reward estimate of the stationary ρ₀ = μ₀π₀. A cycle
    /// that has not closed after `samples` more transitions (a policy that
    /// no longer returns to the start) is kept as it is.
    fn sampled_pairs(&mut self, samples: usize) -> Dual {
        let (s_n, a_n) = (self.cfg.mdp.states(), self.cfg.mdp.actions());
        // counts[(s, a)] -> (n, Σ r, next-state counts)
        let mut count = vec![0u32; s_n * a_n];
        let mut reward = vec![0.0; s_n * a_n];
        let mut next: Vec<Vec<(usize, u32)>> = vec![Vec::new(); s_n * a_n];
        let mut cdf_a = vec![0.0; a_n];
        let start = self.cfg.mdp.start();
        let mut s = start;
        let mut taken = 0;
        while taken < samples || (s != start && taken < 2 * samples) {
            taken += 1;
            crate::numerics::random::cumulative(&self.policy[s * a_n..(s + 1) * a_n], &mut cdf_a);
            let a = categorical(&cdf_a, &mut self.rng);
            let o = pick_outcome(self.cfg.mdp.outcomes(s, a), &mut self.rng);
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
                    base: n / taken as f64,
                    reward: reward[i] / n,
                    next: next[i]
                        .iter()
                        .map(|&(t, c)| (f64::from(c) / n, t))
                        .collect(),
                });
            }
        }
        close(&mut pairs, s_n);
        normalise(&mut pairs);
        Dual::new(s_n, pairs)
    }
}

/// Makes the empirical model closed: an outcome into a state with no sampled
/// pair of its own (the last state of a batch whose cycle did not close, when
/// it is new) is dropped and its
/// pair's outcomes renormalised, and a pair left with no outcome is dropped,
/// until every next state has pairs. Such a state would be a sink of the dual:
/// `∂G/∂V(s) = inflow > 0` for ever, so G has no minimiser and V(s) → −∞
/// (α ≤ 1), which is how long sampled runs reached −1.8e308 and then NaN.
/// Batches whose last state was visited before are left unchanged.
fn close(pairs: &mut Vec<Pair>, states: usize) {
    loop {
        let mut has = vec![false; states];
        for p in pairs.iter() {
            has[p.state] = true;
        }
        let mut changed = false;
        for p in pairs.iter_mut() {
            let before = p.next.len();
            p.next.retain(|&(_, t)| has[t]);
            if p.next.len() != before {
                changed = true;
                let total: f64 = p.next.iter().map(|e| e.0).sum();
                for e in &mut p.next {
                    e.0 /= total;
                }
            }
        }
        pairs.retain(|p| !p.next.is_empty());
        if !changed {
            return;
        }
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
    /// Mean gain over runs per iteration.
    pub mean_average_reward: Vec<f64>,
    /// Its 95% half-width (0 for one run).
    pub ci95: Vec<f64>,
}

/// Runs `cfg.runs()` independent runs of `cfg.iterations()` each (run `r`
/// samples from stream `r` of the seed), on `exec`'s threads, merged in run
/// order: bit-identical for every thread count.
///
/// # Errors
/// `exec`'s threads out of [`ranges::THREADS`]; a step's error (of several
/// failing runs, the first in run order); [`Error::Cancelled`].
pub fn run(cfg: &Checked, exec: &mut Execution) -> Result<Runs, Error> {
    let threads = exec.thread_count()?;
    let (iterations, runs) = (cfg.iterations, cfg.runs);
    // Run r: its gain per iteration, and every iteration for run 0.
    let one = |r: usize| -> Result<(Vec<f64>, Vec<Iteration>), Error> {
        let mut runner = Runner::new(cfg, r as u64);
        let mut gains = Vec::with_capacity(iterations);
        let mut its = Vec::new();
        for _ in 0..iterations {
            let it = runner.step()?;
            gains.push(it.average_reward);
            if r == 0 {
                its.push(it);
            }
        }
        Ok((gains, its))
    };
    let mut first = Vec::new();
    let mut gains = vec![Vec::with_capacity(runs); iterations];
    crate::core::parallel::try_fold_runs(runs, threads, 1, one, |r, (g, its)| {
        for (column, v) in gains.iter_mut().zip(g) {
            column.push(v);
        }
        if r == 0 {
            first = its;
        }
        exec.report(r + 1)
    })?;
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
