//! The `bauv._bauv` extension module: the library calls behind `bauv analyze`, `simulate`,
//! `sweep`, `robust`, `tune` and `report`, checked as the command line checks its options
//! (each error names the option as `--name`, with the command line's message), with the GIL
//! released while they compute. The Python package `bauv` (python/bauv/__init__.py) gives
//! them their defaults, docstrings and numpy shapes.

use std::path::{Path, PathBuf};

use bauv::analysis::DesignSpec;
use bauv::control::inverse::InverseController;
use bauv::control::kalman::{EstimatorForm, Measurement, NoiseModel};
use bauv::control::lqr::LqrWeights;
use bauv::control::reference::CommandGenerator;
use bauv::feedback::FeedbackSpec;
use bauv::report::ReportError;
use bauv::robust::Realism;
use bauv::sim::Samples;
use bauv::sim::output::{FiniteCheck, Layout, Point, PointSink};
use bauv::sim::step::StepSpec;
use bauv::store::StoreError;
use bauv::sweep::{Grid, SweepSettings};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

// ---------------------------------------------------------------------------------------------
// Errors: the command line's messages, as ValueError (its exit status 2) or RuntimeError (1).

/// Why a call did not complete.
enum Fail {
    /// Invalid input (the command line exits with 2): `ValueError`.
    Invalid(String),
    /// A computation without an answer, or a file that could not be written (exit 1):
    /// `RuntimeError`.
    Failed(String),
}

type Out<T> = Result<T, Fail>;

impl From<Fail> for PyErr {
    fn from(f: Fail) -> PyErr {
        match f {
            Fail::Invalid(m) => PyValueError::new_err(bauv::error::printable(&m)),
            Fail::Failed(m) => PyRuntimeError::new_err(bauv::error::printable(&m)),
        }
    }
}

impl From<bauv::Error> for Fail {
    fn from(e: bauv::Error) -> Self {
        match e {
            // A valid request without an answer: RuntimeError, as the command line's exit 1.
            bauv::Error::NoSolution { .. } | bauv::Error::Output { .. } => {
                Fail::Failed(e.to_string())
            }
            e => Fail::Invalid(e.to_string()),
        }
    }
}

fn failed(e: impl std::fmt::Display) -> Fail {
    Fail::Failed(e.to_string())
}

/// A library error about a field, named as the command-line option `option`.
fn option(option: &str, e: bauv::Error) -> Fail {
    let (value, reason) = (e.value().to_owned(), e.reason().to_owned());
    bad(option, &value, &reason)
}

/// The message of an option with a value it cannot take.
fn bad(option: &str, value: &str, reason: &str) -> Fail {
    Fail::Invalid(format!("invalid value {value} for `--{option}`: {reason}"))
}

/// A library error about a design point, named as the option that set it.
fn design_error(e: bauv::Error) -> Fail {
    let field = e.field().to_owned();
    let field = field.as_str();
    let name = match field {
        "freq" => "freq",
        "d_cg" => "dcg",
        "n_s" => "ns",
        "mu" | "weights.mu" => "mu",
        f if f.starts_with('q') || f.starts_with("weights.q") => "q",
        f if f.starts_with("tracking") => "tracking",
        _ => return e.into(),
    };
    option(name, e)
}

/// The command-line option of a field of a [`FeedbackSpec`].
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

fn feedback_error(e: bauv::Error) -> Fail {
    let field = e.field().to_owned();
    let field = field.as_str();
    let f = field.strip_prefix("feedback.").unwrap_or(field);
    let name = feedback_option(f.strip_prefix("noise.").unwrap_or(f));
    option(name, e)
}

/// The command-line option of a field of a [`Realism`].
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
        _ => return None,
    })
}

fn realism_error(e: bauv::Error) -> Fail {
    let field = e.field().to_owned();
    let field = field.as_str();
    match realism_option(field) {
        Some(name) => option(name, e),
        None => e.into(),
    }
}

fn store_error(e: StoreError) -> Fail {
    match e {
        StoreError::NotAReport { .. }
        | StoreError::Input { .. }
        | StoreError::ForeignFile { .. }
        | StoreError::NotAFolder { .. } => Fail::Invalid(e.to_string()),
        other => failed(other),
    }
}

fn report_error(e: ReportError) -> Fail {
    match e {
        ReportError::Store(s) => store_error(s),
        ReportError::FileName { .. } | ReportError::Undrawable(_) => Fail::Invalid(e.to_string()),
        other => failed(other),
    }
}

/// n_s as the command line takes it: a whole number from 1 to 2³² − 1.
fn whole(name: &str, n: i64) -> Out<u32> {
    u32::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| {
        bad(
            name,
            &format!("'{n}'"),
            &format!("'{n}' must be a whole number from 1 to 4294967295"),
        )
    })
}

fn whole_usize(name: &str, n: i64) -> Out<usize> {
    whole(name, n).map(|v| v as usize)
}

// ---------------------------------------------------------------------------------------------
// Values to Python.

