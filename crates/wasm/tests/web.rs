//! The wasm boundary under Node (`wasm-pack test --node`): every export with
//! good settings (the catalog's own defaults and presets) and bad ones (wrong
//! types, NaN, negative lengths, huge sizes, unknown fields), and a seeded
//! fuzz. A bad call must throw a JS `Error` whose message reads in the page's
//! words; a trap ("unreachable") fails the run.
#![cfg(target_arch = "wasm32")]

use eppo_wasm::{self as wasm, PolicyIteration};
use js_sys::{Function, Reflect};
use wasm_bindgen::prelude::*;
use wasm_bindgen_test::wasm_bindgen_test;

/// Evaluates a JS expression.
fn js(src: &str) -> JsValue {
    Function::new_no_args(&format!("return ({src});"))
        .call0(&JsValue::NULL)
        .unwrap()
}

fn get(v: &JsValue, path: &str) -> JsValue {
    path.split('.')
        .fold(v.clone(), |o, k| Reflect::get(&o, &k.into()).unwrap())
}

/// `{...base, key: value}`.
fn with(base: &JsValue, key: &str, value: JsValue) -> JsValue {
    let o = js_sys::Object::assign(&js_sys::Object::new(), base.unchecked_ref());
    Reflect::set(&o, &key.into(), &value).unwrap();
    o.into()
}

fn message(e: JsError) -> String {
    let v: JsValue = e.into();
    let err: &js_sys::Error = v.dyn_ref().expect("a thrown Error");
    String::from(err.message())
}

/// Words that only a Rust or serde reader would understand.
const LEAKS: [&str; 12] = [
    "usize",
    "u64",
    "u32",
    "f64",
    "struct ",
    "serde",
    "`",
    "invalid type",
    "unreachable",
    "Reflect",
    "JsValue",
    "no convergence",
];

fn readable(what: &str, msg: &str) {
    wasm_bindgen_test::console_log!("{what}: {msg}");
    assert!(msg.len() > 8, "{what}: '{msg}'");
    for leak in LEAKS {
        assert!(!msg.contains(leak), "{what}: '{msg}' contains {leak}");
    }
}

/// Calls `f`, which must fail with a readable message containing `want`.
fn refuses<T: std::fmt::Debug>(what: &str, r: Result<T, JsError>, want: &str) {
    let msg = message(r.expect_err(what));
    readable(what, &msg);
    assert!(msg.contains(want), "{what}: '{msg}' lacks '{want}'");
}

fn defaults(name: &str) -> JsValue {
    get(&wasm::catalog().unwrap(), &format!("defaults.{name}"))
}

/// The catalog's function-approximation defaults for `task`, made cheap:
/// 200 samples, and `n` iterations and runs.
fn cheap_fa(task: &str, n: u32) -> JsValue {
    let d = defaults(&format!("function_approximation.{task}"));
    let d = with(&d, "samples", 200.into());
    let d = with(&d, "iterations", n.into());
    with(&d, "runs", n.into())
}

