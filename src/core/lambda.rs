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

#![deny(clippy::float_cmp)]

use std::f64::consts::LN_2;

use crate::core::divergence::expm1_over;
use crate::core::termination::Termination;
use crate::numerics::fastmath::{exp, exp_m1, ln, ln_1p, max, min};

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

/// λ written as its distance to a singular point: `λ = anchor + s·e^t`, with
/// `1 + c y_i = |c|(Δ_i + e^t)/η` and `Δ_i = −s(A_i − a_ref)` (an arm with
/// `Δ_i < 0` is clamped). For α < 1 the anchor is the domain edge
/// `max A − η/(1 − α)` and `s = +1`; for α > 1 it is the kink `A_m + η/c` of
/// the arm m about to be clamped and `s = −1`. Each base is then formed
/// without cancellation, however close λ is to the anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Near {
    a_ref: f64,
    anchor: f64,
    s: f64,
    t: f64,
}

impl Near {
    fn delta(&self, a: f64) -> f64 {
        -self.s * (a - self.a_ref)
    }
    /// `ln(Δ + e^t)` for an arm with `Δ ≥ 0` (`None` when `Δ < 0`: clamped),
    /// in logarithms when `Δ` overflows.
    fn ln_gap(&self, a: f64, t: f64, d: f64) -> Option<f64> {
        let delta = self.delta(a);
        if delta.is_nan() || delta < 0.0 {
            None
        } else if delta == 0.0 {
            Some(t)
        } else if delta.is_finite() {
            Some(ln(delta + d))
        } else {
            let (hi, lo) = if self.s > 0.0 {
                (self.a_ref, a)
            } else {
                (a, self.a_ref)
            };
            let ln_delta = ln_sub(hi, lo);
            Some(ln_delta + ln_1p(exp(t - ln_delta)))
        }
    }
    /// `ψ = ln(1 + c y)/c = (ln(|c|/η) + ln(Δ + d))/c` at `d = e^t`, with
    /// `ln_k_eta = ln(|c|/η)`; `−∞` where clamped.
    fn psi(&self, a: f64, t: f64, d: f64, ln_k_eta: f64, c: f64) -> f64 {
        self.ln_gap(a, t, d)
            .map_or(f64::NEG_INFINITY, |ln| (ln_k_eta + ln) / c)
    }
    /// `u = d/(Δ + d) = 1/(1 + Δ/d)` for an arm with `Δ ≥ 0`, given `1/d`:
    /// the share of e^t in the base, whose derivatives in t it sets; exactly 1
    /// at Δ = 0, also where 1/d overflows.
    fn share(&self, a: f64, inv_d: f64) -> f64 {
        let delta = self.delta(a);
        if delta > 0.0 {
            1.0 / (1.0 + delta * inv_d)
        } else {
            1.0
        }
    }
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
    pub fn inv_base(&self, a: f64) -> f64 {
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

/// The smallest heaviest term `b_j e^{e_j}` of the α = 1 fast path: above it
/// every term that is subnormal weighs below 2⁻¹⁵⁰ of the sum.
const KL_FAST_MIN: f64 = 1e-250;

/// α = 1: `λ = η ln Σ b e^{A/η} = max A + η ln Σ b e^{e_i}` with
/// `e_i = (A_i − max A)/η ≤ 0` (log-sum-exp), `w = softmax(ln b + e)`.
///
/// The terms `t_i = b_i e^{e_i} ≤ b_i` cannot overflow, so they are formed
/// directly, one `exp` per arm and no logarithm; with `t_j` the largest,
/// `w_i = (t_i/t_j)/(1 + rest)` and `μ = ln t_j + ln1p(rest)`,
/// `rest = Σ_{i≠j} t_i/t_j` (so that ln Σ keeps its digits when rest is
/// tiny). Only when `t_j < KL_FAST_MIN` (a base or every weight far out in
/// the tail) are the terms taken in logarithms, `ℓ_i = ln b_i + e_i`.
fn closed_form_kl(base: &[f64], adv: &[f64], amax: f64, eta: f64, w: &mut [f64], out: &mut Lambda) {
    let (mut big, mut top) = (0.0, 0);
    for (i, ((wi, &b), &a)) in w.iter_mut().zip(base).zip(adv).enumerate() {
        *wi = if b > 0.0 {
            b * exp(scaled(a, amax, eta))
        } else {
            0.0
        };
        if *wi > big {
            (big, top) = (*wi, i);
        }
    }
    if big >= KL_FAST_MIN {
        let rest = share_of_top(w, top, |t| t / big);
        kl_result(amax, eta, ln(big) + ln_1p(rest), out);
        return;
    }
    let (mut m, mut top) = (f64::NEG_INFINITY, 0);
    for (i, ((wi, &b), &a)) in w.iter_mut().zip(base).zip(adv).enumerate() {
        *wi = if b > 0.0 {
            ln(b) + scaled(a, amax, eta)
        } else {
            f64::NEG_INFINITY
        };
        if *wi > m {
            (m, top) = (*wi, i);
        }
    }
    let rest = share_of_top(w, top, |l| exp(l - m));
    kl_result(amax, eta, m + ln_1p(rest), out);
}

/// Maps each `w_i` to `t_i = term(w_i)` (with `t_top = 1`, the largest),
/// then divides by `s = 1 + rest`, `rest = Σ_{i≠top} t_i`, and returns
/// `rest`: the largest term is left out of `rest` so that `ln s =
/// ln1p(rest)` keeps its digits when rest is tiny.
fn share_of_top(w: &mut [f64], top: usize, term: impl Fn(f64) -> f64) -> f64 {
    let mut rest = 0.0;
    for (i, wi) in w.iter_mut().enumerate() {
        *wi = term(*wi);
        if i != top {
            rest += *wi;
        }
    }
    let s = 1.0 + rest;
    for wi in w.iter_mut() {
        *wi /= s;
    }
    rest
}

/// Writes α = 1's `λ = max A + η μ` (the dual value is λ itself).
fn kl_result(amax: f64, eta: f64, mu: f64, out: &mut Lambda) {
    out.lambda = unscaled(amax, eta, mu);
    out.dual = out.lambda;
    out.param = Param::Scaled {
        amax,
        sigma: eta,
        mu,
    };
}

/// Sorts `(key, index)` pairs by key, ties by index: a total order, so any
/// sort gives it (one sort for [`pearson`] and the kink mode).
fn sort_keyed(pairs: &mut [(f64, usize)]) {
    pairs.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
}

/// The first `n` entries of `stack` for `n ≤ STACK`, else `heap` resized to
/// `n` (with `fill`); the caller writes every entry.
fn stack_or_heap<'a, T: Copy>(
    stack: &'a mut [T; STACK],
    heap: &'a mut Vec<T>,
    n: usize,
    fill: T,
) -> &'a mut [T] {
    if n <= STACK {
        &mut stack[..n]
    } else {
        heap.resize(n, fill);
        heap
    }
}

