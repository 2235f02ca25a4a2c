//! `eppo`: the solver from the command line. Each subcommand is a settings
//! struct of `eppo::experiment` (clap derive) and prints, as one JSON object,
//! what the library's result type serialises to: the same object the wasm
//! boundary hands the page. Bad input exits with code 2 and one `error: …` line.

use eppo_cli::figures;

use clap::{Parser, Subcommand};
use eppo::approx::TaskName;
use eppo::core::error::printable;
use eppo::core::parallel::Execution;
use eppo::experiment::sweep::{Grid, Shard, MAX_GRID_BYTES};
use eppo::experiment::{
    BanditRun, BanditStep, Divergence, FunctionApproximation, PolicyIteration, Regret, TaskView,
};
use eppo::tabular::envs::EnvName;
use serde::Serialize;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// eppo — entropic proximal policy optimization with alpha-divergences.
/// Each command prints one JSON object; 'eppo <command> --help' lists its options.
#[derive(Parser)]
#[command(name = "eppo")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// D_alpha(p||q) between two distributions
    Divergence(Divergence),
    /// One bandit policy improvement step
    BanditStep(BanditStep),
    /// N improvement steps with fixed values; prints [pi_0 .. pi_N]
    BanditRun(BanditRun),
    /// Mean pseudo-regret C_1..C_T over runs with a 95% band (paper Fig. 2)
    // Not named `Regret`: clap's argument group of the flattened struct is.
    #[command(name = "regret")]
    RegretRuns {
        #[command(flatten)]
        settings: Regret,
        /// Threads for the runs (0: all cores); the output is the same for any count
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: usize,
    },
    /// A task: a tabular environment's transition table, LQR's matrices, the pendulum's constants
    Env {
        /// chain, cliffwalking, frozenlake, lqr1, lqr2 or pendulum
        #[arg(long, value_parser = parse_env)]
        name: EnvArg,
    },
    /// Entropic proximal policy iteration on an environment (paper Fig. 4)
    Mdp {
        #[command(flatten)]
        settings: PolicyIteration,
        /// Threads for the runs (0: all cores); the output is the same for any count
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: usize,
    },
    /// Algorithm 1 with function approximation (LQR, pendulum, tabular tasks through one-hot features)
    Fa {
        #[command(flatten)]
        settings: FunctionApproximation,
        /// Threads for the runs (0: all cores); the output is the same for any count
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: usize,
    },
    /// A grid of settings, one JSON line per cell (its settings and results)
    Sweep {
        /// The grid, a JSON file (see README, "Sweeps")
        #[arg(long)]
        grid: PathBuf,
        /// This shard i/n of the grid: cells k with k mod n = i (e.g. $SLURM_ARRAY_TASK_ID/3)
        #[arg(long, default_value = "0/1")]
        shard: Shard,
        /// Threads for each cell's runs (0: all cores); the output is the same for any count
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: usize,
    },
    /// Defaults, presets, ranges and budgets of every experiment (what the page reads)
    Catalog,
    /// The paper's figures as SVG files (Figs. 1-4, A1)
    Figures {
        /// Folder to write into (created if missing)
        #[arg(long)]
        out: PathBuf,
        /// 40 regret runs and 3 policy-iteration runs instead of 400 and 10
        #[arg(long)]
        quick: bool,
        /// Seed of arms, rewards and samples
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// A name `eppo env` accepts.
#[derive(Debug, Clone, Copy)]
enum EnvArg {
    Tabular(EnvName),
    Continuous(TaskName),
}

fn parse_env(s: &str) -> Result<EnvArg, String> {
    match TaskName::parse(s) {
        Ok(t) => Ok(t.env().map_or(EnvArg::Continuous(t), EnvArg::Tabular)),
        Err(_) => Err(format!(
            "unknown environment '{}': expected chain, cliffwalking, frozenlake, lqr1, lqr2 or pendulum",
            printable(s)
        )),
    }
}

/// `eppo env`'s output.
#[derive(Serialize)]
struct EnvTable<'a> {
    name: &'static str,
    states: usize,
    actions: usize,
    start: usize,
    transitions: &'a [Vec<Vec<eppo::tabular::mdp::Outcome>>],
}

/// `eppo figures`' output.
#[derive(Serialize)]
struct Written {
    files: Vec<String>,
    regret_runs: usize,
    policy_iteration_runs: usize,
}

