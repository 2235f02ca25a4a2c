//! Sweeps over a grid of settings, one JSON Lines record per grid cell, and
//! shards of the grid for a batch system's job array.
//!
//! A [`Grid`] lists values per axis (α, the η schedule or temperature,
//! environment, seed); [`Grid::cells`] expands it into [`Cell`]s in a fixed
//! order, and cell `k` belongs to shard `k mod n` of `n` ([`Shard`]), so that
//! the shards are of similar cost even when neighbouring cells differ (the
//! round-robin split interleaves the kinds of cell). Every cell's result
//! depends only on its settings (each run draws from its own stream of the
//! cell's seed), so the union of the `n` shards' lines equals the unsharded
//! output line for line; sorting by the `cell` field restores its order.
//!
//! Expansion order: first the regret cells (seed, then η schedule, then α, the
//! innermost axis; then UCB1 and the other learners once per seed, as they
//! have no η), then the
//! policy-iteration cells (environment, mode, fit, temperature, seed, α).
//! A later kind of cell (function approximation) is one more [`Cell`] variant,
//! one more optional axis block in [`Grid`] expanded after these, and one arm
//! in [`Cell::evaluate`]; the existing cells keep their indices.

use crate::bandit::learner::LearnerName;
use crate::bandit::regret::{self, Regret};
use crate::core::error::{printable, Error, SettingsReason};
use crate::core::parallel::Execution;
use crate::core::ranges::product;
use crate::core::temperature::Temperature;
use crate::experiment::tabular::{Env, ModeName, PolicyIteration};
use crate::tabular::envs::EnvName;
use crate::tabular::policy_iteration::{Fit, Mode};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// At most this many cells per grid.
pub const MAX_CELLS: usize = 1_000_000;

/// At most this many bytes per grid file: room for [`MAX_CELLS`] schedules with all their digits.
pub const MAX_GRID_BYTES: u64 = 64 << 20;

/// A grid of settings. Axes shared by every kind of cell sit at the top.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// The α of every learner (policy-iteration α and regret learners).
    pub alphas: Vec<f64>,
    /// The seeds; each gives its own cells.
    pub seeds: Vec<u64>,
    /// Bandit regret cells, if any.
    #[serde(default)]
    pub regret: Option<RegretAxes>,
    /// Policy-iteration cells, if any.
    #[serde(default)]
    pub policy_iteration: Option<PolicyIterationAxes>,
}

/// The regret experiment's axes: the protocol (its `alpha`, `eta0`, `decay`
/// and `seed` are replaced per cell) and the η schedules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegretAxes {
    /// The protocol (arms, horizon, runs, …); its learner, η schedule and
    /// seed are replaced per cell.
    #[serde(default)]
    pub protocol: Regret,
    /// The η schedules to sweep.
    pub schedules: Vec<Schedule>,
    /// Adds a UCB1 cell per seed.
    #[serde(default)]
    pub ucb: bool,
    /// Adds a cell per seed for each of these learners (after UCB1's), each
    /// with the protocol's options that are its own.
    #[serde(default)]
    pub learners: Vec<LearnerName>,
}

/// `η_i = eta0 · decayⁱ`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Initial temperature η₀.
    pub eta0: f64,
    /// η multiplier after each update.
    pub decay: f64,
}

/// Policy iteration's axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyIterationAxes {
    /// The environments.
    pub envs: Vec<EnvName>,
    /// Exact and/or sampled modes.
    pub modes: Vec<Mode>,
    /// Schedules and/or trust regions.
    pub temperatures: Vec<Temperature>,
    /// Policy fits for sampled runs (default: the proximal fit alone).
    #[serde(default = "default_fits")]
    pub fits: Vec<Fit>,
    /// Iterations per run.
    pub iterations: usize,
    /// Runs per cell (mean and 95% band).
    pub runs: usize,
}

fn default_fits() -> Vec<Fit> {
    vec![Fit::default()]
}

/// One grid cell: the full settings of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Cell {
    /// A regret curve.
    Regret {
        /// The learner.
        learner: LearnerName,
        /// The α learner's α; `None` for the others.
        alpha: Option<f64>,
        /// The settings of the run (its `alpha` the cell's).
        config: Regret,
    },
    /// Mean gain per iteration over `runs` runs.
    PolicyIteration {
        /// The settings.
        config: PolicyIteration,
    },
}

