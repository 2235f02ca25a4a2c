//! The λ-eliminated dual of the step over V, minimised by damped Newton: the
//! fallback of the primal (or its precursor inside `V_FIRST`), and
//! G's derivatives for the tests.
//!
//! `G(V) = min_λ η Σ ρ₀ᵢ f*_+((A_V(i) − λ)/η) + λ`,
//!
//! solved for λ by `core::lambda::solve`. With `ρᵢ = ρ₀ᵢ f*'_+((A_V(i) − λ)/η)`
//! (so `Σ ρ = 1`), the gradient is the flow balance
//! `∂G/∂V(s') = Σᵢ ρᵢ P(s'|i) − Σ_a ρ(s', a)`, and with
//! `uᵢ = ρ₀ᵢ f*''/η = ρᵢ/(η(1 + (α−1)yᵢ))` the Hessian is the weighted covariance
//! `Σ uᵢ aᵢaᵢᵀ − (Σ uᵢaᵢ)(Σ uᵢaᵢ)ᵀ/Σ uᵢ` of `aᵢ = ∂A(i)/∂V`. V is defined up to a
//! constant, so the first state that occurs is pinned to 0; states that occur
//! in no pair carry no term and are left out of the system.

use super::{Dual, Solution, MAX_EVALUATIONS, MAX_NEWTON};
use crate::core::lambda;
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::linalg::{lu_solve, max_abs};

/// Stop when the flow residual `max |∂G/∂V|` is below this.
const FLOW_TOL: f64 = 1e-12;
/// A residual below this also counts as converged once Newton can no longer
/// improve it: the floor set by rounding (the weights' sensitivity
/// `∂ρ/∂A = ρ/(η(1 + (α−1)y))` times the rounding of A) can sit above
/// [`FLOW_TOL`] when η is small or a weight is near its kink or domain edge.
const FLOW_ACCEPT: f64 = 5e-10;

/// G and its derivatives at one V (see [`Dual::derivatives`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Derivatives {
    /// `G(V)`.
    pub value: f64,
    /// `∂G/∂V` over the unknown states.
    pub gradient: Vec<f64>,
    /// `∂²G/∂V²`, row-major over the unknown states.
    pub hessian: Vec<f64>,
    /// `ρ_i = ρ₀ᵢ f*'_+((A_V(i) − λ)/η)` at V, per pair.
    pub rho: Vec<f64>,
}

/// Scratch buffers of one evaluation.
struct Eval {
    adv: Vec<f64>,
    w: Vec<f64>,
    grad: Vec<f64>,
    lam: lambda::Lambda,
}

impl Dual {
    fn evaluate(&self, v: &[f64], alpha: f64, eta: f64) -> Eval {
        let adv: Vec<f64> = self
            .pairs
            .iter()
            .map(|p| p.reward + p.next.iter().map(|&(q, s)| q * v[s]).sum::<f64>() - v[p.state])
            .collect();
        let mut w = vec![0.0; adv.len()];
        let lam = lambda::solve(&self.base, &adv, alpha, eta, &mut w);
        let mut grad = vec![0.0; self.unknowns];
        for (g, &wi) in self.grads.iter().zip(&w) {
            for &(j, c) in g {
                grad[j] += wi * c;
            }
        }
        Eval { adv, w, grad, lam }
    }

