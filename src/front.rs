//! A fit's Pareto front as a product (`formula --fit R --front`, `codegen --max-ops N`): the
//! members a record's `front` lists, each with its operations, its training error and, where
//! the fit's family or the lobe can compute the truth, its largest error over the fit's
//! domain; and the most accurate member within a budget of operations, as a fit of its own.
//!
//! Operations are the program's as evaluated (the record's `ops`: function nodes, its scaling
//! and variable weights included), what a generated function pays per call before any
//! simplification. A family fit's domain error is the largest `|member - exact|` on
//! [`DOMAIN_POINTS`] random points of its domain (seed [`DOMAIN_SEED`], none of them training
//! rows); a lobe fit's is the largest energy error `|coef * 2 pi Int - 1|` over the Table 2
//! cells inside its domain, as `report` and `codegen` measure it.

use crate::error::{Error, Result};
use crate::gp::{Columns, Evaluator, Program};
use crate::record::{Chosen, Fit, FrontRecord};
use serde::Serialize;

/// Random domain points a family member's error is measured on.
pub const DOMAIN_POINTS: usize = 200;
/// Their seed.
pub const DOMAIN_SEED: u64 = 45;

/// What a row's `domain_error` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DomainMeasure {
    /// `max |member - exact|` on random points of a family's domain.
    AbsoluteError,
    /// The lobe's largest energy error over the Table 2 cells of the domain.
    EnergyError,
    /// Nothing: a fit of generic data has no exact values to measure against.
    None,
}

/// One member of the front.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Operations as evaluated.
    pub ops: usize,
    /// Nodes.
    pub length: usize,
    /// Raw fitness on the training rows (the fit's metric).
    pub train_error: f64,
    /// The largest residual on the training rows, where the front was polished.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub train_max_residual: Option<f64>,
    /// The largest error over the fit's domain ([`Front::measure`]; `None` for generic data).
    pub domain_error: Option<f64>,
    /// The program in gplearn syntax.
    pub program: String,
}

/// A fit's front, smallest first.
#[derive(Debug, Clone, Serialize)]
pub struct Front {
    /// The fit's target.
    pub target: String,
    /// The fit's metric (what `train_error` is).
    pub metric: String,
    /// What `domain_error` is.
    pub measure: DomainMeasure,
    /// How many points or cells `domain_error` is the largest over.
    pub points: usize,
    /// The members.
    pub rows: Vec<Row>,
}

/// The members of `fit`'s front with their programs; a typed error for a record without one.
fn members(fit: &Fit) -> Result<Vec<(&FrontRecord, Program)>> {
    let front = fit.record.front.as_deref().unwrap_or_default();
    if front.is_empty() {
        return Err(Error::data(
            fit.path.display(),
            "field 'front': none (fit with --preset front or --pareto to keep one)",
        ));
    }
    front
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let p = Program::parse(&m.program, Some(fit.features())).map_err(|e| {
                Error::data(
                    fit.path.display(),
                    format!("field 'front[{i}].program': {e}"),
                )
            })?;
            crate::gp::check_features(&p, fit.features().len()).map_err(|e| {
                Error::data(
                    fit.path.display(),
                    format!("field 'front[{i}].program': {e}"),
                )
            })?;
            Ok((m, p))
        })
        .collect()
}

/// Operations of a member: the record's, else counted from its program (older records).
fn ops_of(m: &FrontRecord, p: &Program) -> usize {
    m.ops.unwrap_or_else(|| p.ops())
}

/// A program's largest error over a fit's domain.
type Measure = Box<dyn Fn(&Program) -> Result<f64>>;

/// Measures each program's largest error over `fit`'s domain.
struct Truth {
    measure: DomainMeasure,
    points: usize,
    eval: Option<Measure>,
}

fn truth(fit: &Fit) -> Result<Truth> {
    match fit.family() {
        Some(fam) => {
            let f = fam.family();
            let out = f.output_index(&fit.record.target).ok_or_else(|| {
                Error::data(
                    fit.path.display(),
                    format!("field 'target': not an output of family {}", f.name),
                )
            })?;
            let pts = fit.family_random(f, DOMAIN_POINTS, DOMAIN_SEED);
            let exact: Vec<f64> = crate::family::compute(&fam, &pts)?
                .into_iter()
                .map(|v| v[out].0)
                .collect();
            let cols = fit.family_columns(f, &pts)?;
            let n = pts.len();
            Ok(Truth {
                measure: DomainMeasure::AbsoluteError,
                points: n,
                eval: Some(Box::new(move |p| {
                    let pred = Evaluator::new().eval(p, Columns::new(&cols, n)?);
                    Ok(crate::accuracy::worst(
                        pred.iter().zip(&exact).map(|(a, b)| (a - b).abs()),
                    ))
                })),
            })
        }
        None if !fit.is_lobe() => Ok(Truth {
            measure: DomainMeasure::None,
            points: 0,
            eval: None,
        }),
        None => {
            let cells = crate::accuracy::domain_cells(fit)?;
            let fit = fit.clone();
            Ok(Truth {
                measure: DomainMeasure::EnergyError,
                points: cells.len(),
                eval: Some(Box::new(move |p| {
                    crate::accuracy::program_max_energy_error(&fit, p, &cells)
                })),
            })
        }
    }
}

