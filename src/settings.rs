//! One typed settings struct per experiment, shared by the CLI (clap derive),
//! the wasm boundary (serde), the figures, the benchmarks and the tests.
//!
//! Each struct is `Serialize + Deserialize` (unknown fields refused) with a
//! [`Default`], the paper's presets as constructors, one `check()` against the
//! table of [`crate::ranges`] (ranges and work budgets, checked before anything
//! is allocated), and a `run()` returning the serialisable result that the CLI
//! prints and the page receives. [`catalog`] gathers the defaults, presets,
//! ranges and budgets for the page.
//!
//! A new option is one field here (with its doc comment, which is also the
//! CLI's help) plus its use.

use crate::approx::{
    self,
    tasks::{Lqr, Pendulum, Riccati, Task},
    TaskName,
};
use crate::bandit::{self, regime, Trajectory, Update};
use crate::envs::{chain, ChainParams, EnvName, Grid, Preset};
use crate::error::{printable, short, Error};
use crate::mdp::Mdp;
use crate::policy_iteration::{self as pi, Iteration, Mode, Runner, Temperature};
use crate::ranges::{self, product};
use crate::regret::{self, Curve, Learner};
use crate::sampling::normals;
use clap::{Args, ValueEnum};
use serde::{Deserialize, Serialize};

/// A list of numbers, given on the command line as `1,2,3`. (A type alias so
/// that clap reads it as one value.)
pub type Numbers = Vec<f64>;

/// Parses `1, 2,3` into numbers.
///
/// # Errors
/// A message naming the entry that is not a number.
pub fn parse_numbers(s: &str) -> Result<Numbers, String> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("expected comma-separated numbers, got '{}'", printable(x)))
        })
        .collect()
}

fn check_len(name: &'static str, v: &[f64], count: ranges::Count) -> Result<(), Error> {
    if v.len() as u64 > count.max {
        return Err(Error::Vector {
            name,
            reason: format!("has {} entries, at most {} are allowed", v.len(), count.max),
        });
    }
    Ok(())
}

/// `D_α(p‖q)` between two distributions (`eppo divergence`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct Divergence {
    /// The divergence's alpha.
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Comma-separated distribution p.
    #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
    pub p: Numbers,
    /// Comma-separated distribution q.
    #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
    pub q: Numbers,
}

impl Default for Divergence {
    fn default() -> Self {
        Divergence {
            alpha: 0.5,
            p: vec![0.5, 0.5],
            q: vec![0.25, 0.75],
        }
    }
}

/// What `divergence` returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DivergenceValue {
    /// α, echoed.
    pub alpha: f64,
    /// `D_α(p‖q)`; `null` (JSON has no ∞) exactly where it is +∞, which
    /// `infinite` says, so that `null` never reads as "not computed".
    pub value: f64,
    /// Whether `D_α(p‖q) = +∞` (q = 0 where p > 0 for α ≥ 1, or p = 0 where q > 0 for α ≤ 0).
    pub infinite: bool,
}

impl Divergence {
    /// # Errors
    /// α outside [`ranges::ALPHA`], vectors longer than [`ranges::LENGTH`].
    pub fn check(&self) -> Result<(), Error> {
        ranges::ALPHA.check(self.alpha)?;
        check_len("p", &self.p, ranges::LENGTH)?;
        check_len("q", &self.q, ranges::LENGTH)
    }

    /// # Errors
    /// As [`Divergence::check`] and [`crate::divergence::divergence`].
    pub fn run(&self) -> Result<DivergenceValue, Error> {
        self.check()?;
        let value = crate::divergence::divergence(self.alpha, &self.p, &self.q)?;
        Ok(DivergenceValue {
            alpha: self.alpha,
            value,
            infinite: value == f64::INFINITY,
        })
    }
}

/// Arm values `Q(a) ~ N(0, 1)` drawn from a seed (the page's bandit).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct Arms {
    /// Number of arms.
    #[arg(long, default_value_t = Arms::default().arms, allow_negative_numbers = true)]
    pub arms: usize,
    /// Seed of the values (stream 0).
    #[arg(long, default_value_t = Arms::default().seed, allow_negative_numbers = true)]
    pub seed: u64,
}

impl Default for Arms {
    /// Figure 1's ten arms.
    fn default() -> Self {
        Arms { arms: 10, seed: 1 }
    }
}

impl Arms {
    /// # Errors
    /// `arms` outside [`ranges::ARMS`].
    pub fn check(&self) -> Result<(), Error> {
        ranges::ARMS.check(self.arms).map(drop)
    }

    /// # Errors
    /// As [`Arms::check`].
    pub fn values(&self) -> Result<Vec<f64>, Error> {
        self.check()?;
        Ok(normals(self.arms, self.seed))
    }
}

/// One bandit policy improvement step (`eppo bandit-step`, paper §5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct BanditStep {
    /// The divergence's alpha.
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Temperature eta > 0.
    #[arg(long, allow_negative_numbers = true)]
    pub eta: f64,
    /// Comma-separated arm values.
    #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
    pub q: Numbers,
    /// Comma-separated current policy [default: uniform].
    #[arg(long, value_parser = parse_numbers, allow_hyphen_values = true)]
    pub pi0: Option<Numbers>,
}

