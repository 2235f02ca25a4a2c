//! Policy evaluation with a linear critic `V^w(s) = wᵀφ(s)` (paper §3.3–3.4):
//! the sample-based dual of paper eq. (dual) with λ eliminated.
//!
//! Over N sampled transitions with rewards `r_t` and feature differences
//! `Δφ_t` (one sample of s′ per transition, §3.4; how restarts enter `Δφ` is
//! the sampler's business, see [`crate::approx::algorithm`]), the advantage is
//! `A_t = r_t + wᵀΔφ_t` and, with base weights `b_t = 1/N`,
//!
//! `G(w, η) = min_λ η Σ_t b_t f*_+((A_t − λ)/η) + λ [+ ηε] + (ν/2)‖w‖²`,
//!
//! λ solved by [`crate::lambda::solve`] (the κ clamp of α > 1 is the clamped
//! `f*_+`, exactly as in the tabular dual). `[+ ηε]` is the trust-region form
//! of §3.5, where η is an unknown too; otherwise η is fixed. With
//! `ρ_t = b_t f*′_+(y_t)` (`Σ ρ = 1`) and `y_t = (A_t − λ)/η`:
//!
//! * `∂G/∂w = Σ_t ρ_t Δφ_t + νw`, `∂G/∂η = ε − D_α(ρ‖b)`;
//! * the full Hessian of g in `(w, λ, η)` is `(1/η) Σ_t b_t f*″(y_t) v_t v_tᵀ`
//!   with `v_t = (Δφ_t, −1, −y_t)`; eliminating λ (a Schur complement) leaves the
//!   weighted covariance `Σ u_t v′_t v′_tᵀ − m mᵀ/Σu` of `v′_t = (Δφ_t, −y_t)`
//!   with `u_t = ρ_t/(η(1 + (α−1)y_t))` and `m = Σ u_t v′_t`, plus `νI` on w.
//!
//! Both are sums of rank-one terms over the samples, built in one pass
//! without allocation ([`crate::approx::dense::rank_one_upper`]).
//!
//! The dual is solved in standardised units: each column of Δφ is divided by
//! its standard deviation over the batch and the rewards by theirs (η and λ
//! scale with the rewards, so this changes nothing but the conditioning, and
//! the ridge, which acts on the standardised weights). Columns that are
//! constant zero (one-hot states never met) are left out and keep their old
//! weight.

use crate::approx::dense::{cholesky_solve, dot, factor_damped, mirror_upper, rank_one_upper};
use crate::divergence::divergence_unchecked;
use crate::error::{check_finite_vec, Error};
use crate::fastmath;
use crate::lambda::{self, Lambda};
use crate::termination::Termination;
use serde::Serialize;

/// The ridge ν on the standardised critic weights: keeps the dual strictly
/// convex when features are collinear (one-hot features sum to 1, so their
/// differences have a null direction).
pub const CRITIC_RIDGE: f64 = 1e-6;
/// Converged when `max |∇G| ≤ GRAD_TOL` (standardised units)...
pub const GRAD_TOL: f64 = 1e-9;
/// ...or when half the squared Newton decrement is below `DECREMENT_TOL·(1 + |G|)`.
pub const DECREMENT_TOL: f64 = 1e-14;
/// Newton steps before the solve reports [`Termination::IterationCap`].
pub const MAX_NEWTON: u32 = 100;
/// The range of the standardised η in the trust-region search.
pub const ETA_RANGE: (f64, f64) = (1e-8, 1e8);

/// How η is set in one solve (in the rewards' own units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Temperature {
    /// A given η.
    Fixed(f64),
    /// `D_α(ρ‖b) ≤ ε`, η optimised jointly with w.
    TrustRegion(f64),
}

