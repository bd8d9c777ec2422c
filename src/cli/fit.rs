//! `normfit fit --data FILE.csv [--features n,k,Q] [--target coef] --out FILE.json [gplearn flags]`

use super::gpargs::{DataArgs, json_num};
use normfit::gp::fitness::r2_score;
use normfit::gp::{
    Columns, Function, Hooks, InitMethod, Metric, Params, Parsimony, SymbolicRegressor,
};
use normfit::{Error, Result};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Output JSON with the fitted program, its fitness, R^2, settings and per-generation log.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    gp: GpArgs,
}

/// gplearn's SymbolicRegressor parameters, with gplearn's defaults.
#[derive(Debug, Clone, clap::Args)]
pub struct GpArgs {
    /// Programs per generation.
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true)]
    pub population_size: usize,
    /// Generations to evolve.
    #[arg(long, default_value_t = 20, allow_hyphen_values = true)]
    pub generations: usize,
    /// Contenders per tournament.
    #[arg(long, default_value_t = 20, allow_hyphen_values = true)]
    pub tournament_size: usize,
    /// Stop once the best raw fitness is this good.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub stopping_criteria: f64,
    /// Range of random constants 'LO,HI', or 'none'.
    #[arg(long, default_value = "-1,1", allow_hyphen_values = true)]
    pub const_range: String,
    /// Range of initial depths 'LO,HI'.
    #[arg(long, default_value = "2,6")]
    pub init_depth: String,
    /// 'half and half' (or half-and-half), grow or full.
    #[arg(long, default_value = "half and half")]
    pub init_method: String,
    /// Functions, comma-separated: add,sub,mul,div,sqrt,log,abs,neg,inv,max,min,sin,cos,tan.
    #[arg(long, default_value = "add,sub,mul,div")]
    pub function_set: String,
    /// 'mean absolute error' (or mae), mse, rmse, pearson or spearman.
    #[arg(long, default_value = "mean absolute error")]
    pub metric: String,
    /// A number, or 'auto'.
    #[arg(long, default_value = "0.001", allow_hyphen_values = true)]
    pub parsimony_coefficient: String,
    /// Probability of crossover.
    #[arg(long, default_value_t = 0.9, allow_hyphen_values = true)]
    pub p_crossover: f64,
    /// Probability of subtree mutation.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub p_subtree_mutation: f64,
    /// Probability of hoist mutation.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub p_hoist_mutation: f64,
    /// Probability of point mutation.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub p_point_mutation: f64,
    /// Probability that point mutation replaces a node.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub p_point_replace: f64,
    /// Fraction of rows each program is scored on (0 < max_samples <= 1).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub max_samples: f64,
    /// Names for the features in printed programs (default: the feature columns' names).
    #[arg(long, value_delimiter = ',')]
    pub feature_names: Option<Vec<String>>,
    /// Seed; the same seed gives the same program for any thread count (default: from the clock,
    /// recorded in the output).
    #[arg(long, allow_hyphen_values = true)]
    pub random_state: Option<u64>,
    /// Threads (-1: every core; default: RAYON_NUM_THREADS, else every core).
    #[arg(long, allow_hyphen_values = true)]
    pub n_jobs: Option<i64>,
    /// 0: quiet; 1: gplearn's per-generation table on stderr (the CLI's default).
    #[arg(long, default_value_t = 1)]
    pub verbose: u32,
    /// A column of sample weights (excluded from the default features).
    #[arg(long)]
    pub sample_weight: Option<String>,
    /// Beyond gplearn: optimize constants (Levenberg-Marquardt) of offspring and of the front.
    #[arg(long)]
    pub optimize_constants: bool,
    /// Probability that an offspring's constants are optimized.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    pub optimize_probability: f64,
    /// Levenberg-Marquardt iterations per offspring (five times that for the front).
    #[arg(long, default_value_t = 10)]
    pub optimize_iterations: usize,
    /// Beyond gplearn: keep the best program of every length and write the front (error against
    /// length) as `front` in the output.
    #[arg(long)]
    pub pareto: bool,
    /// With --pareto: the output's program is the front's best of at most this length.
    #[arg(long)]
    pub pareto_max_length: Option<usize>,
    /// The domain to record instead of the data's bounding box, e.g. 'n=1:1000,k=1:5,Q=0.1:0.9'
    /// (each range must contain the data's; random samples never reach the ends exactly).
    #[arg(long)]
    pub domain: Option<String>,
}

