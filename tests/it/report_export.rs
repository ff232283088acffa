//! The export study kind: generated studies of every shape report, redraw to the same bytes,
//! ship C files that compile and pass their check, state the float build's figures as the C
//! float build measures them, and refuse tampered results and misplaced fields by path.

use std::path::Path;
use std::process::Command;

use bauv::kinds::Results;
use bauv::kinds::export::ExportResults;

use crate::common;

/// A generated export study: law, measurement, form, schedule and point from `seed`.
fn generated(seed: u64) -> (String, String) {
    let mut next = common::uniforms(seed);
    let pick = |u: f64, n: usize| ((u * n as f64) as usize).min(n - 1);
    let law = ["optimal", "inverse"][pick(next(), 2)];
    let measure = ["full", "psi", "psi,r"][pick(next(), 3)];
    let form = ["current", "predictor"][pick(next(), 2)];
    let freq = [6.0, 7.5, 8.0, 10.0][pick(next(), 4)];
    let d_cg = [0.0, 0.1, 0.15, -0.1][pick(next(), 4)];
    let n_s = [2, 3, 4][pick(next(), 3)];
    let scheduled = law == "optimal" && next() < 0.6;
    let mut export = serde_json::json!({"freq": freq, "d_cg": d_cg, "n_s": n_s, "law": law});
    if measure != "full" {
        export["feedback"] = serde_json::json!({"measurement": measure, "form": form});
    }
    if scheduled {
        let count = 3 + pick(next(), 4);
        export["schedule"] =
            serde_json::json!({"start": freq - 1.0, "stop": freq + 1.5, "count": count});
        export["verify_points"] = serde_json::json!(2 + pick(next(), 4));
    }
    if law == "optimal" {
        export["setpoint_deg"] = serde_json::json!(5.0 + 20.0 * next());
    } else {
        export["amplitude_deg"] = serde_json::json!(5.0 + 15.0 * next());
    }
    let name = format!("gen-{seed}");
    let study = serde_json::json!({"name": name, "kind": "export", "export": export});
    (name, study.to_string())
}

fn cc(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("cc")
        .current_dir(dir)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .args(args)
        .output()
        .expect("cc runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bin = dir.join(args.last().unwrap());
    let run = Command::new(bin).current_dir(dir).output().unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stdout)
    );
    String::from_utf8_lossy(&run.stdout).into_owned()
}

/// The closed loop's deviation as check.c prints it ("… largest deviation 1.717e-07 rad").
fn printed_loop_deviation(out: &str) -> String {
    let line = out.lines().find(|l| l.contains("closed loop")).expect(out);
    let after = line.split("largest deviation ").nth(1).expect(line);
    after.split(' ').next().unwrap().to_string()
}

/// `x` as C's `%.3e` prints it: "1.717e-07".
fn c_sci(x: f64) -> String {
    let s = format!("{x:.3e}");
    let (m, e) = s.split_once('e').unwrap();
    let e: i32 = e.parse().unwrap();
    format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
}

fn results_of(dir: &Path) -> ExportResults {
    match bauv::report::read_results(dir).unwrap() {
        Results::Export(r) => *r,
        other => panic!("not an export: {}", other.tag()),
    }
}