/// A JSON value as Python objects: objects are dicts, arrays lists, numbers int or float,
/// null None.
fn to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any().unbind()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any().unbind()
            } else {
                n.as_f64()
                    .unwrap_or(f64::NAN)
                    .into_pyobject(py)?
                    .into_any()
                    .unbind()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any().unbind(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(to_py(py, x)?)?;
            }
            list.into_any().unbind()
        }
        Value::Object(o) => {
            let dict = PyDict::new(py);
            for (k, x) in o {
                dict.set_item(k, to_py(py, x)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

fn json<T: serde::Serialize>(v: &T) -> Out<serde_json::Value> {
    serde_json::to_value(v).map_err(failed)
}

// ---------------------------------------------------------------------------------------------
// Requests from Python arguments.

/// The design-point options shared by the commands (`--freq --dcg --ns --q --mu
/// --tracking`).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct DesignArgs {
    freq: f64,
    dcg: f64,
    ns: i64,
    q: [f64; 4],
    mu: f64,
    tracking: Option<Vec<f64>>,
}

impl DesignArgs {
    fn spec(&self) -> Out<DesignSpec> {
        Ok(DesignSpec {
            freq: self.freq,
            d_cg: self.dcg,
            n_s: whole("ns", self.ns)?,
            weights: LqrWeights {
                q: self.q,
                mu: self.mu,
            },
            tracking: self.tracking.clone().unwrap_or_default(),
            ..DesignSpec::default()
        })
    }
}

/// The estimator options (`--measure --estimator --sensor-noise-deg
/// --sensor-quantization-deg --gyro-noise-degps --process-noise --ltr`).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct EstimatorArgs {
    measure: Option<String>,
    estimator: Option<String>,
    sensor_noise_deg: Option<f64>,
    sensor_quantization_deg: Option<f64>,
    gyro_noise_degps: Option<f64>,
    process_noise: Option<Vec<f64>>,
    ltr: Option<Vec<f64>>,
}

fn comma_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl EstimatorArgs {
    /// The output-feedback spec, `None` for full measurement; estimator options without an
    /// estimator are refused (as `bauv` refuses them).
    fn spec_on(&self, base: NoiseModel) -> Out<Option<FeedbackSpec>> {
        let quoted =
            |option: &str, value: &str, reason: &str| bad(option, &format!("'{value}'"), reason);
        let measurement = match &self.measure {
            None => Measurement::Full,
            Some(text) => Measurement::parse(text)
                .ok_or_else(|| quoted("measure", text, "expected psi, psi,r or full"))?,
        };
        let form = match &self.estimator {
            None => EstimatorForm::Current,
            Some(text) => EstimatorForm::parse(text)
                .ok_or_else(|| quoted("estimator", text, "expected predictor or current"))?,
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
                self.process_noise.as_deref().map(comma_list),
            ),
            ("ltr", self.ltr.as_deref().map(comma_list)),
        ]
        .into_iter()
        .filter_map(|(o, v)| v.map(|v| (o, v)))
        .collect();
        if measurement == Measurement::Full {
            if let Some((name, value)) = given.first() {
                return Err(quoted(
                    name,
                    value,
                    "an estimator option needs --measure psi or psi,r",
                ));
            }
            return Ok(None);
        }
        if measurement == Measurement::Psi
            && let Some(v) = self.gyro_noise_degps
        {
            return Err(quoted(
                "gyro-noise-degps",
                &v.to_string(),
                "the gyro is measured only with --measure psi,r",
            ));
        }
        let mut fb = FeedbackSpec {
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
            let [y, n]: [f64; 2] = p.clone().try_into().map_err(|v: Vec<f64>| {
                quoted(
                    "process-noise",
                    &comma_list(&v),
                    &format!(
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
            fb.ltr = q.clone();
        }
        Ok(Some(fb))
    }
}

/// The realism options of `simulate` and `robust` (the sampled law's limits, noise and
/// delay; the fin servo lag and the constant current).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct RealismArgs {
    max_bias_deg: Option<f64>,
    rate_limit_deg: Option<f64>,
    anti_windup: bool,
    noise_deg: f64,
    quantization_deg: f64,
    rate_noise_degps: f64,
    delay: bool,
    servo_tau: Option<f64>,
    current_y: f64,
    current_n: f64,
}

impl RealismArgs {
    fn realism(&self) -> Out<Realism> {
        // The command line refuses a non-positive limit or lag before the library sees it.
        for (name, v) in [
            ("max-bias-deg", self.max_bias_deg),
            ("rate-limit-deg", self.rate_limit_deg),
            ("servo-tau", self.servo_tau),
        ] {
            if let Some(v) = v
                && !(v > 0.0 && v.is_finite())
            {
                return Err(bad(
                    name,
                    &format!("'{v}'"),
                    &format!("'{v}' must be positive"),
                ));
            }
        }
        Ok(Realism {
            max_bias_deg: self.max_bias_deg,
            rate_limit_deg: self.rate_limit_deg,
            anti_windup: self.anti_windup,
            noise_deg: self.noise_deg,
            quantization_deg: self.quantization_deg,
            delay: self.delay,
            servo_tau_s: self.servo_tau,
            disturbance: bauv::sim::effects::Disturbance {
                current_y: self.current_y,
                current_n: self.current_n,
                ..Default::default()
            },
            gyro_noise_degps: self.rate_noise_degps,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// analyze

/// The `bauv analyze --json` object as a JSON value: the library's own
/// ([`bauv::analysis::json`]), so the two cannot drift.
fn analyze_value(spec: &DesignSpec, feedback: Option<&FeedbackSpec>) -> Out<serde_json::Value> {
    if let Some(fb) = feedback {
        fb.validate().map_err(feedback_error)?;
    }
    let point = spec.analyze().map_err(design_error)?;
    let block = match feedback {
        Some(fb) => bauv::feedback::summary(spec, &point, fb)?,
        None => None,
    };
    let summary = bauv::analysis::json::summary(spec, &point).map_err(design_error)?;
    json(&bauv::analysis::json::AnalyzeJson::new(
        &summary,
        block.as_ref(),
    ))
}

/// One design point, as `bauv analyze --json` (a dict of lists; the package makes the
/// matrices numpy arrays).
#[pyfunction]
fn analyze(py: Python<'_>, design: DesignArgs, estimator: EstimatorArgs) -> PyResult<Py<PyAny>> {
    let spec = design.spec()?;
    let feedback = estimator.spec_on(NoiseModel::default())?;
    let value = py.detach(|| analyze_value(&spec, feedback.as_ref()))?;
    to_py(py, &value)
}

// ---------------------------------------------------------------------------------------------
// simulate

/// Most output points `simulate` returns (as `bauv simulate`).
const MAX_SIMULATE_POINTS: f64 = 2e7;

/// The columns of `bauv simulate`'s CSV, at full precision.
#[derive(Default)]
struct Columns {
    t_s: Vec<f64>,
    psi_deg: Vec<f64>,
    beta_deg: Vec<f64>,
    f_y_n: Vec<f64>,
    m_z_nm: Vec<f64>,
    v_mps: Vec<f64>,
    r_degps: Vec<f64>,
    y_a_deg: Option<Vec<f64>>,
    y_r_deg: Option<Vec<f64>>,
    beta_cmd_deg: Option<Vec<f64>>,
    y_d_n: Option<Vec<f64>>,
    n_d_nm: Option<Vec<f64>>,
    v_hat_mps: Option<Vec<f64>>,
    r_hat_degps: Option<Vec<f64>>,
    psi_hat_deg: Option<Vec<f64>>,
    period: f64,
}

impl PointSink for Columns {
    fn start(&mut self, layout: &Layout) {
        let n = layout.points;
        let with = |on: bool| on.then(|| Vec::with_capacity(n));
        self.period = layout.period;
        for v in [
            &mut self.t_s,
            &mut self.psi_deg,
            &mut self.beta_deg,
            &mut self.f_y_n,
            &mut self.m_z_nm,
            &mut self.v_mps,
            &mut self.r_degps,
        ] {
            v.reserve(n);
        }
        self.y_a_deg = with(layout.tracking);
        self.y_r_deg = with(layout.tracking);
        self.beta_cmd_deg = with(layout.lag);
        self.y_d_n = with(layout.disturbed);
        self.n_d_nm = with(layout.disturbed);
    }

    fn point(&mut self, p: &Point, _samples: &Samples) {
        self.t_s.push(p.t);
        self.psi_deg.push(p.x[2].to_degrees());
        self.beta_deg.push(p.beta.to_degrees());
        self.f_y_n.push(p.f_y);
        self.m_z_nm.push(p.m_z);
        self.v_mps.push(p.x[0]);
        self.r_degps.push(p.x[1].to_degrees());
        let push = |col: &mut Option<Vec<f64>>, v: Option<f64>| {
            if let Some(c) = col {
                c.push(v.unwrap_or(f64::NAN));
            }
        };
        push(&mut self.y_a_deg, p.y_a.map(f64::to_degrees));
        push(&mut self.y_r_deg, p.y_r.map(f64::to_degrees));
        push(&mut self.beta_cmd_deg, p.beta_command.map(f64::to_degrees));
        push(&mut self.y_d_n, p.disturbance.map(|d| d.0));
        push(&mut self.n_d_nm, p.disturbance.map(|d| d.1));
    }
}

impl Columns {
    /// The estimate columns: the estimate of each sample held until the next sample, as
    /// the bias is (the CSV's `v_hat_mps`, `r_hat_degps`, `psi_hat_deg`).
    fn add_estimates(&mut self, samples: &Samples) {
        let Some(e) = &samples.estimate else {
            return;
        };
        let near = 1e-9 * self.period;
        let (mut v, mut r, mut psi) = (Vec::new(), Vec::new(), Vec::new());
        let mut k = 0;
        for &t in &self.t_s {
            while k + 1 < samples.t.len() && samples.t[k + 1] <= t + near {
                k += 1;
            }
            match (e.v.get(k), e.r.get(k), e.psi.get(k)) {
                (Some(a), Some(b), Some(c)) => {
                    v.push(*a);
                    r.push(b.to_degrees());
                    psi.push(c.to_degrees());
                }
                _ => {
                    v.push(f64::NAN);
                    r.push(f64::NAN);
                    psi.push(f64::NAN);
                }
            }
        }
        self.v_hat_mps = Some(v);
        self.r_hat_degps = Some(r);
        self.psi_hat_deg = Some(psi);
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        let columns = [
            ("t_s", Some(self.t_s)),
            ("psi_deg", Some(self.psi_deg)),
            ("beta_deg", Some(self.beta_deg)),
            ("f_y_n", Some(self.f_y_n)),
            ("m_z_nm", Some(self.m_z_nm)),
            ("v_mps", Some(self.v_mps)),
            ("r_degps", Some(self.r_degps)),
            ("y_a_deg", self.y_a_deg),
            ("y_r_deg", self.y_r_deg),
            ("beta_cmd_deg", self.beta_cmd_deg),
            ("y_d_n", self.y_d_n),
            ("n_d_nm", self.n_d_nm),
            ("v_hat_mps", self.v_hat_mps),
            ("r_hat_degps", self.r_hat_degps),
            ("psi_hat_deg", self.psi_hat_deg),
        ];
        for (name, col) in columns {
            if let Some(c) = col {
                d.set_item(name, PyArray1::from_vec(py, c))?;
            }
        }
        Ok(d)
    }
}

/// The controller of `simulate`.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct SimulateArgs {
    controller: String,
    duration: f64,
    setpoint_deg: f64,
    amplitude_deg: f64,
    omega_r: f64,
    points_per_period: i64,
    noise_seed: u64,
}

fn run_simulation(
    spec: &DesignSpec,
    args: &SimulateArgs,
    points_per_period: usize,
    realism: &Realism,
    feedback: Option<&FeedbackSpec>,
) -> Out<Columns> {
    let optimal = match args.controller.as_str() {
        "optimal" => true,
        "inverse" => false,
        other => {
            return Err(bad(
                "controller",
                &format!("'{other}'"),
                "expected optimal or inverse",
            ));
        }
    };
    let duration = args.duration;
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(bad(
            "duration",
            &format!("'{duration}'"),
            &format!("'{duration}' must be positive"),
        ));
    }
    let points = duration * spec.freq * points_per_period as f64;
    if points.is_nan() || points > MAX_SIMULATE_POINTS {
        let count = if points.is_finite() {
            format!("{points:.3e}")
        } else {
            "more than 1e308".into()
        };
        return Err(bad(
            "duration",
            &bauv::error::format_value(duration),
            &format!(
                "duration × freq × points-per-period is {count} output points, over the limit of {MAX_SIMULATE_POINTS:.0e}"
            ),
        ));
    }
    spec.operating_point().validate().map_err(design_error)?;
    bauv::sizing::step(spec.freq, spec.n_s, duration, points_per_period).map_err(|e| {
        let field = e.field().to_owned();
        let field = field.as_str();
        option(if field == "n_s" { "ns" } else { "duration" }, e)
    })?;
    let point = spec.analyze().map_err(design_error)?;
    realism.validate().map_err(realism_error)?;
    if !optimal && let Some((name, value)) = realism.sampled_option() {
        return Err(bad(
            name,
            &value,
            "applies to the optimal controller; the inverse controller takes the plant effects (--servo-tau and the disturbances) only",
        ));
    }
    if let Some(fb) = feedback {
        if !optimal {
            return Err(bad(
                "measure",
                fb.measurement.name(),
                "output feedback applies to the optimal controller",
            ));
        }
        fb.validate_for("a simulation").map_err(feedback_error)?;
        if fb.measurement != Measurement::PsiR && realism.gyro_noise_degps > 0.0 {
            return Err(bad(
                "rate-noise-degps",
                &bauv::error::format_value(realism.gyro_noise_degps),
                "the gyro is read only with --measure psi,r",
            ));
        }
        fb.validate().map_err(feedback_error)?;
    } else if realism.gyro_noise_degps > 0.0 {
        return Err(bad(
            "rate-noise-degps",
            &bauv::error::format_value(realism.gyro_noise_degps),
            "the gyro is read only by an estimator: add --measure psi,r",
        ));
    }
    let plant = realism
        .plant(
            &spec.plant()?,
            &spec.fins,
            spec.operating_point(),
            points_per_period,
            args.noise_seed,
        )
        .map_err(realism_error)?;
    let mut law: Box<dyn bauv::sim::Controller> = if optimal {
        let design = point
            .lqr
            .as_ref()
            .map_err(|e| Fail::Failed(format!("optimal controller: {e}")))?;
        let step = StepSpec {
            setpoint_deg: args.setpoint_deg,
            horizon: duration,
            points_per_period,
            ..StepSpec::default()
        };
        let mut ctrl = bauv::robust::RealisticLqr::new(
            design.gain,
            step.setpoint(),
            realism.clone(),
            args.noise_seed,
        );
        if let Some(fb) = feedback {
            let lqg = bauv::feedback::design(spec, &point, fb)?
                .map_err(|e| Fail::Failed(format!("output feedback: {e}")))?;
            ctrl = ctrl.with_estimator(&lqg.kalman, &point.model);
        }
        Box::new(ctrl)
    } else {
        let design = point
            .inverse
            .as_ref()
            .map_err(|e| Fail::Failed(format!("inverse controller: {e}")))?;
        let generator = CommandGenerator {
            amplitude: args.amplitude_deg.to_radians(),
            omega_r: args.omega_r,
            ..CommandGenerator::default()
        };
        let samples = (duration / point.model.period).ceil() as usize + 1;
        Box::new(InverseController::with_generator(
            &point.model,
            design,
            &generator,
            samples,
        ))
    };
    let mut columns = Columns::default();
    let mut finite = FiniteCheck::default();
    let (_, samples) = plant
        .simulate_into(
            law.as_mut(),
            duration,
            nalgebra::Vector3::zeros(),
            &mut (&mut columns, &mut finite),
        )
        .map_err(Fail::from)?;
    if let Some(t) = finite.first_bad {
        return Err(Fail::Failed(format!(
            "the simulated loop leaves double range at t = {t:.3} s (it diverges); shorten --duration or change the design"
        )));
    }
    columns.add_estimates(&samples);
    Ok(columns)
}

/// The closed loop on the continuous plant, as the columns of `bauv simulate`'s CSV.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    design: DesignArgs,
    args: SimulateArgs,
    realism: RealismArgs,
    estimator: EstimatorArgs,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = design.spec()?;
    let points_per_period = whole_usize("points-per-period", args.points_per_period)?;
    let realism = realism.realism()?;
    let feedback = estimator.spec_on(NoiseModel::from_realism(&realism))?;
    let columns =
        py.detach(|| run_simulation(&spec, &args, points_per_period, &realism, feedback.as_ref()))?;
    columns.into_dict(py)
}

// ---------------------------------------------------------------------------------------------
// sweep

/// A grid axis: the command line's text (`start:stop:count` or a list) or numbers.
#[derive(FromPyObject)]
enum Axis {
    Text(String),
    Values(Vec<f64>),
}

fn axis(name: &str, a: &Axis) -> Out<Vec<f64>> {
    let (v, text) = match a {
        Axis::Text(text) => (
            bauv::sweep::parse_values(name, text).map_err(|e| {
                let reason = e.reason().to_owned();
                bad(name, &format!("'{text}'"), &reason)
            })?,
            text.clone(),
        ),
        Axis::Values(v) => (v.clone(), comma_list(v)),
    };
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            name,
            &format!("'{text}'"),
            "the range overflows: its values are not finite numbers",
        ));
    }
    if name == "freq"
        && let Some(f) = v.iter().find(|f| **f <= 0.0)
    {
        return Err(bad(
            name,
            &format!("'{text}'"),
            &format!("{f} is not positive"),
        ));
    }
    Ok(v)
}

/// n_s of a sweep: `1,2,4,8` or whole numbers.
#[derive(FromPyObject)]
enum NsAxis {
    Text(String),
    Values(Vec<i64>),
}

fn ns_axis(a: &NsAxis) -> Out<Vec<u32>> {
    let (items, text): (Vec<String>, String) = match a {
        NsAxis::Text(t) => (t.split(',').map(str::to_string).collect(), t.clone()),
        NsAxis::Values(v) => {
            let items: Vec<String> = v.iter().map(i64::to_string).collect();
            let text = items.join(",");
            (items, text)
        }
    };
    items
        .iter()
        .map(|s| match s.trim().parse::<u32>() {
            Ok(v) if v >= 1 => Ok(v),
            _ => Err(bad(
                "ns",
                &format!("'{text}'"),
                &format!("'{s}' must be a whole number from 1 to 4294967295"),
            )),
        })
        .collect()
}

/// What every point of a sweep is evaluated with.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct SweepArgs {
    freq: Axis,
    dcg: Axis,
    ns: NsAxis,
    q: [f64; 4],
    mu: f64,
    setpoint_deg: f64,
    duration: f64,
    points_per_period: i64,
}

