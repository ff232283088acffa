//! HTML reports: tera contexts of already-formatted values, figures beside them, written to a
//! temporary folder and renamed into place so a failed run never leaves a half-written report
//! nor damages an earlier one.

use std::path::{Path, PathBuf};

use serde::Serialize;
use tera::Tera;

use crate::analysis::Cx;
use crate::figures::{self, PoleZeroData, ResponseData, TuningData};
use crate::studies::paper::{CaseResult, PaperResults, TuningResult, Verdict};
use crate::study::{ControllerKind, Section};
use crate::tune::TuneStatus;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Drawing or writing a figure failed.
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
    /// File-system trouble.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A template failed to render.
    #[error("template: {0}")]
    Template(String),
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> ReportError + '_ {
    move |e| ReportError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The templates, compiled into the binary from `templates/`.
pub fn templates() -> Result<Tera, ReportError> {
    let mut tera = Tera::default();
    tera.add_raw_templates(vec![
        ("base.html", include_str!("../templates/base.html")),
        ("paper.html", include_str!("../templates/paper.html")),
        ("atlas.html", include_str!("../templates/atlas.html")),
    ])
    .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    Ok(tera)
}

/// A table cell row of formatted values.
pub type Row = Vec<String>;

/// A parameter of the model section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamRow {
    /// Symbol.
    pub symbol: String,
    /// Value.
    pub value: String,
    /// Unit.
    pub unit: String,
}

/// The model section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelContext {
    /// Parameters.
    pub params: Vec<ParamRow>,
    /// A, formatted.
    pub a: Vec<Row>,
    /// B0, formatted.
    pub b0: Vec<Row>,
    /// Open-loop poles, formatted.
    pub poles: Vec<String>,
    /// Stability statement.
    pub stability: String,
}

/// The fin-forcing section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinContext {
    /// Figure file.
    pub figure: String,
    /// Data file.
    pub data: String,
    /// Caption.
    pub caption: String,
    /// (bias, mean f_y, mean m_y) rows.
    pub means: Vec<Row>,
}

/// The zeros table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroRow {
    /// Design point.
    pub design: String,
    /// Cases at this design point.
    pub cases: String,
    /// Zeros printed in the paper.
    pub paper: String,
    /// Zeros computed here.
    pub toolbox: String,
    /// Largest |z|.
    pub max_modulus: String,
    /// Verdict.
    pub verdict: String,
    /// Agreement with the paper.
    pub agreement: String,
}

/// One case section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseContext {
    /// Anchor name.
    pub name: String,
    /// Title.
    pub title: String,
    /// Controller label.
    pub controller: String,
    /// Response figure (empty when the controller failed).
    pub figure: String,
    /// Its data file.
    pub figure_data: String,
    /// Pole–zero figure.
    pub pole_zero: String,
    /// Its data file.
    pub pole_zero_data: String,
    /// Controller gain line.
    pub gain: String,
    /// Closed-loop poles.
    pub closed_loop_poles: String,
    /// Extra design lines (C_a, removed zeros, Riccati residual).
    pub design_lines: Vec<String>,
    /// (label, value) figures of merit.
    pub metrics: Vec<Row>,
    /// Why the controller could not be designed.
    pub failure: Option<String>,
    /// Command reproducing the full-resolution time series.
    pub command: String,
}

/// One claim row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimRow {
    /// Paper case.
    pub case: String,
    /// Statement.
    pub statement: String,
    /// How it is judged.
    pub criterion: String,
    /// Measured.
    pub measured: String,
    /// "holds", "does not hold", "not evaluated".
    pub verdict: String,
    /// CSS class.
    pub class: String,
}

/// Everything the paper template shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperContext {
    /// Title.
    pub title: String,
    /// Sections, in order (snake_case names).
    pub sections: Vec<String>,
    /// Number of figures on the page.
    pub figure_count: usize,
    /// Model.
    pub model: ModelContext,
    /// Fin forcing.
    pub fin: FinContext,
    /// CFD tables 1–3.
    pub cfd: [Vec<Row>; 3],
    /// Zeros.
    pub zeros: Vec<ZeroRow>,
    /// Statement about the 8 Hz zeros.
    pub zeros_note: String,
    /// Cases.
    pub cases: Vec<CaseContext>,
    /// Claims.
    pub claims: Vec<ClaimRow>,
    /// Claims summary line.
    pub claims_summary: String,
    /// Tuned against the study's weights.
    pub tuning: Vec<TuningContext>,
}

/// One tuning, tuned and reference weights side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuningContext {
    /// Name (anchor).
    pub name: String,
    /// Design point and specs, one line.
    pub heading: String,
    /// "all specs met", "not met", "infeasible".
    pub status: String,
    /// CSS class of the status.
    pub class: String,
    /// The one-line diagnosis when not met.
    pub diagnosis: String,
    /// Rows: (quantity, required, tuned, reference).
    pub rows: Vec<[String; 4]>,
    /// Figure file (empty when there is nothing to draw).
    pub figure: String,
    /// Figure data file.
    pub data: String,
    /// Caption.
    pub caption: String,
}

