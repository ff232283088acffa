//! Monte Carlo of one design point under the uncertainty model: the LQR gain is designed
//! once on the nominal model (what the vehicle would carry) and applied to every sampled
//! plant, each re-discretized exactly ([`PeriodMap::new`], [`PeriodMap::discrete`]).
//!
//! For each sample: the spectral radius of the sampled plant's exact discrete closed loop
//! A_a − B_a K_nominal (stable below 1), whether its G(z) has a zero on or outside the unit
//! circle, and, when stable, the set-point step ([`super::step::step_figures`]) and the loop
//! margins broken at β ([`margins::of_lqr`] with the nominal gain on the sampled loop), the
//! delay margin the sampled-data one of the sampled vehicle ([`margins::of_lqr_sampled`]).
//! Proportions carry Wilson 95 % intervals ([`super::stats`]); quantiles are type 7.
//!
//! Samples are evaluated in parallel and collected in index order; each depends on
//! (seed, index) alone, so the results are identical for any thread count, and a run split
//! into shards ([`run_shard`]) and merged ([`merge`]) equals the whole run
//! ([`run`]) value for value.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::realism::{Realism, RealisticLqr};
use super::stats::{Proportion, Quantiles, spearman};
use super::step::{StepFigures, StepRecord, step_figures, step_figures_on};
use super::uncertainty::{Param, Perturbed, Stream, Uncertainty};
use crate::analysis::DesignSpec;
use crate::control::kalman::{KalmanDesign, Measurement};
use crate::control::lqr::{LqrDesign, augment};
use crate::discretize::{DiscreteModel, OperatingPoint, PeriodMap};
use crate::error::{Error, Result};
use crate::feedback::FeedbackSpec;
use crate::margins;
use crate::shard::ShardKind;
use crate::sim::step::StepSpec;
use crate::transfer::PulseTransfer;

pub use crate::sizing::MAX_SAMPLES;
pub use crate::sizing::MAX_SEARCH_ROUNDS;
pub use crate::sizing::MAX_SEARCH_STARTS;
pub use crate::sizing::MAX_SPECS;

/// A figure of a sample that a spec can bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Figure {
    /// Closed-loop spectral radius (at most the bound).
    SpectralRadius,
    /// ±2 % settling time \[s\] (at most; a step that does not settle fails).
    SettlingS,
    /// max |β| \[deg\] (at most).
    MaxBiasDeg,
    /// Wrong-way swing \[deg\] (at most).
    WrongWayDeg,
    /// Steady-state ripple \[deg\] (at most).
    RippleDeg,
    /// Upper gain margin (at least; none means unbounded).
    GainMarginUpper,
    /// Lower gain margin (at most; none means no lower limit).
    GainMarginLower,
    /// Phase margin \[deg\] (at least; none means no gain crossover).
    PhaseMarginDeg,
    /// Sampled-data delay margin \[s\] (at least; none means no delay searched destabilizes
    /// the loop).
    DelayMarginS,
    /// Symmetric disk margin (at least).
    DiskMargin,
}

impl Figure {
    /// The command-line and study-file name.
    pub fn name(self) -> &'static str {
        match self {
            Figure::SpectralRadius => "spectral_radius",
            Figure::SettlingS => "settling_s",
            Figure::MaxBiasDeg => "max_bias_deg",
            Figure::WrongWayDeg => "wrong_way_deg",
            Figure::RippleDeg => "ripple_deg",
            Figure::GainMarginUpper => "gain_margin_upper",
            Figure::GainMarginLower => "gain_margin_lower",
            Figure::PhaseMarginDeg => "phase_margin_deg",
            Figure::DelayMarginS => "delay_margin_s",
            Figure::DiskMargin => "disk_margin",
        }
    }

    /// Every figure.
    pub const ALL: [Figure; 10] = [
        Figure::SpectralRadius,
        Figure::SettlingS,
        Figure::MaxBiasDeg,
        Figure::WrongWayDeg,
        Figure::RippleDeg,
        Figure::GainMarginUpper,
        Figure::GainMarginLower,
        Figure::PhaseMarginDeg,
        Figure::DelayMarginS,
        Figure::DiskMargin,
    ];

    /// The figure of a name.
    pub fn parse(name: &str) -> Option<Figure> {
        Figure::ALL.into_iter().find(|f| f.name() == name)
    }

    /// True for the loop margins (withheld together where they cannot be certified).
    pub fn is_margin(self) -> bool {
        matches!(
            self,
            Figure::GainMarginUpper
                | Figure::GainMarginLower
                | Figure::PhaseMarginDeg
                | Figure::DelayMarginS
                | Figure::DiskMargin
        )
    }

    /// True when a spec bounds the figure from below (margins).
    pub fn is_lower_bound(self) -> bool {
        matches!(
            self,
            Figure::GainMarginUpper
                | Figure::PhaseMarginDeg
                | Figure::DelayMarginS
                | Figure::DiskMargin
        )
    }
}

/// A requirement on one figure; an unstable sample meets none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The figure.
    pub figure: Figure,
    /// Its bound: an upper bound, or a lower bound for the margins.
    pub bound: f64,
}

/// The worst-case search from the worst samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SearchSettings {
    /// Samples it starts from: those with the largest spectral radius (0: no search).
    pub starts: usize,
    /// Rounds of the coordinate pattern search from each start.
    pub rounds: usize,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            starts: 3,
            rounds: 12,
        }
    }
}

