//! The fit record: the one file format every command after `fit` works from.
//!
//! A [`FitRecord`] is what `normfit fit` (and `sweep`, `reproduce`, a library user) writes and
//! what `report`, `codegen`, `coef --fit`, `score --fit`, `eval-program --fit` and the Python
//! scripts read, by the same keys. It is plain serde: save, load and save again gives the same
//! bytes.
//!
//! * `features` are the names the program uses; `columns` maps each to its data column (they
//!   differ when `feature_names` renamed them). Consumers resolve by column name.
//! * `data` is the training CSV's path relative to the record's own folder (or absolute), so a
//!   record can be read from anywhere. In memory, after [`FitRecord::load`], it is absolute.
//! * `domain` is the training range of each data column the fit takes as an input (its features
//!   and the material parameters `n`, `k`, `Q`), always finite.
//! * `settings` is the [`Params`] of the run (gplearn's names and spellings).
//!
//! [`Fit`] is a loaded record with its program parsed, and the questions consumers ask of it
//! (its domain, its value at material parameters).

use crate::dataset::{Dataset, Selection, Table};
use crate::error::{Error, Result};
use crate::gp::fitness::r2_score;
use crate::gp::program::{check_feature_names, check_positional_names};
use crate::gp::{
    Columns, Evaluator, GenLog, Hooks, Params, Program, SymbolicRegressor, check_features,
};
use crate::integral::Normalization;
use crate::io::{finite_or_text, fmt_f64};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};
use std::str::FromStr;

/// The record format written by this version (files without `format` are format 1, the same
/// keys without `columns`; they are read as current records).
pub const FORMAT: u32 = 2;

/// Largest fit file read (a record of a 1000-generation run is a few MiB).
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

fn legacy_format() -> u32 {
    1
}

/// One fitted program and how it was made. Keys are in alphabetical order (the order of the
/// files written before this type existed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitRecord {
    /// The data column of each feature, in program order (`X0, X1, ...`).
    #[serde(default)]
    pub columns: Vec<String>,
    /// The training CSV: relative to the record's folder in the file, absolute once loaded.
    pub data: String,
    /// Depth of the program.
    pub depth: usize,
    /// Training range `[lo, hi]` of each input data column.
    pub domain: BTreeMap<String, [f64; 2]>,
    /// The engine that produced it (`normfit`).
    pub engine: String,
    /// Feature names as the program uses them, in program order.
    pub features: Vec<String>,
    /// Record format ([`FORMAT`]).
    #[serde(default = "legacy_format")]
    pub format: u32,
    /// With `pareto`: the front of error against length, shortest first.
    pub front: Option<Vec<FrontRecord>>,
    /// Generations completed.
    pub generations_run: usize,
    /// The program in infix notation.
    pub infix: String,
    /// Whether the run was interrupted (Ctrl-C) before its last generation.
    pub interrupted: bool,
    /// Length of the program (nodes).
    pub length: usize,
    /// The training levels of each input data column that holds at most [`MAX_LEVELS`]
    /// distinct values (a grid's `k` and `Q`); absent for the others and in older records.
    /// Reports and generated docs take a fit's `k` and `Q` levels from here.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub levels: BTreeMap<String, Vec<f64>>,
    /// One entry per generation.
    pub log: Vec<GenLog>,
    /// The smallest `n - k` of the training rows (when the data has `n` and `k`).
    pub n_minus_k_min: Option<f64>,
    /// Training rows.
    pub n_rows: usize,
    /// Out-of-bag raw fitness (`max_samples < 1`).
    #[serde(default, with = "finite_or_text::option")]
    pub oob_fitness: Option<f64>,
    /// The program in gplearn syntax, in the feature names.
    pub program: String,
    /// The program in gplearn syntax with `X0, X1, ...`.
    pub program_x: String,
    /// With `polish`: what the minimax polish did (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish: Option<PolishRecord>,
    /// R^2 of the program on every training row (unweighted, as scikit-learn's `score`).
    #[serde(with = "finite_or_text")]
    pub r2: f64,
    /// The seed the run used.
    pub random_state: Option<u64>,
    /// Raw fitness of the program (in-bag rows, sample weights applied).
    #[serde(with = "finite_or_text")]
    pub raw_fitness: f64,
    /// The sample-weight column, if any.
    pub sample_weight: Option<String>,
    /// Why the run stopped: `generations` (all done), `stopping_criteria`, `max_time` or
    /// `interrupted`.
    #[serde(default)]
    pub stopped_by: crate::gp::regressor::StopReason,
    /// The run's parameters.
    pub settings: Params,
    /// The target column.
    pub target: String,
    /// Threads the run used.
    pub threads: usize,
    /// With `max_time`: how the time was spent (`budget`, `search`, `front`, `polish`, `total`,
    /// seconds; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<crate::gp::budget::TimeSpent>,
    /// The coefficient fitted: `paper` (the paper's, for a Phong lobe or a microfacet NDF) or
    /// `blinn-brdf` (the plain BRDF `c F(theta_h)`'s; a target column named `coef_blinn`, as
    /// `grid --use blinn-brdf` writes it).
    #[serde(rename = "use", default)]
    pub normalization: Normalization,
    /// normfit's version.
    pub version: String,
    /// Seconds the run took.
    pub wall_s: f64,
}

