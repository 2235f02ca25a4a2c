//! Algorithm 1 with function approximation (§3.4) from Rust: the 1-D LQR task
//! with its published defaults at α = 1, the average cost J of each iterate's mean
//! policy against the Riccati optimum J* (J/J* → 1 as the policy learns).
//! `cargo run --release --example lqr`

use eppo::approx::TaskName;
use eppo::core::parallel::Execution;
use eppo::experiment::FunctionApproximation;

fn main() -> Result<(), eppo::Error> {
    let settings = FunctionApproximation {
        task: TaskName::Lqr1,
        alpha: Some(1.0),
        runs: Some(1),
        ..FunctionApproximation::default()
    };
    let report = settings.run(&mut Execution::new())?;
    let optimum = report.optimal_average_reward.unwrap_or(f64::NAN);
    for (i, j) in report
        .summary
        .exact_average_reward_mean
        .mean
        .iter()
        .enumerate()
    {
        match j {
            Some(j) => println!("iteration {i:>2}: J/J* = {:.4}", j / optimum),
            None => println!("iteration {i:>2}: the mean policy is unstable"),
        }
    }
    println!(
        "critic solves that did not converge: {}",
        report.summary.unconverged_critic_iterations
    );
    Ok(())
}
