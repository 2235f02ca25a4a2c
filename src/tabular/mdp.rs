//! Tabular MDPs in the average-reward setting: validation, the long-run state
//! distribution of a policy from the start state, its gain, and the optimal gain.
//!
//! A policy is a flat row-major `S × A` table, `π[s·A + a] = π(a|s)`.
//!
//! Public: [`Mdp`] (built and validated from [`Outcome`]s) with what a caller
//! asks of it, the [`Optimum`] it reports, and the size limit [`MAX_PAIRS`]
//! the range table quotes; the tolerances stay inside.

use crate::core::error::{DistributionReason, Error, MdpReason, Unconverged, VectorReason};
use serde::{Deserialize, Serialize};

/// Tolerance on `|Σ p − 1|` of a transition row.
pub(crate) const ROW_TOL: f64 = 1e-12;
/// The largest MDP accepted (states × actions), so that dense solves stay fast.
pub const MAX_PAIRS: usize = 1024;

/// One outcome of an action: with probability `p`, reward `reward` and next state `next`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Its probability `p(s', r | s, a)`.
    pub p: f64,
    /// The next state s'.
    pub next: usize,
    /// The reward r received on the way.
    pub reward: f64,
}

/// A validated tabular MDP.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mdp {
    states: usize,
    actions: usize,
    start: usize,
    transitions: Vec<Vec<Vec<Outcome>>>,
    #[serde(skip)]
    reward: Vec<f64>,
}

impl Mdp {
    /// Builds an MDP from `transitions[s][a]`, a list of outcomes per pair.
    ///
    /// # Errors
    /// `Error::Mdp` naming the offending row: wrong counts, an index out of
    /// range, a non-finite or negative probability, a non-finite reward, or a
    /// row not summing to 1 within 1e-12.
    pub fn new(start: usize, transitions: Vec<Vec<Vec<Outcome>>>) -> Result<Mdp, Error> {
        let states = transitions.len();
        if states == 0 {
            return Err(Error::Mdp(MdpReason::NoState));
        }
        let actions = transitions[0].len();
        if actions == 0 {
            return Err(Error::Mdp(MdpReason::NoAction));
        }
        if states * actions > MAX_PAIRS {
            return Err(Error::Mdp(MdpReason::TooManyPairs {
                states,
                actions,
                limit: MAX_PAIRS,
            }));
        }
        if start >= states {
            return Err(Error::Mdp(MdpReason::StartOutside { start, states }));
        }
        let mut reward = Vec::with_capacity(states * actions);
        for (s, row) in transitions.iter().enumerate() {
            if row.len() != actions {
                return Err(Error::Mdp(MdpReason::Ragged {
                    state: s,
                    actions: row.len(),
                    expected: actions,
                }));
            }
            for (a, outs) in row.iter().enumerate() {
                if outs.is_empty() {
                    return Err(Error::Mdp(MdpReason::NoOutcome {
                        state: s,
                        action: a,
                    }));
                }
                let mut total = 0.0;
                let mut r = 0.0;
                for o in outs {
                    if !o.p.is_finite() || o.p < 0.0 {
                        return Err(Error::Mdp(MdpReason::Probability {
                            state: s,
                            action: a,
                            p: o.p,
                        }));
                    }
                    if o.next >= states {
                        return Err(Error::Mdp(MdpReason::NextOutside {
                            state: s,
                            action: a,
                            next: o.next,
                            states,
                        }));
                    }
                    if !o.reward.is_finite() {
                        return Err(Error::Mdp(MdpReason::Reward {
                            state: s,
                            action: a,
                            reward: o.reward,
                        }));
                    }
                    total += o.p;
                    r += o.p * o.reward;
                }
                if (total - 1.0).abs() > ROW_TOL {
                    return Err(Error::Mdp(MdpReason::RowSum {
                        state: s,
                        action: a,
                        total,
                    }));
                }
                reward.push(r);
            }
        }
        Ok(Mdp {
            states,
            actions,
            start,
            transitions,
            reward,
        })
    }

