//! Calls one of fastmath::{exp, ln, ln_1p, exp_m1} or its std counterpart n times
//! over a fixed sweep of inputs; the same code natively and as a bare wasm export.

use eppo::numerics::fastmath;

fn input(which: u32, i: u32, n: u32) -> f64 {
    let t = (i as f64 + 0.5) / n as f64;
    match which % 4 {
        0 => -10.0 + 20.0 * t, // exp
        1 => 1e-3 + 10.0 * t,  // ln
        2 => -0.9 + 10.0 * t,  // ln_1p
        _ => -10.0 + 20.0 * t, // exp_m1
    }
}

/// which: 0..4 fastmath exp, ln, ln_1p, exp_m1; 4..8 the same with std.
#[no_mangle]
pub extern "C" fn bench(which: u32, n: u32) -> f64 {
    let f: fn(f64) -> f64 = match which {
        0 => fastmath::exp,
        1 => fastmath::ln,
        2 => fastmath::ln_1p,
        3 => fastmath::exp_m1,
        4 => f64::exp,
        5 => f64::ln,
        6 => f64::ln_1p,
        _ => f64::exp_m1,
    };
    let mut s = 0.0;
    for i in 0..n {
        s += f(input(which, i, n));
    }
    s
}
