//! Sharding and merging through the binary: a run split K/M and merged is the whole run byte
//! for byte (sweep, robust atlas, robust), whatever M (dividing N or not, above N with empty
//! shards); `bauv merge` refuses sets that are not one whole run with one line naming the
//! file and exit status 2.

use crate::common;

use std::path::{Path, PathBuf};

use crate::common::{bauv, code, stderr};
use bauv::FinData;
use bauv::discretize::PeriodMap;
use bauv::transfer::{characteristic, leverrier_columns};

/// Runs `bauv` and returns standard output as bytes; fails the test on a non-zero exit.
fn ok(args: &[&str]) -> Vec<u8> {
    let o = bauv(args);
    assert_eq!(code(&o), 0, "{args:?}: {}", stderr(&o));
    o.stdout
}

/// Writes the M shards of `run` (its arguments without `--shard`/`--out`) into `dir`.
fn shards(dir: &Path, tag: &str, run: &[&str], m: usize) -> Vec<PathBuf> {
    (0..m)
        .map(|k| {
            let f = dir.join(format!("{tag}-{k}-of-{m}.json"));
            let shard = format!("{k}/{m}");
            let mut a = run.to_vec();
            a.extend(["--shard", &shard, "--out", f.to_str().unwrap()]);
            ok(&a);
            f
        })
        .collect()
}

/// `bauv merge` of `files` (given in reverse order, so the last is the one the others are
/// compared with) with `extra` options.
fn merge(files: &[PathBuf], extra: &[&str]) -> std::process::Output {
    let mut a = vec!["merge"];
    a.extend_from_slice(extra);
    a.extend(files.iter().rev().map(|f| f.to_str().unwrap()));
    bauv(&a)
}

/// A refused merge: exit status 2, one line on standard error holding every `needle`.
fn refused(files: &[PathBuf], needles: &[&str]) {
    let o = merge(files, &["--json"]);
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{files:?}: {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(o.stdout.is_empty());
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
}

/// The d_cg that puts a zero of G(z) at z = 1 at 6 Hz, n_s = 4: no LQR design there.
fn failing_d_cg() -> f64 {
    let map = PeriodMap::new(&common::plant(), &FinData::default(), 6.0).unwrap();
    let mp = map.multi(4);
    let n_at_1 = |b: nalgebra::Vector3<f64>| {
        let den = characteristic(&mp.A_d);
        let n = bauv::vehicle::C * leverrier_columns(&mp.A_d, &b, &den);
        n[0] + n[1] + n[2]
    };
    -n_at_1(mp.S * map.B.base) / n_at_1(mp.S * map.B.slope)
}

#[test]
fn a_sweep_sharded_and_merged_is_the_whole_sweep_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    // 3 × 5 × 2 = 30 points, one of them failing (its reason travels through the shards).
    let dcg = format!("-0.3,0,0.15,{},0.3", failing_d_cg());
    let run = [
        "sweep",
        "--freq",
        "4,6,10",
        "--dcg",
        &dcg,
        "--ns",
        "1,4",
        "--duration",
        "10",
        "--quiet",
    ];
    let (json, csv, boundary) = (p("whole.json"), p("whole.csv"), p("whole-boundary.json"));
    let mut whole = run.to_vec();
    whole.extend(["--json", &json, "--boundary", &boundary]);
    ok(&whole);
    let mut whole_csv = run.to_vec();
    whole_csv.extend(["--csv", &csv]);
    ok(&whole_csv);
    let json = std::fs::read(&json).unwrap();
    let csv = std::fs::read(&csv).unwrap();
    assert!(String::from_utf8_lossy(&json).contains("\"status\":\"failed\""));
    // 4 and 7 do not divide 30; 45 shards leave 15 of them empty.
    for m in [1, 4, 7, 45] {
        let files = shards(dir.path(), "sweep", &run, m);
        let o = merge(&files, &["--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(o.stdout == json, "{m} shards: the JSON differs");
        let o = merge(&files, &[]);
        assert!(o.stdout == csv, "{m} shards: the CSV differs");
        if m == 7 {
            let b = p("merged-boundary.json");
            let o = merge(&files, &["--json", "--boundary", &b]);
            assert_eq!(code(&o), 0, "{}", stderr(&o));
            assert!(stderr(&o).contains("boundary points"));
            assert_eq!(
                std::fs::read(&b).unwrap(),
                std::fs::read(&boundary).unwrap()
            );
        }
    }
    // The same request gives the same shard bytes.
    let again = dir.path().join("again");
    std::fs::create_dir(&again).unwrap();
    let a = shards(&again, "sweep", &run, 4);
    let b = shards(dir.path(), "sweep", &run, 4);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(y).unwrap());
    }
    // A shard writes only its file; the outputs of the whole run are merge's.
    let o = bauv(&[
        "sweep",
        "--shard",
        "0/2",
        "--out",
        &p("x.json"),
        "--json",
        &p("y.json"),
    ]);
    assert_eq!(code(&o), 2);
    assert_eq!(stderr(&o).trim_end().lines().count(), 1);
    let o = bauv(&["sweep", "--shard", "2/2", "--out", &p("x.json")]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("--shard"), "{}", stderr(&o));
}

