//! The one error type of the crate: every public entry point validates its
//! input and says which parameter is wrong and what it may be.

use std::fmt;

/// Why a computation was refused.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A scalar parameter is NaN, infinite or outside its range.
    Parameter {
        /// The parameter, as the user spells it.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it may be (from the range table of [`crate::core::ranges`]).
        allowed: &'static str,
    },
    /// A vector is empty, has a non-finite entry, or has the wrong length.
    Vector {
        /// The vector, as the user spells it.
        name: &'static str,
        /// What is wrong with it.
        reason: VectorReason,
    },
    /// A probability vector does not sum to 1 or has a negative entry.
    NotDistribution {
        /// The vector, as the user spells it.
        name: &'static str,
        /// What is wrong with it.
        reason: DistributionReason,
    },
    /// A name (environment, mode, learner, setting) that is not one of the known ones.
    UnknownName {
        /// What kind of name ("environment", "mode", "setting").
        kind: &'static str,
        /// The name given, printable (control characters escaped).
        name: String,
        /// The names accepted.
        expected: &'static str,
    },
    /// An accepted-looking input whose work or output exceeds a documented budget
    /// ([`crate::core::ranges::BUDGETS`]), refused before anything is allocated.
    Budget {
        /// The budget's name, e.g. "bandit-run output".
        name: &'static str,
        /// The product that was computed, e.g. "arms × (iterations + 1)".
        product: &'static str,
        /// Its value for this input.
        value: u64,
        /// The limit.
        limit: u64,
    },
    /// A settings object (JSON or JS) that does not have the expected shape.
    Settings {
        /// The field's path (`env.name`); empty for the object as a whole.
        path: String,
        /// What is wrong there.
        reason: SettingsReason,
    },
    /// The caller cancelled the run (a progress callback returned `false`).
    Cancelled,
    /// A progress callback failed (threw); the run was stopped. The message
    /// is the thrown JS error's own, as the caller's code wrote it.
    Callback(String),
    /// An MDP or a grid map is malformed.
    Mdp(MdpReason),
    /// A numerical method did not reach its tolerance.
    NoConvergence(Unconverged),
    /// Writing a file or drawing a figure failed.
    Output {
        /// The file or folder, if the failure concerns one.
        path: Option<String>,
        /// The cause, in the words of the library that failed (std's I/O,
        /// serde_json, plotters).
        cause: String,
    },
    /// A result is finite but exceeds `f64::MAX`; `ln_value` is its natural
    /// logarithm (a true infinity is returned as `+∞`, not as this error).
    Overflow {
        /// What overflowed.
        quantity: &'static str,
        /// Its natural logarithm.
        ln_value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parameter {
                name,
                value,
                allowed,
            } => write!(
                f,
                "{name} = {} is not allowed: {name} must be {allowed}",
                short(*value)
            ),
            Error::Vector { name, reason } => write!(f, "{name}: {reason}"),
            Error::NotDistribution { name, reason } => {
                write!(f, "{name} is not a probability distribution: {reason}")
            }
            Error::UnknownName {
                kind,
                name,
                expected,
            } => write!(f, "unknown {kind} '{name}': expected {expected}"),
            Error::Budget {
                name,
                product,
                value,
                limit,
            } => write!(
                f,
                "{name} too large: {product} = {value} exceeds the limit of {limit}; lower one of them"
            ),
            Error::Settings { path, reason } if path.is_empty() => {
                write!(f, "invalid settings: {reason}")
            }
            Error::Settings { path, reason } => write!(f, "invalid settings: {path}: {reason}"),
            Error::Cancelled => write!(f, "cancelled"),
            Error::Callback(msg) => write!(f, "the progress callback failed: {msg}"),
            Error::Mdp(reason) => write!(f, "invalid MDP: {reason}"),
            Error::NoConvergence(what) => write!(f, "no convergence: {what}"),
            Error::Output { path: None, cause } => write!(f, "output failed: {cause}"),
            Error::Output {
                path: Some(path),
                cause,
            } => write!(f, "output failed: {path}: {cause}"),
            Error::Overflow { quantity, ln_value } => write!(
                f,
                "{quantity} is finite but too large for a double: about 1e{:.0}",
                ln_value / std::f64::consts::LN_10
            ),
        }
    }
}

