//! Symmetric matrices: the rank-one accumulation `H += Σ_t u_t v_t v_tᵀ`,
//! Cholesky solves with damping, and the eigenvalue floor of a small
//! covariance (cyclic Jacobi).

/// Adds `Σ_t u_t v_t v_tᵀ` to the upper triangle of the `m × m` row-major `h`,
/// where `v` holds the rows `v_t` (length `m` each) and `u` the weights.
/// Samples with `u_t = 0` (clamped by κ) are skipped; the others are folded
/// eight at a time into each pass over `h`, so that `h` is read and written an
/// eighth as often as the samples are; nothing is allocated.
pub fn rank_one_upper(v: &[f64], m: usize, u: &[f64], h: &mut [f64]) {
    debug_assert_eq!(h.len(), m * m);
    rank_one(v, m, u, h, false);
}

/// [`rank_one_upper`] for the rows `(v_t, 1)` without forming them: `h` is
/// `(m + 1) × (m + 1)` and gains `Σ u_t v_t` in its last column and `Σ u_t` in
/// its corner (the same sums, to the bit, as over the bordered rows).
pub fn rank_one_upper_bordered(v: &[f64], m: usize, u: &[f64], h: &mut [f64]) {
    debug_assert_eq!(h.len(), (m + 1) * (m + 1));
    rank_one(v, m, u, h, true);
}

fn rank_one(v: &[f64], m: usize, u: &[f64], h: &mut [f64], border: bool) {
    debug_assert_eq!(v.len(), m * u.len());
    let p = m + usize::from(border);
    let mut live = u
        .iter()
        .enumerate()
        .filter(|&(_, &w)| w != 0.0)
        .map(|(t, _)| t);
    loop {
        let mut idx = [0usize; 8];
        let mut got = 0;
        for slot in idx.iter_mut() {
            match live.next() {
                Some(t) => {
                    *slot = t;
                    got += 1;
                }
                None => break,
            }
        }
        if got < 8 {
            for &t in &idx[..got] {
                let r = &v[t * m..(t + 1) * m];
                for j in 0..m {
                    let a = u[t] * r[j];
                    if a == 0.0 {
                        continue;
                    }
                    for (hk, &x) in h[j * p + j..j * p + m].iter_mut().zip(&r[j..]) {
                        *hk += a * x;
                    }
                    if border {
                        h[j * p + m] += a;
                    }
                }
                if border {
                    h[m * p + m] += u[t];
                }
            }
            return;
        }
        let r: [&[f64]; 8] = std::array::from_fn(|i| &v[idx[i] * m..(idx[i] + 1) * m]);
        let w: [f64; 8] = std::array::from_fn(|i| u[idx[i]]);
        for j in 0..m {
            let a: [f64; 8] = std::array::from_fn(|i| w[i] * r[i][j]);
            let row = &mut h[j * p + j..j * p + m];
            // Slices of the row's length: no bounds checks in the loop.
            let s: [&[f64]; 8] = std::array::from_fn(|i| &r[i][j..][..row.len()]);
            for (k, hk) in row.iter_mut().enumerate() {
                *hk += (a[0] * s[0][k] + a[1] * s[1][k])
                    + (a[2] * s[2][k] + a[3] * s[3][k])
                    + ((a[4] * s[4][k] + a[5] * s[5][k]) + (a[6] * s[6][k] + a[7] * s[7][k]));
            }
            if border {
                h[j * p + m] += sum8(&a);
            }
        }
        if border {
            h[m * p + m] += sum8(&w);
        }
    }
}

/// The eight-term sum in the order of [`rank_one`]'s inner loop.
#[inline]
fn sum8(a: &[f64; 8]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3]) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// In-place Cholesky `A = L Lᵀ` of a symmetric `n × n` row-major matrix (the
/// lower triangle of `a` becomes L). `false` if a pivot is not positive.
pub fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor from [`cholesky`].
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Factors `H + δI = LLᵀ` into `factor` (resized to `n²`) for the smallest δ
/// in `{0, 10⁻¹²d, 10⁻⁹d, …, 10³d}` (`d` the largest diagonal entry) whose
/// matrix factors. Returns δ, or `None` if none does (H not finite).
pub fn factor_damped(h: &[f64], n: usize, factor: &mut Vec<f64>) -> Option<f64> {
    let diag = (0..n).fold(0.0f64, |m, j| m.max(h[j * n + j].abs()));
    let diag = diag.max(f64::MIN_POSITIVE);
    let mut damp = 0.0;
    for _ in 0..6 {
        factor.clear();
        factor.extend_from_slice(h);
        for j in 0..n {
            factor[j * n + j] += damp;
        }
        if cholesky(factor, n) {
            return Some(damp);
        }
        damp = if damp == 0.0 {
            1e-12 * diag
        } else {
            damp * 1e3
        };
    }
    None
}

