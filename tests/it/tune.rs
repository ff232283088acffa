//! Constrained tuning of the LQR weights: specs the paper's weights break are met, the
//! returned weights reproduce the returned gain through the DARE, infeasible specs are
//! reported with nearest achievable values that are themselves achievable.

use crate::common;
use bauv::discretize::OperatingPoint;

use bauv::control::lqr::{self, LqrController, LqrWeights};
use bauv::sim::HybridPlant;
use bauv::sim::step::StepSpec;
use bauv::tune::{TuneSettings, TuneSpecs, TuneStatus, step_response, tune};
use bauv::{DesignSpec, FinData, discretize};

fn specs(settle: f64, bias: f64) -> TuneSpecs {
    TuneSpecs {
        settle_s: Some(settle),
        max_bias_deg: Some(bias),
        ..TuneSpecs::default()
    }
}

fn run(d_cg: f64, specs: &TuneSpecs) -> bauv::tune::TuneOutcome {
    run_at(8.0, d_cg, specs, &TuneSettings::default())
}

fn run_at(
    freq: f64,
    d_cg: f64,
    specs: &TuneSpecs,
    settings: &TuneSettings,
) -> bauv::tune::TuneOutcome {
    tune(&common::spec(freq, d_cg, 4), specs, settings).unwrap()
}

