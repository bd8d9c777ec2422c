//! Assembling a module: one function per fit (or per scene material), the helpers they use,
//! the dispatcher, in the target language.

use super::dag::{Dag, Input};
use super::doc::*;
use super::emit::body;
use super::fitinfo::*;
use super::ir::Helper;
use super::names::*;
use super::printer::Printer;
use super::scene::{FixedValue, Scene, SceneMaterial};
use super::syntax::{Lang, Syntax};
use super::{quantities, sampling, scene, shader};
use crate::derived::Param;
use crate::error::{Error, Result};
use crate::record::Fit;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// What to generate: the language, from which form of each fit, with or without samplers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Target {
    /// The language.
    pub lang: Lang,
    /// The form each fit is printed from.
    pub form: Form,
    /// Whether each scene material's importance sampler is emitted too.
    pub samplers: Samplers,
}

/// The form a fit is printed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// The program itself, bit-exact in Rust.
    #[default]
    Program,
    /// The simplified formula (`normfit formula`).
    Simplified,
}

/// Whether the scene's importance samplers are emitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Samplers {
    /// The normalization functions alone.
    #[default]
    Without,
    /// Each scene material's sampler and pdf too (needs a scene).
    With,
}

/// Random points a shader function's f32 error is measured on.
const F32_POINTS: usize = 10_000;

/// One function to print: its name and doc, the fit, the parameters fixed by a scene (`None`:
/// free), and where its f32 error is measured (`None`: the fit's domain).
struct FnSpec<'a> {
    name: &'a str,
    doc: &'a dyn Fn(&Figures) -> String,
    fit: &'a Fit,
    inputs: [Option<f64>; 3],
    over: Option<(&'a SceneMaterial, String)>,
}

/// The DAG inputs of a fit's features: a parameter, or its value where a scene fixes it (a
/// derived quantity is fixed when all three parameters are).
fn feature_inputs(fit: &Fit, inputs: [Option<f64>; 3]) -> Result<Vec<Input>> {
    let map = input_map(fit)?;
    Ok(map
        .iter()
        .zip(fit.quantities())
        .map(|(&v, f)| {
            if v < 3 {
                return match inputs[v] {
                    Some(x) => Input::Fixed(x),
                    None => Input::Param(v),
                };
            }
            if let [Some(n), Some(k), Some(q)] = inputs {
                // `input_map` accepted the name, so the quantity exists.
                let v = crate::derived::TABLE.value(f, n, k, q);
                return Input::Fixed(v.unwrap_or(f64::NAN));
            }
            Input::Param(v)
        })
        .collect())
}

/// One function from a fit in `target`'s language.
fn function(target: Target, spec: &FnSpec, printer: &mut Printer) -> Result<String> {
    let feature_inputs = feature_inputs(spec.fit, spec.inputs)?;
    let (dag, root, simplified) = if target.form == Form::Simplified {
        let formula = crate::formula::formula(spec.fit)?;
        formula.check(spec.fit)?;
        let (dag, root) = Dag::from_formula(&formula.expr, &feature_inputs);
        (dag, root, Some(formula))
    } else {
        let (dag, root) = Dag::build(&spec.fit.program, &feature_inputs);
        (dag, root, None)
    };
    let simplified = simplified.map(|f| (f.max_rel_diff, f.points));
    if target.lang.syntax().is_f32() {
        shader_function(target.lang, spec, &dag, root, simplified, printer)
    } else {
        Ok(rust_function(spec, &dag, root, simplified, printer))
    }
}

/// A WGSL or GLSL function, its f32 error measured on what it computes.
fn shader_function(
    lang: Lang,
    spec: &FnSpec,
    dag: &Dag,
    root: super::dag::Id,
    simplified: Option<(f64, usize)>,
    printer: &mut Printer,
) -> Result<String> {
    let low = shader::lower(dag, root, spec.inputs);
    shader::check_literals(&low)?;
    // Within the check budget of a formula (points times operations), as `formula` checks.
    let count = (crate::formula::CHECK_BUDGET / (2 * low.ops() + 1))
        .clamp(crate::formula::MIN_CHECK_POINTS, F32_POINTS);
    let (pts, where_) = match &spec.over {
        Some((m, text)) => (m.random_points(count, 15), text.clone()),
        None => (
            spec.fit.random_points(count, 15),
            format!("its domain ({})", spec.fit.domain_text()),
        ),
    };
    let want = spec.fit.eval(&pts)?;
    let got = pts.iter().map(|m| low.eval_f32([m.n, m.k, m.q]));
    let worst = crate::formula::max_rel_diff(got, &want);
    printer.uses(low.helpers());
    let fig = Figures {
        ops: low.ops(),
        derived_ops: 0,
        exactness: Exactness::F32 {
            max_rel_err: worst,
            points: pts.len(),
            over: where_,
            simplified: simplified.is_some(),
        },
    };
    Ok(shader::function(
        lang,
        spec.name,
        &(spec.doc)(&fig),
        &low,
        spec.inputs,
    ))
}

