//! The α-divergence family against closed forms, limits and identities.
//! Runs natively (`cargo test`) and under Node (`wasm-pack test --node`).

mod common;

use approx::assert_relative_eq;
use common::close;
use eppo::core::divergence::*;
use wasm_bindgen_test::wasm_bindgen_test;

const ALPHAS: &[f64] = &[
    -100.0,
    -20.0,
    -3.0,
    -1.0,
    -0.5,
    -1e-6,
    0.0,
    1e-6,
    0.25,
    0.5,
    0.75,
    1.0 - 1e-6,
    1.0,
    1.0 + 1e-6,
    1.5,
    2.0,
    3.0,
    10.0,
    50.0,
    100.0,
];

#[wasm_bindgen_test(unsupported = test)]
fn generator_is_normalised_at_one() {
    for &a in ALPHAS {
        assert_eq!(f(a, 1.0), 0.0, "f(1) at alpha {a}");
        assert_eq!(f_prime(a, 1.0), 0.0, "f'(1) at alpha {a}");
        assert_eq!(f_second(a, 1.0), 1.0, "f''(1) at alpha {a}");
        assert_eq!(conj(a, 0.0), 0.0, "f*(0) at alpha {a}");
        assert_eq!(conj_prime(a, 0.0), 1.0, "f*'(0) at alpha {a}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn derivatives_match_finite_differences() {
    let h = 1e-5;
    for &a in ALPHAS.iter().filter(|a| a.abs() <= 10.0) {
        for &x in &[0.3, 0.7, 1.0, 1.6, 3.0] {
            let fd1 = (f(a, x + h) - f(a, x - h)) / (2.0 * h);
            assert!(close(fd1, f_prime(a, x), 1e-6), "f' at alpha {a}, x {x}");
            let fd2 = (f_prime(a, x + h) - f_prime(a, x - h)) / (2.0 * h);
            assert!(close(fd2, f_second(a, x), 1e-6), "f'' at alpha {a}, x {x}");
        }
        for &y in [-0.3, -0.1, 0.0, 0.1, 0.3]
            .iter()
            .filter(|&&y| y * (1.0 - a) < 0.9)
        {
            let fd = (conj(a, y + h) - conj(a, y - h)) / (2.0 * h);
            assert!(close(fd, conj_prime(a, y), 1e-6), "f*' at alpha {a}, y {y}");
            let fd2 = (conj_prime(a, y + h) - conj_prime(a, y - h)) / (2.0 * h);
            assert!(
                close(fd2, conj_second(a, y), 1e-6),
                "f*'' at alpha {a}, y {y}"
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn conjugate_derivative_inverts_the_derivative_and_fenchel_holds() {
    for &a in ALPHAS.iter().filter(|a| a.abs() <= 20.0) {
        // For large |alpha| the inverse is ill-conditioned far from x = 1
        // (1 + (alpha-1) y cancels), so the grid narrows there.
        let (lo, hi): (f64, f64) = if a.abs() <= 5.0 {
            (0.05, 4.0)
        } else {
            (0.5, 2.0)
        };
        for i in 0..=40 {
            let x = lo * (hi / lo).powf(f64::from(i) / 40.0);
            let y = f_prime(a, x);
            assert!(
                close(conj_prime(a, y), x, 1e-10),
                "(f*)'(f'(x)) = x at alpha {a}, x {x}"
            );
        }
        for i in -20..=20 {
            let y = 0.05 * f64::from(i);
            if !in_conj_domain(a, y) || (a > 1.0 && 1.0 + (a - 1.0) * y <= 0.0) {
                continue;
            }
            let x = conj_prime(a, y);
            let lhs = conj(a, y) + f(a, x);
            assert!(
                close(lhs, y * x, 1e-10),
                "Fenchel at alpha {a}, y {y}: {lhs} vs {}",
                y * x
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn appendix_a_table() {
    type F = fn(f64) -> f64;
    let table: &[(f64, F, F, F, F)] = &[
        (
            1.0,
            |x: f64| x * x.ln() - (x - 1.0),
            |x: f64| x.ln(),
            |y| y.exp(),
            |y| y.exp() - 1.0,
        ),
        (
            0.0,
            |x| -x.ln() + (x - 1.0),
            |x| 1.0 - 1.0 / x,
            |y| 1.0 / (1.0 - y),
            |y| -(1.0 - y).ln(),
        ),
        (
            2.0,
            |x| 0.5 * (x - 1.0).powi(2),
            |x| x - 1.0,
            |y| y + 1.0,
            |y| 0.5 * (y + 1.0).powi(2) - 0.5,
        ),
        (
            -1.0,
            |x| (x - 1.0).powi(2) / (2.0 * x),
            |x| 0.5 - 0.5 / (x * x),
            |y| 1.0 / (1.0 - 2.0 * y).sqrt(),
            |y| 1.0 - (1.0 - 2.0 * y).sqrt(),
        ),
        (
            0.5,
            |x| 2.0 * (x.sqrt() - 1.0).powi(2),
            |x| 2.0 - 2.0 / x.sqrt(),
            |y| 4.0 / (2.0 - y).powi(2),
            |y| 2.0 * y / (2.0 - y),
        ),
    ];
    for &(a, fx, dfx, dconj, conjf) in table {
        for &x in &[0.1, 0.5, 0.9, 1.3, 2.0, 7.0] {
            assert!(close(f(a, x), fx(x), 1e-13), "f at alpha {a}, x {x}");
            assert!(
                close(f_prime(a, x), dfx(x), 1e-13),
                "f' at alpha {a}, x {x}"
            );
        }
        for &y in &[-0.9, -0.4, 0.0, 0.3, 0.45] {
            assert!(
                close(conj_prime(a, y), dconj(y), 1e-13),
                "f*' at alpha {a}, y {y}"
            );
            assert!(close(conj(a, y), conjf(y), 1e-13), "f* at alpha {a}, y {y}");
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn clamped_conjugate_below_the_kink() {
    for &a in &[1.5, 2.0, 3.0, 50.0] {
        let kink = -1.0 / (a - 1.0);
        assert_eq!(conj_prime(a, kink - 0.1), 0.0);
        assert_eq!(conj(a, kink - 0.1), -1.0 / a);
        assert!(
            close(conj(a, kink + 1e-12), -1.0 / a, 1e-6),
            "f* continuous at the kink, alpha {a}"
        );
    }
    // Outside the domain for alpha <= 1 the conjugate is +inf.
    assert_eq!(conj(0.0, 1.5), f64::INFINITY);
    assert_eq!(conj(-1.0, 0.6), f64::INFINITY);
    assert_eq!(conj_prime(0.5, 2.5), f64::INFINITY);
}

#[wasm_bindgen_test(unsupported = test)]
fn divergence_symmetry_about_one_half() {
    let p = [0.1, 0.2, 0.3, 0.4];
    let q = [0.4, 0.3, 0.25, 0.05];
    for &beta in &[0.0, 0.1, 0.5, 1.0, 1.5, 3.0, 10.0] {
        let a = divergence(0.5 + beta, &p, &q).unwrap();
        let b = divergence(0.5 - beta, &q, &p).unwrap();
        assert!(close(a, b, 1e-12), "beta {beta}: {a} vs {b}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn divergence_is_continuous_through_zero_and_one() {
    let p = [0.1, 0.6, 0.3];
    let q = [0.3, 0.3, 0.4];
    for &a0 in &[0.0, 1.0] {
        let at = divergence(a0, &p, &q).unwrap();
        for &da in &[-1e-6, 1e-6] {
            let near = divergence(a0 + da, &p, &q).unwrap();
            assert!(
                (near - at).abs() < 2e-6,
                "D at alpha {}: {near} vs {at}",
                a0 + da
            );
        }
        for &y in &[-0.5, 0.2, 0.9] {
            let c0 = conj(a0, y);
            assert!(
                (conj(a0 + 1e-6, y) - c0).abs() < 1e-5 * (1.0 + c0.abs()),
                "f* near {a0}"
            );
        }
        for &x in &[0.2, 3.0] {
            assert!((f(a0 + 1e-6, x) - f(a0, x)).abs() < 1e-5, "f near {a0}");
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn divergence_closed_forms_and_limits() {
    let p: [f64; 2] = [0.2, 0.8];
    let q: [f64; 2] = [0.5, 0.5];
    let kl: f64 = p.iter().zip(&q).map(|(p, q)| p * (p / q).ln()).sum();
    assert!(close(divergence(1.0, &p, &q).unwrap(), kl, 1e-14));
    let pearson: f64 = p
        .iter()
        .zip(&q)
        .map(|(p, q)| 0.5 * (p - q).powi(2) / q)
        .sum();
    assert!(close(divergence(2.0, &p, &q).unwrap(), pearson, 1e-14));
    assert_eq!(divergence(3.0, &q, &q).unwrap(), 0.0);
    // Mass where q is 0: finite for alpha < 1, infinite from 1 on.
    assert!(close(
        divergence(0.5, &[0.5, 0.5], &[1.0, 0.0]).unwrap(),
        4.0 - 2.0 * 2f64.sqrt(),
        1e-14
    ));
    assert_eq!(
        divergence(1.0, &[0.5, 0.5], &[1.0, 0.0]).unwrap(),
        f64::INFINITY
    );
    // Zero p where q > 0: q/alpha for alpha > 0, infinite for alpha <= 0.
    assert!(close(
        divergence(2.0, &[1.0, 0.0], &[0.5, 0.5]).unwrap(),
        0.5,
        1e-14
    ));
    assert_eq!(
        divergence(0.0, &[1.0, 0.0], &[0.5, 0.5]).unwrap(),
        f64::INFINITY
    );
    // Large |alpha| stays finite on moderate ratios.
    for &a in &[-100.0, 100.0] {
        let d = divergence(a, &[0.3, 0.7], &[0.4, 0.6]).unwrap();
        assert!(d.is_finite() && d > 0.0, "alpha {a}: {d}");
    }
}

/// Relative error allowed on a divergence evaluated through logarithms
/// (`exp` of a logarithm near 460 loses about 460 ulps).
const LOG_PATH_TOL: f64 = 1e-12;

#[wasm_bindgen_test(unsupported = test)]
fn large_finite_divergences_are_finite_and_overflow_is_an_error() {
    // D_2([1, 0] || [1e-200, 1]) = 1e-200 (1e200 - 1)^2 / 2
    // + 1 * f_2(0) = 5e199 (+ 0.5 - 1 + ...), finite.
    let d = divergence(2.0, &[1.0, 0.0], &[1e-200, 1.0]).unwrap();
    assert_relative_eq!(d, 5e199, max_relative = LOG_PATH_TOL);
    // D_-1 mirrors it (the symmetry about 1/2 with p and q swapped).
    let m = divergence(-1.0, &[1e-200, 1.0], &[1.0, 0.0]).unwrap();
    assert_relative_eq!(m, d, max_relative = LOG_PATH_TOL);
    // D_3 = 1e-200 * 1e600 / 6 + ... exceeds f64::MAX: an error carrying its
    // logarithm, not an infinity.
    match divergence(3.0, &[1.0, 0.0], &[1e-200, 1.0]) {
        Err(eppo::Error::Overflow { ln_value, .. }) => assert_relative_eq!(
            ln_value,
            400.0 * std::f64::consts::LN_10 - 6f64.ln(),
            max_relative = LOG_PATH_TOL
        ),
        other => panic!("expected an overflow error, got {other:?}"),
    }
    // A true infinity stays +inf.
    assert_eq!(
        divergence(1.0, &[1.0, 0.0], &[0.0, 1.0]).unwrap(),
        f64::INFINITY
    );
    // p/q overflows (q subnormal) but q f(p/q) does not: KL = ln(1/q) - 1 + q
    // plus f_1(0) = 1 for the second entry; alpha = 1/2 tends to 4 - 4 sqrt(q).
    let q = 5e-324;
    let kl = divergence(1.0, &[1.0, 0.0], &[q, 1.0]).unwrap();
    assert_relative_eq!(kl, -q.ln(), max_relative = LOG_PATH_TOL);
    let h = divergence(0.5, &[1.0, 0.0], &[q, 1.0]).unwrap();
    assert_relative_eq!(h, 4.0, max_relative = LOG_PATH_TOL);
}
