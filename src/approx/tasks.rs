//! Continuous tasks with an exact optimum (LQR) or a known behaviour (the
//! pendulum swing-up), and the tabular environments seen through states as
//! numbers.
//!
//! * LQR, average reward: `x′ = Ax + Bu + ω`, `ω ~ N(0, W)`, reward
//!   `−(xᵀQx + uᵀRu)`. The discrete algebraic Riccati equation (DARE)
//!   `P = Q + AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA` gives the optimal feedback
//!   `u = −K*x`, `K* = (R + BᵀPB)⁻¹BᵀPA`, and `J* = −tr(PW)`. A policy
//!   `u = Mx + k + e`, `e ~ N(0, Σ)` (the actor's `K` is M here; the optimum
//!   in that convention is `M* = −K*`) has the closed loop `F = A + BM`, the
//!   stationary mean `x̄ = (I − F)⁻¹Bk` and covariance `X = FXFᵀ + BΣBᵀ + W`
//!   (Lyapunov), so its exact average reward is
//!   `J = −tr(QX) − x̄ᵀQx̄ − tr(R(MXMᵀ + Σ)) − ūᵀRū` with `ū = Mx̄ + k`.
//! * Pendulum: gymnasium's `Pendulum-v1` (θ = 0 upright):
//!   `θ̇′ = clip(θ̇ + (3g/(2l) sin θ + 3u/(ml²)) dt, ±8)`, `θ′ = θ + θ̇′ dt`, u
//!   clipped to ±2, reward `−(norm(θ)² + 0.1θ̇² + 0.001u²)` with θ normalised
//!   to `[−π, π)`, start `θ ~ U[−π, π]`, `θ̇ ~ U[−1, 1]`; observation
//!   `(cos θ, sin θ, θ̇)`.
//! * Tabular: the state index as a one-entry vector, an action index likewise.
//!
//! Public: [`TaskName`], the tasks with their exact answers ([`Lqr`],
//! [`Riccati`], [`lyapunov`], [`Pendulum`]) for tests that check against
//! them, and [`Task`], what Algorithm 1 runs; the recursions' tolerances stay inside.

use crate::core::error::{check_finite_vec, printable, Error, Unconverged, VectorReason};
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::linalg::{cholesky, matmul, solve_damped, trace, transpose};
use crate::numerics::random::Gauss;
use crate::tabular::envs::EnvName;
use crate::tabular::mdp::Mdp;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The tasks by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskName {
    /// 1-D LQR ([`Lqr::one_d`]).
    Lqr1,
    /// 2-D LQR ([`Lqr::two_d`]).
    Lqr2,
    /// The pendulum swing-up ([`Pendulum`]).
    Pendulum,
    /// The paper's chain, through one-hot features.
    Chain,
    /// Cliffwalking, through one-hot features.
    Cliffwalking,
    /// Frozenlake, through one-hot features.
    Frozenlake,
}

impl TaskName {
    /// Every task, in the CLI's order.
    pub const ALL: [TaskName; 6] = [
        TaskName::Lqr1,
        TaskName::Lqr2,
        TaskName::Pendulum,
        TaskName::Chain,
        TaskName::Cliffwalking,
        TaskName::Frozenlake,
    ];

    /// # Errors
    /// An unknown name.
    pub fn parse(s: &str) -> Result<TaskName, Error> {
        TaskName::ALL
            .into_iter()
            .find(|t| t.as_str() == s)
            .ok_or_else(|| Error::UnknownName {
                kind: "task",
                name: printable(s),
                expected: "lqr1, lqr2, pendulum, chain, cliffwalking or frozenlake",
            })
    }

    /// The name as the CLI and JSON spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            TaskName::Lqr1 => "lqr1",
            TaskName::Lqr2 => "lqr2",
            TaskName::Pendulum => "pendulum",
            TaskName::Chain => "chain",
            TaskName::Cliffwalking => "cliffwalking",
            TaskName::Frozenlake => "frozenlake",
        }
    }

    /// The tabular environment behind the name, if any.
    pub fn env(self) -> Option<EnvName> {
        match self {
            TaskName::Chain => Some(EnvName::Chain),
            TaskName::Cliffwalking => Some(EnvName::Cliffwalking),
            TaskName::Frozenlake => Some(EnvName::Frozenlake),
            _ => None,
        }
    }

    /// The task itself.
    pub fn build(self) -> Task {
        match self {
            TaskName::Lqr1 => Task::Lqr(Lqr::one_d()),
            TaskName::Lqr2 => Task::Lqr(Lqr::two_d()),
            TaskName::Pendulum => Task::Pendulum(Pendulum::default()),
            _ => {
                let env = self.env().expect("tabular");
                Task::Tabular(env, env.build())
            }
        }
    }
}

