//! The `bauv` command line: clap arguments and one library call per command
//! ([`bauv::commands`]); errors stay typed until they are printed here.
#![allow(rustdoc::broken_intra_doc_links)] // doc comments double as --help text, units in brackets

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use bauv::analysis::DesignSpec;
use bauv::commands::{self, CommandError, Controller, SimulateRequest, SweepRequest, TuneRequest};
use bauv::control::lqr::LqrWeights;
use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};

/// Yaw-plane control design for a biorobotic AUV steered by flapping pectoral fins.
///
/// SI units throughout; angles in degrees where an option says so.
#[derive(Parser, Debug)]
#[command(name = "bauv", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Analyse one design point: discrete model, zeros, poles, LQR gain, inverse design.
    Analyze(AnalyzeArgs),
    /// Simulate a closed loop on the continuous plant, intersample motion included (CSV).
    Simulate(SimulateArgs),
    /// Run a study file and write its HTML report with SVG figures.
    Report(ReportArgs),
    /// Sweep the design space (fin frequency × d_cg × n_s): zeros, poles, gains, step figures.
    Sweep(SweepArgs),
    /// Tune the LQR weights (diagonal Q, μ) to meet step-response specs, or say why none can.
    Tune(TuneArgs),
    /// Re-render a report folder from its results.json, computing nothing.
    Redraw(RedrawArgs),
    /// Monte Carlo of one design point under parameter uncertainty: the nominal LQR gain on
    /// every sampled plant (stability with its 95 % interval, step figures, margins).
    Robust(RobustArgs),
    /// Robust atlas: over (f, d_cg) at one n_s, the probability that the nominal LQR gain
    /// stabilizes the sampled plants and that a sampled plant is nonminimum phase.
    RobustAtlas(RobustAtlasArgs),
    /// Merge the shard files of a `bauv robust`, `bauv sweep` or `bauv robust-atlas` run
    /// (`--shard K/M --out FILE`) into the whole run's output, byte for byte.
    Merge(MergeArgs),
    /// Print a completion script for a shell to standard output (e.g. `bauv completions bash
    /// > ~/.local/share/bash-completion/completions/bauv`).
    Completions(CompletionsArgs),
    /// Print the manual page (roff) to standard output (e.g. `bauv man > bauv.1`).
    Man,
}

