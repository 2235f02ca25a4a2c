//! Parametric actors fitted by weighted maximum likelihood (paper eq. WML,
//! §3.5): `θ = argmax Σ_t ρ_t ln π_θ(a_t|s_t)` with the critic's weights
//! `ρ_t ∝ f*′_+((Â^w_t − λ + κ_t)/η)`.
//!
//! * [`Gaussian`]: `π(a|s) = N(Kψ(s) + k, Σ)`. The mean's ML problem is
//!   weighted least squares, solved in closed form
//!   `[K k]ᵀ = (Σ ρ z zᵀ + νI)⁻¹ (Σ ρ z aᵀ + ν[K₀ k₀]ᵀ)` with `z = (ψ, 1)`; Σ is the
//!   weighted covariance of the residuals with every eigenvalue raised to a
//!   floor, so that exploration never collapses.
//! * [`Softmax`]: `π(a|s) ∝ exp(θ_aᵀψ(s))`. The negative weighted
//!   log-likelihood is convex; Newton (IRLS) with gradient
//!   `Σ ρ (p − e_a) ⊗ ψ + ν(θ − θ₀)` and Hessian `Σ ρ (diag p − ppᵀ) ⊗ ψψᵀ + νI`.
//!
//! Both ridges pull toward the previous parameters θ₀, so that parameters
//! the batch says nothing about (a one-hot state never visited) keep their
//! old value, as the tabular fit keeps the old policy there.
//!
//! Public: the two actors and their [`Fit`] report, and the softmax ridge's
//! default a caller may pass; the Newton tolerances and the Gaussian ridge stay inside.

use crate::core::error::{check_finite_vec, check_range, Error, VectorReason};
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::linalg::{
    cholesky, dot, floor_eigenvalues, mirror_upper, rank_one_upper_bordered, solve_damped,
};
use crate::numerics::random::Gauss;
use rand::Rng;
use serde::Serialize;

/// The Gaussian mean's ridge, relative to the mean diagonal of `Σ ρ z zᵀ`.
pub(crate) const GAUSSIAN_RIDGE: f64 = 1e-6;
/// The softmax ridge's default (the weights ρ sum to 1, so the likelihood is
/// O(1)). An action never sampled in a visited state keeps a probability of
/// order `ν·|θ − θ₀|/ρ(s)` per fit instead of the tabular ml fit's exact 0
/// (see [`Softmax::fit`]).
pub const SOFTMAX_RIDGE: f64 = 1e-7;
/// Softmax Newton: converged when `max |∇| ≤ SOFTMAX_TOL`.
pub(crate) const SOFTMAX_TOL: f64 = 1e-10;
/// Softmax Newton steps before [`Termination::IterationCap`].
pub(crate) const SOFTMAX_MAX_NEWTON: u32 = 100;

/// How a fit ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    /// Newton (IRLS) steps taken (0 for the closed-form Gaussian fit).
    pub newton_steps: u32,
    /// Why the fit stopped.
    pub termination: Termination,
}

/// A linear-Gaussian policy `N(Kψ + k, Σ)` over `m`-dimensional actions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gaussian {
    /// K, row-major `m × d`.
    #[serde(rename = "K")]
    pub gain: Vec<f64>,
    /// k, length m.
    #[serde(rename = "k")]
    pub offset: Vec<f64>,
    /// Σ, row-major `m × m`.
    #[serde(rename = "Sigma")]
    pub cov: Vec<f64>,
    #[serde(skip)]
    actions: usize,
    #[serde(skip)]
    inputs: usize,
    /// The Cholesky factor of Σ.
    #[serde(skip)]
    chol: Vec<f64>,
}

impl Gaussian {
    /// `N(Kψ + k, Σ)` from its parts.
    ///
    /// # Errors
    /// Mismatched sizes, non-finite entries, or Σ not positive definite.
    pub fn new(gain: Vec<f64>, offset: Vec<f64>, cov: Vec<f64>) -> Result<Gaussian, Error> {
        check_finite_vec("k", &offset)?;
        check_finite_vec("K", &gain)?;
        check_finite_vec("Sigma", &cov)?;
        let m = offset.len();
        if cov.len() != m * m || !gain.len().is_multiple_of(m) {
            return Err(Error::Vector {
                name: "Sigma",
                reason: VectorReason::ActorShapes { actions: m },
            });
        }
        let mut chol = cov.clone();
        let sym =
            (0..m).all(|i| (0..m).all(|j| cov[i * m + j].to_bits() == cov[j * m + i].to_bits()));
        if !sym || !cholesky(&mut chol, m) {
            return Err(Error::Vector {
                name: "Sigma",
                reason: VectorReason::Rule("must be symmetric positive definite"),
            });
        }
        Ok(Gaussian {
            inputs: gain.len() / m,
            actions: m,
            gain,
            offset,
            cov,
            chol,
        })
    }

