//! `bauv simulate`: a closed loop on the continuous plant, as CSV.

use std::io::Write;
use std::path::PathBuf;

use bauv::analysis::DesignSpec;
use bauv::control::inverse::InverseController;
use bauv::control::reference::CommandGenerator;
use bauv::metrics::TrackingMeter;
use bauv::report::text;
use bauv::sim::HybridPlant;
use bauv::sim::step::StepSpec;
use bauv::store;
use clap::{Args, ValueEnum};

use super::args::{DesignArgs, EstimatorArgs, RealismArgs, finite, positive, whole_usize};
use super::error::{CommandError, CommandResult, design_error, feedback_error, realism_error};
use super::terminal::note;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ControllerKind {
    /// LQR with integral action, heading set point
    Optimal,
    /// Inverse controller tracking a sinusoidal heading reference
    Inverse,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Controller to close the loop with
    #[arg(long, value_enum, default_value = "optimal")]
    controller: ControllerKind,
    #[command(flatten)]
    design: DesignArgs,
    /// Simulated time [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_hyphen_values = true)]
    duration: f64,
    /// Heading set point ψ* of the optimal controller [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_hyphen_values = true)]
    setpoint_deg: f64,
    /// Amplitude d* of the inverse controller's sinusoidal reference [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_hyphen_values = true)]
    amplitude_deg: f64,
    /// Frequency ω_r of the sinusoidal reference [rad/s]
    #[arg(long, value_name = "RAD_PER_S", default_value = "0.2", value_parser = finite, allow_hyphen_values = true)]
    omega_r: f64,
    /// Output points per fin period [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "50", value_parser = whole_usize)]
    points_per_period: usize,
    /// Write the CSV to FILE instead of standard output
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[command(flatten)]
    realism: RealismArgs,
    /// Seed of the sensor noise and of the disturbance noise phases
    #[arg(long, value_name = "S", default_value = "1")]
    noise_seed: u64,
    #[command(flatten)]
    estimator: EstimatorArgs,
}

/// The controller `bauv simulate` closes the loop with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Controller {
    /// LQR with integral action to a heading set point.
    Optimal {
        /// ψ* \[deg\].
        setpoint_deg: f64,
    },
    /// Inverse controller tracking a sinusoidal heading reference.
    Inverse {
        /// d* \[deg\].
        amplitude_deg: f64,
        /// ω_r \[rad/s\].
        omega_r: f64,
    },
}

/// What `bauv simulate` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// The design point.
    pub design: DesignSpec,
    /// The controller.
    pub controller: Controller,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Output points per fin period.
    pub points_per_period: usize,
    /// Write the CSV here instead of standard output.
    pub csv: Option<PathBuf>,
    /// Actuator, sensor and plant effects (all off: the paper's loop).
    pub realism: bauv::robust::Realism,
    /// Key of the sensor noise and of the disturbance noise phases.
    pub noise_seed: u64,
    /// Output feedback: the optimal law on a Kalman estimate from these measurements (`None`:
    /// on the measured state, the paper's law).
    pub feedback: Option<bauv::feedback::FeedbackSpec>,
}

/// Most output points `simulate` writes.
pub const MAX_SIMULATE_POINTS: f64 = 2e7;

