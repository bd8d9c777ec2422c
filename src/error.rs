//! The crate's one error type, shared with the engine (defined in `normfit-gp`, whose errors
//! are normfit's).
//!
//! Every error a user can provoke (a parameter out of range, a file that does not parse, an
//! output path that cannot be written) is a variant; the library never panics on user input.
//! Messages are one line and name the offending parameter, file or field, so the CLI can print
//! them verbatim and exit with status 2.

pub use normfit_gp::error::{Error, Result};
