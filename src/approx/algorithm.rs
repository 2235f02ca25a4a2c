//! Algorithm 1 of the paper ("primal-dual entropic proximal policy
//! optimization with function approximation", §3.3–3.6): per iteration,
//! sample N one-step transitions under π_θ₀, evaluate the policy by
//! minimising the sample-based dual over the critic weights w
//! ([`crate::approx::critic`]), and improve it by the weighted ML fit
//! ([`crate::approx::actor`]).
//!
//! **Restarts.** The tasks are made ergodic by restarting from the initial
//! distribution μ₀ with probability p after every step (as the
//! average-reward REPS implementations do): the chain's kernel is
//! `(1 − p)P(s′|s, a) + p μ₀(s′)`. Its average reward is what the dual sees,
//! and the restart enters the feature difference in expectation,
//! `Δφ_t = (1 − p) φ(s′_t) + p E_μ₀[φ] − φ(s_t)`, with `s′_t` the dynamics'
//! next state (drawn whether or not the chain then restarts) and `E_μ₀[φ]`
//! the mean over [`MU0_DRAWS`] seeded draws from μ₀ (exact for the tabular
//! tasks, whose μ₀ is their start state). The tabular tasks already restart
//! where an episode ends, so their default p is 0.
//!
//! **Temperature.** A fixed η, the schedule `η_i = η₀ aⁱ` of §3.5, or the
//! trust region `D_α(ρ‖ρ₀) ≤ ε_i`, `ε_i = max(ε aⁱ, ε_min)`, with η optimised
//! jointly with w.
//!
//! **An unconverged critic is never used.** If the dual's Newton solve does
//! not converge, the iteration keeps the old policy and says so
//! (`policy_updated = false` with the critic's termination).

use crate::approx::actor::{Fit, Gaussian, Softmax, SOFTMAX_RIDGE};
use crate::approx::critic::{CriticSolution, SampleDual};
use crate::approx::features::Features;
use crate::approx::tasks::{ActionSpace, Riccati, Task, TaskName};
use crate::core::error::{Error, VectorReason};
use crate::core::ranges::{self, product};
use crate::core::temperature::Step;
pub use crate::core::temperature::Temperature;
use crate::core::termination::Termination;
use crate::numerics::random::{categorical, cumulative, stream, Gauss};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Draws from μ₀ that estimate `E_μ₀[φ]`.
pub const MU0_DRAWS: usize = 2000;

/// Every setting of a run, the task's published defaults filled in
/// ([`Settings::for_task`]); read from JSON or the command line as
/// [`crate::experiment::FunctionApproximation`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// The task.
    pub task: TaskName,
    /// The divergence's α (`[−100, 100]`).
    pub alpha: f64,
    /// How η is chosen per iteration.
    pub temperature: Temperature,
    /// The number of critic (and pendulum actor) features: random Fourier
    /// features on the pendulum; fixed by the task elsewhere (LQR: the
    /// quadratic features, `n(n+1)/2 + n`; tabular: one-hot, one per state).
    pub features: usize,
    /// Fourier bandwidths per observation dimension (pendulum only).
    pub bandwidth: Vec<f64>,
    /// N, the one-step transitions sampled per iteration.
    pub samples: usize,
    /// Iterations per run.
    pub iterations: usize,
    /// Independent runs (run r samples from stream r + 1 of the seed).
    pub runs: usize,
    /// The seed of the samples (and of the Fourier features).
    pub seed: u64,
    /// The restart probability p per step.
    pub restart: f64,
    /// The Gaussian actor's initial `Σ = v·I`.
    pub initial_variance: f64,
    /// The floor on Σ's eigenvalues.
    pub variance_floor: f64,
    /// Tabular tasks only: replace each sample's reward and `φ(s′)` by their
    /// means over the batch's samples of the same (s, a) (the empirical
    /// model of the tabular sampled mode) instead of the single sample of
    /// §3.4. The dual is then the tabular one (up to the ridge).
    pub model_expectation: bool,
    /// Tabular tasks only: after the N samples, run on until the chain is
    /// back at the start state (at most N more), so that the batch is a union
    /// of whole cycles from the start state, as in the tabular sampled mode
    /// ([`crate::tabular::policy_iteration`]); otherwise exactly N samples.
    pub whole_cycles: bool,
    /// The softmax actor's ridge ν toward its previous θ
    /// ([`crate::approx::actor::Softmax::fit`]).
    pub softmax_ridge: f64,
    /// Pendulum only: episodes of gymnasium's Pendulum-v1 protocol on which
    /// the final mean policy is scored ([`crate::approx::evaluation`]); `None`
    /// scores nothing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluate: Option<usize>,
}