impl Default for BanditStep {
    fn default() -> Self {
        BanditStep {
            alpha: 1.0,
            eta: 2.0,
            q: normals(Arms::default().arms, Arms::default().seed),
            pi0: None,
        }
    }
}

impl BanditStep {
    /// # Errors
    /// α, η out of range, more than [`ranges::ARMS`] arms.
    pub fn check(&self) -> Result<(), Error> {
        ranges::ALPHA.check(self.alpha)?;
        ranges::ETA.check(self.eta)?;
        check_len("q", &self.q, ranges::ARMS)
    }

    /// # Errors
    /// As [`BanditStep::check`] and [`bandit::improve`].
    pub fn run(&self) -> Result<Update, Error> {
        self.check()?;
        let pi0 = self
            .pi0
            .clone()
            .unwrap_or_else(|| bandit::uniform(self.q.len()));
        bandit::improve(&pi0, &self.q, self.alpha, self.eta)
    }
}

/// Improvement steps with fixed values (`eppo bandit-run`, paper Fig. 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct BanditRun {
    /// The step repeated (`pi0` is the initial policy).
    #[command(flatten)]
    pub step: BanditStep,
    /// Number of steps.
    #[arg(long, allow_negative_numbers = true)]
    pub iterations: usize,
}

impl Default for BanditRun {
    fn default() -> Self {
        BanditRun {
            step: BanditStep::default(),
            iterations: 20,
        }
    }
}

/// What `bandit-run` returns: `π_0 … π_N`, λ of each step and the shape of each policy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BanditRunReport {
    /// The trajectory.
    #[serde(flatten)]
    pub trajectory: Trajectory,
    /// [`bandit::Regime`] label of each policy.
    pub regimes: Vec<&'static str>,
}

impl BanditRun {
    /// Figure 1: ten arms from seed 1, η = 2, ten steps.
    pub fn fig1(alpha: f64) -> BanditRun {
        BanditRun {
            step: BanditStep {
                alpha,
                eta: 2.0,
                ..BanditStep::default()
            },
            iterations: FIG1_ITERATIONS[FIG1_ITERATIONS.len() - 1],
        }
    }

    /// # Errors
    /// α, η, iterations out of range; the output budget [`ranges::BANDIT_OUTPUT`].
    pub fn check(&self) -> Result<(), Error> {
        self.step.check()?;
        ranges::BANDIT_ITERATIONS.check(self.iterations)?;
        let arms = self.step.q.len() as u64;
        ranges::BANDIT_OUTPUT.check(product(&[arms, self.iterations as u64 + 1]))
    }

    /// # Errors
    /// As [`BanditRun::check`] and [`bandit::iterate`].
    pub fn run(&self) -> Result<BanditRunReport, Error> {
        self.check()?;
        let s = &self.step;
        let t = bandit::iterate(s.pi0.as_deref(), &s.q, s.alpha, s.eta, self.iterations)?;
        let regimes = t.policies.iter().map(|p| regime(p).label()).collect();
        Ok(BanditRunReport {
            trajectory: t,
            regimes,
        })
    }
}

/// Parses a seed, or `random` for one from the operating system.
///
/// # Errors
/// Not a non-negative integer.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    if s == "random" {
        return Ok(crate::sampling::os_seed());
    }
    s.trim().parse().map_err(|_| {
        format!(
            "expected a non-negative integer or 'random', got '{}'",
            printable(s)
        )
    })
}

/// The regret experiment (`eppo regret`, paper Figs. 2 and 3); `alpha: null` is UCB1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct Regret {
    /// Alpha of the learner (or --ucb; in JSON, null for UCB1).
    #[arg(long, allow_negative_numbers = true, required_unless_present = "ucb")]
    pub alpha: Option<f64>,
    /// Run UCB1 instead.
    #[arg(long, conflicts_with = "alpha")]
    #[serde(skip)]
    pub ucb: bool,
    /// Number of arms.
    #[arg(long, default_value_t = Regret::default().arms, allow_negative_numbers = true)]
    pub arms: usize,
    /// Steps per run.
    #[arg(long, default_value_t = Regret::default().horizon, allow_negative_numbers = true)]
    pub horizon: usize,
    /// Independent runs.
    #[arg(long, default_value_t = Regret::default().runs, allow_negative_numbers = true)]
    pub runs: usize,
    /// Steps between policy updates.
    #[arg(long, default_value_t = Regret::default().update_every, allow_negative_numbers = true)]
    pub update_every: usize,
    /// Initial temperature.
    #[arg(long, default_value_t = Regret::default().eta0, allow_negative_numbers = true)]
    pub eta0: f64,
    /// Eta multiplier after each update.
    #[arg(long, default_value_t = Regret::default().decay, allow_negative_numbers = true)]
    pub decay: f64,
    /// Reward standard deviation.
    #[arg(long, default_value_t = Regret::default().noise, allow_negative_numbers = true)]
    pub noise: f64,
    /// Seed (printed back).
    #[arg(long, default_value = "random", value_parser = parse_seed, allow_negative_numbers = true)]
    pub seed: u64,
}

impl Default for Regret {
    /// The paper's protocol (Fig. 2) with the KL learner.
    fn default() -> Self {
        let c = regret::Config::default();
        Regret {
            alpha: Some(1.0),
            ucb: false,
            arms: c.arms,
            horizon: c.horizon,
            runs: c.runs,
            update_every: c.update_every,
            eta0: c.eta0,
            decay: c.decay,
            noise: c.noise,
            seed: c.seed,
        }
    }
}

