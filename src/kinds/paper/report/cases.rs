//! The cases section: each case's heading, figures of merit and metric words.

use super::*;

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

/// A case in words, as the titles of its pole–zero, Bode and Nyquist figures name it:
/// "Fig. 8: LQR, 6 Hz, fins at the cg (d_cg = 0), n_s = 4".
pub(super) fn case_heading(c: &CaseResult) -> String {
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

pub(super) fn case_title(c: &CaseResult) -> String {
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

pub(super) fn case_context(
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

pub(super) fn case_metrics(c: &CaseResult) -> Vec<Row> {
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
pub(super) fn metric_words(m: &Metric) -> (String, &'static str, fn(f64) -> String) {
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
