//! The report's CSV files from the [`Report`] model, written through the csv crate (fields
//! quoted where they need it): `summary.csv`, `table2_<fit>.csv`, `table1.csv`,
//! `error_vs_time_<fit>.csv`, `stability.csv`. A missing value is an empty field.

use super::model::Report;
use super::paper_r2;
use crate::error::Result;
use crate::io::{csv_text, fmt_f64, write_atomic};
use std::path::Path;

/// A number, or an empty field where there is no value (NaN).
fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        fmt_f64(v)
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}

fn write(out: &Path, name: &str, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
    write_atomic(&out.join(name), csv_text(header, rows)?.as_bytes())
}

/// Writes every CSV of the report into `out`.
pub fn write_all(r: &Report, out: &Path) -> Result<()> {
    let summary: Vec<Vec<String>> = r
        .fits
        .iter()
        .map(|x| {
            let f = &x.fit;
            vec![
                f.name.clone(),
                f.record.engine.clone(),
                fmt_f64(x.residuals.r2),
                opt(paper_r2(f.range("Q"))),
                fmt_f64(x.residuals.mae),
                fmt_f64(x.residuals.rmse),
                fmt_f64(x.residuals.max_abs),
                fmt_f64(x.residuals.max_rel),
                num(x.max_energy_error),
                f.program.len().to_string(),
                f.program.depth().to_string(),
                f.record.log.len().to_string(),
                fmt_f64(f.record.wall_s),
                f.program.to_infix(Some(f.features())),
            ]
        })
        .collect();
    write(
        out,
        "summary.csv",
        &[
            "fit",
            "engine",
            "r2",
            "paper_r2",
            "mae",
            "rmse",
            "max_abs_residual",
            "max_rel_residual",
            "max_energy_error",
            "length",
            "depth",
            "generations",
            "wall_s",
            "infix",
        ],
        &summary,
    )?;
    for x in &r.fits {
        let rows: Vec<Vec<String>> = x
            .table2
            .iter()
            .map(|t| {
                vec![
                    fmt_f64(t.q),
                    fmt_f64(t.k),
                    opt(t.published),
                    opt(t.paper_formula),
                    fmt_f64(t.fit),
                ]
            })
            .collect();
        write(
            out,
            &format!("table2_{}.csv", x.fit.name),
            &["Q", "k", "published", "paper_formula", "fit"],
            &rows,
        )?;
        let rows: Vec<Vec<String>> = x
            .timeline
            .iter()
            .map(|t| {
                vec![
                    t.generation.to_string(),
                    fmt_f64(t.elapsed_s),
                    fmt_f64(t.best_fitness),
                    fmt_f64(t.r2),
                    num(t.max_energy_error),
                ]
            })
            .collect();
        write(
            out,
            &format!("error_vs_time_{}.csv", x.fit.name),
            &["gen", "elapsed_s", "best_fitness", "r2", "max_energy_error"],
            &rows,
        )?;
    }
    if let Some(t1) = &r.table1 {
        let rows: Vec<Vec<String>> = t1
            .iter()
            .map(|t| {
                vec![
                    fmt_f64(t.q),
                    fmt_f64(t.k),
                    opt(t.published_percent),
                    fmt_f64(t.computed_percent),
                ]
            })
            .collect();
        write(
            out,
            "table1.csv",
            &["Q", "k", "published_percent", "computed_percent"],
            &rows,
        )?;
    }
    if let Some(st) = &r.stability {
        let rows: Vec<Vec<String>> = st
            .iter()
            .map(|s| {
                vec![
                    fmt_f64(s.n),
                    fmt_f64(s.k),
                    fmt_f64(s.q),
                    s.reference.clone(),
                    fmt_f64(s.ours),
                    fmt_f64(s.rel_err),
                    fmt_f64(s.rel_estimate),
                    s.method.to_string(),
                ]
            })
            .collect();
        write(
            out,
            "stability.csv",
            &[
                "n",
                "k",
                "Q",
                "reference",
                "ours",
                "rel_err",
                "rel_estimate",
                "method",
            ],
            &rows,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_with_commas_or_quotes_are_quoted() {
        let text = csv_text(&["a", "b"], &[vec!["max(x, y)", "say \"hi\""]]).unwrap();
        assert_eq!(text, "a,b\n\"max(x, y)\",\"say \"\"hi\"\"\"\n");
    }
}
