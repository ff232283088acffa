//! The commands of the `bauv` binary as library calls: each takes its request (plain data
//! that the command line parsed) and a writer for standard output, and returns what it did
//! or a typed [`CommandError`], whose [`CommandError::exit_code`] the binary exits with.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::analysis::DesignSpec;
use crate::control::inverse::InverseController;
use crate::control::lqr::LqrWeights;
use crate::control::reference::CommandGenerator;
use crate::metrics::TrackingMeter;
use crate::report::{self, ReportError, text};
use crate::shard::{Shard, ShardHeader, ShardKind};
use crate::sim::HybridPlant;
use crate::sim::step::StepSpec;
use crate::store::{self, StoreError};
use crate::study::{Study, StudyError};
use crate::sweep::{Grid, SweepSettings, SweepSummary};
use crate::tune::{TuneSettings, TuneSpecs, TuneStatus};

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
    Invalid(#[from] crate::Error),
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

impl CommandError {
    /// 2 for a usage or validation error, 1 for a computation or output that failed.
    pub fn exit_code(&self) -> u8 {
        match self {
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
            | CommandError::Report(ReportError::Store(StoreError::ForeignFile { .. }))
            | CommandError::Store(
                StoreError::NotAReport { .. }
                | StoreError::Input { .. }
                | StoreError::ForeignFile { .. },
            ) => 2,
            _ => 1,
        }
    }

    /// A library error about `field`, named as the command-line option `option`.
    fn option(option: &str, e: crate::Error) -> Self {
        let crate::Error::InvalidParameter { value, reason, .. } = e;
        CommandError::Option {
            option: option.to_string(),
            value,
            reason,
        }
    }
}

/// A writer for a standard output that is closed: every write fails with `EBADF`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClosedOutput;

impl Write for ClosedOutput {
    fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
        Err(std::io::Error::new(
            std::io::ErrorKind::BrokenPipe,
            "standard output is closed",
        ))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Whether standard descriptor `fd` was open when the process started (Unix); `true`
/// elsewhere. The Rust runtime reopens a closed standard descriptor on /dev/null for reading
/// and writing before `main`; a shell redirect to /dev/null opens it for writing only, so a
/// read-write /dev/null on 1 or 2 means the caller had closed it.
pub fn descriptor_open(fd: i32) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: fcntl only queries the descriptor; fstat fills a zeroed struct.
        unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            if flags == -1 {
                return false;
            }
            let mut st: libc::stat = std::mem::zeroed();
            if libc::fstat(fd, &mut st) != 0 {
                return false;
            }
            let null = std::fs::metadata("/dev/null").ok();
            let is_null = null.is_some_and(|m| m.rdev() == st.st_rdev as u64)
                && (st.st_mode & libc::S_IFMT) == libc::S_IFCHR;
            !(is_null && fd != 0 && (flags & libc::O_ACCMODE) == libc::O_RDWR)
        }
    }
    #[cfg(not(unix))]
    {
        let _ = fd;
        true
    }
}

/// Result alias for commands.
pub type CommandResult<T> = std::result::Result<T, CommandError>;

fn out(w: &mut dyn Write, text: &str) -> CommandResult<()> {
    w.write_all(text.as_bytes())
        .and_then(|_| w.flush())
        .map_err(CommandError::Stdout)
}

/// A library error about a design point, named as the command-line option that set it.
fn design_error(e: crate::Error) -> CommandError {
    let crate::Error::InvalidParameter { ref field, .. } = e;
    let option = match field.as_str() {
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

/// Distance from the stabilizability line within which `bauv analyze` reports it \[m\].
pub const STABILIZABILITY_WITHIN: f64 = 0.05;

/// `bauv analyze`: the table (or JSON object) of one design point; the object carries
/// `stabilizability` when the point is within [`STABILIZABILITY_WITHIN`] of the line where
/// the unstable mode becomes unreachable.
pub fn analyze(spec: &DesignSpec, json: bool, stdout: &mut dyn Write) -> CommandResult<()> {
    analyze_with(spec, None, json, stdout)
}

/// An error of a request's `feedback` block as the estimator option that was given.
fn feedback_error(e: crate::Error) -> CommandError {
    let crate::Error::InvalidParameter { ref field, .. } = e;
    let f = field.strip_prefix("feedback.").unwrap_or(field);
    CommandError::option(feedback_option(f.strip_prefix("noise.").unwrap_or(f)), e)
}

/// The command-line option of a field of a [`crate::feedback::FeedbackSpec`].
fn feedback_option(field: &str) -> &'static str {
    match field {
        "heading_noise_deg" => "sensor-noise-deg",
        "quantization_deg" => "sensor-quantization-deg",
        "gyro_noise_degps" => "gyro-noise-degps",
        "sway_force_n" | "yaw_moment_nm" => "process-noise",
        "ltr" => "ltr",
        _ => "measure",
    }
}

/// The `format_version` of the `analyze --json` object; it changes when a member is renamed,
/// removed or changes meaning (not when one is added).
pub const ANALYZE_FORMAT_VERSION: &str = "1";

/// The `coefficient_order` of `numerator` and `denominator` in `analyze --json`.
pub const COEFFICIENT_ORDER: &str = "descending powers of z";

/// The `analyze --json` object: the version, the members of
/// [`crate::analysis::DesignSummary`], the output equation ψ = c x + D β of the discrete model
/// x⁺ = A_d x + B_d β + d (`c` the output row, `output_feedthrough` D = 0; `discrete.d` is
/// the drift vector, not D), the order of the transfer function's coefficients and, with an
/// output-feedback design, `estimator`.
#[derive(serde::Serialize)]
struct AnalyzeJson<'a> {
    format_version: &'static str,
    #[serde(flatten)]
    design: &'a crate::analysis::DesignSummary,
    c: [f64; 3],
    output_feedthrough: f64,
    coefficient_order: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    estimator: Option<&'a crate::feedback::FeedbackSummary>,
}