/// Most points one sweep evaluates (as `bauv sweep`).
const MAX_SWEEP_POINTS: usize = 50_000_000;

fn sweep_rows(grid: &Grid, settings: &SweepSettings) -> Out<Vec<String>> {
    grid.validate()?;
    settings.weights.validate().map_err(|e| option("q", e))?;
    settings.step.validate("").map_err(|e| {
        let field = e.field().to_owned();
        let field = field.as_str();
        let o = match field {
            "horizon" => "duration",
            "setpoint_deg" => "setpoint-deg",
            other => other,
        }
        .replace('_', "-");
        option(&o, e)
    })?;
    settings.validate_feedback().map_err(feedback_error)?;
    let step = &settings.step;
    let fmax = grid.freq.iter().copied().fold(0.0, f64::max);
    for &n in &grid.n_s {
        bauv::sizing::step(fmax, n, step.horizon, step.points_per_period).map_err(|e| {
            let field = e.field().to_owned();
            let field = field.as_str();
            option(if field == "n_s" { "ns" } else { "duration" }, e)
        })?;
    }
    if grid.len() > MAX_SWEEP_POINTS {
        return Err(bad(
            "dcg",
            &format!("a grid of {} points", grid.len()),
            &format!("a sweep holds at most {MAX_SWEEP_POINTS} points (freq × dcg × ns)"),
        ));
    }
    let mut rows = Vec::with_capacity(grid.len());
    bauv::sweep::run_slice(
        grid,
        settings,
        0..grid.len(),
        |r| bauv::sweep::csv_row(&r),
        |row| {
            rows.push(row);
            Ok(())
        },
        |_| {},
    )
    .map_err(Fail::from)?;
    Ok(rows)
}