/// File names of a tuning's figure and its data.
pub fn tuning_files(t: &TuningResult) -> [String; 2] {
    let n = &t.spec.name;
    [format!("tune-{n}.svg"), format!("tune-{n}.json")]
}

fn tuning_context(t: &TuningResult) -> TuningContext {
    let o = &t.outcome;
    let sp = &t.spec.specs;
    let mut specs = Vec::new();
    if let Some(v) = sp.settle_s {
        specs.push(format!("settle within ±{}% by {v} s", sp.band * 100.0));
    }
    if let Some(v) = sp.max_bias_deg {
        specs.push(format!("|β| ≤ {v}°"));
    }
    if let Some(v) = sp.max_undershoot_deg {
        specs.push(format!("wrong-way swing ≤ {v}°"));
    }
    if let Some(v) = sp.pole_radius {
        specs.push(format!("pole radius ≤ {v}"));
    }
    let heading = format!(
        "{}: {} Hz, d_cg = {} m, n_s = {}, {}° step; {}",
        t.spec.name,
        t.spec.freq,
        t.spec.d_cg,
        t.spec.n_s,
        sp.step_deg,
        specs.join(", ")
    );
    let (status, class) = match o.status {
        TuneStatus::Met => ("all specs met", "holds"),
        TuneStatus::NotMet => ("specs not met", "fails"),
        TuneStatus::Infeasible => ("infeasible", "fails"),
        TuneStatus::NoStabilizingDesign => ("no stabilizing design", "fails"),
    };
    let r = &t.reference_weights;
    let settle = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{} s", num(v, 3)));
    let mut rows = Vec::new();
    let row = |a: &str, b: String, c: String, d: String| [a.to_string(), b, c, d];
    for i in 0..4 {
        rows.push(row(
            &format!("q{} / μ", i + 1),
            String::new(),
            format!("{:.4e}", o.q[i] / o.mu),
            format!("{:.4e}", r.q[i] / r.mu),
        ));
    }
    let gains = |g: Option<[f64; 4]>| {
        g.map_or("—".to_string(), |g| {
            g.iter().map(|k| num(*k, 6)).collect::<Vec<_>>().join(", ")
        })
    };
    rows.push(row(
        "K",
        String::new(),
        gains(o.gain),
        gains(t.reference_gain),
    ));
    let poles = |p: &[Cx]| {
        if p.is_empty() {
            "—".to_string()
        } else {
            list(p, 4)
        }
    };
    rows.push(row(
        "closed-loop poles",
        String::new(),
        poles(&o.closed_loop_poles),
        poles(&t.reference_poles),
    ));
    let req = |v: Option<f64>, unit: &str, digits: usize| {
        v.map_or("—".to_string(), |v| format!("≤ {}{unit}", num(v, digits)))
    };
    let (a, b) = (o.response.as_ref(), t.reference.as_ref());
    let deg = |f: Option<&crate::sim::step::StepFigures>,
               g: fn(&crate::sim::step::StepFigures) -> f64| {
        f.map_or("—".to_string(), |f| format!("{}°", num(g(f), 3)))
    };
    rows.push(row(
        "settling time (±band, intersample)",
        req(sp.settle_s, " s", 3),
        a.map_or("—".to_string(), |f| settle(f.settling_time)),
        b.map_or("—".to_string(), |f| settle(f.settling_time)),
    ));
    rows.push(row(
        "max |β|",
        req(sp.max_bias_deg, "°", 3),
        deg(a, |f| f.max_abs_bias_deg),
        deg(b, |f| f.max_abs_bias_deg),
    ));
    rows.push(row(
        "wrong-way swing",
        req(sp.max_undershoot_deg, "°", 3),
        deg(a, |f| f.wrong_way_deg),
        deg(b, |f| f.wrong_way_deg),
    ));
    rows.push(row(
        "overshoot",
        "—".to_string(),
        deg(a, |f| f.overshoot_deg),
        deg(b, |f| f.overshoot_deg),
    ));
    let radius = |r: Option<f64>| r.map_or("—".to_string(), |r| num(r, 4));
    rows.push(row(
        "closed-loop pole radius",
        req(sp.pole_radius, "", 4),
        radius(a.and(o.spectral_radius)),
        radius(b.and(t.reference_spectral_radius)),
    ));
    if o.status == TuneStatus::Infeasible {
        // Nothing was tuned: the outcome holds the study's weights unchanged.
        for r in &mut rows {
            r[2] = "—".to_string();
        }
    }
    let [figure, data] = if t.has_figure() {
        tuning_files(t)
    } else {
        [String::new(), String::new()]
    };
    TuningContext {
        name: t.spec.name.clone(),
        heading,
        status: status.into(),
        class: class.into(),
        diagnosis: t.diagnosis.clone(),
        rows,
        figure,
        data,
        caption: format!(
            "{}° heading step with the tuned weights (blue) and the study's weights (orange), on \
             the continuous plant with {} points per fin period; dashed: the set point, the \
             ±{}% band{}.",
            sp.step_deg,
            t.spec.settings.points_per_period,
            sp.band * 100.0,
            if sp.max_bias_deg.is_some() {
                " and the bias limit"
            } else {
                ""
            }
        ),
    }
}

