//! The output-feedback section of a paper study: each case's law (the LQR, or the inverse
//! controller) run on a Kalman estimate from heading only (`psi`) and from heading and yaw
//! rate (`psi,r`), against the paper's full-state law. Per case and loop: the closed-loop pole radius, the margins at the
//! fin input β ([`crate::control::lqg`] with the filter in the loop), the set-point step on
//! the continuous plant with the sensor noise the filter is designed for, optionally a Monte
//! Carlo run of the nominal design on sampled plants ([`crate::robust`] with the filter
//! designed on the nominal model), and the loop transfer recovery curve of each measured set.
//!
//! Plain result data: the report only formats and draws it.

use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, DesignSpec};
use crate::control::kalman::{EstimatorForm, Measurement, NoiseModel};
use crate::control::lqg;
use crate::error::{Error, Result};
use crate::feedback::FeedbackSpec;
use crate::margins::{self, Margins};
use crate::robust::stats::{Proportion, Quantiles};
use crate::robust::{Realism, RealisticLqr, RobustRequest, Uncertainty};
use crate::sim::HybridPlant;
use crate::sim::step::{StepFigures, StepSpec};
use crate::study::fields::ModelSpec;
use crate::trace::{Curve, decimate};

use super::{CaseSpec, ControllerKind};

/// Points of each drawn step curve.
const CURVE_POINTS: usize = 600;

pub use crate::sizing::MAX_RECOVERY_POINTS;

pub use crate::sizing::MAX_OUTPUT_FEEDBACK_STUDY_SAMPLES as MAX_STUDY_SAMPLES;

/// What the section compares (study-file block `output_feedback`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct OutputFeedbackSpec {
    /// Measured sets shown beside the full state (`psi`, `psi,r`).
    pub measurements: Vec<Measurement>,
    /// The estimate the law uses.
    pub form: EstimatorForm,
    /// The noise the filters are designed for; the steps are run with its sensor noise.
    pub noise: NoiseModel,
    /// Fictitious input noise values q of the recovery curves (each in [0, 1e12]).
    pub ltr: Vec<f64>,
    /// Run the steps with the sensor noise the filters assume (heading σ_ψ and quantization,
    /// gyro σ_r with `psi,r`); the full-state law then reads the noisy heading too.
    pub sensor_noise: bool,
    /// Seed of the sensor noise of the steps.
    pub noise_seed: u64,
    /// The Monte Carlo comparison, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<OutputFeedbackRobust>,
}

impl Default for OutputFeedbackSpec {
    fn default() -> Self {
        OutputFeedbackSpec {
            measurements: vec![Measurement::Psi, Measurement::PsiR],
            form: EstimatorForm::Current,
            noise: NoiseModel::default(),
            ltr: default_ltr(),
            sensor_noise: true,
            noise_seed: 1,
            robust: None,
        }
    }
}

/// q = 10^(k/4) for k = −24..=24: 1e-6 to 1e6, four per decade.
fn default_ltr() -> Vec<f64> {
    (-24..=24).map(|k| 10f64.powf(k as f64 / 4.0)).collect()
}

/// The Monte Carlo comparison: every loop's nominal design on the same sampled plants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct OutputFeedbackRobust {
    /// The uncertain parameters.
    pub uncertainty: Uncertainty,
    /// Samples per loop.
    pub samples: usize,
    /// Seed of the sample streams (the same plants for every loop).
    pub seed: u64,
}

impl Default for OutputFeedbackRobust {
    fn default() -> Self {
        OutputFeedbackRobust {
            uncertainty: Uncertainty::none(),
            samples: 500,
            seed: 1,
        }
    }
}

