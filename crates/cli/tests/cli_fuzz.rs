//! A seeded adversarial fuzz of the `eppo` binary: every category of bad
//! input (numbers, lists, files, budgets, encodings), plus random flag soups, each
//! invocation spawned and checked against the invariants
//! * the exit code is 0 or 2; on 2, stderr is one `error: …` line, never a panic;
//! * on 0, stdout is one JSON value with no `null` where a number is required
//!   (the only `null` allowed is a divergence that is truly +∞: p > 0 where q = 0, α ≥ 1);
//! * every policy is non-negative and sums to 1 within [`SIMPLEX_TOL`];
//! * `converged: true` only with finite residuals below [`CERT_TOL`];
//! * no gain above the optimal gain;
//! * no hang (a case still running after [`timeout`] is killed and counted).
//!
//! The totals are printed by kind (panic, hang, NaN, out of memory, other
//! invariant). Native only (it runs the built executable). `EPPO_FUZZ_CASES`
//! scales the random part (default 1500) for a long run, `EPPO_FUZZ_SEED`
//! draws another set; run it under a memory cap (`ulimit -v`) to count
//! allocation aborts as out-of-memory.
#![cfg(not(target_arch = "wasm32"))]

use serde_json::Value;
use std::ffi::OsString;
use std::io::Read;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// `|Σπ − 1|` allowed for a printed policy.
const SIMPLEX_TOL: f64 = 1e-12;
/// Flow and normalisation residuals below which `converged: true` is believable.
const CERT_TOL: f64 = 1e-9;
/// Slack on `gain ≤ optimum` (the optimum is itself computed to ~1e-10 relative).
const GAIN_TOL: f64 = 1e-9;

/// A small seeded generator (SplitMix64), so the cases are reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

const ALPHAS: &[&str] = &[
    "-100",
    "-50",
    "-10",
    "-3",
    "-1",
    "-0.5",
    "0",
    "1e-9",
    "0.5",
    "0.999999",
    "1",
    "1.000000001",
    "2",
    "3",
    "10",
    "50",
    "100",
    "-101",
    "1000",
    "nan",
    "inf",
    "-inf",
    "x",
    "",
    "1e400",
];
const ETAS: &[&str] = &[
    "1e-6", "1e-3", "0.1", "1", "2", "10", "1e3", "1e6", "0", "-1", "1e-9", "1e9", "nan", "inf",
];
const QS: &[&str] = &[
    "0,1",
    "1,0,-1",
    "0.3,-1.2,1.5,0.1",
    "5",
    "0,1e7",
    "1e11,0",
    "1e300,0",
    "1e308,-1e308",
    "1e200,1e200,0",
    "0,-1e100",
    "1,nan",
    "1,,2",
    "",
    "1,inf",
    "-1e-300,1e-300",
];
const COUNTS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "5",
    "10",
    "20",
    "-1",
    "1.5",
    "1e3",
    "4294967301",
    "18446744073709551616",
    "99999999999",
    "x",
    "",
];
const ENVS: &[&str] = &[
    "chain",
    "cliffwalking",
    "frozenlake",
    "taxi",
    "chain\n",
    "",
    "CHAIN",
];

/// One invocation and the issue-13 item it exercises ("0": none in particular).
struct Case {
    item: &'static str,
    args: Vec<OsString>,
}

fn case(item: &'static str, args: &[&str]) -> Case {
    Case {
        item,
        args: args.iter().map(OsString::from).collect(),
    }
}

