//! The α-divergence family (paper eq. 3 and Appendix A).
//!
//! `f_α(x) = ((x^α − 1) − α(x − 1)) / (α(α − 1))`, its derivatives, its convex
//! conjugate `f_α*` and `f_α*'`, and `D_α(p‖q) = Σ q f_α(p/q)`.
//!
//! Every formula is written through the two helpers `expm1_over` and
//! `log1p_over`, so that α passes through 0 and 1 continuously instead of
//! jumping to a special case: `x^α − 1 = α·expm1_over(ln x, α)` and
//! `(1 + (α−1)y)^{1/(α−1)} = exp(log1p_over(y, α − 1))`.
//!
//! The conjugates are the clamped forms (the κ ≥ 0 multipliers of paper §3): for α > 1 the weight
//! `f*'` is 0 below the kink `y = −1/(α−1)` and `f*` is the constant `−1/α`
//! there (that is the true conjugate of `f_α` on `x ≥ 0`); for α ≤ 1 both are
//! `+∞` outside the domain `y(1 − α) < 1`.
//!
//! Public: the formulas themselves (`f`, its two derivatives, the conjugate
//! and its derivatives, the domain test) for tests and callers that check the
//! closed forms, and [`divergence`], which validates its input.

#![deny(clippy::float_cmp)]

use crate::core::error::{check_distribution, check_same_len, Error};
use crate::core::ranges;
use crate::numerics::fastmath;

/// `(e^{c t} − 1)/c`, equal to `t` at `c = 0` and accurate for small `c`.
#[inline]
pub(crate) fn expm1_over(t: f64, c: f64) -> f64 {
    if c == 0.0 {
        t
    } else {
        fastmath::exp_m1(c * t) / c
    }
}

/// `ln(1 + c y)/c`, equal to `y` at `c = 0`; when `1 + cy ≤ 0` it is `−∞` for
/// `c > 0` (a clamped weight) and `+∞` for `c < 0` (outside the domain). When
/// `c y` overflows (to `+∞`), `ln(1 + c y) = ln|c| + ln|y|` to within 10⁻³⁰⁸.
#[inline]
pub(crate) fn log1p_over(y: f64, c: f64) -> f64 {
    if c == 0.0 {
        y
    } else {
        let z = c * y;
        if z <= -1.0 {
            // ln of a non-positive base: the weight is 0 (c > 0) or unbounded (c < 0).
            if c > 0.0 {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        } else if z.is_finite() {
            fastmath::ln_1p(z) / c
        } else {
            (fastmath::ln(c.abs()) + fastmath::ln(y.abs())) / c
        }
    }
}

/// The generator `f_α(x)` for `x ≥ 0`.
///
/// `f_α(0) = 1/α` for α > 0 and `+∞` for α ≤ 0. Uses
/// `f = (expm1_over(ln x, α) − (x−1))/(α−1)` near α = 0 and
/// `f = (x·expm1_over(ln x, α−1) − (x−1))/α` elsewhere, both exact rewrites.
///
/// # Examples
/// ```
/// let kl = eppo::core::divergence::f(1.0, 2.0);
/// assert!((kl - (2.0 * 2f64.ln() - 1.0)).abs() < 1e-15);
/// ```
pub fn f(alpha: f64, x: f64) -> f64 {
    if x == 0.0 {
        return if alpha > 0.0 {
            1.0 / alpha
        } else {
            f64::INFINITY
        };
    }
    let l = fastmath::ln(x);
    if alpha.abs() < 0.5 {
        (expm1_over(l, alpha) - (x - 1.0)) / (alpha - 1.0)
    } else {
        (x * expm1_over(l, alpha - 1.0) - (x - 1.0)) / alpha
    }
}

/// `f_α'(x) = (x^{α−1} − 1)/(α − 1)`, the α-logarithm (`ln x` at α = 1).
pub fn f_prime(alpha: f64, x: f64) -> f64 {
    if x == 0.0 {
        return if alpha > 1.0 {
            -1.0 / (alpha - 1.0)
        } else {
            f64::NEG_INFINITY
        };
    }
    expm1_over(fastmath::ln(x), alpha - 1.0)
}

/// `f_α''(x) = x^{α−2}`.
pub fn f_second(alpha: f64, x: f64) -> f64 {
    fastmath::exp((alpha - 2.0) * fastmath::ln(x))
}

/// Whether `y` lies in the domain `y(1 − α) < 1` of the unclamped conjugate.
pub fn in_conj_domain(alpha: f64, y: f64) -> bool {
    y * (1.0 - alpha) < 1.0
}

/// The clamped conjugate derivative `f*'_+(y) = max(0, 1 + (α−1)y)^{1/(α−1)}`
/// (`e^y` at α = 1, `1/(1 − y)` at α = 0); `+∞` outside the domain for α ≤ 1.
pub fn conj_prime(alpha: f64, y: f64) -> f64 {
    fastmath::exp(log1p_over(y, alpha - 1.0))
}

/// The clamped conjugate `f*_+(y) = ((f*'_+(y))^α − 1)/α`
/// (`e^y − 1` at α = 1, `−ln(1 − y)` at α = 0, `−1/α` below the kink for α > 1).
pub fn conj(alpha: f64, y: f64) -> f64 {
    if alpha <= 1.0 && !in_conj_domain(alpha, y) {
        return f64::INFINITY;
    }
    expm1_over(log1p_over(y, alpha - 1.0), alpha)
}

/// `f*''(y) = (1 + (α−1)y)^{(2−α)/(α−1)} = f*'(y)/(1 + (α−1)y)`; 0 where clamped.
pub fn conj_second(alpha: f64, y: f64) -> f64 {
    let base = 1.0 + (alpha - 1.0) * y;
    if base <= 0.0 {
        if alpha > 1.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        conj_prime(alpha, y) / base
    }
}

/// `lim_{x→∞} f_α(x)/x`: the cost of mass where `q = 0`
/// (`1/(1 − α)` for α < 1, `+∞` otherwise).
fn slope_at_infinity(alpha: f64) -> f64 {
    if alpha < 1.0 {
        1.0 / (1.0 - alpha)
    } else {
        f64::INFINITY
    }
}

/// One term `q f_α(p/q)` (always ≥ 0, as `f_α ≥ 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Term {
    /// A finite value.
    Finite(f64),
    /// A finite value beyond `f64::MAX`, given by its natural logarithm.
    Ln(f64),
    /// A true infinity (mass where the other distribution has none).
    Infinite,
}