/// What a Monte Carlo run evaluates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RobustRequest {
    /// The nominal design point (vehicle, fins, f, d_cg, n_s, LQR weights).
    pub design: DesignSpec,
    /// The uncertain parameters.
    pub uncertainty: Uncertainty,
    /// Number of samples.
    pub samples: usize,
    /// Seed of the sample streams.
    pub seed: u64,
    /// The set-point step.
    pub step: StepSpec,
    /// Actuator and sensor effects in the step (not in the linear stability test).
    pub realism: Realism,
    /// Specs whose probability is estimated.
    pub specs: Vec<Spec>,
    /// The worst-case search.
    pub search: SearchSettings,
    /// Output feedback: the law on a Kalman estimate from these measurements, the filter
    /// designed on the nominal model (`None`: the law on the measured state).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackSpec>,
}

impl Default for RobustRequest {
    fn default() -> Self {
        RobustRequest {
            design: DesignSpec::default(),
            uncertainty: Uncertainty::none(),
            samples: 1000,
            seed: 1,
            step: StepSpec::default(),
            realism: Realism::default(),
            specs: Vec::new(),
            search: SearchSettings::default(),
            feedback: None,
        }
    }
}

impl RobustRequest {
    /// Checks every value and the size of the work before any is done.
    pub fn validate(&self) -> Result<()> {
        self.design.weights.validate()?;
        self.design.vehicle.model()?;
        self.design.fins.validate()?;
        self.design.operating_point().validate()?;
        if self.design.n_s == 0 || self.design.n_s > 1000 {
            return Err(Error::invalid("n_s", self.design.n_s, "must be 1 to 1000"));
        }
        self.uncertainty.validate()?;
        if self.samples == 0 {
            return Err(Error::invalid(
                "samples",
                0,
                "must be at least 1: a probability needs samples",
            ));
        }
        if self.samples > MAX_SAMPLES {
            return Err(Error::invalid(
                "samples",
                self.samples,
                format!("at most {MAX_SAMPLES} samples per run; split larger runs with --shard"),
            ));
        }
        self.step.validate_per_sample("", self.design.freq)?;
        self.realism.validate()?;
        if self.realism.disturbance.varies() {
            let points = self.step.output_points(self.design.freq);
            crate::sizing::disturbed_run(
                self.samples,
                points,
                self.realism.disturbance.component_count(),
            )?;
        }
        if self.specs.len() > MAX_SPECS {
            return Err(Error::invalid(
                "specs",
                self.specs.len(),
                format!("at most {MAX_SPECS} specs"),
            ));
        }
        for s in &self.specs {
            crate::error::check_finite(s.figure.name(), s.bound)?;
        }
        match &self.feedback {
            Some(fb) => {
                fb.validate_for("a Monte Carlo run")
                    .map_err(|e| e.within("feedback"))?;
                if fb.measurement != Measurement::PsiR && self.realism.gyro_noise_degps > 0.0 {
                    return Err(Error::invalid(
                        "gyro_noise_degps",
                        self.realism.gyro_noise_degps,
                        "the gyro is read only when the estimator measures psi,r",
                    ));
                }
            }
            None if self.realism.gyro_noise_degps > 0.0 => {
                return Err(Error::invalid(
                    "gyro_noise_degps",
                    self.realism.gyro_noise_degps,
                    "the gyro is read only by an estimator that measures psi,r",
                ));
            }
            None => {}
        }
        if self.search.starts > MAX_SEARCH_STARTS {
            return Err(Error::invalid(
                "search.starts",
                self.search.starts,
                format!("at most {MAX_SEARCH_STARTS}"),
            ));
        }
        if self.search.rounds > MAX_SEARCH_ROUNDS {
            return Err(Error::invalid(
                "search.rounds",
                self.search.rounds,
                format!("at most {MAX_SEARCH_ROUNDS}"),
            ));
        }
        Ok(())
    }
}

/// Margins of the sampled loop broken at β.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LoopMargins {
    /// Lower gain margin (`None`: no lower limit).
    pub gain_margin_lower: Option<f64>,
    /// Upper gain margin (`None`: unbounded).
    pub gain_margin_upper: Option<f64>,
    /// Phase margin \[deg\] (`None`: no gain crossover).
    pub phase_margin_deg: Option<f64>,
    /// The sampled-data delay margin \[s\]: the actuator delay at which the sampled loop
    /// loses stability ([`crate::margins::DelayedLoop`]; `None`: no delay searched
    /// destabilizes it).
    pub delay_margin_s: Option<f64>,
    /// Symmetric disk margin.
    pub disk_margin: f64,
    /// The margins could not be certified on this plant ([`crate::margins::Unavailable`]):
    /// they are all `None`, the disk 0, and no margin spec holds.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub withheld: bool,
}

/// Everything measured on one sampled plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SampleFigures {
    /// Spectral radius of A_a − B_a K_nominal on the sampled plant.
    pub spectral_radius: f64,
    /// Spectral radius below 1.
    pub stable: bool,
    /// Some zero of the sampled G(z) on or outside the unit circle.
    pub nonminimum_phase: bool,
    /// Largest zero modulus.
    pub max_zero_modulus: f64,
    /// The step, when stable.
    pub step: Option<StepFigures>,
    /// The margins, when stable.
    pub margins: Option<LoopMargins>,
}

impl SampleFigures {
    /// The value of `figure` (`None` where it does not exist).
    pub fn value(&self, figure: Figure) -> Option<f64> {
        let s = self.step.as_ref();
        let m = self.margins.as_ref();
        match figure {
            Figure::SpectralRadius => Some(self.spectral_radius),
            Figure::SettlingS => s.and_then(|s| s.settling_s),
            Figure::MaxBiasDeg => s.map(|s| s.max_bias_deg),
            Figure::WrongWayDeg => s.map(|s| s.wrong_way_deg),
            Figure::RippleDeg => s.map(|s| s.ripple_deg),
            Figure::GainMarginUpper => m.and_then(|m| m.gain_margin_upper),
            Figure::GainMarginLower => m.and_then(|m| m.gain_margin_lower),
            Figure::PhaseMarginDeg => m.and_then(|m| m.phase_margin_deg),
            Figure::DelayMarginS => m.and_then(|m| m.delay_margin_s),
            Figure::DiskMargin => m.map(|m| m.disk_margin),
        }
    }

