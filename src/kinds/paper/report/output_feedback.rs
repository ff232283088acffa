//! The output-feedback section of the paper report: the tables, the sentences and the two
//! figures per case of [`crate::kinds::paper::output_feedback`], formatting only. Every sentence
//! is built from the stored results it describes.

use serde::Serialize;

use crate::analysis::Cx;
use crate::control::kalman::Measurement;
use crate::figures::Scale;
use crate::figures::{CurvesData, Panel, Series, curves};
use crate::kinds::paper::ControllerKind;
use crate::kinds::paper::output_feedback::{FeedbackCase, FeedbackLoop, OutputFeedbackResults};
use crate::report::FigureFile;
use crate::report::format::{num, opt, root_list, sci};

/// The section as the template shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeedbackContext {
    /// What is compared and how, from the stored spec.
    pub method: String,
    /// What the paper's design loses when it measures heading only, over the cases.
    pub summary: String,
    /// Why some cases of the study are not shown (inverse cases), if any.
    pub left_out: Option<String>,
    /// Rows of the margins table (see the template's header).
    pub rows: Vec<Vec<String>>,
    /// Rows of the noisy-step table (optimal cases).
    pub step_rows: Vec<Vec<String>>,
    /// Rows of the noisy tracking table (inverse cases).
    pub tracking_rows: Vec<Vec<String>>,
    /// Rows of the robustness table (absent without a Monte Carlo comparison).
    pub robust_rows: Vec<Vec<String>>,
    /// The sampled vehicles, in words.
    pub robust_method: Option<String>,
    /// One per case.
    pub cases: Vec<FeedbackCaseContext>,
}

/// One case: its sentences and figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeedbackCaseContext {
    /// Anchor.
    pub name: String,
    /// Heading.
    pub title: String,
    /// Margins in words.
    pub margins: String,
    /// Loop transfer recovery in words.
    pub recovery: String,
    /// Monte Carlo in words (absent without one).
    pub robust: Option<String>,
    /// The noisy steps.
    pub step: Option<FigureFile>,
    /// The recovery curves.
    pub recovery_figure: Option<FigureFile>,
}

/// The name of a loop in tables, legends and sentences.
pub(crate) fn loop_name(m: Measurement) -> &'static str {
    match m {
        Measurement::Full => "full state",
        Measurement::Psi => "heading only (psi)",
        Measurement::PsiR => "heading and rate (psi,r)",
    }
}

fn title(c: &FeedbackCase) -> String {
    let fig = if c.figure.is_empty() {
        c.name.clone()
    } else {
        c.figure.clone()
    };
    format!(
        "{fig}: {}, {} Hz, d_cg = {} m, n_s = {}",
        match c.controller {
            ControllerKind::Optimal => "LQR",
            ControllerKind::Inverse => "inverse controller",
        },
        crate::report::format::short(c.freq),
        crate::report::format::short(c.d_cg),
        c.n_s
    )
}

fn pm_words(l: &FeedbackLoop) -> String {
    match l.margins.as_ref() {
        None => "none (no loop)".into(),
        Some(m) if m.unavailable.is_some() => "withheld".into(),
        Some(m) => m
            .phase_margin_deg
            .map_or("none (no gain crossover)".into(), |p| {
                format!("{}°", num(p, 1))
            }),
    }
}

fn disk(l: &FeedbackLoop) -> Option<f64> {
    l.margins
        .as_ref()
        .filter(|m| m.unavailable.is_none())
        .map(|m| m.disk_margin)
}