    /// Number of states S.
    pub fn states(&self) -> usize {
        self.states
    }
    /// Number of actions A (the same in every state).
    pub fn actions(&self) -> usize {
        self.actions
    }
    /// The start state, from which long-run distributions and gains are taken.
    pub fn start(&self) -> usize {
        self.start
    }
    /// The outcomes of action `a` in state `s`.
    pub fn outcomes(&self, s: usize, a: usize) -> &[Outcome] {
        &self.transitions[s][a]
    }
    /// All outcome lists, `transitions()[s][a]`.
    pub fn transitions(&self) -> &[Vec<Vec<Outcome>>] {
        &self.transitions
    }
    /// Expected rewards `R(s, a) = Σ p·r`, flat `S × A`.
    pub fn rewards(&self) -> &[f64] {
        &self.reward
    }

    /// The uniform policy.
    pub fn uniform_policy(&self) -> Vec<f64> {
        vec![1.0 / self.actions as f64; self.states * self.actions]
    }

    /// Checks that `policy` is an `S × A` table of distributions.
    ///
    /// # Errors
    /// Wrong length, or a row that is not a distribution (names the state).
    pub(crate) fn check_policy(&self, policy: &[f64]) -> Result<(), Error> {
        if policy.len() != self.states * self.actions {
            return Err(Error::Vector {
                name: "policy",
                reason: VectorReason::PolicyShape {
                    len: policy.len(),
                    states: self.states,
                    actions: self.actions,
                },
            });
        }
        for (s, row) in policy.chunks(self.actions).enumerate() {
            let ok = row.iter().all(|p| p.is_finite() && *p >= 0.0)
                && (row.iter().sum::<f64>() - 1.0).abs() <= crate::core::error::DISTRIBUTION_TOL;
            if !ok {
                return Err(Error::NotDistribution {
                    name: "policy",
                    reason: DistributionReason::Row {
                        state: s,
                        row: row.to_vec(),
                    },
                });
            }
        }
        Ok(())
    }

    /// The state-to-state matrix `P_π(s'|s)`, row-major `S × S`.
    fn chain(&self, policy: &[f64]) -> Vec<f64> {
        let n = self.states;
        let mut p = vec![0.0; n * n];
        for s in 0..n {
            for a in 0..self.actions {
                let pa = policy[s * self.actions + a];
                if pa > 0.0 {
                    for o in &self.transitions[s][a] {
                        p[s * n + o.next] += pa * o.p;
                    }
                }
            }
        }
        p
    }

    /// The long-run (Cesàro) state distribution of `policy` started in the
    /// start state: `μ = lim (1/N) Σ_n e_start P_πⁿ`. For a unichain policy this
    /// is its stationary distribution. In general it mixes the stationary
    /// distributions of the closed classes reachable from the start, weighted
    /// by the probability of ending in each.
    ///
    /// # Errors
    /// An invalid policy; a numerically singular class (does not happen for
    /// row-stochastic chains, but is reported rather than returned as NaN).
    pub fn stationary(&self, policy: &[f64]) -> Result<Vec<f64>, Error> {
        self.check_policy(policy)?;
        long_run(&self.chain(policy), self.states, self.start)
    }

    /// The gain `J(π) = Σ_s μ(s) Σ_a π(a|s) R(s, a)`.
    ///
    /// # Errors
    /// As [`Mdp::stationary`].
    pub fn gain(&self, policy: &[f64]) -> Result<f64, Error> {
        let mu = self.stationary(policy)?;
        Ok(self.gain_with(&mu, policy))
    }

    /// `Σ_s μ(s) Σ_a π(a|s) R(s, a)` for a given `μ`.
    pub(crate) fn gain_with(&self, mu: &[f64], policy: &[f64]) -> f64 {
        let mut j = 0.0;
        for (s, &m) in mu.iter().enumerate() {
            if m > 0.0 {
                for a in 0..self.actions {
                    let i = s * self.actions + a;
                    j += m * policy[i] * self.reward[i];
                }
            }
        }
        j
    }

