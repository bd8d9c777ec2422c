//! `normfit formula --fit FILE [--format infix|latex] [--json] [--allow-diff]`, and
//! `normfit formula --fit FILE --front [--json]` (the record's front as a table)

use normfit::Result;
use normfit::formula;
use normfit::record::Fit;
use std::path::PathBuf;

const AFTER: &str = "Output: the formula on the first line (in the feature names; ^ for integer powers), a line \
per protected function it keeps (where the domain lets a denominator reach |x| <= 0.001), then its operations \
against the program's and the largest relative difference from the program over the training rows and 10^4 \
random points of the fit's domain. --json: {\"infix\", \"latex\", \"ops\", \"ops_program\", \"max_rel_diff\", \
\"points\", \"legend\"}. A difference above 1e-9 is an error unless --allow-diff is given.

--front: the record's front (fit --preset front or --pareto), smallest first: each member's operations as \
evaluated, nodes, training error (the fit's metric), largest training residual (where the front was polished) and \
largest error over the fit's domain (a family's: |error| on 200 random domain points; the lobe's: the energy error \
over the Table 2 cells inside it). --json: {\"target\", \"metric\", \"measure\", \"points\", \"rows\": [{\"ops\", \
\"length\", \"train_error\", \"train_max_residual\", \"domain_error\", \"program\"}]}.";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER)]
pub struct Args {
    /// The fit file.
    #[arg(long)]
    fit: PathBuf,
    /// How the first line writes the formula. [default: infix]
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Print the JSON object instead.
    #[arg(long)]
    json: bool,
    /// Print the formula even where it differs from the program by more than 1e-9 (relative).
    #[arg(long, conflicts_with = "front")]
    allow_diff: bool,
    /// Print the record's front instead: every member's operations, training error and
    /// largest error over the fit's domain.
    #[arg(long, conflicts_with = "format")]
    front: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Format {
    Infix,
    Latex,
}

pub fn run(a: Args) -> Result<()> {
    let fit = Fit::load(&a.fit)?;
    if a.front {
        let front = normfit::front::front(&fit)?;
        let out = if a.json {
            super::pretty_json("formula", &front)?
        } else {
            normfit::front::to_text(&front)
        };
        return super::write_output(std::path::Path::new("-"), &out);
    }
    let f = formula::formula(&fit)?;
    if !a.allow_diff {
        f.check(&fit)?;
    }
    let out = if a.json {
        super::pretty_json("formula", &f)?
    } else {
        let mut s = match a.format {
            Some(Format::Latex) => f.latex.clone(),
            Some(Format::Infix) | None => f.infix.clone(),
        };
        s.push('\n');
        for l in &f.legend {
            s += &format!("where {l}\n");
        }
        if let Some(n) = &f.note {
            s += &format!("note: {n}\n");
        }
        s += &format!(
            "ops: {} (program: {}); max relative difference from the program: {:.3e} over {} points\n",
            f.ops, f.ops_program, f.max_rel_diff, f.points
        );
        s
    };
    super::write_output(std::path::Path::new("-"), &out)
}
