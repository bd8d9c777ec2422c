//! normfit's integrals against the independent 30-digit mpmath fixtures made by
//! `scripts/reference.py` (`data/reference_int.csv`, `data/reference_grid.csv`).

use normfit::integral::{self, Method};

struct Ref {
    n: f64,
    k: f64,
    q: f64,
    extreme: bool,
    int: f64,
    coef: f64,
}

fn load(path: &str) -> Vec<Ref> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (cn, ck, cq, ci, cc) = (col("n"), col("k"), col("Q"), col("int"), col("coef"));
    let cr = headers.iter().position(|h| h == "regime");
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            Ref {
                n: f(cn),
                k: f(ck),
                q: f(cq),
                extreme: cr.is_some_and(|i| &r[i] == "extreme"),
                int: f(ci),
                coef: f(cc),
            }
        })
        .collect()
}

#[test]
fn integrals_match_the_30_digit_reference() {
    let refs = load("data/reference_int.csv");
    assert!(refs.len() >= 200);
    let (mut worst_regular, mut worst_extreme) = (0.0f64, 0.0f64);
    for r in &refs {
        let c = integral::coef(r.n, r.k, r.q).unwrap();
        let rel_int = (c.int.value / r.int - 1.0).abs();
        let rel_coef = (c.coef / r.coef - 1.0).abs();
        let tol = if r.extreme { 1e-10 } else { 1e-12 };
        assert!(
            rel_int <= tol && rel_coef <= tol,
            "n={} k={} Q={}: int {} vs {} ({rel_int:e}), coef {} vs {} ({rel_coef:e})",
            r.n,
            r.k,
            r.q,
            c.int.value,
            r.int,
            c.coef,
            r.coef
        );
        // The error estimate bounds the true error (the reference itself is rounded to f64,
        // half an ulp).
        let true_err = (c.int.value - r.int).abs();
        assert!(
            true_err <= c.int.err + r.int * f64::EPSILON / 2.0,
            "n={} k={} Q={}: error {true_err:e} above the estimate {:e}",
            r.n,
            r.k,
            r.q,
            c.int.err
        );
        assert!((c.coef - r.coef).abs() <= c.coef_err + r.coef * f64::EPSILON / 2.0);
        let w = if r.extreme {
            &mut worst_extreme
        } else {
            &mut worst_regular
        };
        *w = w.max(rel_int);
    }
    eprintln!("worst relative error: regular {worst_regular:e}, extreme {worst_extreme:e}");
}

#[test]
fn closed_form_and_quadrature_agree_on_the_reference_points() {
    let mut both = 0;
    for r in load("data/reference_int.csv") {
        let Some(cf) = integral::int_with(r.n, r.k, r.q, Method::ClosedForm).unwrap() else {
            continue;
        };
        let qu = integral::int_with(r.n, r.k, r.q, Method::Quadrature)
            .unwrap()
            .unwrap();
        both += 1;
        let rel = (cf.value / qu.value - 1.0).abs();
        assert!(rel <= 1e-12, "n={} k={} Q={}: {rel:e}", r.n, r.k, r.q);
        // The closed form's own bound must hold too.
        assert!((cf.value - r.int).abs() <= cf.err + r.int * f64::EPSILON / 2.0);
    }
    assert!(both >= 80, "only {both} points have an integer k");
}

#[test]
fn committed_grids_match_the_reference() {
    let refs = load("data/reference_grid.csv");
    let mut seen = 0;
    for (file, qs) in [
        ("data/grid_low.csv", 0.1..=0.4),
        ("data/grid_high.csv", 0.5..=0.9),
    ] {
        let mut rdr = csv::Reader::from_path(file).unwrap();
        assert_eq!(rdr.headers().unwrap(), vec!["n", "k", "Q", "coef"]);
        for rec in rdr.records() {
            let rec = rec.unwrap();
            let v: Vec<f64> = rec.iter().map(|x| x.parse().unwrap()).collect();
            assert!(qs.contains(&v[2]));
            let r = refs
                .iter()
                .find(|r| r.n == v[0] && r.k == v[1] && r.q == v[2])
                .expect("grid point missing from the reference");
            assert!(
                (v[3] / r.coef - 1.0).abs() <= 1e-12,
                "{file}: {v:?} vs {}",
                r.coef
            );
            seen += 1;
        }
    }
    assert_eq!(seen, refs.len());
}