#[wasm_bindgen_test]
fn every_export_runs_its_catalog_defaults() {
    let cat = wasm::catalog().unwrap();
    assert_eq!(get(&cat, "ranges.reals.alpha.max").as_f64(), Some(100.0));
    assert_eq!(
        get(&cat, "presets.appendix_b.chain.samples").as_f64(),
        Some(800.0)
    );

    let d = wasm::divergence(defaults("divergence")).unwrap();
    assert!(get(&d, "value").as_f64().unwrap() > 0.0);
    let q = wasm::arm_values(defaults("arms")).unwrap();
    assert_eq!(q.len(), 10);
    let f = wasm::generator_curve(js("{alpha: 0.5, xs: [0, 1, Infinity]}")).unwrap();
    assert_eq!(f[1], 0.0);
    assert_eq!(f[2], f64::INFINITY);
    let s = wasm::bandit_step(defaults("bandit_step")).unwrap();
    assert_eq!(js_sys::Array::from(&get(&s, "policy")).length(), 10);
    let r = wasm::bandit_run(get(&cat, "presets.fig1")).unwrap();
    assert_eq!(js_sys::Array::from(&get(&r, "policies")).length(), 11);
    assert_eq!(js_sys::Array::from(&get(&r, "regimes")).length(), 11);
    let small = with(
        &with(&defaults("regret"), "runs", 3.into()),
        "horizon",
        50.into(),
    );
    let g = wasm::regret(small.clone(), JsValue::UNDEFINED).unwrap();
    assert_eq!(js_sys::Array::from(&get(&g, "mean")).length(), 50);
    let ucb = wasm::regret(with(&small, "alpha", JsValue::NULL), JsValue::UNDEFINED).unwrap();
    assert!(get(&ucb, "mean").is_object());
    let view = wasm::env_view(defaults("policy_iteration.env")).unwrap();
    assert_eq!(get(&view, "states").as_f64(), Some(48.0));

    let mut p = PolicyIteration::new(defaults("policy_iteration")).unwrap();
    let it = p.step().unwrap();
    assert!(get(&it, "average_reward").as_f64().is_some());
    assert_eq!(p.iteration(), 1);
    assert_eq!(p.policy().len(), 48 * 4);

    let chain = js_sys::Array::from(&get(&cat, "presets.fig4")).get(0);
    let spec = with(&with(&chain, "runs", 2.into()), "iterations", 3.into());
    let progress = js(
        "(() => { const f = (done) => { f.calls.push(done); return true; }; f.calls = []; return f; })()",
    );
    let c = wasm::learning_curve(spec, progress.clone()).unwrap();
    assert_eq!(
        js_sys::Array::from(&get(&c, "mean_average_reward")).length(),
        3
    );
    assert_eq!(js_sys::Array::from(&get(&progress, "calls")).length(), 2);
}

#[wasm_bindgen_test]
fn bad_settings_throw_readable_errors() {
    let run = defaults("bandit_run");
    refuses(
        "negative length",
        wasm::bandit_run(js(
            "{step: {alpha: 0.5, eta: 1, q: {length: -1}}, iterations: 2}",
        )),
        "step.q: expected a list",
    );
    refuses(
        "misspelt nested field",
        wasm::bandit_run(js("{step: {alhpa: 0.5}, iterations: 2}")),
        "step: unknown setting 'alhpa'",
    );
    // serde-wasm-bindgen reads the fields it knows only: a temperature's own
    // keys are checked at the boundary, so a misspelt optional one is not ignored.
    refuses(
        "misspelt temperature field",
        wasm::fa_run(
            js("{task: 'lqr1', temperature: {trust_region: {epsilon: 0.1, decy: 0.5}}}"),
            JsValue::UNDEFINED,
        ),
        "temperature.trust_region: unknown setting 'decy'",
    );
    for (v, what) in [
        ("NaN", "NaN"),
        ("undefined", "nothing"),
        ("{}", "an object"),
    ] {
        refuses(
            v,
            wasm::bandit_run(with(&run, "iterations", js(v))),
            &format!("iterations: expected a whole number ≥ 0, got {what}"),
        );
    }
    for (what, settings, want) in [
        ("2**32 + 5 arms", "{arms: 2**32 + 5}", "arms"),
        ("1.5 arms", "{arms: 1.5}", "got 1.5"),
        ("0 arms", "{arms: 0}", "arms = 0 is not allowed"),
    ] {
        refuses(what, wasm::arm_values(js(settings)), want);
    }
    refuses(
        "misspelt field",
        wasm::regret(js("{alhpa: 0.5}"), JsValue::UNDEFINED),
        "unknown setting 'alhpa'",
    );
    for (what, settings, want) in [
        ("nothing", JsValue::UNDEFINED, "needs a settings object"),
        ("a number", js("3"), "needs a settings object"),
        ("unknown env", js("{name: 'taxi'}"), "unknown value 'taxi'"),
        (
            "2000 × 2000 map",
            js("{name: 'cliffwalking', map: Array(2000).fill('F'.repeat(2000))}"),
            "map too large",
        ),
    ] {
        refuses(what, wasm::env_view(settings), want);
    }
    refuses(
        "NaN alpha",
        wasm::divergence(js("{alpha: NaN, p: [1], q: [1]}")),
        "alpha = NaN",
    );
    refuses(
        "negative x",
        wasm::generator_curve(js("{alpha: 1, xs: [-1]}")),
        "points must be ≥ 0",
    );
    refuses(
        "mode",
        PolicyIteration::new(js("{mode: 'fast'}")).map(drop),
        "mode: unknown value 'fast'",
    );
    refuses(
        "huge budget",
        wasm::learning_curve(
            js("{env: {name: 'frozenlake'}, alpha: 1, mode: 'sampled', samples: 10000000, iterations: 10000}"),
            JsValue::UNDEFINED,
        ),
        "too large",
    );
}

