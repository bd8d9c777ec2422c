//! `normfit eval-program (--program STR | --programs FILE) --data FILE.csv [--features ...] [--json]`

use super::gpargs::{DataArgs, ProgramArgs, json_num, num};
use normfit::Result;
use normfit::gp::{Columns, Evaluator};
use rayon::prelude::*;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    programs: ProgramArgs,
    #[command(flatten)]
    data: DataArgs,
    /// Print {"predictions": [[...], ...]} (one array per program; non-finite values as strings).
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let (table, sel) = a.data.load()?;
    let names = table.feature_names(&sel);
    let programs = a.programs.load(&names)?;
    let cols = table.feature_columns(&sel);
    let x = Columns::new(&cols, table.n_rows());
    let preds: Vec<Vec<f64>> = programs
        .par_iter()
        .map_init(Evaluator::new, |ev, p| ev.eval(p, x))
        .collect();
    let mut out = String::new();
    if a.json {
        let v: Vec<Vec<serde_json::Value>> = preds
            .iter()
            .map(|p| p.iter().map(|&v| json_num(v)).collect())
            .collect();
        out = serde_json::json!({ "predictions": v }).to_string();
        out.push('\n');
    } else if preds.len() == 1 {
        for v in &preds[0] {
            out += &num(*v);
            out.push('\n');
        }
    } else {
        for p in &preds {
            let line: Vec<String> = p.iter().map(|v| num(*v)).collect();
            out += &line.join(",");
            out.push('\n');
        }
    }
    use std::io::Write;
    std::io::stdout()
        .lock()
        .write_all(out.as_bytes())
        .map_err(|e| normfit::Error::io("stdout", e))
}
