//! Runs spread over threads give the same bits as one thread, and pinned
//! digests that are the same natively and in wasm.

use eppo::approx::{Runner, Settings, TaskName};
use eppo::bandit::learner::LearnerName;
use eppo::bandit::regret::{self, Curve, Regret};
use eppo::core::parallel::Execution;
use eppo::experiment::{ModeName, PolicyIteration};
use eppo::tabular::envs::EnvName;
use eppo::tabular::policy_iteration::{self, Fit};
use std::sync::atomic::{AtomicBool, Ordering};
use wasm_bindgen_test::wasm_bindgen_test;

/// FNV-1a over the bit patterns: equal digests mean equal bits (up to an
/// astronomically unlikely collision).
fn digest(xs: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in xs {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn small_regret() -> Regret {
    Regret {
        runs: Some(24),
        horizon: 300,
        seed: 7,
        ..Regret::default()
    }
}

/// A learner: its name and, for the α learner, its α.
type Learner = (LearnerName, Option<f64>);

/// The settings `cfg` with learner `l`.
fn learning(cfg: &Regret, (name, alpha): Learner) -> Regret {
    Regret {
        learner: Some(name),
        alpha,
        ..cfg.clone()
    }
}

/// The curve of `cfg` with learner `l`, its runs on `threads` threads.
fn curve(cfg: &Regret, l: Learner, threads: usize) -> Curve {
    let exec = &mut Execution::new().threads(threads);
    learning(cfg, l).run(exec).unwrap().curve
}

const ALPHA_05: Learner = (LearnerName::Alpha, Some(0.5));
const UCB: Learner = (LearnerName::Ucb, None);

/// The α learners and UCB1 first, as their digests were pinned before the baselines.
const LEARNERS: [Learner; 10] = [
    ALPHA_05,
    (LearnerName::Alpha, Some(-2.0)),
    (LearnerName::Alpha, Some(10.0)),
    UCB,
    (LearnerName::Thompson, None),
    (LearnerName::EpsilonGreedy, None),
    (LearnerName::Exp3, None),
    (LearnerName::TsallisInf, None),
    (LearnerName::KlUcb, None),
    (LearnerName::Softmax, None),
];

/// 5 runs of 6 iterations.
fn sampled_frozenlake() -> policy_iteration::Checked {
    PolicyIteration {
        mode: ModeName::Sampled,
        samples: Some(300),
        // The fit the digests were taken with (the sampled mode before the
        // proximal fit became the default).
        fit: Fit::Ml,
        seed: 3,
        iterations: Some(6),
        runs: 5,
        ..PolicyIteration::exact(EnvName::Frozenlake, 0.5)
    }
    .check()
    .unwrap()
}

fn pi_digests(out: &policy_iteration::Runs) -> [u64; 3] {
    let first: Vec<f64> = out
        .first
        .iter()
        .flat_map(|it| {
            it.policy
                .iter()
                .copied()
                .chain([it.average_reward, it.eta, it.lambda])
        })
        .collect();
    [
        digest(&out.mean_average_reward),
        digest(&out.ci95),
        digest(&first),
    ]
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_curves_are_bit_identical_for_one_two_and_four_threads() {
    let cfg = small_regret();
    for l in LEARNERS {
        let one = curve(&cfg, l, 1);
        for threads in [2, 4] {
            let many = curve(&cfg, l, threads);
            assert_eq!(
                digest(&one.mean),
                digest(&many.mean),
                "{l:?}, {threads} threads"
            );
            assert_eq!(
                digest(&one.ci95),
                digest(&many.ci95),
                "{l:?}, {threads} threads"
            );
            assert_eq!(one.average_reward, many.average_reward, "{l:?}");
            assert_eq!(one.optimal_action, many.optimal_action, "{l:?}");
        }
    }
}

/// The curves of runs `range`, flat, run after run (what a worker of the page's pool returns).
fn flat_runs(cfg: &Regret, l: Learner, range: std::ops::Range<usize>) -> Vec<f64> {
    let valid = learning(cfg, l).check().unwrap();
    valid.runs(range, &mut Execution::new()).unwrap().concat()
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_pieces_of_any_split_folded_in_run_order_give_the_bits_of_one_call() {
    let cfg = small_regret();
    let n = cfg.runs.unwrap();
    // Every split below: one piece, empty pieces, one run each, and random cuts.
    let mut splits = vec![
        vec![0, n],
        vec![0, 5, 5, 17, n],
        (0..=n).collect::<Vec<_>>(),
    ];
    let mut x: u64 = 1;
    for _ in 0..4 {
        let mut cuts = vec![0, n];
        for _ in 0..5 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            cuts.push((x >> 33) as usize % (n + 1));
        }
        cuts.sort_unstable();
        splits.push(cuts);
    }
    for l in [ALPHA_05, UCB, (LearnerName::TsallisInf, None)] {
        let whole = curve(&cfg, l, 1);
        let valid = learning(&cfg, l).check().unwrap();
        for cuts in &splits {
            let mut acc = valid.accumulator();
            for w in cuts.windows(2) {
                let flat = flat_runs(&cfg, l, w[0]..w[1]);
                // Across a worker boundary the state travels as its parts.
                acc = regret::CurveAccumulator::from_parts(
                    acc.mean().to_vec(),
                    acc.m2().to_vec(),
                    acc.reward().to_vec(),
                    acc.optimal().to_vec(),
                    acc.runs(),
                )
                .unwrap();
                valid.fold(&mut acc, &flat).unwrap();
            }
            let merged = valid.finish(acc).unwrap();
            assert_eq!(digest(&whole.mean), digest(&merged.mean), "{l:?}, {cuts:?}");
            assert_eq!(digest(&whole.ci95), digest(&merged.ci95), "{l:?}, {cuts:?}");
            assert_eq!(
                whole.average_reward, merged.average_reward,
                "{l:?}, {cuts:?}"
            );
            assert_eq!(
                whole.optimal_action, merged.optimal_action,
                "{l:?}, {cuts:?}"
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_pieces_out_of_range_partial_or_of_another_horizon_are_errors() {
    let cfg = small_regret();
    let l = UCB;
    let valid = learning(&cfg, l).check().unwrap();
    let exec = &mut Execution::new();
    assert!(valid.runs(20..25, exec).is_err());
    #[allow(clippy::reversed_empty_ranges)]
    let backwards = 5..3;
    assert!(valid.runs(backwards, exec).is_err());
    assert!(learning(&cfg, (LearnerName::Alpha, Some(f64::NAN)))
        .check()
        .is_err());
    let mut acc = valid.accumulator();
    // Not whole runs; more runs than the experiment has.
    assert!(valid.fold(&mut acc, &[0.0; 901]).is_err());
    assert!(valid.fold(&mut acc, &vec![0.0; 25 * 900]).is_err());
    assert_eq!(acc.runs(), 0, "a refused piece folds nothing");
    valid.fold(&mut acc, &flat_runs(&cfg, l, 0..3)).unwrap();
    assert!(valid.finish(acc.clone()).is_err(), "runs missing");
    let mut other = regret::CurveAccumulator::new(200);
    assert!(valid.fold(&mut other, &[]).is_err());
    let parts = |mean: Vec<f64>, m2: Vec<f64>, runs| {
        let n = mean.len();
        regret::CurveAccumulator::from_parts(mean, m2, vec![0.0; n], vec![0.0; n], runs)
    };
    assert!(parts(vec![0.0; 3], vec![0.0; 2], 1).is_err());
    assert!(
        parts(vec![0.0; 3], vec![0.0, -1.0, 0.0], 1).is_err(),
        "a negative sum of squares"
    );
    let short = regret::CurveAccumulator::from_parts(
        vec![0.0; 3],
        vec![0.0; 3],
        vec![0.0; 2],
        vec![0.0; 3],
        1,
    );
    assert!(short.is_err());
    // Pieces and parts handed back by a caller: not finite, or a run count that
    // would overflow when the piece's runs are added to it.
    let mut nan = vec![0.0; 900];
    nan[607] = f64::NAN;
    assert!(valid.fold(&mut valid.accumulator(), &nan).is_err());
    assert!(parts(vec![f64::NAN; 300], vec![0.0; 300], 1).is_err());
    assert!(parts(vec![0.0; 300], vec![f64::INFINITY; 300], 1).is_err());
    let mut full = parts(vec![0.0; 300], vec![0.0; 300], usize::MAX).unwrap();
    assert!(valid.fold(&mut full, &[0.0; 900]).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn a_cancelled_parallel_regret_is_an_error() {
    let cfg = learning(&small_regret(), UCB);
    let stop = AtomicBool::new(false);
    let mut exec = Execution::new()
        .threads(2)
        .observe(|done| {
            if done >= 5 {
                stop.store(true, Ordering::Relaxed);
            }
        })
        .cancel_on(&stop);
    assert_eq!(cfg.run(&mut exec), Err(eppo::Error::Cancelled));
}

#[wasm_bindgen_test(unsupported = test)]
fn policy_iteration_runs_are_bit_identical_for_one_two_and_four_threads() {
    let cfg = sampled_frozenlake();
    let one = policy_iteration::run(&cfg, &mut Execution::new()).unwrap();
    for threads in [2, 4] {
        let many = policy_iteration::run(&cfg, &mut Execution::new().threads(threads)).unwrap();
        assert_eq!(pi_digests(&one), pi_digests(&many), "{threads} threads");
    }
    let mut seen = Vec::new();
    let stop = AtomicBool::new(false);
    let mut exec = Execution::new()
        .threads(2)
        .observe(|d| {
            seen.push(d);
            if d >= 2 {
                stop.store(true, Ordering::Relaxed);
            }
        })
        .cancel_on(&stop);
    let stopped = policy_iteration::run(&cfg, &mut exec);
    drop(exec);
    assert!(stopped.is_err());
    assert_eq!(seen, [1, 2]);
}

/// The digests of these runs, pinned, and the same natively and under Node:
/// the library's transcendentals are `eppo::numerics::fastmath` on both targets.
///
/// A change of a numerical algorithm that moves a digest re-pins it; its
/// commit message gives how far each result moved.
#[wasm_bindgen_test(unsupported = test)]
fn results_are_pinned_and_the_same_on_every_target() {
    let mut got: Vec<(String, u64)> = Vec::new();
    let cfg = small_regret();
    for l in LEARNERS {
        let c = curve(&cfg, l, 1);
        got.push((format!("regret {l:?} mean"), digest(&c.mean)));
        got.push((format!("regret {l:?} ci95"), digest(&c.ci95)));
    }
    let out = policy_iteration::run(&sampled_frozenlake(), &mut Execution::new()).unwrap();
    for (name, d) in ["mean", "ci95", "first"].iter().zip(pi_digests(&out)) {
        got.push((format!("frozenlake sampled {name}"), d));
    }
    let q = eppo::numerics::random::normals(20, 5);
    for alpha in [-10.0, 0.0, 0.5, 1.0, 2.0, 10.0] {
        let u = eppo::bandit::improve(&eppo::bandit::uniform(20), &q, alpha, 0.7).unwrap();
        let mut v = u.policy.clone();
        v.extend([u.lambda, u.dual]);
        got.push((format!("bandit alpha={alpha}"), digest(&v)));
    }
    for (task, alpha) in [(TaskName::Pendulum, 1.0), (TaskName::Lqr1, 0.5)] {
        let s = Settings {
            alpha,
            samples: 1000,
            ..Settings::for_task(task)
        };
        let mut run = Runner::new(&s.check().unwrap(), 0).unwrap();
        let mut v = Vec::new();
        for _ in 0..3 {
            let it = run.step().unwrap();
            v.extend([it.eta, it.lambda, it.divergence, it.batch_average_reward]);
        }
        v.extend_from_slice(run.critic_weights());
        got.push((format!("fa {task:?} alpha={alpha}"), digest(&v)));
    }
    #[rustfmt::skip]
    let pinned: [u64; 31] = [
        0x37067ac72e43046a, // regret Alpha(0.5) mean
        0x894a245b3ff4a0d4, // regret Alpha(0.5) ci95
        0xc360f23be3ffbdc1, // regret Alpha(-2.0) mean
        0x264dfd55351f28e2, // regret Alpha(-2.0) ci95
        0x01c86976cfd84100, // regret Alpha(10.0) mean
        0x42a2d359afd5ef34, // regret Alpha(10.0) ci95
        0xb763b137edbacaad, // regret Ucb mean
        0x55e9deb5e9182acf, // regret Ucb ci95
        0xeb3cc8995e197b2d, // regret Thompson mean
        0x87321850b01c28dc, // regret Thompson ci95
        0xdeecfccfd943eab1, // regret EpsilonGreedy mean
        0xfdf013e1345d492b, // regret EpsilonGreedy ci95
        0x41d1be7e9b033db1, // regret Exp3 mean
        0xc04e307dbf85f6f3, // regret Exp3 ci95
        0x9f6704ba4bcbd9c6, // regret TsallisInf mean (η_t = 4/√t)
        0x26dffdf96b3478d1, // regret TsallisInf ci95
        0x15aa8dc1f3cbe66e, // regret KlUcb mean
        0x6e4bccd3d03c6a77, // regret KlUcb ci95
        0x498d701e52519baf, // regret Softmax mean
        0xbde04b62d1268700, // regret Softmax ci95
        0x80e22aba2bf29daf, // frozenlake sampled mean
        0x54ef238577a933c6, // frozenlake sampled ci95
        0xc9e3dcabfec6b0bd, // frozenlake sampled first
        0x2ee649b4c15e5843, // bandit alpha=-10
        0x00226bdcd5021962, // bandit alpha=0
        0xc83f3bfce7cb4601, // bandit alpha=0.5
        0x81f174aff66e69a4, // bandit alpha=1
        0x904b629db6f9405e, // bandit alpha=2
        0xcba55040edb9e512, // bandit alpha=10
        // The fa rows were re-pinned for the critic's conjugate-gradient
        // steps: on the first batch (same samples) η, λ and the gain move by
        // ≤ 1e-7 relative, within the solve's tolerance; later batches are
        // sampled under those slightly different policies.
        0x64e0153bb98027f9, // fa Pendulum alpha=1
        // lqr1's trust region shrinks from the second iteration on (ε·0.95ⁱ).
        0x6599442d9b09da98, // fa Lqr1 alpha=0.5
    ];
    let table: Vec<String> = got
        .iter()
        .map(|(n, d)| format!("{d:#018x}, // {n}"))
        .collect();
    assert_eq!(
        got.iter().map(|g| g.1).collect::<Vec<_>>(),
        pinned,
        "\n{}",
        table.join("\n")
    );
}
