//! `normfit._core`: the Rust side of the Python package. Arrays come in through the buffer
//! protocol (one copy, no per-row Python work) and go out as bytes that numpy reads in place;
//! the GIL is released while the engine runs, and Ctrl-C stops a fit within its current step (keeping the best so far).
//! The estimator itself (scikit-learn's interface, gplearn's names) is `normfit/_estimator.py`;
//! its parameters are [`normfit::gp::Params`], the one parameter list, as JSON.

mod custom;
mod wording;
use normfit::dataset::Dataset;
use normfit::gp::regressor::{Hooks, SymbolicRegressor};
use normfit::gp::{Columns, Evaluator, Params, Problem, Program};
use normfit::record::{Fit, FitRecord, RecordOptions};
use pyo3::buffer::PyBuffer;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// A normfit error as Python's ValueError, in gplearn's words where gplearn has them.
fn value_error(e: impl Into<normfit::Error>) -> PyErr {
    let e: normfit::Error = e.into();
    PyValueError::new_err(wording::gplearn_wording(&e).unwrap_or_else(|| e.to_string()))
}

/// The f64 values of a buffer (a C-contiguous float64 numpy array).
fn floats(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let buf = PyBuffer::<f64>::get(obj)?;
    buf.to_vec(obj.py())
}

fn bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let raw: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
    PyBytes::new(py, &raw)
}

/// The training data as Python passes it: `(X row-major, n_rows, n_features, y, w or None)`,
/// each array a buffer of f64.
#[derive(FromPyObject)]
struct Training<'py>(
    Bound<'py, PyAny>,
    usize,
    usize,
    Bound<'py, PyAny>,
    Option<Bound<'py, PyAny>>,
);

/// Training data read: the feature columns, the target and the weights.
struct Read {
    cols: Vec<Vec<f64>>,
    n_rows: usize,
    y: Vec<f64>,
    w: Option<Vec<f64>>,
}

impl Training<'_> {
    fn read(&self) -> PyResult<Read> {
        let Training(x, n_rows, n_features, y, w) = self;
        Ok(Read {
            cols: columns(&floats(x)?, *n_rows, *n_features)?,
            n_rows: *n_rows,
            y: floats(y)?,
            w: w.as_ref().map(floats).transpose()?,
        })
    }
}

/// Row-major `n_rows x n_cols` values as columns.
fn columns(x: &[f64], n_rows: usize, n_cols: usize) -> PyResult<Vec<Vec<f64>>> {
    if n_rows.checked_mul(n_cols) != Some(x.len()) {
        return Err(PyValueError::new_err(format!(
            "X holds {} values, not {n_rows} x {n_cols}",
            x.len()
        )));
    }
    Ok((0..n_cols)
        .map(|j| (0..n_rows).map(|i| x[i * n_cols + j]).collect())
        .collect())
}

/// The parameters from their JSON (gplearn's names; a missing key takes normfit's default).
/// The named values are parsed first, so that a bad name gets gplearn's words.
fn params(settings: &str) -> PyResult<Params> {
    use std::str::FromStr;
    let v: serde_json::Value = serde_json::from_str(settings)
        .map_err(|e| PyValueError::new_err(format!("invalid parameters: {e}")))?;
    if let Some(m) = v.get("metric").and_then(|m| m.as_str()) {
        normfit::gp::Metric::from_str(m).map_err(value_error)?;
    }
    if let Some(m) = v.get("init_method").and_then(|m| m.as_str()) {
        normfit::gp::InitMethod::from_str(m).map_err(value_error)?;
    }
    if let Some(fs) = v.get("function_set").and_then(|f| f.as_array()) {
        for f in fs {
            let name = f.as_str().ok_or_else(|| {
                PyValueError::new_err(format!("invalid type {f} found in `function_set`."))
            })?;
            normfit::gp::Function::from_str(name).map_err(value_error)?;
        }
    }
    wording::from_json(settings).map_err(value_error)
}