#[derive(Args, Debug)]
struct CompletionsArgs {
    /// The shell
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

#[derive(Args, Debug)]
struct RobustAtlasArgs {
    /// Fin frequencies, one row each [Hz]: start:stop:count (inclusive) or a comma-separated
    /// list
    #[arg(
        long,
        value_name = "HZ",
        default_value = "2:12:41",
        allow_hyphen_values = true
    )]
    freq: String,
    /// Nominal fin positions d_cg, one column each [m]: start:stop:count or a list
    #[arg(
        long,
        value_name = "M",
        default_value = "-0.3:0.3:41",
        allow_hyphen_values = true
    )]
    dcg: String,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole)]
    ns: u32,
    /// Diagonal of the LQR state weight Q on (v, r, ψ, x_I) [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    mu: f64,
    /// Uniform uncertainties NAME=H,... (as for `bauv robust`)
    #[arg(long, value_name = "NAME=H,..")]
    uniform: Option<String>,
    /// Normal uncertainties NAME=S,... (as for `bauv robust`)
    #[arg(long, value_name = "NAME=S,..")]
    normal: Option<String>,
    /// Samples per grid point (every point sees the same samples) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "500", value_parser = whole_usize)]
    samples: usize,
    /// Seed of the sample streams
    #[arg(long, value_name = "S", default_value = "1")]
    seed: u64,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
    /// No progress bar (it shows on standard error when that is a terminal, once a second
    /// has passed)
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: grid points ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋ in the
    /// order frequency, then d_cg) and write them to --out for `bauv merge`
    #[arg(long, value_name = "K/M", requires = "out")]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct RobustArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Uniform uncertainties NAME=H,...: relative half-width H (below 1), in metres for d_cg.
    /// Names: u, mass, iz, xg, y_vdot, y_rdot, y_v, y_r, n_vdot, n_rdot, n_v, n_r, f_c, f_b,
    /// m_c, m_b (a Fourier vector scaled as a whole), d_cg
    #[arg(long, value_name = "NAME=H,..")]
    uniform: Option<String>,
    /// Normal uncertainties NAME=S,...: relative σ (at most 0.3), in metres for d_cg;
    /// truncated at 3σ
    #[arg(long, value_name = "NAME=S,..")]
    normal: Option<String>,
    /// Number of samples [whole number, at most 1000000 per run]
    #[arg(long, value_name = "N", default_value = "1000")]
    samples: usize,
    /// Seed of the sample streams (each sample's stream depends on the seed and its index)
    #[arg(long, value_name = "S", default_value = "1")]
    seed: u64,
    /// Specs whose probability is estimated, FIGURE=BOUND,...: upper bounds on
    /// spectral_radius, settling_s, max_bias_deg, wrong_way_deg, ripple_deg,
    /// gain_margin_lower; lower bounds on gain_margin_upper, phase_margin_deg,
    /// delay_margin_s, disk_margin
    #[arg(long, value_name = "FIGURE=BOUND,..")]
    spec: Option<String>,
    /// Set point of the step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_negative_numbers = true)]
    setpoint_deg: f64,
    /// Simulated time of the step [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_negative_numbers = true)]
    duration: f64,
    /// Intersample points per fin period for the step figures [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize)]
    points_per_period: usize,
    #[command(flatten)]
    realism: RealismArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
    /// No progress bar (it shows on standard error when that is a terminal, once a second
    /// has passed)
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: samples ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋) and write
    /// them to --out for `bauv merge`
    #[arg(long, value_name = "K/M", requires = "out")]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct MergeArgs {
    /// The shard files written by `bauv robust`, `bauv sweep` or `bauv robust-atlas` with
    /// `--shard K/M --out FILE`, every K once, in any order
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print one JSON object instead of a table; for sweep shards, the JSON of
    /// `bauv sweep --json` instead of its CSV
    #[arg(long)]
    json: bool,
    /// For sweep shards: also write the minimum-phase boundary as JSON to FILE (as
    /// `bauv sweep --boundary`; computed here from the request the shards carry)
    #[arg(long, value_name = "FILE")]
    boundary: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct TuneArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_hyphen_values = true)]
    freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_hyphen_values = true)]
    dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole)]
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
    #[arg(long, value_name = "N", value_parser = whole_usize)]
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

/// The options of `bauv tune --robust`.
#[derive(Args, Debug)]
struct RobustTuneArgs {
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
    #[arg(long, value_name = "C", default_value = "0.95", value_parser = finite, allow_negative_numbers = true, help_heading = "Robust tuning")]
    confidence: f64,
    /// Validation samples, drawn from the stream of --seed (the samples of `bauv robust --seed`)
    #[arg(
        long,
        value_name = "N",
        default_value = "20000",
        help_heading = "Robust tuning"
    )]
    validation_samples: usize,
    /// Seed of the validation stream
    #[arg(
        long,
        value_name = "S",
        default_value = "1",
        help_heading = "Robust tuning"
    )]
    seed: u64,
    /// Seed of the tuning scenarios and analysis samples (independent of --seed)
    #[arg(
        long,
        value_name = "S",
        default_value = "2",
        help_heading = "Robust tuning"
    )]
    tuning_seed: u64,
    /// Initial scenarios [default: from the scenario bound (2/ε)(ln(1/β) + 4)]
    #[arg(long, value_name = "N", help_heading = "Robust tuning")]
    scenarios: Option<usize>,
    /// Analysis samples per round
    #[arg(
        long,
        value_name = "N",
        default_value = "1000",
        help_heading = "Robust tuning"
    )]
    analysis_samples: usize,
    /// Rounds of optimize–analyse–enrich at most
    #[arg(
        long,
        value_name = "N",
        default_value = "4",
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
    fn tuning(&self) -> Result<Option<bauv::tune::RobustTuning>, CommandError> {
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
            // The estimator options are the command's; `commands::tune` sets them here.
            feedback: None,
        }))
    }
}

