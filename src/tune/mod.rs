//! Constrained tuning of the LQR weights (diagonal Q, μ) from step-response specs.
//!
//! A designer states specs for the heading set-point step: settle within ±`band` of the set
//! point by T seconds, keep |β| ≤ B, swing the wrong way by at most U, keep the closed-loop
//! pole radius ≤ R. Every spec is judged on the intersample heading of the hybrid
//! simulation, with the step and the settling rule of [`crate::sim::step`]: a settling time
//! counts only if the heading then stays in the band for at least the ripple window before
//! the horizon ends, so `settle_s` is imposed from the earlier of T and that latest time.
//!
//! The method is convex optimization, in three steps, each a Clarabel LP or QP:
//!
//! 1. **What any controller can do.** The heading at every intersample point is affine in the
//!    bias sequence β₁, β₂, … (β₀ = 0: the integral controller starts from rest). The specs on
//!    the simulated horizon are then linear constraints on that sequence. If the LP is
//!    infeasible no controller switching every T* can meet them; the LPs with one spec freed
//!    give the nearest achievable value of each (the smallest max |β| for the requested
//!    settling time, the fastest settling for the requested |β|, …), which names the binding
//!    spec.
//! 2. **Inverse LQR.** A smooth bias sequence meeting the specs with margin (a QP) is fitted
//!    by a gain K (least squares on β_k = −K x_a\[k\]); the weights whose LQR gain best
//!    reproduces K come from the optimality condition B_aᵀ P (A_a − B_a K) = μ K, linear in
//!    (q, μ) once P = Σ qᵢ Pᵢ + μ P_K is written with the Stein solutions Pᵢ
//!    (a non-negative least-squares QP, μ = 1).
//! 3. **Refinement on the true response.** From those weights, the starting weights and the
//!    starting weights scaled by 10⁻³ and 10³ (best first, the others only while the margin is
//!    not reached), a trust-region sequence of LPs in log q lowers the largest normalized spec
//!    violation of the LQR closed loop (heading at every intersample point, every bias, the
//!    pole radius), linearized by finite differences, until every spec holds with the
//!    requested margin or no step improves.
//!
//! Before step 1, a settling spec is checked against the periodic steady state at ψ*
//! ([`SteadyState`]): if the heading swings out of the band there even with the transient
//! gone, no loop with integral action settles and `settle_s` is binding with that reason.
//!
//! The returned design is the best, by the merit of the `verdict` module, of every design the run
//! judged: every point of the global stage, every trial step of each refinement, of the
//! relaxation bisection (which loosens every spec by λ of its scale, the margin specs
//! included) and of the polish. When the specs cannot all be met it is the incumbent of
//! smallest largest normalized violation, never worse than a design the run passed through.
//!
//! The returned gain is always the DARE gain of the returned weights.
//!
//! Here: the specs, settings, outcome and the entry point [`tune`]. `grid` holds the step on
//! the output-point grid (the shared evaluator of [`crate::sim::affine`]), `limits` the specs
//! as constraint rows, `bias_lp` step 1, `inverse_lqr` step 2, `refine` step 3.

mod baseline;
mod bias_lp;
mod global;
mod grid;
mod inverse_lqr;
mod limits;
mod refine;
pub mod robust;
mod sobol;
mod verdict;

pub use baseline::{RandomSearch, random_search};
pub use inverse_lqr::inverse_lqr;
pub use robust::{Objective, RobustTuneOutcome, RobustTuneStatus, RobustTuning, tune_robust};
pub use sobol::sobol;
pub use verdict::MET_TOLERANCE;

use serde::{Deserialize, Serialize};

use crate::analysis::{Cx, DesignSpec};
use crate::control::lqr::{self, LqrController, LqrDesign, LqrWeights};
use crate::discretize::{DiscreteModel, discretize};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::margins::Margins;
use crate::sim::affine::SteadyState;
use crate::sim::step::{DEFAULT_BAND, DEFAULT_RIPPLE_WINDOW, StepFigures, StepSpec, field_path};
use crate::sim::{HybridPlant, TimeResponse};
use bias_lp::BiasLp;
use global::{Candidate, Judge};
use grid::Grid;
use inverse_lqr::fit_gain;
use limits::Limits;
use refine::Evaluator;
use verdict::{Achieved, Merit, judge, meets};

/// The specs of a tuning problem; a spec left out is not imposed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct TuneSpecs {
    /// Heading step ψ* \[deg\].
    pub step_deg: f64,
    /// Settling band, a fraction of |ψ*| (0.02 is ±2 %).
    pub band: f64,
    /// Settle into the band by this time \[s\].
    pub settle_s: Option<f64>,
    /// Largest |β| \[deg\].
    pub max_bias_deg: Option<f64>,
    /// Largest heading excursion opposite to the step \[deg\].
    pub max_undershoot_deg: Option<f64>,
    /// Largest closed-loop pole modulus.
    pub pole_radius: Option<f64>,
    /// Smallest phase margin of the LQR loop L(z) = K_a (zI − A_a)⁻¹ B_a, broken at the fin
    /// input β \[deg\] ([`crate::margins`]).
    pub min_phase_margin_deg: Option<f64>,
    /// Smallest symmetric disk margin α of that loop.
    pub min_disk_margin: Option<f64>,
}

impl Default for TuneSpecs {
    fn default() -> Self {
        TuneSpecs {
            step_deg: StepSpec::default().setpoint_deg,
            band: DEFAULT_BAND,
            settle_s: None,
            max_bias_deg: None,
            max_undershoot_deg: None,
            pole_radius: None,
            min_phase_margin_deg: None,
            min_disk_margin: None,
        }
    }
}

