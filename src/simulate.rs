//! A closed loop as `bauv simulate` runs it ([`Simulation`]): the optimal law (with the
//! actuator, sensor and plant effects of a [`Realism`], on the measured state or on a Kalman
//! estimate) or the inverse law, on the continuous plant, its points handed to a
//! [`PointSink`] while the run is measured ([`ClosedLoop::pass`]).

use crate::analysis::{DesignPoint, DesignSpec};
use crate::control::inverse::InverseController;
use crate::control::lqg::LqgDesign;
use crate::control::reference::CommandGenerator;
use crate::feedback::FeedbackSpec;
use crate::metrics::{TrackingMeter, TrackingMetrics};
use crate::robust::Realism;
use crate::sim::step::{StepFigures, StepSpec};
use crate::sim::{HybridPlant, PointSink, Samples};
use crate::store::RunError;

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
pub struct Simulation {
    /// The design point.
    pub design: DesignSpec,
    /// The controller.
    pub controller: Controller,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Output points per fin period.
    pub points_per_period: usize,
    /// Actuator, sensor and plant effects (all off: the paper's loop).
    pub realism: Realism,
    /// Key of the sensor noise and of the disturbance noise phases.
    pub noise_seed: u64,
    /// Output feedback: the optimal law on a Kalman estimate from these measurements (`None`:
    /// on the measured state, the paper's law).
    pub feedback: Option<FeedbackSpec>,
}

pub use crate::sizing::MAX_SIMULATE_POINTS;

/// A [`Simulation`] ready to be run, and run again: each pass builds the law afresh, so
/// every pass is the same run.
pub struct ClosedLoop<'a> {
    /// What is run.
    pub simulation: &'a Simulation,
    /// Its design point.
    pub point: &'a DesignPoint,
    /// The plant, with the simulation's effects.
    pub plant: &'a HybridPlant,
    /// The output-feedback design of the optimal law, if any.
    pub lqg: Option<&'a LqgDesign>,
}

/// What a pass measured.
#[derive(Debug, Clone)]
pub enum Measured {
    /// The optimal law's set-point step, and the samples of the run.
    Step {
        /// The step's figures.
        figures: StepFigures,
        /// The samples.
        samples: Box<Samples>,
    },
    /// The inverse law's tracking.
    Tracking(TrackingMetrics),
}

/// What a simulation measures: the step of the optimal law or the inverse law's tracking.
enum LoopMeter {
    Step(crate::sim::step::StepMeter),
    Tracking(TrackingMeter),
}

impl PointSink for LoopMeter {
    fn start(&mut self, layout: &crate::sim::Layout) {
        match self {
            LoopMeter::Step(m) => m.start(layout),
            LoopMeter::Tracking(m) => m.start(layout),
        }
    }
    fn point(&mut self, p: &crate::sim::Point, samples: &crate::sim::Samples) {
        match self {
            LoopMeter::Step(m) => m.point(p, samples),
            LoopMeter::Tracking(m) => m.point(p, samples),
        }
    }
}

impl ClosedLoop<'_> {
    /// Runs the loop once into `sink` beside the measurement; what was measured and the
    /// number of output points. A point holding inf or NaN fails the run.
    pub fn pass(&self, sink: &mut dyn PointSink) -> Result<(Measured, usize), RunError> {
        let req = self.simulation;
        match req.controller {
            Controller::Optimal { setpoint_deg } => {
                crate::sizing::heading_deg("setpoint_deg", setpoint_deg)?
            }
            Controller::Inverse { amplitude_deg, .. } => {
                crate::sizing::heading_deg("amplitude_deg", amplitude_deg)?
            }
        }
        let (mut law, mut meter): (Box<dyn crate::sim::Controller>, LoopMeter) =
            match req.controller {
                Controller::Optimal { setpoint_deg } => {
                    let design = self
                        .point
                        .lqr
                        .as_ref()
                        .map_err(|e| RunError::Failed(format!("optimal controller: {e}")))?;
                    let step = StepSpec {
                        setpoint_deg,
                        horizon: req.duration,
                        points_per_period: req.points_per_period,
                        ..StepSpec::default()
                    };
                    let mut ctrl = crate::robust::RealisticLqr::new(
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
                    let design = self
                        .point
                        .inverse
                        .as_ref()
                        .map_err(|e| RunError::Failed(format!("inverse controller: {e}")))?;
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
        let mut finite = crate::sim::output::FiniteCheck::default();
        let (layout, samples) = self.plant.simulate_into(
            law.as_mut(),
            req.duration,
            nalgebra::Vector3::zeros(),
            &mut (sink, &mut (&mut meter, &mut finite)),
        )?;
        // No output holds inf or NaN: a loop that leaves double range (an unstable loop run
        // long enough) is a failed computation.
        if let Some(t) = finite.first_bad {
            return Err(RunError::Failed(format!(
                "the simulated loop leaves double range at t = {t:.3} s (it diverges); shorten --duration or change the design"
            )));
        }
        let measured = match meter {
            LoopMeter::Step(m) => Measured::Step {
                figures: m.finish(&samples),
                samples: Box::new(samples),
            },
            LoopMeter::Tracking(m) => Measured::Tracking(m.finish(&samples).ok_or_else(|| {
                RunError::Failed("the inverse simulation recorded no tracking output".into())
            })?),
        };
        Ok((measured, layout.points))
    }
}
