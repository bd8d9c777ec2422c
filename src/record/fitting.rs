//! Running a fit and writing its record: the request checked before any work, the domain and
//! levels read from the data, the record of a fitted regressor.

use super::{
    DomainSpec, FORMAT, FitRecord, FrontRecord, PolishRecord, absolute, column_for, quantity_of,
};
use crate::dataset::{Dataset, Selection, Table};
use crate::error::{Error, Result};
use crate::gp::fitness::r2_score;
use crate::gp::program::{check_feature_names, check_positional_names};
use crate::gp::{Columns, Evaluator, Hooks, Params, SymbolicRegressor};
use crate::io::fmt_f64;
use std::collections::BTreeMap;

/// What a fit records beyond the regressor's own result.
#[derive(Debug, Clone, Default)]
pub struct RecordOptions {
    /// Ranges to record instead of the data's (each must contain the data's).
    pub domain: DomainSpec,
    /// With `pareto`: the record's program is the front's best of at most this length.
    pub pareto_max_length: Option<usize>,
    /// With a front: the record's program is its most accurate member within this many
    /// operations as evaluated.
    pub max_ops: Option<usize>,
    /// The integral family the data tabulates (with its options); `None`: the family whose
    /// parameters the data's columns hold and whose output is the target, else the lobe.
    pub family: Option<crate::family::FamilyRef>,
}

/// The family of a fit on `table` with target `target`: `given` (its parameters must be
/// columns of the data and the target one of its outputs), else the one the columns name
/// ([`crate::family::Family::of_columns`]); `None` for the lobe.
pub fn family_of(
    table: &Table,
    target: &str,
    given: Option<crate::family::FamilyRef>,
) -> Result<Option<crate::family::FamilyRef>> {
    let Some(fam) = given else {
        return crate::family::Family::of_columns(&table.names, target)?
            .map(|f| crate::family::FamilyRef::new(f, None))
            .transpose();
    };
    let f = fam.family();
    if f.is_lobe() {
        return Ok(None);
    }
    if f.output_index(target).is_none() {
        return Err(Error::param(
            "target",
            crate::io::short(target),
            &format!("an output of family {} ({})", f.name, f.outputs.join(", ")),
        ));
    }
    for p in f.params {
        table.index(p.name).map_err(|_| {
            Error::data(
                &table.origin,
                format!("no column '{}' (a parameter of family {})", p.name, f.name),
            )
        })?;
    }
    Ok(Some(fam))
}

