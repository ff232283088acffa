//! The paper report: template context and figure data from [`PaperResults`], formatting only.

pub mod findings;
pub mod output_feedback;

use std::path::Path;

use serde::Serialize;

use crate::analysis::Cx;
use crate::figures::Figure;
use crate::figures::{
    BodeData, FinForcingPlot, NyquistData, PoleZeroData, ResponseData, TuningData, bode,
    fin_forcing, nyquist, pole_zero, response, tuning,
};
use crate::kinds::paper::claims::{
    self, CaseKey, ClaimResult, Kind, Metric, Quantity, Signal, Test, Window,
};
use crate::kinds::paper::{
    CaseResult, ControllerKind, Flag, LOOP_RESPONSE_DECADES, LOOP_RESPONSE_POINTS, PaperResults,
    Section, TuningResult,
};
use crate::margins::Margins;
use crate::report::format::{
    factor_db, num, opt, reals, residual, root_list, roots, sci, sci_num, tiny_deg,
};
use crate::report::{FigureFile, ReportError, draw, write_page};
use crate::sim::step::StepFigures;
use crate::tune::TuneStatus;

/// A table row of formatted values.
pub(crate) type Row = Vec<String>;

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
    /// The figure.
    pub figure: FigureFile,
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
    /// Response figure (absent when the controller failed or cases are not drawn).
    pub figure: Option<FigureFile>,
    /// Pole–zero figure (absent when pole–zero maps are not drawn).
    pub pole_zero: Option<FigureFile>,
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
    /// What a reader must know about this case, in words.
    pub flags: Vec<String>,
}

/// One claim row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimRow {
    /// Identifier.
    pub id: String,
    /// Paper case.
    pub case: String,
    /// Statement.
    pub statement: String,
    /// The part of the statement the row measures (empty: all of it).
    pub aspect: String,
    /// What the row tests, when not a plain statement.
    pub kind: String,
    /// The quantity measured.
    pub quantity: String,
    /// The window it is measured over.
    pub window: String,
    /// The test.
    pub test: String,
    /// Measured.
    pub measured: String,
    /// Margin to the test.
    pub margin: String,
    /// "holds", "does not hold", "not evaluated".
    pub verdict: String,
    /// CSS class.
    pub class: String,
    /// What the model shows.
    pub note: String,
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
    /// The figure (absent when there is nothing to draw).
    pub figure: Option<FigureFile>,
    /// The robust tuning beside it (an entry with a `robust` block).
    pub robust: Option<crate::report::robust_tune::RobustTuningContext>,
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
    /// Output points per fin period of the simulations.
    pub points_per_period: usize,
    /// Model.
    pub model: ModelContext,
    /// Fin forcing (absent when not drawn).
    pub fin: Option<FinContext>,
    /// CFD tables 1–3.
    pub cfd: [Vec<Row>; 3],
    /// Zeros.
    pub zeros: Vec<ZeroRow>,
    /// The note under the zeros table ([`findings::zeros_note`]).
    pub zeros_note: String,
    /// The opening findings in words ([`findings::headline_findings`]).
    pub headline: Vec<String>,
    /// The summary's heading.
    pub summary_heading: String,
    /// Where the cases have the fins, in words.
    pub positions: String,
    /// Cases.
    pub cases: Vec<CaseContext>,
    /// Claims.
    pub claims: Vec<ClaimRow>,
    /// The claims about the design model G(z), built from the fin data before any controller.
    pub model_claims: Vec<ClaimRow>,
    /// The claims about the controllers: their runs and loops.
    pub control_claims: Vec<ClaimRow>,
    /// The failing rows by root cause.
    pub claim_causes: Vec<findings::FailureCause>,
    /// Claims summary line.
    pub claims_summary: String,
    /// The one-table summary of the cases.
    pub summary: Vec<SummaryRow>,
    /// The comparison threshold of the tolerance policy \[%\].
    pub compare_pct: String,
    /// The "almost the same" band \[%\].
    pub similar_pct: String,
    /// The "close to the bound" band \[%\].
    pub close_pct: String,
    /// Tuned against the study's weights.
    pub tuning: Vec<TuningContext>,
    /// Loop margins (absent when the section is not drawn).
    pub margins: Option<MarginsContext>,
    /// Output feedback (absent when the section is not drawn).
    pub output_feedback: Option<output_feedback::FeedbackContext>,
}

/// The margins section: one table row and two figures per case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginsContext {
    /// Rows: case, loop, then the margins (see the template's header).
    pub rows: Vec<Row>,
    /// Figures per case.
    pub cases: Vec<MarginFigures>,
    /// The drawn frequency grid, in words.
    pub grid: String,
}

/// The Bode and Nyquist figures of one case's loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginFigures {
    /// Case name (anchor).
    pub name: String,
    /// Case title.
    pub title: String,
    /// Bode figure.
    pub bode: FigureFile,
    /// Nyquist figure.
    pub nyquist: FigureFile,
}

/// Where the fins are, in words (d_cg positive forward).
pub(crate) fn position_words(d_cg: f64) -> &'static str {
    if d_cg > 0.0 {
        "fins forward of the cg"
    } else if d_cg < 0.0 {
        "fins aft of the cg"
    } else {
        "fins at the cg"
    }
}

/// A case in words, as the titles of its pole–zero, Bode and Nyquist figures name it:
/// "Fig. 8: LQR, 6 Hz, fins at the cg (d_cg = 0), n_s = 4".
fn case_heading(c: &CaseResult) -> String {
    let controller = match c.spec.controller {
        ControllerKind::Optimal => "LQR",
        ControllerKind::Inverse => "Inverse control",
    };
    let d = c.spec.d_cg;
    let position = if d == 0.0 {
        "fins at the cg (d_cg = 0)".to_string()
    } else {
        format!(
            "fins {} (d_cg = {d} m)",
            if d > 0.0 { "forward" } else { "aft" }
        )
    };
    format!(
        "{}{controller}, {} Hz, {position}, n_s = {}",
        if c.spec.figure.is_empty() {
            String::new()
        } else {
            format!("{}: ", c.spec.figure)
        },
        c.spec.freq,
        c.spec.n_s
    )
}