/// The context and figures of the section.
pub fn context(r: &OutputFeedbackResults) -> (FeedbackContext, Vec<(FigureFile, CurvesData)>) {
    let s = &r.spec;
    let mut figures = Vec::new();
    let noise = &s.noise;
    let sets: Vec<&str> = s.measurements.iter().map(|m| m.name()).collect();
    let method = format!(
        "Each case's law (the LQR with integral action, or the inverse controller) acts on the {} estimate of a \
         steady-state Kalman filter (the dual Riccati equation) from the measured {} instead of on the whole state; the filter is designed for heading noise σ_ψ = {}°{}{}, and \
         for a sway force and a yaw moment held over each sample of RMS {} N and {} N·m, and it predicts with the known \
         periodic fin forcing. The margins are of the loop broken at the fin input β with the filter in it (the reference terms of \
         the inverse law stay outside the loop); the full-state row is the case's own loop. The steps run on the continuous plant{}.",
        s.form.name(),
        sets.join(" or "),
        num(noise.heading_noise_deg, 2),
        if noise.quantization_deg > 0.0 {
            format!(" with quantization {}°", num(noise.quantization_deg, 3))
        } else {
            String::new()
        },
        if s.measurements.contains(&Measurement::PsiR) {
            format!(
                " and gyro noise σ_r = {}°/s",
                num(noise.gyro_noise_degps, 2)
            )
        } else {
            String::new()
        },
        num(noise.sway_force_n, 2),
        num(noise.yaw_moment_nm, 2),
        if s.sensor_noise {
            format!(
                " with that sensor noise (seed {}); the full-state law reads the same noisy heading and the exact v and r; \
                 a dash for the settling time means the heading was not within ±{}° of the set point from some time to the end",
                s.noise_seed,
                num(
                    crate::sim::step::DEFAULT_BAND
                        * r.cases.first().map_or(0.0, |c| c.setpoint_deg.abs()),
                    2
                )
            )
        } else {
            " without sensor noise, where each estimate is exact and every step is the full-state one".into()
        }
    );
    let left_out = (r.inverse_cases_left_out > 0).then(|| {
        format!(
            "The study's {} inverse case{} {} not compared here: the inverse law is not an LQR, and its estimator loop is not built.",
            r.inverse_cases_left_out,
            if r.inverse_cases_left_out == 1 { "" } else { "s" },
            if r.inverse_cases_left_out == 1 { "is" } else { "are" }
        )
    });
    let mut rows = Vec::new();
    let mut step_rows = Vec::new();
    let mut tracking_rows = Vec::new();
    let mut robust_rows = Vec::new();
    let mut cases = Vec::new();
    for c in &r.cases {
        let t = title(c);
        for l in &c.loops {
            let m = l.margins.as_ref().filter(|m| m.unavailable.is_none());
            rows.push(vec![
                c.figure.clone(),
                loop_name(l.measurement).to_string(),
                l.reason
                    .clone()
                    .unwrap_or_else(|| opt(l.spectral_radius, 4)),
                opt(l.estimator_spectral_radius, 4),
                m.map_or("—".into(), |_| pm_words(l)),
                opt(m.and_then(|m| m.gain_margin_lower), 3),
                opt(m.and_then(|m| m.gain_margin_upper), 3),
                opt(m.and_then(|m| m.delay_margin_s), 4),
                opt(m.map(|m| m.disk_margin), 3),
                opt(m.map(|m| m.sensitivity_peak), 2),
            ]);
            if c.controller == ControllerKind::Inverse {
                let t = l.tracking.as_ref();
                tracking_rows.push(vec![
                    c.figure.clone(),
                    loop_name(l.measurement).to_string(),
                    t.map_or("—".into(), |t| t.from_sample.to_string()),
                    opt(t.map(|t| t.heading_error_deg), 3),
                    opt(t.map(|t| t.sample_error_deg), 3),
                    opt(t.map(|t| t.max_abs_bias_deg), 3),
                    opt(l.heading_estimate_error_deg, 3),
                ]);
                continue;
            }
            step_rows.push(vec![
                c.figure.clone(),
                loop_name(l.measurement).to_string(),
                opt(l.step.as_ref().and_then(|f| f.settling_time), 2),
                opt(l.step.as_ref().map(|f| f.max_abs_bias_deg), 3),
                opt(l.step.as_ref().map(|f| f.ripple_deg), 3),
                opt(l.heading_estimate_error_deg, 3),
            ]);
            if let Some(rb) = &l.robust {
                robust_rows.push(vec![
                    c.figure.clone(),
                    loop_name(l.measurement).to_string(),
                    format!(
                        "{} [{}, {}]",
                        num(rb.stable.fraction, 3),
                        num(rb.stable.ci95[0], 3),
                        num(rb.stable.ci95[1], 3)
                    ),
                    opt(rb.spectral_radius.p50, 4),
                    opt(rb.spectral_radius.max, 4),
                    opt(rb.phase_margin_deg.p5, 1),
                    opt(rb.phase_margin_deg.p50, 1),
                    opt(rb.disk_margin.p5, 3),
                    opt(rb.disk_margin.p50, 3),
                ]);
            }
        }
        let step = step_figure(c, r, &t).map(|(f, d)| {
            figures.push((f.clone(), d));
            f
        });
        let recovery_figure = recovery_figure(c, &t).map(|(f, d)| {
            figures.push((f.clone(), d));
            f
        });
        cases.push(FeedbackCaseContext {
            name: c.name.clone(),
            title: t,
            margins: margins_sentence(c),
            recovery: recovery_sentence(c),
            robust: robust_sentence(c),
            step,
            recovery_figure,
        });
    }
    let robust_method = s.robust.as_ref().map(|rb| {
        let params: Vec<String> = rb
            .uncertainty
            .0
            .iter()
            .map(|u| {
                format!(
                    "{} {} {}",
                    u.param.name(),
                    match u.distribution {
                        crate::robust::Distribution::Uniform => "±",
                        crate::robust::Distribution::Normal => "σ",
                    },
                    if u.param.is_absolute() {
                        format!("{} m", crate::report::format::short(u.width))
                    } else {
                        format!("{} %", num(u.width * 100.0, 1))
                    }
                )
            })
            .collect();
        format!(
            "Each optimal case's loops, their nominal designs (gain and filter designed on the nominal model) on the same \
             {} sampled vehicles (seed {}; {}), each discretized exactly; stability of the whole loop, and the margins over \
             the stable samples. The inverse cases have no Monte Carlo here, nor recovery curves (both are of the LQR loop).",
            rb.samples,
            rb.seed,
            if params.is_empty() {
                "no parameter uncertain".to_string()
            } else {
                params.join(", ")
            }
        )
    });
    let summary = summary_sentence(r);
    (
        FeedbackContext {
            method,
            summary,
            left_out,
            rows,
            step_rows,
            tracking_rows,
            robust_rows,
            robust_method,
            cases,
        },
        figures,
    )
}