impl TuneSpecs {
    /// The step these specs are judged on, over the horizon and resolution of `settings`.
    pub fn step(&self, settings: &TuneSettings) -> StepSpec {
        StepSpec {
            setpoint_deg: self.step_deg,
            band: self.band,
            ripple_window: DEFAULT_RIPPLE_WINDOW,
            horizon: settings.duration,
            points_per_period: settings.points_per_period,
        }
    }

    /// Checks the values; `prefix` names the fields in messages (e.g. `tune[0].specs`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let field = |name: &str| field_path(prefix, name);
        check_finite(&field("step_deg"), self.step_deg)?;
        if self.step_deg == 0.0 {
            return Err(Error::invalid(field("step_deg"), 0, "must not be zero"));
        }
        check_positive(&field("band"), self.band)?;
        if self.band >= 1.0 {
            return Err(Error::invalid(field("band"), self.band, "must be below 1"));
        }
        if let Some(t) = self.settle_s {
            check_positive(&field("settle_s"), t)?;
        }
        if let Some(b) = self.max_bias_deg {
            check_positive(&field("max_bias_deg"), b)?;
        }
        if let Some(u) = self.max_undershoot_deg {
            check_finite(&field("max_undershoot_deg"), u)?;
            if u < 0.0 {
                return Err(Error::invalid(
                    field("max_undershoot_deg"),
                    u,
                    "must be non-negative",
                ));
            }
        }
        if let Some(r) = self.pole_radius {
            check_positive(&field("pole_radius"), r)?;
            if r >= 1.0 {
                return Err(Error::invalid(
                    field("pole_radius"),
                    r,
                    "must be below 1 (a stable loop)",
                ));
            }
        }
        if let Some(p) = self.min_phase_margin_deg {
            check_positive(&field("min_phase_margin_deg"), p)?;
            if p >= 180.0 {
                return Err(Error::invalid(
                    field("min_phase_margin_deg"),
                    p,
                    "must be below 180°",
                ));
            }
        }
        if let Some(a) = self.min_disk_margin {
            check_positive(&field("min_disk_margin"), a)?;
            if a >= 2.0 {
                return Err(Error::invalid(
                    field("min_disk_margin"),
                    a,
                    "must be below 2 (α = 2 already tolerates any gain increase)",
                ));
            }
        }
        if self.settle_s.is_none()
            && self.max_bias_deg.is_none()
            && self.max_undershoot_deg.is_none()
            && self.pole_radius.is_none()
            && self.min_phase_margin_deg.is_none()
            && self.min_disk_margin.is_none()
        {
            return Err(Error::invalid(
                field("specs"),
                "none",
                "give at least one of settle_s, max_bias_deg, max_undershoot_deg, pole_radius, \
                 min_phase_margin_deg, min_disk_margin",
            ));
        }
        Ok(())
    }
}

/// Numerical settings of the tuner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct TuneSettings {
    /// Simulated time of the step \[s\]; the specs are judged over it.
    pub duration: f64,
    /// Intersample points per fin period.
    pub points_per_period: usize,
    /// Margin the refinement aims for on every spec, as a fraction of its scale (0.05: a
    /// bias limit of 1.2° is aimed at 1.14°).
    pub margin: f64,
    /// Trust-region LP steps at most, per start.
    pub max_iterations: usize,
    /// Points of the global stage over the whole weight space (a Sobol sequence in log q).
    pub global_points: usize,
    /// Points of the global stage around each of its best few points.
    pub zoom_points: usize,
    /// Points of each of the four shrinking boxes of the final polish (0: none).
    pub polish_points: usize,
    /// The LQR weight family searched: diagonal Q, or also a full positive definite Q.
    pub family: Family,
}

impl Default for TuneSettings {
    fn default() -> Self {
        TuneSettings {
            duration: 30.0,
            points_per_period: 20,
            margin: 0.05,
            max_iterations: 60,
            global_points: 2048,
            zoom_points: 256,
            polish_points: 256,
            family: Family::Diagonal,
        }
    }
}

/// The family of LQR weights, Q on x_a = (v, r, ψ, x_I) with μ = 1 (the gain depends on Q/μ
/// only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Diagonal Q = diag(q).
    #[default]
    Diagonal,
    /// Any positive definite Q = S M Mᵀ S (S = diag(√q), M unit lower triangular): the
    /// diagonal family first, then a refinement in all ten parameters from its best designs.
    Full,
}

impl TuneSettings {
    /// Checks the values; `prefix` names the fields in messages.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let field = |name: &str| field_path(prefix, name);
        check_positive(&field("duration"), self.duration)?;
        if self.duration > 600.0 {
            return Err(Error::invalid(
                field("duration"),
                self.duration,
                "must be at most 600 s",
            ));
        }
        if !(1..=200).contains(&self.points_per_period) {
            return Err(Error::invalid(
                field("points_per_period"),
                self.points_per_period,
                "must be between 1 and 200",
            ));
        }
        check_finite(&field("margin"), self.margin)?;
        if !(0.0..0.5).contains(&self.margin) {
            return Err(Error::invalid(
                field("margin"),
                self.margin,
                "must be in [0, 0.5)",
            ));
        }
        for (name, n) in [
            ("global_points", self.global_points),
            ("zoom_points", self.zoom_points),
            ("polish_points", self.polish_points),
        ] {
            if n > 1 << 20 {
                return Err(Error::invalid(field(name), n, "must be at most 1048576"));
            }
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(Error::invalid(
                field("max_iterations"),
                self.max_iterations,
                "must be between 1 and 1000",
            ));
        }
        Ok(())
    }
}

