//! The `eppo` binary: JSON on stdout, and exit code 2 with one `error:` line on
//! bad input. Native only: it runs the built executable.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::{
    check_printed, check_refused, eppo, eppo_capped, floats, json, refused_capped, temp_dir,
    temp_file, words,
};
use eppo::experiment::sweep::MAX_GRID_BYTES;
use serde_json::{json, Value};

const Q10: &str = "0.3,-1.2,1.5,0.1,-0.4,0.9,-2,0.5,1.1,-0.7";

#[test]
fn subcommands_print_their_json() {
    let d = json(&words("divergence --alpha 2 --p 0.5,0.5 --q 0.25,0.75"));
    assert_eq!(d["alpha"], 2.0);
    assert!(d["value"].as_f64().unwrap() > 0.0);
    assert_eq!(d["infinite"], false);
    // KL(p‖q) with q = 0 where p > 0 is +∞: `null` with `infinite: true`.
    let inf = json(&words("divergence --alpha 1 --p 0.5,0.5 --q 1,0"));
    assert!(inf["value"].is_null());
    assert_eq!(inf["infinite"], true);
    let s = json(&words("bandit-step --alpha 1 --eta 1 --q 1,0"));
    assert_eq!(s["policy"].as_array().unwrap().len(), 2);
    assert!(s["lambda"].is_f64());

    let run = |alpha| {
        json(&[
            "bandit-run",
            "--alpha",
            alpha,
            "--eta",
            "2",
            "--q",
            Q10,
            "--iterations",
            "8",
        ])
    };
    let r = run("-50");
    let ps = r["policies"].as_array().unwrap();
    assert_eq!(ps.len(), 9);
    let last = floats(&ps[8]);
    let max = last.iter().cloned().fold(0.0, f64::max);
    assert!(last.iter().filter(|&&p| p < max).all(|&p| p < max / 5.0));

    let r = run("50");
    let last = r["policies"][8].as_array().unwrap();
    assert!(last.iter().filter(|x| x.as_f64() == Some(0.0)).count() >= 3);

    let ucb = words("regret --ucb --runs 5 --horizon 50 --seed 3");
    let g = json(&ucb);
    assert_eq!(g["mean"].as_array().unwrap().len(), 50);
    assert_eq!(g["seed"], 3);
    assert_eq!(g, json(&ucb));
    let named = json(&words(
        "regret --learner ucb --runs 5 --horizon 50 --seed 3",
    ));
    assert_eq!(g, named, "--ucb is --learner ucb");
    assert_eq!(g["learner"]["name"], "ucb");

    let sb = json(&words(
        "regret --learner epsilon-greedy --epsilon 0.01 --protocol sutton-barto --runs 20 --horizon 50 --seed 3",
    ));
    assert_eq!(
        (
            sb["arms"].as_u64(),
            sb["noise"].as_f64(),
            sb["runs"].as_u64()
        ),
        (Some(10), Some(1.0), Some(20))
    );
    assert_eq!(sb["protocol"], "sutton-barto");
    assert_eq!(
        sb["learner"],
        json!({"name": "epsilon-greedy", "epsilon": 0.01, "epsilon_c": null})
    );
    let optimal = floats(&sb["optimal_action"]);
    assert_eq!(optimal.len(), 50);
    assert!(optimal
        .iter()
        .all(|&f| (0.0..=1.0).contains(&f) && (f * 20.0).fract() == 0.0));
    assert_eq!(floats(&sb["average_reward"]).len(), 50);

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
    let m = json(&words("mdp --env cliffwalking --alpha 0.5"));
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
    let s = json(&words(
        "mdp --env chain --alpha 1 --mode sampled --runs 3 --iterations 4",
    ));
    assert!(s["mean_average_reward"][3].is_f64());
    assert!(s["ci95"][3].is_f64());
    // Nothing the library reports is dropped on the way out.
    for key in ["rho", "divergence"] {
        assert!(!s["iterations"][0][key].is_null(), "{key}");
    }
    let t = json(&words(
        "mdp --env frozenlake --alpha 1 --epsilon 0.1 --iterations 3",
    ));
    assert_eq!(t["iterations"].as_array().unwrap().len(), 3);
    // A deterministic frozenlake reaches the goal with certainty: gain 1/6 (6 moves).
    let d = json(&words("mdp --env frozenlake --success 1 --alpha 1"));
    let opt = d["optimal_average_reward"].as_f64().unwrap();
    assert!((opt - 1.0 / 6.0).abs() < 1e-9, "{opt}");
}