fn num(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    // "−0.0000" reads as a sign error: drop the sign of zero.
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

/// A tracking error in degrees; values at the rounding floor are machine noise, so they are
/// given as a bound.
pub fn tiny_deg(x: f64) -> String {
    if x < 1e-10 {
        "below 1e-10°".to_string()
    } else {
        format!("{x:.1e}°")
    }
}

fn cx(z: &Cx, digits: usize) -> String {
    if z.im.abs() < 1e-12 {
        num(z.re, digits)
    } else {
        format!(
            "{} {} {}i",
            num(z.re, digits),
            if z.im < 0.0 { "−" } else { "+" },
            num(z.im.abs(), digits)
        )
    }
}

fn list(v: &[Cx], digits: usize) -> String {
    v.iter()
        .map(|z| cx(z, digits))
        .collect::<Vec<_>>()
        .join(", ")
}

/// File names of a case's figures: (response, response data, pole–zero, pole–zero data).
pub fn case_files(case: &CaseResult) -> [String; 4] {
    let n = &case.spec.name;
    [
        format!("{n}.svg"),
        format!("{n}.json"),
        format!("{n}-pz.svg"),
        format!("{n}-pz.json"),
    ]
}

/// The template context of a paper study's results.
pub fn paper_context(r: &PaperResults) -> PaperContext {
    let v = &r.model.vehicle;
    let p = |symbol: &str, value: f64, unit: &str| ParamRow {
        symbol: symbol.into(),
        value: num(value, 4),
        unit: unit.into(),
    };
    let params = vec![
        p("U", v.u, "m/s"),
        p("l", v.length, "m"),
        p("m", v.mass, "kg"),
        p("I_z", v.iz, "kg·m²"),
        p("x_G", v.xg, "m"),
        p("y_G", v.yg, "m"),
        p("Y_v̇", v.y_vdot, "kg"),
        p("Y_ṙ", v.y_rdot, "kg·m"),
        p("Y_v", v.y_v, "kg/m"),
        p("Y_r", v.y_r, "kg"),
        p("N_v̇", v.n_vdot, "kg·m"),
        p("N_ṙ", v.n_rdot, "kg·m²"),
        p("N_v", v.n_v, "kg"),
        p("N_r", v.n_r, "kg·m"),
    ];
    let unstable: Vec<String> = r
        .model
        .open_loop_poles
        .iter()
        .filter(|z| z.re > 1e-12)
        .map(|z| cx(z, 4))
        .collect();
    let model = ModelContext {
        params,
        a: r.model
            .a
            .iter()
            .map(|row| row.iter().map(|x| num(*x, 6)).collect())
            .collect(),
        b0: r
            .model
            .b0
            .iter()
            .map(|row| row.iter().map(|x| num(*x, 6)).collect())
            .collect(),
        poles: r.model.open_loop_poles.iter().map(|z| cx(z, 4)).collect(),
        stability: if r.model.directionally_unstable {
            format!(
                "The vehicle is directionally unstable: the open-loop pole at {} lies in the right half-plane, so without control a small yaw disturbance grows.",
                unstable.join(", ")
            )
        } else {
            "The vehicle is directionally stable (no open-loop pole in the right half-plane)."
                .into()
        },
    };
    let fin = FinContext {
        figure: "fin-forcing.svg".into(),
        data: "fin-forcing.json".into(),
        caption: format!(
            "One fin and the fin pair over one period at {} Hz for β = {}; the pair's moment at d_cg = {} m.",
            r.fin_forcing.freq,
            r.fin_forcing
                .bias_deg
                .iter()
                .map(|b| format!("{b}°"))
                .collect::<Vec<_>>()
                .join(", "),
            r.fin_forcing.d_cg
        ),
        means: r
            .fin_forcing
            .bias_deg
            .iter()
            .enumerate()
            .map(|(i, b)| {
                vec![
                    format!("{b}°"),
                    num(r.fin_forcing.mean_fin_force[i], 3),
                    num(r.fin_forcing.mean_fin_moment[i], 4),
                ]
            })
            .collect(),
    };
    let fmt_rows = |rows: &[[f64; 5]]| -> Vec<Row> {
        rows.iter()
            .map(|row| {
                let mut out = vec![format!("{}", row[0] as i64)];
                out.extend(row[1..].iter().map(|x| num(*x, 2)));
                out
            })
            .collect()
    };
    let cfd = [
        r.cfd_tables
            .mean_coefficients
            .iter()
            .map(|row| vec![format!("{}", row[0] as i64), num(row[1], 2), num(row[2], 2)])
            .collect(),
        fmt_rows(&r.cfd_tables.harmonics_bias_0),
        fmt_rows(&r.cfd_tables.harmonics_bias_20),
    ];

    // Zeros: one row per design point, in case order.
    let mut zeros: Vec<ZeroRow> = Vec::new();
    let mut seen: Vec<(f64, f64, u32)> = Vec::new();
    for c in &r.cases {
        let key = (c.spec.freq, c.spec.d_cg, c.spec.n_s);
        let names: Vec<&str> = r
            .cases
            .iter()
            .filter(|o| (o.spec.freq, o.spec.d_cg, o.spec.n_s) == key)
            .map(|o| {
                if o.spec.figure.is_empty() {
                    o.spec.name.as_str()
                } else {
                    o.spec.figure.as_str()
                }
            })
            .collect();
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let z: Vec<Cx> = c
            .design
            .zeros
            .iter()
            .map(|z| Cx { re: z.re, im: z.im })
            .collect();
        let paper = &c.spec.paper_zeros;
        let agreement = if paper.is_empty() {
            "—".to_string()
        } else {
            let worst = paper
                .iter()
                .map(|p| {
                    z.iter()
                        .map(|z| ((z.re - p).powi(2) + z.im.powi(2)).sqrt())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0f64, f64::max);
            if worst < 5e-4 {
                "agrees to four decimals".to_string()
            } else {
                format!("differs by up to {}", num(worst, 4))
            }
        };
        zeros.push(ZeroRow {
            design: format!(
                "{} Hz, d_cg = {} m, n_s = {}",
                c.spec.freq, c.spec.d_cg, c.spec.n_s
            ),
            cases: names.join(", "),
            paper: if paper.is_empty() {
                "—".into()
            } else {
                paper
                    .iter()
                    .map(|x| num(*x, 4))
                    .collect::<Vec<_>>()
                    .join(", ")
            },
            toolbox: list(&z, 4),
            max_modulus: num(
                z.iter()
                    .map(|z| (z.re * z.re + z.im * z.im).sqrt())
                    .fold(0.0, f64::max),
                4,
            ),
            verdict: if c.design.nonminimum_phase {
                "nonminimum phase".into()
            } else {
                "minimum phase".into()
            },
            agreement,
        });
    }
    let zeros_note = "At 6 Hz the zeros agree with the paper to four decimals. The 8 Hz zeros printed in the paper \
        (0.0965, −1.5548 at d_cg = 0; 1.48, −0.75 at d_cg = 0.15 m) are not reproduced by the paper's published \
        Fourier vectors under any reading tried (orderings of φ, coefficient assignments, time reversal, truncation, \
        speed, frequency); the table shows what those vectors give. The sign pattern and the side of the unit circle \
        agree. The paper calls the d_cg = 0 model minimum phase although one zero lies outside the unit disk: by the \
        usual definition (every zero strictly inside) every case here is nonminimum phase."
        .to_string();

    let mut figure_count = usize::from(r.sections.contains(&Section::FinForcing))
        + r.tuning.iter().filter(|t| t.has_figure()).count();
    let cases: Vec<CaseContext> = r
        .cases
        .iter()
        .map(|c| {
            let files = case_files(c);
            let ok = c.metrics.is_some();
            if ok && r.sections.contains(&Section::Cases) {
                figure_count += 1;
            }
            if r.sections.contains(&Section::PoleZero) {
                figure_count += 1;
            }
            case_context(c, files, ok)
        })
        .collect();
    let claims: Vec<ClaimRow> = r
        .claims
        .iter()
        .map(|c| {
            let (verdict, class) = match c.verdict {
                Verdict::Holds => ("holds", "holds"),
                Verdict::Fails => ("does not hold", "fails"),
                Verdict::NotEvaluated => ("not evaluated", "na"),
            };
            ClaimRow {
                case: c.case.clone(),
                statement: c.statement.clone(),
                criterion: c.criterion.clone(),
                measured: c.measured.clone(),
                verdict: verdict.into(),
                class: class.into(),
            }
        })
        .collect();
    let count = |v: Verdict| r.claims.iter().filter(|c| c.verdict == v).count();
    let claims_summary = format!(
        "{} of {} statements hold in this model, {} do not, {} could not be evaluated.",
        count(Verdict::Holds),
        r.claims.len(),
        count(Verdict::Fails),
        count(Verdict::NotEvaluated)
    );
    PaperContext {
        title: r.title.clone(),
        sections: r
            .sections
            .iter()
            .map(|s| {
                serde_json::to_value(s)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            })
            .collect(),
        figure_count,
        model,
        fin,
        cfd,
        zeros,
        zeros_note,
        cases,
        claims,
        claims_summary,
        tuning: r.tuning.iter().map(tuning_context).collect(),
    }
}

fn case_context(c: &CaseResult, files: [String; 4], ok: bool) -> CaseContext {
    let d = &c.design;
    let mut design_lines = Vec::new();
    let (gain, failure) =
        match c.spec.controller {
            ControllerKind::Optimal => {
                let g = d.lqr.gain.map(|k| {
                format!(
                    "K = [{}]  (β = −K x_a, x_a = (v, r, ψ, x_I), β in rad), Q = diag({}), μ = {}",
                    k.iter().map(|x| num(*x, 6)).collect::<Vec<_>>().join(", "),
                    d.lqr.q.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", "),
                    d.lqr.mu
                )
            });
                if let Some(res) = d.lqr.riccati_residual {
                    // Residuals at the rounding floor differ from machine to machine.
                    design_lines.push(if res < 1e-12 {
                        "Riccati residual (relative): below 1e-12".to_string()
                    } else {
                        format!("Riccati residual (relative): {res:.1e}")
                    });
                }
                (g.unwrap_or_default(), d.lqr.reason.clone())
            }
            ControllerKind::Inverse => {
                if let Some(ca) = d.inverse.c_a {
                    design_lines.push(format!(
                        "removed zeros: {}; kept zeros: {}; relative degree {}",
                        if d.inverse.removed_zeros.is_empty() {
                            "none".into()
                        } else {
                            list(&d.inverse.removed_zeros, 4)
                        },
                        if d.inverse.kept_zeros.is_empty() {
                            "none".into()
                        } else {
                            list(&d.inverse.kept_zeros, 4)
                        },
                        d.inverse.relative_degree.unwrap_or(0)
                    ));
                    (
                        format!(
                            "C_a = [{}]  (y_a = C_a x)",
                            ca.iter().map(|x| num(*x, 6)).collect::<Vec<_>>().join(", ")
                        ),
                        d.inverse.reason.clone(),
                    )
                } else {
                    (String::new(), d.inverse.reason.clone())
                }
            }
        };
    let mut metrics: Vec<Row> = Vec::new();
    if let Some(m) = &c.metrics {
        let mut row = |k: &str, v: String| metrics.push(vec![k.to_string(), v]);
        if let Some(s) = &m.step {
            row(
                "±2 % settling time (intersample heading)",
                s.settling_time
                    .map_or("not within the run".into(), |t| format!("{t:.2} s")),
            );
            row(
                "first-sample heading y[1]",
                format!("{}°", num(s.first_sample_deg, 3)),
            );
            row(
                "largest wrong-way heading",
                format!("{}°", num(s.wrong_way_deg, 3)),
            );
            row("overshoot", format!("{}°", num(s.overshoot_deg, 3)));
            row(
                "heading ripple, last 5 s (peak to peak)",
                format!("{}°", num(s.ripple_deg, 4)),
            );
            row(
                "largest |ψ[k] − ψ*| over the samples of the last 5 s",
                format!("{:.1e}°", s.terminal_sample_error_deg),
            );
        }
        if let Some(t) = &m.tracking {
            row(
                &format!("max |y_a[k] − y_r[k]|, k ≥ {}", t.from_sample),
                tiny_deg(t.sample_error_deg),
            );
            row(
                "max |ψ(t) − y_r(t)|",
                format!("{}°", num(t.heading_error_deg, 3)),
            );
        }
        row("max |β|", format!("{}°", num(m.max_abs_bias_deg, 3)));
        row(
            "intersample deviation of ψ from the sampled line",
            format!("{}°", num(m.intersample_deg, 4)),
        );
        row(
            "max |F_y|, |M_z| of the fin pair",
            format!(
                "{} N, {} N·m",
                num(m.max_abs_force_pair, 1),
                num(m.max_abs_moment_pair, 3)
            ),
        );
        row(
            "max |f_y|, |m_y| of one fin",
            format!(
                "{} N, {} N·m",
                num(m.max_abs_force_fin, 1),
                num(m.max_abs_moment_fin, 3)
            ),
        );
    }
    let [figure, figure_data, pole_zero, pole_zero_data] = files;
    CaseContext {
        name: c.spec.name.clone(),
        title: c.title.clone(),
        controller: c.spec.controller.label().into(),
        figure: if ok { figure } else { String::new() },
        figure_data: if ok { figure_data } else { String::new() },
        pole_zero,
        pole_zero_data,
        gain,
        closed_loop_poles: list(&c.closed_loop_poles, 4),
        design_lines,
        metrics,
        failure,
        command: format!(
            "bauv simulate --controller {} --freq {} --dcg {} --ns {} --duration {}",
            c.spec.controller.label(),
            c.spec.freq,
            c.spec.d_cg,
            c.spec.n_s,
            c.spec.duration
        ),
    }
}

/// What a written report holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The report folder.
    pub dir: PathBuf,
    /// Number of SVG figures.
    pub figures: usize,
}

