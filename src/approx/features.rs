//! Features φ(s) of an observation `o ∈ ℝᵈ` (paper §3.3: `V^w(s) = wᵀφ(s)`).
//!
//! None of them contains a constant: a constant cancels in the critic's
//! `Δφ = φ(s') − φ(s)` (and makes its Hessian singular), and the actors carry
//! their own offset.
//! * one-hot: `φ_i(s) = [s = i]` for a tabular state index `o₀`;
//! * Gaussian RBF grid: `φ_j(o) = exp(−½ Σ_k ((o_k − c_jk)/h_k)²)` with centres on
//!   a regular grid over a box and widths `h_k` the grid spacing;
//! * random Fourier features: `φ_j(o) = √(2/D) cos(ω_jᵀo + b_j)` with
//!   `ω_jk ~ N(0, 1/σ_k²)` (σ_k the bandwidth per dimension) and `b_j ~ U[0, 2π)`,
//!   drawn from a seed (Rahimi & Recht's approximation of a Gaussian kernel);
//! * quadratic: `x_i x_j` (i ≤ j) followed by `x_i` (the value of an LQR policy
//!   with an offset lies in their span).
//!
//! Public: [`Features`] (its size, its input dimension and its evaluation);
//! the tasks build them, so the kind-specific constructors stay inside.

use crate::core::error::{check_finite_vec, Error, VectorReason};
use crate::numerics::fastmath;
use crate::numerics::random::{stream, Gauss};
use rand::Rng;

/// The most features a set may have.
pub(crate) const MAX_FEATURES: usize = 4096;

/// A feature map.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    kind: Kind,
    input: usize,
    len: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    OneHot,
    Rbf {
        centres: Vec<f64>,
        inv_width: Vec<f64>,
    },
    Fourier {
        /// `ω_jk` stored by input dimension (`omega[k·D + j]`), so that the
        /// loop over the features j runs over contiguous memory.
        omega: Vec<f64>,
        phase: Vec<f64>,
        scale: f64,
    },
    Quadratic,
}

fn too_many(len: usize) -> Result<(), Error> {
    if len == 0 || len > MAX_FEATURES {
        return Err(Error::Parameter {
            name: "features",
            value: len as f64,
            allowed: "between 1 and 4096 features",
        });
    }
    Ok(())
}

impl Features {
    /// One-hot features of `states` tabular states (observation: the index).
    ///
    /// # Errors
    /// `states` is 0 or above [`MAX_FEATURES`].
    pub(crate) fn one_hot(states: usize) -> Result<Features, Error> {
        too_many(states)?;
        Ok(Features {
            kind: Kind::OneHot,
            input: 1,
            len: states,
        })
    }

    /// A grid of `per_dim` Gaussian RBFs per dimension over the box
    /// `[low, high]`, widths equal to the spacing.
    ///
    /// # Errors
    /// Empty or mismatched bounds, `low ≥ high`, `per_dim < 2`, too many features.
    pub fn rbf_grid(low: &[f64], high: &[f64], per_dim: usize) -> Result<Features, Error> {
        check_finite_vec("low", low)?;
        check_finite_vec("high", high)?;
        if low.len() != high.len() || low.iter().zip(high).any(|(l, h)| l >= h) {
            return Err(Error::Vector {
                name: "high",
                reason: VectorReason::Rule(
                    "must have the length of low and exceed it in every entry",
                ),
            });
        }
        if per_dim < 2 {
            return Err(Error::Parameter {
                name: "per_dim",
                value: per_dim as f64,
                allowed: "at least 2",
            });
        }
        let d = low.len();
        let len = per_dim
            .checked_pow(d as u32)
            .filter(|&l| l <= MAX_FEATURES)
            .unwrap_or(0);
        too_many(len)?;
        let spacing: Vec<f64> = (0..d)
            .map(|k| (high[k] - low[k]) / (per_dim - 1) as f64)
            .collect();
        let mut centres = Vec::with_capacity(len * d);
        for j in 0..len {
            let mut idx = j;
            for k in 0..d {
                centres.push(low[k] + spacing[k] * (idx % per_dim) as f64);
                idx /= per_dim;
            }
        }
        Ok(Features {
            kind: Kind::Rbf {
                centres,
                inv_width: spacing.iter().map(|h| 1.0 / h).collect(),
            },
            input: d,
            len,
        })
    }

