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
//! machine precision. Two parametrisations, chosen by `c = α − 1`:
//!
//! * `c ≥ −10⁻³` (α near 1 and above): the unknown is λ itself and
//!   `ln w_i = ln b_i + ln1p(c y_i)/c` with `y_i = (A_i − λ)/η`;
//! * `c < −10⁻³`: λ may sit closer to the domain edge `λ_e = max A − η/(1−α)`
//!   than its own float spacing (DESIGN.md, "a trap seen in practice"), so the
//!   unknown is `t = ln(λ − λ_e)` and each base is formed without cancellation as
//!   `1 + c y_i = (1−α)(max A − A_i + e^t)/η`.
//!
//! α = 1 (`λ = η ln Σ b e^{A/η}`) and α = 2 (piecewise linear: exact by
//! sorting) use closed forms.

use crate::divergence::{expm1_over, log1p_over};

/// Above this `c = α − 1` (α > 5) the weights `b^{1/c}` are so steep at the
/// clamping kinks that the kinks are bracketed first and the root solved in
/// the distance to the upper one; below it Halley on λ is faster.
const KINK_MODE_C: f64 = 4.0;
/// Below this `c = α − 1` the gap parametrisation is used.
const GAP_MODE_C: f64 = -1e-3;
/// Stop when `|ln Σ w| ≤ ROOT_TOL` (a few ulps of the sum; the weights are
/// normalised exactly afterwards).
const ROOT_TOL: f64 = 1e-14;
/// Newton steps plus bisections before giving up (bisection alone halves a
/// bracket of width 10⁴ to 10⁻¹⁶ relative in well under 100 steps).
const MAX_ITER: u32 = 120;
/// The smallest base `1 + c y` used when forming a curvature `1/(1 + c y)`.
const MIN_BASE: f64 = 1e-200;

/// The solved multiplier, and what is needed to evaluate the weights' curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lambda {
    /// λ itself.
    pub lambda: f64,
    /// The dual value `g(λ) = η Σ b_i f*_+((A_i − λ)/η) + λ`.
    pub dual: f64,
    /// Newton steps and bisections taken (0 for a closed form).
    pub iterations: u32,
    c: f64,
    eta: f64,
    /// The distance parametrisation, when it was used.
    near: Option<Near>,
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
}

impl Lambda {
    /// `1/(1 + c y)` at advantage `a`: the factor with `f*'' = f*'/(1 + c y)`.
    /// 0 where the weight is clamped.
    pub fn inv_base(&self, a: f64) -> f64 {
        let base = match self.near {
            Some(n) => self.c.abs() * (n.delta(a) + n.t.exp()) / self.eta,
            None => 1.0 + self.c * (a - self.lambda) / self.eta,
        };
        if base <= 0.0 {
            0.0
        } else {
            1.0 / base.max(MIN_BASE)
        }
    }
}

/// Solves for λ and writes the normalised new weights into `w` (same length as
/// `base`). Entries with `base_i = 0` get weight 0.
///
/// The caller guarantees finite `adv`, `base_i ≥ 0` with `Σ base = 1` and a
/// non-empty support, α and η finite with η > 0.
pub fn solve(base: &[f64], adv: &[f64], alpha: f64, eta: f64, w: &mut [f64]) -> Lambda {
    debug_assert_eq!(base.len(), adv.len());
    debug_assert_eq!(base.len(), w.len());
    let c = alpha - 1.0;
    let (mut amin, mut amax, mut mean) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for (&b, &a) in base.iter().zip(adv) {
        if b > 0.0 {
            amin = amin.min(a);
            amax = amax.max(a);
            mean += b * a;
        }
    }
    let mut out = Lambda {
        lambda: amax,
        dual: amax,
        iterations: 0,
        c,
        eta,
        near: None,
    };
    // All advantages equal: nothing moves.
    if amax <= amin {
        w.copy_from_slice(base);
        return out;
    }
    if c == 0.0 {
        closed_form_kl(base, adv, eta, w, &mut out);
        return out;
    }
    if c == 1.0 {
        pearson(base, adv, eta, w, &mut out);
        return out;
    }
    // ln b_i, kept in w while iterating.
    for (wi, &b) in w.iter_mut().zip(base) {
        *wi = if b > 0.0 { b.ln() } else { f64::NEG_INFINITY };
    }
    let p = Problem {
        base,
        adv,
        alpha,
        eta,
        c,
        amin,
        amax,
        mean,
    };
    if c < GAP_MODE_C {
        solve_gap(&p, w, &mut out);
    } else {
        solve_direct(&p, w, &mut out);
    }
    out
}

