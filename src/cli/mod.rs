//! Command-line parsing and dispatch. Every failure is one line on stderr and exit status 2.

mod bench;
mod codegen;
mod coef;
mod evalprog;
mod fit;
mod formula;
mod furnace;
mod gpargs;
mod grid;
mod kulla_conty;
mod report;
mod reproduce;
mod sample;
mod score;
mod sweep;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use normfit::Error;
use std::ffi::OsString;
use std::sync::atomic::{AtomicBool, Ordering};

/// normfit: energy-normalization coefficients of the angle-based lobe cos^k(a x), and a native
/// gplearn-compatible symbolic regressor to fit closed formulas for them.
#[derive(Debug, Parser)]
#[command(name = "normfit", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Write the training grid coef(n, k, Q) as CSV (default: data/grid_low.csv and data/grid_high.csv).
    Grid(grid::Args),
    /// Compute one coefficient coef(n, k, Q), exactly or with the paper's formula.
    Coef(coef::Args),
    /// The white-furnace test: the directional albedo of the normalized lobe as a BRDF.
    Furnace(furnace::Args),
    /// The white furnace of GGX with Kulla-Conty compensation from fits of E and E_avg.
    #[command(name = "kulla-conty")]
    KullaConty(kulla_conty::Args),
    /// Directions from the lobe's exact importance sampler, with their density.
    Sample(sample::Args),
    /// Fit a program with the native gplearn-compatible SymbolicRegressor.
    Fit(Box<fit::Args>),
    /// Print the predictions of one program, or of one program per line of a file.
    #[command(name = "eval-program")]
    EvalProgram(evalprog::Args),
    /// Raw fitness, penalized fitness and R^2 of programs on a data file.
    Score(score::Args),
    /// R^2 and residual reports, Tables 1 and 2, error against run time, stability.
    Report(report::Args),
    /// A family of fits over population sizes, generations and seeds.
    Sweep(sweep::Args),
    /// Speed figures: evaluation throughput, fit speed, integrals; against gplearn.
    Bench(bench::Args),
    /// Normalization functions from fits (Rust, WGSL or GLSL), for a scene only what it needs.
    Codegen(codegen::Args),
    /// A fit's program simplified into a short formula (infix or LaTeX), checked against it.
    Formula(formula::Args),
    /// The main job: grids, the paper's two fits, the report and the generated Rust.
    Reproduce(reproduce::Args),
}

/// The command line's grammar, with the parameter defaults (from `Params`) in the help.
fn command() -> clap::Command {
    Cli::command().mut_subcommand("fit", |c| gpargs::with_defaults(c, &gpargs::fit_base()))
}

/// Set by the first SIGINT/SIGTERM while a command that can stop gracefully (`fit`) runs.
static STOP: AtomicBool = AtomicBool::new(false);
/// Whether the running command stops gracefully on the first signal.
static GRACEFUL: AtomicBool = AtomicBool::new(false);

/// The stop flag a graceful command polls; calling this makes the first signal set it instead of
/// exiting.
pub(crate) fn graceful_stop() -> &'static AtomicBool {
    GRACEFUL.store(true, Ordering::SeqCst);
    &STOP
}

/// SIGINT and SIGTERM: a graceful command gets its stop flag set once; otherwise (or the second
/// time) every temporary file being written is removed and the process exits with 130.
fn install_signal_handler() {
    let _ = ctrlc::set_handler(|| {
        if GRACEFUL.load(Ordering::SeqCst) && !STOP.swap(true, Ordering::SeqCst) {
            normfit::say_err!(
                "normfit: interrupted: stopping, keeping the best program so far (Ctrl-C again to abort)"
            );
            return;
        }
        normfit::io::remove_temporaries();
        std::process::exit(130);
    });
}

/// Runs the command line `args` and returns the process exit status.
pub fn run(args: impl IntoIterator<Item = OsString>) -> i32 {
    install_signal_handler();
    let cli = match command()
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    let result = match cli.command {
        Command::Grid(a) => grid::run(a),
        Command::Coef(a) => coef::run(a),
        Command::Fit(a) => fit::run(*a),
        Command::Furnace(a) => furnace::run(a),
        Command::KullaConty(a) => kulla_conty::run(a),
        Command::Sample(a) => sample::run(a),
        Command::EvalProgram(a) => evalprog::run(a),
        Command::Score(a) => score::run(a),
        Command::Report(a) => report::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Codegen(a) => codegen::run(a),
        Command::Formula(a) => formula::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => fail(&e),
    }
}