/// A linear-quadratic regulator (average reward).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lqr {
    /// State dimension n.
    pub n: usize,
    /// Control dimension m.
    pub m: usize,
    #[serde(rename = "A")]
    /// A, row-major `n × n`.
    pub a: Vec<f64>,
    #[serde(rename = "B")]
    /// B, row-major `n × m`.
    pub b: Vec<f64>,
    #[serde(rename = "Q")]
    /// Q, row-major `n × n` (positive semi-definite).
    pub q: Vec<f64>,
    #[serde(rename = "R")]
    /// R, row-major `m × m` (positive definite).
    pub r: Vec<f64>,
    /// W, the covariance of the process noise.
    pub noise_cov: Vec<f64>,
    /// Restarts draw `x ~ N(0, initial_std²·I)`.
    pub initial_std: f64,
    #[serde(skip)]
    noise_chol: Vec<f64>,
}

/// The DARE's solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Riccati {
    /// P, row-major `n × n`.
    pub p: Vec<f64>,
    /// The optimal gain in the actor's convention `u = Mx`: `M* = −K*`, row-major `m × n`.
    pub gain: Vec<f64>,
    /// `J* = −tr(PW)`.
    pub optimal_average_reward: f64,
    /// Iterations of the Riccati recursion.
    pub iterations: u32,
    /// `max |P − Q − AᵀPA + AᵀPB(R + BᵀPB)⁻¹BᵀPA|`.
    pub residual: f64,
    /// Whether the recursion converged (to `RICCATI_TOL`).
    pub termination: Termination,
}

/// Stop the Riccati recursion when an update changes P by less than this (relative).
pub(crate) const RICCATI_TOL: f64 = 1e-14;
/// Riccati recursion steps before [`Termination::IterationCap`].
pub(crate) const RICCATI_MAX: u32 = 100_000;

