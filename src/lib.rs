//! # normfit
//!
//! Energy-normalization coefficients for the angle-based specular lobe of Zavalniuk, Romanyuk,
//! Prozor and Snigur (2023), and a native, deterministic, parallel symbolic regressor that
//! mirrors gplearn's `SymbolicRegressor` to fit closed formulas for them.
//!
//! The crate is layered; dependencies point one way:
//!
//! * the paper's math and the training data: [`lobe`], [`quadrature`], [`integral`], [`paper`],
//!   [`grid`];
//! * plumbing: [`error`], [`io`].
//!
//! ```
//! // coef(n = 50, k = 5, Q = 0.5): the factor that makes the lobe's albedo 1.
//! let c = normfit::integral::coef(50.0, 5.0, 0.5).unwrap();
//! assert!(c.coef > 8.0 && c.coef < 9.0);
//! assert!(c.coef_err < 1e-12 * c.coef);
//! ```

pub mod bench;
pub mod codegen;
pub mod dataset;
pub mod derived;
pub mod error;
pub mod fitfile;
pub mod gp;
pub mod grid;
pub mod integral;
pub mod io;
pub mod lobe;
pub mod paper;
pub mod quadrature;
pub mod report;

pub use error::{Error, Result};
