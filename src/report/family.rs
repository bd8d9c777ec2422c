//! The report of an integral family's fits ([`crate::family`]): computed once into a typed
//! model ([`FamilyReport`]), then rendered as `report.md`, `summary.json` and (with the `plots`
//! feature) a heat map of each fit's absolute error.
//!
//! Every figure is measured over the part of the family's report domain the fits cover, never
//! beyond: a 33 x 33 grid (its edges included, where fits are often worst) and 1000 held-out
//! random points ([`crate::family::measure`]). Beside the fits: the published approximation
//! where the family has one (Karis 2014 for `ggx-dfg`, shown only for the visibility it was
//! made for) and baked tables of 16 x 16 and 32 x 32 texels with bilinear filtering, their
//! texels rounded to f16 as an `RG16F` / `R16F` texture holds them. Where a fit's record keeps
//! a front (`--preset front`, `--pareto`), every member is measured on the same points and drawn
//! against its operations beside the published approximation (`front.png`).

use crate::codegen::family::{Served, common_domain, family_of, function_name, serve};
use crate::error::{Error, Result};
use crate::family::lut::Lut;
use crate::family::measure::{Errors, Sample};
use crate::io::fmt_f64;
use crate::record::Fit;
use serde::Serialize;
use std::path::Path;

/// Grid levels per parameter.
pub const REPORT_GRID: usize = 33;
/// Held-out random points.
pub const REPORT_HELD_OUT: usize = 1000;
/// Texels per side of the tables compared.
pub const LUT_SIZES: [usize; 2] = [16, 32];

/// One row of the comparison: a fit, a published approximation or a table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// What it is.
    pub name: String,
    /// The output.
    pub output: String,
    /// Scalar operations (fits: formula and derived inputs), or `None` for a table.
    pub ops: Option<usize>,
    /// Bytes of a table, or `None`.
    pub bytes: Option<usize>,
    /// Its error in f64 (a table: with f16 texels).
    pub errors: Errors,
    /// Its error as written in f32 (fits only).
    pub f32_errors: Option<Errors>,
}

/// The report's model.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyReport {
    /// `ggx-dfg (visibility schlick)`.
    pub family: String,
    /// The domain measured, in words.
    pub domain: String,
    /// Points measured: grid and held-out.
    pub points: usize,
    /// The rows, fits first.
    pub rows: Vec<Row>,
    /// The fronts of the fits that record one, beside the published approximation.
    pub fronts: Vec<FrontCurve>,
    /// Each fit's absolute error on the grid (`[fit][i][j]`), for the heat maps.
    #[serde(skip)]
    pub grid_errors: Vec<(String, Vec<Vec<f64>>)>,
    /// The grid's levels per parameter.
    #[serde(skip)]
    pub levels: Vec<Vec<f64>>,
}

fn f16(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    // 11 significant bits; below f16's smallest normal, its subnormal step 2^-24.
    let e = v.abs().log2().floor().max(-14.0);
    let q = (e - 10.0).exp2();
    (v / q).round() * q
}

/// A fit's front on the report's points: each member's operations, counted as the rows count
/// a fit's (its simplified formula and the derived inputs it reads), and its largest absolute
/// error.
#[derive(Debug, Clone, Serialize)]
pub struct FrontCurve {
    /// The fit.
    pub fit: String,
    /// Its output.
    pub output: String,
    /// `(ops, max abs error)` of each member, by operations.
    pub members: Vec<(usize, f64)>,
}

/// The front of served fit `s` on `sample`, where its record keeps one.
fn front_curve(
    s: &Served,
    fam: &crate::family::Family,
    sample: &Sample,
) -> Result<Option<FrontCurve>> {
    if s.fit.record.front.as_ref().is_none_or(Vec::is_empty) {
        return Ok(None);
    }
    let members = crate::front::member_fits(&s.fit)?
        .iter()
        .map(|m| {
            let f = crate::formula::formula(m)?;
            let values = m.family_eval(fam, &sample.points)?;
            Ok((
                f.ops + f.ops_inputs.unwrap_or(0),
                sample.errors(&values, s.output).max_abs,
            ))
        })
        .collect::<Result<Vec<(usize, f64)>>>()?;
    // By operations as counted here (simplification does not keep the search's order).
    let mut members = members;
    members.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Ok(Some(FrontCurve {
        fit: s.fit.name.clone(),
        output: fam.outputs[s.output].to_string(),
        members,
    }))
}

