//! Every file bauv reads is hostile and every path it writes is checked: the reproducers of
//! edited `results.json`, crafted shard files, outputs that are inputs, links, extreme
//! options, and a fuzz of tampered results, shards and realism options. Whatever the input:
//! no panic, no hang, bounded memory, a clean one-line error with exit status 1 or 2 or a
//! finite result, and nothing written outside the output paths.

use crate::common;

use crate::common::{runner, slot};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{bauv, code, stderr};
use proptest::prelude::*;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Every entry under `dir`, recursively, as sorted relative paths.
fn listing(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if e.file_type().unwrap().is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Copies a committed report folder into `dir/name`.
fn copy_report(kind: &str, dir: &Path, name: &str) -> PathBuf {
    let to = dir.join(name);
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(repo("reports").join(kind))
        .unwrap()
        .flatten()
    {
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    to
}

fn edit_results(report: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = report.join("results.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// One line on standard error, naming what is wrong, with the expected status.
fn refused(o: &std::process::Output, status: i32, needle: &str) {
    let e = stderr(o);
    assert_eq!(code(o), status, "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains(needle), "{needle:?} not in {e}");
}

#[test]
fn redraw_never_writes_outside_the_report_folder() {
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim");
    for name in [
        "../x".to_string(),
        s(&victim).to_string(),
        "a/b".into(),
        ".hidden".into(),
    ] {
        let rep = copy_report("paper", dir.path(), "rep");
        edit_results(&rep, |v| {
            v["cases"][0]["spec"]["name"] = name.clone().into()
        });
        let before = listing(dir.path());
        let o = bauv(&["redraw", s(&rep)]);
        refused(&o, 2, "cases[0].spec.name");
        assert_eq!(listing(dir.path()), before, "{name}");
        std::fs::remove_dir_all(&rep).unwrap();
    }
}

#[test]
fn redraw_names_the_field_of_a_tampered_shape() {
    let dir = tempfile::tempdir().unwrap();
    let rep = copy_report("zero-atlas", dir.path(), "za");
    edit_results(&rep, |v| {
        v["maps"][0]["max_modulus"][0]
            .as_array_mut()
            .unwrap()
            .push(1.0.into())
    });
    let o = bauv(&["redraw", s(&rep)]);
    refused(&o, 2, "maps[0].max_modulus[0]");
    let rep = copy_report("zero-atlas", dir.path(), "zb");
    edit_results(&rep, |v| {
        v["trajectories_dcg"][0]["zeros"]
            .as_array_mut()
            .unwrap()
            .pop();
    });
    let o = bauv(&["redraw", s(&rep)]);
    refused(&o, 2, "trajectories_dcg[0].zeros");
    // Nothing left behind: no temporary folder beside the reports.
    assert_eq!(
        listing(dir.path())
            .iter()
            .filter(|n| n.starts_with('.'))
            .count(),
        0
    );
    // Malformed JSON is unreadable input: status 2, with its position.
    std::fs::write(rep.join("results.json"), "{\"kind\": \"paper\",").unwrap();
    let o = bauv(&["redraw", s(&rep)]);
    refused(&o, 2, "results.json:1:");
    // Results of another format version, or of none, are refused by name.
    std::fs::write(
        rep.join("results.json"),
        "{\"format_version\": \"0\", \"kind\": \"paper\"}",
    )
    .unwrap();
    let o = bauv(&["redraw", s(&rep)]);
    refused(&o, 2, "results.json: format_version");
    assert!(
        stderr(&o).contains("\"0\" is not a results format"),
        "{}",
        stderr(&o)
    );
    std::fs::write(rep.join("results.json"), "{\"kind\": \"paper\"}").unwrap();
    let o = bauv(&["redraw", s(&rep)]);
    refused(&o, 2, "results.json: format_version");
    assert!(stderr(&o).contains("earlier bauv"), "{}", stderr(&o));
}

#[test]
fn two_figures_never_share_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let study = |cases: &str| {
        let p = dir.path().join("s.json");
        std::fs::write(
            &p,
            format!(r#"{{"name": "c", "kind": "paper", "cases": [{cases}]}}"#),
        )
        .unwrap();
        p
    };
    let case = |n: &str| {
        format!(
            r#"{{"name": "{n}", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 5}}"#
        )
    };
    let o = bauv(&[
        "report",
        s(&study(&format!("{}, {}", case("x"), case("x-pz")))),
        "--out",
        s(&dir.path().join("r")),
    ]);
    refused(&o, 2, "cases[1].name");
    let o = bauv(&[
        "report",
        s(&study(&case("results"))),
        "--out",
        s(&dir.path().join("r")),
    ]);
    refused(&o, 2, "cases[0].name");
    assert!(!dir.path().join("r").exists());
    // The same collision in edited results is refused by redraw.
    let rep = copy_report("paper", dir.path(), "rep");
    edit_results(&rep, |v| {
        let n = v["cases"][1]["spec"]["name"].as_str().unwrap().to_string();
        v["cases"][0]["spec"]["name"] = format!("{n}-pz").into();
    });
    refused(&bauv(&["redraw", s(&rep)]), 2, "spec.name");
}

#[test]
fn an_output_is_never_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let o = bauv(&[
        "robust",
        "--samples",
        "20",
        "--shard",
        "0/1",
        "--out",
        s(&d("s0.json")),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let shard = std::fs::read(d("s0.json")).unwrap();
    let o = bauv(&["merge", s(&d("s0.json")), "--boundary", s(&d("s0.json"))]);
    refused(&o, 2, "s0.json");
    assert_eq!(std::fs::read(d("s0.json")).unwrap(), shard);
    // Through a link.
    std::os::unix::fs::symlink(d("x.json"), d("l.json")).unwrap();
    let o = bauv(&[
        "sweep",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--quiet",
        "--json",
        s(&d("x.json")),
        "--boundary",
        s(&d("l.json")),
    ]);
    refused(&o, 2, "same file");
    // A study file inside the report folder it would replace.
    let study = d("ok.json");
    std::fs::write(
        &study,
        r#"{"name": "ok", "kind": "paper", "sections": ["zeros"], "cases": [{"name": "x", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 5}]}"#,
    )
    .unwrap();
    let o = bauv(&["report", s(&study), "--out", s(&d("rep"))]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    std::fs::copy(&study, d("rep/s.json")).unwrap();
    let o = bauv(&["report", s(&d("rep/s.json")), "--out", s(&d("rep"))]);
    refused(&o, 2, "s.json");
    assert!(d("rep/s.json").is_file());
    // A file the user put into a report folder survives a redraw in place.
    let o = bauv(&["redraw", s(&d("rep"))]);
    refused(&o, 2, "s.json");
    assert!(d("rep/s.json").is_file());
    std::fs::remove_file(d("rep/s.json")).unwrap();
    let o = bauv(&["redraw", s(&d("rep"))]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn links_are_written_through_for_files_and_folders() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let study = d("ok.json");
    std::fs::write(
        &study,
        r#"{"name": "ok", "kind": "paper", "sections": ["zeros"], "cases": [{"name": "x", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 5}]}"#,
    )
    .unwrap();
    // A link to a report folder and a link to an empty folder.
    assert_eq!(
        code(&bauv(&["report", s(&study), "--out", s(&d("real"))])),
        0
    );
    std::os::unix::fs::symlink(d("real"), d("to-real")).unwrap();
    std::fs::create_dir(d("empty")).unwrap();
    std::os::unix::fs::symlink(d("empty"), d("to-empty")).unwrap();
    for link in ["to-real", "to-empty"] {
        let o = bauv(&["report", s(&study), "--out", s(&d(link))]);
        assert_eq!(code(&o), 0, "{link}: {}", stderr(&o));
        assert!(
            std::fs::symlink_metadata(d(link))
                .unwrap()
                .file_type()
                .is_symlink(),
            "{link} stays a link"
        );
        assert!(d(link).join("index.html").is_file());
    }
    // A dangling link: its target is created; the link stays.
    std::os::unix::fs::symlink(d("target.csv"), d("dangling.csv")).unwrap();
    let o = bauv(&[
        "simulate",
        "--duration",
        "1",
        "--csv",
        s(&d("dangling.csv")),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(d("target.csv").is_file());
    assert!(
        std::fs::symlink_metadata(d("dangling.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // A loop is refused, and left as it was.
    std::os::unix::fs::symlink(d("loop-b"), d("loop-a")).unwrap();
    std::os::unix::fs::symlink(d("loop-a"), d("loop-b")).unwrap();
    let o = bauv(&["simulate", "--duration", "1", "--csv", s(&d("loop-a"))]);
    refused(&o, 1, "loops");
    assert!(
        std::fs::symlink_metadata(d("loop-a"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
}

/// Runs the binary with a time and an address-space limit; (status, stdout, stderr). The
/// outputs go to files, so that a long output never blocks the child on a full pipe.
fn run_bounded(args: &[&str]) -> (i32, String, String) {
    run_limited(args, 4_000_000)
}

/// [`run_bounded`] with an address-space limit of `kib` KiB.
fn run_limited(args: &[&str], kib: u64) -> (i32, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let (out, err) = (dir.path().join("out"), dir.path().join("err"));
    let mut script = format!("ulimit -v {kib}; exec \"$BAUV\"");
    for a in args {
        script.push_str(" '");
        script.push_str(&a.replace('\'', "'\\''"));
        script.push('\'');
    }
    script.push_str(" >\"$OUT\" 2>\"$ERR\"");
    let mut child = Command::new("sh")
        .args(["-c", &script])
        .env("BAUV", env!("CARGO_BIN_EXE_bauv"))
        .env("OUT", &out)
        .env("ERR", &err)
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("bauv {args:?} ran past 60 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    (status.code().unwrap_or(-1), read(&out), read(&err))
}

/// A long simulation streams its points: 1.6 million output points (about 170 MB if held)
/// run in a 100 MB address space, to a file and to standard output, with the plant effects
/// and the estimator too; and the file holds every row.
#[test]
fn a_long_simulation_streams_its_points() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("long.csv");
    let (status, _, err) = run_limited(
        &[
            "simulate",
            "--duration",
            "10000",
            "--points-per-period",
            "20",
            "--csv",
            s(&csv),
        ],
        100_000,
    );
    assert_eq!(status, 0, "{err}");
    assert!(err.contains("(1600001 rows)"), "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1_600_002);
    assert!(text.ends_with('\n') && text.lines().last().unwrap().starts_with("10000.000000,"));
    let (status, out, err) = run_limited(
        &[
            "simulate",
            "--duration",
            "4000",
            "--points-per-period",
            "20",
            "--servo-tau",
            "0.05",
            "--wave-n",
            "0.01@1",
            "--noise-deg",
            "0.1",
            "--measure",
            "psi",
        ],
        100_000,
    );
    assert_eq!(status, 0, "{err}");
    assert_eq!(out.lines().count(), 640_002);
    assert!(
        out.lines()
            .next()
            .unwrap()
            .ends_with("beta_cmd_deg,y_d_n,n_d_nm,v_hat_mps,r_hat_degps,psi_hat_deg")
    );
}

#[test]
fn extreme_values_are_refused_or_finite() {
    for (args, status, needle) in [
        (vec!["analyze", "--freq", "1e12"], 2, "--freq"),
        (vec!["analyze", "--freq", "2.5e15", "--json"], 2, "--freq"),
        (
            vec!["simulate", "--current-n", "-1e308", "--duration", "4"],
            2,
            "--current-n",
        ),
        (vec!["simulate", "--wave-n", "1e308@1"], 2, "--wave"),
        (
            vec!["simulate", "--noise-deg", "1.7976931348623157e308"],
            2,
            "--noise-deg",
        ),
        (
            vec!["robust", "--samples", "40", "--wave-n", "1e308@1"],
            2,
            "--wave",
        ),
        (vec!["robust", "--samples", "0"], 2, "--samples"),
        (
            vec!["robust", "--q", "0,0,0,0", "--samples", "10"],
            1,
            "no stabilizing solution",
        ),
        (vec!["simulate", "--duration", "1e308"], 2, "1e308"),
        (vec!["report", "/dev/zero"], 2, "NUL byte at byte 0"),
        (vec!["merge", "/dev/zero"], 2, "NUL byte at byte 0"),
        (vec!["merge", "/nonexistent/x.json"], 2, "no such file"),
        (vec!["merge", "/tmp"], 2, "folder"),
        (vec!["report"], 2, "<STUDY>"),
        (vec!["merge"], 2, "<FILES>"),
        (vec!["sweep", "--shard", "0/2"], 2, "--out"),
    ] {
        let (c, out, err) = run_bounded(&args);
        assert_eq!(c, status, "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
        assert!(out.is_empty(), "{args:?} wrote to standard output");
    }
    // The inverse design refuses a tracking polynomial with a root far outside the disk,
    // which the root finder alone would miss (the monic 1 is negligible against 1e20).
    for t in ["1e20,0", "-1e308,0"] {
        let (c, out, err) = run_bounded(&["analyze", "--tracking", t, "--json"]);
        assert_eq!(c, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["inverse"]["status"], "failed", "{t}");
        assert!(
            v["inverse"]["reason"]
                .as_str()
                .unwrap()
                .contains("root of modulus")
        );
    }
    // Sweep points whose model analyze refuses say so, with no number.
    let (c, out, err) = run_bounded(&[
        "sweep",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "1000,50000",
        "--quiet",
    ]);
    assert_eq!(c, 0, "{err}");
    for row in out.lines().skip(1) {
        assert!(
            row.contains("failed") && row.contains("model refused"),
            "{row}"
        );
        assert!(!row.contains("NaN") && !row.contains("inf"), "{row}");
    }
    let (c, _, err) = run_bounded(&["analyze", "--ns", "1000"]);
    assert_eq!(c, 2, "{err}");
    // Control characters in a value are escaped, not echoed.
    let (c, _, err) = run_bounded(&["analyze", "--ns", "4\n\u{1b}[31m"]);
    assert_eq!(c, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!err.contains('\u{1b}'), "{err}");
}

#[test]
fn output_errors_exit_one_with_the_path() {
    let (c, _, err) = run_bounded(&[
        "sweep",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--ns",
        "4",
        "--quiet",
        "--json",
        "/dev/full",
    ]);
    assert_eq!(c, 1, "{err}");
    assert!(err.contains("/dev/full"), "{err}");
}

#[test]
fn study_values_refused_at_parse_time_name_the_field() {
    for (text, field) in [
        (
            r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 5000, "duration": 5}]}"#,
            "cases[0].d_cg",
        ),
        (
            r#"{"name": "x", "kind": "paper", "fin_forcing": {"d_cg": -1e308}, "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 5}]}"#,
            "fin_forcing.d_cg",
        ),
        (
            r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 1e12, "d_cg": 0, "duration": 5}]}"#,
            "cases[0].freq",
        ),
    ] {
        let e = common::parse_err(text);
        assert!(e.contains(field), "{field}: {e}");
    }
    // A byte-order mark is accepted; trailing text and a bad axis are said in words.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bom.json");
    let mut bytes = vec![0xEF, 0xBB, 0xBF];
    bytes.extend(std::fs::read(repo("studies/paper.json")).unwrap());
    std::fs::write(&p, bytes).unwrap();
    assert!(bauv::Study::load(&p).is_ok());
    let e = common::parse_err(r#"{"name": "x", "kind": "sweep", "sweep": {"freq": "a"}}"#);
    assert!(e.contains("expected an axis"), "{e}");
}

/// Mutations of stored JSON: replace a value, delete a field, lengthen or shorten an array.
#[derive(Debug, Clone)]
enum Edit {
    Set(usize, serde_json::Value),
    Delete(usize),
    Push(usize),
    Pop(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    use serde_json::json;
    let value = prop_oneof![
        (-1e3f64..1e3).prop_map(|x| json!(x)),
        prop::sample::select(vec![
            json!(0),
            json!(-1),
            json!(1e308),
            json!(-1e308),
            json!(18446744073709551615u64),
            json!(null),
            json!(true),
            json!("x"),
            json!("../../victim"),
            json!("/tmp/victim"),
            json!([]),
            json!({}),
            json!([1, 2]),
        ]),
    ];
    prop_oneof![
        (any::<usize>(), value).prop_map(|(i, v)| Edit::Set(i, v)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Push),
        any::<usize>().prop_map(Edit::Pop),
    ]
}

/// Paths to every value of `v`, favouring the short ones (names, sizes, shapes) over the
/// many numbers of long series.
fn paths(v: &serde_json::Value) -> Vec<Vec<String>> {
    fn walk(v: &serde_json::Value, here: Vec<String>, out: &mut Vec<Vec<String>>) {
        let kids: Vec<(String, &serde_json::Value)> = match v {
            serde_json::Value::Object(m) => m.iter().map(|(k, x)| (k.clone(), x)).collect(),
            // Long series: their first and last two entries.
            serde_json::Value::Array(a) => {
                let n = a.len();
                let keep: Vec<usize> = if n <= 4 {
                    (0..n).collect()
                } else {
                    vec![0, 1, n - 2, n - 1]
                };
                keep.into_iter().map(|i| (i.to_string(), &a[i])).collect()
            }
            _ => Vec::new(),
        };
        for (k, x) in kids {
            let mut p = here.clone();
            p.push(k);
            out.push(p.clone());
            walk(x, p, out);
        }
    }
    let mut out = Vec::new();
    walk(v, Vec::new(), &mut out);
    out
}

fn apply(v: &mut serde_json::Value, all: &[Vec<String>], edits: &[Edit]) {
    for e in edits {
        let at = |i: &usize| &all[i % all.len()];
        match e {
            Edit::Set(i, new) => {
                if let Some(s) = slot(v, at(i)) {
                    *s = new.clone();
                }
            }
            Edit::Delete(i) => {
                if let Some((last, parent)) = at(i).split_last()
                    && let Some(serde_json::Value::Object(m)) = slot(v, parent)
                {
                    m.remove(last);
                }
            }
            Edit::Push(i) | Edit::Pop(i) => {
                let path = at(i);
                // The array at the path, or the one holding it.
                let target = match slot(v, path) {
                    Some(serde_json::Value::Array(_)) => path.as_slice(),
                    _ => &path[..path.len().saturating_sub(1)],
                };
                if let Some(serde_json::Value::Array(a)) = slot(v, target) {
                    if matches!(e, Edit::Pop(_)) {
                        a.pop();
                    } else if let Some(x) = a.last().cloned() {
                        a.push(x);
                    }
                }
            }
        }
    }
}

#[test]
fn tampered_results_redraw_or_fail_with_one_line_and_write_nowhere_else() {
    for (kind, cases, seed) in [
        ("paper", 12u32, 21u64),
        ("zero-atlas", 24, 22),
        ("robustness", 24, 23),
    ] {
        let base: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(repo("reports").join(kind).join("results.json")).unwrap(),
        )
        .unwrap();
        let all = paths(&base);
        runner(cases, seed)
            .run(&prop::collection::vec(edit(), 1..4), |edits| {
                let dir = tempfile::tempdir().unwrap();
                let rep = dir.path().join("rep");
                std::fs::create_dir(&rep).unwrap();
                let mut v = base.clone();
                apply(&mut v, &all, &edits);
                std::fs::write(rep.join("results.json"), serde_json::to_string(&v).unwrap())
                    .unwrap();
                let out = dir.path().join("out");
                match bauv::redraw(&rep, Some(&out)) {
                    Ok(w) => {
                        prop_assert!(w.dir.join("index.html").is_file());
                        let mut expected =
                            vec!["out".to_string(), "rep".into(), "rep/results.json".into()];
                        expected.extend(listing(&out).into_iter().map(|n| format!("out/{n}")));
                        expected.sort();
                        prop_assert_eq!(listing(dir.path()), expected);
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        prop_assert_eq!(msg.lines().count(), 1, "{}", msg);
                        prop_assert!(msg.len() < 600, "{}", msg);
                        prop_assert_eq!(
                            listing(dir.path()),
                            vec!["rep".to_string(), "rep/results.json".into()],
                            "{}",
                            msg
                        );
                    }
                }
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn crafted_shard_files_merge_or_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    for args in [
        vec![
            "robust",
            "--uniform",
            "y_v=0.1",
            "--samples",
            "30",
            "--shard",
            "0/2",
            "--out",
            "r0.json",
        ],
        vec![
            "robust",
            "--uniform",
            "y_v=0.1",
            "--samples",
            "30",
            "--shard",
            "1/2",
            "--out",
            "r1.json",
        ],
        vec![
            "sweep", "--freq", "4:8:3", "--dcg", "0", "--ns", "4", "--shard", "0/2", "--out",
            "w0.json", "--quiet",
        ],
        vec![
            "sweep", "--freq", "4:8:3", "--dcg", "0", "--ns", "4", "--shard", "1/2", "--out",
            "w1.json", "--quiet",
        ],
        vec![
            "robust-atlas",
            "--freq",
            "4:8:2",
            "--dcg",
            "0:0.1:2",
            "--samples",
            "5",
            "--uniform",
            "y_v=0.1",
            "--shard",
            "0/2",
            "--out",
            "a0.json",
        ],
        vec![
            "robust-atlas",
            "--freq",
            "4:8:2",
            "--dcg",
            "0:0.1:2",
            "--samples",
            "5",
            "--uniform",
            "y_v=0.1",
            "--shard",
            "1/2",
            "--out",
            "a1.json",
        ],
    ] {
        let o = common::bauv_command(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
    }
    for (pair, seed) in [
        (["r0.json", "r1.json"], 31u64),
        (["w0.json", "w1.json"], 32),
        (["a0.json", "a1.json"], 33),
    ] {
        let whole = run_bounded(&["merge", s(&d(pair[0])), s(&d(pair[1])), "--json"]);
        assert_eq!(whole.0, 0, "{}", whole.2);
        let base: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d(pair[1])).unwrap()).unwrap();
        let all = paths(&base);
        runner(40, seed)
            .run(&prop::collection::vec(edit(), 1..3), |edits| {
                let mut v = base.clone();
                apply(&mut v, &all, &edits);
                let bad = d("bad.json");
                std::fs::write(&bad, serde_json::to_string(&v).unwrap()).unwrap();
                let before = listing(dir.path());
                let (c, out, err) = run_bounded(&["merge", s(&d(pair[0])), s(&bad), "--json"]);
                prop_assert!(c == 0 || c == 1 || c == 2, "status {} {}", c, err);
                if c == 0 {
                    prop_assert!(serde_json::from_str::<serde_json::Value>(&out).is_ok());
                } else {
                    prop_assert_eq!(err.lines().count(), 1, "{}", err);
                    prop_assert!(out.is_empty(), "wrote before refusing: {}", err);
                }
                prop_assert_eq!(listing(dir.path()), before);
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn realism_options_give_finite_output_or_one_line() {
    let value = prop::sample::select(vec![
        "0",
        "-1",
        "1e308",
        "-1e308",
        "1e-308",
        "nan",
        "inf",
        "0.5",
        "5",
        "1e4",
        "1e5",
        "x",
        "1@1",
        "1e308@1",
        "1@1e308",
        "1@-1",
        "1@0.5@1e308",
        "1@0.1:1",
        "1@1:0.1",
        "1@0.1:1@0",
        "1@0.1:1@100000",
        "1@10@1@0.01:1",
        "1e9@10@1@0.01:1",
    ]);
    let option = prop::sample::select(vec![
        "--max-bias-deg",
        "--rate-limit-deg",
        "--noise-deg",
        "--quantization-deg",
        "--servo-tau",
        "--current-y",
        "--current-n",
        "--wave-y",
        "--wave-n",
        "--noise-y",
        "--noise-n",
        "--pm-y",
        "--pm-n",
    ]);
    let command = prop::sample::select(vec!["simulate", "robust"]);
    runner(60, 41)
        .run(
            &(command, prop::collection::vec((option, value), 1..3)),
            |(command, opts)| {
                let mut args: Vec<&str> = vec![command, "--duration", "6"];
                if command == "robust" {
                    args.extend(["--samples", "8", "--uniform", "y_v=0.1", "--json"]);
                }
                for (o, v) in &opts {
                    args.push(o);
                    args.push(v);
                }
                let (c, out, err) = run_bounded(&args);
                prop_assert!(
                    c == 0 || c == 1 || c == 2,
                    "status {} {:?}: {}",
                    c,
                    args,
                    err
                );
                if c == 0 {
                    let lower = out.to_lowercase();
                    prop_assert!(
                        !lower.contains("nan")
                            && !lower.contains("inf,")
                            && !lower.contains(",inf"),
                        "{:?}",
                        args
                    );
                } else {
                    prop_assert_eq!(err.lines().count(), 1, "{:?}: {}", args, err);
                }
                Ok(())
            },
        )
        .unwrap();
}

/// A report writes a figure only through `report::place`, whose file names stay inside the
/// folder and are claimed once: a separator, `..`, a leading dot, a reserved file or a second
/// figure of the same name is refused before anything is written.
#[test]
fn figure_files_are_placed_inside_the_folder_once() {
    use bauv::report::{FigureFile, ReportError, place};
    let fig = |stem: &str| FigureFile::new(stem, String::new(), (10, 10));
    for (stems, bad) in [
        (vec!["../x"], "../x.svg"),
        (vec!["a/b"], "a/b.svg"),
        (vec![".hidden"], ".hidden.svg"),
        (vec!["results"], "results.json"),
        (vec!["a", "b", "a"], "a.svg"),
    ] {
        let files: Vec<FigureFile> = stems.iter().map(|s| fig(s)).collect();
        match place(&files) {
            Err(ReportError::FileName { name, .. }) => assert_eq!(name, bad, "{stems:?}"),
            other => panic!("{stems:?}: {other:?}"),
        }
    }
    let files = [fig("fig-6"), fig("fig-6-pz")];
    let placed = place(&files).unwrap();
    let dir = Path::new("/r");
    assert_eq!(placed[1].svg_path(dir), Path::new("/r/fig-6-pz.svg"));
}

/// A horizon over the tuning limit names an option the user gave, and says which of the
/// product's factors are defaults: `--freq 1000` alone must not blame `--duration 30`.
#[test]
fn tune_over_its_horizon_limit_names_what_was_given() {
    let o = common::bauv(&["tune", "--freq", "1000", "--settle-s", "6"]);
    refused(&o, 2, "invalid value 1000 for `--freq`");
    let err = common::stderr(&o);
    assert!(
        err.contains("--duration 30 s (the default) × --freq 1000 Hz × --points-per-period 20 (the default) is 6.000e5"),
        "{err}"
    );
    let o = common::bauv(&[
        "tune",
        "--freq",
        "50",
        "--duration",
        "300",
        "--settle-s",
        "6",
    ]);
    refused(&o, 2, "invalid value 300 for `--duration`");
    assert!(common::stderr(&o).contains(
        "--duration 300 s × --freq 50 Hz × --points-per-period 20 (the default) is 3.000e5"
    ));
    let o = common::bauv(&[
        "tune",
        "--freq",
        "100",
        "--points-per-period",
        "200",
        "--settle-s",
        "6",
    ]);
    refused(&o, 2, "invalid value 200 for `--points-per-period`");
    // Above the model's range the frequency itself is refused.
    let o = common::bauv(&["tune", "--freq", "10000", "--settle-s", "6"]);
    refused(
        &o,
        2,
        "invalid value 10000 for `--freq`: the fin frequency is at most 1000 Hz",
    );
}

#[test]
fn merge_refuses_crafted_monte_carlo_records_by_file_and_path() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    for k in 0..4 {
        let o = bauv(&[
            "robust",
            "--samples",
            "40",
            "--uniform",
            "y_v=0.1,n_r=0.05",
            "--seed",
            "3",
            "--shard",
            &format!("{k}/4"),
            "--out",
            &d(&format!("r{k}.json")),
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    }
    let original = std::fs::read_to_string(d("r1.json")).unwrap();
    let at = original.find("\"records\"").unwrap();
    // The value of the first `"key":` after "records" (the first record's) replaced.
    let edit = |key: &str, value: &str| {
        let tail = &original[at..];
        let k = tail.find(&format!("\"{key}\":")).unwrap() + key.len() + 3;
        let end = if tail[k..].starts_with('[') {
            k + tail[k..].find(']').unwrap() + 1
        } else {
            k + tail[k..].find([',', '}']).unwrap()
        };
        format!("{}{}{value}{}", &original[..at], &tail[..k], &tail[end..])
    };
    for (key, value, path) in [
        ("delta", "[0.1]", "records[0].delta"),
        ("delta", "[]", "records[0].delta"),
        ("delta", "[5,0.0]", "records[0].delta[0]"),
        ("draws", "0", "records[0].draws"),
        (
            "spectral_radius",
            "-1",
            "records[0].figures.spectral_radius",
        ),
        ("stable", "false", "records[0].figures.spectral_radius"),
        (
            "max_zero_modulus",
            "-2",
            "records[0].figures.max_zero_modulus",
        ),
    ] {
        std::fs::write(d("r1.json"), edit(key, value)).unwrap();
        let o = bauv(&[
            "merge",
            &d("r0.json"),
            &d("r1.json"),
            &d("r2.json"),
            &d("r3.json"),
        ]);
        let err = stderr(&o);
        assert_eq!(code(&o), 2, "{key} = {value}: {err}");
        assert!(
            err.contains("r1.json") && err.contains(path),
            "{key} = {value}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    std::fs::write(d("r1.json"), &original).unwrap();
    let o = bauv(&[
        "merge",
        &d("r0.json"),
        &d("r1.json"),
        &d("r2.json"),
        &d("r3.json"),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn merge_refuses_atlas_counts_beyond_their_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    for k in 0..2 {
        let o = bauv(&[
            "robust-atlas",
            "--freq",
            "4:8:2",
            "--dcg",
            "0:0.1:2",
            "--samples",
            "5",
            "--uniform",
            "y_v=0.1",
            "--shard",
            &format!("{k}/2"),
            "--out",
            &d(&format!("a{k}.json")),
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
    }
    let original = std::fs::read_to_string(d("a1.json")).unwrap();
    let at = original.find("\"points\"").unwrap();
    let tail = &original[at..];
    let k = tail.find("\"nonminimum_phase\":").unwrap() + "\"nonminimum_phase\":".len();
    let end = k + tail[k..].find([',', '}']).unwrap();
    let crafted = format!("{}{}1000000{}", &original[..at], &tail[..k], &tail[end..]);
    std::fs::write(d("a1.json"), crafted).unwrap();
    let o = bauv(&["merge", &d("a0.json"), &d("a1.json")]);
    let err = stderr(&o);
    assert_eq!(code(&o), 2, "{err}");
    assert!(
        err.contains("a1.json") && err.contains("points[0].nonminimum_phase"),
        "{err}"
    );
}

#[test]
fn text_over_its_size_limit_and_binary_input_are_refused_early() {
    let tmp = tempfile::tempdir().unwrap();
    let big = tmp.path().join("big.json");
    let limit = bauv::sizing::MAX_STUDY_BYTES as usize;
    std::fs::write(&big, " ".repeat(limit + 1)).unwrap();
    let o = bauv(&[
        "report",
        big.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("larger than the limit of 16 MiB"),
        "{}",
        stderr(&o)
    );
    let bin = tmp.path().join("bin.json");
    std::fs::write(&bin, b"{\"name\": \"x\"\0}").unwrap();
    let o = bauv(&[
        "report",
        bin.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("NUL byte at byte 12"), "{}", stderr(&o));
    assert!(!tmp.path().join("o").exists());
}

#[test]
fn a_shard_output_in_a_missing_folder_is_refused_before_the_work() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("nodir").join("x.json");
    let out = out.to_str().unwrap();
    for args in [
        vec![
            "robust",
            "--uniform",
            "y_v=0.1",
            "--samples",
            "100",
            "--shard",
            "0/2",
            "--out",
            out,
        ],
        vec![
            "robust-atlas",
            "--freq",
            "4:8:2",
            "--dcg",
            "0:0.1:2",
            "--samples",
            "5",
            "--uniform",
            "y_v=0.1",
            "--shard",
            "0/2",
            "--out",
            out,
        ],
        vec![
            "tune",
            "--robust",
            "--settle-s",
            "4.5",
            "--uniform",
            "y_v=0.2",
            "--shard",
            "0/1",
            "--out",
            out,
        ],
    ] {
        // The check before the work names the folder (the write after it would not).
        let o = bauv(&args);
        assert_eq!(code(&o), 1, "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("nodir does not exist"),
            "{}",
            stderr(&o)
        );
    }
}