/// Writes the paper report into `out` (created or replaced as a whole).
pub fn write_paper_report(results: &PaperResults, out: &Path) -> Result<Written, ReportError> {
    let tera = templates()?;
    let context = paper_context(results);
    let html = tera
        .render(
            "paper.html",
            &tera::Context::from_serialize(&context)
                .map_err(|e| ReportError::Template(e.to_string()))?,
        )
        .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    atomic_dir(out, |dir| {
        let mut figures = 0;
        let sections = &results.sections;
        if sections.contains(&Section::FinForcing) {
            figures::fin_forcing_figure(&results.fin_forcing, &dir.join("fin-forcing.svg"))?;
            figures::write_data(&results.fin_forcing, &dir.join("fin-forcing.json"))?;
            figures += 1;
        }
        for c in &results.cases {
            let [svg, json, pz, pz_json] = case_files(c);
            if let (true, Some(resp)) = (sections.contains(&Section::Cases), &c.response) {
                let data = ResponseData::from_response(&c.title, resp);
                figures::response_figure(&data, &dir.join(&svg))?;
                figures::write_data(&data, &dir.join(&json))?;
                figures += 1;
            }
            if sections.contains(&Section::PoleZero) {
                let data = PoleZeroData {
                    title: format!(
                        "{}: {} Hz, d_cg = {} m, n_s = {}",
                        c.spec.name, c.spec.freq, c.spec.d_cg, c.spec.n_s
                    ),
                    zeros: c
                        .design
                        .zeros
                        .iter()
                        .map(|z| Cx { re: z.re, im: z.im })
                        .collect(),
                    poles: c.design.poles.clone(),
                    closed_loop_poles: c.closed_loop_poles.clone(),
                };
                figures::pole_zero_figure(&data, &dir.join(&pz))?;
                figures::write_data(&data, &dir.join(&pz_json))?;
                figures += 1;
            }
        }
        for t in results.tuning.iter().filter(|t| t.has_figure()) {
            let (Some(tuned), Some(reference)) = (&t.tuned_response, &t.reference_response) else {
                continue;
            };
            let [svg, json] = tuning_files(t);
            let data = TuningData::new(
                format!("{}: tuned and study weights", t.spec.name),
                tuned,
                reference,
                ["tuned", "study"],
                t.spec.specs.band,
                t.spec.specs.max_bias_deg,
            );
            figures::tuning_figure(&data, &dir.join(&svg))?;
            figures::write_data(&data, &dir.join(&json))?;
            figures += 1;
        }
        let json = figures::to_rounded_json(results, true)
            .map_err(|e| ReportError::Template(e.to_string()))?;
        write(&dir.join("results.json"), (json + "\n").as_bytes())?;
        write(&dir.join("index.html"), html.as_bytes())?;
        Ok(figures)
    })
    .map(|figures| Written {
        dir: out.to_path_buf(),
        figures,
    })
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(io(path))
}

