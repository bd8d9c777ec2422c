//! Shared flags: the data selection, program input, and the engine's parameters.
//!
//! The parameter flags ([`GpArgs`]) are derived from [`Params`]: every flag is optional and
//! overrides one field of a base `Params` ([`GpArgs::apply`]); the defaults live only in
//! `Params::default()` and the help text prints them from there ([`with_defaults`]).

use normfit::dataset::Dataset;
use normfit::gp::{ConstOpt, Function, InitMethod, Metric, Params, Parsimony, Polish, Program};
use normfit::record::{DomainSpec, Fit};
use normfit::{Error, Result};
use std::path::{Path, PathBuf};

/// `--data FILE.csv [--features a,b,c] [--target COL] [--sample-weight COL]`
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// Input CSV with a header row (with --fit: default the fit's training data).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Feature columns, comma-separated, in program order X0, X1, ... (default: every column
    /// but the target and the sample weights, in file order).
    #[arg(long, value_delimiter = ',')]
    pub features: Option<Vec<String>>,
    /// Target column (default: the last column; 'none' for no target).
    #[arg(long)]
    pub target: Option<String>,
    /// A column of sample weights (excluded from the default features).
    #[arg(long)]
    pub sample_weight: Option<String>,
}

impl DataArgs {
    /// The table and the columns chosen; with a fit, its columns, target and weights unless
    /// given here (for [`Purpose::Predict`] the fit's target and weights are not needed, so a
    /// file without them is fine).
    pub fn load(&self, fit: Option<&Fit>, purpose: Purpose) -> Result<Dataset> {
        let predict_only = purpose == Purpose::Predict;
        let path: PathBuf = match (&self.data, fit) {
            (Some(p), _) => p.clone(),
            (None, Some(f)) => f.data_path().to_path_buf(),
            (None, None) => {
                return Err(Error::param(
                    "data",
                    "(missing)",
                    "a CSV file (--data FILE)",
                ));
            }
        };
        let r = fit.map(|f| &f.record);
        let features = match (&self.features, r) {
            (Some(f), _) => Some(f.clone()),
            (None, Some(r)) => Some(r.columns.clone()),
            (None, None) => None,
        };
        let r_scored = r.filter(|_| !predict_only);
        let target = match (&self.target, r_scored, predict_only && fit.is_some()) {
            (Some(t), _, _) => Some(t.clone()),
            (None, Some(r), _) => Some(r.target.clone()),
            (None, None, true) => Some("none".to_string()),
            (None, None, false) => None,
        };
        let weight = self
            .sample_weight
            .clone()
            .or_else(|| r_scored.and_then(|r| r.sample_weight.clone()));
        // A fit's inputs the file lacks are computed from the parameters it holds.
        let mut table = normfit::dataset::Table::read_csv(&path)?;
        if let (Some(f), None) = (fit, &self.features) {
            f.complete_inputs(&mut table)?;
        }
        let src = Dataset::from_table(
            &path,
            table,
            features.as_deref(),
            target.as_deref(),
            weight.as_deref(),
        )?;
        // A record fitted in relative residuals is scored in them (its raw fitness is theirs).
        match r_scored {
            Some(r) if self.target.is_none() && self.sample_weight.is_none() => {
                src.with_residuals(r.residuals)
            }
            _ => Ok(src),
        }
    }
}

/// What a command reads a table for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// To fit or score: a target (and the fit's weights) is needed.
    Score,
    /// To predict: features alone.
    Predict,
}

/// `--program STR | --programs FILE | --fit FILE`
#[derive(Debug, clap::Args)]
#[group(required = true, multiple = false)]
pub struct ProgramArgs {
    /// One program in gplearn syntax, e.g. 'add(mul(X0, X1), 0.5)'.
    #[arg(long)]
    pub program: Option<String>,
    /// A file with one program per line (blank lines and lines starting with '#' are skipped).
    #[arg(long)]
    pub programs: Option<PathBuf>,
    /// A fit record: its program, over its features' columns, target and sample weights (each
    /// overridable), on its training data unless --data.
    #[arg(long)]
    pub fit: Option<PathBuf>,
}

