//! One typed settings struct per experiment, shared by the CLI (clap derive),
//! the wasm boundary (serde), the figures, the benchmarks and the tests.
//!
//! Each struct is `Serialize + Deserialize` (unknown fields refused) with a
//! [`Default`], the paper's presets as constructors, one `check()` against the
//! table of [`crate::core::ranges`] (ranges and work budgets, checked before anything
//! is allocated), and a `run()` returning the serialisable result that the CLI
//! prints and the page receives. [`catalog`] gathers the defaults, presets,
//! ranges and budgets for the page.
//!
//! A new option is one field here (with its doc comment, which is also the
//! CLI's help) plus its use.

mod approx;
mod bandit;
mod catalog;
mod read;
mod regret;
pub mod sweep;
mod tabular;

pub use approx::*;
pub use bandit::*;
pub use catalog::*;
pub use read::*;
pub use regret::*;
pub use tabular::*;

use crate::core::error::{printable, Error, VectorReason};
use crate::core::ranges;

/// A list of numbers, given on the command line as `1,2,3`. (A type alias so
/// that clap reads it as one value.)
pub type Numbers = Vec<f64>;

/// Parses `1, 2,3` into numbers.
///
/// # Errors
/// A message naming the entry that is not a number.
pub fn parse_numbers(s: &str) -> Result<Numbers, String> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("expected comma-separated numbers, got '{}'", printable(x)))
        })
        .collect()
}

fn check_len(name: &'static str, v: &[f64], count: ranges::Count) -> Result<(), Error> {
    if v.len() as u64 > count.max {
        return Err(Error::Vector {
            name,
            reason: VectorReason::TooLong {
                len: v.len(),
                max: count.max,
            },
        });
    }
    Ok(())
}
