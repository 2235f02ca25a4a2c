//! The per-iteration problem of paper eq. (6) over a list of pairs: solved in
//! the weights `r = ρ/ρ₀` by [`crate::tabular::primal`] (its multipliers are V and λ),
//! with the λ-eliminated dual over V below as the fallback when the primal
//! does not converge, and the dual's derivatives for the tests.
//!
//! Over pairs `i = (s, a)` with base mass `ρ₀ᵢ > 0`, reward `rᵢ` and outcomes
//! `P(·|i)`, the advantage is `A_V(i) = rᵢ + Σ P(s'|i) V(s') − V(sᵢ)` and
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

use crate::core::divergence::divergence_unchecked;
use crate::core::lambda;
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::linalg::lu_solve;
use crate::tabular::primal;

/// One state-action pair of the dual.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// The state s.
    pub state: usize,
    /// The action a.
    pub action: usize,
    /// `ρ₀(s, a) > 0`.
    pub base: f64,
    /// Expected reward `R(s, a)`.
    pub reward: f64,
    /// `(P(s'|s, a), s')`.
    pub next: Vec<(f64, usize)>,
}

/// The α range where [`Dual::solve`] tries the dual in V before the primal.
pub const V_FIRST: (f64, f64) = (-5.0, 3.0);

/// The flow and normalisation residuals a certified step may have: 1e-10 for
/// |α| ≤ 20, 1e-8 beyond (issue 9 asks for 1e-9 and 1e-7).
pub fn residual_tol(alpha: f64) -> f64 {
    if alpha.abs() <= 20.0 {
        1e-10
    } else {
        1e-8
    }
}

/// Stop when the flow residual `max |∂G/∂V|` is below this.
pub const FLOW_TOL: f64 = 1e-12;
/// A residual below this also counts as converged once Newton can no longer
/// improve it: the floor set by rounding (the weights' sensitivity
/// `∂ρ/∂A = ρ/(η(1 + (α−1)y))` times the rounding of A) can sit above
/// [`FLOW_TOL`] when η is small or a weight is near its kink or domain edge.
pub const FLOW_ACCEPT: f64 = 5e-10;
/// Newton steps before the solve is reported as not converged.
pub const MAX_NEWTON: u32 = 200;
/// Evaluations of G (Newton steps and line-search trials) before a solve is
/// reported as `IterationCap`: bounds the work of one solve to about 2000
/// λ-solves over the pairs, whatever α and η.
pub const MAX_EVALUATIONS: u32 = 2000;
/// Evaluations of G in one trust-region search before it reports `IterationCap`.
pub const MAX_TRUST_EVALUATIONS: u32 = 3 * MAX_EVALUATIONS;
/// Inner solves of one trust-region search before it reports `IterationCap`.
pub const MAX_TRUST_EVALS: u32 = 60;

/// A solved (or best-effort) dual.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// V per state (0 for states in no pair).
    pub values: Vec<f64>,
    /// The normalising multiplier λ.
    pub lambda: f64,
    /// The optimal value `Σ ρR − η D_α(ρ‖ρ₀)` of eq. (6) (equal to the dual
    /// value G(V) at the optimum).
    pub dual: f64,
    /// ρ per pair, summing to 1.
    pub rho: Vec<f64>,
    /// Newton steps taken (all solvers tried).
    pub newton_steps: u32,
    /// Evaluations of the primal objective (line-search trials).
    pub evaluations: u32,
    /// The largest flow imbalance over all states, from ρ; NaN if not finite.
    pub flow_residual: f64,
    /// `|Σ ρ − 1|`.
    pub normalization_residual: f64,
    /// The relative error of eq. (7) on free pairs and of `κ ≥ 0` on clamped
    /// ones (see [`crate::tabular::primal::Primal::stationarity_residual`]).
    pub stationarity_residual: f64,
    /// Pairs with ρ exactly 0 (α > 1: clamped by the bound ρ ≥ 0).
    pub clamped: usize,
    /// Why the solve stopped; only `Converged` certifies the result.
    pub termination: Termination,
}

