//! Study files, report contexts, figures and the written report.

use std::path::Path;

use bauv::figures::{self, PoleZeroData, ResponseData};
use bauv::report::{paper_context, write_paper_report};
use bauv::studies::paper;
use bauv::study::Study;

fn paper_study() -> Study {
    Study::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/paper.json"
    )))
    .unwrap()
}

/// A small study: two cases, short runs.
fn small_study() -> Study {
    let text = r#"{
        "name": "small", "kind": "paper",
        "sections": ["model", "fin_forcing", "zeros", "pole_zero", "cases", "claims"],
        "cases": [
            {"name": "a", "figure": "Fig. 6", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 6, "paper_zeros": [0.0965, -1.5548]},
            {"name": "b", "controller": "inverse", "freq": 6, "d_cg": 0, "duration": 8, "paper_zeros": [-1.6813, 0.0331]}
        ]
    }"#;
    Study::parse(text, Path::new("small.json")).unwrap()
}

fn parse_err(text: &str) -> String {
    Study::parse(text, Path::new("bad.json"))
        .unwrap_err()
        .to_string()
}

#[test]
fn paper_study_has_the_eight_cases() {
    let s = paper_study();
    assert_eq!(s.cases.len(), 8);
    let optimal = s
        .cases
        .iter()
        .filter(|c| c.controller == bauv::study::ControllerKind::Optimal)
        .count();
    assert_eq!(optimal, 4);
    assert!(s.cases.iter().all(|c| c.n_s == 4));
}