/// `e` in the command line's words: the library's message, with the flag that changes the
/// outcome where there is one.
fn phrase(e: &Error) -> String {
    match e {
        Error::RecordData { record, message } => {
            format!("{record}: its data (field 'data'; --data overrides): {message}")
        }
        Error::FormulaDiffers { .. } => format!("{e}; --allow-diff prints it anyway"),
        Error::ModuleFor { module, .. } => format!(
            "invalid module = {module}: allowed only with --lang rust (WGSL and GLSL have no modules)"
        ),
        Error::SamplingWithoutScene => "invalid sampling = (no scene): allowed --sampling with --scene (samplers are made for a scene's materials)".into(),
        _ => e.to_string(),
    }
}

/// Prints `e` as one line on stderr; returns exit status 2.
fn fail(e: &Error) -> i32 {
    // One line whatever the input put into the message.
    let text: String = phrase(e)
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    normfit::say_err!("normfit: error: {text}");
    2
}

/// Help and version go to stdout with status 0; every other clap error becomes one line.
fn clap_error(e: clap::Error) -> i32 {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            0
        }
        // A bare `normfit` (or a subcommand group without one) is a usage error.
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            normfit::say_err!("normfit: error: a command is required (normfit --help lists them)");
            2
        }
        _ => {
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            let line = line.join(" ");
            normfit::say_err!(
                "normfit: error: {}",
                line.strip_prefix("error: ").unwrap_or(&line)
            );
            2
        }
    }
}

/// A clap value parser for a number that must satisfy `check` (so the message names the
/// allowed range).
pub(crate) fn number(
    check: fn(f64) -> normfit::Result<f64>,
) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |s: &str| {
        // Text that is not a number (or underflows to 0) is checked as NaN, so the message
        // still names the range.
        let parsed = normfit::io::parse_number(s);
        let underflow = parsed.is_none() && s.trim().parse::<f64>().is_ok();
        check(parsed.unwrap_or(f64::NAN)).map_err(|e| match e {
            Error::Param { name, allowed, .. } => Error::Param {
                name,
                value: s.to_string(),
                allowed: if underflow {
                    format!("{allowed}, in f64 (nonzero values below 4.9e-324 would read as 0)")
                } else {
                    allowed
                },
            }
            .to_string(),
            other => other.to_string(),
        })
    }
}

/// A clap value parser for a whole number of type `T` named `name`: anything else (a negative
/// number, `1e3`, `NaN`, text) is refused with the flag's name and what it takes.
pub(crate) fn whole<T>(name: &'static str) -> impl Fn(&str) -> Result<T, String> + Clone
where
    T: std::str::FromStr + TryFrom<u64> + Send + Sync + Clone + 'static,
{
    move |s: &str| {
        s.trim()
            .parse::<u64>()
            .ok()
            .and_then(|v| T::try_from(v).ok())
            .ok_or_else(|| {
                Error::param(
                    name,
                    normfit::io::short(s),
                    "a whole number >= 0 (digits only)",
                )
                .to_string()
            })
    }
}

/// Writes `text` to `path` atomically, or to stdout when `path` is `-`. A closed stdout pipe
/// ends quietly (as Unix tools do); any other write error is a typed error.
/// Writes `pieces` to stdout as they come (memory bounded by one piece, whatever the total): a
/// closed pipe ends it quietly, and the pieces after it are never computed.
pub(crate) fn stream_stdout<T: AsRef<[u8]>>(
    pieces: impl IntoIterator<Item = T>,
) -> normfit::Result<()> {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for piece in pieces {
        match out.write_all(piece.as_ref()) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            Err(e) => return Err(Error::io("stdout", format!("cannot write: {e}"))),
        }
    }
    match out.flush() {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::io("stdout", format!("cannot write: {e}"))),
    }
}

/// `v` as pretty-printed JSON with a final newline (`what` names it in the error).
pub(crate) fn pretty_json<T: serde::Serialize>(what: &str, v: &T) -> normfit::Result<String> {
    serde_json::to_string_pretty(v)
        .map(|s| s + "\n")
        .map_err(|e| normfit::Error::data(what, e.to_string()))
}

pub(crate) fn write_output(path: &std::path::Path, text: &str) -> normfit::Result<()> {
    if path.as_os_str() != "-" {
        return normfit::io::write_atomic(path, text.as_bytes());
    }
    stream_stdout([text])
}
