//! The robustness study and its report: every figure is drawn and listed, results.json reads
//! back to the results the page was drawn from, and a study of zero uncertainty reproduces
//! the nominal design point by point (the Monte Carlo itself is checked in tests/robust.rs,
//! its redraw in tests/redraw.rs).

use crate::common;

use crate::common::{assert_sources_exist, study};
use bauv::DesignSpec;
use bauv::kinds::Results;
use bauv::kinds::robustness::RobustnessResults;

const STUDY: &str = r#"{
    "name": "robust", "kind": "robustness",
    "uncertainty": [UNCERTAINTY],
    "points": [{"name": "a", "freq": 8, "d_cg": 0}, {"name": "b", "freq": 6, "d_cg": 0.15}],
    "samples": 30, "fan": 3, "seed": 5,
    "specs": [{"figure": "settling_s", "bound": 8}, {"figure": "disk_margin", "bound": 0.1}],
    "atlas": {"freq": [6, 8], "d_cg": [-0.2, 0, 0.15], "samples": 12}
}"#;

fn robustness(uncertainty: &str) -> (Results, RobustnessResults) {
    let results = bauv::run_study(&study(&STUDY.replace("UNCERTAINTY", uncertainty))).unwrap();
    let Results::Robustness(r) = &results else {
        panic!("a robustness study")
    };
    let r = (**r).clone();
    (results, r)
}

#[test]
fn the_report_draws_every_figure_and_its_results_read_back() {
    let (results, r) = robustness(
        r#"{"param": "n_r", "distribution": "uniform", "width": 0.1},
           {"param": "f_b", "distribution": "normal", "width": 0.05},
           {"param": "d_cg", "distribution": "normal", "width": 0.002}"#,
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let w = bauv::write_report(&results, &out).unwrap();
    // The CDFs, the sensitivity ranking, one fan per point, and the two atlas maps.
    let mut stems: Vec<&str> = w
        .figures
        .iter()
        .map(|f| f.file.trim_end_matches(".svg"))
        .collect();
    stems.sort_unstable();
    assert_eq!(
        stems,
        [
            "atlas-nmp",
            "atlas-stable",
            "cdfs",
            "fan-a",
            "fan-b",
            "sensitivity"
        ]
    );
    for f in &w.figures {
        let svg = std::fs::read_to_string(out.join(&f.file)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>"),
            "{}",
            f.file
        );
        let data: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(&f.data)).unwrap()).unwrap();
        assert!(!data.is_null(), "{}", f.data);
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert_eq!(html.matches("class=\"figure\"").count(), w.figures.len());
    assert!(html.contains(&format!("data-figures-expected=\"{}\"", w.figures.len())));
    assert_sources_exist(&html, &out);
    // results.json is the results as stored: reading it and storing again gives its bytes.
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    let back: Results = serde_json::from_str(&text).unwrap();
    let (again, json) = bauv::store::round_trip(&back).unwrap();
    assert_eq!(bauv::report::with_format_version(&json), text);
    assert!(text.starts_with("{\n  \"format_version\": \"1\",\n  \""));
    assert_eq!(again, back);
    let Results::Robustness(b) = &back else {
        panic!("a robustness study")
    };
    assert_eq!(b.points.len(), 2);
    assert_eq!(b.points[0].summary.samples, 30);
    assert_eq!(b.points[1].fan.len(), 3);
    assert_eq!(b.atlas.as_ref().unwrap().stable.len(), 2);
    // Stored values are the computed ones to 12 significant digits.
    let (x, y) = (
        r.points[1].summary.stable_ci95[0],
        b.points[1].summary.stable_ci95[0],
    );
    assert!(
        (x - y).abs() <= 1e-11 * x.abs().max(1e-300),
        "{x} against {y}"
    );
    // Without an atlas, no atlas figures.
    let text = STUDY.replace(
        "UNCERTAINTY",
        r#"{"param": "n_r", "distribution": "uniform", "width": 0.1}"#,
    );
    let (head, _) = text.split_once(",\n    \"atlas\"").unwrap();
    let results = bauv::run_study(&study(&format!("{head}\n}}"))).unwrap();
    let w = bauv::write_report(&results, &dir.path().join("n")).unwrap();
    assert_eq!(w.figures.len(), 4);
    assert!(w.figures.iter().all(|f| !f.file.starts_with("atlas")));
}

