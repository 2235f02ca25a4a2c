//! The wasm boundary: every export takes one settings object of
//! [`eppo::experiment`] (read with [`experiment::read`]: unknown fields refused,
//! exact integer types, messages in the page's words), runs it and returns
//! what the result type serialises to — the same object the CLI prints.
//! Errors are thrown as JS `Error`s carrying the crate's message. The only
//! module that names `wasm_bindgen` or `js_sys`.

use eppo::approx;
use eppo::bandit::regret::{CurveAccumulator, ValidRegret};
use eppo::core::error::SettingsReason;
use eppo::core::parallel::Execution;
use eppo::core::temperature::VARIANT_FIELDS;
use eppo::experiment::{self, Arms, BanditRun, BanditStep, Divergence, Env, GeneratorCurve};
use eppo::experiment::{PolicyIteration as Settings, Regret};
use eppo::tabular::policy_iteration::Runner;
use eppo::Error;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

/// Installs the panic hook (feature `panic-hook`): a panic is logged to the
/// console with its message and the JS stack, rather than only "unreachable".
#[wasm_bindgen(start)]
pub fn start() {
    #[cfg(feature = "panic-hook")]
    std::panic::set_hook(Box::new(|info| {
        let stack = js_sys::Reflect::get(&js_sys::Error::new(""), &"stack".into())
            .unwrap_or(JsValue::UNDEFINED);
        web_sys::console::error_2(&format!("eppo panicked: {info}").into(), &stack);
    }));
}

fn to_js<T: Serialize>(v: &T) -> Result<JsValue, JsError> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| JsError::new(&e.to_string()))
}

/// The own keys of a JS object.
fn keys(v: &JsValue) -> Vec<String> {
    js_sys::Object::keys(v.unchecked_ref::<js_sys::Object>())
        .iter()
        .filter_map(|k| k.as_string())
        .collect()
}

/// Reads the settings object `v` of the export `what`. serde-wasm-bindgen
/// looks up the known fields only, so unknown keys are refused here first, at
/// the top and in the nested `env` and `step` objects.
fn from_js<T: for<'de> Deserialize<'de>>(what: &'static str, v: JsValue) -> Result<T, Error> {
    if v.is_undefined() || v.is_null() {
        return Err(Error::settings(SettingsReason::Missing { export: what }));
    }
    if !v.is_object() || js_sys::Array::is_array(&v) {
        return Err(Error::settings(SettingsReason::NotAnObject {
            export: what,
            got: v.js_typeof().as_string().unwrap_or_default(),
        }));
    }
    let known = experiment::fields::<T>();
    experiment::known_keys("", keys(&v).iter().map(String::as_str), known)?;
    let nested = [
        ("env", experiment::fields::<Env>()),
        ("step", experiment::fields::<BanditStep>()),
    ];
    for (name, fields) in nested.into_iter().filter(|(n, _)| known.contains(n)) {
        let inner = js_sys::Reflect::get(&v, &name.into()).unwrap_or(JsValue::UNDEFINED);
        if inner.is_object() && !js_sys::Array::is_array(&inner) {
            let inner_keys = keys(&inner);
            experiment::known_keys(name, inner_keys.iter().map(String::as_str), fields)?;
        }
    }
    if known.contains(&"temperature") {
        check_temperature_keys(
            &js_sys::Reflect::get(&v, &"temperature".into()).unwrap_or(JsValue::UNDEFINED),
        )?;
    }
    experiment::read(serde_wasm_bindgen::Deserializer::from(v))
}

/// The keys of a temperature's variant object (`{trust_region: {epsilon, …}}`)
/// against the variant's fields; any other shape is left to serde's message.
fn check_temperature_keys(t: &JsValue) -> Result<(), Error> {
    if !t.is_object() || js_sys::Array::is_array(t) {
        return Ok(());
    }
    let tags = keys(t);
    let [tag] = tags.as_slice() else {
        return Ok(());
    };
    let Some((_, fields)) = VARIANT_FIELDS.iter().find(|(name, _)| name == tag) else {
        return Ok(());
    };
    let body = js_sys::Reflect::get(t, &tag.into()).unwrap_or(JsValue::UNDEFINED);
    if body.is_object() && !js_sys::Array::is_array(&body) {
        let path = format!("temperature.{tag}");
        experiment::known_keys(&path, keys(&body).iter().map(String::as_str), fields)?;
    }
    Ok(())
}

