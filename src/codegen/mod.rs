//! `normfit codegen`: standalone Rust normalization functions from fits, and for a scene only
//! what the scene needs.
//!
//! Without a scene: one `pub fn coef_<stem>(n, k, q) -> f64` per fit and a dispatcher
//! `pub fn coef(n, k, q) -> Option<f64>` that picks, of the fits whose training domain holds the
//! point, the most accurate (the lowest max energy error over its own domain).
//! With a scene: a `pub const <NAME>_COEF` per fixed material, a function specialized to each
//! textured material (fixed parameters folded in as constants, only the fit that covers its
//! ranges), and nothing else: no dispatcher, no unused fit, no unused helper. With `--sampling`,
//! each material's importance sampler too (`sampling`, [`MaterialSampler`]).
//!
//! The generated code computes exactly what the engine computes: the same operations in the same
//! order, simplified only where the result is bit-for-bit the same (`dag`).

mod assemble;
mod dag;
mod doc;
mod emit;
pub mod family;
mod fitinfo;
mod ir;
mod kernel;
mod names;
mod printer;
mod quantities;
mod sampling;
mod scene;
mod shader;
mod syntax;

pub use assemble::{Form, Samplers, Target, generate, generate_for};
pub use doc::{Exactness, Figures, uses_doc};
pub use fitinfo::{FitInfo, load_fits};
pub use kernel::Float;
pub use sampling::{F32Error, MaterialSampler, SamplerFigures};
pub use scene::{FixedValue, ParamValue, Scene, SceneMaterial};
pub use syntax::Lang;
