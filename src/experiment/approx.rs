//! Algorithm 1 with function approximation (paper §3.4, Fig. 5), the tasks' facts
//! the page draws, and the generator curve of Fig. A1.

use crate::approx::{
    self,
    tasks::{Lqr, Pendulum, Riccati, Task},
    TaskName,
};
use crate::core::error::{Error, SettingsReason, VectorReason};
use crate::core::parallel::Execution;
use crate::core::ranges;
use crate::core::temperature::Temperature;
use serde::{Deserialize, Serialize};

use super::*;

/// Algorithm 1 with function approximation (`eppo fa`, the page's `faRun`,
/// paper §3.3–3.6): the overrides of a task's published defaults
/// ([`approx::Settings::for_task`]), checked into [`approx::Checked`]. Fields
/// left out (`null`) keep the task's default. The temperature is either
/// `temperature` (the JSON form of [`Temperature`]) or, as on the command
/// line, one of `eta` (fixed), `eta0`/`decay` (schedule `η_i = η₀ aⁱ`) or
/// `epsilon` (trust region `D_α ≤ ε aⁱ`, with `decay` its decay); with none
/// given the task's default temperature is used (`decay` alone changes its decay).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct FunctionApproximation {
    /// lqr1, lqr2, pendulum, chain, cliffwalking or frozenlake.
    #[cfg_attr(feature = "clap", arg(long, value_parser = parse_task))]
    pub task: TaskName,
    /// The divergence's alpha [default: 1].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub alpha: Option<f64>,
    /// How η is chosen (JSON only; the command line spells it with the flags below).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub temperature: Option<Temperature>,
    /// Fixed temperature eta.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true, conflicts_with_all = ["eta0", "epsilon"]))]
    pub eta: Option<f64>,
    /// Initial temperature of eta_i = eta0 * decay^i.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, conflicts_with = "epsilon")
    )]
    pub eta0: Option<f64>,
    /// Decay of the schedule or of the trust region's epsilon.
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, conflicts_with = "eta")
    )]
    pub decay: Option<f64>,
    /// Trust region D(rho||rho0) <= EPS (eta optimised with the critic).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub epsilon: Option<f64>,
    /// The floor of the decayed trust region, EPS * decay^i >= EPS_MIN [default: the task's, at most EPS].
    #[cfg_attr(
        feature = "clap",
        arg(long, allow_negative_numbers = true, conflicts_with_all = ["eta", "eta0"])
    )]
    pub epsilon_min: Option<f64>,
    /// Random Fourier features (pendulum; the other tasks fix their own count).
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub features: Option<usize>,
    /// Fourier bandwidths on (cos θ, sin θ, θ̇) (pendulum; JSON only).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub bandwidth: Option<Vec<f64>>,
    /// One-step transitions per iteration [default: the task's].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub samples: Option<usize>,
    /// Iterations per run [default: the task's].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub iterations: Option<usize>,
    /// Independent runs (mean and 95% band per iteration) [default: the task's].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub runs: Option<usize>,
    /// Seed of the samples and of the Fourier features.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0, value_parser = parse_seed))]
    pub seed: u64,
    /// The restart probability per step [default: the task's] (JSON only).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub restart: Option<f64>,
    /// The Gaussian actor's initial variance [default: the task's] (JSON only).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub initial_variance: Option<f64>,
    /// The floor on the Gaussian actor's covariance eigenvalues [default: the task's] (JSON only).
    #[cfg_attr(feature = "clap", arg(skip))]
    pub variance_floor: Option<f64>,
    /// Tabular tasks: each sample's reward and next-state features replaced by their means over the batch's samples of the same (s, a), the empirical model of `eppo mdp --mode sampled`, instead of one sample of s'.
    #[cfg_attr(feature = "clap", arg(long))]
    pub model_expectation: bool,
    /// Tabular tasks: after the samples, run on until back at the start state (at most as many again), as `eppo mdp --mode sampled` does.
    #[cfg_attr(feature = "clap", arg(long))]
    pub whole_cycles: bool,
    /// The softmax actor's ridge toward its previous parameters (discrete actions) [default: 1e-7].
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub softmax_ridge: Option<f64>,
    /// Pendulum: score the final mean policy on N episodes of gymnasium's Pendulum-v1 protocol (starts theta ~ U[-pi, pi], thdot ~ U[-1, 1]; 200 steps; no exploration noise).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_negative_numbers = true)
    )]
    pub evaluate: Option<usize>,
}

/// Parses a task name for clap.
#[cfg(feature = "clap")]
fn parse_task(s: &str) -> Result<TaskName, String> {
    TaskName::parse(s).map_err(|e| e.to_string())
}

