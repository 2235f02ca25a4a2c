//! The primal of paper eq. (6), solved in the weights `r = ρ/ρ₀` by a
//! primal-dual (infeasible-start) Newton method whose multipliers are the
//! values (V in a table, or the critic's weights w) and λ. The tabular step
//! and the sample-based critic of §3.4 share it.
//!
//! Over pairs (or samples) `i` with base mass `bᵢ = ρ₀ᵢ > 0`, reward `Rᵢ` and
//! `qᵢ = (∂A(i)/∂V, −1)` (the advantage's coefficients on the unknown values
//! and on λ, so `A_V(i) − λ = Rᵢ + qᵢ·y` with `y = (V, λ)`; for the critic
//! `∂A(i)/∂w = Δφᵢ`) and a ridge `ν ≥ 0` on the values:
//!
//! `maximise Φ(r) = Σ bᵢ rᵢ Rᵢ − η Σ bᵢ f_α(rᵢ)`
//! `subject to h(r, y) = Σ bᵢ rᵢ qᵢ + e_λ + ν (V, 0) = 0` (flow balance and
//! `Σ ρ = 1`; with ν > 0 this is the optimality in V of the dual with the
//! ridge `(ν/2)‖V‖²`), `r ≥ 0`.
//!
//! Its KKT conditions are paper eq. (7): `η f_α'(rᵢ) = A_V(i) − λ + κᵢ` with
//! `κᵢ ≥ 0`, `κᵢ rᵢ = 0`. For α ≤ 1 the bound never binds (`f_α' → −∞` at 0,
//! and for α ≤ 0 `f_α` itself is a barrier); for α > 1 it does (ε-elimination)
//! and is handled by a log barrier `μ Σ bᵢ ln rᵢ` with μ → 0 (then `κᵢ = μ/rᵢ`),
//! followed by a polish on the reduced problem with the clamped pairs at
//! exactly `rᵢ = 0`, where `κᵢ = −η/(α−1) − (A_V(i) − λ) ≥ 0` is checked.
//!
//! Why the primal: in the dual over V the weights `f*'((A_V − λ)/η)` of pairs
//! far from `r = 1` (α ≪ 0: the best pairs, r ≫ 1; α ≫ 1: partially reduced
//! pairs near the kink) need advantages resolved below float spacing. Here the
//! weights are the unknowns; the flow balance is evaluated from r directly.
//!
//! A Newton step with `cᵢ = Rᵢ − η f'(rᵢ) + μ/rᵢ` and `dᵢ = η f''(rᵢ) + μ/rᵢ²`
//! solves `cᵢ + qᵢ·y⁺ = dᵢ Δrᵢ`, `h + Σ bᵢ qᵢ Δrᵢ = 0`. Pairs with moderate
//! curvature are eliminated (`Δrᵢ = (cᵢ + qᵢ·y⁺)/dᵢ`) into the (S+1)-sized
//! Schur complement `Σ (bᵢ/dᵢ) qᵢqᵢᵀ`; "flat" pairs (`η/dᵢ` above
//! [`FLAT_RATIO`], whose `1/dᵢ` would amplify the rounding of `qᵢ·y⁺` into r)
//! stay unknowns `wᵢ = bᵢ Δrᵢ` of an augmented system
//! `[[M, Q_Fᵀ], [Q_F, −diag(dᵢ/bᵢ)]]`, solved by LU with one round of
//! iterative refinement. The system is solved for `Δy = y⁺ − y` (right-hand
//! side `gᵢ = cᵢ + qᵢ·y`), so its rounding shrinks with the step, and the line
//! search tests Armijo on the exact-penalty merit `Φ_μ − ν‖h‖₁`, `ν = 2‖y⁺‖∞`.

use crate::core::divergence::{conj_prime, f, f_prime, f_second};
use crate::core::termination::Termination;
use crate::numerics::fastmath;
use crate::numerics::linalg::{max_abs, max_scaled, rank_one_upper_bordered, Lu};

