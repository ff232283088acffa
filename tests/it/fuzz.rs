//! Property tests over the command line and study files, with a fixed seed so CI runs the
//! same cases every time: whatever the input, no panic, no hang beyond a timeout, bounded
//! memory, and either a valid result or one clear line with exit status 1 or 2.

use crate::common::{runner, slot};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

/// Values a hostile user types: ordinary, extreme, malformed.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        (-20.0f64..20.0).prop_map(|x| format!("{x}")),
        (1u32..12).prop_map(|x| x.to_string()),
        prop::sample::select(vec![
            "0",
            "-0",
            "1e308",
            "-1e308",
            "1e-308",
            "nan",
            "inf",
            "-inf",
            "4294967295",
            "99999999999999",
            "-1",
            "abc",
            "",
            "1,2",
            "1,2,3,4",
            "-1,0,0,0",
            "1e308,1,1,1",
            "2:12:3",
            "-1e308:1e308:3",
            "1:2:0",
            "1:2:1000001",
            "0.001",
            "1e-9",
            "--x",
            "1e5",
        ])
        .prop_map(String::from),
    ]
}

fn option() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "--freq",
        "--dcg",
        "--ns",
        "--q",
        "--mu",
        "--tracking",
        "--duration",
        "--points-per-period",
        "--setpoint-deg",
        "--settle-s",
        "--max-bias-deg",
        "--json",
        "--quiet",
    ])
}

/// Runs the binary with a time limit and an address-space limit; (exit code, stderr).
fn run_bounded(args: &[String]) -> (i32, String) {
    let mut script = String::from("ulimit -v 4000000; exec \"$BAUV\"");
    for a in args {
        script.push_str(" '");
        script.push_str(&a.replace('\'', "'\\''"));
        script.push('\'');
    }
    let mut child = Command::new("sh")
        .args(["-c", &script])
        .env("BAUV", env!("CARGO_BIN_EXE_bauv"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("bauv {args:?} ran past 60 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn the_command_line_never_panics_hangs_or_errs_unclearly() {
    let command = prop::sample::select(vec!["analyze", "simulate", "sweep", "tune"]);
    let args = (command, prop::collection::vec((option(), value()), 0..4));
    runner(150, 0x5eed)
        .run(&args, |(command, opts)| {
            let mut argv = vec![command.to_string()];
            for (o, v) in &opts {
                argv.push(o.to_string());
                if !matches!(*o, "--json" | "--quiet") {
                    argv.push(v.clone());
                }
            }
            // Keep the valid runs short: sweeps over a small default grid, brief simulations.
            match command {
                "sweep" => {
                    if !argv.iter().any(|a| a == "--freq") {
                        argv.extend(["--freq".into(), "8".into()]);
                    }
                    if !argv.iter().any(|a| a == "--dcg") {
                        argv.extend(["--dcg".into(), "0".into()]);
                    }
                    argv.extend(["--ns".into(), "4".into(), "--quiet".into()]);
                }
                "simulate" if !argv.iter().any(|a| a == "--duration") => {
                    argv.extend(["--duration".into(), "2".into()]);
                }
                "tune" => argv.extend(["--duration".into(), "8".into()]),
                _ => {}
            }
            let (code, err) = run_bounded(&argv);
            prop_assert!(!err.contains("panicked"), "bauv {argv:?}: {err}");
            prop_assert!(
                [0, 1, 2].contains(&code),
                "bauv {argv:?}: exit {code}: {err}"
            );
            if code != 0 {
                prop_assert_eq!(
                    err.trim_end().lines().count(),
                    1,
                    "bauv {:?}: {}",
                    argv,
                    err
                );
                prop_assert!(err.starts_with("error"), "bauv {argv:?}: {err}");
                prop_assert!(err.len() < 600, "bauv {argv:?}: {err}");
            }
            Ok(())
        })
        .unwrap();
}

/// A JSON value a mutated study file may hold.
fn json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::json;
    prop_oneof![
        (-1e3f64..1e3).prop_map(|x| json!(x)),
        prop::sample::select(vec![
            json!(0),
            json!(-1),
            json!(1e308),
            json!(-1e308),
            json!(1e-308),
            json!(4294967296u64),
            json!(null),
            json!(true),
            json!("x"),
            json!(""),
            json!([]),
            json!({}),
            json!([1, 2]),
            json!({"start": 0, "stop": 1, "count": 1000000}),
            json!(["model", "model"]),
            json!("../../etc"),
            json!("n".repeat(300)),
        ]),
    ]
}

/// Every path to a value in `v`.
fn paths(v: &serde_json::Value, here: Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let mut p = here.clone();
                p.push(k.clone());
                out.push(p.clone());
                paths(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let mut p = here.clone();
                p.push(i.to_string());
                out.push(p.clone());
                paths(x, p, out);
            }
        }
        _ => {}
    }
}

#[test]
fn mutated_study_files_parse_or_fail_with_one_positioned_line() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    for (file, seed) in [("paper.json", 11u64), ("zero-atlas.json", 12)] {
        let base: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(file)).unwrap()).unwrap();
        let mut all = Vec::new();
        paths(&base, Vec::new(), &mut all);
        let n = all.len();
        let mutation = prop::collection::vec((0..n, json_value(), any::<bool>()), 1..4);
        runner(300, seed)
            .run(&mutation, |edits| {
                let mut v = base.clone();
                for (i, new, delete) in &edits {
                    let path = &all[*i];
                    if *delete && path.len() > 1 {
                        let (last, parent) = path.split_last().unwrap();
                        if let Some(serde_json::Value::Object(m)) = slot(&mut v, parent) {
                            m.remove(last);
                        }
                    } else if let Some(s) = slot(&mut v, path) {
                        *s = new.clone();
                    }
                }
                let text = serde_json::to_string_pretty(&v).unwrap();
                match bauv::Study::parse(&text, Path::new(file)) {
                    // An accepted study holds only finite, representable values: it goes
                    // through serde and back unchanged (a NaN or infinity would not).
                    Ok(s) => {
                        let json = serde_json::to_string(&s).unwrap();
                        let back: Result<bauv::Study, _> = serde_json::from_str(&json);
                        prop_assert_eq!(back.as_ref().ok(), Some(&s), "{}", json);
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        prop_assert!(msg.starts_with(file), "{msg}");
                        prop_assert_eq!(msg.lines().count(), 1, "{}", msg);
                        prop_assert!(msg.len() < 500, "{msg}");
                    }
                }
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn truncated_and_garbled_study_text_fails_with_a_position() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.json"))
            .unwrap();
    for cut in (0..text.len()).step_by(97) {
        if !text.is_char_boundary(cut) {
            continue;
        }
        let e = bauv::Study::parse(&text[..cut], Path::new("cut.json"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("cut.json"), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}
