//! The white-furnace test against the independent scipy computation of
//! `scripts/reference_furnace.py` (`data/reference_furnace.csv`: plain spherical angles, straight
//! from the BRDF definitions).

use crate::common;
use common::*;
use normfit::furnace::{Use, albedo};
use normfit::integral::coef_for;

fn rows() -> Vec<(f64, f64, f64, Use, f64, f64, f64)> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference_furnace.csv"
    ))
    .unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let x = |i: usize| f[i].parse::<f64>().unwrap();
            (
                x(0),
                x(1),
                x(2),
                Use::from_name(f[3]).unwrap(),
                x(4),
                x(5),
                x(6),
            )
        })
        .collect()
}

#[test]
fn albedo_matches_the_independent_quadrature_for_every_use_material_and_angle() {
    let rows = rows();
    assert_eq!(rows.len(), 48);
    for (n, k, q, u, deg, coef_ref, albedo_ref) in rows {
        let c = coef_for(n, k, q, u.normalization()).unwrap();
        assert!(
            (c.coef - coef_ref).abs() <= 1e-9 * coef_ref,
            "coef {n} {k} {q} {u:?}: {} vs {coef_ref}",
            c.coef
        );
        let a = albedo(n, k, q, u, c.coef, deg).unwrap();
        assert!(
            (a.albedo - albedo_ref).abs() <= 1e-6,
            "{n} {k} {q} {u:?} {deg}: {} vs {albedo_ref}",
            a.albedo
        );
        assert!(a.albedo_err <= 1e-8, "{a:?}");
    }
}

#[test]
fn furnace_prints_the_documented_json() {
    let o = normfit(&[
        "furnace",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.5",
        "--use",
        "microfacet",
        "--angles",
        "0,30,60,80",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["n", "k", "Q", "use", "method", "coef", "rows"] {
        assert!(v.get(key).is_some(), "{key}: {v}");
    }
    assert_eq!(v["use"], "microfacet");
    assert_eq!(v["method"], "exact");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let first = &rows[0];
    assert_eq!(first["theta_i_deg"], 0.0);
    assert!((first["albedo"].as_f64().unwrap() - 1.0).abs() < 1e-10);
    assert!(first["albedo_err"].as_f64().unwrap() < 1e-8);
}

#[test]
fn furnace_and_coef_refuse_what_does_not_apply() {
    // The paper's formula and the built-in fit are the paper's coefficient, not the Blinn BRDF's.
    let o = normfit(&[
        "furnace",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.5",
        "--use",
        "blinn-brdf",
        "--method",
        "paper",
    ]);
    assert_usage_error(&o, "blinn-brdf");
    let o = normfit(&[
        "coef",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.5",
        "--use",
        "blinn-brdf",
        "--method",
        "fit",
    ]);
    assert_usage_error(&o, "blinn-brdf");
    let o = normfit(&[
        "furnace", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "phong", "--angles", "0,90",
    ]);
    assert_usage_error(&o, "0 <= theta_i < 90");
    let o = normfit(&[
        "furnace", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "blinn",
    ]);
    assert_usage_error(&o, "phong, microfacet or blinn-brdf");
}

#[test]
fn coef_for_the_blinn_brdf_makes_its_normal_incidence_albedo_one() {
    let o = normfit(&[
        "coef",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.5",
        "--use",
        "blinn-brdf",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = v["coef"].as_f64().unwrap();
    assert_eq!(v["use"], "blinn-brdf");
    // c times its integral is 1: the integral is 1 / (2 pi c).
    let int = v["int"].as_f64().unwrap();
    assert!((c * 2.0 * std::f64::consts::PI * int - 1.0).abs() < 1e-14);
    let a = albedo(50.0, 3.0, 0.5, Use::BlinnBrdf, c, 0.0).unwrap();
    assert!((a.albedo - 1.0).abs() < 1e-10);
}