    /// Whether `spec` holds (an unstable sample meets none; a missing margin counts as
    /// unbounded unless the margins were withheld, a step that does not settle fails).
    pub fn meets(&self, spec: &Spec) -> bool {
        if !self.stable {
            return false;
        }
        let withheld = self.margins.is_some_and(|m| m.withheld);
        match (self.value(spec.figure), spec.figure) {
            (None, f) if withheld && f.is_margin() => false,
            (Some(v), f) if f.is_lower_bound() => v >= spec.bound,
            (Some(v), _) => v <= spec.bound,
            (None, Figure::SettlingS) => false,
            (None, _) => true,
        }
    }
}

/// One sample: its index, offsets δ (one per uncertain parameter), draws and figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SampleRecord {
    /// Sample index.
    pub index: u64,
    /// Offsets δ, in the order of the uncertain parameters.
    pub delta: Vec<f64>,
    /// Draws it took to get a physical vehicle (1 for most).
    pub draws: u32,
    /// Figures.
    pub figures: SampleFigures,
}

/// A parameter's offset and value in a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ParamValue {
    /// The parameter.
    pub param: Param,
    /// δ (relative, or in metres for d_cg).
    pub delta: f64,
    /// The sampled value (for a Fourier vector, its scale factor 1 + δ).
    pub value: f64,
}

/// A sample singled out: its parameters and figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Extreme {
    /// Its index (the worst sample) or `None` (a point found by the search).
    pub index: Option<u64>,
    /// Its parameters.
    pub parameters: Vec<ParamValue>,
    /// Its figures.
    pub figures: SampleFigures,
}

/// The result of the worst-case search: the worst point found, not a guarantee.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct WorstFound {
    /// The point.
    pub point: Extreme,
    /// The samples the search started from.
    pub starts: Vec<u64>,
    /// Plants evaluated by the search.
    pub evaluations: usize,
}

/// The probability that one spec holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SpecOutcome {
    /// The spec.
    pub spec: Spec,
    /// Samples meeting it, with the Wilson 95 % interval.
    pub holds: Proportion,
}

/// Rank correlation of a parameter's offset with the stability margin 1 − ρ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Sensitivity {
    /// The parameter.
    pub param: Param,
    /// Spearman's ρ_s of δ with 1 − spectral radius (negative: raising it erodes the margin).
    pub spearman: f64,
}

/// Quantiles of every figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FigureQuantiles {
    /// Spectral radius (every sample).
    pub spectral_radius: Quantiles,
    /// Settling time \[s\] (stable samples that settle).
    pub settling_s: Quantiles,
    /// max |β| \[deg\] (stable samples).
    pub max_bias_deg: Quantiles,
    /// Wrong-way swing \[deg\] (stable samples).
    pub wrong_way_deg: Quantiles,
    /// Ripple \[deg\] (stable samples).
    pub ripple_deg: Quantiles,
    /// Upper gain margin (stable samples with one).
    pub gain_margin_upper: Quantiles,
    /// Lower gain margin (stable samples with one).
    pub gain_margin_lower: Quantiles,
    /// Phase margin \[deg\] (stable samples with one).
    pub phase_margin_deg: Quantiles,
    /// Delay margin \[s\] (stable samples with one).
    pub delay_margin_s: Quantiles,
    /// Disk margin (stable samples).
    pub disk_margin: Quantiles,
}

impl FigureQuantiles {
    /// The quantiles of `figure`.
    pub fn of(&self, figure: Figure) -> &Quantiles {
        match figure {
            Figure::SpectralRadius => &self.spectral_radius,
            Figure::SettlingS => &self.settling_s,
            Figure::MaxBiasDeg => &self.max_bias_deg,
            Figure::WrongWayDeg => &self.wrong_way_deg,
            Figure::RippleDeg => &self.ripple_deg,
            Figure::GainMarginUpper => &self.gain_margin_upper,
            Figure::GainMarginLower => &self.gain_margin_lower,
            Figure::PhaseMarginDeg => &self.phase_margin_deg,
            Figure::DelayMarginS => &self.delay_margin_s,
            Figure::DiskMargin => &self.disk_margin,
        }
    }
}

/// The summary of a Monte Carlo run (the `bauv robust --json` object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobustSummary {
    /// f \[Hz\].
    pub freq: f64,
    /// Nominal d_cg \[m\].
    pub d_cg: f64,
    /// n_s.
    pub n_s: u32,
    /// Seed.
    pub seed: u64,
    /// Samples evaluated.
    pub samples: usize,
    /// The uncertain parameters, in order.
    pub params: Vec<Param>,
    /// The nominal LQR gain K applied to every sample.
    pub gain: [f64; 4],
    /// The nominal plant's figures.
    pub nominal: SampleFigures,
    /// Stable samples.
    pub stable_count: usize,
    /// Fraction of stable samples.
    pub stable_fraction: f64,
    /// Wilson 95 % interval of the stable fraction.
    pub stable_ci95: [f64; 2],
    /// Fraction of samples whose G(z) has a zero on or outside the unit circle.
    pub nonminimum_phase_fraction: f64,
    /// Wilson 95 % interval of that fraction.
    pub nonminimum_phase_ci95: [f64; 2],
    /// Draws beyond the first, over all samples (vehicles redrawn to stay physical).
    pub redraws: u64,
    /// Stable samples whose step did not settle within the run.
    pub not_settled: usize,
    /// Quantiles of every figure.
    pub quantiles: FigureQuantiles,
    /// The probability of each spec.
    pub specs: Vec<SpecOutcome>,
    /// The probability that every spec holds at once (with at least one spec).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub all_specs: Option<Proportion>,
    /// The sample with the largest spectral radius (the first of equals).
    pub worst: Option<Extreme>,
    /// The worst point found by the search from the worst samples.
    pub worst_found: Option<WorstFound>,
    /// Parameters by |ρ_s| with the stability margin, largest first.
    pub sensitivity: Vec<Sensitivity>,
    /// The output-feedback law of the run (absent: the law on the measured state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackNote>,
}

