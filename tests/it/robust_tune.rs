//! Robust tuning: the nominal specs held, the spec probability raised on plants the tuning
//! never saw, certified by Clopper–Pearson bounds that cover at their stated rate, from a
//! validation stream independent of the tuning stream.

use crate::common;

use bauv::robust::montecarlo::{Evaluator, Figure, RobustRequest, Spec};
use bauv::robust::{Distribution, Uncertainty};
use bauv::tune::robust::{sample_specs, validation};
use bauv::tune::{
    Objective, RobustTuneOutcome, RobustTuneStatus, RobustTuning, TuneSettings, TuneSpecs,
    TuneStatus, tune, tune_robust,
};

/// The issue's six parameters, uniform ±20 %.
fn six() -> Uncertainty {
    let mut u = Uncertainty::none();
    u.push_list(
        Distribution::Uniform,
        "y_v=0.2,y_r=0.2,n_v=0.2,n_r=0.2,f_b=0.2,m_b=0.2",
    )
    .unwrap();
    u
}

fn specs(settle: f64, bias: f64) -> TuneSpecs {
    TuneSpecs {
        settle_s: Some(settle),
        max_bias_deg: Some(bias),
        ..TuneSpecs::default()
    }
}

/// A small run: few scenarios, one short round, a small validation.
fn small(tuning_seed: u64) -> RobustTuning {
    RobustTuning {
        uncertainty: six(),
        scenarios: Some(40),
        analysis_samples: 60,
        max_rounds: 2,
        validation_samples: 300,
        tuning_seed,
        ..RobustTuning::default()
    }
}

fn run(freq: f64, s: &TuneSpecs, r: &RobustTuning) -> RobustTuneOutcome {
    tune_robust(&common::spec(freq, 0.0, 4), s, &TuneSettings::default(), r).unwrap()
}

#[test]
fn zero_uncertainty_gives_the_nominal_design() {
    let s = specs(4.5, 1.05);
    let r = RobustTuning {
        uncertainty: Uncertainty::none(),
        ..small(2)
    };
    let o = run(8.0, &s, &r);
    let nominal = tune(&common::spec(8.0, 0.0, 4), &s, &TuneSettings::default()).unwrap();
    assert_eq!(o.status, RobustTuneStatus::Met);
    assert_eq!(o.robust.q, nominal.q);
    assert_eq!(o.robust.mu, nominal.mu);
    assert_eq!(o.nominal, nominal);
    // Every validation plant is the nominal one: all or nothing, and here all.
    assert_eq!(o.validation.robust.stable.count, 300);
    assert_eq!(o.validation.robust, o.validation.nominal);
}

#[test]
fn the_validation_stream_is_bauv_robusts_and_independent_of_the_tuning_seed() {
    let s = specs(4.5, 1.05);
    let a = run(8.0, &s, &small(2));
    let b = run(8.0, &s, &small(3));
    // The tuning seed changes the scenarios, never the validation plants: the nominal
    // design's validation is the same value for value.
    assert_eq!(a.validation.nominal, b.validation.nominal);
    assert_ne!(a.scenarios.tuning_seed, b.scenarios.tuning_seed);
    for o in [&a, &b] {
        assert_eq!(o.robust.status, TuneStatus::Met, "{}", o.robust.diagnosis());
        // The validation is exactly `bauv robust --seed 1` on the returned weights.
        let req = RobustRequest {
            design: bauv::DesignSpec {
                weights: o.robust.weights(),
                ..common::spec(8.0, 0.0, 4)
            },
            uncertainty: six(),
            samples: 300,
            seed: 1,
            specs: sample_specs(&s),
            ..RobustRequest::default()
        };
        let summary = bauv::robust::montecarlo::run(&req).unwrap();
        assert_eq!(summary.stable_count, o.validation.robust.stable.count);
        for (m, v) in summary.specs.iter().zip(&o.validation.robust.specs) {
            assert_eq!(m.spec, v.spec);
            assert_eq!(m.holds.count, v.holds.count);
        }
        // The joint count from the samples themselves.
        let ev = Evaluator::new(&req).unwrap();
        let joint = ev
            .samples(0..300)
            .unwrap()
            .iter()
            .filter(|r| req.specs.iter().all(|sp| r.figures.meets(sp)))
            .count();
        assert_eq!(joint, o.validation.robust.joint.count);
        assert_eq!(summary.all_specs.unwrap().count, joint);
        let lower = o.validation.robust.joint.lower;
        assert!(lower < o.validation.robust.joint.fraction && lower >= 0.0);
    }
}

