//! Scenes: what a renderer will actually use.
//!
//! ```json
//! {"materials": [{"name": "brushed_steel", "n": 120, "k": 3, "Q": 0.6}],
//!  "textured": [{"name": "car_paint", "n": [20, 400], "k": 2, "Q": [0.5, 0.7]}]}
//! ```
//!
//! Each of n, k, Q is a number or a `[lo, hi]` range; `materials` take numbers only.

use super::FitInfo;
use crate::error::{Error, Result};
use crate::io::fmt_f64;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// A parameter of a material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    /// A fixed value.
    Fixed(f64),
    /// A range `[lo, hi]` (a texture varies it).
    Range(f64, f64),
}

impl Param {
    /// The value, if fixed.
    pub fn fixed(self) -> Option<f64> {
        match self {
            Param::Fixed(v) => Some(v),
            Param::Range(..) => None,
        }
    }

    /// `[lo, hi]` (a fixed value is a degenerate range).
    pub fn bounds(self) -> (f64, f64) {
        match self {
            Param::Fixed(v) => (v, v),
            Param::Range(lo, hi) => (lo, hi),
        }
    }

    fn text(self) -> String {
        match self {
            Param::Fixed(v) => fmt_f64(v),
            Param::Range(lo, hi) => format!("[{}, {}]", fmt_f64(lo), fmt_f64(hi)),
        }
    }
}

/// One material of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name as given.
    pub name: String,
    /// Its identifier (lowercase).
    pub ident: String,
    /// Exponent.
    pub n: Param,
    /// Degree.
    pub k: Param,
    /// Level.
    pub q: Param,
}

/// A scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Fixed materials: a constant each.
    pub materials: Vec<Material>,
    /// Textured materials: a specialized function each.
    pub textured: Vec<Material>,
}

impl Scene {
    /// Reads and validates a scene file; errors name the file, the material and the field.
    pub fn load(path: &Path) -> Result<Scene> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let v: Value = serde_json::from_str(&text)
            .map_err(|e| Error::data(&origin, format!("not valid JSON: {e}")))?;
        let obj = v.as_object().ok_or_else(|| {
            Error::data(
                &origin,
                "expected an object with 'materials' and/or 'textured'",
            )
        })?;
        if let Some(k) = obj.keys().find(|k| *k != "materials" && *k != "textured") {
            return Err(Error::data(
                &origin,
                format!("unknown field '{k}' (allowed: materials, textured)"),
            ));
        }
        let list = |key: &str, ranges: bool| -> Result<Vec<Material>> {
            match obj.get(key) {
                None => Ok(Vec::new()),
                Some(Value::Array(a)) => a
                    .iter()
                    .map(|m| material(m, &origin, key, ranges))
                    .collect(),
                Some(_) => Err(Error::data(&origin, format!("'{key}' must be a list"))),
            }
        };
        let scene = Scene {
            materials: list("materials", false)?,
            textured: list("textured", true)?,
        };
        if scene.materials.is_empty() && scene.textured.is_empty() {
            return Err(Error::data(&origin, "the scene lists no materials"));
        }
        let mut names: Vec<&str> = scene
            .materials
            .iter()
            .chain(&scene.textured)
            .map(|m| m.ident.as_str())
            .collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::data(
                &origin,
                format!("material name '{}' is used twice", w[0]),
            ));
        }
        Ok(scene)
    }
}