impl OutputFeedbackSpec {
    /// Checks every value (field names relative to the block).
    pub fn validate(&self) -> Result<()> {
        if self.measurements.is_empty() || self.measurements.len() > 2 {
            return Err(Error::invalid(
                "measurements",
                format!("{} sets", self.measurements.len()),
                "list psi, psi,r or both (the full state is always shown)",
            ));
        }
        for (i, m) in self.measurements.iter().enumerate() {
            if *m == Measurement::Full {
                return Err(Error::invalid(
                    format!("measurements[{i}]"),
                    "full",
                    "the full state is always shown; list psi and/or psi,r",
                ));
            }
            if self.measurements[..i].contains(m) {
                return Err(Error::invalid(
                    format!("measurements[{i}]"),
                    m.name(),
                    "is listed twice",
                ));
            }
        }
        for m in &self.measurements {
            self.noise.validate(*m).map_err(|e| e.within("noise"))?;
        }
        let fb = FeedbackSpec {
            ltr: self.ltr.clone(),
            ..self.feedback(Measurement::Psi)
        };
        fb.validate()?;
        if let Some(r) = &self.robust {
            r.uncertainty.validate().map_err(|e| e.within("robust"))?;
            if r.samples == 0 || r.samples > MAX_STUDY_SAMPLES {
                return Err(Error::invalid(
                    "robust.samples",
                    r.samples,
                    format!("must be 1 to {MAX_STUDY_SAMPLES}"),
                ));
            }
        }
        Ok(())
    }

    fn feedback(&self, measurement: Measurement) -> FeedbackSpec {
        FeedbackSpec {
            measurement,
            form: self.form,
            noise: self.noise,
            ltr: Vec::new(),
        }
    }

    /// The sensors of the steps: the filter's noise, or none.
    fn realism(&self, measurement: Measurement) -> Realism {
        if !self.sensor_noise {
            return Realism::default();
        }
        Realism {
            noise_deg: self.noise.heading_noise_deg,
            quantization_deg: self.noise.quantization_deg,
            gyro_noise_degps: if measurement == Measurement::PsiR {
                self.noise.gyro_noise_degps
            } else {
                0.0
            },
            ..Realism::default()
        }
    }
}

/// The section's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct OutputFeedbackResults {
    /// What was asked.
    pub spec: OutputFeedbackSpec,
    /// One per case of the study, in study order.
    pub cases: Vec<FeedbackCase>,
    /// Inverse cases of the study not compared (none: the inverse law runs on the estimate
    /// too; kept for results written before).
    #[serde(default)]
    pub inverse_cases_left_out: usize,
}

/// One optimal case under the three laws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FeedbackCase {
    /// The case's name.
    pub name: String,
    /// The paper's figure.
    pub figure: String,
    /// The case's law: the LQR set point or the inverse tracking controller.
    #[serde(default = "optimal")]
    pub controller: ControllerKind,
    /// The inverse case's reference y_r at the samples: t \[s\], y_r \[deg\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_deg: Option<Curve>,
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s.
    pub n_s: u32,
    /// T* \[s\].
    pub period: f64,
    /// Heading set point of the step \[deg\].
    pub setpoint_deg: f64,
    /// Zeros of G(z) on or outside the unit circle.
    pub zeros_outside: Vec<Cx>,
    /// The full-state law first, then one per measured set.
    pub loops: Vec<FeedbackLoop>,
    /// One recovery curve per measured set.
    pub recovery: Vec<RecoveryCurve>,
    /// The estimator poles that recovery tends to with heading only (zeros inside the disk,
    /// mirror images 1/z̄ of those outside).
    pub recovery_limit_poles: Vec<Cx>,
}

/// One law at one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FeedbackLoop {
    /// What the law reads (`full`: the paper's law on the measured state).
    pub measurement: Measurement,
    /// Why there is no such loop (no stabilizing filter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Largest estimator pole modulus (`None` for the full state).
    pub estimator_spectral_radius: Option<f64>,
    /// Largest closed-loop pole modulus.
    pub spectral_radius: Option<f64>,
    /// Margins of the loop broken at β.
    pub margins: Option<Margins>,
    /// The step with the sensor noise (optimal cases; absent without a loop).
    pub step: Option<StepFigures>,
    /// The tracking run with the sensor noise (inverse cases).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackingRecord>,
    /// Its heading ψ(t) \[deg\], decimated for drawing.
    pub heading_deg: Option<Curve>,
    /// Its bias β(t) \[deg\] (held over each T*), decimated for drawing.
    pub bias_deg: Option<Curve>,
    /// Largest |ψ − ψ̂| at the samples \[deg\] (estimating loops).
    pub heading_estimate_error_deg: Option<f64>,
    /// The estimate against the true state at the samples: t \[s\] and ψ̂ − ψ \[deg\]
    /// (estimating loops).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_error_deg: Option<Curve>,
    /// t \[s\] and v̂ − v \[m/s\] at the samples (estimating loops).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sway_error_mps: Option<Curve>,
    /// The Monte Carlo comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<LoopRobustness>,
}

