//! The tabular experiments: an environment, and exact or sampled policy
//! iteration on it (paper §5.2, Fig. 4).

use crate::core::error::{Error, MdpReason, SettingsReason};
use crate::core::parallel::Execution;
use crate::core::ranges::{self, product};
use crate::core::temperature::Temperature;
use crate::tabular::envs::{chain, ChainParams, EnvName, Grid, Preset};
use crate::tabular::mdp::Mdp;
use crate::tabular::policy_iteration::{self as pi, Checked, Iteration, Mode, Runner};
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

    /// How η is chosen: the trust region `epsilon`, or the schedule
    /// `eta0`/`decay` with the preset filling what is left out.
    ///
    /// # Errors
    /// Both a trust region and a schedule given.
    pub fn temperature(&self) -> Result<Temperature, Error> {
        let p = self.env.name.preset();
        match (self.epsilon, self.eta0.or(self.decay)) {
            (Some(_), Some(_)) => Err(Error::settings(SettingsReason::Rule(
                "give either epsilon (trust region) or eta0/decay (schedule), not both",
            ))),
            (Some(epsilon), None) => Ok(Temperature::trust_region(epsilon)),
            (None, _) => Ok(Temperature::Schedule {
                eta0: self.eta0.unwrap_or(p.eta0),
                decay: self.decay.unwrap_or(p.decay),
            }),
        }
    }

    /// These settings with the temperature `t` (a fixed η is the schedule
    /// with decay 1).
    ///
    /// # Errors
    /// A trust region with a decay: policy iteration's trust region is constant.
    // Exactly 1: only a constant region is policy iteration's trust region.
    #[allow(clippy::float_cmp)]
    pub fn with_temperature(self, t: Temperature) -> Result<PolicyIteration, Error> {
        let (eta0, decay, epsilon) = match t {
            Temperature::Fixed { eta } => (Some(eta), Some(1.0), None),
            Temperature::Schedule { eta0, decay } => (Some(eta0), Some(decay), None),
            Temperature::TrustRegion {
                epsilon,
                decay,
                epsilon_min,
            } if decay == 1.0 && epsilon_min <= epsilon => (None, None, Some(epsilon)),
            Temperature::TrustRegion { decay, .. } => {
                return Err(Error::settings(SettingsReason::Rule(if decay == 1.0 {
                    "policy iteration's trust region keeps its epsilon: give epsilon_min at most epsilon"
                } else {
                    "policy iteration's trust region has no decay: give decay 1"
                })))
            }
        };
        Ok(PolicyIteration {
            eta0,
            decay,
            epsilon,
            ..self
        })
    }

    /// Checks every range and budget, and builds the environment.
    ///
    /// # Errors
    /// The first parameter out of range or budget exceeded.
    pub fn check(&self) -> Result<Checked, Error> {
        self.check_on(self.env.build()?)
    }

    /// As [`PolicyIteration::check`], on `mdp` instead of the environment's
    /// MDP (whose preset still fills the fields left out).
    ///
    /// # Errors
    /// As [`PolicyIteration::check`].
    pub fn check_on(&self, mdp: Mdp) -> Result<Checked, Error> {
        let p = self.env.name.preset();
        let temperature = self.temperature()?;
        let alpha = ranges::ALPHA.check(self.alpha)?;
        temperature.check(ranges::EPSILON)?;
        let iterations = ranges::ITERATIONS.check(self.iterations())?;
        let runs = ranges::RUNS.check(self.runs)?;
        let (n, it) = (runs as u64, iterations as u64);
        let mode = match self.mode {
            ModeName::Exact => Mode::Exact,
            ModeName::Sampled => {
                let samples = ranges::SAMPLES.check(self.samples.unwrap_or(p.samples))?;
                // A batch is `samples` transitions, then at most `samples` more
                // back to the start state.
                ranges::SAMPLED_TRANSITIONS.check(product(&[n, it, 2 * samples as u64]))?;
                Mode::Sampled { samples }
            }
        };
        let (s, a) = (mdp.states() as u64, mdp.actions() as u64);
        // A trust-region step runs up to MAX_TRUST_EVALS inner solves.
        let solves = if temperature.is_trust_region() {
            u64::from(crate::tabular::step::MAX_TRUST_EVALS)
        } else {
            1
        };
        ranges::PI_WORK.check(product(&[n, it, solves, s, s, s]))?;
        ranges::PI_OUTPUT.check(product(&[it, s, a]))?;
        Ok(Checked {
            mdp,
            alpha,
            temperature,
            mode,
            fit: self.fit,
            seed: self.seed,
            iterations,
            runs,
        })
    }

    /// A runner for stepping one run (the page's animation).
    ///
    /// # Errors
    /// As [`PolicyIteration::check`].
    pub fn runner(&self) -> Result<Runner, Error> {
        Ok(Runner::new(&self.check()?, 0))
    }

    /// Runs it on `exec`'s threads, telling its observer after each run: the
    /// same report for every thread count.
    ///
    /// # Errors
    /// As [`PolicyIteration::check`]; as [`pi::run`].
    pub fn run(&self, exec: &mut Execution) -> Result<PolicyIterationReport, Error> {
        let cfg = self.check()?;
        let optimum = cfg.mdp().optimal()?;
        let out = pi::run(&cfg, exec)?;
        let mdp = cfg.mdp();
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
