//! Bad input: each case asserts its error, natively and under Node.

use eppo::bandit::learner::LearnerName;
use eppo::bandit::regret::Regret;
use eppo::bandit::{improve, iterate};
use eppo::core::divergence::divergence;
use eppo::core::error::{DistributionReason, MdpReason, VectorReason};
use eppo::Error;
use wasm_bindgen_test::wasm_bindgen_test;

fn names(e: &Error) -> String {
    e.to_string()
}

#[wasm_bindgen_test(unsupported = test)]
fn bandit_step_rejects_bad_input() {
    let q = [1.0, 0.0];
    let u = [0.5, 0.5];
    /// (pi0, q, alpha, eta, expected message)
    type Case<'a> = (&'a [f64], &'a [f64], f64, f64, &'a str);
    let cases: &[Case] = &[
        (&u, &q, f64::NAN, 1.0, "alpha = NaN"),
        (&u, &q, f64::INFINITY, 1.0, "alpha = inf"),
        (&u, &q, -1e4, 1.0, "alpha = -10000"),
        (&u, &q, 1.0, 0.0, "eta = 0"),
        (&u, &q, 1.0, -1.0, "eta = -1"),
        (&u, &q, 1.0, f64::NAN, "eta = NaN"),
        (&u, &q, 1.0, f64::INFINITY, "eta = inf"),
        (&u, &[], 1.0, 1.0, "q: must not be empty"),
        (&u, &[1.0, f64::NAN], 1.0, 1.0, "q: entry 1 is NaN"),
        (
            &u,
            &[1.0, f64::NEG_INFINITY],
            1.0,
            1.0,
            "q: entry 1 is -inf",
        ),
        (&[0.5, 0.5, 0.0], &q, 1.0, 1.0, "has 3 entries but q has 2"),
        (
            &[0.7, 0.7],
            &q,
            1.0,
            1.0,
            "pi0 is not a probability distribution: entries sum to",
        ),
        (
            &[1.5, -0.5],
            &q,
            1.0,
            1.0,
            "pi0 is not a probability distribution: entry 1",
        ),
        (&[], &q, 1.0, 1.0, "pi0: must not be empty"),
        (&[0.5, f64::NAN], &q, 1.0, 1.0, "pi0: entry 1 is NaN"),
    ];
    for &(pi0, q, alpha, eta, msg) in cases {
        let e = improve(pi0, q, alpha, eta).unwrap_err();
        assert!(names(&e).contains(msg), "expected '{msg}', got '{e}'");
    }
    let e = iterate(None, &q, 1.0, 1.0, 1_000_000).unwrap_err();
    assert!(names(&e).contains("iterations"), "{e}");
    let e = iterate(None, &[], 1.0, 1.0, 0).unwrap_err();
    assert!(names(&e).contains("q: must not be empty"), "{e}");
}

