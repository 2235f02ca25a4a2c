//! Property tests (native only: proptest does not build for wasm32) of the λ
//! solve behind the bandit update, over random and extreme α, η, Q and π₀.

#![cfg(not(target_arch = "wasm32"))]

mod common;

use approx::{abs_diff_eq, relative_eq};
use common::{expected, NORMALISATION_TOL};
use eppo::bandit::{improve, iterate};
use eppo::core::divergence::divergence;
use proptest::prelude::*;

/// Relative slack of the stationarity check `π = π₀ f*'_+((Q − λ)/η)`, on top
/// of the rounding of λ itself (see [`stationary`]).
const STATIONARITY_TOL: f64 = 1e-9;
/// Below this a probability counts as zero in the stationarity check.
const STATIONARITY_ABS: f64 = 1e-300;
/// How many ulps of the largest magnitude involved λ may be off by rounding
/// (λ = anchor + offset, each rounded).
const LAMBDA_ULPS: f64 = 8.0;
/// The improvement `E_π[Q] ≥ E_π₀[Q]` may fail by this much relative to max |Q|.
const IMPROVEMENT_TOL: f64 = 1e-12;
/// Strong duality on moderate inputs (relative).
const DUALITY_TOL: f64 = 1e-8;
/// Policies at α₀ ∈ {0, 1, 2} and α₀ ± 1e-7 (moderate inputs) differ by at
/// most this.
const CONTINUITY_TOL: f64 = 1e-5;

fn alpha() -> impl Strategy<Value = f64> {
    prop_oneof![
        -100.0..100.0f64,
        -1e-3..1e-3f64,
        (1.0 - 1e-3)..(1.0 + 1e-3f64),
        (2.0 - 1e-3)..(2.0 + 1e-3f64),
        prop::sample::select(vec![
            -100.0,
            -1.0,
            0.0,
            1e-12,
            0.5,
            1.0,
            1.0 + 1e-12,
            2.0,
            3.0,
            10.0,
            100.0
        ]),
    ]
}

fn eta() -> impl Strategy<Value = f64> {
    (-9.0..9.0f64).prop_map(|e| 10f64.powf(e).clamp(1e-9, 1e9))
}

/// Values with extremes, exact ties, and clusters with tiny differences.
fn values(k: usize) -> impl Strategy<Value = Vec<f64>> {
    let entry = prop_oneof![
        4 => -10.0..10.0f64,
        1 => prop::sample::select(vec![1e300, -1e300, 0.0, 1.0, 1e150, -1e-300]),
        1 => -1e300..1e300f64,
    ];
    let cluster = (-1e6..1e6f64, prop::collection::vec(-3i32..3, k)).prop_map(|(c, d)| {
        d.iter()
            .map(|&j| c * (1.0 + f64::from(j) * 1e-15))
            .collect()
    });
    prop_oneof![3 => prop::collection::vec(entry, k), 1 => cluster]
}

/// A distribution with zero, tiny and ordinary masses (at least one positive).
fn policy(k: usize) -> impl Strategy<Value = Vec<f64>> {
    let w = prop_oneof![
        1 => Just(0.0),
        1 => 1e-18..1e-12f64,
        4 => 0.01..1.0f64,
    ];
    (prop::collection::vec(w, k), 0..k).prop_map(|(mut w, i)| {
        w[i] = w[i].max(0.5);
        let s: f64 = w.iter().sum();
        w.iter().map(|x| x / s).collect()
    })
}

fn case() -> impl Strategy<Value = (f64, f64, Vec<f64>, Vec<f64>)> {
    (1usize..8).prop_flat_map(|k| (alpha(), eta(), values(k), policy(k)))
}

/// `π(a) = π₀(a) f*'_+((Q(a) − λ)/η)` for every arm, with λ allowed its own
/// rounding: f*'_+ is non-decreasing, so π(a)/π₀(a) must lie between f*'_+ at
/// `(Q − λ ∓ ε)/η`, ε = LAMBDA_ULPS ulps of the largest magnitude involved.
fn stationary(pi0: &[f64], q: &[f64], pi: &[f64], lambda: f64, alpha: f64, eta: f64) -> bool {
    let qmax = q.iter().fold(0f64, |m, x| m.max(x.abs()));
    let anchor = if alpha == 1.0 {
        0.0
    } else {
        eta / (alpha - 1.0).abs()
    };
    let eps = LAMBDA_ULPS * f64::EPSILON * lambda.abs().max(qmax).max(anchor);
    pi0.iter().zip(q).zip(pi).all(|((&b, &qa), &p)| {
        if b == 0.0 {
            return p == 0.0; // f*' may be +∞ there: 0·∞ is not the weight
        }
        let d = qa - lambda;
        let lo = weight(alpha, b, d - eps, eta);
        let hi = weight(alpha, b, d + eps, eta);
        p >= lo * (1.0 - STATIONARITY_TOL) - STATIONARITY_ABS
            && p <= hi * (1.0 + STATIONARITY_TOL) + STATIONARITY_ABS
    })
}