#[wasm_bindgen_test]
fn progress_false_cancels_and_a_throwing_callback_is_its_own_error() {
    let small = with(&defaults("regret"), "horizon", 20.into());
    refuses(
        "false",
        wasm::regret(small.clone(), js("() => false")),
        "cancelled",
    );
    let msg =
        message(wasm::regret(small.clone(), js("() => { throw new Error('boom'); }")).unwrap_err());
    assert_eq!(msg, "the progress callback failed: boom");
    refuses(
        "not a function",
        wasm::regret(small, js("3")),
        "progress must be a function",
    );
}

#[wasm_bindgen_test]
fn regret_pieces_folded_across_the_boundary_give_the_bits_of_one_call() {
    let alpha = js("{alpha: 0.5, arms: 10, horizon: 40, runs: 9, update_every: 5, eta0: 1, decay: 0.8, noise: 0.5, seed: 3}");
    let thompson = js("{learner: 'thompson', prior_sd: 2, alpha: null, arms: 10, horizon: 40, runs: 9, noise: 0.5, seed: 3}");
    for settings in [thompson, alpha.clone()] {
        pieces_give_the_bits_of_one_call(&settings);
    }
    refuses(
        "an option of another learner",
        wasm::regret(
            js("{learner: 'thompson', tau: 0.5, runs: 2}"),
            JsValue::UNDEFINED,
        ),
        "tau: is not an option of the thompson learner (its options: prior_mean, prior_sd)",
    );
    refuses(
        "an unknown learner",
        wasm::regret(js("{learner: 'bandit', runs: 2}"), JsValue::UNDEFINED),
        "bandit",
    );
    let settings = alpha;
    let mut acc = JsValue::NULL;
    for (start, end) in [(0.0, 4.0), (4.0, 9.0)] {
        let flat = wasm::regret_runs(settings.clone(), start, end, JsValue::UNDEFINED).unwrap();
        acc = wasm::regret_fold(settings.clone(), acc, &flat).unwrap();
    }
    refuses(
        "too many runs",
        wasm::regret_fold(settings.clone(), acc.clone(), &[0.0; 120]),
        "within the 9 runs",
    );
    refuses(
        "part of a run",
        wasm::regret_fold(settings.clone(), JsValue::NULL, &[0.0; 121]),
        "whole runs of 40 steps (3 values a step)",
    );
    refuses(
        "runs missing",
        wasm::regret_finish(settings.clone(), JsValue::NULL),
        "0 of 9 runs folded",
    );
    refuses(
        "a plain array",
        wasm::regret_fold(
            settings.clone(),
            js("{mean: [0], m2: [0], reward: [0], optimal: [0], runs: 1}"),
            &[],
        ),
        "the accumulator's mean must be a Float64Array",
    );
    refuses(
        "no reward sums",
        wasm::regret_fold(
            settings.clone(),
            js("{mean: new Float64Array(40), m2: new Float64Array(40), optimal: new Float64Array(40), runs: 1}"),
            &[],
        ),
        "the accumulator's reward must be a Float64Array",
    );
    refuses(
        "another horizon",
        wasm::regret_fold(
            settings.clone(),
            js("{mean: new Float64Array(3), m2: new Float64Array(3), reward: new Float64Array(3), optimal: new Float64Array(3), runs: 1}"),
            &[],
        ),
        "3 values for a horizon of 40",
    );
    refuses(
        "a fractional count",
        wasm::regret_finish(
            settings,
            js("{mean: new Float64Array(40), m2: new Float64Array(40), reward: new Float64Array(40), optimal: new Float64Array(40), runs: 1.5}"),
        ),
        "runs must be a whole number",
    );
}