impl Lqr {
    /// # Errors
    /// Sizes that do not match `n`, `m`; non-finite entries; W not positive
    /// definite; `initial_std` not positive.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        m: usize,
        a: Vec<f64>,
        b: Vec<f64>,
        q: Vec<f64>,
        r: Vec<f64>,
        noise_cov: Vec<f64>,
        initial_std: f64,
    ) -> Result<Lqr, Error> {
        for (name, v, len) in [
            ("A", &a, n * n),
            ("B", &b, n * m),
            ("Q", &q, n * n),
            ("R", &r, m * m),
            ("noise_cov", &noise_cov, n * n),
        ] {
            check_finite_vec(name, v)?;
            if v.len() != len {
                return Err(Error::Vector {
                    name,
                    reason: VectorReason::Length {
                        len: v.len(),
                        expected: len,
                    },
                });
            }
        }
        let mut noise_chol = noise_cov.clone();
        if !cholesky(&mut noise_chol, n) {
            return Err(Error::Vector {
                name: "noise_cov",
                reason: VectorReason::Rule("must be positive definite"),
            });
        }
        crate::core::error::check_range("initial_std", initial_std, 1e-9, 1e9, "in [1e-9, 1e9]")?;
        Ok(Lqr {
            n,
            m,
            a,
            b,
            q,
            r,
            noise_cov,
            initial_std,
            noise_chol,
        })
    }

    /// `A = 0.9, B = 1, Q = 1, R = 0.1, W = 0.01`, restarts from `N(0, 1)`.
    pub fn one_d() -> Lqr {
        Lqr::new(
            1,
            1,
            vec![0.9],
            vec![1.0],
            vec![1.0],
            vec![0.1],
            vec![0.01],
            1.0,
        )
        .unwrap_or_else(|e| panic!("valid: {e}"))
    }

    /// `A = [[0.9, 0.2], [0, 0.9]]`, `B = [0, 1]ᵀ`, `Q = I`, `R = 0.1`,
    /// `W = 0.01·I`, restarts from `N(0, I)`: the control acts where the noise
    /// does (the double integrator stalls the single-sample critic).
    pub fn two_d() -> Lqr {
        Lqr::new(
            2,
            1,
            vec![0.9, 0.2, 0.0, 0.9],
            vec![0.0, 1.0],
            vec![1.0, 0.0, 0.0, 1.0],
            vec![0.1],
            vec![0.01, 0.0, 0.0, 0.01],
            1.0,
        )
        .unwrap_or_else(|e| panic!("valid: {e}"))
    }

    /// `(R + BᵀPB)⁻¹BᵀPA` and the right side of the DARE at P.
    fn riccati_map(&self, p: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        let (n, m) = (self.n, self.m);
        let at = transpose(&self.a, n, n);
        let bt = transpose(&self.b, n, m);
        let pa = matmul(p, &self.a, n, n, n);
        let pb = matmul(p, &self.b, n, n, m);
        let mut s = matmul(&bt, &pb, m, n, m);
        for (x, r) in s.iter_mut().zip(&self.r) {
            *x += r;
        }
        let bpa = matmul(&bt, &pa, m, n, n);
        // K = S⁻¹ BᵀPA, column by column.
        let mut k = vec![0.0; m * n];
        let mut scratch = Vec::new();
        for j in 0..n {
            let mut col: Vec<f64> = (0..m).map(|i| bpa[i * n + j]).collect();
            solve_damped(&s, m, &mut col, &mut scratch)?;
            for i in 0..m {
                k[i * n + j] = col[i];
            }
        }
        let apa = matmul(&at, &pa, n, n, n);
        let correction = matmul(&transpose(&bpa, m, n), &k, n, m, n);
        let next = (0..n * n)
            .map(|i| self.q[i] + apa[i] - correction[i])
            .collect();
        Some((k, next))
    }

    /// Solves the DARE by the Riccati recursion from `P = Q`.
    ///
    /// # Errors
    /// `R + BᵀPB` singular along the way (R not positive definite).
    pub fn riccati(&self) -> Result<Riccati, Error> {
        let n = self.n;
        let mut p = self.q.clone();
        let mut termination = Termination::IterationCap;
        let mut it = 0;
        let fail = || Error::NoConvergence(Unconverged::Riccati);
        while it < RICCATI_MAX {
            it += 1;
            let (_, next) = self.riccati_map(&p).ok_or_else(fail)?;
            let scale = next.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let change = next
                .iter()
                .zip(&p)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            p = next;
            if !scale.is_finite() {
                termination = Termination::NotFinite;
                break;
            }
            if change <= RICCATI_TOL * scale {
                termination = Termination::Converged;
                break;
            }
        }
        let (k, next) = self.riccati_map(&p).ok_or_else(fail)?;
        let residual = next
            .iter()
            .zip(&p)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let pw = matmul(&p, &self.noise_cov, n, n, n);
        Ok(Riccati {
            optimal_average_reward: -trace(&pw, n),
            gain: k.iter().map(|x| -x).collect(),
            p,
            iterations: it,
            residual,
            termination,
        })
    }

    /// The exact average reward of `u = Mx + k + e`, `e ~ N(0, Σ)` (M row-major
    /// `m × n`); `None` if the closed loop `A + BM` is not stable.
    pub fn average_reward(&self, gain: &[f64], offset: &[f64], cov: &[f64]) -> Option<f64> {
        let (n, m) = (self.n, self.m);
        let bm = matmul(&self.b, gain, n, m, n);
        let f: Vec<f64> = self.a.iter().zip(&bm).map(|(a, b)| a + b).collect();
        let bsb = matmul(
            &matmul(&self.b, cov, n, m, m),
            &transpose(&self.b, n, m),
            n,
            m,
            n,
        );
        let c: Vec<f64> = bsb
            .iter()
            .zip(&self.noise_cov)
            .map(|(a, w)| a + w)
            .collect();
        let lyap = lyapunov(&f, &c, n);
        if !lyap.termination.converged() {
            return None;
        }
        let x = lyap.x;
        // x̄ = (I − F)⁻¹ B k.
        let mut imf: Vec<f64> = f.iter().map(|v| -v).collect();
        for i in 0..n {
            imf[i * n + i] += 1.0;
        }
        let mut xbar = matmul(&self.b, offset, n, m, 1);
        let mut lu = imf.clone();
        if !crate::numerics::linalg::lu_solve(&mut lu, &mut xbar, n, 1e-14) {
            return None;
        }
        let mut ubar = matmul(gain, &xbar, m, n, 1);
        for (u, k) in ubar.iter_mut().zip(offset) {
            *u += k;
        }
        let quad = |mat: &[f64], v: &[f64], d: usize| -> f64 {
            (0..d)
                .map(|i| (0..d).map(|j| v[i] * mat[i * d + j] * v[j]).sum::<f64>())
                .sum()
        };
        let qx = trace(&matmul(&self.q, &x, n, n, n), n);
        let mxm = matmul(&matmul(gain, &x, m, n, n), &transpose(gain, m, n), m, n, m);
        let u_cov: Vec<f64> = mxm.iter().zip(cov).map(|(a, s)| a + s).collect();
        let ru = trace(&matmul(&self.r, &u_cov, m, m, m), m);
        Some(-(qx + quad(&self.q, &xbar, n) + ru + quad(&self.r, &ubar, m)))
    }

    /// `x′ = Ax + Bu` (no process noise); returns the reward `−(xᵀQx + uᵀRu)`.
    pub(crate) fn step_noise_free(&self, x: &[f64], u: &[f64], next: &mut [f64]) -> f64 {
        let (n, m) = (self.n, self.m);
        for i in 0..n {
            next[i] = (0..n).map(|j| self.a[i * n + j] * x[j]).sum::<f64>()
                + (0..m).map(|j| self.b[i * m + j] * u[j]).sum::<f64>();
        }
        self.reward(x, u)
    }

    /// `−(xᵀQx + uᵀRu)`.
    pub fn reward(&self, x: &[f64], u: &[f64]) -> f64 {
        let (n, m) = (self.n, self.m);
        let qx: f64 = (0..n)
            .map(|i| (0..n).map(|j| x[i] * self.q[i * n + j] * x[j]).sum::<f64>())
            .sum();
        let ru: f64 = (0..m)
            .map(|i| (0..m).map(|j| u[i] * self.r[i * m + j] * u[j]).sum::<f64>())
            .sum();
        -(qx + ru)
    }

    fn step(
        &self,
        x: &[f64],
        u: &[f64],
        rng: &mut impl Rng,
        g: &mut Gauss,
        next: &mut [f64],
    ) -> f64 {
        let (n, m) = (self.n, self.m);
        let reward = self.reward(x, u);
        let mut xi = [0.0; 8];
        for v in xi.iter_mut().take(n) {
            *v = g.sample(rng);
        }
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += self.a[i * n + j] * x[j];
            }
            for j in 0..m {
                s += self.b[i * m + j] * u[j];
            }
            for j in 0..=i {
                s += self.noise_chol[i * n + j] * xi[j];
            }
            next[i] = s;
        }
        reward
    }
}

