//! Algorithm 1 with function approximation (paper §3.3–3.6), natively and
//! under Node: the critic's dual against finite differences, the WML fits
//! against known parameters, the LQR certificates against closed forms, and
//! the learning results the defaults are published with.

use eppo::approx::actor::{Gaussian, Softmax, SOFTMAX_RIDGE};
use eppo::approx::critic::{SampleDual, Unknowns};
use eppo::approx::tasks::{angle_normalize, lyapunov, Lqr, Pendulum};
use eppo::approx::{Runner, Settings, TaskName, Temperature};
use eppo::core::parallel::Execution;
use eppo::core::temperature::Step;
use eppo::experiment::FunctionApproximation;
use eppo::numerics::random::{stream, Gauss};
use eppo::tabular::envs::EnvName;
use eppo::tabular::policy_iteration as pi;
use eppo::tabular::step::{Dual, Pair};
use rand::Rng;
use wasm_bindgen_test::wasm_bindgen_test;

/// A synthetic batch: `Δφ ~ N(0, 1)` (d = 4) and rewards depending on it.
fn batch(n: usize, d: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = stream(seed, 0);
    let mut g = Gauss::default();
    let dphi: Vec<f64> = (0..n * d).map(|_| g.sample(&mut rng)).collect();
    let rewards = (0..n)
        .map(|t| dphi[t * d] - 0.5 * dphi[t * d + 1] + g.sample(&mut rng))
        .collect();
    (dphi, rewards)
}

const ALPHAS: [f64; 6] = [-2.0, 0.0, 0.5, 1.0, 2.0, 5.0];

