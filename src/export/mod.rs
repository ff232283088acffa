//! A design taken to the vehicle: the controller of one design point, or a schedule of them
//! over the fin frequency, as the numbers a vehicle runs ([`ControllerData`], built by
//! [`build`]), the same arithmetic in Rust ([`Runner`]), dependency-free C99 ([`c`]), the
//! closed-loop runs of bauv's own laws that test it ([`vectors`]) and the check of a
//! schedule between its nodes ([`verify`]).
//!
//! # The controller, one sample
//!
//! With y the measured outputs at sample k (full: v, r, ψ; `psi`: ψ; `psi,r`: ψ, r) and
//! ψ_ref the set point, the optimal law is bauv's LQR with integral action:
//!
//! ```text
//! x̂   = (v, r, ψ)                       full: the measured state
//! x̂   = x̂⁻ + G (y − C_m x̂⁻)            current estimator (G = M), or x̂ = x̂⁻ (predictor)
//! β_k  = −(K₁ x̂₁ + K₂ x̂₂ + K₃ x̂₃ + K₄ x_I)
//! x_I ← x_I + (ψ_ref − ψ_measured)
//! x̂⁻  ← A_d (x̂⁻ + M (y − C_m x̂⁻)) + B_d β_k + d      current
//! x̂⁻  ← A_d x̂⁻ + B_d β_k + d + L (y − C_m x̂⁻)        predictor
//! ```
//!
//! The inverse law (relative degree r) takes ψ_ref as the reference r samples ahead,
//! y_r\[k + r\], and keeps the r before it (zero at start, as the command generator's are):
//!
//! ```text
//! ŷ_i = C_a A_d^i x̂ + C_a Σ_{j<i} A_d^j d,   v = y_r[k+r] − Σ_{i<r} p_i (ŷ_i − y_r[k+i])
//! β_k = (v − ŷ_r) / (C_a A_d^{r−1} B_d)
//! ```
//!
//! A schedule holds these numbers at nodes f₁ < … < f_n (at the design's d_cg and n_s); at a
//! frequency between f_i and f_{i+1} every number is interpolated linearly,
//! c = c_i + w (c_{i+1} − c_i) with w = (f − f_i)/(f_{i+1} − f_i); outside the nodes the
//! nearest end node's numbers are used.

pub mod c;
pub mod check;
mod runner;
pub mod vectors;
pub mod verify;

use serde::{Deserialize, Serialize};

use crate::analysis::DesignSpec;
use crate::control::kalman::{EstimatorForm, Measurement};
use crate::discretize::{DiscreteModel, OperatingPoint};
use crate::error::{Error, Result};
use crate::feedback::FeedbackSpec;

pub use runner::{Real, Runner};

/// The format of `controller.json`.
pub const CONTROLLER_FORMAT_VERSION: &str = "1";

/// The most nodes a schedule may have.
pub const MAX_SCHEDULE_NODES: usize = 64;

/// The most verification frequencies between two nodes.
pub const MAX_VERIFY_POINTS: usize = 64;

/// The law the controller runs, with what its test runs steer to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum Law {
    /// LQR with integral action; the runs step to `setpoint_deg`.
    Optimal {
        /// ψ* of the test runs \[deg\].
        setpoint_deg: f64,
    },
    /// The inverse (trajectory-tracking) law; the runs track the command generator's
    /// sinusoid.
    Inverse {
        /// d* \[deg\].
        amplitude_deg: f64,
        /// ω_r \[rad/s\].
        omega_r: f64,
    },
}

impl Law {
    /// `optimal` or `inverse`.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Optimal { .. } => "optimal",
            Law::Inverse { .. } => "inverse",
        }
    }
}

/// Node frequencies of a schedule: `count` evenly spaced from `start` to `stop` \[Hz\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FreqSchedule {
    /// First node \[Hz\].
    pub start: f64,
    /// Last node \[Hz\].
    pub stop: f64,
    /// Number of nodes, 2 to [`MAX_SCHEDULE_NODES`].
    pub count: usize,
}

impl FreqSchedule {
    /// The node frequencies.
    pub fn nodes(&self) -> Vec<f64> {
        let n = self.count;
        (0..n)
            .map(|i| {
                if i + 1 == n {
                    self.stop
                } else {
                    self.start + (self.stop - self.start) * i as f64 / (n - 1) as f64
                }
            })
            .collect()
    }

