//! `bauv export`: the controller of one design point, or a schedule over the fin frequency,
//! as dependency-free C99 with its test vectors, written to a folder.

use std::io::Write;
use std::path::PathBuf;

use bauv::export::{ExportSpec, FreqSchedule, Law, RunSpec};
use clap::{Args, ValueEnum};

use super::args::{DesignArgs, EstimatorArgs, finite, positive, whole_usize};
use super::error::{CommandError, CommandResult, bad, design_error, feedback_error};

#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
pub enum LawKind {
    /// LQR with integral action to a heading set point
    Optimal,
    /// Inverse controller tracking a heading reference (ψ_ref is y_r[k + r])
    Inverse,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The folder to write (bauv_controller.h, bauv_controller.c, check.c, vectors.csv,
    /// controller.json and, with a schedule, verification.json)
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The control law
    #[arg(long, value_enum, default_value = "optimal")]
    law: LawKind,
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// A schedule over the fin frequency: COUNT nodes from START to STOP [Hz] at the design's
    /// d_cg and n_s (optimal law); --freq must lie in it
    #[arg(long, value_name = "START:STOP:COUNT")]
    schedule_freq: Option<String>,
    /// Verification frequencies strictly between two nodes of the schedule [1 to 64;
    /// default 8]
    #[arg(long, value_name = "N", value_parser = whole_usize, allow_hyphen_values = true)]
    verify_points: Option<usize>,
    /// Heading set point ψ* of the optimal law's test runs [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    setpoint_deg: Option<f64>,
    /// Amplitude d* of the inverse law's reference in its test runs [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    amplitude_deg: Option<f64>,
    /// Frequency ω_r of the inverse law's reference [rad/s]
    #[arg(long, value_name = "RAD_PER_S", value_parser = finite, allow_hyphen_values = true)]
    omega_r: Option<f64>,
    /// Length of each test run [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_hyphen_values = true)]
    duration: f64,
    /// Heading sensor noise σ of the noisy test run [deg]
    #[arg(long, value_name = "DEG", default_value = "0.5", value_parser = finite, allow_hyphen_values = true)]
    run_noise_deg: f64,
    /// Gyro noise σ_r of the noisy test run, with --measure psi,r [deg/s; default 0.1]
    #[arg(long, value_name = "DEGPS", value_parser = finite, allow_hyphen_values = true)]
    run_gyro_noise_degps: Option<f64>,
    /// Seed of the noisy test run's noise
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        allow_hyphen_values = true
    )]
    seed: u64,
}

fn schedule(text: &str) -> CommandResult<FreqSchedule> {
    let parts: Vec<&str> = text.split(':').collect();
    let fail = |why: &str| bad("schedule-freq", text, why.into());
    if parts.len() != 3 {
        return Err(fail("expected START:STOP:COUNT, e.g. 6:10:5"));
    }
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(start), Some(stop)) = (num(parts[0]), num(parts[1])) else {
        return Err(fail("START and STOP must be numbers [Hz]"));
    };
    let count = parts[2]
        .trim()
        .parse::<usize>()
        .map_err(|_| fail("COUNT must be a whole number"))?;
    Ok(FreqSchedule { start, stop, count })
}