/// Regression cases: inputs that once broke one of the invariants above.
fn regressions() -> Vec<Case> {
    use std::os::unix::ffi::OsStringExt;
    let bad = OsString::from_vec(vec![0xff]);
    vec![
        Case {
            item: "1",
            args: vec![
                "divergence".into(),
                "--alpha".into(),
                bad.clone(),
                "--p".into(),
                "1".into(),
                "--q".into(),
                "1".into(),
            ],
        },
        Case {
            item: "1",
            args: vec![bad],
        },
        case(
            "2",
            &[
                "bandit-step",
                "--alpha",
                "2",
                "--eta",
                "1e-6",
                "--q",
                "0,1e7",
            ],
        ),
        case(
            "2",
            &[
                "bandit-step",
                "--alpha",
                "2",
                "--eta",
                "1e-6",
                "--q",
                "1,0,-1",
            ],
        ),
        case(
            "2",
            &[
                "bandit-step",
                "--alpha",
                "2",
                "--eta",
                "1e-6",
                "--q",
                "1e11,0",
            ],
        ),
        case(
            "3",
            &[
                "bandit-step",
                "--alpha",
                "1",
                "--eta",
                "1e-6",
                "--q",
                "1e300,0",
            ],
        ),
        case(
            "3",
            &[
                "bandit-step",
                "--alpha",
                "3",
                "--eta",
                "1",
                "--q",
                "1e308,-1e308",
            ],
        ),
        case(
            "3",
            &[
                "bandit-step",
                "--alpha",
                "1.000000001",
                "--eta",
                "1",
                "--q",
                "1e200,1e200,0",
            ],
        ),
        case(
            "3",
            &[
                "bandit-step",
                "--alpha",
                "-100",
                "--eta",
                "1e-6",
                "--q",
                "1e308,-1e308",
            ],
        ),
        case(
            "4",
            &[
                "bandit-step",
                "--alpha",
                "3",
                "--eta",
                "1",
                "--q",
                "0,-1e100",
            ],
        ),
        case(
            "5",
            &[
                "mdp",
                "--env",
                "cliffwalking",
                "--alpha",
                "0",
                "--epsilon",
                "100",
            ],
        ),
        case(
            "5",
            &[
                "mdp",
                "--env",
                "chain",
                "--mode",
                "sampled",
                "--alpha",
                "1",
                "--decay",
                "0.5",
                "--iterations",
                "80",
                "--samples",
                "10",
                "--seed",
                "0",
            ],
        ),
        case(
            "6",
            &[
                "mdp",
                "--env",
                "cliffwalking",
                "--alpha",
                "0.5",
                "--iterations",
                "60",
            ],
        ),
        case(
            "7",
            &[
                "mdp",
                "--env",
                "cliffwalking",
                "--alpha",
                "-1",
                "--epsilon",
                "0.1",
            ],
        ),
        case(
            "8",
            &[
                "divergence",
                "--alpha",
                "2",
                "--p",
                "1,0",
                "--q",
                "1e-200,1",
            ],
        ),
        case(
            "9",
            &[
                "mdp",
                "--env",
                "cliffwalking",
                "--alpha",
                "-508.56",
                "--epsilon",
                "0.0097",
                "--iterations",
                "5",
            ],
        ),
        case(
            "9",
            &[
                "bandit-run",
                "--alpha",
                "1",
                "--eta",
                "1",
                "--q",
                &vec!["0"; 1000].join(","),
                "--iterations",
                "100000",
            ],
        ),
        case(
            "9",
            &[
                "regret",
                "--alpha",
                "1",
                "--runs",
                "100000",
                "--horizon",
                "1000000",
            ],
        ),
        case(
            "9",
            &[
                "mdp",
                "--env",
                "frozenlake",
                "--alpha",
                "1",
                "--mode",
                "sampled",
                "--samples",
                "10000000",
                "--iterations",
                "10000",
            ],
        ),
        case("11", &["env", "--name", "chain\n"]),
        case("11", &["figures", "--out", ""]),
        case("11", &["regret", "--ucb", "--update-every", "0"]),
        case("11", &["env", "--name", "taxi"]),
    ]
}