/// An inverse case's tracking run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrackingRecord {
    /// First sample counted (the relative degree).
    pub from_sample: usize,
    /// max |ψ(t) − y_r(t)| from that sample on \[deg\].
    pub heading_error_deg: f64,
    /// max |y_a\[k\] − y_r\[k\]| from that sample on \[deg\].
    pub sample_error_deg: f64,
    /// Largest |β| \[deg\].
    pub max_abs_bias_deg: f64,
}

fn optimal() -> ControllerKind {
    ControllerKind::Optimal
}

/// A loop's nominal design on sampled plants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LoopRobustness {
    /// Stable samples.
    pub stable: Proportion,
    /// Phase margin over the stable samples \[deg\].
    pub phase_margin_deg: Quantiles,
    /// Disk margin over the stable samples.
    pub disk_margin: Quantiles,
    /// Spectral radius over all samples.
    pub spectral_radius: Quantiles,
}

/// Loop transfer recovery of one measured set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RecoveryCurve {
    /// The measured set.
    pub measurement: Measurement,
    /// The points, in the order of the spec's q values.
    pub points: Vec<RecoveryPoint>,
}

/// One q of a recovery curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RecoveryPoint {
    /// Fictitious input noise q.
    pub q: f64,
    /// Why there is no filter at this q.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Phase margin of L_LQG \[deg\] (`None`: no gain crossover, or no filter).
    pub phase_margin_deg: Option<f64>,
    /// Disk margin of L_LQG.
    pub disk_margin: Option<f64>,
    /// max_ω |L_LQG − L_LQR| / |1 + L_LQR|.
    pub loop_gap: Option<f64>,
}

/// The section for the optimal cases of a study.
pub fn run(
    model: &ModelSpec,
    spec: &OutputFeedbackSpec,
    cases: &[CaseSpec],
    setpoint_deg: f64,
    reference: &super::ReferenceSpec,
    points_per_period: usize,
) -> Result<OutputFeedbackResults> {
    spec.validate()?;
    let mut out = Vec::new();
    for c in cases {
        out.push(match c.controller {
            ControllerKind::Optimal => run_case(model, spec, c, setpoint_deg, points_per_period)?,
            ControllerKind::Inverse => {
                run_inverse_case(model, spec, c, reference, points_per_period)?
            }
        });
    }
    Ok(OutputFeedbackResults {
        spec: spec.clone(),
        cases: out,
        inverse_cases_left_out: 0,
    })
}

