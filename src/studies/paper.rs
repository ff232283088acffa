//! The paper reproduction: the model, the fin forcing, the zeros, and the eight cases of the
//! paper's Sec. 6 (optimal and inverse control × 8 and 6 Hz × d_cg = 0 and 0.15 m), each
//! simulated with the intersample motion, the paper's claims checked against them
//! ([`super::claims`]), and constrained tunings of the LQR weights.
//!
//! COMPUTE only: [`run`] turns a [`PaperStudy`] into [`PaperResults`], plain numbers that
//! serialize both ways; `report::paper` presents them.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::claims::{self, CaseKey, ClaimResult, Evidence};
use crate::analysis::{Cx, DesignSpec, DesignSummary};
use crate::control::inverse::InverseController;
use crate::control::lqr::{self, LqrController, LqrWeights};
use crate::control::reference::CommandGenerator;
use crate::margins::{self, FrequencyResponse, LoopTransfer, Margins};
use crate::metrics::{self, TrackingMetrics};
use crate::sim::step::{self, StepFigures, StepSpec};
use crate::sim::{HybridPlant, TimeResponse};
use crate::study::fields::{FieldError, ModelSpec, at_least_one, check_name, finite, positive};
use crate::trace::Trace;
use crate::tune::{self, TuneOutcome};
use crate::vehicle::Vehicle;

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

fn too_many(path: &str, n: usize) -> Result<(), FieldError> {
    if n > MAX_ENTRIES {
        Err(FieldError::bad(
            path,
            format!("a list of {n}"),
            &format!("at most {MAX_ENTRIES} entries"),
        ))
    } else {
        Ok(())
    }
}