#[derive(Args, Debug)]
struct SweepArgs {
    /// Fin frequencies [Hz]: start:stop:count (inclusive) or a comma-separated list
    #[arg(
        long,
        value_name = "HZ",
        default_value = "2:12:200",
        allow_hyphen_values = true
    )]
    freq: String,
    /// Fin positions d_cg [m]: start:stop:count or a list
    #[arg(
        long,
        value_name = "M",
        default_value = "-0.3:0.3:200",
        allow_hyphen_values = true
    )]
    dcg: String,
    /// Fin periods per sample n_s: a comma-separated list of whole numbers ≥ 1
    #[arg(long, value_name = "N,..", default_value = "1,2,4,8")]
    ns: String,
    /// Diagonal of the LQR state weight Q [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    mu: f64,
    /// Set point of the step [deg]
    #[arg(long, value_name = "DEG", default_value = "15", value_parser = finite, allow_hyphen_values = true)]
    setpoint_deg: f64,
    /// Simulated time of the step [s]
    #[arg(long, value_name = "S", default_value = "30", value_parser = positive, allow_hyphen_values = true)]
    duration: f64,
    /// Intersample points per fin period for the step figures [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "20", value_parser = whole_usize)]
    points_per_period: usize,
    /// Write the records as JSON to FILE
    #[arg(long, value_name = "FILE", conflicts_with = "csv")]
    json: Option<PathBuf>,
    /// Write the records as CSV to FILE (default: CSV on standard output)
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Also write the minimum-phase boundary (d_cg where the largest zero crosses |z| = 1,
    /// located by bisection to 1e-10 in |z|) as JSON to FILE
    #[arg(long, value_name = "FILE")]
    boundary: Option<PathBuf>,
    /// No progress bar and no summary line
    #[arg(long)]
    quiet: bool,
    /// Evaluate only shard K of M (0 ≤ K < M: grid points ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋ in the
    /// order frequency, n_s, d_cg) and write its records to --out for `bauv merge`, which
    /// writes the CSV, the JSON and the boundary
    #[arg(long, value_name = "K/M", requires = "out", conflicts_with_all = ["json", "csv", "boundary"])]
    shard: Option<String>,
    /// The shard file to write
    #[arg(long, value_name = "FILE", requires = "shard")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ReportArgs {
    /// The study file (JSON; see studies/README.md)
    study: PathBuf,
    /// Output folder [default: reports/<study name>/]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct RedrawArgs {
    /// A report folder written by `bauv report` (it holds results.json)
    report: PathBuf,
    /// Output folder [default: the report folder itself]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct DesignArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_hyphen_values = true)]
    freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_hyphen_values = true)]
    dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole)]
    ns: u32,
    /// Diagonal of the LQR state weight Q on (v, r, ψ, x_I) [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    mu: f64,
    /// Tracking-error polynomial coefficients p_{r−1},…,p₀ of the inverse controller
    /// [comma-separated; default deadbeat]
    #[arg(long, value_name = "P1,P0", value_parser = number_list, allow_hyphen_values = true)]
    tracking: Option<NumberList>,
}

#[derive(Args, Debug)]
struct AnalyzeArgs {
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
}

/// Output feedback: what the vehicle measures and the Kalman filter that estimates the rest.
#[derive(Args, Debug)]
struct EstimatorArgs {
    /// Measured outputs: psi (heading), psi,r (heading and yaw rate) or full (the whole
    /// state, exactly: the paper's LQR, nothing estimated) [default: full]
    #[arg(long, value_name = "SET")]
    measure: Option<String>,
    /// Estimate the LQR gain acts on: current (x̂[k|k], uses the sample just taken) or
    /// predictor (x̂[k|k−1]) [default: current]
    #[arg(long, value_name = "FORM")]
    estimator: Option<String>,
    /// Heading sensor noise σ_ψ the filter assumes [deg; default 0.5]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    sensor_noise_deg: Option<f64>,
    /// Heading quantization step q_ψ the filter assumes (variance q_ψ²/12) [deg; default 0]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    sensor_quantization_deg: Option<f64>,
    /// Gyro noise σ_r the filter assumes, with --measure psi,r [deg/s; default 0.1]
    #[arg(long, value_name = "DEGPS", value_parser = finite, allow_negative_numbers = true)]
    gyro_noise_degps: Option<f64>,
    /// Process noise: RMS sway force and yaw moment held over each sample, Y,N [N, N·m;
    /// default 1,0.1]
    #[arg(long, value_name = "Y,N", value_parser = number_list, allow_hyphen_values = true)]
    process_noise: Option<NumberList>,
    /// Loop transfer recovery: fictitious input noise values q (Q_f = G W Gᵀ + q B_d B_dᵀ),
    /// comma-separated, each in [0, 1e12]
    #[arg(long, value_name = "Q1,Q2,..", value_parser = number_list, allow_hyphen_values = true)]
    ltr: Option<NumberList>,
}

