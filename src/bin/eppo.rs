//! `eppo`: the solver from the command line. Each subcommand prints one JSON
//! object on stdout; bad input exits with code 2 and one `error: …` line.

use eppo::envs::EnvName;
use eppo::policy_iteration::{self, Mode, Temperature};
use eppo::{bandit, divergence, regret};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::io::Write;
use std::process::ExitCode;

/// One option: flag, value name ("" for a switch), default ("" for none), help.
type Opt = (&'static str, &'static str, &'static str, &'static str);

struct Command {
    name: &'static str,
    about: &'static str,
    opts: &'static [Opt],
    run: fn(&Args) -> Result<Value, String>,
}

const COMMANDS: &[Command] = &[
    Command {
        name: "divergence",
        about: "D_alpha(p||q) between two distributions",
        opts: &[
            ("--alpha", "A", "", "the divergence's alpha"),
            ("--p", "P", "", "comma-separated distribution p"),
            ("--q", "Q", "", "comma-separated distribution q"),
        ],
        run: cmd_divergence,
    },
    Command {
        name: "bandit-step",
        about: "one bandit policy improvement step",
        opts: &[
            ("--alpha", "A", "", "the divergence's alpha"),
            ("--eta", "E", "", "temperature eta > 0"),
            ("--q", "Q", "", "comma-separated arm values"),
            ("--pi0", "P", "uniform", "comma-separated current policy"),
        ],
        run: cmd_bandit_step,
    },
    Command {
        name: "bandit-run",
        about: "N improvement steps with fixed values; prints [pi_0 .. pi_N]",
        opts: &[
            ("--alpha", "A", "", "the divergence's alpha"),
            ("--eta", "E", "", "temperature eta > 0"),
            ("--q", "Q", "", "comma-separated arm values"),
            ("--iterations", "N", "", "number of steps"),
            ("--pi0", "P", "uniform", "comma-separated initial policy"),
        ],
        run: cmd_bandit_run,
    },
    Command {
        name: "regret",
        about: "mean pseudo-regret C_1..C_T over runs with a 95% band (paper Fig. 2)",
        opts: &[
            ("--alpha", "A", "", "alpha of the learner (or --ucb)"),
            ("--ucb", "", "", "run UCB1 instead"),
            ("--arms", "K", "20", "number of arms"),
            ("--horizon", "T", "1000", "steps per run"),
            ("--runs", "R", "400", "independent runs"),
            ("--update-every", "M", "20", "steps between policy updates"),
            ("--eta0", "E", "1", "initial temperature"),
            ("--decay", "D", "0.8", "eta multiplier after each update"),
            ("--noise", "S", "0.5", "reward standard deviation"),
            ("--seed", "S", "random", "seed (printed back)"),
        ],
        run: cmd_regret,
    },
    Command {
        name: "env",
        about: "an environment's transition table",
        opts: &[("--name", "NAME", "", "chain, cliffwalking or frozenlake")],
        run: cmd_env,
    },
    Command {
        name: "mdp",
        about: "entropic proximal policy iteration on an environment (paper Fig. 4)",
        opts: &[
            ("--env", "NAME", "", "chain, cliffwalking or frozenlake"),
            ("--alpha", "A", "", "the divergence's alpha"),
            ("--mode", "MODE", "exact", "exact or sampled"),
            (
                "--eta0",
                "E",
                "preset",
                "initial temperature of eta_i = eta0 * decay^i",
            ),
            ("--decay", "D", "preset", "temperature decay (1: fixed eta)"),
            (
                "--epsilon",
                "EPS",
                "",
                "trust region D(rho||rho0) <= EPS instead of a schedule",
            ),
            ("--iterations", "N", "preset", "policy iterations"),
            (
                "--samples",
                "N",
                "preset",
                "transitions per iteration (sampled mode)",
            ),
            (
                "--runs",
                "R",
                "1",
                "independent runs (mean and 95% band when > 1)",
            ),
            ("--seed", "S", "0", "seed of the sampled mode"),
            (
                "--fit",
                "FIT",
                "proximal",
                "sampled-mode policy fit: proximal or ml",
            ),
        ],
        run: cmd_mdp,
    },
    Command {
        name: "figures",
        about: "the paper's figures as SVG files (Figs. 1-4, A1)",
        opts: &[
            (
                "--out",
                "DIR",
                "",
                "folder to write into (created if missing)",
            ),
            (
                "--quick",
                "",
                "",
                "40 regret runs and 3 policy-iteration runs instead of 400 and 10",
            ),
            ("--seed", "S", "1", "seed of arms, rewards and samples"),
        ],
        run: cmd_figures,
    },
];

/// Parsed options of one subcommand.
struct Args {
    values: HashMap<&'static str, String>,
}