impl PaperStudy {
    /// The set-point step of an optimal case of this study.
    pub fn case_step(&self, case: &CaseSpec) -> StepSpec {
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
        finite("setpoint_deg", self.setpoint_deg)?;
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
        crate::discretize::check_design(ff.freq, 1, ff.d_cg).map_err(|e| lib("fin_forcing", e))?;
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
            crate::discretize::check_design(c.freq, c.n_s, c.d_cg)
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
            crate::discretize::check_design(t.freq, t.n_s, t.d_cg)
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
pub fn case_stems(name: &str) -> [String; 4] {
    [
        name.to_string(),
        format!("{name}-pz"),
        format!("{name}-bode"),
        format!("{name}-nyquist"),
    ]
}

/// The file stems of a case's output-feedback figures: the noisy steps and the recovery
/// curves.
pub fn feedback_stems(name: &str) -> [String; 2] {
    [
        format!("feedback-{name}-step"),
        format!("feedback-{name}-recovery"),
    ]
}

/// The file stem of a tuning's figure in the paper report.
pub fn tune_stem(name: &str) -> String {
    format!("tune-{name}")
}

/// The file stems of a tuning's robust figures: the step with the robust weights and the
/// Pareto front.
pub fn robust_tune_stems(name: &str) -> [String; 2] {
    [format!("tune-{name}-robust"), format!("tune-{name}-front")]
}

/// Checks a stored robust tuning read back from a file (`bauv redraw`): the front's size and
/// values, both designs' specs of one length.
pub fn check_robust_outcome(p: &str, r: &tune::RobustTuneOutcome) -> Result<(), FieldError> {
    too_many(&format!("{p}.front"), r.front.len())?;
    for (j, f) in r.front.iter().enumerate() {
        for (name, v) in [
            ("nominal_violation", f.nominal_violation),
            ("holds", f.holds),
            ("stable", f.stable),
        ] {
            finite(&format!("{p}.front[{j}].{name}"), v)?;
        }
    }
    let v = &r.validation;
    if v.robust.specs.len() != v.nominal.specs.len() {
        return Err(FieldError::bad(
            &format!("{p}.validation.robust.specs"),
            format!("{} specs", v.robust.specs.len()),
            &format!("the nominal design has {}", v.nominal.specs.len()),
        ));
    }
    Ok(())
}

/// Checks a stored trace read back from a file: each curve drawable, one sampled heading per
/// sample time.
pub fn check_trace(p: &str, t: &Trace) -> Result<(), FieldError> {
    use crate::study::fields::curve;
    for (name, c) in [
        ("heading_deg", &t.heading_deg),
        ("bias_deg", &t.bias_deg),
        ("force", &t.force),
        ("moment", &t.moment),
        ("sway", &t.sway),
        ("yaw_rate_degps", &t.yaw_rate_degps),
    ] {
        curve(&format!("{p}.{name}"), c)?;
    }
    crate::study::fields::length(
        &format!("{p}.sample_heading_deg"),
        t.sample_heading_deg.len(),
        t.sample_t.len(),
    )?;
    if let Some(z) = &t.zoom {
        curve(&format!("{p}.zoom.heading_deg"), &z.heading_deg)?;
    }
    Ok(())
}

/// The set-point step of weights `w` at a tuning's design point, judged like the tuned one and
/// stored for drawing (`None` without a stabilizing solution).
pub fn tuned_step(
    point: &DesignSpec,
    specs: &tune::TuneSpecs,
    settings: &tune::TuneSettings,
    w: &LqrWeights,
) -> crate::Result<Option<Trace>> {
    let plant = point.plant()?;
    let discrete =
        crate::discretize::discretize(&plant, &point.fins, point.freq, point.n_s, point.d_cg)?;
    let Ok(design) = lqr::design(&discrete, w) else {
        return Ok(None);
    };
    let hybrid = HybridPlant::new(
        &plant,
        &point.fins,
        point.freq,
        point.n_s,
        point.d_cg,
        settings.points_per_period,
    )?;
    let (_, resp) = tune::step_response(&hybrid, &design, &specs.step(settings))?;
    Ok(Some(Trace::of(&resp)))
}

/// The file stem of the fin forcing figure.
pub const FIN_FORCING_STEM: &str = "fin-forcing";

/// Checks that the figures named after cases and tunings never share a file (a case `x`
/// and a case `x-pz` would both write `x-pz.svg`), nor take `results.json`. `at` prefixes
/// the field paths (`cases[0].spec` in stored results).
fn figure_stems<'a>(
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

impl PaperResults {
    /// Checks results read from a file anyone may have edited (`bauv redraw`): every name
    /// that becomes a file name, the figures' files distinct, and the arrays a figure draws
    /// of matching lengths.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_name("name", &self.name)?;
        too_many("cases", self.cases.len())?;
        too_many("probes", self.probes.len())?;
        too_many("tuning", self.tuning.len())?;
        for (i, c) in self.cases.iter().enumerate() {
            check_name(&format!("cases[{i}].spec.name"), &c.spec.name)?;
        }
        for (i, t) in self.tuning.iter().enumerate() {
            check_name(&format!("tuning[{i}].spec.name"), &t.spec.name)?;
            if let Some(r) = &t.robust {
                check_robust_outcome(&format!("tuning[{i}].robust"), r)?;
            }
        }
        if let Some(f) = &self.output_feedback {
            too_many("output_feedback.cases", f.cases.len())?;
            for (i, c) in f.cases.iter().enumerate() {
                let p = format!("output_feedback.cases[{i}]");
                check_name(&format!("{p}.name"), &c.name)?;
                too_many(&format!("{p}.loops"), c.loops.len())?;
                too_many(&format!("{p}.recovery"), c.recovery.len())?;
                for (j, l) in c.loops.iter().enumerate() {
                    for (name, curve) in [
                        ("heading_deg", &l.heading_deg),
                        ("bias_deg", &l.bias_deg),
                        ("heading_error_deg", &l.heading_error_deg),
                        ("sway_error_mps", &l.sway_error_mps),
                    ] {
                        if let Some(k) = curve {
                            crate::study::fields::length(
                                &format!("{p}.loops[{j}].{name}.y"),
                                k.y.len(),
                                k.x.len(),
                            )?;
                        }
                    }
                }
            }
        }
        figure_stems(
            self.cases.iter().map(|c| c.spec.name.as_str()),
            self.tuning.iter().map(|t| t.spec.name.as_str()),
            self.output_feedback
                .iter()
                .flat_map(|f| f.cases.iter().map(|c| c.name.as_str())),
            ".spec",
        )
        .map_err(|mut e| {
            e.path = e.path.replacen("tune[", "tuning[", 1);
            e
        })?;
        let traces = self
            .cases
            .iter()
            .enumerate()
            .filter_map(|(i, c)| Some((format!("cases[{i}].trace"), c.trace.as_ref()?)))
            .chain(self.tuning.iter().enumerate().flat_map(|(i, t)| {
                [
                    (format!("tuning[{i}].tuned_trace"), t.tuned_trace.as_ref()),
                    (
                        format!("tuning[{i}].reference_trace"),
                        t.reference_trace.as_ref(),
                    ),
                    (format!("tuning[{i}].robust_trace"), t.robust_trace.as_ref()),
                ]
                .into_iter()
                .filter_map(|(p, t)| Some((p, t?)))
            }));
        for (p, t) in traces {
            check_trace(&p, t)?;
        }
        let f = &self.fin_forcing;
        let (k, m) = (f.bias_deg.len(), f.phase.len());
        for (name, rows) in [
            ("fin_force", &f.fin_force),
            ("fin_moment", &f.fin_moment),
            ("pair_force", &f.pair_force),
            ("pair_moment", &f.pair_moment),
        ] {
            crate::study::fields::shape(&format!("fin_forcing.{name}"), rows, k, m)?;
        }
        crate::study::fields::length("fin_forcing.mean_fin_force", f.mean_fin_force.len(), k)?;
        crate::study::fields::length("fin_forcing.mean_fin_moment", f.mean_fin_moment.len(), k)?;
        Ok(())
    }
}

/// Everything the paper report shows, as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PaperResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// Sections to draw, in order.
    pub sections: Vec<Section>,
    /// Output points per fin period of the simulations.
    pub points_per_period: usize,
    /// The continuous model.
    pub model: ModelData,
    /// Fin forcing over one period.
    pub fin_forcing: FinForcingData,
    /// The paper's CFD tables.
    pub cfd_tables: CfdTables,
    /// The cases, in study order.
    pub cases: Vec<CaseResult>,
    /// Cases the claims need beyond the study's ([`claims::PROBES`]), simulated but not drawn.
    pub probes: Vec<CaseResult>,
    /// The paper's claims against the measurements (those whose cases the study simulates).
    pub claims: Vec<ClaimResult>,
    /// Claims left out because they need a case the study does not have.
    pub claims_left_out: usize,
    /// Tuned weights against the study's, one per `tune` entry.
    pub tuning: Vec<TuningResult>,
    /// The output-feedback comparison (when the section is drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_feedback: Option<super::output_feedback::OutputFeedbackResults>,
}