/// normfit's defaults of gplearn's parameters (and its own), as JSON.
#[pyfunction]
fn defaults() -> PyResult<String> {
    serde_json::to_string(&Params::default()).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Checks parameters as `fit` would (ValueError otherwise).
#[pyfunction]
fn check_params(settings: &str) -> PyResult<()> {
    params(settings).map(|_| ())
}

/// `base` (the parameters' JSON) with the preset `name` applied; `generations_given`: whether
/// the caller chose the number of generations (otherwise a preset with `max_time` searches
/// until the time is spent).
#[pyfunction]
fn preset(name: &str, base: &str, generations_given: bool) -> PyResult<String> {
    let p = params(base)?;
    let pr = normfit::presets::Preset::from_name(name).map_err(value_error)?;
    serde_json::to_string(&pr.apply(
        p,
        normfit::presets::Generations::given_if(generations_given),
    ))
    .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// float64 values of a Python object (a numpy array after `ascontiguousarray`).
fn values_of(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (obj, "float64"))?;
    let raw = arr.call_method0("tobytes")?;
    let b = raw.cast::<PyBytes>()?.as_bytes();
    Ok(b.chunks_exact(8)
        .map(|c| f64::from_ne_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect())
}

/// A numpy float64 array holding `v`.
fn array_of<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    np.call_method1("frombuffer", (bytes(py, v), "float64"))
}

/// Registers the Python callable `function` (numpy arrays in, one array out) as a new engine
/// function `name` of `arity` (gplearn's `make_function`), evaluated over blocks of rows with
/// the GIL held; returns its id, which the estimator passes to every call that parses its
/// programs (`custom`).
#[pyfunction]
fn register_function(name: &str, arity: usize, function: Py<PyAny>) -> PyResult<u16> {
    custom::register(name, arity, function)
}

/// Registers the Python callable `function(y, y_pred, sample_weight) -> number` as the metric
/// `name` (gplearn's `make_fitness`).
#[pyfunction]
fn register_metric(name: &str, greater_is_better: bool, function: Py<PyAny>) -> PyResult<()> {
    let call: normfit::gp::fitness::MetricCall =
        std::sync::Arc::new(move |y: &[f64], p: &[f64], w: &[f64]| {
            Python::attach(|py| -> PyResult<f64> {
                let r = function.bind(py).call1((
                    array_of(py, y)?,
                    array_of(py, p)?,
                    array_of(py, w)?,
                ))?;
                r.extract::<f64>()
            })
            .unwrap_or(f64::NAN)
        });
    normfit::gp::fitness::register_metric(name, greater_is_better, call)
        .map(|_| ())
        .map_err(value_error)
}

/// The nodes of a program (gplearn syntax over `X0, X1, ...`), as gplearn's `_Program.program`
/// lists them: `("f", name, arity)`, `("x", index)`, `("c", value)`.
#[pyfunction]
fn nodes(program: &str, functions: Vec<u16>) -> PyResult<Vec<(String, String, f64)>> {
    let p = parse(program, &functions)?;
    Ok(p.nodes()
        .iter()
        .map(|n| match *n {
            normfit::gp::Node::Func(f) => ("f".into(), f.name().into(), f.arity() as f64),
            normfit::gp::Node::Feature(j) => ("x".into(), String::new(), f64::from(j)),
            normfit::gp::Node::Const(c) => ("c".into(), String::new(), c),
            normfit::gp::Node::Weighted(j, w) => ("w".into(), j.to_string(), w),
        })
        .collect())
}

/// `program` (gplearn syntax over `X0, X1, ...`) parsed with the estimator's own functions
/// `functions` in scope.
fn parse(program: &str, functions: &[u16]) -> PyResult<Program> {
    normfit::gp::functions::with_functions(&custom::scope(functions), || {
        Program::parse(program, None)
    })
    .map_err(value_error)
}

/// A regressor with its evolved state (kept for warm starts).
#[pyclass]
struct Engine {
    reg: Option<SymbolicRegressor>,
    n_features: usize,
}

#[pymethods]
impl Engine {
    #[new]
    fn new() -> Engine {
        Engine {
            reg: None,
            n_features: 0,
        }
    }

    /// Fits on row-major `x` (`n_rows x n_features`), `y` and optional weights, with the
    /// parameters `settings`; a warm start continues the previous fit. Returns whether Ctrl-C
    /// stopped it (the caller raises KeyboardInterrupt after keeping the result).
    fn fit(
        &mut self,
        py: Python<'_>,
        data: Training<'_>,
        settings: &str,
        functions: Vec<u16>,
    ) -> PyResult<bool> {
        let p = normfit::gp::functions::with_functions(&custom::scope(&functions), || {
            params(settings)
        })?;
        let n_features = data.2;
        let Read { cols, n_rows, y, w } = data.read()?;
        // The CLI's refusal of a target whose variance overflows (R^2 means nothing there).
        normfit::record::check_target_scale(&y, "y").map_err(value_error)?;
        let mut reg = match self.reg.take() {
            Some(mut r) if p.warm_start && self.n_features == n_features => {
                r.params = p;
                r
            }
            _ => SymbolicRegressor::new(p),
        };
        let stop = AtomicBool::new(false);
        let _ = custom::take_failure(&functions);
        let result = py.detach(|| {
            std::thread::scope(|s| {
                let job = s.spawn(|| -> normfit::Result<()> {
                    let cols = Columns::new(&cols, n_rows)?;
                    let problem = Problem::new(cols, &y, w.as_deref())?;
                    let hooks = Hooks {
                        stop: Some(&stop),
                        ..Hooks::default()
                    };
                    Ok(reg.fit_problem(&problem, hooks)?)
                });
                // Signals are handled on this (the main) thread: look every 50 ms.
                let mut interrupted = false;
                while !job.is_finished() {
                    std::thread::sleep(std::time::Duration::from_millis(50));
                    if !interrupted && Python::attach(|py| py.check_signals()).is_err() {
                        stop.store(true, Ordering::SeqCst);
                        interrupted = true;
                    }
                    // A function made in Python raised: stop; its exception is raised below.
                    if custom::failed(&functions) {
                        stop.store(true, Ordering::SeqCst);
                    }
                }
                let r = job
                    .join()
                    .unwrap_or_else(|_| Err(normfit::Error::data("fit", "the fit thread failed")));
                r.map(|()| interrupted)
            })
        });
        if let Some(e) = custom::take_failure(&functions) {
            return Err(e);
        }
        match result {
            Ok(interrupted) => {
                self.reg = Some(reg);
                self.n_features = n_features;
                Ok(interrupted)
            }
            Err(e) => Err(value_error(e)),
        }
    }

    /// The result as JSON: the program (feature names `X0, X1, ...`, and in the feature
    /// names), its length, depth, fitnesses, and gplearn's `run_details_` lists.
    fn result(&self) -> PyResult<String> {
        let reg = self
            .reg
            .as_ref()
            .ok_or_else(|| PyValueError::new_err("not fitted"))?;
        let best = reg.program().map_err(value_error)?;
        let program = best.scaled_program();
        let names = reg.params.feature_names.as_deref();
        let log = reg.log();
        let lineage = |l: &Option<normfit::gp::variation::Lineage>| -> serde_json::Value {
            use normfit::gp::variation::Lineage as L;
            let range = |(a, b): (usize, usize)| (a..b).collect::<Vec<_>>();
            match l {
                None => serde_json::Value::Null,
                Some(L::Crossover {
                    parent,
                    removed,
                    donor,
                    donated,
                }) => serde_json::json!({
                    "method": "Crossover", "parent_idx": parent, "parent_nodes": range(*removed),
                    "donor_idx": donor, "donor_nodes": donated,
                }),
                Some(L::SubtreeMutation { parent, removed }) => serde_json::json!({
                    "method": "Subtree Mutation", "parent_idx": parent,
                    "parent_nodes": range(*removed),
                }),
                Some(L::HoistMutation { parent, removed }) => serde_json::json!({
                    "method": "Hoist Mutation", "parent_idx": parent, "parent_nodes": removed,
                }),
                Some(L::PointMutation { parent, mutated }) => serde_json::json!({
                    "method": "Point Mutation", "parent_idx": parent, "parent_nodes": mutated,
                }),
                Some(L::Reproduction { parent }) => serde_json::json!({
                    "method": "Reproduction", "parent_idx": parent, "parent_nodes": [],
                }),
            }
        };
        let population: Vec<serde_json::Value> = reg
            .population()
            .iter()
            .map(|ind| {
                let p = ind.scaled_program();
                serde_json::json!({
                    "program": p.to_gplearn(None), "program_named": p.to_gplearn(names),
                    "length": p.len(), "depth": p.depth(), "raw_fitness": ind.raw_fitness,
                    "fitness": ind.fitness, "oob_fitness": ind.oob_fitness,
                    "parents": lineage(&ind.lineage),
                })
            })
            .collect();
        // The Pareto front (nsga2 or pareto), and which member is the fitted program.
        let front: Vec<serde_json::Value> = reg
            .front()
            .iter()
            .map(|e| {
                serde_json::json!({
                    "program": e.program.to_gplearn(None), "program_named": e.program.to_gplearn(names),
                    "length": e.program.len(), "ops": e.ops, "raw_fitness": e.raw_fitness,
                    "r2": e.r2, "max_residual": e.max_residual,
                })
            })
            .collect();
        let chosen = reg
            .params
            .nsga2
            .then(|| {
                reg.front()
                    .iter()
                    .position(|e| e.program.plain() == program)
            })
            .flatten();
        let v = serde_json::json!({
            "front": front,
            "chosen": chosen,
            "population": population,
            "parents": lineage(&best.lineage),
            "program": program.to_gplearn(None),
            "program_named": program.to_gplearn(names),
            "length": program.len(),
            "depth": program.depth(),
            "raw_fitness": best.raw_fitness,
            "fitness": best.fitness,
            "oob_fitness": best.oob_fitness,
            "random_state": reg.seed(),
            "run_details": {
                "generation": log.iter().map(|l| l.generation).collect::<Vec<_>>(),
                "average_length": log.iter().map(|l| l.avg_length).collect::<Vec<_>>(),
                "average_fitness": log.iter().map(|l| l.avg_fitness).collect::<Vec<_>>(),
                "best_length": log.iter().map(|l| l.best_length).collect::<Vec<_>>(),
                "best_fitness": log.iter().map(|l| l.best_fitness).collect::<Vec<_>>(),
                "best_oob_fitness": log.iter().map(|l| l.best_oob_fitness.unwrap_or(f64::NAN)).collect::<Vec<_>>(),
                "generation_time": log.iter().map(|l| l.generation_time).collect::<Vec<_>>(),
            },
        });
        serde_json::to_string(&v).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes the fit record to `path` with its training data beside it (`data_path`, a CSV
    /// with the feature columns, the target and the weights), so that the CLI's `report`,
    /// `codegen`, `score` and `coef --fit` take it.
    fn save(
        &self,
        data: Training<'_>,
        columns_: Vec<String>,
        target: &str,
        path: &str,
        data_path: &str,
    ) -> PyResult<()> {
        let reg = self
            .reg
            .as_ref()
            .ok_or_else(|| PyValueError::new_err("not fitted"))?;
        if data.2 != columns_.len() {
            return Err(PyValueError::new_err(format!(
                "{} feature names for {} features",
                columns_.len(),
                data.2
            )));
        }
        let Read { cols, n_rows, y, w } = data.read()?;
        // The CLI's refusal of a target whose variance overflows (R^2 means nothing there).
        normfit::record::check_target_scale(&y, "y").map_err(value_error)?;
        normfit::gp::program::check_feature_names(&columns_, "feature_names")
            .map_err(value_error)?;
        let mut header: Vec<&str> = columns_.iter().map(String::as_str).collect();
        header.push(target);
        if w.is_some() {
            header.push("sample_weight");
        }
        let rows: Vec<Vec<String>> = (0..n_rows)
            .map(|i| {
                let mut r: Vec<String> = cols.iter().map(|c| normfit::io::fmt_f64(c[i])).collect();
                r.push(normfit::io::fmt_f64(y[i]));
                if let Some(w) = &w {
                    r.push(normfit::io::fmt_f64(w[i]));
                }
                r
            })
            .collect();
        let text = normfit::io::csv_text(&header, &rows).map_err(value_error)?;
        normfit::io::write_atomic(Path::new(data_path), text.as_bytes()).map_err(value_error)?;
        let src = Dataset::open(
            Path::new(data_path),
            Some(&columns_),
            Some(target),
            w.as_ref().map(|_| "sample_weight"),
        )
        .map_err(value_error)?;
        let rec =
            FitRecord::from_regressor(reg, &src, &RecordOptions::default()).map_err(value_error)?;
        rec.save(Path::new(path)).map_err(value_error)
    }
}

/// Predictions of `program` (gplearn syntax over `X0, X1, ...`) on row-major `x`, as float64
/// bytes.
#[pyfunction]
fn execute<'py>(
    py: Python<'py>,
    program: &str,
    n_features: usize,
    x: &Bound<'py, PyAny>,
    n_rows: usize,
    functions: Vec<u16>,
) -> PyResult<Bound<'py, PyBytes>> {
    let p = parse(program, &functions)?;
    normfit::gp::regressor::check_features(&p, n_features).map_err(value_error)?;
    let cols = columns(&floats(x)?, n_rows, n_features)?;
    let _ = custom::take_failure(&functions);
    let out = py.detach(|| -> normfit::Result<Vec<f64>> {
        let x = Columns::new(&cols, n_rows)?;
        Ok(Evaluator::new().eval(&p, x))
    });
    if let Some(e) = custom::take_failure(&functions) {
        return Err(e);
    }
    Ok(bytes(py, &out.map_err(value_error)?))
}

/// `coef(n, k, Q)` at each point of three equally long float64 buffers, as float64 bytes.
#[pyfunction]
fn coef<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
    k: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyBytes>> {
    let (n, k, q) = (floats(n)?, floats(k)?, floats(q)?);
    if n.len() != k.len() || n.len() != q.len() {
        return Err(PyValueError::new_err("n, k and Q must have one length"));
    }
    let out = py.detach(|| -> normfit::Result<Vec<f64>> {
        (0..n.len())
            .map(|i| normfit::integral::coef(n[i], k[i], q[i]).map(|c| c.coef))
            .collect()
    });
    Ok(bytes(py, &out.map_err(value_error)?))
}

/// The paper's training grid of `range` (`low` or `high`): `(n, k, Q, coef)` as float64 bytes.
#[pyfunction]
fn grid<'py>(py: Python<'py>, range: &str) -> PyResult<Vec<Bound<'py, PyBytes>>> {
    let r = match range {
        "low" => normfit::grid::Range::Low,
        "high" => normfit::grid::Range::High,
        other => {
            return Err(PyValueError::new_err(format!(
                "range: '{other}' is not one of 'low', 'high'"
            )));
        }
    };
    let pts = normfit::grid::Spec::paper(r).points();
    let rows = py
        .detach(|| normfit::grid::compute(&pts))
        .map_err(value_error)?;
    let col = |f: &dyn Fn(&normfit::grid::Row) -> f64| -> Vec<f64> { rows.iter().map(f).collect() };
    Ok(vec![
        bytes(py, &col(&|r| r.n)),
        bytes(py, &col(&|r| r.k)),
        bytes(py, &col(&|r| r.q)),
        bytes(py, &col(&|r| r.coef.coef)),
    ])
}