#[test]
fn the_same_request_gives_the_same_bytes() {
    let s = specs(4.5, 1.05);
    let a = serde_json::to_string(&run(8.0, &s, &small(5))).unwrap();
    let b = serde_json::to_string(&run(8.0, &s, &small(5))).unwrap();
    assert_eq!(a, b);
    let back: RobustTuneOutcome = serde_json::from_str(&a).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), a);
}

#[test]
fn the_lower_bounds_cover_a_known_probability_at_their_rate() {
    // One parameter, n_r uniform ±20 %; the spec ρ ≤ ρ(δ = 0.1) holds exactly on one side
    // of δ = 0.1 when ρ is monotone in δ, so its probability is known: 0.75 or 0.25.
    let mut u = Uncertainty::none();
    u.push_list(Distribution::Uniform, "n_r=0.2").unwrap();
    let base = RobustRequest {
        design: common::spec(8.0, 0.0, 4),
        uncertainty: u,
        samples: 40,
        ..RobustRequest::default()
    };
    let ev = Evaluator::new(&base).unwrap();
    let radius: Vec<f64> = (0..=40)
        .map(|i| ev.radius(&[-0.2 + 0.01 * i as f64]).unwrap())
        .collect();
    let rising = radius.windows(2).all(|w| w[1] > w[0]);
    let falling = radius.windows(2).all(|w| w[1] < w[0]);
    assert!(rising || falling, "{radius:?}");
    let bound = ev.radius(&[0.1]).unwrap();
    let p = if rising { 0.75 } else { 0.25 };
    let spec = [Spec {
        figure: Figure::SpectralRadius,
        bound,
    }];
    let runs = 300;
    let mut covered = 0;
    let mut mean = 0.0;
    for seed in 1..=runs {
        let req = RobustRequest {
            seed,
            specs: spec.to_vec(),
            ..base.clone()
        };
        let v = validation(&req, &spec, 0.95).unwrap();
        mean += v.joint.fraction / runs as f64;
        if v.joint.lower <= p {
            covered += 1;
        }
    }
    // The estimate is unbiased, and the 95 % bound covers in at least 95 % of the runs
    // (Clopper–Pearson is conservative) less three standard errors of 300 runs.
    assert!((mean - p).abs() < 0.02, "{mean} vs {p}");
    let rate = covered as f64 / runs as f64;
    assert!(
        rate >= 0.95 - 3.0 * (0.95f64 * 0.05 / 300.0).sqrt(),
        "{rate}"
    );
}

#[test]
fn the_issue_rows_reach_the_outside_search_on_independent_samples() {
    // Outside search over q with the specs met nominally (20 000 fresh samples): 0.358 at
    // 8 Hz (4.5 s, 1.05°) and 0.208 at 6 Hz (6 s, 1.6°); the nominal tune's designs give
    // about 0.17 and 0.11.
    for (freq, s, outside, plain) in [
        (8.0, specs(4.5, 1.05), 0.358, 0.17),
        (6.0, specs(6.0, 1.6), 0.208, 0.11),
    ] {
        let o = run(
            freq,
            &s,
            &RobustTuning {
                uncertainty: six(),
                ..RobustTuning::default()
            },
        );
        assert_eq!(o.status, RobustTuneStatus::Met);
        assert_eq!(o.robust.status, TuneStatus::Met, "{}", o.robust.diagnosis());
        let (robust, nominal) = (&o.validation.robust, &o.validation.nominal);
        assert_eq!(o.validation.samples, 20_000);
        assert!(
            robust.joint.fraction >= outside,
            "{freq} Hz: {}",
            robust.joint.fraction
        );
        assert!(
            (nominal.joint.fraction - plain).abs() < 0.01,
            "{}",
            nominal.joint.fraction
        );
        // The certificate: the lower bound is below the estimate by about 1.645 σ.
        let p = robust.joint.fraction;
        let sigma = (p * (1.0 - p) / 20_000.0).sqrt();
        assert!((p - robust.joint.lower - 1.645 * sigma).abs() < 0.2 * sigma);
        // The front runs from the best nominal design to the most probable one.
        assert!(!o.front.is_empty());
        assert!(
            o.front.windows(2).all(
                |w| w[0].nominal_violation <= w[1].nominal_violation && w[0].holds < w[1].holds
            )
        );
        assert!(o.front.iter().all(|f| f.nominal_violation <= 1e-9));
    }
}