#[wasm_bindgen_test(unsupported = test)]
fn dual_gradient_and_hessian_match_central_differences() {
    let (d, n) = (4, 300);
    let (dphi, rewards) = batch(n, d, 7);
    for &alpha in &ALPHAS {
        for unknowns in [
            Unknowns::Weights { eta: 0.4 },
            Unknowns::WeightsAndEta { epsilon: 0.2 },
        ] {
            let mut dual = SampleDual::new(&dphi, &rewards, d).unwrap();
            let k = dual.unknowns(unknowns);
            let mut z = vec![0.3, -0.2, 0.1, 0.05];
            if k > d {
                z.push(0.4);
            }
            dual.value(&z, alpha, unknowns);
            if alpha > 1.0 {
                let clamped = dual.weights().iter().filter(|&&w| w == 0.0).count();
                assert!(
                    clamped > 10,
                    "alpha {alpha}: only {clamped} samples clamped by κ"
                );
            }
            let mut g = vec![0.0; k];
            let mut h = vec![0.0; k * k];
            dual.gradient(&z, alpha, unknowns, &mut g);
            dual.hessian(unknowns, &mut h);
            let step = 1e-5;
            let mut gp = vec![0.0; k];
            let mut gm = vec![0.0; k];
            for i in 0..k {
                let mut zp = z.clone();
                let mut zm = z.clone();
                zp[i] += step;
                zm[i] -= step;
                let fp = dual.value(&zp, alpha, unknowns);
                dual.gradient(&zp, alpha, unknowns, &mut gp);
                let fm = dual.value(&zm, alpha, unknowns);
                dual.gradient(&zm, alpha, unknowns, &mut gm);
                let fd = (fp - fm) / (2.0 * step);
                assert!(
                    (fd - g[i]).abs() <= 1e-7 * (1.0 + g[i].abs()),
                    "alpha {alpha} {unknowns:?}: dG/dz{i} = {} vs finite difference {fd}",
                    g[i]
                );
                for j in 0..k {
                    let fd = (gp[j] - gm[j]) / (2.0 * step);
                    let an = h[j * k + i];
                    // Clamped samples make the Hessian jump at their kinks:
                    // a few samples within the step of a kink cost ~1e-4.
                    let tol = if alpha > 1.0 { 2e-3 } else { 1e-5 };
                    assert!(
                        (fd - an).abs() <= tol * (1.0 + an.abs()),
                        "alpha {alpha} {unknowns:?}: H[{j},{i}] = {an} vs finite difference {fd}"
                    );
                }
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn critic_solve_reaches_the_trust_region_and_stationarity() {
    let (d, n) = (4, 500);
    let (dphi, rewards) = batch(n, d, 3);
    for &alpha in &ALPHAS {
        let mut dual = SampleDual::new(&dphi, &rewards, d).unwrap();
        let sol = dual.solve(alpha, Step::TrustRegion(0.1), &[0.0; 4], None);
        assert!(sol.termination.converged(), "alpha {alpha}: {sol:?}");
        assert!(
            (sol.divergence - 0.1).abs() < 1e-7,
            "alpha {alpha}: D = {}",
            sol.divergence
        );
        assert!((sol.rho.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // ∂G/∂w = Σ ρ Δφ + νw = 0: the ρ-weighted flow balance of the features.
        for j in 0..d {
            let flow: f64 = (0..n).map(|t| sol.rho[t] * dphi[t * d + j]).sum();
            assert!(flow.abs() < 1e-5, "alpha {alpha}: flow {j} = {flow}");
        }
        let fixed = dual.solve(alpha, Step::Eta(sol.eta), &sol.w, None);
        assert!(fixed.termination.converged());
        // At the trust region's η, the fixed-η solve is the same point.
        for (a, b) in fixed.w.iter().zip(&sol.w) {
            assert!(
                (a - b).abs() < 1e-5 * (1.0 + b.abs()),
                "alpha {alpha}: {a} vs {b}"
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn gaussian_fit_recovers_known_parameters() {
    let (n, d, m) = (20_000, 3, 2);
    let gain = [0.5, -1.0, 2.0, 0.0, 0.3, -0.7];
    let offset = [0.2, -0.4];
    let chol = [0.5, 0.0, 0.2, 0.3]; // Σ = LLᵀ = [[0.25, 0.1], [0.1, 0.13]]
    let mut rng = stream(11, 0);
    let mut g = Gauss::default();
    let mut psi = vec![0.0; n * d];
    let mut act = vec![0.0; n * m];
    let mut noiseless = vec![0.0; n * m];
    let mut w = vec![0.0; n];
    for t in 0..n {
        for j in 0..d {
            psi[t * d + j] = g.sample(&mut rng);
        }
        let (x0, x1) = (g.sample(&mut rng), g.sample(&mut rng));
        for i in 0..m {
            let mean = offset[i]
                + (0..d)
                    .map(|j| gain[i * d + j] * psi[t * d + j])
                    .sum::<f64>();
            noiseless[t * m + i] = mean;
            act[t * m + i] = mean + chol[i * 2] * x0 + chol[i * 2 + 1] * x1;
        }
        w[t] = rng.random::<f64>();
    }
    // Noise-free data: the mean exactly (up to the ridge), Σ at its floor.
    let mut pol = Gaussian::isotropic(m, d, 1.0).unwrap();
    assert!(pol.fit(&psi, &noiseless, &w, 1e-3).termination.converged());
    for (a, b) in pol.gain.iter().zip(&gain) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    assert!((pol.cov[0] - 1e-3).abs() < 1e-9 && (pol.cov[3] - 1e-3).abs() < 1e-9);
    // Noisy data: within sampling error (≈ 0.5/√N per entry).
    let mut pol = Gaussian::isotropic(m, d, 1.0).unwrap();
    assert!(pol.fit(&psi, &act, &w, 1e-3).termination.converged());
    for (a, b) in pol.gain.iter().zip(&gain) {
        assert!((a - b).abs() < 0.02, "K: {a} vs {b}");
    }
    for (a, b) in pol.offset.iter().zip(&offset) {
        assert!((a - b).abs() < 0.02, "k: {a} vs {b}");
    }
    for (a, b) in pol.cov.iter().zip(&[0.25, 0.1, 0.1, 0.13]) {
        assert!((a - b).abs() < 0.01, "Sigma: {a} vs {b}");
    }
    // Σ is floored: a floor above the noise lifts both eigenvalues.
    let mut pol = Gaussian::isotropic(m, d, 1.0).unwrap();
    pol.fit(&psi, &act, &w, 1.0);
    assert!((pol.cov[0] - 1.0).abs() < 1e-9 && pol.cov[1].abs() < 1e-9);
}

#[wasm_bindgen_test(unsupported = test)]
fn softmax_fit_recovers_known_parameters() {
    // Dense inputs (a constant and two normals), three actions.
    let (n, d, k) = (20_000, 3, 3);
    let theta = [0.0, 0.0, 0.0, 0.5, 1.0, -1.0, -0.5, -1.0, 2.0];
    let mut rng = stream(5, 0);
    let mut g = Gauss::default();
    let mut psi = vec![0.0; n * d];
    let mut act = vec![0usize; n];
    let w = vec![1.0 / n as f64; n];
    for t in 0..n {
        psi[t * d] = 1.0;
        psi[t * d + 1] = g.sample(&mut rng);
        psi[t * d + 2] = g.sample(&mut rng);
        let logits: Vec<f64> = (0..k)
            .map(|a| (0..d).map(|j| theta[a * d + j] * psi[t * d + j]).sum())
            .collect();
        let z: f64 = logits.iter().map(|l| l.exp()).sum();
        let u = rng.random::<f64>() * z;
        let mut acc = 0.0;
        act[t] = k - 1;
        for (a, l) in logits.iter().enumerate() {
            acc += l.exp();
            if u < acc {
                act[t] = a;
                break;
            }
        }
    }
    let mut pol = Softmax::uniform(k, d).unwrap();
    let fit = pol.fit(&psi, &act, &w, SOFTMAX_RIDGE);
    assert!(fit.termination.converged(), "{fit:?}");
    // θ is identified up to a common shift: compare θ_a − θ_0.
    for a in 1..k {
        for j in 0..d {
            let est = pol.theta[a * d + j] - pol.theta[j];
            let truth = theta[a * d + j] - theta[j];
            assert!(
                (est - truth).abs() < 0.1,
                "theta[{a},{j}]: {est} vs {truth}"
            );
        }
    }
    // One-hot inputs: the fit is the tabular π(a|s) ∝ Σ_{t: s, a} w_t.
    let (s_n, k) = (3, 2);
    let states = [0, 0, 0, 1, 1, 2];
    let acts = [0, 1, 1, 0, 1, 0];
    let wts = [0.1, 0.2, 0.3, 0.15, 0.05, 0.2];
    let mut psi = vec![0.0; 6 * s_n];
    for (t, &s) in states.iter().enumerate() {
        psi[t * s_n + s] = 1.0;
    }
    let mut pol = Softmax::uniform(k, s_n).unwrap();
    assert!(pol
        .fit(&psi, &acts, &wts, SOFTMAX_RIDGE)
        .termination
        .converged());
    let mut p = [0.0; 2];
    pol.probs(&[1.0, 0.0, 0.0], &mut p);
    assert!((p[0] - 0.1 / 0.6).abs() < 1e-5, "{p:?}");
    pol.probs(&[0.0, 1.0, 0.0], &mut p);
    assert!((p[0] - 0.75).abs() < 1e-5, "{p:?}");
    // Only action 0 seen in state 2: action 1 all but vanishes.
    pol.probs(&[0.0, 0.0, 1.0], &mut p);
    assert!(p[1] < 1e-4, "{p:?}");
}

#[wasm_bindgen_test(unsupported = test)]
fn riccati_and_lyapunov_match_the_scalar_closed_forms() {
    for (a, b, q, r, w) in [(0.9, 1.0, 1.0, 0.1, 0.01), (1.1, 0.5, 2.0, 1.0, 0.3)] {
        let lqr = Lqr::new(1, 1, vec![a], vec![b], vec![q], vec![r], vec![w], 1.0).unwrap();
        let ric = lqr.riccati().unwrap();
        assert!(ric.termination.converged());
        // B²P² + (R − QB² − A²R)P − QR = 0, positive root.
        let c1 = r - q * b * b - a * a * r;
        let p = (-c1 + (c1 * c1 + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!((ric.p[0] - p).abs() < 1e-12 * p, "{} vs {p}", ric.p[0]);
        let k = b * p * a / (r + b * b * p);
        assert!((ric.gain[0] + k).abs() < 1e-12);
        assert!((ric.optimal_average_reward + p * w).abs() < 1e-12);
        // Lyapunov: X = F²X + C.
        let f = a - b * k;
        let ly = lyapunov(&[f], &[0.7], 1);
        assert!(ly.termination.converged());
        assert!((ly.x[0] - 0.7 / (1.0 - f * f)).abs() < 1e-13);
        // J of u = −K*x is J*; with noise Σ it loses (R + B²P)Σ... exactly −tr(QX) − R(K²X + Σ).
        let j = lqr.average_reward(&ric.gain, &[0.0], &[0.0]).unwrap();
        assert!((j - ric.optimal_average_reward).abs() < 1e-12);
        let sigma = 0.2;
        let x = (b * b * sigma + w) / (1.0 - f * f);
        let js = lqr.average_reward(&ric.gain, &[0.0], &[sigma]).unwrap();
        assert!((js + q * x + r * (k * k * x + sigma)).abs() < 1e-12);
        // An offset k0 adds the mean's cost: x̄ = B k0/(1 − F), ū = −K x̄ + k0.
        let k0 = 0.3;
        let xb = b * k0 / (1.0 - f);
        let ub = -k * xb + k0;
        let jo = lqr.average_reward(&ric.gain, &[k0], &[0.0]).unwrap();
        assert!((jo - (ric.optimal_average_reward - q * xb * xb - r * ub * ub)).abs() < 1e-12);
    }
    // An unstable closed loop has no average reward; an unstable F no Lyapunov solution.
    let lqr = Lqr::one_d();
    assert_eq!(lqr.average_reward(&[0.5], &[0.0], &[0.1]), None);
    assert!(!lyapunov(&[1.01], &[1.0], 1).termination.converged());
    // 2-D: the DARE residual and the certificate J(−K*) = J*.
    let lqr = Lqr::two_d();
    let ric = lqr.riccati().unwrap();
    assert!(ric.termination.converged() && ric.residual < 1e-12);
    let j = lqr.average_reward(&ric.gain, &[0.0], &[0.0]).unwrap();
    assert!((j - ric.optimal_average_reward).abs() < 1e-12 * j.abs());
    // Any other gain is worse.
    let worse = lqr
        .average_reward(&[ric.gain[0] + 0.05, ric.gain[1]], &[0.0], &[0.0])
        .unwrap();
    assert!(worse < j);
}

#[wasm_bindgen_test(unsupported = test)]
fn pendulum_matches_gymnasium_pendulum_v1() {
    let p = Pendulum::default();
    // One step by hand: θ = 1, θ̇ = 0.5, u = 3 (clipped to 2).
    let (r, th, dot) = p.step(1.0, 0.5, 3.0);
    let dot_ref = 0.5 + (15.0 * 1f64.sin() + 3.0 * 2.0) * 0.05;
    assert!((dot - dot_ref).abs() < 1e-15);
    assert!((th - (1.0 + dot_ref * 0.05)).abs() < 1e-15);
    assert!((r + (1.0 + 0.1 * 0.25 + 0.001 * 4.0)).abs() < 1e-15);
    // Speed clipped to ±8, θ normalised in the cost.
    let (_, _, dot) = p.step(1.5, 7.9, 2.0);
    assert_eq!(dot, 8.0);
    assert!((angle_normalize(2.0 * std::f64::consts::PI + 0.1) - 0.1).abs() < 1e-15);
    assert!((angle_normalize(std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-15);
}

#[wasm_bindgen_test(unsupported = test)]
fn restarts_enter_the_feature_differences_in_expectation() {
    let mut s = Settings::for_task(TaskName::Chain);
    s.restart = 0.2;
    s.samples = 2000;
    let mut runner = Runner::new(&s.check().unwrap(), 0).unwrap();
    let b = runner.sample();
    let states = 8;
    let mut restarts = 0;
    for t in 0..s.samples {
        let (st, s2) = (b.states[t] as usize, b.next_states[t] as usize);
        for j in 0..states {
            let expect = 0.8 * f64::from(u8::from(j == s2)) + 0.2 * f64::from(u8::from(j == 0))
                - f64::from(u8::from(j == st));
            assert!((b.dphi[t * states + j] - expect).abs() < 1e-15);
        }
        if t + 1 < s.samples && b.states[t + 1] != b.next_states[t] {
            restarts += 1;
        }
    }
    // A restart lands on the start state 0; it shows unless s′ was 0 already.
    assert!(restarts > 150 && restarts < 400, "{restarts}");
}

fn lqr_runs(task: TaskName, alpha: f64) -> Vec<f64> {
    let mut s = Settings::for_task(task);
    s.alpha = alpha;
    (0..s.runs as u64)
        .map(|run| {
            let mut r = Runner::new(&s.check().unwrap(), run).unwrap();
            let jstar = r.riccati().unwrap().optimal_average_reward;
            let mut last = None;
            for _ in 0..s.iterations {
                last = r.step().unwrap().exact_average_reward_mean;
            }
            last.expect("stable") / jstar
        })
        .collect()
}

/// At α ∈ {0, 0.5, 1} the defaults end every run within 5% of J*.
fn assert_defaults_reach_within_5_percent(task: TaskName) {
    for alpha in [0.0, 0.5, 1.0] {
        let ratios = lqr_runs(task, alpha);
        assert!(
            ratios.iter().all(|r| (r - 1.0).abs() < 0.05),
            "{task:?} alpha {alpha}: {ratios:?}"
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn lqr1_defaults_reach_within_5_percent_of_the_optimum() {
    assert_defaults_reach_within_5_percent(TaskName::Lqr1);
}

#[wasm_bindgen_test(unsupported = test)]
fn lqr2_defaults_reach_within_5_percent_of_the_optimum() {
    assert_defaults_reach_within_5_percent(TaskName::Lqr2);
}

/// Whether the final mean policy, started hanging down, holds |θ| < 0.3 for
/// the last 50 of 200 steps.
fn swings_up(r: &Runner) -> bool {
    let p = Pendulum::default();
    let (mut th, mut dot) = (std::f64::consts::PI, 0.0);
    let mut held = true;
    for k in 0..200 {
        let u = r.mean_action(&[th, dot])[0];
        (_, th, dot) = p.step(th, dot, u);
        if k >= 150 && angle_normalize(th).abs() >= 0.3 {
            held = false;
        }
    }
    held
}

#[wasm_bindgen_test(unsupported = test)]
fn pendulum_defaults_swing_up_in_8_of_10_runs() {
    let s = Settings::for_task(TaskName::Pendulum);
    assert_eq!(s.alpha, 1.0);
    let mut ups = 0;
    for run in 0..10 {
        let mut r = Runner::new(&s.check().unwrap(), run).unwrap();
        for _ in 0..s.iterations {
            r.step().unwrap();
        }
        ups += usize::from(swings_up(&r));
    }
    assert!(ups >= 8, "{ups} of 10 swing up");
}

/// The tabular dual of `eppo::tabular::step` on the empirical model of a batch.
fn tabular_dual(b: &eppo::approx::algorithm::Batch, states: usize, actions: usize) -> Dual {
    let n = b.rewards.len();
    let mut count = vec![0usize; states * actions];
    let mut reward = vec![0.0; states * actions];
    let mut next: Vec<Vec<(f64, usize)>> = vec![Vec::new(); states * actions];
    for t in 0..n {
        let i = b.states[t] as usize * actions + b.actions[t] as usize;
        count[i] += 1;
        reward[i] += b.rewards[t];
        let s2 = b.next_states[t] as usize;
        match next[i].iter_mut().find(|e| e.1 == s2) {
            Some(e) => e.0 += 1.0,
            None => next[i].push((1.0, s2)),
        }
    }
    let pairs = (0..states * actions)
        .filter(|&i| count[i] > 0)
        .map(|i| {
            let c = count[i] as f64;
            Pair {
                state: i / actions,
                action: i % actions,
                base: c / n as f64,
                reward: reward[i] / c,
                next: next[i].iter().map(|&(k, s2)| (k / c, s2)).collect(),
            }
        })
        .collect();
    Dual::new(states, pairs)
}

#[wasm_bindgen_test(unsupported = test)]
fn one_hot_frozenlake_iteration_is_the_tabular_ml_fit() {
    // With the batch's empirical model in place of the single sample of s′,
    // the one-hot dual is the tabular dual (up to the ridge) and the softmax
    // fit is the tabular ml fit `π(a|s) ∝ Σ_{t: s, a} ρ_t`, except that the
    // ridges leave a small mass on actions not sampled in a visited state
    // (the tabular fit sets them to 0): with the default softmax ridge 1e-7,
    // up to 1.5e-4 here; with 1e-12 the gap is the critic ridge's, 3e-6.
    let mut s = Settings::for_task(TaskName::Frozenlake);
    s.model_expectation = true;
    s.softmax_ridge = 1e-12;
    let eta0 = match s.temperature {
        Temperature::Schedule { eta0, .. } => eta0,
        _ => unreachable!("tabular tasks default to the paper's schedule"),
    };
    let (states, actions) = (16, 4);
    let mut r = Runner::new(&s.check().unwrap(), 3).unwrap();
    // Two iterations: from the uniform policy, then from a learnt one.
    for step in 0..2 {
        let b = r.sample();
        let dual = tabular_dual(&b, states, actions);
        let eta = eta0 * [1.0, 0.8][step];
        let sol = dual.solve(s.alpha, eta, &vec![0.0; states]);
        assert!(sol.converged());
        let it = r.improve(&b).unwrap();
        assert!(it.policy_updated && it.critic_termination.converged());
        assert!(
            (it.lambda - sol.lambda).abs() < 1e-5,
            "{} vs {}",
            it.lambda,
            sol.lambda
        );
        let pol = r.tabular_policy().unwrap();
        let mut rho = vec![0.0; states * actions];
        for (p, &x) in dual.pairs().iter().zip(&sol.rho) {
            rho[p.state * actions + p.action] = x;
        }
        for st in 0..states {
            let total: f64 = rho[st * actions..(st + 1) * actions].iter().sum();
            if total == 0.0 {
                continue;
            }
            for a in 0..actions {
                let tab = rho[st * actions + a] / total;
                let got = pol[st * actions + a];
                assert!(
                    (got - tab).abs() < 1e-5,
                    "step {step} π({a}|{st}) = {got} vs tabular {tab}"
                );
            }
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn one_hot_frozenlake_learning_curve_lies_in_the_tabular_ml_band() {
    // One-hot features on frozenlake, the learning curve against the
    // tabular `ml` sampled fit (`eppo mdp --mode sampled --fit ml`), at the
    // paper's settings (2000 samples, 50 iterations, η_i = 1.0·0.8ⁱ, 10 runs,
    // α = 1). The two paths are the same algorithm once three settings agree:
    // * `model_expectation`: the tabular dual uses the batch's empirical model
    //   P̂(s′|s, a); the default single sample of s′ (§3.4) passes the noise of
    //   V(s′) through f*′ and ends lower, outside the ml band at 39 of 50
    //   iterations (final 0.1097 ± 0.0021 against 0.1131 ± 0.0032 at α = 1;
    //   0.1090 ± 0.0026 against 0.1140 ± 0.0030 at α = 0);
    // * `whole_cycles`: the tabular batch runs on to the start state, the FA
    //   batch stops at N (with the empirical model but N samples the curve is
    //   still inside the band, 0.1129 ± 0.0034, but 9 of 10 runs part from
    //   their tabular twins within 1–4 iterations);
    // * `softmax_ridge`: the default ν = 1e-7 leaves up to 5.9e-4 of
    //   probability on actions the ml fit has set to 0 for good (in rarely
    //   visited states, `ν|θ − θ₀|/ρ(s)`); at ν = 1e-12, 4.7e-8. (The curves
    //   are the same here with either: no run revived an action.)
    // The schedule, the start state and the restart handling (an episode's
    // end lands in the start state, p = 0) are already the same. With these,
    // each fit is the tabular ml fit of its batch to ~3e-6 in π (the critic's
    // ridge), and both paths draw from the same stream the same way, so a run
    // of each follows the same trajectory until a uniform draw falls in a
    // ~3e-6 gap between their policies: 9 of 10 runs coincide to 1e-4 at all
    // 50 iterations; run 1's batches part at iteration 3, and it then reaches
    // the optimum 0.1155 where its tabular twin stalls at 0.1071. Means at iterations
    // 1, 5, 10, 20, 50: ml 0.0030, 0.0178, 0.0979, 0.1131, 0.1131 (± 0.0009,
    // 0.0040, 0.0055, 0.0033, 0.0032), FA 0.0030, 0.0178, 0.0991, 0.1139,
    // 0.1140; the optimum is 0.1155.
    let env = EnvName::Frozenlake;
    let p = env.preset();
    let cfg = eppo::experiment::PolicyIteration {
        fit: pi::Fit::Ml,
        ..eppo::experiment::PolicyIteration::fig4(env, 1.0)
    }
    .check()
    .unwrap();
    let mut s = Settings::for_task(TaskName::Frozenlake);
    s.model_expectation = true;
    s.whole_cycles = true;
    s.softmax_ridge = 1e-12;
    assert_eq!(
        (s.alpha, s.samples, s.iterations, s.runs),
        (cfg.alpha(), p.samples, p.iterations, p.runs)
    );
    assert_eq!(
        s.temperature,
        Temperature::Schedule {
            eta0: p.eta0,
            decay: p.decay
        }
    );
    let (runs, its) = (s.runs, s.iterations);
    // gains[i][r] of each path; common random numbers: function-approximation
    // run r samples from stream r + 1 of the seed, as tabular run r + 1 does.
    let mut tab = vec![vec![0.0; runs]; its];
    let mut fa = vec![vec![0.0; runs]; its];
    let mut coupled = 0;
    let mut revived = 0.0f64;
    for r in 0..runs {
        let mut t = pi::Runner::new(&cfg, r as u64 + 1);
        let mut f = Runner::new(&s.check().unwrap(), r as u64).unwrap();
        let mut together = true;
        for i in 0..its {
            let a = t.step().unwrap();
            let b = f.step().unwrap();
            assert!(a.applied && b.policy_updated, "run {r} iteration {i}");
            tab[i][r] = a.average_reward;
            fa[i][r] = b.exact_average_reward.unwrap();
            together &= (tab[i][r] - fa[i][r]).abs() < 1e-4;
            if together {
                // The ridge's mass on the actions the ml fit has set to 0.
                let pol = f.tabular_policy().unwrap();
                for (x, &y) in pol.iter().zip(t.policy()) {
                    if y == 0.0 {
                        revived = revived.max(*x);
                    }
                }
            }
        }
        coupled += usize::from(together);
    }
    for i in 0..its {
        let (m, h) = pi::mean_ci95(&tab[i]);
        let fm = pi::mean_ci95(&fa[i]).0;
        assert!(
            (fm - m).abs() <= h,
            "iteration {}: function approximation {fm} outside the ml fit's {m} ± {h}",
            i + 1
        );
    }
    assert!(coupled >= 8, "{coupled} of {runs} runs coincide");
    assert!(revived < 1e-6, "{revived} on actions the ml fit removed");
}

#[wasm_bindgen_test(unsupported = test)]
fn whole_cycle_batches_run_on_to_the_start_state() {
    // `whole_cycles`: N samples, then on until the chain is back at its start
    // (at most N more), so the batch is a union of cycles from the start: the
    // first state is the start and every transition's s′ is the next s_t.
    for task in [TaskName::Chain, TaskName::Frozenlake] {
        let mut s = Settings::for_task(task);
        s.samples = 200;
        s.whole_cycles = true;
        let start = task.env().unwrap().build().start() as f64;
        let mut r = Runner::new(&s.check().unwrap(), 0).unwrap();
        let mut ran_on = false;
        for _ in 0..3 {
            let b = r.sample();
            let n = b.rewards.len();
            ran_on |= n > 200;
            assert!((200..=400).contains(&n), "{task:?}: {n} samples");
            assert_eq!(b.states[0], start);
            assert!(b.states[1..]
                .iter()
                .zip(&b.next_states)
                .all(|(a, b)| a == b));
            let closed = b.next_states[n - 1] == start;
            assert!(
                closed || n == 400,
                "{task:?}: ends at {}",
                b.next_states[n - 1]
            );
            // The first return to the start after sample N ends it.
            assert!(b.states[200..].iter().all(|&x| x != start), "{task:?}");
            r.improve(&b).unwrap();
        }
        assert!(ran_on, "{task:?}: no batch ran on past N");
        s.whole_cycles = false;
        assert_eq!(
            Runner::new(&s.check().unwrap(), 0)
                .unwrap()
                .sample()
                .rewards
                .len(),
            200
        );
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn a_converged_critic_has_a_small_gradient_even_beside_the_kappa_kinks() {
    // At α ≥ 50 and tiny η, f*″ is unbounded beside the κ kinks: the Newton
    // decrement can vanish at a gradient of 0.1 (lqr1, α = 100, η = 10⁻⁶,
    // iteration 2 stopped there as "converged"). Every solve that says
    // converged must be stationary, and one that is not keeps the policy.
    let mut failed = 0;
    for (alpha, eta) in [(100.0, 1e-6), (50.0, 1e-6), (100.0, 1e-3)] {
        let mut s = Settings::for_task(TaskName::Lqr1);
        s.alpha = alpha;
        s.temperature = Temperature::Fixed { eta };
        let mut r = Runner::new(&s.check().unwrap(), 0).unwrap();
        for _ in 0..4 {
            let k0 = r.actor().clone();
            let it = r.step().unwrap();
            if it.critic_termination.converged() {
                assert!(
                    it.critic_gradient_norm <= eppo::approx::critic::DECREMENT_GRAD_MAX,
                    "α = {alpha}, η = {eta}: converged at max |∇G| = {}",
                    it.critic_gradient_norm
                );
            } else {
                failed += 1;
                assert!(!it.policy_updated);
                assert_eq!(r.actor(), &k0, "a failed critic keeps the actor");
            }
        }
    }
    assert!(
        failed > 0,
        "these settings are meant to reach the stiff case"
    );
}

#[wasm_bindgen_test(unsupported = test)]
fn settings_defaults_round_trip_and_bad_input_is_refused() {
    for t in TaskName::ALL {
        let s = Settings::for_task(t);
        s.check().unwrap();
        // The defaults as JSON (the catalog's) read back as the params type.
        let json = serde_json::to_string(&s).unwrap();
        let back: FunctionApproximation = serde_json::from_str(&json).unwrap();
        assert_eq!(back.settings().unwrap(), s);
        // Missing fields take the task's own defaults.
        let partial: FunctionApproximation =
            serde_json::from_str(&format!("{{\"task\": \"{}\"}}", t.as_str())).unwrap();
        assert_eq!(partial.settings().unwrap(), s);
    }
    assert_eq!(Settings::default(), Settings::for_task(TaskName::Pendulum));
    let bogus = "{\"task\": \"lqr1\", \"bogus\": 1}";
    assert!(serde_json::from_str::<FunctionApproximation>(bogus).is_err());
    let bad = |f: &dyn Fn(&mut Settings), name: &str| {
        let mut s = Settings::for_task(TaskName::Lqr1);
        f(&mut s);
        let e = s.check().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    };
    bad(&|s| s.alpha = f64::NAN, "alpha");
    bad(&|s| s.samples = 1, "samples");
    bad(&|s| s.iterations = 0, "iterations");
    bad(&|s| s.runs = 0, "runs");
    bad(&|s| s.restart = 0.9, "restart");
    bad(&|s| s.features = 7, "features");
    bad(&|s| s.variance_floor = 0.0, "variance_floor");
    bad(&|s| s.softmax_ridge = 0.0, "softmax_ridge");
    bad(&|s| s.model_expectation = true, "model_expectation");
    bad(&|s| s.softmax_ridge = 1e-9, "softmax_ridge");
    bad(&|s| s.whole_cycles = true, "whole_cycles");
    bad(&|s| s.temperature = Temperature::Fixed { eta: -1.0 }, "eta");
    bad(
        &|s| {
            s.temperature = Temperature::TrustRegion {
                epsilon: 0.1,
                decay: 1.0,
                epsilon_min: 0.5,
            }
        },
        "epsilon_min",
    );
    bad(
        &|s| {
            s.temperature = Temperature::Schedule {
                eta0: 1.0,
                decay: 2.0,
            }
        },
        "decay",
    );
    assert!(SampleDual::new(&[0.0; 3], &[1.0, f64::NAN, 0.0], 1).is_err());
    assert!(Gaussian::new(vec![1.0], vec![0.0], vec![-1.0]).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn report_serialises_runs_bands_and_a_replayable_rollout() {
    let mut s = Settings::for_task(TaskName::Lqr1);
    s.runs = 3;
    s.iterations = 4;
    let rep = eppo::approx::run(&s.check().unwrap(), &mut Execution::new()).unwrap();
    assert_eq!(rep.iterations.len(), 4);
    assert_eq!(rep.summary.exact_average_reward_mean.mean.len(), 4);
    assert!(rep.summary.exact_average_reward_mean.ci95[3].unwrap() > 0.0);
    let jstar = rep.optimal_average_reward.unwrap();
    assert!(jstar < 0.0 && rep.optimal_gain.as_ref().unwrap().len() == 1);
    let v: serde_json::Value = serde_json::to_value(&rep).unwrap();
    for key in [
        "eta",
        "lambda",
        "divergence",
        "batch_average_reward",
        "exact_average_reward",
        "exact_average_reward_mean",
    ] {
        assert!(
            v["iterations"][0][key].is_number(),
            "{key}: {}",
            v["iterations"][0]
        );
    }
    for key in ["K", "k", "Sigma"] {
        assert!(v["iterations"][0]["actor"][key].is_array(), "{key}");
    }
    // The LQR rollout replays with x' = Ax + Bu, reward −(Qx² + Ru²).
    let steps = &rep.rollout.steps;
    assert_eq!(steps.len(), 200);
    for w in steps.windows(2) {
        let (x, u) = (w[0].state[0], w[0].action[0]);
        assert!((w[1].state[0] - (0.9 * x + u)).abs() < 1e-15);
        assert!((w[0].reward + x * x + 0.1 * u * u).abs() < 1e-15);
    }
    // The pendulum rollout replays with the gymnasium step.
    let mut s = Settings::for_task(TaskName::Pendulum);
    (s.runs, s.iterations, s.samples) = (1, 1, 500);
    let rep = eppo::approx::run(&s.check().unwrap(), &mut Execution::new()).unwrap();
    let p = Pendulum::default();
    assert_eq!(rep.rollout.steps[0].state, vec![std::f64::consts::PI, 0.0]);
    for w in rep.rollout.steps.windows(2) {
        let (r, th, dot) = p.step(w[0].state[0], w[0].state[1], w[0].action[0]);
        assert_eq!((r, th, dot), (w[0].reward, w[1].state[0], w[1].state[1]));
    }
    // Bad settings are refused before anything runs.
    s.samples = 0;
    assert!(s.check().is_err());
}

/// Runs on threads are merged in run order: the same report as one thread,
/// bit for bit, and the pendulum grid has its documented axes.
#[wasm_bindgen_test(unsupported = test)]
fn threaded_runs_equal_the_serial_report_and_the_grid_has_its_axes() {
    let s = Settings {
        samples: 200,
        iterations: 3,
        runs: 3,
        ..Settings::for_task(TaskName::Lqr1)
    };
    let serial = serde_json::to_string(
        &eppo::approx::run(&s.check().unwrap(), &mut Execution::new()).unwrap(),
    )
    .unwrap();
    let threaded =
        eppo::approx::run(&s.check().unwrap(), &mut Execution::new().threads(2)).unwrap();
    assert_eq!(serial, serde_json::to_string(&threaded).unwrap());
    let stop = std::sync::atomic::AtomicBool::new(true);
    assert!(matches!(
        eppo::approx::run(&s.check().unwrap(), &mut Execution::new().cancel_on(&stop)),
        Err(eppo::Error::Cancelled)
    ));
    let p = Settings {
        samples: 200,
        features: 10,
        ..Settings::for_task(TaskName::Pendulum)
    };
    let r = Runner::new(&p.check().unwrap(), 0).unwrap();
    let g = eppo::approx::pendulum_grid(&r, 3).unwrap();
    assert_eq!(
        g.theta,
        vec![-std::f64::consts::PI, 0.0, std::f64::consts::PI]
    );
    assert_eq!(g.theta_dot, vec![-8.0, 0.0, 8.0]);
    assert_eq!(g.value[4].to_bits(), r.value(&[0.0, 0.0]).to_bits());
    assert_eq!(
        g.mean_action[4].to_bits(),
        r.mean_action(&[0.0, 0.0])[0].to_bits()
    );
    assert!(eppo::approx::pendulum_grid(&r, 1).is_err());
    let l = Runner::new(&s.check().unwrap(), 0).unwrap();
    assert!(eppo::approx::pendulum_grid(&l, 3).is_err());
}

/// Every α class on a real batch: the pendulum's and lqr2's first batches
/// (N = 5000) under the trust region ε = 0.1. At α ≪ 0 the best samples
/// take their weight from a gap of 10⁻³⁰ to the domain edge, at α ≫ 1
/// samples sit beside the κ kinks; the solve must converge anyway, and its
/// answer is checked here from ρ alone, in the batch's own units: D = ε,
/// Σρ = 1, the stationarity of G in w (`Σ ρ_t Δφ_t/σ_j + ν w_j σ_j/σ_r = 0`
/// per standardised column), and eq. (7) `ρ_t = b f*'((A_t − λ)/η)` on the
/// side of the base weight where that map is well conditioned
/// (`|d ln f*'/dy| ≤ 1`: y ≤ 0 for α < 1, y ≥ 0 for α > 1), with `κ ≥ 0`
/// (y at or below the kink) on the clamped samples.
#[wasm_bindgen_test(unsupported = test)]
fn the_critic_converges_at_every_alpha_class_and_rho_certifies_it() {
    use eppo::approx::critic::{CRITIC_RIDGE, GRAD_TOL};
    for task in [TaskName::Pendulum, TaskName::Lqr2] {
        let s = Settings::for_task(task);
        let mut r = Runner::new(&s.check().unwrap(), 0).unwrap();
        let b = r.sample();
        let n = b.rewards.len();
        let d = b.dphi.len() / n;
        let nf = n as f64;
        let sd = |v: &dyn Fn(usize) -> f64| {
            let m = (0..n).map(v).sum::<f64>() / nf;
            ((0..n).map(|t| (v(t) - m).powi(2)).sum::<f64>() / nf).sqrt()
        };
        let sr = sd(&|t| b.rewards[t]);
        for alpha in [-100.0, -10.0, -3.0, 10.0, 100.0] {
            let mut dual = SampleDual::new(&b.dphi, &b.rewards, d).unwrap();
            let sol = dual.solve(alpha, Step::TrustRegion(0.1), &vec![0.0; d], None);
            let at = format!("{task:?}, α = {alpha}");
            assert!(sol.termination.converged(), "{at}: {:?}", sol.termination);
            assert!(sol.gradient_norm <= GRAD_TOL, "{at}: {}", sol.gradient_norm);
            assert!(
                (sol.divergence - 0.1).abs() <= 1e-9,
                "{at}: D = {}",
                sol.divergence
            );
            assert!((sol.rho.iter().sum::<f64>() - 1.0).abs() <= 1e-12, "{at}");
            assert!(sol.rho.iter().all(|&p| p >= 0.0), "{at}");
            for j in 0..d {
                let sj = sd(&|t| b.dphi[t * d + j]);
                let flow: f64 = (0..n).map(|t| sol.rho[t] * b.dphi[t * d + j]).sum();
                let g = flow / sj + CRITIC_RIDGE * sol.w[j] * sj / sr;
                assert!(g.abs() <= 1e-8, "{at}: ∂G/∂w̃_{j} = {g:e}");
            }
            let mut checked = 0;
            for t in 0..n {
                let a: f64 =
                    b.rewards[t] + (0..d).map(|j| sol.w[j] * b.dphi[t * d + j]).sum::<f64>();
                let y = (a - sol.lambda) / sol.eta;
                if sol.rho[t] == 0.0 {
                    let kink = -1.0 / (alpha - 1.0);
                    assert!(alpha > 1.0 && y <= kink + 1e-9, "{at}: clamped at y = {y}");
                } else if (alpha < 1.0) == (y <= 0.0) {
                    let want = eppo::core::divergence::conj_prime(alpha, y) / nf;
                    assert!(
                        (sol.rho[t] - want).abs() <= 1e-6 * want,
                        "{at}: ρ_{t} = {:e} against {want:e}",
                        sol.rho[t]
                    );
                    checked += 1;
                }
            }
            assert!(checked > n / 10, "{at}: only {checked} samples checked");
        }
    }
}

/// lqr1 at α = −100 on seeds where flat samples (r ≫ 1, f'' ≈ 0) once
/// outnumbered the constraints and left the primal's Newton system singular.
#[wasm_bindgen_test(unsupported = test)]
fn lqr1_at_alpha_minus_100_converges_in_every_iteration() {
    use eppo::approx::critic::DECREMENT_GRAD_MAX;
    for (alpha, seed) in [(-100.0, 2), (-100.0, 4)] {
        let s = Settings {
            alpha,
            seed,
            ..Settings::for_task(TaskName::Lqr1)
        };
        let mut run = Runner::new(&s.check().unwrap(), 0).unwrap();
        for i in 0..s.iterations {
            let it = run.step().unwrap();
            let at = format!("α = {alpha}, seed {seed}, iteration {i}");
            assert!(
                it.critic_termination.converged(),
                "{at}: {:?}",
                it.critic_termination
            );
            assert!(it.policy_updated, "{at}");
            assert!(it.critic_gradient_norm <= DECREMENT_GRAD_MAX, "{at}");
        }
    }
}
