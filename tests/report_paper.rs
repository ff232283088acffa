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
    assert!(
        ctx.claims
            .iter()
            .any(|c| c.margin.starts_with("fails by 0.035"))
    );
}

#[test]
fn claims_are_rows_judged_by_their_numbers() {
    use bauv::studies::claims::{CLAIMS, COMPARE, SIMILAR, Test};
    let r = paper_results(&committed_study("paper.json"));
    assert_eq!(r.claims.len(), CLAIMS.len());
    for c in &r.claims {
        assert!(c.evaluated, "{}", c.id);
        // One policy: the margin is the distance inside the test, and it decides the verdict.
        let v = c.measured.unwrap_or(f64::INFINITY);
        let margin = match c.test {
            Test::Printed { value, decimals } => {
                assert_eq!(c.bound, 0.5 * 10f64.powi(-(decimals as i32)));
                c.bound - (v - value).abs()
            }
            Test::Below { bound } => bound - v,
            Test::Above { bound } => v - bound,
            Test::Larger => v - (1.0 + COMPARE),
            Test::Smaller => (1.0 - COMPARE) - v,
            Test::Similar => SIMILAR - (v - 1.0).abs(),
        };
        if let Some(m) = c.margin {
            assert!((m - margin).abs() < 1e-9, "{}", c.id);
        }
        assert_eq!(c.holds, margin > 0.0, "{}: {}", c.id, c.statement);
    }
    let get = |id: &str| r.claims.iter().find(|c| c.id == id).unwrap();
    // The Case 1 zeros the paper prints are 0.0965 and −1.5548; this model gives 0.1118 and
    // −1.5197, off by 0.035, under the same half-unit rule as the 6 Hz zeros.
    let z = get("C1.2");
    assert!(!z.holds && (z.measured.unwrap() + 1.5197).abs() < 1e-4);
    assert!((z.margin.unwrap() + 0.03501).abs() < 1e-4);
    assert!(get("C2.1").holds && get("C2B.2").holds);
    assert!(!get("C1B.1").holds && !get("C1B.2").holds);
    // "Minimum phase" is false here.
    assert!(!get("C1.3").holds);
    // The Conclusion's < 3° bias fails at d_cg = 0.15 m: 4.03°, 16.4° and 11.5°.
    for (id, deg) in [("C7.9", 4.026), ("C7.11", 16.36), ("C7.13", 11.48)] {
        let c = get(id);
        assert!(!c.holds && (c.measured.unwrap() - deg).abs() < 0.01, "{id}");
    }
    // Close to their bounds: 59.4 N against 60 N.
    let f = get("C2.8");
    assert!(f.holds && f.close && (f.measured.unwrap() - 59.42).abs() < 0.01);
    // The first interval (β₀ = 0) moves the heading the wrong way with the fins forward and
    // the right way with the fins at the cg; the first applied bias turns it towards ψ*.
    assert!((get("C1B.5").measured.unwrap() + 1.461).abs() < 1e-3);
    assert!((get("C1.11").measured.unwrap() - 1.618).abs() < 1e-3);
    assert!(get("C1B.6").measured.unwrap() > 0.0);
    // Slower switching does not enlarge the ripple: the paper's reason fails.
    let slow = get("C2.5");
    assert!(!slow.holds && (slow.measured.unwrap() - 1.0).abs() < 0.01);
    // The tracking error with the fins forward is not confined to the initial period.
    assert!(get("C3B.2").measured.unwrap() > 0.5);
    // Every row has a window in seconds unless it is a property of the design model.
    for c in &r.claims {
        let design = matches!(
            c.quantity,
            bauv::studies::claims::Quantity::Value {
                window: bauv::studies::claims::Window::Design,
                ..
            }
        );
        assert_eq!(c.window_s.is_empty(), design, "{}", c.id);
    }
    let settle = get("C1.4");
    assert!((settle.measured.unwrap() - 4.96).abs() < 0.01 && settle.holds);
}

#[test]
fn results_json_claims_have_the_documented_fields() {
    let r = paper_results(&committed_study("paper.json"));
    let v = serde_json::to_value(&r).unwrap();
    for c in v["claims"].as_array().unwrap() {
        assert!(c["statement"].is_string());
        assert!(c["measured"].is_number() || c["measured"].is_null());
        assert!(c["bound"].is_number());
        assert!(c["holds"].is_boolean());
    }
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
