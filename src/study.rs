//! Study files: JSON descriptions of what to compute and what to draw.
//!
//! The format is documented in `studies/README.md`. Unknown fields are rejected with their
//! path; malformed JSON is reported with its line and column; values the model cannot use
//! are reported with their path and value.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::lqr::LqrWeights;
use crate::control::reference::CommandGenerator;
use crate::fin::FinData;
use crate::vehicle::Vehicle;

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Short name; the default output folder is `reports/<name>/`.
    pub name: String,
    /// Title of the report.
    #[serde(default)]
    pub title: String,
    /// What kind of study this is.
    pub kind: StudyKind,
    /// Vehicle parameters (defaults: the paper's; any field may be overridden).
    #[serde(default)]
    pub vehicle: Vehicle,
    /// Fin Fourier vectors (defaults: the paper's).
    #[serde(default)]
    pub fins: FinData,
    /// Default LQR weights for the cases.
    #[serde(default)]
    pub weights: LqrWeights,
    /// Heading set point of the optimal cases \[deg\].
    #[serde(default = "default_setpoint_deg")]
    pub setpoint_deg: f64,
    /// Sinusoidal reference of the inverse cases.
    #[serde(default)]
    pub reference: ReferenceSpec,
    /// Simulation resolution.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// The fin-forcing figure (like the paper's Fig. 5).
    #[serde(default)]
    pub fin_forcing: FinForcingSpec,
    /// Sections to draw, in order.
    #[serde(default = "default_sections")]
    pub sections: Vec<Section>,
    /// The design points and controllers to simulate (paper studies).
    #[serde(default)]
    pub cases: Vec<CaseSpec>,
    /// The design-space atlas (sweep studies).
    #[serde(default)]
    pub sweep: Option<AtlasSpec>,
    /// Constrained tunings of the LQR weights, shown against the study's weights (paper
    /// studies).
    #[serde(default)]
    pub tune: Vec<TuneSpec>,
}

/// A constrained tuning of the LQR weights at one design point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// Short name, used for file names (letters, digits, `-`, `_`).
    pub name: String,
    /// Fin frequency \[Hz\].
    pub freq: f64,
    /// Fin position d_cg \[m\].
    pub d_cg: f64,
    /// Fin periods per sample.
    #[serde(default = "default_ns")]
    pub n_s: u32,
    /// The specs (step, settling time, bias limit, wrong-way swing, pole radius).
    pub specs: crate::tune::TuneSpecs,
    /// Numerical settings (horizon, intersample points, margin, iterations).
    #[serde(default)]
    pub settings: crate::tune::TuneSettings,
}

/// An axis of a sweep: evenly spaced `{"start", "stop", "count"}` (inclusive) or a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Axis {
    /// Evenly spaced values, both ends included.
    Range {
        /// First value.
        start: f64,
        /// Last value.
        stop: f64,
        /// Number of values (≥ 1).
        count: usize,
    },
    /// Explicit values.
    List(Vec<f64>),
}

impl Axis {
    /// The values.
    pub fn values(&self) -> Vec<f64> {
        match self {
            Axis::List(v) => v.clone(),
            Axis::Range { start, stop, count } => match *count {
                0 => Vec::new(),
                1 => vec![*start],
                n => (0..n)
                    .map(|i| start + (stop - start) * i as f64 / (n - 1) as f64)
                    .collect(),
            },
        }
    }
}

/// The design-space atlas: where the zeros leave the unit disk and what that costs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AtlasSpec {
    /// Fin frequencies of the maps \[Hz\].
    pub freq: Axis,
    /// Fin positions of the maps \[m\].
    pub d_cg: Axis,
    /// Sampling multiples, one map each.
    pub n_s: Vec<u32>,
    /// Frequencies at which the minimum-phase boundary is located (finer than the map).
    pub boundary_freq_count: usize,
    /// n_s of the zero trajectories and gain curves.
    pub trajectory_n_s: u32,
    /// Frequencies of the zero trajectories against d_cg \[Hz\].
    pub trajectory_freqs: Vec<f64>,
    /// Fin positions of the zero trajectories against frequency \[m\].
    pub trajectory_dcgs: Vec<f64>,
    /// Design point of the n_s trade-off: frequency \[Hz\].
    pub tradeoff_freq: f64,
    /// Design point of the n_s trade-off: fin position \[m\].
    pub tradeoff_d_cg: f64,
    /// n_s values of the trade-off.
    pub tradeoff_n_s: Vec<u32>,
    /// Simulated time of the set-point steps \[s\].
    pub duration: f64,
    /// Intersample points per fin period of the step figures.
    pub points_per_period: usize,
}