/// What `regret` returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegretReport {
    /// The seed used.
    pub seed: u64,
    /// The curve.
    #[serde(flatten)]
    pub curve: Curve,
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

    /// The learner.
    pub fn learner(&self) -> Learner {
        match self.alpha {
            Some(a) if !self.ucb => Learner::Alpha(a),
            _ => Learner::Ucb,
        }
    }

    /// The protocol's parameters.
    pub fn config(&self) -> regret::Config {
        regret::Config {
            arms: self.arms,
            horizon: self.horizon,
            runs: self.runs,
            update_every: self.update_every,
            eta0: self.eta0,
            decay: self.decay,
            noise: self.noise,
            seed: self.seed,
        }
    }

    /// # Errors
    /// A parameter out of range, or a budget exceeded.
    pub fn check(&self) -> Result<(), Error> {
        if let Some(a) = self.alpha {
            ranges::ALPHA.check(a)?;
        }
        self.config().validate()
    }

    /// Runs it, calling `progress(runs_done)` after each run (`false` cancels).
    ///
    /// # Errors
    /// As [`Regret::check`]; [`Error::Cancelled`].
    pub fn run(&self, progress: impl FnMut(usize) -> bool) -> Result<RegretReport, Error> {
        self.run_threads(1, progress)
    }

    /// As [`Regret::run`], the runs on `threads` threads (0: all cores),
    /// merged in run order: the same report for every thread count.
    ///
    /// # Errors
    /// As [`Regret::run`], or `threads` out of [`ranges::THREADS`].
    pub fn run_threads(
        &self,
        threads: usize,
        progress: impl FnMut(usize) -> bool,
    ) -> Result<RegretReport, Error> {
        self.check()?;
        ranges::THREADS.check(threads)?;
        Ok(RegretReport {
            seed: self.seed,
            curve: regret::regret_threads(&self.config(), self.learner(), threads, progress)?,
        })
    }
}

/// The environment: a named one, optionally with an edited grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct Env {
    /// chain, cliffwalking or frozenlake.
    #[arg(long = "env", value_parser = EnvName::parse)]
    pub name: EnvName,
    /// Edited map rows (grid environments only).
    #[arg(skip)]
    pub map: Option<Vec<String>>,
    /// Entering-reward overrides `(row·width + column, reward)`.
    #[arg(skip)]
    pub rewards: Vec<(usize, f64)>,
    /// Probability that the intended move happens [default: the environment's].
    #[arg(long, allow_negative_numbers = true)]
    pub success: Option<f64>,
}

impl Default for Env {
    fn default() -> Self {
        Env {
            name: EnvName::Cliffwalking,
            map: None,
            rewards: Vec::new(),
            success: None,
        }
    }
}

/// What the page draws an environment from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvView {
    /// Number of states.
    pub states: usize,
    /// Number of actions.
    pub actions: usize,
    /// The start state.
    pub start: usize,
    /// Grid rows, or `None` for the chain.
    pub map: Option<Vec<String>>,
    /// The moves `(row, column)` in action order (grids only).
    pub moves: Option<[(i32, i32); 4]>,
    /// The optimal gain.
    pub optimal_average_reward: f64,
    /// The environment's Appendix B settings.
    pub preset: Preset,
}

impl Env {
    /// The grid, if any, with the edits applied.
    ///
    /// # Errors
    /// A map beyond [`ranges::MAP_CELLS`] (checked before it is parsed), or
    /// a map or reward list given for the chain.
    pub fn grid(&self) -> Result<Option<Grid>, Error> {
        match self.name.grid() {
            None if self.map.is_some() || !self.rewards.is_empty() => Err(Error::Mdp(
                "the chain has no map: give map and rewards for grid environments only".into(),
            )),
            None => Ok(None),
            Some(mut g) => {
                if let Some(m) = &self.map {
                    let rows = m.len() as u64;
                    ranges::MAP_CELLS.check(rows)?;
                    let width = m.first().map_or(0, |r| r.chars().take(1 << 20).count());
                    ranges::MAP_CELLS.check(product(&[rows, width as u64]))?;
                    g.map.clone_from(m);
                }
                g.rewards.clone_from(&self.rewards);
                g.success = self.success.unwrap_or(g.success);
                Ok(Some(g))
            }
        }
    }

    /// Builds the MDP.
    ///
    /// # Errors
    /// As [`Env::grid`]; a malformed map.
    pub fn build(&self) -> Result<Mdp, Error> {
        if let Some(p) = self.success {
            ranges::SUCCESS.check(p)?;
        }
        match self.grid()? {
            None => chain(&ChainParams {
                success: self.success.unwrap_or(ChainParams::default().success),
                ..ChainParams::default()
            }),
            Some(g) => g.build(),
        }
    }

    /// The environment for drawing, with its optimal gain.
    ///
    /// # Errors
    /// As [`Env::build`]; the optimal gain's solver failing.
    pub fn view(&self) -> Result<EnvView, Error> {
        let grid = self.grid()?;
        let mdp = self.build()?;
        Ok(EnvView {
            states: mdp.states(),
            actions: mdp.actions(),
            start: mdp.start(),
            map: grid.as_ref().map(|g| g.map.clone()),
            moves: grid.as_ref().map(|g| g.moves),
            optimal_average_reward: mdp.optimal()?.gain,
            preset: self.name.preset(),
        })
    }
}

