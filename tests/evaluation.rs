//! The pendulum's Pendulum-v1 evaluation and its exported policy, natively
//! and under Node: a zero-torque episode against the dynamics written out
//! here, the starts against gymnasium's reset distribution and the seed, the
//! summary against its returns, and the exported numbers against the
//! runner's own mean action.
// The platform's sin and cos as independent references.
#![allow(clippy::disallowed_methods)]

use eppo::approx::evaluation::{evaluate, export, Evaluation, EPISODE_STEPS};
use eppo::approx::{Runner, Settings, TaskName};
use eppo::core::parallel::Execution;
use std::f64::consts::PI;
use wasm_bindgen_test::wasm_bindgen_test;

/// Cheap pendulum settings: few samples, features and iterations.
fn cheap(seed: u64) -> Settings {
    Settings {
        samples: 300,
        features: 15,
        iterations: 2,
        runs: 1,
        seed,
        ..Settings::for_task(TaskName::Pendulum)
    }
}

/// A runner of `s` after its iterations.
fn trained(s: &Settings) -> Runner {
    let mut r = Runner::new(&s.check().unwrap(), 0).unwrap();
    for _ in 0..s.iterations {
        r.step().unwrap();
    }
    r
}

/// gymnasium's Pendulum-v1 step written out (g = 10, m = l = 1, dt = 0.05):
/// the reward of (θ, θ̇, u) and the next state.
fn gym_step(th: f64, dot: f64, u: f64) -> (f64, f64, f64) {
    let u = u.clamp(-2.0, 2.0);
    let n = (th + PI).rem_euclid(2.0 * PI) - PI;
    let cost = n * n + 0.1 * dot * dot + 0.001 * u * u;
    let dot2 = (dot + (3.0 * 10.0 / 2.0 * th.sin() + 3.0 * u) * 0.05).clamp(-8.0, 8.0);
    (-cost, th + dot2 * 0.05, dot2)
}

