//! The exact dual's derivatives, the certificates of exact policy iteration
//! over the α slider, the sampled fits against the paper's Fig. 4, and the
//! extremes of η and α, where no NaN is certified and the work stays bounded
//! (natively and under Node).

use eppo::core::parallel::Execution;
use eppo::core::termination::Termination;
use eppo::experiment::{ModeName, PolicyIteration};
use eppo::tabular::envs::EnvName;
use eppo::tabular::mdp::Mdp;
use eppo::tabular::policy_iteration::{Fit, Iteration, Runner};
use eppo::tabular::step::{
    Dual, Pair, MAX_EVALUATIONS, MAX_NEWTON, MAX_TRUST_EVALS, MAX_TRUST_EVALUATIONS,
};
use wasm_bindgen_test::wasm_bindgen_test;

/// The exact dual of `policy` on `mdp` (ρ₀ = μπ), as policy iteration builds it.
fn dual_of(mdp: &Mdp, policy: &[f64]) -> Dual {
    let mu = mdp.stationary(policy).unwrap();
    let k = mdp.actions();
    let mut pairs = Vec::new();
    for (s, &m) in mu.iter().enumerate() {
        for a in 0..k {
            if m * policy[s * k + a] > 0.0 {
                pairs.push(Pair {
                    state: s,
                    action: a,
                    base: m * policy[s * k + a],
                    reward: mdp.rewards()[s * k + a],
                    next: mdp.outcomes(s, a).iter().map(|o| (o.p, o.next)).collect(),
                });
            }
        }
    }
    let total: f64 = pairs.iter().map(|p| p.base).sum();
    for p in &mut pairs {
        p.base /= total;
    }
    Dual::new(mdp.states(), pairs)
}

/// The environment's Appendix B schedule in `mode` with `fit`, seed 0.
fn schedule(name: EnvName, alpha: f64, mode: ModeName, fit: Fit) -> PolicyIteration {
    PolicyIteration {
        mode,
        fit,
        ..PolicyIteration::exact(name, alpha)
    }
}

/// The constant trust region `D_α ≤ epsilon` in exact mode.
fn trust_region(name: EnvName, alpha: f64, epsilon: f64) -> PolicyIteration {
    PolicyIteration {
        epsilon: Some(epsilon),
        eta0: None,
        decay: None,
        ..PolicyIteration::exact(name, alpha)
    }
}

/// Every iteration of the first run of `n` iterations.
fn first(s: PolicyIteration, n: usize) -> Vec<Iteration> {
    PolicyIteration {
        iterations: Some(n),
        ..s
    }
    .run(&mut Execution::new())
    .unwrap()
    .iterations
}

/// Central differences of G and of ∂G/∂V match the analytic gradient and
/// Hessian, for α on both sides of 1 and for α > 1 with clamped pairs.
#[wasm_bindgen_test(unsupported = test)]
fn dual_gradient_and_hessian_match_finite_differences() {
    for name in [EnvName::Chain, EnvName::Frozenlake] {
        let mdp = name.build();
        let dual = dual_of(&mdp, &mdp.uniform_policy());
        let unknown = dual.unknown_states();
        // A V away from 0 so that advantages differ and (α > 1) some pairs clamp.
        let v: Vec<f64> = (0..mdp.states())
            .map(|s| 0.7 * ((s * 37 % 11) as f64 / 11.0 - 0.5))
            .collect();
        for (alpha, eta) in [
            (-5.0, 2.0),
            (-1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.7),
            (1.0, 1.0),
            (1.7, 0.5),
            (3.0, 0.3),
            (10.0, 0.2),
        ] {
            let at = dual.derivatives(alpha, eta, &v);
            let (g, h) = (&at.gradient, &at.hessian);
            if alpha >= 3.0 {
                assert!(at.rho.contains(&0.0), "α={alpha}: no clamped pair at V");
            }
            let m = unknown.len();
            let step = 1e-5;
            for (j, &s) in unknown.iter().enumerate() {
                let (mut vp, mut vm) = (v.clone(), v.clone());
                vp[s] += step;
                vm[s] -= step;
                let p = dual.derivatives(alpha, eta, &vp);
                let n = dual.derivatives(alpha, eta, &vm);
                let (gp, dp, gm, dm) = (p.value, &p.gradient, n.value, &n.gradient);
                let fd = (gp - gm) / (2.0 * step);
                assert!(
                    (fd - g[j]).abs() < 1e-7,
                    "{name:?} α={alpha}: ∂G/∂V({s}) {} vs {fd}",
                    g[j]
                );
                for k in 0..m {
                    let fd2 = (dp[k] - dm[k]) / (2.0 * step);
                    let an = h[j * m + k];
                    assert!(
                        (fd2 - an).abs() < 1e-5 * (1.0 + an.abs()),
                        "{name:?} α={alpha}: H[{j},{k}] {an} vs {fd2}"
                    );
                }
            }
        }
    }
}