    /// The fallback of [`Dual::solve`]: minimises the λ-eliminated dual G
    /// over V by damped Newton from `v0` (per state; its pinned entry is
    /// shifted to 0). Its weights are eq. (7)'s closed form, so stationarity
    /// holds by construction and only the flow residual certifies it.
    pub(super) fn solve_in_v(&self, alpha: f64, eta: f64, v0: &[f64]) -> Solution {
        let m = self.unknowns;
        let pin = (0..self.states).find(|&s| self.unknown[s] == usize::MAX && self.occurs[s]);
        let shift = pin.map_or(0.0, |s| v0[s]);
        let mut v: Vec<f64> = (0..self.states)
            .map(|s| if self.occurs[s] { v0[s] - shift } else { 0.0 })
            .collect();
        let mut cur = self.evaluate(&v, alpha, eta);
        let mut h = vec![0.0; m * m];
        let mut d = vec![0.0; m];
        let mut vt = v.clone();
        let mut steps = 0;
        let mut evaluations = 1;
        let mut stalls = 0;
        let termination = loop {
            let gnorm = flow_norm(&cur.grad);
            if !gnorm.is_finite() || !cur.lam.dual.is_finite() {
                break Termination::NotFinite;
            }
            if gnorm <= FLOW_TOL {
                break Termination::Converged;
            }
            if steps >= MAX_NEWTON || evaluations >= MAX_EVALUATIONS {
                break Termination::IterationCap;
            }
            steps += 1;
            self.hessian(&cur, eta, &mut h);
            // Levenberg damping: tiny, raised only if the system is singular.
            let diag = (0..m).fold(0.0f64, |x, j| fastmath::max(x, h[j * m + j]));
            let mut damp = 1e-12 * diag.max(f64::MIN_POSITIVE);
            loop {
                let mut a = h.clone();
                for j in 0..m {
                    a[j * m + j] += damp;
                    d[j] = -cur.grad[j];
                }
                if lu_solve(&mut a, &mut d, m, 1e-300) && d.iter().all(|x| x.is_finite()) {
                    break;
                }
                damp *= 1e3;
                if damp > 1e30 {
                    break;
                }
            }
            // A nearly singular H (all mass on a few pairs, from a warm start
            // that is far off at small η) gives steps of 1e20 and more, beyond
            // the reach of 60 halvings: cap the step at a length that still
            // moves every advantage by 10³η (or by 1).
            let cap = 1.0 + 1e3 * eta;
            let len = max_abs(&d);
            if len > cap {
                for x in &mut d {
                    *x *= cap / len;
                }
            }
            let slope: f64 = d.iter().zip(&cur.grad).map(|(a, b)| a * b).sum();
            // Backtracking line search: Armijo, or no worse in G (within its
            // rounding) with a smaller flow residual.
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..60 {
                for (s, x) in vt.iter_mut().enumerate() {
                    let j = self.unknown[s];
                    *x = if j == usize::MAX {
                        v[s]
                    } else {
                        v[s] + t * d[j]
                    };
                }
                if evaluations >= MAX_EVALUATIONS {
                    break;
                }
                evaluations += 1;
                let trial = self.evaluate(&vt, alpha, eta);
                let g0 = cur.lam.dual;
                let g1 = trial.lam.dual;
                let armijo = g1 <= g0 + 1e-4 * t * slope;
                let flat = g1 <= g0 + 1e-12 * (1.0 + g0.abs()) && flow_norm(&trial.grad) < gnorm;
                if g1.is_finite() && (armijo || flat) {
                    accepted = Some(trial);
                    break;
                }
                t *= 0.5;
            }
            let Some(next) = accepted else {
                break if gnorm <= FLOW_ACCEPT {
                    Termination::Converged
                } else {
                    Termination::LineSearchFailed
                };
            };
            // At the rounding floor: G no longer moves and the residual no
            // longer halves.
            let new_norm = flow_norm(&next.grad);
            let still = (cur.lam.dual - next.lam.dual).abs() <= 1e-14 * (1.0 + cur.lam.dual.abs());
            let at_floor = still && new_norm > 0.5 * gnorm && new_norm <= FLOW_ACCEPT;
            std::mem::swap(&mut v, &mut vt);
            cur = next;
            if at_floor {
                stalls += 1;
                if stalls >= 3 {
                    break Termination::Converged;
                }
            } else {
                stalls = 0;
            }
        };
        let finite = cur.lam.lambda.is_finite()
            && cur.w.iter().all(|x| x.is_finite())
            && v.iter().all(|x| x.is_finite());
        let termination = if finite {
            termination
        } else {
            Termination::NotFinite
        };
        let (flow_residual, normalization_residual) = self.residuals(&cur.w);
        Solution {
            values: v,
            lambda: cur.lam.lambda,
            dual: cur.lam.dual,
            flow_residual: flow_residual.max(flow_norm(&cur.grad)),
            normalization_residual,
            stationarity_residual: 0.0,
            clamped: cur.w.iter().filter(|&&w| w == 0.0).count(),
            rho: cur.w,
            newton_steps: steps,
            evaluations,
            termination,
        }
    }