/// A Rust function computing what the engine computes, in the same order.
fn rust_function(
    spec: &FnSpec,
    dag: &Dag,
    root: super::dag::Id,
    simplified: Option<(f64, usize)>,
    printer: &mut Printer,
) -> String {
    let vars = var_names();
    let b = body(dag, root, &vars);
    printer.uses(b.helpers.iter().copied());
    let derived: BTreeSet<usize> = b
        .used_params
        .iter()
        .filter(|&&v| v >= 3)
        .map(|v| v - 3)
        .collect();
    let (pre, reads, derived_ops) = quantities::rust(&crate::derived::TABLE, &derived, spec.inputs);
    let params: Vec<String> = (0..3)
        .filter(|&i| spec.inputs[i].is_none())
        .map(|i| {
            let used = b.used_params.contains(&i) || reads.contains(&i);
            format!("{}{}: f64", if used { "" } else { "_" }, vars[i])
        })
        .collect();
    let mut allow = vec!["clippy::approx_constant"];
    if b.self_subtraction {
        allow.push("clippy::eq_op");
    }
    let fig = Figures {
        ops: b.ops,
        derived_ops,
        exactness: match simplified {
            None => Exactness::Exact,
            Some((max_rel_diff, points)) => Exactness::Simplified {
                max_rel_diff,
                points,
            },
        },
    };
    format!(
        "{}#[allow({})]\npub fn {}({}) -> f64 {{\n{pre}{}}}\n",
        (spec.doc)(&fig),
        allow.join(", "),
        spec.name,
        params.join(", "),
        b.text
    )
}

/// Generates the Rust source for `fits` (and `scene`), optionally wrapped in `pub mod module`,
/// bit-for-bit the engine's arithmetic.
pub fn generate(fits: &[FitInfo], scene: Option<&Scene>, module: Option<&str>) -> Result<String> {
    generate_for(fits, scene, module, Target::default())
}

/// A name the target language can take: WGSL reserves identifiers that start with `__`, GLSL
/// every identifier that holds `__` or starts with `gl_`; and no generated name may start with
/// `normfit`, the helpers' prefix. (Every generated name carries a prefix or suffix of its
/// own, `coef_`, `_COEF`, `_sample`, `_pdf`, `_SAMPLING_`, so none is a keyword.)
fn check_name(target: Target, name: &str, what: &str) -> Result<()> {
    let bad = target.lang.syntax().reserved(name).or_else(|| {
        name.to_ascii_lowercase()
            .starts_with("normfit")
            .then_some("a name not starting with 'normfit' (the helpers' prefix)")
    });
    match bad {
        Some(allowed) => Err(Error::param(
            what,
            format!("'{}'", crate::io::short(name)),
            allowed,
        )),
        None => Ok(()),
    }
}

/// Generates the source for `fits` (and `scene`) in `target`'s language: Rust (optionally in
/// `pub mod module`), WGSL or GLSL (no module, no dispatcher: one function per fit, each
/// stating its domain).
pub fn generate_for(
    fits: &[FitInfo],
    scene: Option<&Scene>,
    module: Option<&str>,
    target: Target,
) -> Result<String> {
    let syn = target.lang.syntax();
    if !syn.has_modules() && module.is_some() {
        return Err(Error::ModuleFor {
            module: module.unwrap_or_default().to_string(),
            lang: target.lang.name().to_string(),
        });
    }
    if target.samplers == Samplers::With && scene.is_none() {
        return Err(Error::SamplingWithoutScene);
    }
    let mut printer = Printer::new(target.lang);
    let items = match scene {
        None => fit_items(fits, target, &mut printer)?,
        Some(scene) => scene_items(fits, scene, target, &mut printer)?,
    };
    let items = printer.finish(items);
    let sources: Vec<String> = fits
        .iter()
        .map(|f| format!("`{}`", doc_text(&f.fit.shown_path())))
        .collect();
    let mut header = if syn.is_f32() {
        shader_header(syn)
    } else {
        HEADER.to_string()
    };
    if target.samplers == Samplers::With {
        header += "// With importance samplers of the scene's lobes (--sampling): each states how close its\n// density is to the lobe's; the pdf it returns is the density of what it samples.\n";
    }
    let out = format!("{header}// Fits: {}.\n", sources.join(", "));
    Ok(syn.finish(in_module(out, &items.join("\n"), module)?))
}

