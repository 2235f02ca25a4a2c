//! Benchmark workloads (feature `bench`), the same code natively and in wasm:
//! the harness around them (`src/bin/eppo-bench.rs`, `scripts/bench.mjs`)
//! times each call and takes medians. Each returns a checksum so that the
//! work is not optimised away and native and wasm can be compared.

use crate::bandit::learner::LearnerName;
use crate::bandit::{improve_into, uniform};
use crate::core::parallel::Execution;
use crate::experiment::{PolicyIteration, Regret, SWEEP_ALPHAS as SWEEP};
use crate::numerics::random::normals;
use crate::tabular::envs::EnvName;
use crate::tabular::policy_iteration::{run, Runs};

/// A workload: its name, how many operations one call does (figures are per
/// operation), the unit of an operation, and the target per operation in ms.
pub struct Workload {
    /// What it runs.
    pub name: &'static str,
    /// Operations per call.
    pub ops: u32,
    /// The unit of an operation.
    pub unit: &'static str,
    /// The target time per operation, in ms.
    pub target_ms: f64,
}

/// Bandit updates per call of a `bandit` workload.
const UPDATES: u32 = 20_000;
const BANDIT_ALPHAS: [f64; 6] = [-10.0, 0.0, 0.5, 1.0, 2.0, 10.0];

const fn bandit_row(name: &'static str) -> Workload {
    Workload {
        name,
        ops: UPDATES,
        unit: "update",
        target_ms: 2e-3,
    }
}

/// Every workload, in the order of `run_workload`'s index.
pub const WORKLOADS: &[Workload] = &[
    bandit_row("bandit update, K=20, alpha=-10"),
    bandit_row("bandit update, K=20, alpha=0"),
    bandit_row("bandit update, K=20, alpha=0.5"),
    bandit_row("bandit update, K=20, alpha=1"),
    bandit_row("bandit update, K=20, alpha=2"),
    bandit_row("bandit update, K=20, alpha=10"),
    Workload {
        name: "regret protocol, alpha=0.5 (20 arms, 400 runs, T=1000)",
        ops: 1,
        unit: "run",
        target_ms: 100.0,
    },
    Workload {
        name: "regret sweep, 13 alphas + UCB1",
        ops: 1,
        unit: "sweep",
        target_ms: 1500.0,
    },
    Workload {
        name: "exact step, cliffwalking, warm-started (a 40-step run / 40)",
        ops: 40,
        unit: "step",
        target_ms: 0.5,
    },
    Workload {
        name: "exact run, chain (30 iterations)",
        ops: 1,
        unit: "run",
        target_ms: 30.0,
    },
    Workload {
        name: "exact run, cliffwalking (40 iterations)",
        ops: 1,
        unit: "run",
        target_ms: 30.0,
    },
    Workload {
        name: "exact run, frozenlake (50 iterations)",
        ops: 1,
        unit: "run",
        target_ms: 30.0,
    },
    Workload {
        name: "sampled frozenlake, 10 runs x 50 iterations x 2000 samples",
        ops: 1,
        unit: "run",
        target_ms: 150.0,
    },
    Workload {
        name: "exact step, cliffwalking, alpha in {-100, -50, 50, 100} (4 x 40-step runs / 160)",
        ops: 160,
        unit: "step",
        target_ms: 20.0,
    },
    Workload {
        name: "approx iteration, pendulum (N=5000, 100 features, alpha=1)",
        ops: crate::approx::BENCH_ITERATIONS,
        unit: "iteration",
        target_ms: 20.0,
    },
    worst_step_row("worst exact step, cliffwalking, alpha=-100"),
    worst_step_row("worst exact step, cliffwalking, alpha=-50"),
    worst_step_row("worst exact step, cliffwalking, alpha=-20"),
    worst_step_row("worst exact step, cliffwalking, alpha=-10"),
    worst_step_row("worst exact step, cliffwalking, alpha=-5"),
    worst_step_row("worst exact step, cliffwalking, alpha=-3"),
    worst_step_row("worst exact step, cliffwalking, alpha=3"),
    worst_step_row("worst exact step, cliffwalking, alpha=5"),
    worst_step_row("worst exact step, cliffwalking, alpha=10"),
    worst_step_row("worst exact step, cliffwalking, alpha=20"),
    worst_step_row("worst exact step, cliffwalking, alpha=50"),
    worst_step_row("worst exact step, cliffwalking, alpha=100"),
    Workload {
        name: "approx iteration, pendulum (N=5000, 100 features, alpha=5; the first)",
        ops: 1,
        unit: "iteration",
        target_ms: 20.0,
    },
    baseline_row("regret protocol, ucb (20 arms, 400 runs, T=1000)", 100.0),
    // A Gaussian draw per arm per step.
    baseline_row(
        "regret protocol, thompson (20 arms, 400 runs, T=1000)",
        250.0,
    ),
    baseline_row(
        "regret protocol, epsilon-greedy (20 arms, 400 runs, T=1000)",
        100.0,
    ),
    baseline_row("regret protocol, exp3 (20 arms, 400 runs, T=1000)", 100.0),
    // A Newton solve of the normaliser per step.
    baseline_row(
        "regret protocol, tsallis-inf (20 arms, 400 runs, T=1000)",
        250.0,
    ),
    baseline_row("regret protocol, kl-ucb (20 arms, 400 runs, T=1000)", 100.0),
    baseline_row(
        "regret protocol, softmax (20 arms, 400 runs, T=1000)",
        100.0,
    ),
    // Outside the dual's range the critic solves the primal in the 5000
    // sample weights, its trust-region η by a search over solves.
    Workload {
        name: "approx iteration, pendulum (N=5000, 100 features, alpha=-10; the first 3)",
        ops: 3,
        unit: "iteration",
        target_ms: 2000.0,
    },
    Workload {
        name: "approx iteration, pendulum (N=5000, 100 features, alpha=10; the first 3)",
        ops: 3,
        unit: "iteration",
        target_ms: 2000.0,
    },
];

