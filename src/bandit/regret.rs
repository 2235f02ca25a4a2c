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
use crate::core::error::{check_finite_vec, Error, VectorReason};
use crate::core::parallel::Execution;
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

/// The regret experiment's parameters (`eppo regret`, the page's regret run,
/// a sweep's protocol); [`Default`] is the paper's protocol (Fig. 2) with the
/// KL learner; `alpha: null` is UCB1. [`Regret::check`] validates it once into
/// the [`ValidRegret`] that the runs take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Regret {
    /// Alpha of the learner (or --ucb; in JSON, null for UCB1).
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, required_unless_present = "ucb")
    )]
    pub alpha: Option<f64>,
    /// Run UCB1 instead.
    #[cfg_attr(feature = "clap", arg(long, conflicts_with = "alpha"))]
    #[serde(skip)]
    pub ucb: bool,
    /// Number of arms.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().arms, allow_negative_numbers = true))]
    pub arms: usize,
    /// Steps per run.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().horizon, allow_negative_numbers = true))]
    pub horizon: usize,
    /// Independent runs.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().runs, allow_negative_numbers = true))]
    pub runs: usize,
    /// Steps between policy updates.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().update_every, allow_negative_numbers = true))]
    pub update_every: usize,
    /// Initial temperature.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().eta0, allow_negative_numbers = true))]
    pub eta0: f64,
    /// Eta multiplier after each update.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().decay, allow_negative_numbers = true))]
    pub decay: f64,
    /// Reward standard deviation.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().noise, allow_negative_numbers = true))]
    pub noise: f64,
    /// Seed (printed back).
    #[cfg_attr(feature = "clap", arg(long, default_value = "random", value_parser = crate::numerics::random::parse_seed, allow_negative_numbers = true))]
    pub seed: u64,
}

impl Default for Regret {
    fn default() -> Self {
        Regret {
            alpha: Some(1.0),
            ucb: false,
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

impl Regret {
    /// The paper's protocol for learner `alpha` (`None`: UCB1) with `runs` runs.
    pub fn paper(alpha: Option<f64>, runs: usize, seed: u64) -> Regret {
        Regret {
            alpha,
            runs,
            seed,
            ..Regret::default()
        }
    }

    /// The learner: UCB1 for `alpha: None` or `ucb`.
    pub fn learner(&self) -> Learner {
        match self.alpha {
            Some(a) if !self.ucb => Learner::Alpha(a),
            _ => Learner::Ucb,
        }
    }

    /// Checks the table of [`crate::core::ranges`], budgets included, once.
    ///
    /// # Errors
    /// Names the first parameter out of range or budget exceeded.
    pub fn check(&self) -> Result<ValidRegret, Error> {
        if let Learner::Alpha(a) = self.learner() {
            ranges::ALPHA.check(a)?;
        }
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
        Ok(ValidRegret {
            params: self.clone(),
            learner: self.learner(),
        })
    }

    /// Checks the settings and runs the experiment: the one way to run it.
    /// The runs go on `exec`'s threads and are merged in run order, so the
    /// report has the same bits for every thread count; `exec` hears of each
    /// finished run and its cancel flag stops the runs.
    ///
    /// # Errors
    /// As [`Regret::check`]; `exec`'s threads out of [`ranges::THREADS`];
    /// [`Error::Cancelled`] when `exec` was cancelled before the last run.
    ///
    /// # Examples
    /// ```
    /// use eppo::bandit::regret::Regret;
    /// use eppo::core::parallel::Execution;
    ///
    /// let small = Regret { runs: 2, horizon: 30, ..Regret::default() };
    /// let report = small.run(&mut Execution::new()).unwrap();
    /// assert_eq!(report.curve.mean.len(), 30);
    /// ```
    pub fn run(&self, exec: &mut Execution) -> Result<RegretReport, Error> {
        let valid = self.check()?;
        ranges::THREADS.check(exec.thread_count())?;
        Ok(RegretReport {
            seed: self.seed,
            curve: valid.curve(exec)?,
        })
    }
}

/// What the regret experiment returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegretReport {
    /// The seed used.
    pub seed: u64,
    /// The curve.
    #[serde(flatten)]
    pub curve: Curve,
}

/// Settings that passed [`Regret::check`]: what the runs take, so nothing
/// validates twice. Also the piece API of a worker pool that computes runs
/// `start..end` apart ([`ValidRegret::runs`]) and folds them in run order
/// ([`ValidRegret::fold`], [`ValidRegret::finish`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ValidRegret {
    params: Regret,
    learner: Learner,
}

/// Mean pseudo-regret `C_1 … C_T` over runs and its 95% half-width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Mean of `C_n` over runs, n = 1 … T.
    pub mean: Vec<f64>,
    /// `1.96·sd/√runs` of `C_n`.
    pub ci95: Vec<f64>,
}

impl ValidRegret {
    /// The settings checked.
    pub fn params(&self) -> &Regret {
        &self.params
    }

    /// The learner.
    pub fn learner(&self) -> Learner {
        self.learner
    }

