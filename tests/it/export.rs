//! `bauv export`: the C compiles cleanly and its check passes for every shape of controller;
//! the compiled controller, loaded as a shared library, closes the loop on the exact discrete
//! model and on the hybrid plant as bauv's own law does, sample by sample; a schedule is
//! verified between its nodes and refused where its interpolated controller fails.

use std::ffi::{CString, c_void};
use std::path::Path;
use std::process::Command;

use bauv::analysis::DesignSpec;
use bauv::control::kalman::{EstimatorForm, Measurement};
use bauv::export::{ExportSpec, Exported, FreqSchedule, Law, RunSpec};
use bauv::feedback::FeedbackSpec;
use bauv::robust::{OnEstimate, Realism, RealisticLqr};
use bauv::sim::{Controller, HybridPlant};
use nalgebra::{RowVector4, Vector3};

use crate::common;

const WARNINGS: [&str; 5] = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"];

fn spec(law: Law, feedback: Option<FeedbackSpec>, schedule: Option<FreqSchedule>) -> ExportSpec {
    ExportSpec {
        design: DesignSpec {
            freq: 8.0,
            d_cg: 0.0,
            n_s: 4,
            ..DesignSpec::default()
        },
        law,
        feedback,
        schedule,
        runs: RunSpec::default(),
        verify_points: 4,
    }
}

fn optimal() -> Law {
    Law::Optimal { setpoint_deg: 15.0 }
}

fn inverse() -> Law {
    Law::Inverse {
        amplitude_deg: 15.0,
        omega_r: 0.2,
    }
}

fn measuring(m: Measurement, form: EstimatorForm) -> Option<FeedbackSpec> {
    Some(FeedbackSpec {
        measurement: m,
        form,
        ..FeedbackSpec::default()
    })
}

/// Every shape: the two laws, the three measurements, both estimator forms, schedules.
fn shapes() -> Vec<(&'static str, ExportSpec)> {
    let sched = Some(FreqSchedule {
        start: 6.0,
        stop: 10.0,
        count: 3,
    });
    vec![
        ("optimal-full", spec(optimal(), None, None)),
        (
            "optimal-psi",
            spec(
                optimal(),
                measuring(Measurement::Psi, EstimatorForm::Current),
                None,
            ),
        ),
        (
            "optimal-psi-r-predictor",
            spec(
                optimal(),
                measuring(Measurement::PsiR, EstimatorForm::Predictor),
                None,
            ),
        ),
        ("inverse-full", spec(inverse(), None, None)),
        (
            "inverse-psi-r",
            spec(
                inverse(),
                measuring(Measurement::PsiR, EstimatorForm::Current),
                None,
            ),
        ),
        ("schedule-full", spec(optimal(), None, sched)),
        (
            "schedule-psi",
            spec(
                optimal(),
                measuring(Measurement::Psi, EstimatorForm::Current),
                sched,
            ),
        ),
    ]
}