    /// `N(0, variance·I)` over `actions` dimensions with `inputs` features.
    ///
    /// # Errors
    /// A variance that is not positive and finite, or zero sizes.
    pub fn isotropic(actions: usize, inputs: usize, variance: f64) -> Result<Gaussian, Error> {
        check_range(
            "initial_variance",
            variance,
            1e-12,
            1e12,
            "in [1e-12, 1e12]",
        )?;
        if actions == 0 || inputs == 0 {
            return Err(Error::Vector {
                name: "K",
                reason: VectorReason::Rule("needs at least one action and one input"),
            });
        }
        let mut cov = vec![0.0; actions * actions];
        for i in 0..actions {
            cov[i * actions + i] = variance;
        }
        Gaussian::new(vec![0.0; actions * inputs], vec![0.0; actions], cov)
    }

    /// The action dimension m.
    pub fn actions(&self) -> usize {
        self.actions
    }
    /// The input dimension of ψ.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The mean `Kψ + k`.
    pub fn mean(&self, psi: &[f64], out: &mut [f64]) {
        let d = self.inputs;
        for (i, o) in out.iter_mut().enumerate() {
            let row = &self.gain[i * d..(i + 1) * d];
            *o = self.offset[i] + dot(row, psi);
        }
    }

    /// A draw `Kψ + k + L ξ`, `ξ ~ N(0, I)`, `Σ = LLᵀ`.
    pub fn sample(&self, psi: &[f64], rng: &mut impl Rng, g: &mut Gauss, out: &mut [f64]) {
        self.mean(psi, out);
        let m = self.actions;
        let mut xi = [0.0; 8];
        let mut heap;
        let xi: &mut [f64] = if m <= 8 {
            &mut xi[..m]
        } else {
            heap = vec![0.0; m];
            &mut heap
        };
        for x in xi.iter_mut() {
            *x = g.sample(rng);
        }
        for i in 0..m {
            out[i] += (0..=i).map(|j| self.chol[i * m + j] * xi[j]).sum::<f64>();
        }
    }

    /// The weighted ML fit on `psi` (`N × d`), `actions` (`N × m`) with
    /// weights `rho` (non-negative, not all 0), Σ's eigenvalues floored at
    /// `floor`. On failure (a singular system) the policy is unchanged.
    pub fn fit(&mut self, psi: &[f64], actions: &[f64], rho: &[f64], floor: f64) -> Fit {
        let (d, m) = (self.inputs, self.actions);
        let p = d + 1;
        // The Gram matrix of z = (ψ, 1), without a copy of the N × d batch.
        let mut gram = vec![0.0; p * p];
        rank_one_upper_bordered(psi, d, rho, &mut gram);
        let total: f64 = rho.iter().sum();
        mirror_upper(&mut gram, p);
        let ridge = GAUSSIAN_RIDGE * (0..p).map(|j| gram[j * p + j]).sum::<f64>() / p as f64;
        for j in 0..p {
            gram[j * p + j] += ridge;
        }
        let mut beta = vec![0.0; m * p];
        let mut scratch = Vec::new();
        for i in 0..m {
            let rhs = &mut beta[i * p..(i + 1) * p];
            for ((zr, ar), &w) in psi.chunks_exact(d).zip(actions.chunks_exact(m)).zip(rho) {
                if w != 0.0 {
                    for j in 0..d {
                        rhs[j] += w * ar[i] * zr[j];
                    }
                    rhs[d] += w * ar[i];
                }
            }
            for j in 0..d {
                rhs[j] += ridge * self.gain[i * d + j];
            }
            rhs[d] += ridge * self.offset[i];
            if solve_damped(&gram, p, rhs, &mut scratch).is_none() {
                return Fit {
                    newton_steps: 0,
                    termination: Termination::NotFinite,
                };
            }
        }
        let mut cov = vec![0.0; m * m];
        let mut res = vec![0.0; m];
        for ((zr, ar), &w) in psi.chunks_exact(d).zip(actions.chunks_exact(m)).zip(rho) {
            if w == 0.0 {
                continue;
            }
            for i in 0..m {
                let b = &beta[i * p..(i + 1) * p];
                res[i] = ar[i] - (dot(zr, &b[..d]) + b[d]);
            }
            for i in 0..m {
                for j in 0..m {
                    cov[i * m + j] += w * res[i] * res[j] / total;
                }
            }
        }
        floor_eigenvalues(&mut cov, m, floor);
        // Symmetrise exactly (the floor's products may differ in the last bit).
        for i in 0..m {
            for j in i + 1..m {
                let s = 0.5 * (cov[i * m + j] + cov[j * m + i]);
                cov[i * m + j] = s;
                cov[j * m + i] = s;
            }
        }
        let mut chol = cov.clone();
        if !beta.iter().all(|v| v.is_finite()) || !cholesky(&mut chol, m) {
            return Fit {
                newton_steps: 0,
                termination: Termination::NotFinite,
            };
        }
        for i in 0..m {
            self.gain[i * d..(i + 1) * d].copy_from_slice(&beta[i * p..i * p + d]);
            self.offset[i] = beta[i * p + d];
        }
        self.cov = cov;
        self.chol = chol;
        Fit {
            newton_steps: 0,
            termination: Termination::Converged,
        }
    }
}

