//! The safeguarded Newton/Halley iteration on `H = ln Σ w` that every
//! parametrisation shares, with its bisection fallback and final polish.

use super::*;

/// Online log-sum-exp of `ℓ_i` with the first two derivatives of
/// `H = ln Σ e^{ℓ_i}`: given `ℓ_i'` and `ℓ_i'' + ℓ_i'²` per term,
/// `H' = Σ softmax·ℓ'` and `H'' = Σ softmax·(ℓ'' + ℓ'²) − H'²`.
pub(super) struct Lse {
    pub(super) m: f64,
    pub(super) s: f64,
    pub(super) d1: f64,
    pub(super) d2: f64,
}

impl Lse {
    pub(super) fn new() -> Self {
        Lse {
            m: f64::NEG_INFINITY,
            s: 0.0,
            d1: 0.0,
            d2: 0.0,
        }
    }
    /// Adds `e^l` (with `l` not NaN; `−∞` adds nothing).
    #[inline]
    pub(super) fn add(&mut self, l: f64, d1: f64, d2: f64) {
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
    pub(super) fn finish(&self) -> (f64, f64, f64) {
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
pub(super) fn newton(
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
pub(super) fn split(lo: f64, hi: f64) -> f64 {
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
pub(super) struct Last {
    pub(super) x: f64,
    pub(super) h: f64,
    pub(super) ell: Vec<f64>,
}

impl Last {
    pub(super) fn new(n: usize) -> Last {
        Last {
            x: f64::NAN,
            h: f64::NAN,
            ell: vec![f64::NEG_INFINITY; n],
        }
    }
    /// `(ℓ, H)` if the last evaluation was at `x`.
    pub(super) fn at(&self, x: f64) -> Option<(&[f64], f64)> {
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
pub(super) fn finalize(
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