/// [`Settings`] checked against [`crate::core::ranges`]: what [`Runner::new`]
/// and [`crate::approx::run`] take. Built only by [`Settings::check`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Checked(Settings);

impl std::ops::Deref for Checked {
    type Target = Settings;
    fn deref(&self) -> &Settings {
        &self.0
    }
}

impl Default for Settings {
    /// The pendulum's defaults.
    fn default() -> Settings {
        Settings::for_task(TaskName::Pendulum)
    }
}

impl Settings {
    /// The published defaults of a task (the settings the tests certify).
    pub fn for_task(task: TaskName) -> Settings {
        let tr = |epsilon, decay, epsilon_min| Temperature::TrustRegion {
            epsilon,
            decay,
            epsilon_min,
        };
        let base = Settings {
            task,
            alpha: 1.0,
            temperature: tr(0.1, 1.0, 0.1),
            features: 100,
            bandwidth: vec![0.5, 0.5, 4.0],
            samples: 5000,
            iterations: 30,
            runs: 10,
            seed: 0,
            restart: 0.01,
            initial_variance: 8.0,
            variance_floor: 0.01,
            model_expectation: false,
            whole_cycles: false,
            softmax_ridge: SOFTMAX_RIDGE,
            evaluate: None,
        };
        match task {
            TaskName::Pendulum => base,
            TaskName::Lqr1 => Settings {
                features: 2,
                // A shrinking step: at α ≤ −3 a fixed ε = 0.1 left J/J* at 1.14–1.41.
                temperature: tr(0.1, 0.95, 0.01),
                bandwidth: vec![],
                samples: 1000,
                restart: 0.05,
                initial_variance: 1.0,
                variance_floor: 0.01,
                ..base
            },
            TaskName::Lqr2 => Settings {
                features: 5,
                bandwidth: vec![],
                temperature: tr(0.1, 0.95, 0.01),
                iterations: 80,
                restart: 0.01,
                initial_variance: 1.0,
                variance_floor: 0.1,
                ..base
            },
            _ => {
                let env = task.env().expect("tabular");
                let p = env.preset();
                Settings {
                    features: env.build().states(),
                    bandwidth: vec![],
                    temperature: Temperature::Schedule {
                        eta0: p.eta0,
                        decay: p.decay,
                    },
                    samples: p.samples,
                    iterations: p.iterations,
                    runs: p.runs,
                    restart: 0.0,
                    ..base
                }
            }
        }
    }

    /// The most samples a batch can hold: N, or 2N with [`Settings::whole_cycles`].
    pub(crate) fn max_batch(&self) -> usize {
        if self.whole_cycles {
            2 * self.samples
        } else {
            self.samples
        }
    }