impl Default for AtlasSpec {
    fn default() -> Self {
        AtlasSpec {
            freq: Axis::Range {
                start: 2.0,
                stop: 12.0,
                count: 41,
            },
            d_cg: Axis::Range {
                start: -0.3,
                stop: 0.3,
                count: 41,
            },
            n_s: vec![1, 2, 4, 8],
            boundary_freq_count: 201,
            trajectory_n_s: 4,
            trajectory_freqs: vec![6.0, 8.0],
            trajectory_dcgs: vec![0.0, 0.15],
            tradeoff_freq: 8.0,
            tradeoff_d_cg: 0.0,
            tradeoff_n_s: vec![1, 2, 3, 4, 5, 6, 7, 8],
            duration: 30.0,
            points_per_period: 20,
        }
    }
}

/// The kinds of study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyKind {
    /// Reproduction of the paper's figures and tables.
    Paper,
    /// Design-space atlas: zeros, gains and step figures over f, d_cg and n_s.
    Sweep,
}

/// Report sections.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Section {
    /// Parameters, A, B0, open-loop poles.
    Model,
    /// Fin force and moment over one period, per fin and for the pair.
    FinForcing,
    /// The paper's CFD tables 1–3.
    CfdTables,
    /// Zeros, paper against toolbox, with the minimum-phase verdict.
    Zeros,
    /// Pole–zero maps with the unit circle.
    PoleZero,
    /// Per-case time responses, gains and poles.
    Cases,
    /// The paper's Sec. 6 claims against what the toolbox measures.
    Claims,
    /// Tuned LQR weights against the study's, for the `tune` entries.
    Tuning,
}

/// Sinusoidal reference of the inverse cases, in degrees where people write it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Amplitude d* \[deg\].
    pub amplitude_deg: f64,
    /// Frequency ω_r \[rad/s\].
    pub omega_r: f64,
    /// Command-generator coefficients \[p_c2, p_c1, p_c0\].
    pub p_c: [f64; 3],
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec {
            amplitude_deg: 15.0,
            omega_r: 0.2,
            p_c: [0.0; 3],
        }
    }
}

impl ReferenceSpec {
    /// The command generator (radians).
    pub fn generator(&self) -> CommandGenerator {
        CommandGenerator {
            amplitude: self.amplitude_deg.to_radians(),
            omega_r: self.omega_r,
            p_c: self.p_c,
        }
    }
}

/// Simulation resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSpec {
    /// Output points per fin period.
    pub points_per_period: usize,
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            points_per_period: 50,
        }
    }
}

/// The fin-forcing figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FinForcingSpec {
    /// Flapping frequency \[Hz\].
    pub freq: f64,
    /// Fin position for the pair's moment \[m\].
    pub d_cg: f64,
    /// Bias angles to draw \[deg\].
    pub bias_deg: Vec<f64>,
}

impl Default for FinForcingSpec {
    fn default() -> Self {
        FinForcingSpec {
            freq: 8.0,
            d_cg: 0.15,
            bias_deg: vec![0.0, 10.0, 20.0],
        }
    }
}

/// Controller of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// LQR with integral action to the heading set point.
    Optimal,
    /// Inverse controller tracking the sinusoidal reference.
    Inverse,
}

impl ControllerKind {
    /// A word for people.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Optimal => "optimal",
            ControllerKind::Inverse => "inverse",
        }
    }
}

/// One case: a design point, a controller and a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Short name, used for file names (letters, digits, `-`, `_`).
    pub name: String,
    /// The paper's figure this case reproduces, e.g. "Fig. 6".
    #[serde(default)]
    pub figure: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Fin frequency \[Hz\].
    pub freq: f64,
    /// Fin position d_cg \[m\].
    pub d_cg: f64,
    /// Fin periods per sample.
    #[serde(default = "default_ns")]
    pub n_s: u32,
    /// Simulated time \[s\].
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// LQR weights for this case (default: the study's).
    #[serde(default)]
    pub weights: Option<LqrWeights>,
    /// Tracking-error polynomial \[p_{r−1}, …, p₀\] (default deadbeat).
    #[serde(default)]
    pub tracking: Vec<f64>,
    /// The zeros the paper prints for this design point.
    #[serde(default)]
    pub paper_zeros: Vec<f64>,
}