/// The message of a thrown JS value.
fn thrown(e: &JsValue) -> String {
    if let Some(err) = e.dyn_ref::<js_sys::Error>() {
        return String::from(err.message());
    }
    e.as_string()
        .unwrap_or_else(|| "it threw a value that is not an Error".into())
}

/// Runs `f` with an [`Execution`] whose observer calls the JS function
/// `progress(runsDone)` (`undefined` for none): the callback returning `false`
/// sets the cancel flag ([`Error::Cancelled`]); throwing sets it too and the
/// run ends with [`Error::Callback`].
fn with_progress<T>(
    progress: &JsValue,
    f: impl FnOnce(&mut Execution) -> Result<T, Error>,
) -> Result<T, Error> {
    let callback = if progress.is_undefined() || progress.is_null() {
        None
    } else {
        Some(
            progress
                .dyn_ref::<js_sys::Function>()
                .ok_or(Error::settings(SettingsReason::Rule(
                    "progress must be a function",
                )))?,
        )
    };
    let failure = RefCell::new(None);
    let stop = AtomicBool::new(false);
    let observe = |done: usize| {
        if let Some(cb) = callback {
            let go_on = match cb.call1(&JsValue::NULL, &JsValue::from(done as u32)) {
                Ok(v) => v.as_bool() != Some(false),
                Err(e) => {
                    *failure.borrow_mut() = Some(thrown(&e));
                    false
                }
            };
            if !go_on {
                stop.store(true, Ordering::Relaxed);
            }
        }
    };
    let out = f(&mut Execution::new().observe(observe).cancel_on(&stop));
    match (out, failure.into_inner()) {
        (Err(Error::Cancelled), Some(msg)) => Err(Error::Callback(msg)),
        (out, _) => out,
    }
}

/// Defaults, presets, ranges and budgets: see [`experiment::catalog`].
#[wasm_bindgen]
pub fn catalog() -> Result<JsValue, JsError> {
    to_js(&experiment::catalog())
}

/// A seed from the browser's crypto.
#[wasm_bindgen(js_name = randomSeed)]
pub fn random_seed() -> u32 {
    eppo::numerics::random::os_seed() as u32
}

/// A QR code of `text`, error correction M.
#[derive(Serialize)]
struct Qr {
    /// Modules per side (quiet zone not included).
    size: usize,
    /// Row-major, 1 = dark.
    modules: Vec<u8>,
}

/// `text` (a link) → `{size, modules}`, its QR code (ISO/IEC 18004, level M).
#[wasm_bindgen]
pub fn qr(text: &str) -> Result<JsValue, JsError> {
    let code = qrcode::QrCode::with_error_correction_level(text, qrcode::EcLevel::M)
        .map_err(|e| JsError::new(&format!("qr: no QR code holds this text: {e}")))?;
    let modules = code
        .to_colors()
        .iter()
        .map(|&c| u8::from(c == qrcode::Color::Dark))
        .collect();
    to_js(&Qr {
        size: code.width(),
        modules,
    })
}

/// `{arms, seed}` → `arms` values `Q(a) ~ N(0, 1)` (stream 0 of the seed).
#[wasm_bindgen(js_name = armValues)]
pub fn arm_values(settings: JsValue) -> Result<Vec<f64>, JsError> {
    Ok(from_js::<Arms>("armValues", settings)?.values()?)
}

/// `{alpha, p, q}` → `{alpha, value}` with `value = D_α(p‖q)`.
#[wasm_bindgen]
pub fn divergence(settings: JsValue) -> Result<JsValue, JsError> {
    to_js(&from_js::<Divergence>("divergence", settings)?.run()?)
}

/// `{alpha, xs}` → `f_α(x)` at each x ≥ 0 (`Infinity` where it is infinite).
#[wasm_bindgen(js_name = generatorCurve)]
pub fn generator_curve(settings: JsValue) -> Result<Vec<f64>, JsError> {
    Ok(from_js::<GeneratorCurve>("generatorCurve", settings)?.run()?)
}

