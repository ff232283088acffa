//! `bauv simulate`: a closed loop on the continuous plant, as CSV.

use std::io::Write;
use std::path::PathBuf;

use bauv::report::text;
use bauv::simulate::{ClosedLoop, Controller, MAX_SIMULATE_POINTS, Measured, Simulation};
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
    #[arg(long, value_name = "N", default_value = "50", value_parser = whole_usize, allow_hyphen_values = true)]
    points_per_period: usize,
    /// Write the CSV to FILE instead of standard output
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[command(flatten)]
    realism: RealismArgs,
    /// Seed of the sensor noise and of the disturbance noise phases
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        allow_hyphen_values = true
    )]
    noise_seed: u64,
    #[command(flatten)]
    estimator: EstimatorArgs,
}

/// What `bauv simulate` runs, and where its CSV goes.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// The simulation.
    pub simulation: Simulation,
    /// Write the CSV here instead of standard output.
    pub csv: Option<PathBuf>,
}

/// `bauv simulate`: the closed loop on the continuous plant, as CSV; with `--csv` a
/// one-line summary is returned for standard error.
pub fn simulate(
    request: &SimulateRequest,
    stdout: &mut dyn Write,
) -> CommandResult<Option<String>> {
    let req = &request.simulation;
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
    match req.controller {
        Controller::Optimal { setpoint_deg } => {
            bauv::sizing::heading_deg("setpoint_deg", setpoint_deg)
                .map_err(|e| CommandError::option("setpoint-deg", e))?
        }
        Controller::Inverse { amplitude_deg, .. } => {
            bauv::sizing::heading_deg("amplitude_deg", amplitude_deg)
                .map_err(|e| CommandError::option("amplitude-deg", e))?
        }
    }
    spec.operating_point().validate().map_err(design_error)?;
    bauv::sizing::step(spec.freq, spec.n_s, req.duration, req.points_per_period).map_err(|e| {
        let field = e.field();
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
            spec.operating_point(),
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
    let run = ClosedLoop {
        simulation: req,
        point: &point,
        plant: &plant,
        lqg: lqg.as_ref(),
    };
    // Two passes over the same deterministic run, neither holding its points: the first
    // measures it and proves it finite, so that nothing is written for a loop that leaves
    // double range; the second writes the CSV.
    let (measured, rows) = run.pass(&mut bauv::sim::output::FiniteCheck::default())?;
    let summary = summary(&measured, &run);
    match &request.csv {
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
    req: &Simulation,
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

/// The one-line summary of a simulation for standard error.
fn summary(measured: &Measured, run: &ClosedLoop) -> String {
    match measured {
        Measured::Step { figures, samples } => {
            let mut summary = text::step_summary(figures);
            if let (Some(d), Some(fb)) = (run.lqg, &run.simulation.feedback) {
                summary.push_str(&text::estimate_summary(samples, d, fb));
            }
            summary
        }
        Measured::Tracking(m) => format!(
            "inverse: max |y_a − y_r| at samples k ≥ {} {:.2e}°, max |ψ − y_r| {:.3}°, max |β| {:.3}°",
            m.from_sample,
            m.sample_error.to_degrees(),
            m.heading_error.to_degrees(),
            m.max_abs_bias.to_degrees()
        ),
    }
}

/// Runs `bauv simulate`.
pub fn run(a: SimulateArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let realism = a.realism.realism()?;
    let feedback = a
        .estimator
        .spec_on(bauv::control::kalman::NoiseModel::from_realism(&realism))?;
    let simulation = Simulation {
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
        feedback,
    };
    let req = SimulateRequest {
        simulation,
        csv: a.csv,
    };
    if let Some(summary) = simulate(&req, stdout)? {
        note(&summary);
    }
    Ok(())
}
