//! `normfit codegen --fits FILE.json [FILE.json ...] [--scene SCENE.json] [--lang rust|wgsl|glsl]
//! [--simplify] [--sampling] [--module NAME] [--max-ops N] --out FILE`

use normfit::Result;
use normfit::codegen::{self, FixedValue, Form, Lang, Samplers, Scene, Target};
use std::path::PathBuf;

const SCENE_HELP: &str = "What it emits, by the fits given:

  the lobe's fits (coef of n, k, Q), no scene: pub fn coef_<stem>(n, k, q) per fit, its domain and measured energy \
error in its comment (--lang wgsl or glsl: f32, the f32 error stated);
  the lobe's fits with --scene: only what the scene's materials need (a constant per fixed material, a \
specialized function per textured one), each naming the fit that serves it; --sampling adds their samplers;
  a family's fits (ggx-dfg's A and B, ggx-albedo's E, ggx-albedo-avg's E_avg): one function per output, named \
<family>_<output> (ggx_dfg_a(n_dot_v, roughness)), over the family's parameters, computing the derived inputs it \
reads, its domain and largest error against the exact integral (f64 and f32) in its comment; --scene, --sampling, \
--fixed and --module serve the lobe only;
  ggx-dfg's A and B together: also F_AB(perceptual_roughness, NoV), both in Bevy's shape, their inputs computed \
once, with its domain and both errors stated;
  --max-ops N: each fit served by the most accurate member of its front within N operations.

Scene file (--scene): a JSON object with 'materials' (fixed materials: a constant each) \
and/or 'textured' (a specialized function each), each a list of materials:

  {\"materials\": [{\"name\": \"brushed_steel\", \"n\": 120, \"k\": 3, \"Q\": 0.6}],
   \"textured\": [{\"name\": \"car_paint\", \"n\": [20, 400], \"k\": 2, \"Q\": [0.5, 0.7], \"use\": \"microfacet\"}]}

Fields of a material: name (a Rust identifier, not a keyword; for GLSL without '__'; the constant is <NAME>_COEF, the function \
coef_<name>), n (> 0), k (> 0), Q (0 < Q < 1): each a number, or [lo, hi] under 'textured'; use (optional): \
phong (default), microfacet or blinn-brdf, the coefficient the material needs. Any other field is an error.

Each material is checked against every fit's whole domain (n, k, Q ranges and its n >= k + 1 rule); of the \
fits that cover it, the one with the lowest energy error at the material (against the exact coefficient) \
serves it, and the generated comment says which and why. With --fixed exact a fixed material needs no fit (it \
holds the exact coefficient).

--sampling adds, for every material, its importance sampler: <name>_sample(u1, u2) (the direction in the lobe's frame \
and its density per solid angle; a textured material's takes its ranges first) and <name>_pdf(cos_theta), and \
normfit_reflected_pdf(pdf_h, i_dot_h) when a material samples half vectors (microfacet, blinn-brdf). Each sampler \
draws from a piecewise-linear density that follows the lobe (its comment states how closely) and returns exactly the \
density of what it draws.";

#[derive(Debug, clap::Args)]
#[command(after_long_help = SCENE_HELP, after_help = SCENE_HELP)]
pub struct Args {
    /// Fit files; a lobe fit gives `coef_<stem>(n, k, q)` (without a scene), a family's fit
    /// `<family>_<output>(params)` (see below).
    #[arg(long, num_args = 1.., required = true)]
    fits: Vec<PathBuf>,
    /// A scene: emit only what its materials need.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Wrap the output in `pub mod NAME` (Rust only).
    #[arg(long)]
    module: Option<String>,
    /// Output language: rust (f64, bit-for-bit the engine's), wgsl or glsl (f32; each function
    /// states its measured error). [default: rust]
    #[arg(long, value_enum)]
    lang: Option<Lang>,
    /// Emit the simplified formula (`normfit formula`) instead of the bit-exact program.
    #[arg(long)]
    simplify: bool,
    /// Also emit, for each material of the scene, its importance sampler:
    /// `<name>_sample(u1, u2)` (direction and pdf) and `<name>_pdf(cos_theta)` (needs --scene).
    #[arg(long, requires = "scene")]
    sampling: bool,
    /// Each fit served by the most accurate member of its front (fit --preset front or
    /// --pareto) within N operations as evaluated; the generated comments say which.
    #[arg(long, value_parser = clap::value_parser!(u64).range(0..=1_000_000))]
    max_ops: Option<u64>,
    /// Output file ('-' for stdout).
    #[arg(long)]
    out: PathBuf,
    /// What fixed materials' constants hold: fit (the serving fit's value, as textured
    /// materials compute it) or exact (the exact coefficient). [default: fit]
    #[arg(long, value_enum)]
    fixed: Option<FixedValue>,
}

pub fn run(a: Args) -> Result<()> {
    let mut scene = a.scene.as_deref().map(Scene::load).transpose()?;
    if let Some(s) = scene.as_mut() {
        s.fixed = a.fixed.unwrap_or_default();
    }
    let lang = a.lang.unwrap_or_default();
    // The fits of another integral family than the lobe: their own functions.
    let loaded = a
        .fits
        .iter()
        .map(|p| {
            let fit = normfit::record::Fit::load(p)?;
            match a.max_ops {
                Some(n) => normfit::front::within(&fit, n as usize),
                None => Ok(fit),
            }
        })
        .collect::<Result<Vec<_>>>()?;
    if let Some(fam_fit) = loaded.iter().find(|f| f.family().is_some()) {
        for (flag, given) in [
            ("scene", a.scene.is_some()),
            ("sampling", a.sampling),
            ("fixed", a.fixed.is_some()),
            ("module", a.module.is_some()),
        ] {
            if given {
                return Err(normfit::Error::data(
                    format!("--{flag}"),
                    format!(
                        "serves the lobe's fits; {} is a {} fit",
                        fam_fit.shown_path(),
                        fam_fit.family().map(|f| f.text()).unwrap_or_default()
                    ),
                ));
            }
        }
        let (src, _) = codegen::family::generate(&loaded, lang)?;
        super::write_output(&a.out, &src)?;
        if a.out.as_os_str() != "-" {
            normfit::say_err!("normfit codegen: wrote {}", a.out.display());
        }
        return Ok(());
    }
    let fits = loaded
        .into_iter()
        .map(codegen::FitInfo::new)
        .collect::<Result<Vec<_>>>()?;
    let target = Target {
        lang,
        form: if a.simplify {
            Form::Simplified
        } else {
            Form::Program
        },
        samplers: if a.sampling {
            Samplers::With
        } else {
            Samplers::Without
        },
    };
    let src = codegen::generate_for(&fits, scene.as_ref(), a.module.as_deref(), target)?;
    super::write_output(&a.out, &src)?;
    // Warnings only once the code is written: a refusal stays one line.
    for f in &fits {
        if let Some(w) = normfit::accuracy::large_error_warning(&f.fit.name, f.max_energy_error) {
            normfit::say_err!("normfit codegen: {w}");
        }
    }
    if a.out.as_os_str() != "-" {
        normfit::say_err!("normfit codegen: wrote {}", a.out.display());
    }
    Ok(())
}