/// Solves `(H + δI) x = b` with δ from [`factor_damped`]; `x` holds `b` on
/// entry. `None` if H does not factor or the solution is not finite.
pub fn solve_damped(h: &[f64], n: usize, x: &mut [f64], scratch: &mut Vec<f64>) -> Option<f64> {
    let damp = factor_damped(h, n, scratch)?;
    cholesky_solve(scratch, n, x);
    x.iter().all(|v| v.is_finite()).then_some(damp)
}

/// Eigenvalues and eigenvectors (columns of the row-major `vectors`) of a
/// symmetric `n × n` matrix by cyclic Jacobi rotations.
fn symmetric_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut m = a.to_vec();
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..64 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i * n + j] * m[i * n + j])
            .sum();
        let scale: f64 = m.iter().map(|x| x * x).sum();
        if off <= 1e-30 * scale.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = m[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (m[q * n + q] - m[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (mkp, mkq) = (m[k * n + p], m[k * n + q]);
                    m[k * n + p] = c * mkp - s * mkq;
                    m[k * n + q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let (mpk, mqk) = (m[p * n + k], m[q * n + k]);
                    m[p * n + k] = c * mpk - s * mqk;
                    m[q * n + k] = s * mpk + c * mqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| m[i * n + i]).collect(), v)
}

/// Raises every eigenvalue of the symmetric `a` to at least `floor`:
/// `A ← V max(Λ, floor) Vᵀ`.
pub fn floor_eigenvalues(a: &mut [f64], n: usize, floor: f64) {
    let (vals, vecs) = symmetric_eigen(a, n);
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = (0..n)
                .map(|k| vecs[i * n + k] * vals[k].max(floor) * vecs[j * n + k])
                .sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::linalg::mirror_upper;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn rank_one_sum_matches_the_naive_sum() {
        // 7 samples (a tail only); 21 and 30 with every third weight 0
        // (skipped): 14 and 20 live samples, blocks of 8 and a tail.
        let m = 3;
        for n in [7, 21, 30] {
            let v: Vec<f64> = (0..n * m).map(|i| ((i * 37 % 11) as f64) - 5.0).collect();
            let u: Vec<f64> = (0..n)
                .map(|i| {
                    if n > 7 && i % 3 == 1 {
                        0.0
                    } else {
                        0.1 + i as f64
                    }
                })
                .collect();
            let mut h = vec![0.0; m * m];
            rank_one_upper(&v, m, &u, &mut h);
            mirror_upper(&mut h, m);
            for j in 0..m {
                for k in 0..m {
                    let s: f64 = (0..n).map(|t| u[t] * v[t * m + j] * v[t * m + k]).sum();
                    assert!((h[j * m + k] - s).abs() < 1e-12 * s.abs().max(1.0));
                }
            }
        }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn cholesky_solves_and_eigen_floor_holds() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let mut x = vec![1.0, 2.0, 3.0];
        let mut s = Vec::new();
        assert_eq!(solve_damped(&a, 3, &mut x, &mut s), Some(0.0));
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * x[j]).sum();
            assert!((r - [1.0, 2.0, 3.0][i]).abs() < 1e-13);
        }
        let (vals, _) = symmetric_eigen(&[2.0, 1.0, 1.0, 2.0], 2);
        let mut sorted = vals.clone();
        sorted.sort_by(f64::total_cmp);
        assert!((sorted[0] - 1.0).abs() < 1e-14 && (sorted[1] - 3.0).abs() < 1e-14);
        let mut c = vec![2.0, 1.0, 1.0, 2.0];
        floor_eigenvalues(&mut c, 2, 2.0);
        // Eigenvalues become (2, 3): C = [[2.5, 0.5], [0.5, 2.5]].
        assert!((c[0] - 2.5).abs() < 1e-13 && (c[1] - 0.5).abs() < 1e-13);
    }

    /// The bordered sum equals the plain one over the rows `(v_t, 1)` formed
    /// explicitly, to the bit (blocks of 8, a tail and skipped zero weights).
    #[wasm_bindgen_test(unsupported = test)]
    fn bordered_rank_one_is_the_sum_over_the_bordered_rows() {
        let (m, n) = (5, 29);
        let v: Vec<f64> = (0..n * m)
            .map(|i| ((i * 29 % 13) as f64) / 3.0 - 2.0)
            .collect();
        let u: Vec<f64> = (0..n)
            .map(|i| if i % 4 == 2 { 0.0 } else { 0.3 + i as f64 })
            .collect();
        let z: Vec<f64> = v
            .chunks_exact(m)
            .flat_map(|r| r.iter().copied().chain([1.0]))
            .collect();
        let (mut h, mut hz) = (vec![0.0; (m + 1) * (m + 1)], vec![0.0; (m + 1) * (m + 1)]);
        rank_one_upper_bordered(&v, m, &u, &mut h);
        rank_one_upper(&z, m + 1, &u, &mut hz);
        assert_eq!(h, hz);
        let total: f64 = u.iter().sum();
        assert!((h[m * (m + 1) + m] - total).abs() < 1e-12 * total);
    }
}
