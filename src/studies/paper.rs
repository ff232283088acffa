//! The paper reproduction: the model, the fin forcing, the zeros, and the eight cases of the
//! paper's Sec. 6 (optimal and inverse control × 8 and 6 Hz × d_cg = 0 and 0.15 m), each
//! simulated with the intersample motion, and the paper's claims checked against them.

use std::f64::consts::PI;

use serde::Serialize;

use crate::analysis::{Cx, DesignSpec, DesignSummary};
use crate::control::inverse::InverseController;
use crate::control::lqr::LqrController;
use crate::control::lqr::{self, LqrWeights};
use crate::metrics::{self, TrackingMetrics};
use crate::sim::step::{self, StepFigures};
use crate::sim::{HybridPlant, TimeResponse};
use crate::study::{CaseSpec, ControllerKind, Section, Study, TuneSpec};
use crate::tune::{self, TuneOutcome, TuneStatus};
use crate::vehicle::Vehicle;

/// Everything the paper report shows, as plain data.
#[derive(Debug, Clone, Serialize)]
pub struct PaperResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// Sections to draw, in order.
    pub sections: Vec<Section>,
    /// The continuous model.
    pub model: ModelData,
    /// Fin forcing over one period.
    pub fin_forcing: FinForcingData,
    /// The paper's CFD tables.
    pub cfd_tables: CfdTables,
    /// The cases, in study order.
    pub cases: Vec<CaseResult>,
    /// The paper's claims against the measurements.
    pub claims: Vec<Claim>,
    /// Tuned weights against the study's, one per `tune` entry.
    pub tuning: Vec<TuningResult>,
}

/// One constrained tuning, with the study's weights at the same design point for comparison.
#[derive(Debug, Clone, Serialize)]
pub struct TuningResult {
    /// What was asked.
    pub spec: TuneSpec,
    /// What the tuner returned.
    pub outcome: TuneOutcome,
    /// One line when the specs are not met (empty when met).
    pub diagnosis: String,
    /// The study's weights at this design point.
    pub reference_weights: LqrWeights,
    /// Their gain (`None` without a stabilizing solution).
    pub reference_gain: Option<[f64; 4]>,
    /// Their closed-loop poles, largest modulus first.
    pub reference_poles: Vec<Cx>,
    /// Their step figures, judged like the tuned ones.
    pub reference: Option<StepFigures>,
    /// Their closed-loop spectral radius.
    pub reference_spectral_radius: Option<f64>,
    /// The tuned step (not serialized: the figure data holds what is drawn).
    #[serde(skip)]
    pub tuned_response: Option<TimeResponse>,
    /// The step with the study's weights (not serialized).
    #[serde(skip)]
    pub reference_response: Option<TimeResponse>,
}

impl TuningResult {
    /// Whether there is a tuned step to draw against the study's (not for infeasible specs,
    /// where nothing was tuned).
    pub fn has_figure(&self) -> bool {
        self.outcome.status != TuneStatus::Infeasible
            && self.tuned_response.is_some()
            && self.reference_response.is_some()
    }
}

/// The vehicle model.
#[derive(Debug, Clone, Serialize)]
pub struct ModelData {
    /// Parameters.
    pub vehicle: Vehicle,
    /// A, row by row.
    pub a: [[f64; 3]; 3],
    /// B0, row by row.
    pub b0: [[f64; 2]; 3],
    /// Eigenvalues of A, largest real part first.
    pub open_loop_poles: Vec<Cx>,
    /// True when some pole has a positive real part.
    pub directionally_unstable: bool,
}

