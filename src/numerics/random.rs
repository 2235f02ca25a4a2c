//! Portable seeded randomness: ChaCha8 streams (the same numbers natively, under
//! Node and in the browser), standard normals, and categorical draws.
//!
//! Public: the seeded [`stream`]s, [`Gauss`], [`normals`] and [`Categorical`]
//! that experiments and tests draw from, and [`os_seed`] for unseeded runs.

#![deny(clippy::float_cmp)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::core::error::{check_finite_vec, DistributionReason, Error};
use crate::numerics::fastmath;

/// The generator for stream `stream` of experiment `seed`.
pub fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// Stream `stream` of experiment `seed` as [`stream`] draws it (the same
/// numbers, bit for bit), with a faster block function on wasm32: there
/// `rand_chacha` has no SIMD code (natively it uses SSE2/AVX2) and its
/// portable one took a fifth of the sampled policy iteration's time, three
/// times its share natively. On wasm32 the four blocks of each 256-byte
/// refill are computed side by side in simd128 lanes (`wasm_chacha`);
/// natively this is `rand_chacha`'s generator itself.
#[derive(Clone)]
pub(crate) struct Stream {
    #[cfg(not(target_arch = "wasm32"))]
    inner: ChaCha8Rng,
    #[cfg(target_arch = "wasm32")]
    inner: rand::rand_core::block::BlockRng<wasm_chacha::Core>,
}

impl std::fmt::Debug for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // As rand_chacha's: the key is not shown.
        f.write_str("Stream {}")
    }
}

impl Stream {
    /// The generator for stream `stream` of experiment `seed`.
    pub fn new(seed: u64, stream_id: u64) -> Stream {
        #[cfg(not(target_arch = "wasm32"))]
        return Stream {
            inner: stream(seed, stream_id),
        };
        #[cfg(target_arch = "wasm32")]
        Stream {
            inner: rand::rand_core::block::BlockRng::new(wasm_chacha::Core::new(
                ChaCha8Rng::seed_from_u64(seed).get_seed(),
                stream_id,
                0,
            )),
        }
    }
}

impl rand::RngCore for Stream {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        self.inner.next_u32()
    }
    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        self.inner.fill_bytes(dst);
    }
}

/// ChaCha with 8 rounds (Bernstein 2008) for wasm32's simd128: the state
/// words of four consecutive blocks side by side, one block per lane, so
/// that the quarter rounds are lane-wise additions, xors and rotations, with
/// no data moving between lanes (the rotations by 16 and 8 bits are byte
/// shuffles within each lane). The key and the 64-bit stream id are the state's words 4–11
/// and 14–15, the 64-bit block counter words 12–13, as in `rand_chacha`,
/// whose output order (block after block, each in word order) this keeps.
/// The lane arithmetic is written once over `[u32; 4]` lanes (the portable
/// reference, tested natively against `rand_chacha`) and once over `v128`.
// Natively only the tests use it ([`Stream`] is rand_chacha's generator there).
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
pub(crate) mod wasm_chacha {
    /// The words "expand 32-byte k".
    const SIGMA: [u32; 4] = [0x6170_7865, 0x3320_646e, 0x7962_2d32, 0x6b20_6574];
    /// Double rounds of ChaCha8.
    const DOUBLE_ROUNDS: usize = 4;

    /// 64 words: four blocks.
    #[derive(Clone)]
    pub struct Words(pub [u32; 64]);

    impl Default for Words {
        fn default() -> Self {
            Words([0; 64])
        }
    }
    impl AsRef<[u32]> for Words {
        fn as_ref(&self) -> &[u32] {
            &self.0
        }
    }
    impl AsMut<[u32]> for Words {
        fn as_mut(&mut self) -> &mut [u32] {
            &mut self.0
        }
    }

    /// Key, stream and the next block's counter.
    #[derive(Clone)]
    pub(crate) struct Core {
        key: [u32; 8],
        stream: u64,
        block: u64,
    }