/// A sampled plant prepared once (its exact discretization and zeros) so that many gains
/// can be judged on it ([`Evaluator::figures_on`]), as a scenario set of robust tuning is.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Offsets δ, in the order of the uncertain parameters.
    pub delta: Vec<f64>,
    /// Some zero of its G(z) on or outside the unit circle (independent of the gain).
    pub nonminimum_phase: bool,
    /// Largest zero modulus.
    pub max_zero_modulus: f64,
    perturbed: Perturbed,
    plant: crate::vehicle::YawModel,
    model: DiscreteModel,
    noise: u64,
}

/// The nominal design, ready to evaluate sampled plants.
#[derive(Debug, Clone)]
pub struct Evaluator {
    req: RobustRequest,
    lqr: LqrDesign,
    estimator: Option<NominalEstimator>,
    /// Whether the margins carry the sampled-data delay margin (on by default; about 80 µs a
    /// sample, three times the rest of a sample).
    delay_margin: bool,
}

/// The Kalman filter the vehicle carries: designed on the nominal model, run on every
/// sampled plant.
#[derive(Debug, Clone)]
struct NominalEstimator {
    filter: KalmanDesign,
    model: DiscreteModel,
}

/// The stream key of the sensor noise of sample `index`.
fn noise_seed(seed: u64, index: u64) -> u64 {
    Stream::new(seed ^ 0x6e6f_6973_6500_0000, index).next_u64()
}

impl Evaluator {
    /// Validates the request and designs the nominal LQR gain.
    pub fn new(req: &RobustRequest) -> Result<Self> {
        req.validate()?;
        let point = req.design.analyze()?;
        let lqr = point.lqr.clone().map_err(|e| {
            Error::no_solution(
                format!("f = {} Hz, d_cg = {} m", req.design.freq, req.design.d_cg),
                format!("the nominal LQR design has no stabilizing solution: {e}"),
            )
        })?;
        let estimator = match &req.feedback {
            // Full measurement: the law on the measured state, nothing estimated.
            None => None,
            Some(fb) if fb.measurement == Measurement::Full => None,
            Some(fb) => {
                let lqg = crate::feedback::design(&req.design, &point, fb)?.map_err(|e| {
                    Error::no_solution(
                        format!("f = {} Hz, d_cg = {} m", req.design.freq, req.design.d_cg),
                        format!(
                            "the nominal output-feedback design has no stabilizing filter: {e}"
                        ),
                    )
                })?;
                Some(NominalEstimator {
                    filter: lqg.kalman,
                    model: point.model,
                })
            }
        };
        Ok(Evaluator {
            req: req.clone(),
            lqr,
            estimator,
            delay_margin: true,
        })
    }

    /// The same evaluator with the sampled-data delay margin computed or not (`false`: every
    /// sample's `delay_margin_s` is `None`, for callers whose specs never read it).
    pub(crate) fn with_delay_margin(self, on: bool) -> Evaluator {
        Evaluator {
            delay_margin: on,
            ..self
        }
    }

    /// The nominal Kalman filter of an output-feedback run.
    pub fn filter(&self) -> Option<&KalmanDesign> {
        self.estimator.as_ref().map(|e| &e.filter)
    }

    /// The request.
    pub fn request(&self) -> &RobustRequest {
        &self.req
    }

    /// The nominal LQR design.
    pub fn design(&self) -> &LqrDesign {
        &self.lqr
    }

    /// The perturbed design of offsets `delta`.
    pub fn perturb(&self, delta: &[f64]) -> Result<Perturbed> {
        let d = &self.req.design;
        self.req
            .uncertainty
            .apply(delta, &d.vehicle, &d.fins, d.d_cg)
    }

    fn model(&self, p: &Perturbed) -> Result<(crate::vehicle::YawModel, DiscreteModel)> {
        let plant = p.vehicle.model()?;
        let map = PeriodMap::new(&plant, &p.fins, self.req.design.freq)?;
        Ok((plant, map.discrete(self.req.design.n_s, p.d_cg)?))
    }

    fn radius_of(&self, model: &DiscreteModel) -> f64 {
        match &self.estimator {
            None => {
                let (a_a, b_a) = augment(model);
                crate::riccati::spectral_radius(&(a_a - b_a * self.lqr.gain))
            }
            Some(e) => crate::control::lqg::closed_loop_eigenvalues_on(
                model,
                &e.model,
                &self.lqr.gain,
                &e.filter,
            )
            .first()
            .map_or(f64::INFINITY, |z| z.norm()),
        }
    }

