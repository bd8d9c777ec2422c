//! `normfit grid [--range low|high] [--n LIST] [--k LIST] [--q LIST] [--detail] [--out FILE]`;
//! `normfit grid --family NAME [--levels PARAM=LIST ...] [--random N --seed S] --out F.csv` for
//! another integral family ([`normfit::family`]).

use normfit::grid::{self, Range, Spec};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The integral family: lobe (the paper's coef, the default), ggx-dfg (the split sum's A and
    /// B), ggx-albedo (E), ggx-albedo-avg (E_avg). Columns: its parameters, then its outputs.
    #[arg(long)]
    family: Option<String>,
    /// Levels of one parameter of the family, PARAM=LIST (comma-separated); repeatable. Default:
    /// the family's levels (ggx-dfg: n_dot_v 0.02..1 in 50, roughness 0.05..1 in 39).
    #[arg(long, allow_hyphen_values = true)]
    levels: Vec<String>,
    /// The family's masking-shadowing term: schlick (UE4's k = alpha/2, ggx-dfg's default) or
    /// smith-correlated (Filament's and Bevy's; the albedo families' default).
    #[arg(long, value_enum)]
    visibility: Option<normfit::family::Visibility>,
    /// Which of the paper's Q ranges: low (Q = 0.1..0.4) or high (Q = 0.5..0.9).
    #[arg(long, value_enum)]
    range: Option<Range>,
    /// Exponents n, comma-separated (default: the paper's 1,2,3,4,5,7,10,20,50,100,200,500,1000);
    /// with --random, the range LO,HI drawn log-uniformly (default: [k+1, 1000]).
    #[arg(long, allow_hyphen_values = true)]
    n: Option<String>,
    /// Degrees k, comma-separated (default: 1,2,3,4,5); with --random, the range LO,HI
    /// (default: 1,5).
    #[arg(long, allow_hyphen_values = true)]
    k: Option<String>,
    /// Levels Q, comma-separated (default: the range's); with --random, the range LO,HI
    /// (default: 0.1,0.9).
    #[arg(long = "q", visible_alias = "Q", allow_hyphen_values = true)]
    q: Option<String>,
    /// Also write the integral and its error bound (columns int, int_err).
    #[arg(long)]
    detail: bool,
    /// Also write derived per-material columns before coef: a, a2, s, lnq, acos_k, w_rel (with
    /// --family, the family's derived inputs after its parameters: alpha, one_minus_mu).
    #[arg(long)]
    derived: bool,
    /// The coefficient's use: phong and microfacet take the paper's (column coef, the default),
    /// blinn-brdf the plain BRDF's (column coef_blinn; fits on it record that use).
    #[arg(long = "use")]
    use_: Option<normfit::furnace::Use>,
    /// Instead of a grid: N random points, k and Q uniform and n log-uniform in the ranges of
    /// --k, --q and --n (default: k in [1, 5], Q in [0.1, 0.9], n in [k+1, 1000]); to stdout
    /// unless --out.
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole::<usize>("random"))]
    random: Option<usize>,
    /// Seed of --random.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = super::whole::<u64>("seed"))]
    seed: u64,
    /// ggx-albedo-avg only: the E_avg column is the average 2 int E mu dmu of this fit of
    /// ggx-albedo (held in [0, 1] and integrated as kulla-conty does) instead of the exact
    /// integral: the table an E_avg fit meant to go with that E is trained on.
    #[arg(long)]
    average_of: Option<PathBuf>,
    /// With --average-of: hold each value within this distance of the exact E_avg (0 < D).
    #[arg(long, requires = "average_of", value_parser = super::number(normfit::kulla_conty::check_within), allow_hyphen_values = true)]
    within: Option<f64>,
    /// With --average-of: a column w of sample weights for an E_avg fit with --residuals loss
    /// that measure its residuals in units of the white furnace's pass band (0.5%) at each
    /// roughness: `fit --sample-weight w`.
    #[arg(long, requires = "average_of")]
    band_weights: bool,
    /// Output CSV file ('-' for stdout). Default: data/grid_<range>.csv (grid_<range>_blinn.csv
    /// with --use blinn-brdf); with custom lists and no
    /// range, stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