/// Runs `settings` in four pieces folded across the boundary, against one call.
fn pieces_give_the_bits_of_one_call(settings: &JsValue) {
    let whole = wasm::regret(settings.clone(), JsValue::UNDEFINED).unwrap();
    let mut acc = JsValue::NULL;
    for (start, end) in [(0.0, 4.0), (4.0, 4.0), (4.0, 5.0), (5.0, 9.0)] {
        let flat = wasm::regret_runs(settings.clone(), start, end, JsValue::UNDEFINED).unwrap();
        acc = wasm::regret_fold(settings.clone(), acc, &flat).unwrap();
        assert_eq!(get(&acc, "runs").as_f64(), Some(end));
    }
    let curve = wasm::regret_finish(settings.clone(), acc.clone()).unwrap();
    for key in ["mean", "ci95", "average_reward", "optimal_action"] {
        let got = js_sys::Float64Array::from(get(&curve, key)).to_vec();
        let want: Vec<f64> = js_sys::Array::from(&get(&whole, key))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(got.len(), 40);
        assert!(
            got.iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{key}"
        );
    }
}

/// SplitMix64, for reproducible fuzz cases.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n as u64) as usize
    }
}

/// Values a page (or a careless caller) might put in any field.
const ODD: [&str; 22] = [
    "NaN",
    "-1",
    "0",
    "1.5",
    "2**32 + 5",
    "1e308",
    "-1e308",
    "Infinity",
    "undefined",
    "null",
    "{}",
    "[]",
    "'x'",
    "true",
    "{length: -1}",
    "[NaN]",
    "[1e300, 0]",
    "1e9",
    "[[0, 1]]",
    "-0",
    "[1, 2, 3]",
    "'exact'",
];

/// Whether a returned value holds a NaN anywhere (objects, arrays, typed arrays).
fn has_nan(v: &JsValue) -> bool {
    let f = js(
        "function f(x) { if (typeof x === 'number') return Number.isNaN(x); \
         if (x && typeof x === 'object') return Object.values(x).some(f); return false; }",
    );
    f.unchecked_ref::<Function>()
        .call1(&JsValue::NULL, v)
        .unwrap()
        .as_bool()
        .unwrap()
}

/// `|Σπ − 1|` allowed for a returned policy.
const SIMPLEX_TOL: f64 = 1e-12;

/// Whether `p` (an array of numbers) is a distribution within [`SIMPLEX_TOL`].
fn on_simplex(p: &JsValue) -> bool {
    let xs: Vec<f64> = js_sys::Array::from(p)
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect();
    let total: f64 = xs.iter().sum();
    xs.iter().all(|&x| x >= 0.0) && (total - 1.0).abs() <= SIMPLEX_TOL
}

/// The number of fuzz calls: `EPPO_WEB_FUZZ_CASES` from Node's environment
/// (for a long run), 600 otherwise.
fn fuzz_cases() -> usize {
    js("typeof process === 'object' && process.env.EPPO_WEB_FUZZ_CASES")
        .as_string()
        .and_then(|s| s.parse().ok())
        .unwrap_or(600)
}