/// One spec as required and as achieved in the hybrid simulation (the margins: on the
/// returned design's loop).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SpecCheck {
    /// The requirement: an upper bound, or a lower bound for the `min_*` margin specs.
    pub required: f64,
    /// The value in the simulation; `None` for a settling time when the heading never
    /// settles.
    pub achieved: Option<f64>,
    /// Whether the requirement holds: achieved ≤ required + [`MET_TOLERANCE`]·max(1,
    /// |required|), so a value exactly at its bound is met.
    pub met: bool,
    /// Normalized distance from the requirement (≤ 0 where met): (achieved − required) /
    /// scale, the scale being the required settling time or |β|, max(U, band·|ψ*|) for the
    /// wrong-way swing and 1 − R for the pole radius; for a heading that never settles, the
    /// distance of settling at the end of the run plus one.
    #[serde(deserialize_with = "crate::store::f64_or_nan")]
    #[cfg_attr(
        feature = "schema",
        schemars(schema_with = "crate::store::f64_or_nan_schema")
    )]
    pub violation: f64,
}

impl SpecCheck {
    fn new(required: f64, achieved: Option<f64>) -> Self {
        SpecCheck {
            required,
            achieved,
            met: achieved.is_some_and(|a| meets(a, required)),
            violation: f64::NAN,
        }
    }

    /// A lower bound: met when the achieved value is at least the requirement (with the same
    /// tolerance); its violation is (required − achieved)/required, 1 when there is none.
    fn at_least(required: f64, achieved: Option<f64>) -> Self {
        SpecCheck {
            required,
            achieved,
            met: achieved.is_some_and(|a| meets(required, a)),
            violation: achieved.map_or(1.0, |a| (required - a) / required.abs().max(1e-12)),
        }
    }
}

/// The imposed specs, each as required and achieved.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SpecReport {
    /// Settling time \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_s: Option<SpecCheck>,
    /// Largest |β| \[deg\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_bias_deg: Option<SpecCheck>,
    /// Wrong-way swing \[deg\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_undershoot_deg: Option<SpecCheck>,
    /// Closed-loop pole radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pole_radius: Option<SpecCheck>,
    /// Phase margin of the LQR loop broken at β \[deg\] (a lower bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_phase_margin_deg: Option<SpecCheck>,
    /// Disk margin α of the LQR loop broken at β (a lower bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_disk_margin: Option<SpecCheck>,
}

impl SpecReport {
    /// All imposed specs hold.
    pub(crate) fn all_met(&self) -> bool {
        [
            self.settle_s,
            self.max_bias_deg,
            self.max_undershoot_deg,
            self.pole_radius,
            self.min_phase_margin_deg,
            self.min_disk_margin,
        ]
        .iter()
        .flatten()
        .all(|s| s.met)
    }

    /// (name, check) of the imposed specs, in a fixed order.
    pub fn entries(&self) -> Vec<(&'static str, SpecCheck)> {
        let mut out = Vec::new();
        for (name, s) in [
            ("settle_s", self.settle_s),
            ("max_bias_deg", self.max_bias_deg),
            ("max_undershoot_deg", self.max_undershoot_deg),
            ("pole_radius", self.pole_radius),
            ("min_phase_margin_deg", self.min_phase_margin_deg),
            ("min_disk_margin", self.min_disk_margin),
        ] {
            if let Some(s) = s {
                out.push((name, s));
            }
        }
        out
    }
}

/// A spec that no bias sequence can meet, with the nearest achievable value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BindingSpec {
    /// Which spec (`settle_s`, `max_bias_deg`, `max_undershoot_deg`).
    pub spec: String,
    /// The requirement.
    pub required: f64,
    /// The best value any bias sequence reaches with the other specs held; `None` when the
    /// other specs cannot be met together even with this one free.
    pub nearest_achievable: Option<f64>,
    /// For `settle_s` when the periodic steady state at ψ* leaves the band (no loop with
    /// integral action then settles): that state's largest |ψ̂ − ψ*| and the band, both \[deg\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_state: Option<SteadyStateLimit>,
}

/// The periodic steady state at ψ* against the settling band \[deg\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SteadyStateLimit {
    /// Largest |ψ̂ − ψ*| between samples in the steady state (`None`: no constant bias
    /// holds ψ*).
    pub deviation_deg: Option<f64>,
    /// Half-width of the band, band·|ψ*|.
    pub band_deg: f64,
}

/// How a tuning run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum TuneStatus {
    /// The returned weights meet every spec in the hybrid simulation.
    Met,
    /// Some bias sequence meets the specs, but no LQR weights were found that do; the
    /// returned weights are the best found.
    NotMet,
    /// No bias sequence switching every T* meets the specs on the simulated horizon, or
    /// settling is asked for where the periodic steady state at ψ* leaves the band.
    Infeasible,
    /// No weights tried give a stabilizing Riccati solution at this design point.
    NoStabilizingDesign,
}

/// The `format_version` of the `bauv tune --json` object ([`TuneOutcome`], as
/// [`crate::store::Versioned`]).
pub const TUNE_FORMAT_VERSION: &str = "1";