impl Default for FunctionApproximation {
    fn default() -> Self {
        FunctionApproximation {
            task: TaskName::Pendulum,
            alpha: None,
            temperature: None,
            eta: None,
            eta0: None,
            decay: None,
            epsilon: None,
            epsilon_min: None,
            features: None,
            bandwidth: None,
            samples: None,
            iterations: None,
            runs: None,
            seed: 0,
            restart: None,
            initial_variance: None,
            variance_floor: None,
            model_expectation: false,
            whole_cycles: false,
            softmax_ridge: None,
            evaluate: None,
        }
    }
}

impl FunctionApproximation {
    /// The task's defaults with these overrides, not yet checked.
    ///
    /// # Errors
    /// More than one kind of temperature given.
    pub fn settings(&self) -> Result<approx::Settings, Error> {
        use Temperature as T;
        let d = approx::Settings::for_task(self.task);
        let flags = [
            self.eta,
            self.eta0,
            self.decay,
            self.epsilon,
            self.epsilon_min,
        ];
        if let Some(t) = self.temperature {
            if flags.iter().any(Option::is_some) {
                return Err(Error::settings(SettingsReason::Rule(
                    "give temperature or eta/eta0/decay/epsilon/epsilon_min, not both",
                )));
            }
            return Ok(approx::Settings {
                temperature: t,
                ..self.with_defaults(d)
            });
        }
        let kinds = [
            self.eta.is_some(),
            self.eta0.is_some(),
            self.epsilon.is_some(),
        ];
        if kinds.iter().filter(|&&k| k).count() > 1 {
            return Err(Error::settings(SettingsReason::Rule(
                "give one of eta (fixed), eta0/decay (schedule) or epsilon (trust region)",
            )));
        }
        let trust_region = self.epsilon.is_some()
            || (self.eta.is_none() && self.eta0.is_none() && d.temperature.is_trust_region());
        if self.epsilon_min.is_some() && !trust_region {
            return Err(Error::settings(SettingsReason::Rule(
                "epsilon_min floors a trust region: give epsilon with it",
            )));
        }
        let temperature = match (self.eta, self.eta0, self.epsilon) {
            (Some(_), _, _) if self.decay.is_some() => {
                return Err(Error::settings(SettingsReason::Rule(
                    "a fixed eta has no decay: give eta0 and decay for a schedule",
                )))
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
                    epsilon_min: self.epsilon_min.unwrap_or(floor.min(epsilon)),
                }
            }
            (None, None, None) => match (d.temperature, self.decay) {
                (
                    T::TrustRegion {
                        epsilon,
                        decay,
                        epsilon_min,
                    },
                    _,
                ) => T::TrustRegion {
                    epsilon,
                    decay: self.decay.unwrap_or(decay),
                    epsilon_min: self.epsilon_min.unwrap_or(epsilon_min),
                },
                (t, None) => t,
                (T::Fixed { .. }, Some(_)) => {
                    return Err(Error::settings(SettingsReason::Rule(
                        "this task's default temperature is a fixed eta: give eta0 with decay",
                    )))
                }
                (T::Schedule { eta0, .. }, Some(decay)) => T::Schedule { eta0, decay },
            },
        };
        Ok(approx::Settings {
            temperature,
            ..self.with_defaults(d)
        })
    }

    /// Every field but the temperature, the task's default `d` where left out.
    fn with_defaults(&self, d: approx::Settings) -> approx::Settings {
        approx::Settings {
            alpha: self.alpha.unwrap_or(d.alpha),
            features: self.features.unwrap_or(d.features),
            bandwidth: self.bandwidth.clone().unwrap_or(d.bandwidth),
            samples: self.samples.unwrap_or(d.samples),
            iterations: self.iterations.unwrap_or(d.iterations),
            runs: self.runs.unwrap_or(d.runs),
            seed: self.seed,
            restart: self.restart.unwrap_or(d.restart),
            initial_variance: self.initial_variance.unwrap_or(d.initial_variance),
            variance_floor: self.variance_floor.unwrap_or(d.variance_floor),
            model_expectation: self.model_expectation,
            whole_cycles: self.whole_cycles,
            softmax_ridge: self.softmax_ridge.unwrap_or(d.softmax_ridge),
            evaluate: self.evaluate,
            ..d
        }
    }

    /// Checks every range and budget ([`approx::Settings::check`]).
    ///
    /// # Errors
    /// The first parameter out of range or budget exceeded.
    pub fn check(&self) -> Result<approx::Checked, Error> {
        self.settings()?.check()
    }

    /// Runs it on `exec`'s threads ([`approx::run`]): the same report for
    /// every thread count.
    ///
    /// # Errors
    /// As [`FunctionApproximation::check`]; as [`approx::run`].
    pub fn run(&self, exec: &mut Execution) -> Result<approx::Report, Error> {
        approx::run(&self.check()?, exec)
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
            Task::Tabular(..) => Err(Error::settings(SettingsReason::TabularView(task.as_str()))),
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
                reason: VectorReason::NegativePoint {
                    index: i,
                    value: self.xs[i],
                },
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
                    crate::core::divergence::f(self.alpha, x)
                }
            })
            .collect())
    }
}
