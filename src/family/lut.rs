//! The lookup table a renderer would bake instead of a fit: `size x size` texels over
//! `[0, 1]^2` of a two-parameter family, each the exact value at its texel's centre, read with
//! bilinear filtering and clamp-to-edge addressing (as a GPU samples an `RG16F` or `R16F`
//! texture at `(u, v) = (param0, param1)`). Its cost is its bytes; its error is measured like a
//! fit's.

use super::FamilyRef;
use crate::error::{Error, Result};

/// A baked table.
#[derive(Debug, Clone)]
pub struct Lut {
    /// Texels per side.
    pub size: usize,
    /// Outputs per texel.
    pub outputs: usize,
    /// `texels[(j * size + i) * outputs + o]`: column `i` along the first parameter, row `j`
    /// along the second.
    pub texels: Vec<f64>,
}

impl Lut {
    /// Bakes `fam` (two parameters, each over `[0, 1]`) at `size x size` texel centres.
    pub fn bake(fam: &FamilyRef, size: usize) -> Result<Lut> {
        let f = fam.family();
        if f.params.len() != 2 || !(2..=1024).contains(&size) {
            return Err(Error::param(
                "lut",
                size,
                "2 ..= 1024 texels of a two-parameter family",
            ));
        }
        let centre = |i: usize| (i as f64 + 0.5) / size as f64;
        let points: Vec<Vec<f64>> = (0..size)
            .flat_map(|j| (0..size).map(move |i| vec![centre(i), centre(j)]))
            .collect();
        let values = super::compute_to(fam, &points, super::Tolerance::Measure)?;
        Ok(Lut {
            size,
            outputs: f.outputs.len(),
            texels: values.iter().flatten().map(|(v, _)| *v).collect(),
        })
    }

    /// Bytes of the texture at 16-bit floats per output (`RG16F` for two).
    pub fn bytes(&self) -> usize {
        self.size * self.size * self.outputs * 2
    }

    /// The filtered value of output `o` at `(x, y)` in `[0, 1]^2`.
    pub fn sample(&self, x: f64, y: f64, o: usize) -> f64 {
        let n = self.size;
        let coord = |t: f64| {
            let p = (t * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
            let i = (p.floor() as usize).min(n - 2);
            (i, p - i as f64)
        };
        let (i, fx) = coord(x);
        let (j, fy) = coord(y);
        let t = |i: usize, j: usize| self.texels[(j * n + i) * self.outputs + o];
        let top = t(i, j) * (1.0 - fx) + t(i + 1, j) * fx;
        let bottom = t(i, j + 1) * (1.0 - fx) + t(i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}