/// Fin force and moment over one fin period.
#[derive(Debug, Clone, Serialize)]
pub struct FinForcingData {
    /// Frequency \[Hz\].
    pub freq: f64,
    /// Fin position for the pair's moment \[m\].
    pub d_cg: f64,
    /// Bias angles \[deg\].
    pub bias_deg: Vec<f64>,
    /// Phase t/T_f, 0 to 1.
    pub phase: Vec<f64>,
    /// One fin's sway force f_y \[N\], per bias.
    pub fin_force: Vec<Vec<f64>>,
    /// One fin's yaw moment m_y \[N·m\], per bias.
    pub fin_moment: Vec<Vec<f64>>,
    /// The pair's F_y \[N\], per bias.
    pub pair_force: Vec<Vec<f64>>,
    /// The pair's M_z \[N·m\] at d_cg, per bias.
    pub pair_moment: Vec<Vec<f64>>,
    /// Period means of f_y \[N\], per bias.
    pub mean_fin_force: Vec<f64>,
    /// Period means of m_y \[N·m\], per bias.
    pub mean_fin_moment: Vec<f64>,
}

/// The paper's CFD tables (dimensionless coefficients, as printed).
#[derive(Debug, Clone, Serialize)]
pub struct CfdTables {
    /// Table 1: (bias \[deg\], mean C_Y, mean C_M).
    pub mean_coefficients: Vec<[f64; 3]>,
    /// Table 2: harmonic n and four coefficients (force ×2, moment ×2) at β = 0°.
    pub harmonics_bias_0: Vec<[f64; 5]>,
    /// Table 3: the same at β = 20°.
    pub harmonics_bias_20: Vec<[f64; 5]>,
}

impl Default for CfdTables {
    fn default() -> Self {
        CfdTables {
            mean_coefficients: vec![[0.0, 0.0, 0.0], [10.0, 1.52, -0.14], [20.0, 2.74, -0.26]],
            harmonics_bias_0: vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, -5.62, -5.16, 0.90, 1.11],
                [2.0, 0.08, -0.05, -0.01, 0.0],
                [3.0, -1.31, 0.8, -0.17, 0.0],
                [4.0, 0.09, -0.02, -0.01, 0.01],
            ],
            harmonics_bias_20: vec![
                [0.0, 2.74, 0.0, -0.26, 0.0],
                [1.0, -6.75, -4.98, 0.75, 0.65],
                [2.0, -0.68, 2.54, 0.01, -0.14],
                [3.0, -1.1, 0.63, -0.13, 0.04],
                [4.0, 0.15, 0.14, -0.03, 0.04],
            ],
        }
    }
}

/// Figures of merit of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseMetrics {
    /// Largest |β| \[deg\].
    pub max_abs_bias_deg: f64,
    /// Largest |F_y| of the pair \[N\].
    pub max_abs_force_pair: f64,
    /// Largest |M_z| of the pair \[N·m\].
    pub max_abs_moment_pair: f64,
    /// Largest |f_y| of one fin \[N\].
    pub max_abs_force_fin: f64,
    /// Largest |m_y| of one fin \[N·m\].
    pub max_abs_moment_fin: f64,
    /// Largest distance of the intersample heading from the line through the samples, after
    /// the first two samples \[deg\].
    pub intersample_deg: f64,
    /// Step response (optimal cases).
    pub step: Option<StepFigures>,
    /// Tracking (inverse cases).
    pub tracking: Option<TrackingFigures>,
}

/// Tracking figures, in degrees.
#[derive(Debug, Clone, Serialize)]
pub struct TrackingFigures {
    /// First sample counted (the relative degree).
    pub from_sample: usize,
    /// max |y_a\[k\] − y_r\[k\]| \[deg\].
    pub sample_error_deg: f64,
    /// max |ψ(t) − y_r(t)| \[deg\].
    pub heading_error_deg: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled v over the last reference period.
    pub v_sinusoid_r2: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled r over the last reference period.
    pub r_sinusoid_r2: f64,
}

/// One simulated case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// The case as specified.
    pub spec: CaseSpec,
    /// Title for people.
    pub title: String,
    /// The design point.
    pub design: DesignSummary,
    /// Closed-loop poles of this case's controller.
    pub closed_loop_poles: Vec<Cx>,
    /// Why the controller could not be designed, if so.
    pub failure: Option<String>,
    /// Figures of merit (absent when the controller failed).
    pub metrics: Option<CaseMetrics>,
    /// Set point \[rad\] (optimal cases).
    pub setpoint: Option<f64>,
    /// The time response (not serialized: the figure data holds what is drawn).
    #[serde(skip)]
    pub response: Option<TimeResponse>,
}