/// Bad input to the bandit, regret and tabular commands: exit 2 and one
/// `error:` line that contains the fragment.
const BAD_INPUT: &str = include_str!("cases/bad_input.txt");

#[test]
fn bad_input_exits_2_with_one_error_line_naming_the_problem() {
    check_refused(BAD_INPUT);
}

/// `--help` exits 0 and prints the flags with their defaults.
const HELP: &str = include_str!("cases/help.txt");

#[test]
fn help_exits_0_and_shows_the_defaults() {
    check_printed(HELP);
}

/// Cheap function-approximation settings (few samples and iterations).
const FA_CHEAP: &[&str] = &["--samples", "200", "--iterations", "3"];

fn fa(task: &str, extra: &[&str]) -> Value {
    let mut args = vec!["fa", "--task", task];
    args.extend_from_slice(FA_CHEAP);
    args.extend_from_slice(extra);
    json(&args)
}

#[test]
fn env_prints_the_continuous_tasks() {
    let l = json(&["env", "--name", "lqr1"]);
    for (k, v) in json!({"A": [0.9], "B": [1.0], "Q": [1.0], "R": [0.1], "noise_cov": [0.01]})
        .as_object()
        .unwrap()
    {
        assert_eq!(&l[k], v, "{k}");
    }
    // Scalar DARE: P = Q + A²P − (ABP)²/(R + B²P), J* = −PW.
    let p = l["riccati"]["p"][0].as_f64().unwrap();
    let rhs = 1.0 + 0.81 * p - (0.9 * p).powi(2) / (0.1 + p);
    assert!((p - rhs).abs() < 1e-10, "{p} vs {rhs}");
    let j = l["riccati"]["optimal_average_reward"].as_f64().unwrap();
    assert!((j + 0.01 * p).abs() < 1e-12);
    let l2 = json(&["env", "--name", "lqr2"]);
    assert_eq!(l2["A"].as_array().unwrap().len(), 4);
    assert_eq!(l2["n"], 2);
    let p = json(&["env", "--name", "pendulum"]);
    for (k, v) in [
        ("g", 10.0),
        ("m", 1.0),
        ("l", 1.0),
        ("dt", 0.05),
        ("max_torque", 2.0),
        ("max_speed", 8.0),
    ] {
        assert_eq!(p[k].as_f64().unwrap(), v, "{k}");
    }
    // The tabular ones are unchanged.
    assert!(json(&["env", "--name", "chain"])["transitions"].is_array());
}