impl Args {
    /// The CSV's columns beside the parameters and the target.
    fn layout(&self) -> grid::Layout {
        grid::Layout {
            detail: self.detail,
            derived: self.derived,
        }
    }
}

pub fn run(a: Args) -> normfit::Result<()> {
    let family = match a.family.as_deref() {
        None => None,
        Some(name) => Some(normfit::family::by_name(name)?),
    };
    if let Some(path) = &a.average_of {
        if !family.is_some_and(|f| std::ptr::eq(f, normfit::family::albedo_avg())) {
            return Err(normfit::Error::param(
                "average-of",
                path.display(),
                "only with --family ggx-albedo-avg (the average of a fit of E is a table of E_avg)",
            ));
        }
        if a.detail {
            return Err(normfit::Error::param(
                "detail",
                "given",
                "none with --average-of (its values are no integrals, so they have no error bound)",
            ));
        }
    }
    if let Some(f) = family.filter(|f| !f.is_lobe()) {
        return run_family(f, &a);
    }
    if let Some(l) = a.levels.first() {
        return Err(normfit::Error::param(
            "levels",
            normfit::io::short(l),
            "none for the lobe (its lists are --n, --k, --q)",
        ));
    }
    if a.visibility.is_some() {
        return Err(normfit::Error::param(
            "visibility",
            "given",
            "none for the lobe (it has no visibility term)",
        ));
    }
    if let Some(count) = a.random {
        grid::check_count("random", count as u128)?;
        let range = |name: &str, text: &Option<String>| -> normfit::Result<Option<(f64, f64)>> {
            text.as_deref()
                .map(|t| match grid::parse_list(name, t)?.as_slice() {
                    [lo, hi] => Ok((*lo, *hi)),
                    [v] => Ok((*v, *v)),
                    _ => Err(normfit::Error::param(
                        name,
                        t,
                        "with --random, a range LO,HI (or one value)",
                    )),
                })
                .transpose()
        };
        let paper = grid::RandomDomain::default();
        let domain = grid::RandomDomain::new(
            range("n", &a.n)?,
            range("k", &a.k)?.unwrap_or(paper.k),
            range("Q", &a.q)?.unwrap_or(paper.q),
        )?;
        let pts = grid::random_points_in(count, a.seed, &domain);
        return write_points(&pts, &a, a.out.clone().unwrap_or_else(|| "-".into()));
    }
    let custom = a.n.is_some() || a.k.is_some() || a.q.is_some();
    let range = a.range;
    let list = |name: &str, text: &Option<String>, default: &[f64]| match text {
        Some(t) => grid::parse_list(name, t),
        None => Ok(default.to_vec()),
    };
    let ranges: Vec<Range> = match range {
        Some(r) => vec![r],
        None if custom => vec![],
        None => vec![Range::Low, Range::High],
    };
    let n = list("n", &a.n, &grid::PAPER_N)?;
    let k = list("k", &a.k, &grid::PAPER_K)?;
    if ranges.is_empty() {
        // Custom lists and no range: Q defaults to both ranges' levels.
        let all_q: Vec<f64> = grid::LOW_Q.iter().chain(&grid::HIGH_Q).copied().collect();
        let spec = Spec {
            n,
            k,
            q: list("Q", &a.q, &all_q)?,
        };
        spec.checked_size()?;
        return write_points(
            &spec.points(),
            &a,
            a.out.clone().unwrap_or_else(|| "-".into()),
        );
    }
    if let (true, Some(out)) = (ranges.len() > 1, &a.out) {
        return Err(normfit::Error::param(
            "out",
            out.display(),
            "a single file only together with --range low|high",
        ));
    }
    for r in ranges {
        let spec = Spec {
            n: n.clone(),
            k: k.clone(),
            q: list("Q", &a.q, r.q_values())?,
        };
        spec.checked_size()?;
        let out = match &a.out {
            Some(p) => p.clone(),
            None => {
                normfit::io::ensure_dir(std::path::Path::new("data"))?;
                // Another normalization never overwrites the paper's grids.
                let suffix = match a.use_.map(|u| u.normalization()) {
                    Some(normfit::integral::Normalization::BlinnBrdf) => "_blinn",
                    _ => "",
                };
                PathBuf::from(format!("data/grid_{}{suffix}.csv", r.name()))
            }
        };
        write_points(&spec.points(), &a, out)?;
    }
    Ok(())
}