/// A random flag soup for a random subcommand, drawn from adversarial pools.
fn random(r: &mut Rng) -> Case {
    let mut a: Vec<String> = Vec::new();
    let flag = |a: &mut Vec<String>, f: &str, v: &str| {
        a.push(f.into());
        a.push(v.into());
    };
    let cmd = r.pick(&[
        "divergence",
        "bandit-step",
        "bandit-run",
        "regret",
        "env",
        "mdp",
        "bogus",
    ]);
    a.push(cmd.into());
    let item = match cmd {
        "divergence" => {
            flag(&mut a, "--alpha", r.pick(ALPHAS));
            let k = 1 + r.below(4);
            let dist = |r: &mut Rng| {
                let w: Vec<f64> = (0..k)
                    .map(|_| if r.below(4) == 0 { 0.0 } else { r.unit() })
                    .collect();
                let s: f64 = w.iter().sum();
                if s > 0.0 {
                    w.iter()
                        .map(|x| (x / s).to_string())
                        .collect::<Vec<_>>()
                        .join(",")
                } else {
                    "1".into()
                }
            };
            let (p, q) = (dist(r), dist(r));
            flag(&mut a, "--p", &p);
            flag(&mut a, "--q", if r.below(5) == 0 { r.pick(QS) } else { &q });
            "8"
        }
        "bandit-step" | "bandit-run" => {
            flag(&mut a, "--alpha", r.pick(ALPHAS));
            flag(&mut a, "--eta", r.pick(ETAS));
            let q = r.pick(QS);
            flag(&mut a, "--q", q);
            if r.below(4) == 0 {
                let k = q.split(',').count().max(1);
                flag(
                    &mut a,
                    "--pi0",
                    &vec![format!("{}", 1.0 / k as f64); k].join(","),
                );
            }
            if cmd == "bandit-run" && r.below(10) > 0 {
                flag(&mut a, "--iterations", r.pick(COUNTS));
            }
            // Extreme Q or α = 2 with tiny η are items 2–4.
            if q.contains("e1") || q.contains("e2") || q.contains("e3") || q.contains("e7") {
                "3"
            } else {
                "2"
            }
        }
        "regret" => {
            if r.below(2) == 0 {
                flag(&mut a, "--alpha", r.pick(ALPHAS));
            } else {
                a.push("--ucb".into());
            }
            for f in ["--arms", "--horizon", "--runs", "--update-every"] {
                if r.below(2) == 0 {
                    flag(
                        &mut a,
                        f,
                        r.pick(&["0", "1", "2", "5", "20", "-1", "1.5", "x", "1e9"]),
                    );
                }
            }
            for f in ["--eta0", "--decay", "--noise"] {
                if r.below(3) == 0 {
                    flag(&mut a, f, r.pick(ETAS));
                }
            }
            flag(&mut a, "--runs", r.pick(&["1", "3", "5"]));
            flag(&mut a, "--horizon", r.pick(&["10", "100", "300"]));
            flag(&mut a, "--seed", r.pick(&["0", "1", "random", "-1", "x"]));
            "0"
        }
        "env" => {
            flag(&mut a, "--name", r.pick(ENVS));
            "11"
        }
        "mdp" => {
            flag(&mut a, "--env", r.pick(ENVS));
            flag(&mut a, "--alpha", r.pick(ALPHAS));
            if r.below(2) == 0 {
                flag(&mut a, "--mode", r.pick(&["exact", "sampled", "fast"]));
            }
            match r.below(3) {
                0 => flag(
                    &mut a,
                    "--epsilon",
                    r.pick(&["1e-9", "0.01", "0.1", "1", "100", "0", "-1", "nan"]),
                ),
                1 => {
                    flag(&mut a, "--eta0", r.pick(ETAS));
                    flag(
                        &mut a,
                        "--decay",
                        r.pick(&["0.01", "0.5", "0.9", "1", "0", "2", "nan"]),
                    );
                }
                _ => {}
            }
            flag(
                &mut a,
                "--iterations",
                r.pick(&["1", "3", "10", "30", "0", "-1", "1.5", "10001"]),
            );
            if r.below(2) == 0 {
                flag(
                    &mut a,
                    "--samples",
                    r.pick(&["10", "100", "1000", "9", "-1", "1e9"]),
                );
            }
            if r.below(3) == 0 {
                flag(&mut a, "--runs", r.pick(&["1", "2", "3", "0", "1001"]));
            }
            flag(&mut a, "--seed", r.pick(&["0", "1", "7", "-1"]));
            "5"
        }
        _ => "11",
    };
    // Sometimes a bogus, repeated or valueless flag.
    match r.below(12) {
        0 => a.push("--bogus".into()),
        1 => a.push("--alpha".into()),
        2 => a.push("--help".into()),
        _ => {}
    }
    Case {
        item,
        args: a.into_iter().map(OsString::from).collect(),
    }
}

/// The issue-13 item a violation of a successful output belongs to.
fn item_of(cmd: &str, violation: &str) -> &'static str {
    match cmd {
        "bandit-step" | "bandit-run" if violation.contains("nulls") => "3",
        "bandit-step" | "bandit-run" => "2",
        "divergence" => "8",
        "mdp" if violation.contains("above the optimum") => "6",
        "mdp" => "5",
        _ => "0",
    }
}