#[test]
fn generated_export_studies_report_redraw_and_ship_a_controller_that_passes_its_check() {
    let tmp = tempfile::tempdir().unwrap();
    let mut shapes = std::collections::BTreeSet::new();
    for seed in 0..8 {
        let (name, text) = generated(seed);
        let file = tmp.path().join(format!("{name}.json"));
        std::fs::write(&file, &text).unwrap();
        let out = tmp.path().join(&name);
        let o = common::bauv(&[
            "report",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        if common::code(&o) == 1 {
            // A generated schedule the interpolation cannot carry is refused by name.
            let err = common::stderr(&o);
            assert!(
                err.contains("does not stabilize") || err.contains("no "),
                "{text}: {err}"
            );
            continue;
        }
        assert_eq!(common::code(&o), 0, "{text}: {}", common::stderr(&o));
        let r = results_of(&out);
        let c = r.controller().unwrap();
        shapes.insert((c.law.clone(), c.measurement.name(), c.nodes.len() > 1));
        // Redrawn from its results: the same bytes, the C files included.
        let again = tmp.path().join(format!("{name}-again"));
        bauv::report::redraw(&out, Some(&again)).unwrap();
        for f in common::files(&out) {
            assert_eq!(
                std::fs::read(out.join(&f)).unwrap(),
                std::fs::read(again.join(&f)).unwrap(),
                "{name}: {f}"
            );
        }
        // The shipped C passes its check; the float build's closed loop is the one the page
        // states, to the digit check.c prints.
        let double = cc(
            &out,
            &["check.c", "bauv_controller.c", "-lm", "-o", "check"],
        );
        assert!(double.contains("pass:"), "{name}: {double}");
        let float = cc(
            &out,
            &[
                "-DBAUV_REAL=float",
                "check.c",
                "bauv_controller.c",
                "-lm",
                "-o",
                "check32",
            ],
        );
        assert_eq!(
            printed_loop_deviation(&float),
            c_sci(r.float.closed_loop),
            "{name}: {float}"
        );
        // The answer is made of these results.
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        let answer = html
            .split("The answer.")
            .nth(1)
            .unwrap()
            .split("</div>")
            .next()
            .unwrap();
        assert!(
            answer.contains(&format!("n_s = {}", c.n_s)),
            "{name}: {answer}"
        );
        assert!(
            answer.contains(&format!("f = {} Hz", c.design_freq_hz)),
            "{name}: {answer}"
        );
        assert!(answer.contains(if c.law == "inverse" {
            "inverse law"
        } else {
            "optimal law"
        }));
        if let Some(v) = &r.verification {
            assert!(
                answer.contains(&format!("all {} frequencies", v.points.len())),
                "{answer}"
            );
            assert!(
                answer.contains(&format!("{} nodes", c.nodes.len())),
                "{answer}"
            );
        } else {
            assert!(!answer.contains("nodes"), "{answer}");
        }
        let over = [r.step_max_bias_deg, r.noisy_max_bias_deg]
            .iter()
            .filter(|b| **b > 20.0)
            .count();
        assert_eq!(
            answer.contains("outside the model"),
            over > 0 || html.contains("Outside the model")
        );
        if over > 0 {
            assert!(html.contains("beyond the CFD data"), "{name}");
        }
    }
    assert!(
        shapes.len() >= 4,
        "the generated studies cover several shapes: {shapes:?}"
    );
}

#[test]
fn tampered_export_results_are_refused_by_field_path() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/vehicle-controller");
    let text = std::fs::read_to_string(committed.join("results.json")).unwrap();
    let base: serde_json::Value = serde_json::from_str(&text).unwrap();
    let controller = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = base.clone();
        let mut c: serde_json::Value =
            serde_json::from_str(v["controller_json"].as_str().unwrap()).unwrap();
        f(&mut c);
        v["controller_json"] = serde_json::Value::String(c.to_string());
        v
    };
    let mut cases: Vec<(serde_json::Value, &str)> = vec![
        (
            controller(&|c| c["nodes"][0]["gain"] = serde_json::json!([1.0])),
            "controller_json.nodes[0].gain",
        ),
        (
            controller(&|c| c["extra"] = serde_json::json!(1)),
            "controller_json",
        ),
        (
            controller(&|c| c["preview"] = serde_json::json!(2)),
            "controller_json.preview",
        ),
        (
            controller(&|c| c["nodes"][1]["freq_hz"] = serde_json::json!(1.0)),
            "controller_json.nodes[1].freq_hz",
        ),
        (
            controller(&|c| c["outputs"] = serde_json::json!(["v_mps"])),
            "controller_json.outputs",
        ),
        (
            controller(&|c| c["design_freq_hz"] = serde_json::json!(50.0)),
            "controller_json.design_freq_hz",
        ),
    ];
    cases.extend([
        (
            controller(&|c| c["generator"] = serde_json::json!("bauv */\n#error injected\n/*")),
            "controller_json.generator",
        ),
        (
            controller(&|c| c["format_version"] = serde_json::json!("2")),
            "controller_json.format_version",
        ),
        (
            controller(&|c| c["nodes"][0]["gain"][0] = serde_json::json!(0.3)),
            "does not choose the biases",
        ),
        (
            controller(&|c| c["design_model"]["d"][0] = serde_json::json!(5.0)),
            "double",
        ),
        (
            controller(&|c| c["n_s"] = serde_json::json!(0)),
            "controller_json.n_s",
        ),
        (
            controller(&|c| c["nodes"][0]["sample_period_s"] = serde_json::json!(123.0)),
            "controller_json.nodes[0].sample_period_s",
        ),
        (
            controller(&|c| c["q"][0] = serde_json::json!(-1.0)),
            "controller_json.q[0]",
        ),
        (
            controller(&|c| {
                c["nodes"][2]
                    .as_object_mut()
                    .unwrap()
                    .remove("estimator")
                    .map(|_| ())
                    .unwrap()
            }),
            "controller_json.nodes[2].estimator",
        ),
        (
            controller(&|c| c["nodes"][0]["gain_error_bound"] = serde_json::json!(-1.0)),
            "controller_json.nodes[0].gain_error_bound",
        ),
    ]);
    let mut v = base.clone();
    v["controller_json"] =
        serde_json::Value::String(format!("{} x", base["controller_json"].as_str().unwrap()));
    cases.push((v, "controller_json"));
    let mut v = base.clone();
    v["vectors_csv"] = serde_json::Value::String("run,k\nstep,0\n".into());
    cases.push((v, "vectors_csv"));
    let mut v = base.clone();
    let csv = base["vectors_csv"]
        .as_str()
        .unwrap()
        .replacen("step,1,", "stepx,1,", 1);
    v["vectors_csv"] = serde_json::Value::String(csv);
    cases.push((v, "vectors_csv: line 3: run"));
    let mut v = base.clone();
    v["verification"]["worst_between"] = serde_json::json!(10_000);
    cases.push((v, "verification.points"));
    let mut v = base.clone();
    v["verification"]["points"][3]["spectral_radius"] = serde_json::json!(1.5);
    cases.push((v, "verification.points[3]"));
    let mut v = base.clone();
    v["float"]["closed_loop"] = serde_json::json!(-1.0);
    cases.push((v, "float"));
    let tmp = tempfile::tempdir().unwrap();
    for (i, (v, path)) in cases.iter().enumerate() {
        let dir = tmp.path().join(format!("t{i}"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("results.json"), v.to_string()).unwrap();
        let o = common::bauv(&[
            "redraw",
            dir.to_str().unwrap(),
            "--out",
            tmp.path().join(format!("o{i}")).to_str().unwrap(),
        ]);
        let err = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{path}: {err}");
        assert!(err.contains(path), "{path}: {err}");
        assert!(
            !tmp.path().join(format!("o{i}")).exists(),
            "{path}: nothing written"
        );
    }
}

#[test]
fn misplaced_export_fields_are_refused_with_their_path() {
    for (export, path) in [
        (
            r#"{"freq": 8, "d_cg": 0, "law": "inverse", "schedule": {"start": 6, "stop": 10, "count": 3}}"#,
            "export.schedule",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "law": "inverse", "setpoint_deg": 10}"#,
            "export.setpoint_deg",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "amplitude_deg": 10}"#,
            "export.amplitude_deg",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "verify_points": 3}"#,
            "export.verify_points",
        ),
        (
            r#"{"freq": 12, "d_cg": 0, "schedule": {"start": 6, "stop": 10, "count": 3}}"#,
            "export.freq",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "schedule": {"start": 6, "stop": 10, "count": 99}}"#,
            "export.schedule",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "setpoint_deg": 1e308}"#,
            "export.setpoint_deg",
        ),
        (
            r#"{"freq": 8, "d_cg": 0, "runs": {"duration_s": 1e9}}"#,
            "export.runs.duration_s",
        ),
        (r#"{"freq": 8, "d_cg": 0, "n_s": 0}"#, "export.n_s"),
        (r#"{"freq": 8, "d_cg": 0, "colour": "red"}"#, "export"),
    ] {
        let text = format!(r#"{{"name": "x", "kind": "export", "export": {export}}}"#);
        let err = common::parse_err(&text);
        assert!(err.contains(path), "{export}: {err}");
    }
}