/// Builds a folder with `fill` in a temporary sibling of `out`, then swaps it into place;
/// on failure the temporary folder is removed and `out` is untouched.
pub fn atomic_dir<T>(
    out: &Path,
    fill: impl FnOnce(&Path) -> Result<T, ReportError>,
) -> Result<T, ReportError> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    let name = out
        .file_name()
        .ok_or_else(|| ReportError::Io {
            path: out.display().to_string(),
            message: "not a folder name".into(),
        })?
        .to_string_lossy()
        .to_string();
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir(&tmp).map_err(io(&tmp))?;
    let value = match fill(&tmp) {
        Ok(v) => v,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    if out.exists() {
        if !out.is_dir() {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(ReportError::Io {
                path: out.display().to_string(),
                message: "exists and is not a folder".into(),
            });
        }
        std::fs::rename(out, &old).map_err(io(out))?;
    }
    if let Err(e) = std::fs::rename(&tmp, out) {
        let _ = std::fs::rename(&old, out);
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(io(out)(e));
    }
    let _ = std::fs::remove_dir_all(&old);
    Ok(value)
}

/// A figure on the atlas page.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureContext {
    /// SVG file.
    pub file: String,
    /// Data file beside it.
    pub data: String,
    /// Caption.
    pub caption: String,
    /// Width and height in px.
    pub size: [u32; 2],
}

