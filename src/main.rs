//! The `normfit` command: a thin layer over the library (parse, validate, call, print).

mod cli;

fn main() {
    std::process::exit(cli::run(std::env::args_os()));
}