    fn validate(&self) -> Result<()> {
        crate::sizing::freq("schedule_freq", self.start)?;
        crate::sizing::freq("schedule_freq", self.stop)?;
        let v = crate::error::format_value;
        let text = format!("{}:{}:{}", v(self.start), v(self.stop), self.count);
        if self.stop <= self.start {
            return Err(Error::invalid(
                "schedule_freq",
                text,
                "the last node must lie above the first",
            ));
        }
        if !(2..=MAX_SCHEDULE_NODES).contains(&self.count) {
            return Err(Error::invalid(
                "schedule_freq",
                text,
                format!("a schedule has 2 to {MAX_SCHEDULE_NODES} nodes"),
            ));
        }
        Ok(())
    }
}

/// The closed-loop runs written to `vectors.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RunSpec {
    /// Length of each run \[s\].
    pub duration_s: f64,
    /// Heading sensor noise of the noisy run \[deg\].
    pub noise_deg: f64,
    /// Gyro noise of the noisy run, with `psi,r` \[deg/s\].
    pub gyro_noise_degps: f64,
    /// Key of the noisy run's noise stream.
    pub seed: u64,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            duration_s: 30.0,
            noise_deg: 0.5,
            gyro_noise_degps: 0.1,
            seed: 1,
        }
    }
}

/// The most samples the test runs of `vectors.csv` may have together.
pub const MAX_RUN_SAMPLES: f64 = 2e5;

/// What `bauv export` builds.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSpec {
    /// The design point: vehicle, fins, f (the design frequency), d_cg, n_s, weights,
    /// tracking polynomial.
    pub design: DesignSpec,
    /// The law.
    pub law: Law,
    /// Output feedback (`None`: the whole state is measured).
    pub feedback: Option<FeedbackSpec>,
    /// A schedule over the fin frequency (`None`: the design frequency alone).
    pub schedule: Option<FreqSchedule>,
    /// The test runs.
    pub runs: RunSpec,
    /// Verification frequencies strictly between two nodes of a schedule.
    pub verify_points: usize,
}

impl ExportSpec {
    /// The measured outputs.
    pub fn measurement(&self) -> Measurement {
        self.feedback
            .as_ref()
            .map_or(Measurement::Full, |f| f.measurement)
    }

