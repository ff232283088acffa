//! The paper report: its context from results (formatting only), its figures and page.

use crate::common;

use crate::common::{assert_sources_exist, committed_study, files, small_paper};
use bauv::kinds::paper::report::context;
use bauv::{Results, run_study};

fn paper_results(s: &bauv::Study) -> bauv::kinds::paper::PaperResults {
    match run_study(s).unwrap() {
        Results::Paper(r) => *r,
        other => panic!("not a paper study: {}", other.name()),
    }
}

#[test]
fn context_holds_formatted_values() {
    let r = common::committed_paper().clone();
    let ctx = context(&r);
    // 8 responses, 8 pole–zero maps, the fin forcing, the two feasible tunings (the
    // infeasible one has nothing tuned to draw) and a Bode and a Nyquist figure per case.
    assert_eq!(ctx.figure_count, 19 + 16);
    assert!(ctx.tuning[2].figure.is_none());
    assert_eq!(ctx.tuning.len(), 3);
    assert_eq!(ctx.tuning[0].status, "all specs met");
    assert_eq!(ctx.tuning[2].status, "infeasible");
    assert!(ctx.tuning[2].diagnosis.contains("max_undershoot_deg"));
    // No empty cells: a row without a requirement says so.
    for t in &ctx.tuning {
        assert!(
            t.rows
                .iter()
                .all(|r| r.iter().all(|c| !c.trim().is_empty())),
            "{:?}",
            t.rows
        );
    }
    // The status is said once: the page shows it beside the diagnosis.
    assert!(
        ctx.tuning[2]
            .diagnosis
            .starts_with("no bias sequence switching every T*"),
        "{}",
        ctx.tuning[2].diagnosis
    );
    // The robust tuning: margins required and met, against the paper's weights' 18.58°.
    let robust = &ctx.tuning[1];
    assert_eq!(robust.status, "all specs met");
    let pm = robust
        .rows
        .iter()
        .find(|r| r[0] == "phase margin (LQR loop broken at β)")
        .unwrap();
    assert_eq!((pm[1].as_str(), pm[3].as_str()), ("≥ 30.00°", "18.58°"));
    let achieved: f64 = pm[2].trim_end_matches('°').parse().unwrap();
    assert!(achieved >= 30.0, "{achieved}");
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
    assert_eq!(
        fig6.figure.as_ref().unwrap().width,
        bauv::figures::response::SIZE.0
    );
    let fig10 = &ctx.cases[4];
    assert!(fig10.gain.starts_with("C_a = ["), "{}", fig10.gain);
    // The deadbeat double pole at 0 (computed as a ±1e−8i pair at 8 Hz and ±1e−6 reals at
    // fins forward) reads as one real value with its multiplicity.
    let poles: Vec<&str> = ctx.cases[4..]
        .iter()
        .map(|c| c.closed_loop_poles.as_str())
        .collect();
    assert_eq!(
        poles,
        [
            "0.1118, 0 (×2)",
            "−0.7560, 0 (×2)",
            "0.0331, 0 (×2)",
            "−0.7058, 0 (×2)"
        ]
    );
    // A small pole that is not zero keeps its value (fig09's LQR pole at 4.2e−5).
    assert_eq!(
        ctx.cases[3].closed_loop_poles,
        "0.5909, 0.4949 + 0.2528i, 0.4949 − 0.2528i, 4.2e−5"
    );
    // The small-motion flag judges the vehicle's mean motion (fin-period means of v): the
    // fins-forward cases with the large gains leave the model, the others do not, although
    // every case's instantaneous sideslip, fin oscillation included, is above 10°.
    let leaves: Vec<&str> = ctx
        .cases
        .iter()
        .filter(|c| {
            c.flags
                .iter()
                .any(|f| f.contains("leaves the small-motion model"))
        })
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(leaves, ["fig09", "fig11", "fig13"]);
    for c in &r.cases {
        let m = c.metrics.as_ref().unwrap();
        assert!(m.max_instantaneous_sideslip_deg > 10.0, "{}", c.spec.name);
        assert!(m.max_mean_sideslip_deg < m.max_instantaneous_sideslip_deg);
        assert!(m.max_mean_yaw_rate_degps < m.max_abs_yaw_rate_degps);
    }
    let fig11 = r.cases.iter().find(|c| c.spec.name == "fig11").unwrap();
    let m11 = fig11.metrics.as_ref().unwrap();
    assert!(
        (m11.max_mean_sideslip_deg - 26.6).abs() < 0.1
            && (m11.max_instantaneous_sideslip_deg - 32.6).abs() < 0.1,
        "{m11:?}"
    );
    // A claim close to its bound is given with its units and its test.
    let fig08 = &ctx.cases[2];
    assert!(
        fig08.flags.iter().any(|f| f.starts_with(
            "C2.9 (sway force less than 60 N) holds close to its bound: 59.42 N against < 60.00 N"
        )),
        "{:?}",
        fig08.flags
    );
    // Bode and Nyquist captions name the paper's figure, not the case's file name.
    let margins = ctx.margins.as_ref().unwrap();
    assert!(margins.rows.iter().all(|r| r[0].starts_with("Fig. ")));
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
    use bauv::kinds::paper::claims::{CLAIMS, COMPARE, SIMILAR, Test};
    let r = common::committed_paper().clone();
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
        // One near-bound rule for holding and failing rows alike.
        let scale =
            bauv::kinds::paper::claims::close_scale(CLAIMS.iter().find(|k| k.id == c.id).unwrap());
        assert_eq!(
            c.close,
            scale.is_finite() && margin.is_finite() && margin.abs() <= 0.05 * scale,
            "{}",
            c.id
        );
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
    let f = get("C2.9");
    assert!(f.holds && f.close && (f.measured.unwrap() - 59.42).abs() < 0.01);
    // The first interval (β₀ = 0) moves the heading the wrong way with the fins forward and
    // the right way with the fins at the cg; the first applied bias turns it towards ψ*.
    assert!((get("C1B.5").measured.unwrap() + 1.461).abs() < 1e-3);
    assert!((get("C1.11").measured.unwrap() - 1.618).abs() < 1e-3);
    assert!(get("C1B.6").measured.unwrap() > 0.0 && get("C1B.6").holds);
    // Slower switching does not enlarge the steady-state ripple, but it does enlarge the
    // oscillation about the line through the samples: the paper's reason holds in part.
    let ripple = get("C2.6");
    assert!(!ripple.holds && (ripple.measured.unwrap() - 1.0).abs() < 0.01);
    let hold = get("C2.5");
    assert!(hold.holds && hold.measured.unwrap() > 2.0, "{hold:?}");
    // The tracking error with the fins forward is not confined to the initial period.
    assert!(get("C3B.2").measured.unwrap() > 0.5);
    // Every row has a window in seconds unless it is a property of the design model.
    for c in &r.claims {
        use bauv::kinds::paper::claims::{Quantity, Window};
        let design = matches!(
            c.quantity,
            Quantity::Value {
                window: Window::Design,
                ..
            } | Quantity::Ratio {
                window: Window::Design,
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
    let r = common::committed_paper().clone();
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
    assert_eq!(w.figures.len(), 1 + 2 + 2 + 4);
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

#[test]
fn margins_section_tables_every_case_and_draws_its_loop() {
    use bauv::kinds::paper::claims::Metric;
    let r = common::committed_paper().clone();
    let ctx = context(&r);
    let m = ctx
        .margins
        .as_ref()
        .expect("the paper study draws the margins");
    assert_eq!(m.rows.len(), 8);
    assert_eq!(m.cases.len(), 8);
    // fig06: the paper's LQR at 8 Hz, d_cg = 0; fig10: the inverse loop there.
    let fig06 = &m.rows[0];
    assert_eq!(fig06[0], "Fig. 6");
    assert_eq!(fig06[1], "LQR");
    assert_eq!(fig06[2], "18.58° at 3.399 rad/s");
    assert_eq!(fig06[3], "0.534 (−5.44 dB) at 1.511 rad/s");
    assert_eq!(fig06[4], "1.310 (+2.34 dB) at π/T*");
    // The sampled-data delay margin first, PM/ω_c beside it.
    assert_eq!(
        fig06[5],
        "0.0822 s (0.164 samples); PM/ω_c 0.0954 s (0.191 samples)"
    );
    assert_eq!(
        fig06[6],
        "0.268 at π/T*: gain 0.764 to 1.310, phase ±15.28°"
    );
    assert_eq!(fig06[7], "4.229 (+12.52 dB) at π/T*");
    assert_eq!(fig06[9], "stable");
    let fig10 = &m.rows[4];
    assert_eq!(
        (fig10[0].as_str(), fig10[1].as_str()),
        ("Fig. 10", "inverse")
    );
    assert_eq!(fig10[2], "12.50° at 4.128 rad/s");
    // Captions say which loop each figure is of.
    assert!(
        m.cases[0]
            .bode
            .caption
            .contains("LQR loop L(z) = K_a(zI − A_a)⁻¹B_a")
    );
    assert!(
        m.cases[0]
            .bode
            .caption
            .contains("broken at the fin input β")
    );
    assert!(
        m.cases[4]
            .bode
            .caption
            .contains("inverse controller's feedback loop L(z) = K(zI − A_d)⁻¹B_d")
    );
    assert!(m.cases[0].nyquist.caption.contains("α = 0.268"));
    // The stored response is finite, puts the crossovers on the grid, and agrees with the
    // margins: |L| = 1 at the gain crossover, L = −1/g at the phase crossovers.
    for c in &r.cases {
        let resp = c.loop_response.as_ref().unwrap();
        let mg = c.loop_margins().unwrap();
        let all = [
            &resp.omega_rad_s,
            &resp.re,
            &resp.im,
            &resp.magnitude,
            &resp.phase_deg,
        ];
        assert!(all.iter().all(|v| v.iter().all(|x| x.is_finite())));
        assert!(resp.omega_rad_s.windows(2).all(|w| w[0] < w[1]));
        let nyquist = std::f64::consts::PI / c.sample_period_s;
        assert!((resp.omega_rad_s.last().unwrap() - nyquist).abs() < 1e-9 * nyquist);
        let at = |w: f64| {
            resp.omega_rad_s
                .iter()
                .position(|x| (x - w).abs() <= 1e-9 * w)
                .unwrap_or_else(|| panic!("{w} not on the grid of {}", c.spec.name))
        };
        let i = at(mg.gain_crossover_rad_s.unwrap());
        assert!(
            (resp.magnitude[i] - 1.0).abs() < 1e-9,
            "{}",
            resp.magnitude[i]
        );
        let i = at(mg.phase_crossover_lower_rad_s.unwrap());
        assert!((resp.re[i] + 1.0 / mg.gain_margin_lower.unwrap()).abs() < 1e-9);
        assert!(resp.im[i].abs() < 1e-9);
    }
    // The claims on margins are judged on the stored margins.
    for c in &r.claims {
        let metric = match c.quantity {
            bauv::kinds::paper::claims::Quantity::Value { metric, .. } => metric,
            _ => continue,
        };
        if metric == Metric::PhaseMargin {
            assert!(!c.holds, "{}", c.id);
            let want = if c.case.contains("8 Hz") {
                18.5837
            } else {
                15.15
            };
            assert!(
                (c.measured.unwrap() - want).abs() < 5e-3,
                "{:?}",
                c.measured
            );
        }
        if metric == Metric::SensitivityPeak {
            assert!(c.measured.unwrap() > 4.0 && !c.holds);
        }
    }
}

#[test]
fn margins_figures_are_drawn_with_their_marks() {
    let dir = tempfile::tempdir().unwrap();
    let results = run_study(&small_paper()).unwrap();
    let w = bauv::write_report(&results, dir.path()).unwrap();
    for stem in ["a-bode", "a-nyquist", "b-bode", "b-nyquist"] {
        assert!(w.figures.iter().any(|f| f.file == format!("{stem}.svg")));
    }
    let bode = std::fs::read_to_string(dir.path().join("a-bode.svg")).unwrap();
    assert!(
        bode.contains("|L| [dB]") && bode.contains("∠L [deg]"),
        "bode labels"
    );
    assert!(bode.contains("phase margin 18.58° at 3.399 rad/s"));
    assert!(bode.contains("gain margin ×0.534"));
    let nyq = std::fs::read_to_string(dir.path().join("a-nyquist.svg")).unwrap();
    assert!(nyq.contains("Re L") && nyq.contains("disk of the disk margin α = 0.268"));
    let data: bauv::figures::NyquistData =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a-nyquist.json")).unwrap())
            .unwrap();
    // The disk spans −g_hi to −g_lo of the disk margin's gain range.
    let (c, r) = data.disk().unwrap();
    assert!((c + r + 0.763520).abs() < 1e-5 && (c - r + 1.309724).abs() < 1e-5);
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("id=\"margins\"") && html.contains("broken at the fin input β"));
    // (Tera escapes "/" in values.)
    assert!(html.contains("<td class=\"num\">18.58° at 3.399 rad&#x2F;s</td>"));
}

#[test]
fn the_readme_quotes_the_committed_delay_margins() {
    // README: "over the eight cases the sampled-data margin is 0.72 to 1.28 times PM/ω_c".
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("reports/paper/results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut ratios = Vec::new();
    for c in r["cases"].as_array().unwrap() {
        let d = &c["design"];
        let l = if c["spec"]["controller"] == "optimal" {
            d
        } else {
            &d["inverse"]
        };
        let sampled = l["sampled_delay_margin"]["delay_s"].as_f64().unwrap();
        let ideal = l["margins"]["pm_over_crossover_s"].as_f64().unwrap();
        assert_eq!(l["margins"]["delay_margin_s"].as_f64(), Some(sampled));
        ratios.push(sampled / ideal);
    }
    assert_eq!(ratios.len(), 8);
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(0.0, f64::max);
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let quoted = format!("{lo:.2} to {hi:.2} times PM/ω_c");
    assert!(readme.contains(&quoted), "README should say {quoted}");
}

#[test]
fn the_zero_dynamics_notes_quote_their_own_case() {
    // C3B.5 (8 Hz) and C4B.5 (6 Hz) explain the tracking error by each case's own kept and
    // removed zeros, not by one set of figures.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("reports/paper/results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let case = |freq: f64| {
        r["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| {
                c["spec"]["controller"] == "inverse"
                    && c["spec"]["freq"] == freq
                    && c["spec"]["d_cg"] == 0.15
            })
            .unwrap()
    };
    let claims = r["claims"].as_array().unwrap();
    for (id, freq) in [("C3B.5", 8.0), ("C4B.5", 6.0)] {
        let inv = &case(freq)["design"]["inverse"];
        let sign = |x: f64| format!("{x:.4}").replace('-', "−");
        let kept = sign(inv["kept_zeros"][0]["re"].as_f64().unwrap());
        let removed = sign(inv["removed_zeros"][0]["re"].as_f64().unwrap());
        let note = claims.iter().find(|c| c["id"] == id).unwrap()["note"]
            .as_str()
            .unwrap();
        assert!(
            note.contains(&format!("kept zero at {kept}")),
            "{id}: {note}"
        );
        assert!(note.contains(&format!("zero at {removed}")), "{id}: {note}");
    }
}

#[test]
fn the_readme_counts_the_committed_claims() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("reports/paper/results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let claims = r["claims"].as_array().unwrap();
    let holds = claims.iter().filter(|c| c["holds"] == true).count();
    let readme = std::fs::read_to_string(root.join("README.md"))
        .unwrap()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    for quoted in [
        format!("checked as {} rows", claims.len()),
        format!(
            "{holds} hold in this model and {} do not",
            claims.len() - holds
        ),
        format!(
            "come down to {} causes",
            bauv::kinds::paper::report::findings::failure_causes(
                &serde_json::from_value::<Vec<bauv::kinds::paper::claims::ClaimResult>>(
                    r["claims"].clone()
                )
                .unwrap()
            )
            .len()
        ),
    ] {
        assert!(readme.contains(&quoted), "README should say \"{quoted}\"");
    }
}

/// The committed results of `studies/output-feedback.json`.
fn committed_output_feedback() -> bauv::kinds::paper::PaperResults {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reports/output-feedback/results.json");
    let r: Results = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    match r {
        Results::Paper(r) => *r,
        other => panic!("not a paper study: {}", other.name()),
    }
}

/// The section's numbers against independent routes and its sentences against its numbers:
/// every loop's margins are `analyze --measure`'s at that case, the Monte Carlo of the full
/// state is `bauv robust`'s, and each sentence quotes the stored values.
#[test]
fn the_output_feedback_section_states_its_committed_results() {
    use bauv::control::kalman::Measurement;
    use bauv::feedback::FeedbackSpec;
    use bauv::report::format::num;
    let r = committed_output_feedback();
    let of = r.output_feedback.as_ref().expect("the section's results");
    use bauv::kinds::paper::ControllerKind;
    assert_eq!(of.cases.len(), 8);
    let (ctx, figures) = bauv::kinds::paper::report::output_feedback::context(of);
    // Optimal cases: steps and recovery; inverse cases: the tracking run.
    assert_eq!(figures.len(), 4 * 2 + 4);
    assert_eq!(ctx.rows.len(), 24);
    assert_eq!(ctx.step_rows.len(), 12);
    assert_eq!(ctx.tracking_rows.len(), 12);
    assert_eq!(ctx.robust_rows.len(), 12);
    for (c, cc) in of.cases.iter().zip(&ctx.cases) {
        let spec = common::spec(c.freq, c.d_cg, c.n_s);
        let point = spec.analyze().unwrap();
        let inverse = c.controller == ControllerKind::Inverse;
        for l in &c.loops {
            let m = l.margins.as_ref().unwrap();
            let fb = FeedbackSpec {
                measurement: l.measurement,
                noise: of.spec.noise,
                ..FeedbackSpec::default()
            };
            let plant = spec.plant().unwrap();
            let want = match (l.measurement, inverse) {
                (Measurement::Full, false) => bauv::margins::of_lqr_sampled(
                    point.lqr.as_ref().unwrap(),
                    &point.model,
                    &plant,
                    &spec.fins,
                ),
                (Measurement::Full, true) => bauv::margins::of_inverse_sampled(
                    point.inverse.as_ref().unwrap(),
                    &point.model,
                    &plant,
                    &spec.fins,
                ),
                (_, false) => bauv::feedback::design(&spec, &point, &fb)
                    .unwrap()
                    .unwrap()
                    .margins_sampled(&point.model, &plant, &spec.fins),
                (_, true) => {
                    let k = point.inverse.as_ref().unwrap().feedback_gain(&point.model);
                    let f = bauv::feedback::filter(&spec, &point.model, &fb)
                        .unwrap()
                        .unwrap()
                        .unwrap();
                    let m = bauv::margins::margins(
                        &bauv::control::lqg::inverse_loop_transfer(&point.model, &k, &f).unwrap(),
                    );
                    let (a, g) = bauv::control::lqg::inverse_loop_matrices(&point.model, &k, &f);
                    let d = bauv::margins::DelayedLoop::of_loop(
                        &plant,
                        &spec.fins,
                        &point.model,
                        &a,
                        &g,
                    )
                    .margin(m.pm_over_crossover_samples);
                    m.with_sampled_delay(d.as_ref())
                }
            };
            // Each loop's headline delay margin is the sampled-data one.
            assert!(m.delay_margin_searched_s.is_some(), "{}", c.name);
            assert_eq!(l.tracking.is_some(), inverse);
            assert_eq!(l.step.is_some(), !inverse);
            // results.json holds 12 significant digits.
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-10 * b.abs().max(1e-3),
                (a, b) => a.is_none() && b.is_none(),
            };
            for (a, b) in [
                (m.phase_margin_deg, want.phase_margin_deg),
                (m.gain_margin_lower, want.gain_margin_lower),
                (m.gain_margin_upper, want.gain_margin_upper),
                (m.delay_margin_s, want.delay_margin_s),
                (m.pm_over_crossover_s, want.pm_over_crossover_s),
                (Some(m.disk_margin), Some(want.disk_margin)),
                (Some(m.sensitivity_peak), Some(want.sensitivity_peak)),
            ] {
                assert!(
                    close(a, b),
                    "{} {:?}: {a:?} vs {b:?}",
                    c.name,
                    l.measurement
                );
            }
            // The sentence quotes the stored disk margin.
            assert!(
                cc.margins.contains(&num(m.disk_margin, 3)),
                "{}: {}",
                c.name,
                cc.margins
            );
        }
        // The recovery sentence quotes the first and last disk margins of each curve.
        for curve in &c.recovery {
            let first = curve.points.first().unwrap().disk_margin.unwrap();
            let last = curve.points.last().unwrap().disk_margin.unwrap();
            assert!(
                cc.recovery
                    .contains(&format!("goes from {}", num(first, 3))),
                "{}",
                cc.recovery
            );
            assert!(
                cc.recovery.contains(&format!("to {}", num(last, 3))),
                "{}",
                cc.recovery
            );
        }
        if inverse {
            assert!(c.recovery.is_empty() && cc.recovery.is_empty());
            continue;
        }
        // With heading and rate the largest q recovers the full-state loop (no zero of the
        // two-output transfer); with heading alone it does not where G has a zero outside.
        let full = c.loops[0].margins.as_ref().unwrap().disk_margin;
        let end = |m: Measurement| {
            let curve = c.recovery.iter().find(|r| r.measurement == m).unwrap();
            curve.points.last().unwrap().disk_margin.unwrap()
        };
        assert!(
            (end(Measurement::PsiR) - full).abs() < 1e-3 * full,
            "{}",
            c.name
        );
        assert!(!c.zeros_outside.is_empty());
        assert!(end(Measurement::Psi) < 0.95 * full, "{}", c.name);
    }
    // The Monte Carlo of the first case's full state is `bauv robust`'s.
    let rb = of.spec.robust.as_ref().unwrap();
    let c = &of.cases[0];
    let run = bauv::robust::run(&bauv::robust::RobustRequest {
        design: common::spec(c.freq, c.d_cg, c.n_s),
        uncertainty: rb.uncertainty.clone(),
        samples: rb.samples,
        seed: rb.seed,
        step: bauv::sim::step::StepSpec {
            setpoint_deg: c.setpoint_deg,
            horizon: 20.0,
            ..Default::default()
        },
        ..Default::default()
    })
    .unwrap();
    let stored = c.loops[0].robust.as_ref().unwrap();
    assert_eq!(stored.stable.count, run.stable_count);
    let (a, b) = (stored.phase_margin_deg, run.quantiles.phase_margin_deg);
    assert_eq!(a.count, b.count);
    for (x, y) in [(a.p5, b.p5), (a.p50, b.p50), (a.max, b.max)] {
        assert!((x.unwrap() - y.unwrap()).abs() < 1e-9, "{x:?} vs {y:?}");
    }
    // The summary quotes every case's phase margins, full state → heading only.
    for c in of
        .cases
        .iter()
        .filter(|c| c.controller == ControllerKind::Optimal)
    {
        let pm = |i: usize| {
            c.loops[i]
                .margins
                .as_ref()
                .unwrap()
                .phase_margin_deg
                .unwrap()
        };
        let words = format!("{} {}° → {}°", c.figure, num(pm(0), 1), num(pm(1), 1));
        assert!(ctx.summary.contains(&words), "{words}: {}", ctx.summary);
    }
    assert!(ctx.left_out.is_none());
    // The README quotes these results.
    let readme =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
    let p = |case: usize, l: usize| {
        num(
            of.cases[case].loops[l]
                .robust
                .as_ref()
                .unwrap()
                .stable
                .fraction,
            3,
        )
    };
    let quoted = format!(
        "falls from {} (full state) to {} (heading only) and {} (heading and rate)",
        p(1, 0),
        p(1, 1),
        p(1, 2)
    );
    assert!(readme.contains(&quoted), "{quoted}");
    let quoted = format!("from {} to {} (heading only)", p(2, 0), p(2, 1));
    assert!(readme.contains(&quoted), "{quoted}");
    let bias = |case: usize| {
        num(
            of.cases[case].loops[1]
                .step
                .as_ref()
                .unwrap()
                .max_abs_bias_deg,
            0,
        )
    };
    let quoted = format!("to {}° (8 Hz) and {}° (6 Hz) of bias", bias(1), bias(3));
    assert!(readme.contains(&quoted), "{quoted}");
}

/// Studies written here, not shipped: random design points, optimal and inverse cases, every
/// option of the block; each renders, redraws to its bytes, and its page has no "NaN".
#[test]
fn generated_studies_draw_their_output_feedback_section() {
    let mut next = common::uniforms(0x5eed_u64);
    for k in 0..4 {
        let f = 4.0 + 6.0 * next();
        let d = -0.2 + 0.4 * next();
        let ns = 1 + (next() * 5.0) as u32;
        let sets = match k % 3 {
            0 => r#"["psi"]"#,
            1 => r#"["psi,r"]"#,
            _ => r#"["psi,r", "psi"]"#,
        };
        let robust = if k % 2 == 0 {
            r#", "robust": {"uncertainty": [{"param": "n_v", "distribution": "normal", "width": 0.1}], "samples": 40}"#
        } else {
            ""
        };
        let text = format!(
            r#"{{"name": "gen{k}", "kind": "paper", "simulation": {{"points_per_period": 10}},
              "sections": ["output_feedback", "cases"],
              "cases": [
                {{"name": "a", "controller": "optimal", "freq": {f}, "d_cg": {d}, "n_s": {ns}, "duration": 8}},
                {{"name": "b", "controller": "inverse", "freq": {f}, "d_cg": {d}, "n_s": {ns}, "duration": 8}}
              ],
              "output_feedback": {{"measurements": {sets}, "form": "{}", "sensor_noise": {},
                                   "ltr": [0, 1e-3, 1, 1e3]{robust}}}}}"#,
            if k % 2 == 0 { "predictor" } else { "current" },
            k != 1
        );
        let study = common::study(&text);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("r");
        let results = run_study(&study).unwrap();
        bauv::write_report(&results, &out).unwrap();
        let again = dir.path().join("again");
        bauv::redraw(&out, Some(&again)).unwrap();
        assert_eq!(files(&out), files(&again));
        for n in files(&out) {
            assert_eq!(
                std::fs::read(out.join(&n)).unwrap(),
                std::fs::read(again.join(&n)).unwrap(),
                "gen{k}: {n}"
            );
        }
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert_sources_exist(&html, &out);
        assert!(html.contains("id=\"output-feedback\""), "gen{k}");
        assert!(html.contains("inverse controller"), "gen{k}");
        for bad in ["NaN", "inf°", "NaN°"] {
            assert!(!html.contains(bad), "gen{k}: {bad}");
        }
        let Results::Paper(r) = results else { panic!() };
        let of = r.output_feedback.unwrap();
        assert_eq!(of.inverse_cases_left_out, 0);
        for c in &of.cases {
            assert_eq!(c.loops.len(), 1 + of.spec.measurements.len());
        }
        assert!(of.cases[1].loops.iter().all(|l| l.tracking.is_some()));
        if !of.spec.sensor_noise {
            // Without noise every estimate is exact: the inverse law tracks as on the state.
            let e: Vec<f64> = of.cases[1]
                .loops
                .iter()
                .map(|l| l.tracking.unwrap().heading_error_deg)
                .collect();
            assert!(e.iter().all(|x| (x - e[0]).abs() < 1e-8), "gen{k}: {e:?}");
        }
    }
}