/// Random settings for random exports: every accepted call returns no NaN and
/// policies on the simplex; every refused one throws a readable `Error`; none
/// traps (a trap aborts the run).
#[wasm_bindgen_test]
fn fuzzed_settings_never_trap() {
    let cat = wasm::catalog().unwrap();
    let exports: [(&str, &str); 8] = [
        ("divergence", "defaults.divergence"),
        ("armValues", "defaults.arms"),
        ("banditStep", "defaults.bandit_step"),
        ("banditRun", "defaults.bandit_run"),
        ("regret", "defaults.regret"),
        ("envView", "defaults.policy_iteration.env"),
        ("PolicyIteration", "defaults.policy_iteration"),
        ("generatorCurve", "{alpha: 0.5, xs: [0, 1, 2]}"),
    ];
    let mut r = Rng(13);
    let n = fuzz_cases();
    let (mut ok, mut refused) = (0, 0);
    for _ in 0..n {
        let (name, path) = exports[r.below(exports.len())];
        let base = if path.starts_with('{') {
            js(path)
        } else {
            get(&cat, path)
        };
        let keys = js_sys::Object::keys(base.unchecked_ref::<js_sys::Object>());
        let mut s = base.clone();
        for _ in 0..1 + r.below(2) {
            let key = if r.below(8) == 0 {
                "bogus".into()
            } else {
                keys.get(r.below(keys.length() as usize) as u32)
                    .as_string()
                    .unwrap()
            };
            s = with(&s, &key, js(ODD[r.below(ODD.len())]));
        }
        // Keep accepted runs small.
        if name == "regret" {
            s = with(&with(&s, "runs", 2.into()), "horizon", 30.into());
        }
        let shown = js_sys::JSON::stringify(&s)
            .map(String::from)
            .unwrap_or_default();
        // Actions per state of a PolicyIteration's environment (a missing
        // environment is the default cliffwalking, 4 actions).
        let actions = match name {
            "PolicyIteration" => wasm::env_view(get(&s, "env"))
                .ok()
                .and_then(|v| get(&v, "actions").as_f64())
                .unwrap_or(4.0) as u32,
            _ => 0,
        };
        let out: Result<JsValue, JsError> = match name {
            "divergence" => wasm::divergence(s),
            "armValues" => wasm::arm_values(s).map(|v| js_sys::Float64Array::from(&v[..]).into()),
            "banditStep" => wasm::bandit_step(s),
            "banditRun" => wasm::bandit_run(s),
            "regret" => wasm::regret(s, JsValue::UNDEFINED),
            "envView" => wasm::env_view(s),
            "PolicyIteration" => PolicyIteration::new(s).and_then(|mut p| p.step()),
            _ => wasm::generator_curve(s).map(|v| js_sys::Float64Array::from(&v[..]).into()),
        };
        match out {
            Ok(v) => {
                ok += 1;
                assert!(!has_nan(&v), "{name}({shown}) returned a NaN");
                let policies: Vec<JsValue> = match name {
                    "banditStep" | "PolicyIteration" => vec![get(&v, "policy")],
                    // π₀ is the caller's (checked to 1e-9); the solver's follow.
                    "banditRun" => js_sys::Array::from(&get(&v, "policies"))
                        .iter()
                        .skip(1)
                        .collect(),
                    _ => Vec::new(),
                };
                for p in &policies {
                    if name == "PolicyIteration" {
                        let row = js_sys::Array::from(p);
                        assert_eq!(row.length() % actions, 0, "{name}({shown})");
                        for start in (0..row.length()).step_by(actions as usize) {
                            let r = row.slice(start, start + actions);
                            assert!(on_simplex(&r), "{name}({shown}): row {start}");
                        }
                    } else {
                        assert!(on_simplex(p), "{name}({shown}): policy off the simplex");
                    }
                }
            }
            Err(e) => {
                refused += 1;
                readable(name, &message(e));
            }
        }
    }
    wasm_bindgen_test::console_log!(
        "wasm fuzz: {n} calls, {ok} accepted (no NaN, policies on the simplex), {refused} refused with readable errors, 0 traps"
    );
    assert!(
        ok > n / 30 && refused > n / 2,
        "{ok} accepted, {refused} refused"
    );
}