/// `bauv analyze` with an output-feedback design (`--measure psi` or `psi,r`): the design
/// table (or object) and then the estimator block (the object's `estimator` member).
/// Without one, or with `full`, the output is [`analyze`]'s.
pub fn analyze_with(
    spec: &DesignSpec,
    feedback: Option<&crate::feedback::FeedbackSpec>,
    json: bool,
    stdout: &mut dyn Write,
) -> CommandResult<()> {
    if let Some(fb) = feedback {
        fb.validate().map_err(feedback_error)?;
    }
    let point = spec.analyze().map_err(design_error)?;
    let block = match feedback {
        Some(fb) => crate::feedback::summary(spec, &point, fb)?,
        None => None,
    };
    let mut summary = point.summary(&spec.weights);
    let map = crate::discretize::PeriodMap::new(&spec.plant()?, &spec.fins, spec.freq)
        .map_err(design_error)?;
    summary.stabilizability =
        crate::reachability::near(&map, spec.n_s, spec.d_cg, STABILIZABILITY_WITHIN);
    point.add_sampled_delay_margins(&mut summary, &spec.plant()?, &spec.fins);
    let text = match (json, &block) {
        (true, b) => {
            let c = crate::vehicle::C;
            serde_json::to_string_pretty(&AnalyzeJson {
                format_version: ANALYZE_FORMAT_VERSION,
                design: &summary,
                c: [c[0], c[1], c[2]],
                output_feedthrough: 0.0,
                coefficient_order: COEFFICIENT_ORDER,
                estimator: b.as_ref(),
            })
            .map_err(|e| CommandError::Failed(e.to_string()))?
                + "\n"
        }
        (false, None) => text::design_table(&summary),
        (false, Some(b)) => {
            text::design_table(&summary)
                + &text::feedback_table(b, std::f64::consts::PI / summary.sample_period_s)
        }
    };
    out(stdout, &text)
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
    pub realism: crate::robust::Realism,
    /// Key of the sensor noise and of the disturbance noise phases.
    pub noise_seed: u64,
    /// Output feedback: the optimal law on a Kalman estimate from these measurements (`None`:
    /// on the measured state, the paper's law).
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

/// The command-line option of a field of a [`crate::robust::Realism`].
fn realism_option(field: &str) -> Option<&'static str> {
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
fn realism_option_in(field: &str, realism: &crate::robust::Realism) -> Option<&'static str> {
    use crate::sim::effects::{Axis, Spectrum};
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
fn realism_error(realism: &crate::robust::Realism) -> impl Fn(crate::Error) -> CommandError + '_ {
    move |e| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
        match realism_option_in(field, realism) {
            Some(option) => CommandError::option(option, e),
            None => CommandError::Invalid(e),
        }
    }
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
            value: crate::error::format_value(req.duration),
            reason: format!(
                "duration × freq × points-per-period is {count} output points, over the limit of {MAX_SIMULATE_POINTS:.0e}"
            ),
        });
    }
    crate::discretize::check_design(spec.freq, spec.n_s, spec.d_cg).map_err(design_error)?;
    crate::sizing::step(spec.freq, spec.n_s, req.duration, req.points_per_period).map_err(|e| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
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
            value: crate::error::format_value(realism.gyro_noise_degps),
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
            crate::feedback::design(spec, &point, fb)?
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
    let (summary, rows) = run.pass(&mut crate::sim::output::FiniteCheck::default())?;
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
fn check_simulated_feedback(
    req: &SimulateRequest,
    fb: &crate::feedback::FeedbackSpec,
) -> CommandResult<()> {
    use crate::control::kalman::Measurement;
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
            value: crate::error::format_value(req.realism.gyro_noise_degps),
            reason: "the gyro is read only with --measure psi,r".into(),
        });
    }
    fb.validate().map_err(feedback_error)
}

/// The loop `bauv simulate` runs, ready to be run again: each pass builds the law afresh,
/// so every pass is the same run.
struct SimulatedLoop<'a> {
    req: &'a SimulateRequest,
    point: &'a crate::analysis::DesignPoint,
    plant: &'a HybridPlant,
    lqg: Option<&'a crate::control::lqg::LqgDesign>,
}

/// What a simulation measures: the step of the optimal law or the inverse law's tracking.
enum LoopMeter {
    Step(crate::sim::step::StepMeter),
    Tracking(TrackingMeter),
}

