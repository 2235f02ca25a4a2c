//! A whole experiment as one serialisable result: the JSON of `eppo fa` and
//! of the wasm boundary (both are one-line wrappers of [`run`]).
//!
//! The first run is reported in full (per iteration η, λ, `D_α`, the batch's
//! average reward, the actor's parameters and, for LQR, the exact average
//! rewards against `J*`); with several runs, the mean and 95% half-width
//! (`1.96·sd/√runs`) per iteration; and a 200-step rollout of the first run's
//! final mean policy from a fixed start, listing state, action and reward per
//! step so that it can be replayed in another simulator. On the pendulum, the
//! first run's final policy is also exported as numbers and, when asked
//! (`evaluate`), scored on gymnasium's Pendulum-v1 protocol
//! ([`crate::approx::evaluation`]).

use crate::approx::algorithm::{Checked, Iteration, Runner, Settings};
use crate::approx::evaluation::{self, Evaluation, ExportedPolicy};
use crate::approx::tasks::{Pendulum, Task};
use crate::core::error::{Error, SettingsReason};
use crate::core::parallel::{resolve_threads, try_fold_runs, Execution};
use crate::core::termination::Termination;
use crate::numerics::random::{stream, Gauss};
use crate::tabular::policy_iteration::mean_ci95;
use serde::Serialize;

/// Steps of the final rollout.
pub const ROLLOUT_STEPS: usize = 200;

/// Mean and 95% half-width per iteration (`None` where some run has no value,
/// e.g. an unstable LQR policy).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// The mean over runs per iteration.
    pub mean: Vec<Option<f64>>,
    /// Its 95% half-width `1.96·sd/√runs` (0 for one run).
    pub ci95: Vec<Option<f64>>,
}

impl Band {
    fn of(values: &[Vec<Option<f64>>]) -> Band {
        let (mean, ci95) = values
            .iter()
            .map(|v| {
                let all: Option<Vec<f64>> = v.iter().copied().collect();
                match all {
                    Some(x) if !x.is_empty() => {
                        let (m, c) = mean_ci95(&x);
                        (Some(m), Some(c))
                    }
                    _ => (None, None),
                }
            })
            .unzip();
        Band { mean, ci95 }
    }
}

/// The summary over runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Runs {
    /// The number of runs.
    pub runs: usize,
    /// The batch's average reward per iteration.
    pub batch_average_reward: Band,
    /// LQR: the exact average reward of each iterate with its exploration noise.
    pub exact_average_reward: Band,
    /// LQR: the exact average reward of each iterate's mean policy alone.
    pub exact_average_reward_mean: Band,
    /// Iterations (over all runs) whose critic did not converge.
    pub unconverged_critic_iterations: usize,
}

/// One step of the rollout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RolloutStep {
    /// The state before the step (pendulum `(θ, θ̇)`, LQR `x`, tabular `[s]`).
    pub state: Vec<f64>,
    /// The mean policy's action (pendulum: unclipped torque; tabular: the action's index).
    pub action: Vec<f64>,
    /// The reward of the step.
    pub reward: f64,
}

/// The rollout and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rollout {
    /// What the rollout's dynamics are: the pendulum's are deterministic;
    /// LQR's are run without process noise; the tabular ones are sampled
    /// from a fixed seed.
    pub dynamics: &'static str,
    /// Every step, in order.
    pub steps: Vec<RolloutStep>,
    /// The state after the last step.
    pub final_state: Vec<f64>,
}

/// The result of [`run`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The settings run (the task's defaults filled in).
    pub settings: Settings,
    /// LQR: `J* = −tr(PW)`.
    pub optimal_average_reward: Option<f64>,
    /// LQR: the optimal gain in the actor's convention `u = Kx` (`−K*` of the DARE).
    pub optimal_gain: Option<Vec<f64>>,
    /// LQR: how the Riccati recursion ended.
    pub riccati_termination: Option<Termination>,
    /// The first run, every iteration.
    pub iterations: Vec<Iteration>,
    /// The mean and band over runs.
    pub summary: Runs,
    /// The final mean policy's rollout ([`ROLLOUT_STEPS`] steps).
    pub rollout: Rollout,
    /// Pendulum: the first run's final policy as numbers ([`evaluation::export`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy: Option<ExportedPolicy>,
    /// Pendulum with `evaluate` set: the first run's final mean policy on
    /// gymnasium's Pendulum-v1 protocol ([`evaluation::evaluate`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<Evaluation>,
}