/// Checks one successful output; returns the violations.
fn check_json(cmd: &str, v: &Value, args: &str, out: &mut Vec<String>) {
    let mut nulls = Vec::new();
    find_nulls(v, "", &mut nulls);
    if cmd == "divergence" && v["infinite"] != support_mismatch(args) {
        out.push(format!("infinite = {} against the supports", v["infinite"]));
    }
    // An infinite divergence is `null` with `infinite: true`; no other null.
    nulls.retain(|path| !(cmd == "divergence" && path == ".value" && v["infinite"] == true));
    if let Some(first) = nulls.first() {
        out.push(format!(
            "{} nulls where numbers belong, first at {first}",
            nulls.len()
        ));
    }
    let simplex = |p: &[Value], what: &str, out: &mut Vec<String>| {
        let xs: Vec<f64> = p.iter().filter_map(Value::as_f64).collect();
        if xs.len() != p.len() {
            return; // already reported as null
        }
        let s: f64 = xs.iter().sum();
        if xs.iter().any(|&x| x.is_nan() || x < 0.0) || (s - 1.0).abs() > SIMPLEX_TOL {
            out.push(format!("{what} not on the simplex: sum {s}, {xs:?}"));
        }
    };
    match cmd {
        "bandit-step" => simplex(v["policy"].as_array().unwrap(), "policy", out),
        "bandit-run" => {
            let ps = v["policies"].as_array().unwrap();
            // π₀ is the user's (checked to 1e-9); the solver's policies follow.
            for (i, p) in ps.iter().enumerate().skip(1) {
                simplex(p.as_array().unwrap(), &format!("policies[{i}]"), out);
            }
        }
        "mdp" => {
            let k = v["actions"].as_u64().unwrap() as usize;
            let opt = v["optimal_average_reward"].as_f64().unwrap_or(f64::NAN);
            for (i, it) in v["iterations"].as_array().unwrap().iter().enumerate() {
                for (s, row) in it["policy"].as_array().unwrap().chunks(k).enumerate() {
                    simplex(row, &format!("iteration {i} state {s}"), out);
                }
                let converged = it["converged"].as_bool() == Some(true);
                let flow = it["flow_residual"].as_f64().unwrap_or(f64::NAN);
                let norm = it["normalization_residual"].as_f64().unwrap_or(f64::NAN);
                if converged && !(at_most(flow, CERT_TOL) && at_most(norm, CERT_TOL)) {
                    out.push(format!(
                        "iteration {i}: converged with residuals {flow}, {norm}"
                    ));
                }
                let g = it["average_reward"].as_f64().unwrap_or(f64::NAN);
                if !at_most(g, opt + GAIN_TOL * (1.0 + opt.abs())) {
                    out.push(format!("iteration {i}: gain {g} above the optimum {opt}"));
                }
            }
            for (i, m) in v["mean_average_reward"]
                .as_array()
                .unwrap()
                .iter()
                .enumerate()
            {
                let g = m.as_f64().unwrap_or(f64::NAN);
                if !at_most(g, opt + GAIN_TOL * (1.0 + opt.abs())) {
                    out.push(format!("mean gain {i}: {g} above the optimum {opt}"));
                }
            }
        }
        _ => {}
    }
}

/// `x ≤ bound`, false for NaN.
fn at_most(x: f64, bound: f64) -> bool {
    x <= bound
}