impl crate::sim::PointSink for LoopMeter {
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

impl SimulatedLoop<'_> {
    /// Runs the loop once into `sink` beside the measurement; the one-line summary and the
    /// number of output points. A point holding inf or NaN fails the run.
    fn pass(&self, sink: &mut dyn crate::sim::PointSink) -> CommandResult<(String, usize)> {
        let req = self.req;
        let (mut law, mut meter): (Box<dyn crate::sim::Controller>, LoopMeter) =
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

/// `bauv report`: runs a study file and writes its report; the folder and the figure count.
pub fn report(study: &Path, out: Option<&Path>) -> CommandResult<(PathBuf, usize)> {
    let study_file = study;
    let study = Study::load(study_file)?;
    let dir = out.map_or_else(
        || PathBuf::from("reports").join(&study.name),
        Path::to_path_buf,
    );
    // Refuse before computing: the folder must be one bauv may replace, and replacing it
    // must not remove the study file.
    store::may_replace(&dir)?;
    if store::inside(study_file, &dir) {
        return Err(CommandError::OutputIsInput {
            output: "the report folder".into(),
            input: format!("study file {}", study_file.display()),
            path: dir.display().to_string(),
        });
    }
    let results = crate::studies::run_study(&study)
        .map_err(|e| CommandError::Failed(format!("{}: {e}", study_file.display())))?;
    let written = report::write_report(&results, &dir)?;
    Ok((written.dir, written.figures.len()))
}

/// `bauv redraw`: re-renders a report from its `results.json`, computing nothing.
pub fn redraw(report_dir: &Path, out: Option<&Path>) -> CommandResult<(PathBuf, usize)> {
    // In place is the usual redraw; another folder must not hold the report being read.
    if let Some(out) = out
        && !store::same_file(out, report_dir)
        && store::inside(report_dir, out)
    {
        return Err(CommandError::OutputIsInput {
            output: "the output folder".into(),
            input: format!("report {}", report_dir.display()),
            path: out.display().to_string(),
        });
    }
    store::may_replace(out.unwrap_or(report_dir))?;
    let written = report::redraw(report_dir, out)?;
    Ok((written.dir, written.figures.len()))
}

/// The progress bar of the long commands (`sweep`, `robust`, `robust-atlas`) on standard
/// error: only when asked for, and only for work that lasts (it appears once a second has
/// passed, while the work is not done); `{bar:40} {pos}/{len} <unit>, {eta} left`. It may be
/// updated from the threads of a parallel run, with counts done in any order: it shows the
/// largest. Standard output is never touched.
struct Progress {
    show: bool,
    total: u64,
    unit: &'static str,
    started: std::time::Instant,
    shown: std::sync::atomic::AtomicU64,
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl Progress {
    fn new(show: bool, total: u64, unit: &'static str) -> Self {
        Progress {
            show,
            total,
            unit,
            started: std::time::Instant::now(),
            shown: std::sync::atomic::AtomicU64::new(0),
            bar: std::sync::OnceLock::new(),
        }
    }

    /// `done` of the total are done.
    fn set(&self, done: u64) {
        if !self.show {
            return;
        }
        if self.bar.get().is_none()
            && (self.started.elapsed().as_secs_f64() <= 1.0 || done >= self.total)
        {
            return;
        }
        let bar = self.bar.get_or_init(|| {
            let b = indicatif::ProgressBar::new(self.total);
            b.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {}, {{eta}} left",
                    self.unit
                ))
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            // The work before the bar appeared is not part of its rate.
            b.set_position(done);
            b.reset_eta();
            b
        });
        let before = self
            .shown
            .fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        if done > before {
            bar.set_position(done);
        }
    }
}

/// What `bauv sweep` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    /// The grid.
    pub grid: Grid,
    /// What every point is evaluated with.
    pub settings: SweepSettings,
    /// Write the records as JSON here.
    pub json: Option<PathBuf>,
    /// Write the records as CSV here (default: CSV on standard output).
    pub csv: Option<PathBuf>,
    /// Also write the minimum-phase boundary here.
    pub boundary: Option<PathBuf>,
    /// Show a progress bar (on a terminal, after a second).
    pub progress: bool,
    /// Evaluate only this shard of the grid points and write it to the file (for
    /// `bauv merge`); `json`, `csv` and `boundary` must then be `None`.
    pub shard: Option<(Shard, PathBuf)>,
}

/// Most points one `bauv sweep` evaluates.
pub const MAX_SWEEP_POINTS: usize = 50_000_000;

