//! The closed forms: α = 1 (`λ = η ln Σ b e^{A/η}`) and α = 2 (piecewise
//! linear weights, exact by sorting), renormalised afterwards.

use super::*;

/// The smallest heaviest term `b_j e^{e_j}` of the α = 1 fast path: above it
/// every term that is subnormal weighs below 2⁻¹⁵⁰ of the sum.
pub(super) const KL_FAST_MIN: f64 = 1e-250;

/// α = 1: `λ = η ln Σ b e^{A/η} = max A + η ln Σ b e^{e_i}` with
/// `e_i = (A_i − max A)/η ≤ 0` (log-sum-exp), `w = softmax(ln b + e)`.
///
/// The terms `t_i = b_i e^{e_i} ≤ b_i` cannot overflow, so they are formed
/// directly, one `exp` per arm and no logarithm; with `t_j` the largest,
/// `w_i = (t_i/t_j)/(1 + rest)` and `μ = ln t_j + ln1p(rest)`,
/// `rest = Σ_{i≠j} t_i/t_j` (so that ln Σ keeps its digits when rest is
/// tiny). Only when `t_j < KL_FAST_MIN` (a base or every weight far out in
/// the tail) are the terms taken in logarithms, `ℓ_i = ln b_i + e_i`.
pub(super) fn closed_form_kl(
    base: &[f64],
    adv: &[f64],
    amax: f64,
    eta: f64,
    w: &mut [f64],
    out: &mut Lambda,
) {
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
pub(super) fn share_of_top(w: &mut [f64], top: usize, term: impl Fn(f64) -> f64) -> f64 {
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
pub(super) fn kl_result(amax: f64, eta: f64, mu: f64, out: &mut Lambda) {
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
pub(super) fn sort_keyed(pairs: &mut [(f64, usize)]) {
    pairs.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
}

/// The first `n` entries of `stack` for `n ≤ STACK`, else `heap` resized to
/// `n` (with `fill`); the caller writes every entry.
pub(super) fn stack_or_heap<'a, T: Copy>(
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
pub(super) fn pearson(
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