fn material(v: &Value, origin: &str, list: &str, ranges: bool) -> Result<Material> {
    let name = v
        .get("name")
        .and_then(Value::as_str)
        .ok_or_else(|| Error::data(origin, format!("a '{list}' entry has no 'name'")))?
        .to_string();
    let ident = super::ident(&name, "material name")
        .map_err(|e| Error::data(origin, format!("material '{name}': {e}")))?;
    let param = |key: &str, lo_ok: &dyn Fn(f64) -> bool, allowed: &str| -> Result<Param> {
        let bad = |what: String| Error::data(origin, format!("material '{name}': {key} {what}"));
        let x = v.get(key).ok_or_else(|| bad("is missing".into()))?;
        let p = match x {
            Value::Number(n) => {
                Param::Fixed(n.as_f64().ok_or_else(|| bad("is not a number".into()))?)
            }
            Value::Array(a) if a.len() == 2 => {
                let lo = a[0]
                    .as_f64()
                    .ok_or_else(|| bad("range must hold two numbers".into()))?;
                let hi = a[1]
                    .as_f64()
                    .ok_or_else(|| bad("range must hold two numbers".into()))?;
                if lo > hi {
                    return Err(bad(format!("range [{lo}, {hi}] must have lo <= hi")));
                }
                if !ranges {
                    return Err(bad(
                        "is a range: fixed materials take numbers; list it under 'textured'".into(),
                    ));
                }
                Param::Range(lo, hi)
            }
            _ => return Err(bad("must be a number or [lo, hi]".into())),
        };
        let (lo, hi) = p.bounds();
        if !(lo_ok(lo) && lo_ok(hi)) {
            return Err(bad(format!(
                "= {} is out of range: allowed {allowed}",
                p.text()
            )));
        }
        Ok(p)
    };
    let positive = |x: f64| x.is_finite() && x > 0.0;
    let unit = |x: f64| x > 0.0 && x < 1.0;
    Ok(Material {
        n: param("n", &positive, "0 < n < infinity")?,
        k: param("k", &positive, "0 < k < infinity")?,
        q: param("Q", &unit, "0 < Q < 1")?,
        name,
        ident,
    })
}

/// The first fit whose domain covers the material's values or ranges; otherwise an error naming
/// the material and every bound it violates.
pub fn choose<'a>(m: &Material, fits: &'a [FitInfo]) -> Result<&'a FitInfo> {
    let mut why = Vec::new();
    for info in fits {
        let f = &info.fit;
        let mut violated = Vec::new();
        for (p, param) in [("n", m.n), ("k", m.k), ("Q", m.q)] {
            let (lo, hi) = param.bounds();
            if let Some((flo, fhi)) = f.range(p) {
                if lo < flo {
                    violated.push(format!("{p} >= {}", fmt_f64(flo)));
                }
                if hi > fhi {
                    violated.push(format!("{p} <= {}", fmt_f64(fhi)));
                }
            }
        }
        if violated.is_empty() {
            return Ok(info);
        }
        why.push(format!("{} needs {}", f.name, violated.join(" and ")));
    }
    let mut msg = format!(
        "material '{}' (n = {}, k = {}, Q = {}) is outside every fit's domain: {}",
        m.name,
        m.n.text(),
        m.k.text(),
        m.q.text(),
        why.join("; ")
    );
    let (qlo, qhi) = m.q.bounds();
    let covers = |q: f64| {
        fits.iter()
            .any(|i| i.fit.range("Q").is_some_and(|(a, b)| q >= a && q <= b))
    };
    if covers(qlo) && covers(qhi) {
        msg += "; its Q range crosses a gap between the fits' Q ranges (the paper's fits leave 0.4 < Q < 0.5 uncovered)";
    }
    Err(Error::data("scene", msg))
}

/// `pub const <NAME>_COEF: f64` for a fixed material, with the exact coefficient and the fit's
/// relative error at that point in its doc comment.
pub fn constant(m: &Material, info: &FitInfo) -> Result<String> {
    let (n, k, q) = (
        m.n.fixed().expect("fixed"),
        m.k.fixed().expect("fixed"),
        m.q.fixed().expect("fixed"),
    );
    let value = info.fit.eval(&[(n, k, q)])?[0];
    let exact = crate::integral::coef(n, k, q)?.coef;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// `{}`: n = {}, k = {}, Q = {}; the fit `{}` gives this value (exact coef = {},\n/// relative error of the fit here {:.2e}).",
        m.name,
        fmt_f64(n),
        fmt_f64(k),
        fmt_f64(q),
        info.fit.name,
        fmt_f64(exact),
        (value - exact) / exact
    );
    let _ = writeln!(
        s,
        "pub const {}_COEF: f64 = {};",
        m.ident.to_ascii_uppercase(),
        super::emit::literal(value)
    );
    Ok(s)
}

/// The doc comment of a textured material's function.
pub fn textured_doc(m: &Material, info: &FitInfo, fit_doc: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// Normalization coefficient of the textured material `{}`: n = {}, k = {}, Q = {}\n/// (ranges are the arguments; fixed values are folded in). Only meaningful inside those\n/// ranges, which the fit `{}` covers.\n///",
        m.name,
        m.n.text(),
        m.k.text(),
        m.q.text(),
        info.fit.name
    );
    s + fit_doc
}
