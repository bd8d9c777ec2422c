//! Numeric tables from CSV: named columns of f64, and the choice of features, target and
//! sample weights (checked once here, for every command).

use crate::error::{Error, Result};
use crate::gp::program::check_feature_names;
use crate::gp::{Columns, Problem};
use std::path::{Path, PathBuf};

/// Largest CSV read (1 GiB): a larger file, or an endless one such as `/dev/zero`, is an error.
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// Longest CSV line read (1 MiB).
pub const MAX_LINE_BYTES: u64 = 1 << 20;

/// A reader that fails once more than `left` bytes have been read, or a line grows longer than
/// [`MAX_LINE_BYTES`].
struct Capped<R> {
    inner: R,
    left: u64,
    line: u64,
}

impl<R: std::io::Read> std::io::Read for Capped<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            return Err(std::io::Error::other(format!(
                "larger than the {} MiB allowed",
                MAX_CSV_BYTES >> 20
            )));
        }
        let want = buf.len().min(self.left.min(usize::MAX as u64) as usize);
        let got = self.inner.read(&mut buf[..want])?;
        self.left -= got as u64;
        // Bytes since the last newline (a line wholly inside one read is shorter than a buffer).
        self.line = match buf[..got].iter().rposition(|&b| b == b'\n') {
            Some(i) => (got - i - 1) as u64,
            None => self.line + got as u64,
        };
        if self.line > MAX_LINE_BYTES {
            return Err(std::io::Error::other(format!(
                "a line longer than the {} MiB allowed",
                MAX_LINE_BYTES >> 20
            )));
        }
        Ok(got)
    }
}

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

/// The column names, for a message: listed where they are names (identifiers, a few), else
/// not quoted at all, so that a file that is not a table (say `/etc/passwd`) is not echoed.
pub fn columns_text(names: &[String]) -> String {
    let plain = names.len() <= 64
        && names.iter().all(|n| {
            !n.is_empty()
                && n.len() <= 64
                && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if plain {
        format!("columns: {}", names.join(", "))
    } else {
        format!(
            "its header of {} fields is not a list of column names",
            names.len()
        )
    }
}

impl Table {
    /// Reads a CSV file with a header row; every field must be a number (`nan`, `inf` and
    /// `-inf` are numbers too).
    pub fn read_csv(path: &Path) -> Result<Table> {
        let origin = path.display().to_string();
        let file = crate::io::open_for_reading(path)?;
        if let Ok(m) = file.metadata() {
            if m.is_dir() {
                return Err(Error::io(path, "is a directory, expected a CSV file"));
            }
            if m.is_file() && m.len() > MAX_CSV_BYTES {
                return Err(Error::io(
                    path,
                    format!("larger than the {} MiB allowed", MAX_CSV_BYTES >> 20),
                ));
            }
        }
        // Whatever the file is (a device, a FIFO), at most MAX_CSV_BYTES are read.
        let mut rdr = csv::Reader::from_reader(Capped {
            inner: file,
            left: MAX_CSV_BYTES,
            line: 0,
        });
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| Error::data(&origin, e))?
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        if names.is_empty() {
            return Err(Error::data(&origin, "the header must name every column"));
        }
        // Every column may become a feature, so every name must be one a program can use.
        check_feature_names(&names, "column name")
            .map_err(|e| Error::data(&origin, format!("header: {e}")))?;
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
                            "line {}, column '{}': not a number (allowed: a decimal number such as 0.25, -3 or 1e-3)",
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
                format!(
                    "no column '{}' ({})",
                    crate::io::short(name),
                    columns_text(&self.names)
                ),
            )
        })
    }

    /// Chooses the target (`None`: the last column; `Some("none")`: no target), the sample
    /// weights (a column, or none) and the features (`None`: every other column, in file
    /// order). A column listed twice, or both as a feature and as the target or the weights, is
    /// an error.
    pub fn select(
        &self,
        features: Option<&[String]>,
        target: Option<&str>,
        weight: Option<&str>,
    ) -> Result<Selection> {
        let target = match target {
            Some("none") => None,
            Some(t) => Some(self.index(t)?),
            None => Some(self.names.len() - 1),
        };
        let weight = weight.map(|w| self.index(w)).transpose()?;
        if let (Some(w), Some(t)) = (weight, target)
            && w == t
        {
            return Err(Error::param(
                "sample_weight",
                self.names[w].clone(),
                "a column other than the target",
            ));
        }
        let features = match features {
            Some(list) => {
                let idx = list
                    .iter()
                    .map(|f| self.index(f))
                    .collect::<Result<Vec<_>>>()?;
                for (i, &j) in idx.iter().enumerate() {
                    let role = if Some(j) == target {
                        Some("the target")
                    } else if Some(j) == weight {
                        Some("the sample weights")
                    } else if idx[..i].contains(&j) {
                        Some("a feature already")
                    } else {
                        None
                    };
                    if let Some(role) = role {
                        return Err(Error::param(
                            "features",
                            format!("'{}' ({role})", self.names[j]),
                            "columns that are neither the target nor the sample weights, each once",
                        ));
                    }
                }
                idx
            }
            None => (0..self.names.len())
                .filter(|&j| Some(j) != target && Some(j) != weight)
                .collect(),
        };
        if features.is_empty() {
            return Err(Error::data(&self.origin, "no feature columns"));
        }
        Ok(Selection {
            features,
            target,
            weight,
        })
    }

    /// The columns of `sel`'s features, borrowed (in the order chosen).
    pub fn feature_slices(&self, sel: &Selection) -> Vec<&[f64]> {
        sel.features
            .iter()
            .map(|&j| self.columns[j].as_slice())
            .collect()
    }

    /// The names of `sel`'s features.
    pub fn feature_names(&self, sel: &Selection) -> Vec<String> {
        sel.features
            .iter()
            .map(|&j| self.names[j].clone())
            .collect()
    }

    /// The checked problem of `sel` over `slices` (from [`feature_slices`](Self::feature_slices)):
    /// features, target and weights finite (a message names the file, line and column), the
    /// weights `>= 0` with a positive sum. Fails when `sel` has no target.
    pub fn problem<'a>(&'a self, sel: &Selection, slices: &'a [&'a [f64]]) -> Result<Problem<'a>> {
        let target = sel
            .target
            .ok_or_else(|| Error::param("target", "none", "a column to fit or score against"))?;
        let mut check: Vec<usize> = sel.features.clone();
        check.push(target);
        check.extend(sel.weight);
        self.require_finite(&check)?;
        let x = Columns::from_slices(slices, self.n_rows())?;
        let w = sel.weight.map(|j| self.columns[j].as_slice());
        Problem::new(x, &self.columns[target], w).map_err(|e| Error::data(&self.origin, e))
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
    /// Sample-weight column index, if any.
    pub weight: Option<usize>,
}