fn case_title(c: &CaseResult) -> String {
    format!(
        "{}{} control, f = {} Hz, d_cg = {} m ({}), n_s = {} (T* = {:.4} s)",
        if c.spec.figure.is_empty() {
            String::new()
        } else {
            format!("{}: ", c.spec.figure)
        },
        crate::report::format::capitalize(c.spec.controller.label()),
        c.spec.freq,
        c.spec.d_cg,
        position_words(c.spec.d_cg),
        c.spec.n_s,
        c.sample_period_s
    )
}

/// One row of the summary table at the top of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Anchor of the case.
    pub name: String,
    /// The paper's figure.
    pub figure: String,
    /// Controller.
    pub controller: String,
    /// Design point in words.
    pub design: String,
    /// Zeros of G(z).
    pub zeros: String,
    /// The case's main figure: settling time or tracking error.
    pub key: String,
    /// max |β|.
    pub bias: String,
    /// max |f_y| of one fin.
    pub force: String,
    /// Largest distance of ψ(t) from the line through the samples, after the first two.
    pub ripple: String,
    /// Phase margin, delay margin and |S| peak of the case's loop.
    pub margins: String,
    /// Whether `flags` has any.
    pub has_flags: bool,
    /// Claims about this case: held of checked.
    pub claims: String,
    /// CSS class of the claims cell.
    pub class: String,
    /// Flags, in words.
    pub flags: Vec<String>,
}

fn key_of(c: &CaseResult) -> CaseKey {
    CaseKey {
        controller: c.spec.controller,
        freq: c.spec.freq,
        d_cg: c.spec.d_cg,
        n_s: c.spec.n_s,
    }
}

fn primary_case(q: &Quantity) -> &CaseKey {
    match q {
        Quantity::Value { case, .. } | Quantity::Ratio { case, .. } => case,
    }
}

fn same_key(a: &CaseKey, b: &CaseKey) -> bool {
    a.controller == b.controller
        && (a.freq - b.freq).abs() < 1e-9
        && (a.d_cg - b.d_cg).abs() < 1e-9
        && a.n_s == b.n_s
}

/// The claims about case `c` (counted with their first case) that are close to their bound.
fn close_claims<'a>(
    c: &CaseResult,
    claims: &'a [ClaimResult],
) -> impl Iterator<Item = &'a ClaimResult> {
    let key = key_of(c);
    claims
        .iter()
        .filter(move |cl| cl.close && same_key(primary_case(&cl.quantity), &key))
}

