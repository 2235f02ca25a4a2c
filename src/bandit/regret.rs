//! The regret experiment of the paper's Figures 2 and 3, and UCB1 on the same arms.
//!
//! Per run: `Q(a) ~ N(0, 1)`, rewards `N(Q(a), noise²)`, estimates are sample
//! means (0 for an arm not yet pulled). The α-learner starts uniform and every
//! `update_every` steps applies the bandit improvement with the estimates as
//! advantages, then multiplies η by `decay`. Pseudo-regret
//! `C_n = n·Q_max − Σ_{t<n} Q(a_t)`; the band is `1.96·sd/√runs`.
//! Run `r` draws its arms from stream `2r` and its pulls from stream `2r + 1`
//! of the seed, so every learner sees the same arms.

use crate::bandit::learner::{Learner, LearnerName, Player};
use crate::core::error::{check_finite_vec, Error, SettingsReason, VectorReason};
use crate::core::parallel::Execution;
use crate::core::ranges::{self, product};
use crate::numerics::fastmath;
use crate::numerics::random::{Gauss, Stream};
use serde::{Deserialize, Serialize};

/// The arms, noise and runs of an experiment, unless given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// The paper's (§5.1): 20 arms, `Q ~ N(0, 1)`, noise 0.5, 400 runs.
    #[default]
    Paper,
    /// Sutton and Barto's 10-armed testbed (§2.3): 10 arms, `q* ~ N(0, 1)`,
    /// noise 1, 2000 runs.
    SuttonBarto,
}

/// What a protocol sets: arms, noise, runs and horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProtocolSizes {
    /// The protocol.
    pub protocol: Protocol,
    /// Arms.
    pub arms: usize,
    /// Reward standard deviation.
    pub noise: f64,
    /// Runs.
    pub runs: usize,
    /// Steps per run.
    pub horizon: usize,
}

impl Protocol {
    /// Every protocol.
    pub const ALL: [Protocol; 2] = [Protocol::Paper, Protocol::SuttonBarto];

    /// The name as the CLI and JSON spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            Protocol::Paper => "paper",
            Protocol::SuttonBarto => "sutton-barto",
        }
    }

    /// What the protocol sets.
    pub fn sizes(self) -> ProtocolSizes {
        let (arms, noise, runs) = match self {
            Protocol::Paper => (20, 0.5, 400),
            Protocol::SuttonBarto => (10, 1.0, 2000),
        };
        ProtocolSizes {
            protocol: self,
            arms,
            noise,
            runs,
            horizon: 1000,
        }
    }
}

