//! The baseline bandit rules against their closed forms and defining
//! properties, and the regret runs they play against the literature's
//! figures, natively and under Node.

use eppo::bandit::baselines::{
    epsilon_greedy_policy, epsilon_schedule, exp3_gamma, exp3_policy, exp3_update,
    gaussian_posterior, kl_ucb_budget, kl_ucb_gaussian, softmax_policy, tsallis_inf_eta,
    tsallis_inf_policy, tsallis_inf_update, unit_reward,
};
use eppo::bandit::learner::LearnerName;
use eppo::bandit::regret::{Curve, Protocol, Regret};
use eppo::core::parallel::Execution;
use eppo::core::termination::Termination;
use wasm_bindgen_test::wasm_bindgen_test;

const Q10: [f64; 10] = [0.3, -1.2, 1.5, 0.1, -0.4, 0.9, -2.0, 0.5, 1.1, -0.7];

fn sum(v: &[f64]) -> f64 {
    v.iter().sum()
}

#[wasm_bindgen_test(unsupported = test)]
fn the_gaussian_posterior_is_the_sequential_bayes_update() {
    let rewards = [0.7, -0.2, 1.3, 0.4, 0.9];
    let (mu0, var0, noise_var) = (0.0, 1.0, 0.25);
    // One observation at a time: m ← (m/v + r/σ²)/(1/v + 1/σ²), v ← 1/(1/v + 1/σ²).
    let (mut m, mut v) = (mu0, var0);
    for (n, &r) in rewards.iter().enumerate() {
        let precision = 1.0 / v + 1.0 / noise_var;
        m = (m / v + r / noise_var) / precision;
        v = 1.0 / precision;
        let s: f64 = rewards[..=n].iter().sum();
        let (pm, pv) = gaussian_posterior(mu0, var0, noise_var, n as u64 + 1, s);
        assert!(
            (pm - m).abs() < 1e-15 && (pv - v).abs() < 1e-15,
            "{n}: {pm} {pv} vs {m} {v}"
        );
    }
    assert_eq!(gaussian_posterior(0.3, 2.0, 0.25, 0, 0.0), (0.3, 2.0));
    // A flat prior leaves the sample mean with variance σ²/n.
    let (m, v) = gaussian_posterior(0.0, 1e300, 0.25, 4, 2.0);
    assert!((m - 0.5).abs() < 1e-15 && (v - 0.0625).abs() < 1e-15);
}

#[wasm_bindgen_test(unsupported = test)]
fn without_noise_the_posterior_is_the_sample_mean_with_no_spread() {
    assert_eq!(gaussian_posterior(0.0, 1.0, 0.0, 4, 2.0), (0.5, 0.0));
    // Noise too small for 1/σ² (σ = 1e-160): the sample mean, not NaN.
    let (m, v) = gaussian_posterior(0.0, 1.0, 1e-320, 4, 2.0);
    assert!(
        (m - 0.5).abs() < 1e-15 && (0.0..1e-300).contains(&v),
        "{m} {v}"
    );
    // Before the first reward it is the prior, noise or not.
    assert_eq!(gaussian_posterior(0.3, 2.0, 0.0, 0, 0.0), (0.3, 2.0));
}

#[wasm_bindgen_test(unsupported = test)]
fn epsilon_greedy_shares_the_greedy_mass_among_ties() {
    let mut p = [0.0; 4];
    epsilon_greedy_policy(&[0.0, 1.0, 1.0, -3.0], 0.1, &mut p);
    assert!((sum(&p) - 1.0).abs() < 1e-15);
    assert!((p[0] - 0.025).abs() < 1e-15 && (p[3] - 0.025).abs() < 1e-15);
    assert!((p[1] - (0.025 + 0.45)).abs() < 1e-15 && (p[1] - p[2]).abs() < 1e-15);
    // ε = 0 is greedy, ε = 1 uniform; estimates that start at 0 tie everywhere.
    epsilon_greedy_policy(&[0.0, 2.0, 1.0, -3.0], 0.0, &mut p);
    assert_eq!(p, [0.0, 1.0, 0.0, 0.0]);
    epsilon_greedy_policy(&[0.0, 2.0, 1.0, -3.0], 1.0, &mut p);
    assert_eq!(p, [0.25; 4]);
    epsilon_greedy_policy(&[0.0; 4], 0.1, &mut p);
    assert!(p.iter().all(|&x| (x - 0.25).abs() < 1e-15));
    assert_eq!(epsilon_schedule(5.0, 1), 1.0);
    assert_eq!(epsilon_schedule(5.0, 10), 0.5);
}