/// The learners of workloads 28–34: [`LearnerName::ALL`] after the α learner.
const BASELINES: &[LearnerName] = LearnerName::ALL.split_at(1).1;

const fn baseline_row(name: &'static str, target_ms: f64) -> Workload {
    Workload {
        name,
        ops: 1,
        unit: "run",
        target_ms,
    }
}

fn baseline_curve(learner: LearnerName) -> f64 {
    let s = Regret::with_learner(learner, 400, 0);
    let c = s.run(&mut Execution::new()).expect("valid defaults").curve;
    c.mean[c.mean.len() - 1]
}

/// The ends of the α slider, where exact steps are slowest.
const EXTREME_ALPHAS: [f64; 4] = [-100.0, -50.0, 50.0, 100.0];

fn bandit(alpha: f64) -> f64 {
    // 100 value vectors Q ~ N(0, 1), cycled; each update starts from uniform.
    let qs: Vec<Vec<f64>> = (0..100).map(|s| normals(20, s)).collect();
    let pi0 = uniform(20);
    let mut out = vec![0.0; 20];
    let mut check = 0.0;
    for i in 0..UPDATES as usize {
        check += improve_into(&pi0, &qs[i % 100], alpha, 1.0, &mut out).lambda;
    }
    check
}

/// The runs of `s`, without the optimal gain that `settings::PolicyIteration::run`
/// also computes (not part of the timed work).
fn out(s: &PolicyIteration) -> Runs {
    let cfg = s.check().expect("valid preset");
    run(&cfg, &mut Execution::new()).expect("valid preset")
}

fn exact(name: EnvName) -> f64 {
    exact_at(name, 0.5)
}

fn exact_at(name: EnvName, alpha: f64) -> f64 {
    let s = PolicyIteration::exact(name, alpha);
    out(&s).first.last().map_or(0.0, |it| it.average_reward)
}

fn regret_curve(alpha: Option<f64>) -> f64 {
    let s = Regret {
        alpha,
        ..Regret::default()
    };
    let c = s.run(&mut Execution::new()).expect("valid defaults").curve;
    c.mean[c.mean.len() - 1]
}