/// The solved critic, in the rewards' and features' own units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriticSolution {
    /// The critic weights w.
    pub w: Vec<f64>,
    /// The temperature η (given, or optimised under the trust region).
    pub eta: f64,
    /// The normaliser λ at (w, η).
    pub lambda: f64,
    /// The dual value `G` (without the ridge).
    pub dual: f64,
    /// `ρ_t`, summing to 1: the weights of the policy fit (eq. WML).
    #[serde(skip)]
    pub rho: Vec<f64>,
    /// `D_α(ρ‖b)` with `b_t = 1/N`.
    pub divergence: f64,
    /// `1/Σ ρ_t²`: how many samples carry the fit.
    pub effective_sample_size: f64,
    /// How many samples have weight exactly 0 (clamped by κ, α > 1).
    pub clamped: usize,
    /// Newton steps taken.
    pub newton_steps: u32,
    /// Hessians built (a step may reuse the last one, a chord step).
    pub hessians: u32,
    /// `max |∇G|` at the returned point (standardised units).
    pub gradient_norm: f64,
    /// Why the solve stopped.
    pub termination: Termination,
}

/// The sample-based dual on one batch.
#[derive(Debug, Clone)]
pub struct SampleDual {
    d: usize,
    /// Standardised Δφ, row-major `N × d`.
    x: Vec<f64>,
    /// σ_j per column (0: column left out).
    col_scale: Vec<f64>,
    /// Standardised rewards.
    r: Vec<f64>,
    reward_scale: f64,
    base: Vec<f64>,
    adv: Vec<f64>,
    rho: Vec<f64>,
    u: Vec<f64>,
    lam: Option<Lambda>,
    eta: f64,
    /// The rounding error of the last value (see [`SampleDual::value`]).
    noise: f64,
    scratch: Vec<f64>,
}

/// Which unknowns a solve has: w alone (η given, standardised) or (w, η).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unknowns {
    /// η fixed at this standardised value.
    Weights {
        /// The standardised η.
        eta: f64,
    },
    /// η is the last unknown; the dual gains `ηε`.
    WeightsAndEta {
        /// The trust region's ε.
        epsilon: f64,
    },
}

impl SampleDual {
    /// The batch `Δφ` (row-major `N × d`) and rewards (length N).
    ///
    /// # Errors
    /// Fewer than 2 samples, mismatched lengths, non-finite entries.
    pub fn new(dphi: &[f64], rewards: &[f64], d: usize) -> Result<SampleDual, Error> {
        let mut dual = SampleDual {
            d,
            x: Vec::new(),
            col_scale: Vec::new(),
            r: Vec::new(),
            reward_scale: 1.0,
            base: Vec::new(),
            adv: Vec::new(),
            rho: Vec::new(),
            u: Vec::new(),
            lam: None,
            eta: 1.0,
            noise: 0.0,
            scratch: Vec::new(),
        };
        dual.refill(dphi, rewards, d)?;
        Ok(dual)
    }

    /// [`SampleDual::new`] on a new batch in this dual's buffers (the state
    /// afterwards is the same as a new dual's; nothing of the old batch
    /// remains, and nothing is allocated when the sizes do not grow).
    ///
    /// # Errors
    /// As [`SampleDual::new`]; the dual is then unusable until a refill succeeds.
    pub fn refill(&mut self, dphi: &[f64], rewards: &[f64], d: usize) -> Result<(), Error> {
        let n = rewards.len();
        self.lam = None;
        check_finite_vec("rewards", rewards)?;
        check_finite_vec("feature differences", dphi)?;
        if n < 2 || d == 0 || dphi.len() != n * d {
            return Err(Error::Vector {
                name: "feature differences",
                reason: format!(
                    "need at least 2 samples and N × d = {n} × {d} entries, got {}",
                    dphi.len()
                ),
            });
        }
        let nf = n as f64;
        // mean and mean square per column, into `scratch` (2d entries).
        let acc = &mut self.scratch;
        acc.clear();
        acc.resize(2 * d, 0.0);
        let (mean, sq) = acc.split_at_mut(d);
        for row in dphi.chunks_exact(d) {
            for j in 0..d {
                mean[j] += row[j] / nf;
                sq[j] += row[j] * row[j] / nf;
            }
        }
        self.col_scale.clear();
        self.col_scale
            .extend((0..d).map(|j| (sq[j] - mean[j] * mean[j]).max(0.0).sqrt()));
        let top = self.col_scale.iter().fold(0.0f64, |m, &s| m.max(s));
        // A constant column shifts every advantage equally (absorbed by λ) and
        // a zero column carries nothing: both are left out.
        for s in self.col_scale.iter_mut() {
            if *s <= 1e-12 * top {
                *s = 0.0;
            }
        }
        let col_scale = &self.col_scale;
        self.x.clear();
        self.x.resize(n * d, 0.0);
        for (xr, row) in self.x.chunks_exact_mut(d).zip(dphi.chunks_exact(d)) {
            for j in 0..d {
                if col_scale[j] > 0.0 {
                    xr[j] = row[j] / col_scale[j];
                }
            }
        }
        let rm = rewards.iter().sum::<f64>() / nf;
        let rv = rewards.iter().map(|r| (r - rm).powi(2)).sum::<f64>() / nf;
        let reward_scale = if rv > 0.0 { rv.sqrt() } else { 1.0 };
        self.d = d;
        self.reward_scale = reward_scale;
        self.r.clear();
        self.r.extend(rewards.iter().map(|r| r / reward_scale));
        self.base.clear();
        self.base.resize(n, 1.0 / nf);
        for v in [&mut self.adv, &mut self.rho, &mut self.u] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.eta = 1.0;
        self.noise = 0.0;
        Ok(())
    }

