//! Portable seeded randomness: ChaCha8 streams (the same numbers natively, under
//! Node and in the browser), standard normals, and categorical draws.

#![deny(clippy::float_cmp)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{check_finite_vec, Error};
use crate::fastmath;

/// The generator for stream `stream` of experiment `seed`.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// A fresh seed from the operating system (or the browser's crypto).
pub fn os_seed() -> u64 {
    let mut b = [0u8; 8];
    // An unavailable entropy source leaves a fixed, still valid seed.
    let _ = getrandom::fill(&mut b);
    u64::from_le_bytes(b)
}

/// Standard normal draws by the Box–Muller transform, caching the second value.
#[derive(Debug, Default, Clone)]
pub struct Gauss {
    spare: Option<f64>,
}

impl Gauss {
    /// One draw of N(0, 1): `√(−2 ln u₁)·cos(2π u₂)` for uniform `u₁ ∈ (0, 1]`,
    /// `u₂ ∈ [0, 1)`, keeping `√(−2 ln u₁)·sin(2π u₂)` for the next call.
    pub fn sample(&mut self, rng: &mut impl Rng) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln u1 is finite.
        let u1 = 1.0 - rng.random::<f64>();
        let u2 = rng.random::<f64>();
        let r = (-2.0 * fastmath::ln(u1)).sqrt();
        let (s, c) = fastmath::sin_cos(std::f64::consts::TAU * u2);
        self.spare = Some(r * s);
        r * c
    }
}

/// `k` standard normals from stream 0 of `seed`.
pub fn normals(k: usize, seed: u64) -> Vec<f64> {
    let mut rng = stream(seed, 0);
    let mut g = Gauss::default();
    (0..k).map(|_| g.sample(&mut rng)).collect()
}

/// Index drawn from the cumulative weights `cdf` (non-decreasing, last > 0).
/// Entries of zero weight are never drawn. Unchecked (crate-internal, it panics
/// on an empty slice): [`Categorical`] is the validated form.
pub(crate) fn categorical(cdf: &[f64], rng: &mut impl Rng) -> usize {
    let total = cdf[cdf.len() - 1];
    let u = rng.random::<f64>() * total;
    match cdf.iter().position(|&c| c > u) {
        Some(i) => i,
        // u rounded up to the total: take the last entry with weight.
        None => {
            let mut i = cdf.len() - 1;
            while i > 0 && cdf[i - 1] >= cdf[i] {
                i -= 1;
            }
            i
        }
    }
}

/// A categorical distribution over `0..k` with validated weights (statrs'
/// `Categorical::new`).
///
/// # Examples
/// ```
/// let c = eppo::sampling::Categorical::new(&[0.0, 3.0, 1.0]).unwrap();
/// let mut rng = eppo::sampling::stream(1, 0);
/// assert_ne!(c.sample(&mut rng), 0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Categorical {
    cdf: Vec<f64>,
}

impl Categorical {
    /// The distribution with probabilities proportional to `weights`.
    ///
    /// # Errors
    /// `weights` empty, with a non-finite or negative entry, or all zero.
    pub fn new(weights: &[f64]) -> Result<Categorical, Error> {
        check_finite_vec("weights", weights)?;
        if let Some(i) = weights.iter().position(|&w| w < 0.0) {
            return Err(Error::NotDistribution {
                name: "weights",
                reason: format!("entry {i} is {} < 0", weights[i]),
            });
        }
        let mut cdf = vec![0.0; weights.len()];
        cumulative(weights, &mut cdf);
        let total = cdf[cdf.len() - 1];
        if !(total > 0.0 && total.is_finite()) {
            return Err(Error::NotDistribution {
                name: "weights",
                reason: format!("entries sum to {total}, need a positive finite sum"),
            });
        }
        Ok(Categorical { cdf })
    }

    /// One index, drawn with probability `weights[i] / Σ weights`.
    pub fn sample(&self, rng: &mut impl Rng) -> usize {
        categorical(&self.cdf, rng)
    }
}

/// Fills `cdf` with the running sums of `p`.
pub fn cumulative(p: &[f64], cdf: &mut [f64]) {
    let mut s = 0.0;
    for (c, &x) in cdf.iter_mut().zip(p) {
        s += x;
        *c = s;
    }
}