impl std::error::Error for Error {}

/// What is wrong with a vector ([`Error::Vector`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum VectorReason {
    /// No entry.
    Empty,
    /// An entry that is NaN or infinite.
    NotFinite {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A point below 0 where points must be ≥ 0.
    NegativePoint {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Another length than the vector it goes with.
    LengthMismatch {
        /// Its length.
        len: usize,
        /// The other vector.
        other: &'static str,
        /// The other's length.
        other_len: usize,
    },
    /// Another length than the one required.
    Length {
        /// Its length.
        len: usize,
        /// The length required.
        expected: usize,
    },
    /// Longer than its range allows.
    TooLong {
        /// Its length.
        len: usize,
        /// The most allowed.
        max: u64,
    },
    /// A policy of another shape than `states × actions`.
    PolicyShape {
        /// Its length.
        len: usize,
        /// States.
        states: usize,
        /// Actions.
        actions: usize,
    },
    /// A batch of feature differences of another size than `samples × features`.
    Batch {
        /// Its length.
        len: usize,
        /// Samples N.
        samples: usize,
        /// Features d.
        features: usize,
    },
    /// The Gaussian actor's `K`, `k` and `Σ` of inconsistent shapes.
    ActorShapes {
        /// Actions m.
        actions: usize,
    },
    /// Curves that are not whole runs of the regret experiment, or more runs than it has.
    NotWholeRuns {
        /// Values given.
        values: usize,
        /// Steps per run.
        horizon: usize,
        /// Runs of the experiment.
        runs: usize,
        /// Runs folded already.
        folded: usize,
    },
    /// Fewer runs folded than the regret experiment has.
    RunsMissing {
        /// Runs folded.
        folded: usize,
        /// Runs of the experiment.
        runs: usize,
    },
    /// A running curve of another length than the horizon or than its partner.
    CurveLength {
        /// Its length.
        len: usize,
        /// What it must match ("a horizon", "a mean").
        of: &'static str,
        /// That length.
        expected: usize,
    },
    /// A fixed requirement the vector does not meet, in words.
    Rule(&'static str),
}

impl fmt::Display for VectorReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use VectorReason::*;
        match self {
            Empty => write!(f, "must not be empty"),
            NotFinite { index, value } => write!(
                f,
                "entry {index} is {}, entries must be finite",
                short(*value)
            ),
            NegativePoint { index, value } => {
                write!(f, "entry {index} is {}, points must be ≥ 0", short(*value))
            }
            LengthMismatch {
                len,
                other,
                other_len,
            } => write!(f, "has {len} entries but {other} has {other_len}"),
            Length { len, expected } => write!(f, "has {len} entries, expected {expected}"),
            TooLong { len, max } => write!(f, "has {len} entries, at most {max} are allowed"),
            PolicyShape {
                len,
                states,
                actions,
            } => write!(
                f,
                "has {len} entries, expected {states} states × {actions} actions"
            ),
            Batch {
                len,
                samples,
                features,
            } => write!(
                f,
                "need at least 2 samples and N × d = {samples} × {features} entries, got {len}"
            ),
            ActorShapes { actions } => write!(
                f,
                "K, k and Sigma must be m × d, m, m × m with m = {actions}"
            ),
            NotWholeRuns {
                values,
                horizon,
                runs,
                folded,
            } => write!(
                f,
                "{values} values do not complete whole runs of {horizon} steps (3 values a step) within the {runs} runs of the experiment ({folded} folded already)"
            ),
            RunsMissing { folded, runs } => write!(f, "{folded} of {runs} runs folded"),
            CurveLength { len, of, expected } => {
                write!(f, "{len} values for {of} of {expected}")
            }
            Rule(rule) => f.write_str(rule),
        }
    }
}

/// Why a vector is not a probability distribution ([`Error::NotDistribution`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DistributionReason {
    /// A negative entry.
    Negative {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Entries that do not sum to 1.
    Sum(f64),
    /// Weights whose sum is not positive and finite.
    WeightSum(f64),
    /// A row of a policy table that is not a distribution.
    Row {
        /// The row's state.
        state: usize,
        /// The row.
        row: Vec<f64>,
    },
}