/// One run's record: per iteration the batch's average reward and the exact
/// average rewards (LQR), its count of unconverged critic solves, and for
/// run 0 every iteration and the final runner (for the rollout).
struct OneRun {
    batch: Vec<f64>,
    exact: Vec<Option<f64>>,
    exact_mean: Vec<Option<f64>>,
    unconverged: usize,
    first: Option<(Vec<Iteration>, Runner)>,
}

/// Run `run`, calling `progress(iterations_done)` after every iteration.
fn one_run(
    settings: &Checked,
    run: usize,
    mut progress: impl FnMut(usize) -> bool,
) -> Result<OneRun, Error> {
    let n_it = settings.iterations;
    let mut r = Runner::new(settings, run as u64)?;
    let mut out = OneRun {
        batch: Vec::with_capacity(n_it),
        exact: Vec::with_capacity(n_it),
        exact_mean: Vec::with_capacity(n_it),
        unconverged: 0,
        first: None,
    };
    let mut its = Vec::new();
    for i in 0..n_it {
        let it = r.step()?;
        out.batch.push(it.batch_average_reward);
        out.exact.push(it.exact_average_reward);
        out.exact_mean.push(it.exact_average_reward_mean);
        out.unconverged += usize::from(!it.critic_termination.converged());
        if run == 0 {
            its.push(it);
        }
        if !progress(i + 1) {
            return Err(Error::Cancelled);
        }
    }
    if run == 0 {
        out.first = Some((its, r));
    }
    Ok(out)
}

/// Merges the runs, given in run order, into the report.
fn assemble(settings: &Settings, runs: Vec<OneRun>) -> Result<Report, Error> {
    let n_it = settings.iterations;
    let mut batch = vec![Vec::with_capacity(runs.len()); n_it];
    let mut exact = batch.clone();
    let mut exact_mean = batch.clone();
    let mut unconverged = 0;
    let mut first = None;
    for one in runs {
        for i in 0..n_it {
            batch[i].push(Some(one.batch[i]));
            exact[i].push(one.exact[i]);
            exact_mean[i].push(one.exact_mean[i]);
        }
        unconverged += one.unconverged;
        if one.first.is_some() {
            first = one.first;
        }
    }
    let (iterations, r) = first.expect("run 0 is always kept");
    let ric = r.riccati();
    let pendulum = matches!(r.task(), Task::Pendulum(_));
    let policy = pendulum.then(|| evaluation::export(&r)).transpose()?;
    let evaluation = settings
        .evaluate
        .map(|n| evaluation::evaluate(&r, settings.seed, n))
        .transpose()?;
    Ok(Report {
        settings: settings.clone(),
        optimal_average_reward: ric.map(|x| x.optimal_average_reward),
        optimal_gain: ric.map(|x| x.gain.clone()),
        riccati_termination: ric.map(|x| x.termination),
        iterations,
        summary: Runs {
            runs: settings.runs,
            batch_average_reward: Band::of(&batch),
            exact_average_reward: Band::of(&exact),
            exact_average_reward_mean: Band::of(&exact_mean),
            unconverged_critic_iterations: unconverged,
        },
        rollout: rollout(&r, settings.seed),
        policy,
        evaluation,
    })
}

/// Runs the experiment of `settings` on `exec`'s threads, merged in run
/// order: the same report for every thread count. Its observer counts
/// iterations (`runs × iterations` in all): on one thread it hears after every
/// iteration, on several after each run.
///
/// # Errors
/// `exec`'s threads out of [`crate::core::ranges::THREADS`]; a Riccati solve that fails;
/// of several failing runs, the first in run order; [`Error::Cancelled`].
pub fn run(settings: &Checked, exec: &mut Execution) -> Result<Report, Error> {
    let threads = exec.thread_count()?;
    let n_it = settings.iterations;
    let runs = if resolve_threads(threads).min(settings.runs) <= 1 {
        (0..settings.runs)
            .map(|r| one_run(settings, r, |i| exec.report(r * n_it + i)))
            .collect::<Result<Vec<_>, _>>()?
    } else {
        let mut runs = Vec::with_capacity(settings.runs);
        try_fold_runs(
            settings.runs,
            threads,
            1,
            |r| one_run(settings, r, |_| true),
            |r, one| {
                runs.push(one);
                exec.report((r + 1) * n_it)
            },
        )?;
        runs
    };
    assemble(settings, runs)
}