    /// The optimal average reward from the start state, by relative value
    /// iteration on the aperiodic transform `P' = (P + I)/2` (same gains) over
    /// the states reachable from the start, stopped when the span of `T h − h`
    /// (which brackets the optimal gain for a communicating MDP) is below
    /// `1e-10·(1 + |J|)`. Unreachable states get action 0.
    ///
    /// # Errors
    /// `NoConvergence` after 10⁵ sweeps (a multichain MDP whose optimal gain
    /// depends on the state).
    pub fn optimal(&self) -> Result<Optimum, Error> {
        let (n, k) = (self.states, self.actions);
        let any_action = vec![1.0 / k as f64; n * k];
        let reach = reachable(&self.chain(&any_action), n, self.start);
        let live: Vec<usize> = (0..n).filter(|&s| reach[s]).collect();
        let mut h = vec![0.0; n];
        let mut th = vec![0.0; n];
        let mut best = vec![0usize; n];
        for sweep in 1..=100_000 {
            for &s in &live {
                let mut m = f64::NEG_INFINITY;
                for a in 0..k {
                    let ev: f64 = self.transitions[s][a].iter().map(|o| o.p * h[o.next]).sum();
                    let q = self.reward[s * k + a] + 0.5 * (ev + h[s]);
                    // Ties (within rounding) keep the lower action.
                    if a == 0 || q > m + 1e-13 * (1.0 + m.abs()) {
                        m = q;
                        best[s] = a;
                    }
                }
                th[s] = m;
            }
            let (lo, hi) = live
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &s| {
                    (lo.min(th[s] - h[s]), hi.max(th[s] - h[s]))
                });
            let gain = 0.5 * (lo + hi);
            if hi - lo <= 1e-10 * (1.0 + gain.abs()) {
                let mut policy = vec![0.0; n * k];
                for (s, &a) in best.iter().enumerate() {
                    policy[s * k + a] = 1.0;
                }
                return Ok(Optimum {
                    gain,
                    policy,
                    sweeps: sweep,
                });
            }
            let shift = th[self.start];
            for &s in &live {
                h[s] = th[s] - shift;
            }
        }
        Err(Error::NoConvergence(Unconverged::RelativeValueIteration))
    }
}

/// The optimal gain and a greedy optimal policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// The optimal gain `J* = max_π J(π)` from the start state, to
    /// `1e-10·(1 + |J*|)`.
    pub gain: f64,
    /// A deterministic policy attaining it, flat `S × A` (one 1 per row).
    pub policy: Vec<f64>,
    /// Relative value iteration sweeps taken.
    pub sweeps: usize,
}

/// The Cesàro limit of `e_start Pⁿ` for a row-stochastic `n × n` matrix.
fn long_run(p: &[f64], n: usize, start: usize) -> Result<Vec<f64>, Error> {
    let reach = reachable(p, n, start);
    let classes = closed_classes(p, n, &reach);
    let mut in_class = vec![usize::MAX; n];
    for (c, class) in classes.iter().enumerate() {
        for &s in class {
            in_class[s] = c;
        }
    }
    // Probability of ending in each class, from the transient reachable states.
    let transient: Vec<usize> = (0..n)
        .filter(|&s| reach[s] && in_class[s] == usize::MAX)
        .collect();
    let mut weight = vec![0.0; classes.len()];
    if in_class[start] != usize::MAX {
        weight[in_class[start]] = 1.0;
    } else {
        // State reduction (the GTH idea for absorption): censor the transient
        // states other than the start one by one, `P_ij += P_ik P_kj / s_k`
        // with `s_k = Σ_{j≠k} P_kj` the probability of leaving k; then the
        // start's remaining transitions, normalised, are the probabilities of
        // ending in each class. Only positive numbers are added, so a class
        // reached with probability 1e-200 is not lost to cancellation, which
        // made the solve of `(I − P_TT) x = P_T→c` report "singular".
        let mut a = p.to_vec();
        for k in 0..n {
            a[k * n + k] = 0.0;
        }
        for &k in transient.iter().filter(|&&k| k != start) {
            let leave: f64 = a[k * n..(k + 1) * n].iter().sum();
            if leave.is_nan() || leave <= 0.0 {
                return Err(Error::NoConvergence(Unconverged::Absorption));
            }
            for i in 0..n {
                let f = a[i * n + k] / leave;
                if i == k || f == 0.0 {
                    continue;
                }
                a[i * n + k] = 0.0;
                for j in 0..n {
                    if j != i && j != k {
                        a[i * n + j] += f * a[k * n + j];
                    }
                }
            }
            a[k * n..(k + 1) * n].fill(0.0);
        }
        let row = &a[start * n..(start + 1) * n];
        let total: f64 = row.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return Err(Error::NoConvergence(Unconverged::Absorption));
        }
        for (t, &q) in row.iter().enumerate() {
            if in_class[t] != usize::MAX {
                weight[in_class[t]] += q / total;
            }
        }
    }
    let mut mu = vec![0.0; n];
    for (class, &w) in classes.iter().zip(&weight) {
        if w <= 0.0 {
            continue;
        }
        let pi = class_stationary(p, n, class)?;
        for (&s, x) in class.iter().zip(pi) {
            mu[s] += w * x;
        }
    }
    let total: f64 = mu.iter().sum();
    for x in &mut mu {
        *x /= total;
    }
    Ok(mu)
}