impl fmt::Display for DistributionReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DistributionReason::Negative { index, value } => {
                write!(f, "entry {index} is {} < 0", short(*value))
            }
            DistributionReason::Sum(total) => write!(f, "entries sum to {}, not 1", short(*total)),
            DistributionReason::WeightSum(total) => write!(
                f,
                "entries sum to {}, need a positive finite sum",
                short(*total)
            ),
            DistributionReason::Row { state, row } => {
                let row: Vec<String> = row.iter().map(|&p| short(p)).collect();
                write!(f, "row of state {state} is [{}]", row.join(", "))
            }
        }
    }
}

impl Error {
    /// [`Error::Settings`] about the settings object as a whole.
    pub fn settings(reason: SettingsReason) -> Error {
        Error::Settings {
            path: String::new(),
            reason,
        }
    }

    /// [`Error::Output`] with no path: `cause` is the failing library's message.
    pub fn output(cause: impl fmt::Display) -> Error {
        Error::Output {
            path: None,
            cause: cause.to_string(),
        }
    }
}

/// What is wrong with a settings object ([`Error::Settings`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SettingsReason {
    /// A value of the wrong type or shape: the deserializer's message, put
    /// in the page's words by [`crate::experiment::read`].
    Shape(String),
    /// A key that is not a setting.
    UnknownKey {
        /// The key given, printable.
        key: String,
        /// The settings there are.
        known: &'static [&'static str],
    },
    /// Settings that contradict each other or do not apply: the rule broken.
    Rule(&'static str),
    /// An export of the wasm boundary called without a settings object.
    Missing {
        /// The export.
        export: &'static str,
    },
    /// An export of the wasm boundary called with something else than an object.
    NotAnObject {
        /// The export.
        export: &'static str,
        /// The JS type given.
        got: String,
    },
    /// A run index that is not a whole number in `[0, 2³²)`.
    NotAnIndex {
        /// The index, as the caller names it.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A field of the regret accumulator that is not a Float64Array.
    NotAnArray(&'static str),
    /// The function-approximation task named has no view of its own (a tabular task).
    TabularView(&'static str),
    /// An option given to a learner it does not belong to.
    OtherLearner {
        /// The learner chosen.
        learner: &'static str,
        /// Its options.
        options: &'static [&'static str],
    },
}

impl fmt::Display for SettingsReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SettingsReason::Shape(msg) => f.write_str(msg),
            SettingsReason::UnknownKey { key, known } => write!(
                f,
                "unknown setting '{key}' (is it misspelt?); the settings are {}",
                known.join(", ")
            ),
            SettingsReason::Rule(rule) => f.write_str(rule),
            SettingsReason::Missing { export } => {
                write!(f, "{export} needs a settings object, got nothing")
            }
            SettingsReason::NotAnObject { export, got } => {
                write!(f, "{export} needs a settings object {{…}}, got {got}")
            }
            SettingsReason::NotAnIndex { name, value } => {
                write!(
                    f,
                    "{name} must be a whole number ≥ 0, got {}",
                    short(*value)
                )
            }
            SettingsReason::NotAnArray(name) => {
                write!(f, "the accumulator's {name} must be a Float64Array")
            }
            SettingsReason::TabularView(task) => {
                write!(f, "{task} is tabular: its view is the transition table")
            }
            SettingsReason::OtherLearner { learner, options } => write!(
                f,
                "is not an option of the {learner} learner (its options: {})",
                options.join(", ")
            ),
        }
    }
}

