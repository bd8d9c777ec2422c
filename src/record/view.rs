//! The material view of a loaded fit: its domain in n, k and Q, the samples reports and codegen
//! take from it, its features resolved to material quantities, its value at materials.

use super::{FitRecord, shown_path};
use crate::derived::Param;
use crate::error::{Error, Result};
use crate::gp::{Columns, Evaluator, Program};
use crate::grid::{PAPER_K_BOUNDS, PAPER_N_BOUNDS, PAPER_Q_BOUNDS};
use crate::io::fmt_f64;
use crate::material::Material;
use std::path::{Path, PathBuf};

/// At most 64 evenly spread values of `inside` (already inside `[lo, hi]`); `lo`, the middle and
/// `hi` when there are none.
fn samples(inside: Vec<f64>, lo: f64, hi: f64) -> Vec<f64> {
    let mut v = if inside.is_empty() {
        vec![lo, 0.5 * (lo + hi), hi]
    } else if inside.len() > 64 {
        let step = (inside.len() - 1) as f64 / 63.0;
        (0..64)
            .map(|i| inside[(i as f64 * step).round() as usize])
            .collect()
    } else {
        inside
    };
    v.dedup();
    v
}

/// `v` with the range's ends `lo` and `hi` (a domain's edge is where a fit is often worst):
/// sorted, a level within 1e-12 of an end taken as that end.
fn with_ends(v: Vec<f64>, lo: f64, hi: f64) -> Vec<f64> {
    let mut v: Vec<f64> = v
        .into_iter()
        .filter(|x| (x - lo).abs() > 1e-12 && (x - hi).abs() > 1e-12)
        .collect();
    v.push(lo);
    v.push(hi);
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The integers of `[lo, hi]` (at most about 10^4 of them, evenly thinned beyond).
fn integers(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.ceil(), hi.floor());
    if !(a.is_finite() && b.is_finite()) || a > b {
        return Vec::new();
    }
    let step = ((b - a) / 1e4).max(1.0).round();
    let count = ((b - a) / step) as usize + 1;
    (0..count).map(|i| a + step * i as f64).collect()
}

/// Whether data column `name` is a material quantity: a parameter or a derived column.
fn is_material_quantity(name: &str) -> bool {
    matches!(name, "n" | "k" | "Q") || crate::derived::TABLE.column_index(name).is_some()
}

/// The material quantity a feature stands for: the feature's own name where it names one
/// (`--feature-names n,k,Q` over columns `N,K,q`), else its column's name.
pub fn quantity_of<'a>(feature: &'a str, column: &'a str) -> &'a str {
    if is_material_quantity(feature) {
        feature
    } else {
        column
    }
}

/// The data column holding material quantity `name` (`n`, `k`, `Q`, ...): the column of the
/// feature of that meaning, or a column of that name.
pub fn column_for<'a>(features: &'a [String], columns: &'a [String], name: &'a str) -> &'a str {
    features
        .iter()
        .zip(columns)
        .find(|(f, c)| quantity_of(f, c) == name)
        .map_or(name, |(_, c)| c.as_str())
}

/// Material points.
pub type Points = Vec<Material>;

/// A loaded fit: its record, its parsed program, and where it came from.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The file's stem (`paper_low` for `fits/paper_low.json`).
    pub name: String,
    /// The file.
    pub path: PathBuf,
    /// The record.
    pub record: FitRecord,
    /// Its program.
    pub program: Program,
    /// Set where the program is a member of the record's front picked by a budget
    /// (`crate::front::within`): generated code says so.
    pub chosen: Option<Chosen>,
}

impl Fit {
    /// Loads and checks a fit file; a typed error names the file and the field.
    pub fn load(path: &Path) -> Result<Fit> {
        Fit::from_record(FitRecord::load(path)?, path)
    }

    /// A fit from the text of a fit file (`path` names it and anchors its data path).
    pub fn parse(text: &str, path: &Path) -> Result<Fit> {
        Fit::from_record(FitRecord::parse(text, path)?, path)
    }

    /// A fit from a checked record said to live at `path`.
    pub fn from_record(record: FitRecord, path: &Path) -> Result<Fit> {
        let program = record
            .program()
            .map_err(|e| Error::data(path.display(), e))?;
        Ok(Fit {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            path: path.to_path_buf(),
            record,
            program,
            chosen: None,
        })
    }

