//! The paper report: template context and figure data from [`PaperResults`], formatting only.

mod cases;
mod claim_table;
pub mod findings;
mod margins;
mod model;
pub mod output_feedback;
mod summary;
mod tunings;

use cases::*;
use claim_table::*;
use margins::*;
use model::*;
use summary::*;
use tunings::*;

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

impl crate::report::Render for super::Kind {
    fn render(results: &PaperResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
        render(results, dir)
    }
}