/// A CSV file read and its columns chosen: what a fit is made from and what its record names.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The file (as given; a fit record stores it relative to its own folder).
    pub path: PathBuf,
    /// Its table.
    pub table: Table,
    /// The features, target and weights chosen.
    pub selection: Selection,
    /// Relative or loss residuals ([`Dataset::with_residuals`]): which, and the weights of the
    /// fit, `w_i / y_i^2` or `w_i / clamp(1 - y_i, LOSS_FLOOR, LOSS_CAP)^2` (`w_i` the sample
    /// weights, 1 without), made in memory.
    pub residual_weights: Option<(Residuals, Vec<f64>)>,
}

/// The energy lost below which loss residuals ([`Residuals::Loss`]) stop being relative: a loss
/// `1 - y` under it counts as this much (rows this close to 1 are fitted to about
/// `1e-4` times the relative accuracy, in absolute terms).
pub const LOSS_FLOOR: f64 = 1e-4;

/// The energy lost above which loss residuals ([`Residuals::Loss`]) are absolute (scaled by this
/// much): an albedo that loses more than 1% is fitted for its absolute error.
pub const LOSS_CAP: f64 = 1e-2;

/// How a fit measures its residuals: as they are, or relative to the target (`|f - y| / |y|`:
/// the error that matters for a target spanning orders of magnitude, such as coef).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Residuals {
    /// `f - y` (gplearn's).
    #[default]
    Absolute,
    /// `(f - y) / y`: the search weighs row `i` by `1 / y_i^2`, the polish minimizes the largest
    /// relative residual.
    Relative,
    /// Beyond relative: `(f - y) / clamp(1 - y, LOSS_FLOOR, LOSS_CAP)`, relative to the energy
    /// an albedo loses. For an albedo close to 1 (GGX's E at low roughness, where `1 - E` is
    /// 1e-5 to 1e-3) what a renderer's energy compensation divides by is the loss, so the loss
    /// must be right in relative terms; where the loss is over [`LOSS_CAP`] the residual is
    /// absolute (scaled). The search weighs row `i` by `1 / clamp(1 - y_i, ..)^2`, the polish
    /// minimizes the largest such residual.
    Loss,
}

impl Residuals {
    /// What a residual at target `y` is divided by: 1, `|y|`, or the loss `1 - y` held in
    /// [`LOSS_FLOOR`, `LOSS_CAP`] (NaN for a NaN target).
    pub fn scale(self, y: f64) -> f64 {
        match self {
            Residuals::Absolute => 1.0,
            Residuals::Relative => y.abs(),
            Residuals::Loss => (1.0 - y).clamp(LOSS_FLOOR, LOSS_CAP),
        }
    }