impl Args {
    fn parse(cmd: &Command, argv: &[String]) -> Result<Args, String> {
        let mut values = HashMap::new();
        let mut i = 0;
        while i < argv.len() {
            let flag = argv[i].as_str();
            let opt = cmd
                .opts
                .iter()
                .find(|o| o.0 == flag)
                .ok_or_else(|| format!("unknown option '{flag}' for 'eppo {}'", cmd.name))?;
            let value = if opt.1.is_empty() {
                String::new()
            } else {
                i += 1;
                argv.get(i)
                    .cloned()
                    .ok_or_else(|| format!("{flag} needs a value {}", opt.1))?
            };
            if values.insert(opt.0, value).is_some() {
                return Err(format!("{flag} given twice"));
            }
            i += 1;
        }
        Ok(Args { values })
    }

    fn has(&self, flag: &str) -> bool {
        self.values.contains_key(flag)
    }

    fn raw(&self, flag: &'static str) -> Result<&str, String> {
        self.values
            .get(flag)
            .map(String::as_str)
            .ok_or_else(|| format!("{flag} is required"))
    }

    fn f64(&self, flag: &'static str) -> Result<f64, String> {
        let s = self.raw(flag)?;
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("{flag}: expected a number, got '{s}'"))
    }

    fn f64_or(&self, flag: &'static str, default: f64) -> Result<f64, String> {
        if self.has(flag) {
            self.f64(flag)
        } else {
            Ok(default)
        }
    }

    fn uint_or(&self, flag: &'static str, default: u64) -> Result<u64, String> {
        if !self.has(flag) {
            return Ok(default);
        }
        let s = self.raw(flag)?;
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("{flag}: expected a non-negative integer, got '{s}'"))
    }

    fn usize_or(&self, flag: &'static str, default: usize) -> Result<usize, String> {
        let v = self.uint_or(flag, default as u64)?;
        usize::try_from(v).map_err(|_| format!("{flag}: {v} is too large"))
    }

    fn list(&self, flag: &'static str) -> Result<Vec<f64>, String> {
        let s = self.raw(flag)?;
        s.split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("{flag}: expected comma-separated numbers, got '{x}'"))
            })
            .collect()
    }

    fn list_opt(&self, flag: &'static str) -> Result<Option<Vec<f64>>, String> {
        if self.has(flag) {
            self.list(flag).map(Some)
        } else {
            Ok(None)
        }
    }
}

fn cmd_divergence(a: &Args) -> Result<Value, String> {
    let alpha = a.f64("--alpha")?;
    let d = divergence::divergence(alpha, &a.list("--p")?, &a.list("--q")?)
        .map_err(|e| e.to_string())?;
    Ok(json!({ "alpha": alpha, "value": d }))
}

fn cmd_bandit_step(a: &Args) -> Result<Value, String> {
    let q = a.list("--q")?;
    let pi0 = a
        .list_opt("--pi0")?
        .unwrap_or_else(|| bandit::uniform(q.len()));
    let u =
        bandit::improve(&pi0, &q, a.f64("--alpha")?, a.f64("--eta")?).map_err(|e| e.to_string())?;
    Ok(json!({ "policy": u.policy, "lambda": u.lambda }))
}

fn cmd_bandit_run(a: &Args) -> Result<Value, String> {
    let q = a.list("--q")?;
    let pi0 = a.list_opt("--pi0")?;
    a.raw("--iterations")?;
    let n = a.usize_or("--iterations", 0)?;
    let t = bandit::iterate(pi0.as_deref(), &q, a.f64("--alpha")?, a.f64("--eta")?, n)
        .map_err(|e| e.to_string())?;
    Ok(json!({ "policies": t.policies }))
}

fn cmd_regret(a: &Args) -> Result<Value, String> {
    let learner = match (a.has("--alpha"), a.has("--ucb")) {
        (true, false) => regret::Learner::Alpha(a.f64("--alpha")?),
        (false, true) => regret::Learner::Ucb,
        _ => return Err("give exactly one of --alpha A and --ucb".into()),
    };
    let d = regret::Config::default();
    let seed = a.uint_or("--seed", eppo::sampling::os_seed())?;
    let cfg = regret::Config {
        arms: a.usize_or("--arms", d.arms)?,
        horizon: a.usize_or("--horizon", d.horizon)?,
        runs: a.usize_or("--runs", d.runs)?,
        update_every: a.usize_or("--update-every", d.update_every)?,
        eta0: a.f64_or("--eta0", d.eta0)?,
        decay: a.f64_or("--decay", d.decay)?,
        noise: a.f64_or("--noise", d.noise)?,
        seed,
    };
    let c = regret::regret(&cfg, learner).map_err(|e| e.to_string())?;
    Ok(json!({ "seed": seed, "mean": c.mean, "ci95": c.ci95 }))
}

fn cmd_env(a: &Args) -> Result<Value, String> {
    let name = EnvName::parse(a.raw("--name")?).map_err(|e| e.to_string())?;
    let m = name.build();
    Ok(json!({
        "name": name.as_str(),
        "states": m.states(),
        "actions": m.actions(),
        "start": m.start(),
        "transitions": m.transitions(),
    }))
}

/// Rows of a flat `S × A` table.
fn rows(flat: &[f64], actions: usize) -> Vec<&[f64]> {
    flat.chunks(actions).collect()
}

