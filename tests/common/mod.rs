//! What the library's integration tests share: the expectation `E_p[q]`, the
//! simplex tolerance and a relative comparison. Natively and under Node.
// Each test file is its own crate and uses a part of this module.
#![allow(dead_code)]

/// `|Σπ − 1|` allowed for every policy an update returns.
pub const NORMALISATION_TOL: f64 = 1e-12;

/// `E_p[q] = Σᵢ pᵢ qᵢ`.
pub fn expected(p: &[f64], q: &[f64]) -> f64 {
    p.iter().zip(q).map(|(p, q)| p * q).sum()
}

/// `|a − b| ≤ tol·(1 + max(|a|, |b|))`: relative for large values, absolute
/// near zero.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}
