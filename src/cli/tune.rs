//! `bauv tune`: LQR weights for step-response specs, nominal or robust.

use std::io::Write;
use std::path::PathBuf;

use bauv::analysis::DesignSpec;
use bauv::control::lqr::LqrWeights;
use bauv::report::text;
use bauv::shard::Shard;
use bauv::store;
use bauv::tune::{TuneSettings, TuneSpecs, TuneStatus};
use clap::Args;

use super::args::{
    EstimatorArgs, PlantEffectArgs, finite, positive, shard, uncertainty, whole, whole_usize,
};
use super::error::{
    CommandError, CommandResult, design_error, feedback_error, realism_option_in,
    robust_tune_option,
};
use super::terminal::{note, out};

#[derive(Args, Debug)]
pub struct TuneArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_hyphen_values = true)]
    freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_hyphen_values = true)]
    dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole, allow_hyphen_values = true)]
    ns: u32,
    /// Largest |β| allowed [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    max_bias_deg: Option<f64>,
    /// Settle within ±2 % of the step by this time, judged on the intersample heading [s]
    #[arg(long, value_name = "S", value_parser = finite, allow_hyphen_values = true)]
    settle_s: Option<f64>,
    /// Largest heading swing opposite to the step [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    max_undershoot_deg: Option<f64>,
    /// Largest closed-loop pole modulus [below 1]
    #[arg(long, value_name = "R", value_parser = finite, allow_hyphen_values = true)]
    pole_radius: Option<f64>,
    /// Smallest phase margin of the LQR loop broken at the fin input β [deg]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_hyphen_values = true)]
    min_phase_margin_deg: Option<f64>,
    /// Smallest symmetric disk margin α of the LQR loop broken at β [0 < α < 2]
    #[arg(long, value_name = "ALPHA", value_parser = finite, allow_hyphen_values = true)]
    min_disk_margin: Option<f64>,
    /// Heading step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_hyphen_values = true)]
    step_deg: f64,
    /// Simulated time over which the specs are judged [s] [default: 30]
    #[arg(long, value_name = "S", value_parser = finite, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Intersample points per fin period [whole number ≥ 1] [default: 20]
    #[arg(long, value_name = "N", value_parser = whole_usize, allow_hyphen_values = true)]
    points_per_period: Option<usize>,
    /// LQR weight family: diagonal Q, or also a full positive definite Q
    #[arg(long, value_name = "FAMILY", default_value = "diagonal", value_parser = ["diagonal", "full"])]
    family: String,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    robust: RobustTuneArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
}

impl TuneArgs {
    pub fn request(&self) -> Result<TuneRequest, CommandError> {
        use bauv::tune::{TuneSettings, TuneSpecs};
        let robust = self.robust.tuning()?;
        Ok(TuneRequest {
            freq: self.freq,
            d_cg: self.dcg,
            n_s: self.ns,
            specs: TuneSpecs {
                step_deg: self.step_deg,
                settle_s: self.settle_s,
                max_bias_deg: self.max_bias_deg,
                max_undershoot_deg: self.max_undershoot_deg,
                pole_radius: self.pole_radius,
                min_phase_margin_deg: self.min_phase_margin_deg,
                min_disk_margin: self.min_disk_margin,
                ..TuneSpecs::default()
            },
            settings: TuneSettings {
                duration: self.duration.unwrap_or(TuneSettings::default().duration),
                points_per_period: self
                    .points_per_period
                    .unwrap_or(TuneSettings::default().points_per_period),
                family: if self.family == "full" {
                    bauv::tune::Family::Full
                } else {
                    bauv::tune::Family::Diagonal
                },
                ..TuneSettings::default()
            },
            feedback: self.estimator.spec_on(
                robust
                    .as_ref()
                    .map_or_else(bauv::control::kalman::NoiseModel::default, |r| {
                        bauv::control::kalman::NoiseModel::from_realism(&r.realism)
                    }),
            )?,
            robust,
            shard: shard(&self.robust.shard, &self.robust.out)?,
            json: self.json,
            defaulted: Defaulted {
                duration: self.duration.is_none(),
                points_per_period: self.points_per_period.is_none(),
            },
        })
    }
}

