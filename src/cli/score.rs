//! `normfit score (--program STR | --programs FILE | --fit FILE) [--data FILE.csv] [--target COL]
//! [--metric M] [--json]`

use super::gpargs::Purpose;
use super::gpargs::{DataArgs, ProgramArgs, json_num, num};
use normfit::gp::fitness::{Scratch, r2_score};
use normfit::gp::{Evaluator, Metric, Params, Parsimony};
use normfit::{Error, Result};
use rayon::prelude::*;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    programs: ProgramArgs,
    #[command(flatten)]
    data: DataArgs,
    /// Fitness metric: 'mean absolute error' (or mae), mse, rmse, pearson, spearman (default:
    /// the fit's, else gplearn's).
    #[arg(long)]
    metric: Option<Metric>,
    /// Parsimony coefficient for the penalized fitness: a number or 'auto' (over the programs
    /// scored; default: the fit's, else gplearn's).
    #[arg(long, allow_hyphen_values = true)]
    parsimony_coefficient: Option<Parsimony>,
    /// Print one JSON object with every program's figures and the evaluation throughput.
    #[arg(long)]
    json: bool,
}

/// gplearn's `auto` coefficient over the scored programs (finite fitness only).
fn auto_coefficient(lengths: &[usize], raw: &[f64]) -> f64 {
    let (l, f): (Vec<f64>, Vec<f64>) = lengths
        .iter()
        .zip(raw)
        .filter(|(_, r)| r.is_finite())
        .map(|(&l, &r)| (l as f64, r))
        .unzip();
    normfit::gp::fitness::covariant_parsimony(&l, &f)
}

pub fn run(a: Args) -> Result<()> {
    let fit = a.programs.fit()?;
    let base = fit
        .as_ref()
        .map_or_else(Params::default, |f| f.record.settings.clone());
    let metric = a.metric.unwrap_or(base.metric);
    let parsimony = a
        .parsimony_coefficient
        .unwrap_or(base.parsimony_coefficient);
    let data = a.data.load(fit.as_ref(), Purpose::Score)?;
    let slices = data.feature_slices();
    let problem = data.problem(&slices)?;
    let programs = a.programs.load(&data.feature_names(), fit.as_ref())?;
    let (x, y, w) = (problem.x(), problem.y(), problem.w());
    let n = problem.n_rows();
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
    let lengths: Vec<usize> = programs.iter().map(|p| p.len()).collect();
    let raws: Vec<f64> = results.iter().map(|r| r.0).collect();
    let c = match parsimony {
        Parsimony::Fixed(c) => c,
        Parsimony::Auto => auto_coefficient(&lengths, &raws),
    };
    if !c.is_finite() {
        return Err(Error::param(
            "parsimony_coefficient",
            num(c),
            "a finite number or auto",
        ));
    }
    let node_rows: f64 = programs.iter().map(|p| (p.len() * n) as f64).sum();
    let out = if a.json {
        let items: Vec<serde_json::Value> = programs
            .iter()
            .zip(&results)
            .map(|(p, &(raw, r2))| {
                serde_json::json!({
                    "raw_fitness": json_num(raw),
                    "fitness": json_num(metric.penalized(raw, c, p.len())),
                    "r2": json_num(r2),
                    "length": p.len(),
                    "depth": p.depth(),
                })
            })
            .collect();
        let v = serde_json::json!({
            "metric": metric.name(),
            "parsimony_coefficient": c,
            "n_rows": n,
            "n_programs": programs.len(),
            "results": items,
            "node_row_evals": node_rows,
            "seconds": secs,
            "node_row_evals_per_s": node_rows / secs.max(1e-12),
            "threads": rayon::current_num_threads(),
        });
        format!("{v}\n")
    } else {
        let mut s = String::from("raw_fitness,fitness,r2,length\n");
        for (p, &(raw, r2)) in programs.iter().zip(&results) {
            let pen = metric.penalized(raw, c, p.len());
            s += &format!("{},{},{},{}\n", num(raw), num(pen), num(r2), p.len());
        }
        s
    };
    super::write_output(std::path::Path::new("-"), &out)?;
    if !a.json {
        normfit::say_err!(
            "normfit: {} programs x {n} rows in {secs:.3} s: {:.3e} node-row evaluations/s",
            programs.len(),
            node_rows / secs.max(1e-12)
        );
    }
    Ok(())
}
