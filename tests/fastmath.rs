//! The table-driven `exp`, `ln`, `ln_1p`, `exp_m1` and `sin_cos` against the standard
//! library over the whole double range: within 1 ulp everywhere (natively the
//! reference is glibc, itself within about 0.5 ulp; under Node it is Rust's
//! libm), with the IEEE special values exact.

use eppo::numerics::fastmath;
use wasm_bindgen_test::wasm_bindgen_test;

/// Points per function and family: millions natively, fewer under Node.
#[cfg(not(target_arch = "wasm32"))]
const N: usize = 1 << 20;
#[cfg(target_arch = "wasm32")]
const N: usize = 1 << 15;

/// The distance in ulps between two doubles (0 for two NaNs; the ordering
/// of the bit patterns makes −0 and +0 one apart).
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() {
            0
        } else {
            u64::MAX
        };
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

#[path = "common/splitmix.rs"]
mod splitmix;

// A fixed, fast stream of test points.
use splitmix::SplitMix as Points;

impl Points {
    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A random bit pattern with the sign bit cleared: every positive double,
    /// subnormals included, by exponent.
    fn positive(&mut self) -> f64 {
        f64::from_bits(self.next() >> 1)
    }
    /// [`Points::positive`] with a random sign: every finite magnitude of both signs.
    fn signed(&mut self) -> f64 {
        let x = self.positive();
        if self.next() & 1 == 0 {
            x
        } else {
            -x
        }
    }
}

/// The worst distance of `fast` from `reference` over `xs`, and the
/// fraction of identical results.
fn worst(
    xs: impl Iterator<Item = f64>,
    fast: fn(f64) -> f64,
    reference: fn(f64) -> f64,
) -> (u64, f64, f64) {
    let (mut max, mut at, mut same, mut n) = (0, f64::NAN, 0usize, 0usize);
    for x in xs {
        let d = ulps(fast(x), reference(x));
        if d > max {
            max = d;
            at = x;
        }
        same += usize::from(d == 0);
        n += 1;
    }
    (max, at, same as f64 / n as f64)
}

fn check(
    name: &str,
    xs: impl Iterator<Item = f64>,
    fast: fn(f64) -> f64,
    reference: fn(f64) -> f64,
) {
    let (max, at, same) = worst(xs, fast, reference);
    println!(
        "{name}: max {max} ulp (at {at:e}), identical {:.2}%",
        100.0 * same
    );
    assert!(max <= 1, "{name}: {max} ulps at {at:e}");
}