#[wasm_bindgen_test(unsupported = test)]
fn exp3_mixes_gamma_uniform_and_its_update_is_the_importance_weighted_gain() {
    // Auer et al. (2002), Corollary 3.2: γ = √(K ln K / ((e − 1) T)).
    let g = exp3_gamma(10, 1000);
    let want = (10.0 * 10f64.ln() / ((std::f64::consts::E - 1.0) * 1000.0)).sqrt();
    assert!((g - want).abs() < 1e-15, "{g} vs {want}");
    assert_eq!(exp3_gamma(10, 1), 1.0);
    // Log-weights far apart: no overflow, sums to 1, every arm at least γ/K.
    let log_w = [0.0, 800.0, -800.0, 799.0];
    let mut p = [0.0; 4];
    exp3_policy(&log_w, 0.2, &mut p);
    assert!((sum(&p) - 1.0).abs() < 1e-15, "{p:?}");
    assert!(p.iter().all(|&x| x >= 0.05 - 1e-17));
    let e = (-1f64).exp();
    assert!((p[1] - (0.8 / (1.0 + e) + 0.05)).abs() < 1e-15);
    // w_i ← w_i exp(γ x̂/K), x̂ = x/p_i.
    let mut lw = [0.0; 4];
    exp3_update(&mut lw, 2, 0.5, 0.25, 0.2);
    assert_eq!(lw, [0.0, 0.0, 0.2 * 2.0 / 4.0, 0.0]);
    assert_eq!(unit_reward(0.5, -3.0, 3.0), 3.5 / 6.0);
    assert_eq!(unit_reward(9.0, -3.0, 3.0), 1.0);
}

