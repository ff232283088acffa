//! Redraw: a report re-rendered from its results.json equals the report that stored them.

use crate::common;

use crate::common::{bauv, code, files, small_atlas, small_paper, stderr};

fn assert_same_folders(a: &std::path::Path, b: &std::path::Path) {
    assert_eq!(files(a), files(b));
    for n in files(a) {
        assert!(
            std::fs::read(a.join(&n)).unwrap() == std::fs::read(b.join(&n)).unwrap(),
            "{n} differs"
        );
    }
}

#[test]
fn redraw_is_byte_identical_for_both_kinds() {
    let dir = tempfile::tempdir().unwrap();
    for (name, study) in [("paper", small_paper()), ("atlas", small_atlas())] {
        let first = dir.path().join(name);
        let results = bauv::run_study(&study).unwrap();
        bauv::write_report(&results, &first).unwrap();
        let again = dir.path().join(format!("{name}-again"));
        let w = bauv::redraw(&first, Some(&again)).unwrap();
        assert!(!w.figures.is_empty());
        assert_same_folders(&first, &again);
        // In place, too.
        bauv::redraw(&first, None).unwrap();
        assert_same_folders(&first, &again);
    }
}

#[test]
fn the_committed_robust_tuning_report_redraws_to_its_bytes() {
    // Its results hold a robust tuning (validation, scenario log, front): the page and every
    // figure come back byte for byte from results.json alone.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let again = dir.path().join("r");
    bauv::redraw(&root.join("reports/robust-tuning"), Some(&again)).unwrap();
    assert_same_folders(&root.join("reports/robust-tuning"), &again);
}

#[test]
fn redraw_of_a_robustness_report_is_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let study = common::study(
        r#"{
        "name": "robust", "kind": "robustness",
        "uncertainty": [{"param": "n_r", "distribution": "uniform", "width": 0.1},
                        {"param": "d_cg", "distribution": "normal", "width": 0.002}],
        "points": [{"name": "a", "freq": 8, "d_cg": 0}, {"name": "b", "freq": 6, "d_cg": 0.15}],
        "samples": 40, "fan": 4,
        "specs": [{"figure": "settling_s", "bound": 8}],
        "atlas": {"freq": [6, 8], "d_cg": [0, 0.15], "samples": 10}
    }"#,
    );
    let first = dir.path().join("r");
    let w = bauv::write_report(&bauv::run_study(&study).unwrap(), &first).unwrap();
    assert_eq!(w.figures.len(), 6);
    let again = dir.path().join("r2");
    bauv::redraw(&first, Some(&again)).unwrap();
    assert_same_folders(&first, &again);
}

#[test]
fn cli_redraw_writes_the_same_report_and_names_a_missing_one() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("r");
    bauv::write_report(&bauv::run_study(&small_paper()).unwrap(), &first).unwrap();
    let out = dir.path().join("r2");
    let o = bauv(&[
        "redraw",
        first.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("figures"));
    assert_same_folders(&first, &out);
    let o = bauv(&["redraw", dir.path().join("nothing").to_str().unwrap()]);
    assert_ne!(code(&o), 0);
    assert!(stderr(&o).contains("results.json"), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim_end().lines().count(), 1);
}

#[test]
fn the_committed_output_feedback_report_redraws_to_its_bytes() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let again = dir.path().join("r");
    bauv::redraw(&root.join("reports/output-feedback"), Some(&again)).unwrap();
    assert_same_folders(&root.join("reports/output-feedback"), &again);
}

#[test]
fn a_redraw_into_a_folder_inside_the_report_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let za = tmp.path().join("za");
    let committed =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/vehicle-controller");
    std::fs::create_dir(&za).unwrap();
    for f in crate::common::files(&committed) {
        std::fs::copy(committed.join(&f), za.join(&f)).unwrap();
    }
    for sub in ["sub", "a/b"] {
        let out = za.join(sub);
        let o = crate::common::bauv(&[
            "redraw",
            za.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            crate::common::code(&o),
            2,
            "{sub}: {}",
            crate::common::stderr(&o)
        );
        assert!(
            !out.exists() && !za.join("a").exists(),
            "{sub}: nothing written inside the report"
        );
    }
    let o = crate::common::bauv(&["redraw", za.to_str().unwrap()]);
    assert_eq!(crate::common::code(&o), 0, "{}", crate::common::stderr(&o));
}