impl ProgramArgs {
    /// The fit record, if `--fit`.
    pub fn fit(&self) -> Result<Option<Fit>> {
        self.fit.as_deref().map(Fit::load).transpose()
    }

    /// The programs, parsed against the feature names of the data they run on (X0.. always
    /// work; a fit's program is its own, already parsed), each checked against the number of
    /// those features (a fit's `--features` may name fewer columns than its program reads).
    pub fn load(&self, names: &[String], fit: Option<&Fit>) -> Result<Vec<Program>> {
        if let Some(f) = fit {
            normfit::gp::check_features(&f.program, names.len())
                .map_err(|e| Error::data(f.path.display(), e))?;
            return Ok(vec![f.program.clone()]);
        }
        let texts: Vec<(String, String)> = match (&self.program, &self.programs) {
            (Some(p), _) => vec![("--program".into(), p.clone())],
            (None, Some(path)) => read_lines(path)?,
            (None, None) => {
                return Err(Error::param(
                    "program",
                    "(missing)",
                    "--program, --programs or --fit",
                ));
            }
        };
        texts
            .iter()
            .map(|(origin, t)| {
                let p = Program::parse(t, Some(names))
                    .map_err(|e| Error::data(origin, e.to_string()))?;
                normfit::gp::check_features(&p, names.len())
                    .map_err(|e| Error::data(origin, e.to_string()))?;
                Ok(p)
            })
            .collect()
    }
}

fn read_lines(path: &Path) -> Result<Vec<(String, String)>> {
    let text = normfit::io::read_text(path, normfit::record::MAX_RECORD_BYTES)?;
    let text = text.trim_start_matches('\u{feff}');
    let lines: Vec<(String, String)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            (
                format!("{}:{}", path.display(), i + 1),
                l.trim().to_string(),
            )
        })
        .collect();
    if lines.is_empty() {
        return Err(Error::data(path.display(), "no programs"));
    }
    Ok(lines)
}

/// A float formatted for machine reading: shortest round trip, `NaN`, `inf`, `-inf`.
pub fn num(v: f64) -> String {
    normfit::io::fmt_f64(v)
}

/// JSON for a float: a number, or the strings "NaN", "inf", "-inf".
pub fn json_num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::json!(num(v))
    }
}

/// `--const-range`: `LO,HI` (finite, `LO <= HI`) or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstRange(pub Option<(f64, f64)>);

impl std::str::FromStr for ConstRange {
    type Err = Error;
    fn from_str(s: &str) -> Result<ConstRange> {
        if s.trim() == "none" {
            return Ok(ConstRange(None));
        }
        let (lo, hi) = pair::<f64>(s)
            .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo <= hi)
            .ok_or_else(|| {
                Error::param(
                    "const_range",
                    normfit::io::short(s),
                    "'LO,HI' with finite LO <= HI, or none",
                )
            })?;
        Ok(ConstRange(Some((lo, hi))))
    }
}

/// `--init-depth`: `LO,HI` with `0 <= LO <= HI`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthRange(pub (usize, usize));

impl std::str::FromStr for DepthRange {
    type Err = Error;
    fn from_str(s: &str) -> Result<DepthRange> {
        pair::<usize>(s)
            .filter(|(lo, hi)| lo <= hi)
            .map(DepthRange)
            .ok_or_else(|| {
                Error::param(
                    "init_depth",
                    normfit::io::short(s),
                    "'LO,HI' with whole numbers 0 <= LO <= HI",
                )
            })
    }
}

fn pair<T: std::str::FromStr>(text: &str) -> Option<(T, T)> {
    let (a, b) = text.split_once(',')?;
    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
}

