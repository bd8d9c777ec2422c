//! The fits codegen works from, with the figures their comments quote, and which of their
//! columns are the parameters n, k, Q.

use super::names::*;
use crate::accuracy;
use crate::error::{Error, Result};
use crate::record::Fit;
use std::path::PathBuf;

/// A fit with the figures its doc comment quotes.
#[derive(Debug, Clone)]
pub struct FitInfo {
    /// The fit.
    pub fit: Fit,
    /// Max energy error over its Table 2 cells inside its domain (as in the report).
    pub max_energy_error: f64,
    /// Those cells, in words.
    pub cells_text: String,
    /// R^2 of its program on its training data, recomputed (`None` where that data is not at
    /// hand: the doc then quotes the record's, saying so).
    pub r2: Option<f64>,
}

impl FitInfo {
    /// A fit with its max energy error over the Table 2 cells of its Q range; a typed error if
    /// codegen cannot take its inputs.
    pub fn new(fit: Fit) -> Result<FitInfo> {
        // Its name lands in identifiers and comments: only a plain file stem is taken.
        fit_ident(&fit.name).map_err(|e| Error::data(fit.path.display(), e))?;
        if fit.program.has_custom() {
            return Err(Error::data(
                fit.path.display(),
                "the program calls a function made at run time (make_function): no code can be generated for it",
            ));
        }
        input_map(&fit)?;
        let r2 = recomputed_r2(&fit)?;
        let cells = accuracy::domain_cells(&fit)?;
        Ok(FitInfo {
            max_energy_error: accuracy::max_energy_error(&fit, &cells)?,
            cells_text: accuracy::cells_text(&cells),
            r2,
            fit,
        })
    }
}

/// R^2 of the fit's program on its training data where that data can be read, checked against
/// the record's: a record whose `r2` its program does not give (an edited program) is refused,
/// so no comment quotes a figure the code does not have.
fn recomputed_r2(fit: &Fit) -> Result<Option<f64>> {
    let Ok((pts, y)) = fit.training_data() else {
        return Ok(None);
    };
    let r2 = crate::gp::fitness::r2_score(&y, &fit.eval(&pts)?, None);
    let says = fit.record.r2;
    let same = r2 == says || (r2 - says).abs() <= 1e-9 * says.abs().max(1.0);
    if !same {
        return Err(Error::data(
            fit.path.display(),
            format!(
                "field 'r2': the record says {}, but its program gives {} on its training data \
                 (the program was edited after the fit): refit, or restore the saved program",
                crate::io::fmt_f64(says),
                crate::io::fmt_f64(r2)
            ),
        ));
    }
    Ok(Some(r2))
}

/// Loads fits and computes their max energy error over the Table 2 cells of their Q range.
pub fn load_fits(paths: &[PathBuf]) -> Result<Vec<FitInfo>> {
    if paths.is_empty() {
        return Err(Error::param("fits", "(none)", "at least one fit file"));
    }
    paths.iter().map(|p| FitInfo::new(Fit::load(p)?)).collect()
}

/// The generated function's variables: its parameters n, k, q, then the derived quantities
/// ([`crate::derived::QUANTITIES`]), variable `3 + i` being quantity `i`.
pub(super) fn var_names() -> Vec<&'static str> {
    let params = crate::derived::Param::ALL.iter().map(|p| p.name());
    params
        .chain(crate::derived::QUANTITIES.iter().map(|q| q.name))
        .collect()
}

/// The variable of each of the fit's features (by the data column behind it): a parameter, or
/// a derived quantity that is a column.
pub(super) fn input_map(fit: &Fit) -> Result<Vec<usize>> {
    use crate::derived::{Param, TABLE};
    fit.quantities()
        .into_iter()
        .map(|c| {
            let name = if c == "Q" { "q" } else { c };
            let param = Param::ALL.iter().position(|p| p.name() == name);
            param
                .or_else(|| TABLE.column_index(name).map(|i| 3 + i))
                .ok_or_else(|| {
                    Error::data(
                        fit.path.display(),
                        format!(
                            "column '{c}': codegen supports n, k, Q and {}",
                            TABLE.columns().join(", ")
                        ),
                    )
                })
        })
        .collect()
}
