//! A seeded adversarial fuzz of the `eppo` binary: every category of bad
//! input (numbers, lists, files, budgets, encodings), plus random flag soups, each
//! invocation spawned and checked against the promises
//! * the exit code is 0 or 2; on 2, stderr is one `error: …` line, never a panic;
//! * on 0, stdout is one JSON value that keeps [`common::check_json`]: no `null`
//!   where a number is required, policies on the simplex, `converged: true`
//!   only with small residuals, no gain above the optimal gain;
//! * no hang (a case still running after [`common::timeout`] is killed and counted).
//!
//! The totals are printed by kind (panic, hang, NaN, out of memory, other
//! invariant). Native only (it runs the built executable). `EPPO_FUZZ_CASES`
//! scales the random part (default 1500) for a long run, `EPPO_FUZZ_SEED`
//! draws another set; run it under a memory cap (`ulimit -v`) to count
//! allocation aborts as out-of-memory.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::{check_json, spawn, timeout, words};
use serde_json::Value;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::time::{Duration, Instant};

#[path = "../../../tests/common/splitmix.rs"]
mod splitmix;

use splitmix::SplitMix as Rng;

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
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

/// Inputs at the edges of the ranges, one a line, checked before the random ones.
const REGRESSIONS: &[&str] = &[
    "bandit-step --alpha 2 --eta 1e-6 --q 0,1e7",
    "bandit-step --alpha 2 --eta 1e-6 --q 1,0,-1",
    "bandit-step --alpha 2 --eta 1e-6 --q 1e11,0",
    "bandit-step --alpha 1 --eta 1e-6 --q 1e300,0",
    "bandit-step --alpha 3 --eta 1 --q 1e308,-1e308",
    "bandit-step --alpha 1.000000001 --eta 1 --q 1e200,1e200,0",
    "bandit-step --alpha -100 --eta 1e-6 --q 1e308,-1e308",
    "bandit-step --alpha 3 --eta 1 --q 0,-1e100",
    "mdp --env cliffwalking --alpha 0 --epsilon 100",
    "mdp --env chain --mode sampled --alpha 1 --decay 0.5 --iterations 80 --samples 10 --seed 0",
    "mdp --env cliffwalking --alpha 0.5 --iterations 60",
    "mdp --env cliffwalking --alpha -1 --epsilon 0.1",
    "divergence --alpha 2 --p 1,0 --q 1e-200,1",
    "mdp --env cliffwalking --alpha -508.56 --epsilon 0.0097 --iterations 5",
    "regret --alpha 1 --runs 100000 --horizon 1000000",
    "mdp --env frozenlake --alpha 1 --mode sampled --samples 10000000 --iterations 10000",
    "figures --out ''",
    "regret --ucb --update-every 0",
    "env --name taxi",
];

fn os(args: &[&str]) -> Vec<OsString> {
    args.iter().map(OsString::from).collect()
}

/// [`REGRESSIONS`], then the ones a line of words cannot hold: a list of a
/// thousand entries, a newline in a name, bytes that are not UTF-8.
fn regressions() -> Vec<Vec<OsString>> {
    let mut cases: Vec<Vec<OsString>> = REGRESSIONS.iter().map(|l| os(&words(l))).collect();
    let zeros = vec!["0"; 1000].join(",");
    let long = ["bandit-run", "--alpha", "1", "--eta", "1", "--q", &zeros];
    cases.push(os(&[&long[..], &["--iterations", "100000"]].concat()));
    cases.push(os(&["env", "--name", "chain\n"]));
    let bad = OsString::from_vec(vec![0xff]);
    let mut divergence = os(&["divergence", "--alpha", "", "--p", "1", "--q", "1"]);
    divergence[2] = bad.clone();
    cases.push(divergence);
    cases.push(vec![bad]);
    cases
}

/// A random flag soup for a random subcommand, drawn from adversarial pools.
fn random(r: &mut Rng) -> Vec<OsString> {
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
    match cmd {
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
        }
        "env" => {
            flag(&mut a, "--name", r.pick(ENVS));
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
        }
        _ => {}
    }
    // Sometimes a bogus, repeated or valueless flag.
    match r.below(12) {
        0 => a.push("--bogus".into()),
        1 => a.push("--alpha".into()),
        2 => a.push("--help".into()),
        _ => {}
    }
    a.into_iter().map(OsString::from).collect()
}

/// The kind of a violation, for the totals of a long run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A Rust panic (exit 101 or a panic message).
    Panic,
    /// Killed after [`common::timeout`] without finishing.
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
    what: String,
}

/// Runs one case; returns its violations, each with its kind.
fn run(args: &[OsString], limit: Duration) -> Vec<Violation> {
    let shown = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ");
    let mut bad: Vec<(Kind, String)> = Vec::new();
    match spawn(args, limit) {
        None => bad.push((Kind::Hang, format!("still running after {limit:?}"))),
        Some((status, stdout, stderr)) => {
            let stdout = String::from_utf8_lossy(&stdout);
            let stderr = String::from_utf8_lossy(&stderr);
            let oom = stderr.contains("memory allocation") || stderr.contains("capacity overflow");
            match status.code() {
                _ if oom => bad.push((Kind::OutOfMemory, format!("{stderr:.300}"))),
                Some(0) if args.iter().any(|a| a == "--help") => {}
                Some(0) => match serde_json::from_str::<Value>(&stdout) {
                    Ok(v) => {
                        let mut found = Vec::new();
                        check_json(&args[0].to_string_lossy(), &v, &shown, &mut found);
                        bad.extend(found.into_iter().map(|x| {
                            let nan = x.contains("nulls");
                            (if nan { Kind::Nan } else { Kind::Invariant }, x)
                        }));
                    }
                    Err(e) => bad.push((
                        Kind::Invariant,
                        format!("stdout is not JSON ({e}): {stdout:.200}"),
                    )),
                },
                Some(2) => {
                    if stderr.contains("panicked") || stderr.contains("internal error") {
                        bad.push((Kind::Panic, format!("panic: {stderr}")));
                    }
                    let lines: Vec<&str> = stderr.lines().collect();
                    if lines.len() != 1 || !lines[0].starts_with("error: ") {
                        bad.push((
                            Kind::Invariant,
                            format!("error output is not one 'error:' line: {stderr:?}"),
                        ));
                    }
                }
                Some(101) => bad.push((Kind::Panic, format!("exit 101: {stderr:.300}"))),
                // Killed by a signal (an abort on allocation failure, the OOM killer).
                None => bad.push((
                    Kind::OutOfMemory,
                    format!("killed by {status}: {stderr:.300}"),
                )),
                Some(134) => bad.push((Kind::OutOfMemory, format!("exit 134: {stderr:.300}"))),
                code => bad.push((
                    Kind::Invariant,
                    format!("exit code {code:?}: {stderr:.300}"),
                )),
            }
        }
    }
    bad.into_iter()
        .map(|(kind, b)| Violation {
            kind,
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
            failing.push(format!("{:?}: {}", v.kind, v.what));
        }
        if t.elapsed() > slowest.0 {
            slowest = (t.elapsed(), format!("{c:?}"));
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