/// `bauv simulate`: the closed loop on the continuous plant, as CSV; with `--csv` a
/// one-line summary is returned for standard error.
pub fn simulate(req: &SimulateRequest, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let spec = &req.design;
    let points = req.duration * spec.freq * req.points_per_period as f64;
    if points.is_nan() || points > MAX_SIMULATE_POINTS {
        let count = if points.is_finite() {
            format!("{points:.3e}")
        } else {
            "more than 1e308".into()
        };
        return Err(CommandError::Option {
            option: "duration".into(),
            value: bauv::error::format_value(req.duration),
            reason: format!(
                "duration × freq × points-per-period is {count} output points, over the limit of {MAX_SIMULATE_POINTS:.0e}"
            ),
        });
    }
    bauv::discretize::check_design(spec.freq, spec.n_s, spec.d_cg).map_err(design_error)?;
    bauv::sizing::step(spec.freq, spec.n_s, req.duration, req.points_per_period).map_err(|e| {
        let bauv::Error::InvalidParameter { ref field, .. } = e;
        let option = if field == "n_s" { "ns" } else { "duration" };
        CommandError::option(option, e)
    })?;
    let point = spec.analyze().map_err(design_error)?;
    let realism = &req.realism;
    realism.validate().map_err(realism_error(realism))?;
    if let Controller::Inverse { .. } = req.controller
        && let Some((option, value)) = realism.sampled_option()
    {
        return Err(CommandError::Option {
            option: option.into(),
            value,
            reason: "applies to the optimal controller; the inverse controller takes the plant effects (--servo-tau and the disturbances) only".into(),
        });
    }
    if let Some(fb) = &req.feedback {
        check_simulated_feedback(req, fb)?;
    } else if realism.gyro_noise_degps > 0.0 {
        return Err(CommandError::Option {
            option: "rate-noise-degps".into(),
            value: bauv::error::format_value(realism.gyro_noise_degps),
            reason: "the gyro is read only by an estimator: add --measure psi,r".into(),
        });
    }
    let plant = realism
        .plant(
            &spec.plant()?,
            &spec.fins,
            spec.freq,
            spec.n_s,
            spec.d_cg,
            req.points_per_period,
            req.noise_seed,
        )
        .map_err(realism_error(realism))?;
    // Output feedback: the filter of the optimal law.
    let lqg = match (&req.controller, &req.feedback) {
        (Controller::Optimal { .. }, Some(fb)) => Some(
            bauv::feedback::design(spec, &point, fb)?
                .map_err(|e| CommandError::Failed(format!("output feedback: {e}")))?,
        ),
        _ => None,
    };
    let run = SimulatedLoop {
        req,
        point: &point,
        plant: &plant,
        lqg: lqg.as_ref(),
    };
    // Two passes over the same deterministic run, neither holding its points: the first
    // measures it and proves it finite, so that nothing is written for a loop that leaves
    // double range; the second writes the CSV.
    let (summary, rows) = run.pass(&mut bauv::sim::output::FiniteCheck::default())?;
    match &req.csv {
        Some(path) => {
            store::atomic_file(path, |w| -> CommandResult<()> {
                let mut csv = text::CsvRows::new(w);
                run.pass(&mut csv)?;
                csv.finish()
                    .map_err(|e| CommandError::Store(store::io_error(path)(e)))
            })?;
            Ok(Some(format!(
                "{summary}\nwrote {} ({rows} rows)",
                path.display()
            )))
        }
        None => {
            let mut w = std::io::BufWriter::new(stdout);
            let mut csv = text::CsvRows::new(&mut w);
            run.pass(&mut csv)?;
            csv.finish()
                .and_then(|_| w.flush())
                .map_err(CommandError::Stdout)?;
            Ok(None)
        }
    }
}

/// Refuses what a simulated output-feedback loop cannot take: the inverse controller, a
/// recovery curve (an `analyze` output), and gyro noise without the gyro.
pub fn check_simulated_feedback(
    req: &SimulateRequest,
    fb: &bauv::feedback::FeedbackSpec,
) -> CommandResult<()> {
    use bauv::control::kalman::Measurement;
    if let Controller::Inverse { .. } = req.controller {
        return Err(CommandError::Option {
            option: "measure".into(),
            value: fb.measurement.name().into(),
            reason: "output feedback applies to the optimal controller".into(),
        });
    }
    fb.validate_for("a simulation").map_err(feedback_error)?;
    if fb.measurement != Measurement::PsiR && req.realism.gyro_noise_degps > 0.0 {
        return Err(CommandError::Option {
            option: "rate-noise-degps".into(),
            value: bauv::error::format_value(req.realism.gyro_noise_degps),
            reason: "the gyro is read only with --measure psi,r".into(),
        });
    }
    fb.validate().map_err(feedback_error)
}

/// The loop `bauv simulate` runs, ready to be run again: each pass builds the law afresh,
/// so every pass is the same run.
pub struct SimulatedLoop<'a> {
    req: &'a SimulateRequest,
    point: &'a bauv::analysis::DesignPoint,
    plant: &'a HybridPlant,
    lqg: Option<&'a bauv::control::lqg::LqgDesign>,
}

/// What a simulation measures: the step of the optimal law or the inverse law's tracking.
pub enum LoopMeter {
    Step(bauv::sim::step::StepMeter),
    Tracking(TrackingMeter),
}

impl bauv::sim::PointSink for LoopMeter {
    fn start(&mut self, layout: &bauv::sim::Layout) {
        match self {
            LoopMeter::Step(m) => m.start(layout),
            LoopMeter::Tracking(m) => m.start(layout),
        }
    }
    fn point(&mut self, p: &bauv::sim::Point, samples: &bauv::sim::Samples) {
        match self {
            LoopMeter::Step(m) => m.point(p, samples),
            LoopMeter::Tracking(m) => m.point(p, samples),
        }
    }
}