#[test]
fn zero_uncertainty_reproduces_the_nominal_design_at_every_point_and_on_the_atlas() {
    let (_, r) = robustness(
        r#"{"param": "n_r", "distribution": "uniform", "width": 0},
           {"param": "m_b", "distribution": "normal", "width": 0},
           {"param": "d_cg", "distribution": "normal", "width": 0}"#,
    );
    for (p, (freq, d_cg)) in r.points.iter().zip([(8.0, 0.0), (6.0, 0.15)]) {
        let spec = DesignSpec {
            freq,
            d_cg,
            n_s: 4,
            ..DesignSpec::default()
        };
        let point = spec.analyze().unwrap();
        let lqr = point.lqr.as_ref().unwrap();
        let s = &p.summary;
        assert_eq!(s.stable_fraction, 1.0, "{}", p.name);
        assert_eq!(s.nominal.spectral_radius, lqr.spectral_radius());
        assert_eq!(
            s.nonminimum_phase_fraction,
            f64::from(u8::from(!point.transfer.is_minimum_phase()))
        );
        // Every sample is the nominal plant: each quantile is the nominal figure.
        let step = s.nominal.step.unwrap();
        let margins = s.nominal.margins.unwrap();
        let q = &s.quantiles;
        for (quantiles, nominal) in [
            (&q.spectral_radius, Some(s.nominal.spectral_radius)),
            (&q.settling_s, step.settling_s),
            (&q.max_bias_deg, Some(step.max_bias_deg)),
            (&q.wrong_way_deg, Some(step.wrong_way_deg)),
            (&q.ripple_deg, Some(step.ripple_deg)),
            (&q.disk_margin, Some(margins.disk_margin)),
            (&q.phase_margin_deg, margins.phase_margin_deg),
        ] {
            assert_eq!(quantiles.p5, nominal, "{}", p.name);
            assert_eq!(quantiles.p50, nominal, "{}", p.name);
            assert_eq!(quantiles.max, nominal, "{}", p.name);
        }
        assert_eq!(s.worst.as_ref().unwrap().figures, s.nominal);
        assert!(s.worst_found.is_none(), "no box to search");
        // The CDFs are steps at the nominal figure, and the fan is one response.
        for c in &p.cdfs {
            assert!(c.values.windows(2).all(|w| w[0] == w[1]), "{:?}", c.figure);
        }
        assert!(p.fan.windows(2).all(|w| w[0].psi_deg == w[1].psi_deg));
    }
    // The atlas: P(stable) is 1 where the nominal model has a design, P(nonminimum phase)
    // is the nominal plant's, at every grid point.
    let a = r.atlas.as_ref().unwrap();
    for (i, &freq) in a.freq.iter().enumerate() {
        for (j, &d_cg) in a.d_cg.iter().enumerate() {
            let point = DesignSpec {
                freq,
                d_cg,
                n_s: a.n_s,
                ..DesignSpec::default()
            }
            .analyze()
            .unwrap();
            assert_eq!(a.stable[i][j], point.lqr.as_ref().ok().map(|_| 1.0));
            assert_eq!(
                a.nonminimum_phase[i][j],
                f64::from(u8::from(!point.transfer.is_minimum_phase())),
                "{freq} Hz, {d_cg} m"
            );
        }
    }
}

#[test]
fn the_fans_draw_their_unstable_samples() {
    // The captions count the unstable samples drawn in red: each has its diverging heading.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("reports/robustness/results.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut unstable = 0;
    for p in r["points"].as_array().unwrap() {
        for f in p["fan"].as_array().unwrap() {
            let psi = f["psi_deg"].as_array().unwrap();
            assert_eq!(psi.len(), f["t"].as_array().unwrap().len());
            assert!(
                !psi.is_empty(),
                "{}: trace {} is empty",
                p["name"],
                f["index"]
            );
            if f["stable"] == false {
                unstable += 1;
                // It leaves the ±3ψ* window the figure clips at.
                let peak = psi
                    .iter()
                    .map(|v| v.as_f64().unwrap().abs())
                    .fold(0.0, f64::max);
                assert!(
                    peak > 45.0,
                    "{}: trace {} peaks at {peak}",
                    p["name"],
                    f["index"]
                );
            }
        }
    }
    assert!(unstable > 0);
}

