//! `normfit codegen`: standalone Rust normalization functions from fits, and for a scene only
//! what the scene needs.
//!
//! Without a scene: one `pub fn coef_<stem>(n, k, q) -> f64` per fit and a dispatcher
//! `pub fn coef(n, k, q) -> Option<f64>` that picks, of the fits whose training domain holds the
//! point, the most accurate (the lowest max energy error over its own domain).
//! With a scene: a `pub const <NAME>_COEF` per fixed material, a function specialized to each
//! textured material (fixed parameters folded in as constants, only the fit that covers its
//! ranges), and nothing else: no dispatcher, no unused fit, no unused helper. With `--sampling`,
//! each material's importance sampler too (`sampling`, [`MaterialSampler`]).
//!
//! The generated code computes exactly what the engine computes: the same operations in the same
//! order, simplified only where the result is bit-for-bit the same (`dag`).

mod dag;
mod emit;
pub mod family;
mod kernel;
mod quantities;
mod sampling;
mod scene;
mod shader;
mod syntax;

use crate::accuracy;
use crate::error::{Error, Result};
use crate::integral::Normalization;
use crate::record::Fit;
use dag::{Dag, Input};
use emit::{Helper, body, wrap};
pub use kernel::Float;
pub use sampling::{F32Error, MaterialSampler, SamplerFigures};
pub use scene::{FixedValue, Param, Scene, SceneMaterial};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;
pub use syntax::Lang;
use syntax::Syntax;

/// A fit with the figures its doc comment quotes.
#[derive(Debug, Clone)]
pub struct FitInfo {
    /// The fit.
    pub fit: Fit,
    /// Max energy error over its Table 2 cells inside its domain (as in the report).
    pub max_energy_error: f64,
    /// Those cells, in words.
    pub cells_text: String,
}

impl FitInfo {
    /// A fit with its max energy error over the Table 2 cells of its Q range; a typed error if
    /// codegen cannot take its inputs.
    pub fn new(fit: Fit) -> Result<FitInfo> {
        // Its name lands in identifiers and comments: only a plain file stem is taken.
        fit_ident(&fit.name).map_err(|e| Error::data(fit.path.display(), e))?;
        if fit.program.has_custom() {
            return Err(Error::data(
                fit.path.display(),
                "the program calls a function made at run time (make_function): no code can be generated for it",
            ));
        }
        input_map(&fit)?;
        let cells = accuracy::domain_cells(&fit)?;
        Ok(FitInfo {
            max_energy_error: accuracy::max_energy_error(&fit, &cells)?,
            cells_text: accuracy::cells_text(&cells),
            fit,
        })
    }
}

/// Loads fits and computes their max energy error over the Table 2 cells of their Q range.
pub fn load_fits(paths: &[PathBuf]) -> Result<Vec<FitInfo>> {
    if paths.is_empty() {
        return Err(Error::param("fits", "(none)", "at least one fit file"));
    }
    paths.iter().map(|p| FitInfo::new(Fit::load(p)?)).collect()
}

/// The generated function's variables: its parameters n, k, q, then the derived quantities
/// ([`crate::derived::QUANTITIES`]), variable `3 + i` being quantity `i`.
fn var_names() -> Vec<&'static str> {
    let params = crate::derived::Param::ALL.iter().map(|p| p.name());
    params
        .chain(crate::derived::QUANTITIES.iter().map(|q| q.name))
        .collect()
}

/// The variable of each of the fit's features (by the data column behind it): a parameter, or
/// a derived quantity that is a column.
fn input_map(fit: &Fit) -> Result<Vec<usize>> {
    use crate::derived::{Param, TABLE};
    fit.quantities()
        .into_iter()
        .map(|c| {
            let name = if c == "Q" { "q" } else { c };
            let param = Param::ALL.iter().position(|p| p.name() == name);
            param
                .or_else(|| TABLE.column_index(name).map(|i| 3 + i))
                .ok_or_else(|| {
                    Error::data(
                        fit.path.display(),
                        format!(
                            "column '{c}': codegen supports n, k, Q and {}",
                            TABLE.columns().join(", ")
                        ),
                    )
                })
        })
        .collect()
}