/// Everything the atlas template shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AtlasContext {
    /// Title.
    pub title: String,
    /// Number of figures.
    pub figure_count: usize,
    /// Summary sentence.
    pub summary: String,
    /// One map per n_s.
    pub maps: Vec<FigureContext>,
    /// Boundary table: (n_s, points, d_cg range, kinds).
    pub boundary_rows: Vec<Row>,
    /// Zero trajectories.
    pub trajectories: Vec<FigureContext>,
    /// Gains and spectral radius.
    pub gains: Vec<FigureContext>,
    /// The n_s trade-off.
    pub tradeoff: FigureContext,
    /// Trade-off table rows.
    pub tradeoff_rows: Vec<Row>,
}

fn atlas_panels(
    trajectories: &[crate::studies::atlas::Trajectory],
    x_desc: &str,
    scale: f64,
) -> Vec<crate::figures::atlas::Panel> {
    use crate::figures::{Series, atlas::Panel};
    let curve = |t: &crate::studies::atlas::Trajectory, f: &dyn Fn(usize) -> Option<f64>| {
        let (x, y): (Vec<f64>, Vec<f64>) = (0..t.values.len())
            .filter_map(|i| f(i).map(|y| (t.values[i] * scale, y)))
            .unzip();
        Series::new(t.label.clone(), x, y)
    };
    let mut panels: Vec<Panel> = (0..4)
        .map(|k| Panel {
            caption: format!("LQR gain K{} ({})", k + 1, ["v", "r", "ψ", "x_I"][k]),
            x_desc: x_desc.into(),
            y_desc: format!("K{} [{}]", k + 1, ["rad·s/m", "s", "1", "1"][k]),
            series: trajectories
                .iter()
                .map(|t| curve(t, &|i| t.gain[i].map(|g| g[k])))
                .collect(),
            markers: false,
        })
        .collect();
    panels.push(Panel {
        caption: "Closed-loop spectral radius".into(),
        x_desc: x_desc.into(),
        y_desc: "max |λ(A_a − B_a K)|".into(),
        series: trajectories
            .iter()
            .map(|t| curve(t, &|i| t.spectral_radius[i]))
            .collect(),
        markers: false,
    });
    panels.push(Panel {
        caption: "Largest zero modulus".into(),
        x_desc: x_desc.into(),
        y_desc: "max |z|".into(),
        series: trajectories
            .iter()
            .map(|t| {
                curve(t, &|i| {
                    t.zeros[i].iter().map(|z| z.re.hypot(z.im)).reduce(f64::max)
                })
            })
            .collect(),
        markers: false,
    });
    panels
}