/// Numbers as a user types them: comma-separated.
fn comma_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl EstimatorArgs {
    /// The output-feedback spec, `None` for full measurement; estimator options without an
    /// estimator are refused.
    fn spec(&self) -> Result<Option<bauv::feedback::FeedbackSpec>, CommandError> {
        self.spec_on(bauv::control::kalman::NoiseModel::default())
    }

    /// As [`EstimatorArgs::spec`], with the filter's noise starting from `base` (the noise
    /// of the simulated sensors and disturbances) before the options given.
    fn spec_on(
        &self,
        base: bauv::control::kalman::NoiseModel,
    ) -> Result<Option<bauv::feedback::FeedbackSpec>, CommandError> {
        use bauv::control::kalman::{EstimatorForm, Measurement};
        let measurement = match &self.measure {
            None => Measurement::Full,
            Some(text) => Measurement::parse(text)
                .ok_or_else(|| bad("measure", text, "expected psi, psi,r or full".into()))?,
        };
        let form = match &self.estimator {
            None => EstimatorForm::Current,
            Some(text) => EstimatorForm::parse(text)
                .ok_or_else(|| bad("estimator", text, "expected predictor or current".into()))?,
        };
        let given: Vec<(&str, String)> = [
            ("estimator", self.estimator.clone()),
            (
                "sensor-noise-deg",
                self.sensor_noise_deg.map(|v| v.to_string()),
            ),
            (
                "sensor-quantization-deg",
                self.sensor_quantization_deg.map(|v| v.to_string()),
            ),
            (
                "gyro-noise-degps",
                self.gyro_noise_degps.map(|v| v.to_string()),
            ),
            (
                "process-noise",
                self.process_noise.as_ref().map(|v| comma_list(&v.0)),
            ),
            ("ltr", self.ltr.as_ref().map(|v| comma_list(&v.0))),
        ]
        .into_iter()
        .filter_map(|(o, v)| v.map(|v| (o, v)))
        .collect();
        if measurement == Measurement::Full {
            if let Some((option, value)) = given.first() {
                return Err(bad(
                    option,
                    value,
                    "an estimator option needs --measure psi or psi,r".into(),
                ));
            }
            return Ok(None);
        }
        if measurement == Measurement::Psi
            && let Some(v) = self.gyro_noise_degps
        {
            return Err(bad(
                "gyro-noise-degps",
                &v.to_string(),
                "the gyro is measured only with --measure psi,r".into(),
            ));
        }
        let mut fb = bauv::feedback::FeedbackSpec {
            measurement,
            form,
            noise: base,
            ..Default::default()
        };
        if let Some(v) = self.sensor_noise_deg {
            fb.noise.heading_noise_deg = v;
        }
        if let Some(v) = self.sensor_quantization_deg {
            fb.noise.quantization_deg = v;
        }
        if let Some(v) = self.gyro_noise_degps {
            fb.noise.gyro_noise_degps = v;
        }
        if let Some(p) = &self.process_noise {
            let [y, n]: [f64; 2] = p.0.clone().try_into().map_err(|v: Vec<f64>| {
                let typed: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                bad(
                    "process-noise",
                    &typed.join(","),
                    format!(
                        "has {} number{}, expected Y,N",
                        v.len(),
                        if v.len() == 1 { "" } else { "s" }
                    ),
                )
            })?;
            fb.noise.sway_force_n = y;
            fb.noise.yaw_moment_nm = n;
        }
        if let Some(q) = &self.ltr {
            fb.ltr = q.0.clone();
        }
        Ok(Some(fb))
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ControllerKind {
    /// LQR with integral action, heading set point
    Optimal,
    /// Inverse controller tracking a sinusoidal heading reference
    Inverse,
}

#[derive(Args, Debug)]
struct SimulateArgs {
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

/// The realism options, shared by `simulate` and `robust`: the sampled law of the optimal
/// controller, then the effects on the continuous plant.
#[derive(Args, Debug)]
struct RealismArgs {
    /// Fin bias saturation |β| ≤ B of the optimal controller [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true)]
    max_bias_deg: Option<f64>,
    /// Largest change of β per switch of the optimal controller [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true)]
    rate_limit_deg: Option<f64>,
    /// Anti-windup of the integral state (conditional integration) when a limit binds
    #[arg(long)]
    anti_windup: bool,
    /// Heading sensor noise σ [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    noise_deg: f64,
    /// Heading quantization step [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    quantization_deg: f64,
    /// Yaw-rate gyro noise σ_r of the simulated sensor, read by an estimator with
    /// --measure psi,r [deg/s]
    #[arg(long, value_name = "DEGPS", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    rate_noise_degps: f64,
    /// One sample of computation delay
    #[arg(long)]
    delay: bool,
    #[command(flatten)]
    effects: PlantEffectArgs,
}

impl RealismArgs {
    fn realism(&self) -> Result<bauv::robust::Realism, CommandError> {
        Ok(bauv::robust::Realism {
            max_bias_deg: self.max_bias_deg,
            rate_limit_deg: self.rate_limit_deg,
            anti_windup: self.anti_windup,
            noise_deg: self.noise_deg,
            quantization_deg: self.quantization_deg,
            delay: self.delay,
            servo_tau_s: self.effects.servo_tau,
            disturbance: self.effects.disturbance()?,
            gyro_noise_degps: self.rate_noise_degps,
        })
    }
}

/// The effects on the continuous plant, shared by `simulate` and `robust`.
#[derive(Args, Debug)]
struct PlantEffectArgs {
    /// First-order fin servo lag: time constant τ of β̇ = (β_c − β)/τ [s]
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    servo_tau: Option<f64>,
    /// Constant current sway force, added to the fins' F_y [N]
    #[arg(long, value_name = "N", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    current_y: f64,
    /// Constant current yaw moment, added to the fins' M_z [N·m]
    #[arg(long, value_name = "NM", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    current_n: f64,
    /// Sinusoidal sway force AMP@FREQ[@PHASE]: amplitude [N], frequency [Hz], phase [deg]
    /// (repeatable)
    #[arg(long, value_name = "AMP@HZ[@DEG]", allow_hyphen_values = true)]
    wave_y: Vec<String>,
    /// Sinusoidal yaw moment AMP@FREQ[@PHASE]: amplitude [N·m], frequency [Hz], phase [deg]
    /// (repeatable)
    #[arg(long, value_name = "AMP@HZ[@DEG]", allow_hyphen_values = true)]
    wave_n: Vec<String>,
    /// Band-limited sway force noise, flat spectrum RMS@LO:HI[@M]: RMS [N], band [Hz], M
    /// random-phase sinusoids (default 32) (repeatable)
    #[arg(long, value_name = "RMS@LO:HI[@M]", allow_hyphen_values = true)]
    noise_y: Vec<String>,
    /// Band-limited yaw moment noise, flat spectrum RMS@LO:HI[@M]: RMS [N·m], band [Hz], M
    /// sinusoids (default 32) (repeatable)
    #[arg(long, value_name = "RMS@LO:HI[@M]", allow_hyphen_values = true)]
    noise_n: Vec<String>,
    /// Pierson–Moskowitz sway force HS@TP@GAIN@LO:HI[@M]: significant height [m], peak
    /// period [s], force per metre of elevation [N/m], band [Hz], M sinusoids (repeatable)
    #[arg(long, value_name = "HS@TP@GAIN@LO:HI[@M]", allow_hyphen_values = true)]
    pm_y: Vec<String>,
    /// Pierson–Moskowitz yaw moment HS@TP@GAIN@LO:HI[@M]: as --pm-y, GAIN in N·m/m
    /// (repeatable)
    #[arg(long, value_name = "HS@TP@GAIN@LO:HI[@M]", allow_hyphen_values = true)]
    pm_n: Vec<String>,
}

impl PlantEffectArgs {
    fn disturbance(&self) -> Result<bauv::sim::effects::Disturbance, CommandError> {
        use bauv::sim::effects::{Axis, BandNoise, Disturbance, Wave};
        let bad = |option: &str, value: &str, reason: String| CommandError::Option {
            option: option.into(),
            value: format!("'{value}'"),
            reason,
        };
        let mut d = Disturbance {
            current_y: self.current_y,
            current_n: self.current_n,
            ..Disturbance::default()
        };
        for (option, axis, items) in [
            ("wave-y", Axis::Y, &self.wave_y),
            ("wave-n", Axis::N, &self.wave_n),
        ] {
            for text in items {
                d.waves
                    .push(Wave::parse(axis, text).map_err(|e| bad(option, text, e))?);
            }
        }
        type Parse = fn(Axis, &str) -> Result<BandNoise, String>;
        let flat: Parse = BandNoise::parse_flat;
        let pm: Parse = BandNoise::parse_pierson_moskowitz;
        for (option, axis, items, parse) in [
            ("noise-y", Axis::Y, &self.noise_y, flat),
            ("noise-n", Axis::N, &self.noise_n, flat),
            ("pm-y", Axis::Y, &self.pm_y, pm),
            ("pm-n", Axis::N, &self.pm_n, pm),
        ] {
            for text in items {
                d.noise
                    .push(parse(axis, text).map_err(|e| bad(option, text, e))?);
            }
        }
        Ok(d)
    }
}

#[derive(Clone, Copy, Debug)]
struct Weights4([f64; 4]);

#[derive(Clone, Debug)]
struct NumberList(Vec<f64>);

/// A value as shown in a message: cut short when long.
fn shown(s: &str) -> String {
    let s = &bauv::error::printable(s);
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!(
            "{}… ({} characters)",
            s.chars().take(24).collect::<String>(),
            s.chars().count()
        )
    }
}

fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", shown(s)))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{}' is not a finite number", shown(s)))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("'{}' must be positive", shown(s)))
    }
}

