//! The normalising multiplier λ: the one-dimensional solve shared by the bandit
//! update and the MDP dual.
//!
//! Given base weights `b_i ≥ 0` with `Σ b_i = 1`, advantages `A_i`, α and η,
//! find λ with
//!
//! `Σ_i b_i f*'_+((A_i − λ)/η) = 1`,
//!
//! and return the new weights `w_i = b_i f*'_+((A_i − λ)/η)`. The left side is
//! non-increasing in λ and crosses 1 in `[min A, max A]` (over the support), so a
//! bracketed Halley (or Newton) step on `H = ln Σ w` with a bisection fallback converges to
//! machine precision. The parametrisation is chosen by `c = α − 1`:
//!
//! * `c ≥ −10⁻³` (α near 1 and above): the unknown is `μ = (λ − max A)/σ`
//!   (below) and `ln w_i = ln b_i + ln1p(c y_i)/c` with `y_i = (A_i − λ)/η`;
//!   once converged, μ is re-measured from the heaviest arm and polished, so
//!   that the weight which sets all others through `Σ w = 1` has no
//!   cancellation. For α > 5 the clamping kinks `A_i + η/c` are bracketed
//!   first and the root is solved in its distance to the upper kink, with
//!   the weights `b_i x_i^{1/c}` summed as they are (they cannot overflow
//!   there);
//! * `c < −10⁻³`: λ may sit closer to the domain edge `λ_e = max A − η/(1−α)`
//!   than its own float spacing (seen at α = −1 on cliffwalking, when a pair of mass ~1e-18 has the largest advantage), so the
//!   unknown is `t = ln(λ − λ_e)` and each base is formed without cancellation as
//!   `1 + c y_i = (1−α)(max A − A_i + e^t)/η`.
//!
//! α = 1 (`λ = η ln Σ b e^{A/η}`) and α = 2 (piecewise linear: exact by
//! sorting) use closed forms, renormalised afterwards.
//!
//! **Scale invariance.** Every parametrisation measures λ from a point of the
//! data (`max A`, the domain edge, or a kink) in units of η, never as a bare
//! number: the direct mode solves for `μ = (λ − max A)/σ` with `σ = η` unless
//! the range of A in units of η would overflow (then `σ = range/10³⁰⁰`), so
//! `y_i = (σ/η)(e_i − μ)` with `e_i = (A_i − max A)/σ` loses nothing when
//! `|A| ≫ η`. Differences such as `10³⁰⁸ − (−10³⁰⁸)` and bases beyond `f64::MAX`
//! are taken in logarithms (`ln_sub`), so no input with finite A, α and η
//! yields NaN. The returned λ is clamped to `[min A, max A]`, where the root
//! lies, and carries a [`Termination`].
//!
//! Public: only the result type [`Lambda`]; the solve is the crate's own.

#![deny(clippy::float_cmp)]

use std::f64::consts::LN_2;

use crate::core::divergence::expm1_over;
use crate::core::termination::Termination;
use crate::numerics::fastmath::{exp, exp_m1, ln, ln_1p, max, min};

mod closed;
mod direct;
mod gap;
mod kinks;
mod newton;
#[cfg(test)]
// The platform's functions as independent references.
#[allow(clippy::disallowed_methods)]
mod tests;

use closed::*;
use direct::*;
use gap::*;
use kinks::*;
use newton::*;

/// Above this `c = α − 1` (α > 5) the weights `b^{1/c}` are so steep at the
/// clamping kinks that the kinks are bracketed first and the root solved in
/// the distance to the upper one; below it Halley on λ is faster.
const KINK_MODE_C: f64 = 4.0;
/// Model Newton steps of [`kink_start`] (scalar work, no pass over the arms).
const KINK_START_STEPS: usize = 4;
/// The most arms whose per-arm scratch ([`stack_or_heap`]) is kept on the
/// stack: an update of up to this many arms allocates nothing.
const STACK: usize = 64;
/// The kink search decides the sign of `h = ln S` from S directly where
/// `|S − 1| > PROBE_TOL`, far beyond the rounding of either sum.
const PROBE_TOL: f64 = 1e-9;
/// Below this `c = α − 1` the gap parametrisation is used.
const GAP_MODE_C: f64 = -1e-3;
/// Stop when `|ln Σ w| ≤ ROOT_TOL` (a few ulps of the sum; the weights are
/// normalised exactly afterwards).
const ROOT_TOL: f64 = 1e-14;
/// Newton steps plus bisections before giving up (bisection alone halves a
/// bracket of width 10⁴ to 10⁻¹⁶ relative in well under 100 steps).
const MAX_ITER: u32 = 120;
/// A step below the float spacing of x ends the iteration only where
/// `|h| ≤ STEP_ROOT_TOL` (a root that the float grid of x cannot resolve
/// further); elsewhere it gives way to a bisection.
const STEP_ROOT_TOL: f64 = 1e-8;
/// A bracket whose ends differ by more than this factor is split
/// geometrically.
const SPLIT_RATIO: f64 = 1e6;
/// The smallest base `1 + c y` used when forming a curvature `1/(1 + c y)`.
const MIN_BASE: f64 = 1e-200;
/// The largest `(max A − min A)/σ` of the direct mode: σ grows beyond η so
/// that scaled advantages and the bracket stay finite.
const SCALED_RANGE_MAX: f64 = 1e300;
/// The direct mode re-anchors at its heaviest arm j when `(A_j − max A)/σ`
/// is below `−POLISH_MIN` (the cancellation in `e_j − μ` then loses bits).
const POLISH_MIN: f64 = 1.0;
/// The bound `ν_b` on `−μ` is widened by this relative slack so that rounding
/// cannot put the root outside the bracket.
const BOUND_SLACK: f64 = 1e-9;

