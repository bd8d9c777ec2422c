//! The crate's one error type.
//!
//! Every error a user can provoke (a parameter out of range, a file that does not parse, an
//! output path that cannot be written) is a variant here; the library never panics on user
//! input. Messages are one line and name the offending parameter, file or field, so the CLI can
//! print them verbatim and exit with status 2.

use thiserror::Error;

/// Everything that can go wrong in normfit.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A parameter outside its allowed range, or not a number at all.
    #[error("invalid {name} = {value}: allowed {allowed}")]
    Param {
        /// The parameter's name as the user spells it (`n`, `Q`, `population_size`, ...).
        name: String,
        /// The value given, as text.
        value: String,
        /// The allowed range or set, in words.
        allowed: String,
    },
    /// A file that cannot be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path concerned.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Input data that does not have the expected form (a CSV column, a JSON field, a program).
    #[error("{origin}: {message}")]
    Data {
        /// Where the data came from: a file name, `--program`, ...
        origin: String,
        /// What is wrong with it.
        message: String,
    },
}

impl Error {
    /// Shorthand for [`Error::Param`].
    pub fn param(name: &str, value: impl ToString, allowed: &str) -> Self {
        Error::Param {
            name: name.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl AsRef<std::path::Path>, err: impl ToString) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            message: err.to_string(),
        }
    }

    /// Shorthand for [`Error::Data`].
    pub fn data(origin: impl ToString, message: impl ToString) -> Self {
        Error::Data {
            origin: origin.to_string(),
            message: message.to_string(),
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