    /// Checks every value and sizes the work before any is done.
    pub fn validate(&self) -> Result<()> {
        self.design.weights.validate()?;
        self.design.operating_point().validate()?;
        if let Some(fb) = &self.feedback {
            fb.validate_for("an exported controller").map_err(|e| {
                let field = e.field();
                let path = match field {
                    "ltr" | "measurement" | "form" => format!("feedback.{field}"),
                    f => format!("feedback.noise.{f}"),
                };
                Error::invalid(path, e.value(), e.reason())
            })?;
            if fb.measurement == Measurement::Full {
                return Err(Error::invalid(
                    "feedback.measurement",
                    "full",
                    "the whole state is measured: no filter (leave the feedback out)",
                ));
            }
        }
        match self.law {
            Law::Optimal { setpoint_deg } => {
                crate::sizing::heading_deg("setpoint_deg", setpoint_deg)?;
                if let Some(p) = self.design.tracking.first() {
                    return Err(Error::invalid(
                        "tracking",
                        crate::error::format_value(*p),
                        "the tracking polynomial is the inverse law's",
                    ));
                }
            }
            Law::Inverse {
                amplitude_deg,
                omega_r,
            } => {
                crate::sizing::heading_deg("amplitude_deg", amplitude_deg)?;
                crate::error::check_finite("omega_r", omega_r)?;
                if !(0.0..=1e3).contains(&omega_r) {
                    return Err(Error::invalid(
                        "omega_r",
                        omega_r,
                        "must lie in [0, 1000] rad/s",
                    ));
                }
                if let Some(s) = &self.schedule {
                    return Err(Error::invalid(
                        "schedule_freq",
                        format!("{}:{}:{}", s.start, s.stop, s.count),
                        "a schedule is of the optimal law (the inverse law's relative degree and removed zeros change with f)",
                    ));
                }
            }
        }
        if let Some(s) = &self.schedule {
            s.validate()?;
            let f = self.design.freq;
            if f < s.start || f > s.stop {
                return Err(Error::invalid(
                    "freq",
                    f,
                    format!(
                        "the design frequency must lie in the schedule, {} to {} Hz",
                        s.start, s.stop
                    ),
                ));
            }
            if self.verify_points == 0 || self.verify_points > MAX_VERIFY_POINTS {
                return Err(Error::invalid(
                    "verify_points",
                    self.verify_points,
                    format!("1 to {MAX_VERIFY_POINTS} frequencies between two nodes"),
                ));
            }
        }
        let r = &self.runs;
        crate::error::check_positive("duration", r.duration_s)?;
        // The most samples are at the highest frequency (T* = n_s/f is shortest there); the
        // runs are the step, the noisy run and, with a schedule, one between nodes and one per
        // node.
        let highest = self.schedule.map_or(self.design.freq, |s| s.stop);
        let runs = 2 + self.schedule.map_or(0, |s| 1 + s.count);
        let samples = r.duration_s * highest / f64::from(self.design.n_s) * runs as f64;
        if samples.is_nan() || samples > MAX_RUN_SAMPLES {
            return Err(Error::too_large(
                "duration",
                crate::error::format_value(r.duration_s),
                format!(
                    "{samples:.3e} samples in the {runs} test runs, over the limit of {MAX_RUN_SAMPLES:.0e}"
                ),
            ));
        }
        for (name, v) in [
            ("noise_deg", r.noise_deg),
            ("gyro_noise_degps", r.gyro_noise_degps),
        ] {
            crate::error::check_finite(name, v)?;
            if !(0.0..=crate::sizing::MAX_ANGLE_DEG).contains(&v) {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("must lie in [0, {}]", crate::sizing::MAX_ANGLE_DEG),
                ));
            }
        }
        Ok(())
    }

    /// The design spec at another fin frequency.
    fn at(&self, freq: f64) -> DesignSpec {
        DesignSpec {
            freq,
            ..self.design.clone()
        }
    }

    /// The exact discrete model at `freq` (the design's d_cg and n_s).
    pub fn model_at(&self, freq: f64) -> Result<DiscreteModel> {
        crate::discretize::discretize(
            &self.design.plant()?,
            &self.design.fins,
            OperatingPoint {
                freq,
                ..self.design.operating_point()
            },
        )
    }
}

/// The estimator's numbers at one node: its model and its gain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct EstimatorNode {
    /// A_d, row by row.
    pub a: [[f64; 3]; 3],
    /// B_d \[state units per rad of bias\].
    pub b: [f64; 3],
    /// d, the zero-bias fin forcing's drift over one sample.
    pub d: [f64; 3],
    /// The filter gain, 3 rows × one column per measured output: M (innovation gain) for
    /// the current form, L (predictor gain) for the predictor form.
    pub gain: Vec<Vec<f64>>,
}

/// The inverse law's numbers at one node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct InverseNode {
    /// C_a A_d^i, i = 0 … r.
    pub rows: Vec<[f64; 3]>,
    /// C_a Σ_{j<i} A_d^j d, i = 0 … r \[rad\].
    pub drift: Vec<f64>,
    /// Tracking-error polynomial \[p₀, …, p_{r−1}\].
    pub p: Vec<f64>,
    /// C_a A_d^{r−1} B_d \[rad per rad of bias\].
    pub markov: f64,
}

/// Everything the controller needs at one node frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// Fin frequency \[Hz\].
    pub freq_hz: f64,
    /// T* = n_s / f \[s\].
    pub sample_period_s: f64,
    /// The optimal law's gain K on (v \[m/s\], r \[rad/s\], ψ \[rad\], x_I \[rad\]), β = −K x_a;
    /// empty for the inverse law.
    pub gain: Vec<f64>,
    /// The optimal law's gain status as `bauv analyze` gives it: `stabilizing`, or
    /// `stabilizing_uncertain` when its error bound is above what the data's rounding leaves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_status: Option<String>,
    /// Bound on ‖K − K_exact‖/‖K‖ (`bauv analyze`'s `gain_error_bound`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_error_bound: Option<f64>,
    /// The inverse law's numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inverse: Option<InverseNode>,
    /// The estimator's numbers (`None`: the whole state is measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorNode>,
}

