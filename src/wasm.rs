//! The wasm boundary: plain objects in (serde-wasm-bindgen), plain objects out,
//! errors thrown as JS `Error`s carrying the crate's message. The only module
//! that names `wasm_bindgen` or `js_sys`.

use crate::bandit::{self, regime};
use crate::divergence;
use crate::envs::{chain, ChainParams, EnvName, Grid};
use crate::mdp::Mdp;
use crate::policy_iteration::{self, Mode, Runner, Temperature};
use crate::regret::{self, Learner};
use crate::Error;
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

fn to_js<T: Serialize>(v: &T) -> Result<JsValue, JsError> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| JsError::new(&e.to_string()))
}

fn from_js<T: for<'de> Deserialize<'de>>(v: JsValue) -> Result<T, JsError> {
    serde_wasm_bindgen::from_value(v).map_err(|e| JsError::new(&format!("invalid settings: {e}")))
}

/// A seed from the browser's crypto.
#[wasm_bindgen(js_name = randomSeed)]
pub fn random_seed() -> u32 {
    crate::sampling::os_seed() as u32
}

/// `k` arm values `Q(a) ~ N(0, 1)` from `seed` (stream 0 of the seed).
#[wasm_bindgen(js_name = armValues)]
pub fn arm_values(k: usize, seed: u32) -> Result<Vec<f64>, JsError> {
    if !(1..=1000).contains(&k) {
        return Err(JsError::new("arms must be an integer in [1, 1000]"));
    }
    Ok(crate::sampling::normals(k, u64::from(seed)))
}

/// `D_α(p‖q)`.
#[wasm_bindgen]
pub fn divergence(alpha: f64, p: Vec<f64>, q: Vec<f64>) -> Result<f64, JsError> {
    Ok(divergence::divergence(alpha, &p, &q)?)
}

/// `f_α(x)` at each x (for plotting; `Infinity` where it is infinite).
#[wasm_bindgen(js_name = generatorCurve)]
pub fn generator_curve(alpha: f64, xs: Vec<f64>) -> Result<Vec<f64>, JsError> {
    crate::error::check_alpha(alpha)?;
    Ok(xs
        .iter()
        .map(|&x| {
            if x >= 0.0 {
                divergence::f(alpha, x)
            } else {
                f64::NAN
            }
        })
        .collect())
}

#[derive(Serialize)]
struct BanditRun {
    policies: Vec<Vec<f64>>,
    lambdas: Vec<f64>,
    regimes: Vec<&'static str>,
}

/// `iterations` bandit improvement steps from the uniform policy, with λ and
/// the shape label of each policy.
#[wasm_bindgen(js_name = banditRun)]
pub fn bandit_run(
    alpha: f64,
    eta: f64,
    q: Vec<f64>,
    iterations: usize,
) -> Result<JsValue, JsError> {
    let t = bandit::iterate(None, &q, alpha, eta, iterations)?;
    let regimes = t.policies.iter().map(|p| regime(p).label()).collect();
    to_js(&BanditRun {
        policies: t.policies,
        lambdas: t.lambdas,
        regimes,
    })
}

#[derive(Deserialize)]
struct RegretRequest {
    #[serde(flatten)]
    config: regret::Config,
    /// `null` for UCB1.
    alpha: Option<f64>,
}

/// The regret experiment; `progress(runsDone)` is called after each run.
#[wasm_bindgen]
pub fn regret(request: JsValue, progress: &js_sys::Function) -> Result<JsValue, JsError> {
    let r: RegretRequest = from_js(request)?;
    let learner = r.alpha.map_or(Learner::Ucb, Learner::Alpha);
    let curve = regret::regret_with_progress(&r.config, learner, |done| {
        progress
            .call1(&JsValue::NULL, &JsValue::from(done as u32))
            .is_ok()
    })?;
    to_js(&curve)
}

