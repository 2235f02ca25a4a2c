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
//! * [`dense`]: the small dense linear algebra they share.

pub mod actor;
pub mod algorithm;
pub mod critic;
pub mod dense;
pub mod features;
pub mod tasks;

pub use algorithm::{Iteration, Runner, Settings, Temperature};
pub use tasks::TaskName;