/// The options of `bauv tune --robust`.
#[derive(Args, Debug)]
pub struct RobustTuneArgs {
    /// Tune for the uncertain vehicle: the nominal specs held, a probability under
    /// --uniform/--normal maximized, and certified on an independent validation sample
    #[arg(long, help_heading = "Robust tuning")]
    robust: bool,
    /// Uniform uncertainties NAME=H,... (as `bauv robust`)
    #[arg(
        long,
        value_name = "NAME=H,..",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    uniform: Option<String>,
    /// Normal uncertainties NAME=S,... (as `bauv robust`)
    #[arg(
        long,
        value_name = "NAME=S,..",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    normal: Option<String>,
    /// What is optimized: the probability that every spec holds, that the loop is stable, or
    /// the nominal specs with P(all specs) ≥ --min-probability
    #[arg(long, value_name = "OBJECTIVE", default_value = "specs", value_parser = ["specs", "stable", "min-probability"], requires = "robust", help_heading = "Robust tuning")]
    objective: String,
    /// The required probability that every spec holds (with --objective min-probability)
    #[arg(long, value_name = "P", value_parser = finite, allow_negative_numbers = true, requires = "robust", help_heading = "Robust tuning")]
    min_probability: Option<f64>,
    /// Confidence of the one-sided Clopper–Pearson lower bounds
    #[arg(long, value_name = "C", default_value = "0.95", value_parser = finite, allow_negative_numbers = true, requires = "robust", help_heading = "Robust tuning")]
    confidence: f64,
    /// Validation samples, drawn from the stream of --seed (the samples of `bauv robust --seed`)
    #[arg(
        long,
        value_name = "N",
        default_value = "20000",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    validation_samples: usize,
    /// Seed of the validation stream
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    seed: u64,
    /// Seed of the tuning scenarios and analysis samples (independent of --seed)
    #[arg(
        long,
        value_name = "S",
        default_value = "2",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    tuning_seed: u64,
    /// Initial scenarios [default: from the scenario bound (2/ε)(ln(1/β) + 4)]
    #[arg(
        long,
        value_name = "N",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    scenarios: Option<usize>,
    /// Analysis samples per round
    #[arg(
        long,
        value_name = "N",
        default_value = "1000",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    analysis_samples: usize,
    /// Rounds of optimize–analyse–enrich at most
    #[arg(
        long,
        value_name = "N",
        default_value = "4",
        requires = "robust",
        help_heading = "Robust tuning"
    )]
    rounds: usize,
    /// With --robust: run the whole tuning but validate only shard K of M (0 ≤ K < M:
    /// validation samples ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋) and write it to --out for `bauv merge`
    #[arg(long, value_name = "K/M", requires_all = ["out", "robust"], help_heading = "Robust tuning")]
    shard: Option<String>,
    /// The shard file to write
    #[arg(
        long,
        value_name = "FILE",
        requires = "shard",
        help_heading = "Robust tuning"
    )]
    out: Option<PathBuf>,
    /// Fin bias saturation |β| ≤ B in every sampled step [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true, help_heading = "Robust tuning")]
    saturation_deg: Option<f64>,
    /// Largest change of β per switch in every sampled step [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true, help_heading = "Robust tuning")]
    rate_limit_deg: Option<f64>,
    /// Heading sensor noise σ in every sampled step [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true, help_heading = "Robust tuning")]
    noise_deg: f64,
    /// One sample of computation delay in every sampled step
    #[arg(long, help_heading = "Robust tuning")]
    delay: bool,
    /// Heading quantization step in every sampled step [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true, help_heading = "Robust tuning")]
    quantization_deg: f64,
    /// Yaw-rate gyro noise σ_r in every sampled step, read by an estimator with --measure
    /// psi,r [deg/s]
    #[arg(long, value_name = "DEGPS", default_value = "0", value_parser = finite, allow_negative_numbers = true, help_heading = "Robust tuning")]
    rate_noise_degps: f64,
    /// Anti-windup of the integral state when a limit binds, in every sampled step
    #[arg(long, help_heading = "Robust tuning")]
    anti_windup: bool,
    /// The effects on the continuous plant in every sampled step (as `bauv robust`)
    #[command(flatten)]
    effects: PlantEffectArgs,
}