/// A Rust identifier from a name: lowercase letters, digits and underscores, not starting with
/// a digit.
/// Rust's keywords (strict, reserved and 2024-edition), which no generated name may be.
const KEYWORDS: [&str; 52] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

/// The lowercase Rust identifier of a name from input: it must be one already (ASCII letters,
/// digits and `_`, not starting with a digit, not `_` alone, not a keyword), or a typed error
/// names it. A name from input never becomes code any other way.
fn ident(name: &str, what: &str) -> Result<String> {
    let s = name.to_ascii_lowercase();
    let word = !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s != "_";
    if !word || KEYWORDS.contains(&s.as_str()) {
        return Err(Error::param(
            what,
            format!("'{}'", crate::io::short(&emit::doc_text(name))),
            "a Rust identifier (ASCII letters, digits and '_', not starting with a digit) that is not a keyword",
        ));
    }
    Ok(s)
}

/// A fit's function suffix: its file stem, which must be ASCII letters, digits and `_` (it
/// follows `coef_`, so a leading digit or a keyword is fine).
fn fit_ident(name: &str) -> Result<String> {
    let s = name.to_ascii_lowercase();
    if s.is_empty() || !s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(Error::param(
            "fit file name",
            format!("'{}'", crate::io::short(&emit::doc_text(name))),
            "a file stem of ASCII letters, digits and '_' (it names the function coef_<stem>)",
        ));
    }
    Ok(s)
}

const HEADER: &str =
    "// Energy-normalization coefficients coef(n, k, Q) of the angle-based specular lobe
// F(x) = cos^k(a x) (Zavalniuk, Romanyuk, Prozor, Snigur, 2023), fitted by normfit.
// Generated by `normfit codegen`; do not edit. Standalone: no dependencies, no allocation,
// no panics, no unsafe.
";

/// The valid uses of a coefficient of `norm`, stated precisely, as doc-comment lines.
pub fn uses_doc(norm: Normalization) -> &'static str {
    match norm {
        Normalization::Paper => {
            "/// Valid uses. The coefficient is the projected-area normalization of the lobe around its
/// axis, integral over the hemisphere of coef F(theta) cos(theta) d omega = 1, so it serves:
///
/// * a Phong lobe around the mirror direction r of the view: f = coef F(angle(r, l)); its
///   directional albedo is 1 at normal incidence (`normfit furnace --use phong`);
/// * the NDF of a microfacet BRDF, D(h) = coef F(theta_h) in f = D G F / (4 cos_i cos_o);
///   with G = F = 1 the albedo is 1 at normal incidence when the lobe ends before
///   theta_h = 45 degrees, as narrow lobes do (`normfit furnace --use microfacet`).
///
/// Not valid: the plain BRDF f = coef F(theta_h) without the microfacet factors creates
/// energy (albedo 3.77 at normal incidence for n = 50, k = 3, Q = 0.5); that form needs
/// `normfit coef --use blinn-brdf`."
        }
        Normalization::BlinnBrdf => {
            "/// Valid use. The coefficient normalizes the plain BRDF f = c F(theta_h) (theta_h the angle
/// between N and H): integral over the hemisphere of c F(theta_h(o)) cos(theta_o) d omega_o = 1
/// with the view along the normal (theta_h = theta_o / 2), so its albedo is 1 at normal
/// incidence (`normfit furnace --use blinn-brdf`). It is not the coefficient of a Phong lobe
/// or of a microfacet NDF (those take the paper's coefficient)."
        }
    }
}

/// What a function's comment says of its arithmetic.
#[derive(Debug, Clone, PartialEq)]
pub enum Exactness {
    /// Bit-for-bit the engine's (Rust, the program's DAG).
    Exact,
    /// The simplified formula: within `max_rel_diff` of the engine's program on `points` points.
    Simplified {
        /// Largest relative difference.
        max_rel_diff: f64,
        /// Points compared.
        points: usize,
    },
    /// Shader f32 arithmetic: within `max_rel_err` of the engine's f64 program on `points`
    /// random points of `over`.
    F32 {
        /// Largest relative difference.
        max_rel_err: f64,
        /// Points compared.
        points: usize,
        /// Where (the fit's domain, or a material's ranges).
        over: String,
        /// Whether the formula was simplified first.
        simplified: bool,
    },
}

