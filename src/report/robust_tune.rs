//! A robust tuning in a report (paper and robustness kinds alike): the nominal tune's design
//! and the robust one side by side, in words, a table and two figures, formatting only.

use serde::Serialize;

use super::FigureFile;
use super::format::{num, sci, short};
use crate::figures::Figure;
use crate::figures::Scale;
use crate::figures::{CurvesData, TuningData, tuning};
use crate::robust::Uncertainty;
use crate::trace::Trace;
use crate::tune::{RobustTuneOutcome, TuneOutcome, TuneSpecs, TuneStatus};

/// A robust tuning: the nominal tune's design and the robust one side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustTuningContext {
    /// What was done, from the stored request and log.
    pub method: String,
    /// What the robust design buys and costs, from the validated figures.
    pub summary: String,
    /// Rows: (quantity, nominal tune, robust tune).
    pub rows: Vec<[String; 3]>,
    /// The two steps (absent when there is nothing to draw).
    pub step_figure: Option<FigureFile>,
    /// The Pareto front.
    pub front_figure: Option<FigureFile>,
}

/// A probability with its one-sided lower bound, as the tables give it.
fn certified(c: &crate::robust::stats::Certified) -> String {
    format!("{} (≥ {})", num(c.fraction, 4), num(c.lower, 4))
}