/// `{alpha, eta, q, pi0?}` → `{policy, lambda, dual}`.
#[wasm_bindgen(js_name = banditStep)]
pub fn bandit_step(settings: JsValue) -> Result<JsValue, JsError> {
    to_js(&from_js::<BanditStep>("banditStep", settings)?.run()?)
}

/// `{step: {alpha, eta, q, pi0?}, iterations}` → `{policies, lambdas, regimes}`.
#[wasm_bindgen(js_name = banditRun)]
pub fn bandit_run(settings: JsValue) -> Result<JsValue, JsError> {
    to_js(&from_js::<BanditRun>("banditRun", settings)?.run()?)
}

/// The regret experiment `{learner?, alpha (null: UCB1), protocol?, arms?,
/// horizon, runs?, update_every, eta0, decay, noise?, the learner's options,
/// seed}` → `{seed, learner, protocol, arms, noise, runs, horizon, mean, ci95,
/// average_reward, optimal_action}`;
/// `progress(runsDone)` after each run, `false` cancels.
#[wasm_bindgen]
pub fn regret(settings: JsValue, progress: JsValue) -> Result<JsValue, JsError> {
    let s: Regret = from_js("regret", settings)?;
    to_js(&with_progress(&progress, |exec| s.run(exec))?)
}

/// A run index from JS: a whole number in `[0, 2³²)` (a JS number would
/// otherwise be truncated or wrapped silently on its way to `usize`).
fn run_index(name: &'static str, v: f64) -> Result<usize, Error> {
    if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 4_294_967_296.0 {
        Ok(v as usize)
    } else {
        Err(Error::settings(SettingsReason::NotAnIndex {
            name,
            value: v,
        }))
    }
}

/// Runs `start..end` of the regret experiment `settings` (for the page's
/// worker pool): their curves `C_1 … C_T`, rewards and best-arm indicators,
/// run after run, flat (`(end − start) × 3 × horizon` values); `progress(runsDone)` after each run,
/// `false` cancels.
#[wasm_bindgen(js_name = regretRuns)]
pub fn regret_runs(
    settings: JsValue,
    start: f64,
    end: f64,
    progress: JsValue,
) -> Result<Vec<f64>, JsError> {
    let s: Regret = from_js("regretRuns", settings)?;
    let (start, end) = (run_index("start", start)?, run_index("end", end)?);
    let valid = s.check()?;
    let runs = with_progress(&progress, |exec| valid.runs(start..end, exec))?;
    Ok(runs.concat())
}

/// An object with the given fields.
fn object(fields: &[(&str, JsValue)]) -> Result<JsValue, JsError> {
    let o = js_sys::Object::new();
    for (name, v) in fields {
        js_sys::Reflect::set(&o, &(*name).into(), v).map_err(|e| JsError::new(&thrown(&e)))?;
    }
    Ok(o.into())
}

/// The accumulator `{mean, m2, reward, optimal, runs}` of [`regret_fold`]; `null` or
/// `undefined`: none yet (no run folded).
fn accumulator(v: &JsValue, valid: &ValidRegret) -> Result<CurveAccumulator, Error> {
    if v.is_undefined() || v.is_null() {
        return Ok(valid.accumulator());
    }
    let field = |name: &str| js_sys::Reflect::get(v, &name.into()).unwrap_or(JsValue::UNDEFINED);
    let values = |name: &'static str| {
        field(name)
            .dyn_into::<js_sys::Float64Array>()
            .map(|a| a.to_vec())
            .map_err(|_| Error::settings(SettingsReason::NotAnArray(name)))
    };
    let runs = field("runs")
        .as_f64()
        .ok_or(Error::settings(SettingsReason::Rule(
            "the accumulator's runs must be a number",
        )))?;
    CurveAccumulator::from_parts(
        values("mean")?,
        values("m2")?,
        values("reward")?,
        values("optimal")?,
        run_index("runs", runs)?,
    )
}

