//! The furnace's text form: one header line, then CSV rows (one per point, or one per roughness
//! level). The figures are the [`Furnace`]'s, computed once; this only writes them.

use super::Furnace;
use crate::io::fmt_f64;

/// The header line and `roughness,mu,single,compensated` rows, or with `by_roughness` the
/// `roughness,e_avg,e_avg_of_e,e_error,worst,pass_lo,pass_hi` rows (`none,none` where no E_avg
/// passes the level).
pub fn to_text(f: &Furnace, by_roughness: bool) -> String {
    let w = &f.worst;
    let mut s = format!(
        "Kulla-Conty white furnace (F = 1, E_avg {}): largest |albedo - 1| = {:.2e} at roughness {}, mu {} (uncompensated: largest loss 1 - E = {:.3}); within {:.2e} at {} of {} roughness levels, and at {} no E_avg would be\n",
        if f.e_avg_fitted {
            "fitted"
        } else {
            "the fitted E's average"
        },
        (w.compensated - 1.0).abs(),
        fmt_f64(w.roughness),
        fmt_f64(w.mu),
        f.worst_loss,
        f.tolerance,
        f.levels_within,
        f.by_roughness.len(),
        f.levels_without_band,
    );
    if by_roughness {
        s += "roughness,e_avg,e_avg_of_e,e_error,worst,pass_lo,pass_hi\n";
        for l in &f.by_roughness {
            let band = l.pass.map_or("none,none".to_string(), |(lo, hi)| {
                format!("{},{}", fmt_f64(lo), fmt_f64(hi))
            });
            s += &format!(
                "{},{},{},{},{},{band}\n",
                fmt_f64(l.roughness),
                fmt_f64(l.e_avg),
                fmt_f64(l.e_avg_of_e),
                fmt_f64(l.e_error),
                fmt_f64(l.worst)
            );
        }
    } else {
        s += "roughness,mu,single,compensated\n";
        for r in &f.rows {
            s += &format!(
                "{},{},{},{}\n",
                fmt_f64(r.roughness),
                fmt_f64(r.mu),
                fmt_f64(r.single),
                fmt_f64(r.compensated)
            );
        }
    }
    s
}