impl RobustTuneArgs {
    pub fn tuning(&self) -> Result<Option<bauv::tune::RobustTuning>, CommandError> {
        use bauv::tune::{Objective, RobustTuning};
        let realism = bauv::robust::Realism {
            max_bias_deg: self.saturation_deg,
            rate_limit_deg: self.rate_limit_deg,
            anti_windup: self.anti_windup,
            noise_deg: self.noise_deg,
            quantization_deg: self.quantization_deg,
            delay: self.delay,
            servo_tau_s: self.effects.servo_tau,
            disturbance: self.effects.disturbance()?,
            gyro_noise_degps: self.rate_noise_degps,
        };
        if !self.robust {
            // The realism options describe the sampled steps: without --robust there are none.
            if realism != bauv::robust::Realism::default() {
                return Err(CommandError::Option {
                    option: "robust".into(),
                    value: "absent".into(),
                    reason: "the realism options (--saturation-deg, --servo-tau, --wave-y, …) apply to the sampled steps of `tune --robust`; add --robust".into(),
                });
            }
            return Ok(None);
        }
        Ok(Some(RobustTuning {
            uncertainty: uncertainty(&self.uniform, &self.normal)?,
            realism,
            objective: match self.objective.as_str() {
                "stable" => Objective::Stable,
                "min-probability" => Objective::MinProbability,
                _ => Objective::SpecsHold,
            },
            min_probability: self.min_probability,
            confidence: self.confidence,
            scenarios: self.scenarios,
            analysis_samples: self.analysis_samples,
            max_rounds: self.rounds,
            validation_samples: self.validation_samples,
            seed: self.seed,
            tuning_seed: self.tuning_seed,
            // The estimator options are the command's; `tune` sets them here.
            feedback: None,
        }))
    }
}

/// What `bauv tune` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRequest {
    /// Fin frequency \[Hz\].
    pub freq: f64,
    /// Fin position \[m\].
    pub d_cg: f64,
    /// Fin periods per sample.
    pub n_s: u32,
    /// The specs.
    pub specs: TuneSpecs,
    /// Horizon and resolution.
    pub settings: TuneSettings,
    /// Tune for the uncertain vehicle (`--robust`).
    pub robust: Option<bauv::tune::RobustTuning>,
    /// With `--robust`: validate only this shard and write it to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Print JSON instead of a table.
    pub json: bool,
    /// Output feedback: tune the law on the Kalman estimate of these measurements.
    pub feedback: Option<bauv::feedback::FeedbackSpec>,
    /// Which of the horizon's options took their default value (for messages only).
    pub defaulted: Defaulted,
}

/// Which of `--duration` and `--points-per-period` the user left at their default: a limit
/// on their product with the frequency then names an option that was given, and says where
/// the others' values came from. `Default`: both given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Defaulted {
    /// `--duration` was not given.
    pub duration: bool,
    /// `--points-per-period` was not given.
    pub points_per_period: bool,
}

/// The error of a horizon over `limit` points: duration × freq × points-per-period, each
/// factor with its option and whether it is the default. It names `--duration` when that was
/// given, else `--points-per-period` when given, else `--freq`.
pub fn horizon_error(
    freq: f64,
    duration: f64,
    points_per_period: usize,
    defaulted: Defaulted,
    limit: f64,
    what: &str,
) -> CommandError {
    let points = duration * freq * points_per_period as f64;
    let count = if points.is_finite() {
        format!("{points:.3e}")
    } else {
        "more than 1e308".into()
    };
    let fmt = bauv::error::format_value;
    let default = |d: bool| if d { " (the default)" } else { "" };
    let (option, value) = if !defaulted.duration {
        ("duration", fmt(duration))
    } else if !defaulted.points_per_period {
        ("points-per-period", points_per_period.to_string())
    } else {
        ("freq", fmt(freq))
    };
    CommandError::Option {
        option: option.into(),
        value,
        reason: format!(
            "--duration {} s{} × --freq {} Hz × --points-per-period {}{} is {count} {what}, over the limit of {limit:.0e} (lower --freq, shorten --duration or lower --points-per-period)",
            fmt(duration),
            default(defaulted.duration),
            fmt(freq),
            points_per_period,
            default(defaulted.points_per_period),
        ),
    }
}

