//! What the scripts of `scripts/` write and `normfit report` reads: each script's JSON as a
//! typed value, read once ([`load`]). The keys and their JSON types are defined once, in
//! `data/script_outputs.json`: the scripts check what they write against it
//! (`scriptlib.write_json`), and a test checks that these types read and write exactly its keys.
//! Keys a type does not name are ignored (the scripts write more than the report reads).

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The JSON `script` wrote at `path`, if the file exists; a file that does not parse (or is
/// larger than a record may be) is an error naming it and the script.
pub fn load<T: DeserializeOwned>(path: &Path, script: &str) -> Result<Option<T>> {
    if !path.exists() {
        return Ok(None);
    }
    let text = crate::io::read_text(path, crate::record::MAX_RECORD_BYTES)?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| Error::data(path.display(), format!("not a {script} file: {e}")))
}

/// One engine's results on one split and noise level of `scripts/srbench.py`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SrbenchGroup {
    /// `held-out` or `tuning`.
    pub split: String,
    /// Noise on the training target (fraction of its RMS).
    pub noise: f64,
    /// The engine and budget.
    pub engine: String,
    /// The engine without its budget (one curve of the chart).
    pub family: String,
    /// Runs (problems x seeds).
    pub runs: usize,
    /// Runs with test R^2 > 0.999.
    pub solved: usize,
    /// `solved / runs`.
    pub solution_rate: f64,
    /// Median test R^2.
    pub median_test_r2: Option<f64>,
    /// Median wall time (s).
    pub median_wall: Option<f64>,
    /// Median model length.
    pub median_length: Option<f64>,
    /// Runs whose model is the formula up to a constant factor.
    pub recovered: usize,
    /// The largest wall time / `max_time` (time-limited engines).
    pub max_wall_over_budget: Option<f64>,
    /// Runs over the budget's limit (wall > max(1.05 max_time, max_time + 0.05 s)).
    pub budget_violations: usize,
}

/// `scripts/srbench.py`'s JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Srbench {
    /// Where it was read.
    #[serde(skip)]
    pub path: PathBuf,
    /// Which problems (`held-out`, `tuning`, `all`).
    pub problems: String,
    /// Seeds per problem.
    pub seeds: usize,
    /// Whether `exp` was in the function set.
    pub exp: bool,
    /// The per-engine results.
    pub summary: Vec<SrbenchGroup>,
}

impl Srbench {
    /// The Feynman results at `path`, if it exists (a file that does not parse is an error
    /// naming it).
    pub fn load(path: &Path) -> Result<Option<Srbench>> {
        let r: Option<Srbench> = load(path, "scripts/srbench.py")?;
        Ok(r.map(|r| Srbench {
            path: path.to_path_buf(),
            ..r
        }))
    }
}

/// One white-furnace render of `scripts/furnace_render.py`, as its JSON holds it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderRow {
    /// The material.
    pub n: f64,
    /// Its degree.
    pub k: f64,
    /// Its level.
    #[serde(rename = "Q")]
    pub q: f64,
    /// `phong` or `microfacet`.
    #[serde(rename = "use")]
    pub use_: String,
    /// `exact` or the fit record whose coefficient scaled the BSDF.
    pub coef: String,
    /// Pixels compared with `normfit furnace`.
    pub pixels_tested: usize,
    /// The largest |rendered - expected| / standard error over them.
    pub max_abs_z: f64,
    /// The median standard error of those pixels.
    pub median_se: f64,
    /// The centre pixel.
    pub centre: RenderCentre,
    /// Whether every check held.
    pub passed: bool,
    /// The image, relative to the JSON's folder.
    pub image: String,
    /// Image size in pixels.
    pub resolution: usize,
    /// Samples per pixel.
    pub spp: usize,
}

/// The centre pixel of a render.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderCentre {
    /// Its rendered value.
    pub value: f64,
    /// Its standard error.
    pub se: f64,
    /// `normfit furnace`'s albedo averaged over the pixel.
    pub expected: f64,
    /// Whether the albedo at normal incidence is 1 (then the value is checked against 1).
    pub albedo_one: bool,
}

/// The paper's comparison, rendered.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderComparison {
    /// The material.
    pub n: f64,
    /// Its degree.
    pub k: f64,
    /// Its level.
    #[serde(rename = "Q")]
    pub q: f64,
    /// The brightest pixel of either image.
    pub peak: f64,
    /// The largest difference between the two images.
    pub max_abs_difference: f64,
    /// The images (`blinn-phong`, `angle`, `difference`), relative to the JSON's folder.
    pub images: BTreeMap<String, String>,
}

