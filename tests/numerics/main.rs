//! The numerics: the integral against the 30- and 50-digit fixtures, the `coef` and `grid` commands, the white furnace.

#[path = "../common/mod.rs"]
mod common;

mod coef_and_grid;
mod families;
mod furnace;
mod integral;
