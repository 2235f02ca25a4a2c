//! The trust-region form of the step: the η whose solution has
//! `D_α(ρ_η‖ρ₀) = ε`, by a bracketed search over `ln η`.

use super::{Dual, Solution, MAX_TRUST_EVALS, MAX_TRUST_EVALUATIONS};
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::illinois::illinois;

impl Dual {
    /// The η whose solution has `D_α(ρ_η‖ρ₀) = ε` (the trust-region form: the
    /// dual gains `+ηε` and η ≥ 0 is optimised; `∂/∂η = ε − D`, D falls as η
    /// grows). From `eta_start` the bracket is widened by factors of 10 within
    /// `eta_range`, then regula falsi (Illinois, `numerics::illinois`) on `ln D − ln ε` over `ln η`.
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
            let (lo, flo, hi, fhi) = if dir > 0.0 {
                (xa, fa, xb, fb)
            } else {
                (xb, fb, xa, fa)
            };
            let (last, capped) = illinois(
                (lo, flo),
                (hi, fhi),
                1e-12,
                || evals.get() < MAX_TRUST_EVALS && work.get() < MAX_TRUST_EVALUATIONS,
                |x| {
                    let (fx, sol) = at(x);
                    let go = sol.converged() && fx.abs() >= 1e-10;
                    (go.then_some(fx), sol)
                },
            );
            let (x, mut best) = last.unwrap_or((xb, sb));
            if capped {
                best.termination = Termination::IterationCap;
            }
            (x, best)
        };
        best.newton_steps = newton.get();
        best.evaluations = work.get();
        (fastmath::exp(x), best)
    }
}