/// The loops of a case by measured set.
fn find(c: &FeedbackCase, m: Measurement) -> Option<&FeedbackLoop> {
    c.loops.iter().find(|l| l.measurement == m)
}

fn margins_sentence(c: &FeedbackCase) -> String {
    let Some(full) = find(c, Measurement::Full) else {
        return String::new();
    };
    if let Some(reason) = &full.reason {
        return format!("No design at this point: {reason}.");
    }
    let mut parts = Vec::new();
    for l in c
        .loops
        .iter()
        .filter(|l| l.measurement != Measurement::Full)
    {
        match &l.reason {
            Some(reason) => parts.push(format!(
                "{}: no filter ({reason})",
                loop_name(l.measurement)
            )),
            None => parts.push(format!(
                "{} a phase margin of {} and a disk margin of {}",
                match l.measurement {
                    Measurement::Psi => "measuring heading only, the loop has",
                    _ => "with heading and rate,",
                },
                pm_words(l),
                opt(disk(l), 3)
            )),
        }
    }
    format!(
        "With the full state the loop has a phase margin of {} and a disk margin of {}; {}.",
        pm_words(full),
        opt(disk(full), 3),
        parts.join("; ")
    )
}

fn recovery_sentence(c: &FeedbackCase) -> String {
    if c.recovery.is_empty() {
        return String::new();
    }
    let Some(full_disk) = find(c, Measurement::Full).and_then(disk) else {
        return String::new();
    };
    let mut parts = Vec::new();
    for curve in &c.recovery {
        let with: Vec<(f64, f64, Option<f64>)> = curve
            .points
            .iter()
            .filter_map(|p| Some((p.q, p.disk_margin?, p.loop_gap)))
            .collect();
        let (Some(first), Some(last)) = (with.first(), with.last()) else {
            parts.push(format!(
                "with {} no filter exists over the q values",
                loop_name(curve.measurement)
            ));
            continue;
        };
        let best = with
            .iter()
            .fold(*first, |b, p| if p.1 > b.1 { *p } else { b });
        let end = if (last.1 - full_disk).abs() <= 0.01 * full_disk {
            format!(", the full state's {} to within 1 %", num(full_disk, 3))
        } else {
            format!(
                ", {} % of the full state's {}",
                num(100.0 * last.1 / full_disk, 0),
                num(full_disk, 3)
            )
        };
        let gap = last.2.map_or(String::new(), |g| {
            format!(" (loop gap max |L_LQG − L|/|1 + L| {} there)", num(g, 3))
        });
        let peak = if best.0 != first.0 && best.0 != last.0 {
            format!(
                "; on the way it peaks at {} (q = {})",
                num(best.1, 3),
                sci(best.0, 1)
            )
        } else {
            String::new()
        };
        parts.push(format!(
            "with {} the disk margin goes from {} at q = {} to {} at q = {}{end}{gap}{peak}",
            loop_name(curve.measurement),
            num(first.1, 3),
            sci(first.0, 1),
            num(last.1, 3),
            sci(last.0, 1)
        ));
    }
    let zeros = if c.zeros_outside.is_empty() {
        "G(z) has no zero outside the unit circle".to_string()
    } else {
        format!(
            "G(z) has the zero{} {} outside the unit circle, and with heading only the estimator poles tend to {}",
            if c.zeros_outside.len() == 1 { "" } else { "s" },
            list(&c.zeros_outside),
            list(&c.recovery_limit_poles)
        )
    };
    format!(
        "Loop transfer recovery (fictitious input noise q B_d B_dᵀ in the filter): {}. {}.",
        parts.join("; "),
        crate::report::format::capitalize(&zeros)
    )
}

