//! The tabular experiments: an environment, and exact or sampled policy
//! iteration on it (paper §5.2, Fig. 4).

use crate::core::error::{Error, MdpReason, SettingsReason};
use crate::core::ranges::{self, product};
use crate::tabular::envs::{chain, ChainParams, EnvName, Grid, Preset};
use crate::tabular::mdp::Mdp;
use crate::tabular::policy_iteration::{self as pi, Iteration, Mode, Runner, Temperature};
use serde::{Deserialize, Serialize};

/// The environment: a named one, optionally with an edited grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Env {
    /// chain, cliffwalking or frozenlake.
    #[cfg_attr(feature = "clap", arg(long = "env", value_parser = EnvName::parse))]
    pub name: EnvName,
    /// Edited map rows (grid environments only).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub map: Option<Vec<String>>,
    /// Entering-reward overrides `(row·width + column, reward)`.
    #[cfg_attr(feature = "clap", arg(skip))]
    pub rewards: Vec<(usize, f64)>,
    /// Probability that the intended move happens [default: the environment's].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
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
            None if self.map.is_some() || !self.rewards.is_empty() => {
                Err(Error::Mdp(MdpReason::ChainHasNoMap))
            }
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct PolicyIteration {
    /// The environment.
    #[cfg_attr(feature = "clap", command(flatten))]
    pub env: Env,
    /// The divergence's alpha.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub alpha: f64,
    /// exact or sampled.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = ModeName::Exact))]
    pub mode: ModeName,
    /// Initial temperature of eta_i = eta0 * decay^i [default: the environment's preset].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub eta0: Option<f64>,
    /// Temperature decay (1: fixed eta) [default: the environment's preset].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub decay: Option<f64>,
    /// Trust region D(rho||rho0) <= EPS instead of a schedule.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true, conflicts_with_all = ["eta0", "decay"]))]
    pub epsilon: Option<f64>,
    /// Policy iterations [default: the environment's preset].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub iterations: Option<usize>,
    /// Transitions per iteration, sampled mode [default: the environment's preset].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub samples: Option<usize>,
    /// Independent runs (mean and 95% band when > 1).
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1, allow_negative_numbers = true)
    )]
    pub runs: usize,
    /// Seed of the sampled mode.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0, allow_negative_numbers = true)
    )]
    pub seed: u64,
    /// Policy fit of the sampled mode: proximal (pi0 times the weights, the
    /// default) or ml (weighted maximum likelihood, Algorithm 1 as written).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = pi::Fit::default()))]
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
                return Err(Error::settings(SettingsReason::Rule(
                    "give either epsilon (trust region) or eta0/decay (schedule), not both",
                )))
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
            Temperature::TrustRegion { .. } => u64::from(crate::tabular::dual::MAX_TRUST_EVALS),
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