/// Exact (model known) or sampled (Algorithm 1 as written).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ValueEnum, Default)]
#[serde(rename_all = "lowercase")]
pub enum ModeName {
    /// ρ₀ from the long-run distribution under the true model.
    #[default]
    Exact,
    /// ρ₀ from `samples` transitions.
    Sampled,
}

/// Entropic proximal policy iteration (`eppo mdp`, paper §3, Fig. 4). Fields
/// left out (`null`) take the environment's Appendix B preset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct PolicyIteration {
    /// The environment.
    #[command(flatten)]
    pub env: Env,
    /// The divergence's alpha.
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: f64,
    /// exact or sampled.
    #[arg(long, value_enum, default_value_t = ModeName::Exact)]
    pub mode: ModeName,
    /// Initial temperature of eta_i = eta0 * decay^i [default: the environment's preset].
    #[arg(long, allow_negative_numbers = true)]
    pub eta0: Option<f64>,
    /// Temperature decay (1: fixed eta) [default: the environment's preset].
    #[arg(long, allow_negative_numbers = true)]
    pub decay: Option<f64>,
    /// Trust region D(rho||rho0) <= EPS instead of a schedule.
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["eta0", "decay"])]
    pub epsilon: Option<f64>,
    /// Policy iterations [default: the environment's preset].
    #[arg(long, allow_negative_numbers = true)]
    pub iterations: Option<usize>,
    /// Transitions per iteration, sampled mode [default: the environment's preset].
    #[arg(long, allow_negative_numbers = true)]
    pub samples: Option<usize>,
    /// Independent runs (mean and 95% band when > 1).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub runs: usize,
    /// Seed of the sampled mode.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Policy fit of the sampled mode: proximal (pi0 times the weights, the
    /// default) or ml (weighted maximum likelihood, Algorithm 1 as written).
    #[arg(long, value_enum, default_value_t = pi::Fit::default())]
    #[serde(default)]
    pub fit: pi::Fit,
}

impl Default for PolicyIteration {
    fn default() -> Self {
        PolicyIteration {
            env: Env::default(),
            alpha: 0.5,
            mode: ModeName::Exact,
            eta0: None,
            decay: None,
            epsilon: None,
            iterations: None,
            samples: None,
            runs: 1,
            seed: 0,
            fit: pi::Fit::default(),
        }
    }
}

/// What policy iteration returns: the first run in full, and per iteration
/// the mean gain over runs and its 95% half-width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyIterationReport {
    /// The optimal gain of the environment.
    pub optimal_average_reward: f64,
    /// Number of states.
    pub states: usize,
    /// Number of actions.
    pub actions: usize,
    /// The uniform starting policy, flat `S × A`.
    pub initial_policy: Vec<f64>,
    /// Every iteration of the first run.
    pub iterations: Vec<Iteration>,
    /// Mean gain over runs per iteration.
    pub mean_average_reward: Vec<f64>,
    /// Its 95% half-width (0 for one run).
    pub ci95: Vec<f64>,
}

impl PolicyIteration {
    /// Figure 4: the environment's Appendix B preset in sampled mode.
    pub fn fig4(name: EnvName, alpha: f64) -> PolicyIteration {
        let p = name.preset();
        PolicyIteration {
            env: Env {
                name,
                ..Env::default()
            },
            alpha,
            mode: ModeName::Sampled,
            eta0: Some(p.eta0),
            decay: Some(p.decay),
            iterations: Some(p.iterations),
            samples: Some(p.samples),
            runs: p.runs,
            ..PolicyIteration::default()
        }
    }

    /// The environment's Appendix B schedule in exact mode, one run.
    pub fn exact(name: EnvName, alpha: f64) -> PolicyIteration {
        PolicyIteration {
            mode: ModeName::Exact,
            samples: None,
            runs: 1,
            ..PolicyIteration::fig4(name, alpha)
        }
    }

    /// Iterations, with the preset filled in.
    pub fn iterations(&self) -> usize {
        self.iterations.unwrap_or(self.env.name.preset().iterations)
    }

    /// The solver's configuration, with the preset filled in.
    ///
    /// # Errors
    /// Both a trust region and a schedule given.
    pub fn config(&self) -> Result<pi::Config, Error> {
        let p = self.env.name.preset();
        let temperature = match (self.epsilon, self.eta0.or(self.decay)) {
            (Some(_), Some(_)) => {
                return Err(Error::Settings(
                    "give either epsilon (trust region) or eta0/decay (schedule), not both".into(),
                ))
            }
            (Some(epsilon), None) => Temperature::TrustRegion { epsilon },
            (None, _) => Temperature::Schedule {
                eta0: self.eta0.unwrap_or(p.eta0),
                decay: self.decay.unwrap_or(p.decay),
            },
        };
        let mode = match self.mode {
            ModeName::Exact => Mode::Exact,
            ModeName::Sampled => Mode::Sampled {
                samples: self.samples.unwrap_or(p.samples),
            },
        };
        Ok(pi::Config {
            alpha: self.alpha,
            temperature,
            mode,
            fit: self.fit,
            seed: self.seed,
        })
    }