    /// These settings, checked against every range and budget.
    ///
    /// # Errors
    /// Names the first field out of its range.
    pub fn check(&self) -> Result<Checked, Error> {
        ranges::ALPHA.check(self.alpha)?;
        self.temperature.check(ranges::FA_EPSILON)?;
        ranges::FA_SAMPLES.check(self.samples)?;
        ranges::ITERATIONS.check(self.iterations)?;
        ranges::RUNS.check(self.runs)?;
        ranges::RESTART.check(self.restart)?;
        ranges::INITIAL_VARIANCE.check(self.initial_variance)?;
        ranges::VARIANCE_FLOOR.check(self.variance_floor)?;
        ranges::SOFTMAX_RIDGE.check(self.softmax_ridge)?;
        for (name, on) in [
            ("model_expectation", self.model_expectation),
            ("whole_cycles", self.whole_cycles),
        ] {
            if on && self.task.env().is_none() {
                return Err(Error::Vector {
                    name,
                    reason: VectorReason::Rule(
                        "is only defined for the tabular tasks (chain, cliffwalking, frozenlake)",
                    ),
                });
            }
        }
        // The Gaussian actor has no softmax: another ridge there would be ignored.
        if self.softmax_ridge != SOFTMAX_RIDGE && self.task.env().is_none() {
            return Err(Error::Vector {
                name: "softmax_ridge",
                reason: VectorReason::Rule("is only used by the softmax actor of the tabular tasks (chain, cliffwalking, frozenlake)"),
            });
        }
        let fixed = Settings::for_task(self.task).features;
        match self.task {
            TaskName::Pendulum => {
                ranges::FA_FEATURES.check(self.features)?;
                if self.bandwidth.len() != 3
                    || self.bandwidth.iter().any(|b| !(b.is_finite() && *b > 0.0))
                {
                    return Err(Error::Vector {
                        name: "bandwidth",
                        reason: VectorReason::Rule(
                            "the pendulum needs 3 positive bandwidths, on (cos θ, sin θ, θ̇)",
                        ),
                    });
                }
            }
            _ if self.features != fixed => {
                return Err(Error::Parameter {
                    name: "features",
                    value: self.features as f64,
                    allowed: "the task's own count (LQR: its quadratic features, 2 or 5; tabular: one per state)",
                });
            }
            _ => {}
        }
        if let Some(episodes) = self.evaluate {
            crate::approx::evaluation::check(self.task, self.features, episodes)?;
        }
        let (runs, iterations, samples, features) = (
            self.runs as u64,
            self.iterations as u64,
            self.max_batch() as u64,
            self.features as u64,
        );
        ranges::FA_BATCH.check(product(&[samples, features]))?;
        ranges::FA_WORK.check(product(&[runs, iterations, samples, features, features]))?;
        let actions = match self.task.build().action_space() {
            ActionSpace::Continuous(m) | ActionSpace::Discrete(m) => m as u64,
        };
        ranges::FA_OUTPUT.check(product(&[iterations, features + 1, actions]))?;
        Ok(Checked(self.clone()))
    }
}

/// The actor's parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Actor {
    /// Linear-Gaussian `N(Kψ(s) + k, Σ)` (continuous actions).
    Gaussian(Gaussian),
    /// Softmax-linear `π(a|s) ∝ exp(θ_aᵀψ(s))` (discrete actions).
    Softmax(Softmax),
}