/// How a column of the sweep's CSV is typed.
fn column_kind(name: &str) -> &'static str {
    match name {
        "status" | "offending_zero" | "reason" | "of_status" => "text",
        "nonminimum_phase" => "bool",
        "n_s" => "int",
        _ => "float",
    }
}

/// The design-space sweep, as the columns of `bauv sweep`'s CSV: float columns as float64
/// arrays (NaN where a value does not exist), `n_s` as int64, the text and boolean columns
/// as lists (None where missing).
#[pyfunction]
fn sweep<'py>(
    py: Python<'py>,
    args: SweepArgs,
    estimator: EstimatorArgs,
) -> PyResult<Bound<'py, PyDict>> {
    let grid = Grid {
        freq: axis("freq", &args.freq)?,
        d_cg: axis("dcg", &args.dcg)?,
        n_s: ns_axis(&args.ns)?,
    };
    let settings = SweepSettings {
        weights: LqrWeights {
            q: args.q,
            mu: args.mu,
        },
        step: StepSpec {
            setpoint_deg: args.setpoint_deg,
            horizon: args.duration,
            points_per_period: whole_usize("points-per-period", args.points_per_period)?,
            ..Default::default()
        },
        feedback: estimator.spec_on(NoiseModel::default())?,
        ..SweepSettings::default()
    };
    let header = bauv::sweep::csv_header(&settings);
    let names: Vec<&str> = header.split(',').collect();
    let rows = py.detach(|| sweep_rows(&grid, &settings))?;
    let mut cells: Vec<Vec<&str>> = vec![Vec::with_capacity(rows.len()); names.len()];
    for row in &rows {
        // The reason is the last cell, quoted, and may hold commas.
        for (i, cell) in row.splitn(names.len(), ',').enumerate() {
            cells[i].push(cell);
        }
        for c in cells.iter_mut().skip(row.splitn(names.len(), ',').count()) {
            c.push("");
        }
    }
    let d = PyDict::new(py);
    for (name, col) in names.iter().zip(&cells) {
        match column_kind(name) {
            "float" => {
                let v: Vec<f64> = col
                    .iter()
                    .map(|c| c.parse::<f64>().unwrap_or(f64::NAN))
                    .collect();
                d.set_item(*name, PyArray1::from_vec(py, v))?;
            }
            "int" => {
                let v: Vec<i64> = col.iter().map(|c| c.parse::<i64>().unwrap_or(0)).collect();
                d.set_item(*name, PyArray1::from_vec(py, v))?;
            }
            "bool" => {
                let v: Vec<Option<bool>> = col
                    .iter()
                    .map(|c| match *c {
                        "true" => Some(true),
                        "false" => Some(false),
                        _ => None,
                    })
                    .collect();
                d.set_item(*name, v)?;
            }
            _ => {
                let v: Vec<Option<String>> = col
                    .iter()
                    .map(|c| {
                        let c = c.trim_matches('"');
                        (!c.is_empty()).then(|| c.to_string())
                    })
                    .collect();
                d.set_item(*name, v)?;
            }
        }
    }
    Ok(d)
}