/// A family of test points: its name, how many, and how each is drawn.
type Family = (&'static str, usize, fn(&mut Points) -> f64);

/// [`check`] on each family in turn, all drawn from the one stream `Points(seed)`.
fn check_families(seed: u64, fast: fn(f64) -> f64, reference: fn(f64) -> f64, families: &[Family]) {
    let mut p = Points(seed);
    for &(name, n, draw) in families {
        check(name, (0..n).map(|_| draw(&mut p)), fast, reference);
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn exp_is_within_one_ulp_over_its_whole_range() {
    let families: &[Family] = &[
        ("exp, [-746, 710]", N, |p| p.uniform(-746.0, 710.0)),
        ("exp, [-1, 1]", N, |p| p.uniform(-1.0, 1.0)),
        ("exp, subnormal results", N / 4, |p| {
            p.uniform(-745.2, -708.0)
        }),
        ("exp, tiny and huge |x|", N, |p| p.signed()),
    ];
    check_families(1, fastmath::exp, f64::exp, families);
}

#[wasm_bindgen_test(unsupported = test)]
fn ln_is_within_one_ulp_for_every_positive_double() {
    let families: &[Family] = &[
        ("ln, all positive bit patterns", N, |p| p.positive()),
        ("ln, [0.5, 2]", N, |p| p.uniform(0.5, 2.0)),
        ("ln, 1 ± 2^-20", N / 4, |p| {
            p.uniform(1.0 - 1e-6, 1.0 + 1e-6)
        }),
        ("ln, subnormals", N / 4, |p| f64::from_bits(p.next() >> 12)),
    ];
    check_families(2, fastmath::ln, f64::ln, families);
}

#[wasm_bindgen_test(unsupported = test)]
fn ln_1p_is_within_one_ulp_from_minus_one_up() {
    let families: &[Family] = &[
        ("ln_1p, (-1, 1)", N, |p| p.uniform(-1.0, 1.0)),
        ("ln_1p, ±every magnitude", N, |p| {
            let x = p.positive();
            if p.next() & 1 == 0 {
                x
            } else {
                -x.min(1.0)
            }
        }),
        ("ln_1p, near -1", N / 4, |p| -1.0 + p.uniform(0.0, 1e-3)),
    ];
    check_families(3, fastmath::ln_1p, f64::ln_1p, families);
}

#[wasm_bindgen_test(unsupported = test)]
fn exp_m1_is_within_one_ulp_over_its_whole_range() {
    let families: &[Family] = &[
        ("exp_m1, [-40, 710]", N, |p| p.uniform(-40.0, 710.0)),
        ("exp_m1, [-1, 1]", N, |p| p.uniform(-1.0, 1.0)),
        ("exp_m1, ±every magnitude", N, |p| p.signed()),
    ];
    check_families(4, fastmath::exp_m1, f64::exp_m1, families);
}

#[wasm_bindgen_test(unsupported = test)]
fn the_special_values_are_exact() {
    let (inf, nan) = (f64::INFINITY, f64::NAN);
    type Case = (fn(f64) -> f64, f64, f64);
    let cases: [Case; 25] = [
        (fastmath::exp, 0.0, 1.0),
        (fastmath::exp, -0.0, 1.0),
        (fastmath::exp, inf, inf),
        (fastmath::exp, -inf, 0.0),
        (fastmath::exp, 710.0, inf),
        (fastmath::exp, -746.0, 0.0),
        (fastmath::exp, 1.0, std::f64::consts::E),
        (fastmath::ln, 1.0, 0.0),
        (fastmath::ln, 0.0, -inf),
        (fastmath::ln, -0.0, -inf),
        (fastmath::ln, inf, inf),
        (fastmath::ln, -1.0, nan),
        (fastmath::ln, -inf, nan),
        (fastmath::ln, 2.0, std::f64::consts::LN_2),
        (fastmath::ln_1p, 0.0, 0.0),
        (fastmath::ln_1p, -1.0, -inf),
        (fastmath::ln_1p, -2.0, nan),
        (fastmath::ln_1p, inf, inf),
        (fastmath::ln_1p, -inf, nan),
        (fastmath::exp_m1, 0.0, 0.0),
        (fastmath::exp_m1, inf, inf),
        (fastmath::exp_m1, -inf, -1.0),
        (fastmath::exp_m1, -50.0, -1.0),
        (fastmath::exp_m1, 1e-300, 1e-300),
        (
            fastmath::exp_m1,
            f64::MIN_POSITIVE / 8.0,
            f64::MIN_POSITIVE / 8.0,
        ),
    ];
    for (i, (f, x, want)) in cases.into_iter().enumerate() {
        let got = f(x);
        assert!(
            ulps(got, want) == 0,
            "case {i}: f({x}) = {got}, want {want}"
        );
    }
    for f in [
        fastmath::exp,
        fastmath::ln,
        fastmath::ln_1p,
        fastmath::exp_m1,
    ] {
        assert!(f(f64::NAN).is_nan());
    }
    // The sign of zero survives where it should.
    assert!(fastmath::ln_1p(-0.0).is_sign_negative());
    assert!(fastmath::exp_m1(-0.0).is_sign_negative());
}

#[wasm_bindgen_test(unsupported = test)]
fn sin_cos_is_within_one_ulp_over_its_reduced_range() {
    let mut p = Points(5);
    let sin = |x: f64| fastmath::sin_cos(x).0;
    let cos = |x: f64| fastmath::sin_cos(x).1;
    for (name, lo, hi) in [
        ("[-π/4, π/4]", -0.785, 0.785),
        ("[-2π, 2π]", -6.3, 6.3),
        ("[-1e3, 1e3]", -1e3, 1e3),
        ("[-8e5, 8e5]", -8.2e5, 8.2e5),
    ] {
        let xs: Vec<f64> = (0..N).map(|_| p.uniform(lo, hi)).collect();
        check(&format!("sin, {name}"), xs.iter().copied(), sin, f64::sin);
        check(&format!("cos, {name}"), xs.iter().copied(), cos, f64::cos);
    }
    // Near multiples of π/2, where the reduction cancels: the doubles next to
    // k·π/2 for k up to 2¹⁹.
    let near: Vec<f64> = (0..N / 4)
        .map(|i| {
            let k = (p.next() % (1 << 19)) as f64;
            let x = k * std::f64::consts::FRAC_PI_2;
            let bits = x.to_bits() as i64 + (i as i64 % 7) - 3;
            f64::from_bits(bits.max(0) as u64)
        })
        .collect();
    check("sin, near k·π/2", near.iter().copied(), sin, f64::sin);
    check("cos, near k·π/2", near.iter().copied(), cos, f64::cos);
    check(
        "sin, tiny |x|",
        (0..N / 4).map(|_| f64::from_bits(p.next() >> 2)),
        sin,
        f64::sin,
    );
    // sin_cos is (sin, cos), and the special values.
    for x in [0.3, -2.0, 1e5] {
        assert_eq!(fastmath::sin_cos(x), (fastmath::sin(x), fastmath::cos(x)));
    }
    assert!(fastmath::sin(-0.0).is_sign_negative());
    assert_eq!(fastmath::cos(0.0).to_bits(), 1f64.to_bits());
    assert!(fastmath::sin(f64::NAN).is_nan() && fastmath::cos(f64::INFINITY).is_nan());
}