    /// Whether these are gplearn's (a record leaves the field out then).
    pub fn is_absolute(&self) -> bool {
        *self == Residuals::Absolute
    }

    /// The residuals a preset takes for `target` when the caller chose none: relative for a
    /// target of one sign that spans at least two orders of magnitude
    /// (`max |y| >= 100 min |y| > 0`) and has no sample weights of its own, absolute otherwise.
    pub fn auto(target: &[f64], has_weights: bool) -> Residuals {
        let (lo, hi) = target.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), y| {
            (lo.min(y.abs()), hi.max(y.abs()))
        });
        let one_sign = target.iter().all(|y| *y > 0.0) || target.iter().all(|y| *y < 0.0);
        if !has_weights && one_sign && lo > 0.0 && hi.is_finite() && hi >= 100.0 * lo {
            Residuals::Relative
        } else {
            Residuals::Absolute
        }
    }
}

impl Dataset {
    /// The dataset fitted in `residuals`: for relative ones, weights `w_i / y_i^2` in memory (a
    /// typed error naming the target column when a value is zero or its square overflows); for
    /// loss ones `w_i / clamp(1 - y_i, LOSS_FLOOR, LOSS_CAP)^2`.
    pub fn with_residuals(mut self, residuals: Residuals) -> Result<Dataset> {
        if residuals == Residuals::Absolute {
            self.residual_weights = None;
            return Ok(self);
        }
        let t = self
            .selection
            .target
            .ok_or_else(|| Error::param("target", "none", "a column to fit or score against"))?;
        let y = &self.table.columns[t];
        let base = self.selection.weight.map(|j| &self.table.columns[j]);
        let mut w = Vec::with_capacity(y.len());
        let need = match residuals {
            Residuals::Loss => "loss residuals need every target value finite",
            _ => "relative residuals need every target value nonzero with a finite square",
        };
        for (i, v) in y.iter().enumerate() {
            let scale = residuals.scale(*v);
            let inv = 1.0 / (scale * scale);
            if !inv.is_finite() || inv == 0.0 {
                return Err(Error::data(
                    &self.table.origin,
                    format!(
                        "line {}, column '{}': {need} (it is {})",
                        i + 2,
                        self.table.names[t],
                        crate::io::fmt_f64(*v)
                    ),
                ));
            }
            w.push(base.map_or(1.0, |b| b[i]) * inv);
        }
        self.residual_weights = Some((residuals, w));
        Ok(self)
    }

    /// The target column's values, if a target is chosen.
    pub fn target_values(&self) -> Option<&[f64]> {
        self.selection
            .target
            .map(|t| self.table.columns[t].as_slice())
    }

    /// The residuals this dataset is fitted in.
    pub fn residuals(&self) -> Residuals {
        self.residual_weights
            .as_ref()
            .map_or(Residuals::Absolute, |(r, _)| *r)
    }

    /// Reads `path` and chooses its columns as [`Table::select`] does.
    pub fn open(
        path: &Path,
        features: Option<&[String]>,
        target: Option<&str>,
        weight: Option<&str>,
    ) -> Result<Dataset> {
        Dataset::from_table(path, Table::read_csv(path)?, features, target, weight)
    }

    /// A dataset of a table read from `path` (and perhaps completed: [`crate::record::Fit::complete_inputs`]).
    pub fn from_table(
        path: &Path,
        table: Table,
        features: Option<&[String]>,
        target: Option<&str>,
        weight: Option<&str>,
    ) -> Result<Dataset> {
        let selection = table.select(features, target, weight)?;
        Ok(Dataset {
            path: path.to_path_buf(),
            table,
            selection,
            residual_weights: None,
        })
    }

    /// The feature columns, borrowed.
    pub fn feature_slices(&self) -> Vec<&[f64]> {
        self.table.feature_slices(&self.selection)
    }

    /// The feature columns' names.
    pub fn feature_names(&self) -> Vec<String> {
        self.table.feature_names(&self.selection)
    }

    /// The checked problem over `slices` (from [`feature_slices`](Self::feature_slices)).
    pub fn problem<'a>(&'a self, slices: &'a [&'a [f64]]) -> Result<Problem<'a>> {
        let p = self.table.problem(&self.selection, slices)?;
        match &self.residual_weights {
            Some((_, w)) => {
                Problem::new(p.x(), p.y(), Some(w)).map_err(|e| Error::data(&self.table.origin, e))
            }
            None => Ok(p),
        }
    }
}