fn whole(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!(
            "'{}' must be a whole number from 1 to 4294967295",
            shown(s)
        )),
    }
}

fn whole_usize(s: &str) -> Result<usize, String> {
    whole(s).map(|v| v as usize)
}

fn number_list(s: &str) -> Result<NumberList, String> {
    s.split(',')
        .map(finite)
        .collect::<Result<Vec<_>, _>>()
        .map(NumberList)
}

fn weights4(s: &str) -> Result<Weights4, String> {
    let v = number_list(s)?.0;
    let q: [f64; 4] = v
        .try_into()
        .map_err(|v: Vec<f64>| format!("'{}' has {} numbers, Q needs 4", shown(s), v.len()))?;
    if let Some(x) = q.iter().find(|x| **x < 0.0) {
        return Err(format!(
            "'{}' has a negative weight {x}; weights are non-negative",
            shown(s)
        ));
    }
    Ok(Weights4(q))
}

/// Prints one line to standard error; a failing standard error cannot be reported anywhere.
fn note(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

fn main() -> ExitCode {
    // A closed standard output must fail the command, not swallow its output.
    let stdout_closed = !commands::descriptor_open(1);
    bauv::store::clean_up_on_signal();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                return match e.print() {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(_) => ExitCode::FAILURE,
                };
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            // One line: clap's first line names the option and the bad value; where it ends
            // in a colon, the indented lines after it name what is missing.
            let text = e.render().to_string();
            let mut lines = text.lines();
            let mut line = lines.next().unwrap_or("error: bad arguments").to_string();
            if line.ends_with(':') {
                let named: Vec<&str> = lines
                    .take_while(|l| l.starts_with(' '))
                    .map(str::trim)
                    .collect();
                line = format!("{} {}", line, named.join(", "));
            }
            note(&bauv::error::printable(&line));
            return ExitCode::from(2);
        }
    };
    match run(cli.command, stdout_closed) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note(&format!(
                "error: {}",
                bauv::error::printable(&e.to_string())
            ));
            ExitCode::from(e.exit_code())
        }
    }
}

