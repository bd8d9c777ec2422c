//! Reports: what they contain, and that every figure stays inside its fit's domain.

#[path = "../common/mod.rs"]
mod common;

mod report;
mod script_outputs;
mod truth;