#[test]
fn the_min_probability_objective_meets_its_requirement_or_says_so() {
    let r = RobustTuning {
        uncertainty: {
            let mut u = Uncertainty::none();
            u.push_list(Distribution::Uniform, "y_v=0.1,n_r=0.1")
                .unwrap();
            u
        },
        objective: Objective::MinProbability,
        min_probability: Some(0.5),
        analysis_samples: 200,
        validation_samples: 2000,
        ..RobustTuning::default()
    };
    let o = run(8.0, &specs(4.5, 1.05), &r);
    let lower = o.validation.robust.joint.lower;
    match o.status {
        RobustTuneStatus::Met => assert!(lower >= 0.5, "{lower}"),
        RobustTuneStatus::NotCertified => assert!(lower < 0.5, "{lower}"),
        s => panic!("{s:?}"),
    }
    // The nominal specs are what is optimized: the nominal tune's design (P ≈ 0.95 here)
    // is feasible, so the returned one is at least as good nominally.
    assert_eq!(o.robust.status, TuneStatus::Met);
    assert!(o.validation.nominal.joint.fraction > 0.9);
    assert!(
        o.robust.worst_violation <= o.nominal.worst_violation + 1e-9,
        "{} vs {}",
        o.robust.worst_violation,
        o.nominal.worst_violation
    );
}

#[test]
fn the_cli_prints_the_outcome_and_refuses_bad_options() {
    let o = common::bauv(&[
        "tune",
        "--settle-s",
        "4.5",
        "--max-bias-deg",
        "1.05",
        "--robust",
        "--uniform",
        "y_v=0.2,n_r=0.2",
        "--scenarios",
        "30",
        "--analysis-samples",
        "50",
        "--rounds",
        "1",
        "--validation-samples",
        "200",
        "--json",
    ]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    assert_eq!(j["status"], "met");
    assert_eq!(j["validation"]["samples"], 200);
    assert_eq!(j["scenarios"]["initial"], 30);
    for (args, option) in [
        (vec!["--objective", "min-probability"], "--min-probability"),
        (vec!["--confidence", "1.5"], "--confidence"),
        (
            vec![
                "--objective",
                "min-probability",
                "--min-probability",
                "0.9999",
            ],
            "--validation-samples",
        ),
        (vec!["--uniform", "y_v=2"], "--uniform"),
        (vec!["--scenarios", "0"], "--scenarios"),
    ] {
        let mut all = vec!["tune", "--settle-s", "4.5", "--robust"];
        all.extend(args);
        let o = common::bauv(&all);
        let e = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{all:?}: {e}");
        assert!(e.contains(option) && e.lines().count() == 1, "{all:?}: {e}");
    }
    // The robust options need --robust, the realism options too.
    let o = common::bauv(&["tune", "--settle-s", "4.5", "--min-probability", "0.9"]);
    assert_eq!(common::code(&o), 2);
    let o = common::bauv(&["tune", "--settle-s", "4.5", "--servo-tau", "0.1"]);
    assert_eq!(common::code(&o), 2);
    assert!(
        common::stderr(&o).contains("--robust"),
        "{}",
        common::stderr(&o)
    );
}

#[test]
fn the_committed_report_says_what_its_results_hold() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("reports/robust-tuning/results.json")).unwrap(),
    )
    .unwrap();
    let page = std::fs::read_to_string(root.join("reports/robust-tuning/index.html")).unwrap();
    let r = &results["tuning"][0]["robust"];
    let v = &r["validation"];
    let f = |x: &serde_json::Value| format!("{:.4}", x.as_f64().unwrap());
    let (n, b) = (&v["nominal"]["joint"], &v["robust"]["joint"]);
    let sentence = format!(
        "raises P(all specs) from {} to {} (95% lower bounds {} and {})",
        f(&n["fraction"]),
        f(&b["fraction"]),
        f(&n["lower"]),
        f(&b["lower"])
    );
    assert!(page.contains(&sentence), "{sentence}");
    assert!(b["fraction"].as_f64().unwrap() > n["fraction"].as_f64().unwrap());
    // The method line quotes the scenario log and the validation size.
    let log = &r["scenarios"];
    let method = format!("Scenario set: {} plants", log["initial"].as_u64().unwrap());
    assert!(page.contains(&method), "{method}");
    assert!(page.contains(&format!(
        "Validation: {} plants of the stream of seed {}",
        v["samples"], v["seed"]
    )));
    for stem in [
        "tune-uncertain-8hz-robust.svg",
        "tune-uncertain-8hz-front.svg",
    ] {
        assert!(page.contains(stem), "{stem}");
    }
}

