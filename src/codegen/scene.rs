//! Scenes: what a renderer will actually use.
//!
//! ```json
//! {"materials": [{"name": "brushed_steel", "n": 120, "k": 3, "Q": 0.6}],
//!  "textured": [{"name": "car_paint", "n": [20, 400], "k": 2, "Q": [0.5, 0.7], "use": "microfacet"}]}
//! ```
//!
//! Each of n, k, Q is a number or a `[lo, hi]` range; `materials` take numbers only. `use`
//! (optional: `phong`, the default, `microfacet` or `blinn-brdf`) says which coefficient the
//! material needs; only fits of that coefficient serve it. Any other field is an error.
//!
//! Every material is checked against each fit's whole domain (its n, k, Q ranges and its
//! `n >= k + 1` rule, over the material's whole ranges); of the fits that cover it, the one with
//! the lowest energy error at the material (against the exact coefficient; over a 5-point grid
//! of each range for a textured material) serves it, and a comment says which and why.

use super::fitinfo::FitInfo;
use crate::derived::Param;
use crate::error::{Error, Result};
use crate::furnace::Use;
use crate::io::fmt_f64;
use crate::material::Material;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The value a material gives one of its parameters: fixed, or a range a texture varies it over
/// (apart from [`crate::derived::Param`], which names the parameter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// A fixed value.
    Fixed(f64),
    /// A range `[lo, hi]` (a texture varies it).
    Range(f64, f64),
}

impl ParamValue {
    /// The value, if fixed.
    pub fn fixed(self) -> Option<f64> {
        match self {
            ParamValue::Fixed(v) => Some(v),
            ParamValue::Range(..) => None,
        }
    }

    /// `[lo, hi]` (a fixed value is a degenerate range).
    pub fn bounds(self) -> (f64, f64) {
        match self {
            ParamValue::Fixed(v) => (v, v),
            ParamValue::Range(lo, hi) => (lo, hi),
        }
    }

    /// The value or `[lo, hi]`, as the scene wrote it.
    pub fn text(self) -> String {
        match self {
            ParamValue::Fixed(v) => fmt_f64(v),
            ParamValue::Range(lo, hi) => format!("[{}, {}]", fmt_f64(lo), fmt_f64(hi)),
        }
    }
}

/// One material of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMaterial {
    /// Name as given.
    pub name: String,
    /// Its identifier (lowercase).
    pub ident: String,
    /// Exponent.
    pub n: ParamValue,
    /// Degree.
    pub k: ParamValue,
    /// Level.
    pub q: ParamValue,
    /// How the coefficient is used (which normalization it needs).
    pub use_: Use,
}

/// What a fixed material's constant holds (`codegen --fixed`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum FixedValue {
    /// The serving fit's value (the default: what the textured path computes too).
    #[default]
    Fit,
    /// The exact coefficient (closed form or quadrature).
    Exact,
}

/// A scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Fixed materials: a constant each.
    pub materials: Vec<SceneMaterial>,
    /// Textured materials: a specialized function each.
    pub textured: Vec<SceneMaterial>,
    /// What the fixed materials' constants hold.
    pub fixed: FixedValue,
}