/// α = 1: `λ = η ln Σ b e^{A/η}` (log-sum-exp), `w = softmax(ln b + A/η)`.
fn closed_form_kl(base: &[f64], adv: &[f64], eta: f64, w: &mut [f64], out: &mut Lambda) {
    let mut m = f64::NEG_INFINITY;
    for ((wi, &b), &a) in w.iter_mut().zip(base).zip(adv) {
        *wi = if b > 0.0 {
            b.ln() + a / eta
        } else {
            f64::NEG_INFINITY
        };
        m = m.max(*wi);
    }
    let mut s = 0.0;
    for wi in w.iter_mut() {
        *wi = (*wi - m).exp();
        s += *wi;
    }
    for wi in w.iter_mut() {
        *wi /= s;
    }
    out.lambda = eta * (m + s.ln());
    out.dual = out.lambda;
}

/// α = 2: `Σ b_i max(0, 1 + (A_i − λ)/η) = 1` is piecewise linear in λ, so it
/// is solved exactly: with the arms sorted by advantage, the active set is the
/// largest prefix S whose `λ_S = (η(B_S − 1) + M_S)/B_S` (`B_S = Σ_S b`,
/// `M_S = Σ_S b A`) keeps every member's weight positive (`λ = E_b[A]` when
/// nothing clamps).
fn pearson(base: &[f64], adv: &[f64], eta: f64, w: &mut [f64], out: &mut Lambda) {
    let mut order: Vec<usize> = (0..base.len()).filter(|&i| base[i] > 0.0).collect();
    order.sort_by(|&i, &j| adv[j].total_cmp(&adv[i]));
    let (mut b, mut m) = (0.0, 0.0);
    let mut lambda = adv[order[0]];
    for (k, &i) in order.iter().enumerate() {
        b += base[i];
        m += base[i] * adv[i];
        lambda = (eta * (b - 1.0) + m) / b;
        if order
            .get(k + 1)
            .is_none_or(|&next| adv[next] - lambda <= -eta)
        {
            break;
        }
    }
    let mut dual = 0.0;
    for ((wi, &bi), &a) in w.iter_mut().zip(base).zip(adv) {
        let g = (1.0 + (a - lambda) / eta).max(0.0);
        *wi = if bi > 0.0 { bi * g } else { 0.0 };
        dual += bi * 0.5 * (g * g - 1.0);
    }
    out.lambda = lambda;
    out.dual = eta * dual + lambda;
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
            let r = (self.m - l).exp();
            self.s = self.s * r + 1.0;
            self.d1 = self.d1 * r + d1;
            self.d2 = self.d2 * r + d2;
            self.m = l;
        } else {
            let e = (l - self.m).exp();
            self.s += e;
            self.d1 += e * d1;
            self.d2 += e * d2;
        }
    }
    /// `(H, H', H'')`.
    fn finish(&self) -> (f64, f64, f64) {
        let d1 = self.d1 / self.s;
        (self.m + self.s.ln(), d1, self.d2 / self.s - d1 * d1)
    }
}

