//! The MDP dual of paper eq. (7) with λ eliminated, minimised over V by Newton.
//!
//! Over pairs `i = (s, a)` with base mass `ρ₀ᵢ > 0`, reward `rᵢ` and outcomes
//! `P(·|i)`, the advantage is `A_V(i) = rᵢ + Σ P(s'|i) V(s') − V(sᵢ)` and
//!
//! `G(V) = min_λ η Σ ρ₀ᵢ f*_+((A_V(i) − λ)/η) + λ`,
//!
//! solved for λ by [`crate::lambda::solve`]. With `ρᵢ = ρ₀ᵢ f*'_+((A_V(i) − λ)/η)`
//! (so `Σ ρ = 1`), the gradient is the flow balance
//! `∂G/∂V(s') = Σᵢ ρᵢ P(s'|i) − Σ_a ρ(s', a)`, and with
//! `uᵢ = ρ₀ᵢ f*''/η = ρᵢ/(η(1 + (α−1)yᵢ))` the Hessian is the weighted covariance
//! `Σ uᵢ aᵢaᵢᵀ − (Σ uᵢaᵢ)(Σ uᵢaᵢ)ᵀ/Σ uᵢ` of `aᵢ = ∂A(i)/∂V`. V is defined up to a
//! constant, so the first state that occurs is pinned to 0; states that occur
//! in no pair carry no term and are left out of the system.

use crate::divergence::divergence_unchecked;
use crate::lambda;
use crate::linalg::lu_solve;

/// One state-action pair of the dual.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub state: usize,
    pub action: usize,
    /// `ρ₀(s, a) > 0`.
    pub base: f64,
    /// Expected reward `R(s, a)`.
    pub reward: f64,
    /// `(P(s'|s, a), s')`.
    pub next: Vec<(f64, usize)>,
}

/// Stop when the flow residual `max |∂G/∂V|` is below this.
pub const FLOW_TOL: f64 = 1e-12;
/// Newton steps before the solve is reported as not converged.
pub const MAX_NEWTON: u32 = 200;

/// A solved (or best-effort) dual.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// V per state (0 for states in no pair).
    pub values: Vec<f64>,
    pub lambda: f64,
    /// The dual value `G(V)`.
    pub dual: f64,
    /// ρ per pair, summing to 1.
    pub rho: Vec<f64>,
    pub newton_steps: u32,
    /// `max |∂G/∂V|` at the returned V.
    pub flow_residual: f64,
    pub converged: bool,
}

/// The dual problem over a fixed list of pairs.
#[derive(Debug, Clone)]
pub struct Dual {
    states: usize,
    pairs: Vec<Pair>,
    base: Vec<f64>,
    /// Whether a state occurs in some pair (as its state or a next state).
    occurs: Vec<bool>,
    /// Unknown index per state (`usize::MAX` for pinned or absent states).
    unknown: Vec<usize>,
    unknowns: usize,
    /// `∂A(i)/∂V` as sparse `(unknown index, coefficient)` per pair.
    grads: Vec<Vec<(usize, f64)>>,
}

/// Scratch buffers of one evaluation.
struct Eval {
    adv: Vec<f64>,
    w: Vec<f64>,
    grad: Vec<f64>,
    lam: lambda::Lambda,
}

impl Dual {
    /// The caller guarantees `base > 0`, summing to 1, and indices below `states`.
    pub fn new(states: usize, pairs: Vec<Pair>) -> Dual {
        let mut occurs = vec![false; states];
        for p in &pairs {
            occurs[p.state] = true;
            for &(_, s) in &p.next {
                occurs[s] = true;
            }
        }
        let pinned = occurs.iter().position(|&o| o);
        let mut unknown = vec![usize::MAX; states];
        let mut unknowns = 0;
        for s in 0..states {
            if occurs[s] && Some(s) != pinned {
                unknown[s] = unknowns;
                unknowns += 1;
            }
        }
        let grads = pairs
            .iter()
            .map(|p| {
                let mut g: Vec<(usize, f64)> = Vec::with_capacity(p.next.len() + 1);
                let mut add = |s: usize, c: f64| {
                    let j = unknown[s];
                    if j == usize::MAX {
                        return;
                    }
                    match g.iter_mut().find(|e| e.0 == j) {
                        Some(e) => e.1 += c,
                        None => g.push((j, c)),
                    }
                };
                add(p.state, -1.0);
                for &(q, s) in &p.next {
                    add(s, q);
                }
                g.retain(|e| e.1 != 0.0);
                g
            })
            .collect();
        let base = pairs.iter().map(|p| p.base).collect();
        Dual {
            states,
            pairs,
            base,
            occurs,
            unknown,
            unknowns,
            grads,
        }
    }

    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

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