/// An inverse case: its law on the full state and on each estimate, with the sensor noise;
/// the loop margins of its state feedback with the filter in it. No Monte Carlo and no
/// recovery curve (both are of the LQR loop).
fn run_inverse_case(
    model: &ModelSpec,
    spec: &OutputFeedbackSpec,
    c: &CaseSpec,
    reference: &super::ReferenceSpec,
    points_per_period: usize,
) -> Result<FeedbackCase> {
    use crate::control::inverse::InverseController;
    use crate::robust::OnEstimate;
    let design = case_design(model, c);
    let point = design.analyze()?;
    let yaw = design.plant()?;
    let hybrid = HybridPlant::new(&yaw, &design.fins, c.operating_point(), points_per_period)?;
    let mut out = FeedbackCase {
        name: c.name.clone(),
        figure: c.figure.clone(),
        controller: ControllerKind::Inverse,
        reference_deg: None,
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        period: point.model.period,
        setpoint_deg: 0.0,
        zeros_outside: zeros_outside(&point),
        loops: Vec::new(),
        recovery: Vec::new(),
        recovery_limit_poles: Vec::new(),
    };
    let inv = match &point.inverse {
        Ok(d) => d,
        Err(e) => {
            let reason = format!("no inverse design: {e}");
            for m in std::iter::once(Measurement::Full).chain(spec.measurements.iter().copied()) {
                out.loops.push(FeedbackLoop::failed(m, reason.clone()));
            }
            return Ok(out);
        }
    };
    let generator = reference.generator();
    let samples = (c.duration / point.model.period).ceil() as usize + 1;
    let k = inv.feedback_gain(&point.model);
    let run = |ctrl: &mut dyn crate::sim::Controller| -> Result<(crate::sim::TimeResponse, Option<TrackingRecord>)> {
        let resp = hybrid.simulate(ctrl, c.duration)?;
        let t = crate::metrics::TrackingMetrics::measure(&resp, inv.relative_degree).map(|t| {
            TrackingRecord {
                from_sample: t.from_sample,
                heading_error_deg: t.heading_error.to_degrees(),
                sample_error_deg: t.sample_error.to_degrees(),
                max_abs_bias_deg: t.max_abs_bias.to_degrees(),
            }
        });
        Ok((resp, t))
    };
    // The full state: the law reads the noisy heading and the exact v and r.
    let inner = InverseController::with_generator(&point.model, inv, &generator, samples);
    let mut noisy = NoisyHeading {
        inner,
        realism: spec.realism(Measurement::Full),
        noise: spec.noise_seed,
    };
    let (resp, tracking) = run(&mut noisy)?;
    out.reference_deg = resp.samples.y_r.as_ref().map(|y| Curve {
        x: resp.samples.t.clone(),
        y: y.iter().map(|v| v.to_degrees()).collect(),
    });
    let (heading, bias) = curves(&resp);
    let state_radius = crate::eig::eigenvalues_of(&(point.model.A_d - point.model.B_d * k))
        .map_or(f64::INFINITY, |e| {
            e.iter().fold(0.0f64, |m, z| m.max(z.norm()))
        });
    out.loops.push(FeedbackLoop {
        measurement: Measurement::Full,
        reason: None,
        estimator_spectral_radius: None,
        spectral_radius: Some(state_radius),
        margins: Some(margins::of_inverse_sampled(
            inv,
            &point.model,
            &yaw,
            &design.fins,
        )),
        step: None,
        tracking,
        heading_deg: Some(heading),
        bias_deg: Some(bias),
        heading_estimate_error_deg: None,
        heading_error_deg: None,
        sway_error_mps: None,
        robust: None,
    });
    for &m in &spec.measurements {
        let fb = spec.feedback(m);
        let filter = match crate::feedback::filter(&design, &point.model, &fb)? {
            Ok(Some(f)) => f,
            Ok(None) => continue,
            Err(reason) => {
                out.loops.push(FeedbackLoop::failed(m, reason));
                continue;
            }
        };
        let inner = InverseController::with_generator(&point.model, inv, &generator, samples);
        let mut ctrl = OnEstimate::new(
            inner,
            &filter,
            &point.model,
            spec.realism(m),
            spec.noise_seed,
        );
        let (resp, tracking) = run(&mut ctrl)?;
        let (heading, bias) = curves(&resp);
        let (err, heading_error, sway_error) = estimate_errors(&resp);
        let l = lqg::inverse_loop_transfer(&point.model, &k, &filter)?;
        let loop_margins = margins::margins(&l);
        let (f_l, k_l) = lqg::inverse_loop_matrices(&point.model, &k, &filter);
        let delay = margins::DelayedLoop::of_loop(&yaw, &design.fins, &point.model, &f_l, &k_l)
            .margin(loop_margins.pm_over_crossover_samples);
        let radius = state_radius.max(filter.spectral_radius());
        out.loops.push(FeedbackLoop {
            measurement: m,
            reason: None,
            estimator_spectral_radius: Some(filter.spectral_radius()),
            spectral_radius: Some(radius),
            margins: Some(loop_margins.with_sampled_delay(delay.as_ref())),
            step: None,
            tracking,
            heading_deg: Some(heading),
            bias_deg: Some(bias),
            heading_estimate_error_deg: err,
            heading_error_deg: heading_error,
            sway_error_mps: sway_error,
            robust: None,
        });
    }
    Ok(out)
}

/// The inverse law on the exact v, r and the noisy heading of `realism`.
struct NoisyHeading<C> {
    inner: C,
    realism: Realism,
    noise: u64,
}

