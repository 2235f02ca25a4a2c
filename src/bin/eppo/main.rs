//! `eppo`: the solver from the command line. Each subcommand is a settings
//! struct of `eppo::settings` (clap derive) and prints, as one JSON object,
//! what the library's result type serialises to: the same object the wasm
//! boundary hands the page. Bad input exits with code 2 and one `error: …` line.

#[cfg(not(target_arch = "wasm32"))]
mod figures;

use clap::{Parser, Subcommand};
use eppo::envs::EnvName;
use eppo::settings::{BanditRun, BanditStep, Divergence, PolicyIteration, Regret};
use serde::Serialize;
use std::io::Write;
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
    Regret(Regret),
    /// An environment's transition table
    Env {
        /// chain, cliffwalking or frozenlake
        #[arg(long, value_parser = EnvName::parse)]
        name: EnvName,
    },
    /// Entropic proximal policy iteration on an environment (paper Fig. 4)
    Mdp(PolicyIteration),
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

/// `eppo env`'s output.
#[derive(Serialize)]
struct EnvTable<'a> {
    name: &'static str,
    states: usize,
    actions: usize,
    start: usize,
    transitions: &'a [Vec<Vec<eppo::mdp::Outcome>>],
}

/// `eppo figures`' output.
#[cfg(not(target_arch = "wasm32"))]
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

fn run(command: Command) -> Result<String, String> {
    match command {
        Command::Divergence(s) => json(s.run()),
        Command::BanditStep(s) => json(s.run()),
        Command::BanditRun(s) => json(s.run()),
        Command::Regret(s) => json(s.run(|_| true)),
        Command::Mdp(s) => json(s.run(|_| true)),
        Command::Catalog => json(Ok(eppo::settings::catalog())),
        Command::Env { name } => {
            let m = name.build();
            json(Ok(EnvTable {
                name: name.as_str(),
                states: m.states(),
                actions: m.actions(),
                start: m.start(),
                transitions: m.transitions(),
            }))
        }
        Command::Figures { out, quick, seed } => {
            if out.as_os_str().is_empty() {
                return Err("--out must name a folder".into());
            }
            figures_to(out, quick, seed)
        }
    }
}

#[cfg(target_arch = "wasm32")]
fn figures_to(_: PathBuf, _: bool, _: u64) -> Result<String, String> {
    Err("figures are drawn by the native build only".into())
}

/// Computes and writes the figures.
#[cfg(not(target_arch = "wasm32"))]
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

fn fail(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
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
        Ok(v) => {
            emit(&v);
            ExitCode::SUCCESS
        }
        Err(msg) => fail(&msg),
    }
}