fn cc(dir: &Path, args: &[&str]) {
    let out = Command::new("cc")
        .current_dir(dir)
        .args(WARNINGS)
        .args(args)
        .output()
        .expect("the system C compiler `cc` runs");
    assert!(
        out.status.success(),
        "cc {args:?} in {}:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn export_to(spec: &ExportSpec, dir: &Path) -> Exported {
    let e = bauv::export::run(spec).unwrap();
    e.write(dir).unwrap();
    e
}

#[test]
fn every_shape_compiles_cleanly_in_double_and_float_and_its_check_passes() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, spec) in shapes() {
        let dir = tmp.path().join(name);
        let e = export_to(&spec, &dir);
        let mut names = common::files(&dir);
        names.retain(|n| n != ".bauv-report");
        let want = if spec.schedule.is_some() { 6 } else { 5 };
        assert_eq!(names.len(), want, "{name}: {names:?}");
        let header = std::fs::read_to_string(dir.join("bauv_controller.h")).unwrap();
        // Every node's gain, to the bit, in the header.
        for node in &e.export.data.nodes {
            for g in node
                .gain
                .iter()
                .chain(node.inverse.iter().map(|i| &i.markov))
            {
                assert!(
                    header.contains(&format!("{g:?}")),
                    "{name}: {g:?} not in the header"
                );
            }
        }
        assert!(header.is_ascii(), "{name}: the header is ASCII");
        cc(
            &dir,
            &["-O2", "check.c", "bauv_controller.c", "-lm", "-o", "check"],
        );
        let out = Command::new(dir.join("check"))
            .current_dir(&dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains("pass:"),
            "{name}: {text}"
        );
        cc(
            &dir,
            &[
                "-O2",
                "-DBAUV_REAL=float",
                "check.c",
                "bauv_controller.c",
                "-lm",
                "-o",
                "check32",
            ],
        );
        let out = Command::new(dir.join("check32"))
            .current_dir(&dir)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{name} float: {text}");
        // The float build's closed loop stays within 1e-4 of bauv's biases.
        let rel: f64 = text
            .lines()
            .find(|l| l.contains("closed loop"))
            .and_then(|l| l.rsplit('(').next())
            .and_then(|t| t.split_whitespace().next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("{name}: {text}"));
        assert!(rel < 1e-4, "{name}: float closed loop {rel:e}");
        // controller.json reads back to the same numbers.
        let json: bauv::export::ControllerData =
            serde_json::from_str(&std::fs::read_to_string(dir.join("controller.json")).unwrap())
                .unwrap();
        assert_eq!(json, e.export.data, "{name}");
    }
}

#[test]
fn the_rust_twin_chooses_bauvs_biases_on_every_run() {
    for (name, spec) in shapes() {
        let e = bauv::export::run(&spec).unwrap();
        let mut runner: Option<bauv::export::Runner> = None;
        let mut run = String::new();
        let largest = e.rows.iter().map(|r| r.beta.abs()).fold(0.0, f64::max);
        assert!(largest > 1e-4, "{name}: the runs move the fins");
        for r in &e.rows {
            if r.run != run {
                run = r.run.clone();
                runner = Some(bauv::export::Runner::new(&e.export.data));
            }
            let beta = runner.as_mut().unwrap().step_at(r.freq_hz, &r.y, r.psi_ref);
            assert!(
                (beta - r.beta).abs() <= 1e-12 * largest,
                "{name} {} k = {}: {beta} against bauv's {}",
                r.run,
                r.k,
                r.beta
            );
        }
        let runs: std::collections::BTreeSet<&str> =
            e.rows.iter().map(|r| r.run.as_str()).collect();
        let mut want: Vec<String> = vec!["noisy".into(), "step".into()];
        if let Some(s) = spec.schedule {
            want.push("between".into());
            want.extend((0..s.count).map(|i| format!("node-{i}")));
        }
        want.sort();
        let runs: Vec<String> = runs.into_iter().map(String::from).collect();
        assert_eq!(runs, want, "{name}");
        // Every node's numbers are exercised by a run at its frequency.
        for n in &e.export.data.nodes {
            assert!(
                e.rows.iter().any(|r| r.freq_hz == n.freq_hz),
                "{name}: {}",
                n.freq_hz
            );
        }
    }
}

/// The compiled controller, loaded from a shared library.
struct Compiled {
    handle: *mut c_void,
    init: unsafe extern "C" fn(*mut c_void),
    step_at: unsafe extern "C" fn(*mut c_void, f64, *const f64, f64) -> f64,
    state: Vec<u64>,
}