/// The function-approximation exports: the catalog's per-task defaults made
/// cheap run; the stepping handle gives iterations, a rollout and the
/// pendulum's grids; bad settings throw readable errors.
#[wasm_bindgen_test]
fn function_approximation_round_trips() {
    let cheap = |task: &str| cheap_fa(task, 2);
    let calls = std::rc::Rc::new(std::cell::Cell::new(0u32));
    let seen = calls.clone();
    let progress = Closure::<dyn FnMut(u32) -> bool>::new(move |_done: u32| {
        seen.set(seen.get() + 1);
        true
    });
    let r = wasm::fa_run(cheap("lqr1"), progress.as_ref().clone()).unwrap();
    assert_eq!(calls.get(), 4, "runs × iterations progress calls");
    assert_eq!(
        js_sys::Array::from(&get(&r, "iterations")).length(),
        2,
        "iterations"
    );
    assert!(get(&r, "optimal_average_reward").as_f64().unwrap() < 0.0);
    assert_eq!(get(&r, "summary.runs").as_f64(), Some(2.0));
    assert_eq!(js_sys::Array::from(&get(&r, "rollout.steps")).length(), 200);

    let pend = with(&cheap("pendulum"), "features", 10.into());
    let mut h = wasm::FaRun::new(pend).unwrap();
    let it = h.step().unwrap();
    assert!(get(&it, "eta").as_f64().unwrap() > 0.0);
    assert_eq!(h.iteration(), 1);
    let g = h.grid(5.0).unwrap();
    assert_eq!(js_sys::Array::from(&get(&g, "value")).length(), 25);
    assert_eq!(js_sys::Array::from(&get(&g, "mean_action")).length(), 25);
    let th = js_sys::Array::from(&get(&g, "theta"));
    assert_eq!(th.get(0).as_f64(), Some(-std::f64::consts::PI));
    let ro = h.rollout().unwrap();
    assert_eq!(
        js_sys::Array::from(&get(&ro, "steps.0.state"))
            .get(0)
            .as_f64(),
        Some(std::f64::consts::PI)
    );
    refuses("grid size", h.grid(1.0).map(drop), "n = 1");
    // The Pendulum-v1 score: the report's, for the same settings and iterate.
    let ev = h.evaluate(4.0).unwrap();
    assert_eq!(js_sys::Array::from(&get(&ev, "returns")).length(), 4);
    let one = with(
        &with(&cheap("pendulum"), "features", 10.into()),
        "evaluate",
        4.into(),
    );
    let rep = wasm::fa_run(with(&one, "iterations", 1.into()), JsValue::UNDEFINED).unwrap();
    assert_eq!(
        get(&ev, "mean_return").as_f64(),
        get(&rep, "evaluation.mean_return").as_f64()
    );
    assert_eq!(
        js_sys::Array::from(&get(&h.policy().unwrap(), "features.weights")).length(),
        10
    );
    refuses("no episodes", h.evaluate(0.0).map(drop), "evaluate = 0");
    refuses("half an episode", h.evaluate(1.5).map(drop), "episodes");
    let lqr = wasm::FaRun::new(cheap("lqr1")).unwrap();
    refuses(
        "grid off the pendulum",
        lqr.grid(5.0).map(drop),
        "pendulum only",
    );
    refuses(
        "evaluation off the pendulum",
        lqr.evaluate(5.0).map(drop),
        "pendulum only",
    );

    refuses(
        "task",
        wasm::fa_run(js("{task: 'cartpole'}"), JsValue::UNDEFINED).map(drop),
        "cartpole",
    );
    refuses(
        "alpha",
        wasm::fa_run(js("{task: 'lqr1', alpha: NaN}"), JsValue::UNDEFINED).map(drop),
        "alpha",
    );
    refuses(
        "unknown field",
        wasm::FaRun::new(js("{task: 'lqr1', bogus: 1}")).map(drop),
        "bogus",
    );
    refuses(
        "samples",
        wasm::FaRun::new(js("{task: 'lqr1', samples: 5}")).map(drop),
        "samples",
    );
    refuses(
        "features budget",
        wasm::fa_run(
            js("{task: 'pendulum', features: 1000, samples: 1000000}"),
            JsValue::UNDEFINED,
        )
        .map(drop),
        "too large",
    );
    refuses(
        "cancel",
        wasm::fa_run(cheap("lqr1"), js("() => false")).map(drop),
        "cancelled",
    );
}

