//! The engine's error type: what a fit's caller can get wrong (a parameter out of range, a
//! name no function, metric or method has, data of the wrong shape, a program that does not
//! parse). It knows nothing of files or command lines: an application wraps it in its own
//! error (normfit's `normfit::Error`) and phrases it in its own words; the variants a caller
//! may want to reword (gplearn's `ValueError`s) are typed, so that no caller matches text.
//! Messages are one line and name the offending parameter; the engine never panics on input.

use thiserror::Error;

/// What a name picks: a function, a metric or an initialization method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Named {
    /// A function of `function_set`.
    Function,
    /// The `metric`.
    Metric,
    /// The `init_method`.
    InitMethod,
}

impl Named {
    /// The parameter the name is given as.
    pub fn parameter(self) -> &'static str {
        match self {
            Named::Function => "function_set",
            Named::Metric => "metric",
            Named::InitMethod => "init_method",
        }
    }
}

impl std::fmt::Display for Named {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.parameter())
    }
}

/// Everything that can go wrong in a fit or in reading a program.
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
    /// A name that no function, metric or initialization method has.
    #[error("invalid {what} = {name}: allowed {allowed}")]
    UnknownName {
        /// What the name should pick.
        what: Named,
        /// The name given.
        name: String,
        /// The valid names, in words.
        allowed: String,
    },
    /// An empty `function_set`.
    #[error("invalid function_set = (empty): allowed at least one function")]
    EmptyFunctionSet,
    /// `init_depth` whose ends are not in increasing order.
    #[error(
        "invalid init_depth = ({min}, {max}): allowed (min_depth, max_depth) in increasing order"
    )]
    InitDepthOrder {
        /// The first end given.
        min: usize,
        /// The second end given.
        max: usize,
    },
    /// Variation probabilities whose total exceeds 1.
    #[error(
        "invalid p_crossover + p_subtree_mutation + p_hoist_mutation + p_point_mutation = {}: allowed a total of 1.0 or less",
        crate::text::fmt_f64(*.total)
    )]
    MethodTotal {
        /// Their total.
        total: f64,
    },
    /// A `const_range` that is not two finite numbers in order with a finite difference.
    #[error(
        "invalid const_range = ({}, {}): allowed two finite numbers lo <= hi whose difference is finite, or none",
        crate::text::fmt_f64(*.lo),
        crate::text::fmt_f64(*.hi)
    )]
    ConstRange {
        /// The lower end given.
        lo: f64,
        /// The upper end given.
        hi: f64,
    },
    /// A warm start asked for fewer generations than were already fitted.
    #[error(
        "invalid generations = {generations}: allowed >= the {fitted} generations already fitted (warm_start)"
    )]
    WarmStart {
        /// The generations asked for.
        generations: usize,
        /// The generations already fitted.
        fitted: usize,
    },
    /// Input data that does not have the expected form (a CSV column, a JSON field, a program).
    #[error("{origin}: {message}")]
    Data {
        /// Where the data came from: the parameter or input it was given as.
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