/// Whether a claim holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Measured and true.
    Holds,
    /// Measured and false.
    Fails,
    /// A case it needs is missing or failed.
    NotEvaluated,
}

/// One statement of the paper's Sec. 6 and what the toolbox measured.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// The paper's case.
    pub case: String,
    /// The statement.
    pub statement: String,
    /// How it is judged here.
    pub criterion: String,
    /// What was measured.
    pub measured: String,
    /// Holds or not.
    pub verdict: Verdict,
}

/// Runs the study.
pub fn run(study: &Study) -> crate::Result<PaperResults> {
    let plant = study.vehicle.model()?;
    let eig = crate::eig::eigenvalues(&nalgebra::DMatrix::from_column_slice(
        3,
        3,
        plant.A.as_slice(),
    ))
    .unwrap_or_default();
    let mut poles: Vec<Cx> = eig.iter().map(|&z| z.into()).collect();
    poles.sort_by(|a, b| b.re.total_cmp(&a.re));
    let model = ModelData {
        vehicle: study.vehicle.clone(),
        a: std::array::from_fn(|i| std::array::from_fn(|j| plant.A[(i, j)])),
        b0: std::array::from_fn(|i| std::array::from_fn(|j| plant.B0[(i, j)])),
        directionally_unstable: poles.iter().any(|p| p.re > 1e-12),
        open_loop_poles: poles,
    };
    let cases = study
        .cases
        .iter()
        .map(|c| run_case(study, c))
        .collect::<crate::Result<Vec<_>>>()?;
    let claims = claims(&cases);
    let tuning = if study.sections.contains(&Section::Tuning) {
        study
            .tune
            .iter()
            .map(|t| run_tuning(study, t))
            .collect::<crate::Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    Ok(PaperResults {
        name: study.name.clone(),
        title: if study.title.is_empty() {
            study.name.clone()
        } else {
            study.title.clone()
        },
        sections: study.sections.clone(),
        model,
        fin_forcing: fin_forcing(study),
        cfd_tables: CfdTables::default(),
        cases,
        claims,
        tuning,
    })
}

fn run_tuning(study: &Study, t: &TuneSpec) -> crate::Result<TuningResult> {
    let plant = study.vehicle.model()?;
    let fins = &study.fins;
    let point = crate::analysis::DesignSpec {
        vehicle: study.vehicle.clone(),
        fins: fins.clone(),
        freq: t.freq,
        d_cg: t.d_cg,
        n_s: t.n_s,
        weights: study.weights,
        tracking: Vec::new(),
    };
    let outcome = tune::tune(&point, &t.specs, &t.settings)?;
    let hybrid = HybridPlant::new(
        &plant,
        fins,
        t.freq,
        t.n_s,
        t.d_cg,
        t.settings.points_per_period,
    )?;
    let discrete = crate::discretize::discretize(&plant, fins, t.freq, t.n_s, t.d_cg)?;
    let step_spec = t.specs.step(&t.settings);
    let step =
        |w: &LqrWeights| -> crate::Result<Option<(lqr::LqrDesign, StepFigures, TimeResponse)>> {
            match lqr::design(&discrete, w) {
                Ok(d) => {
                    let (f, r) = tune::step_response(&hybrid, &d, &step_spec)?;
                    Ok(Some((d, f, r)))
                }
                Err(_) => Ok(None),
            }
        };
    let reference = step(&study.weights)?;
    let tuned = step(&outcome.weights())?;
    Ok(TuningResult {
        spec: t.clone(),
        diagnosis: outcome.diagnosis(),
        outcome,
        reference_weights: study.weights,
        reference_gain: reference
            .as_ref()
            .map(|(d, _, _)| std::array::from_fn(|i| d.gain[i])),
        reference_poles: reference.as_ref().map_or(Vec::new(), |(d, _, _)| {
            d.closed_loop_poles.iter().map(|&z| z.into()).collect()
        }),
        reference: reference.as_ref().map(|(_, f, _)| *f),
        reference_spectral_radius: reference.as_ref().map(|(d, _, _)| d.spectral_radius()),
        tuned_response: tuned.map(|(_, _, r)| r),
        reference_response: reference.map(|(_, _, r)| r),
    })
}

fn fin_forcing(study: &Study) -> FinForcingData {
    let spec = &study.fin_forcing;
    let fins = &study.fins;
    let n = 200;
    let phase: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let tf = 1.0 / spec.freq;
    let mut out = FinForcingData {
        freq: spec.freq,
        d_cg: spec.d_cg,
        bias_deg: spec.bias_deg.clone(),
        phase: phase.clone(),
        fin_force: Vec::new(),
        fin_moment: Vec::new(),
        pair_force: Vec::new(),
        pair_moment: Vec::new(),
        mean_fin_force: Vec::new(),
        mean_fin_moment: Vec::new(),
    };
    for &b in &spec.bias_deg {
        let beta = b.to_radians();
        let f: Vec<f64> = phase
            .iter()
            .map(|p| fins.force(spec.freq, p * tf, beta))
            .collect();
        let m: Vec<f64> = phase
            .iter()
            .map(|p| fins.moment(spec.freq, p * tf, beta))
            .collect();
        out.pair_force.push(f.iter().map(|x| 2.0 * x).collect());
        out.pair_moment.push(
            f.iter()
                .zip(&m)
                .map(|(f, m)| 2.0 * (spec.d_cg * f + m))
                .collect(),
        );
        // The constant Fourier term is the period mean.
        out.mean_fin_force.push(fins.f_c[0] + beta * fins.f_b[0]);
        out.mean_fin_moment.push(fins.m_c[0] + beta * fins.m_b[0]);
        out.fin_force.push(f);
        out.fin_moment.push(m);
    }
    out
}

fn run_case(study: &Study, c: &CaseSpec) -> crate::Result<CaseResult> {
    let weights = c.weights.unwrap_or(study.weights);
    let spec = DesignSpec {
        vehicle: study.vehicle.clone(),
        fins: study.fins.clone(),
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        weights,
        tracking: c.tracking.clone(),
    };
    let point = spec.analyze()?;
    let design = point.summary(&weights);
    let plant = HybridPlant::new(
        &spec.plant()?,
        &spec.fins,
        c.freq,
        c.n_s,
        c.d_cg,
        study.simulation.points_per_period,
    )?;
    let title = format!(
        "{}{} control, f = {} Hz, d_cg = {} m, n_s = {} (T* = {:.4} s)",
        if c.figure.is_empty() {
            String::new()
        } else {
            format!("{}: ", c.figure)
        },
        capitalize(c.controller.label()),
        c.freq,
        c.d_cg,
        c.n_s,
        point.model.period
    );
    let mut result = CaseResult {
        spec: c.clone(),
        title,
        design,
        closed_loop_poles: Vec::new(),
        failure: None,
        metrics: None,
        setpoint: None,
        response: None,
    };
    let response = match c.controller {
        ControllerKind::Optimal => match &point.lqr {
            Ok(lqr) => {
                let step = study.case_step(c);
                result.setpoint = Some(step.setpoint());
                result.closed_loop_poles =
                    lqr.closed_loop_poles.iter().map(|&z| z.into()).collect();
                let mut ctrl = LqrController::new(lqr, step.setpoint());
                Some(plant.simulate(&mut ctrl, step.horizon)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
        ControllerKind::Inverse => match &point.inverse {
            Ok(inv) => {
                result.closed_loop_poles = inv
                    .closed_loop_poles(&point.model)
                    .iter()
                    .map(|&z| z.into())
                    .collect();
                let samples = (c.duration / point.model.period).ceil() as usize + 1;
                let mut ctrl = InverseController::with_generator(
                    &point.model,
                    inv,
                    &study.reference.generator(),
                    samples,
                );
                Some(plant.simulate(&mut ctrl, c.duration)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
    };
    if let Some(resp) = &response {
        let from = result.design.inverse.relative_degree.unwrap_or(1);
        result.metrics = Some(case_metrics(study, c, &plant, resp, result.setpoint, from));
    }
    result.response = response;
    Ok(result)
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// Figures of merit; tracking errors count from sample `tracking_from` (the relative degree).
fn case_metrics(
    study: &Study,
    c: &CaseSpec,
    plant: &HybridPlant,
    resp: &TimeResponse,
    setpoint: Option<f64>,
    tracking_from: usize,
) -> CaseMetrics {
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // One fin: f_y = F_y / 2, m_y = M_z / 2 − d_cg f_y.
    let fin_moment = resp.m_z.iter().zip(&resp.f_y).fold(0.0f64, |m, (mz, fy)| {
        m.max((mz / 2.0 - c.d_cg * fy / 2.0).abs())
    });
    let mut out = CaseMetrics {
        max_abs_bias_deg: max_abs(&resp.beta).to_degrees(),
        max_abs_force_pair: max_abs(&resp.f_y),
        max_abs_moment_pair: max_abs(&resp.m_z),
        max_abs_force_fin: max_abs(&resp.f_y) / 2.0,
        max_abs_moment_fin: fin_moment,
        intersample_deg: step::intersample_deviation(resp, 2.0 * resp.period).to_degrees(),
        step: None,
        tracking: None,
    };
    if setpoint.is_some() {
        out.step = Some(study.case_step(c).measure(plant, resp));
    } else if let Some(m) = TrackingMetrics::measure(resp, tracking_from) {
        let omega = study.reference.omega_r;
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let window = if omega > 0.0 { 2.0 * PI / omega } else { t_end };
        let t_from = (t_end - window).max(0.0);
        // At the samples the fin-period oscillation is aliased to a constant: the fit judges
        // the slow motion the paper describes.
        let (st, sv, sr) = (&resp.samples.t, &resp.samples.v, &resp.samples.r);
        out.tracking = Some(TrackingFigures {
            from_sample: m.from_sample,
            sample_error_deg: m.sample_error.to_degrees(),
            heading_error_deg: m.heading_error.to_degrees(),
            v_sinusoid_r2: metrics::sinusoid_fit_r2(st, sv, omega, t_from),
            r_sinusoid_r2: metrics::sinusoid_fit_r2(st, sr, omega, t_from),
        });
    }
    out
}

/// The paper's Sec. 6 statements (MODEL.md §7) against the measured cases.
pub fn claims(cases: &[CaseResult]) -> Vec<Claim> {
    let find = |ctrl: ControllerKind, f: f64, d: f64| {
        cases.iter().find(|c| {
            c.spec.controller == ctrl
                && (c.spec.freq - f).abs() < 1e-9
                && (c.spec.d_cg - d).abs() < 1e-9
                && c.metrics.is_some()
        })
    };
    let step = |c: &CaseResult| c.metrics.as_ref().and_then(|m| m.step);
    let track = |c: &CaseResult| c.metrics.as_ref().and_then(|m| m.tracking.clone());
    let m = |c: &CaseResult| c.metrics.clone().unwrap();
    let zeros = |c: &CaseResult| {
        c.design
            .zeros
            .iter()
            .map(|z| format!("{:.4}", z.re))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = Vec::new();
    let mut claim = |case: &str, statement: &str, criterion: &str, eval: Option<(String, bool)>| {
        let (measured, verdict) = match eval {
            Some((m, true)) => (m, Verdict::Holds),
            Some((m, false)) => (m, Verdict::Fails),
            None => (
                "needs a case this study does not have".into(),
                Verdict::NotEvaluated,
            ),
        };
        out.push(Claim {
            case: case.into(),
            statement: statement.into(),
            criterion: criterion.into(),
            measured,
            verdict,
        });
    };
    use ControllerKind::{Inverse, Optimal};
    let (o80, o815, o60, o615) = (
        find(Optimal, 8.0, 0.0),
        find(Optimal, 8.0, 0.15),
        find(Optimal, 6.0, 0.0),
        find(Optimal, 6.0, 0.15),
    );
    let (i80, i815, i60, i615) = (
        find(Inverse, 8.0, 0.0),
        find(Inverse, 8.0, 0.15),
        find(Inverse, 6.0, 0.0),
        find(Inverse, 6.0, 0.15),
    );
    let ts = |c: &CaseResult| step(c).and_then(|s| s.settling_time);
    let fmt_ts = |t: Option<f64>| t.map_or("not settled".to_string(), |t| format!("{t:.2} s"));

    let c1 = "Case 1 (optimal, 8 Hz, d_cg = 0)";
    claim(
        c1,
        "set point reached in about 5 s",
        "±2 % settling time of the intersample heading in 4–6 s",
        o80.map(|c| {
            let t = ts(c);
            (
                format!("±2 % settling time {}", fmt_ts(t)),
                t.is_some_and(|t| (4.0..=6.0).contains(&t)),
            )
        }),
    );
    claim(
        c1,
        "bias angle below 3°",
        "max |β| < 3°",
        o80.map(|c| {
            let b = m(c).max_abs_bias_deg;
            (format!("max |β| = {b:.2}°"), b < 3.0)
        }),
    );
    claim(
        c1,
        "intersample oscillation of tiny amplitude",
        "steady-state ripple < 0.5° peak to peak",
        o80.map(|c| {
            let r = step(c).unwrap().ripple_deg;
            (
                format!("steady-state heading ripple {r:.3}° peak to peak"),
                r < 0.5,
            )
        }),
    );
    claim(
        c1,
        "in the terminal phase the samples equal ψ*",
        "samples within 0.001° of ψ* over the last 5 s",
        o80.map(|c| {
            let e = step(c).unwrap().terminal_sample_error_deg;
            (
                format!("max |ψ[k] − ψ*| over the last 5 s: {e:.1e}°"),
                e < 1e-3,
            )
        }),
    );
    let c1b = "Case 1 (optimal, 8 Hz, d_cg = 0.15 m)";
    claim(
        c1b,
        "zeros at 1.48 and −0.75",
        "within 0.02 and 0.01",
        o815.map(|c| {
            let z: Vec<f64> = c.design.zeros.iter().map(|z| z.re).collect();
            let ok = z.iter().any(|z| (z - 1.48).abs() < 0.02)
                && z.iter().any(|z| (z + 0.75).abs() < 0.01);
            (format!("zeros {} (to 0.02)", zeros(c)), ok)
        }),
    );
    claim(
        c1b,
        "heading first swings the wrong way",
        "heading opposite to ψ* by more than 0.1°",
        o815.map(|c| {
            let s = step(c).unwrap();
            (
                format!(
                    "y[1] = {:.2}°, largest wrong-way heading {:.2}°",
                    s.first_sample_deg, s.wrong_way_deg
                ),
                s.wrong_way_deg > 0.1,
            )
        }),
    );
    claim(
        c1b,
        "settling takes longer than with d_cg = 0",
        "larger ±2 % settling time",
        o815.zip(o80).map(|(c, c0)| {
            let (t, t0) = (ts(c), ts(c0));
            (
                format!("{} against {}", fmt_ts(t), fmt_ts(t0)),
                matches!((t, t0), (Some(t), Some(t0)) if t > t0) || (t.is_none() && t0.is_some()),
            )
        }),
    );
    let c2 = "Case 2 (optimal, 6 Hz, d_cg = 0)";
    claim(
        c2,
        "zeros at −1.6813 and 0.0331",
        "within 1e-4",
        o60.map(|c| {
            let z: Vec<f64> = c.design.zeros.iter().map(|z| z.re).collect();
            let ok = z.iter().any(|z| (z + 1.6813).abs() < 1e-4)
                && z.iter().any(|z| (z - 0.0331).abs() < 1e-4);
            (format!("zeros {}", zeros(c)), ok)
        }),
    );
    claim(
        c2,
        "larger intersample oscillation than at 8 Hz",
        "larger ripple (optimal) or intersample deviation (inverse)",
        o60.zip(o80).map(|(c, c8)| {
            let (r, r8) = (step(c).unwrap().ripple_deg, step(c8).unwrap().ripple_deg);
            (format!("ripple {r:.3}° against {r8:.3}°"), r > r8)
        }),
    );
    claim(
        c2,
        "convergence time almost the same as at 8 Hz",
        "settling times within 1.5 s",
        o60.zip(o80).map(|(c, c8)| {
            let (t, t8) = (ts(c), ts(c8));
            (
                format!("{} against {}", fmt_ts(t), fmt_ts(t8)),
                matches!((t, t8), (Some(t), Some(t8)) if (t - t8).abs() <= 1.5),
            )
        }),
    );
    claim(
        c2,
        "larger bias angle than at 8 Hz",
        "larger max |β|",
        o60.zip(o80).map(|(c, c8)| {
            let (b, b8) = (m(c).max_abs_bias_deg, m(c8).max_abs_bias_deg);
            (format!("max |β| {b:.2}° against {b8:.2}°"), b > b8)
        }),
    );
    claim(
        c2,
        "|F_y| < 60 N and |M_z| < 1 N·m",
        "per fin",
        o60.map(|c| {
            let x = m(c);
            (
                format!(
                    "one fin: {:.1} N, {:.2} N·m; the pair: {:.1} N, {:.2} N·m",
                    x.max_abs_force_fin,
                    x.max_abs_moment_fin,
                    x.max_abs_force_pair,
                    x.max_abs_moment_pair
                ),
                x.max_abs_force_fin < 60.0 && x.max_abs_moment_fin < 1.0,
            )
        }),
    );
    let c2b = "Case 2 (optimal, 6 Hz, d_cg = 0.15 m)";
    claim(
        c2b,
        "zeros at 1.7138 and −0.7058",
        "within 1e-4",
        o615.map(|c| {
            let z: Vec<f64> = c.design.zeros.iter().map(|z| z.re).collect();
            let ok = z.iter().any(|z| (z - 1.7138).abs() < 1e-4)
                && z.iter().any(|z| (z + 0.7058).abs() < 1e-4);
            (format!("zeros {}", zeros(c)), ok)
        }),
    );
    claim(
        c2b,
        "larger intersample oscillation than with d_cg = 0",
        "larger intersample deviation",
        o615.zip(o60).map(|(c, c0)| {
            let (a, a0) = (m(c).intersample_deg, m(c0).intersample_deg);
            (
                format!("intersample deviation {a:.3}° against {a0:.3}°"),
                a > a0,
            )
        }),
    );
    let c3 = "Case 3 (inverse, 8 Hz, d_cg = 0)";
    claim(
        c3,
        "modified output equals the reference at the samples",
        "|y_a[k] − y_r[k]| < 1e-6° from k = r",
        i80.map(|c| {
            let t = track(c).unwrap();
            (
                format!(
                    "max |y_a[k] − y_r[k]|, k ≥ {}: {}",
                    t.from_sample,
                    crate::report::tiny_deg(t.sample_error_deg)
                ),
                t.sample_error_deg < 1e-6,
            )
        }),
    );
    claim(
        c3,
        "maximum bias angle about 3°",
        "max |β| within 0.5° of 3°",
        i80.map(|c| {
            let b = m(c).max_abs_bias_deg;
            (format!("max |β| = {b:.2}°"), (b - 3.0).abs() <= 0.5)
        }),
    );
    claim(
        c3,
        "force below 40 N and moment below 0.4 N·m",
        "per fin",
        i80.map(|c| {
            let x = m(c);
            (
                format!(
                    "one fin: {:.1} N, {:.2} N·m; the pair: {:.1} N, {:.2} N·m",
                    x.max_abs_force_fin,
                    x.max_abs_moment_fin,
                    x.max_abs_force_pair,
                    x.max_abs_moment_pair
                ),
                x.max_abs_force_fin < 40.0 && x.max_abs_moment_fin < 0.4,
            )
        }),
    );
    claim(
        c3,
        "yaw rate and lateral velocity are sinusoidal",
        "R² > 0.9 for a sinusoid at ω_r fitted to the samples over the last reference period",
        i80.map(|c| {
            let t = track(c).unwrap();
            (
                format!(
                    "R² at the samples: v {:.3}, r {:.3}",
                    t.v_sinusoid_r2, t.r_sinusoid_r2
                ),
                t.v_sinusoid_r2 > 0.9 && t.r_sinusoid_r2 > 0.9,
            )
        }),
    );
    let c3b = "Case 3 (inverse, 8 Hz, d_cg = 0.15 m)";
    claim(
        c3b,
        "larger tracking error than with d_cg = 0",
        "larger max |ψ − y_r|",
        i815.zip(i80).map(|(c, c0)| {
            let (e, e0) = (
                track(c).unwrap().heading_error_deg,
                track(c0).unwrap().heading_error_deg,
            );
            (format!("max |ψ − y_r| {e:.2}° against {e0:.2}°"), e > e0)
        }),
    );
    let c4 = "Case 4 (inverse, 6 Hz, d_cg = 0)";
    claim(
        c4,
        "larger intersample oscillation than at 8 Hz",
        "larger ripple (optimal) or intersample deviation (inverse)",
        i60.zip(i80).map(|(c, c8)| {
            let (a, a8) = (m(c).intersample_deg, m(c8).intersample_deg);
            (
                format!("intersample deviation {a:.3}° against {a8:.3}°"),
                a > a8,
            )
        }),
    );
    claim(
        c4,
        "bias angle below 3°",
        "max |β| < 3°",
        i60.map(|c| {
            let b = m(c).max_abs_bias_deg;
            (format!("max |β| = {b:.2}°"), b < 3.0)
        }),
    );
    let c4b = "Case 4 (inverse, 6 Hz, d_cg = 0.15 m)";
    claim(
        c4b,
        "approximate tracking with larger intersample oscillation",
        "larger intersample deviation than with d_cg = 0",
        i615.zip(i60).map(|(c, c0)| {
            let (a, a0) = (m(c).intersample_deg, m(c0).intersample_deg);
            let e = track(c).unwrap().heading_error_deg;
            (
                format!("max |ψ − y_r| {e:.2}°; intersample deviation {a:.3}° against {a0:.3}°"),
                a > a0,
            )
        }),
    );
    let cc = "Conclusions";
    let all = [o80, o60, i80, i60, o815, o615, i815, i615];
    claim(cc, "higher fin frequency performs better", "smaller intersample deviation at 8 Hz for both controllers, and max |β| no more than 5 % larger", (all.iter().all(|c| c.is_some())).then(|| {
        let b = |c: Option<&CaseResult>| m(c.unwrap()).max_abs_bias_deg;
        let a = |c: Option<&CaseResult>| m(c.unwrap()).intersample_deg;
        let better = b(o80) <= 1.05 * b(o60) && b(i80) <= 1.05 * b(i60) && a(o80) < a(o60) && a(i80) < a(i60);
        (
            format!(
                "8 Hz against 6 Hz, d_cg = 0: max |β| {:.2}° / {:.2}° (optimal), {:.2}° / {:.2}° (inverse); intersample {:.3}° / {:.3}°, {:.3}° / {:.3}°",
                b(o80), b(o60), b(i80), b(i60), a(o80), a(o60), a(i80), a(i60)
            ),
            better,
        )
    }));
    claim(cc, "fins near the cg give better manoeuvrability", "smaller max |β| at d_cg = 0 in all four pairs", (all.iter().all(|c| c.is_some())).then(|| {
        let b = |c: Option<&CaseResult>| m(c.unwrap()).max_abs_bias_deg;
        let better = b(o80) < b(o815) && b(o60) < b(o615) && b(i80) < b(i815) && b(i60) < b(i615);
        (
            format!(
                "max |β| at d_cg = 0 against 0.15 m: {:.2}° / {:.2}°, {:.2}° / {:.2}° (optimal); {:.2}° / {:.2}°, {:.2}° / {:.2}° (inverse)",
                b(o80), b(o815), b(o60), b(o615), b(i80), b(i815), b(i60), b(i615)
            ),
            better,
        )
    }));
    out
}
