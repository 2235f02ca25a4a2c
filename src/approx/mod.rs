//! Algorithm 1 with function approximation (paper §3.3–3.6): features, a
//! linear critic `V^w = wᵀφ`, parametric actors, on continuous tasks with an
//! exact optimum (LQR) and a swing-up (the pendulum), and the tabular
//! environments through one-hot features.
//!
//! * [`features`]: one-hot, Gaussian RBF grid, random Fourier, quadratic;
//! * [`critic`]: the sample-based dual in w (and η) with λ eliminated;
//! * [`actor`]: softmax-linear (Newton/IRLS) and linear-Gaussian (weighted least squares) fits;
//! * [`tasks`]: LQR with its Riccati and Lyapunov certificates, the pendulum, the tabular tasks;
//! * [`algorithm`]: the iteration, its settings and temperature control;
//! * [`report`]: a whole experiment as one serialisable result ([`run`]);
//! * [`evaluation`]: the pendulum's final mean policy on gymnasium's
//!   Pendulum-v1 protocol, and the policy exported as numbers;
//! * the small dense linear algebra they share is `crate::numerics::linalg`.

// Dense matrix code reads best with explicit indices (`a[i * n + j]`).
#![allow(clippy::needless_range_loop)]

pub mod actor;
pub mod algorithm;
pub mod critic;
pub mod evaluation;
pub mod features;
pub mod report;
pub mod tasks;

pub use algorithm::{Checked, Iteration, Runner, Settings, Temperature};
pub use report::{pendulum_grid, run, PendulumGrid, Report};
pub use tasks::TaskName;

/// Iterations per call of [`bench_pendulum`].
pub const BENCH_ITERATIONS: u32 = 10;

/// Benchmark workload: [`BENCH_ITERATIONS`] iterations of the pendulum's
/// defaults (N = 5000 samples, 100 Fourier features, α = 1, trust region)
/// from a fresh runner, checksummed as [`bench_pendulum_at`].
pub fn bench_pendulum() -> f64 {
    bench_pendulum_at(1.0, BENCH_ITERATIONS)
}

/// Benchmark workload: the first `iterations` iterations of the pendulum's
/// defaults at `alpha` from a fresh runner; the last batch's average reward
/// plus the critic's last η as a checksum.
pub fn bench_pendulum_at(alpha: f64, iterations: u32) -> f64 {
    let s = Settings {
        alpha,
        ..Settings::default()
    };
    let mut r = Runner::new(&s.check().expect("valid defaults"), 0).expect("valid defaults");
    let mut check = 0.0;
    for _ in 0..iterations {
        let it = r.step().expect("valid batch");
        check = it.batch_average_reward + it.eta;
    }
    check
}