/// A fit record: its JSON (as normfit writes it) and its program over `X0, X1, ...` (what
/// `execute` takes).
#[pyfunction]
fn load(path: &str) -> PyResult<(String, String)> {
    let fit = Fit::load(Path::new(path)).map_err(value_error)?;
    let text =
        serde_json::to_string(&fit.record).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((text, fit.program.to_gplearn(None)))
}

/// The lobe's exact importance sampler (`normfit::sampling::Sampler`) for one material and use.
#[pyclass(name = "Sampler", frozen)]
struct PySampler {
    s: normfit::sampling::Sampler,
}

#[pymethods]
impl PySampler {
    #[new]
    fn new(n: f64, k: f64, q: f64, use_: &str) -> PyResult<PySampler> {
        let u = normfit::furnace::Use::from_name(use_).map_err(value_error)?;
        if u == normfit::furnace::Use::BlinnBrdf {
            return Err(PyValueError::new_err(
                "invalid use = blinn-brdf: allowed phong or microfacet (the sampling density is the paper's lobe)",
            ));
        }
        let s = normfit::sampling::Sampler::new(n, k, q, u).map_err(value_error)?;
        Ok(PySampler { s })
    }

    /// The density's normalization: the paper's exact coefficient.
    #[getter]
    fn coef(&self) -> f64 {
        self.s.coef()
    }