fn write_points(points: &[normfit::Material], a: &Args, out: PathBuf) -> normfit::Result<()> {
    let norm = a.use_.map_or(normfit::integral::Normalization::Paper, |u| {
        u.normalization()
    });
    let rows = grid::compute_for(points, norm)?;
    super::write_output(&out, &grid::to_csv(&rows, a.layout())?)?;
    if out.as_os_str() != "-" {
        normfit::say_err!("normfit: wrote {} rows to {}", rows.len(), out.display());
    }
    Ok(())
}

/// `grid --family NAME` for a family other than the lobe.
fn run_family(f: &'static normfit::family::Family, a: &Args) -> normfit::Result<()> {
    for (flag, given) in [
        ("range", a.range.is_some()),
        ("n", a.n.is_some()),
        ("k", a.k.is_some()),
        ("q", a.q.is_some()),
        ("use", a.use_.is_some()),
    ] {
        if given {
            return Err(normfit::Error::param(
                flag,
                "given",
                &format!(
                    "none with --family {} (its parameters take --levels)",
                    f.name
                ),
            ));
        }
    }
    let fam = normfit::family::FamilyRef::new(f, a.visibility)?;
    let points = match a.random {
        Some(count) => {
            if !a.levels.is_empty() {
                return Err(normfit::Error::param(
                    "levels",
                    "given",
                    "none with --random (the points are drawn over the family's domain)",
                ));
            }
            normfit::family::random_points(f, count, a.seed)?
        }
        None => {
            let levels = a
                .levels
                .iter()
                .map(|l| {
                    let (name, list) = l.split_once('=').ok_or_else(|| {
                        normfit::Error::param("levels", normfit::io::short(l), "PARAM=LIST")
                    })?;
                    Ok((name.trim().to_string(), grid::parse_list("levels", list)?))
                })
                .collect::<normfit::Result<Vec<_>>>()?;
            normfit::family::grid_points(f, &levels)?
        }
    };
    let mut values = normfit::family::compute(&fam, &points)?;
    let mut weights = Vec::new();
    if let Some(path) = &a.average_of {
        let e = normfit::record::Fit::load(path)?;
        let roughness: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let exact: Vec<f64> = values.iter().map(|v| v[0].0).collect();
        let table = normfit::kulla_conty::average_table(
            &e,
            &fam,
            &roughness,
            &exact,
            a.within,
            a.band_weights
                .then_some(normfit::kulla_conty::DEFAULT_TOLERANCE),
        )?;
        weights = table.weights.unwrap_or_default();
        let column = table.e_avg;
        for (v, c) in values.iter_mut().zip(column) {
            v[0].0 = c;
        }
    }
    let more: Vec<(&str, &[f64])> = if weights.is_empty() {
        vec![]
    } else {
        vec![("w", &weights)]
    };
    let out = a.out.clone().unwrap_or_else(|| "-".into());
    super::write_output(
        &out,
        &normfit::family::to_csv_with(f, &points, &values, a.layout(), &more),
    )?;
    if out.as_os_str() != "-" {
        normfit::say_err!(
            "normfit: wrote {} rows of {} to {}",
            points.len(),
            fam.text(),
            out.display()
        );
    }
    Ok(())
}