fn find_nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(xs) => xs
            .iter()
            .enumerate()
            .for_each(|(i, x)| find_nulls(x, &format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| find_nulls(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// Whether `divergence` args have p > 0 where q = 0 with α ≥ 1 (D = +∞ truly).
fn support_mismatch(args: &str) -> bool {
    let get = |flag: &str| -> Vec<f64> {
        let w: Vec<&str> = args.split(' ').collect();
        w.iter()
            .position(|x| *x == flag)
            .and_then(|i| w.get(i + 1))
            .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
            .unwrap_or_default()
    };
    let alpha = get("--alpha").first().copied().unwrap_or(0.0);
    let (p, q) = (get("--p"), get("--q"));
    (alpha >= 1.0 && p.iter().zip(&q).any(|(&p, &q)| p > 0.0 && q <= 0.0))
        || (alpha <= 0.0 && p.iter().zip(&q).any(|(&p, &q)| q > 0.0 && p <= 0.0))
}

/// The kind of a violation, for the totals of a long run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A Rust panic (exit 101 or a panic message).
    Panic,
    /// Killed after [`timeout`] without finishing.
    Hang,
    /// `null` where a number belongs (a NaN or overflow serialised silently).
    Nan,
    /// An abort or kill by a signal, or an allocation failure message.
    OutOfMemory,
    /// Any other broken promise: exit code, error line, simplex, certificate, gain.
    Invariant,
}

impl Kind {
    const ALL: [Kind; 5] = [
        Kind::Panic,
        Kind::Hang,
        Kind::Nan,
        Kind::OutOfMemory,
        Kind::Invariant,
    ];
}

/// What one invocation broke, if anything.
struct Violation {
    kind: Kind,
    item: &'static str,
    what: String,
}

/// Per-invocation wall-clock limit beyond which a case counts as a hang
/// (`EPPO_FUZZ_TIMEOUT` seconds, default 120: the accepted work is bounded to
/// well under a second natively, so only a real hang reaches it even on a
/// loaded machine).
fn timeout() -> Duration {
    Duration::from_secs_f64(
        std::env::var("EPPO_FUZZ_TIMEOUT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(120.0),
    )
}

/// Runs the binary with a deadline; `None` when it had to be killed.
fn spawn(args: &[OsString], limit: Duration) -> Option<(ExitStatus, Vec<u8>, Vec<u8>)> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_eppo"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            r.read_to_end(&mut v).unwrap();
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            break None;
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    status.map(|s| (s, out, err))
}

/// Runs one case; returns its violations, each with its kind and issue-13 item.
fn run(c: &Case, limit: Duration) -> Vec<Violation> {
    let shown = c
        .args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ");
    let mut bad: Vec<(Kind, &'static str, String)> = Vec::new();
    match spawn(&c.args, limit) {
        None => bad.push((Kind::Hang, "9", format!("still running after {limit:?}"))),
        Some((status, stdout, stderr)) => {
            let stdout = String::from_utf8_lossy(&stdout);
            let stderr = String::from_utf8_lossy(&stderr);
            let oom = stderr.contains("memory allocation") || stderr.contains("capacity overflow");
            match status.code() {
                _ if oom => bad.push((Kind::OutOfMemory, "9", format!("{stderr:.300}"))),
                Some(0) => {
                    let help = c.args.iter().any(|a| a == "--help");
                    if !help {
                        match serde_json::from_str::<Value>(&stdout) {
                            Ok(v) => {
                                let cmd = c.args[0].to_string_lossy();
                                let mut found = Vec::new();
                                check_json(&cmd, &v, &shown, &mut found);
                                bad.extend(found.into_iter().map(|x| {
                                    let kind = if x.contains("nulls") {
                                        Kind::Nan
                                    } else {
                                        Kind::Invariant
                                    };
                                    (kind, item_of(&cmd, &x), x)
                                }));
                            }
                            Err(e) => bad.push((
                                Kind::Invariant,
                                "0",
                                format!("stdout is not JSON ({e}): {stdout:.200}"),
                            )),
                        }
                    }
                }
                Some(2) => {
                    if stderr.contains("panicked") || stderr.contains("internal error") {
                        bad.push((Kind::Panic, "0", format!("panic: {stderr}")));
                    }
                    let lines: Vec<&str> = stderr.lines().collect();
                    if lines.len() != 1 || !lines[0].starts_with("error: ") {
                        bad.push((
                            Kind::Invariant,
                            "0",
                            format!("error output is not one 'error:' line: {stderr:?}"),
                        ));
                    }
                }
                Some(101) => bad.push((Kind::Panic, "0", format!("exit 101: {stderr:.300}"))),
                // Killed by a signal (an abort on allocation failure, the OOM killer).
                None => bad.push((
                    Kind::OutOfMemory,
                    "9",
                    format!("killed by {status}: {stderr:.300}"),
                )),
                Some(134) => bad.push((Kind::OutOfMemory, "9", format!("exit 134: {stderr:.300}"))),
                code => bad.push((
                    Kind::Invariant,
                    "0",
                    format!("exit code {code:?}: {stderr:.300}"),
                )),
            }
        }
    }
    bad.into_iter()
        .map(|(kind, item, b)| Violation {
            kind,
            item,
            what: format!("[{shown:.160}] {b}"),
        })
        .collect()
}

#[test]
fn adversarial_invocations_keep_every_invariant() {
    let n: usize = std::env::var("EPPO_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500);
    let seed = std::env::var("EPPO_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED_0013);
    let mut r = Rng(seed);
    let mut cases = regressions();
    cases.extend((0..n).map(|_| random(&mut r)));
    let limit = timeout();
    let mut failing = Vec::new();
    let mut counts = [0usize; Kind::ALL.len()];
    let mut slowest = (Duration::ZERO, String::new());
    for c in &cases {
        let t = Instant::now();
        for v in run(c, limit) {
            counts[Kind::ALL.iter().position(|&k| k == v.kind).unwrap()] += 1;
            failing.push(format!(
                "{:?}, item {} (case of item {}): {}",
                v.kind, v.item, c.item, v.what
            ));
        }
        if t.elapsed() > slowest.0 {
            slowest = (t.elapsed(), format!("{:?}", c.args));
        }
    }
    let totals: Vec<String> = Kind::ALL
        .iter()
        .zip(counts)
        .map(|(k, n)| format!("{k:?} {n}"))
        .collect();
    eprintln!(
        "{} invocations; violations: {}; slowest {:.2?} for {:.200}",
        cases.len(),
        totals.join(", "),
        slowest.0,
        slowest.1
    );
    assert!(failing.is_empty(), "{}", failing.join("\n"));
}

// ---------------------------------------------------------------------------
// Issue 13, one CLI regression per numbered item (item 10 is the wasm
// boundary: tests/web.rs). Each runs the command the issue shows (or, where a
// range has since been narrowed, the nearest accepted one) and asserts what it
// must print now, on top of the invariants above.

/// Runs `eppo` on string arguments: (exit code, stdout, stderr).
fn eppo(args: &[&str]) -> (i32, String, String) {
    eppo_os(&args.iter().map(OsString::from).collect::<Vec<_>>())
}

fn eppo_os(args: &[OsString]) -> (i32, String, String) {
    let (status, out, err) = spawn(args, timeout()).expect("finishes");
    let s = |b: Vec<u8>| String::from_utf8(b).expect("UTF-8 output");
    (status.code().expect("exits"), s(out), s(err))
}

/// The JSON a successful command prints, after the fuzz invariants.
fn ok_json(args: &[&str]) -> Value {
    let (code, out, err) = eppo(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let mut bad = Vec::new();
    check_json(args[0], &v, &args.join(" "), &mut bad);
    assert!(bad.is_empty(), "{args:?}: {bad:?}");
    v
}

/// The one `error: …` line a refused command prints.
fn error_line(args: &[OsString]) -> String {
    let (code, out, err) = eppo_os(args);
    assert_eq!(code, 2, "{args:?}: stdout {out}");
    assert!(out.is_empty(), "{args:?}: {out}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err:?}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    lines[0].to_string()
}

fn refused(args: &[&str]) -> String {
    error_line(&args.iter().map(OsString::from).collect::<Vec<_>>())
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

/// Relative error allowed on a closed-form λ, policy entry or divergence
/// printed by the CLI (serde_json prints the shortest round-trip decimal).
const PRINTED_TOL: f64 = 1e-12;

fn close(x: f64, want: f64) -> bool {
    (x - want).abs() <= PRINTED_TOL * want.abs().max(1.0)
}

#[test]
fn a_non_utf8_argument_is_an_error_not_a_panic() {
    use std::os::unix::ffi::OsStringExt;
    let bad = OsString::from_vec(vec![0xff]);
    let args: Vec<OsString> = vec![
        "divergence".into(),
        "--alpha".into(),
        bad.clone(),
        "--p".into(),
        "1".into(),
        "--q".into(),
        "1".into(),
    ];
    assert!(error_line(&args).contains("UTF-8"));
    // In the subcommand's place too.
    error_line(&[bad]);
}

#[test]
fn pearson_policies_sum_to_one() {
    // The η = 1e-9 is now below the η range and refused by name.
    assert!(refused(&[
        "bandit-step",
        "--alpha",
        "2",
        "--eta",
        "1e-9",
        "--q",
        "0,1e7"
    ])
    .contains("eta"));
    // q = (0, 1e7): all mass on the better arm (was [0, 1.43]).
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "2",
        "--eta",
        "1e-6",
        "--q",
        "0,1e7",
    ]);
    assert_eq!(floats(&v["policy"]), [0.0, 1.0]);
    // q = (1, 0, −1): (1, 0, 0) exactly (summed to 1 + 1.8e-8).
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "2",
        "--eta",
        "1e-6",
        "--q",
        "1,0,-1",
    ]);
    assert_eq!(floats(&v["policy"]), [1.0, 0.0, 0.0]);
    // Q ≈ 1e11 with differences of order η (summed to 0.80): nothing clamps,
    // e = (0, −0.5, −0.75), μ = −5/12, π = (1 + e − μ)/3.
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "2",
        "--eta",
        "1",
        "--q",
        "100000000000.5,100000000000,99999999999.75",
    ]);
    let mu = -5.0 / 12.0;
    for (p, e) in floats(&v["policy"]).into_iter().zip([0.0, -0.5, -0.75]) {
        assert!(close(p, (1.0 + e - mu) / 3.0), "{p}");
    }
    // In `mdp` at α = 2 the normalisation residual reached 3.8e-6.
    let v = ok_json(&[
        "mdp",
        "--env",
        "chain",
        "--alpha",
        "2",
        "--iterations",
        "30",
    ]);
    for it in v["iterations"].as_array().unwrap() {
        assert!(f(&it["normalization_residual"]) <= SIMPLEX_TOL, "{it}");
    }
}

#[test]
fn large_finite_q_gives_numbers_not_null() {
    // Printed {"lambda": null, "policy": [null, null]}.
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "1",
        "--eta",
        "1e-6",
        "--q",
        "1e300,0",
    ]);
    assert_eq!(floats(&v["policy"]), [1.0, 0.0]);
    assert!(close(f(&v["lambda"]), 1e300));
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "3",
        "--eta",
        "1",
        "--q",
        "1e308,-1e308",
    ]);
    assert_eq!(floats(&v["policy"]), [1.0, 0.0]);
    assert!(close(f(&v["lambda"]), 1e308));
    // Summed to 0.99997: two tied arms share the mass, the third clamps.
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "1.000000001",
        "--eta",
        "1",
        "--q",
        "1e200,1e200,0",
    ]);
    let p = floats(&v["policy"]);
    assert!(close(p[0], 0.5) && close(p[1], 0.5) && p[2] == 0.0, "{p:?}");
    // Found by the long fuzz run: at α ≤ −50 the dual value printed null where
    // (π₂/π₀₂)^α overflows; it lies in [E_π₀[Q], max Q] = [0, 1e308].
    for alpha in ["-100", "-50"] {
        let v = ok_json(&[
            "bandit-step",
            "--alpha",
            alpha,
            "--eta",
            "1e-6",
            "--q",
            "1e308,-1e308",
        ]);
        let dual = f(&v["dual"]);
        assert!((0.0..=1e308).contains(&dual), "{v}");
    }
}

