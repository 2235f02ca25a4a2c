//! The field's bandit algorithms beside the α updates: each learner's rule
//! as a pure function of its statistics, so that every rule is tested on its
//! own (the regret runs draw the randomness and keep the statistics).
//!
//! - Gaussian Thompson sampling: the conjugate posterior of each arm's mean.
//! - ε-greedy on sample means, with fixed ε or `ε_t = min(1, c/t)`.
//! - Exp3 (Auer, Cesa-Bianchi, Freund and Schapire 2002), rewards in [0, 1].
//! - Tsallis-INF (Zimmert and Seldin 2021): FTRL with the ½-Tsallis entropy.
//! - KL-UCB for Gaussian rewards of known noise (Garivier and Cappé 2011).
//! - Softmax (Boltzmann) exploration on sample means.

#![deny(clippy::float_cmp)]

use crate::core::termination::Termination;
use crate::numerics::fastmath;

/// The posterior `N(m, v)` of an arm's mean under the prior `N(μ₀, σ₀²)`
/// after `n` rewards of known noise variance `σ²` summing to `s`:
/// `1/v = 1/σ₀² + n/σ²` and `m = v (μ₀/σ₀² + s/σ²)`, computed as
/// `m = (μ₀σ² + sσ₀²)/(σ² + nσ₀²)`, `v = σ₀²σ²/(σ² + nσ₀²)`, which has no
/// `1/σ²` to overflow: without noise (σ = 0) it is the sample mean `(s/n, 0)`.
/// Before the first reward it is the prior.
pub fn gaussian_posterior(mu0: f64, var0: f64, noise_var: f64, n: u64, sum: f64) -> (f64, f64) {
    if n == 0 {
        return (mu0, var0);
    }
    let d = noise_var + n as f64 * var0;
    ((mu0 * noise_var + sum * var0) / d, var0 * noise_var / d)
}

/// ε-greedy's policy: `ε/K` on every arm plus `(1 − ε)/|G|` on each of the
/// greedy arms `G = argmax Q̂` (ties share, as Sutton and Barto break them
/// uniformly at random), written to `out`.
pub fn epsilon_greedy_policy(estimates: &[f64], epsilon: f64, out: &mut [f64]) {
    let k = estimates.len() as f64;
    let top = estimates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let ties = estimates.iter().filter(|&&q| q >= top).count() as f64;
    for (p, &q) in out.iter_mut().zip(estimates) {
        *p = epsilon / k
            + if q >= top {
                (1.0 - epsilon) / ties
            } else {
                0.0
            };
    }
}

/// The decaying exploration rate `ε_t = min(1, c/t)` of step `t ≥ 1`.
pub fn epsilon_schedule(c: f64, t: u64) -> f64 {
    (c / t as f64).min(1.0)
}

/// Exp3's exploration rate for a known horizon T (Auer et al. 2002,
/// Corollary 3.2 with g = T): `γ = min(1, √(K ln K / ((e − 1) T)))`.
pub fn exp3_gamma(arms: usize, horizon: usize) -> f64 {
    let k = arms as f64;
    (k * fastmath::ln(k) / ((std::f64::consts::E - 1.0) * horizon as f64))
        .sqrt()
        .min(1.0)
}

/// Exp3's policy from the log-weights `ln w`: `p = (1 − γ) w/Σw + γ/K`,
/// formed from `w_i/w_max` so that no weight overflows.
pub fn exp3_policy(log_w: &[f64], gamma: f64, out: &mut [f64]) {
    let k = log_w.len() as f64;
    let top = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut total = 0.0;
    for (p, &l) in out.iter_mut().zip(log_w) {
        *p = fastmath::exp(l - top);
        total += *p;
    }
    for p in out.iter_mut() {
        *p = (1.0 - gamma) * *p / total + gamma / k;
    }
}

/// Exp3's update after arm `arm`, played with probability `p_arm`, paid
/// `x ∈ [0, 1]`: `ln w_arm += γ x̂/K` with the importance-weighted `x̂ = x/p_arm`.
pub fn exp3_update(log_w: &mut [f64], arm: usize, x: f64, p_arm: f64, gamma: f64) {
    let k = log_w.len() as f64;
    log_w[arm] += gamma * (x / p_arm) / k;
}