#[test]
fn fa_on_lqr_reports_certificates_and_a_rollout() {
    let r = fa("lqr1", &["--alpha", "0.5", "--runs", "2"]);
    assert_eq!(r["settings"]["alpha"], 0.5);
    assert_eq!(r["settings"]["samples"], 200);
    let its = r["iterations"].as_array().unwrap();
    assert_eq!(its.len(), 3);
    let j_star = r["optimal_average_reward"].as_f64().unwrap();
    assert!(j_star < 0.0);
    assert_eq!(r["optimal_gain"].as_array().unwrap().len(), 1);
    for it in its {
        for k in ["eta", "lambda", "divergence", "batch_average_reward"] {
            assert!(it[k].as_f64().unwrap().is_finite(), "{k}");
        }
        assert_eq!(it["actor"]["K"].as_array().unwrap().len(), 1);
        assert!(it["actor"]["Sigma"][0].as_f64().unwrap() > 0.0);
        // The optimum bounds every policy's exact average reward.
        if let Some(j) = it["exact_average_reward_mean"].as_f64() {
            assert!(j <= j_star + 1e-12, "{j} > J* = {j_star}");
        }
    }
    assert_eq!(r["summary"]["runs"], 2);
    assert_eq!(
        r["summary"]["batch_average_reward"]["mean"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    // The rollout replays: x' = 0.9x + u, reward −(x² + 0.1u²), from x = 1.
    let steps = r["rollout"]["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 200);
    let mut x = 1.0;
    for s in steps {
        let u = s["action"][0].as_f64().unwrap();
        assert!((s["state"][0].as_f64().unwrap() - x).abs() < 1e-12);
        let rw = -(x * x + 0.1 * u * u);
        assert!((s["reward"].as_f64().unwrap() - rw).abs() < 1e-12);
        x = 0.9 * x + u;
    }
}

#[test]
fn fa_pendulum_rollout_replays_in_the_published_dynamics() {
    let r = fa(
        "pendulum",
        &["--features", "20", "--runs", "1", "--seed", "3"],
    );
    assert_eq!(r["settings"]["features"], 20);
    assert_eq!(r["settings"]["seed"], 3);
    assert!(r["optimal_average_reward"].is_null());
    let steps = r["rollout"]["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 200);
    let (mut th, mut dot) = (std::f64::consts::PI, 0.0);
    for s in steps {
        assert!((s["state"][0].as_f64().unwrap() - th).abs() < 1e-9);
        assert!((s["state"][1].as_f64().unwrap() - dot).abs() < 1e-9);
        let u = s["action"][0].as_f64().unwrap().clamp(-2.0, 2.0);
        let n = (th + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let rw = -(n * n + 0.1 * dot * dot + 0.001 * u * u);
        assert!((s["reward"].as_f64().unwrap() - rw).abs() < 1e-9);
        dot = (dot + (15.0 * th.sin() + 3.0 * u) * 0.05).clamp(-8.0, 8.0);
        th += dot * 0.05;
    }
}

/// `--evaluate N` adds the Pendulum-v1 scores of the exported policy: N
/// starts in gymnasium's reset box, each return replayed here from the
/// printed `policy` alone, and the mean and std of the returns; without it
/// there is no `evaluation`, and the training is the same.
#[test]
fn fa_pendulum_evaluates_its_exported_policy_on_request() {
    let args = ["--features", "12", "--runs", "1", "--seed", "2"];
    let plain = fa("pendulum", &args);
    assert!(plain.get("evaluation").is_none());
    let mut more = args.to_vec();
    more.extend(["--evaluate", "4"]);
    let r = fa("pendulum", &more);
    assert_eq!(r["iterations"], plain["iterations"]);
    assert_eq!(r["policy"], plain["policy"]);
    let ev = &r["evaluation"];
    assert_eq!(ev["episodes"], 4);
    let p = &r["policy"];
    let nums = |v: &Value| floats(v);
    let (a, b) = (
        p["features"]["amplitude"].as_f64().unwrap(),
        nums(&p["features"]["offsets"]),
    );
    let (k, bias) = (nums(&p["mean"]["gain"][0]), nums(&p["mean"]["bias"])[0]);
    let w: Vec<Vec<f64>> = p["features"]["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(nums)
        .collect();
    assert_eq!((w.len(), b.len(), k.len()), (12, 12, 12));
    let act = |th: f64, dot: f64| -> f64 {
        let o = [th.cos(), th.sin(), dot];
        let phi =
            (0..12).map(|j| a * (w[j][0] * o[0] + w[j][1] * o[1] + w[j][2] * o[2] + b[j]).cos());
        (phi.zip(&k).map(|(f, k)| f * k).sum::<f64>() + bias).clamp(-2.0, 2.0)
    };
    let pi = std::f64::consts::PI;
    let mut returns = Vec::new();
    for (s, want) in ev["starts"]
        .as_array()
        .unwrap()
        .iter()
        .zip(nums(&ev["returns"]))
    {
        let (mut th, mut dot) = (s[0].as_f64().unwrap(), s[1].as_f64().unwrap());
        assert!((-pi..=pi).contains(&th) && (-1.0..=1.0).contains(&dot));
        let mut g = 0.0;
        for _ in 0..200 {
            let u = act(th, dot);
            let n = (th + pi).rem_euclid(2.0 * pi) - pi;
            g -= n * n + 0.1 * dot * dot + 0.001 * u * u;
            dot = (dot + (15.0 * th.sin() + 3.0 * u) * 0.05).clamp(-8.0, 8.0);
            th += dot * 0.05;
        }
        assert!((g - want).abs() < 1e-6 * want.abs(), "{g} vs {want}");
        returns.push(want);
    }
    let mean = returns.iter().sum::<f64>() / 4.0;
    let sd = (returns.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0).sqrt();
    assert!((ev["mean_return"].as_f64().unwrap() - mean).abs() < 1e-9 * mean.abs());
    assert!((ev["std_return"].as_f64().unwrap() - sd).abs() < 1e-9 * (1.0 + sd));
    assert!(fa("lqr1", &[]).get("policy").is_none());
}

#[test]
fn fa_temperatures_and_tabular_tasks() {
    let f = fa("chain", &["--alpha", "0", "--eta", "2"]);
    assert_eq!(f["settings"]["temperature"]["fixed"]["eta"], 2.0);
    assert_eq!(f["iterations"][0]["eta"], 2.0);
    assert!(f["iterations"][0]["actor"]["theta"].is_array());
    let s = fa("chain", &["--eta0", "4", "--decay", "0.5"]);
    assert_eq!(s["iterations"][1]["eta"], 2.0);
    // lqr1's trust region shrinks, ε_i = max(ε·0.95ⁱ, 0.01), unless told otherwise.
    for (extra, decay, floor) in [
        (&[][..], 0.95_f64, 0.01_f64),
        (&["--epsilon-min", "0.05"][..], 0.95, 0.05),
        (&["--decay", "1"][..], 1.0, 0.01),
    ] {
        let t = fa("lqr1", &[&["--epsilon", "0.05"][..], extra].concat());
        let tr = &t["settings"]["temperature"]["trust_region"];
        assert_eq!(tr["epsilon"], 0.05);
        assert_eq!(tr["decay"], decay);
        assert_eq!(tr["epsilon_min"], floor);
        for (i, it) in t["iterations"].as_array().unwrap().iter().enumerate() {
            let bound = (0.05 * decay.powi(i as i32)).max(floor);
            assert!((it["epsilon"].as_f64().unwrap() - bound).abs() <= 1e-12 * bound);
            if it["policy_updated"] == true {
                assert!(it["divergence"].as_f64().unwrap() <= bound * (1.0 + 1e-6));
            }
        }
    }
    let d = fa("lqr1", &["--epsilon-min", "0.02"]);
    assert_eq!(
        d["settings"]["temperature"]["trust_region"]["epsilon_min"],
        0.02
    );
}

/// Bad input to the function-approximation commands, as [`BAD_INPUT`].
const FA_BAD_INPUT: &str = include_str!("cases/fa_bad_input.txt");

#[test]
fn fa_bad_input_exits_2_with_one_error_line_naming_the_problem() {
    check_refused(FA_BAD_INPUT);
}

#[test]
fn outputs_are_identical_for_one_and_two_threads() {
    for line in [
        "fa --task lqr1 --samples 200 --iterations 2 --runs 3",
        "regret --alpha 1 --arms 5 --horizon 50 --runs 7 --seed 3",
        "mdp --env chain --alpha 0.5 --mode sampled --iterations 3 --samples 200 --runs 3",
    ] {
        let args = words(line);
        let run = |t: &str| {
            let mut a = args.clone();
            a.extend_from_slice(&["--threads", t]);
            let (code, out, err) = eppo(&a);
            assert_eq!(code, 0, "{a:?}: {err}");
            out
        };
        assert_eq!(run("1"), run("2"), "{args:?}");
    }
}

#[test]
fn three_shards_make_the_unsharded_sweep() {
    let (dir, grid) = temp_file(
        "sweep",
        "grid.json",
        r#"{"alphas": [0.0, 1.0], "seeds": [1, 2],
            "regret": {"protocol": {"arms": 4, "horizon": 40, "runs": 3},
                       "schedules": [{"eta0": 1.0, "decay": 0.9}], "ucb": true},
            "policy_iteration": {"envs": ["chain"], "modes": ["exact"],
                       "temperatures": [{"schedule": {"eta0": 1.0, "decay": 1.0}}],
                       "iterations": 2, "runs": 1}}"#,
    );
    let g = grid.to_str().unwrap();
    let lines = |shard: &str, threads: &str| -> Vec<String> {
        let (code, out, err) =
            eppo(&["sweep", "--grid", g, "--shard", shard, "--threads", threads]);
        assert_eq!(code, 0, "{shard}: {err}");
        out.lines().map(str::to_owned).collect()
    };
    let whole = lines("0/1", "2");
    assert_eq!(whole.len(), 4 + 2 + 4);
    let mut union: Vec<String> = ["0/3", "1/3", "2/3"]
        .iter()
        .flat_map(|s| lines(s, "1"))
        .collect();
    union.sort_by_key(|l| serde_json::from_str::<Value>(l).unwrap()["cell"].as_u64());
    assert_eq!(union, whole);
    for bad in [
        &["sweep", "--grid", g, "--shard", "3/3"][..],
        &["sweep", "--grid", "/nonexistent/grid.json"],
    ] {
        let (code, _, err) = eppo(bad);
        assert_eq!(code, 2, "{bad:?}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_refuses_a_grid_whose_cell_count_overflows() {
    // 7.4e6 α × 1e6 seeds × 2.5e6 schedules ≥ 2⁶⁴ cells, plus 1e6 UCB1 cells:
    // a count that wrapped would come out as 1e6 − 1, under the limit.
    let list = |entry: &str, n: usize| format!("[{}]", &entry.repeat(n)[1..]);
    let grid = format!(
        r#"{{"alphas": {}, "seeds": {}, "regret": {{"ucb": true, "schedules": {}}}}}"#,
        list(",0", 7_400_000),
        list(",0", 1_000_000),
        list(",[1,1]", 2_500_000)
    );
    let e = refused_grid("sweep-overflow", &grid);
    assert!(
        e.contains("cells = 18446744073709552000 is not allowed")
            && e.contains("1000000 grid cells"),
        "{e}"
    );
}

#[test]
fn sweep_refuses_a_protocol_with_an_unknown_field() {
    let e = refused_grid(
        "sweep-horizn",
        r#"{"alphas": [1], "seeds": [0],
            "regret": {"protocol": {"horizn": 10}, "schedules": [{"eta0": 1, "decay": 1}]}}"#,
    );
    assert!(e.contains("unknown field `horizn`"), "{e}");
}

/// The error line of `eppo sweep` on a grid file holding `grid` (in a fresh
/// folder `name`, removed after).
fn refused_grid(name: &str, grid: &str) -> String {
    let (dir, path) = temp_file(name, "grid.json", grid);
    let e = refused_capped(&["sweep", "--grid", path.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).unwrap();
    e
}

#[test]
fn sweep_refuses_a_grid_file_larger_than_the_cap() {
    let dir = temp_dir("sweep-size");
    let over = dir.join("over.json");
    // Sparse: a file one byte over the cap that takes no disk space.
    std::fs::File::create(&over)
        .unwrap()
        .set_len(MAX_GRID_BYTES + 1)
        .unwrap();
    for path in [over.to_str().unwrap(), "/dev/zero"] {
        let e = refused_capped(&["sweep", "--grid", path]);
        assert!(
            e.contains(&format!("the grid {path} is larger than 64 MiB"))
                && e.contains("split its axes over several grids"),
            "{e}"
        );
    }
    // A grid of exactly the cap is read.
    let at = dir.join("at.json");
    let grid = r#"{"alphas": [1], "seeds": [0], "regret": {"protocol": {"arms": 2, "horizon": 2, "runs": 1}, "schedules": [{"eta0": 1, "decay": 1}]}}"#;
    let padded = grid.to_owned() + &" ".repeat(MAX_GRID_BYTES as usize - grid.len());
    std::fs::write(&at, padded).unwrap();
    let (code, out, err) = eppo_capped(&["sweep", "--grid", at.to_str().unwrap()]);
    assert_eq!((code, out.lines().count()), (0, 1), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn error_lines_escape_control_characters_and_bidirectional_overrides() {
    let (dir, path) = temp_file(
        "sweep-escape",
        "grid\u{202e}.json",
        r#"{"alphas": [1], "seeds": [0], "\u001b[31m\u202e": 1}"#,
    );
    for (args, shown) in [
        (
            vec!["env", "--name", "\u{1b}[31mchain\u{202e}"],
            "\\u{1b}[31mchain\\u{202e}",
        ),
        (
            vec!["sweep", "--grid", path.to_str().unwrap()],
            "grid\\u{202e}.json",
        ),
        (
            vec!["sweep", "--grid", path.to_str().unwrap()],
            "`\\u{1b}[31m\\u{202e}`",
        ),
        (
            vec!["sweep", "--grid", "g", "--shard", "\u{2066}1/2"],
            "'\\u{2066}1/2'",
        ),
        (vec!["regret", "--ucb", "--runs", "\u{1b}[2J"], "\\u{1b}[2J"),
    ] {
        let e = refused_capped(&args);
        assert!(e.contains(shown), "{args:?}: {e}");
        assert!(
            !e.contains(['\u{1b}', '\u{202e}', '\u{2066}']),
            "{args:?}: {e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn error_lines_print_long_numbers_with_an_exponent() {
    let divergence = |p| ["divergence", "--alpha", "1", "--p", p, "--q", "0.5,0.5"];
    for (args, shown) in [
        (
            [
                "bandit-step",
                "--alpha",
                "1",
                "--eta",
                "1e308",
                "--q",
                "1,2",
            ],
            "eta = 1e308 is not allowed",
        ),
        (divergence("1,-1.5e-300"), "entry 1 is -1.5e-300 < 0"),
        (divergence("1e308,-1e308"), "entry 1 is -1e308 < 0"),
    ] {
        let e = refused_capped(&args);
        assert!(e.contains(shown) && e.len() < 200, "{args:?}: {e}");
    }
}
