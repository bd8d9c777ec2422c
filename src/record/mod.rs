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
//!
//! Its parts, one job each: this file is the schema (the format, its versions, serde, load and
//! save); `fitting` runs a fit and writes its record; `view` is the material view of a loaded
//! fit ([`Fit`]: its domain, its samples, its value at materials); `paths` resolves the record's
//! paths.

mod family_view;
mod fitting;
mod paths;
mod view;

pub use fitting::{
    MAX_LEVELS, RecordOptions, check_domain_values, check_request, check_target_scale,
    distinct_levels, family_of, fit,
};
use paths::normalize;
pub use paths::{absolute, relative_to, shown_path};
pub use view::{Chosen, Fit, Points, column_for, quantity_of};

use crate::dataset::Residuals;
use crate::error::{Error, Result};
use crate::gp::program::{check_feature_names, check_positional_names};
use crate::gp::{GenLog, Params, Program, check_features};
use crate::integral::Normalization;
use crate::io::{finite_or_text, fmt_f64};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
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
    /// The integral family the fit approximates ([`crate::family`]) and its options; absent for
    /// the paper's lobe.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<crate::family::FamilyRef>,
    /// Feature names as the program uses them, in program order.
    pub features: Vec<String>,
    /// Record format ([`FORMAT`]).
    #[serde(default = "legacy_format")]
    pub format: u32,
    /// With `pareto` (or `nsga2`): the front of error against size, smallest first.
    pub front: Option<Vec<FrontRecord>>,
    /// Generations completed.
    pub generations_run: usize,
    /// The program in infix notation.
    pub infix: String,
    /// Whether the run was interrupted (Ctrl-C) before its last generation: written from
    /// [`FitRecord::stopped_by`] (`stopped_by == interrupted`), the one source, and kept in the
    /// file for readers of older formats.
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
    /// How the fit measured its residuals: absent for gplearn's (`absolute`), `relative` when
    /// the search weighed each row by `1 / target^2` (times its sample weight) and the polish
    /// minimized the largest relative residual, `loss` when both measured the residual relative
    /// to the energy lost, `(f - y) / clamp(1 - y, 1e-4, 1e-2)`.
    #[serde(default, skip_serializing_if = "Residuals::is_absolute")]
    pub residuals: Residuals,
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
    /// Which program the record holds: `polished` (the polish lowered the largest residual) or
    /// `search` (it did not, so the search's best stands unchanged: no phase returns a program
    /// worse on the fit's own measure than the one it was given). Absent in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept: Option<String>,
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
    /// Operations of the program as evaluated (function nodes; its scaling and variable weights
    /// included). Absent in records written before it was kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ops: Option<usize>,
    /// With `--preset front` (the front polished): the member's largest residual on the
    /// training rows, the polish's measure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_residual: Option<f64>,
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

impl FitRecord {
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
        self.check_program_texts()?;
        self.settings
            .validate()
            .map_err(|e| Error::data("field 'settings'", e))?;
        check_domain_values(&self.domain, &self.features, &self.columns, &|name| {
            format!("field 'domain.{name}'")
        })?;
        self.check_family()
    }

    /// A family fit's features are the family's inputs, its target one of its outputs, and its
    /// domain inside the family's.
    fn check_family(&self) -> Result<()> {
        let Some(fam) = self.family else {
            return Ok(());
        };
        let f = fam.family();
        if f.output_index(&self.target).is_none() {
            return Err(Error::param(
                "field 'target'",
                crate::io::short(&self.target),
                &format!("an output of family {} ({})", f.name, f.outputs.join(", ")),
            ));
        }
        for (feature, column) in self.features.iter().zip(&self.columns) {
            if !f.is_input(column) && !f.is_input(feature) {
                return Err(Error::param(
                    "field 'columns'",
                    crate::io::short(column),
                    &format!(
                        "an input of family {}: {}",
                        f.name,
                        f.params
                            .iter()
                            .map(|p| p.name)
                            .chain(f.derived.iter().map(|d| d.name()))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        for p in f.params {
            if let Some([lo, hi]) = self.domain.get(p.name)
                && !(p.contains(*lo) && p.contains(*hi))
            {
                return Err(Error::param(
                    &format!("field 'domain.{}'", p.name),
                    format!("[{}, {}]", fmt_f64(*lo), fmt_f64(*hi)),
                    &p.allowed(),
                ));
            }
        }
        Ok(())
    }

    /// The program's other texts and figures agree with `program`: `program_x` is the same
    /// program, `length` and `depth` are its own, and `infix` is what it prints (a record whose
    /// program was edited and nothing else is refused, naming the field that disagrees).
    fn check_program_texts(&self) -> Result<()> {
        let p = self.program()?;
        let px = Program::parse(&self.program_x, None)
            .map_err(|e| Error::data("field 'program_x'", e))?;
        let differs = |field: &str, says: String, is: String| {
            Error::param(
                field,
                crate::gp::text::short(&says),
                &format!(
                    "what field 'program' gives ({})",
                    crate::gp::text::short(&is)
                ),
            )
        };
        if px != p {
            return Err(differs(
                "field 'program_x'",
                self.program_x.clone(),
                p.to_gplearn(None),
            ));
        }
        if self.length != p.len() {
            return Err(differs(
                "field 'length'",
                self.length.to_string(),
                p.len().to_string(),
            ));
        }
        if self.depth != p.depth() {
            return Err(differs(
                "field 'depth'",
                self.depth.to_string(),
                p.depth().to_string(),
            ));
        }
        let infix = p.to_infix(Some(&self.features));
        if self.infix != infix {
            return Err(differs("field 'infix'", self.infix.clone(), infix));
        }
        Ok(())
    }

    /// The program, parsed in the record's feature names.
    pub fn program(&self) -> Result<Program> {
        let p = Program::parse(&self.program, Some(&self.features))
            .map_err(|e| Error::data("field 'program'", e))?;
        check_features(&p, self.features.len()).map_err(|e| Error::data("field 'program'", e))?;
        Ok(p)
    }
}
