//! Runs spread over threads give the same bits as one thread, and as the
//! serial code before the runs were parallelised.

use eppo::envs::EnvName;
use eppo::policy_iteration::{self, Fit, Mode, Temperature};
use eppo::regret::{self, Learner};
use wasm_bindgen_test::wasm_bindgen_test;

/// FNV-1a over the bit patterns: equal digests mean equal bits (up to an
/// astronomically unlikely collision).
fn digest(xs: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in xs {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn small_regret() -> regret::Config {
    regret::Config {
        runs: 24,
        horizon: 300,
        seed: 7,
        ..regret::Config::default()
    }
}

const LEARNERS: [Learner; 4] = [
    Learner::Alpha(0.5),
    Learner::Alpha(-2.0),
    Learner::Alpha(10.0),
    Learner::Ucb,
];

fn sampled_frozenlake() -> policy_iteration::Config {
    let p = EnvName::Frozenlake.preset();
    policy_iteration::Config {
        alpha: 0.5,
        temperature: Temperature::Schedule {
            eta0: p.eta0,
            decay: p.decay,
        },
        mode: Mode::Sampled { samples: 300 },
        // The fit the digests were taken with (the sampled mode before the
        // proximal fit became the default).
        fit: Fit::Ml,
        seed: 3,
    }
}

fn pi_digests(out: &policy_iteration::Runs) -> [u64; 3] {
    let first: Vec<f64> = out
        .first
        .iter()
        .flat_map(|it| {
            it.policy
                .iter()
                .copied()
                .chain([it.average_reward, it.eta, it.lambda])
        })
        .collect();
    [
        digest(&out.mean_average_reward),
        digest(&out.ci95),
        digest(&first),
    ]
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_curves_are_bit_identical_for_one_two_and_four_threads() {
    let cfg = small_regret();
    for l in LEARNERS {
        let one = regret::regret_threads(&cfg, l, 1, |_| true).unwrap();
        for threads in [2, 4] {
            let many = regret::regret_threads(&cfg, l, threads, |_| true).unwrap();
            assert_eq!(
                digest(&one.mean),
                digest(&many.mean),
                "{l:?}, {threads} threads"
            );
            assert_eq!(
                digest(&one.ci95),
                digest(&many.ci95),
                "{l:?}, {threads} threads"
            );
        }
    }
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_pieces_merged_in_run_order_give_the_whole_curve() {
    // The split the page's worker pool makes: ranges of runs, concatenated.
    let cfg = small_regret();
    let l = Learner::Alpha(0.5);
    let whole = regret::regret(&cfg, l).unwrap();
    let mut flat = Vec::new();
    for range in [0..5, 5..5, 5..17, 17..24] {
        for c in regret::regret_runs(&cfg, l, range).unwrap() {
            flat.extend(c);
        }
    }
    let merged = regret::curve_from_runs(&cfg, &flat).unwrap();
    assert_eq!(digest(&whole.mean), digest(&merged.mean));
    assert_eq!(digest(&whole.ci95), digest(&merged.ci95));
}

#[wasm_bindgen_test(unsupported = test)]
fn regret_pieces_out_of_range_or_short_are_errors() {
    let cfg = small_regret();
    let l = Learner::Ucb;
    assert!(regret::regret_runs(&cfg, l, 20..25).is_err());
    #[allow(clippy::reversed_empty_ranges)]
    let backwards = 5..3;
    assert!(regret::regret_runs(&cfg, l, backwards).is_err());
    assert!(regret::curve_from_runs(&cfg, &[0.0; 300]).is_err());
    assert!(regret::regret_runs(&cfg, Learner::Alpha(f64::NAN), 0..1).is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn a_cancelled_parallel_regret_is_an_error() {
    let cfg = small_regret();
    let r = regret::regret_threads(&cfg, Learner::Ucb, 2, |done| done < 5);
    assert!(r.is_err());
}

#[wasm_bindgen_test(unsupported = test)]
fn policy_iteration_runs_are_bit_identical_for_one_two_and_four_threads() {
    let mdp = EnvName::Frozenlake.build();
    let cfg = sampled_frozenlake();
    let one = policy_iteration::run_threads(&mdp, cfg, 6, 5, 1, |_| true).unwrap();
    for threads in [2, 4] {
        let many = policy_iteration::run_threads(&mdp, cfg, 6, 5, threads, |_| true).unwrap();
        assert_eq!(pi_digests(&one), pi_digests(&many), "{threads} threads");
    }
    let mut seen = Vec::new();
    let stopped = policy_iteration::run_threads(&mdp, cfg, 6, 5, 2, |d| {
        seen.push(d);
        d < 2
    });
    assert!(stopped.is_err());
    assert_eq!(seen, [1, 2]);
}

/// The digests of the serial code before the runs loops were parallelised,
/// natively (glibc's exp/ln; wasm's libm may differ in the last bit): the
/// regret curves from commit 82566e6; the policy-iteration runs re-pinned when
/// the exact-mode fixes changed the sampled solver's path (the ml fit), and
/// again for issue 9 (the primal solved for Δy; batches of whole cycles).
#[cfg(not(target_arch = "wasm32"))]
#[test]
fn results_equal_the_serial_code_before_parallelisation() {
    let cfg = small_regret();
    let main: [(u64, u64); 4] = [
        (0x3706_7ac7_2e43_046a, 0x894a_245b_3ff4_a0d4),
        (0xc360_f23b_e3ff_bdc1, 0x264d_fd55_351f_28e2),
        (0x01c8_6976_cfd8_4100, 0x42a2_d359_afd5_ef34),
        (0x07a0_daeb_c347_b876, 0x4cfa_171e_d089_671a),
    ];
    for (l, (mean, ci)) in LEARNERS.into_iter().zip(main) {
        for threads in [1, 2] {
            let c = regret::regret_threads(&cfg, l, threads, |_| true).unwrap();
            assert_eq!((digest(&c.mean), digest(&c.ci95)), (mean, ci), "{l:?}");
        }
    }
    let mdp = EnvName::Frozenlake.build();
    for threads in [1, 2] {
        let out =
            policy_iteration::run_threads(&mdp, sampled_frozenlake(), 6, 5, threads, |_| true)
                .unwrap();
        assert_eq!(
            pi_digests(&out),
            [
                0xc8f5_a7be_1179_b370,
                0xfb55_f9a6_4b94_3637,
                0xc9e3_dcab_fec6_b0bd
            ]
        );
    }
}
