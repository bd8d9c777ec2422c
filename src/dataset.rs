//! Numeric tables from CSV: named columns of f64, and the choice of features and target.

use crate::error::{Error, Result};
use std::path::Path;

/// A numeric table: a header of names and one `Vec<f64>` per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Where it came from (for messages).
    pub origin: String,
    /// Column names.
    pub names: Vec<String>,
    /// Columns, each of the same length.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Reads a CSV file with a header row; every field must be a number (`nan`, `inf` and
    /// `-inf` are numbers too).
    pub fn read_csv(path: &Path) -> Result<Table> {
        let origin = path.display().to_string();
        let mut rdr = csv::Reader::from_path(path).map_err(|e| Error::io(path, e))?;
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| Error::data(&origin, e))?
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        if names.is_empty() || names.iter().any(|n| n.is_empty()) {
            return Err(Error::data(&origin, "the header must name every column"));
        }
        let mut columns = vec![Vec::new(); names.len()];
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| Error::data(&origin, e))?;
            if rec.len() != names.len() {
                return Err(Error::data(
                    &origin,
                    format!(
                        "line {}: {} fields, expected {}",
                        i + 2,
                        rec.len(),
                        names.len()
                    ),
                ));
            }
            for (j, field) in rec.iter().enumerate() {
                let v: f64 = field.trim().parse().map_err(|_| {
                    Error::data(
                        &origin,
                        format!(
                            "line {}, column '{}': '{field}' is not a number",
                            i + 2,
                            names[j]
                        ),
                    )
                })?;
                columns[j].push(v);
            }
        }
        if columns[0].is_empty() {
            return Err(Error::data(&origin, "no data rows"));
        }
        Ok(Table {
            origin,
            names,
            columns,
        })
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The index of the column called `name`.
    pub fn index(&self, name: &str) -> Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            Error::data(
                &self.origin,
                format!("no column '{name}' (columns: {})", self.names.join(", ")),
            )
        })
    }

    /// Chooses the target (`None`: the last column; `Some("none")`: no target) and the features
    /// (`None`: every other column, in file order).
    pub fn select(&self, features: Option<&[String]>, target: Option<&str>) -> Result<Selection> {
        let target = match target {
            Some("none") => None,
            Some(t) => Some(self.index(t)?),
            None => Some(self.names.len() - 1),
        };
        let features = match features {
            Some(list) => list
                .iter()
                .map(|f| self.index(f))
                .collect::<Result<Vec<_>>>()?,
            None => (0..self.names.len())
                .filter(|&j| Some(j) != target)
                .collect(),
        };
        if features.is_empty() {
            return Err(Error::data(&self.origin, "no feature columns"));
        }
        Ok(Selection { features, target })
    }

    /// The columns of `sel`'s features (copied out, in the order chosen).
    pub fn feature_columns(&self, sel: &Selection) -> Vec<Vec<f64>> {
        sel.features
            .iter()
            .map(|&j| self.columns[j].clone())
            .collect()
    }

    /// The names of `sel`'s features.
    pub fn feature_names(&self, sel: &Selection) -> Vec<String> {
        sel.features
            .iter()
            .map(|&j| self.names[j].clone())
            .collect()
    }

    /// Fails unless every value of the named columns is finite (training data must be).
    pub fn require_finite(&self, cols: &[usize]) -> Result<()> {
        for &j in cols {
            if let Some(i) = self.columns[j].iter().position(|v| !v.is_finite()) {
                return Err(Error::data(
                    &self.origin,
                    format!(
                        "line {}, column '{}': not a finite number",
                        i + 2,
                        self.names[j]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Feature and target columns chosen from a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Feature column indices, in program order (X0, X1, ...).
    pub features: Vec<usize>,
    /// Target column index, if any.
    pub target: Option<usize>,
}
