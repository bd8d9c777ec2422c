//! normfit's error type: the engine's errors ([`EngineError`], what a fit or a program can get
//! wrong) wrapped, beside normfit's own (its parameters, files and records).
//!
//! Every error a user can provoke (a parameter out of range, a file that does not parse, an
//! output path that cannot be written) is a variant; the library never panics on user input.
//! Messages are one line and name the offending parameter, file or field, in the library's
//! words: none names a command-line flag. The variants a front end rewords are typed (the CLI
//! adds its flags to [`Error::RecordData`], [`Error::FormulaDiffers`], [`Error::ModuleFor`] and
//! [`Error::SamplingWithoutScene`]; the Python package gives gplearn's words to the engine's
//! typed variants), so that no front end reads a message back.

pub use normfit_gp::error::Named;

/// The engine's error (a parameter, a name, data of the wrong shape, a program).
pub type EngineError = normfit_gp::error::Error;

/// Everything that can go wrong in normfit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// What the engine refused, in its words.
    #[error(transparent)]
    Engine(#[from] EngineError),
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
        /// Where the data came from: a file name, a parameter.
        origin: String,
        /// What is wrong with it.
        message: String,
    },
    /// A fit record's training data (its field `data`) that cannot be read.
    #[error("{record}: its data (field 'data'): {message}")]
    RecordData {
        /// The record.
        record: String,
        /// What is wrong with its data.
        message: String,
    },
    /// A simplified formula that differs from its program by more than the tolerance.
    #[error(
        "{record}: the simplified formula differs from the program by up to {max_rel_diff:.3e} (relative) on {points} points, more than {tolerance:e}"
    )]
    FormulaDiffers {
        /// The record.
        record: String,
        /// The largest relative difference found.
        max_rel_diff: f64,
        /// The points compared.
        points: usize,
        /// The tolerance.
        tolerance: f64,
    },
    /// A module asked of a language without modules.
    #[error("invalid module = {module}: allowed only in Rust ({lang} has no modules)")]
    ModuleFor {
        /// The module's name.
        module: String,
        /// The language asked for.
        lang: String,
    },
    /// Samplers asked for without a scene.
    #[error(
        "invalid sampling = (no scene): allowed with a scene (samplers are made for a scene's materials)"
    )]
    SamplingWithoutScene,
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

    /// The parameter a parameter error names (normfit's or the engine's), if it is one.
    pub fn param_name(&self) -> Option<&str> {
        match self {
            Error::Param { name, .. } | Error::Engine(EngineError::Param { name, .. }) => {
                Some(name)
            }
            Error::Engine(EngineError::UnknownName { what, .. }) => Some(what.parameter()),
            _ => None,
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