    /// Margins of the sampled loop broken at β: the full-state loop, or with the nominal
    /// filter in it ([`crate::control::lqg::loop_transfer_on`]).
    ///
    /// Each with its sampled-data delay margin on the sampled vehicle (its continuous plant
    /// and fins), the headline `delay_margin_s`.
    fn margins_of(
        &self,
        p: &Perturbed,
        plant: &crate::vehicle::YawModel,
        model: &DiscreteModel,
    ) -> Result<margins::Margins> {
        let loop_margins = match &self.estimator {
            None => margins::of_lqr(&self.lqr, model),
            Some(e) => margins::margins(&crate::control::lqg::loop_transfer_on(
                model,
                &e.model,
                &self.lqr.gain,
                &e.filter,
            )?),
        };
        if !self.delay_margin {
            return Ok(loop_margins);
        }
        let delayed = match &self.estimator {
            None => margins::DelayedLoop::lqr(plant, &p.fins, model, &self.lqr),
            Some(e) => {
                let (a_l, _, k_l) = crate::control::lqg::loop_matrices_on(
                    model,
                    &e.model,
                    &self.lqr.gain,
                    &e.filter,
                );
                margins::DelayedLoop::of_loop(plant, &p.fins, model, &a_l, &k_l)
            }
        };
        let d = delayed.margin(loop_margins.pm_over_crossover_samples);
        Ok(loop_margins.with_sampled_delay(d.as_ref()))
    }

    /// The closed-loop spectral radius of the plant of offsets `delta` (the search's
    /// objective).
    pub fn radius(&self, delta: &[f64]) -> Result<f64> {
        let (_, model) = self.model(&self.perturb(delta)?)?;
        Ok(self.radius_of(&model))
    }

    /// Every figure of the plant of offsets `delta`; `noise` keys its sensor noise, and
    /// `record` receives the step when stable.
    pub fn figures(
        &self,
        delta: &[f64],
        noise: u64,
        record: Option<&mut StepRecord>,
    ) -> Result<SampleFigures> {
        self.figures_with(&self.scenario_of(delta, noise)?, record)
    }

    /// The same request with another nominal design (a gain designed on the nominal model,
    /// as the vehicle would carry it).
    pub(crate) fn with_design(&self, lqr: LqrDesign) -> Evaluator {
        Evaluator {
            req: self.req.clone(),
            lqr,
            estimator: self.estimator.clone(),
            delay_margin: self.delay_margin,
        }
    }

    /// The plant of offsets `delta` prepared for many gains (`noise` keys its sensor noise).
    pub(crate) fn scenario_of(&self, delta: &[f64], noise: u64) -> Result<Scenario> {
        let perturbed = self.perturb(delta)?;
        let (plant, model) = self.model(&perturbed)?;
        let transfer = PulseTransfer::new(&model);
        Ok(Scenario {
            delta: delta.to_vec(),
            nonminimum_phase: !transfer.is_minimum_phase(),
            max_zero_modulus: transfer.max_zero_modulus(),
            perturbed,
            plant,
            model,
            noise,
        })
    }

    /// Draw `index` of the stream `seed` (not the request's), prepared for many gains: the
    /// same plant and noise as sample `index` of a run with that seed.
    pub fn scenario(&self, seed: u64, index: u64) -> Result<Scenario> {
        let d = &self.req.design;
        let (delta, _) = self
            .req
            .uncertainty
            .draw(seed, index, &d.vehicle, &d.fins, d.d_cg)?;
        self.scenario_of(&delta, noise_seed(seed, index))
    }

    /// Every figure of a prepared plant under this evaluator's gain; equal to
    /// [`Evaluator::figures`] of its offsets.
    pub fn figures_on(&self, s: &Scenario) -> Result<SampleFigures> {
        self.figures_with(s, None)
    }

    fn figures_with(&self, s: &Scenario, record: Option<&mut StepRecord>) -> Result<SampleFigures> {
        let (p, plant, model, noise) = (&s.perturbed, &s.plant, &s.model, s.noise);
        let spectral_radius = self.radius_of(model);
        let stable = spectral_radius < 1.0;
        let (step, margins) = if stable {
            let step = self.step_of(p, plant, model, noise, record)?;
            let m = self.margins_of(p, plant, model)?;
            (
                Some(step),
                Some(LoopMargins {
                    gain_margin_lower: m.gain_margin_lower,
                    gain_margin_upper: m.gain_margin_upper,
                    phase_margin_deg: m.phase_margin_deg,
                    delay_margin_s: m.delay_margin_s,
                    disk_margin: m.disk_margin,
                    withheld: m.unavailable.is_some(),
                }),
            )
        } else {
            (None, None)
        };
        Ok(SampleFigures {
            spectral_radius,
            stable,
            nonminimum_phase: s.nonminimum_phase,
            max_zero_modulus: s.max_zero_modulus,
            step,
            margins,
        })
    }

    /// Sample `index`: its draw and figures.
    pub fn sample(&self, index: u64) -> Result<SampleRecord> {
        self.sample_with(index, None)
    }

    /// The step of the perturbed plant `p` under the nominal gain with the request's realism.
    fn step_of(
        &self,
        p: &Perturbed,
        plant: &crate::vehicle::YawModel,
        model: &DiscreteModel,
        noise: u64,
        record: Option<&mut StepRecord>,
    ) -> Result<StepFigures> {
        let mut ctrl = RealisticLqr::new(
            self.lqr.gain,
            self.req.step.setpoint_deg.to_radians(),
            self.req.realism.clone(),
            noise,
        );
        if let Some(e) = &self.estimator {
            ctrl = ctrl.with_estimator(&e.filter, &e.model);
        }
        let realism = &self.req.realism;
        if realism.servo_tau_s.is_none() && !realism.disturbance.varies() {
            if realism.disturbance.is_off() {
                step_figures(plant, &p.fins, model, &mut ctrl, &self.req.step, record)
            } else {
                // A constant current only: every interval is the same, the fast path holds.
                let fins = realism.disturbance.fins_with_current(&p.fins, p.d_cg);
                let current =
                    PeriodMap::new(plant, &fins, model.freq)?.discrete(model.n_s, p.d_cg)?;
                step_figures(plant, &fins, &current, &mut ctrl, &self.req.step, record)
            }
        } else {
            let hybrid = self.req.realism.plant(
                plant,
                &p.fins,
                OperatingPoint {
                    d_cg: p.d_cg,
                    ..model.operating_point()
                },
                self.req.step.points_per_period,
                noise,
            )?;
            step_figures_on(&hybrid, model, &mut ctrl, &self.req.step, record)
        }
    }

