//! `normfit bench [--quick] [--json FILE] [--with-gplearn]`: speed figures, measured in one run
//! ([`normfit::bench::run`]), printed as text and optionally written as JSON.

use normfit::Result;
use normfit::bench::{self, Options};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fewer sizes and shorter runs (under a minute).
    #[arg(long)]
    quick: bool,
    /// Also write every figure as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Time real gplearn too (needs .venv from scripts/requirements.txt): generations scaled down
    /// and extrapolated linearly to the paper's 1000, labelled as such.
    #[arg(long)]
    with_gplearn: bool,
}

pub fn run(a: Args) -> Result<()> {
    if let Some(path) = &a.json
        && path.as_os_str() != "-"
    {
        normfit::io::check_writable(path)?;
    }
    let opts = Options {
        quick: a.quick,
        with_gplearn: a.with_gplearn,
    };
    let report = bench::run(opts, &|step| normfit::say_err!("normfit bench: {step}"))?;
    super::write_output(std::path::Path::new("-"), &report.text())?;
    if let Some(path) = &a.json {
        let text = super::pretty_json("bench", &report)?;
        super::write_output(path, &text)?;
    }
    Ok(())
}