/// Checks the certificate of every applied iteration and that the gain never
/// falls; returns the number of applied iterations.
fn certified(label: &str, its: &[Iteration], tol: f64) -> usize {
    let mut prev = f64::NEG_INFINITY;
    let mut applied = 0;
    for (i, it) in its.iter().enumerate() {
        assert_eq!(it.converged, it.termination.converged(), "{label} it {i}");
        assert!(
            !it.applied || it.converged,
            "{label} it {i}: applied unconverged"
        );
        assert!(it.flow_residual.is_finite() && it.normalization_residual.is_finite());
        if it.applied {
            applied += 1;
            assert!(
                it.flow_residual <= tol && it.normalization_residual <= tol,
                "{label} it {i}: residuals {} {}",
                it.flow_residual,
                it.normalization_residual
            );
        } else {
            assert_eq!(it.divergence, 0.0, "{label} it {i}");
        }
        assert!(it.policy.iter().all(|p| p.is_finite() && *p >= 0.0));
        assert!(
            it.average_reward >= prev - 1e-9,
            "{label} it {i}: gain {} after {prev}",
            it.average_reward
        );
        prev = it.average_reward;
    }
    applied
}

/// Every α on the slider gives a certified step at every
/// iteration of the paper's schedule on every environment: each step is
/// applied, with flow and normalisation residuals ≤ 1e-9 for |α| ≤ 20 and
/// ≤ 1e-7 beyond, and the gain never decreases by more than 1e-9.
#[wasm_bindgen_test(unsupported = test)]
fn exact_steps_over_the_alpha_slider_are_certified() {
    let alphas = [
        -100.0, -50.0, -20.0, -10.0, -5.0, -3.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0,
    ];
    for name in EnvName::ALL {
        for alpha in alphas {
            let n = name.preset().iterations;
            let tol = if f64::abs(alpha) <= 20.0 { 1e-9 } else { 1e-7 };
            let its = first(schedule(name, alpha, ModeName::Exact, Fit::Proximal), n);
            let label = format!("{name:?} α={alpha}");
            let applied = certified(&label, &its, tol);
            assert_eq!(applied, n, "{label}: {applied} of {n} applied");
        }
    }
}

/// The first step of a run has no V to start from, and is solved primal
/// first (`Dual::solve_cold`): on cliffwalking (η = 50) the dual in V from
/// V = 0 took 171 Newton steps at α = −5 and 54 at α = −3; the primal from
/// ρ = ρ₀ takes 26 and 9, with the same certificate, and the warm steps after
/// it stay at a few Newton steps.
#[wasm_bindgen_test(unsupported = test)]
fn a_cold_first_step_is_cheap_and_certified() {
    let name = EnvName::Cliffwalking;
    for (alpha, most) in [(-5.0, 40), (-3.0, 20)] {
        let cfg = schedule(name, alpha, ModeName::Exact, Fit::Proximal);
        let mut runner = cfg.runner().unwrap();
        let its: Vec<Iteration> = (0..3).map(|_| runner.step().unwrap()).collect();
        let label = format!("cliffwalking α={alpha}");
        assert_eq!(certified(&label, &its, 1e-9), 3, "{label}");
        assert!(
            its[0].newton_steps <= most,
            "{label}: {}",
            its[0].newton_steps
        );
        assert!(its[1..].iter().all(|it| it.newton_steps <= 10), "{label}");
    }
}

/// At α = 10 on the chain the schedule stops short of the optimum (3.39 of
/// 4.50) with every step certified: ε-elimination gives some pair weight
/// exactly 0, and a pair at weight 0 never returns (ρ₀ = 0 removes it from
/// every later step). The zeroed pairs satisfy the clamping condition
/// `A_V − λ ≤ −η/(α−1)` (κ ≥ 0), so this is the exact proximal step.
#[wasm_bindgen_test(unsupported = test)]
fn epsilon_elimination_removes_actions_for_good() {
    let name = EnvName::Chain;
    let mdp = name.build();
    let best = mdp.optimal().unwrap().gain;
    let its = first(schedule(name, 10.0, ModeName::Exact, Fit::Proximal), 30);
    assert_eq!(certified("chain α=10", &its, 1e-9), 30);
    let k = mdp.actions();
    let mut removed = Vec::new();
    for (i, it) in its.iter().enumerate() {
        for s in 0..mdp.states() {
            for a in 0..k {
                let before = if i == 0 {
                    1.0 / k as f64
                } else {
                    its[i - 1].policy[s * k + a]
                };
                if before > 0.0 && it.policy[s * k + a] == 0.0 {
                    removed.push((i, s, a));
                }
            }
        }
        // Once 0, an action stays 0.
        if i > 0 {
            for (p, q) in its[i - 1].policy.iter().zip(&it.policy) {
                assert!(*p > 0.0 || *q == 0.0);
            }
        }
    }
    assert!(!removed.is_empty(), "no action eliminated");
    let last = its[29].average_reward;
    assert!(last < 0.9 * best, "{last} of {best}");
}