#[wasm_bindgen_test(unsupported = test)]
fn a_zero_policy_scores_the_zero_torque_episodes_written_out() {
    // Before any iteration the Gaussian actor is N(0, v): its mean torque is 0.
    let r = Runner::new(&cheap(5).check().unwrap(), 0).unwrap();
    assert_eq!(r.mean_action(&[0.3, -0.2]), vec![0.0]);
    let ev = evaluate(&r, 5, 6).unwrap();
    for (start, &ret) in ev.starts.iter().zip(&ev.returns) {
        let (mut th, mut dot) = (start[0], start[1]);
        let mut want = 0.0;
        for _ in 0..EPISODE_STEPS {
            let rw;
            (rw, th, dot) = gym_step(th, dot, 0.0);
            want += rw;
        }
        assert!((ret - want).abs() < 1e-9 * want.abs(), "{ret} vs {want}");
    }
    // The written-out step itself: hanging down at rest, each step costs π²;
    // upright at rest, nothing moves and nothing is paid.
    let (mut th, mut dot, mut down) = (PI, 0.0, 0.0);
    for _ in 0..EPISODE_STEPS {
        let rw;
        (rw, th, dot) = gym_step(th, dot, 0.0);
        down += rw;
    }
    assert!((down + 200.0 * PI * PI).abs() < 1e-6, "{down}");
    assert_eq!(gym_step(0.0, 0.0, 0.0), (-0.0, 0.0, 0.0));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_trained_policy_scores_its_own_mean_actions_in_the_dynamics() {
    let r = trained(&cheap(2));
    let ev = evaluate(&r, 2, 5).unwrap();
    let p = eppo::approx::tasks::Pendulum::default();
    for (start, &ret) in ev.starts.iter().zip(&ev.returns) {
        let (mut th, mut dot) = (start[0], start[1]);
        let (mut mine, mut written) = (0.0, 0.0);
        let (mut th2, mut dot2) = (th, dot);
        for _ in 0..EPISODE_STEPS {
            let u = r.mean_action(&[th, dot])[0];
            let rw;
            (rw, th, dot) = p.step(th, dot, u);
            mine += rw;
            // The same policy through the dynamics written out (platform sin).
            let u2 = r.mean_action(&[th2, dot2])[0];
            let rw2;
            (rw2, th2, dot2) = gym_step(th2, dot2, u2);
            written += rw2;
        }
        assert_eq!(ret, mine, "the evaluation replays Runner::mean_action");
        assert!(
            (ret - written).abs() < 1e-6 * ret.abs(),
            "{ret} vs {written}"
        );
    }
}

fn summary_holds(ev: &Evaluation) {
    let n = ev.episodes;
    assert_eq!((ev.starts.len(), ev.returns.len()), (n, n));
    let mean = ev.returns.iter().sum::<f64>() / n as f64;
    let var = ev.returns.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!((ev.mean_return - mean).abs() <= 1e-12 * mean.abs());
    assert!((ev.std_return - var.sqrt()).abs() <= 1e-9 * (1.0 + var.sqrt()));
    assert!(ev.returns.iter().all(|r| r.is_finite() && *r <= 0.0));
    // Each step costs at most π² + 0.1·8² + 0.001·2².
    let worst = -(EPISODE_STEPS as f64) * (PI * PI + 6.4 + 0.004);
    assert!(ev.returns.iter().all(|&r| r >= worst));
}

#[wasm_bindgen_test(unsupported = test)]
fn starts_follow_gymnasiums_reset_and_the_seed_alone() {
    let s = cheap(9);
    let fresh = Runner::new(&s.check().unwrap(), 0).unwrap();
    let r = trained(&s);
    let ev = evaluate(&r, 9, 2000).unwrap();
    summary_holds(&ev);
    // θ ~ U[−π, π), θ̇ ~ U[−1, 1): inside, and spread over the whole box.
    assert!(ev
        .starts
        .iter()
        .all(|[th, dot]| (-PI..PI).contains(th) && (-1.0..1.0).contains(dot)));
    let mean = |k: usize| ev.starts.iter().map(|s| s[k]).sum::<f64>() / 2000.0;
    let var = |k: usize| ev.starts.iter().map(|s| s[k] * s[k]).sum::<f64>() / 2000.0;
    // Uniform on [−h, h]: mean 0, variance h²/3 (2000 draws: sd of the mean h/77).
    assert!(mean(0).abs() < 0.2 && mean(1).abs() < 0.07);
    assert!((var(0) - PI * PI / 3.0).abs() < 0.3 && (var(1) - 1.0 / 3.0).abs() < 0.03);
    // The same seed, the same starts, whatever the policy; another seed, others.
    assert_eq!(evaluate(&fresh, 9, 2000).unwrap().starts, ev.starts);
    assert_eq!(evaluate(&r, 9, 2000).unwrap(), ev);
    assert_ne!(evaluate(&r, 10, 5).unwrap().starts, ev.starts[..5]);
    // The first n episodes of a longer evaluation are the n-episode evaluation.
    let short = evaluate(&r, 9, 7).unwrap();
    summary_holds(&short);
    assert_eq!(short.starts, ev.starts[..7]);
    assert_eq!(short.returns, ev.returns[..7]);
    let one = evaluate(&r, 9, 1).unwrap();
    assert_eq!((one.std_return, one.mean_return), (0.0, one.returns[0]));
}

#[wasm_bindgen_test(unsupported = test)]
fn the_report_evaluates_on_request_without_moving_the_training() {
    let plain = cheap(4);
    let asked = Settings {
        evaluate: Some(20),
        ..plain.clone()
    };
    let a = eppo::approx::run(&plain.check().unwrap(), &mut Execution::new()).unwrap();
    let b = eppo::approx::run(&asked.check().unwrap(), &mut Execution::new()).unwrap();
    assert_eq!(
        a.iterations, b.iterations,
        "training does not see the evaluation"
    );
    assert_eq!(a.rollout, b.rollout);
    assert!(a.evaluation.is_none());
    let ev = b.evaluation.as_ref().unwrap();
    assert_eq!(*ev, evaluate(&trained(&plain), 4, 20).unwrap());
    let json = serde_json::to_value(&a).unwrap();
    assert!(json.get("evaluation").is_none() && json["settings"].get("evaluate").is_none());
    let json = serde_json::to_value(&b).unwrap();
    assert_eq!(json["settings"]["evaluate"], 20);
    assert_eq!(json["evaluation"]["starts"][0].as_array().unwrap().len(), 2);
    assert_eq!(a.policy, b.policy);
    // LQR has neither.
    let l = Settings {
        samples: 200,
        iterations: 1,
        runs: 1,
        ..Settings::for_task(TaskName::Lqr1)
    };
    let rep = eppo::approx::run(&l.check().unwrap(), &mut Execution::new()).unwrap();
    assert!(rep.policy.is_none() && rep.evaluation.is_none());
    let json = serde_json::to_value(&rep).unwrap();
    assert!(json.get("policy").is_none() && json.get("evaluation").is_none());
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_evaluations_are_refused_by_name() {
    let refused = |s: Settings, what: &str| {
        let e = s.check().unwrap_err().to_string();
        assert!(e.contains(what), "{e}");
    };
    let with = |task, n| Settings {
        evaluate: Some(n),
        ..Settings::for_task(task)
    };
    refused(with(TaskName::Pendulum, 0), "evaluate = 0 is not allowed");
    refused(with(TaskName::Pendulum, 100_001), "evaluate = 100001");
    refused(with(TaskName::Lqr1, 5), "only defined for the pendulum");
    refused(with(TaskName::Chain, 5), "only defined for the pendulum");
    refused(
        Settings {
            features: 1000,
            ..with(TaskName::Pendulum, 100_000)
        },
        "pendulum evaluation too large",
    );
    with(TaskName::Pendulum, 100_000).check().unwrap();
    let r = Runner::new(&cheap(0).check().unwrap(), 0).unwrap();
    assert!(evaluate(&r, 0, 0).is_err());
    let l = Runner::new(&Settings::for_task(TaskName::Lqr1).check().unwrap(), 0).unwrap();
    assert!(evaluate(&l, 0, 5)
        .unwrap_err()
        .to_string()
        .contains("pendulum only"));
    assert!(export(&l).is_err());
    // The JSON settings take it too.
    let fa: eppo::experiment::FunctionApproximation =
        serde_json::from_str("{\"task\": \"pendulum\", \"evaluate\": 3}").unwrap();
    assert_eq!(fa.settings().unwrap().evaluate, Some(3));
}

/// `φ(o) = a·cos(W o + b)`, `u = K φ + k` from the exported JSON's numbers alone.
fn exported_mean(policy: &serde_json::Value, o: [f64; 3]) -> f64 {
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let f = &policy["features"];
    let a = f["amplitude"].as_f64().unwrap();
    let b = nums(&f["offsets"]);
    let k = nums(&policy["mean"]["gain"][0]);
    let bias = nums(&policy["mean"]["bias"])[0];
    let rows = f["weights"].as_array().unwrap();
    assert_eq!(
        (rows.len(), b.len(), k.len()),
        (b.len(), k.len(), rows.len())
    );
    rows.iter()
        .zip(&b)
        .zip(&k)
        .map(|((w, b), k)| {
            let w = nums(w);
            assert_eq!(w.len(), 3);
            k * a * (w[0] * o[0] + w[1] * o[1] + w[2] * o[2] + b).cos()
        })
        .sum::<f64>()
        + bias
}

#[wasm_bindgen_test(unsupported = test)]
fn the_exported_policy_reproduces_the_runners_mean_action() {
    let r = trained(&cheap(3));
    let policy = serde_json::to_value(export(&r).unwrap()).unwrap();
    assert_eq!(policy["features"]["weights"].as_array().unwrap().len(), 15);
    assert_eq!(
        policy["features"]["amplitude"].as_f64(),
        Some((2.0f64 / 15.0).sqrt())
    );
    assert!(policy["formula"].as_str().unwrap().contains("clip("));
    assert!(policy["observation"]
        .as_str()
        .unwrap()
        .starts_with("[cos θ, sin θ, θ̇]"));
    let sigma = policy["covariance"][0][0].as_f64().unwrap();
    assert!(sigma > 0.0 && policy["covariance"].as_array().unwrap().len() == 1);
    let mut moved = false;
    for i in 0..40 {
        let (th, dot) = (-PI + 0.157 * i as f64, -8.0 + 0.41 * i as f64);
        let o = [th.cos(), th.sin(), dot];
        let want = r.mean_action(&[th, dot])[0];
        let got = exported_mean(&policy, o);
        assert!(
            (got - want).abs() < 1e-10 * (1.0 + want.abs()),
            "{got} vs {want}"
        );
        moved |= want.abs() > 1e-3;
    }
    assert!(moved, "a trained policy that acts");
}