fn run(command: Command, stdout_closed: bool) -> Result<(), CommandError> {
    let mut lock = std::io::stdout().lock();
    let mut closed = commands::ClosedOutput;
    let stdout: &mut dyn Write = if stdout_closed {
        &mut closed
    } else {
        &mut lock
    };
    match command {
        Command::Analyze(a) => match a.estimator.spec()? {
            None => commands::analyze(&a.design.spec(), a.json, stdout),
            Some(fb) => commands::analyze_with(&a.design.spec(), Some(&fb), a.json, stdout),
        },
        Command::Simulate(a) => {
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
            if let Some(summary) = commands::simulate(&req, stdout)? {
                note(&summary);
            }
            Ok(())
        }
        Command::Report(a) => {
            let (dir, figures) = commands::report(&a.study, a.out.as_deref())?;
            note(&format!(
                "wrote {} ({figures} figures)",
                dir.join("index.html").display()
            ));
            Ok(())
        }
        Command::Redraw(a) => {
            let (dir, figures) = commands::redraw(&a.report, a.out.as_deref())?;
            note(&format!(
                "wrote {} ({figures} figures)",
                dir.join("index.html").display()
            ));
            Ok(())
        }
        Command::Sweep(a) => {
            let started = std::time::Instant::now();
            let req = a.request()?;
            let (summary, boundary) = commands::sweep(&req, stdout)?;
            if !a.quiet {
                if let (Some(n), Some(path)) = (boundary, &a.boundary) {
                    note(&format!("wrote {n} boundary points to {}", path.display()));
                }
                note(&format!(
                    "{} points in {:.2} s: {} ok, {} failed (reason recorded), {} nonminimum phase",
                    summary.points,
                    started.elapsed().as_secs_f64(),
                    summary.ok,
                    summary.failed,
                    summary.nonminimum_phase
                ));
            }
            Ok(())
        }
        Command::Tune(a) => {
            if let Some(line) = commands::tune(&a.request()?, stdout)? {
                note(&line);
            }
            Ok(())
        }
        Command::Robust(a) => {
            if let Some(line) = commands::robust(&a.request()?, stdout)? {
                note(&line);
            }
            Ok(())
        }
        Command::RobustAtlas(a) => {
            if let Some(line) = commands::robust_atlas(&a.request()?, stdout)? {
                note(&line);
            }
            Ok(())
        }
        Command::Completions(a) => {
            let mut script = Vec::new();
            clap_complete::generate(a.shell, &mut Cli::command(), "bauv", &mut script);
            stdout
                .write_all(&script)
                .and_then(|_| stdout.flush())
                .map_err(CommandError::Stdout)
        }
        Command::Man => {
            let mut page = Vec::new();
            clap_mangen::Man::new(Cli::command())
                .render(&mut page)
                .map_err(CommandError::Stdout)?;
            stdout
                .write_all(&page)
                .and_then(|_| stdout.flush())
                .map_err(CommandError::Stdout)
        }
        Command::Merge(a) => {
            let req = commands::MergeRequest {
                files: a.files,
                json: a.json,
                boundary: a.boundary,
            };
            if let Some(line) = commands::merge(&req, stdout)? {
                note(&line);
            }
            Ok(())
        }
    }
}