/// The exported controller as numbers (`controller.json`): what [`c`] writes as C and
/// [`Runner`] runs in Rust.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ControllerData {
    /// [`CONTROLLER_FORMAT_VERSION`].
    pub format_version: String,
    /// The version of bauv that wrote it.
    pub generator: String,
    /// `optimal` or `inverse`.
    pub law: String,
    /// The measured outputs.
    pub measurement: Measurement,
    /// The names and units of y's entries, in order.
    pub outputs: Vec<String>,
    /// The estimate the law uses (`None` for full measurement).
    pub estimator_form: Option<EstimatorForm>,
    /// The design frequency \[Hz\]: what `bauv_controller_step` runs at.
    pub design_freq_hz: f64,
    /// Fin periods per sample.
    pub n_s: u32,
    /// Fin position \[m\].
    pub d_cg_m: f64,
    /// LQR weights diag(Q) on (v, r, ψ, x_I) and μ.
    pub q: [f64; 4],
    /// μ.
    pub mu: f64,
    /// The inverse law's relative degree r: ψ_ref is y_r\[k + r\] (0 for the optimal law).
    pub preview: usize,
    /// The nodes, by increasing frequency (one without a schedule).
    pub nodes: Vec<Node>,
    /// The exact discrete model at the design frequency, x\[k+1\] = A_d x\[k\] + B_d β_k + d:
    /// the plant `check.c` closes the step run's loop on.
    pub design_model: PlantNumbers,
}

/// A discrete model's numbers on (v \[m/s\], r \[rad/s\], ψ \[rad\]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PlantNumbers {
    /// A_d, row by row.
    pub a: [[f64; 3]; 3],
    /// B_d \[per rad of bias\].
    pub b: [f64; 3],
    /// d, the zero-bias fin forcing's drift over one sample.
    pub d: [f64; 3],
}

impl PlantNumbers {
    /// The numbers of `model`.
    pub fn of(model: &DiscreteModel) -> Self {
        PlantNumbers {
            a: std::array::from_fn(|i| std::array::from_fn(|j| model.A_d[(i, j)])),
            b: std::array::from_fn(|i| model.B_d[i]),
            d: std::array::from_fn(|i| model.d[i]),
        }
    }
}

/// The names and units of the measured outputs, in the order of y.
pub fn output_names(m: Measurement) -> Vec<String> {
    match m {
        Measurement::Full => vec!["v_mps".into(), "r_radps".into(), "psi_rad".into()],
        Measurement::Psi => vec!["psi_rad".into()],
        Measurement::PsiR => vec!["psi_rad".into(), "r_radps".into()],
    }
}

/// The design behind one node, kept for the runs and the verification.
#[derive(Debug, Clone)]
pub(crate) struct NodeDesign {
    pub model: DiscreteModel,
    pub point: crate::analysis::DesignPoint,
    pub kalman: Option<crate::control::kalman::KalmanDesign>,
}

/// The exported controller and the designs it came from.
#[derive(Debug, Clone)]
pub struct Export {
    /// What was asked.
    pub spec: ExportSpec,
    /// The numbers.
    pub data: ControllerData,
    pub(crate) designs: Vec<NodeDesign>,
}