fn list(v: &[Cx]) -> String {
    root_list(v, 4).join(", ")
}

fn robust_sentence(c: &FeedbackCase) -> Option<String> {
    let parts: Vec<String> = c
        .loops
        .iter()
        .filter_map(|l| {
            let rb = l.robust.as_ref()?;
            Some(format!(
                "{} {} of {} stable (5 % phase margin {})",
                loop_name(l.measurement),
                rb.stable.count,
                rb.stable.of,
                rb.phase_margin_deg
                    .p5
                    .map_or("—".to_string(), |p| format!("{}°", num(p, 1)))
            ))
        })
        .collect();
    (!parts.is_empty()).then(|| format!("On the sampled vehicles: {}.", parts.join("; ")))
}

/// What heading-only measurement costs the LQR design, over the cases.
fn summary_sentence(r: &OutputFeedbackResults) -> String {
    let mut losses: Vec<(String, f64, f64, f64, f64)> = Vec::new();
    for c in r
        .cases
        .iter()
        .filter(|c| c.controller == ControllerKind::Optimal)
    {
        if let (Some(full), Some(psi)) = (find(c, Measurement::Full), find(c, Measurement::Psi))
            && let (Some(fd), Some(pd)) = (disk(full), disk(psi))
        {
            let pm = |l: &FeedbackLoop| {
                l.margins
                    .as_ref()
                    .and_then(|m| m.phase_margin_deg)
                    .unwrap_or(f64::NAN)
            };
            losses.push((c.figure.clone(), pm(full), pm(psi), fd, pd));
        }
    }
    let inverse = inverse_sentence(r);
    if losses.is_empty() {
        return if inverse.is_empty() {
            "No case has both a full-state and a heading-only loop to compare.".into()
        } else {
            inverse
        };
    }
    let worse = losses.iter().filter(|l| l.4 < l.3).count();
    let (lo, hi) = losses
        .iter()
        .map(|l| l.4 / l.3)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let pms: Vec<String> = losses
        .iter()
        .map(|l| {
            format!(
                "{} {} → {}",
                l.0,
                if l.1.is_finite() {
                    format!("{}°", num(l.1, 1))
                } else {
                    "none".into()
                },
                if l.2.is_finite() {
                    format!("{}°", num(l.2, 1))
                } else {
                    "none".into()
                }
            )
        })
        .collect();
    let lqr = format!(
        "Measuring heading only, as a compass-only vehicle does, the LQR design has a smaller disk margin than with \
         the full state in {worse} of {} optimal cases, keeping {} % to {} % of it; the phase margins go {}.",
        losses.len(),
        num(lo * 100.0, 0),
        num(hi * 100.0, 0),
        pms.join(", ")
    );
    if inverse.is_empty() {
        lqr
    } else {
        format!("{lqr} {inverse}")
    }
}