/// gplearn's SymbolicRegressor parameters (each overrides `Params`'s default, shown in `--help`)
/// and the search steps beyond gplearn.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct GpArgs {
    /// Programs per generation.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("population_size"))]
    pub population_size: Option<usize>,
    /// Generations to evolve.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("generations"))]
    pub generations: Option<usize>,
    /// Contenders per tournament.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("tournament_size"))]
    pub tournament_size: Option<usize>,
    /// Stop once the best raw fitness is this good.
    #[arg(long, allow_hyphen_values = true)]
    pub stopping_criteria: Option<f64>,
    /// Range of random constants 'LO,HI', or 'none'.
    #[arg(long, allow_hyphen_values = true)]
    pub const_range: Option<ConstRange>,
    /// Range of initial depths 'LO,HI'.
    #[arg(long, allow_hyphen_values = true)]
    pub init_depth: Option<DepthRange>,
    /// 'half and half' (or half-and-half), grow or full.
    #[arg(long)]
    pub init_method: Option<InitMethod>,
    /// Functions, comma-separated: add,sub,mul,div,sqrt,log,abs,neg,inv,max,min,sin,cos,tan.
    #[arg(long, value_delimiter = ',')]
    pub function_set: Option<Vec<Function>>,
    /// 'mean absolute error' (or mae), mse, rmse, pearson or spearman.
    #[arg(long)]
    pub metric: Option<Metric>,
    /// A number, or 'auto'.
    #[arg(long, allow_hyphen_values = true)]
    pub parsimony_coefficient: Option<Parsimony>,
    /// Probability of crossover.
    #[arg(long, allow_hyphen_values = true)]
    pub p_crossover: Option<f64>,
    /// Probability of subtree mutation.
    #[arg(long, allow_hyphen_values = true)]
    pub p_subtree_mutation: Option<f64>,
    /// Probability of hoist mutation.
    #[arg(long, allow_hyphen_values = true)]
    pub p_hoist_mutation: Option<f64>,
    /// Probability of point mutation.
    #[arg(long, allow_hyphen_values = true)]
    pub p_point_mutation: Option<f64>,
    /// Probability that point mutation replaces a node.
    #[arg(long, allow_hyphen_values = true)]
    pub p_point_replace: Option<f64>,
    /// Fraction of rows each program is scored on (0 < max_samples <= 1).
    #[arg(long, allow_hyphen_values = true)]
    pub max_samples: Option<f64>,
    /// Names for the features in programs (default: the feature columns' names).
    #[arg(long, value_delimiter = ',')]
    pub feature_names: Option<Vec<String>>,
    /// Seed; the same seed gives the same program for any thread count (default: from the clock,
    /// recorded in the output).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<u64>("random_state"))]
    pub random_state: Option<u64>,
    /// Threads (-1: every core; default: RAYON_NUM_THREADS, else every core).
    #[arg(long, allow_hyphen_values = true, value_parser = n_jobs)]
    pub n_jobs: Option<i64>,
    /// 0: quiet; 1: gplearn's per-generation table on stderr.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<u32>("verbose"))]
    pub verbose: Option<u32>,
    /// Beyond gplearn: optimize constants (Levenberg-Marquardt) of offspring and of the front.
    #[arg(long)]
    pub optimize_constants: bool,
    /// With --optimize-constants: probability that an offspring's constants are optimized.
    #[arg(long, allow_hyphen_values = true)]
    pub optimize_probability: Option<f64>,
    /// With --optimize-constants: Levenberg-Marquardt iterations per offspring (five times that
    /// for the front).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("optimize_iterations"))]
    pub optimize_iterations: Option<usize>,
    /// Beyond gplearn: keep the best program of every length and write the front (error against
    /// length) as `front` in the output.
    #[arg(long)]
    pub pareto: bool,
    /// Beyond gplearn: score each program as alpha + beta f, alpha and beta by least squares in
    /// closed form; the output's program carries them.
    #[arg(long)]
    pub linear_scaling: bool,
    /// Beyond gplearn: the search scores programs on this many evenly spaced rows (the final
    /// program, its polish and its record use every row).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("batch_rows"))]
    pub batch_rows: Option<usize>,
    /// Beyond gplearn: every variable a program draws carries its own weight, tuned by the
    /// constant optimizer (Operon's weighted variables; printed as mul(w, Xi)).
    #[arg(long)]
    pub weighted_variables: bool,
    /// Beyond gplearn: an offspring longer than this is replaced by its parent (the initial
    /// population is gplearn's; linear scaling's 4 nodes are outside the limit).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("max_length"))]
    pub max_length: Option<usize>,
    /// Beyond gplearn: a time budget in seconds for the whole fit (the search, then the polish's
    /// share); a generation running when it ends is dropped. The result then depends on the
    /// machine's speed; the record says `stopped_by` and how the time was spent (`time`).
    #[arg(long, allow_hyphen_values = true, value_parser = super::number(positive_seconds))]
    pub max_time: Option<f64>,
    /// Beyond gplearn: after the last generation, tune the best programs' constants for the
    /// smallest largest residual (Lawson's reweighted least squares); the output's program is
    /// the polished one with the smallest, and its `polish` says what it did.
    #[arg(long)]
    pub polish: bool,
    /// With --polish: distinct programs of the last population polished, best first.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("polish_candidates"))]
    pub polish_candidates: Option<usize>,
    /// With --polish: reweighting rounds per program.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("polish_rounds"))]
    pub polish_rounds: Option<usize>,
    /// With --polish: Levenberg-Marquardt steps per round.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("polish_iterations"))]
    pub polish_iterations: Option<usize>,
    /// With --polish: residuals relative to the target, |f - y| / |y| (every target value
    /// nonzero).
    #[arg(long)]
    pub polish_relative: bool,
    /// Steps beyond gplearn switched on with settings chosen for error against run time
    /// (`fast`: the cheap steps and a short polish; `accurate`: everything); explicit flags still
    /// override. With --max-time and no --generations, a preset searches until the time is spent.
    #[arg(long, value_enum)]
    pub preset: Option<normfit::presets::Preset>,
}