/// `η/dᵢ` (the inverse relative curvature, 1 at `r = 1` without barrier)
/// above which a pair is kept as an unknown of the Newton system.
const FLAT_RATIO: f64 = 1e3;
/// The most flat pairs kept as unknowns with dense rows (see `direction`).
const FLAT_MAX: usize = 64;
/// Fraction of the distance to `r = 0` a step may go (fraction to boundary).
const TO_BOUNDARY: f64 = 0.995;
/// With `steep_roots` and α < 1, the fraction of its weight a step may take
/// from a sample (see `line_search`).
const STEEP_SHRINK: f64 = 0.5;
/// The first barrier weight, relative to η (α > 1).
const MU_START: f64 = 1e-1;
/// The first barrier weight from a start near the solution.
const MU_START_WARM: f64 = 1e-5;
/// The barrier weight's reduction per centring.
const MU_FACTOR: f64 = 0.05;
/// The last barrier weight, relative to η, before the polish.
const MU_END: f64 = 1e-13;
/// A barrier problem counts as centred when `Λ² ≤ CENTRED·μ`.
const CENTRED: f64 = 0.1;
/// Converged (polish, or α ≤ 1) when the relative residual of eq. (7),
/// `max_i |cᵢ + qᵢ·y⁺|/scaleᵢ`, is below this (see
/// [`Primal::stationarity_residual`]) and the constraints hold: a
/// per-pair test, since the decrement weighs a pair by its mass bᵢ.
const STATIONARITY_TOL: f64 = 1e-13;
/// A residual below this also counts once Newton stalls at the rounding
/// floor (three steps without halving it) or no step improves Φ.
const STATIONARITY_ACCEPT: f64 = 1e-10;
/// Largest constraint residual `max |h|` of a converged solve (and below
/// which a point counts as feasible): above the rounding floor of h after a
/// step at large α and small η, where weights reach 1/ρ₀. The step's
/// certificate (in `step/mod.rs`) is from ρ itself.
const CONSTRAINT_TOL: f64 = 1e-10;
/// Largest scaled violation of `κᵢ ≥ 0` on a clamped pair accepted.
const KAPPA_TOL: f64 = 1e-9;
/// For α in `[ROOT_RESET_MIN_ALPHA, 1]` a pair whose Newton step crosses 0 is
/// sent to the root of its own eq. (7) (see `line_search`): it removes the
/// crawl at the fraction to the boundary for moderate α < 0 but costs steps
/// for α ≤ −10, where f*' is nearly flat and the reset lands far off.
const ROOT_RESET_MIN_ALPHA: f64 = -5.0;
/// The relative miss of Newton's model beyond which a pair on the steep
/// side of r = 1 is sent to its root (see `line_search`).
const ROOT_MISS: f64 = 0.1;
/// The largest flow residual at which pairs are sent to their roots (α < 1).
const ROOT_FEASIBLE: f64 = 1e-8;
/// Where a start's zero weights begin (a start must be interior): about
/// where the first warm barrier centres a clamped pair, `r ≈ μ/κ`.
const START_LIFT: f64 = MU_START_WARM;
/// The floor on `f''` of a second try at a Newton system that the first
/// could not factor: flat pairs (`f'' ≈ 0`, r ≫ 1 at α ≪ 0) outnumbering
/// the constraints leave it singular. A proximal term on the path only:
/// convergence is still measured on eq. (7) itself.
const CURVATURE_FLOOR: f64 = 1e-8;
/// Halvings of a step with root moves (α > 1) before Newton's own step.
const MERIT_HALVINGS: u32 = 4;
/// Rounds of iterative refinement of one Newton system at most.
const MAX_REFINE: u32 = 6;
/// Rounds of the polish (clamping pairs that Newton drives to 0, releasing
/// pairs whose κ is negative).
const MAX_POLISH: u32 = 8;

/// The problem data (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Problem<'a> {
    /// `ρ₀ᵢ > 0` per pair, summing to 1.
    pub base: &'a [f64],
    /// The expected reward `Rᵢ` per pair.
    pub reward: &'a [f64],
    /// `∂A(i)/∂V` over the `m` unknown values per pair (λ's −1 implied).
    pub rows: Rows<'a>,
    /// The number of unknown values.
    pub m: usize,
    /// The ridge ν on the values.
    pub ridge: f64,
    /// Send pairs on the steep side of r = 1 to their roots of eq. (7) when
    /// Newton's model falls short of them, instead of sending pairs whose
    /// step crosses 0 to theirs (see `line_search`).
    pub steep_roots: bool,
}

/// The coefficients `∂A(i)/∂V` of every pair.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Rows<'a> {
    /// `(unknown, coefficient)` lists (a table: a few values per pair).
    Sparse(&'a [Vec<(usize, f64)>]),
    /// Row-major `n × m` (features: every value in every row).
    Dense(&'a [f64]),
}

impl Problem<'_> {
    /// Calls `f(j, ∂A(i)/∂V_j)` for the nonzero coefficients of pair i.
    fn row(&self, i: usize, mut f: impl FnMut(usize, f64)) {
        match self.rows {
            Rows::Sparse(rows) => rows[i].iter().for_each(|&(j, c)| f(j, c)),
            Rows::Dense(x) => x[i * self.m..(i + 1) * self.m]
                .iter()
                .enumerate()
                .filter(|e| *e.1 != 0.0)
                .for_each(|(j, &c)| f(j, c)),
        }
    }
}

/// A primal solve's result.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Primal {
    /// `rᵢ = ρᵢ/ρ₀ᵢ`, exactly 0 on clamped pairs.
    pub r: Vec<f64>,
    /// `(V over the unknowns, λ)`.
    pub y: Vec<f64>,
    /// Newton steps taken.
    pub newton_steps: u32,
    /// Objective and residual evaluations (line searches included).
    pub evaluations: u32,
    /// `max |h(r)|` (flow over the unknown states and normalisation).
    pub constraint_residual: f64,
    /// `max_i |cᵢ + qᵢ·y|/scaleᵢ` over free pairs and `max(0, −κᵢ)/scaleᵢ` over
    /// clamped ones, with `scaleᵢ = η + |Rᵢ| + Σ|qᵢⱼ yⱼ|`: the relative error of
    /// eq. (7) and of dual feasibility.
    pub stationarity_residual: f64,
    /// Pairs with `rᵢ = 0` exactly.
    pub clamped: usize,
    /// How the solve ended; only `Converged` certifies `r`.
    pub termination: Termination,
}