/// The case's flags in words, and the claims about it that are close to their bound.
fn flag_words(c: &CaseResult, claims: &[ClaimResult]) -> Vec<String> {
    let mut out: Vec<String> = c
        .flags
        .iter()
        .map(|f| match *f {
            Flag::Sideslip {
                max_mean_deg,
                max_instantaneous_deg,
                max_mean_yaw_rate_degps,
                limit_deg,
            } => format!(
                "the vehicle leaves the small-motion model: its mean sideslip atan(|v̄|/U) (v̄ the fin-period mean of v) reaches {}°, beyond {}°, with a mean yaw rate up to {}°/s (instantaneous sideslip, the fin-period oscillation included: {}°)",
                num(max_mean_deg, 1),
                num(limit_deg, 0),
                num(max_mean_yaw_rate_degps, 1),
                num(max_instantaneous_deg, 1)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } if max_deg > limit_deg => format!(
                "|β| reaches {}°, beyond the {}° of the CFD data the fin model is fitted to",
                num(max_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } => format!(
                "|β| reaches {}°, near the {}° edge of the CFD data the fin model is fitted to",
                num(max_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::MeanOffset {
                mean_deg,
                setpoint_deg,
            } => format!(
                "the intersample heading averages {}° over the last 5 s while the samples sit at {}°: integral action corrects only the sampled value",
                num(mean_deg, 2),
                num(setpoint_deg, 0)
            ),
            Flag::NearUnreachable { line_m, distance_m } => format!(
                "{} cm from d_cg = {} m, where the unstable yaw mode becomes unreachable from β (the gain grows without bound there)",
                num(distance_m.abs() * 100.0, 1),
                num(line_m, 4)
            ),
        })
        .collect();
    for cl in close_claims(c, claims) {
        let row = claim_row(cl);
        let what = if cl.aspect.is_empty() {
            cl.statement.clone()
        } else {
            format!("{}: {}", cl.statement, cl.aspect)
        };
        out.push(format!(
            "{} ({what}) {} close to its bound: {} against {}",
            cl.id,
            if cl.holds { "holds" } else { "fails" },
            row.measured,
            row.test
        ));
    }
    out
}

/// The loop's phase margin, delay margin (sampled-data where computed, PM/ω_c otherwise, said
/// which) and |S| peak, for the summary; "—" without margins.
fn summary_margins(c: &CaseResult) -> String {
    let Some(m) = c.loop_margins() else {
        return "—".into();
    };
    if !m.closed_loop_stable {
        return "closed loop unstable".into();
    }
    let pm = m
        .phase_margin_deg
        .map_or("PM —".to_string(), |p| format!("PM {}°", num(p, 1)));
    let delay = match c.loop_sampled_delay().and_then(|d| d.delay_s) {
        Some(d) => format!("delay {} s", sci_num(d)),
        None => m.pm_over_crossover_s.map_or("delay —".to_string(), |d| {
            format!("PM/ω_c {} s", sci_num(d))
        }),
    };
    format!("{pm}, {delay}, |S| {}", num(m.sensitivity_peak, 2))
}

fn summary_rows(r: &PaperResults) -> Vec<SummaryRow> {
    r.cases
        .iter()
        .map(|c| {
            let key = key_of(c);
            // The paper's own statements and reasons; what it only implies is judged in the
            // claims table, not counted against the case.
            let mine: Vec<&ClaimResult> = r
                .claims
                .iter()
                .filter(|cl| cl.kind != Kind::Implied)
                .filter(|cl| same_key(primary_case(&cl.quantity), &key))
                .collect();
            let held = mine.iter().filter(|cl| cl.holds).count();
            let m = c.metrics.as_ref();
            let key_figure = match m {
                None => "no controller".to_string(),
                Some(m) => match (&m.step, &m.tracking) {
                    (Some(s), _) => s
                        .settling_time
                        .map_or("not settled within the run".to_string(), |t| {
                            format!("settles in {} s", num(t, 2))
                        }),
                    (None, Some(t)) => {
                        format!(
                            "max |ψ − y_r| {}° over the run",
                            num(t.heading_error_run_deg, 2)
                        )
                    }
                    _ => "—".to_string(),
                },
            };
            // One measure for every case: the distance of ψ(t) from the line through the
            // samples, after the first two samples.
            let ripple = m.map_or("—".to_string(), |m| {
                format!("{}°", num(m.intersample_deg, 3))
            });
            let loop_margins = summary_margins(c);
            let failed: Vec<&str> = mine
                .iter()
                .filter(|cl| cl.evaluated && !cl.holds)
                .map(|cl| cl.id.as_str())
                .collect();
            let flags = flag_labels(c, &r.claims);
            SummaryRow {
                has_flags: !flags.is_empty(),
                name: c.spec.name.clone(),
                figure: case_label(c),
                controller: c.spec.controller.label().into(),
                design: format!(
                    "{} Hz, d_cg = {} m, n_s = {}",
                    c.spec.freq, c.spec.d_cg, c.spec.n_s
                ),
                zeros: roots(
                    &c.design
                        .zeros
                        .iter()
                        .map(|z| Cx { re: z.re, im: z.im })
                        .collect::<Vec<_>>(),
                    4,
                ),
                key: key_figure,
                bias: m.map_or("—".into(), |m| format!("{}°", num(m.max_abs_bias_deg, 2))),
                force: m.map_or("—".into(), |m| {
                    format!("{} N", num(m.max_abs_force_fin, 1))
                }),
                ripple,
                margins: loop_margins,
                claims: if mine.is_empty() {
                    "none checked".into()
                } else if failed.is_empty() {
                    format!("{held} of {} hold", mine.len())
                } else {
                    format!("{held} of {} hold; fail: {}", mine.len(), failed.join(", "))
                },
                class: if mine.is_empty() {
                    ""
                } else if failed.is_empty() {
                    "holds"
                } else {
                    "fails"
                }
                .into(),
                flags,
            }
        })
        .collect()
}

/// The case's flags in a few words each, for the one-page summary (the case's section gives
/// them in full, [`flag_words`]).
fn flag_labels(c: &CaseResult, claims: &[ClaimResult]) -> Vec<String> {
    let mut out: Vec<String> = c
        .flags
        .iter()
        .map(|f| match *f {
            Flag::Sideslip {
                max_mean_deg,
                limit_deg,
                ..
            } => format!(
                "mean sideslip {}° (beyond {}°)",
                num(max_mean_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } => format!(
                "|β| {}°, {} the {}° CFD data",
                num(max_deg, 1),
                if max_deg > limit_deg {
                    "beyond"
                } else {
                    "near"
                },
                num(limit_deg, 0)
            ),
            Flag::MeanOffset {
                mean_deg,
                setpoint_deg,
            } => format!(
                "intersample mean {}° off ψ*",
                num((mean_deg - setpoint_deg).abs(), 2)
            ),
            Flag::NearUnreachable { line_m, distance_m } => format!(
                "{} cm from d_cg = {} m (unstable mode unreachable)",
                num(distance_m.abs() * 100.0, 1),
                num(line_m, 4)
            ),
        })
        .collect();
    let close: Vec<&str> = close_claims(c, claims).map(|cl| cl.id.as_str()).collect();
    if !close.is_empty() {
        out.push(format!("near the bound: {}", close.join(", ")));
    }
    out
}

/// The template context of the paper report.
pub fn context(r: &PaperResults) -> PaperContext {
    build(r).0
}

/// Writes the paper report's figures and page into `dir`; the figures, as listed.
pub fn render(r: &PaperResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let (context, figures) = build(r);
    let placed = crate::report::place(figures.iter().map(|(f, _)| f))?;
    for ((_, fig), file) in figures.iter().zip(&placed) {
        draw(fig, file, dir)?;
    }
    write_page(dir, "paper.html", &context)?;
    Ok(figures.into_iter().map(|(f, _)| f).collect())
}

/// The context and the figures, each with the data it draws.
fn build(r: &PaperResults) -> (PaperContext, Vec<(FigureFile, Figure)>) {
    let mut figures: Vec<(FigureFile, Figure)> = Vec::new();
    let has = |s: Section| r.sections.contains(&s);
    let fin = has(Section::FinForcing).then(|| {
        let f = &r.fin_forcing;
        let file = FigureFile::new(
            "fin-forcing",
            format!(
                "One fin and the fin pair over one period at {} Hz for β = {}; the pair's moment at d_cg = {} m.",
                f.freq,
                f.bias_deg
                    .iter()
                    .map(|b| format!("{b}°"))
                    .collect::<Vec<_>>()
                    .join(", "),
                f.d_cg
            ),
            fin_forcing::SIZE,
        );
        figures.push((
            file.clone(),
            Figure::FinForcing(FinForcingPlot {
                title: format!(
                    "Fin forcing over one period, f = {} Hz (pair moment at d_cg = {} m)",
                    f.freq, f.d_cg
                ),
                bias_deg: f.bias_deg.clone(),
                phase: f.phase.clone(),
                fin_force: f.fin_force.clone(),
                fin_moment: f.fin_moment.clone(),
                pair_force: f.pair_force.clone(),
                pair_moment: f.pair_moment.clone(),
            }),
        ));
        FinContext {
            figure: file,
            means: f
                .bias_deg
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    vec![
                        format!("{b}°"),
                        num(f.mean_fin_force[i], 3),
                        num(f.mean_fin_moment[i], 4),
                    ]
                })
                .collect(),
        }
    });
    // One view for every pole–zero map of the report, so that the maps compare.
    let pz_points: Vec<Cx> = r
        .cases
        .iter()
        .flat_map(|c| {
            let zeros = c.design.zeros.iter().map(|z| Cx { re: z.re, im: z.im });
            zeros
                .chain(c.design.poles.iter().copied())
                .chain(c.closed_loop_poles.iter().copied())
                .collect::<Vec<_>>()
        })
        .collect();
    let pz_range = pole_zero::common_range(&pz_points);
    let cases: Vec<CaseContext> = r
        .cases
        .iter()
        .map(|c| {
            let title = case_title(c);
            let n = &c.spec.name;
            let figure = match (&c.trace, has(Section::Cases)) {
                (Some(trace), true) => {
                    let file = FigureFile::new(n, String::new(), response::SIZE);
                    figures.push((
                        file.clone(),
                        Figure::Response(ResponseData::new(&title, trace)),
                    ));
                    Some(file)
                }
                _ => None,
            };
            let pole_zero = has(Section::PoleZero).then(|| {
                let file = FigureFile::new(&format!("{n}-pz"), title.clone(), pole_zero::SIZE);
                figures.push((
                    file.clone(),
                    Figure::PoleZero(PoleZeroData {
                        title: case_heading(c),
                        range: pz_range,
                        zeros: c
                            .design
                            .zeros
                            .iter()
                            .map(|z| Cx { re: z.re, im: z.im })
                            .collect(),
                        poles: c.design.poles.clone(),
                        closed_loop_poles: c.closed_loop_poles.clone(),
                    }),
                ));
                file
            });
            let mut ctx = case_context(c, title, figure, pole_zero);
            ctx.flags = flag_words(c, &r.claims);
            ctx
        })
        .collect();
    let tuning: Vec<TuningContext> = r
        .tuning
        .iter()
        .map(|t| {
            let figure = match (&t.tuned_trace, &t.reference_trace) {
                (Some(tuned), Some(reference)) => {
                    let sp = &t.spec.specs;
                    let file = FigureFile::new(
                        &format!("tune-{}", t.spec.name),
                        format!(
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
                        tuning::SIZE,
                    );
                    figures.push((
                        file.clone(),
                        Figure::Tuning(Box::new(TuningData::new(
                            format!("{}: tuned and study weights", t.spec.name),
                            tuned,
                            reference,
                            ["tuned", "study"],
                            sp.band,
                            sp.max_bias_deg,
                            sp.settle_s,
                        ))),
                    ));
                    Some(file)
                }
                _ => None,
            };
            let mut ctx = tuning_context(t, figure);
            ctx.robust = t.robust.as_ref().map(|r| {
                let (c, more) = crate::report::robust_tune::context(
                    &t.spec.name,
                    &t.spec.specs,
                    t.spec.robust.as_ref().map(|q| &q.uncertainty),
                    r,
                    t.robust_trace.as_ref(),
                    t.tuned_trace.as_ref(),
                );
                figures.extend(more);
                c
            });
            ctx
        })
        .collect();
    let margins = has(Section::Margins).then(|| margins_context(r, &mut figures));
    let output_feedback = r.output_feedback.as_ref().map(|of| {
        let (c, more) = output_feedback::context(of);
        figures.extend(more.into_iter().map(|(f, d)| (f, Figure::Curves(d))));
        c
    });
    let context = PaperContext {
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
        figure_count: figures.len(),
        points_per_period: r.points_per_period,
        model: model_context(r),
        fin,
        cfd: cfd_tables(r),
        zeros: zero_rows(r),
        zeros_note: findings::zeros_note(r),
        headline: findings::headline_findings(r),
        summary_heading: findings::summary_heading(r),
        positions: findings::positions_sentence(r),
        cases,
        claims: r.claims.iter().map(claim_row).collect(),
        model_claims: r
            .claims
            .iter()
            .filter(|c| about_model(c))
            .map(claim_row)
            .collect(),
        control_claims: r
            .claims
            .iter()
            .filter(|c| !about_model(c))
            .map(claim_row)
            .collect(),
        claim_causes: findings::failure_causes(&r.claims),
        claims_summary: findings::claims_summary(&r.claims, r.claims_left_out),
        summary: summary_rows(r),
        compare_pct: num(claims::COMPARE * 100.0, 0),
        similar_pct: num(claims::SIMILAR * 100.0, 0),
        close_pct: num(claims::CLOSE * 100.0, 0),
        tuning,
        margins,
        output_feedback,
    };
    (context, figures)
}

fn model_context(r: &PaperResults) -> ModelContext {
    let v = &r.model.vehicle;
    let p = |symbol: &str, value: f64, unit: &str| ParamRow {
        symbol: symbol.into(),
        value: num(value, 4),
        unit: unit.into(),
    };
    let matrix = |rows: &[Vec<f64>]| -> Vec<Row> {
        rows.iter()
            .map(|row| row.iter().map(|x| num(*x, 6)).collect())
            .collect()
    };
    ModelContext {
        params: vec![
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
        ],
        a: matrix(&r.model.a.iter().map(|x| x.to_vec()).collect::<Vec<_>>()),
        b0: matrix(&r.model.b0.iter().map(|x| x.to_vec()).collect::<Vec<_>>()),
        poles: root_list(&r.model.open_loop_poles, 4),
        stability: if r.model.directionally_unstable {
            format!(
                "The vehicle is directionally unstable: the open-loop pole at {} lies in the right half-plane, so without control a small yaw disturbance grows.",
                roots(&r.model.unstable_poles, 4)
            )
        } else {
            "The vehicle is directionally stable (no open-loop pole in the right half-plane)."
                .into()
        },
    }
}

fn cfd_tables(r: &PaperResults) -> [Vec<Row>; 3] {
    let fmt_rows = |rows: &[[f64; 5]]| -> Vec<Row> {
        rows.iter()
            .map(|row| {
                let mut out = vec![format!("{}", row[0] as i64)];
                out.extend(row[1..].iter().map(|x| num(*x, 2)));
                out
            })
            .collect()
    };
    [
        r.cfd_tables
            .mean_coefficients
            .iter()
            .map(|row| vec![format!("{}", row[0] as i64), num(row[1], 2), num(row[2], 2)])
            .collect(),
        fmt_rows(&r.cfd_tables.harmonics_bias_0),
        fmt_rows(&r.cfd_tables.harmonics_bias_20),
    ]
}

/// One row per design point, in case order.
fn zero_rows(r: &PaperResults) -> Vec<ZeroRow> {
    let mut rows: Vec<ZeroRow> = Vec::new();
    let mut seen: Vec<(f64, f64, u32)> = Vec::new();
    for c in &r.cases {
        let key = (c.spec.freq, c.spec.d_cg, c.spec.n_s);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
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
        let z: Vec<Cx> = c
            .design
            .zeros
            .iter()
            .map(|z| Cx { re: z.re, im: z.im })
            .collect();
        let paper = &c.spec.paper_zeros;
        rows.push(ZeroRow {
            design: format!(
                "{} Hz, d_cg = {} m, n_s = {}",
                c.spec.freq, c.spec.d_cg, c.spec.n_s
            ),
            cases: names.join(", "),
            paper: if paper.is_empty() {
                "—".into()
            } else {
                reals(paper, 4)
            },
            toolbox: roots(&z, 4),
            max_modulus: num(c.max_zero_modulus, 4),
            verdict: if c.design.nonminimum_phase {
                "nonminimum phase".into()
            } else {
                "minimum phase".into()
            },
            agreement: match c.paper_zero_error {
                None => "—".to_string(),
                Some(e) if e < 5e-4 => "agrees to four decimals".to_string(),
                Some(e) => format!("differs by up to {}", num(e, 4)),
            },
        });
    }
    rows
}

fn case_context(
    c: &CaseResult,
    title: String,
    figure: Option<FigureFile>,
    pole_zero: Option<FigureFile>,
) -> CaseContext {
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
                    design_lines.push(format!("Riccati residual (relative): {}", residual(res)));
                }
                (g.unwrap_or_default(), d.lqr.reason.clone())
            }
            ControllerKind::Inverse => {
                if let Some(ca) = d.inverse.c_a {
                    let zeros = |v: &[Cx]| {
                        if v.is_empty() {
                            "none".to_string()
                        } else {
                            roots(v, 4)
                        }
                    };
                    design_lines.push(format!(
                        "removed zeros: {}; kept zeros: {}; relative degree {}",
                        zeros(&d.inverse.removed_zeros),
                        zeros(&d.inverse.kept_zeros),
                        d.inverse.relative_degree.unwrap_or(0)
                    ));
                    (
                        format!("C_a = [{}]  (y_a = C_a x)", reals(&ca, 6)),
                        d.inverse.reason.clone(),
                    )
                } else {
                    (String::new(), d.inverse.reason.clone())
                }
            }
        };
    CaseContext {
        name: c.spec.name.clone(),
        title,
        controller: c.spec.controller.label().into(),
        figure,
        pole_zero,
        gain,
        closed_loop_poles: roots(&c.closed_loop_poles, 4),
        design_lines,
        metrics: case_metrics(c),
        failure,
        command: format!(
            "bauv simulate --controller {} --freq {} --dcg {} --ns {} --duration {}",
            c.spec.controller.label(),
            c.spec.freq,
            c.spec.d_cg,
            c.spec.n_s,
            c.spec.duration
        ),
        flags: Vec::new(),
    }
}

