//! Dense linear solves for the small systems here (≤ a few hundred unknowns).

/// Solves `A x = b` in place by LU with partial pivoting; `a` is row-major
/// `n × n` and is overwritten, `b` becomes `x`. Returns `false` when a pivot
/// is below `tol` times the largest entry of `A` (numerically singular).
pub fn lu_solve(a: &mut [f64], b: &mut [f64], n: usize, tol: f64) -> bool {
    debug_assert_eq!(a.len(), n * n);
    let scale = a
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for k in 0..n {
        let (p, pv) = (k..n)
            .map(|r| (r, a[r * n + k].abs()))
            .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
        if pv <= tol * scale {
            return false;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let inv = 1.0 / a[k * n + k];
        for r in k + 1..n {
            let f = a[r * n + k] * inv;
            if f != 0.0 {
                for j in k + 1..n {
                    a[r * n + j] -= f * a[k * n + j];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= a[k * n + j] * b[j];
        }
        b[k] = s / a[k * n + k];
    }
    true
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
        let scale = a
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE);
        let mut piv = vec![0; n];
        for k in 0..n {
            let (p, pv) = (k..n)
                .map(|r| (r, a[r * n + k].abs()))
                .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
            if pv.is_nan() || pv <= tol * scale || !pv.is_finite() {
                return None;
            }
            piv[k] = p;
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
            }
            let inv = 1.0 / a[k * n + k];
            for r in k + 1..n {
                let f = a[r * n + k] * inv;
                a[r * n + k] = f;
                if f != 0.0 {
                    for j in k + 1..n {
                        a[r * n + j] -= f * a[k * n + j];
                    }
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
        for k in 0..n {
            let bk = b[k];
            if bk != 0.0 {
                for r in k + 1..n {
                    b[r] -= a[r * n + k] * bk;
                }
            }
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            for j in k + 1..n {
                s -= a[k * n + j] * b[j];
            }
            b[k] = s / a[k * n + k];
        }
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
