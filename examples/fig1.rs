//! Figure 1 of the paper from Rust: ten arms, η = 2, the policy after 1, 2,
//! 3, 4 and 10 improvement steps for each α of the figure's rows, with the
//! shape the update gives it (ε-greedy-like, softmax-like, eliminating…).
//! `cargo run --release --example fig1`

use eppo::experiment::{BanditRun, FIG1_ALPHAS, FIG1_ITERATIONS};

fn main() -> Result<(), eppo::Error> {
    for alpha in FIG1_ALPHAS {
        let report = BanditRun::fig1(alpha).run()?;
        println!("α = {alpha}:");
        for n in FIG1_ITERATIONS {
            let policy: Vec<String> = report.trajectory.policies[n]
                .iter()
                .map(|p| format!("{p:.3}"))
                .collect();
            println!(
                "  step {n:>2} ({:>14}): [{}]",
                report.regimes[n],
                policy.join(", ")
            );
        }
    }
    Ok(())
}
