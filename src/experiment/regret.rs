//! The regret experiment (paper §5.1, Figs. 2 and 3): its one params type
//! lives with the protocol in [`crate::bandit::regret`].

pub use crate::bandit::regret::{Regret, RegretReport, ValidRegret};
pub use crate::numerics::random::parse_seed;