    /// Checks every range and budget, and builds the environment.
    ///
    /// # Errors
    /// The first parameter out of range or budget exceeded.
    pub fn check(&self) -> Result<(pi::Config, Mdp), Error> {
        let cfg = self.config()?;
        ranges::ALPHA.check(cfg.alpha)?;
        match cfg.temperature {
            Temperature::Schedule { eta0, decay } => {
                ranges::ETA0.check(eta0)?;
                ranges::DECAY.check(decay)?;
            }
            Temperature::TrustRegion { epsilon } => {
                ranges::EPSILON.check(epsilon)?;
            }
        }
        let iterations = ranges::ITERATIONS.check(self.iterations())? as u64;
        let runs = ranges::RUNS.check(self.runs)? as u64;
        if let Mode::Sampled { samples } = cfg.mode {
            ranges::SAMPLES.check(samples)?;
            // A batch is `samples` transitions, then at most `samples` more
            // back to the start state.
            ranges::SAMPLED_TRANSITIONS.check(product(&[runs, iterations, 2 * samples as u64]))?;
        }
        let mdp = self.env.build()?;
        let (s, a) = (mdp.states() as u64, mdp.actions() as u64);
        // A trust-region step runs up to MAX_TRUST_EVALS inner solves.
        let solves = match cfg.temperature {
            Temperature::Schedule { .. } => 1,
            Temperature::TrustRegion { .. } => u64::from(crate::dual::MAX_TRUST_EVALS),
        };
        ranges::PI_WORK.check(product(&[runs, iterations, solves, s, s, s]))?;
        ranges::PI_OUTPUT.check(product(&[iterations, s, a]))?;
        cfg.validate()?;
        Ok((cfg, mdp))
    }

    /// A runner for stepping one run (the page's animation).
    ///
    /// # Errors
    /// As [`PolicyIteration::check`].
    pub fn runner(&self) -> Result<Runner, Error> {
        let (cfg, mdp) = self.check()?;
        Runner::new(mdp, cfg)
    }

    /// Runs it, calling `progress(runs_done)` after each run (`false` cancels).
    ///
    /// # Errors
    /// As [`PolicyIteration::check`]; a solver's error; [`Error::Cancelled`].
    pub fn run(&self, progress: impl FnMut(usize) -> bool) -> Result<PolicyIterationReport, Error> {
        self.run_threads(1, progress)
    }

    /// As [`PolicyIteration::run`], the runs on `threads` threads (0: all
    /// cores), merged in run order: the same report for every thread count.
    ///
    /// # Errors
    /// As [`PolicyIteration::run`], or `threads` out of [`ranges::THREADS`].
    pub fn run_threads(
        &self,
        threads: usize,
        progress: impl FnMut(usize) -> bool,
    ) -> Result<PolicyIterationReport, Error> {
        let (cfg, mdp) = self.check()?;
        ranges::THREADS.check(threads)?;
        let optimum = mdp.optimal()?;
        let out = pi::run_threads(&mdp, cfg, self.iterations(), self.runs, threads, progress)?;
        Ok(PolicyIterationReport {
            optimal_average_reward: optimum.gain,
            states: mdp.states(),
            actions: mdp.actions(),
            initial_policy: mdp.uniform_policy(),
            iterations: out.first,
            mean_average_reward: out.mean_average_reward,
            ci95: out.ci95,
        })
    }
}

/// Algorithm 1 with function approximation (`eppo fa`, paper §3.3–3.6):
/// the overrides of a task's published defaults ([`approx::Settings::for_task`]).
/// Fields left out (`null`) keep the task's default. The temperature is one
/// of `eta` (fixed), `eta0`/`decay` (schedule `η_i = η₀ aⁱ`) or `epsilon`
/// (trust region `D_α ≤ ε aⁱ`, with `decay` its decay); with none given the
/// task's default temperature is used (`decay` alone changes its decay).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Args)]
#[serde(default, deny_unknown_fields)]
pub struct FunctionApproximation {
    /// lqr1, lqr2, pendulum, chain, cliffwalking or frozenlake.
    #[arg(long, value_parser = parse_task)]
    pub task: TaskName,
    /// The divergence's alpha [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: Option<f64>,
    /// Fixed temperature eta.
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["eta0", "epsilon"])]
    pub eta: Option<f64>,
    /// Initial temperature of eta_i = eta0 * decay^i.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "epsilon")]
    pub eta0: Option<f64>,
    /// Decay of the schedule or of the trust region's epsilon.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "eta")]
    pub decay: Option<f64>,
    /// Trust region D(rho||rho0) <= EPS (eta optimised with the critic).
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// Random Fourier features (pendulum; the other tasks fix their own count).
    #[arg(long, allow_negative_numbers = true)]
    pub features: Option<usize>,
    /// One-step transitions per iteration [default: the task's].
    #[arg(long, allow_negative_numbers = true)]
    pub samples: Option<usize>,
    /// Iterations per run [default: the task's].
    #[arg(long, allow_negative_numbers = true)]
    pub iterations: Option<usize>,
    /// Independent runs (mean and 95% band per iteration) [default: the task's].
    #[arg(long, allow_negative_numbers = true)]
    pub runs: Option<usize>,
    /// Seed of the samples and of the Fourier features.
    #[arg(long, default_value_t = 0, value_parser = parse_seed)]
    pub seed: u64,
    /// Tabular tasks: each sample's reward and next-state features replaced by their means over the batch's samples of the same (s, a), the empirical model of `eppo mdp --mode sampled`, instead of one sample of s'.
    #[arg(long)]
    pub model_expectation: bool,
    /// Tabular tasks: after the samples, run on until back at the start state (at most as many again), as `eppo mdp --mode sampled` does.
    #[arg(long)]
    pub whole_cycles: bool,
    /// The softmax actor's ridge toward its previous parameters (discrete actions) [default: 1e-7].
    #[arg(long, allow_negative_numbers = true)]
    pub softmax_ridge: Option<f64>,
}