/// A softmax-linear policy `π(a|s) ∝ exp(θ_aᵀψ(s))` over `K` actions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Softmax {
    /// θ, row-major `K × d` (row a is θ_a).
    pub theta: Vec<f64>,
    #[serde(skip)]
    actions: usize,
    #[serde(skip)]
    inputs: usize,
}

impl Softmax {
    /// The uniform policy (θ = 0).
    ///
    /// # Errors
    /// Zero actions or inputs.
    pub fn uniform(actions: usize, inputs: usize) -> Result<Softmax, Error> {
        if actions == 0 || inputs == 0 {
            return Err(Error::Vector {
                name: "theta",
                reason: VectorReason::Rule("needs at least one action and one input"),
            });
        }
        Ok(Softmax {
            theta: vec![0.0; actions * inputs],
            actions,
            inputs,
        })
    }

    /// The number of discrete actions.
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// `π(·|s)` into `out` (log-sum-exp with the max subtracted).
    pub fn probs(&self, psi: &[f64], out: &mut [f64]) {
        logits(&self.theta, self.inputs, psi, out);
        softmax_in_place(out);
    }

    /// The weighted ML fit (Newton/IRLS) on `psi` (`N × d`), action indices
    /// and weights `rho`, with the ridge `(ν/2)‖θ − θ₀‖²` toward the current θ₀
    /// (`ridge` = ν; [`SOFTMAX_RIDGE`] by default).
    ///
    /// With one-hot ψ the fit decouples by state: as ν → 0 it is the tabular
    /// ml fit `π(a|s) = Σ_{t: s, a} ρ_t / Σ_{t: s} ρ_t`. An action never
    /// sampled in a visited state has no finite maximiser without the ridge;
    /// with it, its logit stops where `ρ(s) π(a|s) ≈ ν (θ₀ − θ)`, so it keeps
    /// a probability of order `ν |θ − θ₀| / ρ(s)` and can be sampled again,
    /// where the tabular fit sets it to 0 for good.
    pub fn fit(&mut self, psi: &[f64], actions: &[usize], rho: &[f64], ridge: f64) -> Fit {
        let (k, d) = (self.actions, self.inputs);
        let n_unk = k * d;
        let theta0 = self.theta.clone();
        let mut theta = self.theta.clone();
        // Non-zero entries of each ψ_t: one-hot rows cost K² instead of (Kd)².
        let mut nz_start = Vec::with_capacity(rho.len() + 1);
        let mut nz: Vec<(usize, f64)> = Vec::new();
        nz_start.push(0);
        for row in psi.chunks_exact(d) {
            nz.extend(
                row.iter()
                    .enumerate()
                    .filter(|e| *e.1 != 0.0)
                    .map(|(j, &v)| (j, v)),
            );
            nz_start.push(nz.len());
        }
        let objective = |th: &[f64], p: &mut [f64]| -> f64 {
            let mut f = 0.0;
            for (t, (&a, &w)) in actions.iter().zip(rho).enumerate() {
                if w == 0.0 {
                    continue;
                }
                sparse_logits(th, d, &nz[nz_start[t]..nz_start[t + 1]], p);
                let lse = log_sum_exp(p);
                f -= w * (p[a] - lse);
            }
            let r: f64 = th.iter().zip(&theta0).map(|(a, b)| (a - b).powi(2)).sum();
            f + 0.5 * ridge * r
        };
        let mut p = vec![0.0; k];
        let mut g = vec![0.0; n_unk];
        let mut h = vec![0.0; n_unk * n_unk];
        let mut step = vec![0.0; n_unk];
        let mut trial = vec![0.0; n_unk];
        let mut scratch = Vec::new();
        let mut value = objective(&theta, &mut p);
        let mut steps = 0;
        let mut termination = Termination::IterationCap;
        while steps < SOFTMAX_MAX_NEWTON {
            g.fill(0.0);
            h.fill(0.0);
            for (t, (&a, &w)) in actions.iter().zip(rho).enumerate() {
                if w == 0.0 {
                    continue;
                }
                let row = &nz[nz_start[t]..nz_start[t + 1]];
                sparse_logits(&theta, d, row, &mut p);
                softmax_in_place(&mut p);
                for b in 0..k {
                    let e = w * (p[b] - f64::from(u8::from(b == a)));
                    for &(j, v) in row {
                        g[b * d + j] += e * v;
                    }
                    for c in 0..k {
                        let cov = w * (if b == c { p[b] } else { 0.0 } - p[b] * p[c]);
                        if cov == 0.0 {
                            continue;
                        }
                        for &(j, vj) in row {
                            for &(l, vl) in row {
                                h[(b * d + j) * n_unk + c * d + l] += cov * vj * vl;
                            }
                        }
                    }
                }
            }
            for j in 0..n_unk {
                g[j] += ridge * (theta[j] - theta0[j]);
                h[j * n_unk + j] += ridge;
            }
            if g.iter().fold(0.0f64, |m, x| m.max(x.abs())) <= SOFTMAX_TOL {
                termination = Termination::Converged;
                break;
            }
            for (s, &gj) in step.iter_mut().zip(&g) {
                *s = -gj;
            }
            if solve_damped(&h, n_unk, &mut step, &mut scratch).is_none() {
                termination = Termination::NotFinite;
                break;
            }
            let slope: f64 = step.iter().zip(&g).map(|(a, b)| a * b).sum();
            if -0.5 * slope <= 1e-15 * (1.0 + value.abs()) {
                termination = Termination::Converged;
                break;
            }
            steps += 1;
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..50 {
                for ((tr, &x), &s) in trial.iter_mut().zip(&theta).zip(&step) {
                    *tr = x + t * s;
                }
                let v = objective(&trial, &mut p);
                if v.is_finite() && v <= value + 1e-4 * t * slope {
                    value = v;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                termination = if -0.5 * slope <= 1e-10 * (1.0 + value.abs()) {
                    Termination::Converged
                } else {
                    Termination::LineSearchFailed
                };
                break;
            }
            std::mem::swap(&mut theta, &mut trial);
        }
        if theta.iter().all(|v| v.is_finite()) && termination != Termination::NotFinite {
            self.theta = theta;
        }
        Fit {
            newton_steps: steps,
            termination,
        }
    }
}

fn logits(theta: &[f64], d: usize, psi: &[f64], out: &mut [f64]) {
    for (a, o) in out.iter_mut().enumerate() {
        *o = theta[a * d..(a + 1) * d]
            .iter()
            .zip(psi)
            .map(|(x, y)| x * y)
            .sum();
    }
}

fn sparse_logits(theta: &[f64], d: usize, row: &[(usize, f64)], out: &mut [f64]) {
    for (a, o) in out.iter_mut().enumerate() {
        *o = row.iter().map(|&(j, v)| theta[a * d + j] * v).sum();
    }
}

fn log_sum_exp(x: &[f64]) -> f64 {
    let m = x.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    m + fastmath::ln(x.iter().map(|v| fastmath::exp(v - m)).sum::<f64>())
}

fn softmax_in_place(x: &mut [f64]) {
    let m = x.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let mut s = 0.0;
    for v in x.iter_mut() {
        *v = fastmath::exp(*v - m);
        s += *v;
    }
    for v in x.iter_mut() {
        *v /= s;
    }
}