/// The outcome of [`tune`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TuneOutcome {
    /// How it ended.
    pub status: TuneStatus,
    /// Why there is no design (with [`TuneStatus::NoStabilizingDesign`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Diagonal of Q on x_a = (v, r, ψ, x_I).
    pub q: [f64; 4],
    /// The family of the returned weights (diagonal unless a full Q did better).
    pub family: Family,
    /// The whole of Q, row by row, when the returned weights are of the full family (then
    /// [`TuneOutcome::weights`] holds only its diagonal).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub q_matrix: Option<[[f64; 4]; 4]>,
    /// Weight μ on β².
    pub mu: f64,
    /// K = the DARE gain of (q, μ), β = −K x_a (`None` without a stabilizing solution).
    pub gain: Option<[f64; 4]>,
    /// Closed-loop poles, largest modulus first (with a filter, the estimator poles too).
    pub closed_loop_poles: Vec<Cx>,
    /// Closed-loop spectral radius (`None` without a stabilizing solution).
    pub spectral_radius: Option<f64>,
    /// Relative Riccati residual of the returned design.
    pub riccati_residual: Option<f64>,
    /// Margins of the returned design's loop L(z) = K_a (zI − A_a)⁻¹ B_a, broken at β, or
    /// with a filter the loop L_LQG with the estimator in it ([`crate::control::lqg`])
    /// (`None` without a stabilizing solution).
    #[serde(default)]
    pub margins: Option<Margins>,
    /// The imposed specs, required and achieved.
    pub specs: SpecReport,
    /// Every step figure of the returned weights, from the hybrid simulation.
    pub response: Option<StepFigures>,
    /// Specs no bias sequence can meet (infeasible runs).
    pub binding: Vec<BindingSpec>,
    /// For a run not met: every imposed spec's nearest achievable value over all bias
    /// sequences with the other specs held (the feasibility LP), to set against the best
    /// design's figures in `specs`.
    #[serde(default)]
    pub nearest_achievable: Vec<BindingSpec>,
    /// Weights recovered by inverse LQR from the constrained trajectory, if that step ran.
    pub inverse_lqr: Option<LqrWeights>,
    /// Trust-region LP steps taken.
    pub iterations: usize,
    /// Closed-loop evaluations of the search (global stage and refinement, finite
    /// differences included).
    #[serde(default)]
    pub evaluations: usize,
    /// Largest normalized spec violation of the returned design, the largest `violation` of
    /// `specs` (≤ 0: all met; −m: met with margin m); NaN when infeasible.
    #[serde(deserialize_with = "crate::store::f64_or_nan")]
    #[cfg_attr(
        feature = "schema",
        schemars(schema_with = "crate::store::f64_or_nan_schema")
    )]
    pub worst_violation: f64,
    /// The filter of an output-feedback tuning (absent: the full-state law).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackNote>,
}

impl TuneOutcome {
    /// The returned weights (for the full family, the diagonal of Q only: see `q_matrix`).
    pub fn weights(&self) -> LqrWeights {
        LqrWeights {
            q: self.q,
            mu: self.mu,
        }
    }

    /// A one-line account of an infeasible or unmet run (empty when met), starting with the
    /// status ("infeasible: …", "not met: …").
    pub fn diagnosis(&self) -> String {
        let why = self.explanation();
        match self.status {
            TuneStatus::Met => why,
            TuneStatus::NoStabilizingDesign => {
                format!("no stabilizing LQR design at this point: {why}")
            }
            TuneStatus::Infeasible => format!("infeasible: {why}"),
            TuneStatus::NotMet => format!("not met: {why}"),
        }
    }

    /// The account of [`Self::diagnosis`] without the status word, for a page that shows the
    /// status beside it.
    pub(crate) fn explanation(&self) -> String {
        match self.status {
            TuneStatus::Met => String::new(),
            TuneStatus::NoStabilizingDesign => self
                .reason
                .as_deref()
                .unwrap_or("the Riccati equation has no solution")
                .to_string(),
            TuneStatus::Infeasible => {
                let parts: Vec<String> = self.binding.iter().map(describe_binding).collect();
                let why = if self.binding.iter().any(|b| b.steady_state.is_some()) {
                    "the heading cannot settle into the band"
                } else {
                    "no bias sequence switching every T* meets the specs"
                };
                format!("{why}; {}", parts.join("; "))
            }
            TuneStatus::NotMet => {
                let broken: Vec<String> = self
                    .specs
                    .entries()
                    .into_iter()
                    .filter(|(_, s)| !s.met)
                    .map(|(name, s)| {
                        format!(
                            "{name} reaches {} (required {} {})",
                            s.achieved
                                .map_or("never settles".to_string(), |a| format!("{a:.4}")),
                            if name.starts_with("min_") {
                                "≥"
                            } else {
                                "≤"
                            },
                            s.required
                        )
                    })
                    .collect();
                let nearest: Vec<String> = self
                    .nearest_achievable
                    .iter()
                    .filter_map(|b| {
                        let unit = if b.spec == "settle_s" { " s" } else { "°" };
                        b.nearest_achievable
                            .map(|v| format!("{} {v:.4}{unit}", b.spec))
                    })
                    .collect();
                let lp = if nearest.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; over all bias sequences the nearest achievable are {}",
                        nearest.join(", ")
                    )
                };
                format!(
                    "a bias sequence meeting the specs exists, but the best LQR weights found (largest normalized violation {:.4}) miss: {}{lp}",
                    self.worst_violation,
                    broken.join(", ")
                )
            }
        }
    }
}