/// A trust region so wide that η reaches its floor, and a
/// sampled run with η → 1e-6, give no NaN and never `converged` on NaN.
#[wasm_bindgen_test(unsupported = test)]
fn tiny_temperatures_give_no_nan_and_no_false_convergence() {
    let wide = trust_region(EnvName::Cliffwalking, 0.0, 100.0);
    let sampled = PolicyIteration {
        eta0: Some(15.0),
        decay: Some(0.5),
        mode: ModeName::Sampled,
        samples: Some(10),
        ..PolicyIteration::exact(EnvName::Chain, 1.0)
    };
    for (cfg, n) in [(wide, 3), (sampled, 80)] {
        let its = first(cfg, n);
        for it in &its {
            let numbers = [
                it.eta,
                it.lambda,
                it.divergence,
                it.average_reward,
                it.flow_residual,
                it.normalization_residual,
            ];
            assert!(numbers.iter().all(|x| x.is_finite()), "{it:?}");
            assert!(it
                .values
                .iter()
                .chain(&it.policy)
                .chain(&it.rho)
                .all(|x| x.is_finite()));
            if it.converged {
                assert!(it.flow_residual <= 1e-9);
            }
        }
        certified("tiny η", &its, 1e-9);
    }
}

/// At α = 0.5 with 60 iterations the gain stays at the optimum: a step whose
/// solve did not converge is not applied.
#[wasm_bindgen_test(unsupported = test)]
fn an_unconverged_step_is_not_applied() {
    let mdp = EnvName::Cliffwalking.build();
    let best = mdp.optimal().unwrap().gain;
    let its = first(
        schedule(EnvName::Cliffwalking, 0.5, ModeName::Exact, Fit::Proximal),
        60,
    );
    certified("α=0.5 ×60", &its, 1e-9);
    assert!(
        (its[59].average_reward - best).abs() < 1e-6,
        "{}",
        its[59].average_reward
    );
}

/// The trust-region run at α = −1, ε = 0.1 passes through nearly decomposable
/// chains: GTH elimination keeps their 1e-200 links.
#[wasm_bindgen_test(unsupported = test)]
fn nearly_decomposable_policies_have_a_stationary_distribution() {
    let its = first(trust_region(EnvName::Cliffwalking, -1.0, 0.1), 12);
    certified("α=−1 ε=0.1", &its, 1e-9);
    assert!(its.iter().any(|it| it.applied));
    // A two-state chain linked by 1e-200 both ways: π = (1/2, 1/2).
    let m = eppo::tabular::mdp::Mdp::new(
        0,
        vec![
            vec![vec![
                eppo::tabular::mdp::Outcome {
                    p: 1.0 - 1e-200,
                    next: 0,
                    reward: 0.0,
                },
                eppo::tabular::mdp::Outcome {
                    p: 1e-200,
                    next: 1,
                    reward: 1.0,
                },
            ]],
            vec![vec![
                eppo::tabular::mdp::Outcome {
                    p: 1e-200,
                    next: 0,
                    reward: 0.0,
                },
                eppo::tabular::mdp::Outcome {
                    p: 1.0 - 1e-200,
                    next: 1,
                    reward: 1.0,
                },
            ]],
        ],
    )
    .unwrap();
    let mu = m.stationary(&[1.0, 1.0]).unwrap();
    assert!(
        (mu[0] - 0.5).abs() < 1e-15 && (mu[1] - 0.5).abs() < 1e-15,
        "{mu:?}"
    );
}

/// |α| at the edge of the α range with a trust region does bounded work per step.
#[wasm_bindgen_test(unsupported = test)]
fn trust_region_work_is_bounded() {
    let mut r = trust_region(EnvName::Cliffwalking, -100.0, 0.0097)
        .runner()
        .unwrap();
    let it = r.step().unwrap();
    assert!(it.newton_steps <= MAX_TRUST_EVALS * MAX_NEWTON);
    assert!(it.evaluations <= MAX_TRUST_EVALUATIONS + MAX_EVALUATIONS);
    assert!(it.average_reward.is_finite());
    if !it.applied {
        assert_ne!(it.termination, Termination::Converged);
    }
}