#[test]
fn specs_the_paper_weights_break_are_met_between_the_samples() {
    let s = specs(4.0, 1.2);
    let plant = common::plant();
    let fins = FinData::default();
    let discrete = discretize(
        &plant,
        &fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap();
    let hybrid = HybridPlant::new(
        &plant,
        &fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        20,
    )
    .unwrap();
    let paper = lqr::design(&discrete, &LqrWeights::default()).unwrap();
    let (before, _) = step_response(&hybrid, &paper, &s.step(&TuneSettings::default())).unwrap();
    assert!(before.settling_time.unwrap() > 4.9 && before.max_abs_bias_deg > 1.4);

    let out = run(0.0, &s);
    assert_eq!(out.status, TuneStatus::Met, "{}", out.diagnosis());
    let (settle, bias) = (out.specs.settle_s.unwrap(), out.specs.max_bias_deg.unwrap());
    assert!(settle.met && bias.met);
    assert!(settle.achieved.unwrap() <= 4.0 && bias.achieved.unwrap() <= 1.2);

    // The returned weights give the returned gain through the DARE.
    let design = lqr::design(&discrete, &out.weights()).unwrap();
    let gain = out.gain.unwrap();
    for (i, (&k, &back)) in gain.iter().zip(design.gain.iter()).enumerate() {
        assert!(
            (back - k).abs() <= 1e-8 * k.abs().max(1.0),
            "K[{i}]: {back} vs {k}"
        );
    }
    assert!(design.riccati_residual < 1e-10);

    // An independent check on a finer intersample grid than the tuner used.
    let fine = HybridPlant::new(
        &plant,
        &fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        64,
    )
    .unwrap();
    let step = StepSpec {
        points_per_period: 64,
        ..StepSpec::default()
    };
    let (m, _) = step
        .run(&fine, &mut LqrController::new(&design, step.setpoint()))
        .unwrap();
    assert!(m.settling_time.unwrap() <= 4.0, "{:?}", m.settling_time);
    assert!(m.max_abs_bias_deg <= 1.2);
}

#[test]
fn infeasible_specs_name_the_binding_spec_and_its_nearest_achievable_value() {
    let out = run(0.0, &specs(2.0, 1.2));
    assert_eq!(out.status, TuneStatus::Infeasible);
    let find = |name: &str| {
        out.binding
            .iter()
            .find(|b| b.spec == name)
            .and_then(|b| b.nearest_achievable)
            .unwrap_or_else(|| panic!("{name} not binding: {:?}", out.binding))
    };
    let fastest = find("settle_s");
    let smallest_bias = find("max_bias_deg");
    assert!(fastest > 2.0 && fastest < 4.0, "{fastest}");
    assert!(smallest_bias > 1.2, "{smallest_bias}");
    let text = out.diagnosis();
    assert!(
        text.starts_with("infeasible") && text.contains("settle_s"),
        "{text}"
    );

    // The nearest values are achievable: relaxing to them makes the specs feasible.
    for relaxed in [
        specs(fastest + 1e-3, 1.2),
        specs(2.0, smallest_bias * 1.001),
    ] {
        let again = run(0.0, &relaxed);
        assert_ne!(again.status, TuneStatus::Infeasible, "{relaxed:?}");
    }
}

#[test]
fn the_drift_of_aft_fins_forces_a_wrong_way_swing() {
    // With d_cg = 0.15 m the zero-bias fin forcing turns the vehicle the wrong way before the
    // first bias acts: no sequence keeps the swing under 1°.
    let out = run(
        0.15,
        &TuneSpecs {
            settle_s: Some(5.0),
            max_undershoot_deg: Some(1.0),
            ..TuneSpecs::default()
        },
    );
    assert_eq!(out.status, TuneStatus::Infeasible);
    let b = out
        .binding
        .iter()
        .find(|b| b.spec == "max_undershoot_deg")
        .unwrap();
    let nearest = b.nearest_achievable.unwrap();
    // At least the swing at the first sample with β₀ = 0 (−1.46° for this point).
    assert!(nearest > 1.46 && nearest < 2.0, "{nearest}");
}

#[test]
fn bad_specs_are_errors_naming_the_field() {
    let e = tune(
        &DesignSpec::default(),
        &TuneSpecs {
            pole_radius: Some(1.5),
            ..TuneSpecs::default()
        },
        &TuneSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("pole_radius"), "{e}");
}

fn bauv(args: &[&str]) -> std::process::Output {
    common::bauv(args)
}

#[test]
fn cli_prints_the_documented_json_and_fails_on_infeasible_specs() {
    let out = bauv(&[
        "tune",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--settle-s",
        "4",
        "--max-bias-deg",
        "1.2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["q"].as_array().unwrap().len(), 4);
    assert!(v["mu"].as_f64().unwrap() > 0.0);
    assert_eq!(v["gain"].as_array().unwrap().len(), 4);
    assert_eq!(v["closed_loop_poles"].as_array().unwrap().len(), 4);
    for spec in ["settle_s", "max_bias_deg"] {
        let s = &v["specs"][spec];
        assert!(
            s["required"].is_number() && s["achieved"].is_number(),
            "{s}"
        );
        assert_eq!(s["met"], true);
    }

    let out = bauv(&["tune", "--settle-s", "2", "--max-bias-deg", "1.2"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("infeasible") && err.contains("max_bias_deg"),
        "{err}"
    );

    let out = bauv(&["tune", "--pole-radius", "1.5"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--pole-radius") && err.contains("1.5"),
        "{err}"
    );

    let out = bauv(&["tune"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("at least one"));
}

#[test]
fn study_tune_entries_are_validated_with_their_path() {
    let text = r#"{ "name": "t", "kind": "paper",
        "cases": [ { "name": "a", "controller": "optimal", "freq": 8, "d_cg": 0 } ],
        "tune": [ { "name": "x", "freq": 8, "d_cg": 0, "specs": { "max_bias_deg": -1 } } ] }"#;
    let e = bauv::study::Study::parse(text, std::path::Path::new("s.json")).unwrap_err();
    let line = e.to_string();
    assert!(
        line.contains("tune[0].specs.max_bias_deg") && line.contains("-1"),
        "{line}"
    );

    let text = r#"{ "name": "t", "kind": "paper",
        "cases": [ { "name": "a", "controller": "optimal", "freq": 8, "d_cg": 0 } ],
        "tune": [ { "name": "x", "freq": 8, "d_cg": 0, "specs": { "max_bias": 1 } } ] }"#;
    let e = bauv::study::Study::parse(text, std::path::Path::new("s.json")).unwrap_err();
    assert!(e.to_string().contains("max_bias"), "{e}");
}

#[test]
fn a_point_without_any_stabilizing_lqr_is_a_status() {
    // 6 Hz, d_cg = d₁ = 0.4179345607096842 m (tests/data/dare_walk_d1.json): a zero sits on
    // z = 1 (within 3e-16) and cancels the integral action, so the integrator is not
    // reachable and no weights give a stabilizing gain. (At 0.41793456, 7e-10 from d₁, the
    // zero is 1 + 4.3e-10 and the return-difference route certifies a gain with spectral
    // radius 1 − 4.3e-10; at 0.4178 the zero is 1.00008.)
    let out = run_at(
        6.0,
        0.4179345607096842,
        &specs(4.0, 1.5),
        &TuneSettings::default(),
    );
    assert_eq!(out.status, TuneStatus::NoStabilizingDesign);
    assert!(out.gain.is_none() && out.reason.is_some());
    assert!(
        out.diagnosis().contains("no stabilizing"),
        "{}",
        out.diagnosis()
    );
    assert!(out.specs.entries().iter().all(|(_, s)| !s.met));
}

#[test]
fn a_steady_state_outside_the_band_is_never_met_however_late_the_settling_spec() {
    // 6 Hz, d_cg = 0.15 m: with the transient gone the heading still swings 0.43° from the
    // set point between samples, beyond the ±0.3° band. A heading that happens to lie in the
    // band near the end of the horizon (a slow transient offsetting that swing) is not
    // settled, so a settling spec just short of the horizon is not met either.
    for duration in [30.0, 40.0] {
        let settings = TuneSettings {
            duration,
            ..TuneSettings::default()
        };
        let specs = TuneSpecs {
            settle_s: Some(29.97),
            ..TuneSpecs::default()
        };
        let out = run_at(6.0, 0.15, &specs, &settings);
        assert_eq!(out.status, TuneStatus::Infeasible, "{}", out.diagnosis());
        let settle = out.specs.settle_s.unwrap();
        assert!(!settle.met && settle.achieved.is_none(), "{settle:?}");
        let b = &out.binding[0];
        let st = b.steady_state.unwrap();
        let deviation = st.deviation_deg.unwrap();
        assert_eq!(b.spec, "settle_s");
        assert!((st.band_deg - 0.3).abs() < 1e-12);
        assert!((deviation - 0.432).abs() < 1e-3, "{deviation}");
        let response = out.response.unwrap();
        assert!(!response.settled && response.settling_time.is_none());
        assert_eq!(response.steady_state_deviation_deg, Some(deviation));
    }

    let out = bauv(&[
        "tune",
        "--freq",
        "6",
        "--dcg",
        "0.15",
        "--settle-s",
        "29.97",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    let row = text.lines().find(|l| l.starts_with("settle_s")).unwrap();
    assert!(row.contains("never") && row.ends_with("no"), "{row}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot settle") && err.contains("0.4319°") && err.contains("±0.3000°"),
        "{err}"
    );
}

#[test]
fn a_late_settling_spec_is_met_with_an_honest_settling_time() {
    // 8 Hz, d_cg = 0: over a 30 s horizon a heading only counts as settled if it entered the
    // band by 25 s (the ripple window before the end); a 29.97 s spec is met by the paper's
    // weights, whose step settles at 4.96 s, and the met settling time is honest.
    let out = run(
        0.0,
        &TuneSpecs {
            settle_s: Some(29.97),
            ..TuneSpecs::default()
        },
    );
    assert_eq!(out.status, TuneStatus::Met, "{}", out.diagnosis());
    let achieved = out.specs.settle_s.unwrap().achieved.unwrap();
    assert!(achieved <= 25.0, "{achieved}");
    assert!(out.response.unwrap().settled);
}

#[test]
fn margin_specs_are_met_on_the_returned_design() {
    use bauv::control::lqr::augment;
    use bauv::margins::{LoopTransfer, margins};
    // The paper's weights give 18.58° and α = 0.268 at 8 Hz, d_cg = 0; asked for 30° and
    // α ≥ 0.4 with the step specs, the tuner returns weights that meet all four.
    let o = common::bauv(&[
        "tune",
        "--settle-s",
        "4",
        "--max-bias-deg",
        "1.2",
        "--min-phase-margin-deg",
        "30",
        "--min-disk-margin",
        "0.4",
        "--json",
    ]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&common::stdout(&o)).unwrap();
    assert_eq!(j["status"], "met");
    let pm = &j["specs"]["min_phase_margin_deg"];
    let dm = &j["specs"]["min_disk_margin"];
    assert_eq!(
        (pm["required"].as_f64(), pm["met"].as_bool()),
        (Some(30.0), Some(true))
    );
    assert_eq!(
        (dm["required"].as_f64(), dm["met"].as_bool()),
        (Some(0.4), Some(true))
    );
    // Independently: the loop of the returned gain on the exact model.
    let k: Vec<f64> = j["gain"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let model = common::model(8.0, 0.0, 4);
    let (a, b) = augment(&model);
    let gain = nalgebra::RowVector4::from_row_slice(&k);
    let m = margins(&LoopTransfer::state_feedback(&a, &b, &gain, model.period).unwrap());
    assert!(m.closed_loop_stable);
    let (p, alpha) = (m.phase_margin_deg.unwrap(), m.disk_margin);
    assert!(p >= 30.0 && alpha >= 0.4, "{p}, {alpha}");
    assert!((p - pm["achieved"].as_f64().unwrap()).abs() < 1e-9);
    assert!((alpha - dm["achieved"].as_f64().unwrap()).abs() < 1e-9);
    assert!((j["margins"]["phase_margin_deg"].as_f64().unwrap() - p).abs() < 1e-9);
    for spec in ["settle_s", "max_bias_deg"] {
        assert_eq!(j["specs"][spec]["met"], true, "{spec}");
    }

    // A margin no weights reach is reported as not met, with the bound's direction.
    let o = common::bauv(&["tune", "--min-phase-margin-deg", "89"]);
    assert_eq!(common::code(&o), 1, "{}", common::stderr(&o));
    let e = common::stderr(&o);
    assert!(
        e.contains("min_phase_margin_deg reaches") && e.contains("required ≥ 89"),
        "{e}"
    );

    // Out of range: one line naming the option, exit 2.
    let o = common::bauv(&["tune", "--min-disk-margin", "2.5"]);
    assert_eq!(common::code(&o), 2);
    assert!(
        common::stderr(&o).contains("--min-disk-margin"),
        "{}",
        common::stderr(&o)
    );
}

fn met(o: &bauv::tune::TuneOutcome) -> bool {
    o.status == TuneStatus::Met
}

#[test]
fn the_issue_reproducers_are_met_or_beat_the_random_search() {
    let a = run(0.0, &specs(3.1, 1.25));
    assert!(met(&a), "{}", a.diagnosis());
    let (s, b) = (
        a.specs.settle_s.unwrap().achieved.unwrap(),
        a.specs.max_bias_deg.unwrap().achieved.unwrap(),
    );
    assert!(s <= 3.1 && b <= 1.25, "{s} {b}");
    // A looser spec than one met is met.
    let looser = run(0.0, &specs(3.3, 1.2));
    assert!(met(&looser), "{}", looser.diagnosis());
    // A random search finds 2.769 s with 1.719°: the spec is met.
    let c = run(0.0, &specs(2.8, 1.75));
    assert!(met(&c), "{}", c.diagnosis());
    // A 200 000-point random search found 3.06 s / 1.23°: normalized violation
    // max(0.06/3, 0.03/1.2) = 0.025; tune does at least as well.
    let d = run(0.0, &specs(3.0, 1.2));
    assert!(met(&d) || d.worst_violation <= 0.025, "{}", d.diagnosis());
    if !met(&d) {
        assert_eq!(d.status, TuneStatus::NotMet);
        // The unmet report: each spec's distance and the LP's nearest achievable values.
        let settle = d.specs.settle_s.unwrap();
        assert!((settle.violation - (settle.achieved.unwrap() - 3.0) / 3.0).abs() < 1e-12);
        let names: Vec<&str> = d
            .nearest_achievable
            .iter()
            .map(|b| b.spec.as_str())
            .collect();
        assert_eq!(names, ["settle_s", "max_bias_deg"]);
        let lp_settle = d.nearest_achievable[0].nearest_achievable.unwrap();
        assert!((lp_settle - 2.675).abs() < 1e-3, "{lp_settle}");
        assert!(
            d.diagnosis().contains("nearest achievable"),
            "{}",
            d.diagnosis()
        );
    }
    // Deterministic: the same input gives the same outcome.
    assert_eq!(run(0.0, &specs(3.1, 1.25)), a);
}

#[test]
fn a_spec_met_at_its_bound_counts_as_met_and_looser_specs_stay_met() {
    // Ask for exactly what a met run achieved: it is met again, at its bound or better.
    let a = run(0.0, &specs(3.5, 1.2));
    assert!(met(&a), "{}", a.diagnosis());
    let s = a.specs.settle_s.unwrap().achieved.unwrap();
    let b = a.specs.max_bias_deg.unwrap().achieved.unwrap();
    let again = run(0.0, &specs(s, b));
    assert!(met(&again), "{}", again.diagnosis());
    assert!(again.worst_violation <= bauv::tune::MET_TOLERANCE);
}

#[test]
fn verdicts_are_monotone_over_a_grid_of_spec_pairs() {
    // If (s, b) is met, every looser pair of the grid is met.
    let settles = [2.9, 3.2, 3.6];
    let biases = [1.15, 1.3, 1.6];
    let mut verdict = Vec::new();
    for &s in &settles {
        for &b in &biases {
            verdict.push(((s, b), met(&run(0.0, &specs(s, b)))));
        }
    }
    for &((s, b), m) in &verdict {
        if !m {
            continue;
        }
        for &((s2, b2), m2) in &verdict {
            if s2 >= s && b2 >= b {
                assert!(
                    m2,
                    "({s}, {b}) met but looser ({s2}, {b2}) not: {verdict:?}"
                );
            }
        }
    }
    assert!(
        verdict.iter().any(|v| v.1) && verdict.iter().any(|v| !v.1),
        "{verdict:?}"
    );
}

#[test]
fn a_random_search_with_the_same_evaluations_does_no_better() {
    let point = common::spec(8.0, 0.0, 4);
    let settings = TuneSettings::default();
    for s in [specs(3.0, 1.2), specs(4.0, 1.2)] {
        let t = tune(&point, &s, &settings).unwrap();
        assert!(t.evaluations > 2000, "{}", t.evaluations);
        for seed in [1, 2, 3] {
            let r = bauv::tune::random_search(&point, &s, &settings, t.evaluations, seed).unwrap();
            assert_eq!(r.evaluations, t.evaluations);
            assert!(
                t.worst_violation <= r.worst_violation,
                "{s:?} seed {seed}: tune {} vs random {}",
                t.worst_violation,
                r.worst_violation
            );
        }
    }
}

#[test]
fn the_full_family_is_never_worse_and_says_which_family_met() {
    let settings = TuneSettings {
        family: bauv::tune::Family::Full,
        ..TuneSettings::default()
    };
    let diagonal = run(0.0, &specs(3.0, 1.2));
    let full = run_at(8.0, 0.0, &specs(3.0, 1.2), &settings);
    assert!(full.worst_violation <= diagonal.worst_violation + 1e-12);
    match full.family {
        bauv::tune::Family::Full => {
            let q = full.q_matrix.unwrap();
            for (i, row) in q.iter().enumerate() {
                assert_eq!(row[i], full.q[i]);
                for (j, v) in row.iter().enumerate() {
                    assert_eq!(*v, q[j][i]);
                }
            }
        }
        bauv::tune::Family::Diagonal => assert!(full.q_matrix.is_none()),
    }
    println!(
        "diagonal {:.5}, full {:.5} ({:?})",
        diagonal.worst_violation, full.worst_violation, full.family
    );
}

#[test]
fn an_unmet_margin_spec_returns_the_best_design_evaluated() {
    // Asked for 40° of phase margin with the step specs (not reachable), the tuner's
    // best-found design must do at least as well as its own 35° design judged on the 40°
    // specs (it used to return 0.297 and 0.316: a design settling in 5.84 s).
    let settings = TuneSettings::default();
    for d_cg in [0.0, 0.1] {
        let point = common::spec(8.0, d_cg, 4);
        let with = |pm: f64| TuneSpecs {
            min_phase_margin_deg: Some(pm),
            ..specs(4.5, 1.05)
        };
        let loose = tune(&point, &with(35.0), &settings).unwrap();
        let strict = tune(&point, &with(40.0), &settings).unwrap();
        assert_eq!(strict.status, TuneStatus::NotMet, "{}", strict.diagnosis());
        let again = bauv::tune::evaluate(&point, &with(40.0), &settings, &loose.weights()).unwrap();
        assert!(
            strict.worst_violation <= again.worst_violation + 1e-12,
            "d_cg {d_cg}: returned {} but the 35° design scores {}",
            strict.worst_violation,
            again.worst_violation
        );
        assert!(strict.worst_violation < 0.11, "{}", strict.worst_violation);
        // `evaluate` judges exactly as `tune` does: the returned design scores its own value.
        let same = bauv::tune::evaluate(&point, &with(40.0), &settings, &strict.weights()).unwrap();
        assert_eq!(same.worst_violation, strict.worst_violation);
        assert_eq!(same.specs, strict.specs);
    }
}

#[test]
fn inverse_lqr_recovers_the_weights_of_an_lqr_gain() {
    let model = bauv::vehicle::Vehicle::default().model().unwrap();
    let fins = FinData::default();
    let d = discretize(
        &model,
        &fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap();
    let w = LqrWeights {
        q: [3.0, 700.0, 90.0, 40.0],
        mu: 1.0,
    };
    let k = lqr::design(&d, &w).unwrap().gain;
    let back = bauv::tune::inverse_lqr(&d, &k).unwrap();
    let k2 = lqr::design(&d, &back).unwrap().gain;
    assert!((k2 - k).norm() < 1e-6 * k.norm(), "{k} vs {k2}");
}

/// The Stein solutions the inverse LQR is written with, symmetrized as it uses them.
#[test]
#[allow(non_snake_case)]
fn stein_solution_satisfies_its_equation() {
    use nalgebra::{Matrix4, Vector4};
    let Ac = Matrix4::new(
        0.5, 0.1, 0.0, 0.2, -0.1, 0.3, 0.05, 0.0, 0.0, 0.2, 0.9, 0.1, 0.1, 0.0, -0.2, 0.4,
    );
    let W = Matrix4::from_diagonal(&Vector4::new(1.0, 2.0, 3.0, 4.0));
    let P = bauv::riccati::solve_stein(&Ac, &W).unwrap();
    assert!((Ac.transpose() * P * Ac + W - P).norm() < 1e-12);
    let P = (P + P.transpose()) * 0.5;
    assert!((Ac.transpose() * P * Ac + W - P).norm() < 1e-12);
}

#[test]
fn the_first_points_are_the_known_ones() {
    let p = bauv::tune::sobol(8, 3);
    let axis = |d: usize| p.iter().map(|x| x[d]).collect::<Vec<f64>>();
    // Those of scipy.stats.qmc.Sobol(d, scramble=False).
    assert_eq!(axis(0), [0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125]);
    assert_eq!(axis(1), [0.0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625]);
}

#[test]
fn every_block_of_a_power_of_two_fills_each_axis_evenly() {
    let p = bauv::tune::sobol(1024, 10);
    for d in 0..10 {
        let mut bins = [0usize; 64];
        for x in &p {
            bins[(x[d] * 64.0) as usize] += 1;
        }
        assert!(bins.iter().all(|&b| b == 16), "dimension {d}: {bins:?}");
    }
    // Pairs of axes too, on a coarser grid.
    for (a, b) in [(0, 1), (1, 2), (2, 3), (0, 3)] {
        let mut bins = [0usize; 16];
        for x in &p {
            bins[(x[a] * 4.0) as usize * 4 + (x[b] * 4.0) as usize] += 1;
        }
        assert!(bins.iter().all(|&c| c == 64), "axes {a}, {b}: {bins:?}");
    }
}