fn cmd_mdp(a: &Args) -> Result<Value, String> {
    let name = EnvName::parse(a.raw("--env")?).map_err(|e| e.to_string())?;
    let preset = name.preset();
    let mdp = name.build();
    let mode = match a.values.get("--mode").map_or("exact", String::as_str) {
        "exact" => Mode::Exact,
        "sampled" => Mode::Sampled {
            samples: a.usize_or("--samples", preset.samples)?,
        },
        other => return Err(format!("--mode: expected exact or sampled, got '{other}'")),
    };
    let temperature = if a.has("--epsilon") {
        if a.has("--eta0") || a.has("--decay") {
            return Err("give either --epsilon or --eta0/--decay, not both".into());
        }
        Temperature::TrustRegion {
            epsilon: a.f64("--epsilon")?,
        }
    } else {
        Temperature::Schedule {
            eta0: a.f64_or("--eta0", preset.eta0)?,
            decay: a.f64_or("--decay", preset.decay)?,
        }
    };
    let cfg = policy_iteration::Config {
        alpha: a.f64("--alpha")?,
        temperature,
        mode,
        seed: a.uint_or("--seed", 0)?,
        fit: match a.values.get("--fit").map_or("proximal", String::as_str) {
            "proximal" => policy_iteration::Fit::Proximal,
            "ml" => policy_iteration::Fit::Ml,
            other => return Err(format!("--fit: expected proximal or ml, got '{other}'")),
        },
    };
    let iterations = a.usize_or("--iterations", preset.iterations)?;
    let runs = a.usize_or("--runs", 1)?;
    let optimum = mdp.optimal().map_err(|e| e.to_string())?;
    let out = policy_iteration::run(&mdp, cfg, iterations, runs).map_err(|e| e.to_string())?;
    let k = mdp.actions();
    let iters: Vec<Value> = out
        .first
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let mut v = json!({
                "eta": it.eta,
                "lambda": it.lambda,
                "values": it.values,
                "policy": rows(&it.policy, k),
                "average_reward": it.average_reward,
                "newton_steps": it.newton_steps,
                "flow_residual": it.flow_residual,
                "normalization_residual": it.normalization_residual,
                "converged": it.converged,
                "termination": it.termination,
                "applied": it.applied,
            });
            if runs > 1 {
                v["mean_average_reward"] = json!(out.mean_average_reward[i]);
                v["ci95"] = json!(out.ci95[i]);
            }
            v
        })
        .collect();
    Ok(json!({
        "optimal_average_reward": optimum.gain,
        "initial_policy": rows(&mdp.uniform_policy(), k),
        "iterations": iters,
    }))
}

#[cfg(target_arch = "wasm32")]
fn cmd_figures(_: &Args) -> Result<Value, String> {
    Err("figures are drawn by the native build only".into())
}

#[cfg(not(target_arch = "wasm32"))]
fn cmd_figures(a: &Args) -> Result<Value, String> {
    let dir = std::path::PathBuf::from(a.raw("--out")?);
    let figs = eppo::figures::compute(a.has("--quick"), a.uint_or("--seed", 1)?)
        .map_err(|e| e.to_string())?;
    let files = eppo::figures::write(&figs, &dir).map_err(|e| e.to_string())?;
    Ok(json!({
        "files": files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "regret_runs": figs.runs.0,
        "policy_iteration_runs": figs.runs.1,
    }))
}

fn help(cmd: &Command) -> String {
    let mut s = format!("eppo {} — {}\n\nOptions:\n", cmd.name, cmd.about);
    for (flag, value, default, text) in cmd.opts {
        let left = format!("{flag} {value}");
        let def = if default.is_empty() {
            String::new()
        } else {
            format!(" [default: {default}]")
        };
        s.push_str(&format!("  {left:<18} {text}{def}\n"));
    }
    s.push_str("  --help             this text\n");
    s
}

fn top_help() -> String {
    let mut s = String::from(
        "eppo — entropic proximal policy optimization with alpha-divergences\n\n\
         Usage: eppo <command> [options]; each command prints one JSON object.\n\nCommands:\n",
    );
    for c in COMMANDS {
        s.push_str(&format!("  {:<14} {}\n", c.name, c.about));
    }
    s.push_str("\n'eppo <command> --help' lists a command's options and defaults.\n");
    s
}

/// Prints to stdout, ignoring a closed pipe.
fn emit(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}");
}

fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|_| {
        eprintln!("error: internal error (a bug in eppo)")
    }));
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = argv.first() else {
        emit(&top_help());
        return fail("no command given");
    };
    if name == "--help" || name == "-h" || name == "help" {
        emit(&top_help());
        return ExitCode::SUCCESS;
    }
    let Some(cmd) = COMMANDS.iter().find(|c| c.name == name) else {
        return fail(&format!("unknown command '{name}'; try 'eppo --help'"));
    };
    let rest = &argv[1..];
    if rest.iter().any(|a| a == "--help" || a == "-h") {
        emit(&help(cmd));
        return ExitCode::SUCCESS;
    }
    match Args::parse(cmd, rest).and_then(|a| (cmd.run)(&a)) {
        Ok(v) => {
            emit(&v.to_string());
            ExitCode::SUCCESS
        }
        Err(msg) => fail(&msg),
    }
}