fn case_metrics(c: &CaseResult) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    let Some(m) = &c.metrics else {
        return rows;
    };
    let mut row = |k: &str, v: String| rows.push(vec![k.to_string(), v]);
    if let Some(s) = &m.step {
        row(
            "±2 % settling time (intersample heading)",
            s.settling_time
                .map_or("not settled within the horizon".into(), |t| {
                    format!("{t:.2} s")
                }),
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
            format!("{}°", sci(s.terminal_sample_error_deg, 1)),
        );
    }
    if let Some(t) = &m.tracking {
        row(
            &format!(
                "max |y_a[k] − y_r[k]|, k ≥ {} (from the relative degree on)",
                t.from_sample
            ),
            tiny_deg(t.sample_error_deg),
        );
        row(
            &format!(
                "max |ψ(t) − y_r(t)|, t ≥ {} s (from sample {} on)",
                num(t.from_sample as f64 * c.sample_period_s, 2),
                t.from_sample
            ),
            format!("{}°", num(t.heading_error_deg, 3)),
        );
        row(
            "max |ψ(t) − y_r(t)| over the whole run",
            format!("{}°", num(t.heading_error_run_deg, 3)),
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
    rows
}

/// The name of a figure of a claim, its unit and how to print a value of it.
fn metric_words(m: &Metric) -> (String, &'static str, fn(f64) -> String) {
    fn d2(x: f64) -> String {
        num(x, 2)
    }
    fn d3(x: f64) -> String {
        num(x, 3)
    }
    fn d4(x: f64) -> String {
        num(x, 4)
    }
    fn sci(x: f64) -> String {
        sci_num(x)
    }
    fn tiny(x: f64) -> String {
        tiny_deg(x).trim_end_matches('°').to_string()
    }
    let (name, unit, show): (&str, &'static str, fn(f64) -> String) = match m {
        Metric::SettlingTime => ("±2 % settling time of the intersample heading", " s", d2),
        Metric::MaxBias => ("max |β|", "°", d2),
        Metric::Ripple => ("heading ripple ψ(t), peak to peak", "°", d3),
        Metric::SampleSetpointError => ("max |ψ[k] − ψ*| over the samples", "°", sci),
        Metric::WrongWay => ("largest heading opposite to ψ*, ψ(t)", "°", d2),
        Metric::FirstSampleHeading => ("ψ[1] towards ψ* (β₀ = 0)", "°", d2),
        Metric::FirstBiasEffect => (
            "heading change C·B_d·β₁ from the first applied bias, towards ψ*",
            "°",
            d2,
        ),
        Metric::Intersample => (
            "largest distance of ψ(t) from the line through the samples",
            "°",
            d3,
        ),
        Metric::IntersampleMeanOffset => ("|mean of ψ(t) − ψ*| over whole fin periods", "°", d3),
        Metric::FinForce => ("max |f_y| of one fin", " N", d2),
        Metric::FinMoment => ("max |m_y| of one fin", " N·m", d3),
        Metric::SampleTrackingError => ("max |y_a[k] − y_r[k]| over the samples", "°", tiny),
        Metric::HeadingTrackingError => {
            ("max |ψ(t) − y_r(t)| (y_r linear between samples)", "°", d2)
        }
        Metric::ModifiedOutputGap => ("max |ψ(t) − y_a(t)|", "°", d2),
        Metric::TrackingErrorShare => (
            "max |ψ − y_r| in the window over max |ψ − y_r| over the run",
            "",
            d3,
        ),
        Metric::PhaseMargin => ("phase margin of the loop broken at β", "°", d2),
        Metric::DiskMargin => ("disk margin α of the loop broken at β", "", d3),
        Metric::SensitivityPeak => ("|S| peak of the loop broken at β", "", d2),
        Metric::SwaySinusoidR2 => (
            "R² of a sinusoid at ω_r fitted to the fin-period means of v(t)",
            "",
            d4,
        ),
        Metric::YawRateSinusoidR2 => (
            "R² of a sinusoid at ω_r fitted to the fin-period means of r(t)",
            "",
            d4,
        ),
        Metric::KeptZeroModeShare => (
            "share of β[k]'s departure from a quadratic trend explained by the kept zero's mode",
            "",
            d3,
        ),
        Metric::PeriodVariation { signal } => (
            match signal {
                Signal::Force => {
                    "largest change of the fin-period mean, min or max of F_y, relative to its peak to peak"
                }
                Signal::Moment => {
                    "largest change of the fin-period mean, min or max of M_z, relative to its peak to peak"
                }
            },
            "",
            sci,
        ),
        Metric::NearestZero { .. } => ("the zero of G(z) nearest to the printed one", "", d4),
        Metric::MaxZeroModulus => ("largest |z| of the zeros of G(z)", "", d4),
        Metric::MinZeroModulus => ("smallest |z| of the zeros of G(z)", "", d4),
        Metric::KeptZeroModulus => ("largest |z| of the zeros the inverse design keeps", "", d4),
    };
    (name.to_string(), unit, show)
}

fn case_words(k: &CaseKey) -> String {
    format!(
        "{}, {} Hz, d_cg = {} m{}",
        k.controller.label(),
        k.freq,
        k.d_cg,
        if k.n_s == 4 {
            String::new()
        } else {
            format!(", n_s = {}", k.n_s)
        }
    )
}

fn window_words(w: &Window) -> String {
    match w {
        Window::Design => "the design model".into(),
        Window::Run => "the whole run".into(),
        Window::FirstInterval => "the first interval (β₀ = 0)".into(),
        Window::SecondInterval => "the second interval".into(),
        Window::FromSample(0) => "every sample".into(),
        Window::FromSample(_) => "from the relative degree on".into(),
        Window::Last(s) => format!("the last {} s", num(*s, 0)),
        Window::First(s) => format!("the first {} s", num(*s, 0)),
        Window::SecondHalf => "the second half of the run".into(),
        Window::LastReferencePeriod => "the last reference period".into(),
    }
}

fn span_words(spans: &[[f64; 2]]) -> String {
    let one = |s: &[f64; 2]| format!("[{}, {}] s", num(s[0], 2), num(s[1], 2));
    match spans {
        [] => String::new(),
        [a] => format!(": t ∈ {}", one(a)),
        [a, b] if a == b => format!(": t ∈ {}", one(a)),
        [a, b] => format!(": t ∈ {} and {}", one(a), one(b)),
        _ => String::new(),
    }
}

/// Whether a claim is about the design model G(z) alone (its zeros), not about a controller.
fn about_model(c: &ClaimResult) -> bool {
    let metric = match &c.quantity {
        Quantity::Value { metric, .. } | Quantity::Ratio { metric, .. } => metric,
    };
    matches!(
        metric,
        Metric::NearestZero { .. }
            | Metric::MaxZeroModulus
            | Metric::MinZeroModulus
            | Metric::KeptZeroModulus
    )
}

fn claim_row(c: &ClaimResult) -> ClaimRow {
    let (metric, window, case, against) = match &c.quantity {
        Quantity::Value {
            metric,
            window,
            case,
        } => (metric, window, case, None),
        Quantity::Ratio {
            metric,
            window,
            case,
            against,
        } => (metric, window, case, Some(against)),
    };
    let (name, unit, show) = metric_words(metric);
    let value = |v: Option<f64>| match v {
        Some(v) => format!("{}{unit}", show(v)),
        None if matches!(metric, Metric::SettlingTime) => "not settled".into(),
        None => "—".into(),
    };
    let (quantity, measured) = match against {
        None => (format!("{name} ({})", case_words(case)), value(c.measured)),
        Some(other) => (
            format!(
                "{name}: {} divided by {}",
                case_words(case),
                case_words(other)
            ),
            format!(
                "{} ({} against {})",
                c.measured.map_or("—".into(), |v| num(v, 3)),
                value(c.operands.first().copied().flatten()),
                value(c.operands.get(1).copied().flatten())
            ),
        ),
    };
    let ratio = against.is_some();
    let limit = |b: f64| {
        if ratio {
            num(b, 2)
        } else {
            format!("{}{unit}", show(b))
        }
    };
    let test = match c.test {
        Test::Printed { value, decimals } => format!(
            "printed {} (±{})",
            num(value, decimals as usize),
            num(c.bound, decimals as usize + 1)
        ),
        Test::Below { bound } => format!("< {}", limit(bound)),
        Test::Above { bound } => format!("> {}", limit(bound)),
        Test::Larger => format!("ratio > {}", num(c.bound, 2)),
        Test::Smaller => format!("ratio < {}", num(c.bound, 2)),
        Test::Similar => format!("ratio within 1 ± {}", num(c.bound, 2)),
    };
    let margin_unit = if ratio || matches!(c.test, Test::Printed { .. }) {
        ""
    } else {
        unit
    };
    let amount = |m: f64| {
        if m.abs() < 1e-3 && m != 0.0 {
            format!("{}{margin_unit}", sci_num(m.abs()))
        } else {
            format!("{}{margin_unit}", num(m.abs(), 3))
        }
    };
    let margin = match (c.evaluated, c.margin) {
        (false, _) => "—".to_string(),
        (true, Some(m)) if c.holds => format!("inside by {}", amount(m)),
        (true, Some(m)) => format!("fails by {}", amount(m)),
        (true, None) if c.holds => "inside".to_string(),
        (true, None) => "fails (not finite)".to_string(),
    };
    let (verdict, class) = match (c.evaluated, c.holds, c.close) {
        (false, _, _) => ("not evaluated", "na"),
        (true, true, true) => ("holds, close to the bound", "close"),
        (true, true, false) => ("holds", "holds"),
        (true, false, true) => ("does not hold, close to the bound", "fails"),
        (true, false, false) => ("does not hold", "fails"),
    };
    let kind = match c.kind {
        Kind::Statement => "",
        Kind::Reason => "the paper's reason",
        Kind::Decomposition => "separates the uncontrolled start",
        Kind::Implied => "implied by the paper, judged against a conventional bound",
    };
    ClaimRow {
        id: c.id.clone(),
        case: c.case.clone(),
        statement: c.statement.clone(),
        aspect: c.aspect.clone(),
        kind: kind.into(),
        quantity,
        window: format!("{}{}", window_words(window), span_words(&c.window_s)),
        test,
        measured: if c.evaluated {
            measured
        } else {
            "needs a case this study does not have".into()
        },
        margin,
        verdict: verdict.into(),
        class: class.into(),
        note: c.note.clone(),
    }
}

fn tuning_context(t: &TuningResult, figure: Option<FigureFile>) -> TuningContext {
    let o = &t.outcome;
    let sp = &t.spec.specs;
    let heading = format!(
        "{}: {} Hz, d_cg = {} m, n_s = {}, {}",
        t.spec.name,
        t.spec.freq,
        t.spec.d_cg,
        t.spec.n_s,
        crate::report::robust_tune::spec_words(sp)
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
            "—".to_string(),
            sci(o.q[i] / o.mu, 4),
            sci(r.q[i] / r.mu, 4),
        ));
    }
    let gains = |g: Option<[f64; 4]>| {
        g.map_or("—".to_string(), |g| {
            g.iter().map(|k| num(*k, 6)).collect::<Vec<_>>().join(", ")
        })
    };
    rows.push(row(
        "K",
        "—".to_string(),
        gains(o.gain),
        gains(t.reference_gain),
    ));
    let poles = |p: &[Cx]| {
        if p.is_empty() {
            "—".to_string()
        } else {
            roots(p, 4)
        }
    };
    rows.push(row(
        "closed-loop poles",
        "—".to_string(),
        poles(&o.closed_loop_poles),
        poles(&t.reference_poles),
    ));
    let req = |v: Option<f64>, unit: &str, digits: usize| {
        v.map_or("—".to_string(), |v| format!("≤ {}{unit}", num(v, digits)))
    };
    let (a, b) = (o.response.as_ref(), t.reference.as_ref());
    let deg = |f: Option<&StepFigures>, g: fn(&StepFigures) -> f64| {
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
    rows.push(row(
        "closed-loop pole radius",
        req(sp.pole_radius, "", 4),
        opt(a.and(o.spectral_radius), 4),
        opt(b.and(t.reference_spectral_radius), 4),
    ));
    let at_least = |v: Option<f64>, unit: &str, digits: usize| {
        v.map_or("—".to_string(), |v| format!("≥ {}{unit}", num(v, digits)))
    };
    let margin = |m: Option<&Margins>, f: fn(&Margins) -> Option<f64>, unit: &str, digits| {
        m.and_then(f)
            .map_or("—".to_string(), |v| format!("{}{unit}", num(v, digits)))
    };
    rows.push(row(
        "phase margin (LQR loop broken at β)",
        at_least(sp.min_phase_margin_deg, "°", 2),
        margin(o.margins.as_ref(), |m| m.phase_margin_deg, "°", 2),
        margin(t.reference_margins.as_ref(), |m| m.phase_margin_deg, "°", 2),
    ));
    rows.push(row(
        "disk margin α (LQR loop broken at β)",
        at_least(sp.min_disk_margin, "", 3),
        margin(o.margins.as_ref(), |m| Some(m.disk_margin), "", 3),
        margin(t.reference_margins.as_ref(), |m| Some(m.disk_margin), "", 3),
    ));
    if o.status == TuneStatus::Infeasible {
        // Nothing was tuned: the outcome holds the study's weights unchanged.
        for r in &mut rows {
            r[2] = "—".to_string();
        }
    }
    TuningContext {
        name: t.spec.name.clone(),
        heading,
        status: status.into(),
        class: class.into(),
        diagnosis: o.explanation(),
        rows,
        figure,
        robust: None,
    }
}

