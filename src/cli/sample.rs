//! `normfit sample --n N --k K --Q Q --use phong|microfacet (--u1 LIST --u2 LIST | --count M
//! [--seed S]) [--json]`: directions from the lobe's exact importance sampler.

use super::coef::Point;
use normfit::Result;
use normfit::furnace::Use;
use normfit::io::fmt_f64;
use normfit::sampling::{self, Sampler};
use rayon::prelude::*;

/// Samples at most (the JSON of 10^6 samples is about 200 MB).
const MAX_COUNT: usize = 1_000_000;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    at: Point,
    /// What is sampled: phong (the outgoing direction around the mirror direction) or
    /// microfacet (the half vector around the normal). The density is the same,
    /// p = coef F(theta) cos(theta) per solid angle.
    #[arg(long = "use", value_enum)]
    use_: SampleUse,
    /// The first random numbers (theta), comma-separated, each in [0, 1].
    #[arg(long, value_delimiter = ',', value_parser = super::number(check_u1), requires = "u2", conflicts_with = "count", allow_hyphen_values = true)]
    u1: Vec<f64>,
    /// The second random numbers (phi = 2 pi u2), as many as --u1.
    #[arg(long, value_delimiter = ',', value_parser = super::number(check_u2), requires = "u1", conflicts_with = "count", allow_hyphen_values = true)]
    u2: Vec<f64>,
    /// Draw this many (u1, u2) pairs uniformly (1 to 1000000) instead of --u1/--u2.
    #[arg(long, value_parser = super::whole::<usize>("count"), required_unless_present = "u1", allow_hyphen_values = true)]
    count: Option<usize>,
    /// Seed of the drawn pairs (ChaCha8).
    #[arg(long, default_value_t = 0, value_parser = super::whole::<u64>("seed"), requires = "count", allow_hyphen_values = true)]
    seed: u64,
    /// Print {"n", "k", "Q", "use", "coef", "samples": [{"u1", "u2", "theta", "phi", "x", "y", "z", "pdf"}]}.
    #[arg(long)]
    json: bool,
}

fn check_u1(u: f64) -> Result<f64> {
    sampling::check_unit("u1", u)
}

fn check_u2(u: f64) -> Result<f64> {
    sampling::check_unit("u2", u)
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum SampleUse {
    Phong,
    Microfacet,
}

/// Samples computed and written per block: the output streams (memory does not grow with
/// `--count`) and a closed pipe stops the work.
const BLOCK: usize = 4096;

pub fn run(a: Args) -> Result<()> {
    let use_ = match a.use_ {
        SampleUse::Phong => Use::Phong,
        SampleUse::Microfacet => Use::Microfacet,
    };
    let pairs = pairs(&a)?;
    let s = Sampler::new(a.at.n, a.at.k, a.at.q, use_)?;
    let json = a.json;
    let head = if json {
        // serde_json's object order (its keys sorted), as one document wrote it before.
        let num = |v: f64| serde_json::json!(v).to_string();
        format!(
            "{{\"Q\":{},\"coef\":{},\"k\":{},\"n\":{},\"samples\":[",
            num(a.at.q),
            num(s.coef()),
            num(a.at.k),
            num(a.at.n)
        )
    } else {
        format!(
            "lobe sampler: n = {}, k = {}, Q = {}, {} use ({}), coef = {}, theta_max = {}\nu1,u2,theta,phi,x,y,z,pdf\n",
            fmt_f64(a.at.n),
            fmt_f64(a.at.k),
            fmt_f64(a.at.q),
            use_.name(),
            if s.half_vector() {
                "half vectors around the normal"
            } else {
                "directions around the mirror direction"
            },
            fmt_f64(s.coef()),
            fmt_f64(s.theta_max())
        )
    };
    let tail = if json {
        format!("],\"use\":{}}}\n", serde_json::json!(use_.name()))
    } else {
        String::new()
    };
    let blocks = pairs.chunks(BLOCK).enumerate().map(|(b, block)| {
        let samples: Vec<_> = block.par_iter().map(|&(u1, u2)| s.sample(u1, u2)).collect();
        let mut text = String::new();
        for (i, (&(u1, u2), x)) in block.iter().zip(&samples).enumerate() {
            if json {
                if b > 0 || i > 0 {
                    text.push(',');
                }
                let row = serde_json::json!({
                    "u1": u1, "u2": u2, "theta": x.theta, "phi": x.phi,
                    "x": x.dir[0], "y": x.dir[1], "z": x.dir[2], "pdf": x.pdf,
                });
                text += &row.to_string();
            } else {
                let cells = [u1, u2, x.theta, x.phi, x.dir[0], x.dir[1], x.dir[2], x.pdf];
                let cells: Vec<String> = cells.iter().map(|&v| fmt_f64(v)).collect();
                text += &cells.join(",");
                text.push('\n');
            }
        }
        text
    });
    super::stream_stdout(
        std::iter::once(head)
            .chain(blocks)
            .chain(std::iter::once(tail)),
    )
}

/// The `(u1, u2)` pairs: the lists given, or `count` drawn from `seed`.
fn pairs(a: &Args) -> Result<Vec<(f64, f64)>> {
    if let Some(count) = a.count {
        if !(1..=MAX_COUNT).contains(&count) {
            return Err(normfit::Error::param(
                "count",
                count,
                "1 <= count <= 1000000",
            ));
        }
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
        return Ok((0..count)
            .map(|_| (rng.random::<f64>(), rng.random::<f64>()))
            .collect());
    }
    if a.u1.len() != a.u2.len() {
        return Err(normfit::Error::param(
            "u2",
            format!("{} values", a.u2.len()),
            &format!("as many values as --u1 ({})", a.u1.len()),
        ));
    }
    if a.u1.len() > MAX_COUNT {
        return Err(normfit::Error::param(
            "u1",
            format!("{} values", a.u1.len()),
            "at most 1000000 values",
        ));
    }
    Ok(a.u1.iter().copied().zip(a.u2.iter().copied()).collect())
}