    /// Sample `index`'s headings and biases whatever its stability, for drawing: an unstable
    /// sample's figures have no step, so it is run here (under the nominal gain it diverges).
    /// A run whose bias stops being finite keeps what it recorded before; the record ends
    /// at the first non-finite heading.
    pub(crate) fn record_step(&self, index: u64, record: &mut StepRecord) -> Result<()> {
        let d = &self.req.design;
        let (delta, _) =
            self.req
                .uncertainty
                .draw(self.req.seed, index, &d.vehicle, &d.fins, d.d_cg)?;
        let p = self.perturb(&delta)?;
        let (plant, model) = self.model(&p)?;
        let run = self.step_of(
            &p,
            &plant,
            &model,
            noise_seed(self.req.seed, index),
            Some(record),
        );
        if let Some(end) = record.psi.iter().position(|v| !v.is_finite()) {
            record.psi.truncate(end);
            record.t.truncate(end);
        }
        match run {
            Err(e) if record.t.is_empty() => Err(e),
            _ => Ok(()),
        }
    }

    /// Sample `index`, with its step recorded.
    pub(crate) fn sample_with(
        &self,
        index: u64,
        record: Option<&mut StepRecord>,
    ) -> Result<SampleRecord> {
        let d = &self.req.design;
        let (delta, draws) =
            self.req
                .uncertainty
                .draw(self.req.seed, index, &d.vehicle, &d.fins, d.d_cg)?;
        let figures = self.figures(&delta, noise_seed(self.req.seed, index), record)?;
        Ok(SampleRecord {
            index,
            delta,
            draws,
            figures,
        })
    }

    /// The samples of `range`, evaluated in parallel, in index order.
    pub fn samples(&self, range: Range<u64>) -> Result<Vec<SampleRecord>> {
        self.samples_with_progress(range, &|_| {})
    }

    /// As [`Evaluator::samples`], calling `progress` with the number of samples done after
    /// each one (from whichever thread finished it; the counts a thread sees only grow).
    pub fn samples_with_progress(
        &self,
        range: Range<u64>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<SampleRecord>> {
        let done = std::sync::atomic::AtomicU64::new(0);
        range
            .into_par_iter()
            .map(|i| {
                let r = self.sample(i);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                r
            })
            .collect::<Result<Vec<_>>>()
    }

    /// The parameters of offsets `delta`: each offset with the value it gives.
    pub fn parameters(&self, delta: &[f64]) -> Vec<ParamValue> {
        let v = &self.req.design.vehicle;
        self.req
            .uncertainty
            .0
            .iter()
            .zip(delta)
            .map(|(u, &d)| {
                let nominal = match u.param {
                    Param::U => v.u,
                    Param::Mass => v.mass,
                    Param::Iz => v.iz,
                    Param::Xg => v.xg,
                    Param::YVdot => v.y_vdot,
                    Param::YRdot => v.y_rdot,
                    Param::YV => v.y_v,
                    Param::YR => v.y_r,
                    Param::NVdot => v.n_vdot,
                    Param::NRdot => v.n_rdot,
                    Param::NV => v.n_v,
                    Param::NR => v.n_r,
                    Param::FC | Param::FB | Param::MC | Param::MB => 1.0,
                    Param::DCg => self.req.design.d_cg,
                };
                ParamValue {
                    param: u.param,
                    delta: d,
                    value: if u.param.is_absolute() {
                        nominal + d
                    } else {
                        nominal * (1.0 + d)
                    },
                }
            })
            .collect()
    }

    /// Coordinate pattern search over the uncertainty box (±half-width, or ±3σ) from the
    /// `starts` samples of largest spectral radius, maximizing it: each round tries ±step
    /// on every coordinate in turn, keeps the first improvement, and halves the steps after
    /// a round without one. Starts run in parallel; the result does not depend on threads.
    pub fn search(&self, records: &[SampleRecord]) -> Result<Option<WorstFound>> {
        let s = self.req.search;
        let bounds: Vec<f64> = self.req.uncertainty.0.iter().map(|u| u.bound()).collect();
        if s.starts == 0 || records.is_empty() || bounds.iter().all(|b| *b == 0.0) {
            return Ok(None);
        }
        let mut order: Vec<&SampleRecord> = records.iter().collect();
        order.sort_by(|a, b| {
            b.figures
                .spectral_radius
                .total_cmp(&a.figures.spectral_radius)
                .then(a.index.cmp(&b.index))
        });
        order.truncate(s.starts);
        let found: Vec<(Vec<f64>, f64, usize)> = order
            .par_iter()
            .map(|r| {
                let mut delta = r.delta.clone();
                let mut best = r.figures.spectral_radius;
                let mut step: Vec<f64> = bounds.iter().map(|b| b / 4.0).collect();
                let mut evaluations = 0usize;
                for _ in 0..s.rounds {
                    let mut improved = false;
                    'coords: for i in 0..delta.len() {
                        for dir in [1.0, -1.0] {
                            let mut cand = delta.clone();
                            cand[i] = (delta[i] + dir * step[i]).clamp(-bounds[i], bounds[i]);
                            if cand[i] == delta[i] {
                                continue;
                            }
                            evaluations += 1;
                            if let Ok(rho) = self.radius(&cand)
                                && rho > best
                            {
                                best = rho;
                                delta = cand;
                                improved = true;
                                continue 'coords;
                            }
                        }
                    }
                    if !improved {
                        step.iter_mut().for_each(|x| *x *= 0.5);
                    }
                }
                (delta, best, evaluations)
            })
            .collect();
        let evaluations = found.iter().map(|f| f.2).sum();
        let mut best = &found[0];
        for f in &found[1..] {
            if f.1 > best.1 {
                best = f;
            }
        }
        let figures = self.figures(&best.0, noise_seed(self.req.seed, u64::MAX), None)?;
        Ok(Some(WorstFound {
            point: Extreme {
                index: None,
                parameters: self.parameters(&best.0),
                figures,
            },
            starts: order.iter().map(|r| r.index).collect(),
            evaluations,
        }))
    }