fn json<T: Serialize>(v: Result<T, eppo::Error>) -> Result<String, String> {
    let v = v.map_err(|e| e.to_string())?;
    serde_json::to_string(&v).map_err(|e| e.to_string())
}

/// Runs a command: `Ok(Some(json))` to print, `Ok(None)` when it printed itself.
fn run(command: Command) -> Result<Option<String>, String> {
    let out = match command {
        Command::Divergence(s) => json(s.run()),
        Command::BanditStep(s) => json(s.run()),
        Command::BanditRun(s) => json(s.run()),
        Command::RegretRuns { settings, threads } => {
            json(settings.run(&mut Execution::new().threads(threads)))
        }
        Command::Mdp { settings, threads } => {
            json(settings.run(&mut Execution::new().threads(threads)))
        }
        Command::Fa { settings, threads } => {
            json(settings.run(&mut Execution::new().threads(threads)))
        }
        Command::Catalog => json(Ok(eppo::experiment::catalog())),
        Command::Env {
            name: EnvArg::Continuous(t),
        } => json(TaskView::of(t)),
        Command::Env {
            name: EnvArg::Tabular(name),
        } => {
            let m = name.build();
            json(Ok(EnvTable {
                name: name.as_str(),
                states: m.states(),
                actions: m.actions(),
                start: m.start(),
                transitions: m.transitions(),
            }))
        }
        Command::Sweep {
            grid,
            shard,
            threads,
        } => return sweep(&grid, shard, threads).map(|()| None),
        Command::Figures { out, quick, seed } => {
            if out.as_os_str().is_empty() {
                return Err("--out must name a folder".into());
            }
            figures_to(out, quick, seed)
        }
    };
    out.map(Some)
}

/// `eppo sweep`: the shard's cells as JSON Lines on stdout.
fn sweep(path: &std::path::Path, shard: Shard, threads: usize) -> Result<(), String> {
    eppo::core::ranges::THREADS
        .check(threads)
        .map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    // `take` bounds what is read even from a file with no size, such as /dev/zero.
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_GRID_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read the grid {}: {e}", path.display()))?;
    if bytes.len() as u64 > MAX_GRID_BYTES {
        return Err(format!(
            "the grid {} is larger than {} MiB, the limit of a grid file; split its axes over several grids",
            path.display(),
            MAX_GRID_BYTES >> 20
        ));
    }
    let grid: Grid = serde_json::from_slice(&bytes)
        .map_err(|e| format!("the grid {} is not valid: {e}", path.display()))?;
    let mut out = std::io::stdout().lock();
    eppo::experiment::sweep::run_lines(&grid, shard, threads, |line| {
        writeln!(out, "{line}")?;
        out.flush()
    })
    .map(|_| ())
    .map_err(|e| e.to_string())
}

fn figures_to(out: PathBuf, quick: bool, seed: u64) -> Result<String, String> {
    let figs = figures::compute(quick, seed).map_err(|e| e.to_string())?;
    let files = figures::write(&figs, &out).map_err(|e| e.to_string())?;
    json(Ok(Written {
        files: files.iter().map(|p| p.display().to_string()).collect(),
        regret_runs: figs.runs.0,
        policy_iteration_runs: figs.runs.1,
    }))
}

/// clap's message on one line: its first paragraph, lines joined.
fn one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let text = text.strip_prefix("error: ").unwrap_or(&text);
    let first = text.split("\n\n").next().unwrap_or(text);
    first
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Prints to stdout, ignoring a closed pipe.
fn emit(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}");
}

/// Prints the one `error:` line, with any echoed control character escaped.
fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {}", printable(msg));
    ExitCode::from(2)
}

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|_| {
        eprintln!("error: internal error (a bug in eppo)")
    }));
    let cli = match Cli::try_parse_from(std::env::args_os()) {
        Ok(c) => c,
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            return fail("no command given; try 'eppo --help'");
        }
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            emit(e.render().to_string().trim_end());
            return ExitCode::SUCCESS;
        }
        Err(e) => return fail(&one_line(&e)),
    };
    match run(cli.command) {
        Ok(Some(v)) => {
            emit(&v);
            ExitCode::SUCCESS
        }
        Ok(None) => ExitCode::SUCCESS,
        Err(msg) => fail(&msg),
    }
}