/// `body` after `header`, inside `pub mod module` when one is named.
fn in_module(mut out: String, body: &str, module: Option<&str>) -> Result<String> {
    match module {
        None => {
            out.push('\n');
            out += body;
        }
        Some(m) => {
            let m = ident(m, "module")?;
            let _ = write!(
                out,
                "\n/// Normalization coefficients generated by normfit.\npub mod {m} {{\n"
            );
            for line in body.lines() {
                if line.is_empty() {
                    out.push('\n');
                } else {
                    let _ = writeln!(out, "    {line}");
                }
            }
            out += "}\n";
        }
    }
    Ok(out)
}

/// Without a scene: one function per fit, and in Rust the dispatcher.
fn fit_items(fits: &[FitInfo], target: Target, printer: &mut Printer) -> Result<Vec<String>> {
    let mut items = Vec::new();
    let mut seen = BTreeSet::new();
    for info in fits {
        let f = &info.fit;
        let name = format!("coef_{}", fit_ident(&f.name)?);
        check_name(target, &name, "fit file name")?;
        if !seen.insert(name.clone()) {
            return Err(Error::param(
                "fits",
                &f.name,
                "fit files with distinct names",
            ));
        }
        let before = crate::simplify::program_ops(&f.program);
        let doc = |fig: &Figures| {
            format!(
                "/// Energy-normalization coefficient `coef(n, k, Q)`: the fit `{}`.\n///\n{}",
                f.name,
                fit_doc(info, before, fig)
            )
        };
        let spec = FnSpec {
            name: &name,
            doc: &doc,
            fit: f,
            inputs: [None; 3],
            over: None,
        };
        items.push(function(target, &spec, printer)?);
    }
    if target.lang.syntax().has_options() {
        items.push(dispatcher(fits));
        printer.uses([Helper::Within]);
    }
    Ok(items)
}

/// For a scene: its names checked, a constant per fixed material, a function per textured one,
/// and with `Samplers::With` each material's sampler.
fn scene_items(
    fits: &[FitInfo],
    scene: &Scene,
    target: Target,
    printer: &mut Printer,
) -> Result<Vec<String>> {
    check_scene_names(scene, target)?;
    let mut items = Vec::new();
    for m in &scene.materials {
        items.push(fixed_item(m, fits, scene.fixed, target.lang.syntax()).map_err(at(m))?);
    }
    for m in &scene.textured {
        let choice = scene::choose(m, fits)?;
        let info = choice.info;
        let name = format!("coef_{}", m.ident);
        let before = crate::simplify::program_ops(&info.fit.program);
        let doc = |fig: &Figures| scene::textured_doc(m, &choice, &fit_doc(info, before, fig));
        let over = format!(
            "its ranges (n = {}, k = {}, Q = {})",
            m.n.text(),
            m.k.text(),
            m.q.text()
        );
        let spec = FnSpec {
            name: &name,
            doc: &doc,
            fit: &info.fit,
            inputs: [m.n.fixed(), m.k.fixed(), m.q.fixed()],
            over: Some((m, over)),
        };
        items.push(function(target, &spec, printer).map_err(at(m))?);
    }
    if target.samplers == Samplers::With {
        items.extend(sampler_items(scene, printer)?);
    }
    Ok(items)
}

/// A code-generation error (a constant no f32 holds, ...) named after the material it came
/// from: `scene material 'car_paint': the constant 1.82e299 is not a finite f32`.
fn at(m: &SceneMaterial) -> impl Fn(Error) -> Error + '_ {
    move |e| match e {
        Error::Data { origin, message } if origin == "codegen" => Error::data(
            format!("scene material '{}'", crate::io::short(&m.name)),
            message,
        ),
        other => other,
    }
}

/// Every name a material gives the output, checked once for the language.
fn check_scene_names(scene: &Scene, target: Target) -> Result<()> {
    for m in scene.materials.iter().chain(&scene.textured) {
        let up = m.ident.to_ascii_uppercase();
        let mut names = vec![format!("{up}_COEF"), format!("coef_{}", m.ident)];
        if target.samplers == Samplers::With {
            names.extend([
                format!("{}_sample", m.ident),
                format!("{}_pdf", m.ident),
                format!("{up}_SAMPLING_CDF"),
            ]);
        }
        for n in names {
            check_name(target, &n, "scene material name")
                .map_err(|e| Error::data("scene", format!("material '{}': {e}", m.ident)))?;
        }
    }
    Ok(())
}