fn positive_seconds(v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::param(
            "max_time",
            normfit::io::fmt_f64(v),
            "a finite number of seconds > 0",
        ))
    }
}

impl GpArgs {
    /// The preset given, as the library's.
    pub fn preset_given(&self) -> Option<normfit::presets::Preset> {
        self.preset
    }

    /// `base` with every given flag applied, validated.
    pub fn apply(&self, base: Params) -> Result<Params> {
        let base = Params {
            max_time: self.max_time.or(base.max_time),
            ..base
        };
        let mut p = match self.preset {
            Some(preset) => preset.apply(
                base,
                normfit::presets::Generations::given_if(self.generations.is_some()),
            ),
            None => base,
        };
        macro_rules! set {
            ($($field:ident),*) => {$(
                if let Some(v) = self.$field.clone() {
                    p.$field = v;
                }
            )*};
        }
        set!(
            population_size,
            generations,
            tournament_size,
            stopping_criteria,
            init_method,
            function_set,
            metric,
            parsimony_coefficient,
            p_crossover,
            p_subtree_mutation,
            p_hoist_mutation,
            p_point_mutation,
            p_point_replace,
            max_samples,
            verbose
        );
        if let Some(ConstRange(r)) = self.const_range {
            p.const_range = r;
        }
        if let Some(DepthRange(d)) = self.init_depth {
            p.init_depth = d;
        }
        if let Some(names) = &self.feature_names {
            p.feature_names = Some(names.clone());
        }
        if self.random_state.is_some() {
            p.random_state = self.random_state;
        }
        if self.n_jobs.is_some() {
            p.n_jobs = self.n_jobs;
        }
        // On with the flag, or already on from the preset (whose settings the flags then adjust).
        if self.optimize_constants || p.optimize_constants.is_some() {
            let d = p.optimize_constants.unwrap_or_default();
            p.optimize_constants = Some(ConstOpt {
                probability: self.optimize_probability.unwrap_or(d.probability),
                iterations: self.optimize_iterations.unwrap_or(d.iterations),
            });
        } else if self.optimize_probability.is_some() || self.optimize_iterations.is_some() {
            return Err(Error::param(
                "optimize_probability / optimize_iterations",
                "given without --optimize-constants",
                "only with --optimize-constants",
            ));
        }
        if self.polish || p.polish.is_some() {
            let d = p.polish.unwrap_or_default();
            p.polish = Some(Polish {
                candidates: self.polish_candidates.unwrap_or(d.candidates),
                rounds: self.polish_rounds.unwrap_or(d.rounds),
                iterations: self.polish_iterations.unwrap_or(d.iterations),
                relative: self.polish_relative || d.relative,
            });
        } else if self.polish_relative
            || self.polish_candidates.is_some()
            || self.polish_rounds.is_some()
            || self.polish_iterations.is_some()
        {
            return Err(Error::param(
                "polish_candidates / polish_rounds / polish_iterations / polish_relative",
                "given without --polish",
                "only with --polish",
            ));
        }
        if self.pareto {
            p.pareto = true;
        }
        if self.linear_scaling {
            p.linear_scaling = true;
        }
        if self.weighted_variables {
            p.weighted_variables = true;
        }
        if self.batch_rows.is_some() {
            p.batch_rows = self.batch_rows;
        }
        if self.max_length.is_some() {
            p.max_length = self.max_length;
        }
        if self.max_time.is_some() {
            p.max_time = self.max_time;
        }
        p.validate()?;
        Ok(p)
    }
}