/// The regret experiment's parameters (`eppo regret`, the page's regret run,
/// a sweep's protocol); [`Default`] is the paper's protocol (Fig. 2) with the
/// KL learner. `arms`, `noise` and `runs` left out are the protocol's; the
/// learners' options left out are their defaults, and a baseline's option
/// given to another learner is refused (the α learner's `eta0`, `decay` and
/// `update_every` have defaults, and are checked but unused by the others).
/// Without `learner`, `alpha: null` is UCB1, as before learners had names.
/// [`Regret::check`] validates it once into the
/// [`ValidRegret`] that the runs take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Regret {
    /// The learner.
    #[cfg_attr(feature = "clap", arg(long, value_enum, conflicts_with = "ucb"))]
    pub learner: Option<LearnerName>,
    /// Alpha of the alpha learner (other learners ignore it, and eta0, decay, update-every).
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, required_unless_present_any = ["ucb", "learner"], required_if_eq("learner", "alpha"))
    )]
    pub alpha: Option<f64>,
    /// Run UCB1: --learner ucb.
    #[cfg_attr(feature = "clap", arg(long, conflicts_with = "alpha"))]
    #[serde(skip)]
    pub ucb: bool,
    /// The protocol: arms, noise and runs unless given.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Protocol::Paper))]
    pub protocol: Protocol,
    /// Number of arms [default: the protocol's, 20 or 10].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub arms: Option<usize>,
    /// Steps per run.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().horizon, allow_negative_numbers = true))]
    pub horizon: usize,
    /// Independent runs [default: the protocol's, 400 or 2000].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub runs: Option<usize>,
    /// Steps between policy updates.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().update_every, allow_negative_numbers = true))]
    pub update_every: usize,
    /// Initial temperature.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().eta0, allow_negative_numbers = true))]
    pub eta0: f64,
    /// Eta multiplier after each update.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Regret::default().decay, allow_negative_numbers = true))]
    pub decay: f64,
    /// Reward standard deviation [default: the protocol's, 0.5 or 1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub noise: Option<f64>,
    /// UCB's bonus factor c in c·sqrt(ln t / n) [default: sqrt(2), UCB1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub ucb_c: Option<f64>,
    /// Thompson's prior mean [default: 0].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub prior_mean: Option<f64>,
    /// Thompson's prior standard deviation [default: 1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub prior_sd: Option<f64>,
    /// Epsilon-greedy's epsilon [default: 0.1].
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, conflicts_with = "epsilon_c")
    )]
    pub epsilon: Option<f64>,
    /// Epsilon-greedy's schedule epsilon_t = min(1, c/t) instead of a fixed epsilon.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub epsilon_c: Option<f64>,
    /// Exp3's and Tsallis-INF's bound b: rewards mapped from [-b, b] to [0, 1] [default: 4].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub reward_bound: Option<f64>,
    /// Tsallis-INF's c in the learning rate c/sqrt(t) [default: 4, Zimmert and Seldin's tuning for the reduced-variance estimate].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub tsallis_rate: Option<f64>,
    /// KL-UCB's c in the budget ln t + c ln ln t [default: 0].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub kl_c: Option<f64>,
    /// Softmax's temperature tau [default: 0.1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub tau: Option<f64>,
    /// Seed (printed back).
    #[cfg_attr(feature = "clap", arg(long, default_value = "random", value_parser = crate::numerics::random::parse_seed, allow_negative_numbers = true))]
    pub seed: u64,
}

impl Default for Regret {
    fn default() -> Self {
        Regret {
            learner: None,
            alpha: Some(1.0),
            ucb: false,
            protocol: Protocol::Paper,
            arms: None,
            horizon: 1000,
            runs: None,
            update_every: 20,
            eta0: 1.0,
            decay: 0.8,
            noise: None,
            ucb_c: None,
            prior_mean: None,
            prior_sd: None,
            epsilon: None,
            epsilon_c: None,
            reward_bound: None,
            tsallis_rate: None,
            kl_c: None,
            tau: None,
            seed: 0,
        }
    }
}

/// Every baseline option's default, by JSON name (UCB's c is UCB1's √2;
/// `epsilon_c` has none: without it ε is fixed).
pub const LEARNER_DEFAULTS: [(&str, f64); 8] = [
    ("ucb_c", std::f64::consts::SQRT_2),
    ("prior_mean", 0.0),
    ("prior_sd", 1.0),
    ("epsilon", DEFAULT_EPSILON),
    ("reward_bound", DEFAULT_REWARD_BOUND),
    ("tsallis_rate", DEFAULT_TSALLIS_RATE),
    ("kl_c", 0.0),
    ("tau", DEFAULT_TAU),
];
/// ε-greedy's ε.
pub const DEFAULT_EPSILON: f64 = 0.1;
/// Softmax's τ.
pub const DEFAULT_TAU: f64 = 0.1;
/// Tsallis-INF's c in `η_t = c/√t`: Zimmert and Seldin's Theorem 1 for the
/// reduced-variance estimate.
pub const DEFAULT_TSALLIS_RATE: f64 = 4.0;
/// The bound b of the map `[−b, b] → [0, 1]` (4 sd of either protocol's arm values Q; rewards beyond are clipped).
pub const DEFAULT_REWARD_BOUND: f64 = 4.0;

impl Regret {
    /// The paper's protocol for learner `alpha` (`None`: UCB1) with `runs` runs.
    pub fn paper(alpha: Option<f64>, runs: usize, seed: u64) -> Regret {
        Regret {
            alpha,
            runs: Some(runs),
            seed,
            ..Regret::default()
        }
    }

    /// `learner` on the paper's protocol with `runs` runs (the α learner at the default α = 1).
    pub fn with_learner(learner: LearnerName, runs: usize, seed: u64) -> Regret {
        Regret {
            learner: Some(learner),
            runs: Some(runs),
            seed,
            ..Regret::default()
        }
    }