    /// The rewards' standard deviation, the unit of the standardised η and λ.
    pub fn reward_scale(&self) -> f64 {
        self.reward_scale
    }

    /// The number of unknowns (d, plus 1 for η).
    pub fn unknowns(&self, u: Unknowns) -> usize {
        self.d + usize::from(matches!(u, Unknowns::WeightsAndEta { .. }))
    }

    fn eta_of(&self, z: &[f64], u: Unknowns) -> f64 {
        match u {
            Unknowns::Weights { eta } => eta,
            Unknowns::WeightsAndEta { .. } => z[self.d],
        }
    }

    /// Evaluates `G` at the standardised point `z = (w̃[, η̃])` and keeps what
    /// the gradient and Hessian need. `+∞` for η̃ ≤ 0.
    ///
    /// G is formed as λ plus small terms, and λ itself from log-weights of
    /// size `ln N + max|A|/η` (α = 1: `λ = η ln Σ b e^{A/η}`), so its rounding
    /// error is about `ε_mach (|G| + |λ| + η ln N + max|A|)`: below that no
    /// step can show a decrease, and the solver stops there.
    pub fn value(&mut self, z: &[f64], alpha: f64, u: Unknowns) -> f64 {
        let d = self.d;
        let eta = self.eta_of(z, u);
        if eta.is_nan() || eta <= 0.0 || !eta.is_finite() || z.iter().any(|v| !v.is_finite()) {
            self.lam = None;
            return f64::INFINITY;
        }
        let w = &z[..d];
        let mut amax = 0.0f64;
        for ((a, row), &r) in self.adv.iter_mut().zip(self.x.chunks_exact(d)).zip(&self.r) {
            let s = r + dot(w, row);
            *a = s;
            amax = amax.max(s.abs());
        }
        // The last point's λ starts the solve: Newton's trial points are close.
        let hint = self.lam.map(|l| l.lambda);
        let lam = lambda::solve_from(&self.base, &self.adv, alpha, eta, &mut self.rho, hint);
        self.lam = Some(lam);
        self.eta = eta;
        let ridge = 0.5 * CRITIC_RIDGE * w.iter().map(|v| v * v).sum::<f64>();
        let tr = match u {
            Unknowns::Weights { .. } => 0.0,
            Unknowns::WeightsAndEta { epsilon } => eta * epsilon,
        };
        let value = lam.dual + ridge + tr;
        let ln_n = fastmath::ln(self.base.len() as f64);
        self.noise = 64.0 * f64::EPSILON * (value.abs() + lam.lambda.abs() + eta * ln_n + amax);
        value
    }

    /// The weights `ρ_t` at the last evaluated point (0 where κ clamps).
    pub fn weights(&self) -> &[f64] {
        &self.rho
    }

    /// `D_α(ρ‖b)` at the last evaluated point.
    pub fn divergence(&self, alpha: f64) -> f64 {
        divergence_unchecked(alpha, &self.rho, &self.base)
    }

