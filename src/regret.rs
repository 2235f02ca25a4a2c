//! The regret experiment of the paper's Figures 2 and 3, and UCB1 on the same arms.
//!
//! Per run: `Q(a) ~ N(0, 1)`, rewards `N(Q(a), noise²)`, estimates are sample
//! means (0 for an arm not yet pulled). The α-learner starts uniform and every
//! `update_every` steps applies the bandit improvement with the estimates as
//! advantages, then multiplies η by `decay`. Pseudo-regret
//! `C_n = n·Q_max − Σ_{t<n} Q(a_t)`; the band is `1.96·sd/√runs`.
//! Run `r` draws its arms from stream `2r` and its pulls from stream `2r + 1`
//! of the seed, so every learner sees the same arms.

use crate::bandit::improve_into;
use crate::error::{check_alpha, Error, ETA_MIN};
use crate::ranges::{self, product};
use crate::sampling::{categorical, cumulative, stream, Gauss};
use serde::{Deserialize, Serialize};

/// Which learner plays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Learner {
    /// The α-divergence policy update.
    Alpha(f64),
    /// UCB1: each arm once, then `argmax Q̂ + sqrt(2 ln t / n_a)`.
    Ucb,
}

/// The protocol's parameters; [`Default`] is the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Config {
    /// Number of arms K.
    pub arms: usize,
    /// Steps per run T.
    pub horizon: usize,
    /// Independent runs.
    pub runs: usize,
    /// Steps between policy updates.
    pub update_every: usize,
    /// Initial temperature η₀.
    pub eta0: f64,
    /// η multiplier after each update.
    pub decay: f64,
    /// Reward standard deviation.
    pub noise: f64,
    /// Seed of arms and pulls.
    pub seed: u64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            arms: 20,
            horizon: 1000,
            runs: 400,
            update_every: 20,
            eta0: 1.0,
            decay: 0.8,
            noise: 0.5,
            seed: 0,
        }
    }
}

impl Config {
    /// Checks the table of [`crate::ranges`], budgets included.
    ///
    /// # Errors
    /// Names the first parameter out of range or budget exceeded.
    pub fn validate(&self) -> Result<(), Error> {
        ranges::REGRET_ARMS.check(self.arms)?;
        ranges::HORIZON.check(self.horizon)?;
        ranges::REGRET_RUNS.check(self.runs)?;
        ranges::UPDATE_EVERY.check(self.update_every)?;
        let (runs, horizon) = (self.runs as u64, self.horizon as u64);
        ranges::REGRET_PULLS.check(product(&[runs, horizon]))?;
        let updates = horizon / self.update_every as u64;
        ranges::REGRET_UPDATES.check(product(&[runs, updates, self.arms as u64]))?;
        ranges::ETA0.check(self.eta0)?;
        ranges::DECAY.check(self.decay)?;
        ranges::NOISE.check(self.noise)?;
        Ok(())
    }
}

/// Mean pseudo-regret `C_1 … C_T` over runs and its 95% half-width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Mean of `C_n` over runs, n = 1 … T.
    pub mean: Vec<f64>,
    /// `1.96·sd/√runs` of `C_n`.
    pub ci95: Vec<f64>,
}

/// Runs the experiment.
///
/// # Errors
/// A parameter out of range (see [`Config::validate`]), or α out of range.
pub fn regret(cfg: &Config, learner: Learner) -> Result<Curve, Error> {
    regret_with_progress(cfg, learner, |_| true)
}

/// As [`regret`], calling `progress(runs_done)` after each run; returning
/// `false` stops early with an error.
///
/// # Errors
/// As [`regret`], or [`Error::Cancelled`] when `progress` says stop.
pub fn regret_with_progress(
    cfg: &Config,
    learner: Learner,
    mut progress: impl FnMut(usize) -> bool,
) -> Result<Curve, Error> {
    cfg.validate()?;
    if let Learner::Alpha(a) = learner {
        check_alpha(a)?;
    }
    let t_max = cfg.horizon;
    // Welford accumulators of C_n over runs.
    let mut mean = vec![0.0; t_max];
    let mut m2 = vec![0.0; t_max];
    let mut run = Run::new(cfg.arms);
    let mut regret = vec![0.0; t_max];
    for r in 0..cfg.runs {
        run.play(cfg, learner, r as u64, &mut regret);
        let k = (r + 1) as f64;
        for ((m, s), &c) in mean.iter_mut().zip(m2.iter_mut()).zip(&regret) {
            let d = c - *m;
            *m += d / k;
            *s += d * (c - *m);
        }
        if !progress(r + 1) {
            return Err(Error::Cancelled);
        }
    }
    let n = cfg.runs as f64;
    let ci95 = m2
        .iter()
        .map(|&s| {
            if cfg.runs > 1 {
                1.96 * (s / (n - 1.0) / n).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    Ok(Curve { mean, ci95 })
}

/// Buffers reused across runs.
struct Run {
    q: Vec<f64>,
    estimate: Vec<f64>,
    pulls: Vec<u32>,
    policy: Vec<f64>,
    next: Vec<f64>,
    cdf: Vec<f64>,
}

impl Run {
    fn new(k: usize) -> Self {
        Run {
            q: vec![0.0; k],
            estimate: vec![0.0; k],
            pulls: vec![0; k],
            policy: vec![0.0; k],
            next: vec![0.0; k],
            cdf: vec![0.0; k],
        }
    }

    /// One run; writes `C_1 … C_T` into `regret`.
    fn play(&mut self, cfg: &Config, learner: Learner, r: u64, regret: &mut [f64]) {
        let k = cfg.arms;
        let mut gauss = Gauss::default();
        let mut arms_rng = stream(cfg.seed, 2 * r);
        for q in &mut self.q {
            *q = gauss.sample(&mut arms_rng);
        }
        let q_max = self.q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut rng = stream(cfg.seed, 2 * r + 1);
        let mut gauss = Gauss::default();
        self.estimate.fill(0.0);
        self.pulls.fill(0);
        self.policy.fill(1.0 / k as f64);
        cumulative(&self.policy, &mut self.cdf);
        let mut eta = cfg.eta0;
        let mut c = 0.0;
        for (t, slot) in regret.iter_mut().enumerate() {
            let a = match learner {
                Learner::Alpha(_) => categorical(&self.cdf, &mut rng),
                Learner::Ucb => self.ucb_choice(t),
            };
            let reward = self.q[a] + cfg.noise * gauss.sample(&mut rng);
            self.pulls[a] += 1;
            self.estimate[a] += (reward - self.estimate[a]) / f64::from(self.pulls[a]);
            c += q_max - self.q[a];
            *slot = c;
            if let Learner::Alpha(alpha) = learner {
                if (t + 1) % cfg.update_every == 0 {
                    improve_into(&self.policy, &self.estimate, alpha, eta, &mut self.next);
                    std::mem::swap(&mut self.policy, &mut self.next);
                    cumulative(&self.policy, &mut self.cdf);
                    // η is floored so that the schedule never leaves the solver's range.
                    eta = (eta * cfg.decay).max(ETA_MIN);
                }
            }
        }
    }

    fn ucb_choice(&self, t: usize) -> usize {
        if let Some(a) = self.pulls.iter().position(|&n| n == 0) {
            return a;
        }
        let log_t = 2.0 * (t as f64).ln();
        let mut best = (0, f64::NEG_INFINITY);
        for (a, (&m, &n)) in self.estimate.iter().zip(&self.pulls).enumerate() {
            let u = m + (log_t / f64::from(n)).sqrt();
            if u > best.1 {
                best = (a, u);
            }
        }
        best.0
    }
}
