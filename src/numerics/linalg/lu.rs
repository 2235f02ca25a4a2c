//! LU with partial pivoting: one solve in place ([`lu_solve`]) or a kept
//! factorisation for several right-hand sides ([`Lu`]).

use super::max_scaled;

/// Solves `A x = b` in place by LU with partial pivoting; `a` is row-major
/// `n × n` and is overwritten, `b` becomes `x`. Returns `false` when a pivot
/// is below `tol` times the largest entry of `A` (numerically singular).
pub fn lu_solve(a: &mut [f64], b: &mut [f64], n: usize, tol: f64) -> bool {
    debug_assert_eq!(a.len(), n * n);
    let scale = max_scaled(a, None).max(f64::MIN_POSITIVE);
    for k in 0..n {
        let (p, pv) = pivot(a, n, k);
        if pv <= tol * scale {
            return false;
        }
        if p != k {
            swap_rows(a, n, k, p);
            b.swap(k, p);
        }
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let row_k = &top[k * n..];
        let inv = 1.0 / row_k[k];
        let (b_top, b_bottom) = b.split_at_mut(k + 1);
        let bk = b_top[k];
        for (row, br) in bottom.chunks_exact_mut(n).zip(b_bottom) {
            let f = row[k] * inv;
            if f != 0.0 {
                eliminate(&mut row[k + 1..], f, &row_k[k + 1..]);
                *br -= f * bk;
            }
        }
    }
    back_substitute(a, b, n);
    true
}

/// The row `p ≥ k` with the largest `|a[p][k]|` (the first on ties), and that
/// magnitude.
fn pivot(a: &[f64], n: usize, k: usize) -> (usize, f64) {
    a[k * n + k..]
        .iter()
        .step_by(n)
        .enumerate()
        .map(|(o, x)| (k + o, x.abs()))
        .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best })
}

/// Swaps rows `k < p` of the row-major `n`-column matrix `a`.
fn swap_rows(a: &mut [f64], n: usize, k: usize, p: usize) {
    let (top, bottom) = a.split_at_mut(p * n);
    top[k * n..(k + 1) * n].swap_with_slice(&mut bottom[..n]);
}

/// `row ← row − f · pivot`, entry by entry (iterators rather than indices:
/// no bounds checks in the O(n³) loop, and it vectorises on both targets
/// with the same bits as the scalar loop).
fn eliminate(row: &mut [f64], f: f64, pivot: &[f64]) {
    for (x, &u) in row.iter_mut().zip(pivot) {
        *x -= f * u;
    }
}

/// Solves `U x = b` in place, `U` the upper triangle of the row-major
/// `n × n` matrix `a` (diagonal included), from the last row up.
fn back_substitute(a: &[f64], b: &mut [f64], n: usize) {
    for k in (0..n).rev() {
        let (head, tail) = b.split_at_mut(k + 1);
        let row = &a[k * n + k + 1..(k + 1) * n];
        let mut s = head[k];
        for (u, x) in row.iter().zip(tail.iter()) {
            s -= u * x;
        }
        head[k] = s / a[k * n + k];
    }
}

/// An LU factorisation with partial pivoting, kept so that one matrix can be
/// solved against several right-hand sides (iterative refinement).
#[derive(Debug, Clone)]
pub struct Lu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
}

impl Lu {
    /// Factors the row-major `n × n` matrix `a`; `None` when a pivot is below
    /// `tol` times the largest entry (numerically singular) or not finite.
    pub fn new(mut a: Vec<f64>, n: usize, tol: f64) -> Option<Lu> {
        debug_assert_eq!(a.len(), n * n);
        let scale = max_scaled(&a, None).max(f64::MIN_POSITIVE);
        let mut piv = vec![0; n];
        for k in 0..n {
            let (p, pv) = pivot(&a, n, k);
            if pv.is_nan() || pv <= tol * scale || !pv.is_finite() {
                return None;
            }
            piv[k] = p;
            if p != k {
                swap_rows(&mut a, n, k, p);
            }
            let (top, bottom) = a.split_at_mut((k + 1) * n);
            let row_k = &top[k * n..];
            let inv = 1.0 / row_k[k];
            for row in bottom.chunks_exact_mut(n) {
                let f = row[k] * inv;
                row[k] = f;
                if f != 0.0 {
                    eliminate(&mut row[k + 1..], f, &row_k[k + 1..]);
                }
            }
        }
        Some(Lu { n, a, piv })
    }

    /// Overwrites `b` with `A⁻¹ b`.
    pub fn solve(&self, b: &mut [f64]) {
        let (n, a) = (self.n, &self.a);
        // The rows were swapped whole (multipliers included), so the stored
        // L belongs to the final order: permute b completely first.
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        // (The last row has nothing below it.)
        for k in 0..n.saturating_sub(1) {
            let (head, tail) = b.split_at_mut(k + 1);
            let bk = head[k];
            if bk != 0.0 {
                let column = a[(k + 1) * n + k..].iter().step_by(n);
                for (br, l) in tail.iter_mut().zip(column) {
                    *br -= l * bk;
                }
            }
        }
        back_substitute(a, b, n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn solves_and_detects_singularity() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut b = vec![5.0, 3.0, 6.0];
        assert!(lu_solve(&mut a, &mut b, 3, 1e-14));
        // x = (1.5, 1.5, 1.5)? check against A x = b directly.
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        for r in 0..3 {
            let s: f64 = (0..3).map(|j| a0[r * 3 + j] * b[j]).sum();
            assert!((s - [5.0, 3.0, 6.0][r]).abs() < 1e-14);
        }
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!lu_solve(&mut s, &mut [1.0, 2.0], 2, 1e-12));
        let lu = Lu::new(a0.to_vec(), 3, 1e-14).unwrap();
        let mut x = vec![5.0, 3.0, 6.0];
        lu.solve(&mut x);
        for (xi, bi) in x.iter().zip(&b) {
            assert!((xi - bi).abs() < 1e-14);
        }
        assert!(Lu::new(vec![1.0, 2.0, 2.0, 4.0], 2, 1e-12).is_none());
        // A 4 × 4 system whose pivots move rows more than once.
        let m = [
            1e-3, 2.0, 0.0, 1.0, 3.0, 0.5, 1.0, 0.0, 0.0, 4.0, 2.0, 1.0, 5.0, 0.0, 1.0, 3.0,
        ];
        let rhs = [1.0, 2.0, 3.0, 4.0];
        let lu = Lu::new(m.to_vec(), 4, 1e-14).unwrap();
        let mut x = rhs.to_vec();
        lu.solve(&mut x);
        for r in 0..4 {
            let s: f64 = (0..4).map(|j| m[r * 4 + j] * x[j]).sum();
            assert!((s - rhs[r]).abs() < 1e-13, "row {r}: {s}");
        }
    }
}