/// `q f_α(p/q)` with the limits `0·f(0/0) = 0` and `0·f(p/0) = p·lim f(x)/x`.
///
/// The ordinary form `q·f(p/q)` is kept where it is finite. Where it is not
/// (`f(p/q)` or `p/q` overflows although `q f(p/q)` need not), the factor q is
/// taken inside with `L = ln p − ln q`:
/// `q f = (p·expm1_over(L, α−1) − (p − q))/α` (or, for |α| < ½,
/// `(q·expm1_over(L, α) − (p − q))/(α − 1)`), and if that still overflows, the
/// power term alone, whose logarithm is `α ln p + (1 − α) ln q − ln(α(α − 1))`
/// (the others are below `(|α| + 1)/|α(α−1)|`, nothing beside 10³⁰⁸).
fn term(alpha: f64, p: f64, q: f64) -> Term {
    if q > 0.0 {
        let v = q * f(alpha, p / q);
        if v.is_finite() {
            return Term::Finite(v);
        }
        if p == 0.0 {
            // f(0) = +∞ for α ≤ 0: q puts mass where p has none.
            return Term::Infinite;
        }
        let l = fastmath::ln(p) - fastmath::ln(q);
        let v = if alpha.abs() < 0.5 {
            (q * expm1_over(l, alpha) - (p - q)) / (alpha - 1.0)
        } else {
            (p * expm1_over(l, alpha - 1.0) - (p - q)) / alpha
        };
        if v.is_finite() {
            Term::Finite(v)
        } else {
            Term::Ln(
                alpha * fastmath::ln(p) + (1.0 - alpha) * fastmath::ln(q)
                    - fastmath::ln(alpha * (alpha - 1.0)),
            )
        }
    } else if p > 0.0 {
        let s = slope_at_infinity(alpha);
        if s.is_finite() {
            Term::Finite(p * s)
        } else {
            Term::Infinite
        }
    } else {
        Term::Finite(0.0)
    }
}

/// A divergence: finite, finite but beyond `f64::MAX` (as its logarithm), or
/// truly infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sum {
    Finite(f64),
    Overflow { ln: f64 },
    Infinite,
}

