//! The furnace's text form: one header line naming the material, the use and the coefficient's
//! source, then `theta_i_deg,albedo,albedo_err` rows. The figures are the [`Furnace`]'s,
//! computed once; this only writes them.

use super::Furnace;
use crate::io::fmt_f64;

/// The header line and one CSV row per incidence angle.
pub fn to_text(f: &Furnace) -> String {
    let mut s = format!(
        "white furnace: n = {}, k = {}, Q = {}, {} use, coef = {} ({})\ntheta_i_deg,albedo,albedo_err\n",
        fmt_f64(f.n),
        fmt_f64(f.k),
        fmt_f64(f.q),
        f.use_.name(),
        fmt_f64(f.coef),
        f.source
    );
    for r in &f.rows {
        s += &format!(
            "{},{},{:.1e}\n",
            fmt_f64(r.theta_i_deg),
            fmt_f64(r.albedo),
            r.albedo_err
        );
    }
    s
}