fn n_jobs(s: &str) -> std::result::Result<i64, String> {
    s.trim().parse::<i64>().map_err(|_| {
        Error::param(
            "n_jobs",
            normfit::io::short(s),
            "-1 (every core) or a count 1 ..= 4096",
        )
        .to_string()
    })
}

/// `fit`'s base parameters: gplearn's defaults, with the per-generation table on (the CLI's
/// one difference: `verbose` 1).
pub fn fit_base() -> Params {
    Params {
        verbose: 1,
        ..Params::default()
    }
}

/// `--domain NAME=LO:HI,...` (parsed and checked for finite bounds by the library).
pub fn domain_spec(s: &str) -> std::result::Result<DomainSpec, String> {
    s.parse().map_err(|e: Error| e.to_string())
}

/// The help text of a subcommand with the defaults of its parameter flags appended, taken from
/// `base` (so they are written nowhere else).
pub fn with_defaults(cmd: clap::Command, base: &Params) -> clap::Command {
    let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(base) else {
        return cmd;
    };
    let mut shown: Vec<(String, String)> = fields
        .into_iter()
        .filter_map(|(k, v)| {
            let text = match v {
                serde_json::Value::Null if k == "const_range" => "none".to_string(),
                serde_json::Value::Null => return None,
                serde_json::Value::String(s) => s,
                serde_json::Value::Array(a) => a
                    .iter()
                    .map(|x| x.as_str().map_or(x.to_string(), str::to_string))
                    .collect::<Vec<_>>()
                    .join(","),
                other => other.to_string(),
            };
            Some((k, text))
        })
        .collect();
    let o = ConstOpt::default();
    shown.push(("optimize_probability".into(), o.probability.to_string()));
    shown.push(("optimize_iterations".into(), o.iterations.to_string()));
    let d = Polish::default();
    shown.push(("polish_candidates".into(), d.candidates.to_string()));
    shown.push(("polish_rounds".into(), d.rounds.to_string()));
    shown.push(("polish_iterations".into(), d.iterations.to_string()));
    let mut cmd = cmd;
    for (id, text) in shown {
        if cmd.get_arguments().any(|a| a.get_id() == id.as_str()) {
            cmd = cmd.mut_arg(id, |a| {
                let help = a.get_help().map(|h| h.to_string()).unwrap_or_default();
                a.help(format!("{help} [default: {text}]"))
            });
        }
    }
    cmd
}