impl Solution {
    /// Whether the solve is certified: converged, and every number finite.
    pub fn converged(&self) -> bool {
        self.termination.converged()
    }
}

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
                g.sort_by_key(|e| e.0);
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

    /// The pairs of the problem, in the order of [`Solution::rho`].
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

    /// Solves paper eq. (6) for this list of pairs by the primal-dual Newton
    /// method of [`crate::tabular::primal`] (the weights `r = ρ/ρ₀` are the unknowns;
    /// V and λ are its multipliers), and certifies the result from ρ itself.
    /// The primal starts from `r = 1`, feasible in exact mode; if it does not
    /// converge, the dual in V is minimised from `v0` (`solve_in_v`) and used
    /// when it converges with the same residual bounds.
    ///
    /// Inside [`V_FIRST`] the dual in V is tried first (it converged on every
    /// step of the paper's schedules there and is 3–7× faster: cliffwalking
    /// α = 0.5, a 40-step run in 9.6 ms against 69 ms primal-first), with the
    /// primal as its fallback; outside it the order is reversed.
    pub fn solve(&self, alpha: f64, eta: f64, v0: &[f64]) -> Solution {
        let tol = residual_tol(alpha);
        let certified = |s: &Solution| {
            s.converged() && s.flow_residual <= tol && s.normalization_residual <= tol
        };
        let in_v = || self.solve_in_v(alpha, eta, v0);
        let primal = || self.solve_primal(alpha, eta);
        if (V_FIRST.0..=V_FIRST.1).contains(&alpha) {
            first_certified(in_v, primal, certified)
        } else {
            // Where the primal stops short, the dual in V sometimes converges:
            // its result is certified by the same residuals.
            first_certified(primal, in_v, certified)
        }
    }

    /// As [`Dual::solve`] when there is no previous solution to start V from
    /// (the first step of a run in exact mode): the primal first for every α,
    /// from `r = 1` (ρ = ρ₀, feasible because ρ₀ = μ₀π₀ is stationary under
    /// the true model), then the dual in V from V = 0 with the same
    /// certificate.
    ///
    /// Why: the dual in V is fast only from a nearby V. For α < 0,
    /// `f*_+(y) = ((1 − (1−α)y)^{α/(α−1)} − 1)/α` grows only like
    /// `|y|^{α/(α−1)}` (`|y|^{5/6}` at α = −5) for `y → −∞`, so far from its
    /// minimiser G is nearly flat along V, Newton's quadratic model
    /// overshoots and the line search cuts every step to 1/4–1/64: the first
    /// step of cliffwalking (V = 0 against a solution with |V| ≈ 10², η = 50)
    /// took 171 Newton steps and 682 evaluations at α = −5 (54 at α = −3),
    /// 12–20 ms. The primal's barrier-like `f_α(r)` has no such flat
    /// region; once one step is solved, the next starts V from it and the
    /// dual in V takes 4–5 Newton steps.
    pub fn solve_cold(&self, alpha: f64, eta: f64) -> Solution {
        let tol = residual_tol(alpha);
        let certified = |s: &Solution| {
            s.converged() && s.flow_residual <= tol && s.normalization_residual <= tol
        };
        let zeros = vec![0.0; self.states];
        first_certified(
            || self.solve_primal(alpha, eta),
            || self.solve_in_v(alpha, eta, &zeros),
            certified,
        )
    }

    /// The primal solve of [`crate::tabular::primal`] on the merged pairs.
    #[allow(clippy::needless_range_loop)] // parallel per-pair arrays
    fn solve_primal(&self, alpha: f64, eta: f64) -> Solution {
        // Pairs with the same state, reward and outcomes (a move into a wall
        // and staying put, say) are interchangeable: by strict convexity of
        // f_α they share one weight r at the optimum, and only their total
        // mass is determined. Solving them apart leaves a direction along
        // which Φ is flat to rounding (for α ≪ 0 at r ≫ 1, f'' ~ 10⁻¹⁹), and
        // its Newton component is rounding noise divided by that curvature.
        let mut group = vec![usize::MAX; self.pairs.len()];
        let (mut base, mut reward, mut rows, mut first) = (vec![], vec![], vec![], vec![]);
        for i in 0..self.pairs.len() {
            let p = &self.pairs[i];
            let same = first.iter().position(|&k: &usize| {
                let q = &self.pairs[k];
                q.state == p.state
                    && q.reward.to_bits() == p.reward.to_bits()
                    && self.grads[k] == self.grads[i]
            });
            group[i] = match same {
                Some(g) => {
                    base[g] += p.base;
                    g
                }
                None => {
                    first.push(i);
                    base.push(p.base);
                    reward.push(p.reward);
                    rows.push(self.grads[i].clone());
                    base.len() - 1
                }
            };
        }
        let problem = primal::Problem {
            base: &base,
            reward: &reward,
            rows: &rows,
            m: self.unknowns,
        };
        let out = primal::solve(&problem, alpha, eta, MAX_NEWTON, MAX_EVALUATIONS);
        let values: Vec<f64> = (0..self.states)
            .map(|s| match self.unknown[s] {
                usize::MAX => 0.0,
                j => out.y[j],
            })
            .collect();
        let reward: Vec<f64> = self.pairs.iter().map(|p| p.reward).collect();
        let rho: Vec<f64> = (0..self.pairs.len())
            .map(|i| out.r[group[i]] * self.base[i])
            .collect();
        let (flow_residual, normalization_residual) = self.residuals(&rho);
        let value = rho.iter().zip(&reward).map(|(p, r)| p * r).sum::<f64>()
            - eta * self.divergence(alpha, &rho);
        let termination = out.termination;
        Solution {
            values,
            lambda: out.y[self.unknowns],
            dual: value,
            rho,
            newton_steps: out.newton_steps,
            evaluations: out.evaluations,
            flow_residual,
            normalization_residual,
            stationarity_residual: out.stationarity_residual,
            clamped: out.clamped,
            termination,
        }
    }

    /// The fallback of [`Dual::solve`]: minimises the λ-eliminated dual G
    /// over V by damped Newton from `v0` (per state; its pinned entry is
    /// shifted to 0). Its weights are eq. (7)'s closed form, so stationarity
    /// holds by construction and only the flow residual certifies it.
    fn solve_in_v(&self, alpha: f64, eta: f64, v0: &[f64]) -> Solution {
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

    /// The largest flow imbalance `|Σ_a ρ(s, a) − Σ_i ρᵢ P(s|i)|` over every
    /// state, and `|Σ ρ − 1|`, from ρ itself.
    pub fn residuals(&self, rho: &[f64]) -> (f64, f64) {
        let mut flow = vec![0.0; self.states];
        for (p, &r) in self.pairs.iter().zip(rho) {
            flow[p.state] += r;
            for &(q, t) in &p.next {
                flow[t] -= r * q;
            }
        }
        (max_abs(&flow), (rho.iter().sum::<f64>() - 1.0).abs())
    }

    /// The Hessian `Σ uᵢ aᵢaᵢᵀ − (Σ uᵢaᵢ)(Σ uᵢaᵢ)ᵀ/Σ uᵢ`, formed about the
    /// pair k of largest curvature weight: with `dᵢ = aᵢ − a_k` it equals
    /// `Σ uᵢ dᵢdᵢᵀ − (Σ uᵢdᵢ)(Σ uᵢdᵢ)ᵀ/Σ uᵢ`, where pair k contributes nothing
    /// and the subtracted term is at most `(U − u_k)²/U · max|d|²`. Formed
    /// directly, one pair near its domain edge (α ≪ 0) or kink (α > 2) with
    /// `u_k ~ 10¹⁷` made both terms ~u_k and their difference pure rounding:
    /// an indefinite "Hessian", an ascent direction, and a line search that
    /// failed after one step (α = −10 on cliffwalking stopped at −1.57 of 6.77).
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

    /// `D_α(ρ‖ρ₀)` over the pairs.
    pub fn divergence(&self, alpha: f64, rho: &[f64]) -> f64 {
        divergence_unchecked(alpha, rho, &self.base)
    }

    /// The η whose solution has `D_α(ρ_η‖ρ₀) = ε` (the trust-region form: the
    /// dual gains `+ηε` and η ≥ 0 is optimised; `∂/∂η = ε − D`, D falls as η
    /// grows). From `eta_start` the bracket is widened by factors of 10 within
    /// `eta_range`, then regula falsi (Illinois) on `ln D − ln ε` over `ln η`.
    /// If even `η_min` keeps D below ε, `η_min` is taken; if `η_max` still has
    /// D above ε, `η_max`. The search stops at the first inner solve that does
    /// not converge (its D is not a certified value) and returns it with its
    /// termination; after [`MAX_TRUST_EVALS`] solves or [`MAX_TRUST_EVALUATIONS`]
    /// evaluations of G it reports `IterationCap`, so the work of one search is
    /// bounded by `MAX_TRUST_EVALUATIONS + MAX_EVALUATIONS` evaluations.
    pub fn solve_trust_region(
        &self,
        alpha: f64,
        epsilon: f64,
        v0: &[f64],
        eta_range: (f64, f64),
        eta_start: f64,
    ) -> (f64, Solution) {
        let mut warm = v0.to_vec();
        let newton = std::cell::Cell::new(0u32);
        let work = std::cell::Cell::new(0u32);
        let evals = std::cell::Cell::new(0u32);
        let mut at = |x: f64| {
            evals.set(evals.get() + 1);
            let sol = self.solve(alpha, fastmath::exp(x), &warm);
            newton.set(newton.get() + sol.newton_steps);
            work.set(work.get() + sol.evaluations);
            if sol.converged() {
                warm.clone_from(&sol.values);
            }
            let d = self.divergence(alpha, &sol.rho);
            (fastmath::ln(d.max(1e-300)) - fastmath::ln(epsilon), sol)
        };
        let (lo_end, hi_end) = (fastmath::ln(eta_range.0), fastmath::ln(eta_range.1));
        let x0 = fastmath::ln(eta_start.clamp(eta_range.0, eta_range.1));
        let (f0, s0) = at(x0);
        let (x, mut best) = 'search: {
            if !s0.converged() || f0 == 0.0 {
                break 'search (x0, s0);
            }
            // Widen from x0 towards the side of the root until the sign changes.
            let dir = if f0 > 0.0 { 1.0 } else { -1.0 };
            let (mut xa, mut fa) = (x0, f0);
            let (mut xb, mut fb, mut sb) = (x0, f0, s0);
            while fb.signum() == f0.signum() {
                let end = if dir > 0.0 { hi_end } else { lo_end };
                // xb is clamped to the end, so reaching it is exact.
                if xb.to_bits() == end.to_bits() {
                    break 'search (xb, sb);
                }
                if work.get() >= MAX_TRUST_EVALUATIONS {
                    sb.termination = Termination::IterationCap;
                    break 'search (xb, sb);
                }
                (xa, fa) = (xb, fb);
                xb = if dir > 0.0 {
                    (xb + std::f64::consts::LN_10).min(hi_end)
                } else {
                    (xb - std::f64::consts::LN_10).max(lo_end)
                };
                let (f, s) = at(xb);
                if !s.converged() {
                    break 'search (xb, s);
                }
                (fb, sb) = (f, s);
            }
            // Now f(lo) > 0 > f(hi).
            let (mut lo, mut flo, mut hi, mut fhi) = if dir > 0.0 {
                (xa, fa, xb, fb)
            } else {
                (xb, fb, xa, fa)
            };
            let (mut x, mut best) = (xb, sb);
            let mut side = 0;
            loop {
                if evals.get() >= MAX_TRUST_EVALS || work.get() >= MAX_TRUST_EVALUATIONS {
                    best.termination = Termination::IterationCap;
                    break;
                }
                x = (lo * fhi - hi * flo) / (fhi - flo);
                let (fx, sol) = at(x);
                best = sol;
                if !best.converged() || fx.abs() < 1e-10 || hi - lo < 1e-12 {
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
        };
        best.newton_steps = newton.get();
        best.evaluations = work.get();
        (fastmath::exp(x), best)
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

/// `max |v_i|`, NaN if any entry is NaN (`f64::max` would drop it).
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            fastmath::max(m, x.abs())
        }
    })
}

/// `first()` if it is certified, else `second()` if that is; otherwise
/// `first()`'s solution, marked [`Termination::LineSearchFailed`] when it
/// converged but failed the certificate. The Newton steps and evaluations
/// count both solves.
fn first_certified(
    first: impl FnOnce() -> Solution,
    second: impl FnOnce() -> Solution,
    certified: impl Fn(&Solution) -> bool,
) -> Solution {
    let mut a = first();
    if certified(&a) {
        return a;
    }
    let mut b = second();
    b.newton_steps += a.newton_steps;
    b.evaluations += a.evaluations;
    if certified(&b) {
        return b;
    }
    a.newton_steps = b.newton_steps;
    a.evaluations = b.evaluations;
    if a.converged() {
        a.termination = Termination::LineSearchFailed;
    }
    a
}
