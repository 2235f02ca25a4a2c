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
//! λ solved by `core::lambda::solve` (the κ clamp of α > 1 is the clamped
//! `f*_+`, exactly as in the tabular dual). `[+ ηε]` is the trust-region form
//! of §3.5, where η is an unknown too; otherwise η is fixed. With
//! `ρ_t = b_t f*′_+(y_t)` (`Σ ρ = 1`) and `y_t = (A_t − λ)/η`:
//!
//! * `∂G/∂w = Σ_t ρ_t Δφ_t + νw`, `∂G/∂η = ε − D_α(ρ‖b)`;
//! * the full Hessian of g in `(w, λ, η)` is `(1/η) Σ_t b_t f*″(y_t) v_t v_tᵀ`
//!   with `v_t = (Δφ_t, −1, −y_t)`; eliminating λ (a Schur complement) leaves the
//!   weighted covariance `Σ u v′v′ᵀ − m mᵀ/Σu` of `v′_t = (Δφ_t, −y_t)`
//!   with `u_t = ρ_t/(η(1 + (α−1)y_t))` and `m = Σ u_t v′_t`, plus `νI` on w.
//!   It holds for rows measured from any origin; they are measured from the
//!   heaviest sample's where its share `u_j/Σ_{t≠j} u_t` would cost the
//!   one-pass sums more than 1e-12 of their precision (at α ≪ 0 it reaches
//!   10²⁹, and from 0 the sums cancel to noise).
//!
//! Both are sums of rank-one terms over the samples, built in one pass
//! without allocation (`numerics::linalg::rank_one_upper`).
//!
//! Newton on G is one of two solvers: outside [`DUAL_FIRST`] the primal of
//! eq. (6) over the batch (`core::primal`) runs first, each the other's
//! fallback ([`SampleDual::solve`]).
//!
//! The dual is solved in standardised units: each column of Δφ is divided by
//! its standard deviation over the batch and the rewards by theirs (η and λ
//! scale with the rewards, so this changes nothing but the conditioning, and
//! the ridge, which acts on the standardised weights). Columns that are
//! constant zero (one-hot states never met) are left out and keep their old
//! weight.
//!
//! Public: [`SampleDual`] (the dual over a batch, with G's value and
//! derivatives for the tests), its [`Unknowns`], the temperature step it solves at
//! ([`crate::core::temperature::Step`]), the
//! [`CriticSolution`] and the Newton budgets a caller may check; the
//! tolerances and the conjugate-gradient settings stay inside.

use crate::core::divergence::divergence_unchecked;
use crate::core::error::{check_finite_vec, Error, VectorReason};
use crate::core::lambda::{self, Lambda};
use crate::core::primal::{self, Primal, Problem, Rows, Start};
use crate::core::ranges::CRITIC_TRUST_ETA as ETA_SEARCH;
use crate::core::temperature::Step;
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::illinois::illinois;
use crate::numerics::linalg::{cholesky_solve, dot, factor_damped, mirror_upper, rank_one_upper};
use serde::Serialize;
use std::cell::{Cell, RefCell};

/// The ridge ν on the standardised critic weights: keeps the dual strictly
/// convex when features are collinear (one-hot features sum to 1, so their
/// differences have a null direction).
pub const CRITIC_RIDGE: f64 = 1e-6;
/// Converged when `max |∇G| ≤ GRAD_TOL` (standardised units)...
pub const GRAD_TOL: f64 = 1e-9;
/// ...or when half the squared Newton decrement is below `DECREMENT_TOL·(1 + |G|)`
/// (or G's rounding) while `max |∇G| ≤ DECREMENT_GRAD_MAX`.
pub(crate) const DECREMENT_TOL: f64 = 1e-14;
/// The largest gradient a vanishing Newton decrement may stop at. Near the κ
/// kinks of α > 2, `f*″` is unbounded, so the Hessian can be huge while the
/// gradient is not: the decrement `½gᵀH⁻¹g` then vanishes beside a gradient
/// of 0.1 (lqr1 at α = 100, η = 10⁻⁶), far from the minimum. Converged solves
/// at the rounding floor end with gradients of at most about 10⁻⁵.
pub const DECREMENT_GRAD_MAX: f64 = 1e-4;
/// Newton steps before the solve reports [`Termination::IterationCap`].
pub const MAX_NEWTON: u32 = 100;
/// Hessian–vector products per conjugate-gradient solve before the Hessian
/// is rebuilt at the current point (one Hessian costs about as much as
/// 10–15 products).
pub(crate) const CG_MAX: usize = 8;
/// The conjugate-gradient steps solve the Newton system to a residual of
/// `min(CG_FORCING, √‖∇G‖∞)` relative to the gradient (an inexact Newton
/// method with superlinear convergence).
pub(crate) const CG_FORCING: f64 = 0.1;
/// The shortest line-search step tried (2⁻⁵⁰ of the Newton step).
pub(crate) const MIN_STEP: f64 = 8.881_784_197_001_252e-16;
/// The relative precision the one-pass curvature sums may lose to the
/// heaviest sample before they are measured from its row.
const ANCHOR_LOSS: f64 = 1e-12;
/// The α range where Newton on the dual runs first, the primal in the
/// weights being its fallback; outside it the order is reversed.
pub const DUAL_FIRST: (f64, f64) = (-2.0, 5.0);
/// Newton steps of one primal solve.
pub(crate) const PRIMAL_STEPS: u32 = 400;
/// Objective evaluations (line-search trials) of one primal solve.
pub(crate) const PRIMAL_EVALUATIONS: u32 = 2000;
/// Primal solves of one trust-region search before it reports `IterationCap`.
pub(crate) const TRUST_SOLVES: u32 = 40;
/// The search over η stops at `|D_α(ρ‖b) − ε| ≤ TRUST_TOL` (below [`GRAD_TOL`]).
pub(crate) const TRUST_TOL: f64 = 5e-10;
/// The trust-region search widens its bracket by at most this step in `ln η` (a factor 4).
pub(crate) const TRUST_WIDEN: f64 = 1.386_294_361_119_890_6;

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
    /// Hessians built (the other steps solve the Newton system by
    /// conjugate gradients preconditioned with the last one).
    pub hessians: u32,
    /// Hessian–vector products of those conjugate-gradient solves.
    pub hessian_products: u32,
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
    /// `y_t = (A_t − λ)/η` at the last point whose curvature was prepared.
    y: Vec<f64>,
    /// `x_t·p_w` of the last Hessian–vector product (the step's `XΔw` is
    /// accumulated from them for the line search).
    xp: Vec<f64>,
    /// `m = Σ u_t v′_t` of the prepared curvature (filled by the first product).
    m: Vec<f64>,
    /// `Σ u_t` of the prepared curvature.
    total: f64,
    /// Whether the rows are measured from the heaviest sample's (see
    /// [`SampleDual::prepare_curvature`]); its `Δφ_j` (else 0) and `y_j` (else 0).
    anchored: bool,
    anchor: Vec<f64>,
    y_anchor: f64,
    /// `Δφ_t − Δφ_j` when anchored, `N × d`.
    centred: Vec<f64>,
    /// The Cholesky factor of the last Hessian built in this solve (the
    /// preconditioner of the conjugate-gradient steps).
    factor: Vec<f64>,
}