/// `bauv sweep`: records streamed in grid order; the summary, and the number of boundary
/// points when asked for.
pub fn sweep(
    req: &SweepRequest,
    stdout: &mut dyn Write,
) -> CommandResult<(SweepSummary, Option<usize>)> {
    // Everything is checked, and the work sized, before the first byte is written.
    req.grid.validate()?;
    req.settings
        .weights
        .validate()
        .map_err(|e| CommandError::option("q", e))?;
    req.settings.step.validate("").map_err(|e| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
        let o = match field.as_str() {
            "horizon" => "duration",
            "setpoint_deg" => "setpoint-deg",
            other => other,
        }
        .replace('_', "-");
        CommandError::option(&o, e)
    })?;
    req.settings.validate_feedback().map_err(feedback_error)?;
    let step = &req.settings.step;
    let fmax = req.grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &req.grid.n_s {
        crate::sizing::step(fmax, n, step.horizon, step.points_per_period).map_err(|e| {
            let crate::Error::InvalidParameter { ref field, .. } = e;
            let o = if field == "n_s" { "ns" } else { "duration" };
            CommandError::option(o, e)
        })?;
    }
    if req.grid.len() > MAX_SWEEP_POINTS {
        return Err(CommandError::Option {
            option: "dcg".into(),
            value: format!("a grid of {} points", req.grid.len()),
            reason: format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        });
    }
    if let Some((shard, path)) = &req.shard {
        shard
            .validate()
            .map_err(|e| CommandError::option("shard", e))?;
        if req.json.is_some() || req.csv.is_some() || req.boundary.is_some() {
            return Err(CommandError::Option {
                option: "shard".into(),
                value: format!("{}/{}", shard.k, shard.m),
                reason: "a shard writes its records to --out only; --json, --csv and --boundary are for `bauv merge`".into(),
            });
        }
        let run = crate::sweep::SweepRun {
            grid: req.grid.clone(),
            settings: req.settings.clone(),
        };
        let summary = store::atomic_file(path, |w| -> CommandResult<_> {
            write_records(
                &run,
                Records::Shard(*shard),
                w,
                |_| {},
                &path.display().to_string(),
            )
        })?;
        return Ok((summary, None));
    }
    let target = req.json.as_ref().or(req.csv.as_ref());
    if let (Some(a), Some(b)) = (target, &req.boundary)
        && store::same_file(a, b)
    {
        return Err(CommandError::SameOutput {
            first: if req.json.is_some() { "json" } else { "csv" },
            second: "boundary",
            path: b.display().to_string(),
        });
    }
    let bar = Progress::new(req.progress, req.grid.len() as u64, "points");
    let progress = |done: usize| bar.set(done as u64);
    let run = crate::sweep::SweepRun {
        grid: req.grid.clone(),
        settings: req.settings.clone(),
    };
    let summary = match target {
        Some(path) => {
            let format = if req.json.is_some() {
                Records::Json
            } else {
                Records::Csv
            };
            store::atomic_file(path, |w| -> CommandResult<_> {
                write_records(&run, format, w, progress, &path.display().to_string())
            })?
        }
        None => {
            let mut w = std::io::BufWriter::new(stdout);
            let s = write_records(&run, Records::Csv, &mut w, progress, "standard output")?;
            w.flush().map_err(CommandError::Stdout)?;
            s
        }
    };
    let boundary = match &req.boundary {
        Some(path) => Some(write_boundary(&run, path)?),
        None => None,
    };
    Ok((summary, boundary))
}

/// Writes the minimum-phase boundary of a sweep as JSON; the number of points.
fn write_boundary(run: &crate::sweep::SweepRun, path: &Path) -> CommandResult<usize> {
    let points = crate::sweep::boundary(&run.grid, &run.settings)?;
    store::atomic_file(path, |w| -> CommandResult<()> {
        let io = |e: std::io::Error| CommandError::Store(store::io_error(path)(e));
        serde_json::to_writer_pretty(&mut *w, &points)
            .map_err(|e| CommandError::Failed(e.to_string()))?;
        writeln!(w).map_err(io)
    })?;
    Ok(points.len())
}

/// How a sweep's records are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Records {
    /// CSV: the header line, then one row per record.
    Csv,
    /// One JSON object `{"grid", "records", "summary"}`.
    Json,
    /// A shard file: `{"kind", "request", "shard", "records", "summary"}` with the records of
    /// the shard's slice, each the same text as in [`Records::Json`].
    Shard(Shard),
}

fn to_json<T: serde::Serialize + ?Sized>(v: &T) -> CommandResult<String> {
    serde_json::to_string(v).map_err(|e| CommandError::Failed(e.to_string()))
}

/// What goes before the first record.
fn records_head(run: &crate::sweep::SweepRun, format: Records) -> CommandResult<String> {
    Ok(match format {
        Records::Csv => format!("{}\n", crate::sweep::csv_header(&run.settings)),
        Records::Json => format!("{{\"grid\":{},\"records\":[", to_json(&run.grid)?),
        Records::Shard(shard) => format!(
            "{{\"kind\":{},\"request\":{},\"shard\":{},\"records\":[",
            to_json(&ShardKind::Sweep)?,
            to_json(run)?,
            to_json(&shard)?
        ),
    })
}

/// What goes after the last record.
fn records_tail(summary: &SweepSummary, format: Records) -> CommandResult<String> {
    Ok(match format {
        Records::Csv => String::new(),
        Records::Json | Records::Shard(_) => format!("],\"summary\":{}}}\n", to_json(summary)?),
    })
}

