//! `normfit eval-program (--program STR | --programs FILE | --fit FILE) [--data FILE.csv]
//! [--features ...] [--json]`
//!
//! Output: with one program, one prediction per line (one line per data row); with several
//! (`--programs`), one line per program with its predictions comma-separated; with `--json`,
//! `{"predictions": [[...], ...]}`, one array per program. Numbers round-trip exactly;
//! non-finite values are `NaN`, `inf`, `-inf` (strings in JSON).

use super::gpargs::Purpose;
use super::gpargs::{DataArgs, ProgramArgs, json_num, num};
use normfit::Result;
use normfit::gp::{Columns, Evaluator};
use rayon::prelude::*;

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Output: one program: one prediction per line, one line per data row. Several programs \
(--programs): one line per program, its predictions comma-separated. --json: {\"predictions\": [[...], ...]}, \
one array per program. Numbers round-trip exactly; non-finite values print as NaN, inf, -inf (strings in JSON)."
)]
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
    let fit = a.programs.fit()?;
    let data = a.data.load(fit.as_ref(), Purpose::Predict)?;
    let programs = a.programs.load(&data.feature_names(), fit.as_ref())?;
    let slices = data.feature_slices();
    let x = Columns::from_slices(&slices, data.table.n_rows())?;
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
    super::write_output(std::path::Path::new("-"), &out)
}