    /// `∇G` at the last evaluated point `z` (length [`SampleDual::unknowns`]).
    pub fn gradient(&self, z: &[f64], alpha: f64, u: Unknowns, g: &mut [f64]) {
        let d = self.d;
        g.fill(0.0);
        for (row, &p) in self.x.chunks_exact(d).zip(&self.rho) {
            if p != 0.0 {
                for j in 0..d {
                    g[j] += p * row[j];
                }
            }
        }
        for j in 0..d {
            g[j] += CRITIC_RIDGE * z[j];
        }
        if let Unknowns::WeightsAndEta { epsilon } = u {
            g[d] = epsilon - self.divergence(alpha);
        }
    }

    /// `∇²G` at the last evaluated point, row-major `k × k`.
    pub fn hessian(&mut self, u: Unknowns, h: &mut [f64]) {
        let d = self.d;
        let k = self.unknowns(u);
        let Some(lam) = self.lam else {
            h.fill(f64::NAN);
            return;
        };
        let eta = self.eta;
        for ((ut, &p), &a) in self.u.iter_mut().zip(&self.rho).zip(&self.adv) {
            *ut = if p > 0.0 {
                p * lam.inv_base(a) / eta
            } else {
                0.0
            };
        }
        h.fill(0.0);
        // Σ u x xᵀ into the leading d × d block (its own row stride k).
        if k == d {
            rank_one_upper(&self.x, d, &self.u, h);
        } else {
            self.scratch.clear();
            self.scratch.resize(d * d, 0.0);
            rank_one_upper(&self.x, d, &self.u, &mut self.scratch);
            for j in 0..d {
                h[j * k..j * k + d].copy_from_slice(&self.scratch[j * d..(j + 1) * d]);
            }
        }
        let total: f64 = self.u.iter().sum();
        let mut m = vec![0.0; k];
        let (mut xy, mut yy, mut my) = (vec![0.0; d], 0.0, 0.0);
        for ((row, &ut), &a) in self.x.chunks_exact(d).zip(&self.u).zip(&self.adv) {
            if ut == 0.0 {
                continue;
            }
            let y = (a - lam.lambda) / eta;
            for j in 0..d {
                m[j] += ut * row[j];
                xy[j] -= ut * y * row[j];
            }
            my -= ut * y;
            yy += ut * y * y;
        }
        if k > d {
            m[d] = my;
            for j in 0..d {
                h[j * k + d] = xy[j];
            }
            h[d * k + d] = yy;
        }
        if total > 0.0 {
            for j in 0..k {
                for l in j..k {
                    h[j * k + l] -= m[j] * m[l] / total;
                }
            }
        }
        mirror_upper(h, k);
        for j in 0..d {
            h[j * k + j] += CRITIC_RIDGE;
        }
    }

    /// Standardised `(w̃, η̃)` of weights and η in their own units.
    pub fn standardise(&self, w: &[f64], eta: f64) -> (Vec<f64>, f64) {
        let z = w
            .iter()
            .zip(&self.col_scale)
            .map(|(&wj, &s)| wj * s / self.reward_scale)
            .collect();
        (z, eta / self.reward_scale)
    }