    /// The record's path as generated text shows it: as given where relative, relative to the
    /// current folder where it lies below it, else its file name (never a machine's absolute
    /// path).
    pub fn shown_path(&self) -> String {
        shown_path(&self.path)
    }

    /// What ran, in words: `1000 generations`, or `16 of 20 generations (stopped by max_time)`
    /// where the run stopped early; a preset searching until its time was spent says how many
    /// ran and that time stopped it.
    pub fn generations_text(&self) -> String {
        use crate::gp::regressor::StopReason;
        let r = &self.record;
        let asked = r.settings.generations;
        let why = match r.stopped_by {
            StopReason::Generations => None,
            StopReason::StoppingCriteria => Some("stopping_criteria"),
            StopReason::MaxTime => Some("max_time"),
            StopReason::Interrupted => Some("interrupted"),
        };
        match why {
            _ if r.generations_run == asked => format!("{asked} generations"),
            // A preset searching until its budget is spent asked for no count of its own.
            Some("max_time") if asked == crate::gp::params::MAX_GENERATIONS => format!(
                "{} generations (time-limited: stopped by max_time)",
                r.generations_run
            ),
            Some(why) => format!(
                "{} of {asked} generations (stopped by {why})",
                r.generations_run
            ),
            None => format!("{} generations", r.generations_run),
        }
    }

    /// The training data file.
    pub fn data_path(&self) -> &Path {
        Path::new(&self.record.data)
    }

    /// Feature names, in program order.
    pub fn features(&self) -> &[String] {
        &self.record.features
    }

    /// The training range of the lobe's parameter `p`, if recorded.
    pub fn range(&self, p: Param) -> Option<(f64, f64)> {
        self.column_range(p.column())
    }

    /// The training range of data column (or feature) `name`, if recorded: a family's
    /// parameters, which are not the lobe's.
    pub fn column_range(&self, name: &str) -> Option<(f64, f64)> {
        self.record
            .domain
            .get(self.column_for(name))
            .map(|r| (r[0], r[1]))
    }

    /// Sample degrees of the fit's `k` range: its training levels where recorded, else its
    /// integers (its ends and middle when it holds none; the paper's 1..5 when no range is
    /// recorded); the range's ends always.
    pub fn k_samples(&self) -> Vec<f64> {
        let (lo, hi) = self.range(Param::K).unwrap_or(PAPER_K_BOUNDS);
        let inside = self
            .recorded_levels(Param::K)
            .unwrap_or_else(|| integers(lo, hi));
        with_ends(samples(inside, lo, hi), lo, hi)
    }

    /// The training levels of quantity `name` ([`FitRecord::levels`]) inside its recorded range
    /// (a level outside the domain the record claims is never sampled), if any.
    fn recorded_levels(&self, p: Param) -> Option<Vec<f64>> {
        let (lo, hi) = self.range(p).unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let v: Vec<f64> = self
            .record
            .levels
            .get(self.column_for(p.column()))?
            .iter()
            .copied()
            .filter(|x| *x >= lo && *x <= hi)
            .collect();
        (!v.is_empty()).then_some(v)
    }

    /// Sample levels of the fit's `Q` range: its training levels where recorded, else the
    /// paper's levels 0.1..0.9 inside it (its ends and middle when it holds none); the range's
    /// ends always.
    pub fn q_samples(&self) -> Vec<f64> {
        let (lo, hi) = self.range(Param::Q).unwrap_or(PAPER_Q_BOUNDS);
        let levels: Vec<f64> = self.recorded_levels(Param::Q).unwrap_or_else(|| {
            (1..=9)
                .map(|i| i as f64 / 10.0)
                .filter(|q| *q >= lo - 1e-12 && *q <= hi + 1e-12)
                .collect()
        });
        with_ends(samples(levels, lo, hi), lo, hi)
    }

