//! `normfit score (--program STR | --programs FILE) --data FILE.csv [--target COL] [--metric M] [--json]`

use super::gpargs::{DataArgs, ProgramArgs, json_num, num};
use normfit::gp::fitness::{Scratch, r2_score};
use normfit::gp::{Columns, Evaluator, Metric};
use normfit::{Error, Result};
use rayon::prelude::*;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    programs: ProgramArgs,
    #[command(flatten)]
    data: DataArgs,
    /// Fitness metric: 'mean absolute error' (or mae), mse, rmse, pearson, spearman.
    #[arg(long, default_value = "mean absolute error")]
    metric: String,
    /// Parsimony coefficient for the penalized fitness.
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    parsimony_coefficient: f64,
    /// A column of sample weights (excluded from the default features).
    #[arg(long)]
    sample_weight: Option<String>,
    /// Print one JSON object with every program's figures and the evaluation throughput.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let metric = Metric::from_name(a.metric.trim())?;
    if !a.parsimony_coefficient.is_finite() {
        return Err(Error::param(
            "parsimony_coefficient",
            a.parsimony_coefficient,
            "a finite number",
        ));
    }
    let (table, mut sel) = a.data.load()?;
    let w = match &a.sample_weight {
        Some(c) => {
            let j = table.index(c)?;
            sel.features.retain(|&f| f != j);
            Some(table.columns[j].as_slice())
        }
        None => None,
    };
    let target = sel
        .target
        .ok_or_else(|| Error::param("target", "none", "a column to score against"))?;
    let y = &table.columns[target];
    let names = table.feature_names(&sel);
    let programs = a.programs.load(&names)?;
    let cols = table.feature_columns(&sel);
    let n = table.n_rows();
    let x = Columns::new(&cols, n);
    let t0 = Instant::now();
    let results: Vec<(f64, f64)> = programs
        .par_iter()
        .map_init(
            || (Evaluator::new(), vec![0.0; n], Scratch::default()),
            |(ev, pred, scratch), p| {
                ev.eval_into(p, x, pred);
                (metric.raw(y, pred, w, scratch), r2_score(y, pred, w))
            },
        )
        .collect();
    let secs = t0.elapsed().as_secs_f64();
    let node_rows: f64 = programs.iter().map(|p| (p.len() * n) as f64).sum();
    if a.json {
        let items: Vec<serde_json::Value> = programs
            .iter()
            .zip(&results)
            .map(|(p, &(raw, r2))| {
                serde_json::json!({
                    "raw_fitness": json_num(raw),
                    "fitness": json_num(metric.penalized(raw, a.parsimony_coefficient, p.len())),
                    "r2": json_num(r2),
                    "length": p.len(),
                    "depth": p.depth(),
                })
            })
            .collect();
        let v = serde_json::json!({
            "metric": metric.name(),
            "parsimony_coefficient": a.parsimony_coefficient,
            "n_rows": n,
            "n_programs": programs.len(),
            "results": items,
            "node_row_evals": node_rows,
            "seconds": secs,
            "node_row_evals_per_s": node_rows / secs.max(1e-12),
            "threads": rayon::current_num_threads(),
        });
        println!("{v}");
    } else {
        println!("raw_fitness,fitness,r2,length");
        for (p, &(raw, r2)) in programs.iter().zip(&results) {
            let pen = metric.penalized(raw, a.parsimony_coefficient, p.len());
            println!("{},{},{},{}", num(raw), num(pen), num(r2), p.len());
        }
        eprintln!(
            "normfit: {} programs x {n} rows in {secs:.3} s: {:.3e} node-row evaluations/s",
            programs.len(),
            node_rows / secs.max(1e-12)
        );
    }
    Ok(())
}