#[wasm_bindgen_test(unsupported = test)]
fn divergence_rejects_bad_input() {
    let p = [0.5, 0.5];
    let cases: &[(f64, &[f64], &[f64], &str)] = &[
        (f64::NAN, &p, &p, "alpha = NaN"),
        (1.0, &[], &p, "p: must not be empty"),
        (1.0, &p, &[0.2, 0.3], "q is not a probability distribution"),
        (1.0, &p, &[0.25, 0.25, 0.5], "has 2 entries but q has 3"),
        (1.0, &[f64::INFINITY, 0.0], &p, "p: entry 0 is inf"),
        (
            1.0,
            &[-0.5, 1.5],
            &p,
            "p is not a probability distribution: entry 0",
        ),
    ];
    for &(alpha, p, q, msg) in cases {
        let e = divergence(alpha, p, q).unwrap_err();
        assert!(names(&e).contains(msg), "expected '{msg}', got '{e}'");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_rejects_bad_config() {
    let d = Regret::default();
    let cases = [
        (
            Regret {
                arms: Some(1),
                ..d.clone()
            },
            "arms",
        ),
        (
            Regret {
                horizon: 0,
                ..d.clone()
            },
            "horizon",
        ),
        (
            Regret {
                runs: Some(0),
                ..d.clone()
            },
            "runs",
        ),
        (
            Regret {
                update_every: 0,
                ..d.clone()
            },
            "update-every",
        ),
        (
            Regret {
                eta0: 0.0,
                ..d.clone()
            },
            "eta0",
        ),
        (
            Regret {
                eta0: f64::NAN,
                ..d.clone()
            },
            "eta0",
        ),
        (
            Regret {
                decay: 1.5,
                ..d.clone()
            },
            "decay",
        ),
        (
            Regret {
                noise: Some(-1.0),
                ..d.clone()
            },
            "noise",
        ),
        (
            Regret {
                noise: Some(f64::INFINITY),
                ..d.clone()
            },
            "noise",
        ),
        (
            Regret {
                runs: Some(100_000),
                horizon: 100_000,
                ..d.clone()
            },
            "runs × horizon",
        ),
    ];
    for (cfg, which) in cases {
        match cfg.check().unwrap_err() {
            Error::Parameter { name, .. } => assert_eq!(name, which),
            Error::Budget { product, .. } => assert_eq!(product, which),
            e => panic!("{which}: {e:?}"),
        }
    }
    let nan = Regret {
        alpha: Some(f64::NAN),
        ..d.clone()
    };
    let e = nan.check().unwrap_err();
    assert!(matches!(e, Error::Parameter { name: "alpha", .. }), "{e}");
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_refuses_a_baselines_option_out_of_range_or_of_another_learner() {
    let with = |learner, f: fn(&mut Regret)| {
        let mut r = Regret::with_learner(learner, 10, 0);
        f(&mut r);
        r.check().unwrap_err().to_string()
    };
    use LearnerName::*;
    let e = with(EpsilonGreedy, |r| r.epsilon = Some(1.5));
    assert!(e.contains("epsilon") && e.contains("[0, 1]"), "{e}");
    let e = with(Softmax, |r| r.tau = Some(0.0));
    assert!(e.contains("tau"), "{e}");
    let e = with(Thompson, |r| r.prior_sd = Some(-1.0));
    assert!(e.contains("prior_sd"), "{e}");
    let e = with(Exp3, |r| r.reward_bound = Some(f64::NAN));
    assert!(e.contains("reward_bound"), "{e}");
    let e = with(Thompson, |r| r.tau = Some(0.5));
    assert!(
        e.contains("tau") && e.contains("thompson") && e.contains("prior_mean, prior_sd"),
        "{e}"
    );
    let e = with(EpsilonGreedy, |r| {
        r.epsilon = Some(0.1);
        r.epsilon_c = Some(5.0);
    });
    assert!(e.contains("epsilon_c"), "{e}");
    let e = with(Alpha, |r| r.alpha = None);
    assert!(e.contains("alpha"), "{e}");
    let e = with(KlUcb, |r| {
        r.runs = Some(10_000);
        r.horizon = 10_000;
        r.arms = Some(1000);
    });
    assert!(e.contains("runs × horizon × arms"), "{e}");
}

/// The library's functions accept the ranges the CLI and the page accept:
/// α beyond ±100 is refused by `improve` and `divergence` too.
#[wasm_bindgen_test(unsupported = test)]
fn the_maths_functions_refuse_alpha_outside_the_range_table() {
    let u = [0.5, 0.5];
    let e = improve(&u, &[1.0, 0.0], 101.0, 1.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "alpha = 101 is not allowed: alpha must be finite, in [-100, 100]"
    );
    assert!(divergence(-101.0, &u, &u).is_err());
    assert!(improve(&u, &[1.0, 0.0], 100.0, 1.0).is_ok());
}

/// Errors are data: a caller matches on the reason, and the message says the same.
#[wasm_bindgen_test(unsupported = test)]
fn errors_carry_their_reasons_as_data() {
    let e = improve(&[0.5, 0.5, 0.0], &[1.0, 0.0], 1.0, 1.0).unwrap_err();
    assert_eq!(
        e,
        Error::Vector {
            name: "pi0",
            reason: VectorReason::LengthMismatch {
                len: 3,
                other: "q",
                other_len: 2
            }
        }
    );
    assert_eq!(e.to_string(), "pi0: has 3 entries but q has 2");
    let e = divergence(1.0, &[0.5, 0.5], &[0.2, 0.3]).unwrap_err();
    assert!(matches!(
        e,
        Error::NotDistribution {
            name: "q",
            reason: DistributionReason::Sum(_)
        }
    ));
    let e = eppo::tabular::mdp::Mdp::new(0, vec![]).unwrap_err();
    assert_eq!(e, Error::Mdp(MdpReason::NoState));
    assert_eq!(
        e.to_string(),
        "invalid MDP: there must be at least one state"
    );
}