/// What a fit's minimax polish did ([`crate::gp::polish`]): residuals are `sqrt(w) |f - y|`
/// over the training rows (sample weights applied).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolishRecord {
    /// Programs polished.
    pub candidates: usize,
    /// Rank (by penalized fitness, 0 the best) of the candidate that won.
    pub rank: usize,
    /// The largest residual of the program the fit returns without the polish.
    #[serde(with = "finite_or_text")]
    pub max_residual_before: f64,
    /// The largest residual of the record's program.
    #[serde(with = "finite_or_text")]
    pub max_residual: f64,
    /// Seconds the polish took (within `wall_s`).
    pub seconds: f64,
}

/// One member of a record's Pareto front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontRecord {
    /// Program length.
    pub length: usize,
    /// Raw fitness on all rows.
    #[serde(with = "finite_or_text")]
    pub raw_fitness: f64,
    /// R^2 on all rows.
    #[serde(with = "finite_or_text")]
    pub r2: f64,
    /// The program in gplearn syntax, in the feature names.
    pub program: String,
}

/// One bound of `--domain`: the range recorded for a column instead of the data's.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainBound {
    /// A data column or feature name.
    pub name: String,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// `NAME=LO:HI[,NAME=LO:HI...]`, finite bounds with `LO <= HI`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DomainSpec(pub Vec<DomainBound>);

impl FromStr for DomainSpec {
    type Err = Error;
    fn from_str(spec: &str) -> Result<DomainSpec> {
        const ALLOWED: &str = "NAME=LO:HI with finite LO <= HI, e.g. k=1:5";
        spec.split(',')
            .map(|part| {
                let bad = || Error::param("domain", crate::io::short(part), ALLOWED);
                let (name, range) = part.trim().split_once('=').ok_or_else(bad)?;
                let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
                let (lo, hi): (f64, f64) = (
                    lo.trim().parse().map_err(|_| bad())?,
                    hi.trim().parse().map_err(|_| bad())?,
                );
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(bad());
                }
                Ok(DomainBound {
                    name: name.trim().to_string(),
                    lo,
                    hi,
                })
            })
            .collect::<Result<Vec<_>>>()
            .map(DomainSpec)
    }
}

/// What a fit records beyond the regressor's own result.
#[derive(Debug, Clone, Default)]
pub struct RecordOptions {
    /// Ranges to record instead of the data's (each must contain the data's).
    pub domain: DomainSpec,
    /// With `pareto`: the record's program is the front's best of at most this length.
    pub pareto_max_length: Option<usize>,
}

/// The data columns whose training range a record keeps: the features' and `n`, `k`, `Q` (which
/// a fit over derived features still takes as inputs).
fn input_columns(table: &Table, sel: &Selection) -> Vec<usize> {
    let mut cols = sel.features.clone();
    for name in ["n", "k", "Q"] {
        if let Ok(j) = table.index(name)
            && !cols.contains(&j)
        {
            cols.push(j);
        }
    }
    cols
}

