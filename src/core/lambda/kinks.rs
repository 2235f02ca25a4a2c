//! Kink mode (α > 5): the clamping kinks `A_i + η/(α − 1)` bracketed first,
//! then the root solved in its distance to the upper kink; and [`Near`], the
//! distance-to-a-singular-point parametrisation it shares with gap mode.

use super::*;

/// λ written as its distance to a singular point: `λ = anchor + s·e^t`, with
/// `1 + c y_i = |c|(Δ_i + e^t)/η` and `Δ_i = −s(A_i − a_ref)` (an arm with
/// `Δ_i < 0` is clamped). For α < 1 the anchor is the domain edge
/// `max A − η/(1 − α)` and `s = +1`; for α > 1 it is the kink `A_m + η/c` of
/// the arm m about to be clamped and `s = −1`. Each base is then formed
/// without cancellation, however close λ is to the anchor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Near {
    pub(super) a_ref: f64,
    pub(super) anchor: f64,
    pub(super) s: f64,
    pub(super) t: f64,
}

impl Near {
    pub(super) fn delta(&self, a: f64) -> f64 {
        -self.s * (a - self.a_ref)
    }
    /// `ln(Δ + e^t)` for an arm with `Δ ≥ 0` (`None` when `Δ < 0`: clamped),
    /// in logarithms when `Δ` overflows.
    pub(super) fn ln_gap(&self, a: f64, t: f64, d: f64) -> Option<f64> {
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
    pub(super) fn psi(&self, a: f64, t: f64, d: f64, ln_k_eta: f64, c: f64) -> f64 {
        self.ln_gap(a, t, d)
            .map_or(f64::NEG_INFINITY, |ln| (ln_k_eta + ln) / c)
    }
    /// `u = d/(Δ + d) = 1/(1 + Δ/d)` for an arm with `Δ ≥ 0`, given `1/d`:
    /// the share of e^t in the base, whose derivatives in t it sets; exactly 1
    /// at Δ = 0, also where 1/d overflows.
    pub(super) fn share(&self, a: f64, inv_d: f64) -> f64 {
        let delta = self.delta(a);
        if delta > 0.0 {
            1.0 / (1.0 + delta * inv_d)
        } else {
            1.0
        }
    }
}

/// An arm of the kink mode's sorted support: `A_i`, `b_i`, the suffix sums
/// `B = Σ_{j ≥ i} b_j` and `M = Σ_{j ≥ i} b_j (A_j − max A)` over the arms
/// sorted by advantage, and its index.
#[derive(Clone, Copy, Default)]
pub(super) struct Arm {
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) up_b: f64,
    pub(super) up_m: f64,
    pub(super) i: usize,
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
pub(super) fn solve_kinks(p: &Problem, w: &mut [f64], out: &mut Lambda) -> Option<f64> {
    let Problem {
        base,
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
        *slot = (p.adv[i], i);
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
    out.dual = out.lambda + eta * conj / p.alpha;
    if !out.dual.is_finite() {
        // x^{1/c} x overflows although g is finite: the terms in logarithms.
        write_ln_base(base, w);
        out.dual = finalize(w, p, out.lambda, None, &|i| {
            near.psi(p.adv[i], t, d, ln_c_eta, c)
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
pub(super) fn kink_start(h_m: f64, dh_m: f64, ell_m: f64, c: f64) -> f64 {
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
pub(super) fn largest_base_at(lnb: &[f64], adv: &[f64], a: f64) -> f64 {
    lnb.iter()
        .zip(adv)
        .filter(|&(_, &x)| x == a)
        .map(|(&lb, _)| lb)
        .fold(f64::NEG_INFINITY, max)
}

/// The gap mode's solve in `t` over `[t_lo, t_hi]` (`λ = edge + e^t`, h
/// decreasing in t), starting from `near.t`, with ln b in `w`; writes the
/// weights and `out`.
pub(super) fn solve_near(
    p: &Problem,
    near: Near,
    (t_lo, t_hi): (f64, f64),
    w: &mut [f64],
    out: &mut Lambda,
) {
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