/// One constrained tuning, with the study's weights at the same design point for comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TuningResult {
    /// What was asked.
    pub spec: TuneSpec,
    /// What the tuner returned.
    pub outcome: TuneOutcome,
    /// The study's weights at this design point.
    pub reference_weights: LqrWeights,
    /// Their gain (`None` without a stabilizing solution).
    pub reference_gain: Option<[f64; 4]>,
    /// Their closed-loop poles, largest modulus first.
    pub reference_poles: Vec<Cx>,
    /// Their step figures, judged like the tuned ones.
    pub reference: Option<StepFigures>,
    /// Their closed-loop spectral radius.
    pub reference_spectral_radius: Option<f64>,
    /// Margins of their LQR loop, broken at β.
    #[serde(default)]
    pub reference_margins: Option<Margins>,
    /// The tuned step, as drawn (not for infeasible specs, where nothing was tuned).
    pub tuned_trace: Option<Trace>,
    /// The step with the study's weights, as drawn.
    pub reference_trace: Option<Trace>,
    /// The robust tuning, for an entry with a `robust` block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<tune::RobustTuneOutcome>,
    /// The step with the robust weights, as drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_trace: Option<Trace>,
}

/// The vehicle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ModelData {
    /// Parameters.
    pub vehicle: Vehicle,
    /// A, row by row.
    pub a: [[f64; 3]; 3],
    /// B0, row by row.
    pub b0: [[f64; 2]; 3],
    /// Eigenvalues of A, largest real part first.
    pub open_loop_poles: Vec<Cx>,
    /// Those in the right half-plane.
    pub unstable_poles: Vec<Cx>,
    /// True when some pole has a positive real part.
    pub directionally_unstable: bool,
}

/// Fin force and moment over one fin period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FinForcingData {
    /// Frequency \[Hz\].
    pub freq: f64,
    /// Fin position for the pair's moment \[m\].
    pub d_cg: f64,
    /// Bias angles \[deg\].
    pub bias_deg: Vec<f64>,
    /// Phase t/T_f, 0 to 1.
    pub phase: Vec<f64>,
    /// One fin's sway force f_y \[N\], per bias.
    pub fin_force: Vec<Vec<f64>>,
    /// One fin's yaw moment m_y \[N·m\], per bias.
    pub fin_moment: Vec<Vec<f64>>,
    /// The pair's F_y \[N\], per bias.
    pub pair_force: Vec<Vec<f64>>,
    /// The pair's M_z \[N·m\] at d_cg, per bias.
    pub pair_moment: Vec<Vec<f64>>,
    /// Period means of f_y \[N\], per bias.
    pub mean_fin_force: Vec<f64>,
    /// Period means of m_y \[N·m\], per bias.
    pub mean_fin_moment: Vec<f64>,
}

/// The paper's CFD tables (dimensionless coefficients, as printed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CfdTables {
    /// Table 1: (bias \[deg\], mean C_Y, mean C_M).
    pub mean_coefficients: Vec<[f64; 3]>,
    /// Table 2: harmonic n and four coefficients (force ×2, moment ×2) at β = 0°.
    pub harmonics_bias_0: Vec<[f64; 5]>,
    /// Table 3: the same at β = 20°.
    pub harmonics_bias_20: Vec<[f64; 5]>,
}

impl Default for CfdTables {
    fn default() -> Self {
        CfdTables {
            mean_coefficients: vec![[0.0, 0.0, 0.0], [10.0, 1.52, -0.14], [20.0, 2.74, -0.26]],
            harmonics_bias_0: vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [1.0, -5.62, -5.16, 0.90, 1.11],
                [2.0, 0.08, -0.05, -0.01, 0.0],
                [3.0, -1.31, 0.8, -0.17, 0.0],
                [4.0, 0.09, -0.02, -0.01, 0.01],
            ],
            harmonics_bias_20: vec![
                [0.0, 2.74, 0.0, -0.26, 0.0],
                [1.0, -6.75, -4.98, 0.75, 0.65],
                [2.0, -0.68, 2.54, 0.01, -0.14],
                [3.0, -1.1, 0.63, -0.13, 0.04],
                [4.0, 0.15, 0.14, -0.03, 0.04],
            ],
        }
    }
}

/// Figures of merit of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseMetrics {
    /// Largest |β| \[deg\].
    pub max_abs_bias_deg: f64,
    /// Largest |F_y| of the pair \[N\].
    pub max_abs_force_pair: f64,
    /// Largest |M_z| of the pair \[N·m\].
    pub max_abs_moment_pair: f64,
    /// Largest |f_y| of one fin \[N\].
    pub max_abs_force_fin: f64,
    /// Largest |m_y| of one fin \[N·m\].
    pub max_abs_moment_fin: f64,
    /// Largest distance of the intersample heading from the line through the samples, after
    /// the first two samples \[deg\].
    pub intersample_deg: f64,
    /// Largest sideslip angle of the vehicle's mean motion, atan(|v̄|/U) with v̄ the mean of v
    /// over each whole fin period \[deg\]: what the small-motion question is about.
    pub max_mean_sideslip_deg: f64,
    /// Largest instantaneous sideslip angle atan(|v|/U), the fin-period oscillation included
    /// \[deg\].
    pub max_instantaneous_sideslip_deg: f64,
    /// Largest |r̄| of the fin-period means of r \[deg/s\].
    pub max_mean_yaw_rate_degps: f64,
    /// Largest instantaneous |r| \[deg/s\].
    pub max_abs_yaw_rate_degps: f64,
    /// Step response (optimal cases).
    pub step: Option<CaseStep>,
    /// Tracking (inverse cases).
    pub tracking: Option<TrackingFigures>,
}