/// A reward mapped to [0, 1] by the stated bound `[lo, hi]`, clipped there.
pub fn unit_reward(r: f64, lo: f64, hi: f64) -> f64 {
    ((r - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// Tsallis-INF's learning rate at step `t ≥ 1`: `η_t = c/√t` (Zimmert and
/// Seldin's Theorem 1: c = 2 with importance-weighted losses, 4 with the
/// reduced-variance ones).
pub fn tsallis_inf_eta(c: f64, t: u64) -> f64 {
    c / (t as f64).sqrt()
}

/// The most Newton steps of the Tsallis-INF normalisation.
const TSALLIS_MAX_STEPS: u32 = 100;

/// Tsallis-INF's policy (Zimmert and Seldin 2021, Algorithm 1, α = ½):
/// `w_i = 4 (η (L̂_i − x))⁻²` with the normaliser `x < min L̂` such that
/// `Σ w = 1`, for the cumulative loss estimates `L̂`. The sum is increasing and
/// convex in x, with the root in `[min L̂ − 2√K/η, min L̂ − 2/η]` (where the
/// largest term is `1/K` and 1); Newton's method inside that bracket, with
/// bisection whenever a step leaves it, stops when `|Σ w − 1| ≤ 1e-13`.
/// Returns how it stopped; the weights are `w` as solved (not rescaled).
pub fn tsallis_inf_policy(losses: &[f64], eta: f64, w: &mut [f64]) -> Termination {
    let k = losses.len() as f64;
    let lmin = losses.iter().copied().fold(f64::INFINITY, f64::min);
    let (mut lo, mut hi) = (lmin - 2.0 * k.sqrt() / eta, lmin - 2.0 / eta);
    let mut x = lo;
    for _ in 0..TSALLIS_MAX_STEPS {
        let (mut sum, mut slope) = (0.0, 0.0);
        for (wi, &l) in w.iter_mut().zip(losses) {
            let d = eta * (l - x);
            *wi = 4.0 / (d * d);
            sum += *wi;
            slope += 2.0 * eta * *wi / d;
        }
        let h = sum - 1.0;
        if h.abs() <= 1e-13 {
            return Termination::Converged;
        }
        if h < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let next = x - h / slope;
        x = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    Termination::IterationCap
}

/// Tsallis-INF's reduced-variance loss estimate (Zimmert and Seldin 2021,
/// eq. (11)), added to the cumulative estimates: with `B_i = ½·1[w_i ≥ η²]`,
/// `ℓ̂_i = 1[i = arm](ℓ − B_i)/w_i + B_i` for the played arm's loss `ℓ ∈ [0, 1]`.
pub fn tsallis_inf_update(losses: &mut [f64], w: &[f64], eta: f64, arm: usize, loss: f64) {
    for (i, (l, &wi)) in losses.iter_mut().zip(w).enumerate() {
        let b = if wi >= eta * eta { 0.5 } else { 0.0 };
        *l += if i == arm { (loss - b) / wi + b } else { b };
    }
}

/// KL-UCB's exploration budget at `t` pulls: `ln t + c ln ln t`, the
/// `ln ln t` term left out below t = e (where it is negative), floored at 0.
pub fn kl_ucb_budget(t: u64, c: f64) -> f64 {
    let lt = fastmath::ln(t as f64);
    (lt + if lt > 1.0 { c * fastmath::ln(lt) } else { 0.0 }).max(0.0)
}

/// KL-UCB's index for Gaussian rewards of known noise σ (Garivier and Cappé
/// 2011): the largest q with `n·KL(μ̂, q) ≤ budget` ([`kl_ucb_budget`]),
/// where `KL(μ̂, q) = (q − μ̂)²/(2σ²)`, so `q = μ̂ + σ √(2·budget/n)`. An arm
/// not yet pulled has index +∞.
pub fn kl_ucb_gaussian(mean: f64, n: u64, budget: f64, sigma: f64) -> f64 {
    if n == 0 {
        return f64::INFINITY;
    }
    mean + sigma * (2.0 * budget / n as f64).sqrt()
}

/// Boltzmann exploration: `p ∝ exp(Q̂/τ)`, formed from `Q̂ − max Q̂`.
pub fn softmax_policy(estimates: &[f64], tau: f64, out: &mut [f64]) {
    let top = estimates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut total = 0.0;
    for (p, &q) in out.iter_mut().zip(estimates) {
        *p = fastmath::exp((q - top) / tau);
        total += *p;
    }
    for p in out.iter_mut() {
        *p /= total;
    }
}