/// The final mean policy for [`ROLLOUT_STEPS`] steps from a fixed start:
/// pendulum hanging down (θ = π, θ̇ = 0), LQR at `x = (1, …, 1)` without
/// process noise, tabular at the start state with transitions drawn from
/// stream 0 of the seed. The pendulum lists the unclipped mean action (the
/// dynamics clip it to ±2).
pub fn rollout(r: &Runner, seed: u64) -> Rollout {
    let task = r.task();
    let mut s = vec![0.0; task.state_dim()];
    let dynamics = match task {
        Task::Pendulum(_) => {
            s[0] = std::f64::consts::PI;
            "deterministic (gymnasium Pendulum-v1)"
        }
        Task::Lqr(_) => {
            s.fill(1.0);
            "x' = Ax + Bu, no process noise"
        }
        Task::Tabular(_, m) => {
            s[0] = m.start() as f64;
            "sampled from the model, stream 0 of the seed"
        }
    };
    let mut rng = stream(seed, 0);
    let mut g = Gauss::default();
    let mut steps = Vec::with_capacity(ROLLOUT_STEPS);
    let mut next = s.clone();
    for _ in 0..ROLLOUT_STEPS {
        let action = r.mean_action(&s);
        let reward = match task {
            Task::Pendulum(p) => {
                let (rw, th, dot) = Pendulum::step(p, s[0], s[1], action[0]);
                next[0] = th;
                next[1] = dot;
                rw
            }
            Task::Lqr(l) => l.step_noise_free(&s, &action, &mut next),
            Task::Tabular(..) => task.step(&s, &action, &mut rng, &mut g, &mut next),
        };
        steps.push(RolloutStep {
            state: s.clone(),
            action,
            reward,
        });
        std::mem::swap(&mut s, &mut next);
    }
    Rollout {
        dynamics,
        steps,
        final_state: s,
    }
}

/// Cells per side of [`pendulum_grid`]: at least 2, at most this.
pub(crate) const GRID_MAX: usize = 200;

/// `V^w` and the mean action of the current policy on an `n × n` grid over
/// the pendulum's `(θ, θ̇) ∈ [−π, π] × [−max_speed, max_speed]` (the page's
/// heat maps). Row `i` is `θ̇_i`, column `j` is `θ_j`; both flat, row-major.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PendulumGrid {
    /// The θ of each column, from −π to π.
    pub theta: Vec<f64>,
    /// The θ̇ of each row, from −max_speed to max_speed.
    pub theta_dot: Vec<f64>,
    /// `V^w(θ_j, θ̇_i)` at `i·n + j`.
    pub value: Vec<f64>,
    /// The mean action `Kψ + k` at `i·n + j` (unclipped; the dynamics clip it
    /// to ±max_torque).
    pub mean_action: Vec<f64>,
}

/// The grid of [`PendulumGrid`] for runner `r`.
///
/// # Errors
/// Not the pendulum, or `n` outside `[2, GRID_MAX]`.
pub fn pendulum_grid(r: &Runner, n: usize) -> Result<PendulumGrid, Error> {
    let Task::Pendulum(p) = r.task() else {
        return Err(Error::settings(SettingsReason::Rule(
            "the (θ, θ̇) grid is drawn for the pendulum only",
        )));
    };
    if !(2..=GRID_MAX).contains(&n) {
        return Err(Error::Parameter {
            name: "n",
            value: n as f64,
            allowed: "an integer in [2, 200]",
        });
    }
    let along = |lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let pi = std::f64::consts::PI;
    let theta = along(-pi, pi);
    let theta_dot = along(-p.max_speed, p.max_speed);
    let mut value = Vec::with_capacity(n * n);
    let mut mean_action = Vec::with_capacity(n * n);
    for &d in &theta_dot {
        for &t in &theta {
            value.push(r.value(&[t, d]));
            mean_action.push(r.mean_action(&[t, d])[0]);
        }
    }
    Ok(PendulumGrid {
        theta,
        theta_dot,
        value,
        mean_action,
    })
}