    /// The Hessian `Σ uᵢ aᵢaᵢᵀ − (Σ uᵢaᵢ)(Σ uᵢaᵢ)ᵀ/Σ uᵢ`, formed about the
    /// pair k of largest curvature weight: with `dᵢ = aᵢ − a_k` it equals
    /// `Σ uᵢ dᵢdᵢᵀ − (Σ uᵢdᵢ)(Σ uᵢdᵢ)ᵀ/Σ uᵢ`, where pair k contributes nothing
    /// and the subtracted term is at most `(U − u_k)²/U · max|d|²`. Formed
    /// directly, one pair near its domain edge (α ≪ 0) or kink (α > 2) with
    /// `u_k ~ 10¹⁷` made both terms ~u_k and their difference pure rounding:
    /// an indefinite "Hessian", an ascent direction, and a line search that
    /// failed after one step.
    fn hessian(&self, e: &Eval, eta: f64, h: &mut [f64]) {
        let m = self.unknowns;
        h.fill(0.0);
        let u: Vec<f64> =
            e.w.iter()
                .zip(&e.adv)
                .map(|(&w, &a)| w * e.lam.inv_base(a) / eta)
                .collect();
        let Some(k) = (0..u.len()).max_by(|&i, &j| u[i].total_cmp(&u[j])) else {
            return;
        };
        let total: f64 = u.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return;
        }
        // d_i = a_i − a_k as a sparse row.
        let gk = &self.grads[k];
        let mut mean = vec![0.0; m];
        let mut d: Vec<(usize, f64)> = Vec::new();
        for (i, (g, &ui)) in self.grads.iter().zip(&u).enumerate() {
            if ui == 0.0 || i == k {
                continue;
            }
            d.clear();
            d.extend_from_slice(g);
            for &(j, c) in gk {
                match d.iter_mut().find(|e| e.0 == j) {
                    Some(e) => e.1 -= c,
                    None => d.push((j, -c)),
                }
            }
            for &(j, cj) in &d {
                mean[j] += ui * cj;
                for &(l, cl) in &d {
                    h[j * m + l] += ui * cj * cl;
                }
            }
        }
        for (row, mj) in h.chunks_exact_mut(m.max(1)).zip(&mean) {
            for (x, ml) in row.iter_mut().zip(&mean) {
                *x -= mj * ml / total;
            }
        }
    }

    /// The states that are unknowns of the solve (every state in some pair but
    /// the pinned first one), in the order of [`Dual::derivatives`].
    pub fn unknown_states(&self) -> Vec<usize> {
        let mut out = vec![0; self.unknowns];
        for (s, &j) in self.unknown.iter().enumerate() {
            if j != usize::MAX {
                out[j] = s;
            }
        }
        out
    }

    /// G, its gradient and Hessian at V (per state) over
    /// [`Dual::unknown_states`]: what Newton uses, exposed so that tests can
    /// check it against finite differences.
    pub fn derivatives(&self, alpha: f64, eta: f64, v: &[f64]) -> Derivatives {
        let e = self.evaluate(v, alpha, eta);
        let mut hessian = vec![0.0; self.unknowns * self.unknowns];
        self.hessian(&e, eta, &mut hessian);
        Derivatives {
            value: e.lam.dual,
            gradient: e.grad,
            hessian,
            rho: e.w,
        }
    }
}

/// The flow residual over every state from the gradient over the unknowns:
/// the pinned state's balance is `−Σ_j ∂G/∂V_j` (the balances sum to 0).
fn flow_norm(grad: &[f64]) -> f64 {
    let pinned = grad.iter().sum::<f64>().abs();
    let m = max_abs(grad);
    if pinned.is_nan() {
        f64::NAN
    } else {
        m.max(pinned)
    }
}