/// Folds the next runs' curves `runs` (flat, run after run, as
/// [`regret_runs`] returns them) into the accumulator `acc` of the regret
/// experiment `settings` (`null` before the first run): the new accumulator
/// `{mean, m2, reward, optimal, runs}` (Welford's `m_k`, `M_k`, the sums of
/// rewards and best-arm pulls per step as Float64Arrays, and k). Folding
/// every run in run order and then [`regret_finish`] gives the bits of `regret`.
#[wasm_bindgen(js_name = regretFold)]
pub fn regret_fold(settings: JsValue, acc: JsValue, runs: &[f64]) -> Result<JsValue, JsError> {
    let valid = from_js::<Regret>("regretFold", settings)?.check()?;
    let mut acc = accumulator(&acc, &valid)?;
    valid.fold(&mut acc, runs)?;
    object(&[
        ("mean", js_sys::Float64Array::from(acc.mean()).into()),
        ("m2", js_sys::Float64Array::from(acc.m2()).into()),
        ("reward", js_sys::Float64Array::from(acc.reward()).into()),
        ("optimal", js_sys::Float64Array::from(acc.optimal()).into()),
        ("runs", (acc.runs() as f64).into()),
    ])
}

/// The curves `{mean, ci95, average_reward, optimal_action}` (Float64Arrays) of an accumulator of
/// [`regret_fold`] that holds all the runs of `settings`.
#[wasm_bindgen(js_name = regretFinish)]
pub fn regret_finish(settings: JsValue, acc: JsValue) -> Result<JsValue, JsError> {
    let valid = from_js::<Regret>("regretFinish", settings)?.check()?;
    let curve = valid.finish(accumulator(&acc, &valid)?)?;
    object(&[
        ("mean", js_sys::Float64Array::from(&curve.mean[..]).into()),
        ("ci95", js_sys::Float64Array::from(&curve.ci95[..]).into()),
        (
            "average_reward",
            js_sys::Float64Array::from(&curve.average_reward[..]).into(),
        ),
        (
            "optimal_action",
            js_sys::Float64Array::from(&curve.optimal_action[..]).into(),
        ),
    ])
}

/// `{name, map?, rewards?}` → `{states, actions, start, map, moves,
/// optimal_average_reward, preset}`.
#[wasm_bindgen(js_name = envView)]
pub fn env_view(settings: JsValue) -> Result<JsValue, JsError> {
    to_js(&from_js::<Env>("envView", settings)?.view()?)
}

/// Exports a stepped runner's `step` (documented `$doc`) and its `iteration`
/// getter, the iterations done so far.
macro_rules! stepped {
    ($runner:ident, $doc:literal) => {
        #[wasm_bindgen]
        impl $runner {
            #[doc = $doc]
            pub fn step(&mut self) -> Result<JsValue, JsError> {
                let it = self.inner.step()?;
                to_js(&it)
            }

            /// Iterations done so far.
            #[wasm_bindgen(getter)]
            pub fn iteration(&self) -> usize {
                self.inner.iteration()
            }
        }
    };
}

stepped!(
    PolicyIteration,
    "One iteration: what [`eppo::tabular::policy_iteration::Iteration`] serialises to."
);
stepped!(
    FaRun,
    "One iteration: what [`eppo::approx::Iteration`] serialises to."
);

/// A running policy iteration, stepped by the page once per animation frame.
#[wasm_bindgen]
pub struct PolicyIteration {
    inner: Runner,
}

#[wasm_bindgen]
impl PolicyIteration {
    /// `{env: {name, map?, rewards?}, alpha, mode, eta0?, decay?, epsilon?,
    /// samples?, seed}` (see [`experiment::PolicyIteration`]).
    ///
    /// # Errors
    /// An invalid environment or setting, with the parameter named.
    #[wasm_bindgen(constructor)]
    pub fn new(settings: JsValue) -> Result<PolicyIteration, JsError> {
        let s: Settings = from_js("PolicyIteration", settings)?;
        Ok(PolicyIteration { inner: s.runner()? })
    }

    /// The current policy, flat `S × A`.
    pub fn policy(&self) -> Vec<f64> {
        self.inner.policy().to_vec()
    }
}

/// Several runs of policy iteration (the settings of `PolicyIteration` with
/// `iterations` and `runs`) → `{optimal_average_reward, states, actions,
/// initial_policy, iterations, mean_average_reward, ci95}`;
/// `progress(runsDone)` after each run, `false` cancels.
#[wasm_bindgen(js_name = learningCurve)]
pub fn learning_curve(settings: JsValue, progress: JsValue) -> Result<JsValue, JsError> {
    let s: Settings = from_js("learningCurve", settings)?;
    to_js(&with_progress(&progress, |exec| s.run(exec))?)
}