fn pair<T: std::str::FromStr>(name: &str, text: &str, allowed: &str) -> Result<(T, T)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse(), b.parse()) {
            (Ok(a), Ok(b)) => Ok((a, b)),
            _ => Err(Error::param(name, text, allowed)),
        },
        _ => Err(Error::param(name, text, allowed)),
    }
}

impl GpArgs {
    /// The engine's parameters.
    pub fn params(&self, feature_names: Vec<String>) -> Result<Params> {
        let const_range = if self.const_range.trim() == "none" {
            None
        } else {
            Some(pair(
                "const_range",
                &self.const_range,
                "'LO,HI' with LO <= HI, or none",
            )?)
        };
        let init_depth = pair("init_depth", &self.init_depth, "'LO,HI' with 0 <= LO <= HI")?;
        let init_method = match self.init_method.trim() {
            "half and half" | "half-and-half" => InitMethod::HalfAndHalf,
            "grow" => InitMethod::Grow,
            "full" => InitMethod::Full,
            other => {
                return Err(Error::param(
                    "init_method",
                    other,
                    "'half and half', grow or full",
                ));
            }
        };
        let function_set = self
            .function_set
            .split(',')
            .map(|f| Function::from_name(f.trim()))
            .collect::<Result<Vec<_>>>()?;
        let parsimony = match self.parsimony_coefficient.trim() {
            "auto" => Parsimony::Auto,
            t => Parsimony::Fixed(t.parse().map_err(|_| {
                Error::param("parsimony_coefficient", t, "a finite number or auto")
            })?),
        };
        let p = Params {
            population_size: self.population_size,
            generations: self.generations,
            tournament_size: self.tournament_size,
            stopping_criteria: self.stopping_criteria,
            const_range,
            init_depth,
            init_method,
            function_set,
            metric: Metric::from_name(self.metric.trim())?,
            parsimony_coefficient: parsimony,
            p_crossover: self.p_crossover,
            p_subtree_mutation: self.p_subtree_mutation,
            p_hoist_mutation: self.p_hoist_mutation,
            p_point_mutation: self.p_point_mutation,
            p_point_replace: self.p_point_replace,
            max_samples: self.max_samples,
            feature_names: Some(self.feature_names.clone().unwrap_or(feature_names)),
            warm_start: false,
            n_jobs: self.n_jobs,
            verbose: self.verbose,
            random_state: self.random_state,
            optimize_constants: self.optimize_constants.then_some(normfit::gp::ConstOpt {
                probability: self.optimize_probability,
                iterations: self.optimize_iterations,
            }),
            pareto: self.pareto || self.pareto_max_length.is_some(),
        };
        p.validate()?;
        Ok(p)
    }
}