#[test]
fn a_bad_output_feedback_block_is_refused_with_its_path() {
    let base = |block: &str, sections: &str| {
        format!(
            r#"{{"name": "x", "kind": "paper", "sections": {sections},
                "cases": [{{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}}],
                "output_feedback": {block}}}"#
        )
    };
    for (block, sections, path) in [
        (r#"{}"#, r#"["cases"]"#, "output_feedback"),
        (
            r#"{"measurements": ["full"]}"#,
            r#"["output_feedback"]"#,
            "output_feedback.measurements[0]",
        ),
        (
            r#"{"measurements": ["psi", "psi"]}"#,
            r#"["output_feedback"]"#,
            "output_feedback.measurements[1]",
        ),
        (
            r#"{"noise": {"heading_noise_deg": 0}}"#,
            r#"["output_feedback"]"#,
            "output_feedback.noise.heading_noise_deg",
        ),
        (
            r#"{"ltr": [-1]}"#,
            r#"["output_feedback"]"#,
            "output_feedback.ltr",
        ),
        (
            r#"{"robust": {"samples": 0}}"#,
            r#"["output_feedback"]"#,
            "output_feedback.robust.samples",
        ),
        (
            r#"{"form": "late"}"#,
            r#"["output_feedback"]"#,
            "output_feedback.form",
        ),
    ] {
        let e = common::parse_err(&base(block, sections));
        assert!(e.contains(path), "{block}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

/// The committed paper results.
fn committed_paper() -> bauv::kinds::paper::PaperResults {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper/results.json");
    let r: Results = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    match r {
        Results::Paper(r) => *r,
        other => panic!("not a paper study: {}", other.name()),
    }
}

/// Each finding sentence is derived from the results it describes: on the committed study it
/// states the paper's findings; where a premise is false (zeros edited away from the paper's,
/// a point made minimum phase, no claim evaluated, one case aft of the cg) the sentence
/// changes or is left out.
#[test]
fn the_findings_follow_the_results_they_describe() {
    use bauv::kinds::paper::report::findings::{
        claims_summary, positions_sentence, summary_heading, zeros_note,
    };
    let r = committed_paper();
    let note = zeros_note(&r);
    assert!(note.starts_with("At 6 Hz the zeros agree with the paper to four decimals. The 8 Hz zeros printed in the paper (0.0965, −1.5548 at d_cg = 0; 1.48, −0.75 at d_cg = 0.15 m) are not reproduced"), "{note}");
    assert!(note.ends_with("by the usual definition (every zero strictly inside) every case here is nonminimum phase."), "{note}");
    assert_eq!(summary_heading(&r), "Summary: the eight cases");
    assert_eq!(
        positions_sentence(&r),
        "The cases here have the fins at the cg (d_cg = 0) and forward of the cg (d_cg = 0.15 m)."
    );
    // The 6 Hz printed zeros moved: no longer "agree", the gap quoted from the results.
    let mut e = r.clone();
    for c in e
        .cases
        .iter_mut()
        .filter(|c| c.spec.freq == 6.0 && c.spec.d_cg == 0.0)
    {
        c.spec.paper_zeros = vec![-1.6, 0.03];
        c.paper_zero_error = Some(0.0813);
    }
    let note = zeros_note(&e);
    assert!(!note.contains("At 6 Hz the zeros agree"), "{note}");
    assert!(
        note.contains(
            "At 6 Hz the zeros differ from those the paper prints by up to 0.0813 (d_cg = 0 m)."
        ),
        "{note}"
    );
    // A point made minimum phase: the count follows.
    for c in e
        .cases
        .iter_mut()
        .filter(|c| c.spec.freq == 6.0 && c.spec.d_cg == 0.15)
    {
        c.design.nonminimum_phase = false;
    }
    assert!(zeros_note(&e).ends_with("three of the four design points here are nonminimum phase."));
    // No paper zeros at all: nothing is compared, nothing about the paper is said.
    for c in e.cases.iter_mut() {
        c.spec.paper_zeros.clear();
        c.paper_zero_error = None;
    }
    let note = zeros_note(&e);
    assert!(!note.contains("paper"), "{note}");
    // Claims: none evaluated, one of each kind, all of them.
    assert_eq!(
        claims_summary(&[], 75),
        "None of the paper's statements of Secs. 6 and 7 can be checked on this study: each of the 75 rows needs a case it does not simulate."
    );
    let full = claims_summary(&r.claims, r.claims_left_out);
    assert!(
        full.starts_with("Every statement of Secs. 6 and 7 is checked"),
        "{full}"
    );
    use bauv::kinds::paper::claims::Kind;
    let one_reason: Vec<_> = r
        .claims
        .iter()
        .filter(|c| c.kind == Kind::Reason)
        .take(1)
        .cloned()
        .collect();
    let s = claims_summary(&one_reason, 1);
    assert!(
        s.starts_with(
            "No statement of Secs. 6 and 7 is checked on its own here (1 row is left out"
        ),
        "{s}"
    );
    assert!(
        s.contains(if one_reason[0].holds {
            "The one reason the paper gives for an effect matches"
        } else {
            "The one reason the paper gives for an effect does not match"
        }),
        "{s}"
    );
    assert!(!s.contains("further"), "{s}");
}

/// A one-case study aft of the cg: the page says "the case", where its fins are, that it is
/// minimum phase, and that no claim can be checked; no claims table, no tolerance policy.
#[test]
fn a_one_case_study_is_described_as_it_is() {
    let s = common::study(
        r#"{"name": "one", "kind": "paper", "sections": ["zeros", "cases", "claims"],
            "cases": [{"name": "c6", "controller": "optimal", "freq": 6, "d_cg": -0.3, "duration": 8}]}"#,
    );
    let r = paper_results(&s);
    assert!(!r.cases[0].design.nonminimum_phase);
    let ctx = context(&r);
    assert_eq!(ctx.summary_heading, "Summary: the case");
    assert_eq!(
        ctx.positions,
        "The case here has the fins aft of the cg (d_cg = −0.3 m)."
    );
    assert_eq!(
        ctx.zeros_note,
        "By the usual definition (every zero strictly inside the unit disk) the case here is minimum phase."
    );
    assert!(ctx.claims.is_empty());
    assert!(
        ctx.claims_summary
            .starts_with("None of the paper's statements")
    );
    let dir = tempfile::tempdir().unwrap();
    bauv::write_report(&Results::Paper(Box::new(r)), &dir.path().join("one")).unwrap();
    let html = std::fs::read_to_string(dir.path().join("one/index.html")).unwrap();
    for absent in [
        "eight cases",
        "Tolerance policy",
        "Claim ids",
        "0 of 0",
        "four decimals",
        "0.15 m cases",
    ] {
        assert!(!html.contains(absent), "{absent}");
    }
}

/// Generated paper studies (one to four cases, either law, random design points): the page's
/// statements agree with its tables and results: the heading counts the cases, the fin
/// positions are those of the cases, the minimum-phase verdict counts the design points the
/// zeros table marks, the claims summary counts the claims table's rows, and nothing says
/// "0 of 0", "eight" or "every case" where it does not hold.
#[test]
fn generated_studies_state_what_their_tables_show() {
    use bauv::kinds::paper::claims::Kind;
    use bauv::kinds::paper::report::findings::count_words;
    let mut next = common::uniforms(0x7ab1e_u64);
    for k in 0..8 {
        let n = 1 + (next() * 4.0) as usize;
        let cases: Vec<String> = (0..n)
            .map(|i| {
                // Some cases at the paper's points (so that claims are judged), the rest anywhere.
                let paper = next() < 0.4;
                let f = if paper {
                    [6.0, 8.0][(next() * 2.0) as usize]
                } else {
                    [4.0, 6.0, 8.0, 10.0][(next() * 4.0) as usize]
                };
                let d = if paper {
                    ["0", "0.15"][(next() * 2.0) as usize].to_string()
                } else {
                    format!("{:.2}", ((next() * 12.0).floor() - 6.0) * 0.05)
                };
                let ns = if paper { 4 } else { [2, 4][(next() * 2.0) as usize] };
                let law = if next() < 0.6 { "optimal" } else { "inverse" };
                let zeros = if next() < 0.4 { r#", "paper_zeros": [0.5, -1.2]"# } else { "" };
                format!(
                    r#"{{"name": "c{i}", "controller": "{law}", "freq": {f}, "d_cg": {d}, "n_s": {ns}, "duration": 12{zeros}}}"#
                )
            })
            .collect();
        let text = format!(
            r#"{{"name": "g{k}", "kind": "paper", "simulation": {{"points_per_period": 10}},
                "sections": ["zeros", "cases", "claims"], "cases": [{}]}}"#,
            cases.join(",")
        );
        let r = paper_results(&common::study(&text));
        let ctx = context(&r);
        let tag = format!("g{k}: {text}");
        assert_eq!(
            ctx.summary_heading,
            if n == 1 {
                "Summary: the case".to_string()
            } else {
                format!("Summary: the {} cases", count_words(n))
            },
            "{tag}"
        );
        assert_eq!(ctx.summary.len(), n, "{tag}");
        for c in &r.cases {
            let d = bauv::report::format::short(c.spec.d_cg);
            assert!(
                ctx.positions.contains(&d),
                "{tag}: {} lacks {d}",
                ctx.positions
            );
        }
        // The verdict counts the zeros table's rows.
        let rows = ctx.zeros.len();
        let nmp = ctx
            .zeros
            .iter()
            .filter(|z| z.verdict == "nonminimum phase")
            .count();
        let want = match (nmp, rows) {
            (0, 1) => "the case here is minimum phase".to_string(),
            (0, _) => "no case here is nonminimum phase".to_string(),
            (1, 1) => "the case here is nonminimum phase".to_string(),
            (a, b) if a == b => "every case here is nonminimum phase".to_string(),
            (a, b) => format!(
                "{} of the {} design points here",
                count_words(a),
                count_words(b)
            ),
        };
        assert!(ctx.zeros_note.contains(&want), "{tag}: {}", ctx.zeros_note);
        // Agreement sentences only for frequencies the table compares with the paper.
        for f in [4.0, 6.0, 8.0, 10.0] {
            let compared = r
                .cases
                .iter()
                .any(|c| c.spec.freq == f && !c.spec.paper_zeros.is_empty());
            let said = ctx.zeros_note.contains(&format!("At {f} Hz"));
            assert_eq!(compared, said, "{tag}: {}", ctx.zeros_note);
        }
        // The claims summary counts the claims table.
        let statements: Vec<_> = r
            .claims
            .iter()
            .filter(|c| c.kind == Kind::Statement)
            .collect();
        assert_eq!(ctx.claims.len(), r.claims.len());
        if statements.is_empty() {
            assert!(
                !ctx.claims_summary.contains(" hold in this model"),
                "{tag}: {}",
                ctx.claims_summary
            );
        } else {
            let held = statements.iter().filter(|c| c.holds).count();
            assert!(
                ctx.claims_summary
                    .contains(&format!("{held} of {} hold", statements.len())),
                "{tag}: {}",
                ctx.claims_summary
            );
        }
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("r");
        bauv::write_report(&Results::Paper(Box::new(r.clone())), &out).unwrap();
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert_sources_exist(&html, &out);
        assert!(!html.contains("0 of 0"), "{tag}");
        if n != 8 {
            assert!(!html.contains("eight cases"), "{tag}");
        }
        assert_eq!(
            html.contains("Tolerance policy"),
            !r.claims.is_empty(),
            "{tag}"
        );
        for bad in ["NaN", "inf°"] {
            assert!(!html.contains(bad), "{tag}: {bad}");
        }
    }
}

/// The committed Bode figures draw the phase on the branch where the critical line is
/// −180° (the phase margin measured from it) and |S|, |T| with the exact peaks of the
/// margins table.
#[test]
fn bode_figures_centre_the_phase_on_minus_180_and_draw_the_sensitivities() {
    let r = committed_paper();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/paper");
    let mut checked = 0;
    for c in &r.cases {
        let Ok(text) = std::fs::read_to_string(dir.join(format!("{}-bode.json", c.spec.name)))
        else {
            continue;
        };
        let b: bauv::figures::BodeData = serde_json::from_str(&text).unwrap();
        let pm = b.phase_margin.unwrap();
        assert!(
            pm.phase_deg > -360.0 && pm.phase_deg <= 0.0,
            "{}: {pm:?}",
            c.spec.name
        );
        assert!(
            (pm.phase_deg + 180.0 - pm.margin_deg).abs() < 1e-6,
            "{pm:?}"
        );
        let m = match c.spec.controller {
            bauv::kinds::paper::ControllerKind::Optimal => c.design.margins.as_ref(),
            _ => c.design.inverse.margins.as_ref(),
        }
        .unwrap();
        let [s, t] = b.peaks.unwrap();
        assert!((s[1] - 20.0 * m.sensitivity_peak.log10()).abs() < 1e-9);
        assert!((t[1] - 20.0 * m.complementary_sensitivity_peak.log10()).abs() < 1e-9);
        assert_eq!(b.sensitivity_db.len(), b.omega_rad_s.len());
        // |S| on the grid never exceeds the exact peak.
        let grid = b
            .sensitivity_db
            .iter()
            .fold(f64::NEG_INFINITY, |a, x| a.max(*x));
        assert!(grid <= s[1] + 1e-9, "{grid} > {}", s[1]);
        checked += 1;
    }
    assert_eq!(checked, 8);
}

/// Each reason is judged by a quantity that can answer it, near-bound rows are flagged on
/// both sides of the bound, failing rows are grouped by root cause, the design-model claims
/// stand apart from the controllers', and "performs better" is judged on every criterion.
#[test]
fn claims_are_judged_soundly() {
    use bauv::kinds::paper::claims::{Cause, Kind};
    let r = common::committed_paper().clone();
    let get = |id: &str| {
        r.claims
            .iter()
            .find(|c| c.id == id)
            .unwrap_or_else(|| panic!("{id}"))
    };
    // The hold the paper blames grows the oscillation about the line through the samples.
    assert_eq!(get("C2.5").kind, Kind::Reason);
    // The wrong-way swing's cause is not one the paper gives: it is a decomposition row.
    assert_eq!(get("C1B.6").kind, Kind::Decomposition);
    // The zero dynamics: the kept zero's mode explains the rough start of β in both cases,
    // and the kept zero is farther from the origin than with the fins at the cg.
    for id in ["C3B.3", "C3B.4", "C4B.3", "C4B.4"] {
        let c = get(id);
        assert!(c.holds && c.kind == Kind::Reason, "{c:?}");
    }
    assert!(get("C3B.4").measured.unwrap() > 0.9 && get("C4B.4").measured.unwrap() > 0.9);
    // R² capped at 1 is not "close" to a bound of 0.99 when it is 1.
    for id in ["C3.6", "C3.7"] {
        let c = get(id);
        assert!(c.holds && !c.close && c.measured.unwrap() < 1.0, "{c:?}");
    }
    // Near-bound failures are flagged as near-bound holds are.
    for id in ["C1B.2", "C7.3", "C7.17"] {
        let c = get(id);
        assert!(!c.holds && c.close, "{c:?}");
    }
    // The fin data alone exceed the Case 3 bounds: with β = 0 one fin gives over 40 N.
    for id in ["C3.4", "C3.5"] {
        let c = get(id);
        assert_eq!(c.cause, Some(Cause::FinData), "{id}");
        assert!(c.note.contains("Fails on the fin data alone"), "{}", c.note);
    }
    // Root causes: one group for the printed 8 Hz zeros, one for the four margin rows.
    let causes = bauv::kinds::paper::report::findings::failure_causes(&r.claims);
    let ids = |needle: &str| {
        causes
            .iter()
            .find(|c| c.cause.contains(needle))
            .map(|c| c.ids.clone())
            .unwrap_or_default()
    };
    assert_eq!(ids("Fourier vectors"), ["C1.1", "C1.2", "C1B.1", "C1B.2"]);
    assert_eq!(ids("robust regulator"), ["M.1", "M.2", "M.3", "M.4"]);
    let failing = r.claims.iter().filter(|c| !c.holds).count();
    assert_eq!(causes.iter().map(|c| c.ids.len()).sum::<usize>(), failing);
    let ctx = context(&r);
    assert!(
        ctx.claims_summary.contains(&format!(
            "The {failing} failing rows come down to {} causes",
            causes.len()
        )),
        "{}",
        ctx.claims_summary
    );
    assert!(
        ctx.claims_summary.contains("3 match in part"),
        "{}",
        ctx.claims_summary
    );
    // The design model's claims are the zeros' own; every other row is about a controller.
    assert!(!ctx.model_claims.is_empty());
    assert!(ctx.model_claims.iter().all(|c| c.quantity.contains("zero")));
    assert_eq!(
        ctx.model_claims.len() + ctx.control_claims.len(),
        ctx.claims.len()
    );
    // What the paper only implies is not counted against a case.
    let fig06 = ctx.summary.iter().find(|s| s.name == "fig06").unwrap();
    assert!(!fig06.claims.contains("M.1"), "{}", fig06.claims);
    // "Fins at the cg perform better": bias, settling, intersample and tracking; with the
    // fins forward the optimal loop settles sooner at 8 Hz.
    assert!(!get("C6.2").holds && get("C6.1").holds);
    // The added statements: the n_s = 4 compromise (faster switching shortens both the
    // transient and the intersample oscillation, and costs bias), the zeros moved away from
    // the origin, smooth tracking, approximate tracking with the fins forward.
    assert!(get("C1.12").holds && !get("C1.13").holds && !get("C1.14").holds);
    assert!(
        get("C1.13").note.contains("costs is bias"),
        "{}",
        get("C1.13").note
    );
    assert!(get("C2B.3").holds && get("C2B.4").holds && get("C1B.8").holds);
    assert!(get("C3.8").holds);
    assert!(!get("C4B.6").holds && get("C4B.6").cause == Some(Cause::ModifiedOutputGap));
}

/// The causes come from the study's own results: with weaker fin data the Case 3 force bound
/// no longer fails on the fin data alone, and the row says nothing of it.
#[test]
fn the_fin_data_cause_needs_fin_data_that_exceed_the_bound() {
    let mut s = committed_study("paper.json");
    if let bauv::study::StudyKind::Paper(p) = &mut s.kind {
        p.sections
            .retain(|x| matches!(x, bauv::kinds::paper::Section::Claims));
        p.cases.retain(|c| c.name == "fig10" || c.name == "fig06");
    } else {
        panic!("paper study");
    }
    for v in s
        .model
        .fins
        .f_c
        .iter_mut()
        .chain(s.model.fins.m_c.iter_mut())
    {
        *v *= 0.3;
    }
    let r = paper_results(&s);
    let c = r.claims.iter().find(|c| c.id == "C3.4").unwrap();
    assert_ne!(
        c.cause,
        Some(bauv::kinds::paper::claims::Cause::FinData),
        "{c:?}"
    );
    assert!(!c.note.contains("fin data alone"), "{}", c.note);
}

/// The README's figures of the paper study's tunings are the committed results': the
/// `faster-8hz` tuning in the paper-report paragraph, `robust-8hz` under `bauv tune`.
#[test]
fn the_readme_quotes_the_committed_tunings() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("reports/paper/results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let tuning = |name: &str| {
        &r["tuning"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["spec"]["name"] == name)
            .unwrap()["outcome"]
    };
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let readme = std::fs::read_to_string(root.join("README.md"))
        .unwrap()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let faster = tuning("faster-8hz");
    let robust = tuning("robust-8hz");
    for quoted in [
        format!(
            "met with settling in {:.2} s and max |β| {:.2}°",
            f(&faster["response"]["settling_time"]),
            f(&faster["response"]["max_abs_bias_deg"])
        ),
        format!(
            "meets all four: {:.1}°, α = {:.3}, settling in {:.2} s with max |β| {:.2}°",
            f(&robust["margins"]["phase_margin_deg"]),
            f(&robust["margins"]["disk_margin"]),
            f(&robust["response"]["settling_time"]),
            f(&robust["response"]["max_abs_bias_deg"])
        ),
    ] {
        assert!(readme.contains(&quoted), "README should say \"{quoted}\"");
    }
}

