//! Study files: parsing as a tagged kind, positioned errors, validation before computing.

use std::path::Path;

use crate::common::{committed_study, parse_err};
use bauv::kinds::paper::ControllerKind;
use bauv::study::StudyKind;

#[test]
fn paper_study_has_the_eight_cases() {
    let s = committed_study("paper.json");
    let StudyKind::Paper(p) = &s.kind else {
        panic!("paper.json is a paper study")
    };
    assert_eq!(p.cases.len(), 8);
    let optimal = p
        .cases
        .iter()
        .filter(|c| c.controller == ControllerKind::Optimal)
        .count();
    assert_eq!(optimal, 4);
    assert!(p.cases.iter().all(|c| c.n_s == 4));
    assert_eq!(p.tune.len(), 3);
    // One tuning asks for loop margins as well.
    let robust = &p.tune[1].specs;
    assert_eq!(
        (robust.min_phase_margin_deg, robust.min_disk_margin),
        (Some(30.0), Some(0.4))
    );
    assert!(p.sections.contains(&bauv::kinds::paper::Section::Margins));
    assert_eq!(s.model.weights.q, [1000.0; 4]);
}

#[test]
fn zero_atlas_study_file_is_valid() {
    let s = committed_study("zero-atlas.json");
    let StudyKind::Sweep(a) = &s.kind else {
        panic!("zero-atlas.json is a sweep study")
    };
    assert_eq!(a.sweep.n_s, vec![1, 2, 4, 8]);
    assert_eq!(s.kind.tag(), "sweep");
    assert_eq!(
        s.title,
        "Zero atlas: where the fin-steered BAUV's design model is nonminimum phase"
    );
}

