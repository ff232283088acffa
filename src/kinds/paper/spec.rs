//! The payload of a `"kind": "paper"` study file (cases, tunings, sections) and its
//! validation; the figures' file stems, which validation keeps distinct.

use serde::{Deserialize, Serialize};

use crate::control::lqr::LqrWeights;
use crate::control::reference::CommandGenerator;
use crate::sim::step::StepSpec;
use crate::study::fields::{FieldError, at_least_one, check_name, finite, positive, too_many};
use crate::tune::{self};

crate::discretize::has_operating_point!(TuneSpec, CaseSpec);

pub use crate::sizing::MAX_CASE_POINTS;
pub use crate::sizing::MAX_ENTRIES;

/// The payload of a `"kind": "paper"` study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PaperStudy {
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
    /// The design points and controllers to simulate.
    pub cases: Vec<CaseSpec>,
    /// Constrained tunings of the LQR weights, shown against the study's weights.
    #[serde(default)]
    pub tune: Vec<TuneSpec>,
    /// The output-feedback comparison of the `output_feedback` section (defaults when the
    /// section is listed without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_feedback: Option<super::output_feedback::OutputFeedbackSpec>,
}

/// A constrained tuning of the LQR weights at one design point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    pub specs: tune::TuneSpecs,
    /// Numerical settings (horizon, intersample points, margin, iterations).
    #[serde(default)]
    pub settings: tune::TuneSettings,
    /// Also tune for the uncertain vehicle ([`tune::tune_robust`]): the uncertainty, the
    /// objective, the validation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<tune::RobustTuning>,
}

/// Report sections.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Loop margins of every case's controller, with a Bode and a Nyquist figure per case.
    Margins,
    /// The optimal cases' LQR on a Kalman estimate from heading (and rate) against the full
    /// state: margins, noisy steps, robustness, loop transfer recovery.
    OutputFeedback,
}

/// Sinusoidal reference of the inverse cases, in degrees where people write it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// LQR with integral action to the heading set point.
    Optimal,
    /// Inverse controller tracking the sinusoidal reference.
    Inverse,
}

impl ControllerKind {
    /// The file's name for it.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Optimal => "optimal",
            ControllerKind::Inverse => "inverse",
        }
    }
}

/// One case: a design point, a controller and a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
        Section::Margins,
    ]
}

impl PaperStudy {
    /// The set-point step of an optimal case of this study.
    pub(crate) fn case_step(&self, case: &CaseSpec) -> StepSpec {
        StepSpec {
            setpoint_deg: self.setpoint_deg,
            horizon: case.duration,
            points_per_period: self.simulation.points_per_period,
            ..StepSpec::default()
        }
    }

    /// Checks every value the study will use, before anything is computed.
    pub fn validate(&self) -> Result<(), FieldError> {
        let lib = FieldError::from_lib;
        crate::sizing::heading_deg("setpoint_deg", self.setpoint_deg)
            .map_err(|e| FieldError::from_lib("", e))?;
        self.reference
            .generator()
            .validate()
            .map_err(|e| lib("reference", e))?;
        let ppp = self.simulation.points_per_period;
        if ppp == 0 || ppp > 10_000 {
            return Err(FieldError::bad(
                "simulation.points_per_period",
                ppp,
                "must be 1 to 10000",
            ));
        }
        let ff = &self.fin_forcing;
        positive("fin_forcing.freq", ff.freq)?;
        finite("fin_forcing.d_cg", ff.d_cg)?;
        crate::discretize::OperatingPoint::new(ff.freq, 1, ff.d_cg)
            .map_err(|e| lib("fin_forcing", e))?;
        if ff.bias_deg.len() > 10 {
            return Err(FieldError::bad(
                "fin_forcing.bias_deg",
                format!("a list of {}", ff.bias_deg.len()),
                "at most 10 bias angles",
            ));
        }
        for (i, b) in ff.bias_deg.iter().enumerate() {
            let p = format!("fin_forcing.bias_deg[{i}]");
            finite(&p, *b)?;
            if b.abs() > 90.0 {
                return Err(FieldError::bad(&p, b, "must be within ±90°"));
            }
        }
        for (i, s) in self.sections.iter().enumerate() {
            if self.sections[..i].contains(s) {
                return Err(FieldError::bad(
                    &format!("sections[{i}]"),
                    serde_json::to_string(s).unwrap_or_default(),
                    "is listed twice",
                ));
            }
        }
        if self.cases.is_empty() {
            return Err(FieldError {
                path: "cases".into(),
                message: "needs at least one case".into(),
            });
        }
        too_many("cases", self.cases.len())?;
        too_many("tune", self.tune.len())?;
        self.validate_cases()?;
        self.validate_tunings()?;
        if let Some(f) = &self.output_feedback {
            f.validate().map_err(|e| lib("output_feedback", e))?;
            if !self.sections.contains(&Section::OutputFeedback) {
                return Err(FieldError::bad(
                    "output_feedback",
                    "a block",
                    "is drawn only when \"sections\" lists \"output_feedback\"",
                ));
            }
        }
        let feedback = self.sections.contains(&Section::OutputFeedback);
        figure_stems(
            self.cases.iter().map(|c| c.name.as_str()),
            self.tune.iter().map(|t| t.name.as_str()),
            self.cases
                .iter()
                .filter(|_| feedback)
                .map(|c| c.name.as_str()),
            "",
        )
    }

