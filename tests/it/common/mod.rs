//! Fixtures shared by the integration tests (the paper's design points, small studies), and
//! the one way they run the binary.
#![allow(dead_code)] // each test file uses a part

use std::path::Path;
use std::process::{Command, Output, Stdio};

use bauv::study::Study;

use bauv::analysis::{DesignPoint, DesignSpec};
use bauv::discretize::DiscreteModel;
use bauv::vehicle::YawModel;

/// The `bauv` binary with `args`, standard input closed, for tests that spawn it, wait on
/// it or redirect its output.
pub fn bauv_command<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Command {
    // Built only with the features `cli` and `report`; the tests that run it require them.
    let Some(exe) = option_env!("CARGO_BIN_EXE_bauv") else {
        panic!("the bauv binary is built with the features cli and report")
    };
    let mut c = Command::new(exe);
    c.args(args).stdin(Stdio::null());
    c
}

/// Runs `bauv` with `args`, standard input closed; the output.
pub fn bauv(args: &[&str]) -> Output {
    bauv_command(args).output().expect("the bauv binary runs")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The exit status (−1 when killed by a signal).
pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// A committed study file.
pub fn committed_study(file: &str) -> Study {
    Study::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(file),
    )
    .unwrap()
}

/// Parses study text named `test.json`.
pub fn study(text: &str) -> Study {
    Study::parse(text, Path::new("test.json")).unwrap()
}

/// A study-file error as its one-line message.
pub fn parse_err(text: &str) -> String {
    Study::parse(text, Path::new("bad.json"))
        .unwrap_err()
        .to_string()
}

/// A small paper study: two cases, short runs.
pub fn small_paper() -> Study {
    study(
        r#"{
        "name": "small", "kind": "paper",
        "sections": ["model", "fin_forcing", "zeros", "pole_zero", "cases", "claims", "margins"],
        "cases": [
            {"name": "a", "figure": "Fig. 6", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 6, "paper_zeros": [0.0965, -1.5548]},
            {"name": "b", "controller": "inverse", "freq": 6, "d_cg": 0, "duration": 8, "paper_zeros": [-1.6813, 0.0331]}
        ]
    }"#,
    )
}

/// A small atlas study.
pub fn small_atlas() -> Study {
    study(
        r#"{
        "name": "atlas", "kind": "sweep",
        "sweep": {
            "freq": {"start": 4, "stop": 10, "count": 7},
            "d_cg": [-0.3, -0.2, -0.1, 0.0, 0.1],
            "n_s": [1, 4],
            "boundary_freq_count": 13,
            "trajectory_freqs": [8], "trajectory_dcgs": [0],
            "tradeoff_n_s": [1, 2, 4],
            "duration": 10
        }
    }"#,
    )
}

/// Every `src="…"` of a page exists in `dir`.
pub fn assert_sources_exist(html: &str, dir: &Path) {
    for src in html
        .split("src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
    {
        assert!(dir.join(src).exists(), "missing {src}");
    }
}

/// The files of a folder, sorted.
pub fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The paper's spec at (f, d_cg, n_s), default weights.
pub fn spec(freq: f64, d_cg: f64, n_s: u32) -> DesignSpec {
    DesignSpec {
        freq,
        d_cg,
        n_s,
        ..DesignSpec::default()
    }
}

/// Analysis at (f, d_cg, n_s).
pub fn point(freq: f64, d_cg: f64, n_s: u32) -> DesignPoint {
    spec(freq, d_cg, n_s).analyze().expect("valid design point")
}

/// Discrete model at (f, d_cg, n_s).
pub fn model(freq: f64, d_cg: f64, n_s: u32) -> DiscreteModel {
    point(freq, d_cg, n_s).model
}

/// The paper's continuous model.
pub fn plant() -> YawModel {
    bauv::Vehicle::default().model().unwrap()
}

/// Real parts of the zeros, ascending (for real zeros).
pub fn real_zeros(p: &DesignPoint) -> Vec<f64> {
    assert!(
        p.transfer.zeros.iter().all(|z| z.im == 0.0),
        "zeros {:?}",
        p.transfer.zeros
    );
    let mut z: Vec<f64> = p.transfer.zeros.iter().map(|z| z.re).collect();
    z.sort_by(f64::total_cmp);
    z
}

/// The paper's 15° set point.
pub fn setpoint() -> f64 {
    15f64.to_radians()
}

/// A property-test runner with a fixed seed (CI runs the same cases every time) and no
/// persisted failures.
pub fn runner(cases: u32, seed: u64) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    })
}

/// The value at `path` (object keys and array indices) in `v`.
pub fn slot<'a>(
    v: &'a mut serde_json::Value,
    path: &[String],
) -> Option<&'a mut serde_json::Value> {
    let mut cur = v;
    for k in path {
        cur = match cur {
            serde_json::Value::Object(m) => m.get_mut(k)?,
            serde_json::Value::Array(a) => a.get_mut(k.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// A seeded stream of uniform numbers in [0, 1) (a 64-bit LCG, top 53 bits) for generated
/// test inputs: the same seed gives the same studies on every machine.
pub fn uniforms(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The results a committed report was drawn from (`reports/<name>/results.json`), read once
/// per test run: CI regenerates the committed reports and requires them byte for byte, so
/// tests of rendering read these instead of recomputing the studies.
pub fn committed_results(name: &str) -> &'static bauv::kinds::Results {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<String, &'static bauv::kinds::Results>>> = OnceLock::new();
    let mut cache = CACHE.get_or_init(Default::default).lock().unwrap();
    cache.entry(name.to_string()).or_insert_with(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reports")
            .join(name);
        let results = bauv::report::read_results(&dir)
            .unwrap_or_else(|e| panic!("the committed report {name} reads back: {e}"));
        Box::leak(Box::new(results))
    })
}

/// The committed paper report's results (see [`committed_results`]).
pub fn committed_paper() -> &'static bauv::kinds::paper::PaperResults {
    match committed_results("paper") {
        bauv::kinds::Results::Paper(r) => r,
        other => panic!("not a paper study: {}", other.name()),
    }
}
