//! Native side of `scripts/bench.sh`: times each workload of `eppo::bench`
//! (one warm-up call, then repeated calls for at least 0.3 s, median) and
//! prints one JSON object. `eppo-bench --scaling` instead times the regret
//! sweep on 1, 2 and all threads (three calls each after a warm-up, median)
//! and prints a Markdown table.

use eppo::bench::{regret_sweep_threads, run_workload, WORKLOADS};
use std::time::Instant;

/// The scaling table of the regret sweep over thread counts.
fn scaling() {
    let all = eppo::parallel::resolve_threads(0);
    let mut counts = vec![1, 2];
    if all > 2 {
        counts.push(all);
    }
    let check = regret_sweep_threads(1);
    println!("| regret sweep (13 α + UCB1, 400 runs) | median | speed-up over 1 thread | checksum equal |");
    println!("|---|---|---|---|");
    let mut one = f64::NAN;
    for t in counts {
        let mut times: Vec<f64> = (0..3)
            .map(|_| {
                let start = Instant::now();
                let c = std::hint::black_box(regret_sweep_threads(t));
                assert_eq!(c.to_bits(), check.to_bits(), "threads change the result");
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times[1];
        if t == 1 {
            one = median;
        }
        println!(
            "| {t} thread{} | {median:.0} ms | {:.2}× | yes |",
            if t == 1 { "" } else { "s" },
            one / median
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "--scaling") {
        scaling();
        return;
    }
    let mut rows = Vec::new();
    for (i, w) in WORKLOADS.iter().enumerate() {
        let check = run_workload(i).expect("known workload");
        let mut times = Vec::new();
        let start = Instant::now();
        while times.len() < 5 || (start.elapsed().as_secs_f64() < 0.3 && times.len() < 200) {
            let t = Instant::now();
            std::hint::black_box(run_workload(i));
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        rows.push(serde_json::json!({
            "name": w.name, "ops": w.ops, "unit": w.unit, "target_ms": w.target_ms,
            "median_ms": median, "reps": times.len(), "checksum": check,
        }));
        eprintln!("native: {} done", w.name);
    }
    println!("{}", serde_json::json!({ "native": rows }));
}