    /// The summary of `records` (every sample of the run, in index order).
    pub(crate) fn summarize(&self, records: &[SampleRecord]) -> Result<RobustSummary> {
        let req = &self.req;
        let n = records.len();
        let figs = || records.iter().map(|r| &r.figures);
        let stable = figs().filter(|f| f.stable).count();
        let nmp = figs().filter(|f| f.nonminimum_phase).count();
        let (sp, np) = (Proportion::new(stable, n), Proportion::new(nmp, n));
        let q = |f: Figure| Quantiles::of(figs().filter(|s| s.stable).filter_map(|s| s.value(f)));
        let quantiles = FigureQuantiles {
            spectral_radius: Quantiles::of(figs().map(|f| f.spectral_radius)),
            settling_s: q(Figure::SettlingS),
            max_bias_deg: q(Figure::MaxBiasDeg),
            wrong_way_deg: q(Figure::WrongWayDeg),
            ripple_deg: q(Figure::RippleDeg),
            gain_margin_upper: q(Figure::GainMarginUpper),
            gain_margin_lower: q(Figure::GainMarginLower),
            phase_margin_deg: q(Figure::PhaseMarginDeg),
            delay_margin_s: q(Figure::DelayMarginS),
            disk_margin: q(Figure::DiskMargin),
        };
        let specs = req
            .specs
            .iter()
            .map(|s| SpecOutcome {
                spec: *s,
                holds: Proportion::new(figs().filter(|f| f.meets(s)).count(), n),
            })
            .collect();
        let worst = records
            .iter()
            .reduce(|a, b| {
                if b.figures.spectral_radius > a.figures.spectral_radius {
                    b
                } else {
                    a
                }
            })
            .map(|r| Extreme {
                index: Some(r.index),
                parameters: self.parameters(&r.delta),
                figures: r.figures,
            });
        let margin: Vec<f64> = figs().map(|f| 1.0 - f.spectral_radius).collect();
        let mut sensitivity: Vec<Sensitivity> = req
            .uncertainty
            .0
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let x: Vec<f64> = records.iter().map(|r| r.delta[i]).collect();
                Sensitivity {
                    param: u.param,
                    spearman: spearman(&x, &margin),
                }
            })
            .collect();
        sensitivity.sort_by(|a, b| b.spearman.abs().total_cmp(&a.spearman.abs()));
        let g = self.lqr.gain;
        Ok(RobustSummary {
            feedback: self
                .estimator
                .as_ref()
                .map(|e| crate::feedback::FeedbackNote::of(&e.filter)),
            freq: req.design.freq,
            d_cg: req.design.d_cg,
            n_s: req.design.n_s,
            seed: req.seed,
            samples: n,
            params: req.uncertainty.params(),
            gain: [g[0], g[1], g[2], g[3]],
            nominal: self.figures(
                &vec![0.0; req.uncertainty.0.len()],
                noise_seed(req.seed, u64::MAX - 1),
                None,
            )?,
            stable_count: stable,
            stable_fraction: sp.fraction,
            stable_ci95: sp.ci95,
            nonminimum_phase_fraction: np.fraction,
            nonminimum_phase_ci95: np.ci95,
            redraws: records.iter().map(|r| u64::from(r.draws - 1)).sum(),
            not_settled: figs()
                .filter(|f| f.step.is_some_and(|s| s.settling_s.is_none()))
                .count(),
            quantiles,
            specs,
            all_specs: (!req.specs.is_empty()).then(|| {
                Proportion::new(
                    figs()
                        .filter(|f| req.specs.iter().all(|s| f.meets(s)))
                        .count(),
                    n,
                )
            }),
            worst,
            worst_found: self.search(records)?,
            sensitivity,
        })
    }
}

/// Runs every sample of the request and summarizes.
pub fn run(req: &RobustRequest) -> Result<RobustSummary> {
    run_with_progress(req, &|_| {})
}

/// As [`run`], calling `progress` with the number of samples done (see
/// [`Evaluator::samples_with_progress`]); the summary is the same.
pub fn run_with_progress(
    req: &RobustRequest,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<RobustSummary> {
    let ev = Evaluator::new(req)?;
    let records = ev.samples_with_progress(0..req.samples as u64, progress)?;
    ev.summarize(&records)
}

pub use crate::shard::{MAX_SHARDS, Shard};

/// The `format_version` of the `bauv robust --json` object ([`RobustSummary`], as
/// [`crate::store::Versioned`]).
pub const ROBUST_FORMAT_VERSION: &str = "1";

/// One shard's samples, with the request they belong to (what `--shard K/M --out FILE`
/// writes and `bauv merge` reads).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// [`crate::shard::SHARD_FORMAT_VERSION`].
    pub format_version: String,
    /// Always [`ShardKind::Robust`].
    pub kind: ShardKind,
    /// The whole run's request.
    pub request: RobustRequest,
    /// Which shard.
    pub shard: Shard,
    /// Its samples, in index order.
    pub records: Vec<SampleRecord>,
}

