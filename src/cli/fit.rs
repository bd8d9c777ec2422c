//! `normfit fit --data FILE.csv [--features n,k,Q] [--target coef] --out FILE.json [gplearn flags]`

use super::gpargs::Purpose;
use super::gpargs::{DataArgs, GpArgs, domain_spec, fit_base};
use normfit::dataset::Residuals;
use normfit::gp::Hooks;
use normfit::record::{self, DomainSpec, RecordOptions};
use normfit::{Error, Result};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Output fit record (JSON: the program, its fitness, R^2, settings and per-generation log;
    /// '-' for stdout).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    gp: GpArgs,
    /// With --pareto (implied): the output's program is the front's best of at most this length.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("pareto_max_length"))]
    pareto_max_length: Option<usize>,
    /// With --preset front (or --pareto): the output's program is the most accurate member of
    /// the front within this many operations as evaluated (its front stays whole).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("max_ops"), conflicts_with = "pareto_max_length")]
    max_ops: Option<usize>,
    /// The domain to record instead of the data's bounding box, e.g. 'n=1:1000,k=1:5,Q=0.1:0.9'
    /// (finite; each range must contain the data's; random samples never reach the ends
    /// exactly).
    #[arg(long, value_parser = domain_spec, allow_hyphen_values = true)]
    domain: Option<DomainSpec>,
    /// How residuals are measured: absolute (gplearn's), relative (|f - y| / |y|: the search
    /// weighs each row by 1/y^2, the polish minimizes the largest relative residual), loss
    /// (relative to the energy lost, |f - y| / clamp(1 - y, 1e-4, 1e-2): for an albedo whose
    /// loss 1 - y a renderer's compensation divides by) or auto
    /// (relative for a preset's fit of a one-signed target spanning two orders of magnitude or
    /// more, without sample weights or --polish-relative; else absolute).
    #[arg(long, value_enum, default_value_t = ResidualsArg::Auto)]
    residuals: ResidualsArg,
    /// The integral family the data tabulates (lobe, ggx-dfg, ggx-albedo, ggx-albedo-avg);
    /// default: the family whose parameters are columns of the data and whose output is the
    /// target (the lobe when none is). A family's outputs are energies: auto residuals are
    /// absolute for them.
    #[arg(long)]
    family: Option<String>,
    /// The family's masking-shadowing term (as `grid --visibility`; default: the family's).
    #[arg(long, value_enum)]
    visibility: Option<normfit::family::Visibility>,
}

/// `--residuals`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ResidualsArg {
    Auto,
    Absolute,
    Relative,
    Loss,
}

pub fn run(a: Args) -> Result<()> {
    let mut params = a.gp.apply(fit_base())?;
    if a.pareto_max_length.is_some() || (a.max_ops.is_some() && !params.nsga2) {
        params.pareto = true;
    }
    let to_stdout = a.out.as_os_str() == "-";
    if !to_stdout {
        normfit::io::check_writable(&a.out)?;
    }
    let src = a.data.load(None, Purpose::Score)?;
    let given = match (&a.family, a.visibility) {
        (Some(name), v) => Some(normfit::family::FamilyRef::new(
            normfit::family::by_name(name)?,
            v,
        )?),
        (None, Some(v)) => {
            let target = src
                .selection
                .target
                .map_or("", |t| src.table.names[t].as_str());
            let f = normfit::family::Family::of_columns(&src.table.names, target)?.ok_or_else(
                || {
                    Error::param(
                        "visibility",
                        "given",
                        "only with a family's data (or --family)",
                    )
                },
            )?;
            Some(normfit::family::FamilyRef::new(f, Some(v))?)
        }
        (None, None) => None,
    };
    let target = src
        .selection
        .target
        .map_or("", |t| src.table.names[t].as_str());
    let family = record::family_of(&src.table, target, given)?;
    if let Some(f) = &family {
        normfit::say_err!("normfit: fitting {} of family {}", target, f.text());
    }
    let opts = RecordOptions {
        domain: a.domain.unwrap_or_default(),
        pareto_max_length: a.pareto_max_length,
        max_ops: a.max_ops,
        family,
    };
    let polish_relative = params.polish.is_some_and(|p| p.relative);
    let residuals = match a.residuals {
        ResidualsArg::Absolute => Residuals::Absolute,
        ResidualsArg::Relative => Residuals::Relative,
        ResidualsArg::Loss => Residuals::Loss,
        ResidualsArg::Auto if opts.family.is_some() => Residuals::Absolute,
        ResidualsArg::Auto => normfit::presets::residuals_for(
            a.gp.preset_given(),
            src.target_values().unwrap_or(&[]),
            src.selection.weight.is_some(),
            polish_relative,
        ),
    };
    if residuals != Residuals::Absolute && polish_relative {
        return Err(Error::param(
            "polish_relative",
            "given with relative or loss residuals",
            "one of the two (relative and loss residuals already make the polish measure them)",
        ));
    }
    let src = src.with_residuals(residuals)?;
    if residuals == Residuals::Relative && a.residuals == ResidualsArg::Auto {
        normfit::say_err!(
            "normfit: the target spans orders of magnitude: relative residuals (--residuals absolute to opt out)"
        );
    }
    // The first Ctrl-C (or SIGTERM) stops after the current generation; a second exits at once.
    let hooks = Hooks {
        stop: Some(super::graceful_stop()),
        ..Hooks::default()
    };
    let rec = record::fit(&src, params, &opts, hooks)?;
    let out_name = if to_stdout {
        "stdout".to_string()
    } else {
        a.out.display().to_string()
    };
    if to_stdout {
        let at = std::env::current_dir()
            .map_err(|e| Error::io(".", e))?
            .join("-");
        super::write_output(&a.out, &rec.to_text(&at)?)?;
    } else {
        rec.save(&a.out)?;
    }
    normfit::say_err!(
        "normfit: {} -> {out_name} (raw fitness {}, R^2 {}, {:.2} s)",
        rec.program,
        normfit::io::fmt_f64(rec.raw_fitness),
        normfit::io::fmt_f64(rec.r2),
        rec.wall_s
    );
    Ok(())
}