/// Parses a task name for clap.
fn parse_task(s: &str) -> Result<TaskName, String> {
    TaskName::parse(s).map_err(|e| e.to_string())
}

impl Default for FunctionApproximation {
    fn default() -> Self {
        FunctionApproximation {
            task: TaskName::Pendulum,
            alpha: None,
            eta: None,
            eta0: None,
            decay: None,
            epsilon: None,
            features: None,
            samples: None,
            iterations: None,
            runs: None,
            seed: 0,
            model_expectation: false,
            whole_cycles: false,
            softmax_ridge: None,
        }
    }
}

impl FunctionApproximation {
    /// The task's defaults with these overrides, not yet checked.
    ///
    /// # Errors
    /// More than one kind of temperature given.
    pub fn settings(&self) -> Result<approx::Settings, Error> {
        use approx::Temperature as T;
        let d = approx::Settings::for_task(self.task);
        let kinds = [
            self.eta.is_some(),
            self.eta0.is_some(),
            self.epsilon.is_some(),
        ];
        if kinds.iter().filter(|&&k| k).count() > 1 {
            return Err(Error::Settings(
                "give one of eta (fixed), eta0/decay (schedule) or epsilon (trust region)".into(),
            ));
        }
        let temperature = match (self.eta, self.eta0, self.epsilon) {
            (Some(_), _, _) if self.decay.is_some() => {
                return Err(Error::Settings(
                    "a fixed eta has no decay: give eta0 and decay for a schedule".into(),
                ))
            }
            (Some(eta), _, _) => T::Fixed { eta },
            (_, Some(eta0), _) => T::Schedule {
                eta0,
                decay: self.decay.unwrap_or(match d.temperature {
                    T::Schedule { decay, .. } => decay,
                    _ => 1.0,
                }),
            },
            (_, _, Some(epsilon)) => {
                let (decay, floor) = match d.temperature {
                    T::TrustRegion {
                        decay, epsilon_min, ..
                    } => (decay, epsilon_min),
                    _ => (1.0, epsilon),
                };
                T::TrustRegion {
                    epsilon,
                    decay: self.decay.unwrap_or(decay),
                    epsilon_min: floor.min(epsilon),
                }
            }
            (None, None, None) => match (d.temperature, self.decay) {
                (t, None) => t,
                (T::Fixed { .. }, Some(_)) => {
                    return Err(Error::Settings(
                        "this task's default temperature is a fixed eta: give eta0 with decay"
                            .into(),
                    ))
                }
                (T::Schedule { eta0, .. }, Some(decay)) => T::Schedule { eta0, decay },
                (
                    T::TrustRegion {
                        epsilon,
                        epsilon_min,
                        ..
                    },
                    Some(decay),
                ) => T::TrustRegion {
                    epsilon,
                    decay,
                    epsilon_min,
                },
            },
        };
        Ok(approx::Settings {
            alpha: self.alpha.unwrap_or(d.alpha),
            temperature,
            features: self.features.unwrap_or(d.features),
            samples: self.samples.unwrap_or(d.samples),
            iterations: self.iterations.unwrap_or(d.iterations),
            runs: self.runs.unwrap_or(d.runs),
            seed: self.seed,
            model_expectation: self.model_expectation,
            whole_cycles: self.whole_cycles,
            softmax_ridge: self.softmax_ridge.unwrap_or(d.softmax_ridge),
            ..d
        })
    }

    /// Checks every range and budget ([`approx::Settings::check`]).
    ///
    /// # Errors
    /// The first parameter out of range or budget exceeded.
    pub fn check(&self) -> Result<approx::Settings, Error> {
        let s = self.settings()?;
        s.check()?;
        Ok(s)
    }

    /// Runs it on `threads` threads (0: all cores), calling
    /// `progress(runs_done)` after each run (`false` cancels). The report is
    /// the same for every thread count.
    ///
    /// # Errors
    /// As [`FunctionApproximation::check`]; a solver's error; [`Error::Cancelled`].
    pub fn run(
        &self,
        threads: usize,
        progress: impl FnMut(usize) -> bool,
    ) -> Result<approx::Report, Error> {
        let s = self.check()?;
        ranges::THREADS.check(threads)?;
        approx::run_threads(&s, threads, progress)
    }
}

/// A continuous task as `eppo env` prints it: LQR's matrices (row-major) and
/// its Riccati optimum, or the pendulum's constants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskView {
    /// The task's name.
    pub name: &'static str,
    /// The dynamics and reward in words.
    pub dynamics: &'static str,
    /// LQR: `n`, `m`, `A`, `B`, `Q`, `R`, `noise_cov`, `initial_std`.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub lqr: Option<Lqr>,
    /// LQR: the DARE's solution (P, the optimal gain in the actor's convention, `J*`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub riccati: Option<Riccati>,
    /// Pendulum: `g`, `m`, `l`, `dt`, `max_torque`, `max_speed`.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub pendulum: Option<Pendulum>,
}

