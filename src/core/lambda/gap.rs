//! Gap mode (α < 1 − 10⁻³): λ solved as `t = ln(λ − λ_e)`, its distance to
//! the domain edge `λ_e = max A − η/(1 − α)`.

use super::*;

pub(super) fn solve_gap(p: &Problem, w: &mut [f64], out: &mut Lambda) {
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
