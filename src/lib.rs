//! # normfit
//!
//! Energy-normalization coefficients for the angle-based specular lobe of Zavalniuk, Romanyuk,
//! Prozor and Snigur (2023), and a native, deterministic, parallel symbolic regressor that
//! mirrors gplearn's `SymbolicRegressor` to fit closed formulas for them.
//!
//! The crate is layered; dependencies point one way:
//!
//! * the paper's math and the training data: [`material`] (the point `(n, k, Q)`), [`lobe`],
//!   `quadrature` (internal), [`integral`], [`paper`], [`grid`], [`derived`]; the lobe's exact importance sampler, [`sampling`];
//! * the engine, which knows nothing of BRDFs: [`gp`] (with [`gp::params`], the one parameter
//!   list) over [`dataset`] tables;
//! * its uses: [`record`] (the fit record every command reads), [`accuracy`] (the energy error
//!   over a fit's domain, which [`report`] and [`codegen`] quote), [`report`], [`codegen`] (Rust,
//!   WGSL, GLSL), [`simplify`] and [`formula`] (readable formulas), [`bench`](mod@bench);
//! * plumbing: [`error`], [`io`].
//!
//! [`prelude`] re-exports what a program using the library needs. Cargo features: `plots`
//! (PNG charts in reports) and `cli` (the `normfit` command), both on by default; with
//! `--no-default-features` the library (math, engine, records, codegen) builds without clap,
//! plotters or ctrlc.
//!
//! A worked example: a coefficient, a small fit, its record saved and read back, Rust source
//! generated from it.
//!
//! ```
//! use normfit::prelude::*;
//!
//! // coef(n = 50, k = 5, Q = 0.5): the factor that makes the lobe's albedo 1.
//! let c = coef(50.0, 5.0, 0.5)?;
//! assert!(c.coef > 8.0 && c.coef < 9.0 && c.coef_err < 1e-12 * c.coef);
//!
//! // A small training grid on the paper's low Q range, written as CSV.
//! let dir = tempfile::tempdir().map_err(|e| Error::io("tempdir", e))?;
//! let data = dir.path().join("grid.csv");
//! let spec = Spec { n: vec![2.0, 5.0, 10.0, 50.0, 200.0], k: vec![1.0, 2.0, 3.0], q: vec![0.2, 0.3] };
//! save_grid(&data, &compute(&spec.points())?, Layout::default())?;
//!
//! // Fit it (gplearn's defaults, a small budget) and keep the record.
//! let src = Dataset::open(&data, None, Some("coef"), None)?;
//! let params = Params { population_size: 200, generations: 5, random_state: Some(1), ..Params::default() };
//! let record = normfit::record::fit(&src, params, &RecordOptions::default(), Hooks::default())?;
//! let path = dir.path().join("fit.json");
//! record.save(&path)?;
//!
//! // Every command reads the same record; its data path resolves from the record's folder.
//! let fit = Fit::load(&path)?;
//! assert_eq!(fit.record.r2, record.r2);
//! assert_eq!(fit.features(), ["n", "k", "Q"]);
//!
//! // Rust source of the normalization function, bit-for-bit the engine's arithmetic.
//! let rust = generate(&[FitInfo::new(fit)?], None, None)?;
//! assert!(rust.contains("pub fn coef_fit(n: f64, k: f64, q: f64) -> f64"));
//! # Ok::<(), normfit::Error>(())
//! ```

// No panics on any input: unwrap, expect and panic are errors outside tests (test code may
// assert freely).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod accuracy;
pub mod bench;
pub mod codegen;
pub mod dataset;
pub mod derived;
pub mod error;
pub mod family;
pub mod formula;
pub mod front;
pub mod furnace;
pub mod grid;
pub mod integral;
pub mod io;
pub mod kulla_conty;
pub mod lobe;
pub mod material;
pub mod paper;
pub mod presets;
mod quadrature;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod sampling;
pub mod simplify;

pub use error::{Error, Result};
pub use material::Material;
/// The engine, its own crate (`normfit-gp`): gplearn's `SymbolicRegressor` and the steps beyond it.
pub use normfit_gp as gp;

/// What a program using normfit usually needs, in one `use normfit::prelude::*`.
pub mod prelude {
    pub use crate::codegen::{FitInfo, Scene, generate};
    pub use crate::dataset::{Dataset, Selection, Table};
    pub use crate::error::{Error, Result};
    pub use crate::gp::{
        Columns, ConstOpt, Evaluator, FrontEntry, Function, GenLog, Hooks, Individual, InitMethod,
        Metric, Params, Parsimony, Problem, Program, SymbolicRegressor,
    };
    pub use crate::grid::{Layout, Range, Spec, compute, save as save_grid, to_csv};
    pub use crate::integral::coef;
    pub use crate::material::Material;
    pub use crate::record::{DomainSpec, Fit, FitRecord, RecordOptions};
    pub use crate::sampling::{Sample, Sampler};
}