/// What one iteration did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iteration {
    /// The temperature η used.
    pub eta: f64,
    /// The normaliser λ of the weights (eq. dual, eliminated by the one-dimensional solve).
    pub lambda: f64,
    /// `D_α(ρ‖b)` over the batch: the size of the step.
    pub divergence: f64,
    /// The trust region's ε at this iteration (`None` for η given).
    pub epsilon: Option<f64>,
    /// The mean reward of the batch (sampled under the old policy).
    pub batch_average_reward: f64,
    /// `1/Σ ρ_t²`, the samples that carry the fit.
    pub effective_sample_size: f64,
    /// Samples whose weight κ clamped to 0 (α > 1).
    pub clamped: usize,
    /// Newton steps of the critic's dual.
    pub critic_newton_steps: u32,
    /// Hessians the critic built (the other steps solved the Newton system
    /// by conjugate gradients preconditioned with the last one).
    pub critic_hessians: u32,
    /// The Hessian–vector products of those conjugate-gradient steps.
    pub critic_hessian_products: u32,
    /// `max |∇G|` of the dual at the critic's solution.
    pub critic_gradient_norm: f64,
    /// Why the critic's solve stopped; an unconverged critic is not used.
    pub critic_termination: Termination,
    /// Why the critic did not converge, in words, with how many samples
    /// carried its weights (`None` when it converged).
    pub critic_reason: Option<String>,
    /// The fit's outcome (`None` when the critic did not converge and no fit was made).
    pub actor_fit: Option<Fit>,
    /// Whether the policy changed: only after a converged critic and a successful fit.
    pub policy_updated: bool,
    /// The actor after the iteration.
    pub actor: Actor,
    /// LQR: the exact average reward of the new policy with its noise;
    /// tabular: the exact gain of the new policy. `None` if unstable or not
    /// available (pendulum).
    pub exact_average_reward: Option<f64>,
    /// LQR: the exact average reward of the new mean policy (Σ = 0).
    pub exact_average_reward_mean: Option<f64>,
}

/// One batch of transitions (row-major, one row per sample: N rows, or
/// between N and 2N with [`Settings::whole_cycles`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Batch {
    /// `Δφ_t = (1 − p) φ(s′_t) + p E_μ₀[φ] − φ(s_t)`, `N × d`.
    pub dphi: Vec<f64>,
    /// The actor's inputs ψ(s_t), `N × d_ψ`.
    pub psi: Vec<f64>,
    /// The actions taken (as sampled, before any clipping; an index for
    /// discrete actions), `N × m`.
    pub actions: Vec<f64>,
    /// The rewards `r_t`, `N`.
    pub rewards: Vec<f64>,
    /// `s_t`, `N × state_dim`.
    pub states: Vec<f64>,
    /// The dynamics' `s′_t` (the chain continues from `s′_t` unless it
    /// restarts), `N × state_dim`.
    pub next_states: Vec<f64>,
}

/// One running instance of Algorithm 1.
#[derive(Debug, Clone)]
pub struct Runner {
    settings: Settings,
    task: Task,
    critic_features: Features,
    actor: Actor,
    w: Vec<f64>,
    eta: Option<f64>,
    phi0: Vec<f64>,
    iteration: usize,
    rng: ChaCha8Rng,
    gauss: Gauss,
    riccati: Option<Riccati>,
    /// The last iteration's batch and dual, whose buffers the next iteration
    /// refills (no allocation of the N × d arrays per iteration).
    spare: Option<(Batch, SampleDual)>,
}

impl Runner {
    /// Run `run` of the settings (its samples from stream `run + 1` of the seed).
    ///
    /// # Errors
    /// A Riccati solve that fails (LQR).
    pub fn new(settings: &Checked, run: u64) -> Result<Runner, Error> {
        let task = settings.task.build();
        let obs = task.obs_dim();
        // The actor's ψ is the critic's φ, except on LQR where it is x itself.
        let critic_features = match &task {
            Task::Lqr(l) => Features::quadratic(l.n)?,
            Task::Pendulum(_) => Features::fourier(
                &settings.bandwidth,
                settings.features,
                settings.seed.wrapping_add(run),
            )?,
            Task::Tabular(_, m) => Features::one_hot(m.states())?,
        };
        // LQR's actor is linear in x: ψ(x) = x (the quadratic map's tail).
        let psi_len = match &task {
            Task::Lqr(l) => l.n,
            _ => critic_features.len(),
        };
        let actor = match task.action_space() {
            ActionSpace::Continuous(m) => {
                Actor::Gaussian(Gaussian::isotropic(m, psi_len, settings.initial_variance)?)
            }
            ActionSpace::Discrete(k) => Actor::Softmax(Softmax::uniform(k, psi_len)?),
        };
        let riccati = match &task {
            Task::Lqr(l) => Some(l.riccati()?),
            _ => None,
        };
        let mut rng = stream(settings.seed, run + 1);
        let mut gauss = Gauss::default();
        let d = critic_features.len();
        let mut phi0 = vec![0.0; d];
        let mut s = vec![0.0; task.state_dim()];
        let mut o = vec![0.0; obs];
        let mut f = vec![0.0; d];
        let draws = if matches!(task, Task::Tabular(..)) {
            1
        } else {
            MU0_DRAWS
        };
        for _ in 0..draws {
            task.reset(&mut rng, &mut gauss, &mut s);
            task.observe(&s, &mut o);
            critic_features.eval(&o, &mut f);
            for (a, b) in phi0.iter_mut().zip(&f) {
                *a += b / draws as f64;
            }
        }
        Ok(Runner {
            settings: (**settings).clone(),
            task,
            critic_features,
            actor,
            w: vec![0.0; d],
            eta: None,
            phi0,
            iteration: 0,
            rng,
            gauss,
            riccati,
            spare: None,
        })
    }

