//! Shared flags: data selection and program input.

use normfit::dataset::{Selection, Table};
use normfit::gp::Program;
use normfit::{Error, Result};
use std::path::{Path, PathBuf};

/// `--data FILE.csv [--features a,b,c] [--target COL]`
#[derive(Debug, clap::Args)]
pub struct DataArgs {
    /// Input CSV with a header row.
    #[arg(long)]
    pub data: PathBuf,
    /// Feature columns, comma-separated, in program order X0, X1, ... (default: every column
    /// but the target, in file order).
    #[arg(long, value_delimiter = ',')]
    pub features: Option<Vec<String>>,
    /// Target column (default: the last column; 'none' for no target).
    #[arg(long)]
    pub target: Option<String>,
}

impl DataArgs {
    pub fn load(&self) -> Result<(Table, Selection)> {
        let table = Table::read_csv(&self.data)?;
        let sel = table.select(self.features.as_deref(), self.target.as_deref())?;
        Ok((table, sel))
    }
}

/// `--program STR | --programs FILE`
#[derive(Debug, clap::Args)]
#[group(required = true, multiple = false)]
pub struct ProgramArgs {
    /// One program in gplearn syntax, e.g. 'add(mul(X0, X1), 0.5)'.
    #[arg(long)]
    pub program: Option<String>,
    /// A file with one program per line (blank lines and lines starting with '#' are skipped).
    #[arg(long)]
    pub programs: Option<PathBuf>,
}

impl ProgramArgs {
    /// The programs, parsed against the feature names (X0.. always work) and checked against
    /// the number of features.
    pub fn load(&self, names: &[String]) -> Result<Vec<Program>> {
        let texts: Vec<(String, String)> = match (&self.program, &self.programs) {
            (Some(p), _) => vec![("--program".into(), p.clone())],
            (None, Some(path)) => read_lines(path)?,
            (None, None) => unreachable!("clap requires one"),
        };
        texts
            .iter()
            .map(|(origin, t)| {
                let p = Program::parse(t, Some(names))
                    .map_err(|e| Error::data(origin, e.to_string()))?;
                normfit::gp::regressor::check_features(&p, names.len())
                    .map_err(|e| Error::data(origin, e.to_string()))?;
                Ok(p)
            })
            .collect()
    }
}

fn read_lines(path: &Path) -> Result<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let lines: Vec<(String, String)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            (
                format!("{}:{}", path.display(), i + 1),
                l.trim().to_string(),
            )
        })
        .collect();
    if lines.is_empty() {
        return Err(Error::data(path.display(), "no programs"));
    }
    Ok(lines)
}

/// A float formatted for machine reading: shortest round trip, `NaN`, `inf`, `-inf`.
pub fn num(v: f64) -> String {
    normfit::io::fmt_f64(v)
}

/// JSON for a float: a number, or the strings "NaN", "inf", "-inf".
pub fn json_num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::json!(num(v))
    }
}