    /// These settings for `learner`: the options of the other learners
    /// dropped, `ucb` folded into the name.
    pub fn for_learner(&self, learner: LearnerName) -> Regret {
        let mut r = Regret {
            learner: Some(learner),
            ucb: false,
            ..self.clone()
        };
        for (key, value) in r.learner_options_mut() {
            if !learner.options().contains(&key) {
                *value = None;
            }
        }
        r
    }

    /// The learner named: `--learner`, else UCB1 for `ucb` or `alpha: None`, else the α learner.
    pub fn learner_name(&self) -> LearnerName {
        match (self.learner, self.ucb, self.alpha) {
            (_, true, _) | (None, false, None) => LearnerName::Ucb,
            (Some(name), false, _) => name,
            (None, false, Some(_)) => LearnerName::Alpha,
        }
    }

    /// The arms, noise, runs and horizon: the protocol's where not given.
    pub fn sizes(&self) -> ProtocolSizes {
        let p = self.protocol.sizes();
        ProtocolSizes {
            arms: self.arms.unwrap_or(p.arms),
            noise: self.noise.unwrap_or(p.noise),
            runs: self.runs.unwrap_or(p.runs),
            horizon: self.horizon,
            ..p
        }
    }

    /// The baselines' options, by JSON name (those of [`ranges::LEARNER_REALS`]).
    fn learner_options_mut(&mut self) -> [(&'static str, &mut Option<f64>); 9] {
        [
            ("ucb_c", &mut self.ucb_c),
            ("prior_mean", &mut self.prior_mean),
            ("prior_sd", &mut self.prior_sd),
            ("epsilon", &mut self.epsilon),
            ("epsilon_c", &mut self.epsilon_c),
            ("reward_bound", &mut self.reward_bound),
            ("tsallis_rate", &mut self.tsallis_rate),
            ("kl_c", &mut self.kl_c),
            ("tau", &mut self.tau),
        ]
    }

    /// The learner with its options, the defaults where not given; an option
    /// of another learner, or two of one, is refused.
    fn resolve(&self) -> Result<Learner, Error> {
        let name = self.learner_name();
        // Checked for every learner: a bad value is refused even where unused.
        ranges::ETA0.check(self.eta0)?;
        ranges::DECAY.check(self.decay)?;
        ranges::UPDATE_EVERY.check(self.update_every)?;
        for (key, value) in self.clone().learner_options_mut() {
            let Some(v) = *value else { continue };
            if !name.options().contains(&key) {
                return Err(Error::Settings {
                    path: key.to_string(),
                    reason: SettingsReason::OtherLearner {
                        learner: name.as_str(),
                        options: name.options(),
                    },
                });
            }
            let range = ranges::LEARNER_REALS.iter().find(|r| r.name == key);
            range.expect("every baseline option has a range").check(v)?;
        }
        let or_default = |v: Option<f64>, key: &str| {
            v.unwrap_or_else(|| {
                let d = LEARNER_DEFAULTS.iter().find(|d| d.0 == key);
                d.expect("every option but epsilon_c has a default").1
            })
        };
        let bound = or_default(self.reward_bound, "reward_bound");
        Ok(match name {
            LearnerName::Alpha => {
                let alpha = self.alpha.ok_or(Error::Settings {
                    path: "alpha".to_string(),
                    reason: SettingsReason::Rule("the alpha learner needs an alpha"),
                })?;
                Learner::Alpha {
                    alpha: ranges::ALPHA.check(alpha)?,
                    eta0: self.eta0,
                    decay: self.decay,
                    update_every: self.update_every,
                }
            }
            LearnerName::Ucb => Learner::Ucb {
                c: or_default(self.ucb_c, "ucb_c"),
            },
            LearnerName::Thompson => Learner::Thompson {
                prior_mean: or_default(self.prior_mean, "prior_mean"),
                prior_sd: or_default(self.prior_sd, "prior_sd"),
            },
            LearnerName::EpsilonGreedy => {
                if self.epsilon.is_some() && self.epsilon_c.is_some() {
                    return Err(Error::Settings {
                        path: "epsilon_c".to_string(),
                        reason: SettingsReason::Rule(
                            "a fixed epsilon and a schedule epsilon_c are not both given",
                        ),
                    });
                }
                Learner::EpsilonGreedy {
                    epsilon: self
                        .epsilon_c
                        .is_none()
                        .then(|| or_default(self.epsilon, "epsilon")),
                    epsilon_c: self.epsilon_c,
                }
            }
            LearnerName::Exp3 => Learner::Exp3 {
                reward_bound: bound,
            },
            LearnerName::TsallisInf => Learner::TsallisInf {
                reward_bound: bound,
                rate: or_default(self.tsallis_rate, "tsallis_rate"),
            },
            LearnerName::KlUcb => Learner::KlUcb {
                c: or_default(self.kl_c, "kl_c"),
            },
            LearnerName::Softmax => Learner::Softmax {
                tau: or_default(self.tau, "tau"),
            },
        })
    }

    /// Checks the table of [`crate::core::ranges`], budgets included, once.
    ///
    /// # Errors
    /// Names the first parameter out of range, option of another learner or
    /// budget exceeded.
    pub fn check(&self) -> Result<ValidRegret, Error> {
        let learner = self.resolve()?;
        let sizes = self.sizes();
        ranges::REGRET_ARMS.check(sizes.arms)?;
        ranges::HORIZON.check(sizes.horizon)?;
        ranges::REGRET_RUNS.check(sizes.runs)?;
        ranges::NOISE.check(sizes.noise)?;
        let (runs, horizon, arms) = (sizes.runs as u64, sizes.horizon as u64, sizes.arms as u64);
        ranges::REGRET_PULLS.check(product(&[runs, horizon]))?;
        match learner {
            Learner::Alpha { update_every, .. } => {
                let updates = horizon / update_every as u64;
                ranges::REGRET_UPDATES.check(product(&[runs, updates, arms]))?;
            }
            _ => ranges::REGRET_ARM_STEPS.check(product(&[runs, horizon, arms]))?,
        }
        // UCB1's c² is exactly 2, so that its bonus has the bits of √(2 ln t / n).
        let ucb_c2 = self.ucb_c.map_or(2.0, |c| c * c);
        Ok(ValidRegret {
            params: self.clone(),
            learner,
            sizes,
            ucb_c2,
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
    /// let small = Regret { runs: Some(2), horizon: 30, ..Regret::default() };
    /// let report = small.run(&mut Execution::new()).unwrap();
    /// assert_eq!(report.curve.mean.len(), 30);
    /// ```
    pub fn run(&self, exec: &mut Execution) -> Result<RegretReport, Error> {
        let valid = self.check()?;
        let threads = exec.thread_count()?;
        Ok(valid.report(valid.curve(threads, exec)?))
    }
}

/// What the regret experiment returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegretReport {
    /// The seed used.
    pub seed: u64,
    /// The learner played, with its options.
    pub learner: Learner,
    /// The protocol, with the arms, noise, runs and horizon played.
    #[serde(flatten)]
    pub sizes: ProtocolSizes,
    /// The curves.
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
    sizes: ProtocolSizes,
    ucb_c2: f64,
}

/// Per step `n = 1 … T`, over runs: the mean pseudo-regret `C_n` and its 95%
/// half-width, the mean reward of step n and the fraction of runs that pulled
/// a best arm at step n (Sutton and Barto's Fig. 2.2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Mean of `C_n` over runs.
    pub mean: Vec<f64>,
    /// `1.96·sd/√runs` of `C_n`.
    pub ci95: Vec<f64>,
    /// Mean reward received at step n.
    pub average_reward: Vec<f64>,
    /// Fraction of runs whose step-n arm has the largest `Q`.
    pub optimal_action: Vec<f64>,
}

/// The values of one run in a piece: `C_1 … C_T`, then the rewards, then 1
/// or 0 per step for a best arm pulled or not.
pub const VALUES_PER_STEP: usize = 3;

impl ValidRegret {
    /// The settings checked.
    pub fn params(&self) -> &Regret {
        &self.params
    }

    /// The learner.
    pub fn learner(&self) -> Learner {
        self.learner
    }

    /// The arms, noise, runs and horizon played.
    pub fn sizes(&self) -> ProtocolSizes {
        self.sizes
    }

    /// The report of `curve`, this experiment's.
    pub fn report(&self, curve: Curve) -> RegretReport {
        RegretReport {
            seed: self.params.seed,
            learner: self.learner,
            sizes: self.sizes,
            curve,
        }
    }

    /// All runs on `exec`'s threads, folded in run order; `exec.report(done)`
    /// after each run is the fold's go-on test.
    fn curve(&self, threads: usize, exec: &mut Execution) -> Result<Curve, Error> {
        let horizon = self.sizes.horizon;
        let mut acc = CurveAccumulator::new(horizon);
        // At most 3 M values waiting per thread (and at most 64 runs):
        // the window by which the workers may run ahead of the fold.
        let block = (1 << 20) / horizon;
        crate::core::parallel::fold_runs(
            self.sizes.runs,
            threads,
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

    /// The values of runs `runs` (a sub-range of `0..runs`), one vector of
    /// [`VALUES_PER_STEP`]` × horizon` per run in run order: the piece of the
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
        if runs.start > runs.end || runs.end > self.sizes.runs {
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
        CurveAccumulator::new(self.sizes.horizon)
    }

    /// Folds the next runs into `acc`, which holds runs `0..acc.runs()`:
    /// `flat` is whole runs, run after run (`k × 3 × horizon` values, as
    /// [`ValidRegret::runs`] makes them), so that folding the pieces of any
    /// split of `0..runs` in run order gives the bits of [`Regret::run`].
    ///
    /// # Errors
    /// An accumulator of another horizon, `flat` not whole runs or not finite,
    /// or more runs than `runs` in all.
    pub fn fold(&self, acc: &mut CurveAccumulator, flat: &[f64]) -> Result<(), Error> {
        let (horizon, runs) = (self.sizes.horizon, self.sizes.runs);
        let width = VALUES_PER_STEP * horizon;
        acc.check_horizon(horizon)?;
        // Compared without adding: acc.runs comes from the caller (the page's workers).
        if !flat.len().is_multiple_of(width)
            || acc.runs > runs
            || flat.len() / width > runs - acc.runs
        {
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
        for c in flat.chunks_exact(width) {
            acc.push(c);
        }
        Ok(())
    }

    /// The curve of an accumulator that holds all the runs.
    ///
    /// # Errors
    /// An accumulator of another horizon, or runs missing.
    pub fn finish(&self, acc: CurveAccumulator) -> Result<Curve, Error> {
        acc.check_horizon(self.sizes.horizon)?;
        if acc.runs != self.sizes.runs {
            return Err(Error::Vector {
                name: "runs",
                reason: VectorReason::RunsMissing {
                    folded: acc.runs,
                    runs: self.sizes.runs,
                },
            });
        }
        Ok(acc.finish())
    }

    /// Run `r` alone.
    fn play_one(&self, r: usize) -> Vec<f64> {
        let ProtocolSizes {
            arms,
            noise,
            horizon,
            ..
        } = self.sizes;
        let mut out = vec![0.0; VALUES_PER_STEP * horizon];
        let mut player = Player::new(self.learner, self.ucb_c2, arms, noise, horizon);
        play(
            &mut player,
            self.params.seed,
            r as u64,
            arms,
            noise,
            &mut out,
        );
        out
    }
}

/// Welford's running mean and sum of squared deviations of `C_n` over runs,
/// fed run after run: `m_k = m_{k−1} + (c − m_{k−1})/k`,
/// `M_k = M_{k−1} + (c − m_{k−1})(c − m_k)`, and the sums of the rewards and
/// of the best-arm indicators. Fed in run order it is the same floating-point
/// computation however the runs were computed.
#[derive(Debug, Clone)]
pub struct CurveAccumulator {
    mean: Vec<f64>,
    m2: Vec<f64>,
    reward: Vec<f64>,
    optimal: Vec<f64>,
    runs: usize,
}

impl CurveAccumulator {
    /// An empty accumulator of curves of length `horizon`.
    pub fn new(horizon: usize) -> Self {
        CurveAccumulator {
            mean: vec![0.0; horizon],
            m2: vec![0.0; horizon],
            reward: vec![0.0; horizon],
            optimal: vec![0.0; horizon],
            runs: 0,
        }
    }

    /// The accumulator whose state is `(m_k, M_k, rewards, optimal, k)`: its
    /// [`Self::mean`], [`Self::m2`], [`Self::reward`], [`Self::optimal`] and
    /// [`Self::runs`] handed back (e.g. across a worker boundary).
    ///
    /// # Errors
    /// A vector empty or not finite, a negative `m2`, or lengths that differ.
    pub fn from_parts(
        mean: Vec<f64>,
        m2: Vec<f64>,
        reward: Vec<f64>,
        optimal: Vec<f64>,
        runs: usize,
    ) -> Result<Self, Error> {
        check_finite_vec("mean", &mean)?;
        for (name, v) in [("m2", &m2), ("reward", &reward), ("optimal", &optimal)] {
            check_finite_vec(name, v)?;
            if v.len() != mean.len() {
                return Err(Error::Vector {
                    name,
                    reason: VectorReason::CurveLength {
                        len: v.len(),
                        of: "a mean",
                        expected: mean.len(),
                    },
                });
            }
        }
        if m2.iter().any(|&s| s < 0.0) {
            return Err(Error::Vector {
                name: "m2",
                reason: VectorReason::Rule("a sum of squares, never negative"),
            });
        }
        Ok(CurveAccumulator {
            mean,
            m2,
            reward,
            optimal,
            runs,
        })
    }

    /// The running mean `m_k` of `C_1 … C_T`.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The running sums of squared deviations `M_k`.
    pub fn m2(&self) -> &[f64] {
        &self.m2
    }

    /// The sums of the rewards of each step.
    pub fn reward(&self) -> &[f64] {
        &self.reward
    }

    /// The runs that pulled a best arm, per step.
    pub fn optimal(&self) -> &[f64] {
        &self.optimal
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

    /// Adds the next run: `C_1 … C_T`, its rewards and its best-arm indicators.
    pub fn push(&mut self, run: &[f64]) {
        let t = self.mean.len();
        let (regret, rest) = run.split_at(t);
        let (reward, optimal) = rest.split_at(t);
        self.runs += 1;
        let k = self.runs as f64;
        for ((m, s), &c) in self.mean.iter_mut().zip(self.m2.iter_mut()).zip(regret) {
            let d = c - *m;
            *m += d / k;
            *s += d * (c - *m);
        }
        for (sum, &x) in self.reward.iter_mut().zip(reward) {
            *sum += x;
        }
        for (sum, &x) in self.optimal.iter_mut().zip(optimal) {
            *sum += x;
        }
    }

    /// The means and `1.96·sd/√runs` (0 for one run).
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
        let per_run = |v: Vec<f64>| v.into_iter().map(|x| x / n).collect();
        Curve {
            mean: self.mean,
            ci95,
            average_reward: per_run(self.reward),
            optimal_action: per_run(self.optimal),
        }
    }
}

/// Run `r`: its arms from stream `2r`, its pulls from stream `2r + 1`;
/// writes `C_1 … C_T`, the rewards and the best-arm indicators into `out`.
fn play(player: &mut Player, seed: u64, r: u64, arms: usize, noise: f64, out: &mut [f64]) {
    let mut gauss = Gauss::default();
    let mut arms_rng = Stream::new(seed, 2 * r);
    let q: Vec<f64> = (0..arms).map(|_| gauss.sample(&mut arms_rng)).collect();
    let q_max = q.iter().copied().fold(f64::NEG_INFINITY, fastmath::max);
    let mut rng = Stream::new(seed, 2 * r + 1);
    let mut gauss = Gauss::default();
    player.reset();
    let horizon = out.len() / VALUES_PER_STEP;
    let (regret, rest) = out.split_at_mut(horizon);
    let (rewards, optimal) = rest.split_at_mut(horizon);
    let mut c = 0.0;
    for t in 0..horizon {
        let a = player.choose(t, &mut rng, &mut gauss);
        let reward = q[a] + noise * gauss.sample(&mut rng);
        player.observe(t, a, reward);
        c += q_max - q[a];
        regret[t] = c;
        rewards[t] = reward;
        optimal[t] = if q[a] >= q_max { 1.0 } else { 0.0 };
    }
}