#[test]
fn a_robust_tuning_entry_is_tuned_on_the_study_stream_and_shown() {
    let text = r#"{
        "name": "rt", "kind": "robustness",
        "uncertainty": [{"param": "y_v", "distribution": "uniform", "width": 0.2},
                        {"param": "n_r", "distribution": "uniform", "width": 0.2}],
        "points": [{"name": "a", "freq": 8, "d_cg": 0}],
        "samples": 40, "fan": 2, "seed": 7,
        "tune": [{"name": "t8", "freq": 8, "d_cg": 0,
                  "specs": {"settle_s": 4.5, "max_bias_deg": 1.05},
                  "scenarios": 40, "analysis_samples": 60, "max_rounds": 2,
                  "validation_samples": 400}]
    }"#;
    let results = bauv::run_study(&study(text)).unwrap();
    let Results::Robustness(r) = &results else {
        panic!("a robustness study")
    };
    let t = &r.tuning[0];
    // The study's uncertainty, realism and seed: the validation is the study's stream.
    assert_eq!(t.outcome.validation.seed, 7);
    assert_eq!(t.outcome.validation.samples, 400);
    assert_eq!(t.outcome.scenarios.initial, 40);
    assert!(t.robust_trace.is_some() && t.nominal_trace.is_some());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt");
    let w = bauv::write_report(&results, &out).unwrap();
    let names: Vec<&str> = w.figures.iter().map(|f| f.file.as_str()).collect();
    for f in ["tune-t8-robust.svg", "tune-t8-front.svg"] {
        assert!(names.contains(&f), "{names:?}");
        assert!(out.join(f).exists());
    }
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("Tuned for the uncertain vehicle"));
    let v = &t.outcome.validation;
    let joint = format!(
        "P(all specs) from {:.4} to {:.4}",
        v.nominal.joint.fraction, v.robust.joint.fraction
    );
    assert!(page.contains(&joint), "{joint}");
    assert!(page.contains("Uncertainty: y_v uniform ±20.0 %, n_r uniform ±20.0 %."));
    // Redrawn from results.json, byte for byte.
    let again = dir.path().join("again");
    bauv::redraw(&out, Some(&again)).unwrap();
    for f in std::fs::read_dir(&out).unwrap() {
        let f = f.unwrap().path();
        let name = f.file_name().unwrap();
        assert_eq!(
            std::fs::read(&f).unwrap(),
            std::fs::read(again.join(name)).unwrap(),
            "{name:?}"
        );
    }
    // A bad entry is refused with its path before any work.
    let bad = text.replace("\"max_rounds\": 2", "\"max_rounds\": 0");
    let msg = common::parse_err(&bad);
    assert!(
        msg.contains("tune[0]") && msg.contains("max_rounds"),
        "{msg}"
    );
}

/// A `feedback` block: every point's Monte Carlo runs the nominal filter on the sampled
/// vehicles (the run `bauv robust --measure` makes), and the page says what each sample
/// carries; with the atlas or tunings, or gyro noise without the gyro, it is refused by path.
#[test]
fn a_feedback_block_runs_the_points_on_the_nominal_filter() {
    let text = r#"{
        "name": "of", "kind": "robustness",
        "uncertainty": [{"param": "n_v", "distribution": "uniform", "width": 0.2}],
        "points": [{"name": "a", "freq": 8, "d_cg": 0}],
        "samples": 60, "fan": 2, "seed": 3,
        "feedback": {"measurement": "psi,r"},
        "realism": {"noise_deg": 0.5, "gyro_noise_degps": 0.1}
    }"#;
    let results = bauv::run_study(&study(text)).unwrap();
    let Results::Robustness(r) = &results else {
        panic!("a robustness study")
    };
    let s = &r.points[0].summary;
    let note = s.feedback.as_ref().expect("the summary names the filter");
    assert_eq!(note.measurement.name(), "psi,r");
    // The same run as the command's.
    let direct = bauv::robust::run(&bauv::robust::RobustRequest {
        uncertainty: r.uncertainty.clone(),
        samples: 60,
        seed: 3,
        realism: bauv::robust::Realism {
            noise_deg: 0.5,
            gyro_noise_degps: 0.1,
            ..Default::default()
        },
        feedback: Some(bauv::feedback::FeedbackSpec {
            measurement: bauv::control::kalman::Measurement::PsiR,
            ..Default::default()
        }),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(s.stable_count, direct.stable_count);
    assert_eq!(
        s.quantiles.phase_margin_deg.count,
        direct.quantiles.phase_margin_deg.count
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("of");
    bauv::write_report(&results, &out).unwrap();
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("Kalman filter from the measured psi,r (current form)"));
    assert!(!page.contains("A_a − B_a K (its own"));
    for (extra, path) in [
        (
            r#", "feedback": {"measurement": "psi"}, "atlas": {"freq": [8], "d_cg": [0, 0.1], "samples": 4}"#,
            "feedback",
        ),
        (
            r#", "feedback": {"measurement": "psi", "ltr": [1]}"#,
            "feedback.ltr",
        ),
        (
            r#", "feedback": {"measurement": "psi", "noise": {"heading_noise_deg": 0}}"#,
            "feedback",
        ),
        (
            r#", "realism": {"gyro_noise_degps": 0.1}"#,
            "realism.gyro_noise_degps",
        ),
    ] {
        let text = format!(
            r#"{{"name": "x", "kind": "robustness", "uncertainty": [], "samples": 10,
                "points": [{{"name": "a", "freq": 8, "d_cg": 0}}]{extra}}}"#
        );
        let e = common::parse_err(&text);
        assert!(e.contains(path), "{extra}: {e}");
        assert_eq!(e.lines().count(), 1);
    }
}