impl DesignArgs {
    fn spec(&self) -> DesignSpec {
        DesignSpec {
            freq: self.freq,
            d_cg: self.dcg,
            n_s: self.ns,
            weights: LqrWeights {
                q: self.q.0,
                mu: self.mu,
            },
            tracking: self.tracking.clone().map(|t| t.0).unwrap_or_default(),
            ..DesignSpec::default()
        }
    }
}

/// A usage error on `option` with its value quoted.
fn bad(option: &str, value: &str, reason: String) -> CommandError {
    CommandError::Option {
        option: option.into(),
        value: format!("'{value}'"),
        reason,
    }
}

/// One grid axis (`start:stop:count` or a list) of `option`; frequencies must be positive.
fn axis(option: &str, text: &str) -> Result<Vec<f64>, CommandError> {
    let v = bauv::sweep::parse_values(option, text).map_err(|e| {
        let bauv::Error::InvalidParameter { reason, .. } = e;
        bad(option, text, reason)
    })?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            option,
            text,
            "the range overflows: its values are not finite numbers".into(),
        ));
    }
    if option == "freq"
        && let Some(f) = v.iter().find(|f| **f <= 0.0)
    {
        return Err(bad(option, text, format!("{f} is not positive")));
    }
    Ok(v)
}

/// The uncertainty of `--uniform` and `--normal`.
fn uncertainty(
    uniform: &Option<String>,
    normal: &Option<String>,
) -> Result<bauv::robust::Uncertainty, CommandError> {
    use bauv::robust::{Distribution, Uncertainty};
    let mut u = Uncertainty::none();
    for (option, dist, text) in [
        ("uniform", Distribution::Uniform, uniform),
        ("normal", Distribution::Normal, normal),
    ] {
        if let Some(text) = text {
            u.push_list(dist, text).map_err(|e| {
                let bauv::Error::InvalidParameter { field, reason, .. } = e;
                bad(option, text, format!("{field}: {reason}"))
            })?;
        }
    }
    Ok(u)
}