impl SimulatedLoop<'_> {
    /// Runs the loop once into `sink` beside the measurement; the one-line summary and the
    /// number of output points. A point holding inf or NaN fails the run.
    pub fn pass(&self, sink: &mut dyn bauv::sim::PointSink) -> CommandResult<(String, usize)> {
        let req = self.req;
        let (mut law, mut meter): (Box<dyn bauv::sim::Controller>, LoopMeter) =
            match req.controller {
                Controller::Optimal { setpoint_deg } => {
                    let design =
                        self.point.lqr.as_ref().map_err(|e| {
                            CommandError::Failed(format!("optimal controller: {e}"))
                        })?;
                    let step = StepSpec {
                        setpoint_deg,
                        horizon: req.duration,
                        points_per_period: req.points_per_period,
                        ..StepSpec::default()
                    };
                    let mut ctrl = bauv::robust::RealisticLqr::new(
                        design.gain,
                        step.setpoint(),
                        req.realism.clone(),
                        req.noise_seed,
                    );
                    if let Some(d) = self.lqg {
                        ctrl = ctrl.with_estimator(&d.kalman, &self.point.model);
                    }
                    (Box::new(ctrl), LoopMeter::Step(step.meter(self.plant)))
                }
                Controller::Inverse {
                    amplitude_deg,
                    omega_r,
                } => {
                    let design =
                        self.point.inverse.as_ref().map_err(|e| {
                            CommandError::Failed(format!("inverse controller: {e}"))
                        })?;
                    let generator = CommandGenerator {
                        amplitude: amplitude_deg.to_radians(),
                        omega_r,
                        ..CommandGenerator::default()
                    };
                    let samples = (req.duration / self.point.model.period).ceil() as usize + 1;
                    let ctrl = InverseController::with_generator(
                        &self.point.model,
                        design,
                        &generator,
                        samples,
                    );
                    let meter = TrackingMeter::new(design.relative_degree);
                    (Box::new(ctrl), LoopMeter::Tracking(meter))
                }
            };
        let mut finite = bauv::sim::output::FiniteCheck::default();
        let (layout, samples) = self.plant.simulate_into(
            law.as_mut(),
            req.duration,
            nalgebra::Vector3::zeros(),
            &mut (sink, &mut (&mut meter, &mut finite)),
        )?;
        // No output holds inf or NaN: a loop that leaves double range (an unstable loop run
        // long enough) is a failed computation.
        if let Some(t) = finite.first_bad {
            return Err(CommandError::Failed(format!(
                "the simulated loop leaves double range at t = {t:.3} s (it diverges); shorten --duration or change the design"
            )));
        }
        let summary = match meter {
            LoopMeter::Step(m) => {
                let mut summary = text::step_summary(&m.finish(&samples));
                if let (Some(d), Some(fb)) = (self.lqg, &req.feedback) {
                    summary.push_str(&text::estimate_summary(&samples, d, fb));
                }
                summary
            }
            LoopMeter::Tracking(m) => {
                let m = m.finish(&samples).ok_or_else(|| {
                    CommandError::Failed(
                        "the inverse simulation recorded no tracking output".into(),
                    )
                })?;
                format!(
                    "inverse: max |y_a − y_r| at samples k ≥ {} {:.2e}°, max |ψ − y_r| {:.3}°, max |β| {:.3}°",
                    m.from_sample,
                    m.sample_error.to_degrees(),
                    m.heading_error.to_degrees(),
                    m.max_abs_bias.to_degrees()
                )
            }
        };
        Ok((summary, layout.points))
    }
}

/// Runs `bauv simulate`.
pub fn run(a: SimulateArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let realism = a.realism.realism()?;
    let feedback = a
        .estimator
        .spec_on(bauv::control::kalman::NoiseModel::from_realism(&realism))?;
    let req = SimulateRequest {
        design: a.design.spec(),
        controller: match a.controller {
            ControllerKind::Optimal => Controller::Optimal {
                setpoint_deg: a.setpoint_deg,
            },
            ControllerKind::Inverse => Controller::Inverse {
                amplitude_deg: a.amplitude_deg,
                omega_r: a.omega_r,
            },
        },
        duration: a.duration,
        points_per_period: a.points_per_period,
        realism,
        noise_seed: a.noise_seed,
        csv: a.csv,
        feedback,
    };
    if let Some(summary) = simulate(&req, stdout)? {
        note(&summary);
    }
    Ok(())
}
