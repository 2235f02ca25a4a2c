//! The `eppo` binary: JSON on stdout, and exit code 2 with one `error:` line on
//! bad input. Native only: it runs the built executable.
#![cfg(not(target_arch = "wasm32"))]

use serde_json::Value;
use std::process::Command;

fn eppo(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_eppo"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json(args: &[&str]) -> Value {
    let (code, out, err) = eppo(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

const Q10: &str = "0.3,-1.2,1.5,0.1,-0.4,0.9,-2,0.5,1.1,-0.7";

#[test]
fn subcommands_print_their_json() {
    let d = json(&[
        "divergence",
        "--alpha",
        "2",
        "--p",
        "0.5,0.5",
        "--q",
        "0.25,0.75",
    ]);
    assert_eq!(d["alpha"], 2.0);
    assert!(d["value"].as_f64().unwrap() > 0.0);
    let s = json(&["bandit-step", "--alpha", "1", "--eta", "1", "--q", "1,0"]);
    assert_eq!(s["policy"].as_array().unwrap().len(), 2);
    assert!(s["lambda"].is_f64());

    let r = json(&[
        "bandit-run",
        "--alpha",
        "-50",
        "--eta",
        "2",
        "--q",
        Q10,
        "--iterations",
        "8",
    ]);
    let ps = r["policies"].as_array().unwrap();
    assert_eq!(ps.len(), 9);
    let last: Vec<f64> = ps[8]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let max = last.iter().cloned().fold(0.0, f64::max);
    assert!(last.iter().filter(|&&p| p < max).all(|&p| p < max / 5.0));

    let r = json(&[
        "bandit-run",
        "--alpha",
        "50",
        "--eta",
        "2",
        "--q",
        Q10,
        "--iterations",
        "8",
    ]);
    let last = r["policies"][8].as_array().unwrap();
    assert!(last.iter().filter(|x| x.as_f64() == Some(0.0)).count() >= 3);

    let g = json(&[
        "regret",
        "--ucb",
        "--runs",
        "5",
        "--horizon",
        "50",
        "--seed",
        "3",
    ]);
    assert_eq!(g["mean"].as_array().unwrap().len(), 50);
    assert_eq!(g["seed"], 3);
    assert_eq!(
        g,
        json(&[
            "regret",
            "--ucb",
            "--runs",
            "5",
            "--horizon",
            "50",
            "--seed",
            "3"
        ])
    );

    let e = json(&["env", "--name", "frozenlake"]);
    assert_eq!(
        (
            e["states"].as_u64(),
            e["actions"].as_u64(),
            e["start"].as_u64()
        ),
        (Some(16), Some(4), Some(0))
    );
    assert_eq!(e["transitions"][14][2][0]["reward"], 1.0);
}

#[test]
fn mdp_cliffwalking_reaches_the_optimum_with_certificates() {
    let m = json(&["mdp", "--env", "cliffwalking", "--alpha", "0.5"]);
    let opt = m["optimal_average_reward"].as_f64().unwrap();
    let its = m["iterations"].as_array().unwrap();
    assert_eq!(its.len(), 40);
    let last = its[39]["average_reward"].as_f64().unwrap();
    assert!(last >= 0.99 * opt, "{last} vs {opt}");
    for it in its {
        assert!(it["flow_residual"].as_f64().unwrap() < 1e-9);
    }
    // The CLI prints settings::PolicyIterationReport, as the page receives it:
    // policies flat S × A.
    assert_eq!(
        (m["states"].as_u64(), m["actions"].as_u64()),
        (Some(48), Some(4))
    );
    assert_eq!(m["initial_policy"].as_array().unwrap().len(), 48 * 4);
    let s = json(&[
        "mdp",
        "--env",
        "chain",
        "--alpha",
        "1",
        "--mode",
        "sampled",
        "--runs",
        "3",
        "--iterations",
        "4",
    ]);
    assert!(s["mean_average_reward"][3].is_f64());
    assert!(s["ci95"][3].is_f64());
    // Nothing the library reports is dropped on the way out.
    for key in ["rho", "divergence"] {
        assert!(!s["iterations"][0][key].is_null(), "{key}");
    }
    let t = json(&[
        "mdp",
        "--env",
        "frozenlake",
        "--alpha",
        "1",
        "--epsilon",
        "0.1",
        "--iterations",
        "3",
    ]);
    assert_eq!(t["iterations"].as_array().unwrap().len(), 3);
    // A deterministic frozenlake reaches the goal with certainty: gain 1/6 (6 moves).
    let d = json(&[
        "mdp",
        "--env",
        "frozenlake",
        "--success",
        "1",
        "--alpha",
        "1",
    ]);
    let opt = d["optimal_average_reward"].as_f64().unwrap();
    assert!((opt - 1.0 / 6.0).abs() < 1e-9, "{opt}");
}

#[test]
fn bad_input_exits_2_with_one_error_line() {
    let cases: &[&[&str]] = &[
        &[],
        &["frobnicate"],
        &["divergence", "--alpha", "x", "--p", "1", "--q", "1"],
        &["divergence", "--alpha", "1", "--p", "0.5,0.5", "--q", "1"],
        &["divergence", "--alpha", "nan", "--p", "1", "--q", "1"],
        &["bandit-step", "--alpha", "1", "--eta", "0", "--q", "1,2"],
        &["bandit-step", "--alpha", "inf", "--eta", "1", "--q", "1,2"],
        &["bandit-step", "--alpha", "1", "--eta", "1", "--q", ""],
        &[
            "bandit-step",
            "--alpha",
            "1",
            "--eta",
            "1",
            "--q",
            "1,2",
            "--pi0",
            "0.9,0.9",
        ],
        &["bandit-step", "--alpha", "1", "--eta", "1"],
        &[
            "bandit-step",
            "--alpha",
            "1",
            "--eta",
            "1",
            "--q",
            "1",
            "--bogus",
            "2",
        ],
        &["bandit-step", "--alpha", "1", "--eta"],
        &["bandit-run", "--alpha", "1", "--eta", "1", "--q", "1,2"],
        &[
            "bandit-run",
            "--alpha",
            "1",
            "--eta",
            "1",
            "--q",
            "1,2",
            "--iterations",
            "-3",
        ],
        &["regret", "--ucb", "--alpha", "1"],
        &["regret"],
        &["regret", "--ucb", "--arms", "1"],
        &["regret", "--ucb", "--decay", "2"],
        &["env", "--name", "taxi"],
        &["mdp", "--env", "chain"],
        &["mdp", "--env", "chain", "--alpha", "1", "--mode", "fast"],
        &[
            "mdp",
            "--env",
            "chain",
            "--alpha",
            "1",
            "--epsilon",
            "0.1",
            "--eta0",
            "2",
        ],
        &["mdp", "--env", "chain", "--alpha", "1", "--iterations", "0"],
        &["mdp", "--env", "chain", "--alpha", "1", "--eta0", "-1"],
        &[
            "mdp",
            "--env",
            "chain",
            "--alpha",
            "1",
            "--mode",
            "sampled",
            "--samples",
            "2",
        ],
    ];
    for args in cases {
        let (code, out, err) = eppo(args);
        assert_eq!(code, 2, "{args:?}: stdout {out} stderr {err}");
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {err}");
        assert!(lines[0].starts_with("error: "), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn help_shows_defaults() {
    for cmd in [
        "divergence",
        "bandit-step",
        "bandit-run",
        "regret",
        "env",
        "mdp",
    ] {
        let (code, out, _) = eppo(&[cmd, "--help"]);
        assert_eq!(code, 0);
        assert!(out.contains("--help"), "{cmd}: {out}");
    }
    let (_, out, _) = eppo(&["regret", "--help"]);
    assert!(out.contains("[default: 400]") && out.contains("[default: 0.8]"));
    let (code, out, _) = eppo(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("bandit-run") && out.contains("mdp"));
}