/// Safeguarded Halley iteration on a decreasing `h(x)` bracketed by
/// `[lo, hi]`: the step `−2hh'/(2h'² − hh'')` (cubic convergence), Newton's
/// `−h/h'` where that denominator is not positive, and bisection whenever a
/// step would leave the bracket or the last step did not halve `|h|`. `eval` returns `(h, h', h'')`; `h = +∞` means
/// "x is too small".
fn newton(
    mut lo: f64,
    mut hi: f64,
    mut x: f64,
    mut eval: impl FnMut(f64) -> (f64, f64, f64),
) -> (f64, u32) {
    let mut it = 0;
    let mut last = f64::INFINITY;
    while it < MAX_ITER {
        it += 1;
        let (h, dh, d2h) = eval(x);
        if h.abs() <= ROOT_TOL {
            break;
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
        // A step below the float spacing of x: x is the root to machine precision
        // (checked before the bracket, which may end at x itself).
        if (step - x).abs() <= 2.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        x = if !stalled && step.is_finite() && step > lo && step < hi {
            step
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 2.0 * f64::EPSILON * lo.abs().max(hi.abs()) {
            break;
        }
    }
    (x, it)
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
        (self.x == x).then_some((&self.ell[..], self.h))
    }
}

/// Writes `w_i = exp(ℓ_i − H)` (ln b in `w` on entry) and returns
/// `Σ b_i f*_+(y_i) = Σ b_i expm1_over(ψ_i, α)`; ℓ and H come from `known`
/// or are recomputed with `psi`.
fn finalize(
    w: &mut [f64],
    p: &Problem,
    known: Option<(&[f64], f64)>,
    psi: impl Fn(usize) -> f64,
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
        *wi = (l - h).exp();
        conj_sum += p.base[i] * expm1_over(l - lb, p.alpha);
    }
    conj_sum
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
    /// `E_b[A]`.
    mean: f64,
}

fn solve_direct(p: &Problem, w: &mut [f64], out: &mut Lambda) {
    let Problem {
        adv,
        eta,
        c,
        amin,
        amax,
        mean,
        ..
    } = *p;
    let lnb: &[f64] = w;
    let mut last = Last::new(lnb.len());
    let h = |lam: f64| {
        let mut lse = Lse::new();
        last.x = f64::NAN;
        for ((&lb, &a), l) in lnb.iter().zip(adv).zip(last.ell.iter_mut()) {
            *l = f64::NEG_INFINITY;
            if lb == f64::NEG_INFINITY {
                continue; // outside the support
            }
            let z = c * (a - lam) / eta;
            if z <= -1.0 {
                if c < 0.0 {
                    // Below the domain edge: the root lies above.
                    return (f64::INFINITY, f64::NAN, f64::NAN);
                }
                continue; // clamped: weight 0
            }
            // ℓ' = −r/η and ℓ'' + ℓ'² = (1 − c) r²/η² with r = 1/(1 + cy).
            let r = 1.0 / (1.0 + z);
            *l = lb + z.ln_1p() / c;
            lse.add(*l, -r / eta, (1.0 - c) * r * r / (eta * eta));
        }
        let out = lse.finish();
        (last.x, last.h) = (lam, out.0);
        out
    };
    let (mut lo, mut hi) = (amin, amax);
    if c > KINK_MODE_C {
        // h is smooth between the kinks κ_i = A_i + η/c where arms clamp:
        // bisect over the kinks for the pair around the root, then solve in
        // the distance to the upper kink, where h is steep (b^{1/c} at b → 0).
        let mut kinks: Vec<(f64, f64)> = lnb
            .iter()
            .zip(adv)
            .filter(|&(&lb, _)| lb > f64::NEG_INFINITY)
            .map(|(_, &a)| (a + eta / c, a))
            .filter(|&(k, _)| k > lo && k < hi)
            .collect();
        kinks.sort_by(|x, y| x.0.total_cmp(&y.0));
        // h at arm m's kink, with m and every arm below it clamped exactly
        // (evaluating h at the rounded kink could leave m a weight b^{1/c} > 0).
        let ln_c_eta = (c / eta).ln();
        let h_at_kink = |a_m: f64| {
            let mut lse = Lse::new();
            for (&lb, &a) in lnb.iter().zip(adv) {
                if lb > f64::NEG_INFINITY && a > a_m {
                    lse.add(lb + (ln_c_eta + (a - a_m).ln()) / c, 0.0, 0.0);
                }
            }
            lse.finish().0
        };
        let (mut i, mut j) = (0, kinks.len());
        let mut upper = None;
        while i < j {
            let m = (i + j) / 2;
            out.iterations += 1;
            if h_at_kink(kinks[m].1) > 0.0 {
                lo = kinks[m].0;
                i = m + 1;
            } else {
                hi = kinks[m].0;
                upper = Some(kinks[m]);
                j = m;
            }
        }
        if let Some((kink, a_m)) = upper {
            let lb_m = largest_base_at(lnb, adv, a_m);
            let t_hi = (kink - lo).ln();
            let t_lo = (c * (-700.0 - lb_m) - (c / eta).ln()).min(t_hi - 1.0);
            // Start halfway between the kinks, where h has its ordinary scale.
            let t0 = t_hi - std::f64::consts::LN_2;
            let near = Near {
                a_ref: a_m,
                anchor: kink,
                s: -1.0,
                t: t0,
            };
            solve_near(p, near, (t_lo, t_hi), w, out);
            return;
        }
    }
    let (lambda, it) = newton(lo, hi, mean.clamp(lo, hi), h);
    out.lambda = lambda;
    out.iterations += it;
    let conj_sum = finalize(w, p, last.at(lambda), |i| {
        log1p_over((adv[i] - lambda) / eta, c)
    });
    out.dual = eta * conj_sum + lambda;
}

