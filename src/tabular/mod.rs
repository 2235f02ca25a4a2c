//! Tabular MDPs: the models ([`mdp`]), the paper's environments ([`envs`]),
//! one policy-iteration step's problem (eq. 6) with its primal and dual
//! solvers ([`step`]), and policy iteration, exact and sampled
//! ([`policy_iteration`]).

pub mod envs;
pub mod mdp;
pub mod policy_iteration;
pub mod step;
