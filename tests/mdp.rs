//! MDPs, environments and entropic policy iteration, natively and under Node.

use eppo::core::parallel::Execution;
use eppo::experiment::{ModeName, PolicyIteration};
use eppo::tabular::envs::{chain, ChainParams, EnvName, Grid};
use eppo::tabular::mdp::{Mdp, Outcome};
use eppo::tabular::policy_iteration::{Iteration, Runner};
use wasm_bindgen_test::wasm_bindgen_test;

/// Exact mode with a fixed η (`decay = 1`), from the settings model.
fn fixed_eta(name: EnvName, alpha: f64, eta: f64) -> Runner {
    PolicyIteration {
        eta0: Some(eta),
        decay: Some(1.0),
        ..PolicyIteration::exact(name, alpha)
    }
    .runner()
    .unwrap()
}

/// The environment's Appendix B schedule in exact mode
/// ([`PolicyIteration::exact`]), for its preset number of iterations.
fn exact_run(name: EnvName, alpha: f64) -> (Mdp, Vec<Iteration>) {
    let report = PolicyIteration::exact(name, alpha)
        .run(&mut Execution::new())
        .unwrap();
    (name.build(), report.iterations)
}

fn outcome(m: &Mdp, s: usize, a: usize) -> Vec<(f64, usize, f64)> {
    let mut v: Vec<_> = m
        .outcomes(s, a)
        .iter()
        .map(|o| (o.p, o.next, o.reward))
        .collect();
    v.sort_by_key(|x| x.1);
    v
}