/// Stationary distribution of an irreducible closed class by the
/// Grassmann–Taksar–Heyman elimination: states are censored out one at a time
/// from the last, `P_ij += P_ik P_kj / s_k` with `s_k = Σ_{j<k} P_kj`, and π is
/// rebuilt forwards, `π_k = Σ_{i<k} π_i P_ik / s_k`. It only adds and divides
/// positive numbers (`s_k` is the probability of leaving k downwards, not
/// `1 − P_kk`), so it keeps full relative accuracy when the class is nearly
/// decomposable: a policy that gives an action probability 1e-200 links two
/// parts of the class by such a transition, and the Gaussian elimination of
/// `π(P − I) = 0` used before lost that link to cancellation and reported the
/// class as singular.
fn class_stationary(p: &[f64], n: usize, class: &[usize]) -> Result<Vec<f64>, Error> {
    let m = class.len();
    let mut a = vec![0.0; m * m];
    for (i, &si) in class.iter().enumerate() {
        for (j, &sj) in class.iter().enumerate() {
            if i != j {
                a[i * m + j] = p[si * n + sj];
            }
        }
    }
    let mut out = vec![0.0; m];
    for k in (1..m).rev() {
        let s: f64 = a[k * m..k * m + k].iter().sum();
        if s.is_nan() || s <= 0.0 {
            return Err(Error::NoConvergence(Unconverged::Stationary));
        }
        out[k] = s;
        for i in 0..k {
            let f = a[i * m + k] / s;
            if f != 0.0 {
                for j in 0..k {
                    a[i * m + j] += f * a[k * m + j];
                }
            }
        }
    }
    let mut pi = vec![0.0; m];
    pi[0] = 1.0;
    for k in 1..m {
        pi[k] = (0..k).map(|i| pi[i] * a[i * m + k]).sum::<f64>() / out[k];
    }
    let total: f64 = pi.iter().sum();
    Ok(pi.into_iter().map(|x| x / total).collect())
}

fn reachable(p: &[f64], n: usize, start: usize) -> Vec<bool> {
    let mut seen = vec![false; n];
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(s) = stack.pop() {
        for t in 0..n {
            if p[s * n + t] > 0.0 && !seen[t] {
                seen[t] = true;
                stack.push(t);
            }
        }
    }
    seen
}

/// The closed communicating classes among the `reach`able states: a state is
/// in one when every state it reaches also reaches it back.
fn closed_classes(p: &[f64], n: usize, reach: &[bool]) -> Vec<Vec<usize>> {
    let from: Vec<Vec<bool>> = (0..n)
        .map(|s| {
            if reach[s] {
                reachable(p, n, s)
            } else {
                Vec::new()
            }
        })
        .collect();
    let mut assigned = vec![false; n];
    let mut classes = Vec::new();
    for s in 0..n {
        if !reach[s] || assigned[s] {
            continue;
        }
        let closed = (0..n).all(|t| !from[s][t] || from[t][s]);
        if closed {
            let class: Vec<usize> = (0..n).filter(|&t| from[s][t]).collect();
            for &t in &class {
                assigned[t] = true;
            }
            classes.push(class);
        }
    }
    classes
}