/// Runs `start..end` of the regret experiment (for the page's worker pool):
/// their curves `C_1 … C_T`, run after run, flat (`(end − start) × horizon`
/// values); `progress(runsDone)` is called after each run.
#[wasm_bindgen(js_name = regretRuns)]
pub fn regret_runs(
    request: JsValue,
    start: usize,
    end: usize,
    progress: &js_sys::Function,
) -> Result<Vec<f64>, JsError> {
    let r: RegretRequest = from_js(request)?;
    let learner = r.alpha.map_or(Learner::Ucb, Learner::Alpha);
    if start > end {
        return Err(JsError::new("regretRuns: start must not exceed end"));
    }
    // Validates the settings and `end ≤ runs` before the first run.
    regret::regret_runs(&r.config, learner, end..end)?;
    let mut flat = Vec::with_capacity((end - start) * r.config.horizon);
    for run in start..end {
        for c in regret::regret_runs(&r.config, learner, run..run + 1)? {
            flat.extend(c);
        }
        let _ = progress.call1(&JsValue::NULL, &JsValue::from((run + 1 - start) as u32));
    }
    Ok(flat)
}

/// The mean and band of all runs' curves, given flat in run order as
/// [`regret_runs`] returns them: `{mean, ci95}`, the same bits as `regret`.
#[wasm_bindgen(js_name = regretMerge)]
pub fn regret_merge(request: JsValue, runs: &[f64]) -> Result<JsValue, JsError> {
    let r: RegretRequest = from_js(request)?;
    to_js(&regret::curve_from_runs(&r.config, runs)?)
}

/// What the page draws an environment from.
#[derive(Serialize)]
struct EnvView {
    states: usize,
    actions: usize,
    start: usize,
    /// Grid rows, or `None` for the chain.
    map: Option<Vec<String>>,
    moves: Option<[(i32, i32); 4]>,
    optimal_average_reward: f64,
    preset: crate::envs::Preset,
}

/// An environment: a named one, optionally with an edited grid.
#[derive(Deserialize)]
struct EnvSpec {
    name: EnvName,
    /// Edited map rows (grid environments only).
    #[serde(default)]
    map: Option<Vec<String>>,
    /// Entering-reward overrides `(cell, reward)`.
    #[serde(default)]
    rewards: Vec<(usize, f64)>,
}

impl EnvSpec {
    fn build(&self) -> Result<(Mdp, Option<Grid>), Error> {
        match self.name.grid() {
            None => Ok((chain(&ChainParams::default())?, None)),
            Some(mut g) => {
                if let Some(m) = &self.map {
                    g.map.clone_from(m);
                }
                g.rewards.clone_from(&self.rewards);
                Ok((g.build()?, Some(g)))
            }
        }
    }
}

/// Builds an environment for drawing, with its optimal gain.
#[wasm_bindgen(js_name = envView)]
pub fn env_view(spec: JsValue) -> Result<JsValue, JsError> {
    let spec: EnvSpec = from_js(spec)?;
    let (mdp, grid) = spec.build()?;
    let optimum = mdp.optimal()?;
    to_js(&EnvView {
        states: mdp.states(),
        actions: mdp.actions(),
        start: mdp.start(),
        map: grid.as_ref().map(|g| g.map.clone()),
        moves: grid.as_ref().map(|g| g.moves),
        optimal_average_reward: optimum.gain,
        preset: spec.name.preset(),
    })
}

#[derive(Deserialize)]
struct RunSpec {
    env: EnvSpec,
    alpha: f64,
    /// "exact" or "sampled".
    mode: String,
    #[serde(default)]
    samples: Option<usize>,
    #[serde(default)]
    eta0: Option<f64>,
    #[serde(default)]
    decay: Option<f64>,
    /// When given, the trust-region form replaces the schedule.
    #[serde(default)]
    epsilon: Option<f64>,
    #[serde(default)]
    seed: u64,
}