/// `fit`'s front, each member measured over the fit's domain (progress on stderr: the exact
/// values of a family take seconds).
pub fn front(fit: &Fit) -> Result<Front> {
    let members = members(fit)?;
    let t = truth(fit)?;
    let rows = members
        .into_iter()
        .map(|(m, p)| {
            Ok(Row {
                ops: ops_of(m, &p),
                length: m.length,
                train_error: m.raw_fitness,
                train_max_residual: m.max_residual,
                domain_error: t.eval.as_ref().map(|e| e(&p)).transpose()?,
                program: m.program.clone(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Front {
        target: fit.record.target.clone(),
        metric: fit.record.settings.metric.name().to_string(),
        measure: t.measure,
        points: t.points,
        rows,
    })
}

/// The table `formula --front` prints.
pub fn to_text(f: &Front) -> String {
    let measure = match f.measure {
        DomainMeasure::AbsoluteError => format!("max |error| on {} domain points", f.points),
        DomainMeasure::EnergyError => format!("max energy error over {} cells", f.points),
        DomainMeasure::None => "no domain error (generic data: no exact values)".to_string(),
    };
    let mut s = format!(
        "front of {} ({} members): ops as evaluated, training {}, {measure}\n",
        f.target,
        f.rows.len(),
        f.metric
    );
    s += &format!(
        "{:>5} {:>6} {:>12} {:>14} {:>12}  program\n",
        "ops", "nodes", "train", "train max res", "domain"
    );
    for r in &f.rows {
        s += &format!(
            "{:>5} {:>6} {:>12.4e} {:>14} {:>12}  {}\n",
            r.ops,
            r.length,
            r.train_error,
            r.train_max_residual
                .map_or("-".to_string(), |v| format!("{v:.4e}")),
            r.domain_error
                .map_or("-".to_string(), |v| format!("{v:.4e}")),
            r.program
        );
    }
    s
}

/// `fit` with its program replaced by the most accurate member of its front within `max_ops`
/// operations (the front is non-dominated: the largest member within the budget), its record's
/// program, figures and `chosen` set accordingly; a typed error naming `max_ops` where no
/// member is that small.
pub fn within(fit: &Fit, max_ops: usize) -> Result<Fit> {
    let members = members(fit)?;
    let n = members.len();
    let smallest = members.iter().map(|(m, p)| ops_of(m, p)).min().unwrap_or(0);
    let Some(i) = members.iter().rposition(|(m, p)| ops_of(m, p) <= max_ops) else {
        return Err(Error::param(
            "max_ops",
            max_ops,
            &format!(
                "at least {smallest}, the smallest member of the front of {}",
                fit.path.display()
            ),
        ));
    };
    let (m, p) = &members[i];
    let mut out = member(fit, m, p, n)?;
    out.chosen = out.chosen.map(|c| Chosen { max_ops, ..c });
    Ok(out)
}

/// Every member of `fit`'s front as a fit of its own, smallest first (see [`member`]).
pub fn member_fits(fit: &Fit) -> Result<Vec<Fit>> {
    let members = members(fit)?;
    let n = members.len();
    members.iter().map(|(m, p)| member(fit, m, p, n)).collect()
}

/// `fit` with its program replaced by the front member `m` (program `p`, of `n`): the
/// record's program and figures (raw fitness, R^2, length, depth) the member's, no polish, and
/// `chosen` saying which (its `max_ops` the member's own operations).
fn member(fit: &Fit, m: &FrontRecord, p: &Program, n: usize) -> Result<Fit> {
    let mut rec = fit.record.clone();
    let f = Some(rec.features.as_slice());
    rec.program = p.to_gplearn(f);
    rec.program_x = p.to_gplearn(None);
    rec.infix = p.to_infix(f);
    rec.length = p.len();
    rec.depth = p.depth();
    rec.raw_fitness = m.raw_fitness;
    rec.oob_fitness = None;
    rec.r2 = m.r2;
    rec.polish = None;
    let ops = ops_of(m, p);
    let mut out = Fit::from_record(rec, &fit.path)?;
    out.chosen = Some(Chosen {
        max_ops: ops,
        ops,
        members: n,
    });
    Ok(out)
}