fn describe_binding(b: &BindingSpec) -> String {
    let (what, unit) = match b.spec.as_str() {
        "settle_s" => ("settling time", " s"),
        "max_bias_deg" => ("max |β|", "°"),
        _ => ("wrong-way swing", "°"),
    };
    if let Some(st) = b.steady_state {
        return match st.deviation_deg {
            Some(d) => format!(
                "binding spec {} ({what} ≤ {}{unit}): in the periodic steady state at the set point the heading swings {d:.4}° from it between samples, beyond the ±{:.4}° band, so no loop with integral action settles",
                b.spec, b.required, st.band_deg
            ),
            None => format!(
                "binding spec {} ({what} ≤ {}{unit}): no constant bias holds the set point, so no loop with integral action settles",
                b.spec, b.required
            ),
        };
    }
    match b.nearest_achievable {
        Some(v) => format!(
            "binding spec {} ({what} ≤ {}{unit}): the nearest achievable is {v:.4}{unit}",
            b.spec, b.required
        ),
        None if b.spec == "settle_s" => format!(
            "binding spec {} ({what} ≤ {}{unit}): with the other specs held the heading cannot settle within the simulated horizon",
            b.spec, b.required
        ),
        None => format!(
            "binding spec {} ({what} ≤ {}{unit}): the other specs cannot be met even with it free",
            b.spec, b.required
        ),
    }
}

/// Tunes diagonal Q and μ for the set-point step at one design point.
///
/// `point.weights` seed the refinement (the paper's weights are a good default); its
/// `tracking` is not used. Bad specs or settings are an [`Error`]; an infeasible or unmet
/// design is a [`TuneStatus`].
pub fn tune(point: &DesignSpec, specs: &TuneSpecs, settings: &TuneSettings) -> Result<TuneOutcome> {
    tune_with(point, specs, settings, None)
}

/// [`tune`] with output feedback: the law on the Kalman estimate of `feedback` (`None` or
/// `full`: the full-state law, [`tune`]). The filter is designed once on the design point's
/// model (it does not depend on the weights); on the noise-free nominal plant its estimate
/// is exact, so the step is the full-state law's, and the pole radius and the margins are
/// judged on the loop with the filter in it ([`crate::control::lqg`]). A point without a
/// stabilizing filter is refused.
pub fn tune_with(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    feedback: Option<&crate::feedback::FeedbackSpec>,
) -> Result<TuneOutcome> {
    specs.validate("")?;
    settings.validate("")?;
    let start = &point.weights;
    start.validate()?;
    let step = specs.step(settings);
    let model = point.plant()?;
    let discrete = discretize(&model, &point.fins, point.operating_point())?;
    let estimator = estimator_for(point, &discrete, feedback)?;
    let plant = HybridPlant::new(
        &model,
        &point.fins,
        point.operating_point(),
        step.points_per_period,
    )?;
    let grid = Grid::new(discrete, &plant, &step).with_estimator(estimator.clone());
    let limits = Limits::new(specs, &grid);
    let judged = Judged {
        plant: &plant,
        discrete: &discrete,
        specs,
        step: &step,
        estimator: estimator.as_ref(),
    };

    // 0. Settling needs the periodic steady state at ψ* inside the band.
    // 1. What any bias sequence can do.
    let lp = BiasLp::new(&grid);
    let binding = match unsettleable(specs, &grid, &discrete, &step) {
        Some(b) => vec![b],
        None => lp.binding_specs(&limits),
    };
    if !binding.is_empty() {
        return judged.finish(Ending {
            status: TuneStatus::Infeasible,
            weights: *start,
            design: lqr::design(&discrete, start).ok(),
            binding: as_written(binding, specs),
            inverse_lqr: None,
            iterations: 0,
            worst_violation: f64::NAN,
        });
    }

    // 2. Inverse LQR from a smooth sequence that meets the specs with margin.
    let inverse = lp
        .smooth_sequence(&limits, settings.margin)
        .and_then(|beta| {
            let settle = specs.settle_s.unwrap_or(settings.duration / 3.0);
            let last = (settle / discrete.period).ceil() as usize + 4;
            fit_gain(&grid, &beta, last)
        })
        .and_then(|k| inverse_lqr(&discrete, &k));

    // 3. The global stage over the whole weight space, on the fast evaluator.
    let judge = Judge {
        grid: &grid,
        step: &step,
        specs,
        duration: settings.duration,
    };
    let (global, global_evaluations) = global::search(&judge, settings);

    // 4. Trust-region LPs on the true closed loop from the best few of the global stage, the
    //    starting weights and the inverse-LQR weights, unless the global stage already meets
    //    every spec with the margin.
    let eval = Evaluator::new(&grid, limits);
    let mut relax_evaluations = 0;
    let mut candidates: Vec<Candidate> = global.iter().take(1).cloned().collect();
    // Every other design the refinements passed through, judged at the end.
    let mut passed: Vec<Vec<f64>> = Vec::new();
    let mut iterations = 0;
    let with_margin = |m: &Merit| m.met && m.worst <= -settings.margin;
    if !candidates.first().is_some_and(|c| with_margin(&c.merit)) {
        let mut starts: Vec<Vec<f64>> = distinct(&global, REFINE_STARTS);
        starts.push(refine::log_q(start));
        starts.extend(inverse.as_ref().map(refine::log_q));
        let refined = refine::from_starts(&eval, &starts, settings);
        iterations += refined.iter().map(|r| r.iterations).sum::<usize>();
        let thetas = ends_and_path(refined, &mut passed);
        candidates.extend(with_merits(&judge, thetas));
    }
    global::rank(&mut candidates);

    // 5. Not met: the smallest relaxation λ of every spec (by λ of its scale) the refinement
    //    can meet, by bisection; the best design then misses each spec by at most λ.
    if !candidates[0].merit.met && candidates[0].merit.worst.is_finite() {
        let (mut lo, mut hi) = (0.0, candidates[0].merit.worst);
        for _ in 0..RELAX_STEPS {
            let lambda = 0.5 * (lo + hi);
            let relaxed = relax(specs, lambda);
            let eval_relaxed = Evaluator::new(&grid, Limits::new(&relaxed, &grid));
            let exact = TuneSettings {
                margin: 0.0,
                ..*settings
            };
            // From the best two ends and the best two designs passed through.
            let mut starts = distinct(&candidates, 2);
            let mut judged = with_merits(&judge, passed.clone());
            global::rank(&mut judged);
            for t in distinct(&judged, 2) {
                if !starts.contains(&t) {
                    starts.push(t);
                }
            }
            let refined = refine::from_starts(&eval_relaxed, &starts, &exact);
            iterations += refined.iter().map(|r| r.iterations).sum::<usize>();
            relax_evaluations += eval_relaxed
                .count
                .load(std::sync::atomic::Ordering::Relaxed);
            let thetas = ends_and_path(refined, &mut passed);
            candidates.extend(with_merits(&judge, thetas));
            global::rank(&mut candidates);
            let best = candidates[0].merit;
            if best.met {
                break;
            }
            if best.worst <= lambda {
                hi = best.worst;
            } else {
                lo = lambda;
                hi = hi.min(best.worst);
            }
        }
    }

    // Any design a refinement passed through that beats its end joins the candidates.
    candidates.extend(with_merits(&judge, std::mem::take(&mut passed)));
    global::rank(&mut candidates);

    // 6. Polish the best on the merit itself, derivative-free (a met design gains margin).
    let mut polish_evaluations = 0;
    if settings.polish_points > 0 {
        let (more, n) = global::polish(&judge, &candidates[0], settings.polish_points);
        polish_evaluations += n;
        candidates.extend(more);
        global::rank(&mut candidates);
    }

    // 7. The full family, from the best diagonal designs.
    if settings.family == Family::Full && !with_margin(&candidates[0].merit) {
        let starts: Vec<Vec<f64>> = distinct(&candidates, 2)
            .into_iter()
            .map(|mut t| {
                t.resize(10, 0.0);
                t
            })
            .collect();
        let refined = refine::from_starts(&eval, &starts, settings);
        iterations += refined.iter().map(|r| r.iterations).sum::<usize>();
        let thetas = ends_and_path(refined, &mut passed);
        candidates.extend(with_merits(&judge, thetas));
        global::rank(&mut candidates);
        if candidates[0].theta.len() > 4 && !with_margin(&candidates[0].merit) {
            let (more, n) = global::polish(&judge, &candidates[0], settings.polish_points);
            polish_evaluations += n;
            candidates.extend(more);
            global::rank(&mut candidates);
        }
    }
    candidates.extend(with_merits(&judge, std::mem::take(&mut passed)));
    global::rank(&mut candidates);
    let evaluations = global_evaluations
        + polish_evaluations
        + relax_evaluations
        + eval.count.load(std::sync::atomic::Ordering::Relaxed)
        + candidates.len();
    let best = &candidates[0].theta;
    let design = refine::design(&discrete, best).ok();
    let full = best.len() > 4;
    let weights = match &design {
        Some(d) => d.weights,
        None => LqrWeights {
            q: [0, 1, 2, 3].map(|i| best[i].exp()),
            mu: 1.0,
        },
    };
    let q_matrix = full.then(|| {
        let q = refine::q_matrix(best);
        std::array::from_fn(|i| std::array::from_fn(|j| q[(i, j)]))
    });
    let mut outcome = judged.finish(Ending {
        status: TuneStatus::Met,
        weights,
        design,
        binding: Vec::new(),
        inverse_lqr: inverse,
        iterations,
        worst_violation: f64::NAN,
    })?;
    outcome.family = if full { Family::Full } else { Family::Diagonal };
    outcome.q_matrix = q_matrix;
    outcome.evaluations = evaluations;
    if outcome.status == TuneStatus::NotMet {
        outcome.nearest_achievable = as_written(lp.nearest_values(&limits), specs);
    }
    Ok(outcome)
}

