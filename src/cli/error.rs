//! The binary's errors: [`CommandError`] with its exit code, and the library's field names
//! as the options that set them.

use bauv::report::ReportError;
use bauv::store::{RunError, StoreError};
use bauv::study::StudyError;

/// A usage error on `option` with its value quoted.
pub fn bad(option: &str, value: &str, reason: String) -> CommandError {
    CommandError::Option {
        option: option.into(),
        value: format!("'{value}'"),
        reason,
    }
}

/// Why a command did not complete.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    /// An option has a value the model cannot use (exit status 2).
    #[error("invalid value {value} for `--{option}`: {reason}")]
    Option {
        /// The option, without dashes.
        option: String,
        /// The value, shortened when long.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// A study file cannot be used (exit status 2).
    #[error(transparent)]
    Study(#[from] StudyError),
    /// Bad input to the library (exit status 2).
    #[error(transparent)]
    Invalid(#[from] bauv::Error),
    /// Two outputs of one run share a path (exit status 2).
    #[error("`--{first}` and `--{second}` name the same file {path}; give each its own")]
    SameOutput {
        /// One option.
        first: &'static str,
        /// The other.
        second: &'static str,
        /// The path.
        path: String,
    },
    /// An output would overwrite or remove an input of the same run (exit status 2).
    #[error("{output} {path} would overwrite or remove the input {input}; write elsewhere")]
    OutputIsInput {
        /// The output (option or folder).
        output: String,
        /// The input it collides with.
        input: String,
        /// The output path.
        path: String,
    },
    /// Writing or reading a report failed (exit status 1; 2 for a folder bauv did not write).
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Writing an output file failed (exit status 1).
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Writing to standard output failed (exit status 1).
    #[error("writing to standard output: {0}")]
    Stdout(std::io::Error),
    /// Shard files that are not one whole run (exit status 2).
    #[error("{path}: {reason}")]
    Shards {
        /// The offending file (or the set, for a missing shard).
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The computation has no answer for this input, or a spec is not met (exit status 1).
    #[error("{0}")]
    Failed(String),
}

impl From<RunError> for CommandError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Invalid(e) => CommandError::Invalid(e),
            RunError::Store(e) => CommandError::Store(e),
            RunError::Stdout(e) => CommandError::Stdout(e),
            RunError::Shards { path, reason } => CommandError::Shards { path, reason },
            RunError::Failed(reason) => CommandError::Failed(reason),
            other => CommandError::Failed(other.to_string()),
        }
    }
}

impl CommandError {
    /// 2 for a usage or validation error, 1 for a computation or output that failed.
    pub fn exit_code(&self) -> u8 {
        match self {
            // A valid request without an answer, or an output that failed: not a usage error.
            CommandError::Invalid(bauv::Error::NoSolution { .. } | bauv::Error::Output { .. }) => 1,
            CommandError::Option { .. }
            | CommandError::Study(_)
            | CommandError::Invalid(_)
            | CommandError::SameOutput { .. }
            | CommandError::OutputIsInput { .. }
            | CommandError::Shards { .. }
            | CommandError::Report(ReportError::Store(
                StoreError::NotAReport { .. } | StoreError::Input { .. },
            ))
            | CommandError::Report(ReportError::FileName { .. } | ReportError::Undrawable(_))
            | CommandError::Report(ReportError::Store(
                StoreError::ForeignFile { .. } | StoreError::NotAFolder { .. },
            ))
            | CommandError::Store(
                StoreError::NotAReport { .. }
                | StoreError::Input { .. }
                | StoreError::ForeignFile { .. }
                | StoreError::NotAFolder { .. },
            ) => 2,
            _ => 1,
        }
    }

    /// A library error about `field`, named as the command-line option `option`.
    pub fn option(option: &str, e: bauv::Error) -> Self {
        CommandError::Option {
            option: option.to_string(),
            value: e.value().to_string(),
            reason: e.reason().to_string(),
        }
    }
}

/// Result alias for commands.
pub type CommandResult<T> = std::result::Result<T, CommandError>;

/// A library error about a design point, named as the command-line option that set it.
pub fn design_error(e: bauv::Error) -> CommandError {
    let field = e.field();
    let option = match field {
        "freq" => "freq",
        "d_cg" => "dcg",
        "n_s" => "ns",
        "mu" | "weights.mu" => "mu",
        f if f.starts_with("q") || f.starts_with("weights.q") => "q",
        f if f.starts_with("tracking") => "tracking",
        _ => return CommandError::Invalid(e),
    };
    CommandError::option(option, e)
}

/// An error of a request's `feedback` block as the estimator option that was given.
pub fn feedback_error(e: bauv::Error) -> CommandError {
    let field = e.field();
    let f = field.strip_prefix("feedback.").unwrap_or(field);
    CommandError::option(feedback_option(f.strip_prefix("noise.").unwrap_or(f)), e)
}