#[test]
fn lambda_is_right_when_an_arm_is_far_below() {
    // Printed λ = −3.76e63; the second arm clamps and 0.5·(1 + 2(0 − λ))^½ = 1.
    let v = ok_json(&[
        "bandit-step",
        "--alpha",
        "3",
        "--eta",
        "1",
        "--q",
        "0,-1e100",
    ]);
    assert!(close(f(&v["lambda"]), -1.5), "{v}");
    assert_eq!(floats(&v["policy"]), [1.0, 0.0]);
}

/// Certified steps only: `converged: true` with finite residuals below
/// [`CERT_TOL`], every number finite, gains of applied steps never falling and
/// an unapplied step keeping the previous policy. Returns the applied count.
fn certified_run(v: &Value) -> usize {
    let opt = f(&v["optimal_average_reward"]);
    let mut policy = v["initial_policy"].clone();
    let mut gain = f64::NEG_INFINITY;
    let mut applied = 0;
    for (i, it) in v["iterations"].as_array().unwrap().iter().enumerate() {
        for key in [
            "eta",
            "lambda",
            "divergence",
            "average_reward",
            "flow_residual",
            "normalization_residual",
        ] {
            assert!(
                f(&it[key]).is_finite(),
                "iteration {i}: {key} = {}",
                it[key]
            );
        }
        if it["converged"] == true {
            assert!(f(&it["flow_residual"]) <= CERT_TOL, "iteration {i}: {it}");
            assert!(f(&it["normalization_residual"]) <= CERT_TOL, "{it}");
        }
        if it["applied"] == true {
            assert_eq!(it["converged"], true, "iteration {i}: applied uncertified");
            let g = f(&it["average_reward"]);
            assert!(
                g >= gain - 1e-9 * (1.0 + gain.abs()),
                "iteration {i}: {g} < {gain}"
            );
            assert!(g <= opt + GAIN_TOL * (1.0 + opt.abs()));
            gain = g;
            applied += 1;
        } else {
            assert_ne!(it["termination"], "converged", "iteration {i}: {it}");
            assert_eq!(it["policy"], policy, "iteration {i} changed the policy");
        }
        policy = it["policy"].clone();
    }
    applied
}