impl ShardFile {
    /// Checks every record against the request before it is believed: its offsets (one per
    /// uncertain parameter, each within its distribution's support), its draws (1 to
    /// [`crate::sizing::MAX_DRAWS`]) and its figures (finite, stability agreeing with the
    /// spectral radius, the step and margins only on a stable sample); the error names the
    /// record's path (`records[3].delta`).
    pub fn check_records(&self) -> Result<()> {
        let u = &self.request.uncertainty.0;
        let bad = |path: String, v: String, why: &str| Err(Error::invalid(path, v, why));
        for (j, r) in self.records.iter().enumerate() {
            let p = |f: &str| format!("records[{j}].{f}");
            if r.delta.len() != u.len() {
                return bad(
                    p("delta"),
                    format!("{} offsets", r.delta.len()),
                    &format!("one offset per uncertain parameter ({})", u.len()),
                );
            }
            for (i, (d, q)) in r.delta.iter().zip(u).enumerate() {
                if !(d.is_finite() && d.abs() <= q.bound() * (1.0 + 1e-12)) {
                    return bad(
                        p(&format!("delta[{i}]")),
                        crate::error::format_value(*d),
                        &format!("outside its distribution (|δ| ≤ {})", q.bound()),
                    );
                }
            }
            if r.draws == 0 || r.draws > crate::sizing::MAX_DRAWS {
                return bad(
                    p("draws"),
                    r.draws.to_string(),
                    &format!("1 to {} draws", crate::sizing::MAX_DRAWS),
                );
            }
            let f = &r.figures;
            let rho = f.spectral_radius;
            if !(rho.is_finite() && rho >= 0.0) || f.stable != (rho < 1.0) {
                return bad(
                    p("figures.spectral_radius"),
                    crate::error::format_value(rho),
                    "a finite radius ≥ 0, with `stable` exactly when it is below 1",
                );
            }
            if !(f.max_zero_modulus.is_finite() && f.max_zero_modulus >= 0.0) {
                return bad(
                    p("figures.max_zero_modulus"),
                    crate::error::format_value(f.max_zero_modulus),
                    "a finite modulus ≥ 0",
                );
            }
            if !f.stable && (f.step.is_some() || f.margins.is_some()) {
                return bad(
                    p("figures"),
                    "a step or margins".into(),
                    "an unstable sample has neither",
                );
            }
            for fig in Figure::ALL {
                if let Some(v) = f.value(fig).filter(|v| !v.is_finite()) {
                    return bad(
                        p(&format!("figures ({})", fig.name())),
                        crate::error::format_value(v),
                        "must be finite",
                    );
                }
            }
        }
        Ok(())
    }
}

/// Evaluates one shard of the request.
pub fn run_shard(req: &RobustRequest, shard: Shard) -> Result<ShardFile> {
    run_shard_with_progress(req, shard, &|_| {})
}

/// As [`run_shard`], calling `progress` with the number of the shard's samples done.
pub fn run_shard_with_progress(
    req: &RobustRequest,
    shard: Shard,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ShardFile> {
    shard.validate()?;
    let ev = Evaluator::new(req)?;
    Ok(ShardFile {
        format_version: crate::shard::SHARD_FORMAT_VERSION.into(),
        kind: ShardKind::Robust,
        request: req.clone(),
        shard,
        records: ev.samples_with_progress(shard.range(req.samples), progress)?,
    })
}

/// Combines every shard of one run into the summary of the whole run: the same request, the
/// same M, each K once, each shard's indices exactly its slice.
pub fn merge(shards: &[ShardFile]) -> Result<RobustSummary> {
    let first = shards
        .first()
        .ok_or_else(|| Error::invalid("shards", "none", "needs at least one shard file"))?;
    // The request is checked before any size it declares is trusted.
    first.request.validate()?;
    let m = first.shard.m;
    first.shard.validate()?;
    let mut by_k: Vec<Option<&ShardFile>> = vec![None; m.min(MAX_SHARDS)];
    for s in shards {
        s.shard.validate()?;
        if s.request != first.request {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, s.shard.m),
                "belongs to a different run (its request differs from the first file's)",
            ));
        }
        if s.shard.m != m {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, s.shard.m),
                format!("the first file is one of {m} shards"),
            ));
        }
        let expected = s.shard.range(first.request.samples);
        let whole = s.records.len() as u64 == expected.end - expected.start
            && s.records.iter().map(|r| r.index).eq(expected.clone());
        if !whole {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, m),
                format!(
                    "does not hold exactly samples {}..{}",
                    expected.start, expected.end
                ),
            ));
        }
        if by_k[s.shard.k].replace(s).is_some() {
            return Err(Error::invalid(
                "shards",
                format!("shard {}/{}", s.shard.k, m),
                "given twice",
            ));
        }
    }
    if let Some(k) = by_k.iter().position(Option::is_none) {
        return Err(Error::invalid(
            "shards",
            format!("shard {k}/{m}"),
            "is missing",
        ));
    }
    for s in shards {
        s.check_records()?;
    }
    let ev = Evaluator::new(&first.request)?;
    let records: Vec<SampleRecord> = by_k
        .iter()
        .flat_map(|s| s.map_or(&[][..], |s| &s.records[..]))
        .cloned()
        .collect();
    ev.summarize(&records)
}