    /// Minimises G over V from `v0` (per state; its pinned entry is shifted to 0).
    pub fn solve(&self, alpha: f64, eta: f64, v0: &[f64]) -> Solution {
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
        let mut converged = false;
        while steps < MAX_NEWTON {
            let gnorm = max_abs(&cur.grad);
            if gnorm <= FLOW_TOL {
                converged = true;
                break;
            }
            steps += 1;
            self.hessian(&cur, eta, &mut h);
            // Levenberg damping: tiny, raised only if the system is singular.
            let diag = (0..m).fold(0.0f64, |x, j| x.max(h[j * m + j]));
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
                let trial = self.evaluate(&vt, alpha, eta);
                let g0 = cur.lam.dual;
                let g1 = trial.lam.dual;
                let armijo = g1 <= g0 + 1e-4 * t * slope;
                let flat = g1 <= g0 + 1e-12 * (1.0 + g0.abs()) && max_abs(&trial.grad) < gnorm;
                if g1.is_finite() && (armijo || flat) {
                    accepted = Some(trial);
                    break;
                }
                t *= 0.5;
            }
            let Some(next) = accepted else { break };
            std::mem::swap(&mut v, &mut vt);
            cur = next;
        }
        Solution {
            values: v,
            lambda: cur.lam.lambda,
            dual: cur.lam.dual,
            flow_residual: max_abs(&cur.grad),
            rho: cur.w,
            newton_steps: steps,
            converged,
        }
    }

    fn hessian(&self, e: &Eval, eta: f64, h: &mut [f64]) {
        let m = self.unknowns;
        h.fill(0.0);
        let mut mean = vec![0.0; m];
        let mut total = 0.0;
        for ((g, &w), &a) in self.grads.iter().zip(&e.w).zip(&e.adv) {
            let u = w * e.lam.inv_base(a) / eta;
            if u == 0.0 {
                continue;
            }
            total += u;
            for &(j, cj) in g {
                mean[j] += u * cj;
                for &(k, ck) in g {
                    h[j * m + k] += u * cj * ck;
                }
            }
        }
        if total > 0.0 {
            for j in 0..m {
                for k in 0..m {
                    h[j * m + k] -= mean[j] * mean[k] / total;
                }
            }
        }
    }

    /// `D_α(ρ‖ρ₀)` over the pairs.
    pub fn divergence(&self, alpha: f64, rho: &[f64]) -> f64 {
        divergence_unchecked(alpha, rho, &self.base)
    }

    /// The η whose solution has `D_α(ρ_η‖ρ₀) = ε` (the trust-region form: the
    /// dual gains `+ηε` and η ≥ 0 is optimised; `∂/∂η = ε − D`, D falls as η
    /// grows). Regula falsi (Illinois) on `ln D − ln ε` over `ln η` in
    /// `[ln η_min, ln η_max]`; if even `η_min` keeps D below ε, `η_min` is taken.
    pub fn solve_trust_region(
        &self,
        alpha: f64,
        epsilon: f64,
        v0: &[f64],
        eta_range: (f64, f64),
    ) -> (f64, Solution) {
        let mut warm = v0.to_vec();
        let mut newton = 0;
        let mut at = |x: f64| {
            let sol = self.solve(alpha, x.exp(), &warm);
            newton += sol.newton_steps;
            warm.clone_from(&sol.values);
            let d = self.divergence(alpha, &sol.rho);
            (d.max(1e-300).ln() - epsilon.ln(), sol)
        };
        let (mut lo, mut hi) = (eta_range.0.ln(), eta_range.1.ln());
        let (mut flo, sol_lo) = at(lo);
        let (x, best) = if flo <= 0.0 {
            (lo, sol_lo)
        } else {
            let (mut fhi, sol_hi) = at(hi);
            if fhi >= 0.0 {
                (hi, sol_hi)
            } else {
                let (mut x, mut best) = (hi, sol_hi);
                let mut side = 0;
                for _ in 0..100 {
                    x = (lo * fhi - hi * flo) / (fhi - flo);
                    let (fx, sol) = at(x);
                    best = sol;
                    if fx.abs() < 1e-10 || hi - lo < 1e-12 {
                        break;
                    }
                    // Illinois: halve the stale end's value when a side repeats.
                    if fx > 0.0 {
                        (lo, flo) = (x, fx);
                        if side == 1 {
                            fhi *= 0.5;
                        }
                        side = 1;
                    } else {
                        (hi, fhi) = (x, fx);
                        if side == -1 {
                            flo *= 0.5;
                        }
                        side = -1;
                    }
                }
                (x, best)
            }
        };
        (
            x.exp(),
            Solution {
                newton_steps: newton,
                ..best
            },
        )
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