    /// The task being learned.
    pub fn task(&self) -> &Task {
        &self.task
    }
    /// The current actor π_θ.
    pub fn actor(&self) -> &Actor {
        &self.actor
    }
    /// The critic's features φ (on the pendulum and the tabular tasks also the actor's ψ).
    pub fn features(&self) -> &Features {
        &self.critic_features
    }
    /// The critic's weights w (`V^w = wᵀφ`).
    pub fn critic_weights(&self) -> &[f64] {
        &self.w
    }
    /// Iterations done so far.
    pub fn iteration(&self) -> usize {
        self.iteration
    }
    /// The DARE's solution (LQR only).
    pub fn riccati(&self) -> Option<&Riccati> {
        self.riccati.as_ref()
    }

    /// ψ(s) of an observation into `out` (the critic's features, or for LQR
    /// the state itself).
    fn psi(&self, o: &[f64], phi: &[f64], out: &mut [f64]) {
        match self.task {
            Task::Lqr(_) => out.copy_from_slice(o),
            _ => out.copy_from_slice(phi),
        }
    }

    fn psi_len(&self) -> usize {
        match &self.actor {
            Actor::Gaussian(g) => g.inputs(),
            Actor::Softmax(_) => self.critic_features.len(),
        }
    }

    /// The critic's value `V^w(s)`.
    pub fn value(&self, s: &[f64]) -> f64 {
        let mut o = vec![0.0; self.task.obs_dim()];
        self.task.observe(s, &mut o);
        let mut f = vec![0.0; self.critic_features.len()];
        self.critic_features.eval(&o, &mut f);
        f.iter().zip(&self.w).map(|(a, b)| a * b).sum()
    }

    /// The mean action of the current policy at state s (Gaussian: `Kψ + k`;
    /// softmax: the most probable action's index).
    pub fn mean_action(&self, s: &[f64]) -> Vec<f64> {
        let mut o = vec![0.0; self.task.obs_dim()];
        self.task.observe(s, &mut o);
        let mut f = vec![0.0; self.critic_features.len()];
        self.critic_features.eval(&o, &mut f);
        let mut psi = vec![0.0; self.psi_len()];
        self.psi(&o, &f, &mut psi);
        match &self.actor {
            Actor::Gaussian(g) => {
                let mut out = vec![0.0; g.actions()];
                g.mean(&psi, &mut out);
                out
            }
            Actor::Softmax(sm) => {
                let mut p = vec![0.0; sm.actions()];
                sm.probs(&psi, &mut p);
                let best = (0..p.len()).fold(0, |b, i| if p[i] > p[b] { i } else { b });
                vec![best as f64]
            }
        }
    }