/// Step-response figures of a case, in degrees: the crate's step figures
/// ([`crate::sim::step::StepFigures`], the one definition, settling rule included) that the
/// report shows, with the set point and the intersample mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseStep {
    /// Set point \[deg\].
    pub setpoint_deg: f64,
    /// ±2 % settling time of the intersample heading \[s\].
    pub settling_time: Option<f64>,
    /// Largest heading opposite to the set point \[deg\].
    pub wrong_way_deg: f64,
    /// First-sample heading y\[1\] \[deg\].
    pub first_sample_deg: f64,
    /// Overshoot \[deg\].
    pub overshoot_deg: f64,
    /// Peak-to-peak heading over the last 5 s \[deg\].
    pub ripple_deg: f64,
    /// Largest |ψ\[k\] − ψ*| over the samples of the last 5 s \[deg\].
    pub terminal_sample_error_deg: f64,
    /// Mean of the intersample heading over the whole fin periods of the last 5 s \[deg\].
    pub intersample_mean_deg: f64,
}

/// Tracking figures, in degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrackingFigures {
    /// First sample counted (the relative degree).
    pub from_sample: usize,
    /// max |y_a\[k\] − y_r\[k\]| \[deg\].
    pub sample_error_deg: f64,
    /// max |ψ(t) − y_r(t)| over t ≥ `from_sample`·T* \[deg\].
    pub heading_error_deg: f64,
    /// max |ψ(t) − y_r(t)| over the whole run, the initial intervals included \[deg\].
    pub heading_error_run_deg: f64,
    /// max |ψ(t) − y_a(t)| over the whole run \[deg\].
    pub modified_output_gap_deg: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled v over the last reference period.
    pub v_sinusoid_r2: f64,
    /// R² of a sinusoid at ω_r fitted to the sampled r over the last reference period.
    pub r_sinusoid_r2: f64,
}

/// One simulated case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CaseResult {
    /// The case as specified.
    pub spec: CaseSpec,
    /// T* \[s\].
    pub sample_period_s: f64,
    /// The design point.
    pub design: DesignSummary,
    /// Largest zero modulus.
    pub max_zero_modulus: f64,
    /// Largest distance from a zero the paper prints to the nearest zero computed here
    /// (`None` when the case gives none).
    pub paper_zero_error: Option<f64>,
    /// Closed-loop poles of this case's controller.
    pub closed_loop_poles: Vec<Cx>,
    /// Why the controller could not be designed, if so.
    pub failure: Option<String>,
    /// Figures of merit (absent when the controller failed).
    pub metrics: Option<CaseMetrics>,
    /// Where the case leaves the model's validity or hides something, as numbers.
    pub flags: Vec<Flag>,
    /// The time response as drawn (absent when the controller failed).
    pub trace: Option<Trace>,
    /// Frequency response of this case's loop, broken at the fin input β (the LQR loop
    /// L = K_a (zI − A_a)⁻¹ B_a for optimal cases, the inverse controller's feedback loop
    /// L = K (zI − A_d)⁻¹ B_d for inverse cases), on [`LOOP_RESPONSE_POINTS`] log-spaced
    /// frequencies up to π/T* plus the margins' frequencies; absent when the controller failed
    /// or the `margins` section is not drawn. Its margins are [`CaseResult::loop_margins`].
    #[serde(default)]
    pub loop_response: Option<FrequencyResponse>,
}

/// Log-spaced frequencies of a case's loop response, over [`LOOP_RESPONSE_DECADES`] decades
/// below π/T*.
pub const LOOP_RESPONSE_POINTS: usize = 300;
/// Decades below π/T* where a case's loop response starts.
pub const LOOP_RESPONSE_DECADES: f64 = 2.5;

impl CaseResult {
    /// The margins of this case's loop, broken at β: `design.margins` (LQR) for an optimal
    /// case, `design.inverse.margins` for an inverse one.
    pub fn loop_margins(&self) -> Option<&Margins> {
        match self.spec.controller {
            ControllerKind::Optimal => self.design.margins.as_ref(),
            ControllerKind::Inverse => self.design.inverse.margins.as_ref(),
        }
    }

    /// The sampled-data delay margin of the same loop, where the margins section computed it.
    pub fn loop_sampled_delay(&self) -> Option<&margins::SampledDelayMargin> {
        match self.spec.controller {
            ControllerKind::Optimal => self.design.sampled_delay_margin.as_ref(),
            ControllerKind::Inverse => self.design.inverse.sampled_delay_margin.as_ref(),
        }
    }
}

