//! The pendulum's final mean policy on gymnasium's `Pendulum-v1` evaluation
//! protocol, and the policy exported so that any program can run it.
//!
//! * [`evaluate`]: `episodes` starts `θ ~ U[−π, π)`, `θ̇ ~ U[−1, 1)` (the
//!   distribution of gymnasium's `reset`) drawn from stream
//!   [`EVALUATION_STREAM`] of the seed, apart from every training stream;
//!   from each, [`EPISODE_STEPS`] steps of the deterministic mean action
//!   `u = Kφ(o) + k` (no exploration noise) through
//!   [`Pendulum::step`](crate::approx::tasks::Pendulum::step), which clips u
//!   to ±2; the episode's return is the sum of its rewards.
//! * [`export`]: the policy as numbers, `φ(o) = a·cos(W o + b)` with
//!   `o = (cos θ, sin θ, θ̇)` and `u = clip(K φ(o) + k, −2, 2)`
//!   (`scripts/gym_eval.py` runs it inside gymnasium).

use crate::approx::algorithm::{Actor, Runner};
use crate::approx::tasks::{Task, TaskName};
use crate::core::error::{Error, SettingsReason, VectorReason};
use crate::core::ranges::{self, product};
use crate::numerics::random::{stream, Gauss};
use serde::Serialize;

/// Steps per episode (Pendulum-v1's time limit).
pub const EPISODE_STEPS: usize = 200;

/// The stream of the seed the evaluation's starts come from: the training
/// runs use streams 1 to 1000, the rollout 0, the Fourier features 0xF0F0.
pub const EVALUATION_STREAM: u64 = 0xE7A1_0000;

/// What the evaluation's formula string says.
pub const FORMULA: &str = "u = clip(gain · (amplitude · cos(weights · o + offsets)) + bias, -2, 2)";

/// The observation the exported policy reads.
pub const OBSERVATION: &str = "[cos θ, sin θ, θ̇] (gymnasium Pendulum-v1)";

/// The scores of [`evaluate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The number of episodes.
    pub episodes: usize,
    /// Each episode's start `[θ, θ̇]`.
    pub starts: Vec<[f64; 2]>,
    /// The mean of the returns.
    pub mean_return: f64,
    /// Their standard deviation, `√(Σ (G_i − Ḡ)² / episodes)` (numpy's `std`).
    pub std_return: f64,
    /// Each episode's return `G_i = Σ_t r_t` over [`EPISODE_STEPS`] steps.
    pub returns: Vec<f64>,
}

/// The Fourier feature map as numbers: `φ(o) = amplitude · cos(weights · o + offsets)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportedFeatures {
    /// `W`, one row `ω_j` (of the observation's length) per feature: `D × 3`.
    pub weights: Vec<Vec<f64>>,
    /// `b`, one phase per feature.
    pub offsets: Vec<f64>,
    /// `a = √(2/D)`.
    pub amplitude: f64,
}

/// The mean action `K φ + k` as numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportedMean {
    /// `K`, `1 × D`.
    pub gain: Vec<Vec<f64>>,
    /// `k`, one per action.
    pub bias: Vec<f64>,
}

/// The pendulum's final policy, complete: `u ~ N(K φ(o) + k, Σ)`, acted on
/// by its mean clipped to ±2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportedPolicy {
    /// What `o` is ([`OBSERVATION`]).
    pub observation: &'static str,
    /// The deterministic policy in one line ([`FORMULA`]).
    pub formula: &'static str,
    /// φ.
    pub features: ExportedFeatures,
    /// The mean action.
    pub mean: ExportedMean,
    /// `Σ`, the exploration noise (not used by the deterministic policy).
    pub covariance: Vec<Vec<f64>>,
}

