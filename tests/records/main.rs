//! Fit records: the one file format every command reads, and the committed full-domain fit.

#[path = "../common/mod.rs"]
mod common;

mod best_full;
mod fit_record;
