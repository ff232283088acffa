//! The JSON Schemas in schemas/: what `bauv schema` prints, byte for byte; every committed
//! study file and every committed report's results.json valid under them; and hostile
//! variants refused by the schema as bauv refuses them.

use std::path::{Path, PathBuf};

use crate::common::{bauv, code, stdout};
use bauv::study::Study;
use serde_json::{Value, json};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn committed(name: &str) -> String {
    let path = root().join("schemas").join(format!("{name}.schema.json"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn validator(name: &str) -> jsonschema::Validator {
    let schema: Value = serde_json::from_str(&committed(name)).unwrap();
    jsonschema::draft202012::new(&schema).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The schema's complaints about `value`, one line each.
fn errors(v: &jsonschema::Validator, value: &Value) -> Vec<String> {
    v.iter_errors(value)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

/// The files of `dir` (under the root) whose path ends with `suffix`, sorted.
fn files(dir: &str, suffix: &str, depth2: bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(root().join(dir)).unwrap() {
        let path = entry.unwrap().path();
        if depth2 {
            let inner = path.join(suffix);
            if inner.is_file() {
                out.push(inner);
            }
        } else if path.to_string_lossy().ends_with(suffix) {
            out.push(path);
        }
    }
    out.sort();
    out
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn committed_schemas_are_what_bauv_schema_prints() {
    for (name, schema) in [
        ("study", bauv::schema::study()),
        ("results", bauv::schema::results()),
    ] {
        let generated = bauv::schema::to_text(&schema);
        assert!(
            committed(name) == generated,
            "schemas/{name}.schema.json differs from what the code generates: run \
             `bauv schema {name} > schemas/{name}.schema.json`"
        );
        let o = bauv(&["schema", name]);
        assert_eq!(code(&o), 0);
        assert!(
            stdout(&o) == generated,
            "bauv schema {name} prints another text"
        );
        // Deterministic: a second generation gives the same bytes.
        let again = match name {
            "study" => bauv::schema::study(),
            _ => bauv::schema::results(),
        };
        assert!(bauv::schema::to_text(&again) == generated);
    }
}

#[test]
fn every_committed_study_file_is_valid() {
    let v = validator("study");
    let studies = files("studies", ".json", false);
    assert!(studies.len() >= 5, "{studies:?}");
    for path in studies {
        let e = errors(&v, &read(&path));
        assert!(e.is_empty(), "{}: {e:#?}", path.display());
        Study::load(&path).unwrap();
    }
}

#[test]
fn every_committed_results_json_is_valid() {
    let v = validator("results");
    let results = files("reports", "results.json", true);
    assert!(results.len() >= 5, "{results:?}");
    for path in results {
        let e = errors(&v, &read(&path));
        assert!(e.is_empty(), "{}: {e:#?}", path.display());
    }
}

/// `paper.json` with `edit` applied.
fn paper_with(edit: impl FnOnce(&mut Value)) -> Value {
    let mut study = read(&root().join("studies/paper.json"));
    edit(&mut study);
    study
}

/// The schema and bauv agree on `study`: both accept it or both refuse it.
fn judged_alike(v: &jsonschema::Validator, what: &str, study: &Value, valid: bool) {
    let schema = errors(v, study);
    let parsed = Study::parse(&study.to_string(), Path::new("variant.json"));
    assert_eq!(
        schema.is_empty(),
        valid,
        "{what}: the schema says {schema:#?}"
    );
    assert_eq!(parsed.is_ok(), valid, "{what}: bauv says {parsed:?}");
}

#[test]
fn the_study_schema_refuses_what_bauv_refuses() {
    let v = validator("study");
    let refused: Vec<(&str, Value)> = vec![
        (
            "an unknown kind",
            paper_with(|s| s["kind"] = json!("fuzzy")),
        ),
        (
            "no kind",
            paper_with(|s| _ = s.as_object_mut().unwrap().remove("kind")),
        ),
        (
            "no name",
            paper_with(|s| _ = s.as_object_mut().unwrap().remove("name")),
        ),
        (
            "a name that is a number",
            paper_with(|s| s["name"] = json!(5)),
        ),
        (
            "a frequency as text",
            paper_with(|s| s["cases"][0]["freq"] = json!("8")),
        ),
        (
            "n_s negative",
            paper_with(|s| s["cases"][0]["n_s"] = json!(-1)),
        ),
        (
            "an unknown controller",
            paper_with(|s| s["cases"][0]["controller"] = json!("fuzzy")),
        ),
        (
            "a case without d_cg",
            paper_with(|s| _ = s["cases"][0].as_object_mut().unwrap().remove("d_cg")),
        ),
        (
            "an unknown top-level field",
            paper_with(|s| s["cass"] = json!([])),
        ),
        (
            "an unknown case field",
            paper_with(|s| s["cases"][0]["frq"] = json!(8)),
        ),
        (
            "an unknown vehicle field",
            paper_with(|s| s["vehicle"] = json!({"mas": 1})),
        ),
        (
            "an unknown section",
            paper_with(|s| s["sections"] = json!(["model", "zeroes"])),
        ),
        (
            "a sweep field in a paper study",
            paper_with(|s| s["sweep"] = json!({})),
        ),
        (
            "an axis with a stray field",
            json!({
                "name": "a", "kind": "sweep", "sweep": {"freq": {"start": 2, "stop": 3, "count": 2, "step": 1}}
            }),
        ),
        (
            "a robustness study without samples",
            json!({
                "name": "r", "kind": "robustness",
                "uncertainty": [{"param": "mass", "distribution": "uniform", "width": 0.1}],
                "points": [{"name": "p", "freq": 8, "d_cg": 0}]
            }),
        ),
        (
            "an unknown uncertain parameter",
            json!({
                "name": "r", "kind": "robustness", "samples": 10,
                "uncertainty": [{"param": "colour", "distribution": "uniform", "width": 0.1}],
                "points": [{"name": "p", "freq": 8, "d_cg": 0}]
            }),
        ),
        (
            "a $schema that is a number",
            paper_with(|s| s["$schema"] = json!(1)),
        ),
    ];
    for (what, study) in &refused {
        judged_alike(&v, what, study, false);
    }
    let accepted: Vec<(&str, Value)> = vec![
        ("paper.json", paper_with(|_| {})),
        (
            "a $schema member",
            paper_with(|s| s["$schema"] = json!("../schemas/study.schema.json")),
        ),
        (
            "no title",
            paper_with(|s| _ = s.as_object_mut().unwrap().remove("title")),
        ),
        (
            "a case without n_s",
            paper_with(|s| _ = s["cases"][0].as_object_mut().unwrap().remove("n_s")),
        ),
        (
            "a vehicle subset",
            paper_with(|s| s["vehicle"] = json!({"mass": 20})),
        ),
        (
            "an axis as a list",
            json!({"name": "a", "kind": "sweep", "sweep": {"freq": [6, 8]}}),
        ),
    ];
    for (what, study) in &accepted {
        judged_alike(&v, what, study, true);
    }
}

#[test]
fn the_results_schema_refuses_what_bauv_redraw_refuses() {
    let v = validator("results");
    let stored = read(&root().join("reports/zero-atlas/results.json"));
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut r = stored.clone();
        edit(&mut r);
        r
    };
    let refused: Vec<(&str, Value)> = vec![
        (
            "another format_version",
            with(&|r| r["format_version"] = json!("0")),
        ),
        (
            "no format_version",
            with(&|r| _ = r.as_object_mut().unwrap().remove("format_version")),
        ),
        (
            "a format_version that is a number",
            with(&|r| r["format_version"] = json!(1)),
        ),
        ("an unknown kind", with(&|r| r["kind"] = json!("fuzzy"))),
        ("a name that is a number", with(&|r| r["name"] = json!(5))),
        (
            "a missing member",
            with(&|r| _ = r.as_object_mut().unwrap().remove("maps")),
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (what, results) in &refused {
        let e = errors(&v, results);
        assert!(!e.is_empty(), "{what}: the schema accepts it");
        std::fs::write(dir.path().join("results.json"), results.to_string()).unwrap();
        let read = bauv::report::read_results(dir.path());
        assert!(read.is_err(), "{what}: bauv reads it");
    }
    assert!(errors(&v, &stored).is_empty());
}