    /// Minimises G by Newton's method with a backtracking (Armijo) line search
    /// (a step reuses the last Hessian while that still cuts the gradient
    /// fourfold: a chord step; the Hessian is rebuilt otherwise) from `w0` (own units) and, for the trust region, `eta0` (own units;
    /// `None`: the Pearson estimate `σ_r/√(2ε)`).
    pub fn solve(
        &mut self,
        alpha: f64,
        temperature: Temperature,
        w0: &[f64],
        eta0: Option<f64>,
    ) -> CriticSolution {
        let d = self.d;
        let (mut z, unknowns) = match temperature {
            Temperature::Fixed(eta) => {
                let (w, e) = self.standardise(w0, eta);
                (w, Unknowns::Weights { eta: e })
            }
            Temperature::TrustRegion(epsilon) => {
                let guess = eta0.unwrap_or(self.reward_scale / (2.0 * epsilon).sqrt());
                let (mut w, e) = self.standardise(w0, guess);
                w.push(e.clamp(ETA_RANGE.0, ETA_RANGE.1));
                (w, Unknowns::WeightsAndEta { epsilon })
            }
        };
        let k = z.len();
        let mut g = vec![0.0; k];
        let mut h = vec![0.0; k * k];
        let mut step = vec![0.0; k];
        let mut trial = vec![0.0; k];
        let mut value = self.value(&z, alpha, unknowns);
        let mut termination = Termination::IterationCap;
        let (mut steps, mut hessians) = (0, 0);
        let mut factor = Vec::new();
        // Whether `factor` holds the Hessian at the current z, at an earlier
        // point (a chord step), or nothing yet.
        let (mut fresh, mut have) = (false, false);
        let mut refresh = true;
        if !value.is_finite() {
            termination = Termination::NotFinite;
        }
        self.gradient(&z, alpha, unknowns, &mut g);
        while termination == Termination::IterationCap && steps < MAX_NEWTON {
            let gnorm = max_abs(&g);
            if gnorm <= GRAD_TOL {
                termination = Termination::Converged;
                break;
            }
            if refresh || !have {
                self.hessian(unknowns, &mut h);
                hessians += 1;
                if factor_damped(&h, k, &mut factor).is_none() {
                    termination = Termination::NotFinite;
                    break;
                }
                (fresh, have, refresh) = (true, true, false);
            }
            for (s, &gj) in step.iter_mut().zip(&g) {
                *s = -gj;
            }
            cholesky_solve(&factor, k, &mut step);
            let slope: f64 = step.iter().zip(&g).map(|(a, b)| a * b).sum();
            if slope.is_nan() || slope >= 0.0 {
                // Not a descent direction: only a stale factor can do that.
                if fresh {
                    termination = Termination::NotFinite;
                    break;
                }
                refresh = true;
                continue;
            }
            if fresh && -0.5 * slope <= (DECREMENT_TOL * (1.0 + value.abs())).max(self.noise) {
                termination = Termination::Converged;
                break;
            }
            steps += 1;
            // η may shrink at most fourfold in one step (it must stay positive).
            let mut t: f64 = 1.0;
            if k > d && step[d] < 0.0 {
                t = t.min(0.75 * z[d] / -step[d]);
            }
            let mut accepted = false;
            for _ in 0..50 {
                for ((tr, &zj), &sj) in trial.iter_mut().zip(&z).zip(&step) {
                    *tr = zj + t * sj;
                }
                if k > d {
                    trial[d] = trial[d].clamp(ETA_RANGE.0, ETA_RANGE.1);
                }
                let v = self.value(&trial, alpha, unknowns);
                if v.is_finite() && v < value && v <= value + 1e-4 * t * slope {
                    value = v;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if accepted {
                std::mem::swap(&mut z, &mut trial);
                self.gradient(&z, alpha, unknowns, &mut g);
                // Keep the factor (a chord step) while it still cuts the
                // gradient fourfold per step; refresh it otherwise.
                refresh = max_abs(&g) > 0.25 * gnorm;
                fresh = false;
            } else {
                // Back to z: no step decreased G.
                value = self.value(&z, alpha, unknowns);
                if !fresh {
                    refresh = true;
                    continue;
                }
                // At G's rounding floor that is convergence, otherwise a failure.
                termination = if -0.5 * slope <= 1e3 * self.noise {
                    Termination::Converged
                } else {
                    Termination::LineSearchFailed
                };
            }
        }
        self.gradient(&z, alpha, unknowns, &mut g);
        let lam = self.lam.map_or(f64::NAN, |l| l.lambda);
        let eta = self.eta_of(&z, unknowns);
        let sr = self.reward_scale;
        let w = (0..d)
            .map(|j| {
                let s = self.col_scale[j];
                if s > 0.0 {
                    z[j] * sr / s
                } else {
                    w0[j]
                }
            })
            .collect();
        let ridge = 0.5 * CRITIC_RIDGE * z[..d].iter().map(|v| v * v).sum::<f64>();
        let tr = match unknowns {
            Unknowns::Weights { .. } => 0.0,
            Unknowns::WeightsAndEta { epsilon } => eta * epsilon,
        };
        let sum_sq: f64 = self.rho.iter().map(|p| p * p).sum();
        CriticSolution {
            w,
            eta: eta * sr,
            lambda: lam * sr,
            dual: (value - ridge - tr) * sr,
            divergence: self.divergence(alpha),
            effective_sample_size: 1.0 / sum_sq,
            clamped: self.rho.iter().filter(|&&p| p == 0.0).count(),
            rho: self.rho.clone(),
            newton_steps: steps,
            hessians,
            gradient_norm: max_abs(&g),
            termination,
        }
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