    /// The tabular policy `π(a|s)`, flat `S × A` (tabular tasks only).
    pub fn tabular_policy(&self) -> Option<Vec<f64>> {
        let (Task::Tabular(_, m), Actor::Softmax(sm)) = (&self.task, &self.actor) else {
            return None;
        };
        let (s_n, a_n) = (m.states(), m.actions());
        let mut pol = vec![0.0; s_n * a_n];
        let mut f = vec![0.0; s_n];
        for s in 0..s_n {
            self.critic_features.eval(&[s as f64], &mut f);
            sm.probs(&f, &mut pol[s * a_n..(s + 1) * a_n]);
        }
        Some(pol)
    }

    /// What iteration i solves for, and its trust region's ε if any.
    fn temperature(&self) -> (Step, Option<f64>) {
        let step = self.settings.temperature.at(self.iteration);
        match step {
            Step::Eta(_) => (step, None),
            Step::TrustRegion(e) => (step, Some(e)),
        }
    }

    /// One iteration of Algorithm 1: [`Runner::sample`] then [`Runner::improve`].
    ///
    /// # Errors
    /// A batch the dual cannot be built from (non-finite rewards).
    pub fn step(&mut self) -> Result<Iteration, Error> {
        let (mut batch, dual) = match self.spare.take() {
            Some((b, d)) => (b, Some(d)),
            None => (Batch::default(), None),
        };
        self.sample_into(&mut batch);
        let (it, dual) = self.improve_with(&batch, dual);
        if let Some(dual) = dual {
            self.spare = Some((batch, dual));
        }
        it
    }

    /// N transitions under the current policy, from a fresh draw of μ₀ and
    /// restarting with probability p after each step; with
    /// [`Settings::whole_cycles`], continued until the chain is back at its
    /// start state (at most N more).
    pub fn sample(&mut self) -> Batch {
        let mut batch = Batch::default();
        self.sample_into(&mut batch);
        batch
    }

    /// [`Runner::sample`] into the buffers of `batch` (every entry is overwritten).
    fn sample_into(&mut self, batch: &mut Batch) {
        let n = self.settings.max_batch();
        let d = self.critic_features.len();
        let dp = self.psi_len();
        let (obs, sd) = (self.task.obs_dim(), self.task.state_dim());
        let am = match self.task.action_space() {
            ActionSpace::Continuous(m) => m,
            ActionSpace::Discrete(_) => 1,
        };
        let p = self.settings.restart;
        let Batch {
            dphi,
            psi,
            actions,
            rewards,
            states,
            next_states,
        } = batch;
        for (v, len) in [
            (&mut *dphi, n * d),
            (&mut *psi, n * dp),
            (&mut *actions, n * am),
            (&mut *rewards, n),
            (&mut *states, n * sd),
            (&mut *next_states, n * sd),
        ] {
            // Every entry is written below: no need to clear.
            v.resize(len, 0.0);
        }
        let (mut s, mut s2) = (vec![0.0; sd], vec![0.0; sd]);
        let mut o = vec![0.0; obs];
        let (mut phi, mut phi2) = (vec![0.0; d], vec![0.0; d]);
        let mut probs = vec![
            0.0;
            if let Actor::Softmax(sm) = &self.actor {
                sm.actions()
            } else {
                0
            }
        ];
        let mut cdf = probs.clone();
        let mut rng = self.rng.clone();
        let mut gauss = self.gauss.clone();
        self.task.reset(&mut rng, &mut gauss, &mut s);
        let start = s.clone();
        self.task.observe(&s, &mut o);
        self.critic_features.eval(&o, &mut phi);
        let mut taken = n;
        for t in 0..n {
            if t >= self.settings.samples && s == start {
                taken = t;
                break;
            }
            let psi_t = &mut psi[t * dp..(t + 1) * dp];
            self.psi(&o, &phi, psi_t);
            let a_t = &mut actions[t * am..(t + 1) * am];
            match &self.actor {
                Actor::Gaussian(g) => g.sample(psi_t, &mut rng, &mut gauss, a_t),
                Actor::Softmax(sm) => {
                    sm.probs(psi_t, &mut probs);
                    cumulative(&probs, &mut cdf);
                    a_t[0] = categorical(&cdf, &mut rng) as f64;
                }
            }
            rewards[t] = self.task.step(&s, a_t, &mut rng, &mut gauss, &mut s2);
            states[t * sd..(t + 1) * sd].copy_from_slice(&s);
            next_states[t * sd..(t + 1) * sd].copy_from_slice(&s2);
            self.task.observe(&s2, &mut o);
            self.critic_features.eval(&o, &mut phi2);
            for (((x, &f2), &f0), &f1) in dphi[t * d..(t + 1) * d]
                .iter_mut()
                .zip(&phi2)
                .zip(&self.phi0)
                .zip(&phi)
            {
                *x = (1.0 - p) * f2 + p * f0 - f1;
            }
            if p > 0.0 && rng.random::<f64>() < p {
                self.task.reset(&mut rng, &mut gauss, &mut s);
                self.task.observe(&s, &mut o);
                self.critic_features.eval(&o, &mut phi);
            } else {
                std::mem::swap(&mut s, &mut s2);
                std::mem::swap(&mut phi, &mut phi2);
            }
        }
        self.rng = rng;
        self.gauss = gauss;
        dphi.truncate(taken * d);
        psi.truncate(taken * dp);
        actions.truncate(taken * am);
        rewards.truncate(taken);
        states.truncate(taken * sd);
        next_states.truncate(taken * sd);
    }

