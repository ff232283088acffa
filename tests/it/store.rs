//! Storing: rounding, the results round trip, atomic files and folders that never destroy
//! what bauv did not write.

use crate::common;

use crate::common::{bauv, code, committed_study, files, stderr};
use bauv::store::{self, MARKER, StoreError};

#[test]
fn rounding_is_idempotent_and_keeps_twelve_digits() {
    let v = vec![std::f64::consts::PI, 1.0 / 3.0, -2.5e-17, 0.0];
    let once = store::to_rounded_json(&v, false).unwrap();
    let back: Vec<f64> = serde_json::from_str(&once).unwrap();
    assert_eq!(store::to_rounded_json(&back, false).unwrap(), once);
    assert!((back[0] - std::f64::consts::PI).abs() < 1e-11);
    assert_eq!(once, "[3.14159265359,0.333333333333,-2.5e-17,0.0]");
}

#[test]
fn results_read_back_equal_and_store_the_same_text() {
    let results = bauv::run_study(&common::small_paper()).unwrap();
    let (stored, text) = store::round_trip(&results).unwrap();
    let (again, text2) = store::round_trip(&stored).unwrap();
    assert_eq!(text, text2);
    assert_eq!(stored, again);
    // Long series stay on one line each (most of the lines are the claims' fields, one per
    // line; a series written one number per line would add tens of thousands).
    assert!(
        text.lines().count() < 3000,
        "{} lines",
        text.lines().count()
    );
}

#[test]
fn a_failed_fill_leaves_the_earlier_folder_intact_and_no_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    store::atomic_dir(&out, |tmp| -> Result<(), StoreError> {
        std::fs::write(tmp.join("index.html"), "first").unwrap();
        Ok(())
    })
    .unwrap();
    let err = store::atomic_dir(&out, |tmp| -> Result<(), StoreError> {
        std::fs::write(tmp.join("index.html"), "half").unwrap();
        Err(StoreError::Json {
            path: "x".into(),
            message: "boom".into(),
        })
    });
    assert!(err.is_err());
    assert_eq!(
        std::fs::read_to_string(out.join("index.html")).unwrap(),
        "first"
    );
    assert_eq!(files(dir.path()), ["rep"]);
    // A successful swap replaces the folder as a whole and leaves nothing beside it.
    store::atomic_dir(&out, |tmp| -> Result<(), StoreError> {
        std::fs::write(tmp.join("other.html"), "second").unwrap();
        Ok(())
    })
    .unwrap();
    assert_eq!(files(&out), [MARKER, "other.html"]);
    assert_eq!(files(dir.path()), ["rep"]);
}

#[test]
fn report_refuses_a_folder_bauv_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let notes = dir.path().join("notes");
    std::fs::create_dir(&notes).unwrap();
    std::fs::write(notes.join("precious.txt"), "draft").unwrap();
    let study = dir.path().join("s.json");
    std::fs::write(
        &study,
        r#"{"name": "s", "kind": "paper", "sections": ["model"], "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 2}]}"#,
    )
    .unwrap();
    let o = bauv(&[
        "report",
        study.to_str().unwrap(),
        "--out",
        notes.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("not a bauv report"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(notes.join("precious.txt")).unwrap(),
        "draft"
    );
    // An empty folder, and then the report it became, may be written.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = empty.to_str().unwrap();
    assert_eq!(
        code(&bauv(&["report", study.to_str().unwrap(), "--out", out])),
        0
    );
    assert_eq!(
        code(&bauv(&["report", study.to_str().unwrap(), "--out", out])),
        0
    );
    assert!(empty.join(MARKER).is_file());
}

#[test]
fn file_outputs_follow_symlinks_and_may_not_share_a_path() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("target.csv");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    store::write_file_atomic(&link, b"new").unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    let f = dir.path().join("f.json");
    let o = bauv(&[
        "sweep",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--quiet",
        "--json",
        f.to_str().unwrap(),
        "--boundary",
        f.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    assert!(!f.exists());
}

#[test]
fn the_committed_reports_carry_the_marker() {
    let reports = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports");
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(&reports).unwrap() {
        let dir = entry.unwrap().path();
        if dir.is_dir() {
            let name = dir.file_name().unwrap().to_string_lossy().to_string();
            assert!(dir.join(MARKER).is_file(), "reports/{name} has no {MARKER}");
            // Each committed report is the report of the study file of its name.
            let study = committed_study(&format!("{name}.json"));
            assert_eq!(study.name, name, "studies/{name}.json");
            seen.push(name);
        }
    }
    seen.sort();
    assert!(
        seen.len() >= 5 && seen.iter().any(|n| n == "paper"),
        "{seen:?}"
    );
}
