//! The paper report: its context from results (formatting only), its figures and page.

mod common;

use bauv::report::paper::context;
use bauv::studies::{Results, run_study};
use common::{assert_sources_exist, committed_study, files, small_paper};

fn paper_results(s: &bauv::Study) -> bauv::studies::paper::PaperResults {
    match run_study(s).unwrap() {
        Results::Paper(r) => *r,
        other => panic!("not a paper study: {}", other.name()),
    }
}

#[test]
fn context_holds_formatted_values() {
    let r = paper_results(&committed_study("paper.json"));
    let ctx = context(&r);
    // 8 responses, 8 pole–zero maps, the fin forcing and the feasible tuning (the
    // infeasible one has nothing tuned to draw).
    assert_eq!(ctx.figure_count, 18);
    assert!(ctx.tuning[1].figure.is_none());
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
    assert_eq!(fig6.figure.as_ref().unwrap().width, 1200);
    let fig10 = &ctx.cases[4];
    assert!(fig10.gain.starts_with("C_a = ["), "{}", fig10.gain);
    assert_eq!(ctx.claims.len(), r.claims.len());
    assert!(ctx.claims.iter().any(|c| c.verdict == "does not hold"));
}

#[test]
fn claims_are_rows_judged_by_their_numbers() {
    let r = paper_results(&committed_study("paper.json"));
    assert_eq!(r.claims.len(), bauv::studies::claims::CLAIMS.len());
    for c in &r.claims {
        let v = c
            .measured
            .expect("every claim of the paper study is evaluated");
        let holds = match c.comparison {
            bauv::studies::claims::Comparison::Below(b) => v < b,
            bauv::studies::claims::Comparison::Above(b) => v > b,
            bauv::studies::claims::Comparison::AbsAtMost(b) => v.abs() <= b,
            bauv::studies::claims::Comparison::Within(t, tol) => (v - t).abs() <= tol,
        };
        assert_eq!(c.holds, Some(holds), "{}", c.statement);
    }
    // The two statements the model contradicts: settling with the fins forward, and the
    // Case 3 force and moment bounds.
    let fails: Vec<&str> = r
        .claims
        .iter()
        .filter(|c| c.holds == Some(false))
        .map(|c| c.statement.as_str())
        .collect();
    assert_eq!(
        fails,
        [
            "settling takes longer than with d_cg = 0",
            "force below 40 N and moment below 0.4 N·m",
            "force below 40 N and moment below 0.4 N·m"
        ]
    );
    let settle = &r.claims[0];
    assert!((settle.measured.unwrap() - 4.96).abs() < 0.01);
}

#[test]
fn report_is_deterministic_and_self_contained() {
    let dir = tempfile::tempdir().unwrap();
    let results = run_study(&small_paper()).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let w = bauv::write_report(&results, &a).unwrap();
    assert_eq!(w.figures.len(), 1 + 2 + 2);
    bauv::write_report(&run_study(&small_paper()).unwrap(), &b).unwrap();
    let names = files(&a);
    assert!(names.iter().any(|n| n == "index.html") && names.iter().any(|n| n == "results.json"));
    assert!(names.iter().any(|n| n == bauv::store::MARKER));
    for n in &names {
        assert_eq!(
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
            "{n:?} differs"
        );
    }
    let html = std::fs::read_to_string(a.join("index.html")).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("//cdn"));
    assert_eq!(html.matches("class=\"figure\"").count(), w.figures.len());
    assert!(html.contains(&format!("data-figures-expected=\"{}\"", w.figures.len())));
    // Each figure is shown at the size its figure kind draws.
    for f in &w.figures {
        let svg = std::fs::read_to_string(a.join(&f.file)).unwrap();
        assert!(
            svg.contains(&format!("width=\"{}\" height=\"{}\"", f.width, f.height)),
            "{}",
            f.file
        );
        assert!(html.contains(&format!("src=\"{}\" alt=\"", f.file)));
    }
    assert_sources_exist(&html, &a);
    // Nothing left behind beside the report.
    assert_eq!(files(dir.path()), ["a", "b"]);
}