impl Study {
    /// The set-point step of an optimal case of this study.
    pub fn case_step(&self, case: &CaseSpec) -> crate::sim::step::StepSpec {
        crate::sim::step::StepSpec {
            setpoint_deg: self.setpoint_deg,
            horizon: case.duration,
            points_per_period: self.simulation.points_per_period,
            ..Default::default()
        }
    }
}

impl AtlasSpec {
    /// The set-point step at every point of the atlas.
    pub fn step(&self, setpoint_deg: f64) -> crate::sim::step::StepSpec {
        crate::sim::step::StepSpec {
            setpoint_deg,
            horizon: self.duration,
            points_per_period: self.points_per_period,
            ..Default::default()
        }
    }
}

fn default_setpoint_deg() -> f64 {
    15.0
}
fn default_ns() -> u32 {
    4
}
fn default_duration() -> f64 {
    20.0
}
fn default_sections() -> Vec<Section> {
    vec![
        Section::Model,
        Section::FinForcing,
        Section::CfdTables,
        Section::Zeros,
        Section::PoleZero,
        Section::Cases,
        Section::Claims,
        Section::Tuning,
    ]
}

/// A study file that cannot be used: where, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// The file.
    pub file: PathBuf,
    /// Line and column (1-based) where known.
    pub position: Option<(usize, usize)>,
    /// Path of the offending field, e.g. `cases[3].n_s`, where known.
    pub path: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if let Some(path) = &self.path {
            write!(f, ": {path}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for StudyError {}

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError {
            file: path.to_path_buf(),
            position: None,
            path: None,
            message: format!("cannot read: {e}"),
        })?;
        Study::parse(&text, path)
    }

    /// Parses and validates study text; `file` names it in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Study, StudyError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let study: Study = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let message = inner.to_string();
            // serde_json appends " at line L column C"; the position is printed up front.
            let message = match message.rfind(" at line ") {
                Some(i) => message[..i].to_string(),
                None => message,
            };
            StudyError {
                file: file.to_path_buf(),
                position: (inner.line() > 0).then(|| (inner.line(), inner.column())),
                path: (path != "." && !path.is_empty()).then_some(path),
                message,
            }
        })?;
        study.validate().map_err(|(path, message)| StudyError {
            file: file.to_path_buf(),
            position: None,
            path: Some(path),
            message,
        })?;
        Ok(study)
    }

    /// Checks every value the model will use; `Err((path, message))`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let lib = |prefix: &str, e: crate::Error| {
            let crate::Error::InvalidParameter {
                field,
                value,
                reason,
            } = e;
            let field = if field.starts_with(prefix) || prefix.is_empty() {
                field
            } else {
                format!("{prefix}.{field}")
            };
            (field, format!("invalid value {value}: {reason}"))
        };
        check_name("name", &self.name)?;
        self.vehicle.validate().map_err(|e| lib("vehicle", e))?;
        self.vehicle.model().map_err(|e| lib("vehicle", e))?;
        self.fins.validate().map_err(|e| lib("fins", e))?;
        self.weights.validate().map_err(|e| lib("weights", e))?;
        finite("setpoint_deg", self.setpoint_deg)?;
        self.reference
            .generator()
            .validate()
            .map_err(|e| lib("", e))?;
        if self.simulation.points_per_period == 0 {
            return Err(bad("simulation.points_per_period", 0, "must be at least 1"));
        }
        positive("fin_forcing.freq", self.fin_forcing.freq)?;
        finite("fin_forcing.d_cg", self.fin_forcing.d_cg)?;
        for (i, b) in self.fin_forcing.bias_deg.iter().enumerate() {
            finite(&format!("fin_forcing.bias_deg[{i}]"), *b)?;
        }
        if self.kind == StudyKind::Sweep {
            let a = self.sweep.as_ref().ok_or_else(|| {
                (
                    "sweep".to_string(),
                    "a sweep study needs a \"sweep\" section".to_string(),
                )
            })?;
            for (name, axis) in [("sweep.freq", &a.freq), ("sweep.d_cg", &a.d_cg)] {
                if let Axis::Range { count, .. } = axis
                    && *count > 10_000
                {
                    return Err(bad(name, count, "at most 10000 values per axis"));
                }
                let v = axis.values();
                if v.len() < 2 {
                    return Err(bad(name, v.len(), "needs at least two values"));
                }
                for x in v {
                    finite(name, x)?;
                    if name == "sweep.freq" {
                        positive(name, x)?;
                    }
                }
            }
            for (name, list) in [
                ("sweep.n_s", &a.n_s),
                ("sweep.tradeoff_n_s", &a.tradeoff_n_s),
            ] {
                if list.is_empty() {
                    return Err(bad(name, "[]", "needs at least one value"));
                }
                if let Some(i) = list.iter().position(|&n| n == 0) {
                    return Err(bad(
                        &format!("{name}[{i}]"),
                        0,
                        "must be a whole number ≥ 1",
                    ));
                }
            }
            if a.trajectory_n_s == 0 {
                return Err(bad("sweep.trajectory_n_s", 0, "must be a whole number ≥ 1"));
            }
            if a.boundary_freq_count > 100_000 {
                return Err(bad(
                    "sweep.boundary_freq_count",
                    a.boundary_freq_count,
                    "must be at most 100000",
                ));
            }
            if a.boundary_freq_count < 2 {
                return Err(bad(
                    "sweep.boundary_freq_count",
                    a.boundary_freq_count,
                    "must be at least 2",
                ));
            }
            for (i, f) in a.trajectory_freqs.iter().enumerate() {
                positive(&format!("sweep.trajectory_freqs[{i}]"), *f)?;
            }
            for (i, d) in a.trajectory_dcgs.iter().enumerate() {
                finite(&format!("sweep.trajectory_dcgs[{i}]"), *d)?;
            }
            positive("sweep.tradeoff_freq", a.tradeoff_freq)?;
            finite("sweep.tradeoff_d_cg", a.tradeoff_d_cg)?;
            positive("sweep.duration", a.duration)?;
            if a.points_per_period == 0 {
                return Err(bad("sweep.points_per_period", 0, "must be at least 1"));
            }
            return Ok(());
        }
        if self.cases.is_empty() {
            return Err(("cases".into(), "needs at least one case".into()));
        }
        for (i, c) in self.cases.iter().enumerate() {
            let p = |f: &str| format!("cases[{i}].{f}");
            check_name(&p("name"), &c.name)?;
            if self.cases[..i].iter().any(|o| o.name == c.name) {
                return Err((p("name"), format!("duplicate case name \"{}\"", c.name)));
            }
            positive(&p("freq"), c.freq)?;
            finite(&p("d_cg"), c.d_cg)?;
            if c.n_s == 0 {
                return Err(bad(&p("n_s"), 0, "must be a whole number ≥ 1"));
            }
            positive(&p("duration"), c.duration)?;
            if c.duration * c.freq * self.simulation.points_per_period as f64 > 5e6 {
                return Err(bad(
                    &p("duration"),
                    c.duration,
                    "too many output points (over 5 million)",
                ));
            }
            if let Some(w) = &c.weights {
                w.validate().map_err(|e| lib(&p("weights"), e))?;
            }
            for (j, x) in c.tracking.iter().enumerate() {
                finite(&format!("cases[{i}].tracking[{j}]"), *x)?;
            }
            for (j, x) in c.paper_zeros.iter().enumerate() {
                finite(&format!("cases[{i}].paper_zeros[{j}]"), *x)?;
            }
        }
        for (i, t) in self.tune.iter().enumerate() {
            let p = |f: &str| format!("tune[{i}].{f}");
            check_name(&p("name"), &t.name)?;
            if self.tune[..i].iter().any(|o| o.name == t.name) {
                return Err((p("name"), format!("duplicate tune name \"{}\"", t.name)));
            }
            positive(&p("freq"), t.freq)?;
            finite(&p("d_cg"), t.d_cg)?;
            if t.n_s == 0 {
                return Err(bad(&p("n_s"), 0, "must be a whole number ≥ 1"));
            }
            t.specs
                .validate(&p("specs"))
                .map_err(|e| lib(&p("specs"), e))?;
            t.settings
                .validate(&p("settings"))
                .map_err(|e| lib(&p("settings"), e))?;
        }
        Ok(())
    }
}

fn bad(path: &str, value: impl fmt::Display, reason: &str) -> (String, String) {
    (path.to_string(), format!("invalid value {value}: {reason}"))
}

fn finite(path: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(path, v, "must be a finite number"))
    }
}

fn positive(path: &str, v: f64) -> Result<(), (String, String)> {
    finite(path, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(bad(path, v, "must be positive"))
    }
}

fn check_name(path: &str, name: &str) -> Result<(), (String, String)> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(bad(
            path,
            format!("\"{name}\""),
            "must be non-empty letters, digits, '-' or '_'",
        ))
    }
}