/// The regret sweep of workload 7 (13 α + UCB1, 400 runs each) with each
/// curve's runs on `threads` threads (0: all cores): the scaling rows of
/// `eppo-bench --scaling`. The checksum is the same for every thread count.
pub fn regret_sweep_threads(threads: usize) -> f64 {
    let one = |alpha| {
        let s = Regret {
            alpha,
            ..Regret::default()
        };
        let c = s
            .run(&mut Execution::new().threads(threads))
            .expect("valid defaults")
            .curve;
        c.mean[c.mean.len() - 1]
    };
    SWEEP.iter().map(|&a| one(Some(a))).sum::<f64>() + one(None)
}

/// Runs workload `index` once; `None` for an unknown index.
pub fn run_workload(index: usize) -> Option<f64> {
    Some(match index {
        0..=5 => bandit(BANDIT_ALPHAS[index]),
        6 => regret_curve(Some(0.5)),
        7 => SWEEP.iter().map(|&a| regret_curve(Some(a))).sum::<f64>() + regret_curve(None),
        8 | 10 => exact(EnvName::Cliffwalking),
        9 => exact(EnvName::Chain),
        11 => exact(EnvName::Frozenlake),
        12 => {
            let s = PolicyIteration {
                seed: 0,
                ..PolicyIteration::fig4(EnvName::Frozenlake, 0.5)
            };
            out(&s).mean_average_reward[s.iterations() - 1]
        }
        13 => EXTREME_ALPHAS
            .iter()
            .map(|&a| exact_at(EnvName::Cliffwalking, a))
            .sum(),
        14 => crate::approx::bench_pendulum(),
        15..=26 => worst_step(index - 15),
        27 => crate::approx::bench_pendulum_at(5.0, 1),
        28..=34 => baseline_curve(BASELINES[index - 28]),
        35 => crate::approx::bench_pendulum_at(-10.0, 3),
        36 => crate::approx::bench_pendulum_at(10.0, 3),
        _ => return None,
    })
}

/// The α of the "worst exact step" rows, one each (workloads 15–26): the
/// slider's extremes and the regimes' edges.
const WORST_STEP_ALPHAS: [f64; 12] = [
    -100.0, -50.0, -20.0, -10.0, -5.0, -3.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0,
];

const fn worst_step_row(name: &'static str) -> Workload {
    Workload {
        name,
        ops: 1,
        unit: "step",
        target_ms: 20.0,
    }
}

/// Per α of [`WORST_STEP_ALPHAS`]: the cliffwalking runner of the paper's
/// schedule just before its most expensive step, the one with the most
/// Newton steps (ties: the most evaluations) of the 40. Built by the
/// harness's untimed warm-up call; a clock is not available in wasm, so the
/// step is chosen by its work.
fn worst_step_runners() -> &'static [crate::tabular::policy_iteration::Runner] {
    static CACHE: std::sync::OnceLock<Vec<crate::tabular::policy_iteration::Runner>> =
        std::sync::OnceLock::new();
    CACHE.get_or_init(|| {
        WORST_STEP_ALPHAS
            .iter()
            .map(|&alpha| {
                let s = PolicyIteration::exact(EnvName::Cliffwalking, alpha);
                let mut runner = s.runner().expect("valid preset");
                let mut before = Vec::with_capacity(s.iterations());
                let mut work = Vec::with_capacity(s.iterations());
                for _ in 0..s.iterations() {
                    before.push(runner.clone());
                    let it = runner.step().expect("valid preset");
                    work.push((it.newton_steps, it.evaluations));
                }
                let k = (0..work.len()).max_by_key(|&i| work[i]).unwrap_or(0);
                before.swap_remove(k)
            })
            .collect()
    })
}

/// Workload `15 + i`: the worst exact step of α = `WORST_STEP_ALPHAS[i]` on
/// cliffwalking, re-solved from its runner (the target: at most 20 ms natively).
fn worst_step(i: usize) -> f64 {
    let mut runner = worst_step_runners()[i].clone();
    runner.step().map_or(f64::NAN, |it| it.average_reward)
}