#[test]
fn malformed_json_names_file_line_and_column() {
    let e = parse_err("{\n  \"name\": \"x\",\n  \"kind\": \"paper\"\n  \"cases\": []\n}");
    assert!(e.starts_with("bad.json:4:3"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

#[test]
fn text_after_the_study_object_is_refused_with_its_position() {
    let good = r#"{"name": "x", "kind": "sweep", "sweep": {"freq": [6, 8], "d_cg": [0, 0.1], "n_s": [4]}}"#;
    assert!(bauv::Study::parse(good, Path::new("ok.json")).is_ok());
    assert!(bauv::Study::parse(&format!("{good}\n\n  "), Path::new("ok.json")).is_ok());
    let after = good.chars().count() + 2;
    for (tail, column) in [(" x", after), ("\n{\"name\": \"y\"}", 1), (" []", after)] {
        let e = parse_err(&format!("{good}{tail}"));
        let line = if tail.starts_with('\n') { 2 } else { 1 };
        assert!(
            e.starts_with(&format!("bad.json:{line}:{column}")),
            "{tail:?}: {e}"
        );
        assert!(e.contains("text after the study's JSON object"), "{e}");
        assert_eq!(e.lines().count(), 1);
    }
}

#[test]
fn unknown_fields_and_kinds_are_named() {
    let e = parse_err(r#"{"name": "x", "kind": "paper", "cases": [], "colour": 1}"#);
    assert!(e.contains("colour") && e.starts_with("bad.json:1:"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "fuzzy", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(
        e.contains("cases[0].controller") && e.contains("fuzzy") && e.starts_with("bad.json:1:"),
        "{e}"
    );
    let e = parse_err(r#"{"name": "x", "kind": "survey", "cases": []}"#);
    assert!(e.contains("kind") && e.contains("survey"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "paper", "vehicle": {"mas": 3}, "cases": []}"#);
    assert!(e.contains("vehicle") && e.contains("mas"), "{e}");
    // A field of one kind in a study of another is unknown there.
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "sweep": {}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("unknown field `sweep`"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "sweep", "cases": [], "sweep": {}}"#);
    assert!(e.contains("unknown field `cases`"), "{e}");
    // Unknown keys inside an axis.
    let e = parse_err(
        r#"{"name": "x", "kind": "sweep", "sweep": {"freq": {"start": 1, "stop": 2, "count": 3, "step": 1}}}"#,
    );
    assert!(e.contains("sweep.freq"), "{e}");
    let e = parse_err(r#"{"name": "x", "cases": []}"#);
    assert!(e.contains("kind") && e.contains("missing"), "{e}");
}

#[test]
fn invalid_values_are_named_with_their_path_and_value() {
    let case = |extra: &str| {
        format!(
            r#"{{"name": "x", "kind": "paper", "cases": [{{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0{extra}}}]}}"#
        )
    };
    let e = parse_err(&case(r#", "n_s": 0"#));
    assert!(
        e.contains("cases[0].n_s") && e.contains("invalid value 0"),
        "{e}"
    );
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": -2, "d_cg": 0}]}"#,
    );
    assert!(e.contains("cases[0].freq") && e.contains("-2"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "vehicle": {"mass": -1}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("vehicle.mass") && e.contains("-1"), "{e}");
    for (field, v) in [("length", "-1"), ("u", "0")] {
        let e = parse_err(&format!(
            r#"{{"name": "x", "kind": "paper", "vehicle": {{"{field}": {v}}}, "cases": [{{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}}]}}"#
        ));
        assert!(
            e.contains(&format!("vehicle.{field}")) && e.contains("positive"),
            "{e}"
        );
    }
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "weights": {"mu": 0}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("weights.mu"), "{e}");
    let e = parse_err(
        r#"{"name": "../x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("name") && e.contains("../x"), "{e}");
    // Names become file names: a long one is refused before anything is computed, shortened.
    let long = "n".repeat(300);
    let e = parse_err(&format!(
        r#"{{"name": "x", "kind": "paper", "cases": [{{"name": "{long}", "controller": "optimal", "freq": 8, "d_cg": 0}}]}}"#
    ));
    assert!(
        e.contains("cases[0].name") && e.contains("300 characters") && e.len() < 200,
        "{e}"
    );
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "sections": ["model", "model"], "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("sections[1]") && e.contains("twice"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "fin_forcing": {"bias_deg": [0, 10, 1e308]}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("fin_forcing.bias_deg[2]"), "{e}");
}

#[test]
fn sweep_study_errors_name_the_field() {
    let e = parse_err(r#"{"name": "x", "kind": "sweep"}"#);
    assert!(e.contains("sweep") && e.contains("missing"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "sweep", "sweep": {"n_s": [1, 0]}}"#);
    assert!(
        e.contains("sweep.n_s[1]") && e.contains("invalid value 0"),
        "{e}"
    );
    let e = parse_err(r#"{"name": "x", "kind": "sweep", "sweep": {"freq": [0, 2]}}"#);
    assert!(e.contains("sweep.freq") && e.contains('0'), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "sweep", "sweep": {"freq": {"start": 1, "stop": 2, "count": 99999999}}}"#,
    );
    assert!(e.contains("sweep.freq") && e.contains("99999999"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "sweep", "sweep": {"dcg": [0, 2]}}"#);
    assert!(e.contains("dcg"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "sweep", "sweep": {"duration": 1e9}}"#);
    assert!(e.contains("sweep.duration") && e.contains("at most"), "{e}");
}

#[test]
fn non_utf8_files_get_a_position() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.json");
    std::fs::write(&path, b"{\n  \"name\": \"caf\xe9\"\n}").unwrap();
    let e = bauv::Study::load(&path).unwrap_err().to_string();
    assert!(e.contains("latin1.json:2:15") && e.contains("UTF-8"), "{e}");
}

#[test]
fn a_study_round_trips_through_serde() {
    let s = committed_study("paper.json");
    let json = serde_json::to_string(&s).unwrap();
    let back: bauv::Study = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
    assert!(back.validate().is_ok());
}

/// `studies/README.md` lists every study kind in its `kind` row (the kinds as the parser
/// names them), names every committed study file, and every file path it quotes exists
/// (paths with a `/` from the repository's root).
#[test]
fn the_studies_readme_lists_every_kind_and_only_files_that_exist() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("studies/README.md")).unwrap();
    let err = parse_err(r#"{"name": "x", "kind": "no-such-kind"}"#);
    let expected = err
        .split("expected")
        .nth(1)
        .expect("the error lists the kinds");
    let kinds: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    assert!(kinds.len() >= 3, "{err}");
    let row = readme
        .lines()
        .find(|l| l.starts_with("| `kind` |"))
        .expect("a `kind` row");
    for k in &kinds {
        assert!(
            row.contains(&format!("`\"{k}\"`")),
            "{k} missing from {row}"
        );
    }
    for entry in std::fs::read_dir(root.join("studies")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".json") {
            assert!(readme.contains(&format!("`{name}`")), "{name} not named");
        }
    }
    for quoted in readme.split('`').skip(1).step_by(2) {
        let file = [".md", ".json", ".rs", ".html"]
            .iter()
            .any(|e| quoted.ends_with(e));
        if !file || quoted.contains('<') || quoted.contains(' ') {
            continue;
        }
        let path = if quoted.contains('/') {
            root.join(quoted)
        } else if quoted == "results.json" {
            continue; // a report's file, not the repository's
        } else {
            root.join("studies").join(quoted)
        };
        assert!(
            path.exists(),
            "studies/README.md quotes {quoted}, which does not exist"
        );
    }
    // Markdown links, relative to the folder.
    for link in readme.split("](").skip(1) {
        let target = link.split(')').next().unwrap().split('#').next().unwrap();
        if !target.contains("://") && !target.is_empty() {
            assert!(
                root.join("studies").join(target).exists(),
                "a link to {target}"
            );
        }
    }
}

/// The registry's kinds are the ones users meet: each has a study file in `studies/` whose
/// report is committed, and the message for an unknown kind names exactly them.
#[test]
fn every_kind_of_the_registry_has_a_study_file_with_a_committed_report() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut studies = Vec::new();
    for e in std::fs::read_dir(root.join("studies")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            studies.push(bauv::Study::load(&p).unwrap());
        }
    }
    assert!(bauv::kinds::TAGS.len() >= 3, "{:?}", bauv::kinds::TAGS);
    for tag in bauv::kinds::TAGS {
        let committed = studies.iter().any(|s| {
            s.kind.tag() == *tag
                && root
                    .join("reports")
                    .join(&s.name)
                    .join("results.json")
                    .is_file()
        });
        assert!(
            committed,
            "no study file of kind {tag} with a committed report"
        );
    }
    let e = bauv::Study::parse(r#"{"name": "x", "kind": "nope"}"#, "x.json".as_ref())
        .unwrap_err()
        .to_string();
    let named = e.matches('`').count() / 2;
    assert_eq!(named, bauv::kinds::TAGS.len() + 1, "{e}");
    for tag in bauv::kinds::TAGS {
        assert!(e.contains(&format!("`{tag}`")), "{e}");
    }
}