/// The operation counts and arithmetic a function's comment states.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// Operations emitted for the formula.
    pub ops: usize,
    /// Operations for the derived inputs.
    pub derived_ops: usize,
    /// Its arithmetic.
    pub exactness: Exactness,
}

fn fit_doc(info: &FitInfo, ops_before: usize, fig: &Figures) -> String {
    let f = &info.fit;
    let derived_ops = fig.derived_ops;
    let mut d = String::new();
    let _ = writeln!(
        d,
        "/// Source: `{}` (engine {}, random_state {}, population {}, {}).",
        emit::doc_text(&f.shown_path()),
        emit::doc_text(&f.record.engine),
        f.record.random_state.map_or("?".into(), |s| s.to_string()),
        f.record.settings.population_size,
        f.generations_text()
    );
    let _ = writeln!(
        d,
        "///\n/// * R^2 on its training data: {:.12}\n/// * Max energy error |coef * 2 pi * Int - 1| ({} normalization) over its domain's\n///   {}: {}",
        f.record.r2,
        f.record.normalization.name(),
        info.cells_text,
        if info.max_energy_error.is_nan() {
            "not defined (its domain holds no such point)".to_string()
        } else {
            format!("{:.4}", info.max_energy_error)
        }
    );
    let _ = writeln!(d, "/// * Domain (training ranges): {}", f.domain_text());
    match &fig.exactness {
        Exactness::Exact if derived_ops > 0 => {
            let _ = writeln!(
                d,
                "/// * Operations: {ops_before} in the program + {derived_ops} for its derived inputs = {}; {} + {derived_ops} = {}\n///   after simplification (constant folding, exact identities, shared subexpressions); the\n///   result is bit-for-bit the engine's.",
                ops_before + derived_ops,
                fig.ops,
                fig.ops + derived_ops
            );
        }
        Exactness::Exact => {
            let _ = writeln!(
                d,
                "/// * Operations: {ops_before} in the program, {} after simplification (constant folding,\n///   exact identities, shared subexpressions); the result is bit-for-bit the engine's.",
                fig.ops
            );
        }
        Exactness::Simplified {
            max_rel_diff,
            points,
        } => {
            let _ = writeln!(
                d,
                "/// * Operations: {ops_before} in the program, {} in its simplified formula (`normfit formula`:\n///   like terms collected, proven divisions plain){}; within {max_rel_diff:.1e} (relative) of the\n///   engine's program on {points} points of its domain (its training rows and random points).",
                fig.ops,
                if derived_ops > 0 {
                    format!(", + {derived_ops} for its derived inputs")
                } else {
                    String::new()
                }
            );
        }
        Exactness::F32 {
            max_rel_err,
            points,
            over,
            simplified,
        } => {
            let _ = writeln!(
                d,
                "/// * Operations: {ops_before} in the program, {} here{} (derived inputs included).\n/// * f32: largest relative difference from the engine's f64 program {max_rel_err:.1e} over {points}\n///   random points of {over}\n///   (IEEE f32 arithmetic, measured in Rust; a GPU's log, exp, sqrt and asin may add a few ulps).",
                fig.ops + derived_ops,
                if *simplified {
                    ", simplified as by `normfit formula`"
                } else {
                    ""
                },
            );
        }
    }
    let _ = writeln!(
        d,
        "///\n{}\n///\n/// The program, in gplearn syntax:\n///\n/// ```text",
        uses_doc(f.record.normalization)
    );
    for line in wrap(&f.program.to_gplearn(Some(f.features())), 96) {
        let _ = writeln!(d, "/// {line}");
    }
    let _ = writeln!(d, "/// ```");
    d
}

