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
use crate::core::error::Error;
use crate::core::ranges::{self, product};
use crate::numerics::fastmath;
use crate::numerics::random::{categorical, cumulative, Gauss, Stream};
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
#[serde(default, deny_unknown_fields)]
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
    /// Checks the table of [`crate::core::ranges`], budgets included.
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
/// `false` stops early with an error. One thread (see [`regret_threads`]).
///
/// # Errors
/// As [`regret`], or [`Error::Cancelled`] when `progress` says stop.
pub fn regret_with_progress(
    cfg: &Config,
    learner: Learner,
    progress: impl FnMut(usize) -> bool,
) -> Result<Curve, Error> {
    regret_threads(cfg, learner, 1, progress)
}

/// As [`regret_with_progress`], with the runs spread over `threads` threads
/// (0: all cores). Per-run curves are merged in run order, so the result is
/// bit-identical for every thread count.
///
/// # Errors
/// As [`regret_with_progress`].
pub fn regret_threads(
    cfg: &Config,
    learner: Learner,
    threads: usize,
    mut progress: impl FnMut(usize) -> bool,
) -> Result<Curve, Error> {
    check(cfg, learner)?;
    let mut acc = CurveAccumulator::new(cfg.horizon);
    // At most 1 M values of C_n (and at most 64 runs) waiting per thread:
    // the window by which the workers may run ahead of the fold.
    let block = (1 << 20) / cfg.horizon;
    crate::core::parallel::fold_runs(
        cfg.runs,
        threads,
        block.clamp(1, 64),
        |r| play_one(cfg, learner, r),
        |r, c| {
            acc.push(&c);
            progress(r + 1)
        },
    )
    .map_err(|_| Error::Cancelled)?;
    Ok(acc.finish())
}

/// The pseudo-regret curves `C_1 … C_T` of runs `runs` (a sub-range of
/// `0..cfg.runs`), one vector per run in run order: the piece of the
/// experiment one worker computes; [`fold`] merges them.
///
/// # Errors
/// As [`regret`], or `runs` not inside `0..cfg.runs`.
pub fn regret_runs(
    cfg: &Config,
    learner: Learner,
    runs: std::ops::Range<usize>,
) -> Result<Vec<Vec<f64>>, Error> {
    check(cfg, learner)?;
    if runs.start > runs.end || runs.end > cfg.runs {
        return Err(Error::Parameter {
            name: "runs",
            value: runs.end as f64,
            allowed: "a range start..end with start ≤ end ≤ runs",
        });
    }
    Ok(runs.map(|r| play_one(cfg, learner, r)).collect())
}

/// Folds the next runs' curves into `acc`, which holds runs `0..acc.runs()`:
/// `flat` is whole runs, run after run (`k × horizon` values, as
/// [`regret_runs`] makes them), so that folding the pieces of any split of
/// `0..cfg.runs` in run order gives the bits of [`regret`].
///
/// # Errors
/// A configuration out of range, an accumulator of another horizon, `flat`
/// not whole runs, or more runs than `cfg.runs` in all.
pub fn fold(cfg: &Config, acc: &mut CurveAccumulator, flat: &[f64]) -> Result<(), Error> {
    cfg.validate()?;
    acc.check_horizon(cfg.horizon)?;
    if flat.len() % cfg.horizon != 0 || acc.runs + flat.len() / cfg.horizon > cfg.runs {
        return Err(Error::Vector {
            name: "runs",
            reason: format!(
                "{} values do not complete whole runs of {} steps within the {} runs of the experiment ({} folded already)",
                flat.len(),
                cfg.horizon,
                cfg.runs,
                acc.runs
            ),
        });
    }
    for c in flat.chunks_exact(cfg.horizon) {
        acc.push(c);
    }
    Ok(())
}

/// The curve of an accumulator that holds all `cfg.runs` runs.
///
/// # Errors
/// A configuration out of range, an accumulator of another horizon, or
/// runs missing.
pub fn finish(cfg: &Config, acc: CurveAccumulator) -> Result<Curve, Error> {
    cfg.validate()?;
    acc.check_horizon(cfg.horizon)?;
    if acc.runs != cfg.runs {
        return Err(Error::Vector {
            name: "runs",
            reason: format!("{} of {} runs folded", acc.runs, cfg.runs),
        });
    }
    Ok(acc.finish())
}

