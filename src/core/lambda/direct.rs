//! Direct mode (α ≥ 1 − 10⁻³): Halley on `μ = (λ − max A)/σ`.

use super::*;

/// Direct mode (`c ≥ −10⁻³`): Halley on `μ = (λ − max A)/σ` over
/// `[max(e_lo, −ν_b), 0]`, where `e_lo = (lo − max A)/σ` (`lo` is min A, or
/// the highest kink, below the root, that [`solve_kinks`] found) and `−ν_b`
/// (in units of σ) is where the largest-advantage arm alone has weight 1,
/// `b_top f*'(ν) = 1`, so the root cannot lie below it.
pub(super) fn solve_direct(p: &Problem, lo: f64, w: &mut [f64], out: &mut Lambda) {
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