#[test]
fn no_convergence_claimed_on_nan() {
    // η reached its floor and λ, η and the residual printed null from
    // iteration 29, with flow_residual 0 and converged: true.
    let v = ok_json(&[
        "mdp",
        "--env",
        "cliffwalking",
        "--alpha",
        "0",
        "--epsilon",
        "100",
    ]);
    certified_run(&v);
    // Reached −1.8e308 at iteration 75, NaN after.
    let v = ok_json(&[
        "mdp",
        "--env",
        "chain",
        "--mode",
        "sampled",
        "--alpha",
        "1",
        "--decay",
        "0.5",
        "--iterations",
        "80",
        "--samples",
        "10",
        "--seed",
        "0",
    ]);
    let its = v["iterations"].as_array().unwrap();
    assert_eq!(its.len(), 80);
    for (i, it) in its.iter().enumerate() {
        assert!(f(&it["lambda"]).abs() < 1e300, "iteration {i}: {it}");
        if it["converged"] == true {
            assert!(f(&it["flow_residual"]) <= CERT_TOL, "iteration {i}: {it}");
        }
    }
}

#[test]
fn an_unconverged_step_is_not_applied() {
    // Optimal up to iteration 54, then a step with flow residual 0.99 was
    // applied and the gain fell to 4.94.
    let v = ok_json(&[
        "mdp",
        "--env",
        "cliffwalking",
        "--alpha",
        "0.5",
        "--iterations",
        "60",
    ]);
    assert!(certified_run(&v) > 0);
    let last = &v["iterations"][59];
    let opt = f(&v["optimal_average_reward"]);
    assert!((f(&last["average_reward"]) - opt).abs() <= 1e-6, "{last}");
}

#[test]
fn a_nearly_singular_chain_does_not_abort_the_run() {
    // Exited 2 with "stationary distribution is singular".
    let v = ok_json(&[
        "mdp",
        "--env",
        "cliffwalking",
        "--alpha",
        "-1",
        "--epsilon",
        "0.1",
    ]);
    assert!(certified_run(&v) > 0);
    let first = f(&v["iterations"][0]["average_reward"]);
    let last = f(&v["iterations"][39]["average_reward"]);
    assert!(last > first, "{first} → {last}");
}