// ---------------------------------------------------------------------------------------------
// robust

/// The command-line option of a field of a Monte Carlo request.
fn robust_option(field: &str) -> Option<&'static str> {
    use bauv::robust::{Param, montecarlo::Figure};
    Some(match field {
        "samples" => "samples",
        "seed" => "seed",
        "freq" => "freq",
        "d_cg" => "dcg",
        "n_s" => "ns",
        "mu" => "mu",
        "duration" | "horizon" => "duration",
        "points_per_period" => "points-per-period",
        "setpoint_deg" => "setpoint-deg",
        f if realism_option(f).is_some() => return realism_option(f),
        f if f.starts_with("q[") => "q",
        f if Figure::parse(f).is_some() => "spec",
        f if Param::parse(f).is_some() || f == "uncertainty" => "uniform/--normal",
        _ => return None,
    })
}

fn robust_error(e: bauv::Error) -> Fail {
    if matches!(e, bauv::Error::NoSolution { .. }) {
        return Fail::Failed(e.to_string());
    }
    let field = e.field().to_owned();
    let field = field.as_str();
    if field.starts_with("feedback.") {
        return feedback_error(e);
    }
    match robust_option(field) {
        Some(name) => option(name, e),
        None => e.into(),
    }
}

/// The Monte Carlo options of `robust`.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct RobustArgs {
    uniform: Option<String>,
    normal: Option<String>,
    samples: i64,
    seed: u64,
    spec: Option<String>,
    setpoint_deg: f64,
    duration: f64,
    points_per_period: i64,
}

