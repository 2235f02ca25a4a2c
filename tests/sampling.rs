//! Goodness of fit of the seeded samplers, natively and under Node: the
//! streams are ChaCha8, so the same seeds give the same statistics on both.

use approx::assert_abs_diff_eq;
use eppo::numerics::random::{normals, stream, Categorical};
use wasm_bindgen_test::wasm_bindgen_test;

/// Draws per test.
const N: usize = 100_000;
/// Chi-square critical values at p = 0.001 (a fixed seed either passes or
/// fails deterministically; a correct sampler fails one seed in a thousand).
const CHI2_CRIT_DF3: f64 = 16.266;
const CHI2_CRIT_DF7: f64 = 24.322;
/// Moment bounds in standard errors (|z| > 4 has probability 6e-5).
const MOMENT_Z: f64 = 4.0;

fn chi_square(counts: &[usize], probs: &[f64], n: usize) -> f64 {
    counts
        .iter()
        .zip(probs)
        .filter(|&(_, &p)| p > 0.0)
        .map(|(&c, &p)| {
            let e = p * n as f64;
            (c as f64 - e).powi(2) / e
        })
        .sum()
}

#[wasm_bindgen_test(unsupported = test)]
fn categorical_draws_fit_their_weights() {
    // Unnormalised weights, with a zero that must never be drawn.
    let weights = [1.0, 2.0, 0.0, 3.0, 4.0];
    let c = Categorical::new(&weights).unwrap();
    let mut rng = stream(2024, 3);
    let mut counts = [0usize; 5];
    for _ in 0..N {
        counts[c.sample(&mut rng)] += 1;
    }
    assert_eq!(counts[2], 0, "a zero weight was drawn");
    let probs: Vec<f64> = weights.iter().map(|w| w / 10.0).collect();
    let x2 = chi_square(&counts, &probs, N);
    assert!(x2 < CHI2_CRIT_DF3, "chi-square {x2} with 3 df: {counts:?}");
}

#[wasm_bindgen_test(unsupported = test)]
fn categorical_rejects_bad_weights() {
    for bad in [
        &[][..],
        &[0.0, 0.0][..],
        &[1.0, -0.5][..],
        &[1.0, f64::NAN][..],
        &[f64::INFINITY][..],
        &[f64::MAX, f64::MAX][..],
    ] {
        assert!(Categorical::new(bad).is_err(), "{bad:?} accepted");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn normals_have_standard_moments_and_bins() {
    let z = normals(N, 11);
    let n = N as f64;
    let mean = z.iter().sum::<f64>() / n;
    let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let m4 = z.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
    // Standard errors: 1/sqrt(n) for the mean, sqrt(2/n) for the variance,
    // sqrt(96/n) for the fourth moment (= 3).
    assert_abs_diff_eq!(mean, 0.0, epsilon = MOMENT_Z / n.sqrt());
    assert_abs_diff_eq!(var, 1.0, epsilon = MOMENT_Z * (2.0 / n).sqrt());
    assert_abs_diff_eq!(m4, 3.0, epsilon = MOMENT_Z * (96.0 / n).sqrt());
    // Eight bins cut at 0, ±0.5, ±1, ±1.5 with Φ(0.5), Φ(1), Φ(1.5) from tables.
    let phi = [
        0.691_462_461_274_013_1,
        0.841_344_746_068_542_9,
        0.933_192_798_731_141_9,
    ];
    let cuts = [-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5];
    let cdf = [
        1.0 - phi[2],
        1.0 - phi[1],
        1.0 - phi[0],
        0.5,
        phi[0],
        phi[1],
        phi[2],
        1.0,
    ];
    let probs: Vec<f64> = (0..8)
        .map(|i| cdf[i] - if i == 0 { 0.0 } else { cdf[i - 1] })
        .collect();
    let mut counts = [0usize; 8];
    for x in &z {
        counts[cuts.iter().filter(|&&c| *x >= c).count()] += 1;
    }
    let x2 = chi_square(&counts, &probs, N);
    assert!(x2 < CHI2_CRIT_DF7, "chi-square {x2} with 7 df: {counts:?}");
    // Reproducible from the seed.
    assert_eq!(normals(10, 11), z[..10]);
}