/// What the page says about the sampling, the fans and the distributions follows what was
/// sampled and what the samples did: I_z alone is neither a Fourier vector nor the fin
/// position; a fan without unstable samples says so; a distribution with nothing to draw for
/// a point names it.
#[test]
fn the_page_describes_what_was_sampled_and_drawn() {
    let (_, r) = robustness(r#"{"param": "iz", "distribution": "uniform", "width": 0.05}"#);
    let ctx = bauv::kinds::robustness::report::context(&r);
    assert!(
        ctx.sampling.contains("A relative parameter is p₀ (1 + δ)."),
        "{}",
        ctx.sampling
    );
    for absent in ["Fourier", "fin position"] {
        assert!(!ctx.sampling.contains(absent), "{}", ctx.sampling);
    }
    assert!(
        ctx.sampling.contains("drawn again"),
        "I_z can be rejected: {}",
        ctx.sampling
    );
    let (_, f) = robustness(r#"{"param": "f_c", "distribution": "normal", "width": 0.05}"#);
    let s = bauv::kinds::robustness::report::context(&f).sampling;
    assert!(
        s.contains("A Fourier vector is scaled as a whole by 1 + δ.") && !s.contains("drawn again"),
        "{s}"
    );
    for (p, fan) in r.points.iter().zip(&ctx.fans) {
        let unstable = p.fan.iter().filter(|f| !f.stable).count();
        if unstable == 0 {
            assert!(fan.caption.contains("(all stable)"), "{}", fan.caption);
        } else {
            assert!(
                fan.caption
                    .contains(&format!("{unstable} unstable, in red")),
                "{}",
                fan.caption
            );
        }
    }
    // Settling CDF: a point none of whose stable samples settled is named in the caption.
    let k = 1;
    let none: Vec<&str> = r
        .points
        .iter()
        .filter(|p| p.cdfs[k].values.len() < 2)
        .map(|p| p.name.as_str())
        .collect();
    let dir = tempfile::tempdir().unwrap();
    bauv::write_report(
        &Results::Robustness(Box::new(r.clone())),
        &dir.path().join("r"),
    )
    .unwrap();
    let data: bauv::figures::CurvesData =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r/cdfs.json")).unwrap())
            .unwrap();
    let caption = &data.panels[k].caption;
    assert!(caption.starts_with("Settling time"));
    match none.as_slice() {
        [] => assert_eq!(caption, "Settling time"),
        some if some.len() == r.points.len() => assert!(caption.ends_with("no sample to draw")),
        some => assert!(
            caption.ends_with(&format!("none for {}", some.join(", "))),
            "{caption}"
        ),
    }
}

/// The verdicts at the top follow the stated rule on each point's own numbers: robust when
/// the lower 95 % bounds of P(stable) and P(all specs) reach 95 %; a spec the nominal vehicle
/// misses is said to fail without uncertainty; a change is suggested only toward a robust
/// point of the study that differs in one coordinate.
#[test]
fn the_verdicts_follow_the_rule_on_each_point() {
    use bauv::kinds::robustness::report::{ROBUST_PROBABILITY, verdicts};
    let (_, r) = robustness(
        r#"{"param": "n_v", "distribution": "uniform", "width": 0.2}, {"param": "y_v", "distribution": "uniform", "width": 0.2}"#,
    );
    let v = verdicts(&r);
    let robust: Vec<bool> = r
        .points
        .iter()
        .map(|p| {
            let s = &p.summary;
            s.stable_ci95[0] >= ROBUST_PROBABILITY
                && s.all_specs
                    .as_ref()
                    .is_none_or(|a| a.ci95[0] >= ROBUST_PROBABILITY)
        })
        .collect();
    for ((p, line), robust) in r.points.iter().zip(&v).zip(&robust) {
        let s = &p.summary;
        assert!(line.starts_with(&format!("{} (", p.name)), "{line}");
        assert!(
            line.contains(if *robust {
                ") is robust:"
            } else {
                ") is not robust:"
            }),
            "{line}"
        );
        assert!(line.contains(&format!(
            "stable in {} of {} samples",
            s.stable_count, s.samples
        )));
        let nominal_fails = s
            .specs
            .iter()
            .any(|o| s.nominal.stable && !s.nominal.meets(&o.spec));
        assert_eq!(
            line.contains("even the nominal vehicle fails"),
            nominal_fails,
            "{line}"
        );
    }
    // Points a (8 Hz, 0 m) and b (6 Hz, 0.15 m) differ in two coordinates: no suggestion.
    assert!(v.iter().all(|l| !l.starts_with("For ")), "{v:?}");
    // One point made robust, the other not and one coordinate apart: the non-robust point
    // is pointed at the robust one.
    let mut e = r.clone();
    e.points[0].summary.stable_ci95 = [0.99, 1.0];
    e.points[0].summary.all_specs = None;
    e.points[1].summary.stable_ci95 = [0.1, 0.3];
    e.points[1].summary.freq = e.points[0].summary.freq;
    let v = verdicts(&e);
    assert!(
        v[0].contains(") is robust:") && v[1].contains(") is not robust:"),
        "{v:?}"
    );
    let want = format!(
        "For {}: the same design with the fins at d_cg = 0 m instead of 0.15 m ({}) is robust in this study.",
        e.points[1].name, e.points[0].name
    );
    assert!(v.contains(&want), "{v:?}");
}

/// The committed study's distributions, redrawn: each says which samples it is over, draws
/// ρ = 1 and the spec limits as solid lines (with their text) and each design's nominal value
/// dashed in its colour, and the caption names the nominal values outside their samples'
/// 5–95 % band (f8-dcg015 settles in 3.73 s nominally, but its stable settled samples take
/// 6.89 to 23.2 s).
#[test]
fn the_distributions_mark_the_limits_and_each_nominal_design() {
    let committed = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/robustness");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let w = bauv::report::redraw(&committed, Some(&dir)).unwrap();
    let data: bauv::figures::CurvesData =
        serde_json::from_str(&std::fs::read_to_string(dir.join("cdfs.json")).unwrap()).unwrap();
    let lines = |k: usize| -> Vec<f64> { data.panels[k].vlines.iter().map(|m| m.x).collect() };
    // Spectral radius, settling time, max |β|, disk margin.
    assert_eq!(lines(0), [1.0]);
    assert_eq!(lines(1), [8.0]);
    assert_eq!(lines(2), [3.0]);
    assert_eq!(lines(5), [0.1]);
    assert!(lines(3).is_empty() && lines(4).is_empty());
    assert_eq!(data.panels[0].y_desc, "fraction of all samples ≤ x");
    assert_eq!(
        data.panels[1].y_desc,
        "fraction of stable settled samples ≤ x"
    );
    assert_eq!(data.panels[2].y_desc, "fraction of stable samples ≤ x");
    // One dashed mark per drawn design at its nominal value.
    let settle = &data.panels[1];
    let mark = settle
        .marks
        .iter()
        .find(|m| m.label == "f8-dcg015")
        .unwrap();
    assert!((mark.x - 3.725).abs() < 1e-9, "{}", mark.x);
    assert_eq!(settle.marks.len(), settle.series.len());
    assert_eq!(data.panels[0].marks.len(), 4);
    let svg = std::fs::read_to_string(dir.join("cdfs.svg")).unwrap();
    for text in ["spec ≤ 8 s", "spec ≥ 0.1", "ρ = 1: unstable beyond"] {
        assert!(svg.contains(text), "{text}");
    }
    let cdfs = w.figures.iter().find(|f| f.file == "cdfs.svg").unwrap();
    assert!(
        cdfs.caption
            .contains("f8-dcg015's settling time 3.73 s (band 6.89–23.2 s)"),
        "{}",
        cdfs.caption
    );
    assert!(
        !cdfs.caption.contains("f8-dcg0's"),
        "f8-dcg0's nominal values lie within the band: {}",
        cdfs.caption
    );
}