fn robust_request(
    design: &DesignArgs,
    args: &RobustArgs,
    realism: &RealismArgs,
    estimator: &EstimatorArgs,
) -> Out<bauv::robust::RobustRequest> {
    use bauv::robust::montecarlo::{Figure, Spec};
    use bauv::robust::{Distribution, Uncertainty};
    let quoted = |name: &str, value: &str, reason: &str| bad(name, &format!("'{value}'"), reason);
    let mut uncertainty = Uncertainty::none();
    for (name, dist, text) in [
        ("uniform", Distribution::Uniform, &args.uniform),
        ("normal", Distribution::Normal, &args.normal),
    ] {
        if let Some(text) = text {
            uncertainty.push_list(dist, text).map_err(|e| {
                let (field, reason) = (e.field().to_owned(), e.reason().to_owned());
                quoted(name, text, &format!("{field}: {reason}"))
            })?;
        }
    }
    let mut specs = Vec::new();
    for item in args.spec.iter().flat_map(|s| s.split(',')) {
        let (name, bound) = item
            .split_once('=')
            .ok_or_else(|| quoted("spec", item, "expected FIGURE=BOUND, e.g. settling_s=6"))?;
        let figure = Figure::parse(name.trim()).ok_or_else(|| {
            quoted(
                "spec",
                item,
                &format!(
                    "unknown figure; one of {}",
                    Figure::ALL.map(Figure::name).join(", ")
                ),
            )
        })?;
        let bound: f64 = bound
            .trim()
            .parse()
            .ok()
            .filter(|b: &f64| b.is_finite())
            .ok_or_else(|| quoted("spec", item, &format!("'{bound}' is not a finite number")))?;
        specs.push(Spec { figure, bound });
    }
    let realism = realism.realism()?;
    Ok(bauv::robust::RobustRequest {
        design: design.spec()?,
        uncertainty,
        samples: usize::try_from(args.samples).map_err(|_| {
            bad(
                "samples",
                &args.samples.to_string(),
                "must be a whole number",
            )
        })?,
        seed: args.seed,
        step: bauv::sim::step::StepSpec {
            setpoint_deg: args.setpoint_deg,
            horizon: args.duration,
            points_per_period: whole_usize("points-per-period", args.points_per_period)?,
            ..Default::default()
        },
        feedback: estimator.spec_on(NoiseModel::from_realism(&realism))?,
        realism,
        specs,
        ..Default::default()
    })
}

