//! The λ solve against closed forms, its limits and its own certificates.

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
/// logarithms here, never as null.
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
        let ln_eta_d =
            eta.ln() + 0.5f64.ln() + alpha * (w[1] / base[1]).ln() - (alpha * (alpha - 1.0)).ln();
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
            primal +=
                w[i] * adv[i] - 0.3 * base[i] * ((w[i] / base[i]).powf(alpha) - 1.0) / (alpha * c);
        }
        assert_relative_eq!(l.dual, primal, max_relative = 1e-12);
    }
}

/// A root just above a kink whose arm has a tiny base (1e-306): the
/// bracket's floor must hold the root even where that arm's own weight
/// is negligible everywhere near it (a floor above the root returned λ =
/// 6.43 for the root 10.02, reported as converged). `D` puts S at arm 1's kink at 0.999.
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