/// The solved multiplier, and what is needed to evaluate the weights' curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lambda {
    /// λ itself.
    pub lambda: f64,
    /// The dual value `g(λ) = η Σ b_i f*_+((A_i − λ)/η) + λ`.
    pub dual: f64,
    /// Newton steps and bisections taken (0 for a closed form).
    pub iterations: u32,
    /// Why the solve stopped: [`Termination::Converged`] (closed forms
    /// included), [`Termination::IterationCap`] when the Halley/Newton loop ran
    /// out of steps, [`Termination::NotFinite`] when λ or a weight is not finite.
    pub termination: Termination,
    c: f64,
    eta: f64,
    /// How λ is parametrised, to form `1 + c y` without cancellation.
    param: Param,
}

/// The parametrisation λ was solved in.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Param {
    /// `λ = a_max + σ μ` (direct mode and the closed forms).
    Scaled { amax: f64, sigma: f64, mu: f64 },
    /// λ written as its distance to a singular point.
    Near(Near),
}

/// `ln(x − y)` for `x ≥ y`, halving first when `x − y` overflows.
#[inline]
pub(crate) fn ln_sub(x: f64, y: f64) -> f64 {
    let d = x - y;
    if d.is_finite() {
        ln(d)
    } else {
        ln(0.5 * x - 0.5 * y) + LN_2
    }
}

/// `(a − a_max)/σ` without overflow in the difference.
fn scaled(a: f64, amax: f64, sigma: f64) -> f64 {
    let d = a - amax;
    if d.is_finite() {
        d / sigma
    } else {
        2.0 * ((0.5 * a - 0.5 * amax) / sigma)
    }
}

/// `a_max + σ μ` without overflow in the product.
fn unscaled(amax: f64, sigma: f64, mu: f64) -> f64 {
    let d = sigma * mu;
    if d.is_finite() {
        amax + d
    } else {
        2.0 * (0.5 * amax + (0.5 * sigma) * mu)
    }
}

impl Lambda {
    /// `1/(1 + c y)` at advantage `a`: the factor with `f*'' = f*'/(1 + c y)`.
    /// 0 where the weight is clamped.
    pub(crate) fn inv_base(&self, a: f64) -> f64 {
        let base = match self.param {
            Param::Near(n) => self.c.abs() * (n.delta(a) + exp(n.t)) / self.eta,
            Param::Scaled { amax, sigma, mu } => {
                1.0 + self.c * ((sigma / self.eta) * (scaled(a, amax, sigma) - mu))
            }
        };
        if base.is_nan() || base <= 0.0 {
            0.0
        } else {
            1.0 / max(base, MIN_BASE)
        }
    }
}

/// Solves for λ and writes the normalised new weights into `w` (same length as
/// `base`). Entries with `base_i = 0` get weight 0.
///
/// Unchecked (crate-internal): the caller guarantees finite `adv`, `base_i ≥ 0`
/// with `Σ base = 1` and a non-empty support, α and η finite with η > 0
/// ([`crate::bandit::improve`] is the validating entry point).
pub(crate) fn solve(base: &[f64], adv: &[f64], alpha: f64, eta: f64, w: &mut [f64]) -> Lambda {
    solve_from(base, adv, alpha, eta, w, None)
}