/// Each of the paper's 10 runs (seed 0, runs from streams 0..10): per run,
/// its gain per iteration and whether the batch of each iteration sampled
/// `pair` (flat `s·A + a`; a sampled pair has ρ > 0 for α ≤ 1).
fn sampled_runs(name: EnvName, alpha: f64, fit: Fit, pair: usize) -> Vec<(Vec<f64>, Vec<bool>)> {
    let p = name.preset();
    let cfg = schedule(name, alpha, ModeName::Sampled, fit)
        .check()
        .unwrap();
    (0..10)
        .map(|r| {
            let mut runner = Runner::new(&cfg, r);
            (0..p.iterations)
                .map(|_| {
                    let it = runner.step().unwrap();
                    (it.average_reward, it.rho[pair] > 0.0)
                })
                .unzip()
        })
        .collect()
}

/// The final gain of each of the paper's 10 runs (seed 0).
fn sampled_finals(name: EnvName, alpha: f64, fit: Fit) -> Vec<f64> {
    sampled_runs(name, alpha, fit, 0)
        .into_iter()
        .map(|(g, _)| g[g.len() - 1])
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Fig. 4 with the proximal fit (seed 0, the paper's settings, 10 runs,
/// batches of whole cycles). The mean ends ≥ 97% of the optimum for
/// α ∈ {0, 0.5, 1} on the chain, α ∈ {0.5, 1} on cliffwalking and α = 0.5
/// on frozenlake; α = 10 ends below 90% on chain and cliffwalking.
/// Where α = 0 falls short the runs say why:
/// * cliffwalking: 9 runs reach ≥ 97%; run 1 never samples the move
///   onto the goal, (2, 11) down, in any of its 40 batches and ends at −1
///   (an exploration failure of the sampled algorithm: 10 of 200 runs over
///   seeds 0–4 end below 97%, all of them below 90%);
/// * frozenlake: 8 runs end at ≥ 97%; the other two reached the optimum and
///   lost it in the last iterations (η ≈ 2e-5), when an action of
///   probability ~5e-5 is sampled once with a lucky outcome and the nearly
///   greedy step moves its state onto it.
#[wasm_bindgen_test(unsupported = test)]
fn proximal_fit_reproduces_figure_4() {
    let best = |name: EnvName| name.build().optimal().unwrap().gain;
    for (name, alpha) in [
        (EnvName::Chain, 0.0),
        (EnvName::Chain, 0.5),
        (EnvName::Chain, 1.0),
        (EnvName::Cliffwalking, 0.5),
        (EnvName::Cliffwalking, 1.0),
        (EnvName::Frozenlake, 0.5),
    ] {
        let g = mean(&sampled_finals(name, alpha, Fit::Proximal));
        assert!(g >= 0.97 * best(name), "{name:?} α={alpha}: {g}");
    }
    let cliff = EnvName::Cliffwalking;
    let goal_move = (2 * 12 + 11) * 4 + 2;
    for (gains, sampled) in sampled_runs(cliff, 0.0, Fit::Proximal, goal_move) {
        let last = gains[gains.len() - 1];
        let found = sampled.iter().any(|&s| s);
        assert!(
            (found && last >= 0.97 * best(cliff)) || (!found && last < 0.0),
            "cliffwalking α=0: goal sampled {found}, final {last}"
        );
    }
    let lake = EnvName::Frozenlake;
    let runs = sampled_runs(lake, 0.0, Fit::Proximal, 0);
    let mut good = 0;
    for (gains, _) in &runs {
        let peak = gains.iter().fold(f64::MIN, |a, &b| a.max(b));
        assert!(peak >= 0.99 * best(lake), "frozenlake α=0: peak {peak}");
        good += usize::from(gains[gains.len() - 1] >= 0.97 * best(lake));
    }
    assert!(good >= 8, "frozenlake α=0: {good} of 10");
    for name in [EnvName::Chain, EnvName::Cliffwalking] {
        let g = mean(&sampled_finals(name, 10.0, Fit::Proximal));
        assert!(g < 0.9 * best(name), "{name:?} α=10: {g}");
    }
}

/// The ML fit loses actions for good: on the chain it ends far below the
/// proximal fit at α = 0.5 (46% against 99.9% of the optimum).
#[wasm_bindgen_test(unsupported = test)]
fn ml_fit_loses_unsampled_actions() {
    let best = EnvName::Chain.build().optimal().unwrap().gain;
    let ml = mean(&sampled_finals(EnvName::Chain, 0.5, Fit::Ml));
    let prox = mean(&sampled_finals(EnvName::Chain, 0.5, Fit::Proximal));
    assert!(
        ml < 0.7 * best && prox > 0.99 * best,
        "ml {ml}, proximal {prox}"
    );
}