/// What is wrong with an MDP or a grid map ([`Error::Mdp`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MdpReason {
    /// No state.
    NoState,
    /// No action.
    NoAction,
    /// More state-action pairs than the limit.
    TooManyPairs {
        /// States.
        states: usize,
        /// Actions per state.
        actions: usize,
        /// The limit on `states × actions`.
        limit: usize,
    },
    /// The start state is not a state.
    StartOutside {
        /// The start state.
        start: usize,
        /// States.
        states: usize,
    },
    /// A state with another number of actions than state 0.
    Ragged {
        /// The state.
        state: usize,
        /// Its actions.
        actions: usize,
        /// State 0's actions.
        expected: usize,
    },
    /// A row `(state, action)` with no outcome.
    NoOutcome {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
    },
    /// A row's probability that is negative or not finite.
    Probability {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// The probability.
        p: f64,
    },
    /// A row's next state that is not a state.
    NextOutside {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// The next state.
        next: usize,
        /// States.
        states: usize,
    },
    /// A row's reward that is not finite.
    Reward {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// The reward.
        reward: f64,
    },
    /// A row whose probabilities do not sum to 1.
    RowSum {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
        /// Their sum.
        total: f64,
    },
    /// A map with no cell.
    EmptyMap,
    /// A map row of another width than row 0.
    RaggedMap {
        /// The row.
        row: usize,
        /// Its cells.
        cells: usize,
        /// Row 0's cells.
        width: usize,
    },
    /// A map cell that is not one of `S F . # H C G`.
    UnknownCell {
        /// The row.
        row: usize,
        /// The column.
        column: usize,
        /// The character.
        cell: char,
    },
    /// A map without exactly one start cell.
    Starts(usize),
    /// A reward for a cell the map does not have.
    RewardCell {
        /// The cell index.
        cell: usize,
        /// The map's cells.
        cells: usize,
    },
    /// A map or rewards given for the chain.
    ChainHasNoMap,
}

impl fmt::Display for MdpReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use MdpReason::*;
        match *self {
            NoState => write!(f, "there must be at least one state"),
            NoAction => write!(f, "there must be at least one action"),
            TooManyPairs {
                states,
                actions,
                limit,
            } => write!(
                f,
                "{states} states × {actions} actions exceeds {limit} pairs"
            ),
            StartOutside { start, states } => {
                write!(f, "start state {start} is not below {states}")
            }
            Ragged {
                state,
                actions,
                expected,
            } => write!(
                f,
                "state {state} has {actions} actions, state 0 has {expected}"
            ),
            NoOutcome { state, action } => {
                write!(f, "row (state {state}, action {action}) has no outcome")
            }
            Probability { state, action, p } => write!(
                f,
                "row (state {state}, action {action}): probability {} must be finite and ≥ 0",
                short(p)
            ),
            NextOutside {
                state,
                action,
                next,
                states,
            } => write!(
                f,
                "row (state {state}, action {action}): next state {next} is not below {states}"
            ),
            Reward {
                state,
                action,
                reward,
            } => write!(
                f,
                "row (state {state}, action {action}): reward {} must be finite",
                short(reward)
            ),
            RowSum {
                state,
                action,
                total,
            } => write!(
                f,
                "row (state {state}, action {action}) sums to {}, not 1",
                short(total)
            ),
            EmptyMap => write!(f, "the map is empty"),
            RaggedMap { row, cells, width } => {
                write!(f, "map row {row} has {cells} cells, row 0 has {width}")
            }
            UnknownCell { row, column, cell } => write!(
                f,
                "map cell ({row}, {column}) is '{cell}': expected one of S F . # H C G"
            ),
            Starts(n) => write!(f, "the map has {n} start cells, expected 1"),
            RewardCell { cell, cells } => {
                write!(f, "reward for cell {cell}: the map has {cells} cells")
            }
            ChainHasNoMap => write!(
                f,
                "the chain has no map: give map and rewards for grid environments only"
            ),
        }
    }
}

/// Which numerical method did not reach its tolerance ([`Error::NoConvergence`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Unconverged {
    /// Relative value iteration did not settle in its sweeps.
    RelativeValueIteration,
    /// The absorption probabilities' linear system is singular.
    Absorption,
    /// The stationary distribution's linear system is singular.
    Stationary,
    /// The Riccati recursion met a singular `R + BᵀPB`.
    Riccati,
}

impl fmt::Display for Unconverged {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Unconverged::RelativeValueIteration => {
                "relative value iteration did not settle in 10^5 sweeps (is the MDP multichain?)"
            }
            Unconverged::Absorption => {
                "absorption probabilities are singular (a transition underflowed to 0)"
            }
            Unconverged::Stationary => {
                "stationary distribution is singular (a transition underflowed to 0)"
            }
            Unconverged::Riccati => "the Riccati recursion met a singular R + BᵀPB",
        })
    }
}

