//! Exact policy iteration (§5.2) from Rust: cliffwalking with the model known,
//! α = ½ and the paper's Appendix B temperature schedule; each iteration's
//! average reward against the optimal gain, and the certificate of the last step.
//! `cargo run --release --example exact_policy_iteration`

use eppo::core::parallel::Execution;
use eppo::experiment::PolicyIteration;
use eppo::tabular::envs::EnvName;

fn main() -> Result<(), eppo::Error> {
    let settings = PolicyIteration::exact(EnvName::Cliffwalking, 0.5);
    let report = settings.run(&mut Execution::new())?;
    println!("optimal gain {:.4}", report.optimal_average_reward);
    for (i, gain) in report.mean_average_reward.iter().enumerate() {
        println!("iteration {i:>2}: average reward {gain:.4}");
    }
    if let Some(last) = report.iterations.last() {
        println!("last step: {:?}", last.termination);
    }
    Ok(())
}
