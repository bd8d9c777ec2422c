//! Hostile input and seeded fuzzing: no panic, no clobbered file, one-line errors.

#[path = "../common/mod.rs"]
mod common;

mod bounded;
mod edited;
mod fuzz;
mod hostile;
