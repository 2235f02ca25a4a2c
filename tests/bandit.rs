//! The bandit policy improvement and the regret experiment, natively and under Node.

mod common;

use approx::{abs_diff_eq, assert_relative_eq};
use common::{expected, NORMALISATION_TOL};
use eppo::bandit::regret::{Curve, Regret};
use eppo::bandit::{improve, iterate, regime, uniform, Regime, DETERMINISTIC};
use eppo::core::divergence::{conj_prime, divergence};
use eppo::core::parallel::Execution;
use eppo::core::termination::Termination;
use eppo::experiment::Arms;
use wasm_bindgen_test::wasm_bindgen_test;

/// Ten arm values in the spirit of Figure 1 (a fixed draw of N(0, 1)).
const Q10: [f64; 10] = [0.3, -1.2, 1.5, 0.1, -0.4, 0.9, -2.0, 0.5, 1.1, -0.7];
const ALPHAS: &[f64] = &[
    -100.0,
    -10.0,
    -1.0,
    -1e-6,
    0.0,
    0.5,
    1.0,
    1.0 + 1e-7,
    1.5,
    2.0,
    3.0,
    10.0,
    100.0,
];

fn argmax(v: &[f64]) -> usize {
    (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap()
}

#[wasm_bindgen_test(unsupported = test)]
fn update_is_a_distribution_and_satisfies_stationarity() {
    let pi0 = [0.05, 0.2, 0.1, 0.15, 0.1, 0.05, 0.1, 0.1, 0.1, 0.05];
    for &a in ALPHAS {
        for &eta in &[1e-3, 0.1, 1.0, 2.0, 50.0, 1e3] {
            let u = improve(&pi0, &Q10, a, eta).unwrap();
            let s: f64 = u.policy.iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "alpha {a} eta {eta}: sum {s}");
            assert!(u.policy.iter().all(|&p| p >= 0.0 && p.is_finite()));
            // Direct check of the dual's stationarity with the formula itself,
            // where the arguments are well inside the domain.
            let w: Vec<f64> = pi0
                .iter()
                .zip(&Q10)
                .map(|(p, q)| p * conj_prime(a, (q - u.lambda) / eta))
                .collect();
            let sw: f64 = w.iter().sum();
            if eta >= 0.1 && a.abs() <= 10.0 {
                assert!(
                    (sw - 1.0).abs() < 1e-9,
                    "alpha {a} eta {eta}: sum pi0 f*' = {sw}"
                );
                for (x, y) in w.iter().zip(&u.policy) {
                    assert!((x - y).abs() < 1e-9, "alpha {a} eta {eta}: {x} vs {y}");
                }
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn closed_forms_for_kl_and_pearson() {
    let pi0 = uniform(10);
    for &eta in &[0.5, 2.0, 10.0] {
        // alpha = 1: lambda = eta log sum pi0 e^{Q/eta}, pi = softmax.
        let z: f64 = Q10.iter().map(|q| 0.1 * (q / eta).exp()).sum();
        for a in [1.0, 1.0 + 1e-9, 1.0 - 1e-9] {
            let u = improve(&pi0, &Q10, a, eta).unwrap();
            assert!(
                (u.lambda - eta * z.ln()).abs() < 1e-7,
                "KL lambda at alpha {a}"
            );
            for (p, q) in u.policy.iter().zip(&Q10) {
                assert!((p - 0.1 * (q / eta).exp() / z).abs() < 1e-8);
            }
        }
    }
    // alpha = 2 with eta large enough that nothing clamps: lambda = E_pi0[Q].
    let eta = 5.0;
    let mean = expected(&pi0, &Q10);
    for a in [2.0, 2.0 + 1e-9] {
        let u = improve(&pi0, &Q10, a, eta).unwrap();
        assert!(
            (u.lambda - mean).abs() < 1e-7,
            "Pearson lambda at alpha {a}"
        );
        for (p, q) in u.policy.iter().zip(&Q10) {
            assert!((p - 0.1 * (1.0 + (q - mean) / eta)).abs() < 1e-8);
        }
    }
    // With clamping (small eta) the exact sorted solve agrees with the
    // general solver just beside alpha = 2.
    for eta in [0.05, 0.5, 1.0] {
        let u = improve(&pi0, &Q10, 2.0, eta).unwrap();
        assert!(u.policy.contains(&0.0));
        assert!((u.policy.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let g = improve(&pi0, &Q10, 2.0 + 1e-9, eta).unwrap();
        assert!(
            (u.lambda - g.lambda).abs() < 1e-7,
            "eta {eta}: {} vs {}",
            u.lambda,
            g.lambda
        );
        for (x, y) in u.policy.iter().zip(&g.policy) {
            assert!((x - y).abs() < 1e-7, "eta {eta}: {x} vs {y}");
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn strong_duality() {
    let pi0 = [0.3, 0.1, 0.2, 0.1, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05];
    for &a in ALPHAS.iter().filter(|a| a.abs() <= 10.0) {
        for &eta in &[0.3, 1.0, 2.0, 20.0] {
            let u = improve(&pi0, &Q10, a, eta).unwrap();
            let primal = expected(&u.policy, &Q10) - eta * divergence(a, &u.policy, &pi0).unwrap();
            assert!(
                (primal - u.dual).abs() < 1e-9 * (1.0 + primal.abs()),
                "alpha {a} eta {eta}: primal {primal} dual {}",
                u.dual
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn high_temperature_approaches_pearson_like_one_over_eta_squared() {
    let pi0 = uniform(10);
    for &a in &[-10.0, -1.0, 0.0, 0.5, 1.0, 3.0, 10.0] {
        let err = |eta: f64| {
            let u = improve(&pi0, &Q10, a, eta).unwrap().policy;
            let p = improve(&pi0, &Q10, 2.0, eta).unwrap().policy;
            u.iter()
                .zip(&p)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (err(100.0), err(1000.0));
        let ratio = e1 / e2;
        assert!(
            (70.0..140.0).contains(&ratio),
            "alpha {a}: errors {e1}, {e2}, ratio {ratio}"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn low_temperature_approaches_the_argmax() {
    let pi0 = uniform(10);
    let best = argmax(&Q10);
    for &a in &[-1.0, 0.0, 0.5, 1.0, 2.0, 3.0] {
        let mut last = 0.0;
        for &eta in &[1.0, 0.1, 0.01, 1e-3] {
            let p = improve(&pi0, &Q10, a, eta).unwrap().policy[best];
            assert!(
                p >= last - 1e-12,
                "alpha {a}: pi(best) fell to {p} at eta {eta}"
            );
            last = p;
        }
        assert!(last > 0.95, "alpha {a}: pi(best) = {last} at eta 1e-3");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn extreme_alpha_gives_epsilon_greedy_and_epsilon_elimination() {
    let runs = iterate(None, &Q10, -50.0, 2.0, 8).unwrap().policies;
    let last = runs.last().unwrap();
    let best = argmax(&Q10);
    let rest: Vec<f64> = (0..10).filter(|&i| i != best).map(|i| last[i]).collect();
    let (lo, hi) = rest
        .iter()
        .fold((1.0f64, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(last[best] > 5.0 * hi, "one arm dominates: {last:?}");
    assert!(
        hi - lo < 0.05 * last[best],
        "the rest nearly equal: {last:?}"
    );
    assert_eq!(regime(last), Regime::EpsilonGreedy);

    let runs = iterate(None, &Q10, 50.0, 2.0, 8).unwrap().policies;
    let last = runs.last().unwrap();
    let zeros = last.iter().filter(|&&p| p == 0.0).count();
    assert!(zeros >= 3, "arms eliminated exactly: {last:?}");
    // Survivors are nearly equal, but for the smallest one, which may be on its
    // way out: which iteration removes an arm sitting at the kink depends on
    // the last bit of lambda (b^(1/49) is vertical at 0), so it differs
    // between native and wasm floating point libraries.
    let mut surv: Vec<f64> = last.iter().copied().filter(|&p| p > 0.0).collect();
    surv.sort_by(f64::total_cmp);
    let (lo, hi) = (surv[1], surv[surv.len() - 1]);
    assert!(hi - lo < 0.25 * hi, "survivors nearly equal: {last:?}");
    assert_eq!(regime(last), Regime::EpsilonElimination);
    // Eliminated arms never come back.
    for w in runs.windows(2) {
        for (a, b) in w[0].iter().zip(&w[1]) {
            assert!(*a > 0.0 || *b == 0.0);
        }
    }
    assert_eq!(regime(&uniform(10)), Regime::Uniform);
    let soft = improve(&uniform(10), &Q10, 1.0, 1.0).unwrap().policy;
    assert_eq!(regime(&soft), Regime::ValueWeighted);
}

#[wasm_bindgen_test(unsupported = test)]
fn arms_with_zero_mass_stay_at_zero() {
    let pi0 = [0.5, 0.0, 0.5];
    for &a in ALPHAS {
        let u = improve(&pi0, &[0.0, 10.0, 1.0], a, 1.0).unwrap();
        assert_eq!(u.policy[1], 0.0, "alpha {a}");
        assert!((u.policy[0] + u.policy[2] - 1.0).abs() < 1e-12);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn barely_visited_best_arm_near_the_domain_edge() {
    // The domain-edge trap: the largest advantage on a pair of mass ~1e-18.
    let pi0 = [1.0 - 2e-18, 1e-18, 1e-18];
    for &a in &[-100.0, -10.0, -1.0, -0.5, 0.0, 0.5, 0.999] {
        for &eta in &[1e-3, 1.0, 1e3] {
            let u = improve(&pi0, &[0.0, 5.0, -1.0], a, eta).unwrap();
            assert!(
                u.policy.iter().all(|p| p.is_finite() && *p >= 0.0),
                "alpha {a}: {:?}",
                u.policy
            );
            assert!((u.policy.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(u.lambda.is_finite());
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn continuity_of_the_update_in_alpha() {
    let pi0 = uniform(10);
    for &a0 in &[0.0, 1.0, 2.0] {
        let at = improve(&pi0, &Q10, a0, 2.0).unwrap();
        for da in [-1e-6, 1e-6] {
            let near = improve(&pi0, &Q10, a0 + da, 2.0).unwrap();
            assert!((near.lambda - at.lambda).abs() < 1e-6);
            for (x, y) in near.policy.iter().zip(&at.policy) {
                assert!((x - y).abs() < 1e-6, "alpha {}: {x} vs {y}", a0 + da);
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_is_reproducible_and_ucb_is_sublinear() {
    let regret = |cfg: &Regret, alpha| -> Curve {
        let s = Regret {
            alpha,
            ..cfg.clone()
        };
        s.run(&mut Execution::new()).unwrap().curve
    };
    let cfg = Regret {
        runs: Some(40),
        seed: 7,
        ..Regret::default()
    };
    let a = regret(&cfg, Some(0.5));
    let b = regret(&cfg, Some(0.5));
    assert_eq!(a, b);
    assert_eq!(a.mean.len(), 1000);
    assert!(
        a.mean.windows(2).all(|w| w[1] >= w[0]),
        "pseudo-regret is non-decreasing"
    );
    assert!(a.ci95.iter().all(|c| c.is_finite() && *c >= 0.0));
    let other = regret(
        &Regret {
            seed: 8,
            ..cfg.clone()
        },
        Some(0.5),
    );
    assert_ne!(a.mean, other.mean);

    let u = regret(&cfg, None);
    let c = |n: usize| u.mean[n - 1];
    // Sub-linear: the second half adds far less than the first.
    assert!(
        c(1000) - c(500) < 0.6 * c(500),
        "UCB1: C500 {} C1000 {}",
        c(500),
        c(1000)
    );
    assert!(c(1000) / 1000.0 < 0.5 * c(100) / 100.0);
    // Every learner sees the same arms: a learner that always plays uniformly
    // (eta huge, no decay) has regret Q_max − mean(Q) per step on average.
    let flat = regret(
        &Regret {
            eta0: 1e3,
            decay: 1.0,
            ..cfg.clone()
        },
        Some(1.0),
    );
    assert!(flat.mean[999] > 3.0 * a.mean[999]);
}

/// Relative error allowed on a λ or a probability with a closed form.
const CLOSED_FORM_TOL: f64 = 1e-14;

fn assert_distribution(p: &[f64], what: &str) {
    assert!(
        p.iter().all(|&x| x.is_finite() && x >= 0.0),
        "{what}: {p:?}"
    );
    let s: f64 = p.iter().sum();
    assert!(
        abs_diff_eq!(s, 1.0, epsilon = NORMALISATION_TOL),
        "{what}: sums to {s}"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn pearson_closed_form_is_normalised_at_any_scale() {
    // The alpha = 2 closed form on the simplex at every scale of Q and eta.
    let u = improve(&uniform(2), &[0.0, 1e7], 2.0, 1e-9).unwrap();
    assert_distribution(&u.policy, "q = 0, 1e7");
    assert_eq!(u.policy, vec![0.0, 1.0]);
    // 0.5 (1 + y) = 1: y = 1, lambda = 1e7 - eta.
    assert_relative_eq!(u.lambda, 1e7 - 1e-9, max_relative = CLOSED_FORM_TOL);
    let u = improve(&uniform(3), &[1.0, 0.0, -1.0], 2.0, 1e-9).unwrap();
    assert_distribution(&u.policy, "q = 1, 0, -1");
    assert_eq!(u.policy, vec![1.0, 0.0, 0.0]);
    // Q ~ 1e11 with differences of order eta: nothing clamps, e = (0, -0.5,
    // -0.75), mu = E[e] = -5/12, pi = (1 + e - mu)/3.
    let q = [1e11 + 0.5, 1e11, 1e11 - 0.25];
    let u = improve(&uniform(3), &q, 2.0, 1.0).unwrap();
    assert_distribution(&u.policy, "q ~ 1e11");
    let mu = -5.0 / 12.0;
    for (p, e) in u.policy.iter().zip([0.0, -0.5, -0.75]) {
        assert_relative_eq!(*p, (1.0 + e - mu) / 3.0, max_relative = CLOSED_FORM_TOL);
    }
    assert_relative_eq!(u.lambda, 1e11 + 0.5 + mu, max_relative = CLOSED_FORM_TOL);
}

#[wasm_bindgen_test(unsupported = test)]
fn huge_values_give_finite_normalised_updates() {
    // Values near f64::MAX: a finite λ and a policy on the simplex.
    let u = improve(&uniform(2), &[1e300, 0.0], 1.0, 1e-9).unwrap();
    assert_relative_eq!(u.lambda, 1e300, max_relative = CLOSED_FORM_TOL);
    assert_eq!(u.policy, vec![1.0, 0.0]);
    // alpha = 3: the second arm clamps, 0.5 sqrt(1 + 2y) = 1 at y = 1.5.
    let u = improve(&uniform(2), &[1e308, -1e308], 3.0, 1.0).unwrap();
    assert_relative_eq!(u.lambda, 1e308, max_relative = CLOSED_FORM_TOL);
    assert_eq!(u.policy, vec![1.0, 0.0]);
    // Two tied arms at 1e200: each gets one half, the third is clamped.
    let u = improve(&uniform(3), &[1e200, 1e200, 0.0], 1.000000001, 1.0).unwrap();
    assert_distribution(&u.policy, "ties at 1e200");
    assert_relative_eq!(u.policy[0], 0.5, max_relative = CLOSED_FORM_TOL);
    assert_relative_eq!(u.policy[1], 0.5, max_relative = CLOSED_FORM_TOL);
    assert_relative_eq!(u.lambda, 1e200, max_relative = CLOSED_FORM_TOL);
    // alpha < 1 keeps mass on an arm 2e308 away: alpha = -100, k = 101,
    // pi_2 = 0.5 (k (2e308 + d)/eta)^(-1/k) with d ~ 1 negligible, about 4.2e-4.
    let u = improve(&uniform(2), &[1e308, -1e308], -100.0, 1.0).unwrap();
    assert_distribution(&u.policy, "alpha -100, q = +-1e308");
    let ln_gap = 101f64.ln() + 2f64.ln() + 1e308f64.ln();
    let expected = 0.5 * (-ln_gap / 101.0).exp();
    assert_relative_eq!(u.policy[1], expected, max_relative = 1e-12);
}

#[wasm_bindgen_test(unsupported = test)]
fn lambda_is_right_when_the_other_arms_are_far() {
    // The second arm clamps and
    // 0.5 (1 + 2(0 - lambda))^(1/2) = 1 gives lambda = -1.5.
    let u = improve(&uniform(2), &[0.0, -1e100], 3.0, 1.0).unwrap();
    assert_relative_eq!(u.lambda, -1.5, max_relative = CLOSED_FORM_TOL);
    assert_eq!(u.policy, vec![1.0, 0.0]);
    // The same structure at every scale of eta.
    for eta in [1e-9, 1e-3, 1.0, 1e3, 1e9] {
        let u = improve(&uniform(2), &[0.0, -1e100], 3.0, eta).unwrap();
        assert_relative_eq!(u.lambda, -1.5 * eta, max_relative = CLOSED_FORM_TOL);
    }
}

/// The regime labels of the page's Fig. 1 preset (10 arms from seed 1, η = 2,
/// iterations 1–4 and the later one, 10) read as the paper's Fig. 1 does:
/// ε-greedy rows for large negative α, value-weighted rows for small α,
/// ε-elimination rows (arms exactly 0, the rest nearly equal) for large
/// positive α; and a policy with one arm at ≥ 99% is called nearly deterministic.
#[wasm_bindgen_test(unsupported = test)]
fn regime_labels_follow_the_paper_at_the_fig1_preset() {
    use Regime::*;
    let q = Arms { arms: 10, seed: 1 }.values().unwrap();
    let rows: [(f64, [Regime; 5]); 9] = [
        (-50.0, [EpsilonGreedy; 5]),
        (-10.0, [EpsilonGreedy; 5]),
        (-1.0, [ValueWeighted; 5]),
        (0.0, [ValueWeighted; 5]),
        (0.5, [ValueWeighted; 5]),
        (1.0, [ValueWeighted; 5]),
        (2.0, [ValueWeighted; 5]),
        (10.0, [EpsilonElimination; 5]),
        // Iteration 1 has no arm at exactly 0 yet (the worst is at 2.4%).
        (
            50.0,
            [
                ValueWeighted,
                EpsilonElimination,
                EpsilonElimination,
                EpsilonElimination,
                EpsilonElimination,
            ],
        ),
    ];
    for (alpha, want) in rows {
        let t = iterate(None, &q, alpha, 2.0, 100).unwrap().policies;
        for (n, w) in [1, 2, 3, 4, 10].into_iter().zip(want) {
            assert_eq!(regime(&t[n]), w, "α = {alpha}, iteration {n}: {:?}", t[n]);
        }
        // Run long enough, every α converges to the best arm, and says so.
        let last = t.last().unwrap();
        assert!(
            last.iter().copied().fold(0.0, f64::max) >= DETERMINISTIC,
            "α = {alpha}: {last:?}"
        );
        assert_eq!(regime(last), NearlyDeterministic, "α = {alpha}");
    }
    // The boundaries, on hand-made policies.
    let rest = |top: f64, k: usize| {
        let mut p = vec![(1.0 - top) / (k - 1) as f64; k];
        p[0] = top;
        p
    };
    assert_eq!(regime(&rest(0.99, 10)), NearlyDeterministic);
    assert_eq!(regime(&rest(0.98, 10)), EpsilonGreedy);
    assert_eq!(regime(&[1.0, 0.0, 0.0]), NearlyDeterministic);
    assert_eq!(regime(&[0.5, 0.25, 0.25, 0.0]), EpsilonElimination);
    assert_eq!(regime(&[0.4, 0.3, 0.2, 0.1, 0.0]), ValueWeighted);
    // Equal rest but a lead under 1.5×: not ε-greedy.
    assert_eq!(
        regime(&[0.13, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.07]),
        ValueWeighted
    );
    // The rest within 10% of the top, but spanning more than a decade: not ε-greedy.
    assert_eq!(regime(&[0.8, 0.1, 0.05, 0.045, 0.005]), ValueWeighted);
}

/// Seeded random updates at α ∈ (5, 100] against plain bisection of
/// `Σ b (1 + c(Q − λ)/η)₊^{1/c} = 1` with `powf`: bases down to 10⁻³⁰⁸ on
/// random arms (the case a review found the kink mode's bracket losing the
/// root, reported as converged), ties, and η over twelve decades. Every
/// update is converged, sums to 1 and has the bisection's λ.
#[wasm_bindgen_test(unsupported = test)]
fn kink_mode_matches_bisection_on_random_updates_with_tiny_bases() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    for case in 0..3000 {
        let k = rng.random_range(2..24);
        // Up to the top of the α range, 100.
        let alpha = 5.0 + 10f64.powf(rng.random_range(-3.0..95f64.log10()));
        let eta = 10f64.powf(rng.random_range(-6.0..6.0));
        let scale = eta * 10f64.powf(rng.random_range(-2.0..2.0));
        let mut q: Vec<f64> = (0..k)
            .map(|_| scale * rng.random_range(-1.0..1.0))
            .collect();
        if k > 2 && case % 5 == 0 {
            q[1] = q[0];
        }
        let mut pi0: Vec<f64> = (0..k).map(|_| rng.random_range(0.05..1.0)).collect();
        for _ in 0..rng.random_range(0..3) {
            pi0[rng.random_range(0..k)] = 10f64.powf(-rng.random_range(280.0..308.0));
        }
        let total: f64 = pi0.iter().sum();
        pi0.iter_mut().for_each(|p| *p /= total);
        let u = improve(&pi0, &q, alpha, eta).unwrap();
        assert!(
            u.termination.converged(),
            "case {case}: {:?}",
            u.termination
        );
        let c = alpha - 1.0;
        let sum = |l: f64| -> f64 {
            pi0.iter()
                .zip(&q)
                .map(|(&b, &a)| b * (1.0 + c * (a - l) / eta).max(0.0).powf(1.0 / c))
                .sum()
        };
        let (mut lo, mut hi) = (
            q.iter().copied().fold(f64::INFINITY, f64::min),
            q.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if sum(mid) > 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let tol = 1e-9 * (lo.abs() + eta);
        assert!(
            (u.lambda - lo).abs() <= tol,
            "case {case}: alpha {alpha} eta {eta} q {q:?} pi0 {pi0:?}: lambda {} vs bisection {lo}",
            u.lambda
        );
        assert!(
            (u.policy.iter().sum::<f64>() - 1.0).abs() < 1e-12,
            "case {case}"
        );
    }
}

/// A step says how its λ solve ended, and says it in the JSON the CLI prints
/// and the page receives; a run of converged steps says converged.
#[wasm_bindgen_test(unsupported = test)]
fn every_step_carries_its_termination() {
    let u = improve(&uniform(3), &[1.0, 0.0, -1.0], 0.5, 1.0).unwrap();
    assert_eq!(u.termination, Termination::Converged);
    let json = serde_json::to_value(&u).unwrap();
    assert_eq!(json["termination"], "converged");
    let t = iterate(None, &[1.0, 0.0, -1.0], 2.0, 0.5, 6).unwrap();
    assert_eq!(t.termination, Termination::Converged);
    assert_eq!((t.policies.len(), t.lambdas.len()), (7, 6));
}