/// Writes the atlas report into `out` (created or replaced as a whole).
pub fn write_atlas_report(
    r: &crate::studies::atlas::AtlasResults,
    out: &Path,
) -> Result<Written, ReportError> {
    use crate::figures::{
        Series,
        atlas::{self, Panel},
    };
    let fig = |file: &str, caption: String, size: [u32; 2]| FigureContext {
        file: format!("{file}.svg"),
        data: format!("{file}.json"),
        caption,
        size,
    };
    let maps: Vec<FigureContext> = r
        .maps
        .iter()
        .map(|m| {
            fig(
                &format!("map-ns{}", m.n_s),
                format!(
                    "n_s = {}: max |z| over {} frequencies × {} fin positions; {} boundary points ({} points without a stabilizing LQR solution).",
                    m.n_s,
                    r.freq.len(),
                    r.d_cg.len(),
                    m.boundary.len(),
                    m.failed
                ),
                [820, 620],
            )
        })
        .collect();
    let boundary_rows = r
        .maps
        .iter()
        .map(|m| {
            let worst = m
                .boundary
                .iter()
                .map(|b| (b.modulus - 1.0).abs())
                .fold(0.0, f64::max);
            let (neg, pos) = m.boundary.iter().fold((0, 0), |(n, p), b| {
                if b.zero.re < 0.0 {
                    (n + 1, p)
                } else {
                    (n, p + 1)
                }
            });
            vec![
                m.n_s.to_string(),
                m.boundary.len().to_string(),
                format!("{:.0} %", 100.0 * m.nonminimum_fraction),
                format!("{neg} at z = −1 side, {pos} at z = +1 side"),
                format!("{worst:.1e}"),
            ]
        })
        .collect();
    let ns = r.trajectory_n_s;
    let trajectories = vec![
        fig(
            "zeros-dcg",
            format!("Zeros of G(z) as d_cg varies (n_s = {ns}); squares mark the first d_cg."),
            [620, 620],
        ),
        fig(
            "zeros-freq",
            format!(
                "Zeros of G(z) as the fin frequency varies (n_s = {ns}); squares mark the lowest frequency."
            ),
            [620, 620],
        ),
    ];
    let gains = vec![
        fig(
            "gains-dcg",
            format!(
                "LQR gain, closed-loop spectral radius and largest zero modulus against d_cg (n_s = {ns})."
            ),
            [1200, 1026],
        ),
        fig(
            "gains-freq",
            format!("The same against the fin frequency (n_s = {ns})."),
            [1200, 1026],
        ),
    ];
    let t = &r.tradeoff;
    let tradeoff = fig(
        "tradeoff",
        format!(
            "The n_s trade-off at f = {} Hz, d_cg = {} m: the 15° step, judged on the intersample heading.",
            t.freq, t.d_cg
        ),
        [1200, 696],
    );
    let opt = |v: Option<f64>, d: usize| v.map_or("—".to_string(), |x| num(x, d));
    let tradeoff_rows = (0..t.n_s.len())
        .map(|i| {
            vec![
                t.n_s[i].to_string(),
                num(t.period[i], 4),
                opt(t.settling_time[i], 2),
                opt(t.max_abs_bias_deg[i], 3),
                opt(t.ripple_deg[i], 4),
                opt(t.intersample_deg[i], 4),
                opt(t.wrong_way_deg[i], 3),
            ]
        })
        .collect();
    let context = AtlasContext {
        title: r.title.clone(),
        figure_count: maps.len() + trajectories.len() + gains.len() + 1,
        summary: format!(
            "{} design points (f from {} to {} Hz, d_cg from {} to {} m, n_s ∈ {{{}}}): {} nonminimum phase, {} without a stabilizing LQR solution or with a zero on the unit circle.",
            r.summary.points,
            r.freq.first().copied().unwrap_or(0.0),
            r.freq.last().copied().unwrap_or(0.0),
            r.d_cg.first().copied().unwrap_or(0.0),
            r.d_cg.last().copied().unwrap_or(0.0),
            r.maps
                .iter()
                .map(|m| m.n_s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            r.summary.nonminimum_phase,
            r.summary.failed
        ),
        maps,
        boundary_rows,
        trajectories,
        gains,
        tradeoff,
        tradeoff_rows,
    };
    let tera = templates()?;
    let html = tera
        .render(
            "atlas.html",
            &tera::Context::from_serialize(&context)
                .map_err(|e| ReportError::Template(e.to_string()))?,
        )
        .map_err(|e| ReportError::Template(format!("{e:?}")))?;
    let ns_x: Vec<f64> = t.n_s.iter().map(|&n| n as f64).collect();
    let nscurve = |label: &str, v: &[Option<f64>]| {
        let (x, y): (Vec<f64>, Vec<f64>) = ns_x
            .iter()
            .zip(v)
            .filter_map(|(x, y)| y.map(|y| (*x, y)))
            .unzip();
        Series::new(label, x, y)
    };
    let tradeoff_panels = vec![
        Panel {
            caption: "Settling time (±2 %)".into(),
            x_desc: "n_s".into(),
            y_desc: "time [s]".into(),
            series: vec![nscurve("settling time", &t.settling_time)],
            markers: true,
        },
        Panel {
            caption: "Largest bias angle".into(),
            x_desc: "n_s".into(),
            y_desc: "max |β| [deg]".into(),
            series: vec![nscurve("max |β|", &t.max_abs_bias_deg)],
            markers: true,
        },
        Panel {
            caption: "Steady-state intersample ripple".into(),
            x_desc: "n_s".into(),
            y_desc: "ψ peak to peak [deg]".into(),
            series: vec![nscurve("ripple", &t.ripple_deg)],
            markers: true,
        },
        Panel {
            caption: "Oscillation between switches".into(),
            x_desc: "n_s".into(),
            y_desc: "max |ψ − sampled line| [deg]".into(),
            series: vec![nscurve("intersample deviation", &t.intersample_deg)],
            markers: true,
        },
    ];
    atomic_dir(out, |dir| {
        let mut n = 0;
        for m in &r.maps {
            let name = format!("map-ns{}", m.n_s);
            atlas::zero_map_figure(m, &r.freq, &r.d_cg, &dir.join(format!("{name}.svg")))?;
            figures::write_data(&(m, &r.freq, &r.d_cg), &dir.join(format!("{name}.json")))?;
            n += 1;
        }
        atlas::trajectory_figure(
            &format!("Zeros against d_cg, n_s = {ns}"),
            &r.trajectories_dcg,
            &dir.join("zeros-dcg.svg"),
        )?;
        figures::write_data(&r.trajectories_dcg, &dir.join("zeros-dcg.json"))?;
        atlas::trajectory_figure(
            &format!("Zeros against frequency, n_s = {ns}"),
            &r.trajectories_freq,
            &dir.join("zeros-freq.svg"),
        )?;
        figures::write_data(&r.trajectories_freq, &dir.join("zeros-freq.json"))?;
        let pd = atlas_panels(&r.trajectories_dcg, "d_cg [m]", 1.0);
        atlas::curves_figure(
            "Gains against the fin position",
            &pd,
            &dir.join("gains-dcg.svg"),
        )?;
        figures::write_data(&pd, &dir.join("gains-dcg.json"))?;
        let pf = atlas_panels(&r.trajectories_freq, "f [Hz]", 1.0);
        atlas::curves_figure(
            "Gains against the fin frequency",
            &pf,
            &dir.join("gains-freq.svg"),
        )?;
        figures::write_data(&pf, &dir.join("gains-freq.json"))?;
        atlas::curves_figure(
            "Switching transients against intersample ripple",
            &tradeoff_panels,
            &dir.join("tradeoff.svg"),
        )?;
        figures::write_data(&tradeoff_panels, &dir.join("tradeoff.json"))?;
        n += 5;
        let json =
            figures::to_rounded_json(r, false).map_err(|e| ReportError::Template(e.to_string()))?;
        write(&dir.join("results.json"), (json + "\n").as_bytes())?;
        write(&dir.join("index.html"), html.as_bytes())?;
        Ok(n)
    })
    .map(|figures| Written {
        dir: out.to_path_buf(),
        figures,
    })
}
