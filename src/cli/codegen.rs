//! `normfit codegen --fits FILE.json [FILE.json ...] [--scene SCENE.json] [--module NAME] --out FILE.rs`

use normfit::Result;
use normfit::codegen::{self, Scene};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fit files; each gives `pub fn coef_<stem>(n, k, q)` (without a scene).
    #[arg(long, num_args = 1.., required = true)]
    fits: Vec<PathBuf>,
    /// A scene: emit only what its materials need.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Wrap the output in `pub mod NAME`.
    #[arg(long)]
    module: Option<String>,
    /// Output Rust file ('-' for stdout).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let scene = a.scene.as_deref().map(Scene::load).transpose()?;
    let fits = codegen::load_fits(&a.fits)?;
    let src = codegen::generate(&fits, scene.as_ref(), a.module.as_deref())?;
    super::write_output(&a.out, &src)?;
    if a.out.as_os_str() != "-" {
        eprintln!("normfit codegen: wrote {}", a.out.display());
    }
    Ok(())
}