/// L(e^{jωT*}) on a log grid up to π/T* with every finite margin frequency in (0, π/T*]
/// added, so that the crossovers and peaks lie on the drawn curve; points where L is not
/// finite are left out (stored results hold no NaN or ∞).
fn loop_response(l: &LoopTransfer, m: &Margins) -> FrequencyResponse {
    let nyquist = l.nyquist_rad_s();
    let mut omega = margins::log_grid(
        nyquist * 10f64.powf(-LOOP_RESPONSE_DECADES),
        nyquist,
        LOOP_RESPONSE_POINTS,
    );
    let lowest = omega[0];
    omega.extend(
        [
            m.gain_crossover_rad_s,
            m.phase_crossover_lower_rad_s,
            m.phase_crossover_upper_rad_s,
            m.pm_over_crossover_rad_s,
            Some(m.disk_margin_rad_s),
            Some(m.sensitivity_peak_rad_s),
            Some(m.complementary_sensitivity_peak_rad_s),
        ]
        .into_iter()
        .flatten()
        .filter(|w| *w > lowest && *w <= nyquist),
    );
    omega.sort_by(f64::total_cmp);
    omega.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * *b);
    let r = margins::frequency_response(l, &omega);
    let keep: Vec<bool> = (0..r.omega_rad_s.len())
        .map(|i| {
            [
                r.re[i],
                r.im[i],
                r.magnitude[i],
                r.phase_deg[i],
                r.sensitivity[i],
                r.complementary_sensitivity[i],
            ]
            .iter()
            .all(|v| v.is_finite())
        })
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&keep)
            .filter_map(|(x, k)| k.then_some(*x))
            .collect()
    };
    FrequencyResponse {
        omega_rad_s: pick(&r.omega_rad_s),
        re: pick(&r.re),
        im: pick(&r.im),
        magnitude: pick(&r.magnitude),
        phase_deg: pick(&r.phase_deg),
        sensitivity: pick(&r.sensitivity),
        complementary_sensitivity: pick(&r.complementary_sensitivity),
    }
}

/// Sideslip above which the linear small-motion model is in doubt \[deg\].
pub const SIDESLIP_LIMIT_DEG: f64 = 10.0;
/// Largest bias of the CFD data the fin model is fitted to \[deg\].
pub const CFD_BIAS_LIMIT_DEG: f64 = 20.0;
/// Fraction of [`CFD_BIAS_LIMIT_DEG`] from which a bias is near the edge of the data.
pub const CFD_NEAR: f64 = 0.75;
/// Offset of the intersample mean from the set point worth saying \[deg\].
pub const MEAN_OFFSET_DEG: f64 = 0.05;
/// Distance from the stabilizability line worth saying \[m\].
pub const STABILIZABILITY_NEAR_M: f64 = 0.05;

/// Something a reader of a case must know, with its numbers (the report words it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "flag", rename_all = "snake_case")]
pub enum Flag {
    /// The mean motion's sideslip leaves the small-motion model.
    Sideslip {
        /// Largest atan(|v̄|/U) of the fin-period means of v \[deg\].
        max_mean_deg: f64,
        /// Largest instantaneous atan(|v|/U), fin-period oscillation included \[deg\].
        max_instantaneous_deg: f64,
        /// Largest |r̄| of the fin-period means of r \[deg/s\].
        max_mean_yaw_rate_degps: f64,
        /// The limit \[deg\].
        limit_deg: f64,
    },
    /// |β| near or beyond the CFD data's largest bias.
    BiasOutsideData {
        /// Largest |β| \[deg\].
        max_deg: f64,
        /// The data's largest bias \[deg\].
        limit_deg: f64,
    },
    /// The intersample heading's mean sits off the set point while the samples are on it.
    MeanOffset {
        /// The intersample mean over the last 5 s \[deg\].
        mean_deg: f64,
        /// The set point \[deg\].
        setpoint_deg: f64,
    },
    /// The design point is near where the unstable mode becomes unreachable.
    NearUnreachable {
        /// d_cg of the line \[m\].
        line_m: f64,
        /// The design point's distance from it \[m\].
        distance_m: f64,
    },
}