/// Which loop a case's margins refer to, in words.
fn loop_words(c: &CaseResult) -> &'static str {
    match c.spec.controller {
        ControllerKind::Optimal => "LQR loop L(z) = K_a(zI − A_a)⁻¹B_a",
        ControllerKind::Inverse => "inverse controller's feedback loop L(z) = K(zI − A_d)⁻¹B_d",
    }
}

/// A case as a reader names it: the paper's figure ("Fig. 6"), or the case's name when it
/// reproduces no figure.
fn case_label(c: &CaseResult) -> String {
    if c.spec.figure.is_empty() {
        c.spec.name.clone()
    } else {
        c.spec.figure.clone()
    }
}

/// One row of the margins table: case, loop, phase margin, lower and upper gain margins,
/// delay margin, disk margin, |S| and |T| peaks.
fn margin_row(c: &CaseResult, m: &Margins) -> Row {
    let nyquist = std::f64::consts::PI / c.sample_period_s;
    let at = |v: String, w: Option<f64>| match w {
        Some(w) if (w - nyquist).abs() <= 1e-9 * nyquist => format!("{v} at π/T*"),
        Some(w) => format!("{v} at {} rad/s", num(w, 3)),
        None => v,
    };
    let or_none = |v: Option<String>, w: Option<f64>| v.map_or("none".into(), |v| at(v, w));
    let controller: String = match c.spec.controller {
        ControllerKind::Optimal => "LQR".into(),
        ControllerKind::Inverse => "inverse".into(),
    };
    if m.unavailable.is_some() {
        let mut row = vec![case_label(c), controller];
        row.extend(std::iter::repeat_n("withheld".to_string(), 7));
        row.push(
            if m.closed_loop_stable {
                "stable"
            } else {
                "unstable"
            }
            .into(),
        );
        return row;
    }
    vec![
        case_label(c),
        controller,
        or_none(
            m.phase_margin_deg.map(|p| format!("{}°", num(p, 2))),
            m.gain_crossover_rad_s,
        ),
        or_none(
            m.gain_margin_lower.map(|g| factor_db(g, 3)),
            m.phase_crossover_lower_rad_s,
        ),
        or_none(
            m.gain_margin_upper.map(|g| factor_db(g, 3)),
            m.phase_crossover_upper_rad_s,
        ),
        {
            let ideal = match (m.pm_over_crossover_s, m.pm_over_crossover_samples) {
                (Some(s), Some(k)) => format!("{} s ({} samples)", num(s, 4), num(k, 3)),
                _ => "none".into(),
            };
            match c.loop_sampled_delay() {
                Some(sd) => format!(
                    "{}; PM/ω_c {ideal}",
                    match (sd.delay_s, sd.delay_samples) {
                        (Some(s), Some(k)) => format!("{} s ({} samples)", num(s, 4), num(k, 3)),
                        _ => format!("none up to {} s", num(sd.searched_s, 3)),
                    }
                ),
                None => format!("PM/ω_c {ideal}"),
            }
        },
        format!(
            "{}: gain {} to {}, phase ±{}°",
            at(num(m.disk_margin, 3), Some(m.disk_margin_rad_s)),
            num(m.disk_gain_range.0, 3),
            m.disk_gain_range.1.map_or("∞".into(), |g| num(g, 3)),
            num(m.disk_phase_margin_deg, 2)
        ),
        at(
            factor_db(m.sensitivity_peak, 3),
            Some(m.sensitivity_peak_rad_s),
        ),
        at(
            factor_db(m.complementary_sensitivity_peak, 3),
            Some(m.complementary_sensitivity_peak_rad_s),
        ),
        if m.closed_loop_stable {
            "stable".into()
        } else {
            "unstable".into()
        },
    ]
}