/// What to generate: the language, and whether from the simplified formula.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Target {
    /// The language.
    pub lang: Lang,
    /// Emit the simplified formula (`normfit formula`) instead of the bit-exact program.
    pub simplify: bool,
    /// Also emit each scene material's importance sampler (`sampling`); needs a scene.
    pub sampling: bool,
}

/// Random points a shader function's f32 error is measured on.
const F32_POINTS: usize = 10_000;

/// One function from a fit, with parameters n, k, q where `inputs` leaves them free; `over`
/// says where its f32 error is measured (`None`: the fit's domain).
#[allow(clippy::too_many_arguments)]
fn function(
    target: Target,
    name: &str,
    doc: &dyn Fn(&Figures) -> String,
    fit: &Fit,
    inputs: [Option<f64>; 3],
    over: Option<(&SceneMaterial, String)>,
    helpers: &mut BTreeSet<Helper>,
    shader_helpers: &mut BTreeSet<shader::Helper>,
) -> Result<String> {
    let map = input_map(fit)?;
    let feature_inputs: Vec<Input> = map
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
        .collect();
    let (dag, root, simplified) = if target.simplify {
        let formula = crate::formula::formula(fit)?;
        formula.check(fit)?;
        let (dag, root) = Dag::from_formula(&formula.expr, &feature_inputs);
        (dag, root, Some(formula))
    } else {
        let (dag, root) = Dag::build(&fit.program, &feature_inputs);
        (dag, root, None)
    };
    if target.lang.syntax().is_f32() {
        let low = shader::lower(&dag, root, inputs);
        shader::check_literals(&low)?;
        let (pts, where_) = match &over {
            Some((m, text)) => (m.random_points(F32_POINTS, 15), text.clone()),
            None => (
                fit.random_points(F32_POINTS, 15),
                format!("its domain ({})", fit.domain_text()),
            ),
        };
        let want = fit.eval(&pts)?;
        let got = pts.iter().map(|m| low.eval_f32([m.n, m.k, m.q]));
        let worst = crate::formula::max_rel_diff(got, &want);
        shader_helpers.extend(low.helpers());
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
        return Ok(shader::function(
            target.lang,
            name,
            &doc(&fig),
            &low,
            inputs,
        ));
    }
    let vars = var_names();
    let b = body(&dag, root, &vars);
    helpers.extend(b.helpers.iter().copied());
    let derived: BTreeSet<usize> = b
        .used_params
        .iter()
        .filter(|&&v| v >= 3)
        .map(|v| v - 3)
        .collect();
    let (pre, reads, derived_ops) = quantities::rust(&crate::derived::TABLE, &derived, inputs);
    let params: Vec<String> = (0..3)
        .filter(|&i| inputs[i].is_none())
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
            Some(f) => Exactness::Simplified {
                max_rel_diff: f.max_rel_diff,
                points: f.points,
            },
        },
    };
    Ok(format!(
        "{}#[allow({})]\npub fn {name}({}) -> f64 {{\n{pre}{}}}\n",
        doc(&fig),
        allow.join(", "),
        params.join(", "),
        b.text
    ))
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
        return Err(Error::param(
            "module",
            module.unwrap_or_default(),
            "only with --lang rust (WGSL and GLSL have no modules)",
        ));
    }
    if target.sampling && scene.is_none() {
        return Err(Error::param(
            "sampling",
            "(no scene)",
            "--sampling with --scene (samplers are made for a scene's materials)",
        ));
    }
    let mut items: Vec<String> = Vec::new();
    let mut helpers = BTreeSet::new();
    let mut shader_helpers = BTreeSet::new();
    match scene {
        None => {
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
                items.push(function(
                    target,
                    &name,
                    &doc,
                    f,
                    [None; 3],
                    None,
                    &mut helpers,
                    &mut shader_helpers,
                )?);
            }
            if syn.has_options() {
                items.push(dispatcher(fits));
                helpers.insert(Helper::Within);
            }
        }
        Some(scene) => {
            // Every name a material gives the output, checked once for the language.
            for m in scene.materials.iter().chain(&scene.textured) {
                let up = m.ident.to_ascii_uppercase();
                let mut names = vec![format!("{up}_COEF"), format!("coef_{}", m.ident)];
                if target.sampling {
                    names.extend([
                        format!("{}_sample", m.ident),
                        format!("{}_pdf", m.ident),
                        format!("{up}_SAMPLING_CDF"),
                    ]);
                }
                for n in names {
                    check_name(target, &n, "scene material name").map_err(|e| {
                        Error::data("scene", format!("material '{}': {e}", m.ident))
                    })?;
                }
            }
            for m in &scene.materials {
                // With --fixed exact a fixed material needs no fit.
                let choice = match scene::choose(m, fits) {
                    Ok(c) => Some(c),
                    Err(_) if scene.fixed == FixedValue::Exact => None,
                    Err(e) => return Err(e),
                };
                let c = scene::fixed_constant(m, choice.as_ref(), scene.fixed)?;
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
                items.push(format!(
                    "{}{rounding}{}",
                    c.doc,
                    syn.constant(&c.name, &value)
                ));
            }
            for m in &scene.textured {
                let choice = scene::choose(m, fits)?;
                let info = choice.info;
                let fixed = [m.n.fixed(), m.k.fixed(), m.q.fixed()];
                let name = format!("coef_{}", m.ident);
                let before = crate::simplify::program_ops(&info.fit.program);
                let doc =
                    |fig: &Figures| scene::textured_doc(m, &choice, &fit_doc(info, before, fig));
                let over = format!(
                    "its ranges (n = {}, k = {}, Q = {})",
                    m.n.text(),
                    m.k.text(),
                    m.q.text()
                );
                items.push(function(
                    target,
                    &name,
                    &doc,
                    &info.fit,
                    fixed,
                    Some((m, over)),
                    &mut helpers,
                    &mut shader_helpers,
                )?);
            }
            if target.sampling {
                let all: Vec<&SceneMaterial> =
                    scene.materials.iter().chain(&scene.textured).collect();
                for m in &all {
                    let s = sampling::MaterialSampler::new(m)?;
                    if s.sample.uses_expm1() {
                        shader_helpers.insert(shader::Helper::Expm1);
                    }
                    items.push(s.source(target.lang, m)?);
                }
                if all.iter().any(|m| m.use_ != crate::furnace::Use::Phong) {
                    items.push(sampling::reflected_pdf(target.lang));
                }
                if let Some(helper) = syn.select_helper() {
                    items.push(helper.to_string());
                }
            }
        }
    }
    if !syn.is_f32() {
        for h in helpers {
            items.push(h.source().to_string());
        }
    } else {
        // GLSL calls only what is declared above: the helpers go first.
        let helpers: Vec<String> = shader_helpers
            .into_iter()
            .map(|h| shader::helper(target.lang, h))
            .collect();
        items.splice(0..0, helpers);
    }
    let body = items.join("\n");
    let sources: Vec<String> = fits
        .iter()
        .map(|f| format!("`{}`", emit::doc_text(&f.fit.shown_path())))
        .collect();
    let mut header = if syn.is_f32() {
        shader_header(syn)
    } else {
        HEADER.to_string()
    };
    if target.sampling {
        header += "// With importance samplers of the scene's lobes (--sampling): each states how close its\n// density is to the lobe's; the pdf it returns is the density of what it samples.\n";
    }
    let mut out = format!("{header}// Fits: {}.\n", sources.join(", "));
    match module {
        None => {
            out.push('\n');
            out += &body;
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
    Ok(syn.finish(out))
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
        let cond: Vec<String> = [("n", "n"), ("k", "k"), ("Q", "q")]
            .iter()
            .filter_map(|&(p, v)| {
                f.range(p).map(|(lo, hi)| {
                    let lo = if p == "n" && f.needs_n_above_k() {
                        "k + 1.0".to_string()
                    } else {
                        emit::literal(lo)
                    };
                    format!("within({v}, {lo}, {})", emit::literal(hi))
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