fn row(v: &nalgebra::RowVector3<f64>) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// Designs the controller at every node; refuses a node without a design, naming it.
pub fn build(spec: &ExportSpec) -> Result<Export> {
    spec.validate()?;
    let freqs = match &spec.schedule {
        Some(s) => s.nodes(),
        None => vec![spec.design.freq],
    };
    let measurement = spec.measurement();
    let mut nodes = Vec::with_capacity(freqs.len());
    let mut designs = Vec::with_capacity(freqs.len());
    for &f in &freqs {
        let ds = spec.at(f);
        let point = ds.analyze()?;
        let model = point.model;
        let at = |why: String| {
            Error::no_solution(
                format!("f = {f} Hz, d_cg = {} m, n_s = {}", ds.d_cg, ds.n_s),
                format!("no {} controller: {why}", spec.law.name()),
            )
        };
        let mut node = Node {
            freq_hz: f,
            sample_period_s: model.period,
            gain: Vec::new(),
            gain_status: None,
            gain_error_bound: None,
            inverse: None,
            estimator: None,
        };
        match spec.law {
            Law::Optimal { .. } => {
                let lqr = point.lqr.as_ref().map_err(|e| at(e.to_string()))?;
                node.gain = lqr.gain.iter().copied().collect();
                let summary = point.summary(&spec.design.weights).lqr;
                node.gain_status = Some(summary.status);
                node.gain_error_bound = summary.gain_error_bound;
            }
            Law::Inverse { .. } => {
                let inv = point.inverse.as_ref().map_err(|e| match e {
                    crate::control::inverse::InverseFailure::TrackingLength { .. }
                    | crate::control::inverse::InverseFailure::TrackingUnstable { .. } => {
                        Error::invalid(
                            "tracking",
                            format!("{:?}", spec.design.tracking),
                            e.to_string(),
                        )
                    }
                    other => at(other.to_string()),
                })?;
                let r = inv.relative_degree;
                let mut rows = vec![inv.c_a];
                let mut drift = vec![0.0];
                for i in 0..r {
                    drift.push(drift[i] + (rows[i] * model.d)[0]);
                    rows.push(rows[i] * model.A_d);
                }
                node.inverse = Some(InverseNode {
                    rows: rows.iter().map(row).collect(),
                    drift,
                    p: inv.tracking.iter().rev().copied().collect(),
                    markov: inv.markov,
                });
            }
        }
        let kalman = match &spec.feedback {
            None => None,
            Some(fb) => match crate::feedback::filter(&ds, &model, fb)? {
                Ok(Some(k)) => Some(k),
                Ok(None) => None,
                Err(why) => return Err(at(why)),
            },
        };
        if let Some(k) = &kalman {
            let g = match k.form {
                EstimatorForm::Current => &k.M,
                EstimatorForm::Predictor => &k.L,
            };
            node.estimator = Some(EstimatorNode {
                a: std::array::from_fn(|i| std::array::from_fn(|j| model.A_d[(i, j)])),
                b: std::array::from_fn(|i| model.B_d[i]),
                d: std::array::from_fn(|i| model.d[i]),
                gain: (0..3)
                    .map(|i| (0..g.ncols()).map(|j| g[(i, j)]).collect())
                    .collect(),
            });
        }
        nodes.push(node);
        designs.push(NodeDesign {
            model,
            point,
            kalman,
        });
    }
    let preview = match spec.law {
        Law::Optimal { .. } => 0,
        Law::Inverse { .. } => nodes[0].inverse.as_ref().map_or(0, |i| i.p.len()),
    };
    let data = ControllerData {
        format_version: CONTROLLER_FORMAT_VERSION.into(),
        generator: format!("bauv {}", env!("CARGO_PKG_VERSION")),
        law: spec.law.name().into(),
        measurement,
        outputs: output_names(measurement),
        estimator_form: spec
            .feedback
            .as_ref()
            .and_then(|f| (f.measurement != Measurement::Full).then_some(f.form)),
        design_freq_hz: spec.design.freq,
        n_s: spec.design.n_s,
        d_cg_m: spec.design.d_cg,
        q: spec.design.weights.q,
        mu: spec.design.weights.mu,
        preview,
        nodes,
        design_model: PlantNumbers::of(&spec.model_at(spec.design.freq)?),
    };
    Ok(Export {
        spec: spec.clone(),
        data,
        designs,
    })
}

impl ControllerData {
    /// The node interval holding `freq` and the weight of its upper node: (i, w) with
    /// f_i ≤ freq < f_{i+1}, w = (freq − f_i)/(f_{i+1} − f_i); (0, 0) at or below the first
    /// node (and for NaN), (n − 1, 0) at or above the last.
    pub fn interval(&self, freq: f64) -> (usize, f64) {
        let f = &self.nodes;
        let n = f.len();
        if n < 2 || freq.is_nan() || freq <= f[0].freq_hz {
            return (0, 0.0);
        }
        if freq >= f[n - 1].freq_hz {
            return (n - 1, 0.0);
        }
        let mut i = 0;
        while freq >= f[i + 1].freq_hz {
            i += 1;
        }
        let w = (freq - f[i].freq_hz) / (f[i + 1].freq_hz - f[i].freq_hz);
        (i, w)
    }

