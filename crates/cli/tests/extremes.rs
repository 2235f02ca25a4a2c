//! Inputs at the edges of every range: what the `eppo` binary prints for them
//! is the closed form, a finite number, a certified step, or one `error:` line
//! that names what is wrong. Each successful run also keeps the promises of
//! [`common::check_json`]. Native only: it runs the built executable.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::{
    check_refused, close, eppo, f, floats, ok_json, refused, refused_os, words, CERT_TOL, GAIN_TOL,
    SIMPLEX_TOL,
};
use serde_json::Value;
use std::ffi::OsString;
use std::process::Command;

/// Refused before any work, each with the fragment its error line shows.
const OUT_OF_RANGE: &str = include_str!("cases/out_of_range.txt");

#[test]
fn out_of_range_inputs_are_refused_with_the_reason() {
    check_refused(OUT_OF_RANGE);
    assert!(!refused(&words("regret --ucb --update-every 0")).contains("update_every"));
    assert!(!refused(&words("env --name taxi")).contains("MDP"));
    let zeros = vec!["0"; 1000].join(",");
    let long = ["bandit-run", "--alpha", "1", "--eta", "1", "--q", &zeros];
    let e = refused(&[&long[..], &["--iterations", "100000"]].concat());
    assert!(
        e.contains("too large") && e.contains("exceeds the limit"),
        "{e}"
    );
}

#[test]
fn a_non_utf8_argument_is_an_error_not_a_panic() {
    use std::os::unix::ffi::OsStringExt;
    let bad = OsString::from_vec(vec![0xff]);
    let mut args: Vec<OsString> = words("divergence --alpha _ --p 1 --q 1")
        .into_iter()
        .map(OsString::from)
        .collect();
    args[2] = bad.clone();
    assert!(refused_os(&args).contains("UTF-8"));
    // In the subcommand's place too.
    refused_os(&[bad]);
}

#[test]
fn pearson_policies_sum_to_one() {
    // q = (0, 1e7): all mass on the better arm.
    let v = ok_json(&words("bandit-step --alpha 2 --eta 1e-6 --q 0,1e7"));
    assert_eq!(floats(&v["policy"]), [0.0, 1.0]);
    // q = (1, 0, −1): (1, 0, 0) exactly.
    let v = ok_json(&words("bandit-step --alpha 2 --eta 1e-6 --q 1,0,-1"));
    assert_eq!(floats(&v["policy"]), [1.0, 0.0, 0.0]);
    // Q ≈ 1e11 with differences of order η: nothing clamps,
    // e = (0, −0.5, −0.75), μ = −5/12, π = (1 + e − μ)/3.
    let v = ok_json(&words(
        "bandit-step --alpha 2 --eta 1 --q 100000000000.5,100000000000,99999999999.75",
    ));
    let mu = -5.0 / 12.0;
    for (p, e) in floats(&v["policy"]).into_iter().zip([0.0, -0.5, -0.75]) {
        assert!(close(p, (1.0 + e - mu) / 3.0), "{p}");
    }
    // In `mdp` at α = 2 every step is normalised to the simplex tolerance.
    let v = ok_json(&words("mdp --env chain --alpha 2 --iterations 30"));
    for it in v["iterations"].as_array().unwrap() {
        assert!(f(&it["normalization_residual"]) <= SIMPLEX_TOL, "{it}");
    }
}