#[test]
fn malformed_json_names_file_line_and_column() {
    let e = parse_err("{\n  \"name\": \"x\",\n  \"kind\": \"paper\"\n  \"cases\": []\n}");
    assert!(e.starts_with("bad.json:4:3"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

#[test]
fn unknown_fields_and_kinds_are_named() {
    let e = parse_err(r#"{"name": "x", "kind": "paper", "cases": [], "colour": 1}"#);
    assert!(e.contains("colour") && e.starts_with("bad.json:1:"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "fuzzy", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(
        e.contains("cases[0].controller") && e.contains("fuzzy"),
        "{e}"
    );
    let e = parse_err(r#"{"name": "x", "kind": "survey", "cases": []}"#);
    assert!(e.contains("kind") && e.contains("survey"), "{e}");
    let e = parse_err(r#"{"name": "x", "kind": "paper", "vehicle": {"mas": 3}, "cases": []}"#);
    assert!(e.contains("vehicle") && e.contains("mas"), "{e}");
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
    let e = parse_err(&case(r#", "freq": -2"#));
    // duplicate key: serde reports it; a fresh negative frequency is checked below.
    assert!(e.contains("freq"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": -2, "d_cg": 0}]}"#,
    );
    assert!(e.contains("cases[0].freq") && e.contains("-2"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 1e999, "d_cg": 0}]}"#,
    );
    assert!(
        e.contains("cases[0].freq") || e.contains("out of range"),
        "{e}"
    );
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "vehicle": {"mass": -1}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("vehicle.mass") && e.contains("-1"), "{e}");
    let e = parse_err(
        r#"{"name": "x", "kind": "paper", "weights": {"mu": 0}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("weights.mu"), "{e}");
    let e = parse_err(
        r#"{"name": "../x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
    );
    assert!(e.contains("name") && e.contains("../x"), "{e}");
}

#[test]
fn context_holds_formatted_values() {
    let r = paper::run(&paper_study()).unwrap();
    let ctx = paper_context(&r);
    // 8 responses, 8 pole–zero maps, the fin forcing and the feasible tuning (the
    // infeasible one has nothing tuned to draw).
    assert_eq!(ctx.figure_count, 18);
    assert!(ctx.tuning[1].figure.is_empty());
    assert_eq!(ctx.tuning.len(), 2);
    assert_eq!(ctx.tuning[0].status, "all specs met");
    assert_eq!(ctx.tuning[1].status, "infeasible");
    assert!(ctx.tuning[1].diagnosis.contains("max_undershoot_deg"));
    assert_eq!(ctx.zeros.len(), 4);
    let z8 = &ctx.zeros[0];
    assert_eq!(z8.toolbox, "−1.5197, 0.1118");
    assert!(z8.agreement.starts_with("differs"));
    let z6 = ctx
        .zeros
        .iter()
        .find(|z| z.design.starts_with("6 Hz, d_cg = 0 m"))
        .unwrap();
    assert_eq!(z6.toolbox, "−1.6813, 0.0331");
    assert_eq!(z6.agreement, "agrees to four decimals");
    assert!(
        ctx.model.stability.contains("directionally unstable")
            && ctx.model.stability.contains("0.6627")
    );
    let fig6 = &ctx.cases[0];
    assert!(
        fig6.gain
            .starts_with("K = [0.335937, −0.535156, −0.674929, 0.156258]"),
        "{}",
        fig6.gain
    );
    assert!(
        fig6.metrics
            .iter()
            .any(|m| m[0].starts_with("±2 % settling") && m[1] == "4.96 s")
    );
    let fig10 = &ctx.cases[4];
    assert!(fig10.gain.starts_with("C_a = ["), "{}", fig10.gain);
    assert_eq!(ctx.claims.len(), r.claims.len());
    assert!(ctx.claims.iter().any(|c| c.verdict == "does not hold"));
}

#[test]
fn figure_functions_render_svg_files() {
    let dir = tempfile::tempdir().unwrap();
    let r = paper::run(&small_study()).unwrap();
    let case = &r.cases[1];
    let data = ResponseData::from_response("test", case.response.as_ref().unwrap());
    // The decimated curve keeps the extremes of the full response.
    let full_max = case
        .response
        .as_ref()
        .unwrap()
        .psi
        .iter()
        .cloned()
        .fold(f64::MIN, f64::max)
        .to_degrees();
    assert_eq!(
        data.heading.y.iter().cloned().fold(f64::MIN, f64::max),
        full_max
    );
    let path = dir.path().join("r.svg");
    figures::response_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("time [s]")
            && svg.contains("ψ [deg]")
            && svg.contains("y_a[k]")
    );
    let pz = PoleZeroData {
        title: "pz".into(),
        zeros: vec![bauv::analysis::Cx { re: -1.5, im: 0.0 }],
        poles: vec![bauv::analysis::Cx { re: 1.0, im: 0.0 }],
        closed_loop_poles: vec![bauv::analysis::Cx { re: 0.3, im: 0.2 }],
    };
    figures::pole_zero_figure(&pz, &dir.path().join("pz.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("pz.svg")).unwrap();
    assert!(svg.contains("Re z") && svg.contains("unit circle") && svg.contains("<circle"));
    figures::fin_forcing_figure(&r.fin_forcing, &dir.path().join("fin.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("fin.svg")).unwrap();
    assert!(svg.contains("β = 20°") && svg.contains("M_z [N·m]"));
}

#[test]
fn report_is_deterministic_and_self_contained() {
    let dir = tempfile::tempdir().unwrap();
    let r = paper::run(&small_study()).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let w = write_paper_report(&r, &a).unwrap();
    assert_eq!(w.figures, 1 + 2 + 2);
    write_paper_report(&paper::run(&small_study()).unwrap(), &b).unwrap();
    let mut names: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.iter().any(|n| n == "index.html") && names.iter().any(|n| n == "results.json"));
    for n in &names {
        assert_eq!(
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
            "{n:?} differs"
        );
    }
    let html = std::fs::read_to_string(a.join("index.html")).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("//cdn"));
    assert_eq!(html.matches("class=\"figure\"").count(), w.figures);
    for src in html
        .split("src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
    {
        assert!(a.join(src).exists(), "missing {src}");
    }
    // Nothing left behind beside the report.
    let siblings: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(siblings.len(), 2, "{siblings:?}");
}

#[test]
fn a_failed_run_leaves_the_earlier_report_intact() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let r = paper::run(&small_study()).unwrap();
    write_paper_report(&r, &out).unwrap();
    let before = std::fs::read(out.join("index.html")).unwrap();
    // A failing fill: the swap never happens.
    let err = bauv::report::atomic_dir(&out, |tmp| {
        std::fs::write(tmp.join("index.html"), "half").unwrap();
        Err::<(), _>(bauv::report::ReportError::Template("boom".into()))
    });
    assert!(err.is_err());
    assert_eq!(std::fs::read(out.join("index.html")).unwrap(), before);
    let siblings: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(siblings.len(), 1);
}

#[test]
fn cli_report_errors_are_one_line_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0, "n_s": 0}]}"#).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bauv"))
        .args([
            "report",
            bad.to_str().unwrap(),
            "--out",
            dir.path().join("r").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.json") && err.contains("cases[0].n_s") && err.contains('0'),
        "{err}"
    );
    assert!(!dir.path().join("r").exists());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_bauv"))
        .args(["report", dir.path().join("missing.json").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.json"));
}

fn small_atlas() -> Study {
    let text = r#"{
        "name": "atlas", "kind": "sweep",
        "sweep": {
            "freq": {"start": 4, "stop": 10, "count": 7},
            "d_cg": [-0.3, -0.2, -0.1, 0.0, 0.1],
            "n_s": [1, 4],
            "boundary_freq_count": 13,
            "trajectory_freqs": [8], "trajectory_dcgs": [0],
            "tradeoff_n_s": [1, 2, 4],
            "duration": 10
        }
    }"#;
    Study::parse(text, Path::new("atlas.json")).unwrap()
}

#[test]
fn atlas_study_runs_and_writes_its_report() {
    let r = bauv::studies::atlas::run(&small_atlas()).unwrap();
    assert_eq!(r.maps.len(), 2);
    assert_eq!(r.summary.points, 7 * 5 * 2);
    assert_eq!(r.maps[0].max_modulus.len(), 7);
    assert_eq!(r.maps[0].max_modulus[0].len(), 5);
    // The map agrees with single-point analysis.
    let direct = common_point(6.0, -0.1, 4).transfer.max_zero_modulus();
    assert!((r.maps[1].max_modulus[2][2] - direct).abs() < 1e-12);
    assert!(r.maps.iter().any(|m| !m.boundary.is_empty()));
    for b in r.maps.iter().flat_map(|m| &m.boundary) {
        assert!((b.modulus - 1.0).abs() <= 1e-9, "{b:?}");
    }
    assert_eq!(r.tradeoff.n_s, vec![1, 2, 4]);
    assert!(r.tradeoff.intersample_deg.iter().all(|x| x.is_some()));
    let dir = tempfile::tempdir().unwrap();
    let w = bauv::report::write_atlas_report(&r, &dir.path().join("a")).unwrap();
    assert_eq!(w.figures, 2 + 5);
    let html = std::fs::read_to_string(dir.path().join("a/index.html")).unwrap();
    assert_eq!(html.matches("class=\"figure\"").count(), w.figures);
    assert!(html.contains("data-figures-expected=\"7\""));
    for src in html
        .split("src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
    {
        assert!(dir.path().join("a").join(src).exists(), "missing {src}");
    }
    let svg = std::fs::read_to_string(dir.path().join("a/map-ns4.svg")).unwrap();
    assert!(svg.contains("fin position d_cg [m]") && svg.contains("max |z|"));
}

fn common_point(freq: f64, d_cg: f64, n_s: u32) -> bauv::DesignPoint {
    bauv::DesignSpec {
        freq,
        d_cg,
        n_s,
        ..bauv::DesignSpec::default()
    }
    .analyze()
    .unwrap()
}

#[test]
fn sweep_study_errors_name_the_field() {
    let e = parse_err(r#"{"name": "x", "kind": "sweep"}"#);
    assert!(e.contains("sweep") && e.contains("needs"), "{e}");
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
}

#[test]
fn zero_atlas_study_file_is_valid() {
    let s = Study::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/zero-atlas.json"
    )))
    .unwrap();
    assert_eq!(s.kind, bauv::study::StudyKind::Sweep);
    assert_eq!(s.sweep.unwrap().n_s, vec![1, 2, 4, 8]);
}
