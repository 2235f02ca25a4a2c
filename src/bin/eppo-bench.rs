//! Native side of `scripts/bench.sh`: times each workload of `eppo::bench`
//! (one warm-up call, then repeated calls for at least 0.3 s, median) and
//! prints one JSON object.

use eppo::bench::{run_workload, WORKLOADS};
use std::time::Instant;

fn main() {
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