/// The Monte Carlo robustness of one design point, as `bauv robust --json`.
#[pyfunction]
fn robust(
    py: Python<'_>,
    design: DesignArgs,
    args: RobustArgs,
    realism: RealismArgs,
    estimator: EstimatorArgs,
) -> PyResult<Py<PyAny>> {
    let req = robust_request(&design, &args, &realism, &estimator)?;
    let value = py.detach(|| -> Out<serde_json::Value> {
        req.validate().map_err(robust_error)?;
        let s = bauv::robust::run(&req).map_err(robust_error)?;
        json(&bauv::store::Versioned::new(
            bauv::robust::montecarlo::ROBUST_FORMAT_VERSION,
            &s,
        ))
    })?;
    to_py(py, &value)
}

// ---------------------------------------------------------------------------------------------
// tune

/// The options of `tune` (the nominal tuning).
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
struct TuneArgs {
    freq: f64,
    dcg: f64,
    ns: i64,
    max_bias_deg: Option<f64>,
    settle_s: Option<f64>,
    max_undershoot_deg: Option<f64>,
    pole_radius: Option<f64>,
    min_phase_margin_deg: Option<f64>,
    min_disk_margin: Option<f64>,
    step_deg: f64,
    duration: Option<f64>,
    points_per_period: Option<i64>,
    family: String,
}

/// The error of a horizon over `limit` points, naming the option that was given (as
/// `bauv tune`).
fn horizon_error(
    freq: f64,
    duration: f64,
    points_per_period: usize,
    defaulted: (bool, bool),
    limit: f64,
    what: &str,
) -> Fail {
    let points = duration * freq * points_per_period as f64;
    let count = if points.is_finite() {
        format!("{points:.3e}")
    } else {
        "more than 1e308".into()
    };
    let fmt = bauv::error::format_value;
    let default = |d: bool| if d { " (the default)" } else { "" };
    let (name, value) = if !defaulted.0 {
        ("duration", fmt(duration))
    } else if !defaulted.1 {
        ("points-per-period", points_per_period.to_string())
    } else {
        ("freq", fmt(freq))
    };
    bad(
        name,
        &value,
        &format!(
            "--duration {} s{} × --freq {} Hz × --points-per-period {}{} is {count} {what}, over the limit of {limit:.0e} (lower --freq, shorten --duration or lower --points-per-period)",
            fmt(duration),
            default(defaulted.0),
            fmt(freq),
            points_per_period,
            default(defaulted.1),
        ),
    )
}