impl<C: crate::sim::Controller> crate::sim::Controller for NoisyHeading<C> {
    fn bias(&mut self, k: usize, x: &nalgebra::Vector3<f64>) -> f64 {
        let mut y = *x;
        y[2] = crate::robust::realism::sensed_heading(&self.realism, self.noise, k, x[2]);
        self.inner.bias(k, &y)
    }
    fn modified_output(&self) -> Option<nalgebra::RowVector3<f64>> {
        self.inner.modified_output()
    }
    fn reference(&self, k: usize) -> Option<f64> {
        self.inner.reference(k)
    }
}

fn case_design(model: &ModelSpec, c: &CaseSpec) -> DesignSpec {
    DesignSpec {
        vehicle: model.vehicle.clone(),
        fins: model.fins.clone(),
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        weights: c.weights.unwrap_or(model.weights),
        tracking: c.tracking.clone(),
    }
}

fn zeros_outside(point: &crate::analysis::DesignPoint) -> Vec<Cx> {
    point
        .transfer
        .zeros
        .iter()
        .filter(|z| z.norm() >= 1.0)
        .map(|&z| z.into())
        .collect()
}

/// The largest |ψ − ψ̂| at the samples \[deg\] and the curves ψ̂ − ψ \[deg\], v̂ − v \[m/s\].
fn estimate_errors(resp: &crate::sim::TimeResponse) -> (Option<f64>, Option<Curve>, Option<Curve>) {
    let s = &resp.samples;
    let Some(e) = s.estimate.as_ref() else {
        return (None, None, None);
    };
    let error = |est: &[f64], truth: &[f64], scale: f64| Curve {
        x: s.t.clone(),
        y: est
            .iter()
            .zip(truth)
            .map(|(a, b)| (a - b) * scale)
            .collect(),
    };
    let largest = e
        .psi
        .iter()
        .zip(&s.psi)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max)
        .to_degrees();
    (
        Some(largest),
        Some(error(&e.psi, &s.psi, 180.0 / std::f64::consts::PI)),
        Some(error(&e.v, &s.v, 1.0)),
    )
}