#[test]
fn a_robust_atlas_sharded_and_merged_is_the_whole_atlas_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let run = [
        "robust-atlas",
        "--freq",
        "4:10:3",
        "--dcg",
        "-0.2,0,0.15",
        "--ns",
        "4",
        "--uniform",
        "y_v=0.2,n_r=0.2",
        "--normal",
        "d_cg=0.01",
        "--samples",
        "40",
        "--seed",
        "7",
    ];
    let mut json = run.to_vec();
    json.push("--json");
    let whole = ok(&json);
    assert_eq!(whole, ok(&json), "same seed, same bytes");
    let v: serde_json::Value = serde_json::from_slice(&whole).unwrap();
    assert_eq!(v["samples"], 40);
    assert_eq!(v["stable"].as_array().unwrap().len(), 3);
    assert_eq!(v["nonminimum_phase"][0].as_array().unwrap().len(), 3);
    let mut other = json.clone();
    other[run.len() - 1] = "8";
    assert_ne!(ok(&other), whole, "another seed, other samples");
    // 9 points: 2 does not divide them, 12 leaves 3 shards empty.
    for m in [1, 2, 12] {
        let files = shards(dir.path(), "atlas", &run, m);
        let o = merge(&files, &["--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        assert!(o.stdout == whole, "{m} shards: the atlas differs");
        // The table, too.
        assert_eq!(merge(&files, &[]).stdout, ok(&run));
    }
    let o = bauv(&["robust-atlas", "--samples", "0"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--samples"));
}

#[test]
fn a_robust_run_in_more_shards_than_samples_merges_to_the_whole_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = [
        "robust",
        "--freq",
        "6",
        "--dcg",
        "0.15",
        "--uniform",
        "n_v=0.2",
        "--samples",
        "3",
        "--seed",
        "11",
    ];
    let mut json = run.to_vec();
    json.push("--json");
    let whole = ok(&json);
    let files = shards(dir.path(), "robust", &run, 5);
    let o = merge(&files, &["--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(o.stdout == whole);
}

#[test]
fn merge_refuses_mixed_kinds_repeats_gaps_and_other_requests_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = ["sweep", "--freq", "6,8", "--dcg", "0,0.1,0.2", "--ns", "4"];
    let s = shards(dir.path(), "sweep", &sweep, 3);
    let atlas = [
        "robust-atlas",
        "--freq",
        "6,8",
        "--dcg",
        "0,0.1",
        "--uniform",
        "n_r=0.1",
        "--samples",
        "5",
    ];
    let a = shards(dir.path(), "atlas", &atlas, 3);
    let robust = ["robust", "--uniform", "n_r=0.1", "--samples", "6"];
    let r = shards(dir.path(), "robust", &robust, 3);
    let name = |f: &PathBuf| f.display().to_string();

    // Mixed kinds.
    refused(
        &[s[0].clone(), s[1].clone(), a[2].clone()],
        &[&name(&a[2]), "bauv robust-atlas", "bauv sweep"],
    );
    refused(
        &[r[0].clone(), r[1].clone(), s[2].clone()],
        &[&name(&s[2]), "bauv robust"],
    );
    // The same shard twice, and a shard missing.
    refused(
        &[s[0].clone(), s[1].clone(), s[1].clone(), s[2].clone()],
        &[&name(&s[1]), "1/3", "again"],
    );
    refused(&[a[0].clone(), a[2].clone()], &["1/3", "missing"]);
    refused(&[r[1].clone(), r[2].clone()], &["0/3", "missing"]);
    // Shards of another request, or of another split.
    let other = ["sweep", "--freq", "6,8", "--dcg", "0,0.1,0.3", "--ns", "4"];
    let o = shards(dir.path(), "other", &other, 3);
    refused(
        &[s[0].clone(), o[1].clone(), s[2].clone()],
        &[&name(&o[1]), "different request"],
    );
    let seed = [&atlas[..], &["--seed", "2"]].concat();
    let o = shards(dir.path(), "seed", &seed, 3);
    refused(
        &[a[0].clone(), a[1].clone(), o[2].clone()],
        &[&name(&o[2]), "different request"],
    );
    let halves = shards(dir.path(), "halves", &sweep, 2);
    refused(
        &[s[0].clone(), halves[1].clone()],
        &[&name(&halves[1]), &name(&s[0]), "not one of the 2 shards"],
    );
    // A file that is not a shard file, and a shard edited to drop a record.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"records\": []}").unwrap();
    refused(
        std::slice::from_ref(&junk),
        &[&name(&junk), "not a bauv shard file"],
    );
    let text = std::fs::read_to_string(&s[0]).unwrap();
    let (head, tail) = text.split_once("\"records\":[").unwrap();
    let cut = tail.split_once(",\n").map_or("]", |x| x.1);
    let edited = dir.path().join("edited.json");
    std::fs::write(&edited, format!("{head}\"records\":[{cut}")).unwrap();
    refused(
        &[edited.clone(), s[1].clone(), s[2].clone()],
        &[&name(&edited), "records"],
    );
    // The boundary is a sweep's.
    let o = merge(
        &a,
        &["--boundary", dir.path().join("b.json").to_str().unwrap()],
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--boundary"));
}

/// The README's GNU parallel block, run as written on smaller grids: with GNU parallel when it
/// is installed, else with `xargs -P` standing in for it (the block's `parallel CMD ::: ARGS`
/// form only). Every merge must equal the whole run, and no glob may pick up a merged output.
#[test]
fn the_readme_parallel_recipe_runs() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let block = readme
        .split("```sh\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .find(|b| b.contains("parallel bauv sweep"))
        .expect("README has a shell block with `parallel bauv sweep`");
    // Smaller grids; each size must be in the block, so that a changed recipe is noticed.
    let mut script = block.to_string();
    for (from, to) in [
        ("--freq 2:12:200", "--freq 2:12:5"),
        ("--dcg -0.3:0.3:200", "--dcg -0.3:0.3:7"),
        ("--ns 1,2,4,8", "--ns 1,4"),
        ("--freq 2:12:41", "--freq 2:12:3"),
        ("--dcg -0.3:0.3:41", "--dcg -0.3:0.3:5"),
        ("--samples 500", "--samples 6"),
    ] {
        assert!(
            script.contains(from),
            "the README block no longer has {from:?}"
        );
        script = script.replace(from, to);
    }
    let has_parallel = std::process::Command::new("parallel")
        .arg("--version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !has_parallel {
        eprintln!("GNU parallel is not installed: running the README block with xargs -P instead");
    }
    let shim = r#"parallel() { local cmd=(); while [ "$1" != ":::" ]; do cmd+=("$1"); shift; done; shift; printf '%s\n' "$@" | xargs -P 4 -I{} "${cmd[@]}"; }"#;
    let bin = Path::new(env!("CARGO_BIN_EXE_bauv")).parent().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "set -euo pipefail\n{}\n{script}",
            if has_parallel { "" } else { shim }
        ))
        .current_dir(dir.path())
        .env(
            "PATH",
            format!(
                "{}:{}",
                bin.display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the README block failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    let sweep = [
        "sweep",
        "--freq",
        "2:12:5",
        "--dcg",
        "-0.3:0.3:7",
        "--ns",
        "1,4",
        "--quiet",
    ];
    let whole = dir.path().join("whole.json");
    let o = bauv(&[&sweep[..], &["--json", whole.to_str().unwrap()]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(read("sweep.json"), read("whole.json"));
    assert_eq!(read("sweep.csv"), bauv(&sweep).stdout);
    let o = bauv(&[
        "robust-atlas",
        "--freq",
        "2:12:3",
        "--dcg",
        "-0.3:0.3:5",
        "--ns",
        "4",
        "--uniform",
        "y_v=0.1",
        "--samples",
        "6",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(read("atlas.json"), o.stdout);
}

#[test]
fn merge_refuses_shards_of_another_format_version_or_of_none_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let robust = ["robust", "--uniform", "n_r=0.1", "--samples", "4"];
    let r = shards(dir.path(), "robust", &robust, 2);
    let sweep = ["sweep", "--freq", "8", "--dcg", "0,0.1", "--ns", "4"];
    let s = shards(dir.path(), "sweep", &sweep, 2);
    for f in r.iter().chain(&s) {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.starts_with("{\"format_version\":\"1\",\"kind\":"),
            "{}",
            &text[..60]
        );
    }
    let rewrite = |f: &PathBuf, edit: &dyn Fn(&mut serde_json::Map<String, serde_json::Value>)| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        edit(v.as_object_mut().unwrap());
        let out = f.with_extension("edited.json");
        std::fs::write(&out, v.to_string()).unwrap();
        out
    };
    for files in [&r, &s] {
        let name = files[1].display().to_string();
        let other = rewrite(&files[1], &|o| {
            o.insert("format_version".into(), "0".into());
        });
        refused(
            &[files[0].clone(), other.clone()],
            &[
                &format!("{}: format_version", other.display()),
                "\"0\" is not a shard format",
            ],
        );
        let number = rewrite(&files[1], &|o| {
            o.insert("format_version".into(), 1.into());
        });
        refused(
            &[files[0].clone(), number],
            &["format_version", "1 is not a shard format"],
        );
        let none = rewrite(&files[1], &|o| {
            o.remove("format_version");
        });
        refused(
            &[files[0].clone(), none.clone()],
            &[&format!("{}: format_version: missing", none.display())],
        );
        assert!(!name.is_empty());
    }
}

/// Every JSON output read back starts with its `format_version`, a string: `sweep --json`,
/// the boundary file, `robust --json`, `robust-atlas --json`, `tune --json`.
#[test]
fn every_json_output_starts_with_its_format_version() {
    let dir = tempfile::tempdir().unwrap();
    let (json, boundary) = (dir.path().join("s.json"), dir.path().join("b.json"));
    let (j, b) = (json.to_str().unwrap(), boundary.to_str().unwrap());
    ok(&[
        "sweep",
        "--freq",
        "8",
        "--dcg",
        "0,0.1",
        "--ns",
        "4",
        "--quiet",
        "--json",
        j,
        "--boundary",
        b,
    ]);
    let first = |text: &str| {
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        assert_eq!(v["format_version"], "1", "{}", &text[..text.len().min(80)]);
        let compact = text.split_whitespace().collect::<String>();
        assert!(
            compact.starts_with("{\"format_version\":\"1\","),
            "{}",
            &compact[..60]
        );
    };
    first(&std::fs::read_to_string(&json).unwrap());
    let bt = std::fs::read_to_string(&boundary).unwrap();
    first(&bt);
    let bv: serde_json::Value = serde_json::from_str(&bt).unwrap();
    assert!(bv["points"].is_array());
    let robust = ok(&["robust", "--uniform", "n_r=0.1", "--samples", "4", "--json"]);
    first(&String::from_utf8(robust).unwrap());
    let atlas = ok(&[
        "robust-atlas",
        "--freq",
        "8",
        "--dcg",
        "0",
        "--uniform",
        "n_r=0.1",
        "--samples",
        "3",
        "--json",
    ]);
    first(&String::from_utf8(atlas).unwrap());
    let tune = ok(&["tune", "--settle-s", "4", "--max-bias-deg", "1.2", "--json"]);
    first(&String::from_utf8(tune).unwrap());
}
