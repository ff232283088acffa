//! The `bauv` command line: JSON shape, CSV output, help, and bad input.

use crate::common;

use crate::common::bauv;
use std::process::Command;

#[test]
fn analyze_json_has_the_documented_fields() {
    let out = bauv(&[
        "analyze", "--freq", "6", "--dcg", "0.15", "--ns", "4", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((j["sample_period_s"].as_f64().unwrap() - 2.0 / 3.0).abs() < 1e-15);
    assert_eq!(j["discrete"]["a"].as_array().unwrap().len(), 3);
    assert_eq!(j["discrete"]["a"][0].as_array().unwrap().len(), 3);
    assert_eq!(j["discrete"]["b"].as_array().unwrap().len(), 3);
    assert_eq!(j["discrete"]["d"].as_array().unwrap().len(), 3);
    assert_eq!(j["format_version"], serde_json::json!("2"));
    assert_eq!(j["c"], serde_json::json!([0.0, 0.0, 1.0]));
    assert_eq!(j["output_feedthrough"], serde_json::json!(0.0));
    assert_eq!(
        j["coefficient_order"],
        serde_json::json!("descending powers of z")
    );
    // Descending: the monic denominator leads with z³.
    assert_eq!(j["denominator"][0], serde_json::json!(1.0));
    let zeros: Vec<f64> = j["zeros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| z["re"].as_f64().unwrap())
        .collect();
    assert!(
        (zeros[0] - 1.7138).abs() < 1e-4 && (zeros[1] + 0.7058).abs() < 1e-4,
        "{zeros:?}"
    );
    assert!(j["zeros"][0]["im"].is_number());
    assert_eq!(j["poles"].as_array().unwrap().len(), 3);
    assert_eq!(j["nonminimum_phase"], serde_json::json!(true));
    assert_eq!(
        j["lqr"]["q"],
        serde_json::json!([1000.0, 1000.0, 1000.0, 1000.0])
    );
    assert_eq!(j["lqr"]["mu"], serde_json::json!(1.5));
    assert_eq!(j["lqr"]["gain"].as_array().unwrap().len(), 4);
    assert_eq!(j["lqr"]["closed_loop_poles"].as_array().unwrap().len(), 4);
    assert!(j["lqr"]["riccati_residual"].as_f64().unwrap() < 1e-12);
    assert!((j["inverse"]["removed_zeros"][0]["re"].as_f64().unwrap() - 1.7138).abs() < 1e-4);
    assert_eq!(j["inverse"]["c_a"].as_array().unwrap().len(), 3);
}

#[test]
fn analyze_weights_are_used() {
    let out = bauv(&["analyze", "--q", "1,2,3,4", "--mu", "0.5", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["lqr"]["q"], serde_json::json!([1.0, 2.0, 3.0, 4.0]));
    assert_eq!(j["lqr"]["mu"], serde_json::json!(0.5));
    let default = bauv(&["analyze", "--json"]);
    let d: serde_json::Value = serde_json::from_slice(&default.stdout).unwrap();
    assert_ne!(j["lqr"]["gain"], d["lqr"]["gain"]);
}

#[test]
fn analyze_table_is_readable() {
    let out = bauv(&["analyze", "--freq", "6"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("-1.681320") && text.contains("nonminimum phase"),
        "{text}"
    );
    assert!(
        text.contains("K = [0.284009, -0.384639, -0.395810, 0.099261]"),
        "{text}"
    );
}

#[test]
fn bad_input_gives_one_clear_line_and_nonzero_exit() {
    let cases: &[(&[&str], &str)] = &[
        (&["analyze", "--ns", "0"], "'0'"),
        (&["analyze", "--freq", "-1"], "'-1'"),
        (&["analyze", "--freq", "nan"], "'nan'"),
        (&["analyze", "--freq", "inf"], "'inf'"),
        (&["analyze", "--dcg", "abc"], "'abc'"),
        (&["analyze", "--ns", "2.5"], "'2.5'"),
        (&["analyze", "--q", "1,2,3"], "'1,2,3'"),
        (&["analyze", "--mu", "0"], "'0'"),
        (&["analyze", "--bogus"], "'--bogus'"),
        (&["simulate", "--controller", "fuzzy"], "'fuzzy'"),
        (&["simulate", "--duration", "-3"], "'-3'"),
        (&["frobnicate"], "'frobnicate'"),
    ];
    for (args, needle) in cases {
        let out = bauv(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(needle) && err.starts_with("error:"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"));
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn simulate_writes_csv_with_header_and_fine_resolution() {
    let out = bauv(&[
        "simulate",
        "--controller",
        "optimal",
        "--freq",
        "8",
        "--duration",
        "5",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps"
    );
    // 5 s at 8 Hz, 50 points per fin period, plus the end point.
    assert_eq!(lines.count(), 5 * 8 * 50 + 1);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("inv.csv");
    let out = bauv(&[
        "simulate",
        "--controller",
        "inverse",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--duration",
        "10",
        "--csv",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(&path).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",y_a_deg,y_r_deg"), "{header}");
    // At the sample instants from k = 2 (t = 1 s on) y_a equals y_r.
    for line in csv.lines().skip(1).step_by(200).skip(2) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((f[7] - f[8]).abs() < 1e-7, "{line}");
    }
    // No temporary file left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn csv_to_an_unwritable_place_is_a_clear_error() {
    let out = bauv(&[
        "simulate",
        "--duration",
        "1",
        "--csv",
        "/nonexistent-dir/x.csv",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent-dir/x.csv") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn help_lists_options_with_units() {
    let top = String::from_utf8(bauv(&["--help"]).stdout).unwrap();
    assert!(top.contains("analyze") && top.contains("simulate"));
    let h = String::from_utf8(bauv(&["analyze", "--help"]).stdout).unwrap();
    for s in [
        "--freq", "[Hz]", "--dcg", "[m]", "--ns", "--q", "--mu", "--json",
    ] {
        assert!(h.contains(s), "analyze help lacks {s}: {h}");
    }
    let h = String::from_utf8(bauv(&["simulate", "--help"]).stdout).unwrap();
    for s in ["--controller", "--duration", "[s]", "--csv", "[deg]"] {
        assert!(h.contains(s), "simulate help lacks {s}: {h}");
    }
}

#[test]
fn output_to_a_pipe_or_device_is_written_in_place_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = bauv(&[
        "sweep",
        "--freq",
        "6",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--duration",
        "5",
        "--quiet",
        "--json",
        fifo.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = reader.join().unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["summary"]["points"], 1);
    assert!(
        std::fs::metadata(&fifo).unwrap().file_type().is_fifo(),
        "the pipe was replaced"
    );
    // And the null device stays a device.
    let out = bauv(&["simulate", "--duration", "1", "--csv", "/dev/null"]);
    assert!(out.status.success());
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
}

#[test]
fn completions_man_page_and_version_are_printed() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let o = common::bauv(&["completions", shell]);
        assert_eq!(common::code(&o), 0, "{shell}: {}", common::stderr(&o));
        let script = common::stdout(&o);
        for command in ["analyze", "simulate", "report", "sweep", "tune", "merge"] {
            assert!(
                script.contains(command),
                "{shell} completion lacks {command}"
            );
        }
    }
    let o = common::bauv(&["completions", "tcsh"]);
    assert_eq!(common::code(&o), 2);
    let o = common::bauv(&["man"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let page = common::stdout(&o);
    assert!(page.contains(".TH bauv 1"), "{page}");
    assert!(page.contains("robust\\-atlas") || page.contains("robust-atlas"));
    let o = common::bauv(&["--version"]);
    assert_eq!(
        common::stdout(&o).trim(),
        format!("bauv {}", env!("CARGO_PKG_VERSION"))
    );
}

/// `robust` and `robust-atlas` show a progress bar only on a terminal: piped, standard error
/// stays empty and standard output is the same with and without `--quiet`.
#[test]
fn robust_progress_stays_off_a_pipe() {
    for args in [
        &[
            "robust",
            "--uniform",
            "y_v=0.1",
            "--samples",
            "50",
            "--json",
        ][..],
        &[
            "robust-atlas",
            "--freq",
            "6,8",
            "--dcg",
            "0,0.1",
            "--uniform",
            "y_v=0.1",
            "--samples",
            "5",
        ][..],
    ] {
        let plain = bauv(args);
        assert!(plain.status.success(), "{}", common::stderr(&plain));
        assert_eq!(common::stderr(&plain), "", "{args:?}");
        let quiet = bauv(&[args, &["--quiet"]].concat());
        assert!(quiet.status.success(), "{}", common::stderr(&quiet));
        assert_eq!(quiet.stdout, plain.stdout, "{args:?}");
    }
}

#[test]
fn set_points_beyond_a_half_turn_are_refused_everywhere() {
    for (args, option) in [
        (
            vec!["simulate", "--setpoint-deg", "1e308"],
            "--setpoint-deg",
        ),
        (vec!["simulate", "--setpoint-deg", "-181"], "--setpoint-deg"),
        (
            vec![
                "simulate",
                "--controller",
                "inverse",
                "--amplitude-deg",
                "500",
            ],
            "--amplitude-deg",
        ),
        (
            vec![
                "robust",
                "--uniform",
                "y_v=0.1",
                "--samples",
                "10",
                "--setpoint-deg",
                "1e308",
            ],
            "--setpoint-deg",
        ),
        (
            vec![
                "sweep",
                "--freq",
                "6",
                "--dcg",
                "0",
                "--ns",
                "4",
                "--setpoint-deg",
                "1e308",
            ],
            "--setpoint-deg",
        ),
        (
            vec!["export", "--out", "/nonexistent/x", "--setpoint-deg", "200"],
            "--setpoint-deg",
        ),
    ] {
        let o = bauv(&args);
        let err = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{args:?}: {err}");
        assert!(
            err.contains(option) && err.contains("180°"),
            "{args:?}: {err}"
        );
        assert!(
            common::stdout(&o).is_empty(),
            "{args:?}: nothing on standard output"
        );
    }
    // 180° itself is a heading change the model runs.
    let o = bauv(&["simulate", "--setpoint-deg", "180", "--duration", "2"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    for (study, path) in [
        (
            r#"{"name": "x", "kind": "paper", "setpoint_deg": 1e308, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]}"#,
            "setpoint_deg",
        ),
        (
            r#"{"name": "x", "kind": "paper", "reference": {"amplitude_deg": -1e300}, "cases": [{"name": "a", "controller": "inverse", "freq": 8, "d_cg": 0}]}"#,
            "reference.amplitude_deg",
        ),
        (
            r#"{"name": "x", "kind": "sweep", "setpoint_deg": 400, "sweep": {"freq": [6, 8], "d_cg": [0, 0.1], "n_s": [4]}}"#,
            "setpoint_deg",
        ),
    ] {
        let e = common::parse_err(study);
        assert!(
            e.contains(&format!("{path}: invalid value")) && e.contains("180°"),
            "{e}"
        );
    }
}

#[test]
fn an_output_that_is_a_file_or_the_input_is_a_usage_error() {
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("s.json");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/vehicle-controller.json"),
        &study,
    )
    .unwrap();
    let file = tmp.path().join("afile");
    std::fs::write(&file, "keep").unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    for args in [
        vec!["report".to_string(), s(&study), "--out".into(), s(&study)],
        vec!["report".to_string(), s(&study), "--out".into(), s(&file)],
        vec!["export".to_string(), "--out".into(), s(&file)],
    ] {
        let o = common::bauv_command(&args).output().unwrap();
        assert_eq!(common::code(&o), 2, "{args:?}: {}", common::stderr(&o));
        assert_eq!(common::stderr(&o).trim().lines().count(), 1);
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    assert!(
        std::fs::read_to_string(&study)
            .unwrap()
            .contains("\"export\"")
    );
}

#[test]
fn help_into_a_full_device_says_why_it_failed() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = common::bauv_command(&["--help"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(common::code(&o), 1);
    assert!(
        common::stderr(&o).contains("writing to standard output"),
        "{}",
        common::stderr(&o)
    );
}

#[test]
fn a_negative_count_or_seed_is_named_with_its_option() {
    for (args, option) in [
        (vec!["analyze", "--ns", "-1"], "--ns"),
        (vec!["simulate", "--noise-seed", "-1"], "--noise-seed"),
        (
            vec!["robust", "--uniform", "y_v=0.1", "--seed", "-1"],
            "--seed",
        ),
        (
            vec!["export", "--out", "/nonexistent/x", "--seed", "-1"],
            "--seed",
        ),
        (
            vec!["sweep", "--freq", "6,8", "--dcg", "0,0.1", "--ns", "-4"],
            "--ns",
        ),
    ] {
        let o = bauv(&args);
        let err = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{args:?}: {err}");
        assert!(
            err.contains(option) && err.contains("'-"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn tune_refuses_the_robust_options_without_robust() {
    for option in [
        vec!["--seed", "3"],
        vec!["--rounds", "2"],
        vec!["--validation-samples", "100"],
        vec!["--analysis-samples", "100"],
        vec!["--tuning-seed", "5"],
        vec!["--confidence", "0.9"],
        vec!["--scenarios", "10"],
    ] {
        let mut args = vec!["tune", "--settle-s", "4", "--max-bias-deg", "1.2"];
        args.extend(&option);
        let o = bauv(&args);
        let err = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{option:?}: {err}");
        assert!(err.contains("--robust"), "{option:?}: {err}");
    }
}