    impl Core {
        /// From rand_chacha's 32-byte seed (the key, little-endian words).
        pub fn new(seed: [u8; 32], stream: u64, block: u64) -> Core {
            let mut key = [0; 8];
            for (k, b) in key.iter_mut().zip(seed.chunks_exact(4)) {
                *k = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
            Core { key, stream, block }
        }

        /// The 16 initial state words of blocks `block … block + 3`, lane j
        /// holding block `block + j`.
        fn state(&self) -> [[u32; 4]; 16] {
            let mut x = [[0; 4]; 16];
            for (i, w) in SIGMA.iter().chain(&self.key).enumerate() {
                x[i] = [*w; 4];
            }
            let n: [u64; 4] = std::array::from_fn(|j| self.block.wrapping_add(j as u64));
            x[12] = n.map(|n| n as u32);
            x[13] = n.map(|n| (n >> 32) as u32);
            x[14] = [self.stream as u32; 4];
            x[15] = [(self.stream >> 32) as u32; 4];
            x
        }
    }

    /// The quarter rounds of one double round on the words `x` (columns,
    /// then diagonals), over any lane type.
    macro_rules! double_round {
        ($x:ident, $add:ident, $xor:ident, $rotl:ident) => {
            for (a, b, c, d) in [
                (0, 4, 8, 12),
                (1, 5, 9, 13),
                (2, 6, 10, 14),
                (3, 7, 11, 15),
                (0, 5, 10, 15),
                (1, 6, 11, 12),
                (2, 7, 8, 13),
                (3, 4, 9, 14),
            ] {
                $x[a] = $add($x[a], $x[b]);
                $x[d] = $rotl::<16>($xor($x[d], $x[a]));
                $x[c] = $add($x[c], $x[d]);
                $x[b] = $rotl::<12>($xor($x[b], $x[c]));
                $x[a] = $add($x[a], $x[b]);
                $x[d] = $rotl::<8>($xor($x[d], $x[a]));
                $x[c] = $add($x[c], $x[d]);
                $x[b] = $rotl::<7>($xor($x[b], $x[c]));
            }
        };
    }

    /// Four blocks into `out` with plain `[u32; 4]` lanes: the reference the
    /// simd128 version is checked against, on every target.
    #[cfg(any(test, not(target_arch = "wasm32")))]
    pub(crate) fn blocks_portable(core: &Core, out: &mut [u32; 64]) {
        fn add(a: [u32; 4], b: [u32; 4]) -> [u32; 4] {
            std::array::from_fn(|j| a[j].wrapping_add(b[j]))
        }
        fn xor(a: [u32; 4], b: [u32; 4]) -> [u32; 4] {
            std::array::from_fn(|j| a[j] ^ b[j])
        }
        fn rotl<const N: u32>(a: [u32; 4]) -> [u32; 4] {
            a.map(|v| v.rotate_left(N))
        }
        let init = core.state();
        let mut x = init;
        for _ in 0..DOUBLE_ROUNDS {
            double_round!(x, add, xor, rotl);
        }
        for (i, (v, v0)) in x.iter().zip(&init).enumerate() {
            let v = add(*v, *v0);
            for (j, w) in v.iter().enumerate() {
                out[16 * j + i] = *w;
            }
        }
    }

    /// Four blocks into `out` in simd128 lanes.
    #[cfg(target_arch = "wasm32")]
    fn blocks_simd(core: &Core, out: &mut [u32; 64]) {
        use std::arch::wasm32::{
            i8x16_shuffle, u32x4, u32x4_add, u32x4_extract_lane, u32x4_shl, u32x4_shr, v128,
            v128_or, v128_xor,
        };
        // Rotations by whole bytes are one byte shuffle of each lane
        // (little-endian: byte k of the result is byte k − N/8 mod 4).
        fn rotl<const N: u32>(a: v128) -> v128 {
            match N {
                16 => i8x16_shuffle::<2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13>(a, a),
                8 => i8x16_shuffle::<3, 0, 1, 2, 7, 4, 5, 6, 11, 8, 9, 10, 15, 12, 13, 14>(a, a),
                _ => v128_or(u32x4_shl(a, N), u32x4_shr(a, 32 - N)),
            }
        }
        let init = core.state().map(|[a, b, c, d]| u32x4(a, b, c, d));
        let mut x = init;
        for _ in 0..DOUBLE_ROUNDS {
            double_round!(x, u32x4_add, v128_xor, rotl);
        }
        for (i, (v, v0)) in x.iter().zip(&init).enumerate() {
            let v = u32x4_add(*v, *v0);
            out[i] = u32x4_extract_lane::<0>(v);
            out[16 + i] = u32x4_extract_lane::<1>(v);
            out[32 + i] = u32x4_extract_lane::<2>(v);
            out[48 + i] = u32x4_extract_lane::<3>(v);
        }
    }