/// A number as a message echoes it: as `{}` prints it if that is at most 12
/// characters, else the shorter of that and `{:e}` (`1e308`, not 309 digits).
pub fn short(x: f64) -> String {
    let plain = x.to_string();
    let sci = format!("{x:e}");
    if plain.len() <= 12 || plain.len() <= sci.len() {
        plain
    } else {
        sci
    }
}

/// `s` as a message echoes it: control characters, Unicode bidirectional
/// overrides and direction marks escaped (`\u{202e}`), so that the text
/// cannot restyle, reorder or split the terminal's line.
pub fn printable(s: &str) -> String {
    let hidden = |c: char| {
        c.is_control()
            || ('\u{202a}'..='\u{202e}').contains(&c)
            || ('\u{2066}'..='\u{2069}').contains(&c)
            || matches!(c, '\u{200e}' | '\u{200f}' | '\u{061c}')
    };
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if hidden(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Checks that `value` is finite and lies in `[lo, hi]`.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<f64, Error> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(Error::Parameter {
            name,
            value,
            allowed,
        })
    }
}

/// Checks a non-empty vector of finite numbers.
pub(crate) fn check_finite_vec(name: &'static str, v: &[f64]) -> Result<(), Error> {
    if v.is_empty() {
        return Err(Error::Vector {
            name,
            reason: VectorReason::Empty,
        });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::Vector {
            name,
            reason: VectorReason::NotFinite {
                index: i,
                value: v[i],
            },
        });
    }
    Ok(())
}

/// Tolerance on `|Σp − 1|` for a vector to count as a distribution.
pub(crate) const DISTRIBUTION_TOL: f64 = 1e-9;

/// Checks that `v` (called `name`) is as long as `other_v` (called `other`).
pub(crate) fn check_same_len(
    name: &'static str,
    v: &[f64],
    other: &'static str,
    other_v: &[f64],
) -> Result<(), Error> {
    if v.len() == other_v.len() {
        return Ok(());
    }
    Err(Error::Vector {
        name,
        reason: VectorReason::LengthMismatch {
            len: v.len(),
            other,
            other_len: other_v.len(),
        },
    })
}

/// Checks a probability vector: finite, non-negative, summing to 1.
pub(crate) fn check_distribution(name: &'static str, p: &[f64]) -> Result<(), Error> {
    check_finite_vec(name, p)?;
    if let Some(i) = p.iter().position(|&x| x < 0.0) {
        return Err(Error::NotDistribution {
            name,
            reason: DistributionReason::Negative {
                index: i,
                value: p[i],
            },
        });
    }
    let s: f64 = p.iter().sum();
    if (s - 1.0).abs() > DISTRIBUTION_TOL {
        return Err(Error::NotDistribution {
            name,
            reason: DistributionReason::Sum(s),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_keeps_short_numbers_and_writes_long_ones_with_an_exponent() {
        for (x, want) in [
            (1e308, "1e308"),
            (0.5, "0.5"),
            (-1e-300, "-1e-300"),
            (-1.5e-300, "-1.5e-300"),
            (1_000_000.0, "1000000"),
            (123_456_789_012.0, "123456789012"),
            (0.1 + 0.2, "0.30000000000000004"),
            (1e21, "1e21"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(short(x), want);
        }
        let e = Error::Parameter {
            name: "eta",
            value: 1e308,
            allowed: "finite, in [1e-9, 1e9]",
        };
        assert_eq!(
            e.to_string(),
            "eta = 1e308 is not allowed: eta must be finite, in [1e-9, 1e9]"
        );
    }

    #[test]
    fn printable_escapes_control_characters_and_bidirectional_overrides() {
        assert_eq!(printable("ab\u{202e}cd"), "ab\\u{202e}cd");
        assert_eq!(printable("\x1b[31mred"), "\\u{1b}[31mred");
        assert_eq!(
            printable("a\nb\u{2066}c\u{2069}"),
            "a\\nb\\u{2066}c\\u{2069}"
        );
        assert_eq!(printable("α = 1 'ok' \\"), "α = 1 'ok' \\");
    }
}