/// The Tsallis-INF normaliser by plain bisection on `Σ 4 (η (L − x))⁻² = 1`.
fn bisected_weights(losses: &[f64], eta: f64) -> Vec<f64> {
    let lmin = losses.iter().copied().fold(f64::INFINITY, f64::min);
    let (mut lo, mut hi) = (lmin - 1e6, lmin - 1e-300);
    let total = |x: f64| -> f64 { losses.iter().map(|&l| 4.0 / (eta * (l - x)).powi(2)).sum() };
    for _ in 0..400 {
        let mid = 0.5 * (lo + hi);
        if total(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    losses
        .iter()
        .map(|&l| 4.0 / (eta * (l - lo)).powi(2))
        .collect()
}

#[wasm_bindgen_test(unsupported = test)]
fn tsallis_inf_weights_sum_to_one_within_1e_12_and_match_bisection() {
    let cases: &[(&[f64], f64)] = &[
        (&Q10, 2.0),
        (&Q10, tsallis_inf_eta(2.0, 1000)),
        (&[0.0, 0.0, 0.0], 1.0),
        (&[0.0, 50.0, 120.0, 3.0], tsallis_inf_eta(4.0, 400)),
        (&[1e-9, 0.0, 1e4, 7.5, 7.5], 0.05),
    ];
    for &(losses, eta) in cases {
        let mut w = vec![0.0; losses.len()];
        assert_eq!(
            tsallis_inf_policy(losses, eta, &mut w),
            Termination::Converged
        );
        assert!(
            (sum(&w) - 1.0).abs() <= 1e-12,
            "{losses:?} {eta}: Σw = {}",
            sum(&w)
        );
        let b = bisected_weights(losses, eta);
        for (x, y) in w.iter().zip(&b) {
            assert!((x - y).abs() < 1e-10, "{losses:?}: {w:?} vs {b:?}");
        }
        // A smaller cumulative loss gets a larger weight.
        for i in 0..losses.len() {
            for j in 0..losses.len() {
                if losses[i] < losses[j] {
                    assert!(w[i] > w[j]);
                }
            }
        }
    }
    let mut w = [0.0; 3];
    tsallis_inf_policy(&[0.0, 0.0, 0.0], 1.0, &mut w);
    assert!(w.iter().all(|&x| (x - 1.0 / 3.0).abs() < 1e-13));
}

#[wasm_bindgen_test(unsupported = test)]
fn the_reduced_variance_estimate_is_unbiased() {
    // E over the played arm I ~ w of ℓ̂_i is ℓ_i, for every arm, whichever B_i applies.
    let losses = [0.2, 0.9, 0.0, 0.6];
    let eta = 0.4;
    let mut w = [0.0; 4];
    tsallis_inf_policy(&[0.0, 1.0, 3.0, 30.0], eta, &mut w);
    assert!(w.iter().any(|&x| x >= eta * eta) && w.iter().any(|&x| x < eta * eta));
    let mut mean = [0.0; 4];
    for arm in 0..4 {
        let mut est = [0.0; 4];
        tsallis_inf_update(&mut est, &w, eta, arm, losses[arm]);
        for (m, e) in mean.iter_mut().zip(est) {
            *m += w[arm] * e;
        }
    }
    for (m, l) in mean.iter().zip(losses) {
        assert!((m - l).abs() < 1e-12, "{mean:?} vs {losses:?}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn the_gaussian_kl_ucb_index_is_the_largest_q_within_the_budget() {
    for &(mean, n, t, sigma, c) in &[
        (0.3f64, 5u64, 100u64, 0.5f64, 0.0f64),
        (-1.2, 1, 2, 1.0, 3.0),
        (2.0, 400, 1000, 0.5, 3.0),
        (0.0, 3, 1, 1.0, 0.0),
    ] {
        let lt = (t as f64).ln();
        let budget = (lt + if lt > 1.0 { c * lt.ln() } else { 0.0 }).max(0.0);
        // Bisection for the largest q with n (q − μ)²/(2σ²) ≤ budget.
        let (mut lo, mut hi) = (mean, mean + 100.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if n as f64 * (mid - mean).powi(2) / (2.0 * sigma * sigma) <= budget {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let q = kl_ucb_gaussian(mean, n, kl_ucb_budget(t, c), sigma);
        assert!((q - lo).abs() < 1e-12, "{mean} {n} {t}: {q} vs {lo}");
    }
    assert_eq!(
        kl_ucb_gaussian(0.0, 0, kl_ucb_budget(10, 0.0), 1.0),
        f64::INFINITY
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn softmax_ratios_are_exp_of_value_gaps_over_tau() {
    let mut p = [0.0; 10];
    softmax_policy(&Q10, 0.5, &mut p);
    assert!((sum(&p) - 1.0).abs() < 1e-15);
    for i in 0..10 {
        for j in 0..10 {
            let want = ((Q10[i] - Q10[j]) / 0.5).exp();
            assert!((p[i] / p[j] / want - 1.0).abs() < 1e-13);
        }
    }
    // Huge values do not overflow; a tiny τ is greedy.
    let mut p = [0.0; 3];
    softmax_policy(&[1e300, 0.0, -1e300], 1.0, &mut p);
    assert_eq!(p, [1.0, 0.0, 0.0]);
    softmax_policy(&[0.1, 0.2, 0.0], 1e-6, &mut p);
    assert_eq!(p, [0.0, 1.0, 0.0]);
}

/// The regret runs of `learner` with `f` applied to its settings.
fn curve(learner: LearnerName, protocol: Protocol, runs: usize, f: impl Fn(&mut Regret)) -> Curve {
    let mut r = Regret {
        protocol,
        ..Regret::with_learner(learner, runs, 11)
    };
    f(&mut r);
    r.run(&mut Execution::new()).unwrap().curve
}

fn last100(v: &[f64]) -> f64 {
    v[v.len() - 100..].iter().sum::<f64>() / 100.0
}

#[wasm_bindgen_test(unsupported = test)]
fn epsilon_greedy_on_sutton_and_bartos_testbed_ends_near_their_figure_2_2() {
    // Their Fig. 2.2, ε = 0.1, 2000 runs: ≈ 1.4 average reward and ≈ 80% optimal action by step 1000.
    let c = curve(
        LearnerName::EpsilonGreedy,
        Protocol::SuttonBarto,
        2000,
        |_| {},
    );
    let (reward, optimal) = (last100(&c.average_reward), last100(&c.optimal_action));
    assert!((reward - 1.4).abs() < 0.08, "{reward}");
    assert!((optimal - 0.8).abs() < 0.04, "{optimal}");
    // Greedy (ε = 0) sticks to its first good arm: about a third of the runs find the best.
    let g = curve(
        LearnerName::EpsilonGreedy,
        Protocol::SuttonBarto,
        2000,
        |r| r.epsilon = Some(0.0),
    );
    assert!((last100(&g.optimal_action) - 0.35).abs() < 0.06);
    assert!(c.optimal_action.iter().all(|f| (0.0..=1.0).contains(f)));
}

#[wasm_bindgen_test(unsupported = test)]
fn gaussian_kl_ucb_with_unit_noise_and_no_log_log_term_plays_ucb1s_arms() {
    // n·(m − q)²/2 ≤ ln t gives q = m + √(2 ln t / n): UCB1's index when σ = 1.
    let kl = curve(LearnerName::KlUcb, Protocol::SuttonBarto, 50, |_| {});
    let ucb = curve(LearnerName::Ucb, Protocol::SuttonBarto, 50, |_| {});
    assert_eq!(kl, ucb);
    // With the paper's σ = 0.5 the index is tighter, and the regret lower.
    let kl = curve(LearnerName::KlUcb, Protocol::Paper, 200, |_| {});
    let ucb = curve(LearnerName::Ucb, Protocol::Paper, 200, |_| {});
    assert!(kl.mean[999] + kl.ci95[999] < ucb.mean[999] - ucb.ci95[999]);
}

#[wasm_bindgen_test(unsupported = test)]
fn on_the_papers_arms_thompson_regrets_least_and_exp3_most() {
    let at_end = |l| {
        let c = curve(l, Protocol::Paper, 200, |_| {});
        (c.mean[999], c.ci95[999])
    };
    let (thompson, ucb, exp3) = (
        at_end(LearnerName::Thompson),
        at_end(LearnerName::Ucb),
        at_end(LearnerName::Exp3),
    );
    // Bands apart: Thompson < UCB1 < Exp3 (made for adversarial rewards, it explores γ ≈ 19% of the time).
    assert!(
        thompson.0 + thompson.1 < ucb.0 - ucb.1,
        "{thompson:?} {ucb:?}"
    );
    assert!(ucb.0 + ucb.1 < exp3.0 - exp3.1, "{ucb:?} {exp3:?}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_learner_keeps_its_own_options_and_drops_the_others() {
    let all = Regret {
        epsilon: Some(0.2),
        tau: Some(0.3),
        ucb_c: Some(1.0),
        ..Regret::default()
    };
    assert!(all.check().is_err(), "the α learner has none of them");
    let softmax = all.for_learner(LearnerName::Softmax);
    assert_eq!(
        (softmax.tau, softmax.epsilon, softmax.ucb_c),
        (Some(0.3), None, None)
    );
    assert_eq!(
        softmax.check().unwrap().learner(),
        eppo::bandit::learner::Learner::Softmax { tau: 0.3 }
    );
    // `ucb` is the UCB learner, whatever its α.
    let ucb = Regret {
        ucb: true,
        ..Regret::default()
    };
    assert_eq!(ucb.learner_name(), LearnerName::Ucb);
    assert_eq!(
        Regret {
            alpha: None,
            ..Regret::default()
        }
        .learner_name(),
        LearnerName::Ucb
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn tsallis_inf_weights_are_one_alpha_half_step_from_uniform_on_the_negated_cumulative_losses() {
    // f*′(y) = (1 − y/2)⁻² at α = ½, so π₀ f*′((Q − λ)/η) from π₀ = 1/K with Q = −L̂
    // is 4η²/(K (L̂ − x)²): Tsallis-INF's 4/(η_t (L̂ − x))² when η = √K/η_t.
    let mut x = 0x2545_f491_4f6c_dd1d_u64;
    for t in [1u64, 10, 400] {
        let losses: Vec<f64> = (0..20)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 * 3.0 * t as f64 / 10.0
            })
            .collect();
        let eta_t = tsallis_inf_eta(2.0, t);
        let mut w = vec![0.0; 20];
        assert!(tsallis_inf_policy(&losses, eta_t, &mut w).converged());
        let q: Vec<f64> = losses.iter().map(|l| -l).collect();
        let step = eppo::bandit::improve(&eppo::bandit::uniform(20), &q, 0.5, 20f64.sqrt() / eta_t)
            .unwrap();
        for (a, b) in w.iter().zip(&step.policy) {
            assert!((a - b).abs() < 1e-12, "t = {t}: {a} vs {b}");
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn the_tsallis_inf_normaliser_converges_at_every_step_across_the_rates_range() {
    let range = eppo::core::ranges::LEARNER_REALS
        .iter()
        .find(|r| r.name == "tsallis_rate")
        .unwrap();
    let mut x = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for rate in [range.min, 0.1, 2.0, 4.0, range.max] {
        // A 20-armed run of 2000 steps whose arm 0 loses least.
        let mut losses = vec![0.0; 20];
        let mut w = vec![0.0; 20];
        for t in 1..=2000 {
            let eta = tsallis_inf_eta(rate, t);
            assert!(
                tsallis_inf_policy(&losses, eta, &mut w).converged(),
                "rate {rate}, t {t}"
            );
            let (u, mut a, mut cdf) = (uniform(), 0, w[0]);
            while cdf < u && a < 19 {
                a += 1;
                cdf += w[a];
            }
            let loss = if a == 0 { 0.3 } else { 0.6 } * uniform() * 2.0;
            tsallis_inf_update(&mut losses, &w, eta, a, loss.min(1.0));
        }
    }
}
