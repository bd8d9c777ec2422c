//! The `normfit` command: a thin layer over the library (parse, validate, call, print).

// No panics on any input: unwrap, expect and panic are errors outside tests (test code may
// assert freely).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

mod cli;

fn main() {
    std::process::exit(cli::run(std::env::args_os()));
}
