//! The scripts' JSON files as `normfit report` reads them: `data/script_outputs.json` defines
//! their keys once; the Rust types read and write exactly those keys, and the committed files
//! parse.

use normfit::report::inputs::{self, CheckFile, EnginesFile, Renders, Srbench};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use std::path::Path;

fn schema() -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/script_outputs.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A value of schema type `ty` with every key present (optional ones too).
fn example(types: &Value, ty: &str) -> Value {
    let ty = ty.strip_suffix("|null").unwrap_or(ty);
    match ty {
        "string" => json!("s"),
        "number" => json!(0.5),
        "integer" => json!(3),
        "bool" => json!(true),
        _ if ty.starts_with('[') => json!([example(types, &ty[1..ty.len() - 1])]),
        _ if ty.starts_with('{') => json!({ "key": example(types, &ty[1..ty.len() - 1]) }),
        name => {
            let fields = types[name]
                .as_object()
                .unwrap_or_else(|| panic!("type {name} is not defined"));
            let mut o = serde_json::Map::new();
            for (k, t) in fields {
                o.insert(
                    k.trim_end_matches('?').to_string(),
                    example(types, t.as_str().unwrap()),
                );
            }
            Value::Object(o)
        }
    }
}

fn round_trips<T: DeserializeOwned + Serialize>(output: &str) {
    let s = schema();
    let root = s["outputs"][output]["root"].as_str().unwrap();
    let doc = example(&s["types"], root);
    let parsed: T = serde_json::from_value(doc.clone())
        .unwrap_or_else(|e| panic!("{output}: the Rust type does not read the schema's keys: {e}"));
    assert_eq!(
        serde_json::to_value(&parsed).unwrap(),
        doc,
        "{output}: the Rust type's keys differ from data/script_outputs.json"
    );
}

#[test]
fn each_script_output_type_has_exactly_the_keys_the_schema_defines() {
    round_trips::<CheckFile>("check_gplearn");
    round_trips::<EnginesFile>("compare_engines");
    round_trips::<Renders>("furnace_render");
    round_trips::<Srbench>("srbench");
}

#[test]
fn the_schema_names_every_output_the_report_reads_and_each_root_type_exists() {
    let s = schema();
    let outputs = s["outputs"].as_object().unwrap();
    assert_eq!(
        outputs.keys().collect::<Vec<_>>(),
        [
            "check_gplearn",
            "compare_engines",
            "furnace_render",
            "srbench"
        ]
    );
    for (name, o) in outputs {
        let root = o["root"].as_str().unwrap();
        assert!(s["types"][root].is_object(), "{name}: no type {root}");
    }
}

#[test]
fn the_committed_script_outputs_parse() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let check: Option<CheckFile> =
        inputs::load(&root.join("fits/measurements/check_gplearn.json"), "check").unwrap();
    assert!(!check.unwrap().search.grids.is_empty());
    let e: Option<EnginesFile> = inputs::load(
        &root.join("fits/measurements/compare_engines.json"),
        "engines",
    )
    .unwrap();
    assert!(!e.unwrap().runs.is_empty());
    assert!(
        Renders::load(&root.join("fits/measurements/furnace_render.json"))
            .unwrap()
            .is_some()
    );
    assert!(
        Srbench::load(&root.join("fits/measurements/srbench/srbench.json"))
            .unwrap()
            .is_some()
    );
}

#[test]
fn a_script_output_that_does_not_parse_is_an_error_naming_the_file_and_script() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("check_gplearn.json");
    std::fs::write(&p, r#"{"search": {"grids": 3}}"#).unwrap();
    let e = inputs::load::<CheckFile>(&p, "scripts/check_gplearn.py").unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("check_gplearn.json") && text.contains("scripts/check_gplearn.py"),
        "{text}"
    );
    assert!(
        inputs::load::<CheckFile>(&dir.path().join("absent.json"), "x")
            .unwrap()
            .is_none()
    );
}