/// The most distinct values a column may hold to be recorded as levels ([`FitRecord::levels`]).
pub const MAX_LEVELS: usize = 24;

/// The distinct finite values of `values`, sorted, where there are at most [`MAX_LEVELS`] of
/// them (a grid's levels); `None` otherwise (stops reading at the first value too many).
pub fn distinct_levels(values: impl IntoIterator<Item = f64>) -> Option<Vec<f64>> {
    let mut v: Vec<f64> = Vec::new();
    for x in values.into_iter().filter(|x| x.is_finite()) {
        if !v.contains(&x) {
            if v.len() == MAX_LEVELS {
                return None;
            }
            v.push(x);
        }
    }
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then_some(v)
}

/// The levels of each input column that has at most [`MAX_LEVELS`] of them.
fn data_levels(table: &Table, sel: &Selection) -> BTreeMap<String, Vec<f64>> {
    input_columns(table, sel)
        .into_iter()
        .filter_map(|j| {
            distinct_levels(table.columns[j].iter().copied()).map(|v| (table.names[j].clone(), v))
        })
        .collect()
}

fn data_domain(
    table: &Table,
    sel: &Selection,
    spec: &DomainSpec,
) -> Result<BTreeMap<String, [f64; 2]>> {
    let mut domain = BTreeMap::new();
    for j in input_columns(table, sel) {
        let c = &table.columns[j];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        domain.insert(table.names[j].clone(), [lo, hi]);
    }
    for b in &spec.0 {
        let data = domain.get(&b.name).copied().ok_or_else(|| {
            Error::param(
                "domain",
                crate::io::short(&b.name),
                &format!(
                    "a feature or n, k, Q of the data ({})",
                    domain.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        if !(b.lo <= data[0] && b.hi >= data[1]) {
            return Err(Error::param(
                "domain",
                format!("{}={}:{}", b.name, fmt_f64(b.lo), fmt_f64(b.hi)),
                &format!(
                    "a range that contains the data's [{}, {}]",
                    fmt_f64(data[0]),
                    fmt_f64(data[1])
                ),
            ));
        }
        domain.insert(b.name.clone(), [b.lo, b.hi]);
    }
    Ok(domain)
}

/// The one check of a domain, for records read (`field 'domain.Q'`) and for the data a fit is
/// about to write a record of (`column 'Q'`), so that what `fit` writes every consumer accepts:
/// finite `lo <= hi`, and the material parameters' own ranges (`n` in (0, 1e12], `k` in
/// (0, 1e6], `Q` in (0, 1): beyond them no coefficient is defined, and a formula check over
/// such a box would compare undefined values).
pub fn check_domain_values(
    domain: &BTreeMap<String, [f64; 2]>,
    features: &[String],
    columns: &[String],
    what: &dyn Fn(&str) -> String,
) -> Result<()> {
    for (name, [lo, hi]) in domain {
        // The quantity a column holds ([`quantity_of`]): `N` stands for n after
        // `--feature-names n,...`.
        let quantity = features
            .iter()
            .zip(columns)
            .find(|(_, c)| *c == name)
            .map_or(name.as_str(), |(f, c)| quantity_of(f, c));
        let range = || format!("[{}, {}]", fmt_f64(*lo), fmt_f64(*hi));
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(Error::param(
                &what(name),
                range(),
                "[lo, hi] with finite lo <= hi",
            ));
        }
        let allowed = match quantity {
            "n" => Some(("0 < lo <= hi <= 1e12", *lo > 0.0 && *hi <= 1e12)),
            "k" => Some(("0 < lo <= hi <= 1e6", *lo > 0.0 && *hi <= 1e6)),
            "Q" => Some(("0 < lo <= hi < 1", *lo > 0.0 && *hi < 1.0)),
            _ => None,
        };
        if let Some((text, false)) = allowed {
            return Err(Error::param(&what(name), range(), text));
        }
    }
    Ok(())
}

/// A typed error where the target's scale makes R^2 meaningless (its variance overflows).
pub fn check_target_scale(y: &[f64], name: &str) -> Result<()> {
    let n = y.len().max(1) as f64;
    let mean = y.iter().map(|v| v / n).sum::<f64>();
    let var = y
        .iter()
        .map(|v| ((v - mean) / n.sqrt()).powi(2))
        .sum::<f64>();
    if var.is_finite() {
        Ok(())
    } else {
        let top = y.iter().copied().fold(0.0f64, |m, v| m.max(v.abs()));
        Err(Error::param(
            &format!("column '{}'", crate::io::short(name)),
            format!("values up to {}", fmt_f64(top)),
            "a target whose variance is finite in f64 (R^2 means nothing otherwise: rescale it)",
        ))
    }
}

/// Checks `params`, the feature names and `opts` against the data, before any work is done.
pub fn check_request(src: &Dataset, params: &Params, opts: &RecordOptions) -> Result<Vec<String>> {
    params.validate()?;
    let columns = src.feature_names();
    let names = params.feature_names.clone().unwrap_or(columns.clone());
    if names.len() != columns.len() {
        return Err(Error::param(
            "feature_names",
            names.len(),
            &format!("exactly {} names, one per feature", columns.len()),
        ));
    }
    check_feature_names(&names, "feature_names")?;
    check_positional_names(&names, "feature_names")?;
    let domain = data_domain(&src.table, &src.selection, &opts.domain)?;
    check_domain_values(&domain, &names, &columns, &|name| {
        format!("column '{}'", crate::io::short(name))
    })?;
    let (table, sel) = (&src.table, &src.selection);
    if let Some(t) = sel.target {
        check_target_scale(&table.columns[t], &table.names[t])?;
    }
    if opts.pareto_max_length.is_some() && !params.pareto {
        return Err(Error::param(
            "pareto_max_length",
            "given without pareto",
            "only with pareto",
        ));
    }
    Ok(names)
}

/// Fits `params` on `src` and returns the record: the whole of `normfit fit` but the file.
pub fn fit(
    src: &Dataset,
    params: Params,
    opts: &RecordOptions,
    hooks: Hooks<'_>,
) -> Result<FitRecord> {
    let names = check_request(src, &params, opts)?;
    let params = Params {
        feature_names: Some(names),
        ..params
    };
    let slices = src.feature_slices();
    let problem = src.problem(&slices)?;
    let mut reg = SymbolicRegressor::new(params);
    reg.fit_problem(&problem, hooks)?;
    let interrupted = hooks
        .stop
        .is_some_and(|s| s.load(std::sync::atomic::Ordering::SeqCst));
    FitRecord::from_regressor(&reg, src, opts, interrupted)
}

impl FitRecord {
    /// The record of a fitted regressor on `src`.
    pub fn from_regressor(
        reg: &SymbolicRegressor,
        src: &Dataset,
        opts: &RecordOptions,
        interrupted: bool,
    ) -> Result<FitRecord> {
        let (table, sel) = (&src.table, &src.selection);
        let params = &reg.params;
        let columns = table.feature_names(sel);
        let features = params.feature_names.clone().unwrap_or(columns.clone());
        let best = reg.program()?;
        if best.program.depth() > crate::gp::program::MAX_DEPTH {
            return Err(Error::data(
                "fit",
                format!(
                    "the fitted program is nested {} deep, beyond the {} a record holds (raise parsimony_coefficient)",
                    best.program.depth(),
                    crate::gp::program::MAX_DEPTH
                ),
            ));
        }
        let (program, raw_fitness, oob_fitness) = match opts.pareto_max_length {
            Some(max_len) => {
                let pick = reg
                    .front()
                    .iter()
                    .rfind(|e| e.program.len() <= max_len)
                    .ok_or_else(|| {
                        Error::param("pareto_max_length", max_len, "a length the front reaches")
                    })?;
                (pick.program.clone(), pick.raw_fitness, None)
            }
            None => (best.scaled_program(), best.raw_fitness, best.oob_fitness),
        };
        let slices = table.feature_slices(sel);
        let x = Columns::from_slices(&slices, table.n_rows())?;
        let target = sel
            .target
            .ok_or_else(|| Error::param("target", "none", "a column to fit"))?;
        let y = &table.columns[target];
        let pred = Evaluator::new().eval(&program, x);
        let n_minus_k_min = match (
            table.index(column_for(&features, &columns, "n")),
            table.index(column_for(&features, &columns, "k")),
        ) {
            (Ok(i), Ok(j)) => Some(
                table.columns[i]
                    .iter()
                    .zip(&table.columns[j])
                    .map(|(n, k)| n - k)
                    .fold(f64::INFINITY, f64::min),
            ),
            _ => None,
        };
        let f = Some(features.as_slice());
        let rec = FitRecord {
            columns,
            data: absolute(&src.path)?.display().to_string(),
            depth: program.depth(),
            domain: data_domain(table, sel, &opts.domain)?,
            engine: "normfit".into(),
            features: features.clone(),
            format: FORMAT,
            front: params.pareto.then(|| {
                reg.front()
                    .iter()
                    .map(|e| FrontRecord {
                        length: e.program.len(),
                        raw_fitness: e.raw_fitness,
                        r2: e.r2,
                        program: e.program.to_gplearn(f),
                    })
                    .collect()
            }),
            generations_run: reg.log().len(),
            infix: program.to_infix(f),
            interrupted,
            length: program.len(),
            levels: data_levels(table, sel),
            log: reg.log().to_vec(),
            n_minus_k_min,
            n_rows: table.n_rows(),
            oob_fitness,
            program: program.to_gplearn(f),
            program_x: program.to_gplearn(None),
            polish: reg
                .polished()
                .filter(|_| opts.pareto_max_length.is_none())
                .map(|p| PolishRecord {
                    candidates: p.candidates,
                    rank: p.rank,
                    max_residual_before: p.max_residual_before,
                    max_residual: p.max_residual,
                    seconds: p.seconds,
                }),
            r2: r2_score(y, &pred, None),
            random_state: reg.seed(),
            raw_fitness,
            sample_weight: sel.weight.map(|j| table.names[j].clone()),
            stopped_by: reg.stopped_by(),
            settings: params.clone(),
            target: table.names[target].clone(),
            threads: reg.threads(),
            time: reg.time_spent(),
            normalization: crate::grid::normalization_of(&table.names[target]),
            version: env!("CARGO_PKG_VERSION").into(),
            wall_s: reg.wall_s(),
        };
        // What a fit writes, every consumer reads: the consumers' own check, before any file.
        rec.check()?;
        Ok(rec)
    }

    /// The file's text for a record saved at `at` (`data` made relative to `at`'s folder).
    pub fn to_text(&self, at: &Path) -> Result<String> {
        let mut r = self.clone();
        let folder = absolute(at)?
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let data = Path::new(&r.data);
        if data.is_absolute() {
            r.data = relative_to(data, &folder).display().to_string();
        }
        serde_json::to_string_pretty(&r)
            .map(|t| t + "\n")
            .map_err(|e| Error::data("fit record", e))
    }

    /// Writes the record to `path` atomically (`data` made relative to its folder).
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_text(path)?.as_bytes())
    }

    /// Reads and checks a record; `data` becomes absolute (resolved from the file's folder).
    pub fn load(path: &Path) -> Result<FitRecord> {
        let text = crate::io::read_text(path, MAX_RECORD_BYTES)?;
        FitRecord::parse(&text, path)
    }

    /// A record from the text of a file at `path` (named in messages; `data` is resolved from
    /// its folder).
    pub fn parse(text: &str, path: &Path) -> Result<FitRecord> {
        let origin = path.display();
        let mut r: FitRecord = serde_json::from_str(text.trim_start_matches('\u{feff}'))
            .map_err(|e| Error::data(&origin, format!("not a fit record: {e}")))?;
        if r.format > FORMAT {
            return Err(Error::data(
                &origin,
                format!(
                    "field 'format': {} is newer than this normfit reads (<= {FORMAT})",
                    r.format
                ),
            ));
        }
        // Format 1 had no `columns`: every feature was its own column. Read, it is a current
        // record (and is saved as one).
        if r.columns.is_empty() {
            r.columns = r.features.clone();
        }
        r.format = FORMAT;
        r.check().map_err(|e| Error::data(&origin, e))?;
        let data = Path::new(&r.data);
        if !data.is_absolute() {
            let folder = absolute(path)?
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            r.data = normalize(&folder.join(data)).display().to_string();
        }
        Ok(r)
    }

    /// The record's own consistency: names, program, settings and domain.
    pub fn check(&self) -> Result<()> {
        check_feature_names(&self.features, "field 'features'")?;
        check_positional_names(&self.features, "field 'features'")?;
        if self.columns.len() != self.features.len() {
            return Err(Error::param(
                "field 'columns'",
                format!("{} names", self.columns.len()),
                &format!("one per feature ({})", self.features.len()),
            ));
        }
        self.program()?;
        self.settings
            .validate()
            .map_err(|e| Error::data("field 'settings'", e))?;
        check_domain_values(&self.domain, &self.features, &self.columns, &|name| {
            format!("field 'domain.{name}'")
        })
    }

    /// The program, parsed in the record's feature names.
    pub fn program(&self) -> Result<Program> {
        let p = Program::parse(&self.program, Some(&self.features))
            .map_err(|e| Error::data("field 'program'", e))?;
        check_features(&p, self.features.len()).map_err(|e| Error::data("field 'program'", e))?;
        Ok(p)
    }
}

/// `p` as generated text shows it ([`Fit::shown_path`]).
pub fn shown_path(p: &Path) -> String {
    if p.is_relative() {
        return p.display().to_string();
    }
    let below = std::env::current_dir()
        .ok()
        .and_then(|d| p.strip_prefix(d).ok().map(Path::to_path_buf));
    match below {
        Some(r) if !r.as_os_str().is_empty() => r.display().to_string(),
        _ => p
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
    }
}

/// `p` made absolute (from the current folder) and lexically normalized.
pub fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p)
        .map(|a| normalize(&a))
        .map_err(|e| Error::io(p, e))
}

