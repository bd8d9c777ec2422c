//! gplearn's `verbose=1` console table: the header and one line per generation, with Python's
//! `'{:g}'` number format, as gplearn prints them.

use super::individual::GenLog;

/// gplearn's verbose header.
pub fn verbose_header() -> String {
    format!(
        "    |{:^25}|{:^42}|\n{} {} {} {}\n{:>4} {:>8} {:>16} {:>8} {:>16} {:>16} {:>10}\n",
        "Population Average",
        "Best Individual",
        "-".repeat(4),
        "-".repeat(25),
        "-".repeat(42),
        "-".repeat(10),
        "Gen",
        "Length",
        "Fitness",
        "Length",
        "Fitness",
        "OOB Fitness",
        "Time Left"
    )
}

/// One line of gplearn's verbose table; `remaining`: the seconds left (gplearn's estimate:
/// generations left times this generation's time).
pub fn verbose_line(log: &GenLog, remaining: f64, oob: bool) -> String {
    let left = if remaining > 60.0 {
        format!("{:.2}m", remaining / 60.0)
    } else {
        format!("{remaining:.2}s")
    };
    let oob = match (oob, log.best_oob_fitness) {
        (true, Some(v)) => fmt_g(v),
        _ => "N/A".into(),
    };
    format!(
        "{:>4} {:>8.2} {:>16} {:>8} {:>16} {:>16} {:>10}\n",
        log.generation,
        log.avg_length,
        fmt_g(log.avg_fitness),
        log.best_length,
        fmt_g(log.best_fitness),
        oob,
        left
    )
}

/// Python's `'{:g}'` (6 significant digits, trailing zeros removed).
pub fn fmt_g(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.5e}");
    // `{:e}` always has the form MANTISSAeEXP.
    let Some((mant, e)) = s.split_once('e') else {
        return s;
    };
    let e: i32 = e.parse().unwrap_or(0);
    if (-4..6).contains(&e) {
        let decimals = (5 - e).max(0) as usize;
        let f = format!("{v:.decimals$}");
        trim_zeros(&f)
    } else {
        format!(
            "{}e{}{:02}",
            trim_zeros(mant),
            if e < 0 { '-' } else { '+' },
            e.abs()
        )
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_format_like_python() {
        assert_eq!(fmt_g(0.123456789), "0.123457");
        assert_eq!(fmt_g(1234567.0), "1.23457e+06");
        assert_eq!(fmt_g(0.0001), "0.0001");
        assert_eq!(fmt_g(0.00001234), "1.234e-05");
        assert_eq!(fmt_g(2.5), "2.5");
        assert_eq!(fmt_g(100.0), "100");
    }
}