#[test]
fn a_sharded_validation_merges_to_the_whole_run() {
    use bauv::shard::Shard;
    use bauv::tune::robust::{RobustTuneRequest, merge, tune_robust_shard};
    let req = RobustTuneRequest {
        point: common::spec(8.0, 0.0, 4),
        specs: specs(4.5, 1.05),
        settings: TuneSettings::default(),
        robust: RobustTuning {
            validation_samples: 301,
            max_rounds: 1,
            ..small(4)
        },
    };
    let whole = tune_robust(&req.point, &req.specs, &req.settings, &req.robust).unwrap();
    let shards: Vec<_> = [2, 0, 1]
        .iter()
        .map(|&k| tune_robust_shard(&req, Shard { k, m: 3 }).unwrap())
        .collect();
    let merged = merge(&shards).unwrap();
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    // Not a whole run: a shard missing, a shard twice, a count edited.
    assert!(
        merge(&shards[..2])
            .unwrap_err()
            .to_string()
            .contains("missing")
    );
    let twice = vec![shards[0].clone(), shards[0].clone(), shards[1].clone()];
    assert!(merge(&twice).unwrap_err().to_string().contains("twice"));
    let mut edited = shards.clone();
    edited[1].outcome.validation.robust.joint.of += 1;
    assert!(merge(&edited).is_err());
    let mut other = shards.clone();
    other[2].outcome.robust.q[0] *= 2.0;
    assert!(
        merge(&other)
            .unwrap_err()
            .to_string()
            .contains("other designs")
    );

    // The command line: two shards merged print the bytes of the whole run.
    let dir = tempfile::tempdir().unwrap();
    let args = |extra: &[&str]| {
        let mut a = vec![
            "tune",
            "--settle-s",
            "4.5",
            "--max-bias-deg",
            "1.05",
            "--robust",
            "--uniform",
            "y_v=0.2,n_r=0.2",
            "--scenarios",
            "30",
            "--analysis-samples",
            "50",
            "--rounds",
            "1",
            "--validation-samples",
            "201",
        ];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        common::bauv(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let whole = run(&["--json"]);
    assert_eq!(common::code(&whole), 0, "{}", common::stderr(&whole));
    let files: Vec<String> = (0..2)
        .map(|k| dir.path().join(format!("s{k}.json")).display().to_string())
        .collect();
    for (k, f) in files.iter().enumerate() {
        let o = run(&["--shard", &format!("{k}/2"), "--out", f]);
        assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
        assert!(common::stdout(&o).is_empty());
    }
    let m = common::bauv(&["merge", &files[1], &files[0], "--json"]);
    assert_eq!(common::code(&m), 0, "{}", common::stderr(&m));
    assert_eq!(common::stdout(&m), common::stdout(&whole));
    // --shard needs --robust and --out.
    let o = common::bauv(&[
        "tune",
        "--settle-s",
        "4.5",
        "--shard",
        "0/2",
        "--out",
        &files[0],
    ]);
    assert_eq!(common::code(&o), 2);
}

#[test]
fn a_refused_wave_or_saturation_names_the_one_option_given() {
    // A yaw-moment wave out of range is `--wave-n`'s, not "--wave-y/--wave-n"; a
    // Pierson–Moskowitz moment noise is `--pm-n`'s; the saturation of tune --robust is
    // `--saturation-deg` (`--max-bias-deg` is the spec there).
    for (args, option) in [
        (
            vec!["simulate", "--wave-y", "1@1", "--wave-n", "1e12@1"],
            "`--wave-n`",
        ),
        (
            vec!["robust", "--noise-y", "1@0.1:1", "--pm-n", "1e9@5@1@0.1:1"],
            "`--pm-n`",
        ),
        (
            vec![
                "tune",
                "--settle-s",
                "4",
                "--robust",
                "--saturation-deg",
                "1000",
            ],
            "`--saturation-deg`",
        ),
        (
            vec!["tune", "--settle-s", "4", "--robust", "--wave-n", "1e9@1"],
            "`--wave-n`",
        ),
    ] {
        let o = common::bauv(&args);
        let e = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{args:?}: {e}");
        assert!(e.contains(option) && !e.contains("/--"), "{args:?}: {e}");
    }
}

/// `tune --robust --measure psi`: the nominal tune is `tune_with` the same filter, every
/// sampled vehicle carries the nominal filter, and the validation is `bauv robust --measure
/// psi` on the returned weights.
#[test]
fn a_robust_tuning_with_the_estimator_in_the_loop() {
    let s = TuneSpecs {
        settle_s: Some(6.0),
        min_phase_margin_deg: Some(18.0),
        ..TuneSpecs::default()
    };
    let fb = bauv::feedback::FeedbackSpec::default();
    let r = RobustTuning {
        feedback: Some(fb.clone()),
        ..small(2)
    };
    let point = common::spec(8.0, 0.0, 4);
    let o = tune_robust(&point, &s, &TuneSettings::default(), &r).unwrap();
    let nominal = bauv::tune::tune_with(&point, &s, &TuneSettings::default(), Some(&fb)).unwrap();
    assert_eq!(o.nominal, nominal);
    assert!(o.robust.feedback.is_some() && o.nominal.feedback.is_some());
    let req = RobustRequest {
        design: bauv::DesignSpec {
            weights: o.robust.weights(),
            ..point.clone()
        },
        uncertainty: six(),
        samples: 300,
        seed: 1,
        specs: sample_specs(&s),
        feedback: Some(fb),
        ..RobustRequest::default()
    };
    let summary = bauv::robust::montecarlo::run(&req).unwrap();
    assert_eq!(summary.stable_count, o.validation.robust.stable.count);
    assert_eq!(
        summary.all_specs.unwrap().count,
        o.validation.robust.joint.count
    );
    // Not the full-state validation.
    let state = bauv::robust::montecarlo::run(&RobustRequest {
        feedback: None,
        ..req
    })
    .unwrap();
    assert_ne!(
        state.quantiles.phase_margin_deg,
        summary.quantiles.phase_margin_deg
    );
    let table = bauv::report::text::robust_tune_table(&o);
    assert!(
        table
            .contains("estimator      both designs on the Kalman estimate (current form) from psi")
    );
}

#[test]
fn an_infeasible_robust_tuning_shows_no_nan_on_its_page() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut study: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("studies/robust-tuning.json")).unwrap(),
    )
    .unwrap();
    study["name"] = serde_json::json!("rt-infeasible");
    study["tune"][0]["specs"]["settle_s"] = serde_json::json!(0.5);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.json");
    std::fs::write(&file, study.to_string()).unwrap();
    let out = tmp.path().join("r");
    let o = crate::common::bauv(&[
        "report",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(crate::common::code(&o), 0, "{}", crate::common::stderr(&o));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        !html.contains("NaN") && !html.contains("inf<"),
        "a non-number on the page"
    );
    assert!(
        html.contains("— (infeasible)"),
        "the violation row says why it has no value"
    );
}