/// The solution of `X = FXFᵀ + C`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lyapunov {
    /// X, row-major `n × n`.
    pub x: Vec<f64>,
    /// Doubling steps taken.
    pub doublings: u32,
    /// Not converged when F is not stable (ρ(F) ≥ 1).
    pub termination: Termination,
}

/// Solves the discrete Lyapunov equation `X = FXFᵀ + C` (`X = Σ_i FⁱC(Fⁱ)ᵀ`)
/// by doubling: `X ← X + F X Fᵀ`, `F ← F²`, each step doubling the number
/// of terms summed; it converges if and only if F is stable.
pub fn lyapunov(f: &[f64], c: &[f64], n: usize) -> Lyapunov {
    let mut x = c.to_vec();
    let mut fk = f.to_vec();
    for k in 1..=64 {
        let fx = matmul(&fk, &x, n, n, n);
        let add = matmul(&fx, &transpose(&fk, n, n), n, n, n);
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let inc = add.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in x.iter_mut().zip(&add) {
            *a += b;
        }
        fk = matmul(&fk, &fk, n, n, n);
        let fnorm = fk.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !inc.is_finite() || !fnorm.is_finite() || fnorm > 1e150 {
            return Lyapunov {
                x,
                doublings: k,
                termination: Termination::NotFinite,
            };
        }
        if inc <= 1e-17 * scale && fnorm < 1e-8 {
            return Lyapunov {
                x,
                doublings: k,
                termination: Termination::Converged,
            };
        }
    }
    Lyapunov {
        x,
        doublings: 64,
        termination: Termination::IterationCap,
    }
}

/// gymnasium's `Pendulum-v1` constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pendulum {
    /// Gravity g.
    pub g: f64,
    /// Mass m.
    pub m: f64,
    /// Length l.
    pub l: f64,
    /// Time step dt.
    pub dt: f64,
    /// Torque bound: actions are clipped to ±max_torque.
    pub max_torque: f64,
    /// Speed bound: θ̇ is clipped to ±max_speed.
    pub max_speed: f64,
}