fn run_tune(args: &TuneArgs, feedback: Option<&FeedbackSpec>) -> Out<serde_json::Value> {
    use bauv::tune::{Family, TuneSettings, TuneSpecs};
    let tune_option = |e: bauv::Error| {
        let field = e.field().to_owned();
        let field = field.as_str();
        if field == "specs" {
            return bad(
                "settle-s",
                "none",
                "give at least one spec: --settle-s, --max-bias-deg, --max-undershoot-deg, --pole-radius, --min-phase-margin-deg or --min-disk-margin",
            );
        }
        let name = field.replace('_', "-");
        option(&name, e)
    };
    let n_s = whole("ns", args.ns)?;
    let defaults = TuneSettings::default();
    let points_per_period = match args.points_per_period {
        Some(n) => whole_usize("points-per-period", n)?,
        None => defaults.points_per_period,
    };
    let family = match args.family.as_str() {
        "diagonal" => Family::Diagonal,
        "full" => Family::Full,
        other => {
            return Err(bad(
                "family",
                &format!("'{other}'"),
                "expected diagonal or full",
            ));
        }
    };
    let specs = TuneSpecs {
        step_deg: args.step_deg,
        settle_s: args.settle_s,
        max_bias_deg: args.max_bias_deg,
        max_undershoot_deg: args.max_undershoot_deg,
        pole_radius: args.pole_radius,
        min_phase_margin_deg: args.min_phase_margin_deg,
        min_disk_margin: args.min_disk_margin,
        ..TuneSpecs::default()
    };
    let settings = TuneSettings {
        duration: args.duration.unwrap_or(defaults.duration),
        points_per_period,
        family,
        ..defaults
    };
    bauv::discretize::OperatingPoint::new(args.freq, n_s, args.dcg).map_err(design_error)?;
    specs.validate("").map_err(tune_option)?;
    settings.validate("").map_err(tune_option)?;
    bauv::sizing::tune(
        args.freq,
        n_s,
        settings.duration,
        settings.points_per_period,
    )
    .map_err(|e| {
        let field = e.field().to_owned();
        let field = field.as_str();
        if field == "n_s" {
            return option("ns", e);
        }
        horizon_error(
            args.freq,
            settings.duration,
            settings.points_per_period,
            (args.duration.is_none(), args.points_per_period.is_none()),
            bauv::sizing::MAX_TUNE_POINTS,
            "intersample points judged",
        )
    })?;
    let point = DesignSpec {
        freq: args.freq,
        d_cg: args.dcg,
        n_s,
        weights: LqrWeights::default(),
        ..DesignSpec::default()
    };
    if let Some(fb) = feedback {
        fb.validate_for("a tuning").map_err(feedback_error)?;
    }
    let outcome = bauv::tune::tune_with(&point, &specs, &settings, feedback).map_err(|e| {
        let field = e.field().to_owned();
        let field = field.as_str();
        if field.starts_with("feedback.") {
            feedback_error(e)
        } else {
            e.into()
        }
    })?;
    let mut value = json(&bauv::store::Versioned::new(
        bauv::tune::TUNE_FORMAT_VERSION,
        &outcome,
    ))?;
    if outcome.status != bauv::tune::TuneStatus::Met
        && let serde_json::Value::Object(o) = &mut value
    {
        o.insert("diagnosis".into(), outcome.diagnosis().into());
    }
    Ok(value)
}

/// LQR weights that meet step-response specs, as `bauv tune --json` (with `diagnosis`, the
/// command line's error message, when a spec is not met).
#[pyfunction]
fn tune(py: Python<'_>, args: TuneArgs, estimator: EstimatorArgs) -> PyResult<Py<PyAny>> {
    let feedback = estimator.spec_on(NoiseModel::default())?;
    let value = py.detach(|| run_tune(&args, feedback.as_ref()))?;
    to_py(py, &value)
}

// ---------------------------------------------------------------------------------------------
// studies and reports

/// The results of a study file (`bauv.run_study`): every number its report shows.
#[pyclass(module = "bauv", name = "Results", frozen)]
struct PyResults {
    inner: bauv::Results,
    study: PathBuf,
}

#[pymethods]
impl PyResults {
    /// The study's name (the report folder's default name under reports/).
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The study file the results were computed from.
    #[getter]
    fn study(&self) -> String {
        self.study.display().to_string()
    }

    /// The results as a dict (the shape of the report's results.json, before rounding).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &json(&self.inner)?)
    }

    fn __repr__(&self) -> String {
        format!(
            "<bauv.Results of study {:?} from {}>",
            self.inner.name(),
            self.study.display()
        )
    }
}

/// Runs a study file: the results its report shows.
#[pyfunction]
fn run_study(py: Python<'_>, path: PathBuf) -> PyResult<PyResults> {
    let inner = py.detach(|| -> Out<bauv::Results> {
        let study = bauv::Study::load(&path).map_err(|e| Fail::Invalid(e.to_string()))?;
        bauv::run_study(&study).map_err(|e| Fail::Failed(format!("{}: {e}", path.display())))
    })?;
    Ok(PyResults { inner, study: path })
}

/// Writes the report of `results` into the folder `out` (replacing an earlier report
/// there, never a folder bauv did not write); the path of its index.html and the number of
/// figures.
#[pyfunction]
fn write_report(
    py: Python<'_>,
    results: PyRef<'_, PyResults>,
    out: PathBuf,
) -> PyResult<(PathBuf, usize)> {
    let r = &results.inner;
    let study = results.study.clone();
    let written = py.detach(|| -> Out<(PathBuf, usize)> {
        bauv::store::may_replace(&out).map_err(store_error)?;
        if bauv::store::inside(&study, &out) {
            return Err(Fail::Invalid(format!(
                "the report folder {} would overwrite or remove the input study file {}; write elsewhere",
                out.display(),
                study.display()
            )));
        }
        let w = bauv::write_report(r, Path::new(&out)).map_err(report_error)?;
        Ok((w.dir.join("index.html"), w.figures.len()))
    })?;
    Ok(written)
}

/// The extension module.
#[pymodule]
fn _bauv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(robust, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(run_study, m)?)?;
    m.add_function(wrap_pyfunction!(write_report, m)?)?;
    m.add_class::<PyResults>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