    /// The `n` range of the fit at degree `k`: its `n` range, from `k + 1` where it was trained
    /// on `n >= k + 1` only; `None` where that is empty.
    pub fn n_span(&self, k: f64) -> Option<(f64, f64)> {
        let (lo, hi) = self.range(Param::N).unwrap_or(PAPER_N_BOUNDS);
        let lo = if self.needs_n_above_k() {
            lo.max(k + 1.0)
        } else {
            lo
        };
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether the fit was trained on `n >= k + 1` only (then it covers only that).
    pub fn needs_n_above_k(&self) -> bool {
        self.record.n_minus_k_min.is_some_and(|d| d >= 1.0 - 1e-9)
    }

    /// Whether `(n, k, q)` lies in the fit's training domain.
    pub fn covers(&self, n: f64, k: f64, q: f64) -> bool {
        self.check_domain(n, k, q).is_ok()
    }

    /// A typed error naming the first parameter of `(n, k, q)` outside the fit's domain.
    pub fn check_domain(&self, n: f64, k: f64, q: f64) -> Result<()> {
        for (param, v) in [(Param::K, k), (Param::Q, q), (Param::N, n)] {
            let p = param.column();
            if let Some((lo, hi)) = self.range(param) {
                let above_k = param == Param::N && self.needs_n_above_k();
                let lo_text = if above_k {
                    "k + 1".to_string()
                } else {
                    fmt_f64(lo)
                };
                let lo = if above_k { lo.max(k + 1.0) } else { lo };
                if !(v >= lo && v <= hi) {
                    return Err(Error::param(
                        p,
                        fmt_f64(v),
                        &format!(
                            "{lo_text} <= {p} <= {} (the domain of {})",
                            fmt_f64(hi),
                            self.path.display()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The domain in words: `n in [1, 1000], k in [1, 5], Q in [0.1, 0.4]` (and `n >= k + 1`).
    pub fn domain_text(&self) -> String {
        let mut parts: Vec<String> = Param::ALL
            .iter()
            .filter_map(|&p| {
                self.range(p).map(|(lo, hi)| {
                    let lo = if p == Param::N && self.needs_n_above_k() {
                        "k + 1".to_string()
                    } else {
                        fmt_f64(lo)
                    };
                    format!("{} in [{lo}, {}]", p.column(), fmt_f64(hi))
                })
            })
            .collect();
        if parts.is_empty() {
            parts.push("unrestricted".into());
        }
        parts.join(", ")
    }

    /// Whether the fit is the lobe's: no family, and every feature `n`, `k`, `Q` or a quantity
    /// derived from them. Any other record is of generic data (a CSV of the user's, the Python
    /// package's `X0, X1, ...`): its features are just columns.
    pub fn is_lobe(&self) -> bool {
        self.family().is_none() && self.quantities().into_iter().all(is_material_quantity)
    }

    /// The feature columns of generic data ([`Fit::is_lobe`] false) at up to `rows` of its
    /// training rows (when its data file reads) and then `random` points drawn uniformly in
    /// each feature's recorded range (a feature without one gets none: only training rows).
    pub fn generic_columns(&self, rows: usize, random: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        use rand::{Rng as _, SeedableRng as _};
        let columns = &self.record.columns;
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
        if let Ok(table) = crate::dataset::Table::read_csv(self.data_path()) {
            for (c, name) in cols.iter_mut().zip(columns) {
                let j = table.index(name).map_err(|e| Error::RecordData {
                    record: self.path.display().to_string(),
                    message: e.to_string(),
                })?;
                c.extend(table.columns[j].iter().take(rows));
            }
        }
        let ranges: Option<Vec<(f64, f64)>> = columns
            .iter()
            .map(|c| {
                self.record
                    .domain
                    .get(c.as_str())
                    .map(|r| (r[0], r[1]))
                    .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo <= hi)
            })
            .collect();
        if let Some(ranges) = ranges {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..random {
                for (c, &(lo, hi)) in cols.iter_mut().zip(&ranges) {
                    c.push(if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    });
                }
            }
        }
        if cols.first().is_none_or(|c| c.is_empty()) {
            return Err(Error::data(
                self.path.display(),
                "no point to check the formula at: its data (field 'data') does not read and its domain (field 'domain') has no range for every feature",
            ));
        }
        Ok(cols)
    }

    /// The material quantity behind each feature, in program order ([`quantity_of`]).
    pub fn quantities(&self) -> Vec<&str> {
        self.record
            .features
            .iter()
            .zip(&self.record.columns)
            .map(|(f, c)| quantity_of(f, c))
            .collect()
    }

    /// The data column holding material quantity `name` ([`column_for`]).
    pub fn column_for<'a>(&'a self, name: &'a str) -> &'a str {
        column_for(&self.record.features, &self.record.columns, name)
    }

    /// The feature columns at material points `(n, k, Q)`: each feature is `n`, `k`, `Q` or a
    /// derived quantity of them ([`Fit::quantities`]).
    pub fn feature_columns(&self, points: &[Material]) -> Result<Vec<Vec<f64>>> {
        let names = self.quantities();
        if let Some(c) = names.iter().find(|c| !is_material_quantity(c)) {
            return Err(Error::data(
                self.path.display(),
                format!(
                    "column '{c}': expected n, k, Q or a derived quantity ({})",
                    crate::derived::TABLE.columns().join(", ")
                ),
            ));
        }
        // The derived ones computed together, each shared step once per point.
        let derived: Vec<&str> = names
            .iter()
            .copied()
            .filter(|c| !matches!(*c, "n" | "k" | "Q"))
            .collect();
        let mut computed = crate::derived::TABLE
            .columns_at(&derived, points)
            .unwrap_or_default()
            .into_iter();
        Ok(names
            .iter()
            .map(|&c| match c {
                "n" => points.iter().map(|m| m.n).collect(),
                "k" => points.iter().map(|m| m.k).collect(),
                "Q" => points.iter().map(|m| m.q).collect(),
                _ => computed.next().unwrap_or_default(),
            })
            .collect())
    }

    /// Evaluates `program` (over this fit's features) at material points `(n, k, Q)`.
    pub fn eval_points(&self, program: &Program, points: &[Material]) -> Result<Vec<f64>> {
        let cols = self.feature_columns(points)?;
        Ok(Evaluator::new().eval(program, Columns::new(&cols, points.len())?))
    }

    /// The training data's points `(n, k, Q)` and target (a typed error names the fit, its
    /// `data` field and the data file's problem).
    pub fn training_data(&self) -> Result<(Points, Vec<f64>)> {
        let table =
            crate::dataset::Table::read_csv(self.data_path()).map_err(|e| Error::RecordData {
                record: self.path.display().to_string(),
                message: e.to_string(),
            })?;
        let col = |name: &str| table.index(name).map(|j| table.columns[j].clone());
        let (n, k, q, y) = (
            col(self.column_for(Param::N.column()))?,
            col(self.column_for(Param::K.column()))?,
            col(self.column_for(Param::Q.column()))?,
            col(&self.record.target)?,
        );
        let pts = (0..table.n_rows())
            .map(|i| Material::from((n[i], k[i], q[i])))
            .collect();
        Ok((pts, y))
    }

    /// `count` random points of the domain, reproducibly from `seed`: `k` and `Q` uniform in
    /// their ranges, `n` log-uniform in its range at that `k` (from `k + 1` where the fit needs
    /// it); the paper's ranges where none is recorded.
    pub fn random_points(&self, count: usize, seed: u64) -> Vec<Material> {
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (klo, khi) = self.range(Param::K).unwrap_or(PAPER_K_BOUNDS);
        let (qlo, qhi) = self.range(Param::Q).unwrap_or(PAPER_Q_BOUNDS);
        let mut out = Vec::with_capacity(count);
        let mut tries = 0usize;
        while out.len() < count && tries < count.saturating_mul(100) {
            tries += 1;
            let u = |rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64| {
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            };
            // A range over more than two decades: every other point log-uniform, so the small
            // end (where uniform points never fall) is checked too.
            let wide = |lo: f64, hi: f64| lo > 0.0 && hi / lo > 100.0 && tries.is_multiple_of(2);
            let v = |rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64| {
                if wide(lo, hi) {
                    u(rng, lo.ln(), hi.ln()).exp().clamp(lo, hi)
                } else {
                    u(rng, lo, hi)
                }
            };
            let k = v(&mut rng, klo, khi);
            let q = v(&mut rng, qlo, qhi);
            let Some((nlo, nhi)) = self.n_span(k) else {
                continue;
            };
            let n = if nlo > 0.0 && nhi > nlo {
                u(&mut rng, nlo.ln(), nhi.ln()).exp().clamp(nlo, nhi)
            } else {
                u(&mut rng, nlo, nhi)
            };
            out.push(Material { n, k, q });
        }
        out
    }

    /// The fit's own program at the points.
    pub fn eval(&self, points: &[Material]) -> Result<Vec<f64>> {
        self.eval_points(&self.program, points)
    }
}

/// Which front member a fit was narrowed to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Chosen {
    /// The budget asked for.
    pub max_ops: usize,
    /// The member's operations as evaluated.
    pub ops: usize,
    /// Members of the front.
    pub members: usize,
}

impl Chosen {
    /// The sentence generated code's comment carries.
    pub fn text(&self) -> String {
        format!(
            "The most accurate of the fit's {} front members within {} operations (codegen --max-ops): this one has {} as evaluated.",
            self.members, self.max_ops, self.ops
        )
    }
}
