//! The bandit experiments: the divergence itself, the arm values, one
//! improvement step and its iteration (paper §5.1, Fig. 1).

use crate::bandit::{self, regime, Trajectory, Update};
use crate::core::divergence;
use crate::core::error::Error;
use crate::core::ranges::{self, product};
use crate::numerics::random::normals;
use serde::{Deserialize, Serialize};

use super::*;

/// `D_α(p‖q)` between two distributions (`eppo divergence`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Divergence {
    /// The divergence's alpha.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub alpha: f64,
    /// Comma-separated distribution p.
    #[cfg_attr(feature = "clap", arg(long, value_parser = parse_numbers, allow_hyphen_values = true))]
    pub p: Numbers,
    /// Comma-separated distribution q.
    #[cfg_attr(feature = "clap", arg(long, value_parser = parse_numbers, allow_hyphen_values = true))]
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
    /// Everything the divergence needs, checked once.
    ///
    /// # Errors
    /// α outside [`ranges::ALPHA`], vectors longer than [`ranges::LENGTH`],
    /// `p` or `q` not distributions of the same length.
    pub fn check(&self) -> Result<(), Error> {
        ranges::ALPHA.check(self.alpha)?;
        check_len("p", &self.p, ranges::LENGTH)?;
        check_len("q", &self.q, ranges::LENGTH)?;
        divergence::check_pair(&self.p, &self.q)
    }

    /// # Errors
    /// As [`Divergence::check`]; [`Error::Overflow`] as [`divergence::divergence`].
    pub fn run(&self) -> Result<DivergenceValue, Error> {
        self.check()?;
        let value = divergence::divergence_of_checked(self.alpha, &self.p, &self.q)?;
        Ok(DivergenceValue {
            alpha: self.alpha,
            value,
            infinite: value == f64::INFINITY,
        })
    }
}

/// Arm values `Q(a) ~ N(0, 1)` drawn from a seed (the page's bandit).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct Arms {
    /// Number of arms.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Arms::default().arms, allow_negative_numbers = true))]
    pub arms: usize,
    /// Seed of the values (stream 0).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = Arms::default().seed, allow_negative_numbers = true))]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct BanditStep {
    /// The divergence's alpha.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub alpha: f64,
    /// Temperature eta > 0.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub eta: f64,
    /// Comma-separated arm values.
    #[cfg_attr(feature = "clap", arg(long, value_parser = parse_numbers, allow_hyphen_values = true))]
    pub q: Numbers,
    /// Comma-separated current policy [default: uniform].
    #[cfg_attr(feature = "clap", arg(long, value_parser = parse_numbers, allow_hyphen_values = true))]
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
    /// The initial policy: `pi0`, or uniform.
    fn start(&self) -> Vec<f64> {
        self.pi0
            .clone()
            .unwrap_or_else(|| bandit::uniform(self.q.len()))
    }

    /// Everything the step needs, checked once (the step itself then checks nothing).
    ///
    /// # Errors
    /// α, η out of range, more than [`ranges::ARMS`] arms, `q` empty or not
    /// finite, `pi0` not a distribution or of another length than `q`.
    pub fn check(&self) -> Result<(), Error> {
        ranges::ALPHA.check(self.alpha)?;
        ranges::ETA.check(self.eta)?;
        check_len("q", &self.q, ranges::ARMS)?;
        bandit::check_vectors(&self.start(), &self.q)
    }

    /// The step, with the λ solve's [`crate::core::termination::Termination`].
    ///
    /// # Errors
    /// As [`BanditStep::check`].
    pub fn run(&self) -> Result<Update, Error> {
        self.check()?;
        Ok(bandit::step(&self.start(), &self.q, self.alpha, self.eta))
    }
}

/// Improvement steps with fixed values (`eppo bandit-run`, paper Fig. 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct BanditRun {
    /// The step repeated (`pi0` is the initial policy).
    #[cfg_attr(feature = "clap", command(flatten))]
    pub step: BanditStep,
    /// Number of steps.
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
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

    /// The steps, up to the first whose λ solve does not converge
    /// ([`Trajectory::termination`]).
    ///
    /// # Errors
    /// As [`BanditRun::check`].
    pub fn run(&self) -> Result<BanditRunReport, Error> {
        self.check()?;
        let s = &self.step;
        let t = bandit::steps(s.start(), &s.q, s.alpha, s.eta, self.iterations);
        let regimes = t.policies.iter().map(|p| regime(p).label()).collect();
        Ok(BanditRunReport {
            trajectory: t,
            regimes,
        })
    }
}
