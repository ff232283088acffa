//! The export report: the controller's files beside the page (written from the exact text
//! the results store), the answer (what the vehicle gets and how well the C reproduces
//! bauv's loop), the constants, the API, the builds' deviations, the test runs and a
//! schedule's verification between its nodes. Formatting only: every sentence is made from
//! the results it describes.

use std::path::Path;

use serde::Serialize;

use super::results::ExportResults;
use crate::control::kalman::{EstimatorForm, Measurement};
use crate::export::check::Deviation;
use crate::export::vectors::Row;
use crate::export::{ControllerData, c};
use crate::figures::{CurvesData, Figure, Panel, Scale, Series, curves};
use crate::report::format::{num, sci, short};
use crate::report::{FigureFile, ReportError, draw, write_page};
use crate::store;

/// The CFD data's largest bias angle \[deg\]: beyond it the fin model extrapolates.
const CFD_BIAS_DEG: f64 = 20.0;

/// One file of the export, linked from the page.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileLink {
    /// File name.
    pub name: String,
    /// What it holds.
    pub what: String,
}

/// Everything the export template shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportContext {
    /// Title.
    pub title: String,
    /// Number of figures.
    pub figure_count: usize,
    /// The answer, one sentence each.
    pub answer: Vec<String>,
    /// Model-validity flags (empty when every value lies inside the model).
    pub flags: Vec<String>,
    /// The design: (what, value).
    pub design_rows: Vec<Vec<String>>,
    /// The node table's header.
    pub node_header: Vec<String>,
    /// The node table (numbers to 6 significant digits; the header holds them exactly).
    pub node_rows: Vec<Vec<String>>,
    /// The files.
    pub files: Vec<FileLink>,
    /// The API as the header declares it.
    pub api: String,
    /// The builds' deviations: (build, replay, closed loop).
    pub build_rows: Vec<Vec<String>>,
    /// What the replay of the float build says.
    pub float_note: String,
    /// The test runs' figure.
    pub runs: FigureFile,
    /// The schedule's verification: its sentence, figure and table.
    pub schedule: Option<ScheduleContext>,
}

/// A schedule on the page.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScheduleContext {
    /// What was checked and what it found.
    pub sentence: String,
    /// The figure of the frozen-point loops over f.
    pub figure: FigureFile,
    /// The worst points: (what, f, ρ, disk margin, phase margin, settling, max |β|).
    pub rows: Vec<Vec<String>>,
}

fn measured_words(m: Measurement) -> &'static str {
    match m {
        Measurement::Full => "the whole state (v, r, ψ)",
        Measurement::Psi => "the heading ψ only",
        Measurement::PsiR => "the heading ψ and the yaw rate r",
    }
}

fn law_words(c: &ControllerData) -> String {
    if c.law == "inverse" {
        format!(
            "the inverse law (relative degree {}, ψ_ref the reference {} sample{} ahead)",
            c.preview,
            c.preview,
            if c.preview == 1 { "" } else { "s" }
        )
    } else {
        "the optimal law (LQR with integral action)".to_string()
    }
}

/// `x` to six significant digits, trailing zeros dropped.
fn sig(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        let digits = (5 - x.abs().log10().floor() as i64).clamp(0, 9) as usize;
        trim(num(x, digits))
    } else {
        sci(x, 5)
    }
}

/// A decimal without trailing zeros ("6.0000" → "6", "0.5000" → "0.5").
fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn dev_text(d: f64, rel: f64) -> String {
    if d == 0.0 {
        "0 (bit for bit)".into()
    } else {
        format!("{} rad ({} relative)", sci(d, 2), sci(rel, 2))
    }
}

