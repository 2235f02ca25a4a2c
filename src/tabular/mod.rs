//! Tabular MDPs: the models, the paper's environments, one policy-iteration
//! step's problem (eq. 6) with its dual and primal solvers, and policy iteration.

pub mod envs;
pub mod mdp;
pub mod policy_iteration;
pub mod step;