#[test]
fn a_finite_divergence_is_printed_finite() {
    // Printed null; D₂ = 1e-200·(1e200 − 1)²/2 + … = 5e199.
    let v = ok_json(&[
        "divergence",
        "--alpha",
        "2",
        "--p",
        "1,0",
        "--q",
        "1e-200,1",
    ]);
    assert!(close(f(&v["value"]), 5e199), "{v}");
    // Beyond f64::MAX: an error giving the size, not the null of +∞.
    let e = refused(&[
        "divergence",
        "--alpha",
        "3",
        "--p",
        "1,0",
        "--q",
        "1e-200,1",
    ]);
    assert!(e.contains("too large") && e.contains("1e399"), "{e}");
    // A true infinity (p > 0 where q = 0, α ≥ 1) stays null.
    let (code, out, _) = eppo(&["divergence", "--alpha", "1", "--p", "1,0", "--q", "0,1"]);
    assert_eq!(code, 0);
    assert_eq!(
        serde_json::from_str::<Value>(&out).unwrap()["value"],
        Value::Null
    );
}

#[test]
fn accepted_work_is_bounded_and_over_budget_is_refused() {
    use eppo::tabular::step::{
        MAX_EVALUATIONS, MAX_NEWTON, MAX_TRUST_EVALS, MAX_TRUST_EVALUATIONS,
    };
    // |α| = 508.56 is outside the α range now, refused by name.
    let e = refused(&[
        "mdp",
        "--env",
        "cliffwalking",
        "--alpha",
        "-508.56",
        "--epsilon",
        "0.0097",
        "--iterations",
        "5",
    ]);
    assert!(e.contains("alpha"), "{e}");
    // At the ends of the range a trust-region step does bounded work (it took 10 s).
    for alpha in ["-100", "100"] {
        let v = ok_json(&[
            "mdp",
            "--env",
            "cliffwalking",
            "--alpha",
            alpha,
            "--epsilon",
            "0.0097",
            "--iterations",
            "5",
        ]);
        certified_run(&v);
        for it in v["iterations"].as_array().unwrap() {
            assert!(
                it["newton_steps"].as_u64().unwrap() <= u64::from(MAX_TRUST_EVALS * MAX_NEWTON)
            );
            assert!(
                it["evaluations"].as_u64().unwrap()
                    <= u64::from(MAX_TRUST_EVALUATIONS + MAX_EVALUATIONS)
            );
        }
    }
    // A trust-region step is budgeted as its inner solves: 9 runs × 10 000
    // iterations at α = 50 (≈ 40 minutes) are refused before they start.
    let e = refused(&[
        "mdp",
        "--env",
        "cliffwalking",
        "--alpha",
        "50",
        "--epsilon",
        "1",
        "--iterations",
        "10000",
        "--runs",
        "9",
    ]);
    assert!(e.contains("policy iteration too large"), "{e}");
    // Over a budget: an error naming the limit, before any allocation (took 4.6 GB).
    let zeros = vec!["0"; 1000].join(",");
    for args in [
        vec![
            "bandit-run",
            "--alpha",
            "1",
            "--eta",
            "1",
            "--q",
            &zeros,
            "--iterations",
            "100000",
        ],
        vec![
            "regret",
            "--alpha",
            "1",
            "--runs",
            "100000",
            "--horizon",
            "1000000",
        ],
        vec![
            "mdp",
            "--env",
            "frozenlake",
            "--alpha",
            "1",
            "--mode",
            "sampled",
            "--samples",
            "10000000",
            "--iterations",
            "10000",
        ],
    ] {
        let e = refused(&args);
        assert!(
            e.contains("too large") && e.contains("exceeds the limit"),
            "{e}"
        );
    }
}

#[test]
fn errors_read_in_the_users_words() {
    // The newline is escaped, not echoed into a second line.
    let e = refused(&["env", "--name", "chain\n"]);
    assert!(e.contains("chain\\n"), "{e}");
    // An empty output folder is refused, nothing written in the current one.
    let dir = std::env::temp_dir().join(format!("eppo-fuzz-empty-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_eppo"))
        .args(["figures", "--out", ""])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir(&dir).unwrap();
    // Flags are named as typed, not by their field names.
    let e = refused(&["regret", "--ucb", "--update-every", "0"]);
    assert!(
        e.contains("update-every") && !e.contains("update_every"),
        "{e}"
    );
    // An unknown environment is called that, not an invalid MDP.
    for args in [
        ["env", "--name", "taxi"].as_slice(),
        &["mdp", "--env", "taxi", "--alpha", "1"],
    ] {
        let e = refused(args);
        assert!(
            e.contains("unknown environment 'taxi'") && !e.contains("MDP"),
            "{e}"
        );
    }
}
