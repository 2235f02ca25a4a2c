//! Times the benchmark regret sweep (13 α + UCB1, the paper's protocol of 400
//! runs, T = 1000) on 1, 2 and all threads, and checks that every thread count
//! gives the same bits. `cargo run --release --example regret_threads`
//! (a measurement, not a test: on a loaded machine the times are noisy).

use eppo::bandit::regret::{Curve, Regret};
use eppo::core::parallel::{resolve_threads, Execution};
use eppo::experiment::SWEEP_ALPHAS as SWEEP;
use std::time::Instant;

fn sweep(threads: usize) -> Vec<Curve> {
    SWEEP
        .iter()
        .map(|&a| Some(a))
        .chain([None])
        .map(|alpha| {
            let s = Regret {
                alpha,
                ..Regret::default()
            };
            let exec = &mut Execution::new().threads(threads);
            s.run(exec).expect("valid defaults").curve
        })
        .collect()
}

fn main() {
    let all = resolve_threads(0);
    let mut counts = vec![1, 2];
    if all > 2 {
        counts.push(all);
    }
    let mut reference: Option<Vec<Curve>> = None;
    let mut one = f64::NAN;
    println!("| threads | sweep (best of 3) | speed-up | same bits as 1 thread |");
    println!("|---|---|---|---|");
    for &t in &counts {
        let mut best = f64::INFINITY;
        let mut curves = Vec::new();
        for _ in 0..3 {
            let start = Instant::now();
            curves = sweep(t);
            best = best.min(start.elapsed().as_secs_f64());
        }
        if t == 1 {
            one = best;
        }
        let same = reference.get_or_insert_with(|| curves.clone()) == &curves;
        println!(
            "| {t} | {:.0} ms | {:.2}× | {same} |",
            best * 1e3,
            one / best
        );
    }
}