/// The context and figures of one robust tuning named `name` with tuning specs `specs`,
/// under `uncertainty`; `robust_trace` and `nominal_trace` are the two steps on the nominal
/// plant (the step figure is drawn when both exist).
pub fn context(
    name: &str,
    sp: &TuneSpecs,
    uncertainty: Option<&Uncertainty>,
    r: &RobustTuneOutcome,
    robust_trace: Option<&Trace>,
    nominal_trace: Option<&Trace>,
) -> (RobustTuningContext, Vec<(FigureFile, Figure)>) {
    let mut figures = Vec::new();
    use crate::tune::RobustTuneStatus;
    let v = &r.validation;
    let (n, rb) = (&v.nominal, &v.robust);
    let conf = num(v.confidence * 100.0, 0);
    let spec_of = |f: &crate::robust::montecarlo::Spec| {
        let op = if f.figure.is_lower_bound() {
            "≥"
        } else {
            "≤"
        };
        format!("{} {op} {}", f.figure.name(), short(f.bound))
    };
    let mut rows: Vec<[String; 3]> = Vec::new();
    let weights = |q: [f64; 4], mu: f64| {
        q.iter()
            .map(|x| sci(x / mu, 3))
            .collect::<Vec<_>>()
            .join(", ")
    };
    rows.push([
        "q / μ".into(),
        weights(r.nominal.q, r.nominal.mu),
        weights(r.robust.q, r.robust.mu),
    ]);
    let settle = |o: &TuneOutcome| {
        o.response
            .as_ref()
            .and_then(|f| f.settling_time)
            .map_or("never".to_string(), |s| format!("{} s", num(s, 3)))
    };
    rows.push([
        "nominal settling time".into(),
        settle(&r.nominal),
        settle(&r.robust),
    ]);
    let bias = |o: &TuneOutcome| {
        o.response.as_ref().map_or("—".to_string(), |f| {
            format!("{}°", num(f.max_abs_bias_deg, 3))
        })
    };
    rows.push(["nominal max |β|".into(), bias(&r.nominal), bias(&r.robust)]);
    let pm = |o: &TuneOutcome| {
        o.margins
            .and_then(|m| m.phase_margin_deg)
            .map_or("—".to_string(), |p| format!("{}°", num(p, 2)))
    };
    rows.push(["nominal phase margin".into(), pm(&r.nominal), pm(&r.robust)]);
    let dm = |o: &TuneOutcome| o.margins.map_or("—".to_string(), |m| num(m.disk_margin, 3));
    rows.push([
        "nominal disk margin α".into(),
        dm(&r.nominal),
        dm(&r.robust),
    ]);
    // NaN is the tuner's word for an infeasible tuning: no weights meet the specs, so no
    // violation is measured.
    let violation = |o: &TuneOutcome| {
        if o.worst_violation.is_finite() {
            num(o.worst_violation, 4)
        } else {
            "— (infeasible)".to_string()
        }
    };
    rows.push([
        "nominal largest normalized violation".into(),
        violation(&r.nominal),
        violation(&r.robust),
    ]);
    rows.push([
        format!("P(stable) ({conf}% lower bound)"),
        certified(&n.stable),
        certified(&rb.stable),
    ]);
    for (a, b) in n.specs.iter().zip(&rb.specs) {
        rows.push([
            format!("P({})", spec_of(&a.spec)),
            certified(&a.holds),
            certified(&b.holds),
        ]);
    }
    rows.push([
        "P(all specs)".into(),
        certified(&n.joint),
        certified(&rb.joint),
    ]);
    let log = &r.scenarios;
    let uncertainty = uncertainty.map_or(String::new(), |u| {
        let items: Vec<String> =
            u.0.iter()
                .map(|u| {
                    let width = if u.param.is_absolute() {
                        format!("{} m", short(u.width))
                    } else {
                        format!("{} %", num(u.width * 100.0, 1))
                    };
                    match u.distribution {
                        crate::robust::Distribution::Uniform => {
                            format!("{} uniform ±{width}", u.param.name())
                        }
                        crate::robust::Distribution::Normal => {
                            format!("{} normal, σ = {width}", u.param.name())
                        }
                    }
                })
                .collect();
        if items.is_empty() {
            "Uncertainty: none. ".to_string()
        } else {
            format!("Uncertainty: {}. ", items.join(", "))
        }
    });
    let method = format!(
        "{uncertainty}Objective: {}{}. Scenario set: {} plants ({}), grown over {} round{} to {}{}; each round's best eight \
         judged on {} analysis plants. Validation: {} plants of the stream of seed {}, which the tuning never saw; \
         each probability with its one-sided Clopper–Pearson {conf}% lower bound.",
        match r.objective {
            crate::tune::Objective::SpecsHold => "maximize P(all specs)",
            crate::tune::Objective::Stable => "maximize P(stable)",
            crate::tune::Objective::MinProbability =>
                "the nominal specs, with P(all specs) at least",
        },
        r.min_probability
            .map_or(String::new(), |p| format!(" {}", short(p))),
        log.initial,
        log.rule,
        log.rounds.len(),
        if log.rounds.len() == 1 { "" } else { "s" },
        log.last,
        if log.worst_cases > 0 {
            format!(" and {} worst-case plants kept stable", log.worst_cases)
        } else {
            String::new()
        },
        log.analysis_samples,
        v.samples,
        v.seed,
    );
    let method = match &r.nominal.feedback {
        None => method,
        Some(f) => format!(
            "{method} Both designs act on the estimate of a Kalman filter from the measured {} ({} form), designed \
             on the nominal model and carried by every sampled vehicle; their margins and pole radii are of the loop \
             with the filter in it.",
            f.measurement.name(),
            f.form.name()
        ),
    };
    let change = |a: f64, b: f64| {
        if b > a {
            "raises"
        } else if b < a {
            "lowers"
        } else {
            "keeps"
        }
    };
    let mut summary = match r.status {
        RobustTuneStatus::NominalNotMet => {
            "The nominal tune does not meet the specs, so no robust design was searched; the table \
             gives the nominal design's probabilities."
                .to_string()
        }
        _ if r.scenarios.rounds.is_empty() => {
            "No parameter is uncertain: the robust design is the nominal one.".to_string()
        }
        _ => format!(
            "On the validation plants the robust design {} P(all specs) from {} to {} ({conf}% lower bounds {} and {}) \
             and {} P(stable) {}. On the nominal model it {}; its phase margin \
             goes from {} to {}, its settling time from {} to {} and its max |β| from {} to {}.",
            change(n.joint.fraction, rb.joint.fraction),
            num(n.joint.fraction, 4),
            num(rb.joint.fraction, 4),
            num(n.joint.lower, 4),
            num(rb.joint.lower, 4),
            change(n.stable.fraction, rb.stable.fraction),
            if n.stable.fraction == rb.stable.fraction {
                format!("at {}", num(rb.stable.fraction, 4))
            } else {
                format!(
                    "from {} to {}",
                    num(n.stable.fraction, 4),
                    num(rb.stable.fraction, 4)
                )
            },
            if r.robust.status == TuneStatus::Met {
                "meets every spec"
            } else {
                "misses a spec"
            },
            pm(&r.nominal),
            pm(&r.robust),
            settle(&r.nominal),
            settle(&r.robust),
            bias(&r.nominal),
            bias(&r.robust),
        ),
    };
    if let (RobustTuneStatus::NotCertified, Some(p)) = (r.status, r.min_probability) {
        summary.push_str(&format!(
            " The required P(all specs) ≥ {} is not certified: the lower bound is {}.",
            short(p),
            num(rb.joint.lower, 4)
        ));
    }
    let [step_stem, front_stem] = crate::kinds::paper::robust_tune_stems(name);
    let step_figure = match (robust_trace, nominal_trace) {
        (Some(robust), Some(nominal)) if !r.scenarios.rounds.is_empty() => {
            let file = FigureFile::new(
                &step_stem,
                format!(
                    "{}° heading step on the nominal plant with the robust weights (blue) and the nominal tune's \
                     (orange); dashed: the set point, the ±{}% band{}.",
                    sp.step_deg,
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
                    format!("{name}: robust and nominal tune"),
                    robust,
                    nominal,
                    ["robust", "nominal tune"],
                    sp.band,
                    sp.max_bias_deg,
                    sp.settle_s,
                ))),
            ));
            Some(file)
        }
        _ => None,
    };
    let front_figure = (!r.front.is_empty()).then(|| {
        use crate::figures::{Panel, Series};
        // The nominal margin in percent of each spec's scale: −100 × the largest violation.
        let x: Vec<f64> = r.front.iter().map(|f| -100.0 * f.nominal_violation).collect();
        let point = |label: &str, o: &TuneOutcome, p: f64| {
            Series::new(label, vec![-100.0 * o.worst_violation], vec![p])
        };
        let panels = vec![
            Panel {
                caption: "P(all specs)".into(),
                x_desc: "nominal margin of the tightest spec [%]".into(),
                y_desc: "P(all specs)".into(),
                series: vec![
                    Series::new(
                        "front (scenario estimate)",
                        x.clone(),
                        r.front.iter().map(|f| f.holds).collect(),
                    ),
                    point("nominal tune (validated)", &r.nominal, n.joint.fraction),
                    point("robust (validated)", &r.robust, rb.joint.fraction),
                ],
                markers: true,
                integer_x: false,
                y_max: Some(1.0),
                scale: Scale::Linear,
                reference_y: None,
                vlines: Vec::new(),
                marks: Vec::new(),
            },
            Panel {
                caption: "P(stable)".into(),
                x_desc: "nominal margin of the tightest spec [%]".into(),
                y_desc: "P(stable)".into(),
                series: vec![
                    Series::new(
                        "front (scenario estimate)",
                        x,
                        r.front.iter().map(|f| f.stable).collect(),
                    ),
                    point("nominal tune (validated)", &r.nominal, n.stable.fraction),
                    point("robust (validated)", &r.robust, rb.stable.fraction),
                ],
                markers: true,
                integer_x: false,
                y_max: Some(1.0),
                scale: Scale::Linear,
                reference_y: None,
                vlines: Vec::new(),
                marks: Vec::new(),
            },
        ];
        let size = crate::figures::curves::size(&panels);
        let file = FigureFile::new(
            &front_stem,
            format!(
                "The trade-off between nominal performance and probability: the designs of the last round not \
                 dominated in (nominal violation, P(all specs)), with their probabilities on its {} scenarios, and \
                 the two designs with their validated probabilities ({} plants).",
                log.last, v.samples
            ),
            size,
        );
        figures.push((
            file.clone(),
            Figure::Curves(CurvesData {
                title: format!("{name}: nominal performance against probability"),
                panels,
            }),
        ));
        file
    });
    (
        RobustTuningContext {
            method,
            summary,
            rows,
            step_figure,
            front_figure,
        },
        figures,
    )
}

/// The specs of a tuning in words ("settle within ±2% by 4.5 s, |β| ≤ 1.05°").
pub(crate) fn spec_words(sp: &TuneSpecs) -> String {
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
    if let Some(v) = sp.min_phase_margin_deg {
        specs.push(format!("phase margin ≥ {v}°"));
    }
    if let Some(v) = sp.min_disk_margin {
        specs.push(format!("disk margin ≥ {v}"));
    }
    format!("{}° step; {}", sp.step_deg, specs.join(", "))
}