/// `scripts/furnace_render.py`'s JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Renders {
    /// Where it was read (image paths are relative to its folder).
    #[serde(skip)]
    pub path: PathBuf,
    /// Mitsuba's variant.
    pub variant: String,
    /// Mitsuba's version.
    pub mitsuba: String,
    /// The integrator.
    pub integrator: String,
    /// Pixels whose area lies inside this incidence angle were tested.
    pub max_theta_i_deg: f64,
    /// The limit on |z|.
    pub z_limit: f64,
    /// The furnace renders.
    pub renders: Vec<RenderRow>,
    /// The paper's comparison.
    pub comparison: Option<RenderComparison>,
    /// Whether every render passed.
    pub passed: bool,
}

impl Renders {
    /// The renders' JSON at `path`, if it exists (a file that does not parse is an error
    /// naming it).
    pub fn load(path: &Path) -> Result<Option<Renders>> {
        let r: Option<Renders> = load(path, "scripts/furnace_render.py")?;
        Ok(r.map(|r| Renders {
            path: path.to_path_buf(),
            ..r
        }))
    }

    /// An image's link from a report written into `out`: relative to `out` (so it works
    /// wherever the folders are moved together), or as the JSON's folder names it where
    /// either folder cannot be resolved.
    pub fn link(&self, image: &str, out: &Path) -> String {
        let dir = self.path.parent().unwrap_or(Path::new(""));
        match (dir.canonicalize(), out.canonicalize()) {
            (Ok(a), Ok(b)) => crate::record::relative_to(&a.join(image), &b)
                .display()
                .to_string(),
            _ => dir.join(image).display().to_string(),
        }
    }
}

/// `scripts/check_gplearn.py`'s JSON, as far as the report reads it: the search comparison's
/// runs per grid and engine.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct CheckFile {
    #[serde(default)]
    pub search: CheckSearch,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct CheckSearch {
    #[serde(default)]
    pub grids: BTreeMap<String, CheckGrid>,
}

#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct CheckGrid {
    #[serde(default)]
    pub runs: BTreeMap<String, Vec<CheckRun>>,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CheckRun {
    pub wall_s: Option<f64>,
    pub r2: Option<f64>,
    pub program: Option<String>,
}

/// One finished search run of the check script.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchRun<'a> {
    /// `gplearn` or `normfit`.
    pub engine: &'static str,
    /// The grid it fitted (`grid_low`, `grid_high`).
    pub grid: &'a str,
    /// Its wall time (s).
    pub wall_s: f64,
    /// Its R^2.
    pub r2: f64,
    /// Its program, in `n, k, Q`.
    pub program: &'a str,
}

impl CheckFile {
    /// gplearn's and normfit's search runs that finished (have a wall time, an R^2 and a
    /// program), grid by grid.
    pub fn search_runs(&self) -> Vec<SearchRun<'_>> {
        let mut out = Vec::new();
        for (grid, g) in &self.search.grids {
            for engine in ["gplearn", "normfit"] {
                for r in g.runs.get(engine).into_iter().flatten() {
                    if let (Some(wall_s), Some(r2), Some(program)) = (r.wall_s, r.r2, &r.program) {
                        out.push(SearchRun {
                            engine,
                            grid,
                            wall_s,
                            r2,
                            program,
                        });
                    }
                }
            }
        }
        out
    }
}

/// `scripts/compare_engines.py`'s JSON, as far as the report reads it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EnginesFile {
    #[serde(default)]
    pub task: String,
    #[serde(default)]
    pub runs: Vec<EngineRun>,
}

/// One run of `scripts/compare_engines.py` (keys the report does not read are ignored).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EngineRun {
    pub engine: String,
    /// 1 in files from before the budget sweep.
    #[serde(default = "one_thread")]
    pub threads: u64,
    pub population_size: u64,
    pub generations: u64,
    pub max_time: Option<f64>,
    pub wall_s: Option<f64>,
    pub val_r2: Option<f64>,
    pub val_max_energy_error: Option<f64>,
}

fn one_thread() -> u64 {
    1
}

impl EngineRun {
    /// Its group: engine, threads and budget.
    pub(crate) fn key(&self) -> (String, u64, String) {
        let budget = match self.max_time {
            Some(t) => format!(
                "{}, --max-time {}",
                self.population_size,
                crate::io::fmt_f64(t)
            ),
            None => format!("{} x {}", self.population_size, self.generations),
        };
        (self.engine.clone(), self.threads, budget)
    }
}