/// The data columns whose training range a record keeps: the features' and `n`, `k`, `Q` (which
/// a fit over derived features still takes as inputs), or the parameters of the data's family.
fn input_columns(table: &Table, sel: &Selection) -> Vec<usize> {
    let mut cols = sel.features.clone();
    // Data whose columns fit two families is refused before this (`family_of`, in
    // `check_request`); here such data keeps the lobe's columns.
    let family = sel.target.and_then(|t| {
        crate::family::Family::of_columns(&table.names, &table.names[t])
            .ok()
            .flatten()
    });
    let params: Vec<&str> = match family {
        Some(f) => f.params.iter().map(|p| p.name).collect(),
        None => vec!["n", "k", "Q"],
    };
    for name in params {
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
    // Every cell used finite first, so that a NaN or inf is named by its line and column
    // (before the domain's and the target's scale checks read them).
    let sel = &src.selection;
    let used: Vec<usize> = sel
        .features
        .iter()
        .copied()
        .chain(sel.target)
        .chain(sel.weight)
        .collect();
    src.table.require_finite(&used)?;
    if let Some(t) = sel.target {
        family_of(&src.table, &src.table.names[t], opts.family)?;
    }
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
    FitRecord::from_regressor(&reg, src, opts)
}

impl FitRecord {
    /// The record of a fitted regressor on `src`.
    pub fn from_regressor(
        reg: &SymbolicRegressor,
        src: &Dataset,
        opts: &RecordOptions,
    ) -> Result<FitRecord> {
        let (table, sel) = (&src.table, &src.selection);
        let params = &reg.params;
        let columns = table.feature_names(sel);
        let features = params.feature_names.clone().unwrap_or(columns.clone());
        let (program, raw_fitness, oob_fitness) = chosen_program(reg, opts)?;
        let slices = table.feature_slices(sel);
        let x = Columns::from_slices(&slices, table.n_rows())?;
        let target = sel
            .target
            .ok_or_else(|| Error::param("target", "none", "a column to fit"))?;
        let y = &table.columns[target];
        let pred = Evaluator::new().eval(&program, x);
        let n_minus_k_min = n_minus_k_min(table, &features, &columns);
        let f = Some(features.as_slice());
        let family = family_of(table, &table.names[target], opts.family)?;
        let rec = FitRecord {
            columns,
            data: absolute(&src.path)?.display().to_string(),
            depth: program.depth(),
            domain: data_domain(table, sel, &opts.domain)?,
            engine: "normfit".into(),
            family,
            features: features.clone(),
            format: FORMAT,
            front: (params.pareto || params.nsga2).then(|| front_records(reg, f)),
            generations_run: reg.log().len(),
            infix: program.to_infix(f),
            interrupted: reg.stopped_by() == crate::gp::regressor::StopReason::Interrupted,
            length: program.len(),
            levels: data_levels(table, sel),
            log: reg.log().to_vec(),
            n_minus_k_min,
            n_rows: table.n_rows(),
            oob_fitness,
            program: program.to_gplearn(f),
            program_x: program.to_gplearn(None),
            polish: polish_record(reg, opts),
            r2: r2_score(y, &pred, None),
            random_state: reg.seed(),
            raw_fitness,
            sample_weight: sel.weight.map(|j| table.names[j].clone()),
            residuals: src.residuals(),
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
}

/// A front member's size by one measure.
type MemberSize = fn(&crate::gp::FrontEntry) -> usize;

/// The program a record keeps: the fit's (scaled) result, or with `pareto_max_length` the
/// longest front entry within it, or with `max_ops` the largest (most accurate) member within
/// that many operations; with its raw and out-of-bag fitness.
fn chosen_program(
    reg: &SymbolicRegressor,
    opts: &RecordOptions,
) -> Result<(crate::gp::Program, f64, Option<f64>)> {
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
    // A front member by a budget: operations as evaluated, or nodes.
    let budget: Option<(&str, usize, MemberSize)> = match (opts.max_ops, opts.pareto_max_length) {
        (Some(m), _) => Some(("max_ops", m, |e| e.ops)),
        (None, Some(m)) => Some(("pareto_max_length", m, |e| e.program.len())),
        (None, None) => None,
    };
    let chosen = match budget {
        Some((name, limit, size)) => {
            let front = reg.front();
            let pick = front.iter().rfind(|e| size(e) <= limit).ok_or_else(|| {
                let smallest = front.iter().map(size).min();
                Error::param(
                    name,
                    limit,
                    &smallest.map_or("a fit with a front".to_string(), |s| {
                        format!("at least {s}, the smallest member of the front")
                    }),
                )
            })?;
            (pick.program.plain(), pick.raw_fitness, None)
        }
        None => (best.scaled_program(), best.raw_fitness, best.oob_fitness),
    };
    Ok(chosen)
}

/// The smallest `n - k` of the rows, where the table has both columns.
fn n_minus_k_min(table: &Table, features: &[String], columns: &[String]) -> Option<f64> {
    match (
        table.index(column_for(
            features,
            columns,
            crate::derived::Param::N.column(),
        )),
        table.index(column_for(
            features,
            columns,
            crate::derived::Param::K.column(),
        )),
    ) {
        (Ok(i), Ok(j)) => Some(
            table.columns[i]
                .iter()
                .zip(&table.columns[j])
                .map(|(n, k)| n - k)
                .fold(f64::INFINITY, f64::min),
        ),
        _ => None,
    }
}

/// The Pareto front as the record keeps it, with feature names `f`.
fn front_records(reg: &SymbolicRegressor, f: Option<&[String]>) -> Vec<FrontRecord> {
    reg.front()
        .iter()
        .map(|e| FrontRecord {
            length: e.program.len(),
            raw_fitness: e.raw_fitness,
            r2: e.r2,
            program: e.program.to_gplearn(f),
            ops: Some(e.ops),
            max_residual: e.max_residual,
        })
        .collect()
}

/// What the polish did (absent when a front entry was picked instead of the result).
fn polish_record(reg: &SymbolicRegressor, opts: &RecordOptions) -> Option<PolishRecord> {
    reg.polished()
        .filter(|_| opts.pareto_max_length.is_none() && opts.max_ops.is_none())
        .map(|p| PolishRecord {
            candidates: p.candidates,
            rank: p.rank,
            max_residual_before: p.max_residual_before,
            max_residual: p.max_residual,
            seconds: p.seconds,
            kept: Some(
                if p.max_residual < p.max_residual_before {
                    "polished"
                } else {
                    "search"
                }
                .into(),
            ),
        })
}