impl Compiled {
    fn load(dir: &Path) -> Compiled {
        cc(
            dir,
            &[
                "-O2",
                "-shared",
                "-fPIC",
                "bauv_controller.c",
                "-o",
                "libbauv_controller.so",
            ],
        );
        let path = CString::new(dir.join("libbauv_controller.so").to_str().unwrap()).unwrap();
        // SAFETY: a library just compiled from bauv_controller.c; the symbols have the
        // header's types.
        unsafe {
            let handle = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
            assert!(!handle.is_null(), "dlopen {}", dir.display());
            let sym = |name: &str| {
                let n = CString::new(name).unwrap();
                let p = libc::dlsym(handle, n.as_ptr());
                assert!(!p.is_null(), "{name} in the library");
                p
            };
            let size = *(sym("bauv_controller_size") as *const usize);
            assert!(
                size >= 7 * 8,
                "the state holds x_I, x̂ and the reference history"
            );
            Compiled {
                handle,
                init: std::mem::transmute::<*mut c_void, unsafe extern "C" fn(*mut c_void)>(sym(
                    "bauv_controller_init",
                )),
                step_at: std::mem::transmute::<
                    *mut c_void,
                    unsafe extern "C" fn(*mut c_void, f64, *const f64, f64) -> f64,
                >(sym("bauv_controller_step_at")),
                state: vec![0; size.div_ceil(8)],
            }
        }
    }

    fn init(&mut self) {
        // SAFETY: the state buffer holds bauv_controller_size bytes, 8-aligned.
        unsafe { (self.init)(self.state.as_mut_ptr().cast()) }
    }

    fn step_at(&mut self, freq: f64, y: &[f64], psi_ref: f64) -> f64 {
        // SAFETY: as above; y holds BAUV_OUTPUTS numbers.
        unsafe { (self.step_at)(self.state.as_mut_ptr().cast(), freq, y.as_ptr(), psi_ref) }
    }
}

impl Drop for Compiled {
    fn drop(&mut self) {
        // SAFETY: the handle came from dlopen.
        unsafe {
            libc::dlclose(self.handle);
        }
    }
}

fn outputs(m: Measurement, x: &Vector3<f64>) -> Vec<f64> {
    match m {
        Measurement::Full => vec![x[0], x[1], x[2]],
        Measurement::Psi => vec![x[2]],
        Measurement::PsiR => vec![x[2], x[1]],
    }
}

/// bauv's own law for an export at its design frequency.
fn own_law(e: &Exported) -> Box<dyn Controller> {
    let spec = &e.export.spec;
    let point = spec.design.analyze().unwrap();
    let kalman = spec.feedback.as_ref().map(|fb| {
        bauv::feedback::filter(&spec.design, &point.model, fb)
            .unwrap()
            .unwrap()
            .unwrap()
    });
    match spec.law {
        Law::Optimal { setpoint_deg } => {
            let gain: RowVector4<f64> = point.lqr.as_ref().unwrap().gain;
            let mut c = RealisticLqr::new(gain, setpoint_deg.to_radians(), Realism::default(), 0);
            if let Some(k) = &kalman {
                c = c.with_estimator(k, &point.model);
            }
            Box::new(c)
        }
        Law::Inverse {
            amplitude_deg,
            omega_r,
        } => {
            let generator = bauv::control::reference::CommandGenerator {
                amplitude: amplitude_deg.to_radians(),
                omega_r,
                ..Default::default()
            };
            let inner = bauv::control::inverse::InverseController::with_generator(
                &point.model,
                point.inverse.as_ref().unwrap(),
                &generator,
                400,
            );
            match &kalman {
                Some(k) => Box::new(OnEstimate::new(
                    inner,
                    k,
                    &point.model,
                    Realism::default(),
                    0,
                )),
                None => Box::new(inner),
            }
        }
    }
}

/// ψ_ref of sample k for bauv's law `law` with preview r.
fn psi_ref(law: &dyn Controller, k: usize, r: usize) -> f64 {
    law.setpoint()
        .or_else(|| law.reference(k + r))
        .unwrap_or(0.0)
}

/// The compiled controller as a law on the hybrid plant.
struct OnPlant<'a> {
    c: &'a mut Compiled,
    freq: f64,
    m: Measurement,
    refs: Vec<f64>,
    betas: Vec<f64>,
}

impl Controller for OnPlant<'_> {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let b = self.c.step_at(self.freq, &outputs(self.m, x), self.refs[k]);
        self.betas.push(b);
        b
    }
}

struct Recorded {
    inner: Box<dyn Controller>,
    betas: Vec<f64>,
}

