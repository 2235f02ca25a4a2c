//! Dense linear algebra for the small row-major systems here (at most a few
//! hundred unknowns): LU solves for the tabular step's Newton systems
//! ([`lu_solve`], [`Lu`]); Cholesky, rank-one accumulation and eigenvalue
//! floors for Algorithm 1's critic and actors; and the reductions and
//! products they share. Crate-private: the solvers' building blocks, not API.

mod lu;
mod symmetric;

pub use lu::{lu_solve, Lu};
pub use symmetric::{
    cholesky, cholesky_solve, factor_damped, floor_eigenvalues, rank_one_upper,
    rank_one_upper_bordered, solve_damped,
};

use crate::numerics::fastmath;

/// `max |v_i|`, NaN if any entry is NaN (`f64::max` would drop it).
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            fastmath::max(m, x.abs())
        }
    })
}

/// `maxᵢ |xᵢ sᵢ|` (`|xᵢ|` without `s`) over the entries that are not NaN, 0
/// if there are none: the fold of `f64::max` from 0. Max is exact and does
/// not depend on the order, so four interleaved accumulators give the same
/// bits while breaking the fold's chain of dependent maxima (and `f64::max`
/// is a call to `fmax` in wasm; `x > m` is one comparison on both targets).
pub fn max_scaled(x: &[f64], s: Option<&[f64]>) -> f64 {
    fn bigger(m: f64, v: f64) -> f64 {
        if v > m {
            v
        } else {
            m
        }
    }
    let mut acc = [0.0f64; 4];
    let mut rest = 0.0f64;
    match s {
        None => {
            let chunks = x.chunks_exact(4);
            for &v in chunks.remainder() {
                rest = bigger(rest, v.abs());
            }
            for c in chunks {
                for (m, v) in acc.iter_mut().zip(c) {
                    *m = bigger(*m, v.abs());
                }
            }
        }
        Some(s) => {
            let (xs, ss) = (x.chunks_exact(4), s.chunks_exact(4));
            for (v, w) in xs.remainder().iter().zip(ss.remainder()) {
                rest = bigger(rest, (v * w).abs());
            }
            for (c, d) in xs.zip(ss) {
                for ((m, v), w) in acc.iter_mut().zip(c).zip(d) {
                    *m = bigger(*m, (v * w).abs());
                }
            }
        }
    }
    bigger(bigger(bigger(acc[0], acc[1]), bigger(acc[2], acc[3])), rest)
}

/// `Σ a_i b_i` with four partial sums (a single running sum is bound by the
/// latency of one addition per term).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for i in 0..4 {
            s[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// Copies the upper triangle of `h` into its lower triangle.
pub fn mirror_upper(h: &mut [f64], m: usize) {
    for j in 0..m {
        for k in j + 1..m {
            h[k * m + j] = h[j * m + k];
        }
    }
}

/// `C = A B` for row-major `A (r × k)`, `B (k × c)`.
pub fn matmul(a: &[f64], b: &[f64], r: usize, k: usize, c: usize) -> Vec<f64> {
    let mut out = vec![0.0; r * c];
    for i in 0..r {
        for l in 0..k {
            let x = a[i * k + l];
            for j in 0..c {
                out[i * c + j] += x * b[l * c + j];
            }
        }
    }
    out
}

/// The transpose of a row-major `r × c` matrix.
pub fn transpose(a: &[f64], r: usize, c: usize) -> Vec<f64> {
    let mut out = vec![0.0; r * c];
    for i in 0..r {
        for j in 0..c {
            out[j * r + i] = a[i * c + j];
        }
    }
    out
}

/// The trace of a square `n × n` matrix.
pub fn trace(a: &[f64], n: usize) -> f64 {
    (0..n).map(|i| a[i * n + i]).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// `max_scaled` is the fold of `f64::max` from 0, NaN entries skipped,
    /// for every length modulo the four lanes.
    #[wasm_bindgen_test(unsupported = test)]
    fn max_scaled_is_the_max_fold() {
        let x = [
            0.5,
            -3.0,
            f64::NAN,
            2.0,
            -0.0,
            7.5,
            -7.75,
            1.0,
            f64::NAN,
            4.0,
            -9.0,
        ];
        let s = [2.0, 1.0, 1.0, -4.0, 3.0, 1.0, 1.0, 0.5, 2.0, 2.0, 0.25];
        for n in 0..=x.len() {
            let plain = x[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scaled = (0..n).fold(0.0f64, |m, i| m.max((x[i] * s[i]).abs()));
            assert_eq!(max_scaled(&x[..n], None).to_bits(), plain.to_bits(), "{n}");
            let got = max_scaled(&x[..n], Some(&s[..n]));
            assert_eq!(got.to_bits(), scaled.to_bits(), "{n}");
        }
        assert_eq!(max_scaled(&x, None).to_bits(), 9.0f64.to_bits());
        assert_eq!(max_scaled(&x, Some(&s)).to_bits(), 8.0f64.to_bits());
        assert_eq!(max_scaled(&[f64::NAN; 5], None).to_bits(), 0.0f64.to_bits());
    }
}