    /// `count` random Fourier features with bandwidth `bandwidth[k]` on input
    /// dimension k, drawn from `seed`.
    ///
    /// # Errors
    /// Empty or non-positive bandwidths, `count` out of range.
    pub(crate) fn fourier(bandwidth: &[f64], count: usize, seed: u64) -> Result<Features, Error> {
        check_finite_vec("bandwidth", bandwidth)?;
        if bandwidth.iter().any(|&b| b <= 0.0) {
            return Err(Error::Vector {
                name: "bandwidth",
                reason: VectorReason::Rule("entries must be positive"),
            });
        }
        too_many(count)?;
        let d = bandwidth.len();
        let mut rng = stream(seed, 0xF0F0);
        let mut g = Gauss::default();
        let mut omega = vec![0.0; count * d];
        let mut phase = Vec::with_capacity(count);
        for j in 0..count {
            for (k, &b) in bandwidth.iter().enumerate() {
                omega[k * count + j] = g.sample(&mut rng) / b;
            }
            phase.push(std::f64::consts::TAU * rng.random::<f64>());
        }
        Ok(Features {
            kind: Kind::Fourier {
                omega,
                phase,
                scale: (2.0 / count as f64).sqrt(),
            },
            input: d,
            len: count,
        })
    }

    /// Quadratic features of a `dim`-dimensional state: `dim(dim+1)/2`
    /// products then `dim` linear terms.
    ///
    /// # Errors
    /// `dim` is 0 or too large.
    pub(crate) fn quadratic(dim: usize) -> Result<Features, Error> {
        let len = dim * (dim + 1) / 2 + dim;
        too_many(len)?;
        Ok(Features {
            kind: Kind::Quadratic,
            input: dim,
            len,
        })
    }

    /// The number of features.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false (a feature map has at least one feature).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The observation dimension.
    pub fn input(&self) -> usize {
        self.input
    }

    /// Random Fourier features' parts `(ω, b, √(2/D))`, ω stored by input
    /// dimension (`ω_jk` at `k·D + j`); `None` for the other kinds.
    pub fn fourier_parts(&self) -> Option<(&[f64], &[f64], f64)> {
        match &self.kind {
            Kind::Fourier {
                omega,
                phase,
                scale,
            } => Some((omega, phase, *scale)),
            _ => None,
        }
    }

    /// Writes φ(o) into `out` (length [`Features::len`]). For one-hot, `o[0]`
    /// is the state index (an index out of range gives all zeros).
    pub fn eval(&self, o: &[f64], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len);
        match &self.kind {
            Kind::OneHot => {
                out.fill(0.0);
                let i = o[0] as usize;
                if o[0] >= 0.0 && i < self.len {
                    out[i] = 1.0;
                }
            }
            Kind::Rbf { centres, inv_width } => {
                let d = self.input;
                for (j, x) in out.iter_mut().enumerate() {
                    let c = &centres[j * d..(j + 1) * d];
                    let mut q = 0.0;
                    for k in 0..d {
                        let z = (o[k] - c[k]) * inv_width[k];
                        q += z * z;
                    }
                    *x = fastmath::exp(-0.5 * q);
                }
            }
            Kind::Fourier {
                omega,
                phase,
                scale,
            } => {
                // `a_j = b_j + Σ_k ω_jk o_k` (k in order), one input
                // dimension at a time over all j: the loops vectorise.
                out.copy_from_slice(phase);
                for (k, &ok) in o[..self.input].iter().enumerate() {
                    let w = &omega[k * self.len..(k + 1) * self.len];
                    for (x, &wk) in out.iter_mut().zip(w) {
                        *x += wk * ok;
                    }
                }
                for x in out.iter_mut() {
                    *x = scale * cos(*x);
                }
            }
            Kind::Quadratic => {
                let d = self.input;
                let mut j = 0;
                for a in 0..d {
                    for b in a..d {
                        out[j] = o[a] * o[b];
                        j += 1;
                    }
                }
                out[j..j + d].copy_from_slice(&o[..d]);
            }
        }
    }
}