impl Controller for Recorded {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let b = self.inner.bias(k, x);
        self.betas.push(b);
        b
    }
}

#[test]
fn the_compiled_controller_closes_the_loop_as_bauvs_own_law_does() {
    let tmp = tempfile::tempdir().unwrap();
    let plant = common::plant();
    for (name, spec) in shapes().into_iter().filter(|(_, s)| s.schedule.is_none()) {
        let dir = tmp.path().join(name);
        let e = export_to(&spec, &dir);
        let mut compiled = Compiled::load(&dir);
        let m = e.export.data.measurement;
        let r = e.export.data.preview;
        let f = spec.design.freq;
        let model = spec.design.analyze().unwrap().model;
        // 1. The exact discrete model: both controllers see the same state each sample.
        let mut law = own_law(&e);
        compiled.init();
        let mut x = Vector3::zeros();
        let mut betas = Vec::new();
        for k in 0..80 {
            let ours = law.bias(k, &x);
            let theirs = compiled.step_at(f, &outputs(m, &x), psi_ref(law.as_ref(), k, r));
            betas.push((ours, theirs));
            x = model.A_d * x + model.B_d * ours + model.d;
        }
        let largest = betas.iter().map(|b| b.0.abs()).fold(0.0, f64::max);
        assert!(largest > 1e-4, "{name}");
        for (k, (ours, theirs)) in betas.iter().enumerate() {
            assert!(
                (ours - theirs).abs() <= 1e-12 * largest,
                "{name}, discrete model, k = {k}: C {theirs} against bauv {ours}"
            );
        }
        // 2. The hybrid plant, each loop closed by its own controller.
        let hybrid =
            HybridPlant::new(&plant, &spec.design.fins, spec.design.operating_point(), 5).unwrap();
        let law = own_law(&e);
        let refs: Vec<f64> = (0..200).map(|k| psi_ref(law.as_ref(), k, r)).collect();
        let mut ours = Recorded {
            inner: law,
            betas: Vec::new(),
        };
        hybrid.simulate(&mut ours, 30.0).unwrap();
        compiled.init();
        let mut theirs = OnPlant {
            c: &mut compiled,
            freq: f,
            m,
            refs,
            betas: Vec::new(),
        };
        hybrid.simulate(&mut theirs, 30.0).unwrap();
        assert_eq!(ours.betas.len(), theirs.betas.len());
        let largest = ours.betas.iter().map(|b| b.abs()).fold(0.0, f64::max);
        for (k, (a, b)) in ours.betas.iter().zip(&theirs.betas).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * largest,
                "{name}, hybrid plant, k = {k}: C {b} against bauv {a}"
            );
        }
    }
}

#[test]
fn a_schedule_is_verified_between_its_nodes_and_refused_where_it_fails() {
    let sched = FreqSchedule {
        start: 6.0,
        stop: 10.0,
        count: 3,
    };
    let e = bauv::export::run(&spec(optimal(), None, Some(sched))).unwrap();
    let v = e.verification.as_ref().unwrap();
    assert_eq!(v.points.len(), 3 + 2 * 4);
    assert_eq!(v.points.iter().filter(|p| p.node).count(), 3);
    for p in &v.points {
        assert!(p.spectral_radius < 1.0 && p.disk_margin > 0.0, "{p:?}");
        if p.node {
            // At a node the interpolated controller is the node's design.
            let d = common::point(p.freq_hz, 0.0, 4).lqr.unwrap();
            assert!(
                (p.spectral_radius - d.spectral_radius()).abs() < 1e-9,
                "{p:?}"
            );
        }
    }
    let worst = v.worst();
    assert!(!worst.node);
    assert!(
        v.points
            .iter()
            .filter(|p| !p.node)
            .all(|p| p.spectral_radius <= worst.spectral_radius)
    );
    // The between run is at the worst frequency.
    assert!(
        e.rows
            .iter()
            .any(|r| r.run == "between" && r.freq_hz == worst.freq_hz)
    );
    // Halfway between nodes the gain is the mean of the nodes' gains.
    let mid = e.export.data.at(7.0);
    let (a, b) = (&e.export.data.nodes[0].gain, &e.export.data.nodes[1].gain);
    for j in 0..4 {
        assert!((mid.gain[j] - 0.5 * (a[j] + b[j])).abs() <= 1e-15 * a[j].abs().max(b[j].abs()));
    }
    // Two nodes far apart: the interpolated gain does not stabilize the vehicle between them.
    let wide = FreqSchedule {
        start: 1.0,
        stop: 20.0,
        count: 2,
    };
    let mut s = spec(optimal(), None, Some(wide));
    s.verify_points = 8;
    let err = bauv::export::run(&s).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, bauv::Error::NoSolution { .. }), "{text}");
    assert!(
        text.contains("does not stabilize") && text.contains("spectral radius"),
        "{text}"
    );
}

