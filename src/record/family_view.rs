//! The family view of a loaded fit ([`crate::family`]): the points of its family's parameters
//! it was trained on and the ones it is checked on, its inputs computed from them, and the
//! missing input columns of a data file filled in from the parameters it holds.

use super::Fit;
use crate::dataset::Table;
use crate::error::{Error, Result};
use crate::family::{Family, FamilyRef};
use crate::gp::{Columns, Evaluator};

impl Fit {
    /// The family the fit approximates and its options; `None` for a lobe fit.
    pub fn family(&self) -> Option<FamilyRef> {
        self.record.family
    }

    /// The family's parameter range `[lo, hi]` of the fit's domain (the family's full domain
    /// where the record holds none).
    pub fn param_range(&self, f: &Family, i: usize) -> (f64, f64) {
        let p = &f.params[i];
        self.column_range(p.name).unwrap_or((p.lo, p.hi))
    }

    /// The feature columns at points of the family's parameters.
    pub fn family_columns(&self, f: &Family, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
        self.features()
            .iter()
            .zip(&self.record.columns)
            .map(|(feature, column)| {
                let name = if f.is_input(column) { column } else { feature };
                if !f.is_input(name) {
                    return Err(Error::data(
                        self.path.display(),
                        format!("column '{column}': not an input of family {}", f.name),
                    ));
                }
                Ok(points
                    .iter()
                    .map(|p| f.input(name, p).unwrap_or(f64::NAN))
                    .collect())
            })
            .collect()
    }

    /// The program's values at points of the family's parameters.
    pub fn family_eval(&self, f: &Family, points: &[Vec<f64>]) -> Result<Vec<f64>> {
        let cols = self.family_columns(f, points)?;
        Ok(Evaluator::new().eval(&self.program, Columns::new(&cols, points.len())?))
    }

    /// The training rows as points of the family's parameters, and the target.
    pub fn family_training(&self, f: &Family) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
        let table = Table::read_csv(self.data_path()).map_err(|e| Error::RecordData {
            record: self.path.display().to_string(),
            message: e.to_string(),
        })?;
        let cols: Vec<&Vec<f64>> = f
            .params
            .iter()
            .map(|p| table.index(p.name).map(|j| &table.columns[j]))
            .collect::<Result<_>>()?;
        let y = table.columns[table.index(&self.record.target)?].clone();
        let pts = (0..table.n_rows())
            .map(|i| cols.iter().map(|c| c[i]).collect())
            .collect();
        Ok((pts, y))
    }

    /// `count` points uniform over the fit's domain of each parameter, reproducibly from
    /// `seed`.
    pub fn family_random(&self, f: &Family, count: usize, seed: u64) -> Vec<Vec<f64>> {
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let ranges: Vec<(f64, f64)> = (0..f.params.len())
            .map(|i| self.param_range(f, i))
            .collect();
        (0..count)
            .map(|_| {
                ranges
                    .iter()
                    .map(|&(lo, hi)| {
                        if hi > lo {
                            rng.random_range(lo..=hi)
                        } else {
                            lo
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Adds to `table` the fit's input columns it lacks, computed from the parameters it holds:
    /// a family's derived inputs from the family's parameters, a lobe fit's derived quantities
    /// (`a2`, `s`, ...) from `n`, `k`, `Q`. A typed error names the column that is neither there
    /// nor computable.
    pub fn complete_inputs(&self, table: &mut Table) -> Result<()> {
        for (feature, column) in self.features().iter().zip(&self.record.columns) {
            if table.index(column).is_ok() {
                continue;
            }
            let missing = |what: &str| {
                Error::data(
                    &table.origin,
                    format!("no column '{column}' (nor {what} to compute it from)"),
                )
            };
            let values: Vec<f64> = match self.family() {
                Some(fam) => {
                    let f = fam.family();
                    let name = if f.is_input(column) { column } else { feature };
                    let params: Vec<&Vec<f64>> =
                        f.params
                            .iter()
                            .map(|p| {
                                table.index(p.name).map(|j| &table.columns[j]).map_err(|_| {
                                    missing(&format!("family {}'s parameters", f.name))
                                })
                            })
                            .collect::<Result<_>>()?;
                    (0..table.n_rows())
                        .map(|i| {
                            let p: Vec<f64> = params.iter().map(|c| c[i]).collect();
                            f.input(name, &p)
                                .ok_or_else(|| missing("an input of its family"))
                        })
                        .collect::<Result<_>>()?
                }
                None => {
                    let name = super::quantity_of(feature, column);
                    if crate::derived::TABLE.column_index(name).is_none() {
                        return Err(missing("a derived quantity's definition"));
                    }
                    let get = |p: &str| {
                        table
                            .index(p)
                            .map(|j| table.columns[j].clone())
                            .map_err(|_| missing("n, k and Q"))
                    };
                    let (n, k, q) = (get("n")?, get("k")?, get("Q")?);
                    let pts: Vec<crate::Material> = (0..table.n_rows())
                        .map(|i| crate::Material::from((n[i], k[i], q[i])))
                        .collect();
                    crate::derived::TABLE
                        .columns_at(&[name], &pts)
                        .and_then(|c| c.into_iter().next())
                        .ok_or_else(|| missing("a derived quantity's definition"))?
                }
            };
            table.names.push(column.clone());
            table.columns.push(values);
        }
        Ok(())
    }
}