fn run_case(
    model: &ModelSpec,
    spec: &OutputFeedbackSpec,
    c: &CaseSpec,
    setpoint_deg: f64,
    points_per_period: usize,
) -> Result<FeedbackCase> {
    let design = case_design(model, c);
    let point = design.analyze()?;
    let yaw = design.plant()?;
    let hybrid = HybridPlant::new(&yaw, &design.fins, c.operating_point(), points_per_period)?;
    let step = StepSpec {
        setpoint_deg,
        horizon: c.duration,
        points_per_period,
        ..StepSpec::default()
    };
    let zeros_outside = zeros_outside(&point);
    let mut loops = Vec::new();
    let mut recovery = Vec::new();
    let lqr = match &point.lqr {
        Ok(d) => d,
        Err(e) => {
            let reason = format!("no LQR design: {e}");
            for m in std::iter::once(Measurement::Full).chain(spec.measurements.iter().copied()) {
                loops.push(FeedbackLoop::failed(m, reason.clone()));
            }
            return Ok(FeedbackCase {
                name: c.name.clone(),
                figure: c.figure.clone(),
                controller: ControllerKind::Optimal,
                reference_deg: None,
                freq: c.freq,
                d_cg: c.d_cg,
                n_s: c.n_s,
                period: point.model.period,
                setpoint_deg,
                zeros_outside,
                loops,
                recovery,
                recovery_limit_poles: Vec::new(),
            });
        }
    };
    let robust = |feedback: Option<FeedbackSpec>| -> Result<Option<LoopRobustness>> {
        let Some(r) = &spec.robust else {
            return Ok(None);
        };
        let s = crate::robust::run(&RobustRequest {
            design: design.clone(),
            uncertainty: r.uncertainty.clone(),
            samples: r.samples,
            seed: r.seed,
            step: crate::sim::step::StepSpec {
                setpoint_deg,
                horizon: c.duration,
                ..Default::default()
            },
            feedback,
            ..RobustRequest::default()
        })?;
        Ok(Some(LoopRobustness {
            stable: Proportion {
                count: s.stable_count,
                of: s.samples,
                fraction: s.stable_fraction,
                ci95: s.stable_ci95,
            },
            phase_margin_deg: s.quantiles.phase_margin_deg,
            disk_margin: s.quantiles.disk_margin,
            spectral_radius: s.quantiles.spectral_radius,
        }))
    };
    // The paper's law on the measured state.
    let mut ctrl = RealisticLqr::new(
        lqr.gain,
        step.setpoint(),
        spec.realism(Measurement::Full),
        spec.noise_seed,
    );
    let (figures, resp) = step.run(&hybrid, &mut ctrl)?;
    let (heading, bias) = curves(&resp);
    loops.push(FeedbackLoop {
        measurement: Measurement::Full,
        reason: None,
        estimator_spectral_radius: None,
        spectral_radius: Some(lqr.spectral_radius()),
        margins: Some(margins::of_lqr_sampled(
            lqr,
            &point.model,
            &yaw,
            &design.fins,
        )),
        step: Some(figures),
        tracking: None,
        heading_deg: Some(heading),
        bias_deg: Some(bias),
        heading_estimate_error_deg: None,
        heading_error_deg: None,
        sway_error_mps: None,
        robust: robust(None)?,
    });
    for &m in &spec.measurements {
        let fb = spec.feedback(m);
        let d = match crate::feedback::design(&design, &point, &fb)? {
            Ok(d) => d,
            Err(reason) => {
                loops.push(FeedbackLoop::failed(m, reason));
                continue;
            }
        };
        let mut ctrl =
            RealisticLqr::new(lqr.gain, step.setpoint(), spec.realism(m), spec.noise_seed)
                .with_estimator(&d.kalman, &point.model);
        let (figures, resp) = step.run(&hybrid, &mut ctrl)?;
        let (heading, bias) = curves(&resp);
        let (err, heading_error, sway_error) = estimate_errors(&resp);
        loops.push(FeedbackLoop {
            measurement: m,
            reason: None,
            estimator_spectral_radius: Some(d.kalman.spectral_radius()),
            spectral_radius: Some(d.spectral_radius()),
            margins: Some(d.margins_sampled(&point.model, &yaw, &design.fins)),
            step: Some(figures),
            tracking: None,
            heading_deg: Some(heading),
            bias_deg: Some(bias),
            heading_estimate_error_deg: err,
            heading_error_deg: heading_error,
            sway_error_mps: sway_error,
            robust: robust(Some(fb.clone()))?,
        });
        let cov = fb.noise.covariances(&yaw, point.model.period)?;
        let points = lqg::recovery(&point.model, lqr, m, spec.form, &cov, &spec.ltr)?
            .into_iter()
            .map(|p| RecoveryPoint {
                q: p.q,
                reason: p.reason,
                phase_margin_deg: p.margins.as_ref().and_then(|m| m.phase_margin_deg),
                disk_margin: p.margins.as_ref().map(|m| m.disk_margin),
                loop_gap: p.loop_gap,
            })
            .collect();
        recovery.push(RecoveryCurve {
            measurement: m,
            points,
        });
    }
    Ok(FeedbackCase {
        name: c.name.clone(),
        figure: c.figure.clone(),
        controller: ControllerKind::Optimal,
        reference_deg: None,
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        period: point.model.period,
        setpoint_deg,
        zeros_outside,
        loops,
        recovery,
        recovery_limit_poles: lqg::recovery_limit_poles(&point.model)
            .into_iter()
            .map(Cx::from)
            .collect(),
    })
}

impl FeedbackLoop {
    fn failed(measurement: Measurement, reason: String) -> Self {
        FeedbackLoop {
            measurement,
            reason: Some(reason),
            estimator_spectral_radius: None,
            spectral_radius: None,
            margins: None,
            step: None,
            tracking: None,
            heading_deg: None,
            bias_deg: None,
            heading_estimate_error_deg: None,
            heading_error_deg: None,
            sway_error_mps: None,
            robust: None,
        }
    }
}

/// The heading and the bias staircase of a response, decimated.
fn curves(r: &crate::sim::TimeResponse) -> (Curve, Curve) {
    let deg: Vec<f64> = r.psi.iter().map(|x| x.to_degrees()).collect();
    let (x, y) = decimate(&r.t, &deg, CURVE_POINTS);
    let bias = crate::trace::bias_staircase(r);
    (Curve { x, y }, bias)
}