/// `Σ_i q_i f_α(p_i/q_i)`, summed in logarithms when a term or the sum
/// overflows (all terms are non-negative).
fn sum(alpha: f64, p: &[f64], q: &[f64]) -> Sum {
    let terms = || p.iter().zip(q).map(|(&pi, &qi)| term(alpha, pi, qi));
    let mut plain = 0.0;
    for t in terms() {
        match t {
            Term::Finite(v) => plain += v,
            Term::Ln(_) => plain = f64::INFINITY,
            Term::Infinite => return Sum::Infinite,
        }
    }
    if plain.is_finite() {
        return Sum::Finite(plain);
    }
    let ln = |t: Term| match t {
        Term::Finite(v) => fastmath::ln(v),
        Term::Ln(l) => l,
        Term::Infinite => f64::INFINITY,
    };
    let m = terms().map(ln).fold(f64::NEG_INFINITY, f64::max);
    let ln_sum = m + fastmath::ln(terms().map(|t| fastmath::exp(ln(t) - m)).sum::<f64>());
    let v = fastmath::exp(ln_sum);
    if v.is_finite() {
        Sum::Finite(v)
    } else {
        Sum::Overflow { ln: ln_sum }
    }
}

/// `Σ_i q_i f_α(p_i/q_i)` without validation, with the limits `0·f(0/0) = 0`
/// and `0·f(p/0) = p·lim f(x)/x`. Inputs may be unnormalised. A finite value
/// beyond `f64::MAX` is returned as `+∞` here (crate-internal; the public
/// [`divergence`] reports it as [`Error::Overflow`]).
pub(crate) fn divergence_unchecked(alpha: f64, p: &[f64], q: &[f64]) -> f64 {
    match sum(alpha, p, q) {
        Sum::Finite(v) => v,
        Sum::Overflow { .. } | Sum::Infinite => f64::INFINITY,
    }
}

/// The α-divergence `D_α(p‖q) = Σ q f_α(p/q)` between two distributions.
///
/// `+∞` means a true infinity: p puts mass where q has none and α ≥ 1, or q
/// puts mass where p has none and α ≤ 0. A finite divergence is returned as
/// such however large (`D₂([1, 0]‖[10⁻²⁰⁰, 1]) = 5·10¹⁹⁹`, found in
/// logarithms where `f(p/q)` overflows).
///
/// # Errors
/// α outside [`ranges::ALPHA`]; p or q empty, of different lengths,
/// or not a probability distribution; [`Error::Overflow`] when the divergence
/// is finite but exceeds `f64::MAX` (the error carries its natural logarithm).
///
/// # Examples
/// ```
/// let d = eppo::core::divergence::divergence(2.0, &[0.5, 0.5], &[0.25, 0.75]).unwrap();
/// assert!((d - 0.5 * (0.25 * 1.0 + 0.75 * (1.0f64 / 3.0).powi(2))).abs() < 1e-15);
/// ```
pub fn divergence(alpha: f64, p: &[f64], q: &[f64]) -> Result<f64, Error> {
    ranges::ALPHA.check(alpha)?;
    check_pair(p, q)?;
    divergence_of_checked(alpha, p, q)
}

/// `p` and `q` distributions of the same length.
pub(crate) fn check_pair(p: &[f64], q: &[f64]) -> Result<(), Error> {
    check_distribution("p", p)?;
    check_distribution("q", q)?;
    check_same_len("p", p, "q", q)
}

/// [`divergence`] of inputs already checked.
pub(crate) fn divergence_of_checked(alpha: f64, p: &[f64], q: &[f64]) -> Result<f64, Error> {
    match sum(alpha, p, q) {
        Sum::Finite(v) => Ok(v),
        Sum::Infinite => Ok(f64::INFINITY),
        Sum::Overflow { ln } => Err(Error::Overflow {
            quantity: "the divergence",
            ln_value: ln,
        }),
    }
}

#[cfg(test)]
// The platform's functions as independent references.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn helpers_are_continuous_at_zero() {
        // Exactly t at c = 0 (the same bits, not a rounding of it).
        assert_eq!(expm1_over(0.3, 0.0).to_bits(), 0.3f64.to_bits());
        assert_abs_diff_eq!(expm1_over(0.3, 1e-12), 0.3, epsilon = 1e-12);
        assert_abs_diff_eq!(log1p_over(0.3, -1e-12), 0.3, epsilon = 1e-12);
        assert!(log1p_over(-2.0, 1.0).is_infinite() && log1p_over(-2.0, 1.0) < 0.0);
        assert!(log1p_over(2.0, -1.0).is_infinite() && log1p_over(2.0, -1.0) > 0.0);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn log1p_over_survives_an_overflowing_base() {
        // c y = -101 * -1e307 overflows; ln(1 + c y) = ln 101 + ln 1e307.
        let v = log1p_over(-1e307, -101.0);
        assert_relative_eq!(
            v,
            (101f64.ln() + 1e307f64.ln()) / -101.0,
            max_relative = 1e-15
        );
        // f*'(y) there is about 8.6e-4, not 0.
        assert!(conj_prime(-100.0, -1e307) > 1e-4);
    }
}
