//! Bad input, big work and faults: a clear error, bounded work, nothing of the user's lost.
//! Each reproducer of the safety issue is a test here.

use crate::common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{bauv, code, files, stderr};

fn one_line(o: &std::process::Output) -> String {
    let e = stderr(o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

#[test]
fn bad_option_values_are_one_line_usage_errors_naming_the_option() {
    for (args, option) in [
        (&["analyze", "--dcg", "-inf"][..], "--dcg"),
        (&["analyze", "--q", "-1,0,0,0"][..], "--q"),
        (&["analyze", "--freq", "nan"][..], "--freq"),
        (&["analyze", "--ns", "0"][..], "--ns"),
        (&["tune"][..], "--settle-s"),
        (
            &[
                "sweep",
                "--freq",
                "-1e308:1e308:3",
                "--dcg",
                "0",
                "--ns",
                "1",
            ][..],
            "--freq",
        ),
        (&["simulate", "--duration", "1e6"][..], "--duration"),
        (
            &["simulate", "--points-per-period", "4294967295"][..],
            "--duration",
        ),
    ] {
        let o = bauv(args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        let e = one_line(&o);
        assert!(e.contains(option), "{args:?}: {e}");
        assert!(e.len() < 400, "{args:?}: {e}");
    }
    // A huge number is shown short, not as hundreds of digits.
    let o = bauv(&["analyze", "--freq", "1e-308"]);
    assert_ne!(code(&o), 0);
    let e = one_line(&o);
    assert!(e.contains("1e-308") && e.len() < 200, "{e}");
}

#[test]
fn study_files_asking_for_too_much_are_refused_before_computing() {
    let base = r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0}]"#;
    let e = common::parse_err(&format!(
        r#"{base}, "fins": {{"f_c": [{}]}}}}"#,
        vec!["0"; 20_001].join(",")
    ));
    assert!(e.contains("fins.f_c") && e.contains("at most 129"), "{e}");
    let e = common::parse_err(&format!(
        r#"{base}, "tune": [{{"name": "t", "freq": 1000, "d_cg": 0, "specs": {{"settle_s": 6}}}}]}}"#
    ));
    assert!(e.contains("tune[0].settings.duration"), "{e}");
    let e = common::parse_err(
        r#"{"name": "x", "kind": "paper", "cases": [{"name": "a", "controller": "optimal", "freq": 8, "d_cg": 0, "duration": 1e6}]}"#,
    );
    assert!(e.contains("cases[0].duration"), "{e}");
}

#[test]
fn sweep_validation_writes_nothing_to_standard_output() {
    let o = bauv(&[
        "sweep", "--freq", "8", "--dcg", "0", "--ns", "1", "--mu", "0",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(o.stdout.is_empty());
}

#[test]
fn a_closed_or_full_standard_output_is_an_error() {
    let closed = common::bauv_command(&["analyze"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(code(&closed), 0, "/dev/null is a valid place to write");
    let sh = |script: &str| {
        Command::new("sh")
            .args(["-c", script])
            .env("BAUV", env!("CARGO_BIN_EXE_bauv"))
            .output()
            .unwrap()
    };
    let o = sh("\"$BAUV\" analyze >&-");
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("standard output"));
    let o = sh("\"$BAUV\" analyze >/dev/full");
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    // A failing standard error never turns into a panic.
    let o = sh("\"$BAUV\" analyze --freq x 2>/dev/full");
    assert_eq!(code(&o), 2);
    let o = sh("\"$BAUV\" simulate --duration 1 --csv /dev/full 2>/dev/full");
    assert_eq!(code(&o), 1);
}

#[test]
fn an_interrupted_report_leaves_no_temporaries_and_the_earlier_report() {
    let dir = tempfile::tempdir().unwrap();
    let study = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper.json");
    let out = dir.path().join("rep");
    let o = bauv(&[
        "report",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let before = std::fs::read(out.join("index.html")).unwrap();
    for signal in ["INT", "TERM"] {
        let mut child = common::bauv_command(&[
            "report",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
        // Kill it while it computes (the tunings take a few hundred milliseconds).
        std::thread::sleep(Duration::from_millis(150));
        let _ = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        if status.success() {
            continue; // finished before the signal: nothing to check
        }
        assert_eq!(files(dir.path()), ["rep"], "after SIG{signal}");
        assert_eq!(std::fs::read(out.join("index.html")).unwrap(), before);
    }
}

#[test]
fn temporaries_of_a_killed_run_are_removed_by_the_next() {
    let dir = tempfile::tempdir().unwrap();
    // A process id that is not running: ids above the kernel's limit never are.
    let dead = 4_194_999;
    std::fs::create_dir(dir.path().join(format!(".rep.tmp-{dead}"))).unwrap();
    std::fs::write(dir.path().join(format!(".out.csv.tmp{dead}")), "half").unwrap();
    // A run killed between the two renames of a swap: the previous report comes back.
    let old = dir.path().join(format!(".rep.old-{dead}"));
    std::fs::create_dir(&old).unwrap();
    std::fs::write(old.join(bauv::store::MARKER), "").unwrap();
    std::fs::write(old.join("index.html"), "previous").unwrap();
    bauv::store::atomic_dir(
        &dir.path().join("rep"),
        |_| -> Result<(), bauv::store::StoreError> { Ok(()) },
    )
    .unwrap();
    // Only the folder's own temporaries are its business.
    assert_eq!(
        files(dir.path()),
        [format!(".out.csv.tmp{dead}"), "rep".into()]
    );
    assert_eq!(files(&dir.path().join("rep")), [bauv::store::MARKER]);
    bauv::store::write_file_atomic(&dir.path().join("out.csv"), b"x").unwrap();
    assert_eq!(files(dir.path()), ["out.csv", "rep"]);
}

#[test]
fn a_killed_sweep_leaves_nothing_and_an_earlier_output_intact() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.json");
    std::fs::write(&out, "earlier").unwrap();
    let mut child = common::bauv_command(&[
        "sweep",
        "--freq",
        "2:12:400",
        "--dcg",
        "-0.3:0.3:400",
        "--ns",
        "1,2,4,8",
        "--quiet",
        "--json",
        out.to_str().unwrap(),
    ])
    .spawn()
    .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let started = Instant::now();
    let status = child.wait().unwrap();
    assert!(started.elapsed() < Duration::from_secs(10));
    if !status.success() {
        assert_eq!(files(dir.path()), ["s.json"]);
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "earlier");
    }
}