impl TaskView {
    /// The view of a continuous task.
    ///
    /// # Errors
    /// A tabular task (see `eppo env`'s transition table); a Riccati solve that fails.
    pub fn of(task: TaskName) -> Result<TaskView, Error> {
        match task.build() {
            Task::Lqr(l) => Ok(TaskView {
                name: task.as_str(),
                dynamics: "x' = A x + B u + w, w ~ N(0, noise_cov); reward -(x'Qx + u'Ru); \
                           matrices row-major; restarts from N(0, initial_std^2 I)",
                riccati: Some(l.riccati()?),
                lqr: Some(l),
                pendulum: None,
            }),
            Task::Pendulum(p) => Ok(TaskView {
                name: task.as_str(),
                dynamics: "gymnasium Pendulum-v1 (theta = 0 upright): u clipped to +-max_torque; \
                           thdot' = clip(thdot + (3g/(2l) sin theta + 3u/(m l^2)) dt, +-max_speed); \
                           theta' = theta + thdot' dt; reward -(norm(theta)^2 + 0.1 thdot^2 + 0.001 u^2); \
                           start theta ~ U[-pi, pi], thdot ~ U[-1, 1]",
                lqr: None,
                riccati: None,
                pendulum: Some(p),
            }),
            Task::Tabular(..) => Err(Error::Settings(format!(
                "{} is tabular: its view is the transition table",
                task.as_str()
            ))),
        }
    }
}

/// `f_α(x)` at each x ≥ 0 (the page's generator plot, paper Fig. A1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorCurve {
    /// The divergence's alpha.
    pub alpha: f64,
    /// Points x ≥ 0 (`Infinity` allowed: f_α(∞) = ∞ for every α).
    pub xs: Numbers,
}

impl Default for GeneratorCurve {
    fn default() -> Self {
        GeneratorCurve {
            alpha: FIGA1_ALPHA,
            xs: (0..=40).map(|i| f64::from(i) / 10.0).collect(),
        }
    }
}

impl GeneratorCurve {
    /// # Errors
    /// α out of range; more than [`ranges::LENGTH`] points; a point NaN or negative.
    pub fn check(&self) -> Result<(), Error> {
        ranges::ALPHA.check(self.alpha)?;
        check_len("xs", &self.xs, ranges::LENGTH)?;
        if let Some(i) = self.xs.iter().position(|x| x.is_nan() || *x < 0.0) {
            return Err(Error::Vector {
                name: "xs",
                reason: format!("entry {i} is {}, points must be ≥ 0", short(self.xs[i])),
            });
        }
        Ok(())
    }

    /// # Errors
    /// As [`GeneratorCurve::check`].
    pub fn run(&self) -> Result<Vec<f64>, Error> {
        self.check()?;
        Ok(self
            .xs
            .iter()
            .map(|&x| {
                if x.is_infinite() {
                    f64::INFINITY
                } else {
                    crate::divergence::f(self.alpha, x)
                }
            })
            .collect())
    }
}

/// Reads settings from any serde deserializer (a JS object at the wasm
/// boundary, JSON in tests), refusing unknown fields, and says what is wrong in
/// the page's words: the field's path and what it should be, without Rust or
/// serde type names.
///
/// # Errors
/// [`Error::Settings`].
pub fn read<'de, T: Deserialize<'de>, D: serde::Deserializer<'de>>(d: D) -> Result<T, Error>
where
    D::Error: std::fmt::Display,
{
    serde_path_to_error::deserialize(d).map_err(|e| {
        let path = e.path().to_string();
        let msg = plain(&e.inner().to_string());
        Error::Settings(printable(&if path == "." || path.is_empty() {
            msg
        } else {
            format!("{path}: {msg}")
        }))
    })
}

/// The field names of a settings struct, as serde derives them (for readers,
/// such as serde-wasm-bindgen, that look up the known fields only and so never
/// see an unknown one).
pub fn fields<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    use serde::de::{self, Visitor};
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("stop")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            *self.0 = fields;
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut found: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut found));
    found
}

/// Refuses a key that is not one of `known` (`path` is the object's place, "" at the top).
///
/// # Errors
/// [`Error::Settings`] naming the key and the known ones.
pub fn known_keys<'a>(
    path: &str,
    keys: impl IntoIterator<Item = &'a str>,
    known: &[&str],
) -> Result<(), Error> {
    for k in keys {
        if !known.contains(&k) {
            let at = if path.is_empty() {
                String::new()
            } else {
                format!("{path}: ")
            };
            return Err(Error::Settings(format!(
                "{at}unknown setting '{}' (is it misspelt?); the settings are {}",
                printable(k),
                known.join(", ")
            )));
        }
    }
    Ok(())
}

/// `` `a`, `b` `` → `a, b`.
fn unquote(s: &str) -> String {
    s.replace('`', "")
}

