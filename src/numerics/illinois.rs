//! Regula falsi with the Illinois modification: the bracketed root search
//! of the trust regions' `ln D_α(ρ_η‖ρ₀) − ln ε` over `ln η` (tabular step
//! and critic alike).

/// Searches a bracket `f(lo) > 0 > f(hi)`: each trial is the secant root
/// `x = (lo·f(hi) − hi·f(lo))/(f(hi) − f(lo))`, and when the same side moves
/// twice running the stale end's value is halved (Illinois), which makes the
/// convergence superlinear. `eval(x)` returns `(Some(f(x)), t)` to go on
/// and `(None, t)` to stop at x, with t what the trial computed; `more()` is
/// asked before each trial. Stops also when `hi − lo < width`. Returns the
/// last trial and its t (`None` if none was made) and whether `more()`
/// ended the search.
pub(crate) fn illinois<T>(
    (mut lo, mut flo): (f64, f64),
    (mut hi, mut fhi): (f64, f64),
    width: f64,
    mut more: impl FnMut() -> bool,
    mut eval: impl FnMut(f64) -> (Option<f64>, T),
) -> (Option<(f64, T)>, bool) {
    let mut last = None;
    let mut side = 0;
    loop {
        if !more() {
            return (last, true);
        }
        let x = (lo * fhi - hi * flo) / (fhi - flo);
        let (fx, t) = eval(x);
        last = Some((x, t));
        let Some(fx) = fx else { break };
        if hi - lo < width {
            break;
        }
        if fx > 0.0 {
            (lo, flo) = (x, fx);
            if side == 1 {
                fhi *= 0.5;
            }
            side = 1;
        } else {
            (hi, fhi) = (x, fx);
            if side == -1 {
                flo *= 0.5;
            }
            side = -1;
        }
    }
    (last, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// On `f(x) = 2 − eˣ` (root ln 2) the search reaches the root to 1e-14
    /// in a few trials, from a wide bracket.
    #[wasm_bindgen_test(unsupported = test)]
    #[allow(clippy::disallowed_methods)]
    fn illinois_finds_the_root_of_a_convex_function_superlinearly() {
        let trials = std::cell::Cell::new(0);
        let x = illinois(
            (-5.0, 2.0 - (-5.0f64).exp()),
            (3.0, 2.0 - 3.0f64.exp()),
            1e-15,
            || trials.get() < 60,
            |x| {
                trials.set(trials.get() + 1);
                let fx = 2.0 - x.exp();
                ((fx.abs() > 1e-15).then_some(fx), ())
            },
        )
        .0
        .unwrap()
        .0;
        assert!((x - std::f64::consts::LN_2).abs() < 1e-14, "{x}");
        assert!(trials.get() < 20, "{} trials", trials.get());
    }
}