/// The specs judged on given weights, as [`tune`] judges the design it returns (the hybrid
/// simulation of the step and the loop margins): `status` is `Met` or `NotMet`, or
/// `NoStabilizingDesign`; nothing is searched.
pub fn evaluate(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    weights: &LqrWeights,
) -> Result<TuneOutcome> {
    evaluate_with(point, specs, settings, weights, None)
}

/// [`evaluate`] with the output feedback of [`tune_with`].
pub fn evaluate_with(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    weights: &LqrWeights,
    feedback: Option<&crate::feedback::FeedbackSpec>,
) -> Result<TuneOutcome> {
    specs.validate("")?;
    settings.validate("")?;
    weights.validate()?;
    let step = specs.step(settings);
    let model = point.plant()?;
    let discrete = discretize(&model, &point.fins, point.operating_point())?;
    let estimator = estimator_for(point, &discrete, feedback)?;
    let plant = HybridPlant::new(
        &model,
        &point.fins,
        point.operating_point(),
        step.points_per_period,
    )?;
    let judged = Judged {
        plant: &plant,
        discrete: &discrete,
        specs,
        step: &step,
        estimator: estimator.as_ref(),
    };
    judged.finish(Ending {
        status: TuneStatus::Met,
        weights: *weights,
        design: None,
        binding: Vec::new(),
        inverse_lqr: None,
        iterations: 0,
        worst_violation: f64::NAN,
    })
}

/// The filter of an output-feedback tuning at this point (`None` without one or for `full`);
/// a point without a stabilizing filter is refused as `feedback`.
fn estimator_for(
    point: &DesignSpec,
    discrete: &DiscreteModel,
    feedback: Option<&crate::feedback::FeedbackSpec>,
) -> Result<Option<crate::control::kalman::KalmanDesign>> {
    let Some(fb) = feedback else {
        return Ok(None);
    };
    fb.validate_for("a tuning")
        .map_err(|e| e.within("feedback"))?;
    crate::feedback::filter(point, discrete, fb)
        .map_err(|e| e.within("feedback"))?
        .map_err(|reason| {
            Error::invalid(
                "feedback.measurement",
                fb.measurement.name(),
                format!("no filter at this design point: {reason}"),
            )
        })
}