/// `bauv tune`: the table or JSON of the outcome; a spec not met is an error after the
/// outcome is printed.
pub fn tune(req: &TuneRequest, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let option = |e: bauv::Error| {
        let field = e.field();
        if field == "specs" {
            return CommandError::Option {
                option: "settle-s".into(),
                value: "none".into(),
                reason: "give at least one spec: --settle-s, --max-bias-deg, --max-undershoot-deg, --pole-radius, --min-phase-margin-deg or --min-disk-margin".into(),
            };
        }
        let name = field.replace('_', "-");
        CommandError::option(&name, e)
    };
    bauv::discretize::OperatingPoint::new(req.freq, req.n_s, req.d_cg).map_err(design_error)?;
    req.specs.validate("").map_err(option)?;
    req.settings.validate("").map_err(option)?;
    bauv::sizing::tune(
        req.freq,
        req.n_s,
        req.settings.duration,
        req.settings.points_per_period,
    )
    .map_err(|e| {
        let field = e.field();
        if field == "n_s" {
            return CommandError::option("ns", e);
        }
        horizon_error(
            req.freq,
            req.settings.duration,
            req.settings.points_per_period,
            req.defaulted,
            bauv::sizing::MAX_TUNE_POINTS,
            "intersample points judged",
        )
    })?;
    let point = DesignSpec {
        freq: req.freq,
        d_cg: req.d_cg,
        n_s: req.n_s,
        weights: LqrWeights::default(),
        ..DesignSpec::default()
    };
    if let Some(fb) = &req.feedback {
        fb.validate_for("a tuning").map_err(feedback_error)?;
    }
    let robust = req.robust.clone().map(|mut r| {
        r.feedback = req.feedback.clone();
        r
    });
    if let Some(robust) = &robust {
        let robust_error = |e: bauv::Error| {
            let field = e.field();
            let realism = field
                .trim_start_matches("robust.")
                .trim_start_matches("realism.");
            // The specs passed already: a bias limit refused here is the saturation's.
            let named = if realism == "max_bias_deg" {
                Some("saturation-deg")
            } else {
                realism_option_in(realism, &robust.realism).or_else(|| robust_tune_option(field))
            };
            match named {
                Some(o) => CommandError::option(o, e),
                None => option(e),
            }
        };
        if let Some((shard, path)) = &req.shard {
            shard
                .validate()
                .map_err(|e| CommandError::option("shard", e))?;
            // The output is checked before the tuning, which takes seconds to minutes.
            store::check_output_file(path)?;
            let request = bauv::tune::robust::RobustTuneRequest {
                point,
                specs: req.specs,
                settings: req.settings,
                robust: robust.clone(),
            };
            let file =
                bauv::tune::robust::tune_robust_shard(&request, *shard).map_err(robust_error)?;
            let bytes =
                serde_json::to_vec(&file).map_err(|e| CommandError::Failed(e.to_string()))?;
            store::write_file_atomic(path, &bytes)?;
            let r = shard.range(robust.validation_samples);
            return Ok(Some(format!(
                "wrote the validation of samples {}..{} (shard {}/{}) to {}",
                r.start,
                r.end,
                shard.k,
                shard.m,
                path.display()
            )));
        }
        let outcome = bauv::tune::tune_robust(&point, &req.specs, &req.settings, robust)
            .map_err(robust_error)?;
        return robust_tune_output(&outcome, req.json, stdout).map(|_| None);
    }
    let outcome = bauv::tune::tune_with(&point, &req.specs, &req.settings, req.feedback.as_ref())
        .map_err(|e| {
        let field = e.field();
        if field.starts_with("feedback.") {
            feedback_error(e)
        } else {
            CommandError::Invalid(e)
        }
    })?;
    let text = if req.json {
        let object = bauv::store::Versioned::new(bauv::tune::TUNE_FORMAT_VERSION, &outcome);
        serde_json::to_string_pretty(&object).map_err(|e| CommandError::Failed(e.to_string()))?
            + "\n"
    } else {
        text::tune_table(&outcome)
    };
    out(stdout, &text)?;
    match outcome.status {
        TuneStatus::Met => Ok(None),
        _ => Err(CommandError::Failed(outcome.diagnosis())),
    }
}

/// Prints a robust tuning (table or JSON); a status other than met is an error after it.
pub fn robust_tune_output(
    outcome: &bauv::tune::RobustTuneOutcome,
    json: bool,
    stdout: &mut dyn Write,
) -> CommandResult<()> {
    let text = if json {
        let object =
            bauv::store::Versioned::new(bauv::tune::robust::ROBUST_TUNE_FORMAT_VERSION, outcome);
        serde_json::to_string_pretty(&object).map_err(|e| CommandError::Failed(e.to_string()))?
            + "\n"
    } else {
        text::robust_tune_table(outcome)
    };
    out(stdout, &text)?;
    match outcome.status {
        bauv::tune::RobustTuneStatus::Met => Ok(()),
        bauv::tune::RobustTuneStatus::NotCertified => Err(CommandError::Failed(format!(
            "not certified: P(all specs) ≥ {:.4} with {} % confidence on {} validation samples, below the required {}",
            outcome.validation.robust.joint.lower,
            outcome.validation.confidence * 100.0,
            outcome.validation.samples,
            outcome.min_probability.unwrap_or(0.0)
        ))),
        bauv::tune::RobustTuneStatus::NominalNotMet => {
            Err(CommandError::Failed(outcome.nominal.diagnosis()))
        }
    }
}

/// Runs `bauv tune`.
pub fn run(a: TuneArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    if let Some(line) = tune(&a.request()?, stdout)? {
        note(&line);
    }
    Ok(())
}