/// Equal outcome lists, probabilities within rounding.
fn same(a: &[(f64, usize, f64)], b: &[(f64, usize, f64)]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x.0 - y.0).abs() < 1e-15 && x.1 == y.1 && x.2 == y.2,
            "{a:?} vs {b:?}"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn environments_match_their_layouts() {
    for name in EnvName::ALL {
        let m = name.build();
        for s in 0..m.states() {
            for a in 0..m.actions() {
                let total: f64 = m.outcomes(s, a).iter().map(|o| o.p).sum();
                assert!((total - 1.0).abs() < 1e-12, "{name:?} row ({s}, {a})");
            }
        }
    }
    let c = EnvName::Chain.build();
    assert_eq!((c.states(), c.actions(), c.start()), (8, 2, 0));
    same(&outcome(&c, 7, 0), &[(0.1, 0, 2.0), (0.9, 7, 10.0)]);
    assert_eq!(outcome(&c, 3, 0)[1], (0.9, 4, 0.0));
    assert!((outcome(&c, 3, 1)[0].0 - 0.9).abs() < 1e-15 && outcome(&c, 3, 1)[0].2 == 2.0);

    let w = EnvName::Cliffwalking.build();
    assert_eq!((w.states(), w.actions(), w.start()), (48, 4, 36));
    assert_eq!(
        outcome(&w, 36, 1),
        vec![(1.0, 36, -10.0)],
        "right from start: the cliff"
    );
    assert_eq!(
        outcome(&w, 35, 2),
        vec![(1.0, 36, 100.0)],
        "down onto the goal restarts"
    );
    assert_eq!(
        outcome(&w, 0, 0),
        vec![(1.0, 0, -1.0)],
        "the top wall keeps you in place"
    );
    assert_eq!(outcome(&w, 36, 0), vec![(1.0, 24, -1.0)]);
    assert_eq!(
        outcome(&w, 40, 3),
        vec![(1.0, 36, 0.0)],
        "cliff cells are never occupied"
    );

    let f = EnvName::Frozenlake.build();
    assert_eq!((f.states(), f.actions(), f.start()), (16, 4, 0));
    // Right (2) from 14 reaches G with 0.8: reward 1 and back to the start.
    same(
        &outcome(&f, 14, 2),
        &[(0.8, 0, 1.0), (0.1, 10, 0.0), (0.1, 14, 0.0)],
    );
    // Down (1) from the start: 0.8 down, 0.1 right, 0.1 left into the wall.
    same(
        &outcome(&f, 0, 1),
        &[(0.1, 0, 0.0), (0.1, 1, 0.0), (0.8, 4, 0.0)],
    );
    // Right from 4 enters the hole at 5 with 0.8 (back to the start, merged
    // with the 0.1 of slipping up into the start), 0.1 down to 8.
    same(&outcome(&f, 4, 2), &[(0.9, 0, 0.0), (0.1, 8, 0.0)]);
    for hole in [5, 7, 11, 12, 15] {
        assert_eq!(
            outcome(&f, hole, 0),
            vec![(1.0, 0, 0.0)],
            "terminal cell {hole}"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn optimal_gain_matches_closed_forms() {
    // Cliffwalking: 13 steps around the cliff, 12 × (−1) + 100.
    let w = EnvName::Cliffwalking.build().optimal().unwrap();
    assert!((w.gain - 88.0 / 13.0).abs() < 1e-8, "{}", w.gain);
    // Chain: enumerate all 256 deterministic policies.
    let c = EnvName::Chain.build();
    let mut best = f64::NEG_INFINITY;
    for mask in 0..256u32 {
        let pol: Vec<f64> = (0..8)
            .flat_map(|s| {
                if mask >> s & 1 == 1 {
                    [0.0, 1.0]
                } else {
                    [1.0, 0.0]
                }
            })
            .collect();
        best = best.max(c.gain(&pol).unwrap());
    }
    let opt = c.optimal().unwrap();
    assert!((opt.gain - best).abs() < 1e-8, "{} vs {best}", opt.gain);
    assert!((c.gain(&opt.policy).unwrap() - opt.gain).abs() < 1e-8);
    let f = EnvName::Frozenlake.build();
    let o = f.optimal().unwrap();
    assert!((f.gain(&o.policy).unwrap() - o.gain).abs() < 1e-8);
    // A walled-off pocket (unreachable from the start, gain 0 there) does not
    // change the optimum from the start.
    let mut g = Grid::frozenlake();
    g.map = ["SFFF", "FHFH", "FFFH", "HFFG", "####", "FFFF"]
        .map(String::from)
        .to_vec();
    let pocket = g.build().unwrap().optimal().unwrap();
    assert!(
        (pocket.gain - o.gain).abs() < 1e-8,
        "{} vs {}",
        pocket.gain,
        o.gain
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn long_run_distribution_of_a_multichain_policy() {
    // From 0: to 1 or 2 with 0.3/0.7, both absorbing, rewards 1 and 3.
    let o = |p, next, reward| Outcome { p, next, reward };
    let m = Mdp::new(
        0,
        vec![
            vec![vec![o(0.3, 1, 0.0), o(0.7, 2, 0.0)]],
            vec![vec![o(1.0, 1, 1.0)]],
            vec![vec![o(1.0, 2, 3.0)]],
        ],
    )
    .unwrap();
    let mu = m.stationary(&[1.0, 1.0, 1.0]).unwrap();
    assert!((mu[0]).abs() < 1e-15 && (mu[1] - 0.3).abs() < 1e-12 && (mu[2] - 0.7).abs() < 1e-12);
    assert!((m.gain(&[1.0, 1.0, 1.0]).unwrap() - 2.4).abs() < 1e-12);
}

#[wasm_bindgen_test(unsupported = test)]
fn exact_iterations_carry_their_certificate() {
    for name in EnvName::ALL {
        for alpha in [-1.0, 0.0, 0.5, 1.0, 2.0, 3.0] {
            let (mdp, its) = exact_run(name, alpha);
            let mut last = f64::NEG_INFINITY;
            for (i, it) in its.iter().enumerate() {
                let at = format!("{name:?} alpha {alpha} iteration {i}");
                assert!(
                    it.flow_residual < 1e-9,
                    "{at}: flow residual {}",
                    it.flow_residual
                );
                assert!(
                    it.normalization_residual < 1e-9,
                    "{at}: normalisation {}",
                    it.normalization_residual
                );
                assert!(
                    it.average_reward >= last - 1e-9,
                    "{at}: gain fell from {last} to {}",
                    it.average_reward
                );
                last = it.average_reward;
                // ρ's state marginal is the long-run distribution of the new policy.
                let mu = mdp.stationary(&it.policy).unwrap();
                let k = mdp.actions();
                for (s, m) in mu.iter().enumerate() {
                    let marginal: f64 = it.rho[s * k..(s + 1) * k].iter().sum();
                    assert!(
                        (marginal - m).abs() < 1e-8,
                        "{at}: state {s}: {marginal} vs {m}"
                    );
                }
                assert!(it.policy.iter().all(|p| p.is_finite() && *p >= 0.0));
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn moderate_alpha_reaches_the_optimum_with_the_paper_schedules() {
    for name in EnvName::ALL {
        let opt = name.build().optimal().unwrap().gain;
        for alpha in [0.0, 0.25, 0.5, 0.75, 1.0] {
            let (_, its) = exact_run(name, alpha);
            let j = its.last().unwrap().average_reward;
            assert!(
                j >= opt - 0.01 * opt.abs(),
                "{name:?} alpha {alpha}: {j} vs optimum {opt}"
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn high_temperature_steps_approach_pearson() {
    let step = |alpha: f64, eta: f64| {
        fixed_eta(EnvName::Frozenlake, alpha, eta)
            .step()
            .unwrap()
            .policy
    };
    for alpha in [-1.0, 0.0, 0.5, 1.0, 3.0] {
        let err = |eta: f64| {
            let (a, b) = (step(alpha, eta), step(2.0, eta));
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        // Differences are O(1/eta^2): a tenfold eta shrinks them about a hundredfold.
        let (e1, e2) = (err(3.0), err(30.0));
        assert!(
            e2 < e1 / 50.0 && e2 > e1 / 200.0,
            "alpha {alpha}: {e1} at eta 3, {e2} at eta 30"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn sampled_mode_is_reproducible_and_approaches_the_exact_step() {
    // Fig. 4's chain settings (800 transitions), 2 runs of 5 iterations, seed 1.
    let fig4 = PolicyIteration {
        iterations: Some(5),
        runs: 2,
        seed: 1,
        ..PolicyIteration::fig4(EnvName::Chain, 0.5)
    };
    let a = fig4.run(&mut Execution::new()).unwrap();
    let b = fig4.run(&mut Execution::new()).unwrap();
    assert_eq!(a, b);
    let c = PolicyIteration {
        seed: 2,
        ..fig4.clone()
    }
    .run(&mut Execution::new())
    .unwrap();
    assert_ne!(a.iterations[4].policy, c.iterations[4].policy);
    assert_eq!(a.mean_average_reward.len(), 5);

    let one = |mode, samples| {
        let mut r = PolicyIteration {
            mode,
            samples,
            ..fig4.clone()
        }
        .runner()
        .unwrap();
        r.step().unwrap().policy
    };
    let exact = one(ModeName::Exact, None);
    let sampled = one(ModeName::Sampled, Some(400_000));
    let err = exact
        .iter()
        .zip(&sampled)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.02, "sampled vs exact step: {err}");
}

#[wasm_bindgen_test(unsupported = test)]
fn trust_region_steps_have_the_requested_size() {
    for alpha in [0.0, 0.5, 1.0, 2.0] {
        let mut r = PolicyIteration {
            epsilon: Some(0.05),
            eta0: None,
            decay: None,
            ..PolicyIteration::exact(EnvName::Frozenlake, alpha)
        }
        .runner()
        .unwrap();
        for _ in 0..5 {
            let it = r.step().unwrap();
            assert!(
                (it.divergence - 0.05).abs() < 1e-6,
                "alpha {alpha}: D = {}",
                it.divergence
            );
            assert!(it.flow_residual < 1e-9);
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn extreme_parameters_never_give_nan() {
    for name in EnvName::ALL {
        for alpha in [-100.0, -1.0, 0.0, 1.0, 2.0, 100.0] {
            for eta in [1e-6, 1e-3, 1e3] {
                let mut r = fixed_eta(name, alpha, eta);
                for _ in 0..3 {
                    let it = r.step().unwrap();
                    let at = format!("{name:?} alpha {alpha} eta {eta}");
                    assert!(it.average_reward.is_finite(), "{at}");
                    assert!(it.values.iter().all(|v| v.is_finite()), "{at}");
                    assert!(
                        it.lambda.is_finite() && it.flow_residual.is_finite(),
                        "{at}"
                    );
                    for row in it.policy.chunks(r.mdp().actions()) {
                        assert!(
                            (row.iter().sum::<f64>() - 1.0).abs() < 1e-9,
                            "{at}: {row:?}"
                        );
                    }
                }
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn invalid_mdps_and_parameters_give_their_error() {
    let o = |p, next, reward| Outcome { p, next, reward };
    type Rows = Vec<Vec<Vec<Outcome>>>;
    let cases: Vec<(Rows, usize, &str)> = vec![
        (vec![], 0, "at least one state"),
        (vec![vec![]], 0, "at least one action"),
        (vec![vec![vec![o(1.0, 0, 0.0)]]], 1, "start state 1"),
        (
            vec![vec![vec![o(0.5, 0, 0.0)]]],
            0,
            "row (state 0, action 0) sums to 0.5",
        ),
        (vec![vec![vec![o(f64::NAN, 0, 0.0)]]], 0, "probability NaN"),
        (
            vec![vec![vec![o(1.5, 0, 0.0), o(-0.5, 0, 0.0)]]],
            0,
            "probability -0.5",
        ),
        (vec![vec![vec![o(1.0, 3, 0.0)]]], 0, "next state 3"),
        (vec![vec![vec![o(1.0, 0, f64::INFINITY)]]], 0, "reward inf"),
        (vec![vec![vec![]]], 0, "has no outcome"),
        (
            vec![
                vec![vec![o(1.0, 0, 0.0)]],
                vec![vec![o(1.0, 0, 0.0)], vec![o(1.0, 0, 0.0)]],
            ],
            0,
            "state 1 has 2 actions",
        ),
    ];
    for (rows, start, msg) in cases {
        let e = Mdp::new(start, rows).unwrap_err().to_string();
        assert!(e.contains(msg), "expected '{msg}', got '{e}'");
    }
    let mut g = Grid::frozenlake();
    g.map[1] = "FHF".into();
    assert!(g
        .build()
        .unwrap_err()
        .to_string()
        .contains("map row 1 has 3 cells"));
    let mut g = Grid::frozenlake();
    g.map[0] = "FFFF".into();
    assert!(g.build().unwrap_err().to_string().contains("0 start cells"));
    let mut g = Grid::frozenlake();
    g.map[0] = "SFXF".into();
    assert!(g.build().unwrap_err().to_string().contains("'X'"));
    let mut g = Grid::frozenlake();
    g.success = 1.5;
    assert!(g.build().unwrap_err().to_string().contains("success"));
    assert!(chain(&ChainParams {
        states: 1,
        ..ChainParams::default()
    })
    .is_err());
    assert!(EnvName::parse("taxi")
        .unwrap_err()
        .to_string()
        .contains("unknown environment 'taxi'"));

    let mdp = EnvName::Chain.build();
    // Each range of the table, checked once into the solver's settings.
    let base = PolicyIteration::exact(EnvName::Chain, 0.5);
    let bad = [
        (
            PolicyIteration {
                alpha: f64::NAN,
                ..base.clone()
            },
            "alpha",
        ),
        (
            PolicyIteration {
                eta0: Some(0.0),
                ..base.clone()
            },
            "eta0",
        ),
        (
            PolicyIteration {
                decay: Some(0.0),
                ..base.clone()
            },
            "decay",
        ),
        (
            PolicyIteration {
                epsilon: Some(-1.0),
                eta0: None,
                decay: None,
                ..base.clone()
            },
            "epsilon",
        ),
        (
            PolicyIteration {
                mode: ModeName::Sampled,
                samples: Some(1),
                ..base.clone()
            },
            "samples",
        ),
        (
            PolicyIteration {
                iterations: Some(0),
                ..base.clone()
            },
            "iterations",
        ),
        (
            PolicyIteration {
                runs: 0,
                ..base.clone()
            },
            "runs",
        ),
    ];
    for (settings, msg) in bad {
        let e = settings.check_on(mdp.clone()).unwrap_err().to_string();
        assert!(e.contains(msg), "expected '{msg}', got '{e}'");
    }
    let e = mdp.gain(&[0.5; 3]).unwrap_err().to_string();
    assert!(e.contains("policy"), "{e}");
}

/// As η → ∞ the proximal step is no step, in sampled mode too: a batch of
/// whole cycles from the start state has a balanced empirical flow, so
/// ρ = ρ₀ is feasible for the dual and the step moves π by O(1/η). (A batch
/// cut at N transitions has flow `[s = s₀] − [s = s_N]`, which ρ must
/// balance whatever η: at η = 1e6 that moved π by 8e-3 on cliffwalking and
/// 6e-4 on the chain; whole cycles move it by 1e-5 and 2e-6.)
#[wasm_bindgen_test(unsupported = test)]
fn sampled_steps_vanish_as_the_temperature_grows() {
    for name in EnvName::ALL {
        let mdp = name.build();
        let mut r = PolicyIteration {
            alpha: 0.5,
            eta0: Some(1e6),
            decay: Some(1.0),
            mode: ModeName::Sampled,
            ..PolicyIteration::fig4(name, 0.5)
        }
        .runner()
        .unwrap();
        let it = r.step().unwrap();
        assert!(it.applied, "{name:?}");
        let moved = it
            .policy
            .iter()
            .zip(mdp.uniform_policy())
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(moved < 1e-4, "{name:?}: the policy moved by {moved}");
    }
}