#[test]
fn the_command_writes_the_folder_and_refuses_what_it_cannot_use() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("c");
    let o = common::bauv(&["export", "--out", out.to_str().unwrap(), "--measure", "psi"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    assert!(common::stdout(&o).contains("measuring psi"));
    assert!(out.join("bauv_controller.h").is_file() && out.join("vectors.csv").is_file());
    // Written again over its own folder.
    let o = common::bauv(&["export", "--out", out.to_str().unwrap()]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    // A folder bauv did not write is never replaced.
    let foreign = tmp.path().join("mine");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "keep").unwrap();
    let o = common::bauv(&["export", "--out", foreign.to_str().unwrap()]);
    assert_eq!(common::code(&o), 2, "{}", common::stderr(&o));
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "keep"
    );
    let o_path = out.to_str().unwrap();
    for (args, option) in [
        (
            vec!["--law", "inverse", "--schedule-freq", "6:10:3"],
            "schedule-freq",
        ),
        (
            vec!["--law", "inverse", "--setpoint-deg", "10"],
            "setpoint-deg",
        ),
        (vec!["--amplitude-deg", "10"], "amplitude-deg"),
        (vec!["--verify-points", "3"], "verify-points"),
        (vec!["--schedule-freq", "6:10"], "schedule-freq"),
        (vec!["--schedule-freq", "10:6:3"], "schedule-freq"),
        (vec!["--schedule-freq", "6:10:1"], "schedule-freq"),
        (vec!["--schedule-freq", "9:12:3"], "freq"),
        (
            vec!["--run-gyro-noise-degps", "0.2"],
            "run-gyro-noise-degps",
        ),
        (vec!["--measure", "psi", "--ltr", "1,10"], "ltr"),
        (vec!["--setpoint-deg", "1e308"], "setpoint-deg"),
        (
            vec!["--measure", "psi", "--sensor-quantization-deg", "1e308"],
            "sensor-quantization-deg",
        ),
        (
            vec!["--measure", "psi,r", "--gyro-noise-degps", "0"],
            "gyro-noise-degps",
        ),
        (
            vec!["--measure", "psi", "--sensor-noise-deg", "-1"],
            "sensor-noise-deg",
        ),
        (
            vec!["--measure", "psi", "--process-noise", "1e308,1e308"],
            "process-noise",
        ),
        (vec!["--law", "inverse", "--tracking", "0.5"], "tracking"),
        (vec!["--tracking", "0.5,0.1"], "tracking"),
        (vec!["--measure", "r,psi"], "measure"),
        (vec!["--duration", "1e9"], "duration"),
    ] {
        let mut all = vec!["export", "--out", o_path];
        all.extend(&args);
        let o = common::bauv(&all);
        let err = common::stderr(&o);
        assert_eq!(common::code(&o), 2, "{args:?}: {err}");
        assert!(err.contains(&format!("--{option}")), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
    // A file is not a folder to write.
    let file = tmp.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    let o = common::bauv(&["export", "--out", file.to_str().unwrap()]);
    assert_eq!(common::code(&o), 2, "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("--out"),
        "{}",
        common::stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    // The folder from before is untouched by the refusals.
    assert!(out.join("controller.json").is_file());
}