/// Writes one record's text after `first` or the ones before it.
fn record_text(w: &mut dyn Write, text: &str, csv: bool, first: &mut bool) -> std::io::Result<()> {
    if !csv && !*first {
        w.write_all(b",\n")?;
    }
    *first = false;
    w.write_all(text.as_bytes())?;
    if csv {
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// The sweep's records (of the whole grid, or of a shard's slice) in `format`.
fn write_records(
    run: &crate::sweep::SweepRun,
    format: Records,
    w: &mut dyn Write,
    progress: impl FnMut(usize),
    target: &str,
) -> CommandResult<SweepSummary> {
    let io =
        |e: std::io::Error| CommandError::Failed(format!("{target}: writing the records: {e}"));
    let (grid, settings) = (&run.grid, &run.settings);
    let range = match format {
        Records::Shard(shard) => {
            let r = shard.range(grid.len());
            r.start as usize..r.end as usize
        }
        _ => 0..grid.len(),
    };
    let csv = format == Records::Csv;
    w.write_all(records_head(run, format)?.as_bytes())
        .map_err(io)?;
    let mut first = true;
    let summary = crate::sweep::run_slice(
        grid,
        settings,
        range,
        |r| {
            if csv {
                crate::sweep::csv_row(&r)
            } else {
                serde_json::to_string(&r).unwrap_or_default()
            }
        },
        |text| record_text(w, &text, csv, &mut first),
        progress,
    )
    .map_err(|e| {
        let crate::Error::InvalidParameter {
            ref field,
            ref reason,
            ..
        } = e;
        if field == "output" {
            CommandError::Failed(format!("{target}: writing the records: {reason}"))
        } else {
            CommandError::Invalid(e)
        }
    })?;
    w.write_all(records_tail(&summary, format)?.as_bytes())
        .map_err(io)?;
    Ok(summary)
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
    pub robust: Option<crate::tune::RobustTuning>,
    /// With `--robust`: validate only this shard and write it to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Print JSON instead of a table.
    pub json: bool,
    /// Output feedback: tune the law on the Kalman estimate of these measurements.
    pub feedback: Option<crate::feedback::FeedbackSpec>,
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
fn horizon_error(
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
    let fmt = crate::error::format_value;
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
    let option = |e: crate::Error| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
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
    crate::discretize::check_design(req.freq, req.n_s, req.d_cg).map_err(design_error)?;
    req.specs.validate("").map_err(option)?;
    req.settings.validate("").map_err(option)?;
    crate::sizing::tune(
        req.freq,
        req.n_s,
        req.settings.duration,
        req.settings.points_per_period,
    )
    .map_err(|e| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
        if field == "n_s" {
            return CommandError::option("ns", e);
        }
        horizon_error(
            req.freq,
            req.settings.duration,
            req.settings.points_per_period,
            req.defaulted,
            crate::sizing::MAX_TUNE_POINTS,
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
        let robust_error = |e: crate::Error| {
            let crate::Error::InvalidParameter { ref field, .. } = e;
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
            let request = crate::tune::robust::RobustTuneRequest {
                point,
                specs: req.specs,
                settings: req.settings,
                robust: robust.clone(),
            };
            let file =
                crate::tune::robust::tune_robust_shard(&request, *shard).map_err(robust_error)?;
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
        let outcome = crate::tune::tune_robust(&point, &req.specs, &req.settings, robust)
            .map_err(robust_error)?;
        return robust_tune_output(&outcome, req.json, stdout).map(|_| None);
    }
    let outcome = crate::tune::tune_with(&point, &req.specs, &req.settings, req.feedback.as_ref())
        .map_err(|e| {
            let crate::Error::InvalidParameter { ref field, .. } = e;
            if field.starts_with("feedback.") {
                feedback_error(e)
            } else {
                CommandError::Invalid(e)
            }
        })?;
    let text = if req.json {
        serde_json::to_string_pretty(&outcome).map_err(|e| CommandError::Failed(e.to_string()))?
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
fn robust_tune_output(
    outcome: &crate::tune::RobustTuneOutcome,
    json: bool,
    stdout: &mut dyn Write,
) -> CommandResult<()> {
    let text = if json {
        serde_json::to_string_pretty(outcome).map_err(|e| CommandError::Failed(e.to_string()))?
            + "\n"
    } else {
        text::robust_tune_table(outcome)
    };
    out(stdout, &text)?;
    match outcome.status {
        crate::tune::RobustTuneStatus::Met => Ok(()),
        crate::tune::RobustTuneStatus::NotCertified => Err(CommandError::Failed(format!(
            "not certified: P(all specs) ≥ {:.4} with {} % confidence on {} validation samples, below the required {}",
            outcome.validation.robust.joint.lower,
            outcome.validation.confidence * 100.0,
            outcome.validation.samples,
            outcome.min_probability.unwrap_or(0.0)
        ))),
        crate::tune::RobustTuneStatus::NominalNotMet => {
            Err(CommandError::Failed(outcome.nominal.diagnosis()))
        }
    }
}

/// What `bauv robust` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustCommand {
    /// The Monte Carlo request.
    pub request: crate::robust::RobustRequest,
    /// Print the summary as one JSON object instead of a table.
    pub json: bool,
    /// Evaluate only this shard and write its samples to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Show a progress bar of the samples on standard error (after a second), as `sweep`.
    pub progress: bool,
}

/// The `bauv tune --robust` option of a field of a robust tuning request.
fn robust_tune_option(field: &str) -> Option<&'static str> {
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
fn robust_option(field: &str) -> Option<&'static str> {
    use crate::robust::{Param, montecarlo::Figure};
    Some(match field {
        "samples" => "samples",
        "seed" => "seed",
        "freq" => "freq",
        "d_cg" => "dcg",
        "n_s" => "ns",
        "mu" => "mu",
        "shard" => "shard",
        "duration" => "duration",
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

fn robust_error(realism: &crate::robust::Realism) -> impl Fn(crate::Error) -> CommandError + '_ {
    move |e| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
        if field == "design" {
            // No nominal design: a computation without an answer, as in `bauv simulate`.
            let crate::Error::InvalidParameter { value, reason, .. } = e;
            return CommandError::Failed(format!("{value}: {reason}"));
        }
        if field.starts_with("feedback.") {
            return feedback_error(e);
        }
        match realism_option_in(field, realism).or_else(|| robust_option(field)) {
            Some(option) => CommandError::option(option, e),
            None => CommandError::Invalid(e),
        }
    }
}

fn summary_text(s: &crate::robust::RobustSummary, json: bool) -> CommandResult<String> {
    Ok(if json {
        serde_json::to_string_pretty(s).map_err(|e| CommandError::Failed(e.to_string()))? + "\n"
    } else {
        text::robust_table(s)
    })
}

/// `bauv robust`: the Monte Carlo summary (table or JSON); with a shard, its samples are
/// written to the file instead and a one-line note is returned for standard error.
pub fn robust(req: &RobustCommand, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let robust_error = robust_error(&req.request.realism);
    req.request.validate().map_err(&robust_error)?;
    match &req.shard {
        Some((shard, path)) => {
            shard.validate().map_err(&robust_error)?;
            let bar = Progress::new(
                req.progress,
                {
                    let r = shard.range(req.request.samples);
                    r.end - r.start
                },
                "samples",
            );
            let file =
                crate::robust::run_shard_with_progress(&req.request, *shard, &|n| bar.set(n))
                    .map_err(&robust_error)?;
            let bytes =
                serde_json::to_vec(&file).map_err(|e| CommandError::Failed(e.to_string()))?;
            store::write_file_atomic(path, &bytes)?;
            let r = shard.range(req.request.samples);
            Ok(Some(format!(
                "wrote samples {}..{} (shard {}/{}) to {}",
                r.start,
                r.end,
                shard.k,
                shard.m,
                path.display()
            )))
        }
        None => {
            let bar = Progress::new(req.progress, req.request.samples as u64, "samples");
            let s = crate::robust::run_with_progress(&req.request, &|n| bar.set(n))
                .map_err(&robust_error)?;
            out(stdout, &summary_text(&s, req.json)?).map(|_| None)
        }
    }
}

/// What `bauv merge` writes.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRequest {
    /// The shard files, in any order.
    pub files: Vec<PathBuf>,
    /// JSON instead of a table (robust, robust atlas) or of CSV (sweep).
    pub json: bool,
    /// For sweep shards: also write the minimum-phase boundary here.
    pub boundary: Option<PathBuf>,
}

fn shard_error(path: &Path, reason: impl std::fmt::Display) -> CommandError {
    CommandError::Shards {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Reads a shard file as `T`, as hostile input: at most [`crate::sizing::MAX_SHARD_BYTES`],
/// UTF-8, parsed with the position and field path of the first problem; a file that is not
/// one is named with the reason.
fn read_shard<T: serde::de::DeserializeOwned>(path: &Path) -> CommandResult<T> {
    let text = store::read_text(path, crate::sizing::MAX_SHARD_BYTES)?;
    store::parse_json(&text, path).map_err(|e| match e {
        StoreError::Input { path, message } => CommandError::Shards {
            path,
            reason: format!("not a bauv shard file of this kind ({message})"),
        },
        other => CommandError::Store(other),
    })
}

/// Checks a sweep's request as `bauv sweep` checks its options (the grid, the weights, the
/// step, the work), naming the field.
fn check_sweep_run(grid: &Grid, settings: &SweepSettings) -> crate::Result<()> {
    grid.validate()?;
    settings.weights.validate()?;
    settings.fins.validate()?;
    settings.vehicle.validate()?;
    settings.step.validate("step")?;
    let fmax = grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &grid.n_s {
        crate::sizing::step(
            fmax,
            n,
            settings.step.horizon,
            settings.step.points_per_period,
        )?;
    }
    if grid.len() > MAX_SWEEP_POINTS {
        return Err(crate::Error::invalid(
            "grid",
            format!("a grid of {} points", grid.len()),
            format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        ));
    }
    Ok(())
}

/// Reads every shard file of a set, in order; the first file's request is checked by
/// `validate` before any size it declares is trusted (the set check has made every request
/// the same).
fn read_shard_set<'a, T: serde::de::DeserializeOwned>(
    paths: impl Iterator<Item = &'a Path>,
    validate: impl Fn(&T) -> crate::Result<()>,
) -> CommandResult<Vec<T>> {
    let mut shards = Vec::new();
    for path in paths {
        let shard: T = read_shard(path)?;
        if shards.is_empty() {
            validate(&shard).map_err(|e| shard_error(path, format!("its request: {e}")))?;
        }
        shards.push(shard);
    }
    Ok(shards)
}

/// Largest total size of the shard files of one robust or robust-atlas merge, which are
/// held together \[bytes\] (sweep shards are read one at a time).
pub const MAX_SHARD_SET_BYTES: u64 = crate::sizing::MAX_SHARD_BYTES;

/// `bauv merge`: the output of a sharded run (`bauv robust`, `bauv sweep` or
/// `bauv robust-atlas` with `--shard K/M --out FILE`) from its shard files, the same bytes as
/// the whole run's: the robust summary and the atlas as a table or JSON, the sweep's records
/// as CSV or as the JSON of `bauv sweep --json`. The files must be every shard of one run:
/// one kind, one request, one M, each K once.
pub fn merge(req: &MergeRequest, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let files = &req.files;
    if let Some(b) = &req.boundary
        && let Some(f) = files.iter().find(|f| store::same_file(f, b))
    {
        return Err(CommandError::OutputIsInput {
            output: "`--boundary`".into(),
            input: format!("shard file {}", f.display()),
            path: b.display().to_string(),
        });
    }
    let headers = files
        .iter()
        .map(|p| read_shard::<ShardHeader>(p))
        .collect::<CommandResult<Vec<_>>>()?;
    let order = crate::shard::check_set(&headers).map_err(|e| {
        let name = |i: Option<usize>| i.map(|i| files[i].display().to_string());
        match (name(e.file), name(e.other)) {
            (Some(f), Some(o)) => shard_error(Path::new(&f), format!("{} {o}", e.reason)),
            (Some(f), None) => shard_error(Path::new(&f), e.reason),
            _ => CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.reason,
            },
        }
    })?;
    let kind = headers[0].kind;
    drop(headers);
    if kind != ShardKind::Sweep {
        let total: u64 = files
            .iter()
            .filter_map(|f| std::fs::metadata(f).ok())
            .map(|m| m.len())
            .sum();
        if total > MAX_SHARD_SET_BYTES {
            return Err(CommandError::Shards {
                path: "bauv merge".into(),
                reason: format!(
                    "the shard files hold {} MiB together, over the limit of {} MiB for one merge",
                    total >> 20,
                    MAX_SHARD_SET_BYTES >> 20
                ),
            });
        }
    }
    if req.boundary.is_some() && kind != ShardKind::Sweep {
        return Err(CommandError::Option {
            option: "boundary".into(),
            value: files[0].display().to_string(),
            reason: format!(
                "the boundary is a sweep's; these are shards of `{}`",
                kind.command()
            ),
        });
    }
    let in_order = || order.iter().map(|&i| files[i].as_path());
    match kind {
        ShardKind::Robust => {
            let shards = read_shard_set(in_order(), |s: &crate::robust::ShardFile| {
                s.request.validate()
            })?;
            let s = crate::robust::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            out(stdout, &summary_text(&s, req.json)?).map(|_| None)
        }
        ShardKind::RobustAtlas => {
            let shards = read_shard_set(in_order(), |s: &crate::robust::atlas::AtlasShardFile| {
                s.request.validate()
            })?;
            let a = crate::robust::atlas::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            out(stdout, &atlas_text(&a, req.json)?).map(|_| None)
        }
        ShardKind::Sweep => merge_sweep(req, in_order().collect(), stdout),
        ShardKind::RobustTune => {
            let shards = read_shard_set(
                in_order(),
                |s: &crate::tune::robust::RobustTuneShardFile| s.request.validate(),
            )?;
            let o = crate::tune::robust::merge(&shards).map_err(|e| CommandError::Shards {
                path: "bauv merge".into(),
                reason: e.to_string(),
            })?;
            robust_tune_output(&o, req.json, stdout).map(|_| None)
        }
    }
}

/// Merges sweep shards: every shard is read and checked (its request, its count of records,
/// each record a sweep record) before the first byte is written; then each is read again and
/// written, so that memory holds one shard at a time.
fn merge_sweep(
    req: &MergeRequest,
    files: Vec<&Path>,
    stdout: &mut dyn Write,
) -> CommandResult<Option<String>> {
    let mut run: Option<crate::sweep::SweepRun> = None;
    let mut summary = SweepSummary::default();
    for &path in &files {
        let shard: crate::sweep::SweepShardFile = read_shard(path)?;
        if run.is_none() {
            check_sweep_run(&shard.request.grid, &shard.request.settings)
                .map_err(|e| shard_error(path, format!("its request: {e}")))?;
        }
        let r = shard.shard.range(shard.request.grid.len());
        let n = (r.end - r.start) as usize;
        if shard.records.len() != n || shard.summary.points != n {
            return Err(shard_error(
                path,
                format!(
                    "holds {} records, not the {n} points {}..{} of shard {}/{}",
                    shard.records.len(),
                    r.start,
                    r.end,
                    shard.shard.k,
                    shard.shard.m
                ),
            ));
        }
        let mut counts = SweepSummary {
            points: n,
            ..SweepSummary::default()
        };
        for (i, raw) in shard.records.iter().enumerate() {
            let rec: crate::sweep::SweepRecord = serde_json::from_str(raw.get()).map_err(|e| {
                shard_error(path, format!("records[{i}]: {}", store::json_message(&e)))
            })?;
            counts.ok += usize::from(rec.status == crate::sweep::Status::Ok);
            counts.failed += usize::from(rec.status != crate::sweep::Status::Ok);
            counts.nonminimum_phase += usize::from(rec.nonminimum_phase == Some(true));
        }
        if counts != shard.summary {
            return Err(shard_error(
                path,
                "its summary does not count its records (an edited shard file)",
            ));
        }
        summary.points += counts.points;
        summary.ok += counts.ok;
        summary.failed += counts.failed;
        summary.nonminimum_phase += counts.nonminimum_phase;
        run.get_or_insert(shard.request);
    }
    let Some(run) = run else {
        return Err(CommandError::Shards {
            path: "bauv merge".into(),
            reason: "needs at least one shard file".into(),
        });
    };
    let mut w = std::io::BufWriter::new(stdout);
    let format = if req.json {
        Records::Json
    } else {
        Records::Csv
    };
    w.write_all(records_head(&run, format)?.as_bytes())
        .map_err(CommandError::Stdout)?;
    let mut first = true;
    for &path in &files {
        let shard: crate::sweep::SweepShardFile = read_shard(path)?;
        for raw in &shard.records {
            let text = if req.json {
                raw.get().to_string()
            } else {
                let r: crate::sweep::SweepRecord = serde_json::from_str(raw.get())
                    .map_err(|e| shard_error(path, format!("a record: {e}")))?;
                crate::sweep::csv_row(&r)
            };
            record_text(&mut w, &text, !req.json, &mut first).map_err(CommandError::Stdout)?;
        }
    }
    w.write_all(records_tail(&summary, format)?.as_bytes())
        .and_then(|_| w.flush())
        .map_err(CommandError::Stdout)?;
    match &req.boundary {
        Some(path) => {
            let n = write_boundary(&run, path)?;
            Ok(Some(format!(
                "wrote {n} boundary points to {}",
                path.display()
            )))
        }
        None => Ok(None),
    }
}

/// What `bauv robust-atlas` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasCommand {
    /// The atlas request.
    pub request: crate::robust::atlas::AtlasRequest,
    /// Print the atlas as one JSON object instead of a table.
    pub json: bool,
    /// Evaluate only this shard of the grid points and write it to the file.
    pub shard: Option<(Shard, PathBuf)>,
    /// Show a progress bar of the grid points on standard error (after a second), as
    /// `sweep`.
    pub progress: bool,
}

fn atlas_text(a: &crate::robust::atlas::RobustAtlas, json: bool) -> CommandResult<String> {
    Ok(if json {
        serde_json::to_string_pretty(a).map_err(|e| CommandError::Failed(e.to_string()))? + "\n"
    } else {
        text::robust_atlas_table(a)
    })
}

/// `bauv robust-atlas`: P(stable) and P(nonminimum phase) over (f, d_cg) at one n_s (table
/// or JSON); with a shard, its points are written to the file instead and a one-line note is
/// returned for standard error.
pub fn robust_atlas(req: &AtlasCommand, stdout: &mut dyn Write) -> CommandResult<Option<String>> {
    let atlas_error = |e: crate::Error| {
        let crate::Error::InvalidParameter { ref field, .. } = e;
        match field.as_str() {
            "atlas" => CommandError::option("samples", e),
            other => match robust_option(other) {
                Some(option) => CommandError::option(option, e),
                None => CommandError::Invalid(e),
            },
        }
    };
    req.request.validate().map_err(atlas_error)?;
    match &req.shard {
        Some((shard, path)) => {
            shard.validate().map_err(atlas_error)?;
            let bar = Progress::new(
                req.progress,
                {
                    let r = shard.range(req.request.points());
                    r.end - r.start
                },
                "points",
            );
            let file = crate::robust::atlas::run_shard_with_progress(&req.request, *shard, &|n| {
                bar.set(n)
            })
            .map_err(atlas_error)?;
            let bytes =
                serde_json::to_vec(&file).map_err(|e| CommandError::Failed(e.to_string()))?;
            store::write_file_atomic(path, &bytes)?;
            let r = shard.range(req.request.points());
            Ok(Some(format!(
                "wrote grid points {}..{} (shard {}/{}) to {}",
                r.start,
                r.end,
                shard.k,
                shard.m,
                path.display()
            )))
        }
        None => {
            let bar = Progress::new(req.progress, req.request.points() as u64, "points");
            let a = crate::robust::atlas::run_with_progress(&req.request, &|n| bar.set(n))
                .map_err(atlas_error)?;
            out(stdout, &atlas_text(&a, req.json)?).map(|_| None)
        }
    }
}
