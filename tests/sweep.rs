//! Grid sweeps: a fixed expansion order, shards whose union is the whole
//! output, and clear errors for bad shard strings.

use eppo::bandit::regret::Regret;
use eppo::core::parallel::Execution;
use eppo::experiment::sweep::{run_lines, Grid, Shard};
use wasm_bindgen_test::wasm_bindgen_test;

fn grid() -> Grid {
    serde_json::from_str(
        r#"{
          "alphas": [-1.0, 0.5],
          "seeds": [1, 2],
          "regret": {
            "protocol": {"arms": 5, "horizon": 60, "runs": 6},
            "schedules": [{"eta0": 1.0, "decay": 0.8}, {"eta0": 0.5, "decay": 1.0}],
            "ucb": true
          },
          "policy_iteration": {
            "envs": ["chain"],
            "modes": ["exact"],
            "temperatures": [{"schedule": {"eta0": 1.0, "decay": 1.0}}],
            "iterations": 3,
            "runs": 1
          }
        }"#,
    )
    .unwrap()
}

fn lines(g: &Grid, shard: Shard, threads: usize) -> Vec<String> {
    let mut out = Vec::new();
    run_lines(g, shard, threads, |l| {
        out.push(l.to_owned());
        Ok(())
    })
    .unwrap();
    out
}