/// Solves the primal from `start` (infeasible start where the flow does not
/// balance), with at most `max_steps` Newton steps and `max_evaluations`
/// evaluations of Φ.
pub(crate) fn solve(
    p: &Problem,
    alpha: f64,
    eta: f64,
    start: Start,
    max_steps: u32,
    max_evaluations: u32,
) -> Primal {
    let n = p.base.len();
    let (r, zero) = match start {
        Start::Cold => (vec![1.0; n], vec![false; n]),
        Start::Interior(r0) => (
            r0.iter()
                .map(|&x| {
                    if x > 0.0 && x.is_finite() {
                        x
                    } else {
                        START_LIFT
                    }
                })
                .collect(),
            vec![false; n],
        ),
        Start::ActiveSet(r0) => (
            r0.iter()
                .map(|&x| if x.is_finite() { x.max(0.0) } else { 1.0 })
                .collect(),
            r0.iter().map(|&x| x == 0.0).collect(),
        ),
    };
    let mut s = Solver {
        p,
        alpha,
        eta,
        r,
        y: vec![0.0; p.m + 1],
        zero,
        steps: 0,
        evaluations: 0,
        max_steps,
        max_evaluations,
        mu_start: match start {
            Start::Cold => MU_START,
            _ => MU_START_WARM,
        },
        polish_only: matches!(start, Start::ActiveSet(_)) && alpha > 1.0,
        nu: 0.0,
    };
    let termination = s.run();
    let constraint_residual = max_abs(&s.constraint());
    let stationarity_residual = s.stationarity();
    let clamped = s.zero.iter().filter(|&&z| z).count();
    let finite = s.r.iter().chain(&s.y).all(|x| x.is_finite());
    let termination = match termination {
        Termination::Converged if !finite => Termination::NotFinite,
        Termination::Converged
            if !(constraint_residual <= CONSTRAINT_TOL && stationarity_residual <= KAPPA_TOL) =>
        {
            Termination::LineSearchFailed
        }
        t => t,
    };
    Primal {
        r: s.r,
        y: s.y,
        newton_steps: s.steps,
        evaluations: s.evaluations,
        constraint_residual,
        stationarity_residual,
        clamped,
        termination,
    }
}