/// The library request of the arguments; options that the law does not use are refused.
pub fn request(a: &ExportArgs) -> CommandResult<ExportSpec> {
    let law = match a.law {
        LawKind::Optimal => {
            for (option, v) in [("amplitude-deg", a.amplitude_deg), ("omega-r", a.omega_r)] {
                if let Some(v) = v {
                    return Err(bad(
                        option,
                        &v.to_string(),
                        "applies to --law inverse".into(),
                    ));
                }
            }
            Law::Optimal {
                setpoint_deg: a.setpoint_deg.unwrap_or(15.0),
            }
        }
        LawKind::Inverse => {
            if let Some(v) = a.setpoint_deg {
                return Err(bad(
                    "setpoint-deg",
                    &v.to_string(),
                    "applies to --law optimal".into(),
                ));
            }
            Law::Inverse {
                amplitude_deg: a.amplitude_deg.unwrap_or(15.0),
                omega_r: a.omega_r.unwrap_or(0.2),
            }
        }
    };
    // y's order is the measurement's: an exported controller reads y[0] as ψ, so the order
    // typed must be the order wired.
    if let Some(m) = &a.estimator.measure {
        let typed: String = m.chars().filter(|c| !c.is_whitespace()).collect();
        if typed == "r,psi" {
            return Err(bad(
                "measure",
                m,
                "the controller's y is (psi, r) in that order: write psi,r".into(),
            ));
        }
    }
    let feedback = a.estimator.spec()?;
    if feedback.as_ref().is_some_and(|f| !f.ltr.is_empty()) {
        let q = &feedback.as_ref().expect("checked").ltr;
        return Err(bad(
            "ltr",
            &super::args::comma_list(q),
            "a recovery curve belongs to `bauv analyze`; an exported controller has one filter"
                .into(),
        ));
    }
    let measured_rate = feedback
        .as_ref()
        .is_some_and(|f| f.measurement == bauv::control::kalman::Measurement::PsiR);
    if let (false, Some(v)) = (measured_rate, a.run_gyro_noise_degps) {
        return Err(bad(
            "run-gyro-noise-degps",
            &v.to_string(),
            "the gyro is measured only with --measure psi,r".into(),
        ));
    }
    let schedule = a.schedule_freq.as_deref().map(schedule).transpose()?;
    if let (None, Some(v)) = (&schedule, a.verify_points) {
        return Err(bad(
            "verify-points",
            &v.to_string(),
            "applies to a schedule (--schedule-freq)".into(),
        ));
    }
    Ok(ExportSpec {
        design: a.design.spec(),
        law,
        feedback,
        schedule,
        runs: RunSpec {
            duration_s: a.duration,
            noise_deg: a.run_noise_deg,
            gyro_noise_degps: if measured_rate {
                a.run_gyro_noise_degps.unwrap_or(0.1)
            } else {
                0.0
            },
            seed: a.seed,
        },
        verify_points: a.verify_points.unwrap_or(8),
    })
}

/// The option of a field of an [`ExportSpec`].
fn export_error(e: bauv::Error) -> CommandError {
    let option = match e.field() {
        "schedule_freq" => "schedule-freq",
        "verify_points" => "verify-points",
        "setpoint_deg" => "setpoint-deg",
        "amplitude_deg" => "amplitude-deg",
        "omega_r" => "omega-r",
        "duration" => "duration",
        "noise_deg" => "run-noise-deg",
        "gyro_noise_degps" => "run-gyro-noise-degps",
        f if f.starts_with("feedback.") => return feedback_error(e),
        _ => return design_error(e),
    };
    CommandError::option(option, e)
}

pub fn run(a: ExportArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let spec = request(&a)?;
    spec.validate().map_err(export_error)?;
    // The folder is checked before the work: one bauv did not write is never replaced.
    bauv::store::may_replace(&a.out)?;
    let exported = bauv::export::run(&spec).map_err(export_error)?;
    exported.write(&a.out)?;
    let data = &exported.export.data;
    let mut text = format!(
        "wrote {}: the {} law, measuring {}, {} node{} ({})\n",
        a.out.display(),
        data.law,
        data.measurement.name(),
        data.nodes.len(),
        if data.nodes.len() == 1 { "" } else { "s" },
        bauv::export::FILES
            .iter()
            .take(if exported.verification.is_some() {
                6
            } else {
                5
            })
            .copied()
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Some(v) = &exported.verification {
        let w = v.worst();
        let between = v.points.iter().filter(|p| !p.node).count();
        text.push_str(&format!(
            "verified at {} frequencies ({} between nodes): worst between nodes at {:.6} Hz, spectral radius {:.6}, disk margin {:.4}, settling {}\n",
            v.points.len(),
            between,
            w.freq_hz,
            w.spectral_radius,
            w.disk_margin,
            w.settling_s
                .map_or("not within the run".to_string(), |s| format!("{s:.2} s"))
        ));
    }
    text.push_str(&format!(
        "check: cd {} && cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 check.c bauv_controller.c -lm -o check && ./check\n",
        a.out.display()
    ));
    stdout
        .write_all(text.as_bytes())
        .map_err(CommandError::Stdout)?;
    for run in ["step", "noisy"] {
        let largest = bauv::export::vectors::largest_bias_deg(&exported.rows, run);
        if largest > 20.0 {
            super::terminal::note(&format!(
                "the {run} run's bias reaches {largest:.1}°, beyond the CFD data's 20°: the fin model extrapolates there"
            ));
        }
    }
    Ok(())
}
