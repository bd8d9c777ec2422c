//! Code generation: Rust, WGSL and GLSL from fit records, and the readable formula.

#[path = "../common/mod.rs"]
mod common;

mod formula;
mod rust;
mod shaders;
