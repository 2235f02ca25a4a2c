//! The regret experiment (paper §5.1, Figs. 2 and 3).

use crate::bandit::regret::{self, Curve, Learner};
use crate::core::error::{printable, Error};
use crate::core::ranges::{self};
use serde::{Deserialize, Serialize};

/// Parses a seed, or `random` for one from the operating system.
///
/// # Errors
/// Not a non-negative integer.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    if s == "random" {
        return Ok(crate::numerics::random::os_seed());
    }
    s.trim().parse().map_err(|_| {
        format!(
            "expected a non-negative integer or 'random', got '{}'",
            printable(s)
        )
    })
}

/// The regret experiment (`eppo regret`, paper Figs. 2 and 3); `alpha: null` is UCB1.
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
    #[cfg_attr(feature = "clap", arg(long, default_value = "random", value_parser = parse_seed, allow_negative_numbers = true))]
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