/// Algorithm 1 with function approximation: the settings of
/// [`experiment::FunctionApproximation`] (`{task, alpha, temperature, features,
/// samples, iterations, runs, seed, …}`; missing fields take the task's
/// defaults, `catalog().defaults.function_approximation[task]`) → the
/// [`eppo::approx::Report`] that `eppo fa` prints; `progress(iterationsDone)`
/// after every iteration of every run (out of `runs × iterations`), `false`
/// cancels.
#[wasm_bindgen(js_name = faRun)]
pub fn fa_run(settings: JsValue, progress: JsValue) -> Result<JsValue, JsError> {
    let s: experiment::FunctionApproximation = from_js("faRun", settings)?;
    to_js(&with_progress(&progress, |exec| s.run(exec))?)
}

/// A running function-approximation experiment (its first run), stepped by
/// the page: iterations, the mean policy's rollout, and the pendulum's heat
/// maps, Pendulum-v1 score and exported policy.
#[wasm_bindgen]
pub struct FaRun {
    inner: approx::Runner,
    seed: u64,
}

#[wasm_bindgen]
impl FaRun {
    /// The settings of [`fa_run`] (`runs` is ignored: this is run 0).
    ///
    /// # Errors
    /// An invalid setting, with the parameter named.
    #[wasm_bindgen(constructor)]
    pub fn new(settings: JsValue) -> Result<FaRun, JsError> {
        let s: experiment::FunctionApproximation = from_js("FaRun", settings)?;
        let s = s.check()?;
        Ok(FaRun {
            inner: approx::Runner::new(&s, 0)?,
            seed: s.seed,
        })
    }

    /// The current mean policy's 200-step rollout from the fixed start
    /// (`{dynamics, steps: [{state, action, reward}], final_state}`).
    pub fn rollout(&self) -> Result<JsValue, JsError> {
        to_js(&approx::report::rollout(&self.inner, self.seed))
    }

    /// LQR: the certificate every iterate is measured against,
    /// `{optimal_average_reward, optimal_gain, riccati_termination}` (`J*`,
    /// the gain `M* = −K*` in the actor's convention `u = Mx`, row-major
    /// `m × n`, and how the Riccati recursion ended); `null` for the other tasks.
    pub fn optimum(&self) -> Result<JsValue, JsError> {
        #[derive(Serialize)]
        struct Optimum<'a> {
            optimal_average_reward: f64,
            optimal_gain: &'a [f64],
            riccati_termination: eppo::core::termination::Termination,
        }
        match self.inner.riccati() {
            Some(r) => to_js(&Optimum {
                optimal_average_reward: r.optimal_average_reward,
                optimal_gain: &r.gain,
                riccati_termination: r.termination,
            }),
            None => Ok(JsValue::NULL),
        }
    }

    /// Pendulum only: `V^w` and the mean action on an `n × n` grid over
    /// (θ, θ̇), `{theta, theta_dot, value, mean_action}` (row i is θ̇_i).
    pub fn grid(&self, n: f64) -> Result<JsValue, JsError> {
        let n = run_index("n", n)?;
        to_js(&approx::pendulum_grid(&self.inner, n)?)
    }

    /// Pendulum only: the current mean policy on `episodes` episodes of
    /// gymnasium's Pendulum-v1 protocol, `{episodes, starts, mean_return,
    /// std_return, returns}` (what `eppo fa --evaluate` reports).
    pub fn evaluate(&self, episodes: f64) -> Result<JsValue, JsError> {
        let n = run_index("episodes", episodes)?;
        to_js(&approx::evaluation::evaluate(&self.inner, self.seed, n)?)
    }

    /// Pendulum only: the current policy as numbers (the `policy` of `eppo fa`).
    pub fn policy(&self) -> Result<JsValue, JsError> {
        to_js(&approx::evaluation::export(&self.inner)?)
    }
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
    let list: Vec<W> = eppo::bench::WORKLOADS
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
    eppo::bench::run_workload(index).ok_or_else(|| JsError::new("unknown workload"))
}