    /// All runs on `exec`'s threads, folded in run order; `exec.report(done)`
    /// after each run is the fold's go-on test.
    fn curve(&self, exec: &mut Execution) -> Result<Curve, Error> {
        let horizon = self.params.horizon;
        let mut acc = CurveAccumulator::new(horizon);
        // At most 1 M values of C_n (and at most 64 runs) waiting per thread:
        // the window by which the workers may run ahead of the fold.
        let block = (1 << 20) / horizon;
        crate::core::parallel::fold_runs(
            self.params.runs,
            exec.thread_count(),
            block.clamp(1, 64),
            |r| self.play_one(r),
            |r, c| {
                acc.push(&c);
                exec.report(r + 1)
            },
        )
        .map_err(|_| Error::Cancelled)?;
        Ok(acc.finish())
    }

    /// The pseudo-regret curves `C_1 … C_T` of runs `runs` (a sub-range of
    /// `0..runs`), one vector per run in run order: the piece of the
    /// experiment one worker computes; [`ValidRegret::fold`] merges them.
    /// `exec.report(done)` after each run of the piece (its threads unused:
    /// a piece is one worker's).
    ///
    /// # Errors
    /// `runs` not inside `0..runs`; [`Error::Cancelled`] when `exec` says stop.
    pub fn runs(
        &self,
        runs: std::ops::Range<usize>,
        exec: &mut Execution,
    ) -> Result<Vec<Vec<f64>>, Error> {
        if runs.start > runs.end || runs.end > self.params.runs {
            return Err(Error::Parameter {
                name: "runs",
                value: runs.end as f64,
                allowed: "a range start..end with start ≤ end ≤ runs",
            });
        }
        let start = runs.start;
        let mut out = Vec::with_capacity(runs.len());
        for r in runs {
            out.push(self.play_one(r));
            if !exec.report(r + 1 - start) {
                return Err(Error::Cancelled);
            }
        }
        Ok(out)
    }

    /// An empty accumulator for this experiment's curves.
    pub fn accumulator(&self) -> CurveAccumulator {
        CurveAccumulator::new(self.params.horizon)
    }

    /// Folds the next runs' curves into `acc`, which holds runs `0..acc.runs()`:
    /// `flat` is whole runs, run after run (`k × horizon` values, as
    /// [`ValidRegret::runs`] makes them), so that folding the pieces of any
    /// split of `0..runs` in run order gives the bits of [`Regret::run`].
    ///
    /// # Errors
    /// An accumulator of another horizon, `flat` not whole runs or not finite,
    /// or more runs than `runs` in all.
    pub fn fold(&self, acc: &mut CurveAccumulator, flat: &[f64]) -> Result<(), Error> {
        let (horizon, runs) = (self.params.horizon, self.params.runs);
        acc.check_horizon(horizon)?;
        // Compared without adding: acc.runs comes from the caller (the page's workers).
        if flat.len() % horizon != 0 || acc.runs > runs || flat.len() / horizon > runs - acc.runs {
            return Err(Error::Vector {
                name: "runs",
                reason: VectorReason::NotWholeRuns {
                    values: flat.len(),
                    horizon,
                    runs,
                    folded: acc.runs,
                },
            });
        }
        if !flat.is_empty() {
            check_finite_vec("runs", flat)?;
        }
        for c in flat.chunks_exact(horizon) {
            acc.push(c);
        }
        Ok(())
    }

    /// The curve of an accumulator that holds all the runs.
    ///
    /// # Errors
    /// An accumulator of another horizon, or runs missing.
    pub fn finish(&self, acc: CurveAccumulator) -> Result<Curve, Error> {
        acc.check_horizon(self.params.horizon)?;
        if acc.runs != self.params.runs {
            return Err(Error::Vector {
                name: "runs",
                reason: VectorReason::RunsMissing {
                    folded: acc.runs,
                    runs: self.params.runs,
                },
            });
        }
        Ok(acc.finish())
    }

    /// Run `r` alone.
    fn play_one(&self, r: usize) -> Vec<f64> {
        let mut regret = vec![0.0; self.params.horizon];
        Run::new(self.params.arms).play(&self.params, self.learner, r as u64, &mut regret);
        regret
    }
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
    /// `mean` or `m2` empty or not finite, or of different lengths.
    pub fn from_parts(mean: Vec<f64>, m2: Vec<f64>, runs: usize) -> Result<Self, Error> {
        check_finite_vec("mean", &mean)?;
        check_finite_vec("m2", &m2)?;
        if mean.len() != m2.len() {
            return Err(Error::Vector {
                name: "m2",
                reason: VectorReason::CurveLength {
                    len: m2.len(),
                    of: "a mean",
                    expected: mean.len(),
                },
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
            reason: VectorReason::CurveLength {
                len: self.mean.len(),
                of: "a horizon",
                expected: horizon,
            },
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
    fn play(&mut self, cfg: &Regret, learner: Learner, r: u64, regret: &mut [f64]) {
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
                    // A step whose λ solve did not converge is not taken: the policy stays.
                    let l = improve_into(&self.policy, &self.estimate, alpha, eta, &mut self.next);
                    if l.termination.converged() {
                        std::mem::swap(&mut self.policy, &mut self.next);
                        cumulative(&self.policy, &mut self.cdf);
                    }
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