/// α = 2: `Σ b_i max(0, 1 + e_i − μ) = 1` (`e_i = (A_i − max A)/η`,
/// `λ = max A + η μ`) is piecewise linear in μ, so it is solved exactly: with
/// the arms sorted by advantage, the active set is the largest prefix S whose
/// `μ_S = (B_S − 1 + M_S)/B_S` (`B_S = Σ_S b`, `M_S = Σ_S b e`) keeps every
/// member's weight positive (`λ = E_b[A]` when nothing clamps). μ is then
/// recomputed with e measured from the heaviest active arm, and the weights
/// are renormalised. Returns false (nothing written to `out`) if μ is not
/// finite (a support mass below `1/f64::MAX`), for the iterative solver.
fn pearson(
    base: &[f64],
    adv: &[f64],
    amax: f64,
    eta: f64,
    w: &mut [f64],
    out: &mut Lambda,
) -> bool {
    // e_i once per arm, in w until the weights are written (the search and
    // the choice of the anchor read each several times).
    for (wi, &a) in w.iter_mut().zip(adv) {
        *wi = scaled(a, amax, eta);
    }
    let e_max: &[f64] = w;
    let e = |i: usize| e_max[i];
    // The support's indices.
    let support = base.iter().filter(|&&b| b > 0.0).count();
    let (mut stack, mut heap) = ([(0.0, 0); STACK], Vec::new());
    let keyed = stack_or_heap(&mut stack, &mut heap, support, (0.0, 0));
    for (slot, i) in keyed
        .iter_mut()
        .zip((0..base.len()).filter(|&i| base[i] > 0.0))
    {
        *slot = (-adv[i], i);
    }
    // Largest advantage first, ties by index: the order of a stable sort.
    sort_keyed(keyed);
    let order: &[(f64, usize)] = keyed;
    let (mut b, mut m) = (0.0, 0.0);
    let mut mu = 0.0;
    let mut active = order.len();
    for (k, &(_, i)) in order.iter().enumerate() {
        b += base[i];
        m += base[i] * e(i);
        mu = (b - 1.0 + m) / b;
        if order
            .get(k + 1)
            .is_none_or(|&(_, next)| e(next) - mu <= -1.0)
        {
            active = k + 1;
            break;
        }
    }
    if !mu.is_finite() {
        return false;
    }
    // Re-anchor at the heaviest active arm j, so that its 1 + e_j − μ, which
    // sets every other weight through the normalisation, has no cancellation.
    let j = order[..active]
        .iter()
        .map(|&(_, i)| i)
        .max_by(|&i, &k| (base[i] * (1.0 + e(i) - mu)).total_cmp(&(base[k] * (1.0 + e(k) - mu))))
        .unwrap_or(order[0].1);
    let anchor = adv[j];
    let e = |i: usize| scaled(adv[i], anchor, eta);
    let m: f64 = order[..active].iter().map(|&(_, i)| base[i] * e(i)).sum();
    let mu = (b - 1.0 + m) / b;
    if !mu.is_finite() {
        return false;
    }
    let mut dual = 0.0;
    for (i, (wi, &bi)) in w.iter_mut().zip(base).enumerate() {
        if bi > 0.0 {
            let g = max(1.0 + e(i) - mu, 0.0);
            *wi = bi * g;
            dual += bi * 0.5 * (g * g - 1.0);
        } else {
            *wi = 0.0;
        }
    }
    renormalise(w);
    out.lambda = unscaled(anchor, eta, mu);
    out.dual = out.lambda + eta * dual;
    out.param = Param::Scaled {
        amax: anchor,
        sigma: eta,
        mu,
    };
    true
}

/// Online log-sum-exp of `ℓ_i` with the first two derivatives of
/// `H = ln Σ e^{ℓ_i}`: given `ℓ_i'` and `ℓ_i'' + ℓ_i'²` per term,
/// `H' = Σ softmax·ℓ'` and `H'' = Σ softmax·(ℓ'' + ℓ'²) − H'²`.
struct Lse {
    m: f64,
    s: f64,
    d1: f64,
    d2: f64,
}

impl Lse {
    fn new() -> Self {
        Lse {
            m: f64::NEG_INFINITY,
            s: 0.0,
            d1: 0.0,
            d2: 0.0,
        }
    }
    /// Adds `e^l` (with `l` not NaN; `−∞` adds nothing).
    #[inline]
    fn add(&mut self, l: f64, d1: f64, d2: f64) {
        if l == f64::NEG_INFINITY {
            return;
        }
        if l > self.m {
            let r = exp(self.m - l);
            self.s = self.s * r + 1.0;
            self.d1 = self.d1 * r + d1;
            self.d2 = self.d2 * r + d2;
            self.m = l;
        } else {
            let e = exp(l - self.m);
            self.s += e;
            self.d1 += e * d1;
            self.d2 += e * d2;
        }
    }
    /// `(H, H', H'')`.
    fn finish(&self) -> (f64, f64, f64) {
        let d1 = self.d1 / self.s;
        (self.m + ln(self.s), d1, self.d2 / self.s - d1 * d1)
    }
}

/// Safeguarded Halley iteration on a decreasing `h(x)` bracketed by
/// `[lo, hi]`: the step `−2hh'/(2h'² − hh'')` (cubic convergence), Newton's
/// `−h/h'` where that denominator is not positive, and bisection ([`split`])
/// whenever a step would leave the bracket or the last step did not halve
/// `|h|`. `eval` returns `(h, h', h'')`; `h = +∞` means "x is too small".
/// Converged when `|h| ≤ ROOT_TOL`, the bracket is below the float spacing of
/// x, or the step is (with `|h| ≤ STEP_ROOT_TOL`); [`Termination::IterationCap`] after `MAX_ITER` evaluations;
/// [`Termination::NotFinite`] if h is NaN (no side of the bracket to keep).
fn newton(
    mut lo: f64,
    mut hi: f64,
    mut x: f64,
    mut eval: impl FnMut(f64) -> (f64, f64, f64),
) -> (f64, u32, Termination) {
    let mut it = 0;
    let mut last = f64::INFINITY;
    while it < MAX_ITER {
        it += 1;
        let (h, dh, d2h) = eval(x);
        if h.abs() <= ROOT_TOL {
            return (x, it, Termination::Converged);
        }
        if h.is_nan() {
            return (x, it, Termination::NotFinite);
        }
        // Steps that do not halve |h| (oscillation across a clamping kink)
        // give way to a bisection.
        let stalled = h.abs() > 0.5 * last;
        last = h.abs();
        // h is non-increasing in x: a positive h means the root lies above x.
        if h > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let denom = 2.0 * dh * dh - h * d2h;
        let step = if denom > 0.0 {
            x - 2.0 * h * dh / denom
        } else {
            x - h / dh
        };
        // A step below the float spacing of x: x is the root to machine
        // precision (checked before the bracket, which may end at x itself) —
        // if h is small too; far out on a flat power law a local step can be
        // that small with h of order 1, and a bisection is due instead.
        let tiny_step = (step - x).abs() <= 2.0 * f64::EPSILON * max(x.abs(), f64::MIN_POSITIVE);
        if tiny_step && h.abs() <= STEP_ROOT_TOL {
            return (x, it, Termination::Converged);
        }
        x = if !stalled && !tiny_step && step.is_finite() && step > lo && step < hi {
            step
        } else {
            split(lo, hi)
        };
        if !x.is_finite() {
            return (x, it, Termination::NotFinite);
        }
        if hi - lo <= 2.0 * f64::EPSILON * max(lo.abs(), hi.abs()) {
            return (x, it, Termination::Converged);
        }
    }
    (x, it, Termination::IterationCap)
}

