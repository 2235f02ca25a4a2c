//! What the CLI's tests share: running the built `eppo` (with a deadline, or
//! under a memory cap), the promises every invocation keeps, and tables of
//! (arguments, exit code, message fragment).
// Each test file is its own crate and uses a part of this module.
#![allow(dead_code)]

use serde_json::Value;
use std::ffi::OsString;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// `|Σπ − 1|` allowed for a printed policy.
pub const SIMPLEX_TOL: f64 = 1e-12;
/// Flow and normalisation residuals below which `converged: true` is believable.
pub const CERT_TOL: f64 = 1e-9;
/// Slack on `gain ≤ optimum` (the optimum is itself computed to ~1e-10 relative).
pub const GAIN_TOL: f64 = 1e-9;
/// Relative error allowed on a closed-form λ, policy entry or divergence
/// printed by the CLI (serde_json prints the shortest round-trip decimal).
pub const PRINTED_TOL: f64 = 1e-12;

/// `x` is `want` within [`PRINTED_TOL`], relative (absolute below 1).
pub fn close(x: f64, want: f64) -> bool {
    (x - want).abs() <= PRINTED_TOL * want.abs().max(1.0)
}

/// The arguments of a table row: its words, with `''` for an empty argument.
pub fn words(line: &str) -> Vec<&str> {
    line.split_whitespace()
        .map(|w| if w == "''" { "" } else { w })
        .collect()
}

/// Per-invocation wall-clock limit beyond which a case counts as a hang
/// (`EPPO_FUZZ_TIMEOUT` seconds, default 120: the accepted work is bounded to
/// well under a second natively, so only a real hang reaches it even on a
/// loaded machine).
pub fn timeout() -> Duration {
    Duration::from_secs_f64(
        std::env::var("EPPO_FUZZ_TIMEOUT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(120.0),
    )
}

/// Runs the binary with a deadline; `None` when it had to be killed.
pub fn spawn(args: &[OsString], limit: Duration) -> Option<(ExitStatus, Vec<u8>, Vec<u8>)> {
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

/// Exit code, stdout and stderr of `eppo` on any arguments, within [`timeout`].
pub fn eppo_os(args: &[OsString]) -> (i32, String, String) {
    let (status, out, err) = spawn(args, timeout()).expect("finishes");
    let s = |b: Vec<u8>| String::from_utf8(b).expect("UTF-8 output");
    (status.code().expect("exits"), s(out), s(err))
}

/// Exit code, stdout and stderr of `eppo` on string arguments.
pub fn eppo(args: &[&str]) -> (i32, String, String) {
    eppo_os(&args.iter().map(OsString::from).collect::<Vec<_>>())
}

/// The JSON a successful command prints.
pub fn json(args: &[&str]) -> Value {
    let (code, out, err) = eppo(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// The JSON a successful command prints, after the promises of [`check_json`].
pub fn ok_json(args: &[&str]) -> Value {
    let v = json(args);
    let mut bad = Vec::new();
    check_json(args[0], &v, &args.join(" "), &mut bad);
    assert!(bad.is_empty(), "{args:?}: {bad:?}");
    v
}

/// The one `error: …` line of a refused run: exit 2, nothing on stdout, no panic.
fn one_error_line(args: &dyn std::fmt::Debug, (code, out, err): (i32, String, String)) -> String {
    assert_eq!(code, 2, "{args:?}: stdout {out:.200} stderr {err:.300}");
    assert!(out.is_empty(), "{args:?}: {out:.200}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err:.300}");
    assert!(lines[0].starts_with("error: "), "{args:?}: {err:.300}");
    assert!(!err.contains("panicked"), "{args:?}: {err:.300}");
    lines[0].to_owned()
}

/// The one `error: …` line a refused command prints, on any arguments.
pub fn refused_os(args: &[OsString]) -> String {
    one_error_line(&args, eppo_os(args))
}

/// The one `error: …` line a refused command prints.
pub fn refused(args: &[&str]) -> String {
    one_error_line(&args, eppo(args))
}

/// Runs `eppo` under a 2 GiB address-space cap (`ulimit -v` in `sh`, which
/// needs no tool beyond the shell), so that an allocation proportional to the
/// input aborts instead of passing on a large machine.
pub fn eppo_capped(args: &[&str]) -> (i32, String, String) {
    let out = Command::new("sh")
        .args(["-c", "ulimit -v 2097152 && exec \"$0\" \"$@\""])
        .arg(env!("CARGO_BIN_EXE_eppo"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The one `error:` line of a refused command, run under the memory cap.
pub fn refused_capped(args: &[&str]) -> String {
    one_error_line(&args, eppo_capped(args))
}

/// The cases of a table file under `tests/cases`: one `arguments => fragment`
/// a line; `#` starts a comment line.
fn cases(table: &str) -> impl Iterator<Item = (&str, &str)> {
    table
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (args, fragment) = l
                .split_once("=>")
                .unwrap_or_else(|| panic!("a case without '=>': {l:?}"));
            (args.trim(), fragment.trim())
        })
}

/// Every command of the table exits 2 with one `error:` line containing its fragment.
pub fn check_refused(table: &str) {
    for (line, fragment) in cases(table) {
        let shown = refused(&words(line));
        assert!(
            shown.contains(fragment),
            "{line}: {fragment:?} not in {shown:.300}"
        );
    }
}

/// Every command of the table exits 0 and prints its fragment.
pub fn check_printed(table: &str) {
    for (line, fragment) in cases(table) {
        let (code, out, err) = eppo(&words(line));
        assert_eq!(code, 0, "{line}: {err}");
        assert!(
            out.contains(fragment),
            "{line}: {fragment:?} not in {out:.300}"
        );
    }
}

/// A fresh temporary folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eppo-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A file `file` holding `contents` in a fresh [`temp_dir`] `name`: (the folder, the file).
pub fn temp_file(name: &str, file: &str, contents: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(name);
    let path = dir.join(file);
    std::fs::write(&path, contents).unwrap();
    (dir, path)
}

/// A printed number.
pub fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// A printed list of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

/// Checks one successful output of `cmd` (run with the words `args`) and
/// pushes what it breaks: no `null` where a number belongs (the only `null` is
/// a divergence that is truly +∞), policies on the simplex within
/// [`SIMPLEX_TOL`], `converged: true` only with residuals below [`CERT_TOL`],
/// no gain above the optimum.
pub fn check_json(cmd: &str, v: &Value, args: &str, out: &mut Vec<String>) {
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
    let below_optimum = |g: f64, opt: f64| at_most(g, opt + GAIN_TOL * (1.0 + opt.abs()));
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
                if !below_optimum(g, opt) {
                    out.push(format!("iteration {i}: gain {g} above the optimum {opt}"));
                }
            }
            let means = v["mean_average_reward"].as_array().unwrap();
            for (i, m) in means.iter().enumerate() {
                let g = m.as_f64().unwrap_or(f64::NAN);
                if !below_optimum(g, opt) {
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