/// The inverse cases' tracking error, full state against heading only.
fn inverse_sentence(r: &OutputFeedbackResults) -> String {
    let parts: Vec<String> = r
        .cases
        .iter()
        .filter(|c| c.controller == ControllerKind::Inverse)
        .filter_map(|c| {
            let e = |m: Measurement| find(c, m)?.tracking.map(|t| t.heading_error_deg);
            let (full, psi) = (e(Measurement::Full)?, e(Measurement::Psi)?);
            Some(format!("{} {}° → {}°", c.figure, num(full, 2), num(psi, 2)))
        })
        .collect();
    if parts.is_empty() {
        return String::new();
    }
    format!(
        "The inverse controller's largest heading tracking error (from its relative degree on, with the sensor noise) \
         goes from the full state to heading only: {}.",
        parts.join(", ")
    )
}

fn step_figure(
    c: &FeedbackCase,
    r: &OutputFeedbackResults,
    t: &str,
) -> Option<(FigureFile, CurvesData)> {
    let mut heading = Vec::new();
    let mut bias = Vec::new();
    let mut psi_err = Vec::new();
    let mut v_err = Vec::new();
    for l in &c.loops {
        let (Some(h), Some(b)) = (&l.heading_deg, &l.bias_deg) else {
            continue;
        };
        let name = loop_name(l.measurement);
        heading.push(Series::from_curve(name, h));
        bias.push(Series::from_curve(name, b));
        // Every loop keeps its colour: the full state (nothing estimated) draws no error.
        let empty = || Series::new(name, Vec::new(), Vec::new());
        psi_err.push(
            l.heading_error_deg
                .as_ref()
                .map_or_else(empty, |e| Series::from_curve(name, e)),
        );
        v_err.push(
            l.sway_error_mps
                .as_ref()
                .map_or_else(empty, |e| Series::from_curve(name, e)),
        );
    }
    if heading.is_empty() {
        return None;
    }
    let tracking = c.controller == ControllerKind::Inverse;
    if let Some(y) = &c.reference_deg {
        heading.push(Series::from_curve("reference y_r", y));
    }
    let mut panels = vec![
        Panel {
            caption: "heading ψ".into(),
            x_desc: "t [s]".into(),
            y_desc: "ψ [deg]".into(),
            series: heading,
            markers: false,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        },
        Panel {
            caption: "bias β, held over each T*".into(),
            x_desc: "t [s]".into(),
            y_desc: "β [deg]".into(),
            series: bias,
            markers: false,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        },
    ];
    if psi_err.iter().any(|s| !s.x.is_empty()) {
        panels.push(Panel {
            caption: "heading estimate ψ̂ − ψ at the samples".into(),
            x_desc: "t [s]".into(),
            y_desc: "ψ̂ − ψ [deg]".into(),
            series: psi_err,
            markers: false,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        });
        panels.push(Panel {
            caption: "sway estimate v̂ − v at the samples".into(),
            x_desc: "t [s]".into(),
            y_desc: "v̂ − v [m/s]".into(),
            series: v_err,
            markers: false,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        });
    }
    let file = FigureFile::new(
        &crate::kinds::paper::feedback_stems(&c.name)[0],
        format!(
            "{} on the continuous plant under the three laws{}; below, each estimate against the true state at the samples (the estimate the law used).",
            if tracking {
                "Tracking the sinusoidal reference y_r".to_string()
            } else {
                format!(
                    "{}° heading step",
                    crate::report::format::short(c.setpoint_deg)
                )
            },
            if r.spec.sensor_noise {
                " with the sensor noise of the method above"
            } else {
                ", without sensor noise"
            }
        ),
        curves::size(&panels),
    );
    Some((
        file,
        CurvesData {
            title: format!(
                "{t}: the {} with estimated states",
                if tracking { "tracking run" } else { "step" }
            ),
            panels,
        },
    ))
}

