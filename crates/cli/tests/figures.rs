//! `eppo figures --quick`: nine files that parse as SVG, and data of the
//! expected shape. Native only (plotters' SVG backend writes files).
#![cfg(not(target_arch = "wasm32"))]

use eppo::bandit::learner::LearnerName;
use eppo::bandit::{regime, Regime};
use eppo_cli::figures::{
    compute, fa_settings, write, FA_ALPHAS, FIG1_ALPHAS, FIG2_BASELINES, FIG4_ALPHAS, SB_EPSILONS,
    SWEEP_ALPHAS,
};
use std::process::Command;

/// A minimal well-formedness check: one root <svg>, every tag closed in order.
fn well_formed_svg(text: &str) -> Result<usize, String> {
    let mut stack: Vec<String> = Vec::new();
    let mut count = 0;
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        let j = rest[i..].find('>').ok_or("unclosed tag")? + i;
        let tag = &rest[i + 1..j];
        rest = &rest[j + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        count += 1;
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack.pop().ok_or(format!("stray </{name}>"))?;
            if open != name.trim() {
                return Err(format!("<{open}> closed by </{name}>"));
            }
        } else if !tag.ends_with('/') {
            let name = tag
                .split_whitespace()
                .next()
                .ok_or("empty tag")?
                .to_string();
            if stack.is_empty() && name != "svg" {
                return Err(format!("root element is <{name}>"));
            }
            stack.push(name);
        }
    }
    if stack.is_empty() {
        Ok(count)
    } else {
        Err(format!("unclosed <{}>", stack.join("> <")))
    }
}

#[test]
fn the_cli_writes_nine_svg_files() {
    let dir = std::env::temp_dir().join(format!("eppo-figures-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_eppo"))
        .args(["figures", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "fig1-bandit-alpha.svg",
        "fig2-regret.svg",
        "fig2-baselines.svg",
        "sutton-barto-fig2.2.svg",
        "sutton-barto-fig2.4.svg",
        "fig3-regret-vs-alpha.svg",
        "fig4-learning-curves.svg",
        "figA1-alpha-parabola.svg",
        "fig5-function-approximation.svg",
    ] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let elements = well_formed_svg(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(elements > 50, "{name}: only {elements} elements");
        assert!(text.contains("<text"), "{name} has labels");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_data_behind_the_figures_has_the_expected_shape() {
    let f = compute(true, 1).unwrap();
    // Fig. 1: rows of alpha, five columns of 10-arm policies.
    assert_eq!(f.fig1.policies.len(), FIG1_ALPHAS.len());
    let row = |a: f64| &f.fig1.policies[FIG1_ALPHAS.iter().position(|&x| x == a).unwrap()];
    for r in &f.fig1.policies {
        assert_eq!(r.len(), 5);
        assert!(r
            .iter()
            .all(|p| p.len() == 10 && (p.iter().sum::<f64>() - 1.0).abs() < 1e-12));
    }
    // The alpha = -10 row ends with one dominant arm; alpha = 50 eliminates arms exactly.
    let last = row(-10.0)[4].clone();
    let max = last.iter().cloned().fold(0.0, f64::max);
    assert!(
        last.iter().filter(|&&p| p < max).all(|&p| p < max / 5.0),
        "{last:?}"
    );
    assert_eq!(regime(&row(-50.0)[4]), Regime::EpsilonGreedy);
    assert!(row(50.0)[3].contains(&0.0));
    assert_eq!(regime(&row(50.0)[3]), Regime::EpsilonElimination);
    assert!(!row(1.0)[4].contains(&0.0), "KL never eliminates");

    // Figs. 2 and 3: one curve per alpha of the sweep, horizon 1000, regret growing.
    assert_eq!(f.regret.len(), SWEEP_ALPHAS.len());
    for c in f.regret.iter().chain(std::iter::once(&f.ucb)) {
        assert_eq!(c.mean.len(), 1000);
        assert!(c.mean.windows(2).all(|w| w[1] >= w[0]));
    }
    // Extreme alphas accumulate more regret than moderate ones by n = 1000.
    let at = |a: f64| f.regret[SWEEP_ALPHAS.iter().position(|&x| x == a).unwrap()].mean[999];
    assert!(
        at(0.5) < at(-10.0) && at(0.5) < at(10.0),
        "{} {} {}",
        at(-10.0),
        at(0.5),
        at(10.0)
    );

    // The baselines panel: one curve per baseline; Thompson sampling regrets
    // less than UCB1 on the paper's arms, Exp3 (made for adversaries) more.
    assert_eq!(f.baselines.len(), FIG2_BASELINES.len());
    let baseline = |l| f.baselines[FIG2_BASELINES.iter().position(|&x| x == l).unwrap()].mean[999];
    assert!(baseline(LearnerName::Thompson) < f.ucb.mean[999]);
    assert!(baseline(LearnerName::Exp3) > f.ucb.mean[999]);
    // Sutton and Barto's testbed: greedy (ε = 0) finds the best arm less often
    // than ε = 0.1 by the end, and UCB (c = 2) earns more than ε = 0.1.
    let last100 = |v: &[f64]| v[900..].iter().sum::<f64>() / 100.0;
    let (greedy, e01) = (&f.sb_epsilon[0], &f.sb_epsilon[2]);
    assert_eq!((SB_EPSILONS[0], SB_EPSILONS[2]), (0.0, 0.1));
    assert!(last100(&greedy.optimal_action) < last100(&e01.optimal_action));
    assert!(last100(&f.sb_ucb.average_reward) > last100(&e01.average_reward));

    // Fig. 4: three environments, one curve per alpha, gains below the optimum.
    assert_eq!(f.fig4.len(), 3);
    for p in &f.fig4 {
        assert_eq!(p.curves.len(), FIG4_ALPHAS.len());
        let n = p.env.preset().iterations;
        for (m, c) in &p.curves {
            assert_eq!((m.len(), c.len()), (n, n));
            assert!(m.iter().all(|&j| j <= p.optimum + 1e-9), "{:?}", p.env);
        }
    }
    // Fig. 5: LQR 1-D, 2-D and the pendulum, one curve per alpha; J/J* >= 1
    // wherever every run's mean policy is stable.
    assert_eq!(f.fa.len(), 3);
    for p in &f.fa {
        assert_eq!(p.curves.len(), FA_ALPHAS.len());
        let n = fa_settings(p.task, 1.0, true, 1).iterations;
        for c in &p.curves {
            assert_eq!(c.len(), n);
            if p.task != eppo::approx::TaskName::Pendulum {
                assert!(
                    c.iter().flatten().all(|&(r, _)| r >= 1.0 - 1e-9),
                    "{:?}",
                    p.task
                );
            } else {
                assert!(c.iter().all(|v| v.is_some_and(|(m, _)| m < 0.0)));
            }
        }
    }
    // A missing folder that cannot be made is an error, not a panic.
    assert!(write(&f, std::path::Path::new("/proc/eppo-cannot-write-here")).is_err());
}