/// Bisection steps on the relaxation of specs not met.
const RELAX_STEPS: usize = 6;

/// Every spec relaxed by λ of its scale (see [`verdict`]): a design's largest normalized
/// violation is at most λ exactly when it meets these.
fn relax(specs: &TuneSpecs, lambda: f64) -> TuneSpecs {
    let band_deg = specs.band * specs.step_deg.abs();
    TuneSpecs {
        settle_s: specs.settle_s.map(|t| t * (1.0 + lambda)),
        max_bias_deg: specs.max_bias_deg.map(|b| b * (1.0 + lambda)),
        max_undershoot_deg: specs
            .max_undershoot_deg
            .map(|u| u + lambda * u.max(band_deg)),
        pole_radius: specs
            .pole_radius
            .map(|r| (r + lambda * (1.0 - r)).min(1.0 - 1e-9)),
        // A lower bound's violation is (required − achieved)/required.
        min_phase_margin_deg: specs.min_phase_margin_deg.map(|p| p * (1.0 - lambda)),
        min_disk_margin: specs.min_disk_margin.map(|d| d * (1.0 - lambda)),
        ..*specs
    }
}

/// Refinement starts from the global stage.
const REFINE_STARTS: usize = 3;

/// The first `n` candidates' θ that differ from every earlier one by a tenth of a decade in
/// some weight.
fn distinct(c: &[Candidate], n: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for cand in c {
        if out.len() == n || !cand.merit.worst.is_finite() {
            break;
        }
        let far = |o: &Vec<f64>| o.iter().zip(&cand.theta).any(|(a, b)| (a - b).abs() > 0.23);
        if out.iter().all(far) {
            out.push(cand.theta.clone());
        }
    }
    out
}

/// The refinements' ends, to be judged now; the other designs they passed through go to
/// `passed`, judged before the polish so the best of them can win.
fn ends_and_path(refined: Vec<refine::Refined>, passed: &mut Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    refined
        .into_iter()
        .map(|r| {
            passed.extend(r.path.into_iter().filter(|t| *t != r.theta));
            r.theta
        })
        .collect()
}

/// θs with their merit on the fast evaluator.
fn with_merits(judge: &Judge, thetas: Vec<Vec<f64>>) -> Vec<Candidate> {
    let merits = judge.merits(&thetas);
    thetas
        .into_iter()
        .zip(merits)
        .map(|(theta, merit)| Candidate { theta, merit })
        .collect()
}

/// The `settle_s` spec when the periodic steady state at ψ* leaves the band (or there is
/// none): no loop with integral action settles, however it is tuned.
fn unsettleable(
    specs: &TuneSpecs,
    grid: &Grid,
    discrete: &DiscreteModel,
    step: &StepSpec,
) -> Option<BindingSpec> {
    let settle = specs.settle_s?;
    let mut psi = vec![0.0; grid.rows.len()];
    let steady = SteadyState::of_model(&grid.rows, discrete, step.setpoint(), &mut psi);
    let deviation = steady.map(|s| s.deviation);
    if deviation.is_some_and(|d| d <= step.tolerance()) {
        return None;
    }
    Some(BindingSpec {
        spec: "settle_s".into(),
        required: settle,
        nearest_achievable: None,
        steady_state: Some(SteadyStateLimit {
            deviation_deg: deviation.map(f64::to_degrees),
            band_deg: step.tolerance().to_degrees(),
        }),
    })
}

/// The binding specs with each requirement as written, not through a degree–radian round
/// trip.
fn as_written(mut binding: Vec<BindingSpec>, specs: &TuneSpecs) -> Vec<BindingSpec> {
    for b in &mut binding {
        b.required = match b.spec.as_str() {
            "settle_s" => specs.settle_s,
            "max_bias_deg" => specs.max_bias_deg,
            _ => specs.max_undershoot_deg,
        }
        .unwrap_or(b.required);
    }
    binding
}

/// How the search ended, before the returned weights are judged.
struct Ending {
    /// `Met` for a finished refinement (judged below), or `Infeasible`.
    status: TuneStatus,
    weights: LqrWeights,
    /// The design of `weights`, if already computed.
    design: Option<LqrDesign>,
    binding: Vec<BindingSpec>,
    inverse_lqr: Option<LqrWeights>,
    iterations: usize,
    worst_violation: f64,
}

/// What the returned weights are judged on: the hybrid simulation of the step.
struct Judged<'a> {
    plant: &'a HybridPlant,
    discrete: &'a DiscreteModel,
    specs: &'a TuneSpecs,
    step: &'a StepSpec,
    /// The filter of an output-feedback tuning.
    estimator: Option<&'a crate::control::kalman::KalmanDesign>,
}