    /// `min(gran, pi/2)`: where the lobe ends.
    #[getter]
    fn theta_max(&self) -> f64 {
        self.s.theta_max()
    }

    /// Whether the sample is the half vector (microfacet) rather than the outgoing direction.
    #[getter]
    fn half_vector(&self) -> bool {
        self.s.half_vector()
    }

    /// `(x, y, z, pdf)`: a direction in the lobe's frame and its density per solid angle.
    fn sample(&self, u1: f64, u2: f64) -> PyResult<(f64, f64, f64, f64)> {
        let u1 = normfit::sampling::check_unit("u1", u1).map_err(value_error)?;
        let u2 = normfit::sampling::check_unit("u2", u2).map_err(value_error)?;
        let x = self.s.sample(u1, u2);
        Ok((x.dir[0], x.dir[1], x.dir[2], x.pdf))
    }

    /// Many samples: float64 bytes of `x, y, z, pdf` (four arrays) from two float64 buffers.
    fn sample_many<'py>(
        &self,
        py: Python<'py>,
        u1: &Bound<'py, PyAny>,
        u2: &Bound<'py, PyAny>,
    ) -> PyResult<Vec<Bound<'py, PyBytes>>> {
        let (u1, u2) = (floats(u1)?, floats(u2)?);
        if u1.len() != u2.len() {
            return Err(PyValueError::new_err("u1 and u2 must have one length"));
        }
        // The CLI's validation of random numbers, one value at a time (the first bad one named).
        for (name, us) in [("u1", &u1), ("u2", &u2)] {
            for &u in us.iter() {
                normfit::sampling::check_unit(name, u).map_err(value_error)?;
            }
        }
        let out: Vec<_> = py.detach(|| {
            u1.iter()
                .zip(&u2)
                .map(|(&a, &b)| self.s.sample(a, b))
                .collect()
        });
        let col = |i: usize| -> Vec<f64> {
            out.iter()
                .map(|x| if i < 3 { x.dir[i] } else { x.pdf })
                .collect()
        };
        Ok((0..4).map(|i| bytes(py, &col(i))).collect())
    }

    /// The density per solid angle at `cos_theta` (0 outside the cap).
    fn pdf(&self, cos_theta: f64) -> f64 {
        self.s.pdf(cos_theta)
    }

    /// The normalized lobe `coef F(theta)` at `cos_theta`.
    fn eval(&self, cos_theta: f64) -> f64 {
        self.s.eval(cos_theta)
    }

    /// `C(theta)`.
    fn cdf(&self, theta: f64) -> f64 {
        self.s.cdf(theta)
    }

    /// The `theta` with `C(theta) = u`.
    fn inverse_cdf(&self, u: f64) -> f64 {
        self.s.inverse_cdf(u)
    }
}