    /// Policy evaluation (the critic's dual) and improvement (the WML fit) on a batch.
    ///
    /// # Errors
    /// A batch the dual cannot be built from (non-finite rewards).
    pub fn improve(&mut self, batch: &Batch) -> Result<Iteration, Error> {
        self.improve_with(batch, None).0
    }

    /// [`Runner::improve`] with the buffers of an earlier dual (`None`: new
    /// ones); hands the dual back for the next batch (`None` after an error).
    fn improve_with(
        &mut self,
        batch: &Batch,
        dual: Option<SampleDual>,
    ) -> (Result<Iteration, Error>, Option<SampleDual>) {
        let d = self.critic_features.len();
        let Batch {
            dphi,
            psi,
            actions,
            rewards,
            ..
        } = batch;
        let batch_average_reward = rewards.iter().sum::<f64>() / rewards.len() as f64;
        let alpha = self.settings.alpha;
        let (temp, epsilon) = self.temperature();
        let averaged;
        let (dphi, rewards) = if self.settings.model_expectation {
            averaged = self.model_average(batch);
            (&averaged.0, &averaged.1)
        } else {
            (dphi, rewards)
        };
        let mut dual = match dual {
            Some(mut dual) => match dual.refill(dphi, rewards, d) {
                Ok(()) => dual,
                Err(e) => return (Err(e), None),
            },
            None => match SampleDual::new(dphi, rewards, d) {
                Ok(dual) => dual,
                Err(e) => return (Err(e), None),
            },
        };
        let sol = dual.solve(alpha, temp, &self.w, self.eta);
        let converged = sol.termination.converged();
        let mut actor_fit = None;
        let mut policy_updated = false;
        if converged {
            let fit = match &mut self.actor {
                Actor::Gaussian(g) => g.fit(psi, actions, &sol.rho, self.settings.variance_floor),
                Actor::Softmax(sm) => {
                    let idx: Vec<usize> = actions.iter().map(|&a| a as usize).collect();
                    sm.fit(psi, &idx, &sol.rho, self.settings.softmax_ridge)
                }
            };
            policy_updated = fit.termination.converged();
            actor_fit = Some(fit);
            self.w.clone_from(&sol.w);
            self.eta = Some(sol.eta);
        }
        self.iteration += 1;
        let (exact, exact_mean) = match self.exact_average_rewards() {
            Ok(e) => e,
            Err(e) => return (Err(e), Some(dual)),
        };
        let it = Ok(Iteration {
            eta: sol.eta,
            lambda: sol.lambda,
            divergence: sol.divergence,
            epsilon,
            batch_average_reward,
            effective_sample_size: sol.effective_sample_size,
            clamped: sol.clamped,
            critic_newton_steps: sol.newton_steps,
            critic_hessians: sol.hessians,
            critic_hessian_products: sol.hessian_products,
            critic_gradient_norm: sol.gradient_norm,
            critic_termination: sol.termination,
            critic_reason: (!converged).then(|| unconverged_reason(&sol, rewards.len())),
            actor_fit,
            policy_updated,
            actor: self.actor.clone(),
            exact_average_reward: exact,
            exact_average_reward_mean: exact_mean,
        });
        (it, Some(dual))
    }