fn check(cfg: &Config, learner: Learner) -> Result<(), Error> {
    cfg.validate()?;
    if let Learner::Alpha(a) = learner {
        ranges::ALPHA.check(a)?;
    }
    Ok(())
}

/// Run `r` alone.
fn play_one(cfg: &Config, learner: Learner, r: usize) -> Vec<f64> {
    let mut regret = vec![0.0; cfg.horizon];
    Run::new(cfg.arms).play(cfg, learner, r as u64, &mut regret);
    regret
}

/// Welford's running mean and sum of squared deviations of `C_n` over runs,
/// fed run after run: `m_k = m_{k−1} + (c − m_{k−1})/k`,
/// `M_k = M_{k−1} + (c − m_{k−1})(c − m_k)`. Fed in run order it is the same
/// floating-point computation however the runs were computed.
#[derive(Debug, Clone)]
pub struct CurveAccumulator {
    mean: Vec<f64>,
    m2: Vec<f64>,
    runs: usize,
}

impl CurveAccumulator {
    /// An empty accumulator of curves of length `horizon`.
    pub fn new(horizon: usize) -> Self {
        CurveAccumulator {
            mean: vec![0.0; horizon],
            m2: vec![0.0; horizon],
            runs: 0,
        }
    }

    /// The accumulator whose state is `(m_k, M_k, k)`: its [`Self::mean`],
    /// [`Self::m2`] and [`Self::runs`] handed back (e.g. across a worker boundary).
    ///
    /// # Errors
    /// `mean` and `m2` of different lengths.
    pub fn from_parts(mean: Vec<f64>, m2: Vec<f64>, runs: usize) -> Result<Self, Error> {
        if mean.len() != m2.len() {
            return Err(Error::Vector {
                name: "m2",
                reason: format!("{} values for a mean of {}", m2.len(), mean.len()),
            });
        }
        Ok(CurveAccumulator { mean, m2, runs })
    }

    /// The running mean `m_k` of `C_1 … C_T`.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The running sums of squared deviations `M_k`.
    pub fn m2(&self) -> &[f64] {
        &self.m2
    }

    /// The runs folded, k.
    pub fn runs(&self) -> usize {
        self.runs
    }

    fn check_horizon(&self, horizon: usize) -> Result<(), Error> {
        if self.mean.len() == horizon {
            return Ok(());
        }
        Err(Error::Vector {
            name: "mean",
            reason: format!("{} values for a horizon of {horizon}", self.mean.len()),
        })
    }

    /// Adds the next run's `C_1 … C_T`.
    pub fn push(&mut self, regret: &[f64]) {
        self.runs += 1;
        let k = self.runs as f64;
        for ((m, s), &c) in self.mean.iter_mut().zip(self.m2.iter_mut()).zip(regret) {
            let d = c - *m;
            *m += d / k;
            *s += d * (c - *m);
        }
    }

    /// The mean and `1.96·sd/√runs` (0 for one run).
    pub fn finish(self) -> Curve {
        let n = self.runs as f64;
        let runs = self.runs;
        let ci95 = self
            .m2
            .iter()
            .map(|&s| {
                if runs > 1 {
                    1.96 * (s / (n - 1.0) / n).sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        Curve {
            mean: self.mean,
            ci95,
        }
    }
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
        let mut arms_rng = Stream::new(cfg.seed, 2 * r);
        for q in &mut self.q {
            *q = gauss.sample(&mut arms_rng);
        }
        let q_max = self
            .q
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, fastmath::max);
        let mut rng = Stream::new(cfg.seed, 2 * r + 1);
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
                    // η is floored so that the schedule never leaves the λ solve's range.
                    eta = fastmath::max(eta * cfg.decay, ranges::SOLVE_ETA.min);
                }
            }
        }
    }

    fn ucb_choice(&self, t: usize) -> usize {
        if let Some(a) = self.pulls.iter().position(|&n| n == 0) {
            return a;
        }
        let log_t = 2.0 * fastmath::ln(t as f64);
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