#[test]
fn the_report_opens_with_its_headline_findings_from_its_results() {
    use bauv::kinds::paper::ControllerKind;
    use bauv::kinds::paper::claims::Kind;
    let r = committed_paper();
    let h = bauv::kinds::paper::report::findings::headline_findings(&r);
    assert_eq!(h.len(), 3, "{h:?}");
    // What is reproduced: the statements holding in every part, counted here from the rows.
    let rows: Vec<_> = r
        .claims
        .iter()
        .filter(|c| c.kind == Kind::Statement)
        .collect();
    let mut groups: Vec<(String, String, bool)> = Vec::new();
    for c in &rows {
        match groups
            .iter_mut()
            .find(|g| g.0 == c.case && g.1 == c.statement)
        {
            Some(g) => g.2 &= c.holds,
            None => groups.push((c.case.clone(), c.statement.clone(), c.holds)),
        }
    }
    let whole = groups.iter().filter(|g| g.2).count();
    let held = rows.iter().filter(|c| c.holds).count();
    assert!(
        h[0].starts_with(&format!(
            "Reproduced: {whole} of the {} statements",
            groups.len()
        )) && h[0].contains(&format!("({held} of {} rows hold)", rows.len())),
        "{}",
        h[0]
    );
    // What is not: every failing row, and the causes the claims section lists.
    let failing = r.claims.iter().filter(|c| c.evaluated && !c.holds).count();
    let causes = bauv::kinds::paper::report::findings::failure_causes(&r.claims);
    assert!(
        h[1].starts_with(&format!(
            "Not reproduced: {failing} failing rows come down to"
        )),
        "{}",
        h[1]
    );
    assert!(h[1].contains(&format!("{} causes", causes.len())));
    // How fragile: each controller's smallest phase margin and largest |S| peak.
    for (kind, name) in [
        (ControllerKind::Optimal, "optimal"),
        (ControllerKind::Inverse, "inverse"),
    ] {
        let ms: Vec<_> = r
            .cases
            .iter()
            .filter(|c| c.spec.controller == kind)
            .filter_map(|c| c.loop_margins())
            .collect();
        let pm = ms
            .iter()
            .filter_map(|m| m.phase_margin_deg)
            .fold(f64::INFINITY, f64::min);
        let peak = ms.iter().map(|m| m.sensitivity_peak).fold(0.0, f64::max);
        assert!(
            h[2].contains(&format!("{name} loops have phase margins of {pm:.1}–"))
                && h[2].contains(&format!("|S| peaks up to {peak:.2}")),
            "{}",
            h[2]
        );
    }
    // The page opens with them, before the summary.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("reports/paper/index.html")).unwrap();
    let at = page.find("id=\"findings\"").unwrap();
    assert!(at < page.find("id=\"summary\"").unwrap());
    assert!(page.find("<h2").unwrap() == page[..at].rfind("<h2").unwrap());
    for s in &h {
        let escaped = s
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
            .replace('\'', "&#x27;")
            .replace('/', "&#x2F;");
        assert!(page.contains(&escaped), "{s}");
    }
}