/// The model of the fits `fits` (one family).
pub fn compute(fits: &[Fit]) -> Result<FamilyReport> {
    let fam = family_of(fits)?;
    let f = fam.family();
    let refs: Vec<&Fit> = fits.iter().collect();
    let domain = common_domain(&fam, &refs);
    let sample = Sample::new(fam, domain.clone(), REPORT_GRID, REPORT_HELD_OUT)?;
    let served: Vec<Served> = serve(fits, &fam, &sample)?;
    let mut rows = Vec::new();
    let mut grid_errors = Vec::new();
    for s in &served {
        rows.push(Row {
            name: format!("normfit {} ({})", function_name(&fam, s.output), s.fit.name),
            output: f.outputs[s.output].to_string(),
            ops: Some(s.formula.ops + s.formula.ops_inputs.unwrap_or(0)),
            bytes: None,
            errors: s.f64_errors,
            f32_errors: Some(s.f32_errors),
        });
        let values = s.fit.family_eval(f, &sample.points)?;
        grid_errors.push((s.fit.name.clone(), sample.grid_errors(&values, s.output)));
    }
    let fronts = served
        .iter()
        .filter_map(|s| front_curve(s, f, &sample).transpose())
        .collect::<Result<Vec<_>>>()?;
    if let Some(p) = f.published.filter(|p| Some(p.visibility) == fam.visibility) {
        let values: Vec<Vec<f64>> = sample.points.iter().map(|x| (p.eval)(x)).collect();
        for (o, out) in f.outputs.iter().enumerate() {
            let v: Vec<f64> = values.iter().map(|x| x[o]).collect();
            rows.push(Row {
                name: p.name.to_string(),
                output: out.to_string(),
                ops: Some(p.ops),
                bytes: None,
                errors: sample.errors(&v, o),
                f32_errors: None,
            });
        }
    }
    if f.params.len() == 2 {
        for size in LUT_SIZES {
            let mut lut = Lut::bake(&fam, size)?;
            lut.texels.iter_mut().for_each(|t| *t = f16(*t));
            for (o, out) in f.outputs.iter().enumerate() {
                let v: Vec<f64> = sample
                    .points
                    .iter()
                    .map(|x| lut.sample(x[0], x[1], o))
                    .collect();
                rows.push(Row {
                    name: format!("{size} x {size} table, bilinear, f16 texels"),
                    output: out.to_string(),
                    ops: None,
                    bytes: Some(lut.bytes()),
                    errors: sample.errors(&v, o),
                    f32_errors: None,
                });
            }
        }
    }
    let levels = domain
        .iter()
        .map(|&(lo, hi)| {
            (0..sample.grid)
                .map(|i| lo + (hi - lo) * i as f64 / (sample.grid - 1) as f64)
                .collect()
        })
        .collect();
    Ok(FamilyReport {
        family: fam.text(),
        domain: f
            .params
            .iter()
            .zip(&domain)
            .map(|(p, (lo, hi))| format!("{} in [{}, {}]", p.name, fmt_f64(*lo), fmt_f64(*hi)))
            .collect::<Vec<_>>()
            .join(" x "),
        points: sample.points.len(),
        rows,
        fronts,
        grid_errors,
        levels,
    })
}

fn e3(v: f64) -> String {
    format!("{v:.3e}")
}

/// `report.md` of the model.
pub fn markdown(r: &FamilyReport) -> String {
    let mut s = format!(
        "# normfit report: {}\n\nMeasured over {} on {} points: a {REPORT_GRID} x {REPORT_GRID} grid (its edges included) and {REPORT_HELD_OUT} held-out random points, against the exact integrals (`grid --family`). Max rel counts points whose exact value is at least 1e-3.\n\n",
        r.family, r.domain, r.points
    );
    s += "| approximation | output | ops | bytes | max abs error | max rel error | rms | max abs error, f32 | worst at |\n|---|---|---|---|---|---|---|---|---|\n";
    for row in &r.rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | ({}) |\n",
            row.name,
            row.output,
            row.ops.map_or("-".into(), |o| o.to_string()),
            row.bytes.map_or("-".into(), |b| b.to_string()),
            e3(row.errors.max_abs),
            e3(row.errors.max_rel),
            e3(row.errors.rms),
            row.f32_errors.map_or("-".into(), |e| e3(e.max_abs)),
            // The point's coordinates, one per parameter of the family, to 4 digits.
            row.errors.at[..r.levels.len().min(2)]
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    for (name, _) in &r.grid_errors {
        s += &format!("\n![absolute error of {name}](heatmap_{name}.png)\n");
    }
    if !r.fronts.is_empty() {
        s += "\n## Error against operations: the fits' fronts\n\nEach member of a fit's front (its simplified formula and the derived inputs it reads, as counted above) with its max abs error on the same points, beside the published approximation where there is one.\n\n| fit | output | ops: max abs error |\n|---|---|---|\n";
        for c in &r.fronts {
            let cells: Vec<String> = c
                .members
                .iter()
                .map(|(o, e)| format!("{o}: {}", e3(*e)))
                .collect();
            s += &format!("| {} | {} | {} |\n", c.fit, c.output, cells.join(", "));
        }
        s += "\n![error against operations](front.png)\n";
    }
    s
}