/// serde's name of an expected type → the page's.
fn kind(expected: &str) -> String {
    let e = expected.trim();
    match e {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number ≥ 0".into(),
        "f64" | "f32" => "a number".into(),
        "a sequence" | "a list" => "a list".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" => "text".into(),
        "a tuple of size 2" => "a pair [cell, reward]".into(),
        "a map" => "an object".into(),
        _ if e.starts_with("struct ") => "an object".into(),
        _ if e.starts_with("enum ") || e.starts_with("variant") => "a name".into(),
        _ => unquote(e),
    }
}

/// serde's description of a value received → the page's.
fn received(got: &str) -> String {
    let g = got.trim();
    // serde-wasm-bindgen shows JS values it cannot read as `JsValue(…)`.
    if let Some(inner) = g.strip_prefix("JsValue(") {
        return if inner.starts_with("Object(") {
            "an object".into()
        } else if inner.starts_with("Array(") {
            "a list".into()
        } else if inner.starts_with("Function(") {
            "a function".into()
        } else {
            inner.trim_end_matches(')').replace('"', "'")
        };
    }
    if g == "unit value" || g == "null" {
        return "nothing (null or undefined)".into();
    }
    if let Some(v) = g.strip_prefix("floating point ") {
        let v = unquote(v);
        return v.parse().map_or(v, short);
    }
    for prefix in ["integer ", "boolean ", "string "] {
        if let Some(v) = g.strip_prefix(prefix) {
            return unquote(v);
        }
    }
    match g {
        "map" => "an object".into(),
        "sequence" => "a list".into(),
        _ => unquote(g),
    }
}

/// serde's message → the page's words.
fn plain(msg: &str) -> String {
    let msg = msg.split(" at line ").next().unwrap_or(msg);
    let msg = msg.strip_prefix("Error: ").unwrap_or(msg);
    if let Some(rest) = msg.strip_prefix("unknown field ") {
        let (name, known) = rest.split_once(", expected ").unwrap_or((rest, ""));
        let known = known.trim_start_matches("one of ");
        return format!(
            "unknown setting '{}' (is it misspelt?); the settings are {}",
            unquote(name),
            unquote(known)
        );
    }
    if let Some(rest) = msg.strip_prefix("unknown variant ") {
        let (name, known) = rest.split_once(", expected ").unwrap_or((rest, ""));
        return format!(
            "unknown value '{}'; expected {}",
            unquote(name),
            unquote(known.trim_start_matches("one of "))
        );
    }
    if msg.contains("called on non-object") {
        return "has the wrong shape: expected a list or an object".into();
    }
    if let Some(rest) = msg.strip_prefix("missing field ") {
        return format!("'{}' is required", unquote(rest));
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        let (n, expected) = rest.split_once(", expected ").unwrap_or((rest, ""));
        return format!("expected {}, got {n} entries", kind(expected));
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            let (got, expected) = rest
                .split_once(", expected ")
                .unwrap_or((rest, "another value"));
            return format!("expected {}, got {}", kind(expected), received(got));
        }
    }
    unquote(msg)
}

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
    /// The protocol.
    pub regret: Regret,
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
                regret: Regret::paper(Some(1.0), regret::Config::default().runs, 0),
            },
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

    fn read_json<T: for<'de> Deserialize<'de>>(s: &str) -> Result<T, Error> {
        read(&mut serde_json::Deserializer::from_str(s))
    }

    #[test]
    fn fields_are_those_serde_reads() {
        assert_eq!(fields::<Arms>(), ["arms", "seed"]);
        assert!(!fields::<Regret>().contains(&"ucb"));
        assert!(fields::<PolicyIteration>().contains(&"env"));
        let e = known_keys("", ["arms", "alhpa"], fields::<Arms>()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid settings: unknown setting 'alhpa' (is it misspelt?); the settings are arms, seed"
        );
    }

    #[test]
    fn settings_errors_are_in_the_pages_words() {
        let cases: [(&str, Error); 6] = [
            (
                r#"{"alhpa": 0.5}"#,
                read_json::<Regret>(r#"{"alhpa": 0.5}"#).unwrap_err(),
            ),
            (
                "1.5 arms",
                read_json::<Arms>(r#"{"arms": 1.5}"#).unwrap_err(),
            ),
            ("-1 arms", read_json::<Arms>(r#"{"arms": -1}"#).unwrap_err()),
            (
                "mode",
                read_json::<PolicyIteration>(r#"{"mode": "fast"}"#).unwrap_err(),
            ),
            (
                "env",
                read_json::<PolicyIteration>(r#"{"env": {"name": "taxi"}}"#).unwrap_err(),
            ),
            (
                "q",
                read_json::<BanditStep>(r#"{"q": {"length": -1}}"#).unwrap_err(),
            ),
        ];
        let expected = [
            "unknown setting 'alhpa' (is it misspelt?)",
            "arms: expected a whole number ≥ 0, got 1.5",
            "arms: expected a whole number ≥ 0, got -1",
            "mode: unknown value 'fast'; expected exact or sampled",
            "env.name: unknown value 'taxi'",
            "q: expected a list, got an object",
        ];
        for ((what, e), want) in cases.iter().zip(expected) {
            assert!(matches!(e, Error::Settings(_)), "{what}: {e:?}");
            let text = e.to_string();
            assert!(text.contains(want), "{what}: {text}");
            for leak in ["usize", "f64", "struct", "`", "serde", "invalid type"] {
                assert!(!text.contains(leak), "{what}: {text}");
            }
        }
    }
}