    impl rand::rand_core::block::BlockRngCore for Core {
        type Item = u32;
        type Results = Words;

        fn generate(&mut self, results: &mut Words) {
            #[cfg(target_arch = "wasm32")]
            blocks_simd(self, &mut results.0);
            #[cfg(not(target_arch = "wasm32"))]
            blocks_portable(self, &mut results.0);
            self.block = self.block.wrapping_add(4);
        }
    }
}

/// Parses a seed, or `random` for one from the operating system.
///
/// # Errors
/// Not a non-negative integer.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    if s == "random" {
        return Ok(os_seed());
    }
    s.trim().parse().map_err(|_| {
        format!(
            "expected a non-negative integer or 'random', got '{}'",
            crate::core::error::printable(s)
        )
    })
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
/// let c = eppo::numerics::random::Categorical::new(&[0.0, 3.0, 1.0]).unwrap();
/// let mut rng = eppo::numerics::random::stream(1, 0);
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
                reason: DistributionReason::Negative {
                    index: i,
                    value: weights[i],
                },
            });
        }
        let mut cdf = vec![0.0; weights.len()];
        cumulative(weights, &mut cdf);
        let total = cdf[cdf.len() - 1];
        if !(total > 0.0 && total.is_finite()) {
            return Err(Error::NotDistribution {
                name: "weights",
                reason: DistributionReason::WeightSum(total),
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
pub(crate) fn cumulative(p: &[f64], cdf: &mut [f64]) {
    let mut s = 0.0;
    for (c, &x) in cdf.iter_mut().zip(p) {
        s += x;
        *c = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rand_core::block::BlockRngCore;
    use rand::RngCore;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// [`Stream`] draws rand_chacha's numbers: u64 and u32 draws mixed so
    /// that u64s also straddle the 64-word refills, over seeds and streams.
    #[wasm_bindgen_test(unsupported = test)]
    fn stream_draws_rand_chachas_numbers() {
        for (seed, id) in [
            (0, 0),
            (0, 1),
            (7, 2 * 399 + 1),
            (u64::MAX, u64::MAX),
            (3, 1 << 40),
        ] {
            let (mut ours, mut theirs) = (Stream::new(seed, id), stream(seed, id));
            for k in 0..3000 {
                if k % 7 == 3 {
                    assert_eq!(
                        ours.next_u32(),
                        theirs.next_u32(),
                        "seed {seed} stream {id}"
                    );
                } else {
                    assert_eq!(
                        ours.next_u64(),
                        theirs.next_u64(),
                        "seed {seed} stream {id}"
                    );
                }
            }
            assert_eq!(
                ours.random::<f64>().to_bits(),
                theirs.random::<f64>().to_bits()
            );
        }
    }

    /// The block function (simd128 on wasm32) against rand_chacha where the
    /// 64-bit block counter carries into its high word and where it wraps.
    #[wasm_bindgen_test(unsupported = test)]
    fn blocks_match_across_the_counters_carry_and_wrap() {
        let seed = ChaCha8Rng::seed_from_u64(11).get_seed();
        for block in [0, (1 << 32) - 2, u64::MAX - 1] {
            let mut core = wasm_chacha::Core::new(seed, 5, block);
            let mut ours = wasm_chacha::Words::default();
            core.generate(&mut ours);
            let mut portable = [0; 64];
            wasm_chacha::blocks_portable(&wasm_chacha::Core::new(seed, 5, block), &mut portable);
            let mut theirs = ChaCha8Rng::from_seed(seed);
            theirs.set_stream(5);
            theirs.set_word_pos(u128::from(block) * 16);
            for (k, (w, p)) in ours.0.iter().zip(&portable).enumerate() {
                assert_eq!(*w, theirs.next_u32(), "block {block} word {k}");
                assert_eq!(w, p);
            }
        }
    }
}