fn build_row(name: &str, d: &Deviation) -> Vec<String> {
    let replay = if d.replay_diverged {
        format!(
            "diverges (a β leaves double range); {} before",
            dev_text(d.replay, d.replay_relative())
        )
    } else {
        dev_text(d.replay, d.replay_relative())
    };
    let closed = if d.closed_loop_diverged {
        "diverges".to_string()
    } else {
        dev_text(d.closed_loop, d.closed_loop_relative())
    };
    vec![
        name.to_string(),
        format!("{} samples: {replay}", d.samples),
        format!("{} samples: {closed}", d.loop_samples),
    ]
}

fn node_table(c: &ControllerData) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec!["f [Hz]".to_string(), "T* [s]".to_string()];
    if c.law == "inverse" {
        header.extend(["C_a".to_string(), "C_a A_d^(r−1) B_d".to_string()]);
    } else {
        header.extend(["K_v", "K_r", "K_ψ", "K_I"].map(String::from));
    }
    if c.estimator_form.is_some() {
        header.push(match c.estimator_form {
            Some(EstimatorForm::Current) => "filter gain M".to_string(),
            _ => "filter gain L".to_string(),
        });
    }
    let rows = c
        .nodes
        .iter()
        .map(|n| {
            let mut row = vec![short(n.freq_hz), sig(n.sample_period_s)];
            match &n.inverse {
                Some(i) => {
                    row.push(format!(
                        "({})",
                        i.rows[0]
                            .iter()
                            .map(|x| sig(*x))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                    row.push(sig(i.markov));
                }
                None => row.extend(n.gain.iter().map(|x| sig(*x))),
            }
            if let Some(e) = &n.estimator {
                row.push(
                    e.gain
                        .iter()
                        .map(|r| r.iter().map(|x| sig(*x)).collect::<Vec<_>>().join(", "))
                        .collect::<Vec<_>>()
                        .join("; "),
                );
            }
            row
        })
        .collect();
    (header, rows)
}

/// The API block of the page, as `bauv_controller.h` declares it.
const API: &str = "typedef struct bauv_controller bauv_controller;   /* defined in the header */
extern const size_t bauv_controller_size;           /* sizeof(bauv_controller) */
void bauv_controller_init(bauv_controller *c);      /* integrator and estimate at zero */
double bauv_controller_step(bauv_controller *c, const double *y, double psi_ref);
double bauv_controller_step_at(bauv_controller *c, double freq_hz, const double *y,
                               double psi_ref);";

fn panel(caption: &str, x: &str, y: &str, series: Vec<Series>, markers: bool) -> Panel {
    Panel {
        caption: caption.to_string(),
        x_desc: x.to_string(),
        y_desc: y.to_string(),
        series,
        markers,
        integer_x: false,
        y_max: None,
        scale: Scale::Linear,
        reference_y: None,
        vlines: Vec::new(),
        marks: Vec::new(),
    }
}

/// The runs' panels: heading and bias of the step and the noisy run.
fn run_panels(rows: &[Row], psi_col: usize) -> Vec<Panel> {
    let series = |run: &str, value: &dyn Fn(&Row) -> f64| {
        let (x, y): (Vec<f64>, Vec<f64>) = rows
            .iter()
            .filter(|r| r.run == run)
            .map(|r| (r.t_s, value(r).to_degrees()))
            .unzip();
        Series::new(run, x, y)
    };
    let mut out = Vec::new();
    for (run, what) in [
        ("step", "from rest, no noise"),
        ("noisy", "with sensor noise"),
    ] {
        out.push(panel(
            &format!("Measured heading, {run} run ({what})"),
            "t [s]",
            "ψ [deg]",
            vec![series(run, &|r| r.y[psi_col])],
            false,
        ));
        out.push(panel(
            &format!("Bias held over each sample, {run} run"),
            "t [s]",
            "β [deg]",
            vec![series(run, &|r| r.beta)],
            true,
        ));
    }
    out
}

fn schedule_context(
    r: &ExportResults,
    add: &mut dyn FnMut(FigureFile, Figure) -> FigureFile,
) -> Option<ScheduleContext> {
    let v = r.verification.as_ref()?;
    let f: Vec<f64> = v.points.iter().map(|p| p.freq_hz).collect();
    let of = |g: &dyn Fn(&crate::export::verify::Point) -> Option<f64>| {
        let (x, y): (Vec<f64>, Vec<f64>) = v
            .points
            .iter()
            .filter_map(|p| g(p).map(|y| (p.freq_hz, y)))
            .unzip();
        vec![Series::new("interpolated controller", x, y)]
    };
    let mut rho = panel(
        "Closed-loop spectral radius (dashed: ρ = 1)",
        "f [Hz]",
        "ρ",
        of(&|p| Some(p.spectral_radius)),
        true,
    );
    rho.reference_y = Some(1.0);
    let panels = vec![
        rho,
        panel(
            "Disk margin at β",
            "f [Hz]",
            "α",
            of(&|p| Some(p.disk_margin)),
            true,
        ),
        panel(
            "Phase margin at β",
            "f [Hz]",
            "PM [deg]",
            of(&|p| p.phase_margin_deg),
            true,
        ),
        panel(
            &format!(
                "Settling time of the {}° step (±{} % band)",
                short(v.step.setpoint_deg),
                short(v.step.band * 100.0)
            ),
            "f [Hz]",
            "time [s]",
            of(&|p| p.settling_s),
            true,
        ),
        panel(
            "Largest bias of the step",
            "f [Hz]",
            "max |β| [deg]",
            of(&|p| Some(p.max_bias_deg)),
            true,
        ),
    ];
    let nodes = v.points.iter().filter(|p| p.node).count();
    let between = v.points.len() - nodes;
    let figure = add(
        FigureFile::new(
            "verification",
            format!(
                "The interpolated controller's frozen-point loop on the exact plant at {} frequencies from {} to {} Hz ({nodes} nodes, {between} between them), against f.",
                v.points.len(),
                short(f[0]),
                short(f[f.len() - 1])
            ),
            curves::size(&panels),
        ),
        Figure::Curves(CurvesData {
            title: "The schedule between its nodes".into(),
            panels,
        }),
    );
    let w = v.worst();
    let unsettled = v.points.iter().filter(|p| p.settling_s.is_none()).count();
    let min_disk = v
        .points
        .iter()
        .min_by(|a, b| a.disk_margin.total_cmp(&b.disk_margin))
        .expect("points");
    let mut sentence = format!(
        "Stable at all {} frequencies checked. The worst between nodes is at {} Hz: spectral radius {}, disk margin {}; the smallest disk margin is {} at {} Hz.",
        v.points.len(),
        trim(num(w.freq_hz, 4)),
        num(w.spectral_radius, 4),
        num(w.disk_margin, 3),
        num(min_disk.disk_margin, 3),
        trim(num(min_disk.freq_hz, 4)),
    );
    if unsettled > 0 {
        sentence.push_str(&format!(
            " At {unsettled} of them the step does not settle within the {} s run.",
            short(v.step.horizon)
        ));
    }
    let row = |what: &str, p: &crate::export::verify::Point| {
        vec![
            what.to_string(),
            trim(num(p.freq_hz, 4)),
            num(p.spectral_radius, 4),
            num(p.disk_margin, 3),
            p.phase_margin_deg.map_or("—".into(), |x| num(x, 1)),
            p.settling_s.map_or("not settled".into(), |x| num(x, 2)),
            num(p.max_bias_deg, 2),
        ]
    };
    let rows = vec![
        row("worst between nodes (largest ρ)", w),
        row("smallest disk margin", min_disk),
    ];
    Some(ScheduleContext {
        sentence,
        figure,
        rows,
    })
}

fn build(
    r: &ExportResults,
    c: &ControllerData,
    rows: &[Row],
) -> (ExportContext, Vec<(FigureFile, Figure)>) {
    let mut figures: Vec<(FigureFile, Figure)> = Vec::new();
    let mut add = |file: FigureFile, fig: Figure| {
        figures.push((file.clone(), fig));
        file
    };
    let psi_col = if c.measurement == Measurement::Full {
        2
    } else {
        0
    };
    let panels = run_panels(rows, psi_col);
    let runs = add(
        FigureFile::new(
            "runs",
            format!(
                "bauv's own loop on the hybrid plant at {} Hz, the runs of vectors.csv: the measured heading and the bias β at every sample.",
                short(c.design_freq_hz)
            ),
            curves::size(&panels),
        ),
        Figure::Curves(CurvesData {
            title: "The test runs".into(),
            panels,
        }),
    );
    let schedule = schedule_context(r, &mut add);
    let n = c.nodes.len();
    let mut answer = vec![format!(
        "The vehicle gets {} measuring {}{}, at f = {} Hz, d_cg = {} m, n_s = {} (T* = {} s){}.",
        law_words(c),
        measured_words(c.measurement),
        match c.estimator_form {
            Some(EstimatorForm::Current) => " through a Kalman filter (current form)",
            Some(EstimatorForm::Predictor) => " through a Kalman filter (predictor form)",
            None => "",
        },
        short(c.design_freq_hz),
        short(c.d_cg_m),
        c.n_s,
        sig(f64::from(c.n_s) / c.design_freq_hz),
        if n > 1 {
            format!(
                ", scheduled over {n} nodes from {} to {} Hz",
                short(c.nodes[0].freq_hz),
                short(c.nodes[n - 1].freq_hz)
            )
        } else {
            String::new()
        }
    )];
    let d = &r.double;
    let replay = if d.replay == 0.0 && !d.replay_diverged {
        format!("bit for bit at all {} samples of the runs", d.samples)
    } else {
        format!(
            "to {} relative at the {} samples of the runs",
            sci(d.replay_relative(), 1),
            d.samples
        )
    };
    answer.push(format!(
        "The double build chooses bauv's β {replay}, and within {} of it (relative) with the step run's loop closed on the exact discrete model instead of bauv's hybrid plant.",
        sci(d.closed_loop_relative(), 1)
    ));
    let f = &r.float;
    answer.push(if f.closed_loop_diverged {
        "A float build's closed loop diverges: fly the double build.".to_string()
    } else {
        format!(
            "A float build's closed loop stays within {} rad of bauv's β ({} of its largest |β|).",
            sci(f.closed_loop, 1),
            sci(f.closed_loop_relative(), 1)
        )
    });
    if let Some(s) = &schedule {
        answer.push(s.sentence.clone());
    }
    let mut flags = Vec::new();
    for (run, v) in [
        ("step", r.step_max_bias_deg),
        ("noisy", r.noisy_max_bias_deg),
    ] {
        if v > CFD_BIAS_DEG {
            flags.push(format!(
                "The {run} run's bias reaches {}°, beyond the CFD data's {}°: the fin model extrapolates there.",
                num(v, 1),
                short(CFD_BIAS_DEG)
            ));
        }
    }
    if let Some(v) = &r.verification {
        for p in v.points.iter().filter(|p| p.max_bias_deg > CFD_BIAS_DEG) {
            flags.push(format!(
                "At {} Hz the step's bias reaches {}°, beyond the CFD data's {}°.",
                trim(num(p.freq_hz, 4)),
                num(p.max_bias_deg, 1),
                short(CFD_BIAS_DEG)
            ));
        }
    }
    for n in c
        .nodes
        .iter()
        .filter(|n| n.gain_status.as_deref() == Some("stabilizing_uncertain"))
    {
        flags.push(format!(
            "The LQR gain at {} Hz is stabilizing but uncertain: its relative error bound is {}, above what the data's rounding leaves.",
            short(n.freq_hz),
            n.gain_error_bound.map_or("unknown".to_string(), |b| sci(b, 1))
        ));
    }
    if !flags.is_empty() {
        answer.push(format!(
            "{} value{} of these runs lie{} outside the model (flagged below).",
            flags.len(),
            if flags.len() == 1 { "" } else { "s" },
            if flags.len() == 1 { "s" } else { "" }
        ));
    }
    let q = &c.q;
    let mut design_rows = vec![
        vec!["law".into(), law_words(c)],
        vec!["measured".into(), measured_words(c.measurement).into()],
        vec!["y (in this order)".into(), c.outputs.join(", ")],
        vec![
            "design point".into(),
            format!(
                "f = {} Hz, d_cg = {} m, n_s = {}",
                short(c.design_freq_hz),
                short(c.d_cg_m),
                c.n_s
            ),
        ],
    ];
    if c.law == "optimal" {
        design_rows.push(vec![
            "weights".into(),
            format!(
                "Q = diag({}, {}, {}, {}), μ = {}",
                short(q[0]),
                short(q[1]),
                short(q[2]),
                short(q[3]),
                short(c.mu)
            ),
        ]);
    }
    design_rows.push(vec!["written by".into(), c.generator.clone()]);
    let (node_header, node_rows) = node_table(c);
    let files = vec![
        FileLink {
            name: "bauv_controller.h".into(),
            what: "the design point, every number as a named constant with its units, the API"
                .into(),
        },
        FileLink {
            name: "bauv_controller.c".into(),
            what: "the controller: C99, no allocation, nothing beyond <stddef.h>".into(),
        },
        FileLink {
            name: "check.c".into(),
            what: "replays vectors.csv and closes the step run's loop on the exact discrete model"
                .into(),
        },
        FileLink {
            name: "vectors.csv".into(),
            what: "bauv's runs: the controller's inputs and bauv's β at every sample".into(),
        },
        FileLink {
            name: "controller.json".into(),
            what: "the same numbers for other languages".into(),
        },
    ];
    let float_note = if f.replay_diverged || f.replay_relative() > 1e-3 {
        format!(
            "The float build's replay {}: it feeds the controller bauv's measurements whatever it answers, so rounding grows through the controller's own dynamics (unstable here), while the closed loop, as on the vehicle, stays close.",
            if f.replay_diverged {
                "diverges".to_string()
            } else {
                format!("drifts to {} relative", sci(f.replay_relative(), 1))
            }
        )
    } else {
        "The float build's replay stays close too: the controller's own dynamics do not amplify its rounding.".to_string()
    };
    let context = ExportContext {
        title: r.title.clone(),
        figure_count: figures.len(),
        answer,
        flags,
        design_rows,
        node_header,
        node_rows,
        files,
        api: API.to_string(),
        build_rows: vec![build_row("double", d), build_row("float", f)],
        float_note,
        runs,
        schedule,
    };
    (context, figures)
}

/// Writes the export's files, figures and page into `dir`; the figures, as listed.
pub fn render(r: &ExportResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let c = r
        .controller()
        .map_err(|e| ReportError::Undrawable(format!("results at {}: {}", e.path, e.message)))?;
    let rows = r
        .rows(&c)
        .map_err(|e| ReportError::Undrawable(format!("results at {}: {}", e.path, e.message)))?;
    let (context, figures) = build(r, &c, &rows);
    let placed = crate::report::place(figures.iter().map(|(f, _)| f))?;
    for ((_, fig), file) in figures.iter().zip(&placed) {
        draw(fig, file, dir)?;
    }
    let files =
        c::files(&c, r.double.closed_loop).map_err(|e| ReportError::Undrawable(e.to_string()))?;
    for (name, text) in [
        ("bauv_controller.h", &files.header),
        ("bauv_controller.c", &files.source),
        ("check.c", &files.check),
        ("vectors.csv", &r.vectors_csv),
        ("controller.json", &r.controller_json),
    ] {
        let path = dir.join(name);
        store::write_plain(&path, text).map_err(store::io_error(&path))?;
    }
    write_page(dir, "export.html", &context)?;
    Ok(figures.into_iter().map(|(f, _)| f).collect())
}

impl crate::report::Render for super::Kind {
    fn render(results: &ExportResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
        render(results, dir)
    }
}