/// [`solve`] with a starting guess for λ (a root nearby, such as the λ of a
/// neighbouring point in an outer iteration). Only the direct mode's
/// iteration starts from it (clamped into its bracket, which still safeguards
/// it); the root and its tolerance are those of [`solve`], so only the number
/// of iterations (and the last bits of λ) depend on the guess. A non-finite
/// guess is ignored.
pub(crate) fn solve_from(
    base: &[f64],
    adv: &[f64],
    alpha: f64,
    eta: f64,
    w: &mut [f64],
    hint: Option<f64>,
) -> Lambda {
    debug_assert_eq!(base.len(), adv.len());
    debug_assert_eq!(base.len(), w.len());
    let c = alpha - 1.0;
    let (mut amin, mut amax) = (f64::INFINITY, f64::NEG_INFINITY);
    for (&b, &a) in base.iter().zip(adv) {
        if b > 0.0 {
            amin = min(amin, a);
            amax = max(amax, a);
        }
    }
    // The unit of μ: η, unless the range in units of η would overflow.
    let sigma = max(eta, (0.5 * amax - 0.5 * amin) / SCALED_RANGE_MAX);
    let mut out = Lambda {
        lambda: amax,
        dual: amax,
        iterations: 0,
        termination: Termination::Converged,
        c,
        eta,
        param: Param::Scaled {
            amax,
            sigma,
            mu: 0.0,
        },
    };
    // All advantages equal: nothing moves.
    if amax <= amin {
        w.copy_from_slice(base);
        return out;
    }
    // The root lies in [min A, max A]; an anchor far from it (max A or the
    // domain edge η/(1−α) away) can round λ just outside.
    let clamped = |mut out: Lambda, w: &[f64]| {
        out.lambda = out.lambda.clamp(amin, amax);
        checked(out, w)
    };
    if c == 0.0 {
        closed_form_kl(base, adv, amax, eta, w, &mut out);
        return clamped(out, w);
    }
    // Exactly α = 2 (α − 1 is exact there): the closed form is for that α alone.
    #[allow(clippy::float_cmp)]
    let is_pearson = c == 1.0;
    if is_pearson && pearson(base, adv, amax, eta, w, &mut out) {
        return clamped(out, w);
    }
    // The iterative modes start from the means (the closed forms need none).
    let (mut mean, mut mean_adv) = (0.0, 0.0);
    for (&b, &a) in base.iter().zip(adv) {
        if b > 0.0 {
            mean += b * scaled(a, amax, sigma);
            mean_adv += b * a;
        }
    }
    let p = Problem {
        base,
        adv,
        alpha,
        eta,
        c,
        amin,
        amax,
        sigma,
        mean,
        mean_adv,
        hint: hint.filter(|h| h.is_finite()),
    };
    if c < GAP_MODE_C {
        write_ln_base(base, w);
        solve_gap(&p, w, &mut out);
    } else {
        // The kink mode leaves to the direct mode a root above every kink.
        let lo = if c > KINK_MODE_C {
            solve_kinks(&p, w, &mut out)
        } else {
            Some(amin)
        };
        if let Some(lo) = lo {
            write_ln_base(base, w);
            solve_direct(&p, lo, w, &mut out);
        }
    }
    clamped(out, w)
}

/// `ln b_i` into `w` (`−∞` off the support), where the iterations keep it.
fn write_ln_base(base: &[f64], w: &mut [f64]) {
    for (wi, &b) in w.iter_mut().zip(base) {
        *wi = if b > 0.0 { ln(b) } else { f64::NEG_INFINITY };
    }
}

/// Marks a result whose λ or weights are not finite as [`Termination::NotFinite`].
fn checked(mut out: Lambda, w: &[f64]) -> Lambda {
    if !out.lambda.is_finite() || w.iter().any(|x| !x.is_finite()) {
        out.termination = Termination::NotFinite;
    }
    out
}

/// Divides `w` by its sum (a closed form's weights sum to 1 only up to rounding).
fn renormalise(w: &mut [f64]) {
    let s: f64 = w.iter().sum();
    for wi in w.iter_mut() {
        *wi /= s;
    }
}

/// The inputs of a solve with their summary over the support.
struct Problem<'a> {
    base: &'a [f64],
    adv: &'a [f64],
    alpha: f64,
    eta: f64,
    /// `α − 1`.
    c: f64,
    amin: f64,
    amax: f64,
    /// The unit of the direct mode's μ (η unless the range overflows it).
    sigma: f64,
    /// `E_b[e]` with `e_i = (A_i − max A)/σ`.
    mean: f64,
    /// `E_b[A]`.
    mean_adv: f64,
    /// A starting λ for the direct mode (see [`solve_from`]).
    hint: Option<f64>,
}
