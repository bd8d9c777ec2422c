//! normfit's engine: a native genetic-programming engine that mirrors gplearn 0.4.3's
//! `SymbolicRegressor`, as its own crate (`normfit-gp`, re-exported by normfit as `normfit::gp`).
//!
//! It knows nothing of BRDFs: it fits any table of features to a target, and it is built and
//! tested without the rest of normfit (`cargo test -p normfit-gp`), which it does not depend on. Modules, each with one
//! job: [`functions`] (the function set and its closures), [`program`] (flat prefix programs,
//! their text forms), [`eval`] (vectorized evaluation over column buffers), [`init`] (random
//! programs), [`operators`] (crossover and mutations), [`selection`] (tournaments),
//! [`fitness`] (metrics as numpy computes them), [`random`] (per-program random streams),
//! [`params`] (the parameter list, defaults and validation), [`problem`] (checked features,
//! target and weights), [`variation`] (gplearn's operators and the optional offspring steps),
//! [`archive`] (the optional Pareto archive), [`polish`] (the optional minimax polish of the
//! final programs' constants), [`console`] (gplearn's verbose table) and
//! [`budget`] (the stop flag and the time budget every phase checks) and
//! [`regressor`] (the evolutionary loop that composes them).

// No panics on any input: unwrap, expect and panic are errors outside tests (test code may
// assert freely).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod archive;
pub mod budget;
pub mod console;
pub mod error;
pub mod eval;
pub mod fitness;
pub mod functions;
pub mod individual;
pub mod init;
pub mod memory;
pub mod operators;
pub mod optimize;
pub mod params;
pub mod polish;
pub mod problem;
pub mod program;
pub mod random;
pub mod regressor;
pub mod scaling;
pub mod score;
pub mod selection;
pub mod text;
pub mod variation;

pub use archive::FrontEntry;
pub use error::{Error, Result};
pub use eval::{Columns, Evaluator};
pub use fitness::Metric;
pub use functions::Function;
pub use individual::{GenLog, Individual, StopReason};
pub use init::InitMethod;
pub use optimize::ConstOpt;
pub use params::{Params, Parsimony};
pub use polish::Polish;
pub use problem::Problem;
pub use program::{Node, Program};
pub use regressor::{Hooks, SymbolicRegressor, check_features};