/// Runs a paper study.
pub fn run(
    name: &str,
    title: &str,
    model: &ModelSpec,
    study: &PaperStudy,
) -> crate::Result<PaperResults> {
    let plant = model.vehicle.model()?;
    let eig = crate::eig::eigenvalues(&nalgebra::DMatrix::from_column_slice(
        3,
        3,
        plant.A.as_slice(),
    ))
    .unwrap_or_default();
    let mut poles: Vec<Cx> = eig.iter().map(|&z| z.into()).collect();
    poles.sort_by(|a, b| b.re.total_cmp(&a.re));
    let model_data = ModelData {
        vehicle: model.vehicle.clone(),
        a: std::array::from_fn(|i| std::array::from_fn(|j| plant.A[(i, j)])),
        b0: std::array::from_fn(|i| std::array::from_fn(|j| plant.B0[(i, j)])),
        directionally_unstable: poles.iter().any(|p| p.re > 1e-12),
        unstable_poles: poles.iter().filter(|p| p.re > 1e-12).copied().collect(),
        open_loop_poles: poles,
    };
    let simulated = study
        .cases
        .iter()
        .map(|c| run_case(model, study, c, true))
        .collect::<crate::Result<Vec<_>>>()?;
    let probe_specs: Vec<CaseSpec> = if study.sections.contains(&Section::Claims) {
        claims::PROBES
            .iter()
            .filter(|(k, _)| !study.cases.iter().any(|c| same_case(c, k)))
            .map(|(k, duration)| CaseSpec {
                name: format!(
                    "probe-{}-{}hz-dcg{}-ns{}",
                    k.controller.label(),
                    k.freq,
                    k.d_cg,
                    k.n_s
                ),
                figure: String::new(),
                controller: k.controller,
                freq: k.freq,
                d_cg: k.d_cg,
                n_s: k.n_s,
                duration: *duration,
                weights: None,
                tracking: Vec::new(),
                paper_zeros: Vec::new(),
            })
            .collect()
    } else {
        Vec::new()
    };
    let probed = probe_specs
        .iter()
        .map(|c| run_case(model, study, c, false))
        .collect::<crate::Result<Vec<_>>>()?;
    let evidence: Vec<Evidence> = simulated
        .iter()
        .chain(&probed)
        .map(|(case, resp, setpoint)| Evidence {
            case,
            response: resp.as_ref(),
            setpoint: *setpoint,
            omega_r: study.reference.omega_r,
            zero_bias_fin: zero_bias_peaks(&model.fins, case.spec.freq),
        })
        .collect();
    let claims = claims::evaluate(&evidence);
    let claims_left_out = claims::left_out(&evidence);
    drop(evidence);
    let cases: Vec<CaseResult> = simulated.into_iter().map(|(c, _, _)| c).collect();
    let probes: Vec<CaseResult> = probed.into_iter().map(|(c, _, _)| c).collect();
    let tuning = if study.sections.contains(&Section::Tuning) {
        study
            .tune
            .iter()
            .map(|t| run_tuning(model, t))
            .collect::<crate::Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    let output_feedback = if study.sections.contains(&Section::OutputFeedback) {
        Some(super::output_feedback::run(
            model,
            &study.output_feedback.clone().unwrap_or_default(),
            &study.cases,
            study.setpoint_deg,
            &study.reference,
            study.simulation.points_per_period,
        )?)
    } else {
        None
    };
    Ok(PaperResults {
        output_feedback,
        name: name.to_string(),
        title: title.to_string(),
        sections: study.sections.clone(),
        points_per_period: study.simulation.points_per_period,
        model: model_data,
        fin_forcing: fin_forcing(model, &study.fin_forcing),
        cfd_tables: CfdTables::default(),
        cases,
        probes,
        claims,
        claims_left_out,
        tuning,
    })
}

/// Largest |f_y| and |m_y| of one fin over a fin period at `freq` with β = 0 (1024 points).
fn zero_bias_peaks(fins: &crate::fin::FinData, freq: f64) -> [f64; 2] {
    const POINTS: usize = 1024;
    (0..POINTS).fold([0.0f64; 2], |m, i| {
        let t = i as f64 / (POINTS as f64 * freq);
        [
            m[0].max(fins.force(freq, t, 0.0).abs()),
            m[1].max(fins.moment(freq, t, 0.0).abs()),
        ]
    })
}

fn same_case(c: &CaseSpec, k: &CaseKey) -> bool {
    c.controller == k.controller
        && (c.freq - k.freq).abs() < 1e-9
        && (c.d_cg - k.d_cg).abs() < 1e-9
        && c.n_s == k.n_s
}

fn run_tuning(model: &ModelSpec, t: &TuneSpec) -> crate::Result<TuningResult> {
    let plant = model.vehicle.model()?;
    let fins = &model.fins;
    let point = DesignSpec {
        vehicle: model.vehicle.clone(),
        fins: fins.clone(),
        freq: t.freq,
        d_cg: t.d_cg,
        n_s: t.n_s,
        weights: model.weights,
        tracking: Vec::new(),
    };
    let outcome = tune::tune(&point, &t.specs, &t.settings)?;
    let hybrid = HybridPlant::new(
        &plant,
        fins,
        t.freq,
        t.n_s,
        t.d_cg,
        t.settings.points_per_period,
    )?;
    let discrete = crate::discretize::discretize(&plant, fins, t.freq, t.n_s, t.d_cg)?;
    type Step = Option<(lqr::LqrDesign, StepFigures, TimeResponse)>;
    let step_spec = t.specs.step(&t.settings);
    let step = |w: &LqrWeights| -> crate::Result<Step> {
        match lqr::design(&discrete, w) {
            Ok(d) => {
                let (f, r) = tune::step_response(&hybrid, &d, &step_spec)?;
                Ok(Some((d, f, r)))
            }
            Err(_) => Ok(None),
        }
    };
    let reference = step(&model.weights)?;
    // Infeasible specs: nothing was tuned, so there is no tuned step to draw.
    let tuned = if outcome.status == tune::TuneStatus::Infeasible {
        None
    } else {
        step(&outcome.weights())?
    };
    let drawn = tuned.is_some() && reference.is_some();
    let robust = match &t.robust {
        Some(r) => Some(tune::tune_robust(&point, &t.specs, &t.settings, r)?),
        None => None,
    };
    let robust_trace = match &robust {
        Some(r) if tuned.is_some() => {
            step(&r.robust.weights())?.map(|(_, _, resp)| Trace::of(&resp))
        }
        _ => None,
    };
    Ok(TuningResult {
        spec: t.clone(),
        outcome,
        reference_weights: model.weights,
        reference_gain: reference
            .as_ref()
            .map(|(d, _, _)| std::array::from_fn(|i| d.gain[i])),
        reference_poles: reference.as_ref().map_or(Vec::new(), |(d, _, _)| {
            d.closed_loop_poles.iter().map(|&z| z.into()).collect()
        }),
        reference: reference.as_ref().map(|(_, f, _)| *f),
        reference_spectral_radius: reference.as_ref().map(|(d, _, _)| d.spectral_radius()),
        reference_margins: reference
            .as_ref()
            .map(|(d, _, _)| margins::of_lqr(d, &discrete)),
        tuned_trace: tuned.filter(|_| drawn).map(|(_, _, r)| Trace::of(&r)),
        reference_trace: reference.filter(|_| drawn).map(|(_, _, r)| Trace::of(&r)),
        robust,
        robust_trace,
    })
}

fn fin_forcing(model: &ModelSpec, spec: &FinForcingSpec) -> FinForcingData {
    let fins = &model.fins;
    let n = 200;
    let phase: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let tf = 1.0 / spec.freq;
    let mut out = FinForcingData {
        freq: spec.freq,
        d_cg: spec.d_cg,
        bias_deg: spec.bias_deg.clone(),
        phase: phase.clone(),
        fin_force: Vec::new(),
        fin_moment: Vec::new(),
        pair_force: Vec::new(),
        pair_moment: Vec::new(),
        mean_fin_force: Vec::new(),
        mean_fin_moment: Vec::new(),
    };
    for &b in &spec.bias_deg {
        let beta = b.to_radians();
        let f: Vec<f64> = phase
            .iter()
            .map(|p| fins.force(spec.freq, p * tf, beta))
            .collect();
        let m: Vec<f64> = phase
            .iter()
            .map(|p| fins.moment(spec.freq, p * tf, beta))
            .collect();
        out.pair_force.push(f.iter().map(|x| 2.0 * x).collect());
        out.pair_moment.push(
            f.iter()
                .zip(&m)
                .map(|(f, m)| 2.0 * (spec.d_cg * f + m))
                .collect(),
        );
        // The constant Fourier term is the period mean.
        out.mean_fin_force.push(fins.f_c[0] + beta * fins.f_b[0]);
        out.mean_fin_moment.push(fins.m_c[0] + beta * fins.m_b[0]);
        out.fin_force.push(f);
        out.fin_moment.push(m);
    }
    out
}

/// A case, its full-resolution response and its set point \[rad\]; `draw` keeps its trace.
fn run_case(
    model: &ModelSpec,
    study: &PaperStudy,
    c: &CaseSpec,
    draw: bool,
) -> crate::Result<(CaseResult, Option<TimeResponse>, Option<f64>)> {
    let weights = c.weights.unwrap_or(model.weights);
    let spec = DesignSpec {
        vehicle: model.vehicle.clone(),
        fins: model.fins.clone(),
        freq: c.freq,
        d_cg: c.d_cg,
        n_s: c.n_s,
        weights,
        tracking: c.tracking.clone(),
    };
    let point = spec.analyze()?;
    let mut design = point.summary(&weights);
    if study.sections.contains(&Section::Margins) {
        point.add_sampled_delay_margins(&mut design, &spec.plant()?, &spec.fins);
    }
    let map = crate::discretize::PeriodMap::new(&spec.plant()?, &spec.fins, c.freq)?;
    design.stabilizability = crate::reachability::near(&map, c.n_s, c.d_cg, STABILIZABILITY_NEAR_M);
    let plant = HybridPlant::new(
        &spec.plant()?,
        &spec.fins,
        c.freq,
        c.n_s,
        c.d_cg,
        study.simulation.points_per_period,
    )?;
    let zeros = &design.zeros;
    let paper_zero_error = (!c.paper_zeros.is_empty()).then(|| {
        c.paper_zeros
            .iter()
            .map(|p| {
                zeros
                    .iter()
                    .map(|z| ((z.re - p).powi(2) + z.im.powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0f64, f64::max)
    });
    let mut result = CaseResult {
        spec: c.clone(),
        sample_period_s: point.model.period,
        max_zero_modulus: zeros.iter().map(|z| z.modulus).fold(0.0, f64::max),
        paper_zero_error,
        design,
        closed_loop_poles: Vec::new(),
        failure: None,
        metrics: None,
        flags: Vec::new(),
        trace: None,
        loop_response: None,
    };
    if study.sections.contains(&Section::Margins) {
        let l = match c.controller {
            ControllerKind::Optimal => point
                .lqr
                .as_ref()
                .ok()
                .map(|d| margins::lqr_loop(d, &point.model)),
            ControllerKind::Inverse => point
                .inverse
                .as_ref()
                .ok()
                .map(|d| margins::inverse_loop(d, &point.model)),
        };
        if let (Some(l), Some(m)) = (l, result.loop_margins()) {
            result.loop_response = Some(loop_response(&l, m));
        }
    }
    let mut setpoint = None;
    let response = match c.controller {
        ControllerKind::Optimal => match &point.lqr {
            Ok(lqr) => {
                let step = study.case_step(c);
                setpoint = Some(step.setpoint());
                result.closed_loop_poles =
                    lqr.closed_loop_poles.iter().map(|&z| z.into()).collect();
                let mut ctrl = LqrController::new(lqr, step.setpoint());
                Some(plant.simulate(&mut ctrl, step.horizon)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
        ControllerKind::Inverse => match &point.inverse {
            Ok(inv) => {
                result.closed_loop_poles = inv
                    .closed_loop_poles(&point.model)
                    .iter()
                    .map(|&z| z.into())
                    .collect();
                let samples = (c.duration / point.model.period).ceil() as usize + 1;
                let mut ctrl = InverseController::with_generator(
                    &point.model,
                    inv,
                    &study.reference.generator(),
                    samples,
                );
                Some(plant.simulate(&mut ctrl, c.duration)?)
            }
            Err(e) => {
                result.failure = Some(e.to_string());
                None
            }
        },
    };
    if let Some(resp) = &response {
        let from = result.design.inverse.relative_degree.unwrap_or(1);
        let m = case_metrics(study, c, &plant, model.vehicle.u, resp, setpoint, from);
        result.flags = flags(&m, &result.design);
        result.metrics = Some(m);
        if draw {
            result.trace = Some(Trace::with_cycles(resp, 1.0 / c.freq));
        }
    }
    Ok((result, response, setpoint))
}

fn flags(m: &CaseMetrics, design: &DesignSummary) -> Vec<Flag> {
    let mut out = Vec::new();
    if m.max_mean_sideslip_deg > SIDESLIP_LIMIT_DEG {
        out.push(Flag::Sideslip {
            max_mean_deg: m.max_mean_sideslip_deg,
            max_instantaneous_deg: m.max_instantaneous_sideslip_deg,
            max_mean_yaw_rate_degps: m.max_mean_yaw_rate_degps,
            limit_deg: SIDESLIP_LIMIT_DEG,
        });
    }
    if m.max_abs_bias_deg > CFD_NEAR * CFD_BIAS_LIMIT_DEG {
        out.push(Flag::BiasOutsideData {
            max_deg: m.max_abs_bias_deg,
            limit_deg: CFD_BIAS_LIMIT_DEG,
        });
    }
    if let Some(s) = &m.step
        && (s.intersample_mean_deg - s.setpoint_deg).abs() > MEAN_OFFSET_DEG
    {
        out.push(Flag::MeanOffset {
            mean_deg: s.intersample_mean_deg,
            setpoint_deg: s.setpoint_deg,
        });
    }
    if let Some(st) = &design.stabilizability {
        out.push(Flag::NearUnreachable {
            line_m: st.unreachable_d_cg_m,
            distance_m: st.distance_m,
        });
    }
    out
}

/// Figures of merit; tracking errors count from sample `tracking_from` (the relative degree).
fn case_metrics(
    study: &PaperStudy,
    c: &CaseSpec,
    plant: &HybridPlant,
    u: f64,
    resp: &TimeResponse,
    setpoint: Option<f64>,
    tracking_from: usize,
) -> CaseMetrics {
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // The vehicle's mean motion: the fin-period means the envelope panels draw.
    let t_end = resp.t.last().copied().unwrap_or(0.0);
    let max_abs_mean = |y: &[f64]| {
        crate::trace::period_stats(&resp.t, y, 1.0 / c.freq, 0.0, t_end)
            .iter()
            .fold(0.0f64, |m, s| m.max(s[0].abs()))
    };
    // One fin: f_y = F_y / 2, m_y = M_z / 2 − d_cg f_y.
    let fin_moment = resp.m_z.iter().zip(&resp.f_y).fold(0.0f64, |m, (mz, fy)| {
        m.max((mz / 2.0 - c.d_cg * fy / 2.0).abs())
    });
    let mut out = CaseMetrics {
        max_abs_bias_deg: max_abs(&resp.beta).to_degrees(),
        max_abs_force_pair: max_abs(&resp.f_y),
        max_abs_moment_pair: max_abs(&resp.m_z),
        max_abs_force_fin: max_abs(&resp.f_y) / 2.0,
        max_abs_moment_fin: fin_moment,
        intersample_deg: step::intersample_deviation(resp, 2.0 * resp.period).to_degrees(),
        max_mean_sideslip_deg: (max_abs_mean(&resp.v) / u).atan().to_degrees(),
        max_instantaneous_sideslip_deg: (max_abs(&resp.v) / u).atan().to_degrees(),
        max_mean_yaw_rate_degps: max_abs_mean(&resp.r).to_degrees(),
        max_abs_yaw_rate_degps: max_abs(&resp.r).to_degrees(),
        step: None,
        tracking: None,
    };
    if let Some(sp) = setpoint {
        let m = study.case_step(c).measure(plant, resp);
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let stats =
            crate::trace::period_stats(&resp.t, &resp.psi, 1.0 / c.freq, t_end - 5.0, t_end);
        let mean = stats.iter().map(|s| s[0]).sum::<f64>() / stats.len().max(1) as f64;
        out.step = Some(CaseStep {
            setpoint_deg: sp.to_degrees(),
            settling_time: m.settling_time,
            wrong_way_deg: m.wrong_way_deg,
            first_sample_deg: m.first_sample_deg,
            overshoot_deg: m.overshoot_deg,
            ripple_deg: m.ripple_deg,
            terminal_sample_error_deg: m.terminal_sample_error_deg,
            intersample_mean_deg: mean.to_degrees(),
        });
    } else if let Some(m) = TrackingMetrics::measure(resp, tracking_from) {
        let omega = study.reference.omega_r;
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let window = if omega > 0.0 { 2.0 * PI / omega } else { t_end };
        let t_from = (t_end - window).max(0.0);
        // At the samples the fin-period oscillation is aliased to a constant: the fit judges
        // the slow motion the paper describes.
        let (st, sv, sr) = (&resp.samples.t, &resp.samples.v, &resp.samples.r);
        let whole = TrackingMetrics::measure(resp, 0).map_or(0.0, |w| w.heading_error);
        let gap = resp.y_a.as_ref().map_or(0.0, |ya| {
            resp.psi
                .iter()
                .zip(ya)
                .fold(0.0f64, |m, (p, a)| m.max((p - a).abs()))
        });
        out.tracking = Some(TrackingFigures {
            from_sample: m.from_sample,
            sample_error_deg: m.sample_error.to_degrees(),
            heading_error_deg: m.heading_error.to_degrees(),
            heading_error_run_deg: whole.to_degrees(),
            modified_output_gap_deg: gap.to_degrees(),
            v_sinusoid_r2: metrics::sinusoid_fit_r2(st, sv, omega, t_from),
            r_sinusoid_r2: metrics::sinusoid_fit_r2(st, sr, omega, t_from),
        });
    }
    out
}