/// A fit record's coefficient at `(n, k, Q)`, inside its domain only (ValueError outside it).
#[pyfunction]
fn fit_coef(path: &str, n: f64, k: f64, q: f64) -> PyResult<f64> {
    let fit = Fit::load(Path::new(path)).map_err(value_error)?;
    fit.check_domain(n, k, q).map_err(value_error)?;
    let v = fit
        .eval(&[normfit::Material { n, k, q }])
        .map_err(value_error)?;
    v.first()
        .copied()
        .ok_or_else(|| PyValueError::new_err("no value"))
}

/// Raised by the estimator when Ctrl-C stopped a fit (after keeping its result).
#[pyfunction]
fn interrupted() -> PyErr {
    PyKeyboardInterrupt::new_err(
        "normfit: fit interrupted (the estimator keeps the best program so far)",
    )
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Engine>()?;
    m.add_class::<PySampler>()?;
    m.add_function(wrap_pyfunction!(fit_coef, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(check_params, m)?)?;
    m.add_function(wrap_pyfunction!(preset, m)?)?;
    m.add_function(wrap_pyfunction!(register_function, m)?)?;
    m.add_function(wrap_pyfunction!(register_metric, m)?)?;
    m.add_function(wrap_pyfunction!(nodes, m)?)?;
    m.add_function(wrap_pyfunction!(execute, m)?)?;
    m.add_function(wrap_pyfunction!(coef, m)?)?;
    m.add_function(wrap_pyfunction!(grid, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(interrupted, m)?)?;
    Ok(())
}
