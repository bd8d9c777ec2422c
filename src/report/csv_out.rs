//! The report's CSV files from the [`Report`] model, written through the csv crate (fields
//! quoted where they need it): `summary.csv`, `table2_<fit>.csv`, `table1.csv`,
//! `error_vs_time_<fit>.csv`, `stability.csv`. A missing value is an empty field.

use super::model::{FitReport, Report};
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

/// One CSV file: its name in the report's folder, its header and its rows.
struct CsvFile {
    name: String,
    header: &'static [&'static str],
    rows: Vec<Vec<String>>,
}

/// Writes every CSV of the report into `out`.
pub fn write_all(r: &Report, out: &Path) -> Result<()> {
    let mut files = vec![summary(r)];
    for x in &r.fits {
        files.extend(per_fit(x));
    }
    files.extend(table1(r));
    files.extend(stability(r));
    for f in files {
        write(out, &f.name, f.header, &f.rows)?;
    }
    Ok(())
}

/// `summary.csv`: one row per fit.
fn summary(r: &Report) -> CsvFile {
    let rows: Vec<Vec<String>> = r
        .fits
        .iter()
        .map(|x| {
            let f = &x.fit;
            vec![
                f.name.clone(),
                f.record.engine.clone(),
                fmt_f64(x.residuals.r2),
                opt(paper_r2(f.range(crate::derived::Param::Q))),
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
    CsvFile {
        name: "summary.csv".into(),
        header: &[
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
        rows,
    }
}

/// `table2_<fit>.csv` and `error_vs_time_<fit>.csv` of one fit.
fn per_fit(x: &FitReport) -> [CsvFile; 2] {
    let table2 = x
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
    let timeline = x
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
    [
        CsvFile {
            name: format!("table2_{}.csv", x.fit.name),
            header: &["Q", "k", "published", "paper_formula", "fit"],
            rows: table2,
        },
        CsvFile {
            name: format!("error_vs_time_{}.csv", x.fit.name),
            header: &["gen", "elapsed_s", "best_fitness", "r2", "max_energy_error"],
            rows: timeline,
        },
    ]
}

/// `table1.csv`, where the report has the paper's Table 1.
fn table1(r: &Report) -> Option<CsvFile> {
    let t1 = r.table1.as_ref()?;
    let rows = t1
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
    Some(CsvFile {
        name: "table1.csv".into(),
        header: &["Q", "k", "published_percent", "computed_percent"],
        rows,
    })
}

/// `stability.csv`, where the report has the stiff cases.
fn stability(r: &Report) -> Option<CsvFile> {
    let st = r.stability.as_ref()?;
    let rows = st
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
    Some(CsvFile {
        name: "stability.csv".into(),
        header: &[
            "n",
            "k",
            "Q",
            "reference",
            "ours",
            "rel_err",
            "rel_estimate",
            "method",
        ],
        rows,
    })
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