/// The margins table and, per case with a loop response, its Bode and Nyquist figures.
fn margins_context(r: &PaperResults, figures: &mut Vec<(FigureFile, Figure)>) -> MarginsContext {
    let mut rows = Vec::new();
    let mut cases = Vec::new();
    for c in &r.cases {
        let Some(m) = c.loop_margins() else {
            continue;
        };
        rows.push(margin_row(c, m));
        let Some(resp) = &c.loop_response else {
            continue;
        };
        let n = &c.spec.name;
        let label = case_label(c);
        let point = format!(
            "{} Hz, d_cg = {} m, n_s = {}",
            c.spec.freq, c.spec.d_cg, c.spec.n_s
        );
        let bode = FigureFile::new(
            &format!("{n}-bode"),
            format!(
                "{label}: Bode plot of the {}, broken at the fin input β ({point}, T* = {} s), up to π/T* = {} rad/s; \
                 green: the gain crossover and the phase margin; red: the gain margins at the phase crossovers; the phase is drawn on the branch where the critical line is −180°; below, |S| and |T| with their exact peaks.",
                loop_words(c),
                num(c.sample_period_s, 4),
                num(std::f64::consts::PI / c.sample_period_s, 3)
            ),
            bode::SIZE,
        );
        figures.push((
            bode.clone(),
            Figure::Bode(BodeData::new(
                format!("{}, loop broken at β", case_heading(c)),
                resp,
                m,
                std::f64::consts::PI / c.sample_period_s,
            )),
        ));
        let data = NyquistData::new(case_heading(c), resp, m);
        let (_, zoom) = nyquist::windows(&data);
        let nyq = FigureFile::new(
            &format!("{n}-nyquist"),
            format!(
                "{label}: Nyquist plot of the same loop, left near −1, right zoomed on −1 (half-width {}, equal scales), \
                 with the unit circle and the disk that the disk margin α = {} keeps L out of (gain {} to {}, phase ±{}°); \
                 the arrows point the way ω rises.",
                sci_num(zoom),
                num(m.disk_margin, 3),
                num(m.disk_gain_range.0, 3),
                m.disk_gain_range.1.map_or("∞".into(), |g| num(g, 3)),
                num(m.disk_phase_margin_deg, 2)
            ),
            nyquist::SIZE,
        );
        figures.push((nyq.clone(), Figure::Nyquist(data)));
        cases.push(MarginFigures {
            name: n.clone(),
            title: case_title(c),
            bode,
            nyquist: nyq,
        });
    }
    MarginsContext {
        rows,
        cases,
        grid: format!(
            "{LOOP_RESPONSE_POINTS} log-spaced frequencies over {LOOP_RESPONSE_DECADES} decades below π/T*"
        ),
    }
}

impl crate::report::Render for super::Kind {
    fn render(results: &PaperResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
        render(results, dir)
    }
}