/// A point of a recovery curve as drawn: log₁₀ q, phase margin, disk margin.
type Point = (f64, Option<f64>, Option<f64>);

fn recovery_figure(c: &FeedbackCase, t: &str) -> Option<(FigureFile, CurvesData)> {
    let full = find(c, Measurement::Full)?;
    let fm = full.margins.as_ref()?;
    let mut pm = Vec::new();
    let mut dk = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for curve in &c.recovery {
        let pts: Vec<Point> = curve
            .points
            .iter()
            .filter(|p| p.q > 0.0)
            .map(|p| (p.q.log10(), p.phase_margin_deg, p.disk_margin))
            .collect();
        for p in &pts {
            lo = lo.min(p.0);
            hi = hi.max(p.0);
        }
        let series = |pick: fn(&Point) -> Option<f64>| {
            let (x, y): (Vec<f64>, Vec<f64>) =
                pts.iter().filter_map(|p| Some((p.0, pick(p)?))).unzip();
            Series::new(loop_name(curve.measurement), x, y)
        };
        pm.push(series(|p| p.1));
        dk.push(series(|p| p.2));
    }
    if !lo.is_finite() || pm.iter().all(|s| s.x.is_empty()) {
        return None;
    }
    // The full state first, so that every loop keeps its colour of the step figure.
    // (Without a gain crossover it has no phase margin to draw: an empty series keeps its
    // place in the legend.)
    let (x, y) = match fm.phase_margin_deg {
        Some(p) => (vec![lo, hi], vec![p, p]),
        None => (Vec::new(), Vec::new()),
    };
    pm.insert(0, Series::new(loop_name(Measurement::Full), x, y));
    dk.insert(
        0,
        Series::new(
            loop_name(Measurement::Full),
            vec![lo, hi],
            vec![fm.disk_margin, fm.disk_margin],
        ),
    );
    let panels = vec![
        Panel {
            caption: "phase margin".into(),
            x_desc: "log₁₀ q".into(),
            y_desc: "phase margin [deg]".into(),
            series: pm,
            markers: true,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        },
        Panel {
            caption: "disk margin α".into(),
            x_desc: "log₁₀ q".into(),
            y_desc: "α".into(),
            series: dk,
            markers: true,
            integer_x: false,
            y_max: None,
            scale: Scale::Linear,
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        },
    ];
    let file = FigureFile::new(
        &crate::kinds::paper::feedback_stems(&c.name)[1],
        "Loop transfer recovery: the margins of L_LQG as the filter is redesigned with fictitious input noise q B_d B_dᵀ \
         added to its process noise; the full state's margin as a flat line."
            .into(),
        curves::size(&panels),
    );
    Some((
        file,
        CurvesData {
            title: format!("{t}: loop transfer recovery"),
            panels,
        },
    ))
}