/// A bisection point of `[lo, hi]`: the midpoint, or, when the bracket spans
/// orders of magnitude (one end more than `SPLIT_RATIO` times the other, or 0
/// inside and one end beyond `SPLIT_RATIO`), the geometric mean of the ends'
/// magnitudes on the wider side, so that a bracket of width `10³⁰⁰` around a
/// root of order 1 takes tens of halvings, not a thousand.
fn split(lo: f64, hi: f64) -> f64 {
    let mid = 0.5 * lo + 0.5 * hi;
    // √a·√b: the product a·b may overflow.
    if lo > 0.0 && hi > SPLIT_RATIO * lo {
        lo.sqrt() * hi.sqrt()
    } else if hi < 0.0 && lo < SPLIT_RATIO * hi {
        -((-lo).sqrt() * (-hi).sqrt())
    } else if lo <= 0.0 && hi >= 0.0 {
        let (big, small) = (max(lo.abs(), hi), min(lo.abs(), hi));
        let g = big.sqrt();
        if big > SPLIT_RATIO && small < g {
            if hi > -lo {
                g
            } else {
                -g
            }
        } else {
            mid
        }
    } else {
        mid
    }
}

/// The `ℓ_i = ln b_i + ψ_i` and `H = ln Σ e^ℓ` of the last evaluation, so
/// that the final pass need not recompute them when the root is that point.
struct Last {
    x: f64,
    h: f64,
    ell: Vec<f64>,
}

impl Last {
    fn new(n: usize) -> Last {
        Last {
            x: f64::NAN,
            h: f64::NAN,
            ell: vec![f64::NEG_INFINITY; n],
        }
    }
    /// `(ℓ, H)` if the last evaluation was at `x`.
    fn at(&self, x: f64) -> Option<(&[f64], f64)> {
        // The same bits: the final pass is at the very point last evaluated.
        (!x.is_nan() && self.x.to_bits() == x.to_bits()).then_some((&self.ell[..], self.h))
    }
}