/// `FaRun.optimum()` is the certificate `faRun` reports for the same
/// settings (LQR: J*, the gain K*, a converged Riccati recursion), and `null`
/// off LQR.
#[wasm_bindgen_test]
fn fa_run_optimum_is_the_reports_certificate() {
    let cheap = |task: &str| cheap_fa(task, 1);
    for (task, gain_len) in [("lqr1", 1), ("lqr2", 2)] {
        let report = wasm::fa_run(cheap(task), JsValue::UNDEFINED).unwrap();
        let o = wasm::FaRun::new(cheap(task)).unwrap().optimum().unwrap();
        let j = get(&o, "optimal_average_reward").as_f64().unwrap();
        assert!(j < 0.0, "{task}: J* = {j}");
        assert_eq!(
            Some(j),
            get(&report, "optimal_average_reward").as_f64(),
            "{task}: J*"
        );
        let (mine, theirs) = (
            js_sys::Array::from(&get(&o, "optimal_gain")),
            js_sys::Array::from(&get(&report, "optimal_gain")),
        );
        assert_eq!(mine.length(), gain_len, "{task}: K* is m × n");
        assert_eq!(theirs.length(), gain_len, "{task}: the report's K*");
        for i in 0..gain_len {
            assert_eq!(
                mine.get(i).as_f64(),
                theirs.get(i).as_f64(),
                "{task}: K*[{i}]"
            );
        }
        assert_eq!(
            get(&o, "riccati_termination").as_string().as_deref(),
            Some("converged"),
            "{task}"
        );
    }
    let pend = with(&cheap("pendulum"), "features", 10.into());
    assert!(wasm::FaRun::new(pend).unwrap().optimum().unwrap().is_null());
}

/// A slide's link becomes a QR code: a square of 17 + 4v modules (version v)
/// with the three finder patterns of ISO/IEC 18004 in its corners; a text no
/// version holds is refused with a message.
#[wasm_bindgen_test]
fn qr_codes_have_the_standards_shape_and_refuse_what_no_version_holds() {
    let link = "http://192.168.1.20:8000/index.html#v=2&slide=fig4-chain&alpha=0.5";
    let code = wasm::qr(link).unwrap();
    let size = get(&code, "size").as_f64().unwrap() as usize;
    let modules: Vec<u8> = js_sys::Uint8Array::new(&get(&code, "modules")).to_vec();
    assert!(size >= 21 && (size - 17).is_multiple_of(4), "size {size}");
    assert_eq!(modules.len(), size * size);
    assert!(modules.iter().all(|&m| m <= 1));
    let dark = |x: usize, y: usize| modules[y * size + x] == 1;
    for (x0, y0) in [(0, 0), (size - 7, 0), (0, size - 7)] {
        for y in 0..7 {
            for x in 0..7 {
                // A dark ring, a light ring, a dark 3×3 core.
                let ring = x == 0 || x == 6 || y == 0 || y == 6;
                let core = (2..=4).contains(&x) && (2..=4).contains(&y);
                assert_eq!(
                    dark(x0 + x, y0 + y),
                    ring || core,
                    "finder at ({x0}, {y0}): ({x}, {y})"
                );
            }
        }
    }
    let long = "x".repeat(3000);
    let msg = message(wasm::qr(&long).unwrap_err());
    assert!(msg.starts_with("qr: no QR code holds this text"), "{msg}");
    readable("qr", &msg);
}