/// The conjugate-gradient solver's vectors (kept across steps).
#[derive(Debug, Clone, Default)]
struct Pcg {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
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
            y: Vec::new(),
            xp: Vec::new(),
            m: Vec::new(),
            total: 0.0,
            anchored: false,
            anchor: Vec::new(),
            y_anchor: 0.0,
            centred: Vec::new(),
            factor: Vec::new(),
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
    pub(crate) fn refill(&mut self, dphi: &[f64], rewards: &[f64], d: usize) -> Result<(), Error> {
        let n = rewards.len();
        self.lam = None;
        check_finite_vec("rewards", rewards)?;
        check_finite_vec("feature differences", dphi)?;
        if n < 2 || d == 0 || dphi.len() != n * d {
            return Err(Error::Vector {
                name: "feature differences",
                reason: VectorReason::Batch {
                    len: dphi.len(),
                    samples: n,
                    features: d,
                },
            });
        }
        let nf = n as f64;
        // Σ Δφ and Σ Δφ² per column, into `scratch` (2d entries).
        let acc = &mut self.scratch;
        acc.clear();
        acc.resize(2 * d, 0.0);
        let (sum, sq) = acc.split_at_mut(d);
        for row in dphi.chunks_exact(d) {
            for j in 0..d {
                sum[j] += row[j];
                sq[j] += row[j] * row[j];
            }
        }
        let inv_n = 1.0 / nf;
        self.col_scale.clear();
        self.col_scale.extend((0..d).map(|j| {
            let mean = sum[j] * inv_n;
            (sq[j] * inv_n - mean * mean).max(0.0).sqrt()
        }));
        let top = self.col_scale.iter().fold(0.0f64, |m, &s| m.max(s));
        // A constant column shifts every advantage equally (absorbed by λ) and
        // a zero column carries nothing: both are left out (their x is 0).
        for s in self.col_scale.iter_mut() {
            if *s <= 1e-12 * top {
                *s = 0.0;
            }
        }
        // 1/σ_j (0 for a column left out), into `scratch`.
        let inv = &mut self.scratch;
        inv.clear();
        inv.extend(
            self.col_scale
                .iter()
                .map(|&s| if s > 0.0 { 1.0 / s } else { 0.0 }),
        );
        // Every entry is written: no need to clear.
        self.x.resize(n * d, 0.0);
        for (xr, row) in self.x.chunks_exact_mut(d).zip(dphi.chunks_exact(d)) {
            for ((x, &v), &i) in xr.iter_mut().zip(row).zip(inv.iter()) {
                *x = v * i;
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
        for v in [
            &mut self.adv,
            &mut self.rho,
            &mut self.u,
            &mut self.y,
            &mut self.xp,
        ] {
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
        if !self.valid_point(z, u) {
            return f64::INFINITY;
        }
        let d = self.d;
        let w = &z[..d];
        for ((a, row), &r) in self.adv.iter_mut().zip(self.x.chunks_exact(d)).zip(&self.r) {
            *a = r + dot(w, row);
        }
        self.value_of_advantages(z, alpha, u)
    }

    /// [`SampleDual::value`] at `z = z₀ + t·s` from the advantages at `z₀`
    /// and `X s_w` (O(N) instead of a pass over the N × d batch; the same
    /// advantages up to rounding in the last bits).
    fn value_along(
        &mut self,
        z: &[f64],
        alpha: f64,
        u: Unknowns,
        adv0: &[f64],
        t: f64,
        xs: &[f64],
    ) -> f64 {
        if !self.valid_point(z, u) {
            return f64::INFINITY;
        }
        for ((a, &a0), &q) in self.adv.iter_mut().zip(adv0).zip(xs) {
            *a = a0 + t * q;
        }
        self.value_of_advantages(z, alpha, u)
    }

    /// η̃ > 0 and z finite (otherwise the point is outside the domain and
    /// forgets the last λ).
    fn valid_point(&mut self, z: &[f64], u: Unknowns) -> bool {
        let eta = self.eta_of(z, u);
        if eta.is_nan() || eta <= 0.0 || !eta.is_finite() || z.iter().any(|v| !v.is_finite()) {
            self.lam = None;
            return false;
        }
        true
    }

    /// G from the advantages in `self.adv` at `z`.
    fn value_of_advantages(&mut self, z: &[f64], alpha: f64, u: Unknowns) -> f64 {
        let eta = self.eta_of(z, u);
        let w = &z[..self.d];
        let amax = self.adv.iter().fold(0.0f64, |m, a| m.max(a.abs()));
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

    /// `∇²G` at the last evaluated point, row-major `k × k`: the u-weighted
    /// covariance `Σ u v′v′ᵀ − m mᵀ/Σu` of the rows `v′_t = (Δφ_t[, −y_t])`,
    /// measured from the heaviest sample's row where its share would cost the
    /// one-pass sums precision (see the module docs).
    pub fn hessian(&mut self, u: Unknowns, h: &mut [f64]) {
        let d = self.d;
        let k = self.unknowns(u);
        // u_t, y_t and Σu, as for the Hessian–vector products.
        if !self.prepare_curvature() {
            h.fill(f64::NAN);
            return;
        }
        h.fill(0.0);
        let rows = if self.anchored {
            &self.centred
        } else {
            &self.x
        };
        // Σ u x xᵀ into the leading d × d block (its own row stride k).
        if k == d {
            rank_one_upper(rows, d, &self.u, h);
        } else {
            self.scratch.clear();
            self.scratch.resize(d * d, 0.0);
            rank_one_upper(rows, d, &self.u, &mut self.scratch);
            for j in 0..d {
                h[j * k..j * k + d].copy_from_slice(&self.scratch[j * d..(j + 1) * d]);
            }
        }
        let total = self.total;
        let mut m = vec![0.0; k];
        let (mut xe, mut ee, mut me) = (vec![0.0; d], 0.0, 0.0);
        for ((row, &ut), &y) in rows.chunks_exact(d).zip(&self.u).zip(&self.y) {
            if ut == 0.0 {
                continue;
            }
            let e = self.y_anchor - y;
            for j in 0..d {
                m[j] += ut * row[j];
                xe[j] += ut * e * row[j];
            }
            me += ut * e;
            ee += ut * e * e;
        }
        if k > d {
            m[d] = me;
            for j in 0..d {
                h[j * k + d] = xe[j];
            }
            h[d * k + d] = ee;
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

    /// Prepares the curvature at the last evaluated point for [`SampleDual::hessian`]
    /// and the Hessian–vector products: `u_t`, `y_t` and `Σ u_t` (O(N); `m`
    /// follows in the first product), and the anchor the rows are measured from.
    /// `false` if there is no evaluated point.
    ///
    /// The one-pass covariance `Σ u v′v′ᵀ − m mᵀ/Σu` is exact for any anchor
    /// but cancels in proportion to the heaviest sample's share: at α ≪ 0 the
    /// best sample sits beside the domain edge with `u_j ~ 10²⁹ Σ_{t≠j} u_t`,
    /// and from 0 the sums cancel to noise that is not even positive
    /// semidefinite. Where `u_j` would cost them more than `ANCHOR_LOSS` of
    /// their precision, the rows are measured from `v′_j` (`c_t = v′_t − v′_j`,
    /// formed element by element in O(N·d), so `c_j = 0` exactly).
    fn prepare_curvature(&mut self) -> bool {
        let Some(lam) = self.lam else {
            return false;
        };
        let eta = self.eta;
        for (((ut, yt), &p), &a) in self
            .u
            .iter_mut()
            .zip(self.y.iter_mut())
            .zip(&self.rho)
            .zip(&self.adv)
        {
            *ut = if p > 0.0 {
                p * lam.inv_base(a) / eta
            } else {
                0.0
            };
            *yt = (a - lam.lambda) / eta;
        }
        self.total = self.u.iter().sum();
        self.m.clear();
        let (j, uj) =
            self.u.iter().enumerate().fold(
                (0, 0.0),
                |best, (t, &w)| if w > best.1 { (t, w) } else { best },
            );
        self.anchored = uj > ANCHOR_LOSS / f64::EPSILON * (self.total - uj);
        let d = self.d;
        self.anchor.clear();
        if self.anchored {
            self.anchor.extend_from_slice(&self.x[j * d..(j + 1) * d]);
            self.y_anchor = self.y[j];
            self.centred.resize(self.x.len(), 0.0);
            for (c, row) in self.centred.chunks_exact_mut(d).zip(self.x.chunks_exact(d)) {
                for ((cj, &x), &a) in c.iter_mut().zip(row).zip(&self.anchor) {
                    *cj = x - a;
                }
            }
        } else {
            self.anchor.resize(d, 0.0);
            self.y_anchor = 0.0;
        }
        true
    }

    /// `out = ∇²G p` at the prepared point without forming the Hessian: one
    /// pass over the samples, `Σ_t u_t v′_t (v′_tᵀp) − m (mᵀp)/Σu + ν p_w`
    /// with `v′_t` measured from the anchor (2·N·d multiply-adds; the first
    /// product also accumulates `m`). Leaves `x_t·p_w` in `self.xp`.
    fn hessian_vector(&mut self, u: Unknowns, p: &[f64], out: &mut [f64]) {
        let d = self.d;
        let k = self.unknowns(u);
        let pe = if k > d { p[d] } else { 0.0 };
        let first = self.m.is_empty();
        if first {
            self.m.resize(k, 0.0);
        }
        let anchor_p = dot(&self.anchor, &p[..d]);
        let rows = if self.anchored {
            &self.centred
        } else {
            &self.x
        };
        out.fill(0.0);
        let (mut out_e, mut me) = (0.0, 0.0);
        for (((row, &ut), &yt), xp) in rows
            .chunks_exact(d)
            .zip(&self.u)
            .zip(&self.y)
            .zip(self.xp.iter_mut())
        {
            let q = dot(row, &p[..d]);
            *xp = q + anchor_p;
            if ut == 0.0 {
                continue;
            }
            let e = self.y_anchor - yt;
            let c = ut * (q + e * pe);
            for (o, &x) in out[..d].iter_mut().zip(row) {
                *o += c * x;
            }
            out_e += c * e;
            if first {
                for (mj, &x) in self.m[..d].iter_mut().zip(row) {
                    *mj += ut * x;
                }
                me += ut * e;
            }
        }
        if k > d {
            out[d] = out_e;
            if first {
                self.m[d] = me;
            }
        }
        if self.total > 0.0 {
            let mp = dot(&self.m, p) / self.total;
            for (o, &mj) in out.iter_mut().zip(&self.m) {
                *o -= mj * mp;
            }
        }
        for j in 0..d {
            out[j] += CRITIC_RIDGE * p[j];
        }
    }

    /// Solves `∇²G s = −g` at the prepared point by conjugate gradients
    /// preconditioned with the kept factor `M = LLᵀ` (the Hessian at an
    /// earlier point), to `‖r‖₂ ≤ tol·‖g‖₂` in at most `CG_MAX` products.
    /// Returns whether it reached the tolerance; `s` is a descent direction
    /// either way (a CG iterate) unless the curvature came out non-positive
    /// (then `s` is zero and the answer `false`).
    fn pcg(
        &mut self,
        u: Unknowns,
        g: &[f64],
        tol: f64,
        s: &mut [f64],
        xs: &mut [f64],
        work: &mut Pcg,
    ) -> (bool, u32) {
        let k = g.len();
        let Pcg { r, z, p, q } = work;
        for v in [&mut *r, &mut *z, &mut *p, &mut *q] {
            v.clear();
            v.resize(k, 0.0);
        }
        s.fill(0.0);
        xs.fill(0.0);
        for (rj, &gj) in r.iter_mut().zip(g) {
            *rj = -gj;
        }
        let gn = dot(r, r).sqrt();
        z.copy_from_slice(r);
        cholesky_solve(&self.factor, k, z);
        p.copy_from_slice(z);
        let mut rz = dot(r, z);
        for i in 1..=CG_MAX as u32 {
            self.hessian_vector(u, p, q);
            let pq = dot(p, q);
            if pq.is_nan() || pq <= 0.0 || rz.is_nan() || rz <= 0.0 {
                s.fill(0.0);
                return (false, i);
            }
            let a = rz / pq;
            for (sj, &pj) in s.iter_mut().zip(p.iter()) {
                *sj += a * pj;
            }
            for (q, &xp) in xs.iter_mut().zip(&self.xp) {
                *q += a * xp;
            }
            for (rj, &qj) in r.iter_mut().zip(q.iter()) {
                *rj -= a * qj;
            }
            if dot(r, r).sqrt() <= tol * gn {
                return (true, i);
            }
            z.copy_from_slice(r);
            cholesky_solve(&self.factor, k, z);
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (pj, &zj) in p.iter_mut().zip(z.iter()) {
                *pj = zj + beta * *pj;
            }
        }
        (false, CG_MAX as u32)
    }

    /// Standardised `(w̃, η̃)` of weights and η in their own units.
    pub(crate) fn standardise(&self, w: &[f64], eta: f64) -> (Vec<f64>, f64) {
        let z = w
            .iter()
            .zip(&self.col_scale)
            .map(|(&wj, &s)| wj * s / self.reward_scale)
            .collect();
        (z, eta / self.reward_scale)
    }

    /// Minimises G over w (and η under the trust region) from `w0` (own
    /// units) and `eta0` (own units; `None`: the Pearson estimate `σ_r/√(2ε)`),
    /// by two solvers, each the fallback of the other:
    ///
    /// * Newton on the dual itself (below), fast from the last batch's w; it
    ///   runs first inside [`DUAL_FIRST`];
    /// * the primal of eq. (6) over the batch in the weights `r = ρ/b`
    ///   (`core::primal`), whose multipliers are w and λ, with the ridge; η
    ///   of the trust region by a bracketed search on `ln D − ln ε`.
    ///
    /// Why both: at α ≪ 0 the best samples carry their weight from a gap to
    /// the domain edge of 10⁻³⁰ (`f*′ = (1 + (α−1)y)^{1/(α−1)}` is nearly flat
    /// elsewhere), and at α ≫ 1 samples sit beside the κ kinks where f*″ is
    /// unbounded: there G is nearly piecewise linear in w and Newton's
    /// quadratic model holds over steps of 10⁻⁵. The primal is smooth in the
    /// weights (its curvature `η f_α″(r)` vanishes where the dual's explodes,
    /// and the flat samples stay unknowns of its Newton system), so it
    /// converges in tens of steps at every α; inside `DUAL_FIRST` the dual is
    /// several times faster.
    ///
    /// The first solver's result stands if it converged, otherwise the
    /// other's if that converged, otherwise the first's. The primal converges
    /// only with its gradient, from ρ itself, at most [`GRAD_TOL`]
    /// (`Σ ρ_t Δφ_t + νw` and `ε − D_α(ρ‖b)`); the dual also at G's rounding
    /// floor with a gradient up to [`DECREMENT_GRAD_MAX`].
    pub fn solve(
        &mut self,
        alpha: f64,
        step: Step,
        w0: &[f64],
        eta0: Option<f64>,
    ) -> CriticSolution {
        let dual_first = (DUAL_FIRST.0..=DUAL_FIRST.1).contains(&alpha);
        let first = if dual_first {
            self.solve_dual(alpha, step, w0, eta0)
        } else {
            self.solve_primal(alpha, step, w0, eta0)
        };
        if first.termination.converged() {
            return first;
        }
        let second = if dual_first {
            self.solve_primal(alpha, step, w0, eta0)
        } else {
            self.solve_dual(alpha, step, w0, eta0)
        };
        let (steps, hessians, products) = (
            first.newton_steps + second.newton_steps,
            first.hessians + second.hessians,
            first.hessian_products + second.hessian_products,
        );
        let mut out = if second.termination.converged() {
            second
        } else {
            first
        };
        out.newton_steps = steps;
        out.hessians = hessians;
        out.hessian_products = products;
        out
    }

    /// The primal of eq. (6) over the batch (module docs of `core::primal`)
    /// at the standardised `eta`.
    fn primal_at(&self, alpha: f64, eta: f64, start: Start) -> Primal {
        let problem = Problem {
            base: &self.base,
            reward: &self.r,
            rows: Rows::Dense(&self.x),
            m: self.d,
            ridge: CRITIC_RIDGE,
            steep_roots: true,
        };
        primal::solve(
            &problem,
            alpha,
            eta,
            start,
            PRIMAL_STEPS,
            PRIMAL_EVALUATIONS,
        )
    }

    /// [`SampleDual::solve`] by the primal: at the given η, or under the trust
    /// region by regula falsi (Illinois) on `ln D_α(ρ_η‖b) − ln ε` over `ln η`
    /// (D falls as η grows), bracketed from the start η by secant steps
    /// (at most a factor 4 each) within the critic's η range; at a range end where D stays on one side
    /// of ε, that end (η's bound is then the active constraint).
    fn solve_primal(
        &mut self,
        alpha: f64,
        step: Step,
        w0: &[f64],
        eta0: Option<f64>,
    ) -> CriticSolution {
        let (steps, solves) = (Cell::new(0), Cell::new(0));
        // For α ≤ 1 the first solve starts from the dual's weights at
        // (w0, η0) (the last batch's critic); the barrier of α > 1 restarts
        // poorly from weights far off, so it starts cold. Later solves start
        // from the last converged weights and their ln η.
        let eta_start = match step {
            Step::Eta(eta) => eta,
            Step::TrustRegion(epsilon) => {
                eta0.unwrap_or(self.reward_scale / (2.0 * epsilon).sqrt())
            }
        };
        let (z0, e0) = self.standardise(w0, eta_start);
        let start = (alpha <= 1.0
            && self
                .value(&z0, alpha, Unknowns::Weights { eta: e0 })
                .is_finite())
        .then(|| {
            let n = self.base.len() as f64;
            let r: Vec<f64> = self.rho.iter().map(|p| p * n).collect();
            (r, None)
        });
        let warm: RefCell<Option<(Vec<f64>, Option<f64>)>> = RefCell::new(start);
        let at = |x: f64| {
            let warm_start = warm.borrow().clone();
            let start = match &warm_start {
                // Within 1% of the last η its clamped set is nearly right.
                Some((r, Some(x0))) if (x - x0).abs() <= 0.01 => Start::ActiveSet(r),
                Some((r, x0)) if alpha <= 1.0 || x0.is_some_and(|x0| (x - x0).abs() <= 0.1) => {
                    Start::Interior(r)
                }
                _ => Start::Cold,
            };
            let mut out = self.primal_at(alpha, fastmath::exp(x), start);
            if !matches!(start, Start::Cold) && !out.termination.converged() {
                // A start far from this η's weights can lead Newton astray: from r = 1.
                steps.set(steps.get() + out.newton_steps);
                out = self.primal_at(alpha, fastmath::exp(x), Start::Cold);
            }
            if out.termination.converged() {
                *warm.borrow_mut() = Some((out.r.clone(), Some(x)));
            }
            steps.set(steps.get() + out.newton_steps);
            solves.set(solves.get() + 1);
            let rho: Vec<f64> = out.r.iter().zip(&self.base).map(|(r, b)| r * b).collect();
            let dv = divergence_unchecked(alpha, &rho, &self.base);
            (out, dv)
        };
        let (x, out, epsilon) = match step {
            Step::Eta(_) => {
                let x = fastmath::ln(e0);
                (x, at(x).0, None)
            }
            Step::TrustRegion(epsilon) => {
                let (lo_end, hi_end) = (fastmath::ln(ETA_SEARCH.min), fastmath::ln(ETA_SEARCH.max));
                let x0 = fastmath::ln(e0).clamp(lo_end, hi_end);
                let f = |dv: f64| fastmath::ln(dv.max(1e-300)) - fastmath::ln(epsilon);
                let (out0, d0) = at(x0);
                let (x, out) = 'search: {
                    if !out0.termination.converged() || (d0 - epsilon).abs() <= TRUST_TOL {
                        break 'search (x0, out0);
                    }
                    let f0 = f(d0);
                    let dir = if f0 > 0.0 { 1.0 } else { -1.0 };
                    let (mut xa, mut fa) = (x0, f0);
                    let (mut xb, mut fb, mut ob) = (x0, f0, out0);
                    while fb.signum() == f0.signum() {
                        let end = if dir > 0.0 { hi_end } else { lo_end };
                        if xb.to_bits() == end.to_bits() {
                            break 'search (xb, ob);
                        }
                        if solves.get() >= TRUST_SOLVES {
                            ob.termination = Termination::IterationCap;
                            break 'search (xb, ob);
                        }
                        // The secant through the last two points, overshot
                        // by a fifth to bracket the root; from one point,
                        // D ≈ σ²/(2η²) (Pearson's small steps). At most a factor 4.
                        let reach = if xb.to_bits() == xa.to_bits() {
                            0.5 * fb.abs()
                        } else {
                            1.2 * (fb * (xb - xa) / (fb - fa)).abs()
                        };
                        let reach = reach.clamp(0.05, TRUST_WIDEN);
                        (xa, fa) = (xb, fb);
                        xb = (xb + dir * reach).clamp(lo_end, hi_end);
                        let (o, dv) = at(xb);
                        if !o.termination.converged() || (dv - epsilon).abs() <= TRUST_TOL {
                            break 'search (xb, o);
                        }
                        (fb, ob) = (f(dv), o);
                    }
                    let (lo, flo, hi, fhi) = if dir > 0.0 {
                        (xa, fa, xb, fb)
                    } else {
                        (xb, fb, xa, fa)
                    };
                    let (last, capped) = illinois(
                        (lo, flo),
                        (hi, fhi),
                        1e-14,
                        || solves.get() < TRUST_SOLVES,
                        |x| {
                            let (o, dv) = at(x);
                            let go = o.termination.converged() && (dv - epsilon).abs() > TRUST_TOL;
                            (go.then(|| f(dv)), o)
                        },
                    );
                    let (x, mut best) = last.unwrap_or((xb, ob));
                    if capped {
                        best.termination = Termination::IterationCap;
                    }
                    (x, best)
                };
                (x, out, Some(epsilon))
            }
        };
        self.primal_solution(alpha, out, fastmath::exp(x), epsilon, w0, steps.get())
    }

    /// The [`CriticSolution`] of a primal solve at the standardised η, with
    /// its gradient measured from ρ itself (η's component projected onto the
    /// search range, whose bound may be active).
    fn primal_solution(
        &mut self,
        alpha: f64,
        out: Primal,
        eta: f64,
        epsilon: Option<f64>,
        w0: &[f64],
        steps: u32,
    ) -> CriticSolution {
        let d = self.d;
        for ((p, &r), &b) in self.rho.iter_mut().zip(&out.r).zip(&self.base) {
            *p = r * b;
        }
        self.lam = None;
        let mut z = out.y[..d].to_vec();
        let unknowns = match epsilon {
            None => Unknowns::Weights { eta },
            Some(epsilon) => {
                z.push(eta);
                Unknowns::WeightsAndEta { epsilon }
            }
        };
        let mut g = vec![0.0; z.len()];
        self.gradient(&z, alpha, unknowns, &mut g);
        if epsilon.is_some() {
            // ∂G/∂η = ε − D: at the lower bound with D < ε (or the upper with
            // D > ε) the bound holds η, and the projected gradient is 0.
            let at_min = eta <= ETA_SEARCH.min * (1.0 + 1e-12) && g[d] > 0.0;
            let at_max = eta >= ETA_SEARCH.max * (1.0 - 1e-12) && g[d] < 0.0;
            if at_min || at_max {
                g[d] = 0.0;
            }
        }
        let gradient_norm = max_abs(&g);
        let termination = match out.termination {
            Termination::Converged if gradient_norm.is_nan() || gradient_norm > GRAD_TOL => {
                Termination::LineSearchFailed
            }
            t => t,
        };
        let sr = self.reward_scale;
        let divergence = self.divergence(alpha);
        let gain: f64 = self.rho.iter().zip(&self.r).map(|(p, r)| p * r).sum();
        let ridge = CRITIC_RIDGE * z[..d].iter().map(|v| v * v).sum::<f64>();
        let sum_sq: f64 = self.rho.iter().map(|p| p * p).sum();
        CriticSolution {
            w: self.own_units(&z[..d], w0),
            eta: eta * sr,
            lambda: out.y[d] * sr,
            dual: (gain - eta * divergence - ridge) * sr,
            divergence,
            effective_sample_size: 1.0 / sum_sq,
            clamped: out.clamped,
            rho: self.rho.clone(),
            newton_steps: steps,
            hessians: steps,
            hessian_products: 0,
            gradient_norm,
            termination,
        }
    }

    /// Weights in their own units from standardised ones (a column left
    /// out keeps its weight from `w0`).
    fn own_units(&self, z: &[f64], w0: &[f64]) -> Vec<f64> {
        let sr = self.reward_scale;
        (0..self.d)
            .map(|j| {
                let s = self.col_scale[j];
                if s > 0.0 {
                    z[j] * sr / s
                } else {
                    w0[j]
                }
            })
            .collect()
    }

    /// Minimises G by Newton's method with a backtracking (Armijo) line search
    /// from `w0` (own units) and, for the trust region, `eta0` (own units;
    /// `None`: the Pearson estimate `σ_r/√(2ε)`).
    ///
    /// The first step builds the Hessian and factors it; later steps solve
    /// the Newton system inexactly by conjugate gradients preconditioned with
    /// that factor (`CG_FORCING`; products of 2·N·d instead of a Hessian
    /// of N·k²/2), and the Hessian is rebuilt at the current point when CG
    /// needs more than `CG_MAX` products, gives no descent, or its step
    /// finds no decrease. Convergence is `max|∇G| ≤ GRAD_TOL`, or the
    /// decrement of an exact Newton step (a Hessian at this point) below
    /// `DECREMENT_TOL` or G's rounding. The line search's trial points take
    /// their advantages from `A(z) + t·X s` (O(N)), backtracks by the
    /// safeguarded quadratic model, and where the predicted decrease of an
    /// inexact step is below G's rounding (so no value can confirm it) takes
    /// the step if it cuts `max|∇G|`. The reported point is re-evaluated
    /// exactly.
    fn solve_dual(
        &mut self,
        alpha: f64,
        step: Step,
        w0: &[f64],
        eta0: Option<f64>,
    ) -> CriticSolution {
        let d = self.d;
        let (mut z, unknowns) = match step {
            Step::Eta(eta) => {
                let (w, e) = self.standardise(w0, eta);
                (w, Unknowns::Weights { eta: e })
            }
            Step::TrustRegion(epsilon) => {
                let guess = eta0.unwrap_or(self.reward_scale / (2.0 * epsilon).sqrt());
                let (mut w, e) = self.standardise(w0, guess);
                w.push(e.clamp(ETA_SEARCH.min, ETA_SEARCH.max));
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
        let (mut steps, mut hessians, mut products) = (0, 0, 0);
        let mut work = Pcg::default();
        let n = self.adv.len();
        let (mut adv0, mut xs) = (vec![0.0; n], vec![0.0; n]);
        let mut g_trial = vec![0.0; k];
        // A Hessian at the first step (a factor kept from the last batch
        // preconditions this one's badly: measured, it only adds products).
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
            // Whether the step is an exact Newton step (a Hessian at this z).
            let fresh = refresh;
            if refresh {
                self.hessian(unknowns, &mut h);
                hessians += 1;
                if factor_damped(&h, k, &mut self.factor).is_none() {
                    termination = Termination::NotFinite;
                    break;
                }
                refresh = false;
                for (s, &gj) in step.iter_mut().zip(&g) {
                    *s = -gj;
                }
                cholesky_solve(&self.factor, k, &mut step);
            } else {
                if !self.prepare_curvature() {
                    termination = Termination::NotFinite;
                    break;
                }
                let tol = CG_FORCING.min(gnorm.sqrt());
                let (ok, used) = self.pcg(unknowns, &g, tol, &mut step, &mut xs, &mut work);
                products += used;
                // The preconditioner is too far from this Hessian: rebuild
                // it at the next step (this one still descends).
                refresh = !ok;
            }
            let slope: f64 = step.iter().zip(&g).map(|(a, b)| a * b).sum();
            if slope.is_nan() || slope >= 0.0 {
                // Not a descent direction: only an inexact solve can do that.
                if fresh {
                    termination = Termination::NotFinite;
                    break;
                }
                refresh = true;
                continue;
            }
            if fresh
                && gnorm <= DECREMENT_GRAD_MAX
                && -0.5 * slope <= (DECREMENT_TOL * (1.0 + value.abs())).max(self.noise)
            {
                termination = Termination::Converged;
                break;
            }
            steps += 1;
            if fresh {
                // X s_w for the line search (the CG steps accumulate it).
                for (q, row) in xs.iter_mut().zip(self.x.chunks_exact(d)) {
                    *q = dot(row, &step[..d]);
                }
            }
            adv0.copy_from_slice(&self.adv);
            // η may shrink at most fourfold in one step (it must stay positive).
            let mut t: f64 = 1.0;
            if k > d && step[d] < 0.0 {
                t = t.min(0.75 * z[d] / -step[d]);
            }
            let mut accepted = false;
            if !fresh && -0.5 * slope <= self.noise {
                // The predicted decrease is below G's rounding, so no value
                // can confirm it: the step is taken if G rises by no more
                // than its rounding and the step cuts the gradient.
                for ((tr, &zj), &sj) in trial.iter_mut().zip(&z).zip(&step) {
                    *tr = zj + t * sj;
                }
                if k > d {
                    trial[d] = trial[d].clamp(ETA_SEARCH.min, ETA_SEARCH.max);
                }
                let v = self.value_along(&trial, alpha, unknowns, &adv0, t, &xs);
                if v.is_finite() && v <= value + self.noise {
                    self.gradient(&trial, alpha, unknowns, &mut g_trial);
                    if max_abs(&g_trial) < gnorm {
                        value = v;
                        accepted = true;
                    }
                }
            } else {
                for _ in 0..50 {
                    for ((tr, &zj), &sj) in trial.iter_mut().zip(&z).zip(&step) {
                        *tr = zj + t * sj;
                    }
                    if k > d {
                        trial[d] = trial[d].clamp(ETA_SEARCH.min, ETA_SEARCH.max);
                    }
                    let v = self.value_along(&trial, alpha, unknowns, &adv0, t, &xs);
                    if v.is_finite() && v < value && v <= value + 1e-4 * t * slope {
                        value = v;
                        accepted = true;
                        break;
                    }
                    // The minimiser of the quadratic through G(z), its slope
                    // and G(z + t s), kept within [t/10, t/2].
                    let curve = v - value - slope * t;
                    let tq = if v.is_finite() && curve > 0.0 {
                        -slope * t * t / (2.0 * curve)
                    } else {
                        0.5 * t
                    };
                    t = tq.clamp(0.1 * t, 0.5 * t);
                    if t < MIN_STEP {
                        break;
                    }
                }
            }
            if accepted {
                std::mem::swap(&mut z, &mut trial);
                self.gradient(&z, alpha, unknowns, &mut g);
            } else {
                // Back to z: no step decreased G.
                self.adv.copy_from_slice(&adv0);
                value = self.value_of_advantages(&z, alpha, unknowns);
                if !fresh {
                    refresh = true;
                    continue;
                }
                // At G's rounding floor that is convergence, otherwise a failure.
                termination = if gnorm <= DECREMENT_GRAD_MAX && -0.5 * slope <= 1e3 * self.noise {
                    Termination::Converged
                } else {
                    Termination::LineSearchFailed
                };
            }
        }
        // The advantages were updated along the steps: recompute them at z
        // exactly for the reported point.
        if self.valid_point(&z, unknowns) {
            self.value(&z, alpha, unknowns);
        }
        self.gradient(&z, alpha, unknowns, &mut g);
        let lam = self.lam.map_or(f64::NAN, |l| l.lambda);
        let eta = self.eta_of(&z, unknowns);
        let sr = self.reward_scale;
        let w = self.own_units(&z[..d], w0);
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
            hessian_products: products,
            gradient_norm: max_abs(&g),
            termination,
        }
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::random::normals;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// The Hessian–vector product of the conjugate-gradient steps is the
    /// dense Hessian times the vector, for every α (κ-clamped samples at
    /// α > 1; at α = −10 one sample so far ahead that the rows are measured
    /// from it) and both sets of unknowns; the line search's `X s` is `X s_w`.
    #[wasm_bindgen_test(unsupported = test)]
    fn hessian_vector_products_are_the_dense_hessian_times_the_vector() {
        let (d, n) = (5, 200);
        let dphi = normals(n * d, 3);
        let mut rewards: Vec<f64> = normals(n, 4).iter().map(|r| 2.0 * r).collect();
        let mut kinds = [0, 0];
        for (case, alpha) in [-10.0, -2.0, 0.5, 1.0, 2.0, 5.0].into_iter().enumerate() {
            // At α = −10, one sample far ahead of the rest.
            rewards[0] = if case == 0 { 200.0 } else { 0.0 };
            for u in [
                Unknowns::Weights { eta: 0.4 },
                Unknowns::WeightsAndEta { epsilon: 0.2 },
            ] {
                let mut dual = SampleDual::new(&dphi, &rewards, d).unwrap();
                let k = dual.unknowns(u);
                let mut z = vec![0.3, -0.2, 0.1, 0.05, -0.1];
                if k > d {
                    z.push(0.4);
                }
                assert!(dual.value(&z, alpha, u).is_finite());
                assert!(dual.prepare_curvature());
                if case == 0 {
                    assert!(dual.anchored);
                }
                kinds[usize::from(dual.anchored)] += 1;
                if alpha > 1.0 {
                    assert!(dual.weights().contains(&0.0), "α {alpha}");
                }
                let mut h = vec![0.0; k * k];
                dual.hessian(u, &mut h);
                assert!(dual.prepare_curvature());
                for seed in [5, 6] {
                    let p = normals(k, seed);
                    let mut hp = vec![0.0; k];
                    dual.hessian_vector(u, &p, &mut hp);
                    // The size of the terms that cancel in H (m mᵀ/Σu
                    // against Σ u v vᵀ): the rounding of both sides scales with it.
                    let rows = if dual.anchored {
                        &dual.centred
                    } else {
                        &dual.x
                    };
                    let v = |t: usize, j: usize| {
                        if j < d {
                            rows[t * d + j]
                        } else {
                            dual.y_anchor - dual.y[t]
                        }
                    };
                    let vp: Vec<f64> = (0..n)
                        .map(|t| (0..k).map(|l| v(t, l) * p[l]).sum::<f64>().abs())
                        .collect();
                    let mp: f64 = (0..k).map(|l| (dual.m[l] * p[l]).abs()).sum();
                    for j in 0..k {
                        let want: f64 = (0..k).map(|l| h[j * k + l] * p[l]).sum();
                        let bound: f64 = (0..n)
                            .map(|t| dual.u[t] * v(t, j).abs() * vp[t])
                            .sum::<f64>()
                            + dual.m[j].abs() * mp / dual.total
                            + (0..k).map(|l| (h[j * k + l] * p[l]).abs()).sum::<f64>();
                        assert!(
                            (hp[j] - want).abs() <= 1e-13 * bound,
                            "α {alpha}, {u:?}, row {j}: {} against {want} (terms {bound})",
                            hp[j]
                        );
                    }
                    for (t, row) in dual.x.chunks_exact(d).enumerate() {
                        let q: f64 = row.iter().zip(&p).map(|(a, b)| a * b).sum();
                        assert!((dual.xp[t] - q).abs() <= 1e-13 * (1.0 + q.abs()));
                    }
                }
            }
        }
        assert!(
            kinds[0] > 0 && kinds[1] > 0,
            "both forms are checked: {kinds:?}"
        );
    }
}