struct Solver<'a, 'b> {
    p: &'a Problem<'b>,
    alpha: f64,
    eta: f64,
    r: Vec<f64>,
    y: Vec<f64>,
    /// Pairs clamped at exactly 0 (polish phase only).
    zero: Vec<bool>,
    steps: u32,
    evaluations: u32,
    max_steps: u32,
    max_evaluations: u32,
    /// The first barrier weight, relative to η (α > 1).
    mu_start: f64,
    /// Start at the polish from the start's clamped set (α > 1).
    polish_only: bool,
    /// The merit's penalty weight, never lowered within a centring.
    nu: f64,
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Start<'a> {
    /// `r = 1` (feasible in exact mode, where ρ₀ is stationary).
    Cold,
    /// The weights of a nearby problem, zeros lifted to `START_LIFT`; for
    /// α > 1 the barrier starts at `MU_START_WARM`.
    Interior(&'a [f64]),
    /// The weights of a very nearby problem with its clamped set: for α > 1
    /// straight to the polish (which clamps and releases pairs).
    ActiveSet(&'a [f64]),
}

/// One Newton direction.
struct Step {
    dr: Vec<f64>,
    y: Vec<f64>,
    /// `Λ² = Σ bᵢ dᵢ Δrᵢ²`.
    decrement: f64,
    /// `Σ bᵢ cᵢ Δrᵢ`, the slope of Φ_μ along Δr.
    slope: f64,
    /// `max |h(r)|` at the point the step starts from.
    infeasibility: f64,
    /// `ν ‖h(r)‖₁` with `ν = 2 ‖y⁺‖∞`: the penalty term of the merit
    /// function `Φ_μ − ν ‖h‖₁` at the point the step starts from.
    penalty: f64,
    /// `max_i |cᵢ + qᵢ·y⁺|/scaleᵢ` at the point the step starts from.
    stationarity: f64,
}

enum Centre {
    Done,
    Stop(Termination),
}

impl Solver<'_, '_> {
    fn run(&mut self) -> Termination {
        if self.alpha <= 1.0 {
            return match self.centre(0.0, false) {
                Centre::Done => Termination::Converged,
                Centre::Stop(t) => t,
            };
        }
        // α > 1: path following on the barrier, then the polish at μ = 0.
        let mut mu = self.mu_start * self.eta;
        if self.polish_only {
            mu = MU_END * self.eta;
        } else {
            loop {
                if let Centre::Stop(t) = self.centre(mu, true) {
                    return t;
                }
                if mu <= MU_END * self.eta {
                    break;
                }
                mu = (mu * MU_FACTOR).max(MU_END * self.eta);
            }
            // At the centre, κᵢ = μ/rᵢ; a pair is clamped when κᵢ > η rᵢ.
            for i in 0..self.r.len() {
                if self.r[i] * self.r[i] < mu / self.eta {
                    self.zero[i] = true;
                    self.r[i] = 0.0;
                }
            }
        }
        for _ in 0..MAX_POLISH {
            if let Centre::Stop(t) = self.centre(0.0, false) {
                return t;
            }
            self.lift_unvisited();
            // Release the clamped pair whose κ is most negative, if any.
            let mut worst = (KAPPA_TOL, usize::MAX);
            for i in 0..self.r.len() {
                if self.zero[i] {
                    let (k, scale) = self.kappa(i);
                    if -k / scale > worst.0 {
                        worst = (-k / scale, i);
                    }
                }
            }
            if worst.1 == usize::MAX {
                return Termination::Converged;
            }
            self.zero[worst.1] = false;
            self.r[worst.1] = (mu / self.eta).sqrt();
        }
        Termination::IterationCap
    }

    /// Values of states that no free pair involves are free in the KKT
    /// system; set each to the smallest value that makes `κᵢ ≥ 0` on its
    /// clamped pairs, `V(s) ≥ (Rᵢ + Σ_{j≠s} aᵢⱼVⱼ − λ + η/(α−1))/(−aᵢₛ)`
    /// (a few sweeps, for chains of such states).
    fn lift_unvisited(&mut self) {
        // Dense rows involve every value in every pair.
        let Rows::Sparse(rows) = self.p.rows else {
            return;
        };
        let m = self.p.m;
        let mut free = vec![false; m];
        for (i, row) in rows.iter().enumerate() {
            if !self.zero[i] {
                for &(j, _) in row {
                    free[j] = true;
                }
            }
        }
        if free.iter().all(|&f| f) {
            return;
        }
        let lam = self.y[m];
        for _ in 0..4 {
            for (i, row) in rows.iter().enumerate() {
                // The pair's own state is its coefficient −1 + P(s|s, a) < 0.
                let Some(&(s, a_s)) = row.iter().find(|e| !free[e.0] && e.1 < 0.0) else {
                    continue;
                };
                let rest: f64 = row
                    .iter()
                    .filter(|e| e.0 != s)
                    .map(|&(j, c)| c * self.y[j])
                    .sum();
                let need = (self.p.reward[i] + rest - lam + self.eta / (self.alpha - 1.0)) / -a_s;
                if need > self.y[s] || !self.y[s].is_finite() {
                    self.y[s] = need;
                }
            }
        }
    }

    /// `κᵢ = η f'(0) − (A_V(i) − λ)` of a clamped pair and its scale.
    fn kappa(&self, i: usize) -> (f64, f64) {
        let (qy, mag) = self.qy(i, &self.y);
        let a = self.p.reward[i] + qy;
        (
            -self.eta / (self.alpha - 1.0) - a,
            self.eta + self.p.reward[i].abs() + mag,
        )
    }

    /// `qᵢ·y` and `Σ |qᵢⱼ yⱼ|`.
    fn qy(&self, i: usize, y: &[f64]) -> (f64, f64) {
        let lam = y[self.p.m];
        let (mut s, mut mag) = (-lam, lam.abs());
        self.p.row(i, |j, c| {
            s += c * y[j];
            mag += (c * y[j]).abs();
        });
        (s, mag)
    }

    /// `h(r, y)`: flow over the unknowns (plus the ridge), then `1 − Σ bᵢrᵢ`.
    fn constraint(&self) -> Vec<f64> {
        self.constraint_at(&self.r)
    }

    /// `h` at the weights `r` (see [`Solver::constraint`]).
    fn constraint_at(&self, r: &[f64]) -> Vec<f64> {
        let m = self.p.m;
        let mut h: Vec<f64> = self.y[..m].iter().map(|v| self.p.ridge * v).collect();
        h.push(0.0);
        let mut total = Neumaier::default();
        for (i, &ri) in r.iter().enumerate() {
            let rho = self.p.base[i] * ri;
            if rho != 0.0 {
                self.p.row(i, |j, c| h[j] += rho * c);
            }
            total.add(rho);
        }
        h[m] = 1.0 - total.sum();
        h
    }

    /// See [`Primal::stationarity_residual`].
    fn stationarity(&self) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..self.r.len() {
            let v = if self.zero[i] {
                let (k, scale) = self.kappa(i);
                (-k).max(0.0) / scale
            } else {
                let (qy, mag) = self.qy(i, &self.y);
                let fp = self.eta * f_prime(self.alpha, self.r[i]);
                let c = self.p.reward[i] - fp;
                (c + qy).abs() / (self.eta + self.p.reward[i].abs() + fp.abs() + mag)
            };
            if v.is_nan() {
                return f64::NAN;
            }
            worst = fastmath::max(worst, v);
        }
        worst
    }

    /// Newton steps on Φ_μ until the decrement is small (`barrier`: centred,
    /// `Λ² ≤ CENTRED·μ`; otherwise converged, see [`DECREMENT_TOL`]).
    fn centre(&mut self, mu: f64, barrier: bool) -> Centre {
        self.nu = 0.0;
        let mut stalls = 0;
        let mut last = f64::INFINITY;
        loop {
            let Some(step) = self
                .direction(mu, 0.0)
                .or_else(|| self.direction(mu, CURVATURE_FLOOR))
            else {
                return Centre::Stop(Termination::NotFinite);
            };
            let feasible = step.infeasibility <= CONSTRAINT_TOL;
            let measure = if barrier {
                step.decrement / mu
            } else {
                step.stationarity
            };
            if feasible && measure <= if barrier { CENTRED } else { STATIONARITY_TOL } {
                self.y = step.y;
                return Centre::Done;
            }
            let floor = !barrier && feasible && measure <= STATIONARITY_ACCEPT;
            if floor {
                stalls = if measure > 0.5 * last { stalls + 1 } else { 0 };
                if stalls >= 3 {
                    self.y = step.y;
                    return Centre::Done;
                }
            }
            last = measure;
            if self.steps >= self.max_steps || self.evaluations >= self.max_evaluations {
                return Centre::Stop(Termination::IterationCap);
            }
            self.steps += 1;
            if !self.line_search(&step, mu, barrier) {
                if floor {
                    self.y = step.y;
                    return Centre::Done;
                }
                return Centre::Stop(Termination::LineSearchFailed);
            }
            self.y = step.y;
        }
    }

    /// Takes the longest step along Δr that keeps r > 0 (fraction to the
    /// boundary) and, once feasible, satisfies Armijo on Φ_μ (within its
    /// rounding); while infeasible, any step with finite Φ_μ (each step of
    /// length t shrinks h by the factor 1 − t). In the polish (no barrier), a
    /// free pair that a full step would take below 0 is clamped instead.
    fn line_search(&mut self, step: &Step, mu: f64, barrier: bool) -> bool {
        let mut dr = step.dr.clone();
        if (ROOT_RESET_MIN_ALPHA..=1.0).contains(&self.alpha) && !self.p.steep_roots {
            // A pair whose linearised step crosses 0 (f' is steep near 0, so
            // the linear model overshoots) goes to the root of its own
            // stationarity equation with the new multipliers instead,
            // `r = f*'((Rᵢ + qᵢ·y⁺)/η)` (eq. 7, always > 0 in the domain),
            // rather than shrinking every pair's step to the fraction to the
            // boundary. The flow error this makes is repaired by the next
            // (infeasible-start) step. Not with `steep_roots` (samples): there
            // the reset pairs' flow error grew from 0.03 to 43 in one step at
            // α = −3 on the pendulum, and the solve diverged.
            for (i, x) in dr.iter_mut().enumerate() {
                if self.r[i] + *x <= 0.0 {
                    let w = conj_prime(
                        self.alpha,
                        (self.p.reward[i] + self.qy(i, &step.y).0) / self.eta,
                    );
                    if w.is_finite() && w > 0.0 && w < self.r[i] {
                        *x = w - self.r[i];
                    }
                }
            }
        }
        if self.p.steep_roots && self.alpha < 1.0 && step.infeasibility <= ROOT_FEASIBLE {
            // Below r = 1 Newton's linear model of `f_α' = (r^{α−1} − 1)/(α−1)`
            // moves r by only a factor `1 + 1/|α−1|` per step, while the root
            // of eq. (7) is well conditioned there (`|d ln f*'/dy| ≤ 1`). A
            // sample whose model falls short of its root by more than
            // `ROOT_MISS` goes to the root (or to r = 1 if the root lies
            // above), once the flow nearly balances: raising samples from an
            // unbalanced flow diverged at α = −100.
            for (i, x) in dr.iter_mut().enumerate() {
                let target = self.r[i] + *x;
                if target >= 1.0 {
                    continue;
                }
                let a = self.p.reward[i] + self.qy(i, &step.y).0;
                let root = conj_prime(self.alpha, a / self.eta);
                let goal = root.min(1.0);
                if !root.is_nan() && goal > self.r[i] && target < (1.0 - ROOT_MISS) * goal {
                    *x = goal - self.r[i];
                }
            }
        }
        if self.p.steep_roots && self.alpha > 1.0 {
            // Above r = 1 the model of `f_α'` overshoots the root of eq. (7)
            // (with its barrier term μ/r), and `f'' = r^{α−2}` then holds a
            // sample there, Newton bringing it down by a factor `1 − 1/(α−1)`
            // per step: a sample whose target exceeds its root (or 1, if the
            // root lies below) by more than `ROOT_MISS` goes there. In the
            // barrier, a sample whose step crosses 0 (f'' ≈ 0 below r = 1, so
            // `Δr ≈ gᵢ r²/μ`) goes to its root in (0, r) instead of cutting
            // every sample's step to the fraction to the boundary: at α = 100
            // on the pendulum that cut steps to ~10⁻² for hundreds of steps.
            for (i, x) in dr.iter_mut().enumerate() {
                let (r, target) = (self.r[i], self.r[i] + *x);
                if self.zero[i] || (target > 0.0 && target <= 1.0) || (target <= 0.0 && mu == 0.0) {
                    continue;
                }
                let a = self.p.reward[i] + self.qy(i, &step.y).0;
                if target <= 0.0 {
                    // G(r) < 0, and `f' ≥ f'(r)` below r puts G ≥ 0 at lo.
                    let lo = mu / (self.eta * f_prime(self.alpha, r) - a);
                    if lo > 0.0 && lo < r {
                        *x = self.barrier_root(a, mu, lo, r) - r;
                    }
                    continue;
                }
                let root = if mu == 0.0 {
                    conj_prime(self.alpha, a / self.eta)
                } else if a + mu <= 0.0 {
                    1.0 // G(1) = a + μ ≤ 0: the root lies below 1.
                } else {
                    let hi = conj_prime(self.alpha, (a + mu) / self.eta);
                    self.barrier_root(a, mu, 1.0, hi)
                };
                let goal = root.max(1.0);
                if !root.is_nan() && target > (1.0 + ROOT_MISS) * goal {
                    *x = goal - r;
                }
            }
        }
        // Root steps ignore how the others' moves shift y: at α = 100 they
        // can cycle (the flow residual stuck at 0.1 for 400 steps), so they
        // must raise the merit, or the step falls back to Newton's own.
        if self.p.steep_roots && self.alpha > 1.0 && dr != step.dr {
            if self.search(step, &dr, mu, barrier, true) {
                return true;
            }
            dr.clone_from(&step.dr);
        }
        self.search(step, &dr, mu, barrier, false)
    }

    /// The line search of [`Solver::line_search`] along `dr`; with `merit`, a
    /// few halvings from the longest step, each tested for an increase of the
    /// merit `Φ_μ − ν‖h‖₁`.
    fn search(&mut self, step: &Step, dr: &[f64], mu: f64, barrier: bool, merit: bool) -> bool {
        let mut t_max = 1.0f64;
        let mut blocked = Vec::new();
        // Below r = 1 the linear model of `f_α'` overshoots most: at
        // α = −100 one full step sent a sample's r from 0.61 to 0.0066, where
        // f'' = r^{α−2} ≈ 1e222 froze it for good.
        let reach = if self.p.steep_roots && self.alpha < 1.0 {
            STEEP_SHRINK
        } else {
            TO_BOUNDARY
        };
        for (i, (&r, &d)) in self.r.iter().zip(dr).enumerate() {
            if !self.zero[i] && d < 0.0 {
                if r + d <= 0.0 {
                    blocked.push(i);
                }
                t_max = fastmath::min(t_max, reach * r / -d);
            }
        }
        if !barrier && self.alpha > 1.0 && !blocked.is_empty() {
            for i in blocked {
                self.zero[i] = true;
                self.r[i] = 0.0;
            }
            return true;
        }
        let feasible = step.infeasibility <= CONSTRAINT_TOL;
        let (phi0, mag) = self.objective(&self.r, mu);
        let slack = 1e-14 * mag;
        self.nu = fastmath::max(self.nu, 2.0 * max_abs(&step.y));
        let nu = self.nu;
        // ‖h‖₁ costs a pass over the samples: only the merit test needs it.
        let merit0 = if merit {
            phi0 - nu * self.constraint().iter().map(|v| v.abs()).sum::<f64>()
        } else {
            0.0
        };
        let mut t = t_max;
        let mut trial = self.r.clone();
        for _ in 0..if merit { MERIT_HALVINGS } else { 60 } {
            if self.evaluations >= self.max_evaluations {
                return false;
            }
            self.evaluations += 1;
            for (x, (&r, &d)) in trial.iter_mut().zip(self.r.iter().zip(dr)) {
                *x = r + t * d;
            }
            let (phi, _) = self.objective(&trial, mu);
            let gain = phi - phi0;
            // Armijo on the exact-penalty merit `Φ_μ − ν‖h‖₁`: h is linear,
            // so a step of length t leaves `(1 − t)h` and the merit gains
            // `t ν‖h‖₁` beyond Φ_μ. Its slope `Λ² + y⁺·h + ν‖h‖₁ ≥ Λ²` is
            // positive, while Φ_μ's own slope `Λ² + y⁺·h` is negative when
            // restoring a residual h of rounding size costs more than the
            // decrement (see [`Step::penalty`]).
            let ok = if merit {
                let h: f64 = self.constraint_at(&trial).iter().map(|v| v.abs()).sum();
                phi - nu * h >= merit0 - slack
            } else if feasible && dr == step.dr {
                gain + t * step.penalty >= 1e-4 * t * (step.slope + step.penalty).max(0.0) - slack
            } else {
                gain.is_finite()
            };
            if ok && gain.is_finite() {
                for (i, x) in trial.iter().enumerate() {
                    self.r[i] = if self.zero[i] { 0.0 } else { *x };
                }
                return true;
            }
            t *= 0.5;
        }
        false
    }

    /// The root in `[lo, hi]` of `G(x) = a − η f'(x) + μ/x` (decreasing,
    /// `G(lo) ≥ 0 ≥ G(hi)`): safeguarded Newton in `ln x`.
    fn barrier_root(&self, a: f64, mu: f64, mut lo: f64, mut hi: f64) -> f64 {
        let g = |x: f64| a - self.eta * f_prime(self.alpha, x) + mu / x;
        let mut x = hi;
        for _ in 0..60 {
            let gx = g(x);
            if gx == 0.0 || hi - lo <= 1e-14 * hi {
                break;
            }
            if gx > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let slope = -(self.eta * f_second(self.alpha, x) * x + mu / x);
            let next = x * fastmath::exp(-gx / slope);
            x = if next > lo && next < hi {
                next
            } else {
                (lo * hi).sqrt()
            };
        }
        x
    }

    /// Φ_μ(r) summed over pairs (with compensation), and `Σ |terms|`.
    fn objective(&self, r: &[f64], mu: f64) -> (f64, f64) {
        let mut sum = Neumaier::default();
        let mut mag = 0.0;
        for (i, &x) in r.iter().enumerate() {
            if self.zero[i] {
                continue;
            }
            let b = self.p.base[i];
            let mut term = b * (x * self.p.reward[i] - self.eta * f(self.alpha, x));
            if mu > 0.0 {
                term += mu * b * fastmath::ln(x);
            }
            if x <= 0.0 && (mu > 0.0 || self.alpha <= 1.0) {
                term = f64::NEG_INFINITY;
            }
            if !term.is_finite() {
                return (f64::NEG_INFINITY, f64::INFINITY);
            }
            sum.add(term);
            mag += term.abs();
        }
        (sum.sum(), mag)
    }

    /// The Newton direction at r (module docs), with `f''` taken at least
    /// `floor`; `None` if the system is singular.
    #[allow(clippy::needless_range_loop)] // parallel per-pair arrays
    fn direction(&self, mu: f64, floor: f64) -> Option<Step> {
        let p = self.p;
        let m1 = p.m + 1;
        let n = self.r.len();
        let h = self.constraint();
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        let mut flat = Vec::new();
        for i in 0..n {
            if self.zero[i] {
                continue;
            }
            let r = self.r[i];
            c[i] = p.reward[i] - self.eta * f_prime(self.alpha, r);
            let f2 = f_second(self.alpha, r);
            d[i] = self.eta * if f2 < floor { floor } else { f2 };
            if mu > 0.0 {
                c[i] += mu / r;
                d[i] += mu / (r * r);
            }
            if (self.eta / d[i]).is_nan() || self.eta / d[i] > FLAT_RATIO {
                flat.push(i);
            }
        }
        if matches!(p.rows, Rows::Dense(_)) && flat.len() > FLAT_MAX {
            // The augmented system's LU costs (m + flat)³: keep the flattest
            // (NaN ratios first), the others join the Schur block.
            let ratio = |i: usize| {
                let q = self.eta / d[i];
                if q.is_nan() {
                    f64::INFINITY
                } else {
                    q
                }
            };
            flat.sort_by(|&a, &b| ratio(b).total_cmp(&ratio(a)));
            flat.truncate(FLAT_MAX);
            flat.sort_unstable();
        }
        // The system is solved for the change Δy of the multipliers, with
        // the residual of eq. (7) at the current y, `gᵢ = cᵢ + qᵢ·y`, on the
        // right: solved for y⁺ itself, the LU's rounding scales with |y⁺|
        // rather than with the step, and at α = 100 on frozenlake (η ≈ 3e-5,
        // flat pairs with f'' ~ 1e-10) it left h at 3e-10 after every full
        // step, above [`CONSTRAINT_TOL`], for ever.
        let g: Vec<f64> = (0..n)
            .map(|i| {
                if self.zero[i] {
                    0.0
                } else {
                    c[i] + self.qy(i, &self.y).0
                }
            })
            .collect();
        let size = m1 + flat.len();
        let mut k = vec![0.0; size * size];
        let mut rhs: Vec<f64> = h.iter().map(|x| -x).collect();
        rhs.resize(size, 0.0);
        let mut col = vec![usize::MAX; n];
        for (o, &i) in flat.iter().enumerate() {
            col[i] = m1 + o;
        }
        match p.rows {
            Rows::Sparse(rows) => {
                let mut q: Vec<(usize, f64)> = Vec::new();
                for i in 0..n {
                    if self.zero[i] {
                        continue;
                    }
                    q.clear();
                    q.extend_from_slice(&rows[i]);
                    q.push((p.m, -1.0));
                    if col[i] == usize::MAX {
                        let u = p.base[i] / d[i];
                        for &(j, a) in &q {
                            rhs[j] -= u * g[i] * a;
                            for &(l, b) in &q {
                                k[j * size + l] += u * a * b;
                            }
                        }
                    } else {
                        let o = col[i];
                        for &(j, a) in &q {
                            k[j * size + o] += a;
                            k[o * size + j] += a;
                        }
                        k[o * size + o] = -d[i] / p.base[i];
                        rhs[o] = -g[i];
                    }
                }
            }
            Rows::Dense(x) => {
                // The Schur block `Σ (bᵢ/dᵢ) qᵢqᵢᵀ` over rows `(xᵢ, 1)` in one
                // blocked pass; λ's coefficient is −1, so its cross terms flip sign.
                let m = p.m;
                let u: Vec<f64> = (0..n)
                    .map(|i| {
                        if self.zero[i] || col[i] != usize::MAX {
                            0.0
                        } else {
                            p.base[i] / d[i]
                        }
                    })
                    .collect();
                let mut schur = vec![0.0; m1 * m1];
                rank_one_upper_bordered(x, m, &u, &mut schur);
                for j in 0..m1 {
                    for l in j..m1 {
                        let v = if (j == m) == (l == m) {
                            schur[j * m1 + l]
                        } else {
                            -schur[j * m1 + l]
                        };
                        k[j * size + l] += v;
                        if l != j {
                            k[l * size + j] += v;
                        }
                    }
                }
                for (i, row) in x.chunks_exact(m).enumerate() {
                    if u[i] != 0.0 {
                        let ug = u[i] * g[i];
                        for (r, &a) in rhs.iter_mut().zip(row) {
                            *r -= ug * a;
                        }
                        rhs[m] += ug;
                    }
                }
                for &i in &flat {
                    let o = col[i];
                    for (j, &a) in x[i * m..(i + 1) * m].iter().enumerate() {
                        k[j * size + o] += a;
                        k[o * size + j] += a;
                    }
                    k[m * size + o] -= 1.0;
                    k[o * size + m] -= 1.0;
                    k[o * size + o] = -d[i] / p.base[i];
                    rhs[o] = -g[i];
                }
            }
        }
        for j in 0..p.m {
            k[j * size + j] += p.ridge;
        }
        // A value that no free pair involves (a state left with no mass and
        // no inflow once its pairs are clamped) is not determined by the
        // system: hold it (`y⁺ⱼ = yⱼ`); [`Solver::lift_unvisited`] sets it
        // so that its clamped pairs are dual feasible.
        for j in 0..p.m {
            if k[j * size + j] == 0.0 && (0..size).all(|l| k[j * size + l] == 0.0) {
                k[j * size + j] = 1.0;
                rhs[j] = 0.0;
            }
        }
        // Symmetric equilibration `D K D` (two Ruiz sweeps on the row maxima):
        // the Schur rows carry `bᵢ/dᵢ`, the flat rows O(1) entries.
        let mut scale = vec![1.0; size];
        for _ in 0..2 {
            for j in 0..size {
                let row = &k[j * size..(j + 1) * size];
                let big = max_scaled(row, Some(&scale)) * scale[j];
                if big > 0.0 && big.is_finite() {
                    scale[j] /= big.sqrt();
                }
            }
        }
        for ((row, sj), rj) in k.chunks_exact_mut(size).zip(&scale).zip(rhs.iter_mut()) {
            for (x, sl) in row.iter_mut().zip(&scale) {
                *x *= sj * sl;
            }
            *rj *= sj;
        }
        let lu = Lu::new(k.clone(), size, 1e-300)?;
        let mut x = rhs.clone();
        lu.solve(&mut x);
        // Iterative refinement until the residual stops shrinking: the
        // augmented system mixes O(1) rows of the flat pairs with the Schur
        // block, and the first LU solve can be off by 10⁻²; two or three
        // rounds bring the residual to rounding.
        let mut res = vec![0.0; size];
        let mut last = f64::INFINITY;
        for _ in 0..MAX_REFINE {
            res.clone_from(&rhs);
            for (row, ri) in k.chunks(size).zip(res.iter_mut()) {
                *ri -= row.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
            }
            let norm = max_abs(&res);
            if norm.is_nan() || norm >= 0.1 * last {
                break;
            }
            last = norm;
            lu.solve(&mut res);
            for (xi, ri) in x.iter_mut().zip(&res) {
                *xi += ri;
            }
        }
        for (xi, sj) in x.iter_mut().zip(&scale) {
            *xi *= sj;
        }
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        let dy = &x[..m1];
        let y: Vec<f64> = self.y.iter().zip(dy).map(|(a, b)| a + b).collect();
        let penalty = 2.0 * max_abs(&y) * h.iter().map(|v| v.abs()).sum::<f64>();
        let mut dr = vec![0.0; n];
        let (mut decrement, mut slope) = (0.0, 0.0);
        for i in 0..n {
            if self.zero[i] {
                continue;
            }
            dr[i] = if col[i] == usize::MAX {
                (g[i] + self.qy(i, dy).0) / d[i]
            } else {
                x[col[i]] / p.base[i]
            };
            decrement += p.base[i] * d[i] * dr[i] * dr[i];
            slope += p.base[i] * c[i] * dr[i];
        }
        let mut stationarity = 0.0f64;
        for i in 0..n {
            if !self.zero[i] {
                let (qy, mag) = self.qy(i, &y);
                let scale = self.eta + p.reward[i].abs() + mag + (c[i] - p.reward[i]).abs();
                stationarity = fastmath::max(stationarity, (c[i] + qy).abs() / scale);
            }
        }
        Some(Step {
            stationarity,
            dr,
            y,
            decrement,
            slope,
            infeasibility: max_abs(&h),
            penalty,
        })
    }
}

/// Neumaier's compensated sum.
#[derive(Default)]
struct Neumaier {
    sum: f64,
    comp: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn sum(&self) -> f64 {
        self.sum + self.comp
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// The barrier's root of `a − η f'(x) + μ/x = 0` on both brackets the
    /// line search gives it: above 1, `[1, f*'((a + μ)/η)]`; below a sample's
    /// r whose step crossed 0, `[μ/(η f'(r) − a), r]`.
    #[wasm_bindgen_test(unsupported = test)]
    fn barrier_roots_solve_their_equation_on_either_side_of_one() {
        let p = Problem {
            base: &[1.0],
            reward: &[0.0],
            rows: Rows::Dense(&[0.0]),
            m: 1,
            ridge: 0.0,
            steep_roots: true,
        };
        let (eta, mu) = (0.3, 0.03);
        for alpha in [1.5, 2.0, 3.0, 10.0, 100.0] {
            let s = Solver {
                p: &p,
                alpha,
                eta,
                r: vec![1.0],
                y: vec![0.0; 2],
                zero: vec![false],
                steps: 0,
                evaluations: 0,
                max_steps: 0,
                max_evaluations: 0,
                mu_start: MU_START,
                polish_only: false,
                nu: 0.0,
            };
            let g = |a: f64, x: f64| a - eta * f_prime(alpha, x) + mu / x;
            let scale = |a: f64, x: f64| a.abs() + eta * f_prime(alpha, x).abs() + mu / x;
            for a in [-0.02, 0.0, 0.05, 0.5] {
                let hi = conj_prime(alpha, (a + mu) / eta);
                let x = s.barrier_root(a, mu, 1.0, hi);
                assert!(
                    (1.0..=hi).contains(&x),
                    "α = {alpha}, a = {a}: {x} ∉ [1, {hi}]"
                );
                assert!(g(a, x).abs() <= 1e-12 * scale(a, x), "α = {alpha}, a = {a}");
            }
            for (a, r) in [(-0.5, 0.9), (-5.0, 0.5), (-50.0, 0.99)] {
                let lo = mu / (eta * f_prime(alpha, r) - a);
                assert!(lo > 0.0 && lo < r && g(a, r) < 0.0 && g(a, lo) >= 0.0);
                let x = s.barrier_root(a, mu, lo, r);
                assert!(
                    (lo..=r).contains(&x),
                    "α = {alpha}, a = {a}: {x} ∉ [{lo}, {r}]"
                );
                assert!(g(a, x).abs() <= 1e-12 * scale(a, x), "α = {alpha}, a = {a}");
            }
        }
    }
}