/// The command-line option of a field of a [`bauv::feedback::FeedbackSpec`].
pub fn feedback_option(field: &str) -> &'static str {
    match field {
        "heading_noise_deg" => "sensor-noise-deg",
        "quantization_deg" => "sensor-quantization-deg",
        "gyro_noise_degps" => "gyro-noise-degps",
        "sway_force_n" | "yaw_moment_nm" => "process-noise",
        "ltr" => "ltr",
        _ => "measure",
    }
}

/// The command-line option of a field of a [`bauv::robust::Realism`].
pub fn realism_option(field: &str) -> Option<&'static str> {
    Some(match field {
        "max_bias_deg" => "max-bias-deg",
        "rate_limit_deg" => "rate-limit-deg",
        "noise_deg" => "noise-deg",
        "quantization_deg" => "quantization-deg",
        "gyro_noise_degps" => "rate-noise-degps",
        "servo_tau_s" => "servo-tau",
        "disturbance.current_y" => "current-y",
        "disturbance.current_n" => "current-n",
        f if f.starts_with("disturbance.waves") => "wave-y/--wave-n",
        f if f.starts_with("disturbance.noise") => "noise-y/--noise-n/--pm-y/--pm-n",
        _ => return None,
    })
}

/// The option of a realism field, naming the one option a wave or a noise was given with
/// (`disturbance.waves[1].amplitude` of a yaw-moment wave is `--wave-n`).
pub fn realism_option_in(field: &str, realism: &bauv::robust::Realism) -> Option<&'static str> {
    use bauv::sim::effects::{Axis, Spectrum};
    let index = |prefix: &str| -> Option<usize> {
        field.strip_prefix(prefix)?.split(']').next()?.parse().ok()
    };
    let d = &realism.disturbance;
    if let Some(w) = index("disturbance.waves[").and_then(|i| d.waves.get(i)) {
        return Some(match w.axis {
            Axis::Y => "wave-y",
            Axis::N => "wave-n",
        });
    }
    if let Some(n) = index("disturbance.noise[").and_then(|i| d.noise.get(i)) {
        return Some(match (n.spectrum, n.axis) {
            (Spectrum::Flat, Axis::Y) => "noise-y",
            (Spectrum::Flat, Axis::N) => "noise-n",
            (Spectrum::PiersonMoskowitz, Axis::Y) => "pm-y",
            (Spectrum::PiersonMoskowitz, Axis::N) => "pm-n",
        });
    }
    realism_option(field)
}

/// A realism error as the option that was given.
pub fn realism_error(realism: &bauv::robust::Realism) -> impl Fn(bauv::Error) -> CommandError + '_ {
    move |e| {
        let field = e.field();
        match realism_option_in(field, realism) {
            Some(option) => CommandError::option(option, e),
            None => CommandError::Invalid(e),
        }
    }
}

/// The `bauv tune --robust` option of a field of a robust tuning request.
pub fn robust_tune_option(field: &str) -> Option<&'static str> {
    Some(match field.trim_start_matches("robust.") {
        "confidence" => "confidence",
        "min_probability" => "min-probability",
        "validation_samples" | "samples" => "validation-samples",
        "scenarios" => "scenarios",
        "analysis_samples" => "analysis-samples",
        "max_rounds" => "rounds",
        "tuning_seed" => "tuning-seed",
        "seed" => "seed",
        "family" => "family",
        "specs" => return None,
        f => return robust_option(f),
    })
}

/// The command-line option of a field of a Monte Carlo request.
pub fn robust_option(field: &str) -> Option<&'static str> {
    use bauv::robust::{Param, montecarlo::Figure};
    Some(match field {
        "samples" => "samples",
        "seed" => "seed",
        "freq" => "freq",
        "d_cg" => "dcg",
        "n_s" => "ns",
        "mu" => "mu",
        "shard" => "shard",
        "duration" | "horizon" => "duration",
        "points_per_period" => "points-per-period",
        "setpoint_deg" => "setpoint-deg",
        "max_bias_deg" => "max-bias-deg",
        "rate_limit_deg" => "rate-limit-deg",
        "noise_deg" => "noise-deg",
        "quantization_deg" => "quantization-deg",
        f if realism_option(f).is_some() => return realism_option(f),
        f if f.starts_with("q[") => "q",
        f if Figure::parse(f).is_some() => "spec",
        f if Param::parse(f).is_some() || f == "uncertainty" => "uniform/--normal",
        _ => return None,
    })
}

pub fn robust_error(realism: &bauv::robust::Realism) -> impl Fn(bauv::Error) -> CommandError + '_ {
    move |e| {
        if matches!(e, bauv::Error::NoSolution { .. }) {
            // No nominal design: a computation without an answer, as in `bauv simulate`.
            return CommandError::Failed(e.to_string());
        }
        let field = e.field();
        if field.starts_with("feedback.") {
            return feedback_error(e);
        }
        match realism_option_in(field, realism).or_else(|| robust_option(field)) {
            Some(option) => CommandError::option(option, e),
            None => CommandError::Invalid(e),
        }
    }
}