#[wasm_bindgen_test(unsupported = test)]
fn the_grid_expands_in_its_documented_order() {
    let cells = grid().cells().unwrap();
    // 2 seeds × 2 schedules × 2 α, 2 UCB1, 1 env × 1 mode × 1 temperature × 2 seeds × 2 α.
    assert_eq!(cells.len(), 8 + 2 + 4);
    let first = serde_json::to_value(&cells[0]).unwrap();
    assert_eq!(first["kind"], "regret");
    assert_eq!(first["alpha"], -1.0);
    assert_eq!(first["config"]["seed"], 1);
    let second = serde_json::to_value(&cells[1]).unwrap();
    assert_eq!(second["alpha"], 0.5);
    assert_eq!(
        serde_json::to_value(&cells[8]).unwrap()["alpha"],
        serde_json::Value::Null
    );
    assert_eq!(
        serde_json::to_value(&cells[10]).unwrap()["kind"],
        "policy_iteration"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn three_shards_together_are_the_unsharded_output_line_for_line() {
    let g = grid();
    let all = lines(&g, Shard::ALL, 1);
    assert_eq!(all.len(), 14);
    let mut union = Vec::new();
    for index in 0..3 {
        let shard: Shard = format!("{index}/3").parse().unwrap();
        let part = lines(&g, shard, 2);
        // Shard i holds the cells k ≡ i (mod 3).
        for l in &part {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert_eq!(v["cell"].as_u64().unwrap() % 3, index as u64);
            assert_eq!(v["of"], 14);
        }
        union.extend(part);
    }
    let mut sorted_all = all.clone();
    sorted_all.sort();
    union.sort();
    assert_eq!(union, sorted_all);
}

#[wasm_bindgen_test(unsupported = test)]
fn a_regret_line_holds_the_same_curve_as_a_direct_run() {
    let g = grid();
    let first = lines(&g, "0/14".parse().unwrap(), 1);
    let v: serde_json::Value = serde_json::from_str(&first[0]).unwrap();
    let cfg = Regret {
        alpha: Some(-1.0),
        arms: Some(5),
        horizon: 60,
        runs: Some(6),
        seed: 1,
        ..Regret::default()
    };
    let direct = cfg.run(&mut Execution::new()).unwrap().curve;
    assert_eq!(v["cell"], 0);
    // The line's text holds the curve's shortest round-trip decimals (serde_json's
    // default parser may miss the last bit, so compare the text, not parsed floats).
    let text = format!("\"mean\":{}", serde_json::to_string(&direct.mean).unwrap());
    assert!(first[0].contains(&text));
    // Policy-iteration lines carry the optimum and any unconverged iteration.
    let pi: serde_json::Value =
        serde_json::from_str(&lines(&g, "10/14".parse().unwrap(), 1)[0]).unwrap();
    assert!(pi["result"]["optimal_average_reward"].is_f64());
    assert_eq!(
        pi["result"]["mean_average_reward"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert!(pi["result"]["first_run_unconverged"].is_array());
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_shards_are_refused_with_the_reason() {
    for (s, why) in [
        ("0/0", "count 0"),
        ("3/2", "index 3 ≥ count 2"),
        ("2/2", "numbered 0 to 1"),
        ("junk", "not of the form i/n"),
        ("a/3", "index 'a'"),
        ("1/-3", "count '-3'"),
        ("", "not of the form"),
    ] {
        let e = s.parse::<Shard>().unwrap_err().to_string();
        assert!(e.contains(why), "{s}: {e}");
    }
    assert_eq!(
        "1/3".parse::<Shard>().unwrap(),
        Shard { index: 1, count: 3 }
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn bad_grids_are_refused_before_any_cell_runs() {
    let mut g = grid();
    g.alphas.push(f64::NAN);
    assert!(run_lines(&g, Shard::ALL, 1, |_| Ok(())).is_err());
    let mut g = grid();
    g.seeds.clear();
    let e = run_lines(&g, Shard::ALL, 1, |_| Ok(())).unwrap_err();
    assert!(e.to_string().contains("grid cells"), "{e}");
    let mut g = grid();
    g.regret.as_mut().unwrap().protocol.runs = Some(0);
    assert!(run_lines(&g, Shard::ALL, 1, |_| Ok(())).is_err());
    assert!(serde_json::from_str::<Grid>(r#"{"alphas": [1], "seeds": [0], "typo": 1}"#).is_err());
    let failing = run_lines(&grid(), Shard::ALL, 1, |_| {
        Err(std::io::Error::other("disk full"))
    });
    assert!(failing.unwrap_err().to_string().contains("disk full"));
}

#[wasm_bindgen_test(unsupported = test)]
fn a_grid_whose_cell_count_overflows_is_refused_before_any_cell_is_made() {
    // 6.1e6 α × 1e6 seeds × 3.1e6 schedules ≥ 2⁶⁴ cells; with the 1e6 UCB1
    // cells a wrapping count would be 1e6 − 1, under the limit.
    let mut g = grid();
    g.alphas = vec![0.0; 6_100_000];
    g.seeds = vec![0; 1_000_000];
    let r = g.regret.as_mut().unwrap();
    r.schedules = vec![r.schedules[0]; 3_100_000];
    for e in [g.cells().unwrap_err(), g.check().unwrap_err()] {
        assert!(e.to_string().contains("grid cells"), "{e}");
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn unknown_fields_are_refused_at_every_depth_of_the_grid() {
    let sched = r#"{"schedule": {"eta0": 1, "decay": 1}}"#;
    let pi = |modes: &str, rest: &str| {
        format!(
            r#""policy_iteration": {{"envs": ["chain"], "modes": {modes}, "iterations": 1, "runs": 1, {rest}}}"#
        )
    };
    for (field, axes) in [
        ("typo", r#""typo": 1"#.to_owned()),
        (
            "horizn",
            r#""regret": {"protocol": {"horizn": 10}, "schedules": []}"#.to_owned(),
        ),
        (
            "typo",
            r#""regret": {"schedules": [], "typo": 1}"#.to_owned(),
        ),
        (
            "typo",
            r#""regret": {"schedules": [{"eta0": 1, "decay": 1, "typo": 1}]}"#.to_owned(),
        ),
        (
            "typo",
            pi(
                r#"["exact"]"#,
                &format!(r#""temperatures": [{sched}], "typo": 1"#),
            ),
        ),
        (
            "typo",
            pi(
                r#"["exact"]"#,
                r#""temperatures": [{"schedule": {"eta0": 1, "decay": 1, "typo": 1}}]"#,
            ),
        ),
        (
            "typo",
            pi(
                r#"["exact"]"#,
                r#""temperatures": [{"trust_region": {"epsilon": 0.1, "typo": 1}}]"#,
            ),
        ),
        (
            "typo",
            pi(
                r#"[{"sampled": {"samples": 100, "typo": 1}}]"#,
                &format!(r#""temperatures": [{sched}]"#),
            ),
        ),
        (
            "typo",
            pi(
                r#"["exact"]"#,
                &format!(r#""temperatures": [{sched}], "fits": ["typo"]"#),
            ),
        ),
        (
            "typo",
            pi(r#"["typo"]"#, &format!(r#""temperatures": [{sched}]"#)),
        ),
    ] {
        let grid = format!(r#"{{"alphas": [1], "seeds": [0], {axes}}}"#);
        let e = serde_json::from_str::<Grid>(&grid).unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")), "{grid}: {e}");
    }
    // An unknown environment too.
    let grid = r#"{"alphas": [1], "seeds": [0], "policy_iteration": {"envs": ["typo"], "modes": ["exact"],
        "temperatures": [{"schedule": {"eta0": 1, "decay": 1}}], "iterations": 1, "runs": 1}}"#;
    let e = serde_json::from_str::<Grid>(grid).unwrap_err().to_string();
    assert!(e.contains("`typo`"), "{e}");
}

#[wasm_bindgen_test(unsupported = test)]
fn a_protocol_takes_the_defaults_of_the_fields_it_leaves_out() {
    let g: Grid = serde_json::from_str(
        r#"{"alphas": [1], "seeds": [0], "regret": {"protocol": {"arms": 5}, "schedules": []}}"#,
    )
    .unwrap();
    let protocol = g.regret.unwrap().protocol;
    assert_eq!(
        protocol,
        Regret {
            arms: Some(5),
            ..Regret::default()
        }
    );
    let g: Grid =
        serde_json::from_str(r#"{"alphas": [1], "seeds": [0], "regret": {"schedules": []}}"#)
            .unwrap();
    assert_eq!(g.regret.unwrap().protocol, Regret::default());
}

#[wasm_bindgen_test(unsupported = test)]
fn the_baselines_follow_ucb1_once_per_seed_each_with_its_own_options() {
    let g: Grid = serde_json::from_str(
        r#"{"alphas": [0.5], "seeds": [1, 2],
            "regret": {"protocol": {"protocol": "sutton-barto", "runs": 4, "horizon": 30, "epsilon": 0.05},
                       "schedules": [{"eta0": 1.0, "decay": 0.8}], "ucb": true,
                       "learners": ["thompson", "epsilon-greedy"]}}"#,
    )
    .unwrap();
    g.check().unwrap();
    let cells: Vec<serde_json::Value> = g
        .cells()
        .unwrap()
        .iter()
        .map(|c| serde_json::to_value(c).unwrap())
        .collect();
    let learners: Vec<&str> = cells
        .iter()
        .map(|c| c["learner"].as_str().unwrap())
        .collect();
    assert_eq!(
        learners,
        [
            "alpha",
            "alpha",
            "ucb",
            "ucb",
            "thompson",
            "thompson",
            "epsilon-greedy",
            "epsilon-greedy"
        ]
    );
    // The protocol's ε is ε-greedy's; the others leave it out.
    assert!(cells[4]["config"]["epsilon"].is_null());
    assert_eq!(cells[6]["config"]["epsilon"], 0.05);
    assert_eq!(cells[7]["config"]["seed"], 2);
    let out = lines(&g, "6/8".parse().unwrap(), 1);
    let line: serde_json::Value = serde_json::from_str(&out[0]).unwrap();
    assert_eq!(
        line["result"]["optimal_action"].as_array().unwrap().len(),
        30
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn a_grid_lists_each_baseline_once_and_never_the_alpha_learner() {
    let grid = |learners: &str, ucb: bool| {
        let text = format!(
            r#"{{"alphas": [1], "seeds": [0], "regret": {{"schedules": [], "ucb": {ucb}, "learners": {learners}}}}}"#
        );
        let g: Grid = serde_json::from_str(&text).unwrap();
        g.check().map_err(|e| e.to_string())
    };
    assert!(grid(r#"["thompson", "softmax"]"#, true).is_ok());
    for (learners, ucb, why) in [
        (r#"["thompson", "thompson"]"#, false, "each learner once"),
        (r#"["ucb"]"#, true, "each learner once"),
        (r#"["alpha"]"#, false, "swept by alphas"),
    ] {
        let e = grid(learners, ucb).unwrap_err();
        assert!(e.contains("regret.learners") && e.contains(why), "{e}");
    }
}