/// A fixed material's constant (with `FixedValue::Exact` it needs no fit).
fn fixed_item(
    m: &SceneMaterial,
    fits: &[FitInfo],
    fixed: FixedValue,
    syn: &dyn Syntax,
) -> Result<String> {
    let choice = match scene::choose(m, fits) {
        Ok(c) => Some(c),
        Err(_) if fixed == FixedValue::Exact => None,
        Err(e) => return Err(e),
    };
    let c = scene::fixed_constant(m, choice.as_ref(), fixed)?;
    // In f32 the comment also states the value the shader holds.
    let rounding = if syn.is_f32() {
        let v32 = f64::from(c.value as f32);
        format!(
            "/// f32: {} (relative rounding {:.1e}).\n",
            crate::io::fmt_f64(v32),
            ((v32 - c.value) / c.value).abs()
        )
    } else {
        String::new()
    };
    let value = syn.literal(c.value)?;
    Ok(format!(
        "{}{rounding}{}",
        c.doc,
        syn.constant(&c.name, &value)
    ))
}

/// Each material's importance sampler, the reflected pdf where a material needs it, and the
/// language's select helper.
fn sampler_items(scene: &Scene, printer: &mut Printer) -> Result<Vec<String>> {
    let lang = printer.lang();
    let mut items = Vec::new();
    let all: Vec<&SceneMaterial> = scene.materials.iter().chain(&scene.textured).collect();
    for m in &all {
        let s = sampling::MaterialSampler::new(m).map_err(at(m))?;
        if s.sample.uses_expm1() {
            printer.uses([Helper::Expm1]);
        }
        items.push(s.source(lang, m).map_err(at(m))?);
    }
    if all.iter().any(|m| m.use_ != crate::furnace::Use::Phong) {
        items.push(sampling::reflected_pdf(lang));
    }
    if let Some(helper) = lang.syntax().select_helper() {
        items.push(helper.to_string());
    }
    Ok(items)
}

fn shader_header(syn: &dyn Syntax) -> String {
    format!(
        "// Energy-normalization coefficients coef(n, k, Q) of the angle-based specular lobe
// F(x) = cos^k(a x) (Zavalniuk, Romanyuk, Prozor, Snigur, 2023), fitted by normfit.
// Generated by `normfit codegen --lang {}`; do not edit. f32 arithmetic; each function
// states its measured error against the engine's f64 program.{}
",
        syn.name(),
        syn.header_note()
    )
}

/// The order the dispatcher tries fits in: the most accurate first (the lowest max energy
/// error over its own domain, as a scene's materials are served), `--fits` order on ties and
/// for fits without a figure.
fn by_accuracy(fits: &[FitInfo]) -> Vec<&FitInfo> {
    let mut v: Vec<&FitInfo> = fits.iter().collect();
    v.sort_by(|a, b| {
        let key = |f: &FitInfo| {
            if f.max_energy_error.is_nan() {
                f64::INFINITY
            } else {
                f.max_energy_error
            }
        };
        key(a).total_cmp(&key(b))
    });
    v
}

fn dispatcher(fits: &[FitInfo]) -> String {
    let fits = by_accuracy(fits);
    let mut s = String::from(
        "/// `coef(n, k, Q)` from the most accurate fit (the lowest max energy error over its own\n/// domain) whose training domain holds the point; `None` outside every domain (and for NaN).\n///\n",
    );
    for info in &fits {
        let _ = writeln!(
            s,
            "/// * `coef_{}`: {}",
            fit_ident(&info.fit.name).unwrap_or_default(),
            info.fit.domain_text()
        );
    }
    let _ = writeln!(s, "pub fn coef(n: f64, k: f64, q: f64) -> Option<f64> {{");
    for info in &fits {
        let f = &info.fit;
        let cond: Vec<String> = Param::ALL
            .iter()
            .filter_map(|&p| {
                let v = p.name();
                f.range(p).map(|(lo, hi)| {
                    let lo = if p == Param::N && f.needs_n_above_k() {
                        "k + 1.0".to_string()
                    } else {
                        literal(lo)
                    };
                    format!("within({v}, {lo}, {})", literal(hi))
                })
            })
            .collect();
        let call = format!("coef_{}(n, k, q)", fit_ident(&f.name).unwrap_or_default());
        if cond.is_empty() {
            let _ = writeln!(s, "    return Some({call});");
            continue;
        }
        let _ = writeln!(
            s,
            "    if {} {{\n        return Some({call});\n    }}",
            cond.join(" && ")
        );
    }
    s += "    None\n}\n";
    s
}