/// `.` removed and `..` applied lexically (symbolic links are not resolved).
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push(c);
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the folder `base` (both absolute and normalized); `target` itself if
/// they share no root.
fn relative_to(target: &Path, base: &Path) -> PathBuf {
    let t: Vec<Component> = target.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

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

/// The value of data column `name` at material `(n, k, Q)`: the parameters themselves or a
/// derived quantity; `None` for any other column.
fn material_quantity(name: &str, n: f64, k: f64, q: f64) -> Option<f64> {
    match name {
        "n" => Some(n),
        "k" => Some(k),
        "Q" => Some(q),
        other => crate::derived::TABLE.value(other, n, k, q),
    }
}

/// The material quantity a feature stands for: the feature's own name where it names one
/// (`--feature-names n,k,Q` over columns `N,K,q`), else its column's name.
pub fn quantity_of<'a>(feature: &'a str, column: &'a str) -> &'a str {
    if material_quantity(feature, 2.0, 1.0, 0.5).is_some() {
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

/// Material points `(n, k, Q)`.
pub type Points = Vec<(f64, f64, f64)>;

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
        })
    }

    /// The record's path as generated text shows it: as given where relative, relative to the
    /// current folder where it lies below it, else its file name (never a machine's absolute
    /// path).
    pub fn shown_path(&self) -> String {
        shown_path(&self.path)
    }

    /// What ran, in words: `1000 generations`, or `16 of 20 generations (stopped by max_time)`
    /// where the run stopped early; a preset searching until its time was spent says only how
    /// many ran.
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

    /// The training range of data column (or feature) `name`, if recorded.
    pub fn range(&self, name: &str) -> Option<(f64, f64)> {
        self.record
            .domain
            .get(self.column_for(name))
            .map(|r| (r[0], r[1]))
    }

    /// Sample degrees of the fit's `k` range: its training levels where recorded, else its
    /// integers (its ends and middle when it holds none; the paper's 1..5 when no range is
    /// recorded); the range's ends always.
    pub fn k_samples(&self) -> Vec<f64> {
        let (lo, hi) = self.range("k").unwrap_or((1.0, 5.0));
        let inside = self
            .recorded_levels("k")
            .unwrap_or_else(|| integers(lo, hi));
        with_ends(samples(inside, lo, hi), lo, hi)
    }

    /// The training levels of quantity `name` ([`FitRecord::levels`]), if recorded.
    fn recorded_levels(&self, name: &str) -> Option<Vec<f64>> {
        self.record
            .levels
            .get(self.column_for(name))
            .filter(|v| !v.is_empty())
            .cloned()
    }

    /// Sample levels of the fit's `Q` range: its training levels where recorded, else the
    /// paper's levels 0.1..0.9 inside it (its ends and middle when it holds none); the range's
    /// ends always.
    pub fn q_samples(&self) -> Vec<f64> {
        let (lo, hi) = self.range("Q").unwrap_or((0.1, 0.9));
        let levels: Vec<f64> = self.recorded_levels("Q").unwrap_or_else(|| {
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
        let (lo, hi) = self.range("n").unwrap_or((1.0, 1000.0));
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
        for (p, v) in [("k", k), ("Q", q), ("n", n)] {
            if let Some((lo, hi)) = self.range(p) {
                let above_k = p == "n" && self.needs_n_above_k();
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
        let mut parts: Vec<String> = ["n", "k", "Q"]
            .iter()
            .filter_map(|p| {
                self.range(p).map(|(lo, hi)| {
                    let lo = if *p == "n" && self.needs_n_above_k() {
                        "k + 1".to_string()
                    } else {
                        fmt_f64(lo)
                    };
                    format!("{p} in [{lo}, {}]", fmt_f64(hi))
                })
            })
            .collect();
        if parts.is_empty() {
            parts.push("unrestricted".into());
        }
        parts.join(", ")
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
    pub fn feature_columns(&self, points: &[(f64, f64, f64)]) -> Result<Vec<Vec<f64>>> {
        self.quantities()
            .into_iter()
            .map(|c| {
                if material_quantity(c, 2.0, 1.0, 0.5).is_none() {
                    return Err(Error::data(
                        self.path.display(),
                        format!(
                            "column '{c}': expected n, k, Q or a derived quantity ({})",
                            crate::derived::TABLE.columns().join(", ")
                        ),
                    ));
                }
                Ok(points
                    .iter()
                    .map(|&(n, k, q)| material_quantity(c, n, k, q).unwrap_or(f64::NAN))
                    .collect())
            })
            .collect()
    }

    /// Evaluates `program` (over this fit's features) at material points `(n, k, Q)`.
    pub fn eval_points(&self, program: &Program, points: &[(f64, f64, f64)]) -> Result<Vec<f64>> {
        let cols = self.feature_columns(points)?;
        Ok(Evaluator::new().eval(program, Columns::new(&cols, points.len())?))
    }

    /// The training data's points `(n, k, Q)` and target (a typed error names the fit, its
    /// `data` field and the data file's problem).
    pub fn training_data(&self) -> Result<(Points, Vec<f64>)> {
        let table = crate::dataset::Table::read_csv(self.data_path()).map_err(|e| {
            Error::data(
                self.path.display(),
                format!("its data (field 'data'; --data overrides): {e}"),
            )
        })?;
        let col = |name: &str| table.index(name).map(|j| table.columns[j].clone());
        let (n, k, q, y) = (
            col(self.column_for("n"))?,
            col(self.column_for("k"))?,
            col(self.column_for("Q"))?,
            col(&self.record.target)?,
        );
        let pts = (0..table.n_rows()).map(|i| (n[i], k[i], q[i])).collect();
        Ok((pts, y))
    }

    /// `count` random points of the domain, reproducibly from `seed`: `k` and `Q` uniform in
    /// their ranges, `n` log-uniform in its range at that `k` (from `k + 1` where the fit needs
    /// it); the paper's ranges where none is recorded.
    pub fn random_points(&self, count: usize, seed: u64) -> Vec<(f64, f64, f64)> {
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (klo, khi) = self.range("k").unwrap_or((1.0, 5.0));
        let (qlo, qhi) = self.range("Q").unwrap_or((0.1, 0.9));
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
            out.push((n, k, q));
        }
        out
    }

    /// The fit's own program at the points.
    pub fn eval(&self, points: &[(f64, f64, f64)]) -> Result<Vec<f64>> {
        self.eval_points(&self.program, points)
    }
}