/// `b f*'_+(d/η) = b max(0, 1 + (α−1) d/η)^{1/(α−1)}`, written independently
/// of the library, with the base in logarithms when `(α−1) d/η` overflows.
fn weight(alpha: f64, b: f64, d: f64, eta: f64) -> f64 {
    let c = alpha - 1.0;
    if c == 0.0 {
        return b * (d / eta).exp();
    }
    let z = c * (d / eta);
    let ln_base = if z <= -1.0 {
        return if c > 0.0 { 0.0 } else { f64::INFINITY };
    } else if z.is_finite() {
        z.ln_1p()
    } else {
        c.abs().ln() + d.abs().ln() - eta.ln()
    };
    b * (ln_base / c).exp()
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000)
}

proptest! {
    // 20 000 cases by default (about a second in release); PROPTEST_CASES
    // sets another count for a long run.
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn update_is_a_stationary_distribution((alpha, eta, q, pi0) in case()) {
        let u = improve(&pi0, &q, alpha, eta).unwrap();
        prop_assert!(u.termination.converged(), "{:?}", u.termination);
        let s: f64 = u.policy.iter().sum();
        prop_assert!(u.policy.iter().all(|p| p.is_finite() && *p >= 0.0), "{:?}", u.policy);
        prop_assert!(abs_diff_eq!(s, 1.0, epsilon = NORMALISATION_TOL), "sum {}", s);
        prop_assert!(u.lambda.is_finite());
        for (p, b) in u.policy.iter().zip(&pi0) {
            if *b == 0.0 {
                prop_assert!(*p == 0.0, "zero-mass arm moved: {:?}", u.policy);
            }
        }
        // λ lies in [min Q, max Q] over the support.
        let (lo, hi) = q.iter().zip(&pi0).filter(|(_, &b)| b > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (&x, _)| (l.min(x), h.max(x)));
        let slack = LAMBDA_ULPS * f64::EPSILON * lo.abs().max(hi.abs());
        prop_assert!(u.lambda >= lo - slack && u.lambda <= hi + slack,
            "lambda {} outside [{}, {}]", u.lambda, lo, hi);
        prop_assert!(stationary(&pi0, &q, &u.policy, u.lambda, alpha, eta),
            "stationarity: pi {:?} lambda {}", u.policy, u.lambda);
        // A proximal step never lowers the expected value.
        let qmax = q.iter().fold(0f64, |m, x| m.max(x.abs()));
        prop_assert!(expected(&u.policy, &q) >= expected(&pi0, &q) - IMPROVEMENT_TOL * qmax);
    }

    #[test]
    fn iterated_updates_stay_on_the_simplex((alpha, eta, q, pi0) in case()) {
        let t = iterate(Some(&pi0), &q, alpha, eta, 4).unwrap();
        prop_assert!(t.termination.converged(), "{:?}", t.termination);
        prop_assert_eq!(t.policies.len(), 5);
        for w in t.policies.windows(2) {
            let s: f64 = w[1].iter().sum();
            prop_assert!(w[1].iter().all(|p| p.is_finite() && *p >= 0.0));
            prop_assert!(abs_diff_eq!(s, 1.0, epsilon = NORMALISATION_TOL), "sum {}", s);
            // An arm at 0 stays at 0.
            prop_assert!(w[0].iter().zip(&w[1]).all(|(a, b)| *a > 0.0 || *b == 0.0));
        }
        prop_assert!(t.lambdas.iter().all(|l| l.is_finite()));
    }

    #[test]
    fn strong_duality_on_moderate_inputs(
        alpha in prop_oneof![-10.0..10.0f64, prop::sample::select(vec![0.0, 1.0, 2.0])],
        eta in 0.1..10.0f64,
        q in prop::collection::vec(-10.0..10.0f64, 2..8),
    ) {
        let k = q.len();
        let pi0: Vec<f64> = (0..k).map(|i| (1 + i) as f64 / (k * (k + 1) / 2) as f64).collect();
        let u = improve(&pi0, &q, alpha, eta).unwrap();
        let primal = expected(&u.policy, &q) - eta * divergence(alpha, &u.policy, &pi0).unwrap();
        prop_assert!(relative_eq!(primal, u.dual, epsilon = DUALITY_TOL, max_relative = DUALITY_TOL),
            "primal {} dual {}", primal, u.dual);
    }

    /// Continuity through the closed forms and the c → 0 limits. (Elsewhere an
    /// arm at its clamping kink moves like (Δα)^{1/(α−1)}: Hölder, not Lipschitz.)
    #[test]
    fn update_is_continuous_through_zero_one_and_two(
        alpha in prop::sample::select(vec![0.0, 1.0, 2.0]),
        eta in 0.1..10.0f64,
        q in prop::collection::vec(-10.0..10.0f64, 2..8),
    ) {
        let k = q.len();
        let pi0: Vec<f64> = (0..k).map(|i| (1 + i) as f64 / (k * (k + 1) / 2) as f64).collect();
        let u = improve(&pi0, &q, alpha, eta).unwrap();
        for da in [-1e-7, 1e-7] {
            let near = improve(&pi0, &q, alpha + da, eta).unwrap();
            for (x, y) in near.policy.iter().zip(&u.policy) {
                prop_assert!(abs_diff_eq!(x, y, epsilon = CONTINUITY_TOL), "{} vs {}", x, y);
            }
        }
    }
}