impl Judged<'_> {
    /// The outcome: the design of the returned weights judged on the hybrid simulation.
    fn finish(&self, end: Ending) -> Result<TuneOutcome> {
        let specs = self.specs;
        let design = match end.design {
            Some(d) => d,
            None => match lqr::design(self.discrete, &end.weights) {
                Ok(d) => d,
                Err(e) => return Ok(no_stabilizing_design(specs, end, e.to_string())),
            },
        };
        let (figures, resp) = step_response(self.plant, &design, self.step)?;
        let radius = grid::judged_radius(&design, self.estimator);
        let margins = grid::judged_margins(&design, self.discrete, self.estimator);
        let mut report = SpecReport {
            settle_s: specs
                .settle_s
                .map(|t| SpecCheck::new(t, figures.settling_time)),
            max_bias_deg: specs
                .max_bias_deg
                .map(|b| SpecCheck::new(b, Some(figures.max_abs_bias_deg))),
            max_undershoot_deg: specs
                .max_undershoot_deg
                .map(|u| SpecCheck::new(u, Some(figures.wrong_way_deg))),
            pole_radius: specs.pole_radius.map(|r| SpecCheck::new(r, Some(radius))),
            min_phase_margin_deg: specs
                .min_phase_margin_deg
                .map(|p| SpecCheck::at_least(p, margins.phase_margin_deg)),
            min_disk_margin: specs
                .min_disk_margin
                .map(|a| SpecCheck::at_least(a, Some(margins.disk_margin))),
        };
        let mut achieved = Achieved::new(&figures, radius).with_margins(&margins);
        if let Some(t) = specs.settle_s {
            achieved = achieved.with_tail(&resp.t, &resp.psi, specs.step_deg, t);
        }
        let judgements = judge(specs, self.step.horizon, &achieved);
        for j in &judgements {
            let check = match j.spec {
                "settle_s" => &mut report.settle_s,
                "max_bias_deg" => &mut report.max_bias_deg,
                "max_undershoot_deg" => &mut report.max_undershoot_deg,
                "min_phase_margin_deg" => &mut report.min_phase_margin_deg,
                "min_disk_margin" => &mut report.min_disk_margin,
                _ => &mut report.pole_radius,
            };
            if let Some(c) = check {
                c.violation = j.violation;
            }
        }
        let status = match end.status {
            TuneStatus::Infeasible => TuneStatus::Infeasible,
            _ if report.all_met() => TuneStatus::Met,
            _ => TuneStatus::NotMet,
        };
        let worst_violation = match end.status {
            TuneStatus::Infeasible => f64::NAN,
            _ => Merit::of(&judgements).worst,
        };
        Ok(TuneOutcome {
            status,
            reason: None,
            q: end.weights.q,
            mu: end.weights.mu,
            gain: Some(std::array::from_fn(|i| design.gain[i])),
            closed_loop_poles: {
                let mut poles = design.closed_loop_poles.clone();
                if let Some(k) = self.estimator {
                    poles.extend(&k.poles);
                    poles.sort_by(|a, b| b.norm_sqr().total_cmp(&a.norm_sqr()));
                }
                poles.iter().map(|&z| Cx::from(z)).collect()
            },
            spectral_radius: Some(radius),
            riccati_residual: Some(design.riccati_residual),
            margins: Some(margins),
            specs: report,
            response: Some(figures),
            binding: end.binding,
            nearest_achievable: Vec::new(),
            inverse_lqr: end.inverse_lqr,
            iterations: end.iterations,
            evaluations: 0,
            worst_violation,
            family: Family::Diagonal,
            q_matrix: None,
            feedback: self.estimator.map(crate::feedback::FeedbackNote::of),
        })
    }
}

/// No stabilizing LQR at all here (e.g. a zero on the unit circle at z = 1 cancels the
/// integrator): a status, with the specs unmet.
fn no_stabilizing_design(specs: &TuneSpecs, end: Ending, reason: String) -> TuneOutcome {
    let unmet = |r: Option<f64>| r.map(|r| SpecCheck::new(r, None));
    TuneOutcome {
        status: TuneStatus::NoStabilizingDesign,
        reason: Some(reason),
        q: end.weights.q,
        mu: end.weights.mu,
        gain: None,
        closed_loop_poles: Vec::new(),
        spectral_radius: None,
        riccati_residual: None,
        margins: None,
        specs: SpecReport {
            settle_s: unmet(specs.settle_s),
            max_bias_deg: unmet(specs.max_bias_deg),
            max_undershoot_deg: unmet(specs.max_undershoot_deg),
            pole_radius: unmet(specs.pole_radius),
            min_phase_margin_deg: specs
                .min_phase_margin_deg
                .map(|p| SpecCheck::at_least(p, None)),
            min_disk_margin: specs.min_disk_margin.map(|a| SpecCheck::at_least(a, None)),
        },
        response: None,
        binding: end.binding,
        nearest_achievable: Vec::new(),
        feedback: None,
        inverse_lqr: end.inverse_lqr,
        iterations: end.iterations,
        evaluations: 0,
        worst_violation: end.worst_violation,
        family: Family::Diagonal,
        q_matrix: None,
    }
}

/// The set-point step of weights `w` at a tuning's design point, simulated as [`tune`] judges
/// it and kept for drawing (`None` without a stabilizing solution): how the reports show a
/// tuning's weights beside the ones they are compared with.
pub fn step_trace(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    w: &LqrWeights,
) -> Result<Option<crate::trace::Trace>> {
    let plant = point.plant()?;
    let discrete = discretize(&plant, &point.fins, point.operating_point())?;
    let Ok(design) = lqr::design(&discrete, w) else {
        return Ok(None);
    };
    let hybrid = HybridPlant::new(
        &plant,
        &point.fins,
        point.operating_point(),
        settings.points_per_period,
    )?;
    let (_, resp) = step_response(&hybrid, &design, &specs.step(settings))?;
    Ok(Some(crate::trace::Trace::of(&resp)))
}

/// The simulated step of a design and its figures, as [`tune`] judges them.
pub fn step_response(
    plant: &HybridPlant,
    design: &LqrDesign,
    step: &StepSpec,
) -> Result<(StepFigures, TimeResponse)> {
    step.run(plant, &mut LqrController::new(design, step.setpoint()))
}
