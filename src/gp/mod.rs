//! A native genetic-programming engine that mirrors gplearn 0.4.3's `SymbolicRegressor`.
//!
//! It knows nothing of BRDFs: it fits any table of features to a target. Modules, each with one
//! job: [`functions`] (the function set and its closures), [`program`] (flat prefix programs,
//! their text forms), [`eval`] (vectorized evaluation over column buffers), [`init`] (random
//! programs), [`operators`] (crossover and mutations), [`selection`] (tournaments),
//! [`fitness`] (metrics as numpy computes them), [`random`] (per-program random streams) and
//! [`regressor`] (parameters and the evolutionary loop).

pub mod eval;
pub mod fitness;
pub mod functions;
pub mod init;
pub mod operators;
pub mod optimize;
pub mod program;
pub mod random;
pub mod regressor;
pub mod selection;

pub use eval::{Columns, Evaluator};
pub use fitness::Metric;
pub use functions::Function;
pub use init::InitMethod;
pub use optimize::ConstOpt;
pub use program::{Node, Program};
pub use regressor::{FrontEntry, GenLog, Hooks, Params, Parsimony, SymbolicRegressor};