impl Scene {
    /// Reads and validates a scene file; errors name the file, the material and the field.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = crate::io::read_text(path, crate::record::MAX_RECORD_BYTES)?;
        Scene::parse(&text, &path.display().to_string())
    }

    /// A scene from the text of a scene file (`origin` names it in messages).
    pub fn parse(text: &str, origin: &str) -> Result<Scene> {
        let origin = origin.to_string();
        let text = text.trim_start_matches('\u{feff}');
        let v: Value = serde_json::from_str(text)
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
        let list = |key: &str, ranges: bool| -> Result<Vec<SceneMaterial>> {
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
            fixed: FixedValue::Fit,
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

/// The fields a material may have.
const FIELDS: [&str; 5] = ["name", "n", "k", "Q", "use"];

fn material(v: &Value, origin: &str, list: &str, ranges: bool) -> Result<SceneMaterial> {
    let obj = v
        .as_object()
        .ok_or_else(|| Error::data(origin, format!("a '{list}' entry is not an object")))?;
    let name = v
        .get("name")
        .and_then(Value::as_str)
        .ok_or_else(|| Error::data(origin, format!("a '{list}' entry has no 'name'")))?
        .to_string();
    if let Some(f) = obj.keys().find(|k| !FIELDS.contains(&k.as_str())) {
        return Err(Error::data(
            origin,
            format!(
                "material '{}': unknown field '{}' (allowed: {})",
                crate::io::short(&name),
                crate::io::short(f),
                FIELDS.join(", ")
            ),
        ));
    }
    let use_ = match v.get("use") {
        None => Use::Phong,
        Some(Value::String(u)) => Use::from_name(u).map_err(|e| {
            Error::data(
                origin,
                format!("material '{}': {e}", crate::io::short(&name)),
            )
        })?,
        Some(_) => {
            return Err(Error::data(
                origin,
                format!(
                    "material '{}': use must be phong, microfacet or blinn-brdf",
                    crate::io::short(&name)
                ),
            ));
        }
    };
    let ident = super::names::ident(&name, "material name").map_err(|e| {
        Error::data(
            origin,
            format!("material '{}': {e}", crate::io::short(&name)),
        )
    })?;
    let param = |key: &str, lo_ok: &dyn Fn(f64) -> bool, allowed: &str| -> Result<ParamValue> {
        let bad = |what: String| Error::data(origin, format!("material '{name}': {key} {what}"));
        let x = v.get(key).ok_or_else(|| bad("is missing".into()))?;
        let p = match x {
            Value::Number(n) => {
                ParamValue::Fixed(n.as_f64().ok_or_else(|| bad("is not a number".into()))?)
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
                ParamValue::Range(lo, hi)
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
    Ok(SceneMaterial {
        n: param("n", &positive, "0 < n < infinity")?,
        k: param("k", &positive, "0 < k < infinity")?,
        q: param("Q", &unit, "0 < Q < 1")?,
        name,
        ident,
        use_,
    })
}

/// The first bound of `fit`'s domain that the material's values or ranges violate, in words
/// naming the parameter, the material's value and the bound.
fn violation(m: &SceneMaterial, info: &FitInfo) -> Option<String> {
    let f = &info.fit;
    if f.record.normalization != m.use_.normalization() {
        return Some(format!(
            "it fits the {} coefficient, and a {} material needs the {}",
            f.record.normalization.name(),
            m.use_.name(),
            m.use_.normalization().name()
        ));
    }
    for (which, param) in [(Param::N, m.n), (Param::K, m.k), (Param::Q, m.q)] {
        let p = which.column();
        let (lo, hi) = param.bounds();
        if let Some((flo, fhi)) = f.range(which) {
            if lo < flo {
                return Some(format!(
                    "{p} = {} but {p} >= {}",
                    param.text(),
                    fmt_f64(flo)
                ));
            }
            if hi > fhi {
                return Some(format!(
                    "{p} = {} but {p} <= {}",
                    param.text(),
                    fmt_f64(fhi)
                ));
            }
        }
    }
    // The n >= k + 1 rule over the whole box: the smallest n against the largest k.
    let (n_lo, k_hi) = (m.n.bounds().0, m.k.bounds().1);
    if f.needs_n_above_k() && n_lo < k_hi + 1.0 {
        return Some(format!(
            "n = {} but n >= k + 1 (= {} at k = {})",
            m.n.text(),
            fmt_f64(k_hi + 1.0),
            fmt_f64(k_hi)
        ));
    }
    None
}

/// Points spread over the material's values and ranges (5 per range, log-spaced in n).
fn sample_points(m: &SceneMaterial) -> Vec<Material> {
    let spread = |p: ParamValue, log: bool| -> Vec<f64> {
        match p {
            ParamValue::Fixed(v) => vec![v],
            ParamValue::Range(lo, hi) => (0..5)
                .map(|i| {
                    let t = i as f64 / 4.0;
                    if log {
                        (lo.ln() + t * (hi.ln() - lo.ln())).exp().clamp(lo, hi)
                    } else {
                        lo + t * (hi - lo)
                    }
                })
                .collect(),
        }
    };
    let mut pts = Vec::new();
    for &n in &spread(m.n, true) {
        for &k in &spread(m.k, false) {
            for &q in &spread(m.q, false) {
                pts.push(Material { n, k, q });
            }
        }
    }
    pts
}

/// The energy error `|coef_fit / coef_exact - 1|` of `info` over the material's sample points.
fn energy_error(m: &SceneMaterial, info: &FitInfo) -> Result<f64> {
    let pts = sample_points(m);
    let vals = info.fit.eval(&pts)?;
    let norm = m.use_.normalization();
    let mut worst = 0.0f64;
    for (&Material { n, k, q }, v) in pts.iter().zip(vals) {
        let exact = crate::integral::coef_for(n, k, q, norm)?.coef;
        let e = (v / exact - 1.0).abs();
        worst = worst.max(if e.is_finite() { e } else { f64::INFINITY });
    }
    Ok(worst)
}

/// The fit that serves a material, and why it was chosen.
#[derive(Debug, Clone)]
pub struct Choice<'a> {
    /// The fit.
    pub info: &'a FitInfo,
    /// The reason, for the generated comment.
    pub why: String,
}

/// Of the fits whose whole domain covers the material, the one with the lowest energy error at
/// it (the first on ties); otherwise an error naming the material, the parameter, its value and
/// each fit's bound, and the gap between the fits' Q ranges only when the material's Q lies in it.
pub fn choose<'a>(m: &SceneMaterial, fits: &'a [FitInfo]) -> Result<Choice<'a>> {
    let mut why = Vec::new();
    let mut covering: Vec<(&FitInfo, f64)> = Vec::new();
    for info in fits {
        match violation(m, info) {
            Some(v) => why.push(format!("{}: {v}", info.fit.name)),
            None => covering.push((info, energy_error(m, info)?)),
        }
    }
    let best = covering
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i);
    if let Some(i) = best {
        let (info, e) = covering[i];
        let others: Vec<String> = covering
            .iter()
            .filter(|(o, _)| !std::ptr::eq(*o, info))
            .map(|(o, oe)| format!("`{}` {oe:.2e}", o.fit.name))
            .collect();
        let why = if others.is_empty() {
            format!(
                "the only fit whose domain covers it (energy error {e:.2e} here{})",
                if m.textured() {
                    ", max over its ranges"
                } else {
                    ""
                }
            )
        } else {
            format!(
                "the lowest energy error |coef_fit / coef - 1| here{}: {e:.2e} (against {})",
                if m.textured() {
                    ", max over its ranges"
                } else {
                    ""
                },
                others.join(", ")
            )
        };
        return Ok(Choice { info, why });
    }
    let mut msg = format!(
        "material '{}' (n = {}, k = {}, Q = {}) is outside every fit's domain: {}",
        crate::io::short(&m.name),
        m.n.text(),
        m.k.text(),
        m.q.text(),
        why.join("; ")
    );
    // The gap: a Q the fits' Q ranges leave uncovered, with ranges on both sides of it.
    let ranges: Vec<(f64, f64)> = fits.iter().filter_map(|i| i.fit.range(Param::Q)).collect();
    let covered = |q: f64| ranges.iter().any(|&(a, b)| q >= a && q <= b);
    let (qlo, qhi) = m.q.bounds();
    let probes = [qlo, 0.5 * (qlo + qhi), qhi];
    if let Some(&q) = probes
        .iter()
        .find(|&&q| !covered(q) && ranges.iter().any(|r| r.1 < q) && ranges.iter().any(|r| r.0 > q))
    {
        let below = ranges
            .iter()
            .filter(|r| r.1 < q)
            .map(|r| r.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let above = ranges
            .iter()
            .filter(|r| r.0 > q)
            .map(|r| r.0)
            .fold(f64::INFINITY, f64::min);
        msg += &format!(
            "; Q = {} lies in the gap {} < Q < {} between the fits' Q ranges",
            fmt_f64(q),
            fmt_f64(below),
            fmt_f64(above)
        );
    }
    Err(Error::data("scene", msg))
}

impl SceneMaterial {
    /// Whether any parameter is a range.
    pub fn textured(&self) -> bool {
        [self.n, self.k, self.q]
            .iter()
            .any(|p| matches!(p, ParamValue::Range(..)))
    }
}

/// A fixed material's constant: its doc comment, name and value.
#[derive(Debug, Clone)]
pub struct FixedConst {
    /// Doc-comment lines.
    pub doc: String,
    /// `<NAME>_COEF`.
    pub name: String,
    /// The value it holds.
    pub value: f64,
}

/// The constant `<NAME>_COEF` of a fixed material: the fit's value or (with
/// [`FixedValue::Exact`]) the exact coefficient; its comment shows both, their relative error,
/// and which fit serves the material and why. With [`FixedValue::Exact`] a material no fit
/// covers (`choice` `None`) holds the exact coefficient, and its comment says so.
pub fn fixed_constant(
    m: &SceneMaterial,
    choice: Option<&Choice<'_>>,
    fixed: FixedValue,
) -> Result<FixedConst> {
    let (Some(n), Some(k), Some(q)) = (m.n.fixed(), m.k.fixed(), m.q.fixed()) else {
        return Err(Error::data(
            "scene",
            format!("material '{}' has a range", crate::io::short(&m.name)),
        ));
    };
    let exact = crate::integral::coef_for(n, k, q, m.use_.normalization())?.coef;
    let head = format!(
        "/// `{}`: n = {}, k = {}, Q = {} ({} use)",
        super::names::doc_text(&m.name),
        fmt_f64(n),
        fmt_f64(k),
        fmt_f64(q),
        m.use_.name(),
    );
    let name = format!("{}_COEF", m.ident.to_ascii_uppercase());
    let Some(choice) = choice else {
        if fixed != FixedValue::Exact {
            return Err(Error::data(
                "scene",
                format!("material '{}': no fit serves it", crate::io::short(&m.name)),
            ));
        }
        return Ok(FixedConst {
            doc: format!(
                "{head}; holds the exact coefficient {} (no fit's domain covers it).\n",
                fmt_f64(exact)
            ),
            name,
            value: exact,
        });
    };
    let info = choice.info;
    let fit_value = info.fit.eval(&[Material { n, k, q }])?[0];
    let (value, holds) = match fixed {
        FixedValue::Fit => (fit_value, "the fit's value"),
        FixedValue::Exact => (exact, "the exact coefficient"),
    };
    let mut doc = String::new();
    let _ = writeln!(
        doc,
        "{head}; holds {holds}.\n/// Fit `{}`: {}; exact: {}; relative error of the fit {:.2e}.\n/// Served by `{}`: {}.",
        info.fit.name,
        fmt_f64(fit_value),
        fmt_f64(exact),
        (fit_value - exact) / exact,
        info.fit.name,
        choice.why
    );
    Ok(FixedConst { doc, name, value })
}

impl SceneMaterial {
    /// Up to `count` random points of the material: each range sampled uniformly (`n`
    /// log-uniformly), fixed values as they are; reproducible from `seed`.
    pub fn random_points(&self, count: usize, seed: u64) -> Vec<Material> {
        random_points(self, count, seed)
    }

    /// The corners of the material's ranges, each once (one point for a fixed material).
    pub fn corners(&self) -> Vec<Material> {
        let end = |p: ParamValue, hi: bool| if hi { p.bounds().1 } else { p.bounds().0 };
        let mut out: Vec<Material> = Vec::with_capacity(8);
        for bits in 0..8u32 {
            let c = Material {
                n: end(self.n, bits & 1 == 1),
                k: end(self.k, bits & 2 == 2),
                q: end(self.q, bits & 4 == 4),
            };
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }
}

/// [`SceneMaterial::random_points`].
fn random_points(m: &SceneMaterial, count: usize, seed: u64) -> Vec<Material> {
    use rand::{Rng as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |p: ParamValue, log: bool| match p {
        ParamValue::Fixed(v) => v,
        ParamValue::Range(lo, hi) if hi > lo && log && lo > 0.0 => {
            rng.random_range(lo.ln()..=hi.ln()).exp().clamp(lo, hi)
        }
        ParamValue::Range(lo, hi) if hi > lo => rng.random_range(lo..=hi),
        ParamValue::Range(lo, _) => lo,
    };
    (0..count)
        .map(|_| Material {
            n: draw(m.n, true),
            k: draw(m.k, false),
            q: draw(m.q, false),
        })
        .collect()
}

/// The doc comment of a textured material's function.
pub fn textured_doc(m: &SceneMaterial, choice: &Choice<'_>, fit_doc: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/// Normalization coefficient of the textured material `{}`: n = {}, k = {}, Q = {}\n/// ({} use; ranges are the arguments, fixed values are folded in). Only meaningful inside\n/// those ranges, which the fit `{}` covers; served by it as {}.\n///",
        super::names::doc_text(&m.name),
        m.n.text(),
        m.k.text(),
        m.q.text(),
        m.use_.name(),
        choice.info.fit.name,
        choice.why
    );
    s + fit_doc
}