/// `cos x` by reduction to `r = x − kπ ∈ [−π/2, π/2]` and the Taylor series
/// of `cos r` to `r²⁰` (truncation below `2·10⁻¹⁴`), `(−1)ᵏ cos r`. Branch-free, so
/// the feature loop vectorises, and the same bits natively and in wasm (the
/// platforms' `cos` may differ in the last bit). Accurate for `|x| < 10⁶`.
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    use std::f64::consts::PI;
    // Round to nearest by the 1.5·2⁵² trick (exact for |x/π| < 2⁵¹).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let k = (x * (1.0 / PI) + SHIFT) - SHIFT;
    // Two-part π for the reduction: PI_HI has 33 bits, so k·PI_HI is exact.
    const PI_HI: f64 = 3.141_592_653_468_251_2;
    const PI_LO: f64 = PI - PI_HI;
    let r = (x - k * PI_HI) - k * PI_LO;
    let r2 = r * r;
    // Σ_{j=0}^{10} (−1)ʲ r²ʲ/(2j)! by Horner in r².
    const C: [f64; 11] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
        1.0 / 2_432_902_008_176_640_000.0,
    ];
    let mut p = C[10];
    for c in C[..10].iter().rev() {
        p = p * r2 + c;
    }
    // (−1)ᵏ: k is an integer-valued float.
    let odd = k - 2.0 * ((k * 0.5 + SHIFT) - SHIFT);
    // odd ∈ {−1, 0, 1}; |odd| = 1 for odd k.
    p * (1.0 - 2.0 * odd.abs())
}

#[cfg(test)]
// The platform's functions as independent references.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn feature_maps_have_their_closed_forms() {
        let q = Features::quadratic(2).unwrap();
        let mut out = vec![0.0; 5];
        q.eval(&[2.0, 3.0], &mut out);
        assert_eq!(out, vec![4.0, 6.0, 9.0, 2.0, 3.0]);
        let h = Features::one_hot(4).unwrap();
        let mut out = vec![0.0; 4];
        h.eval(&[2.0], &mut out);
        assert_eq!(out, vec![0.0, 0.0, 1.0, 0.0]);
        let r = Features::rbf_grid(&[0.0, 0.0], &[1.0, 2.0], 3).unwrap();
        let mut out = vec![0.0; 9];
        r.eval(&[0.5, 1.0], &mut out);
        // centre (0.5, 1.0) is index 1 + 3·1 = 4.
        assert!((out[4] - 1.0).abs() < 1e-15);
        assert!((out[0] - (-0.5f64 * 2.0).exp()).abs() < 1e-15);
        // Fourier features approximate the Gaussian kernel: E φ(x)ᵀφ(y) = exp(−|x−y|²/(2σ²)).
        let f = Features::fourier(&[1.0], 4000, 3).unwrap();
        let (mut a, mut b) = (vec![0.0; 4000], vec![0.0; 4000]);
        f.eval(&[0.0], &mut a);
        f.eval(&[1.0], &mut b);
        let k: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((k - (-0.5f64).exp()).abs() < 0.05, "{k}");
        for i in -2000..2000 {
            let x = i as f64 * 0.0173;
            assert!((cos(x) - x.cos()).abs() < 5e-14, "{x}");
        }
        assert!(Features::rbf_grid(&[0.0], &[0.0], 3).is_err());
        assert!(Features::fourier(&[0.0], 10, 0).is_err());
        assert!(Features::one_hot(0).is_err());
    }
}