/// Loads the data, runs the fit and returns the fit JSON (shared with `reproduce` and `sweep`).
pub fn fit_json(
    data: &DataArgs,
    gp: &GpArgs,
    stop: Option<&AtomicBool>,
) -> Result<serde_json::Value> {
    let (table, mut sel) = data.load()?;
    let weight_col = match &gp.sample_weight {
        Some(c) => {
            let j = table.index(c)?;
            sel.features.retain(|&f| f != j);
            Some(j)
        }
        None => None,
    };
    let target = sel
        .target
        .ok_or_else(|| Error::param("target", "none", "a column to fit"))?;
    let mut check: Vec<usize> = sel.features.clone();
    check.push(target);
    check.extend(weight_col);
    table.require_finite(&check)?;
    let names = table.feature_names(&sel);
    let params = gp.params(names.clone())?;
    let cols = table.feature_columns(&sel);
    let x = Columns::new(&cols, table.n_rows());
    let y = &table.columns[target];
    let w = weight_col.map(|j| table.columns[j].as_slice());
    let mut reg = SymbolicRegressor::new(params.clone());
    reg.fit_with(
        x,
        y,
        w,
        Hooks {
            stop,
            on_generation: None,
        },
    )?;
    let mut best = reg.program()?.clone();
    if let Some(max_len) = gp.pareto_max_length {
        let pick = reg
            .front()
            .iter()
            .rfind(|e| e.program.len() <= max_len)
            .ok_or_else(|| {
                Error::param("pareto_max_length", max_len, "a length the front reaches")
            })?;
        best = normfit::gp::regressor::Individual {
            program: pick.program.clone(),
            raw_fitness: pick.raw_fitness,
            oob_fitness: None,
            fitness: pick.raw_fitness,
        };
    }
    let pred = normfit::gp::Evaluator::new().eval(&best.program, x);
    let fnames = params.feature_names.as_deref();
    // The training ranges of the features and of the material parameters n, k, Q (which a fit
    // over derived features still takes as inputs).
    let mut domain = serde_json::Map::new();
    let mut named: Vec<&String> = names.iter().collect();
    named.extend(
        table
            .names
            .iter()
            .filter(|c| ["n", "k", "Q"].contains(&c.as_str())),
    );
    for name in named {
        let c = &table.columns[table.index(name)?];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        domain.insert(name.clone(), serde_json::json!([lo, hi]));
    }
    if let Some(spec) = &gp.domain {
        for part in spec.split(',') {
            let bad = || Error::param("domain", part, "NAME=LO:HI with LO <= HI, e.g. k=1:5");
            let (name, range) = part.trim().split_once('=').ok_or_else(bad)?;
            let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
            let (lo, hi): (f64, f64) = (
                lo.parse().map_err(|_| bad())?,
                hi.parse().map_err(|_| bad())?,
            );
            let data = domain
                .get(name)
                .and_then(|v| Some((v[0].as_f64()?, v[1].as_f64()?)))
                .ok_or_else(|| Error::param("domain", name, "a feature or n, k, Q of the data"))?;
            if !(lo <= data.0 && hi >= data.1) {
                return Err(Error::param(
                    "domain",
                    part,
                    &format!("a range that contains the data's [{}, {}]", data.0, data.1),
                ));
            }
            domain.insert(name.to_string(), serde_json::json!([lo, hi]));
        }
    }
    let n_minus_k_min = match (table.index("n"), table.index("k")) {
        (Ok(i), Ok(j)) => Some(
            table.columns[i]
                .iter()
                .zip(&table.columns[j])
                .map(|(n, k)| n - k)
                .fold(f64::INFINITY, f64::min),
        ),
        _ => None,
    };
    let log: Vec<serde_json::Value> = reg.log().iter().map(|l| l.to_json()).collect();
    let interrupted = stop.is_some_and(|s| s.load(Ordering::SeqCst));
    Ok(serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "engine": "normfit",
        "data": data.data.display().to_string(),
        "features": names,
        "target": table.names[target],
        "sample_weight": gp.sample_weight,
        "n_rows": table.n_rows(),
        "domain": domain,
        "n_minus_k_min": n_minus_k_min,
        "settings": params.to_json(),
        "random_state": reg.seed(),
        "program": best.program.to_gplearn(fnames),
        "program_x": best.program.to_gplearn(None),
        "infix": best.program.to_infix(fnames),
        "raw_fitness": json_num(best.raw_fitness),
        "oob_fitness": best.oob_fitness.map(json_num),
        "r2": json_num(r2_score(y, &pred, None)),
        "length": best.program.len(),
        "depth": best.program.depth(),
        "generations_run": reg.log().len(),
        "interrupted": interrupted,
        "log": log,
        "wall_s": reg.wall_s(),
        "threads": reg.threads(),
        "front": params.pareto.then(|| reg.front().iter().map(|e| serde_json::json!({
            "length": e.program.len(),
            "raw_fitness": json_num(e.raw_fitness),
            "r2": json_num(e.r2),
            "program": e.program.to_gplearn(fnames),
        })).collect::<Vec<_>>()),
    }))
}

pub fn run(a: Args) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // A second Ctrl-C exits at once.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("normfit: interrupted: stopping after this generation (Ctrl-C again to abort)");
    });
    let json = fit_json(&a.data, &a.gp, Some(&stop))?;
    let text = serde_json::to_string_pretty(&json).expect("JSON") + "\n";
    normfit::io::write_atomic(&a.out, text.as_bytes())?;
    eprintln!(
        "normfit: {} -> {} (raw fitness {}, R^2 {}, {:.2} s)",
        json["program"].as_str().unwrap_or(""),
        a.out.display(),
        json["raw_fitness"],
        json["r2"],
        json["wall_s"].as_f64().unwrap_or(0.0)
    );
    Ok(())
}
