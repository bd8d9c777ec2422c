//! normfit's engine: a native genetic-programming engine that mirrors gplearn 0.4.3's
//! `SymbolicRegressor`, as its own crate (`normfit-gp`, re-exported by normfit as `normfit::gp`).
//!
//! It knows nothing of BRDFs: it fits any table of features to a target, and it is built and
//! tested without the rest of normfit (`cargo test -p normfit-gp`), which it does not depend on.
//!
//! The public surface: [`SymbolicRegressor`] with its [`Params`] (the one parameter list, in
//! [`params`]) and [`Hooks`], the data it fits ([`Columns`], [`Problem`]), what it gives back
//! ([`Individual`], [`GenLog`], [`FrontEntry`]; [`Polish`] its settings), and the modules a user
//! extends or calls on their own: [`functions`] (the function set and gplearn's
//! `make_function`), [`fitness`] (metrics as numpy computes them, `make_fitness`), [`program`]
//! (flat prefix programs, their text forms), [`eval`] (vectorized evaluation over column
//! buffers), [`init`] (random programs), [`operators`] (crossover and mutations), [`selection`]
//! (tournaments), [`survivors`] (the next generation: gplearn's replacement), [`nsga2`]
//! (NSGA-II's survivors and front choice, beyond gplearn), [`variation`] (gplearn's operators and the optional offspring steps),
//! [`steps`] (the creator, variation, local search and evaluator a run composes, Operon's
//! shape),
//! [`optimize`] (constant optimization), [`polish`] (the minimax polish), [`random`]
//! (per-program random streams), [`budget`] (the stop flag and the time budget every phase
//! checks), [`regressor`] (the evolutionary loop that composes them), [`error`], [`text`].
//! Internal, one job each: `problem` (checked features, target and weights), `individual` (the
//! population's data), `score` (the one scorer), `scaling` (linear scaling), `archive` (the
//! optional Pareto archive), `console` (gplearn's verbose table), `memory` (the memory available, for the population
//! bound).

// No panics on any input: unwrap, expect and panic are errors outside tests (test code may
// assert freely).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

mod archive;
pub mod budget;
mod console;
pub mod error;
pub mod eval;
pub mod fitness;
pub mod functions;
mod individual;
pub mod init;
mod memory;
pub mod nsga2;
pub mod operators;
pub mod optimize;
pub mod params;
pub mod polish;
mod problem;
pub mod program;
pub mod random;
pub mod regressor;
mod scaling;
mod score;
pub mod selection;
pub mod steps;
pub mod survivors;
pub mod text;
pub mod variation;

pub use archive::{FrontEntry, Size};
pub use error::{Error, Result};
pub use eval::{Columns, Evaluator};
pub use fitness::Metric;
pub use functions::Function;
pub use individual::{GenLog, Individual, Lineage, StopReason};
pub use init::InitMethod;
pub use optimize::ConstOpt;
pub use params::{Params, Parsimony};
pub use polish::Polish;
pub use problem::{Batch, Problem};
pub use program::{Node, Program};
pub use regressor::{Hooks, SymbolicRegressor, check_features};
pub use score::{Scored, Scorer};
pub use steps::Steps;