/// `--shard K/M` with its `--out FILE`.
fn shard(
    text: &Option<String>,
    out: &Option<PathBuf>,
) -> Result<Option<(bauv::shard::Shard, PathBuf)>, CommandError> {
    match (text, out) {
        (Some(text), Some(out)) => {
            let shard = bauv::shard::Shard::parse(text).ok_or_else(|| {
                bad(
                    "shard",
                    text,
                    "expected K/M with 0 ≤ K < M, e.g. 0/4".into(),
                )
            })?;
            Ok(Some((shard, out.clone())))
        }
        _ => Ok(None),
    }
}

impl RobustAtlasArgs {
    fn request(&self) -> Result<commands::AtlasCommand, CommandError> {
        Ok(commands::AtlasCommand {
            request: bauv::robust::atlas::AtlasRequest {
                vehicle: Default::default(),
                fins: Default::default(),
                weights: LqrWeights {
                    q: self.q.0,
                    mu: self.mu,
                },
                uncertainty: uncertainty(&self.uniform, &self.normal)?,
                freq: axis("freq", &self.freq)?,
                d_cg: axis("dcg", &self.dcg)?,
                n_s: self.ns,
                samples: self.samples,
                seed: self.seed,
            },
            json: self.json,
            shard: shard(&self.shard, &self.out)?,
            progress: !self.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        })
    }
}

impl SweepArgs {
    fn request(&self) -> Result<SweepRequest, CommandError> {
        use bauv::sweep::{Grid, SweepSettings};
        use std::io::IsTerminal;
        let ns = self
            .ns
            .split(',')
            .map(whole)
            .collect::<Result<Vec<u32>, String>>()
            .map_err(|e| bad("ns", &self.ns, e))?;
        let grid = Grid {
            freq: axis("freq", &self.freq)?,
            d_cg: axis("dcg", &self.dcg)?,
            n_s: ns,
        };
        Ok(SweepRequest {
            grid,
            settings: SweepSettings {
                weights: LqrWeights {
                    q: self.q.0,
                    mu: self.mu,
                },
                step: bauv::sim::step::StepSpec {
                    setpoint_deg: self.setpoint_deg,
                    horizon: self.duration,
                    points_per_period: self.points_per_period,
                    ..Default::default()
                },
                feedback: self.estimator.spec()?,
                ..SweepSettings::default()
            },
            json: self.json.clone(),
            csv: self.csv.clone(),
            boundary: self.boundary.clone(),
            progress: !self.quiet
                && std::io::stdout().is_terminal()
                && std::io::stderr().is_terminal(),
            shard: shard(&self.shard, &self.out)?,
        })
    }
}

impl TuneArgs {
    fn request(&self) -> Result<TuneRequest, CommandError> {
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
            defaulted: commands::Defaulted {
                duration: self.duration.is_none(),
                points_per_period: self.points_per_period.is_none(),
            },
        })
    }
}

impl RobustArgs {
    fn request(&self) -> Result<commands::RobustCommand, CommandError> {
        use bauv::robust::RobustRequest;
        use bauv::robust::montecarlo::{Figure, Spec};
        let uncertainty = uncertainty(&self.uniform, &self.normal)?;
        let mut specs = Vec::new();
        for item in self.spec.iter().flat_map(|s| s.split(',')) {
            let (name, bound) = item.split_once('=').ok_or_else(|| {
                bad(
                    "spec",
                    item,
                    "expected FIGURE=BOUND, e.g. settling_s=6".into(),
                )
            })?;
            let figure = Figure::parse(name.trim()).ok_or_else(|| {
                bad(
                    "spec",
                    item,
                    format!(
                        "unknown figure; one of {}",
                        Figure::ALL.map(Figure::name).join(", ")
                    ),
                )
            })?;
            let bound = finite(bound).map_err(|e| bad("spec", item, e))?;
            specs.push(Spec { figure, bound });
        }
        let shard = shard(&self.shard, &self.out)?;
        let realism = self.realism.realism()?;
        Ok(commands::RobustCommand {
            request: RobustRequest {
                design: self.design.spec(),
                uncertainty,
                samples: self.samples,
                seed: self.seed,
                step: bauv::robust::step::StepSettings {
                    setpoint_deg: self.setpoint_deg,
                    duration: self.duration,
                    points_per_period: self.points_per_period,
                    ..Default::default()
                },
                feedback: self
                    .estimator
                    .spec_on(bauv::control::kalman::NoiseModel::from_realism(&realism))?,
                realism,
                specs,
                ..RobustRequest::default()
            },
            json: self.json,
            shard,
            progress: !self.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()),
        })
    }
}