#[test]
fn large_finite_q_gives_numbers_not_null() {
    for (line, policy, lambda) in [
        (
            "bandit-step --alpha 1 --eta 1e-6 --q 1e300,0",
            [1.0, 0.0],
            1e300,
        ),
        (
            "bandit-step --alpha 3 --eta 1 --q 1e308,-1e308",
            [1.0, 0.0],
            1e308,
        ),
    ] {
        let v = ok_json(&words(line));
        assert_eq!(floats(&v["policy"]), policy, "{line}");
        assert!(close(f(&v["lambda"]), lambda), "{line}: {v}");
    }
    // Two tied arms share the mass, the third clamps.
    let v = ok_json(&words(
        "bandit-step --alpha 1.000000001 --eta 1 --q 1e200,1e200,0",
    ));
    let p = floats(&v["policy"]);
    assert!(close(p[0], 0.5) && close(p[1], 0.5) && p[2] == 0.0, "{p:?}");
    // At α ≤ −50, where (π₂/π₀₂)^α overflows, the dual value is a number in
    // [E_π₀[Q], max Q] = [0, 1e308].
    for alpha in ["-100", "-50"] {
        let mut args = words("bandit-step --alpha _ --eta 1e-6 --q 1e308,-1e308");
        args[2] = alpha;
        let v = ok_json(&args);
        let dual = f(&v["dual"]);
        assert!((0.0..=1e308).contains(&dual), "{v}");
    }
}

#[test]
fn lambda_is_right_when_an_arm_is_far_below() {
    // The second arm clamps and 0.5·(1 + 2(0 − λ))^½ = 1.
    let v = ok_json(&words("bandit-step --alpha 3 --eta 1 --q 0,-1e100"));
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
    // A trust region so wide that η reaches its floor: every step still certified.
    certified_run(&ok_json(&words(
        "mdp --env cliffwalking --alpha 0 --epsilon 100",
    )));
    // A decay of 0.5 over 80 sampled iterations: λ stays finite.
    let v = ok_json(&words(
        "mdp --env chain --mode sampled --alpha 1 --decay 0.5 --iterations 80 --samples 10 --seed 0",
    ));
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
    // At α = 0.5 over 60 iterations the gain stays at the optimum.
    let v = ok_json(&words("mdp --env cliffwalking --alpha 0.5 --iterations 60"));
    assert!(certified_run(&v) > 0);
    let last = &v["iterations"][59];
    let opt = f(&v["optimal_average_reward"]);
    assert!((f(&last["average_reward"]) - opt).abs() <= 1e-6, "{last}");
}

#[test]
fn a_nearly_singular_chain_does_not_abort_the_run() {
    let v = ok_json(&words("mdp --env cliffwalking --alpha -1 --epsilon 0.1"));
    assert!(certified_run(&v) > 0);
    let first = f(&v["iterations"][0]["average_reward"]);
    let last = f(&v["iterations"][39]["average_reward"]);
    assert!(last > first, "{first} → {last}");
}

#[test]
fn a_finite_divergence_is_printed_finite() {
    // D₂ = 1e-200·(1e200 − 1)²/2 + … = 5e199.
    let v = ok_json(&words("divergence --alpha 2 --p 1,0 --q 1e-200,1"));
    assert!(close(f(&v["value"]), 5e199), "{v}");
    // A true infinity (p > 0 where q = 0, α ≥ 1) stays null.
    let (code, out, _) = eppo(&words("divergence --alpha 1 --p 1,0 --q 0,1"));
    assert_eq!(code, 0);
    assert_eq!(
        serde_json::from_str::<Value>(&out).unwrap()["value"],
        Value::Null
    );
}

#[test]
fn accepted_work_is_bounded_at_the_ends_of_the_alpha_range() {
    use eppo::tabular::step::{
        MAX_EVALUATIONS, MAX_NEWTON, MAX_TRUST_EVALS, MAX_TRUST_EVALUATIONS,
    };
    for alpha in ["-100", "100"] {
        let mut args = words("mdp --env cliffwalking --alpha _ --epsilon 0.0097 --iterations 5");
        args[4] = alpha;
        let v = ok_json(&args);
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
}

#[test]
fn errors_read_in_the_users_words() {
    // The newline is escaped, not echoed into a second line.
    let e = refused(&["env", "--name", "chain\n"]);
    assert!(e.contains("chain\\n"), "{e}");
    // An empty output folder is refused, nothing written in the current one.
    let dir = common::temp_dir("empty-out");
    let out = Command::new(env!("CARGO_BIN_EXE_eppo"))
        .args(["figures", "--out", ""])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir(&dir).unwrap();
}
