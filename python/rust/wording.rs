//! The Python package's words for the engine's errors: gplearn's own `ValueError` text where
//! gplearn has one, and parameters read from the estimator's keywords with errors that name the
//! keyword and what it takes (serde alone names a line and column).

use normfit::error::{EngineError, Error, Named, Result};
use normfit::gp::Params;
use normfit::io::{fmt_f64, short};

/// gplearn's own `ValueError` text for an error where gplearn has one (the Python package
/// raises it; the checks are [`Params::validate`] and the names' parsers, once). Matched by
/// variant: no message text is read back.
pub fn gplearn_wording(e: &Error) -> Option<String> {
    let Error::Engine(e) = e else {
        return None;
    };
    Some(match e {
        EngineError::EmptyFunctionSet => "No valid functions found in `function_set`.".into(),
        EngineError::UnknownName { what, name, .. } => match what {
            Named::Function => format!("invalid function name {name} found in `function_set`."),
            Named::Metric => format!("Unsupported metric: {name}"),
            Named::InitMethod => format!(
                "Valid program initializations methods include \"grow\", \"full\" and \"half and half\". Given {name}."
            ),
        },
        EngineError::MethodTotal { .. } => {
            "The sum of p_crossover, p_subtree_mutation, p_hoist_mutation and p_point_mutation should total to 1.0 or less.".into()
        }
        EngineError::InitDepthOrder { .. } => {
            "init_depth should be in increasing numerical order: (min_depth, max_depth).".into()
        }
        EngineError::ConstRange { lo, hi } => format!(
            "const_range should be a tuple with length two, or None: two finite numbers lo <= hi whose difference is finite, got ({}, {}).",
            fmt_f64(*lo),
            fmt_f64(*hi)
        ),
        EngineError::WarmStart {
            generations,
            fitted,
        } => format!(
            "generations={generations} must be larger or equal to len(_programs)={fitted} when warm_start==True"
        ),
        _ => return None,
    })
}

/// Parameters from their JSON (a fit record's `settings`, the Python estimator's keywords),
/// validated; a value of the wrong type is reported under its parameter's name with what the
/// parameter takes (serde alone names a line and column).
pub fn from_json(text: &str) -> Result<Params> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        Error::param(
            "settings",
            short(&e.to_string()),
            "a JSON object of parameters with finite numbers",
        )
    })?;
    let p: Params = serde_json::from_value(v.clone()).map_err(|e| locate(&v, &e))?;
    p.validate()?;
    Ok(p)
}

/// The parameter of `v` whose value serde refuses, alone on the defaults, with what it takes.
fn locate(v: &serde_json::Value, whole: &serde_json::Error) -> Error {
    if let Some(map) = v.as_object() {
        for (key, value) in map {
            let mut one = serde_json::Map::new();
            one.insert(key.clone(), value.clone());
            if let Err(e) = serde_json::from_value::<Params>(serde_json::Value::Object(one)) {
                if e.to_string().starts_with("unknown field") {
                    return Error::param(
                        key,
                        "(unknown)",
                        "one of gplearn's or normfit's parameters",
                    );
                }
                return Error::param(key, short(&value.to_string()), &takes(&e.to_string()));
            }
        }
    }
    Error::param(
        "settings",
        short(&whole.to_string()),
        "gplearn's parameters",
    )
}

/// What serde's message `e` says a value must be, in words.
fn takes(e: &str) -> String {
    let expected = e.split("expected ").nth(1).unwrap_or(e).trim();
    match expected {
        "usize" | "u64" | "u32" | "u16" => "a whole number >= 0".into(),
        "f64" | "f32" => "a number".into(),
        "a boolean" => "True or False".into(),
        "i64" | "i32" => "a whole number".into(),
        "a sequence" => "a list".into(),
        "a string" => "a string".into(),
        s if s.starts_with("struct ") => "a dict of its settings, or None".into(),
        s if s.starts_with("a tuple of size 2") => "a pair (tuple of two)".into(),
        other => other.to_string(),
    }
}
