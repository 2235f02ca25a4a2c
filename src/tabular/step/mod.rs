//! One step of policy iteration: paper eq. (6) over a list of state-action
//! pairs, its solvers and their certificate.
//!
//! Over pairs `i = (s, a)` with base mass `ρ₀ᵢ > 0`, reward `rᵢ` and outcomes
//! `P(·|i)`, the step maximises `Σ ρᵢ rᵢ − η D_α(ρ‖ρ₀)` over the flows ρ that
//! balance, `Σ_a ρ(s', a) = Σᵢ ρᵢ P(s'|i)`, and sum to 1. Two solvers share the
//! work, and [`Dual::solve`] chains them:
//!
//! * the primal (`core::primal`): interior-point Newton in the weights `r = ρ/ρ₀`,
//!   whose multipliers are V and λ;
//! * the dual in V (`dual.rs`): damped Newton on the λ-eliminated dual
//!   `G(V) = min_λ η Σ ρ₀ᵢ f*_+((A_V(i) − λ)/η) + λ` with
//!   `A_V(i) = rᵢ + Σ P(s'|i) V(s') − V(sᵢ)`.
//!
//! Whichever runs first, the other is the fallback, and a result counts only
//! if it is certified from ρ itself: converged, with flow and normalisation
//! residuals below `residual_tol(α)`. `trust_region.rs` searches the η whose
//! step has `D_α(ρ‖ρ₀) = ε`.
//!
//! The public items: [`Dual`] (the problem; its `solve*` entries, its
//! residuals, and G's derivatives for the tests), [`Pair`], [`Solution`],
//! [`Derivatives`], and the work bounds a caller may report or check.

mod dual;
mod trust_region;

pub use dual::Derivatives;

use crate::core::divergence::divergence_unchecked;
use crate::core::primal;
use crate::core::termination::Termination;
use crate::numerics::linalg::max_abs;

/// One state-action pair of the step.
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
const V_FIRST: (f64, f64) = (-5.0, 3.0);

/// The flow and normalisation residuals a certified step may have: 1e-10 for
/// |α| ≤ 20, 1e-8 beyond.
fn residual_tol(alpha: f64) -> f64 {
    if alpha.abs() <= 20.0 {
        1e-10
    } else {
        1e-8
    }
}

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

/// A solved (or best-effort) step.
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
    /// ones, each relative to `η + |Rᵢ| + Σ|qᵢⱼ yⱼ|` (0 from the dual in V,
    /// whose weights are eq. (7)'s closed form).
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

/// The step problem over a fixed list of pairs (named for its dual G in V).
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

    /// Solves paper eq. (6) for this list of pairs by the primal-dual Newton
    /// method of `core::primal` (the weights `r = ρ/ρ₀` are the unknowns;
    /// V and λ are its multipliers), and certifies the result from ρ itself.
    /// The primal starts from `r = 1`, feasible in exact mode; if it does not
    /// converge, the dual in V is minimised from `v0` (`solve_in_v`) and used
    /// when it converges with the same residual bounds.
    ///
    /// Inside `V_FIRST` (α ∈ [−5, 3]) the dual in V is tried first (there it
    /// converges on the paper's schedules and is several times faster from a
    /// warm V), with the primal as its fallback; outside it the order is reversed.
    pub fn solve(&self, alpha: f64, eta: f64, v0: &[f64]) -> Solution {
        let certified = certifies(alpha);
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
    /// overshoots and the line search cuts every step short, for a hundred
    /// steps and more from V = 0. The primal's barrier-like `f_α(r)` has no such flat
    /// region; once one step is solved, the next starts V from it and the
    /// dual in V takes 4–5 Newton steps.
    pub fn solve_cold(&self, alpha: f64, eta: f64) -> Solution {
        let certified = certifies(alpha);
        let zeros = vec![0.0; self.states];
        first_certified(
            || self.solve_primal(alpha, eta),
            || self.solve_in_v(alpha, eta, &zeros),
            certified,
        )
    }

    /// The primal solve (`core::primal`) on the merged pairs.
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
            rows: primal::Rows::Sparse(&rows),
            m: self.unknowns,
            ridge: 0.0,
            steep_roots: false,
        };
        let out = primal::solve(
            &problem,
            alpha,
            eta,
            primal::Start::Cold,
            MAX_NEWTON,
            MAX_EVALUATIONS,
        );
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

    /// `D_α(ρ‖ρ₀)` over the pairs.
    pub fn divergence(&self, alpha: f64, rho: &[f64]) -> f64 {
        divergence_unchecked(alpha, rho, &self.base)
    }
}

/// The certificate of a step at α: converged, with the flow and normalisation
/// residuals, from ρ itself, at most `residual_tol(α)`.
fn certifies(alpha: f64) -> impl Fn(&Solution) -> bool {
    let tol = residual_tol(alpha);
    move |s| s.converged() && s.flow_residual <= tol && s.normalization_residual <= tol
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