    /// Rewards and `Δφ` averaged over the samples of each (s, a) (tabular).
    fn model_average(&self, batch: &Batch) -> (Vec<f64>, Vec<f64>) {
        let d = self.critic_features.len();
        let a_n = match self.task.action_space() {
            ActionSpace::Discrete(k) => k,
            ActionSpace::Continuous(_) => 1,
        };
        let n = batch.rewards.len();
        let key = |t: usize| batch.states[t] as usize * a_n + batch.actions[t] as usize;
        let mut count = vec![0usize; d * a_n];
        let mut sum_r = vec![0.0; d * a_n];
        let mut sum_phi = vec![0.0; d * a_n * d];
        for t in 0..n {
            let i = key(t);
            count[i] += 1;
            sum_r[i] += batch.rewards[t];
            for (x, &v) in sum_phi[i * d..(i + 1) * d]
                .iter_mut()
                .zip(&batch.dphi[t * d..(t + 1) * d])
            {
                *x += v;
            }
        }
        let mut dphi = vec![0.0; n * d];
        let mut rewards = vec![0.0; n];
        for t in 0..n {
            let i = key(t);
            let c = count[i] as f64;
            rewards[t] = sum_r[i] / c;
            for (x, &v) in dphi[t * d..(t + 1) * d]
                .iter_mut()
                .zip(&sum_phi[i * d..(i + 1) * d])
            {
                *x = v / c;
            }
        }
        (dphi, rewards)
    }

    /// The exact average rewards of the current policy (with noise, and of its mean).
    fn exact_average_rewards(&self) -> Result<(Option<f64>, Option<f64>), Error> {
        match (&self.task, &self.actor) {
            (Task::Lqr(l), Actor::Gaussian(g)) => {
                let zero = vec![0.0; g.actions() * g.actions()];
                Ok((
                    l.average_reward(&g.gain, &g.offset, &g.cov),
                    l.average_reward(&g.gain, &g.offset, &zero),
                ))
            }
            (Task::Tabular(_, m), _) => {
                let pol = self.tabular_policy().expect("tabular");
                Ok((Some(m.gain(&pol)?), None))
            }
            _ => Ok((None, None)),
        }
    }
}

/// A sentence on why the critic's solve stopped short, and how many of the
/// batch's n samples its last weights rested on.
fn unconverged_reason(sol: &CriticSolution, n: usize) -> String {
    let why = match sol.termination {
        Termination::IterationCap => "ran out of Newton steps",
        Termination::LineSearchFailed => "found no step that lowers the dual further",
        Termination::NotFinite => "met numbers too large or too small for doubles",
        Termination::Cancelled => "was cancelled",
        Termination::Converged => "converged",
    };
    let ess = sol.effective_sample_size;
    let thin = if ess.is_finite() && ess < 0.02 * n as f64 {
        ": the batch can hardly support this step"
    } else {
        ""
    };
    format!(
        "the critic {why}; its last weights rest on about {:.0} of {n} samples ({} at weight 0){thin}",
        if ess.is_finite() { ess } else { 0.0 },
        sol.clamped
    )
}