/// Writes `w_i = exp(ℓ_i − H)` (ln b in `w` on entry) and returns the dual
/// value `g(λ) = λ + η Σ b_i f*_+(y_i)` with `b_i f*_+(y_i) = b_i
/// expm1_over(ψ_i, α)`; ℓ and H come from `known` or are recomputed with `psi`.
///
/// The power `e^{αψ_i} = (w_i/b_i)^α` overflows where a weight is far from its
/// base (α < 0 with `w_i ≪ b_i`, α > 1 with `w_i ≫ b_i`), although g is finite:
/// at the root it is the optimum of `E_π[A] − η D_α(π‖b)` (strong duality),
/// which lies in `[E_b[A], max A]` (π = b is feasible with D = 0). Then every
/// term is taken in logarithms, `η b_i e^{αψ_i}/α = sgn(α) exp(ln η + ln b_i
/// + αψ_i − ln|α|)`, and the sum is formed in halves so that it cannot
/// overflow on its way to a value below `f64::MAX`, and kept in that bracket.
fn finalize(
    w: &mut [f64],
    p: &Problem,
    lambda: f64,
    known: Option<(&[f64], f64)>,
    psi: &dyn Fn(usize) -> f64,
) -> f64 {
    let ell = |i: usize, lb: f64| known.map_or_else(|| lb + psi(i), |(e, _)| e[i]);
    let h = known.map_or_else(
        || {
            let mut lse = Lse::new();
            for (i, &lb) in w.iter().enumerate() {
                if lb > f64::NEG_INFINITY {
                    lse.add(ell(i, lb), 0.0, 0.0);
                }
            }
            lse.finish().0
        },
        |(_, h)| h,
    );
    let mut conj_sum = 0.0;
    for (i, wi) in w.iter_mut().enumerate() {
        let lb = *wi;
        if lb == f64::NEG_INFINITY {
            *wi = 0.0;
            continue;
        }
        let l = ell(i, lb);
        *wi = exp(l - h);
        conj_sum += p.base[i] * expm1_over(l - lb, p.alpha);
    }
    let dual = p.eta * conj_sum + lambda;
    if dual.is_finite() || p.alpha == 0.0 {
        // (At α = 0 the terms are ψ_i themselves, finite.)
        return dual;
    }
    let ln_scale = ln(0.5 * p.eta) - ln(p.alpha.abs());
    let mut half = 0.5 * lambda;
    for (i, &b) in p.base.iter().enumerate() {
        if b > 0.0 {
            let lb = ln(b); // what `w` held on entry
            let psi_i = ell(i, lb) - lb;
            half +=
                p.alpha.signum() * exp(ln_scale + lb + p.alpha * psi_i) - 0.5 * p.eta * b / p.alpha;
        }
    }
    if half.is_finite() {
        // Rounding may leave the bracket g provably lies in.
        2.0 * half.clamp(0.5 * p.mean_adv, 0.5 * p.amax)
    } else {
        2.0 * half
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

/// Direct mode (`c ≥ −10⁻³`): Halley on `μ = (λ − max A)/σ` over
/// `[max(e_lo, −ν_b), 0]`, where `e_lo = (lo − max A)/σ` (`lo` is min A, or
/// the highest kink, below the root, that [`solve_kinks`] found) and `−ν_b`
/// (in units of σ) is where the largest-advantage arm alone has weight 1,
/// `b_top f*'(ν) = 1`, so the root cannot lie below it.
fn solve_direct(p: &Problem, lo: f64, w: &mut [f64], out: &mut Lambda) {
    let Problem {
        adv,
        eta,
        c,
        amax,
        sigma,
        mean,
        ..
    } = *p;
    let lnb: &[f64] = w;
    let rho = sigma / eta;
    // ψ_i = ln(1 + c y_i)/c with y_i = ρ(e_i − μ), e_i = (A_i − anchor)/σ, and
    // q_i = ρ/(1 + c y_i); ψ = −∞ where clamped, +∞ beyond the domain edge
    // (c < 0). A base beyond f64::MAX is taken in logarithms.
    let psi = move |a: f64, anchor: f64, mu: f64| {
        let x = scaled(a, anchor, sigma) - mu;
        let z = c * (rho * x);
        if z <= -1.0 {
            let edge = if c < 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
            (edge, 0.0)
        } else if z.is_finite() {
            (ln_1p(z) / c, rho / (1.0 + z))
        } else {
            ((ln(c.abs()) + ln(rho) + ln(x.abs())) / c, 1.0 / (c * x))
        }
    };
    let mut last = Last::new(lnb.len());
    let h = |last: &mut Last, anchor: f64, mu: f64| {
        let mut lse = Lse::new();
        last.x = f64::NAN;
        for ((&lb, &a), l) in lnb.iter().zip(adv).zip(last.ell.iter_mut()) {
            *l = f64::NEG_INFINITY;
            if lb == f64::NEG_INFINITY {
                continue; // outside the support
            }
            let (ps, q) = psi(a, anchor, mu);
            if ps == f64::INFINITY {
                // Below the domain edge: the root lies above.
                return (f64::INFINITY, f64::NAN, f64::NAN);
            }
            if ps == f64::NEG_INFINITY {
                continue; // clamped: weight 0
            }
            // ℓ' = −q and ℓ'' + ℓ'² = (1 − c) q².
            *l = lb + ps;
            lse.add(*l, -q, (1.0 - c) * q * q);
        }
        let out = lse.finish();
        (last.x, last.h) = (mu, out.0);
        out
    };
    let lb_top = largest_base_at(lnb, adv, amax);
    let nu_b = expm1_over(-lb_top, c) * (1.0 + BOUND_SLACK) / rho;
    let mu_lo = max(scaled(lo, amax, sigma), -nu_b);
    let start = p.hint.map_or(mean, |l| scaled(l, amax, sigma));
    let (mut mu, it, termination) = newton(mu_lo, 0.0, start.clamp(mu_lo, 0.0), |m| {
        h(&mut last, amax, m)
    });
    out.iterations += it;
    let mut anchor = amax;
    // Polish: y_i = ρ(e_i − μ) cancels for the heaviest arm j when e_j ≪ −1,
    // and its weight sets every other through the normalisation; re-solve
    // with μ measured from A_j, starting at the root found. Kept only if it
    // converges too.
    if termination.converged() && scaled(lo, amax, sigma) < -POLISH_MIN {
        if last.at(mu).is_none() {
            h(&mut last, amax, mu);
        }
        let heaviest = (0..lnb.len())
            .filter(|&i| last.ell[i] > f64::NEG_INFINITY)
            .max_by(|&i, &j| last.ell[i].total_cmp(&last.ell[j]));
        if let Some(j) = heaviest {
            let e_j = scaled(adv[j], amax, sigma);
            if e_j < -POLISH_MIN {
                let widen = |x: f64| 4.0 * f64::EPSILON * x.abs() + f64::MIN_POSITIVE;
                let (lo2, hi2) = (mu_lo - e_j, -e_j);
                let (lo2, hi2) = (lo2 - widen(lo2), hi2 + widen(hi2));
                let (mu2, it2, term2) = newton(lo2, hi2, (mu - e_j).clamp(lo2, hi2), |m| {
                    h(&mut last, adv[j], m)
                });
                out.iterations += it2;
                if term2.converged() && mu2.is_finite() {
                    (mu, anchor) = (mu2, adv[j]);
                } else {
                    last.x = f64::NAN; // its values are in the other frame
                }
            }
        }
    }
    out.lambda = unscaled(anchor, sigma, mu);
    out.termination = termination;
    out.param = Param::Scaled {
        amax: anchor,
        sigma,
        mu,
    };
    out.dual = finalize(w, p, out.lambda, last.at(mu), &|i| {
        psi(adv[i], anchor, mu).0
    });
}

fn solve_gap(p: &Problem, w: &mut [f64], out: &mut Lambda) {
    let Problem {
        adv,
        eta,
        c,
        amin,
        amax,
        mean_adv: mean,
        ..
    } = *p;
    let k = -c; // 1 − α > 0
    let edge = amax - eta / k;
    // The largest-advantage arm with the largest base bounds t from below:
    // there ℓ ≥ 1, so h > 0.
    let lb_max = largest_base_at(w, adv, amax);
    let t_hi = ln(eta / k);
    let t_floor = c * (1.0 - lb_max) - ln(k / eta) - 1.0;
    let t_lo = min(
        if amin > edge {
            max(ln(amin - edge), t_floor)
        } else {
            t_floor
        },
        t_hi,
    );
    let t0 = if mean > edge {
        ln(mean - edge).clamp(t_lo, t_hi)
    } else {
        0.5 * (t_lo + t_hi)
    };
    let near = Near {
        a_ref: amax,
        anchor: edge,
        s: 1.0,
        t: t0,
    };
    solve_near(p, near, (t_lo, t_hi), w, out);
}

/// An arm of the kink mode's sorted support: `A_i`, `b_i`, the suffix sums
/// `B = Σ_{j ≥ i} b_j` and `M = Σ_{j ≥ i} b_j (A_j − max A)` over the arms
/// sorted by advantage, and its index.
#[derive(Clone, Copy, Default)]
struct Arm {
    a: f64,
    b: f64,
    up_b: f64,
    up_m: f64,
    i: usize,
}

/// Kink mode (`c > KINK_MODE_C`, α > 5). `h` is smooth between the kinks
/// `κ_i = A_i + η/c` where arms clamp: find the pair of kinks around the
/// root, then solve in the distance to the upper one, `λ = κ_m − e^t`,
/// where h is steep (arm m's weight `b_m (c e^t/η)^{1/c}`). Returns the
/// lower end of the bracket, for the direct mode, when the root lies above
/// every kink (no kink lies between it and max A); else writes the weights
/// and `out`.
///
/// Every term here is a plain product `b_i x_i^{1/c}` with `x_i = c(A_i −
/// λ)/η`: for c > 4, `x_i^{1/c} ≤ (10³²²)^{1/4}` cannot overflow, so no sum
/// needs a log-sum-exp shift and no `ln b_i` is taken. A sum can underflow
/// only far below 1 (bases near 10⁻³²⁴ at their kinks), where `h = −∞`
/// still says on which side the root lies.
fn solve_kinks(p: &Problem, w: &mut [f64], out: &mut Lambda) -> Option<f64> {
    let Problem {
        base,
        adv,
        alpha,
        eta,
        c,
        amin,
        amax,
        ..
    } = *p;
    let inv_c = 1.0 / c;
    // The support sorted by advantage, with its suffix sums.
    let support = base.iter().filter(|&&b| b > 0.0).count();
    let (mut key_stack, mut key_heap) = ([(0.0, 0); STACK], Vec::new());
    let keyed = stack_or_heap(&mut key_stack, &mut key_heap, support, (0.0, 0));
    let (mut stack, mut heap) = ([Arm::default(); STACK], Vec::new());
    let arms = stack_or_heap(&mut stack, &mut heap, support, Arm::default());
    for (slot, i) in keyed
        .iter_mut()
        .zip((0..base.len()).filter(|&i| base[i] > 0.0))
    {
        *slot = (adv[i], i);
    }
    // Ties by index (the kinks read only A; the order fixes the sums' rounding).
    sort_keyed(keyed);
    let (mut sb, mut sm) = (0.0, 0.0);
    for (arm, &(a, i)) in arms.iter_mut().zip(keyed.iter()).rev() {
        let b = base[i];
        sb += b;
        sm += b * (a - amax);
        *arm = Arm {
            a,
            b,
            up_b: sb,
            up_m: sm,
            i,
        };
    }
    let arms: &[Arm] = arms;
    // The kinks are those of the lowest arms: κ_i > min A always; κ_i <
    // max A iff max A − A_i > η/c. Decided from the advantages, not the
    // kinks, which may round onto A_i.
    let n_kinks = arms.partition_point(|arm| amax - arm.a > eta / c);
    let ln_c_eta = ln(c / eta);
    // The weight `b_i (c(A_i − A_m)/η)^{1/c}` of an arm above arm m's kink.
    let at_kink_of = |arm: &Arm, a_m: f64| arm.b * exp((ln_c_eta + ln_sub(arm.a, a_m)) * inv_c);
    // `(S, Σ_i w_i/(c(A_i − A_m)))` at arm m's kink, with m and every arm
    // below it clamped exactly (evaluating at the rounded kink could leave m
    // a weight), heaviest (largest A) first; `dh/d(−λ)` there is the second
    // over the first.
    let at_kink = |a_m: f64| {
        let (mut s, mut s1) = (0.0, 0.0);
        for arm in arms.iter().rev().take_while(|arm| arm.a > a_m) {
            let e = at_kink_of(arm, a_m);
            s += e;
            s1 += e / (c * (arm.a - a_m));
        }
        (s, s1)
    };
    // Whether `S < 1` at the kink of arm m (sorted index) by more than
    // PROBE_TOL, from Jensen's bound for the concave power, `S ≤ B (c(M/B +
    // max A − A_m)/η)^{1/c}` with the suffix sums above m (arms tied with m
    // add b to B and nothing to S or to `M/B + max A − A_m`, the mean
    // distance above A_m), widened by its rounding: no pass over the arms.
    let below_by_jensen = |m: usize| {
        let a_m = arms[m].a;
        let Arm { up_b, up_m, .. } = arms[m + 1];
        let (mean_up, gap) = (up_m / up_b, amax - a_m);
        // Widened by the rounding of the sums (n terms of one sign).
        let slack = (arms.len() + 4) as f64 * f64::EPSILON * (gap - mean_up);
        let spread = mean_up + gap + slack;
        spread > 0.0 && ln(up_b) + (ln_c_eta + ln(spread)) * inv_c < -PROBE_TOL
    };
    // Whether `S > 1` at the kink of arm m: Jensen's bound, else S itself,
    // stopping once it exceeds 1; where S is within PROBE_TOL of 1 (or not
    // finite), the whole sum decides.
    let above_root = |m: usize| {
        if below_by_jensen(m) {
            return false;
        }
        let a_m = arms[m].a;
        let mut sum = 0.0;
        for arm in arms.iter().rev().take_while(|arm| arm.a > a_m) {
            sum += at_kink_of(arm, a_m);
            if sum > 1.0 + PROBE_TOL && sum.is_finite() {
                return true;
            }
        }
        if sum < 1.0 - PROBE_TOL {
            false
        } else {
            at_kink(a_m).0 > 1.0
        }
    };
    // The first kink j with S ≤ 1 (S decreases along the kinks; j =
    // n_kinks: none). Jensen's bound is tight enough that j is mostly its
    // first kink below 1, or the kink below that (3 in 4 and 1 in 4 of the
    // updates with 20 arms and Q ~ N(0, 1) at α = 10): bisect for that kink
    // with the bound alone, then probe downwards from it in doubling steps,
    // and bisect what is left.
    let (mut i, mut j) = (0, n_kinks);
    while i < j {
        let m = (i + j) / 2;
        out.iterations += 1;
        if below_by_jensen(m) {
            j = m;
        } else {
            i = m + 1;
        }
    }
    let mut i = j;
    let mut step = 1;
    while i > 0 {
        let m = i.saturating_sub(step);
        out.iterations += 1;
        if above_root(m) {
            i = m + 1;
            break;
        }
        (i, j, step) = (m, m, 2 * step);
    }
    while i < j {
        let m = (i + j) / 2;
        out.iterations += 1;
        if above_root(m) {
            i = m + 1;
        } else {
            j = m;
        }
    }
    // The root lies between the kinks of arms j − 1 (or min A) and j.
    if j == n_kinks {
        return Some(if j > 0 { arms[j - 1].a + eta / c } else { amin });
    }
    let a_m = arms[j].a;
    let kink = a_m + eta / c;
    let (s_hi, s1_hi) = at_kink(a_m);
    let (h_hi, dh_hi) = if s_hi > 0.0 {
        (ln(s_hi), s1_hi / s_hi)
    } else {
        (f64::NEG_INFINITY, 0.0)
    };
    // The arms from j up are the ones with weight in the bracket (those tied
    // with arm j first); ln b of the heaviest of the ties, for the start.
    let active = &arms[j..];
    let lb_m = ln(active
        .iter()
        .take_while(|arm| arm.a <= a_m)
        .fold(0.0, |b, arm| max(b, arm.b)));
    // ln(κ_m − lo), from the advantages: κ_m − κ_l = A_m − A_l and
    // κ_m − min A = (A_m − min A) + η/c, free of the kinks' rounding.
    let t_hi = if j > 0 {
        ln_sub(a_m, arms[j - 1].a)
    } else {
        let gap = (a_m - amin) + eta / c;
        if gap.is_finite() {
            ln(gap)
        } else {
            ln_sub(a_m, amin)
        }
    };
    // The floor: there `(c e^t/η)^{1/c} ≤ e^{−700}`, so arm m and its ties
    // weigh below e^{−700}, and `d = e^t ≤ (η/c) e^{−2800}` is below every
    // positive gap `Δ_i ≥ 5·10⁻³²⁴` by far: S is S(κ_m) ≤ 1 to within
    // e^{−700}, and the root is not below it, however small b_m is.
    let t_lo = min(-700.0 * c - ln_c_eta, t_hi - 1.0);
    let t0 = kink_start(h_hi, dh_hi, lb_m + ln_c_eta * inv_c, c).clamp(t_lo, t_hi);
    let near = Near {
        a_ref: a_m,
        anchor: kink,
        s: -1.0,
        t: t0,
    };
    // Newton in x = −t (h decreases in x): `ψ_i = ln(c(Δ_i + d)/η)/c` with
    // `Δ_i = A_i − A_m ≥ 0`, `d = e^t`; `dψ_i/dx = −u_i/c` and `d²ψ_i/dx² =
    // u_i(1 − u_i)/c` with `u_i = d/(Δ_i + d)`, so with `w_i = b_i e^{ψ_i}`,
    // `S = Σ w`, `S₁ = Σ w u` and `S₂ = Σ w u²`: `h = ln S`, `h' = −S₁/(cS)`
    // and `h'' = (S₁/c + (1/c² − 1/c) S₂)/S − h'²`. The powers `e^{ψ_i}` of
    // the last evaluation stay in `pow`, with their sum.
    let (mut pow_stack, mut pow_heap) = ([0.0; STACK], Vec::new());
    let pow = stack_or_heap(&mut pow_stack, &mut pow_heap, active.len(), 0.0);
    let last = std::cell::Cell::new((f64::NAN, 0.0));
    let eval = |x: f64, pow: &mut [f64]| {
        let t = -x;
        let (d, inv_d) = (exp(t), exp(x));
        let (mut s, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (arm, r) in active.iter().zip(pow.iter_mut()) {
            let ln_gap = near.ln_gap(arm.a, t, d).unwrap_or(f64::NEG_INFINITY);
            *r = exp((ln_c_eta + ln_gap) * inv_c);
            let e = arm.b * *r;
            let u = near.share(arm.a, inv_d);
            s += e;
            s1 += e * u;
            s2 += e * u * u;
        }
        last.set((x, s));
        let h1 = -s1 / (c * s);
        (
            ln(s),
            h1,
            (s1 * inv_c + (inv_c * inv_c - inv_c) * s2) / s - h1 * h1,
        )
    };
    let (x, it, termination) = newton(-t_hi, -t_lo, -t0, |x| eval(x, pow));
    if last.get().0.to_bits() != x.to_bits() {
        eval(x, pow);
    }
    let t = -x;
    let d = exp(t);
    out.lambda = kink - d;
    out.iterations += it;
    out.termination = termination;
    out.param = Param::Near(Near { t, ..near });
    // The weights `w_i/S`, and the dual value `λ + η Σ b_i f*_+(y_i)` with
    // `f*_+ = (e^{αψ} − 1)/α = (x^{1/c} x − 1)/α` for `x = c(Δ + d)/η`, and
    // `−1/α` where clamped.
    let sum = last.get().1;
    w.fill(0.0);
    let mut conj = -arms[..j].iter().map(|arm| arm.b).sum::<f64>();
    let c_eta = c / eta;
    for (arm, &r) in active.iter().zip(pow.iter()) {
        w[arm.i] = arm.b * r / sum;
        conj += arm.b * (r * (c_eta * ((arm.a - a_m) + d)) - 1.0);
    }
    out.dual = out.lambda + eta * conj / alpha;
    if !out.dual.is_finite() {
        // x^{1/c} x overflows although g is finite: the terms in logarithms.
        write_ln_base(base, w);
        out.dual = finalize(w, p, out.lambda, None, &|i| {
            near.psi(adv[i], t, d, ln_c_eta, c)
        });
    }
    None
}

/// A start for the solve in `t = ln(κ_m − λ)` below arm m's kink, from h and
/// `H' = dh/d(−λ)` there (`h_m`, `dh_m`) and `ℓ_m = ln b_m + ln(c/η)/c`: near
/// κ_m the other weights move linearly, `S ≈ e^{h_m}(1 + H'e^t)`, while arm
/// m's weight `b_m (c e^t/η)^{1/c} = e^{ℓ_m + t/c}` rises steeply, so the root
/// is close to that of the model `g(t) = e^{h_m}(1 + H'e^t) + e^{ℓ_m + t/c} − 1`.
/// g is convex and increasing: Newton from where arm m alone fills the gap
/// (`g ≥ 0` there) descends monotonically onto the model's root. A start only
/// (the solve is certified by h itself); `t_hi − ln 2`-like fallbacks are the
/// caller's clamp when the model is not finite.
fn kink_start(h_m: f64, dh_m: f64, ell_m: f64, c: f64) -> f64 {
    let s_m = exp(h_m);
    let mut t = c * (ln(-exp_m1(h_m)) - ell_m);
    for _ in 0..KINK_START_STEPS {
        let (lin, own) = (s_m * dh_m * exp(t), exp(ell_m + t / c));
        let step = (s_m + lin + own - 1.0) / (lin + own / c);
        if !step.is_finite() {
            break;
        }
        t -= step;
    }
    t
}

/// `max ln b_i` over the arms with advantage `a` (ln b in `lnb`).
// Exact ties are meant: the arms whose advantage is the maximum itself.
#[allow(clippy::float_cmp)]
fn largest_base_at(lnb: &[f64], adv: &[f64], a: f64) -> f64 {
    lnb.iter()
        .zip(adv)
        .filter(|&(_, &x)| x == a)
        .map(|(&lb, _)| lb)
        .fold(f64::NEG_INFINITY, max)
}

/// The gap mode's solve in `t` over `[t_lo, t_hi]` (`λ = edge + e^t`, h
/// decreasing in t), starting from `near.t`, with ln b in `w`; writes the
/// weights and `out`.
fn solve_near(p: &Problem, near: Near, (t_lo, t_hi): (f64, f64), w: &mut [f64], out: &mut Lambda) {
    let Problem { adv, eta, c, .. } = *p;
    let ln_k_eta = ln(c.abs() / eta);
    let lnb: &[f64] = w;
    let mut last = Last::new(lnb.len());
    let (t, it, termination) = newton(t_lo, t_hi, near.t, |t| {
        let d = exp(t);
        let inv_d = exp(-t);
        let mut lse = Lse::new();
        for ((&lb, &a), l) in lnb.iter().zip(adv).zip(last.ell.iter_mut()) {
            *l = f64::NEG_INFINITY;
            if lb == f64::NEG_INFINITY || near.delta(a) < 0.0 {
                continue; // outside the support, or clamped
            }
            // dψ/dt = u/c and d²ψ/dt² = u(1 − u)/c.
            let u = near.share(a, inv_d);
            *l = lb + near.psi(a, t, d, ln_k_eta, c);
            lse.add(*l, u / c, u * u / (c * c) + u * (1.0 - u) / c);
        }
        let out = lse.finish();
        (last.x, last.h) = (t, out.0);
        out
    });
    let d = exp(t);
    out.lambda = near.anchor + d;
    out.iterations += it;
    out.termination = termination;
    out.param = Param::Near(Near { t, ..near });
    out.dual = finalize(w, p, out.lambda, last.at(t), &|i| {
        near.psi(adv[i], t, d, ln_k_eta, c)
    });
}

#[cfg(test)]
// The platform's functions as independent references.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn newton_reports_its_iteration_cap_and_nan() {
        // A root at 1e-310 of a linear h seen without derivatives: bisection
        // from [-1, 2] needs about 1000 halvings, beyond MAX_ITER.
        let (_, it, t) = newton(-1.0, 2.0, 0.5, |x| {
            ((1e-310 - x) * 1e300, f64::NAN, f64::NAN)
        });
        assert_eq!((it, t), (MAX_ITER, Termination::IterationCap));
        let (_, _, t) = newton(0.0, 1.0, 0.5, |_| (f64::NAN, f64::NAN, f64::NAN));
        assert_eq!(t, Termination::NotFinite);
        let (x, _, t) = newton(0.0, 4.0, 1.0, |x| (2.0 - x, -1.0, 0.0));
        assert_eq!(t, Termination::Converged);
        assert_relative_eq!(x, 2.0, max_relative = 1e-15);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn every_mode_converges_and_says_so() {
        let base = [0.1, 0.2, 0.3, 0.4];
        let adv = [0.3, -1.2, 1.5, 0.1];
        let mut w = [0.0; 4];
        for alpha in [-50.0, -1.0, 0.0, 0.9995, 1.0, 1.5, 2.0, 3.0, 50.0] {
            let l = solve(&base, &adv, alpha, 0.5, &mut w);
            assert_eq!(l.termination, Termination::Converged, "alpha {alpha}");
            assert_relative_eq!(w.iter().sum::<f64>(), 1.0, max_relative = 1e-12);
        }
        // Extreme values take the overflow-safe paths, and still converge.
        let adv = [1e308, -1e308, 0.0, 1e308];
        for alpha in [-100.0, 0.5, 1.0, 1.5, 2.0, 100.0] {
            let l = solve(&base, &adv, alpha, 1e-9, &mut w);
            assert_eq!(l.termination, Termination::Converged, "alpha {alpha}");
            assert!(l.lambda.is_finite());
        }
    }

    /// The dual value stays finite where `(w/b)^α` overflows (α = −100, a weight
    /// 10⁻⁴ of its base gives 10⁴⁰⁰): it equals `E_π[A] − η D_α(π‖b)` (strong
    /// duality), whose dominant part `η b₂ (π₂/b₂)^α/(α(α − 1))` is formed in
    /// logarithms here. Issue 13 found it printed as null.
    #[wasm_bindgen_test(unsupported = test)]
    fn dual_value_is_finite_when_the_conjugate_power_overflows() {
        let base = [0.5, 0.5];
        let mut w = [0.0; 2];
        for (alpha, eta) in [(-100.0, 1e-6), (-50.0, 1e-6), (-100.0, 1e-3)] {
            let adv = [1e308, -1e308];
            let l = solve(&base, &adv, alpha, eta, &mut w);
            assert_eq!(l.termination, Termination::Converged);
            assert!(
                l.dual.is_finite() && l.dual <= 1e308 && l.dual >= 0.0,
                "{l:?}"
            );
            // E_π[A] = 1e308 (π₁ − π₂); the other terms of η D are of order η.
            let mean = 1e308 * (w[0] - w[1]);
            let ln_eta_d = eta.ln() + 0.5f64.ln() + alpha * (w[1] / base[1]).ln()
                - (alpha * (alpha - 1.0)).ln();
            assert_relative_eq!(l.dual, mean - ln_eta_d.exp(), max_relative = 1e-12);
        }
    }

    /// α = 1 on both of its paths against `λ = η ln Σ b e^{A/η}`: the direct
    /// terms, and the logarithms when the heaviest term is below KL_FAST_MIN.
    #[wasm_bindgen_test(unsupported = test)]
    fn kl_closed_form_on_both_paths() {
        let mut w = [0.0; 3];
        let (base, adv, eta) = ([0.2, 0.3, 0.5], [1.0, -2.0, 0.5], 0.7);
        let l = solve(&base, &adv, 1.0, eta, &mut w);
        let z: f64 = (0..3).map(|i| base[i] * (adv[i] / eta).exp()).sum();
        assert_relative_eq!(l.lambda, eta * z.ln(), max_relative = 1e-15);
        for i in 0..3 {
            let want = base[i] * (adv[i] / eta).exp() / z;
            assert_relative_eq!(w[i], want, max_relative = 1e-15);
        }
        // t_0 = 1e-300 is the heaviest term (t_1 = e^-800 underflows): logarithms.
        let mut w = [0.0; 2];
        let l = solve(&[1e-300, 1.0], &[0.0, -800.0], 1.0, 1.0, &mut w);
        let rest = (-800.0 - 1e-300f64.ln()).exp();
        assert_relative_eq!(l.lambda, 1e-300f64.ln() + rest, max_relative = 1e-15);
        assert_relative_eq!(w[1], rest, max_relative = 1e-13);
        assert_eq!(w[0].to_bits(), 1f64.to_bits());
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn split_is_geometric_across_magnitudes() {
        assert_relative_eq!(split(1.0, 1e300), 1e150, max_relative = 1e-15);
        assert_relative_eq!(split(-1e300, -1.0), -1e150, max_relative = 1e-15);
        assert_relative_eq!(split(-1e300, 0.0), -1e150, max_relative = 1e-15);
        assert_relative_eq!(split(-1.0, 3.0), 1.0, max_relative = 1e-15);
        // No overflow in the product of the ends.
        assert_relative_eq!(split(-1e300, -1e200), -1e250, max_relative = 1e-15);
    }

    /// A starting guess changes the iterations, not the root: any guess
    /// (exact, far outside `[min A, max A]` on either side, non-finite) gives
    /// the λ and weights of the unguided solve to the root's tolerance, with
    /// some samples clamped by κ (α > 1).
    #[wasm_bindgen_test(unsupported = test)]
    fn a_starting_guess_gives_the_same_root() {
        let n = 40;
        let base = vec![1.0 / n as f64; n];
        let adv: Vec<f64> = (0..n)
            .map(|i| ((i * 17 % 23) as f64 - 11.0) / 4.0)
            .collect();
        let (mut w0, mut w) = (vec![0.0; n], vec![0.0; n]);
        for alpha in [-1.0, 0.5, 1.5, 3.0, 5.0] {
            let l0 = solve(&base, &adv, alpha, 0.7, &mut w0);
            assert_eq!(l0.termination, Termination::Converged);
            if alpha > 1.0 {
                assert!(w0.contains(&0.0), "alpha {alpha}: none clamped");
            }
            for hint in [l0.lambda, l0.lambda + 1e-3, -1e6, 1e6, f64::NAN] {
                let l = solve_from(&base, &adv, alpha, 0.7, &mut w, Some(hint));
                assert_eq!(
                    l.termination,
                    Termination::Converged,
                    "alpha {alpha} hint {hint}"
                );
                assert_relative_eq!(l.lambda, l0.lambda, epsilon = 1e-12, max_relative = 1e-12);
                for (a, b) in w.iter().zip(&w0) {
                    assert_relative_eq!(*a, *b, epsilon = 1e-13, max_relative = 1e-10);
                }
            }
        }
    }

    /// `Σ b_i (1 + c(A_i − λ)/η)₊^{1/c}` (α > 1) with the platform's `powf`.
    fn weight_sum(base: &[f64], adv: &[f64], alpha: f64, eta: f64, lambda: f64) -> f64 {
        let c = alpha - 1.0;
        base.iter()
            .zip(adv)
            .map(|(&b, &a)| b * (1.0 + c * (a - lambda) / eta).max(0.0).powf(1.0 / c))
            .sum()
    }

    /// The root of [`weight_sum`] = 1 in `[lo, hi]` by 200 bisections.
    fn bisection_root(
        base: &[f64],
        adv: &[f64],
        alpha: f64,
        eta: f64,
        (mut lo, mut hi): (f64, f64),
    ) -> f64 {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if weight_sum(base, adv, alpha, eta, mid) > 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The kink search (Jensen's bound, the early-stopping sum, the exact
    /// probe near `S = 1`) finds the root of `Σ b_i (1 + c(A_i − λ)/η)₊^{1/c} = 1`
    /// given by plain bisection with the platform's `powf`: on the stack (20
    /// arms) and on the heap (100 arms), with tied advantages, and with two
    /// arms (where Jensen's bound is the sum itself).
    #[wasm_bindgen_test(unsupported = test)]
    fn kink_search_finds_the_bisection_root() {
        for (n, alpha) in [(20, 10.0), (100, 10.0), (20, 50.0), (2, 6.0)] {
            let base = vec![1.0 / n as f64; n];
            // Quasi-random advantages in [−2, 2], every fifth tied with its neighbour.
            let adv: Vec<f64> = (0..n)
                .map(|i| {
                    let k = if i % 5 == 4 { i - 1 } else { i };
                    ((k * 37 % 101) as f64 / 25.0) - 2.0
                })
                .collect();
            let mut w = vec![0.0; n];
            let l = solve(&base, &adv, alpha, 0.3, &mut w);
            assert_eq!(l.termination, Termination::Converged, "n {n} alpha {alpha}");
            let want = bisection_root(&base, &adv, alpha, 0.3, (-10.0, 10.0));
            assert_relative_eq!(l.lambda, want, epsilon = 1e-12, max_relative = 1e-12);
            assert!(
                n < 20 || w.contains(&0.0),
                "n {n} alpha {alpha}: none clamped"
            );
            assert_relative_eq!(w.iter().sum::<f64>(), 1.0, max_relative = 1e-14);
            // The weights at that root, away from their kinks (the
            // reference's rounding of λ moves a weight by δλ/(η x) relative),
            // and the dual value against the primal `E_π[A] − η D_α(π‖b)`.
            let c = alpha - 1.0;
            let mut primal = 0.0;
            for i in 0..n {
                let x = 1.0 + c * (adv[i] - want) / 0.3;
                if x > 1e-3 {
                    let wi = base[i] * x.powf(1.0 / c);
                    assert_relative_eq!(w[i], wi, max_relative = 1e-11);
                }
                primal += w[i] * adv[i]
                    - 0.3 * base[i] * ((w[i] / base[i]).powf(alpha) - 1.0) / (alpha * c);
            }
            assert_relative_eq!(l.dual, primal, max_relative = 1e-12);
        }
    }

    /// A root just above a kink whose arm has a tiny base (1e-306): the
    /// bracket's floor must hold the root even where that arm's own weight
    /// is negligible everywhere near it (found in review: λ was 6.43 instead
    /// of 10.02, reported as converged). `D` puts S at arm 1's kink at 0.999.
    #[wasm_bindgen_test(unsupported = test)]
    fn a_tiny_base_at_the_upper_kink_keeps_the_root_in_the_bracket() {
        let (alpha, eta, c) = (10.0, 1.0, 9.0f64);
        // S(κ₁) = 0.3 (c D/η)^{1/c} + 0.3 (2 c D/η)^{1/c} = 0.999.
        let unit = 0.999 / (0.3 * (1.0 + 2f64.powf(1.0 / c)));
        let d = unit.powf(c) * eta / c;
        let base = [0.4, 1e-306, 0.3, 0.3];
        let adv = [0.0, 10.0, 10.0 + d, 10.0 + 2.0 * d];
        let mut w = [0.0; 4];
        let l = solve(&base, &adv, alpha, eta, &mut w);
        assert_eq!(l.termination, Termination::Converged);
        let want = bisection_root(&base, &adv, alpha, eta, (0.0, 30.0));
        assert_relative_eq!(l.lambda, want, max_relative = 1e-12);
        assert_relative_eq!(
            weight_sum(&base, &adv, alpha, eta, l.lambda),
            1.0,
            max_relative = 1e-12
        );
    }

    /// Where the kink mode's power `x^{1/c}·x` of the dual value overflows
    /// (advantages ±1e308 at η = 1e-9) the terms are taken in logarithms: the
    /// value is finite, in `[E_b[A], max A]`, and equals the primal `E_π[A] −
    /// η D_α(π‖b)` with `D_α = (Σ π^α b^{1−α} − 1)/(α(α − 1))` summed in
    /// logarithms.
    #[wasm_bindgen_test(unsupported = test)]
    fn kink_mode_dual_value_survives_an_overflowing_power() {
        let (base, adv) = ([0.3, 0.3, 0.4], [1e308, 0.0, -1e308]);
        let mut w = [0.0; 3];
        for (alpha, eta) in [(1000.0, 1e-9), (1000.0, 1.0), (100.0, 1.0)] {
            let l = solve(&base, &adv, alpha, eta, &mut w);
            assert_eq!(
                l.termination,
                Termination::Converged,
                "alpha {alpha} eta {eta}"
            );
            let mean_b: f64 = base.iter().zip(&adv).map(|(b, a)| b * a).sum();
            assert!(
                l.dual.is_finite() && l.dual >= mean_b && l.dual <= 1e308,
                "{l:?}"
            );
            let terms: Vec<f64> = (0..3)
                .filter(|&i| w[i] > 0.0)
                .map(|i| alpha * w[i].ln() + (1.0 - alpha) * base[i].ln())
                .collect();
            let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let ln_sum = top + terms.iter().map(|t| (t - top).exp()).sum::<f64>().ln();
            let eta_d = (eta.ln() + ln_sum - (alpha * (alpha - 1.0)).ln()).exp();
            let mean_pi: f64 = w.iter().zip(&adv).map(|(p, a)| p * a).sum();
            assert_relative_eq!(l.dual, mean_pi - eta_d, max_relative = 1e-12);
        }
    }
}