impl RunSpec {
    fn config(&self) -> Result<policy_iteration::Config, Error> {
        let preset = self.env.name.preset();
        let mode = match self.mode.as_str() {
            "exact" => Mode::Exact,
            "sampled" => Mode::Sampled {
                samples: self.samples.unwrap_or(preset.samples),
            },
            _ => {
                return Err(Error::Mdp(format!(
                    "mode '{}' is not exact or sampled",
                    self.mode
                )))
            }
        };
        let temperature = match self.epsilon {
            Some(epsilon) => Temperature::TrustRegion { epsilon },
            None => Temperature::Schedule {
                eta0: self.eta0.unwrap_or(preset.eta0),
                decay: self.decay.unwrap_or(preset.decay),
            },
        };
        let cfg = policy_iteration::Config {
            alpha: self.alpha,
            temperature,
            mode,
            seed: self.seed,
            fit: Default::default(),
        };
        cfg.validate()?;
        Ok(cfg)
    }
}

/// A running policy iteration, stepped by the page once per animation frame.
#[wasm_bindgen]
pub struct PolicyIteration {
    inner: Runner,
}

#[wasm_bindgen]
impl PolicyIteration {
    /// # Errors
    /// An invalid environment or setting, with the parameter named.
    #[wasm_bindgen(constructor)]
    pub fn new(spec: JsValue) -> Result<PolicyIteration, JsError> {
        let spec: RunSpec = from_js(spec)?;
        let cfg = spec.config()?;
        let (mdp, _) = spec.env.build()?;
        Ok(PolicyIteration {
            inner: Runner::new(mdp, cfg)?,
        })
    }

    /// One iteration: `{eta, lambda, values, policy, rho, average_reward,
    /// newton_steps, flow_residual, normalization_residual, divergence, converged}`.
    pub fn step(&mut self) -> Result<JsValue, JsError> {
        let it = self.inner.step()?;
        to_js(&it)
    }

    /// Iterations done so far.
    #[wasm_bindgen(getter)]
    pub fn iteration(&self) -> usize {
        self.inner.iteration()
    }

    /// The current policy, flat `S × A`.
    pub fn policy(&self) -> Vec<f64> {
        self.inner.policy().to_vec()
    }
}

#[derive(Deserialize)]
struct LearningCurveSpec {
    #[serde(flatten)]
    run: RunSpec,
    iterations: usize,
    runs: usize,
}

/// Several runs of policy iteration: mean gain per iteration and its band.
#[wasm_bindgen(js_name = learningCurve)]
pub fn learning_curve(spec: JsValue, progress: &js_sys::Function) -> Result<JsValue, JsError> {
    let spec: LearningCurveSpec = from_js(spec)?;
    let cfg = spec.run.config()?;
    let (mdp, _) = spec.run.env.build()?;
    let out = policy_iteration::run_with_progress(&mdp, cfg, spec.iterations, spec.runs, |done| {
        progress
            .call1(&JsValue::NULL, &JsValue::from(done as u32))
            .is_ok()
    })?;
    #[derive(Serialize)]
    struct Curve {
        mean: Vec<f64>,
        ci95: Vec<f64>,
    }
    to_js(&Curve {
        mean: out.mean_average_reward,
        ci95: out.ci95,
    })
}

/// The benchmark workloads: `[{name, ops, unit, target_ms}]`.
#[cfg(feature = "bench")]
#[wasm_bindgen(js_name = benchWorkloads)]
pub fn bench_workloads() -> Result<JsValue, JsError> {
    #[derive(Serialize)]
    struct W {
        name: &'static str,
        ops: u32,
        unit: &'static str,
        target_ms: f64,
    }
    let list: Vec<W> = crate::bench::WORKLOADS
        .iter()
        .map(|w| W {
            name: w.name,
            ops: w.ops,
            unit: w.unit,
            target_ms: w.target_ms,
        })
        .collect();
    to_js(&list)
}

/// Runs benchmark workload `index` once and returns its checksum.
#[cfg(feature = "bench")]
#[wasm_bindgen(js_name = benchRun)]
pub fn bench_run(index: usize) -> Result<f64, JsError> {
    crate::bench::run_workload(index).ok_or_else(|| JsError::new("unknown workload"))
}
