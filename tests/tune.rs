//! Constrained tuning of the LQR weights: specs the paper's weights break are met, the
//! returned weights reproduce the returned gain through the DARE, infeasible specs are
//! reported with nearest achievable values that are themselves achievable.

mod common;

use std::process::Command;

use bauv::control::lqr::{self, LqrController, LqrWeights};
use bauv::metrics::StepMetrics;
use bauv::sim::HybridPlant;
use bauv::tune::{TuneSettings, TuneSpecs, TuneStatus, judge, tune};
use bauv::{FinData, discretize};

fn specs(settle: f64, bias: f64) -> TuneSpecs {
    TuneSpecs {
        settle_s: Some(settle),
        max_bias_deg: Some(bias),
        ..TuneSpecs::default()
    }
}

fn run(d_cg: f64, specs: &TuneSpecs) -> bauv::tune::TuneOutcome {
    tune(
        &common::plant(),
        &FinData::default(),
        8.0,
        d_cg,
        4,
        specs,
        &TuneSettings::default(),
        &LqrWeights::default(),
    )
    .unwrap()
}

#[test]
fn specs_the_paper_weights_break_are_met_between_the_samples() {
    let s = specs(4.0, 1.2);
    let plant = common::plant();
    let fins = FinData::default();
    let discrete = discretize(&plant, &fins, 8.0, 4, 0.0).unwrap();
    let hybrid = HybridPlant::new(&plant, &fins, 8.0, 4, 0.0, 20).unwrap();
    let paper = lqr::design(&discrete, &LqrWeights::default()).unwrap();
    let before = judge(&hybrid, &paper, &s, &TuneSettings::default()).unwrap();
    assert!(before.settle_s.unwrap() > 4.9 && before.max_bias_deg > 1.4);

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
    let fine = HybridPlant::new(&plant, &fins, 8.0, 4, 0.0, 64).unwrap();
    let setpoint = 15f64.to_radians();
    let resp = fine
        .simulate(&mut LqrController::new(&design, setpoint), 30.0)
        .unwrap();
    let m = StepMetrics::measure(&resp, setpoint, 0.02, 5.0);
    assert!(m.settling_time.unwrap() <= 4.0, "{:?}", m.settling_time);
    assert!(m.max_abs_bias.to_degrees() <= 1.2);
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
        &common::plant(),
        &FinData::default(),
        8.0,
        0.0,
        4,
        &TuneSpecs {
            pole_radius: Some(1.5),
            ..TuneSpecs::default()
        },
        &TuneSettings::default(),
        &LqrWeights::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("pole_radius"), "{e}");
}

fn bauv(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bauv"))
        .args(args)
        .output()
        .unwrap()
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
    // 6 Hz, d_cg = 0.41793456 m: a zero sits on z = 1 (within 5e-10) and cancels the
    // integral action, so no gain can be certified. (At 0.4178 the zero is 1.00008 and a
    // stabilizing gain exists, with spectral radius 1/1.00008.)
    let out = tune(
        &common::plant(),
        &FinData::default(),
        6.0,
        0.41793456,
        4,
        &specs(4.0, 1.5),
        &TuneSettings::default(),
        &LqrWeights::default(),
    )
    .unwrap();
    assert_eq!(out.status, TuneStatus::NoStabilizingDesign);
    assert!(out.gain.is_none() && out.reason.is_some());
    assert!(
        out.diagnosis().contains("no stabilizing"),
        "{}",
        out.diagnosis()
    );
    assert!(out.specs.entries().iter().all(|(_, s)| !s.met));
}