impl Default for Pendulum {
    fn default() -> Self {
        Pendulum {
            g: 10.0,
            m: 1.0,
            l: 1.0,
            dt: 0.05,
            max_torque: 2.0,
            max_speed: 8.0,
        }
    }
}

/// θ normalised to `[−π, π)`.
pub fn angle_normalize(theta: f64) -> f64 {
    use std::f64::consts::PI;
    (theta + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// One step from `(θ, θ̇)` with torque u: `(reward, θ′, θ̇′)`.
    pub fn step(&self, theta: f64, theta_dot: f64, u: f64) -> (f64, f64, f64) {
        let u = u.clamp(-self.max_torque, self.max_torque);
        let th = angle_normalize(theta);
        let cost = th * th + 0.1 * theta_dot * theta_dot + 0.001 * u * u;
        let acc = 3.0 * self.g / (2.0 * self.l) * fastmath::sin(theta)
            + 3.0 / (self.m * self.l * self.l) * u;
        let new_dot = (theta_dot + acc * self.dt).clamp(-self.max_speed, self.max_speed);
        (-cost, theta + new_dot * self.dt, new_dot)
    }
}

/// Continuous actions of a dimension, or a number of discrete ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionSpace {
    /// Continuous actions of this dimension.
    Continuous(usize),
    /// This many discrete actions.
    Discrete(usize),
}

/// A task the sampler can run.
#[derive(Debug, Clone)]
pub enum Task {
    /// A linear-quadratic regulator.
    Lqr(Lqr),
    /// The pendulum.
    Pendulum(Pendulum),
    /// A tabular environment (the state is its index).
    Tabular(EnvName, Mdp),
}

impl Task {
    /// The state's length.
    pub(crate) fn state_dim(&self) -> usize {
        match self {
            Task::Lqr(l) => l.n,
            Task::Pendulum(_) => 2,
            Task::Tabular(..) => 1,
        }
    }

    /// The observation's length (the features' input).
    pub(crate) fn obs_dim(&self) -> usize {
        match self {
            Task::Lqr(l) => l.n,
            Task::Pendulum(_) => 3,
            Task::Tabular(..) => 1,
        }
    }

    /// Continuous or discrete actions, and how many.
    pub(crate) fn action_space(&self) -> ActionSpace {
        match self {
            Task::Lqr(l) => ActionSpace::Continuous(l.m),
            Task::Pendulum(_) => ActionSpace::Continuous(1),
            Task::Tabular(_, m) => ActionSpace::Discrete(m.actions()),
        }
    }

    /// The observation of state `s`.
    pub fn observe(&self, s: &[f64], o: &mut [f64]) {
        match self {
            Task::Pendulum(_) => {
                let (sin, cos) = fastmath::sin_cos(s[0]);
                o[0] = cos;
                o[1] = sin;
                o[2] = s[1];
            }
            _ => o.copy_from_slice(s),
        }
    }

    /// A draw from the initial-state distribution μ₀.
    pub fn reset(&self, rng: &mut impl Rng, g: &mut Gauss, s: &mut [f64]) {
        match self {
            Task::Lqr(l) => {
                for x in s.iter_mut() {
                    *x = l.initial_std * g.sample(rng);
                }
            }
            Task::Pendulum(_) => {
                use std::f64::consts::PI;
                s[0] = rng.random_range(-PI..PI);
                s[1] = rng.random_range(-1.0..1.0);
            }
            Task::Tabular(_, m) => s[0] = m.start() as f64,
        }
    }

    /// One transition: writes s′ and returns the reward. A discrete action is
    /// `action[0]` as an index.
    pub fn step(
        &self,
        s: &[f64],
        action: &[f64],
        rng: &mut impl Rng,
        g: &mut Gauss,
        next: &mut [f64],
    ) -> f64 {
        match self {
            Task::Lqr(l) => l.step(s, action, rng, g, next),
            Task::Pendulum(p) => {
                let (r, th, dot) = p.step(s[0], s[1], action[0]);
                next[0] = th;
                next[1] = dot;
                r
            }
            Task::Tabular(_, m) => {
                let outs = m.outcomes(s[0] as usize, action[0] as usize);
                let u = rng.random::<f64>();
                let mut acc = 0.0;
                // u rounded past the total falls to the last outcome with mass.
                let mut pick = outs.iter().rev().find(|o| o.p > 0.0).unwrap_or(&outs[0]);
                for o in outs {
                    acc += o.p;
                    if u < acc {
                        pick = o;
                        break;
                    }
                }
                next[0] = pick.next as f64;
                pick.reward
            }
        }
    }
}