    fn validate_cases(&self) -> Result<(), FieldError> {
        let lib = FieldError::from_lib;
        let ppp = self.simulation.points_per_period;
        for (i, c) in self.cases.iter().enumerate() {
            let p = |f: &str| format!("cases[{i}].{f}");
            check_name(&p("name"), &c.name)?;
            if self.cases[..i].iter().any(|o| o.name == c.name) {
                return Err(FieldError {
                    path: p("name"),
                    message: format!("duplicate case name \"{}\"", c.name),
                });
            }
            positive(&p("freq"), c.freq)?;
            finite(&p("d_cg"), c.d_cg)?;
            at_least_one(&p("n_s"), c.n_s)?;
            c.operating_point()
                .validate()
                .map_err(|e| lib(&format!("cases[{i}]"), e))?;
            positive(&p("duration"), c.duration)?;
            crate::sizing::period_maps(c.n_s, ppp).map_err(|e| {
                let mut e = lib("", e);
                e.path = p("n_s");
                e
            })?;
            if c.duration * c.freq * ppp as f64 > MAX_CASE_POINTS {
                return Err(FieldError::bad(
                    &p("duration"),
                    c.duration,
                    &format!(
                        "too many output points (duration × freq × points_per_period over {MAX_CASE_POINTS:.0})"
                    ),
                ));
            }
            if let Some(w) = &c.weights {
                w.validate().map_err(|e| lib(&p("weights"), e))?;
            }
            too_many(&p("tracking"), c.tracking.len())?;
            for (j, x) in c.tracking.iter().enumerate() {
                finite(&format!("cases[{i}].tracking[{j}]"), *x)?;
            }
            too_many(&p("paper_zeros"), c.paper_zeros.len())?;
            for (j, x) in c.paper_zeros.iter().enumerate() {
                finite(&format!("cases[{i}].paper_zeros[{j}]"), *x)?;
            }
        }
        Ok(())
    }

    fn validate_tunings(&self) -> Result<(), FieldError> {
        let lib = FieldError::from_lib;
        for (i, t) in self.tune.iter().enumerate() {
            let p = |f: &str| format!("tune[{i}].{f}");
            check_name(&p("name"), &t.name)?;
            if self.tune[..i].iter().any(|o| o.name == t.name) {
                return Err(FieldError {
                    path: p("name"),
                    message: format!("duplicate tune name \"{}\"", t.name),
                });
            }
            positive(&p("freq"), t.freq)?;
            finite(&p("d_cg"), t.d_cg)?;
            at_least_one(&p("n_s"), t.n_s)?;
            t.operating_point()
                .validate()
                .map_err(|e| lib(&format!("tune[{i}]"), e))?;
            t.specs
                .validate(&p("specs"))
                .map_err(|e| lib(&p("specs"), e))?;
            t.settings
                .validate(&p("settings"))
                .map_err(|e| lib(&p("settings"), e))?;
            if let Some(r) = &t.robust {
                r.validate(&p("robust")).map_err(|e| lib(&p("robust"), e))?;
            }
            if t.settings.family != tune::Family::Diagonal {
                // The report redraws the tuned step from the diagonal weights.
                return Err(FieldError::bad(
                    &p("settings.family"),
                    "\"full\"",
                    "a paper study shows diagonal-Q tunings only (use `bauv tune --family full`)",
                ));
            }
            crate::sizing::tune(
                t.freq,
                t.n_s,
                t.settings.duration,
                t.settings.points_per_period,
            )
            .map_err(|e| {
                let mut e = lib("", e);
                e.path = if e.path == "n_s" {
                    p("n_s")
                } else {
                    p("settings.duration")
                };
                e
            })?;
        }
        Ok(())
    }
}

/// The file stems of a case's figures in the paper report: the response, the pole–zero map,
/// the Bode and the Nyquist plot.
pub(crate) fn case_stems(name: &str) -> [String; 4] {
    [
        name.to_string(),
        format!("{name}-pz"),
        format!("{name}-bode"),
        format!("{name}-nyquist"),
    ]
}

/// The file stems of a case's output-feedback figures: the noisy steps and the recovery
/// curves.
pub(crate) fn feedback_stems(name: &str) -> [String; 2] {
    [
        format!("feedback-{name}-step"),
        format!("feedback-{name}-recovery"),
    ]
}

/// The file stem of a tuning's figure in the paper report.
pub(crate) fn tune_stem(name: &str) -> String {
    format!("tune-{name}")
}

/// The file stems of a tuning's robust figures: the step with the robust weights and the
/// Pareto front.
pub(crate) fn robust_tune_stems(name: &str) -> [String; 2] {
    [format!("tune-{name}-robust"), format!("tune-{name}-front")]
}

/// The file stem of the fin forcing figure.
pub(crate) const FIN_FORCING_STEM: &str = "fin-forcing";

/// Checks that the figures named after cases and tunings never share a file (a case `x`
/// and a case `x-pz` would both write `x-pz.svg`), nor take `results.json`. `at` prefixes
/// the field paths (`cases[0].spec` in stored results).
pub(super) fn figure_stems<'a>(
    cases: impl Iterator<Item = &'a str>,
    tunes: impl Iterator<Item = &'a str>,
    feedback: impl Iterator<Item = &'a str>,
    spec: &str,
) -> Result<(), FieldError> {
    let mut owners = Vec::new();
    for n in feedback {
        for stem in feedback_stems(n) {
            owners.push((format!("output_feedback case {n}"), stem));
        }
    }
    for (i, n) in cases.enumerate() {
        for stem in case_stems(n) {
            owners.push((format!("cases[{i}]{spec}.name"), stem));
        }
    }
    for (i, n) in tunes.enumerate() {
        owners.push((format!("tune[{i}]{spec}.name"), tune_stem(n)));
        for stem in robust_tune_stems(n) {
            owners.push((format!("tune[{i}]{spec}.name"), stem));
        }
    }
    crate::study::fields::distinct_stems(owners, &[FIN_FORCING_STEM])
}