/// The chart of the fronts: one panel per output, each fit's front and the published rows.
#[cfg(feature = "plots")]
fn front_chart(r: &FamilyReport, path: &Path) -> Result<()> {
    use super::plots::{Mark, Panel, Series, draw_panels, grid_for};
    let mut outputs: Vec<&str> = Vec::new();
    for c in &r.fronts {
        if !outputs.contains(&c.output.as_str()) {
            outputs.push(&c.output);
        }
    }
    let panels: Vec<Panel> = outputs
        .iter()
        .map(|&out| {
            let mut series: Vec<Series> = r
                .fronts
                .iter()
                .filter(|c| c.output == out)
                .map(|c| Series {
                    label: format!("normfit front ({})", c.fit),
                    points: c.members.iter().map(|&(o, e)| (o as f64, e)).collect(),
                    mark: Mark::LinePoints,
                })
                .collect();
            // The fits' own rows and the published ones: any row with operations that is not a
            // fit of this report's.
            for row in r
                .rows
                .iter()
                .filter(|w| w.output == out && !w.name.starts_with("normfit "))
            {
                if let Some(o) = row.ops {
                    series.push(Series {
                        // A published approximation computes every output in its operations.
                        label: format!(
                            "{} ({o} ops, all outputs)",
                            row.name.split(" (").next().unwrap_or(&row.name)
                        ),
                        points: vec![(o as f64, row.errors.max_abs)],
                        mark: Mark::Points,
                    });
                }
            }
            Panel {
                title: format!("{out}: max abs error against operations"),
                x_desc: "operations".into(),
                y_desc: "max abs error".into(),
                log_x: false,
                log_y: true,
                series,
            }
        })
        .collect();
    draw_panels(path, &panels, grid_for(panels.len(), 2), (1200, 520))
}

/// Writes `report.md`, `summary.json` and the heat maps of the model into `out`.
pub fn write(r: &FamilyReport, out: &Path) -> Result<()> {
    crate::io::ensure_dir(out)?;
    crate::io::write_atomic(&out.join("report.md"), markdown(r).as_bytes())?;
    let json = serde_json::to_string_pretty(r).map_err(|e| Error::data("report", e))? + "\n";
    crate::io::write_atomic(&out.join("summary.json"), json.as_bytes())?;
    #[cfg(feature = "plots")]
    if !r.fronts.is_empty() {
        front_chart(r, &out.join("front.png"))?;
    }
    #[cfg(feature = "plots")]
    for (name, grid) in &r.grid_errors {
        // Every fourth level: a readable 9 x 9 map of the 33 x 33 grid.
        let pick = |v: &[f64]| -> Vec<f64> { v.iter().step_by(4).copied().collect() };
        let rows_at: Vec<String> = pick(&r.levels[0])
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect();
        let values: Vec<Vec<f64>> = grid.iter().step_by(4).map(|row| pick(row)).collect();
        let (cols_at, names) = if r.levels.len() == 2 {
            (
                pick(&r.levels[1])
                    .iter()
                    .map(|v| format!("{v:.3}"))
                    .collect(),
                r.domain
                    .split(" x ")
                    .map(|p| p.split(' ').next().unwrap_or(""))
                    .collect::<Vec<_>>(),
            )
        } else {
            (vec![String::new()], vec!["", ""])
        };
        let values = if r.levels.len() == 2 {
            values
        } else {
            pick(grid.first().map_or(&[][..], Vec::as_slice))
                .into_iter()
                .map(|v| vec![v])
                .collect()
        };
        super::plots::heat_map(
            &out.join(format!("heatmap_{name}.png")),
            &format!("|error| of {name}"),
            &rows_at,
            &cols_at,
            &values,
            (
                names.first().copied().unwrap_or(""),
                names.get(1).copied().unwrap_or(""),
            ),
            "absolute error",
        )?;
    }
    Ok(())
}
