fn main() {
    let n = 200_000;
    let names = ["exp", "ln", "ln_1p", "exp_m1"];
    let mut best = [f64::INFINITY; 8];
    let mut chk = [0.0; 8];
    // Interleaved rounds, minimum per function: the least disturbed by other load.
    for _ in 0..60 {
        for w in 0..8u32 {
            let t = std::time::Instant::now();
            chk[w as usize] = std::hint::black_box(fmbench::bench(std::hint::black_box(w), n));
            best[w as usize] = best[w as usize].min(t.elapsed().as_secs_f64());
        }
    }
    for w in 0..8 {
        println!(
            "native {} {:6}: {:.2} ns/call (checksum {:.6e})",
            if w < 4 { "fastmath" } else { "std     " },
            names[w % 4],
            best[w] / n as f64 * 1e9,
            chk[w]
        );
    }
}
