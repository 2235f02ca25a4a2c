//! Native side of `scripts/bench.sh`: times each workload of `eppo::bench`
//! (one warm-up call, then repeated calls for at least 0.3 s, median) and
//! prints one JSON object. `eppo-bench --scaling` instead times the regret
//! sweep on 1, 2 and all threads (five calls each after a warm-up, best and
//! median) and prints a Markdown table. `--only 3,4,12` times only those workloads
//! (indices into `eppo::bench::WORKLOADS`; for work on a few rows).

use eppo::bench::{regret_sweep_threads, run_workload, WORKLOADS};
use std::time::Instant;

/// The machine's `(busy, steal)` jiffies from the first line of `/proc/stat`
/// (Linux; `None` elsewhere): a shared virtual machine loses time to its
/// neighbours, which a scaling figure should be read against.
fn cpu_jiffies() -> Option<(u64, u64)> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let v: Vec<u64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    // user nice system idle iowait irq softirq steal
    let busy = v.iter().take(8).sum::<u64>() - v.get(3)? - v.get(4)?;
    Some((busy, *v.get(7)?))
}

/// The calling thread's time on a CPU in ns (first field of
/// `/proc/thread-self/schedstat`; Linux, `None` elsewhere): unlike the wall
/// time, it leaves out the time the thread waited for a core that other
/// jobs on a shared machine held. It is brought up to date at the
/// scheduler's ticks and switches only, so it is read around all the calls
/// of a workload (at least 0.3 s), not around each.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// This process's CPU time in seconds, all threads (utime + stime of
/// `/proc/self/stat`, in ticks of 1/100 s; Linux, `None` elsewhere).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The scaling table of the regret sweep over thread counts: five calls each
/// after a warm-up, best and median wall time, the CPU time per call, and the
/// machine's steal time meanwhile. On a machine shared with other jobs the
/// wall time mixes in their load; `n·CPU₁/CPUₙ` is the speed-up the same
/// work would reach on n idle cores (1 thread's CPU time over the n threads'
/// CPU time, times n: the cost of spreading the work, not of the neighbours).
fn scaling() {
    let all = eppo::core::parallel::resolve_threads(0);
    let mut counts = vec![1, 2];
    if all > 2 {
        counts.push(all);
    }
    let check = regret_sweep_threads(1);
    println!("| regret sweep (13 α + UCB1, 400 runs) | best | median | speed-up over 1 thread (best, median) | CPU time per call | bound on idle cores, n·CPU₁/CPUₙ | checksum equal | steal time |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut one = (f64::NAN, f64::NAN);
    let mut cpu_one = f64::NAN;
    for t in counts {
        let before = cpu_jiffies();
        let cpu_before = cpu_seconds();
        let mut times: Vec<f64> = (0..5)
            .map(|_| {
                let start = Instant::now();
                let c = std::hint::black_box(regret_sweep_threads(t));
                assert_eq!(c.to_bits(), check.to_bits(), "threads change the result");
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        let cpu = match (cpu_before, cpu_seconds()) {
            (Some(a), Some(b)) => (b - a) / times.len() as f64 * 1e3,
            _ => f64::NAN,
        };
        if t == 1 {
            cpu_one = cpu;
        }
        let steal = match (before, cpu_jiffies()) {
            (Some((b0, s0)), Some((b1, s1))) if b1 > b0 => {
                format!(
                    "{:.0}% of busy time",
                    100.0 * (s1 - s0) as f64 / (b1 - b0) as f64
                )
            }
            _ => "unknown".to_string(),
        };
        times.sort_by(f64::total_cmp);
        let (best, median) = (times[0], times[2]);
        if t == 1 {
            one = (best, median);
        }
        println!(
            "| {t} thread{} | {best:.0} ms | {median:.0} ms | {:.2}×, {:.2}× | {cpu:.0} ms | {:.2}× | yes | {steal} |",
            if t == 1 { "" } else { "s" },
            one.0 / best,
            one.1 / median,
            t as f64 * cpu_one / cpu
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "--scaling") {
        scaling();
        return;
    }
    let args: Vec<String> = std::env::args().collect();
    let only: Option<Vec<usize>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|k| args.get(k + 1))
        .map(|list| {
            list.split(',')
                .filter_map(|x| x.trim().parse().ok())
                .collect()
        });
    let mut rows = Vec::new();
    for (i, w) in WORKLOADS.iter().enumerate() {
        if only.as_ref().is_some_and(|o| !o.contains(&i)) {
            continue;
        }
        let check = run_workload(i).expect("known workload");
        let mut times = Vec::new();
        let start = Instant::now();
        let cpu0 = thread_cpu_ns();
        while times.len() < 5 || (start.elapsed().as_secs_f64() < 0.3 && times.len() < 200) {
            let t = Instant::now();
            std::hint::black_box(run_workload(i));
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let cpu_ms = match (cpu0, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-6 / times.len() as f64,
            _ => f64::NAN,
        };
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        rows.push(serde_json::json!({
            "name": w.name, "ops": w.ops, "unit": w.unit, "target_ms": w.target_ms,
            "index": i, "median_ms": median, "best_ms": times[0], "cpu_ms": cpu_ms, "reps": times.len(), "checksum": check,
        }));
        eprintln!("native: {} done", w.name);
    }
    println!("{}", serde_json::json!({ "native": rows }));
}
