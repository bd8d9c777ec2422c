//! The engine: gplearn's SymbolicRegressor from the library and the CLI, and the search beyond gplearn.

#[path = "../common/mod.rs"]
mod common;

mod beyond_gplearn;
mod cli;
mod front;
mod library;