/// What a cell computed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Outcome {
    /// The mean regret curve and its band.
    Regret(regret::Curve),
    /// The mean learning curve.
    PolicyIteration {
        /// Mean gain per iteration.
        mean_average_reward: Vec<f64>,
        /// Its 95% half-width.
        ci95: Vec<f64>,
        /// The environment's optimal gain.
        optimal_average_reward: f64,
        /// Iterations of run 0 whose dual solve did not converge (the
        /// statistic to distrust if non-empty).
        first_run_unconverged: Vec<usize>,
    },
    /// The cell failed (for example a singular long-run distribution).
    Error {
        /// What went wrong.
        error: String,
    },
}

/// One line of the output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// The cell's index in the expansion order.
    pub cell: usize,
    /// Cells in the whole grid.
    pub of: usize,
    /// The cell's settings.
    pub settings: Cell,
    /// What it computed.
    pub result: Outcome,
}

impl Grid {
    /// The cells in expansion order (see the module docs).
    ///
    /// # Errors
    /// No cell or more than [`MAX_CELLS`], refused before any is made.
    pub fn cells(&self) -> Result<Vec<Cell>, Error> {
        let n = self.count();
        if n == 0 || n > MAX_CELLS as u64 {
            return Err(Error::Parameter {
                name: "cells",
                value: n as f64,
                allowed: "between 1 and 1000000 grid cells (give alphas, seeds and at least one experiment)",
            });
        }
        let mut out = Vec::with_capacity(n as usize);
        if let Some(r) = &self.regret {
            let twice = r
                .learners
                .iter()
                .enumerate()
                .any(|(i, l)| r.learners[..i].contains(l));
            if twice || (r.ucb && r.learners.contains(&LearnerName::Ucb)) {
                return Err(Error::Settings {
                    path: "regret.learners".into(),
                    reason: SettingsReason::Rule(
                        "each learner once (UCB1 either as \"ucb\": true or in learners)",
                    ),
                });
            }
            if r.learners.contains(&LearnerName::Alpha) {
                return Err(Error::Settings {
                    path: "regret.learners".into(),
                    reason: SettingsReason::Rule(
                        "the α learner is swept by alphas and schedules, not listed in learners",
                    ),
                });
            }
            for &seed in &self.seeds {
                for s in &r.schedules {
                    for &alpha in &self.alphas {
                        out.push(Cell::Regret {
                            learner: LearnerName::Alpha,
                            alpha: Some(alpha),
                            config: Regret {
                                learner: Some(LearnerName::Alpha),
                                alpha: Some(alpha),
                                eta0: s.eta0,
                                decay: s.decay,
                                seed,
                                ..r.protocol.for_learner(LearnerName::Alpha)
                            },
                        });
                    }
                }
            }
            let ucb = r.ucb.then_some(LearnerName::Ucb);
            for learner in ucb.into_iter().chain(r.learners.iter().copied()) {
                for &seed in &self.seeds {
                    out.push(Cell::Regret {
                        learner,
                        alpha: None,
                        config: Regret {
                            learner: Some(learner),
                            alpha: None,
                            seed,
                            ..r.protocol.for_learner(learner)
                        },
                    });
                }
            }
        }
        if let Some(p) = &self.policy_iteration {
            for &env in &p.envs {
                for &mode in &p.modes {
                    for &fit in &p.fits {
                        for &temperature in &p.temperatures {
                            for &seed in &self.seeds {
                                for &alpha in &self.alphas {
                                    let (mode, samples) = match mode {
                                        Mode::Exact => (ModeName::Exact, None),
                                        Mode::Sampled { samples } => {
                                            (ModeName::Sampled, Some(samples))
                                        }
                                    };
                                    let config = PolicyIteration {
                                        env: Env {
                                            name: env,
                                            ..Env::default()
                                        },
                                        alpha,
                                        mode,
                                        samples,
                                        fit,
                                        seed,
                                        iterations: Some(p.iterations),
                                        runs: p.runs,
                                        ..PolicyIteration::default()
                                    }
                                    .with_temperature(temperature)?;
                                    out.push(Cell::PolicyIteration { config });
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// The number of cells, without expanding them; saturates at `u64::MAX`,
    /// so a grid too large to count is still too large.
    fn count(&self) -> u64 {
        let len = |n: usize| n as u64;
        let (a, s) = (len(self.alphas.len()), len(self.seeds.len()));
        let r = self.regret.as_ref().map_or(0, |r| {
            let others = len(r.learners.len()) + u64::from(r.ucb);
            product(&[s, len(r.schedules.len()), a]).saturating_add(product(&[others, s]))
        });
        let p = self.policy_iteration.as_ref().map_or(0, |p| {
            product(&[
                len(p.envs.len()),
                len(p.modes.len()),
                len(p.fits.len()),
                len(p.temperatures.len()),
                s,
                a,
            ])
        });
        r.saturating_add(p)
    }

    /// Validates every cell's settings up front, so a shard never fails half
    /// way on a setting (runs can still fail, and say so in their line).
    ///
    /// # Errors
    /// No cell, more than [`MAX_CELLS`], or the first invalid cell's error.
    pub fn check(&self) -> Result<(), Error> {
        self.checked_cells().map(drop)
    }

    /// The cells, each one's settings checked.
    fn checked_cells(&self) -> Result<Vec<Cell>, Error> {
        let cells = self.cells()?;
        for cell in &cells {
            match cell {
                Cell::Regret { config, .. } => {
                    config.check()?;
                }
                Cell::PolicyIteration { config } => {
                    config.check()?;
                }
            }
        }
        Ok(cells)
    }
}

impl Cell {
    /// Computes the cell, its runs on `threads` threads (0: all cores).
    pub fn evaluate(&self, threads: usize) -> Outcome {
        let failed = |e: Error| Outcome::Error {
            error: e.to_string(),
        };
        match self {
            Cell::Regret { config, .. } => config
                .run(&mut Execution::new().threads(threads))
                .map_or_else(failed, |r| Outcome::Regret(r.curve)),
            Cell::PolicyIteration { config } => {
                match config.run(&mut Execution::new().threads(threads)) {
                    Ok(out) => Outcome::PolicyIteration {
                        first_run_unconverged: out
                            .iterations
                            .iter()
                            .enumerate()
                            .filter(|(_, it)| !it.converged)
                            .map(|(i, _)| i)
                            .collect(),
                        mean_average_reward: out.mean_average_reward,
                        ci95: out.ci95,
                        optimal_average_reward: out.optimal_average_reward,
                    },
                    Err(e) => failed(e),
                }
            }
        }
    }
}

/// Shard `index` of `count` (0-based, `index < count`): cells `k` with
/// `k mod count = index`. Written `index/count`, e.g. `--shard 2/3`; with a
/// Slurm job array `--array=0-2` it is `$SLURM_ARRAY_TASK_ID/3`, with
/// HTCondor `$(Process)/3`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0 ≤ index < count`.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether cell `cell` belongs to this shard.
    pub fn contains(self, cell: usize) -> bool {
        cell % self.count == self.index
    }
}

/// Why a shard string was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseShardError(String);

impl fmt::Display for ParseShardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid shard: {}", self.0)
    }
}

impl std::error::Error for ParseShardError {}

impl FromStr for Shard {
    type Err = ParseShardError;

    /// Parses `i/n` with `0 ≤ i < n`.
    fn from_str(s: &str) -> Result<Shard, ParseShardError> {
        let bad = |why: String| ParseShardError(printable(&format!("'{s}' {why}")));
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| bad("is not of the form i/n (e.g. 0/3)".into()))?;
        let parse = |t: &str, what| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| bad(format!("has {what} '{t}', not a non-negative integer")))
        };
        let (index, count) = (parse(i, "index")?, parse(n, "count")?);
        if count == 0 {
            return Err(bad("has count 0: there must be at least one shard".into()));
        }
        if index >= count {
            return Err(bad(format!(
                "has index {index} ≥ count {count}: shards are numbered 0 to {}",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }
}

/// Runs the cells of `shard` in order, each on `threads` threads (0: all
/// cores), and hands each record as one JSON line (no newline) to
/// `write_line`. Returns the number of lines written.
///
/// # Errors
/// An invalid grid ([`Grid::check`]), or `write_line` failing
/// ([`Error::Output`]). A failing cell is a line with an `error` field.
pub fn run_lines(
    grid: &Grid,
    shard: Shard,
    threads: usize,
    mut write_line: impl FnMut(&str) -> std::io::Result<()>,
) -> Result<usize, Error> {
    let cells = grid.checked_cells()?;
    let of = cells.len();
    let mut written = 0;
    for (cell, settings) in cells.into_iter().enumerate() {
        if !shard.contains(cell) {
            continue;
        }
        let result = settings.evaluate(threads);
        let record = Record {
            cell,
            of,
            settings,
            result,
        };
        let line = serde_json::to_string(&record).map_err(Error::output)?;
        write_line(&line).map_err(Error::output)?;
        written += 1;
    }
    Ok(written)
}
