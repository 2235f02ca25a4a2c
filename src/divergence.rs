//! The α-divergence family (paper eq. 3 and Appendix A).
//!
//! `f_α(x) = ((x^α − 1) − α(x − 1)) / (α(α − 1))`, its derivatives, its convex
//! conjugate `f_α*` and `f_α*'`, and `D_α(p‖q) = Σ q f_α(p/q)`.
//!
//! Every formula is written through the two helpers [`expm1_over`] and
//! [`log1p_over`], so that α passes through 0 and 1 continuously instead of
//! jumping to a special case: `x^α − 1 = α·expm1_over(ln x, α)` and
//! `(1 + (α−1)y)^{1/(α−1)} = exp(log1p_over(y, α − 1))`.
//!
//! The conjugates are the clamped forms of DESIGN.md: for α > 1 the weight
//! `f*'` is 0 below the kink `y = −1/(α−1)` and `f*` is the constant `−1/α`
//! there (that is the true conjugate of `f_α` on `x ≥ 0`); for α ≤ 1 both are
//! `+∞` outside the domain `y(1 − α) < 1`.

use crate::error::{check_alpha, check_distribution, Error};

/// `(e^{c t} − 1)/c`, equal to `t` at `c = 0` and accurate for small `c`.
#[inline]
pub fn expm1_over(t: f64, c: f64) -> f64 {
    if c == 0.0 {
        t
    } else {
        (c * t).exp_m1() / c
    }
}

/// `ln(1 + c y)/c`, equal to `y` at `c = 0`; when `1 + cy ≤ 0` it is `−∞` for
/// `c > 0` (a clamped weight) and `+∞` for `c < 0` (outside the domain).
#[inline]
pub fn log1p_over(y: f64, c: f64) -> f64 {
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
        } else {
            z.ln_1p() / c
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
/// let kl = eppo::divergence::f(1.0, 2.0);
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
    let l = x.ln();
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
    expm1_over(x.ln(), alpha - 1.0)
}

/// `f_α''(x) = x^{α−2}`.
pub fn f_second(alpha: f64, x: f64) -> f64 {
    ((alpha - 2.0) * x.ln()).exp()
}

/// Whether `y` lies in the domain `y(1 − α) < 1` of the unclamped conjugate.
pub fn in_conj_domain(alpha: f64, y: f64) -> bool {
    y * (1.0 - alpha) < 1.0
}

/// The clamped conjugate derivative `f*'_+(y) = max(0, 1 + (α−1)y)^{1/(α−1)}`
/// (`e^y` at α = 1, `1/(1 − y)` at α = 0); `+∞` outside the domain for α ≤ 1.
pub fn conj_prime(alpha: f64, y: f64) -> f64 {
    log1p_over(y, alpha - 1.0).exp()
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

/// `Σ_i q_i f_α(p_i/q_i)` without validation, with the limits `0·f(0/0) = 0`
/// and `0·f(p/0) = p·lim f(x)/x`. Inputs may be unnormalised.
pub fn divergence_unchecked(alpha: f64, p: &[f64], q: &[f64]) -> f64 {
    p.iter()
        .zip(q)
        .map(|(&pi, &qi)| {
            if qi > 0.0 {
                qi * f(alpha, pi / qi)
            } else if pi > 0.0 {
                pi * slope_at_infinity(alpha)
            } else {
                0.0
            }
        })
        .sum()
}

/// The α-divergence `D_α(p‖q) = Σ q f_α(p/q)` between two distributions.
///
/// May be `+∞` (p puts mass where q has none and α ≥ 1, or q puts mass where
/// p has none and α ≤ 0).
///
/// # Errors
/// α non-finite or outside [−1000, 1000]; p or q empty, of different lengths,
/// or not a probability distribution.
///
/// # Examples
/// ```
/// let d = eppo::divergence::divergence(2.0, &[0.5, 0.5], &[0.25, 0.75]).unwrap();
/// assert!((d - 0.5 * (0.25 * 1.0 + 0.75 * (1.0f64 / 3.0).powi(2))).abs() < 1e-15);
/// ```
pub fn divergence(alpha: f64, p: &[f64], q: &[f64]) -> Result<f64, Error> {
    check_alpha(alpha)?;
    check_distribution("p", p)?;
    check_distribution("q", q)?;
    if p.len() != q.len() {
        return Err(Error::Vector {
            name: "p",
            reason: format!("has {} entries but q has {}", p.len(), q.len()),
        });
    }
    Ok(divergence_unchecked(alpha, p, q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn helpers_are_continuous_at_zero() {
        assert_eq!(expm1_over(0.3, 0.0), 0.3);
        assert!((expm1_over(0.3, 1e-12) - 0.3).abs() < 1e-12);
        assert!((log1p_over(0.3, -1e-12) - 0.3).abs() < 1e-12);
        assert_eq!(log1p_over(-2.0, 1.0), f64::NEG_INFINITY);
        assert_eq!(log1p_over(2.0, -1.0), f64::INFINITY);
    }
}