    /// Every number of the controller at `freq`, interpolated as the C code does.
    pub fn at(&self, freq: f64) -> Node {
        let (i, w) = self.interval(freq);
        if w == 0.0 {
            return self.nodes[i].clone();
        }
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        let l = |x: f64, y: f64| x + w * (y - x);
        let lv = |x: &[f64], y: &[f64]| -> Vec<f64> {
            x.iter().zip(y).map(|(x, y)| l(*x, *y)).collect()
        };
        let l3 =
            |x: &[f64; 3], y: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|j| l(x[j], y[j])) };
        Node {
            freq_hz: freq,
            sample_period_s: l(a.sample_period_s, b.sample_period_s),
            gain: lv(&a.gain, &b.gain),
            gain_status: None,
            gain_error_bound: None,
            inverse: match (&a.inverse, &b.inverse) {
                (Some(x), Some(y)) => Some(InverseNode {
                    rows: x.rows.iter().zip(&y.rows).map(|(p, q)| l3(p, q)).collect(),
                    drift: lv(&x.drift, &y.drift),
                    p: lv(&x.p, &y.p),
                    markov: l(x.markov, y.markov),
                }),
                _ => None,
            },
            estimator: match (&a.estimator, &b.estimator) {
                (Some(x), Some(y)) => Some(EstimatorNode {
                    a: std::array::from_fn(|r| l3(&x.a[r], &y.a[r])),
                    b: l3(&x.b, &y.b),
                    d: l3(&x.d, &y.d),
                    gain: x.gain.iter().zip(&y.gain).map(|(p, q)| lv(p, q)).collect(),
                }),
                _ => None,
            },
        }
    }
}

/// An export ready to be written: the controller, its schedule's verification and the rows
/// of its test runs.
#[derive(Debug, Clone)]
pub struct Exported {
    /// The controller and its designs.
    pub export: Export,
    /// The schedule's verification between the nodes (`None` without a schedule).
    pub verification: Option<verify::Verification>,
    /// The test runs of `vectors.csv`.
    pub rows: Vec<vectors::Row>,
}

/// Builds the controller ([`build`]), verifies its schedule ([`verify::verify`]) and runs
/// its test runs ([`vectors::runs`], the `between` run at the worst frequency between nodes).
pub fn run(spec: &ExportSpec) -> Result<Exported> {
    let export = build(spec)?;
    let verification = verify::verify(&export)?;
    let between = verification.as_ref().map(|v| v.worst().freq_hz);
    let rows = vectors::runs(&export, between)?;
    Ok(Exported {
        export,
        verification,
        rows,
    })
}

/// The files of an export, by name, in the order they are listed.
pub const FILES: [&str; 6] = [
    "bauv_controller.h",
    "bauv_controller.c",
    "check.c",
    "vectors.csv",
    "controller.json",
    "verification.json",
];

impl Exported {
    /// Every file of the export folder with its contents (`verification.json` only for a
    /// schedule).
    pub fn files(&self) -> Result<Vec<(&'static str, String)>> {
        let expected = check::deviation::<f64>(&self.export.data, &self.rows).closed_loop;
        let c = c::files(&self.export.data, expected)?;
        let mut out = vec![
            (FILES[0], c.header),
            (FILES[1], c.source),
            (FILES[2], c.check),
            (FILES[3], vectors::csv(&self.export, &self.rows)),
            (FILES[4], pretty(&self.export.data)),
        ];
        if let Some(v) = &self.verification {
            out.push((FILES[5], pretty(v)));
        }
        Ok(out)
    }

    /// Writes the export folder `out` as a whole (a temporary folder renamed into place; a
    /// folder bauv did not write is never replaced).
    pub fn write(&self, out: &std::path::Path) -> std::result::Result<(), crate::store::RunError> {
        let files = self.files().map_err(crate::store::RunError::Invalid)?;
        crate::store::atomic_dir(
            out,
            |dir| -> std::result::Result<(), crate::store::StoreError> {
                for (name, text) in &files {
                    let path = dir.join(name);
                    crate::store::write_plain(&path, text)
                        .map_err(crate::store::io_error(&path))?;
                }
                Ok(())
            },
        )
        .map_err(crate::store::RunError::Store)
    }
}

/// Pretty JSON with every number exact (shortest round-trip form, not rounded).
fn pretty<T: Serialize>(v: &T) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_default();
    s.push('\n');
    s
}