/// Checks an evaluation of `episodes` for `task` with `features` features:
/// the pendulum only, episodes in [`ranges::EVALUATE`], within
/// [`ranges::FA_EVALUATION`].
///
/// # Errors
/// Another task, episodes out of range, the budget exceeded.
pub fn check(task: TaskName, features: usize, episodes: usize) -> Result<(), Error> {
    ranges::EVALUATE.check(episodes)?;
    if task != TaskName::Pendulum {
        return Err(Error::Vector {
            name: "evaluate",
            reason: VectorReason::Rule(
                "is only defined for the pendulum (gymnasium's Pendulum-v1 protocol)",
            ),
        });
    }
    ranges::FA_EVALUATION.check(product(&[
        episodes as u64,
        EPISODE_STEPS as u64,
        features as u64,
    ]))
}

fn not_pendulum() -> Error {
    Error::settings(SettingsReason::Rule(
        "the Pendulum-v1 evaluation and the exported policy are for the pendulum only",
    ))
}

/// `r`'s current mean policy on `episodes` episodes of Pendulum-v1's
/// protocol, starts from stream [`EVALUATION_STREAM`] of `seed` (see the
/// module's documentation).
///
/// # Errors
/// As [`check`].
pub fn evaluate(r: &Runner, seed: u64, episodes: usize) -> Result<Evaluation, Error> {
    let (Task::Pendulum(p), Actor::Gaussian(actor)) = (r.task(), r.actor()) else {
        return Err(not_pendulum());
    };
    let features = r.features();
    check(TaskName::Pendulum, features.len(), episodes)?;
    let task = r.task();
    let mut rng = stream(seed, EVALUATION_STREAM);
    let mut g = Gauss::default();
    let (mut s, mut o) = ([0.0; 2], [0.0; 3]);
    let mut phi = vec![0.0; features.len()];
    let mut u = [0.0];
    let mut starts = Vec::with_capacity(episodes);
    let mut returns = Vec::with_capacity(episodes);
    for _ in 0..episodes {
        task.reset(&mut rng, &mut g, &mut s);
        starts.push(s);
        let (mut th, mut dot) = (s[0], s[1]);
        let mut ret = 0.0;
        for _ in 0..EPISODE_STEPS {
            task.observe(&[th, dot], &mut o);
            features.eval(&o, &mut phi);
            actor.mean(&phi, &mut u);
            let reward;
            (reward, th, dot) = p.step(th, dot, u[0]);
            ret += reward;
        }
        returns.push(ret);
    }
    let n = episodes as f64;
    let mean_return = returns.iter().sum::<f64>() / n;
    let var = returns
        .iter()
        .map(|x| (x - mean_return) * (x - mean_return))
        .sum::<f64>()
        / n;
    Ok(Evaluation {
        episodes,
        starts,
        mean_return,
        std_return: var.sqrt(),
        returns,
    })
}

/// `r`'s current pendulum policy as an [`ExportedPolicy`]: the features'
/// `ω` transposed to one row per feature, `K`, `k` and `Σ` as rows.
///
/// # Errors
/// Not the pendulum.
pub fn export(r: &Runner) -> Result<ExportedPolicy, Error> {
    let (Task::Pendulum(_), Actor::Gaussian(actor)) = (r.task(), r.actor()) else {
        return Err(not_pendulum());
    };
    let f = r.features();
    let (omega, phase, amplitude) = f.fourier_parts().ok_or_else(not_pendulum)?;
    let (d, inputs) = (f.len(), f.input());
    let rows = |v: &[f64], width: usize| v.chunks(width).map(<[f64]>::to_vec).collect();
    Ok(ExportedPolicy {
        observation: OBSERVATION,
        formula: FORMULA,
        features: ExportedFeatures {
            weights: (0..d)
                .map(|j| (0..inputs).map(|k| omega[k * d + j]).collect())
                .collect(),
            offsets: phase.to_vec(),
            amplitude,
        },
        mean: ExportedMean {
            gain: rows(&actor.gain, actor.inputs()),
            bias: actor.offset.clone(),
        },
        covariance: rows(&actor.cov, actor.actions()),
    })
}