fn solve_gap(p: &Problem, w: &mut [f64], out: &mut Lambda) {
    let Problem {
        adv,
        eta,
        c,
        amin,
        amax,
        mean,
        ..
    } = *p;
    let k = -c; // 1 − α > 0
    let edge = amax - eta / k;
    // The largest-advantage arm with the largest base bounds t from below:
    // there ℓ ≥ 1, so h > 0.
    let lb_max = largest_base_at(w, adv, amax);
    let t_hi = (eta / k).ln();
    let t_floor = c * (1.0 - lb_max) - (k / eta).ln() - 1.0;
    let t_lo = if amin > edge {
        (amin - edge).ln().max(t_floor)
    } else {
        t_floor
    }
    .min(t_hi);
    let t0 = if mean > edge {
        (mean - edge).ln().clamp(t_lo, t_hi)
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

/// `max ln b_i` over the arms with advantage `a` (ln b in `lnb`).
fn largest_base_at(lnb: &[f64], adv: &[f64], a: f64) -> f64 {
    lnb.iter()
        .zip(adv)
        .filter(|&(_, &x)| x == a)
        .map(|(&lb, _)| lb)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Solves in `x = s·t` (so that h decreases in x) over `t ∈ [t_lo, t_hi]`,
/// starting from `near.t`, with ln b in `w`; writes the weights and `out`.
fn solve_near(p: &Problem, near: Near, (t_lo, t_hi): (f64, f64), w: &mut [f64], out: &mut Lambda) {
    let Problem { adv, eta, c, .. } = *p;
    let ln_k_eta = (c.abs() / eta).ln();
    let s = near.s;
    // ψ_i = ln(1 + c y_i)/c = (ln(|c|/η) + ln(Δ_i + d))/c, d = e^t; −∞ if clamped.
    let psi = move |a: f64, t: f64, d: f64| {
        let delta = near.delta(a);
        let ln = if delta == 0.0 {
            t
        } else if delta > 0.0 {
            (delta + d).ln()
        } else {
            return f64::NEG_INFINITY;
        };
        (ln_k_eta + ln) / c
    };
    let lnb: &[f64] = w;
    let mut last = Last::new(lnb.len());
    let (lo, hi) = if s > 0.0 {
        (t_lo, t_hi)
    } else {
        (-t_hi, -t_lo)
    };
    let (x, it) = newton(lo, hi, s * near.t, |x| {
        let t = s * x;
        let d = t.exp();
        let inv_d = (-t).exp();
        let mut lse = Lse::new();
        for ((&lb, &a), l) in lnb.iter().zip(adv).zip(last.ell.iter_mut()) {
            *l = f64::NEG_INFINITY;
            if lb == f64::NEG_INFINITY || near.delta(a) < 0.0 {
                continue; // outside the support, or clamped
            }
            // dψ/dx = s·u/c and d²ψ/dx² = u(1 − u)/c with u = 1/(1 + Δ_i/d).
            let u = 1.0 / (1.0 + near.delta(a) * inv_d);
            *l = lb + psi(a, t, d);
            lse.add(*l, s * u / c, u * u / (c * c) + u * (1.0 - u) / c);
        }
        let out = lse.finish();
        (last.x, last.h) = (x, out.0);
        out
    });
    let t = s * x;
    let d = t.exp();
    out.lambda = near.anchor + s * d;
    out.iterations += it;
    out.near = Some(Near { t, ..near });
    let conj_sum = finalize(w, p, last.at(x), |i| psi(adv[i], t, d));
    out.dual = eta * conj_sum + out.lambda;
}
