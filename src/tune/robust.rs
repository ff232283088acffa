//! Robust tuning: LQR weights chosen for the vehicle as it may really be, with the
//! probability that it meets its specs certified on an independent sample.
//!
//! The nominal specs stay hard constraints (judged as [`super::tune`] judges them); what is
//! optimized is a probability under the uncertainty model of [`crate::robust`]: that every
//! spec holds on a sampled plant under the nominal gain ([`Objective::SpecsHold`]), that the
//! sampled closed loop is stable ([`Objective::Stable`]), or, with a required probability P,
//! the nominal specs' largest normalized violation while the spec probability is at least P
//! ([`Objective::MinProbability`]). The per-sample specs are the tuning specs as Monte Carlo
//! specs (`settle_s` → `settling_s`, `max_bias_deg`, `max_undershoot_deg` → `wrong_way_deg`,
//! `pole_radius` → `spectral_radius`, the margin specs), judged exactly as `bauv robust`
//! judges them.
//!
//! The method, after the scenario approach and MATLAB's `systune` with uncertain models:
//!
//! 1. **Nominal first.** [`super::tune`] on the nominal model; its design is the start and
//!    the comparison. If it does not meet the specs, neither can a robust design; without
//!    uncertainty (no parameter of nonzero width) it is the robust design.
//! 2. **A scenario set.** N plants drawn from the tuning stream (a seed stream of its own),
//!    each discretized exactly once. For a probability to maximize, N = ⌈ln(2/β)/(2ε²)⌉
//!    with ε = 0.05 and β = 1 − confidence (the Chernoff bound of Tempo, Calafiore and
//!    Dabbene: one design's probability estimated to ±ε with confidence 1 − β; 738 at 95 %).
//!    For a required probability P, the scenario bound of Calafiore and Campi (2006) for
//!    d = 4 decision variables, N ≥ (2/ε)(ln(1/β) + d) with ε = 1 − P. At most
//!    [`MAX_SCENARIOS`]. For a convex scenario program that N certifies a violation
//!    probability ≤ ε with confidence 1 − β; this program (weights → closed-loop step) is not
//!    convex, so N only sizes the set and the certificate comes from step 4.
//! 3. **Optimize, analyse, grow.** Candidates: the nominal design, the nominally met points of
//!    a Sobol pass over the weight box and of a box of ±1 decade around the nominal design,
//!    then shrinking Sobol boxes around the best three (later rounds: the best) and a compass
//!    search; each ranked by the objective on the scenario set (first: stable on every
//!    worst-case plant; ties: the mean normalized violation over the scenarios, then the
//!    nominal merit). The best eight are judged on a separate analysis sample and the best
//!    there is the round's design. The set then grows by as many fresh plants again, and the
//!    plants the analysis and a pattern search over the uncertainty box find unstable join it
//!    as worst cases (kept apart, so that the probability is still estimated on plants drawn
//!    from the model), and the search runs again from the round's best designs, until the
//!    analysis probability stops improving or [`RobustTuning::max_rounds`] is reached. The
//!    best design by the analysis is kept.
//! 4. **Validation.** The returned design and the nominal one are run on
//!    [`RobustTuning::validation_samples`] plants drawn from the validation stream
//!    ([`RobustTuning::seed`], the stream of `bauv robust --seed`), which the tuning never
//!    saw. Each probability (stable, each spec, all specs jointly) carries its one-sided
//!    Clopper–Pearson lower bound at [`RobustTuning::confidence`]: since the design is fixed
//!    before those plants are drawn, P(true probability ≥ bound) ≥ confidence. It certifies
//!    a probability under the stated uncertainty model, not a worst case: plants outside the
//!    model, or a small set of bad plants inside it, are not excluded.
//!
//! Every evaluation depends on (seeds, index) alone and is collected in order, so the result
//! does not depend on the thread count; the same request gives the same bytes.

use std::cmp::Ordering;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::global::Judge;
use super::grid::Grid;
use super::refine::{self, LOG_Q_MAX, LOG_Q_MIN};
use super::sobol::sobol;
use super::verdict::Merit;
use super::{Family, TuneOutcome, TuneSettings, TuneSpecs, TuneStatus};
use crate::analysis::DesignSpec;
use crate::control::lqr::LqrWeights;
use crate::discretize::discretize;
use crate::error::{Error, Result, check_finite};
use crate::robust::montecarlo::{
    Evaluator as MonteCarlo, Figure, ParamValue, RobustRequest, SampleFigures, SampleRecord,
    Scenario, SearchSettings, Spec,
};
use crate::robust::realism::Realism;
use crate::robust::stats::Certified;
use crate::robust::uncertainty::Uncertainty;
use crate::shard::{Shard, ShardKind};
use crate::sim::HybridPlant;
use crate::sim::affine::StepEvaluator;

pub use crate::sizing::MAX_ANALYSIS_SAMPLES;
pub use crate::sizing::MAX_ROUNDS;
pub use crate::sizing::MAX_SCENARIOS;
pub use crate::sizing::MAX_VALIDATION_SAMPLES;
/// Decision variables of the scenario program (log q of the diagonal family).
const DECISION_VARIABLES: f64 = 4.0;
/// Accuracy ε of the scenario estimate of a probability to maximize.
const ESTIMATE_ACCURACY: f64 = 0.05;
/// Nominally met points of the global pass judged on the scenarios.
const GLOBAL_STARTS: usize = 96;
/// Points of the box around the nominal design among the first starts.
const LOCAL_STARTS: usize = 256;
/// Best designs of a round carried into the next one.
const CARRIED: usize = 16;
/// Points of each shrinking polish box.
const POLISH_POINTS: usize = 48;
/// Distinct best designs of a round judged on the analysis sample.
const ANALYSED: usize = 8;
/// Distinct designs polished in the first round.
const POLISH_CENTRES: usize = 3;
/// Unstable analysis plants added to the worst cases per round.
const ENRICH: usize = 24;
pub use crate::sizing::MAX_FRONT;
/// Worst validation samples reported.
const WORST_REPORTED: usize = 5;
/// Stream tags: the tuning scenarios and the analysis samples.
const TUNING_TAG: u64 = 0x7475_6e69_6e67_0001;
const ANALYSIS_TAG: u64 = 0x616e_616c_7973_0002;

/// What robust tuning optimizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The probability that every spec holds on a sampled plant.
    #[default]
    SpecsHold,
    /// The probability that the sampled closed loop is stable.
    Stable,
    /// The nominal specs' largest normalized violation, with the probability that every
    /// spec holds at least [`RobustTuning::min_probability`].
    MinProbability,
}

impl Objective {
    /// The command-line and study-file name.
    pub fn name(self) -> &'static str {
        match self {
            Objective::SpecsHold => "specs_hold",
            Objective::Stable => "stable",
            Objective::MinProbability => "min_probability",
        }
    }
}

/// The uncertainty and the method of robust tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RobustTuning {
    /// The uncertain parameters (as `bauv robust`).
    pub uncertainty: Uncertainty,
    /// Actuator and sensor effects in each sampled step.
    pub realism: Realism,
    /// What is optimized.
    pub objective: Objective,
    /// The required probability that every spec holds (with `min_probability`).
    pub min_probability: Option<f64>,
    /// Confidence of the lower bounds (and β = 1 − confidence of the scenario bound).
    pub confidence: f64,
    /// Initial scenarios (`None`: from the scenario bound).
    pub scenarios: Option<usize>,
    /// Analysis samples per round.
    pub analysis_samples: usize,
    /// Rounds of optimize–analyse–enrich at most.
    pub max_rounds: usize,
    /// Validation samples.
    pub validation_samples: usize,
    /// Seed of the validation stream (the stream of `bauv robust --seed`).
    pub seed: u64,
    /// Seed of the tuning and analysis streams.
    pub tuning_seed: u64,
    /// Output feedback: the law on a Kalman estimate from these measurements, the filter
    /// designed on the nominal model and carried by every sampled vehicle (`None`: the law on
    /// the measured state).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
}

impl Default for RobustTuning {
    fn default() -> Self {
        RobustTuning {
            uncertainty: Uncertainty::none(),
            realism: Realism::default(),
            objective: Objective::SpecsHold,
            min_probability: None,
            confidence: 0.95,
            scenarios: None,
            analysis_samples: 1000,
            max_rounds: 4,
            validation_samples: 20_000,
            seed: 1,
            tuning_seed: 2,
            feedback: None,
        }
    }
}

impl RobustTuning {
    /// Checks the values and the size of the work; `prefix` names the fields.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let field = |name: &str| crate::sim::step::field_path(prefix, name);
        self.uncertainty.validate()?;
        self.realism.validate()?;
        if let Some(fb) = &self.feedback {
            fb.validate_for("a tuning")
                .map_err(|e| e.within(&field("feedback")))?;
        }
        check_finite(&field("confidence"), self.confidence)?;
        if !(self.confidence > 0.5 && self.confidence < 1.0) {
            return Err(Error::invalid(
                field("confidence"),
                self.confidence,
                "must be in (0.5, 1)",
            ));
        }
        match (self.objective, self.min_probability) {
            (Objective::MinProbability, None) => {
                return Err(Error::invalid(
                    field("min_probability"),
                    "none",
                    "the min_probability objective needs the required probability",
                ));
            }
            (Objective::MinProbability, Some(p)) => {
                check_finite(&field("min_probability"), p)?;
                if !(p > 0.0 && p < 1.0) {
                    return Err(Error::invalid(
                        field("min_probability"),
                        p,
                        "must be in (0, 1)",
                    ));
                }
                let needed = crate::robust::stats::samples_to_certify(p, self.confidence);
                if self.validation_samples < needed {
                    return Err(Error::invalid(
                        field("validation_samples"),
                        self.validation_samples,
                        format!(
                            "cannot certify {p} at {} even with no failure: needs at least {needed}",
                            self.confidence
                        ),
                    ));
                }
            }
            (_, Some(p)) => {
                return Err(Error::invalid(
                    field("min_probability"),
                    p,
                    "is only used by the min_probability objective",
                ));
            }
            _ => {}
        }
        if let Some(n) = self.scenarios
            && !(1..=MAX_SCENARIOS).contains(&n)
        {
            return Err(Error::invalid(
                field("scenarios"),
                n,
                format!("must be 1 to {MAX_SCENARIOS}"),
            ));
        }
        for (name, n, max) in [
            (
                "analysis_samples",
                self.analysis_samples,
                MAX_ANALYSIS_SAMPLES,
            ),
            (
                "validation_samples",
                self.validation_samples,
                MAX_VALIDATION_SAMPLES,
            ),
            ("max_rounds", self.max_rounds, MAX_ROUNDS),
        ] {
            if !(1..=max).contains(&n) {
                return Err(Error::invalid(
                    field(name),
                    n,
                    format!("must be 1 to {max}"),
                ));
            }
        }
        if self.seed == self.tuning_seed ^ TUNING_TAG
            || self.seed == self.tuning_seed ^ ANALYSIS_TAG
        {
            return Err(Error::invalid(
                field("tuning_seed"),
                self.tuning_seed,
                "gives the validation stream; choose another",
            ));
        }
        Ok(())
    }

    /// The initial scenario count: as given, or ⌈(2/ε)(ln(1/β) + 4)⌉ (at most
    /// [`MAX_SCENARIOS`]).
    pub(crate) fn scenario_count(&self) -> usize {
        self.scenarios
            .unwrap_or_else(|| (self.scenario_bound().ceil() as usize).min(MAX_SCENARIOS))
    }

    /// The sample-size bound sizing the scenario set (see the module docs).
    fn scenario_bound(&self) -> f64 {
        let beta = 1.0 - self.confidence;
        match self.min_probability {
            // A chance constraint P(specs) ≥ p: the scenario bound with ε = 1 − p.
            Some(p) => (2.0 / (1.0 - p)) * ((1.0 / beta).ln() + DECISION_VARIABLES),
            // A probability to maximize: estimated to ±ε with confidence 1 − β.
            None => (2.0 / beta).ln() / (2.0 * ESTIMATE_ACCURACY * ESTIMATE_ACCURACY),
        }
    }

    /// The sizing rule in words.
    fn scenario_rule(&self) -> String {
        let n = self.scenario_count();
        let beta = 1.0 - self.confidence;
        let capped = if self.scenarios.is_none() && n == MAX_SCENARIOS {
            format!(", capped at {MAX_SCENARIOS}")
        } else {
            String::new()
        };
        match (self.scenarios, self.min_probability) {
            (Some(n), _) => format!("{n} scenarios, as requested"),
            (None, Some(p)) => format!(
                "scenario bound N ≥ (2/ε)(ln(1/β) + d) with ε = {}, β = {}, d = 4 (Calafiore and Campi): {n}{capped}",
                rounded(1.0 - p),
                rounded(beta)
            ),
            (None, None) => format!(
                "Chernoff bound N ≥ ln(2/β)/(2ε²) with ε = {ESTIMATE_ACCURACY}, β = {} (Tempo, Calafiore and Dabbene): {n}{capped}",
                rounded(beta)
            ),
        }
    }
}

/// `x` to nine decimals in its shortest form (1 − 0.95 reads 0.05).
fn rounded(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// The tuning specs as Monte Carlo specs, in the order of [`super::SpecReport::entries`].
pub fn sample_specs(specs: &TuneSpecs) -> Vec<Spec> {
    let mut out = Vec::new();
    let mut push = |figure, bound: Option<f64>| {
        if let Some(bound) = bound {
            out.push(Spec { figure, bound });
        }
    };
    push(Figure::SettlingS, specs.settle_s);
    push(Figure::MaxBiasDeg, specs.max_bias_deg);
    push(Figure::WrongWayDeg, specs.max_undershoot_deg);
    push(Figure::SpectralRadius, specs.pole_radius);
    push(Figure::PhaseMarginDeg, specs.min_phase_margin_deg);
    push(Figure::DiskMargin, specs.min_disk_margin);
    out
}

/// How robust tuning ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum RobustTuneStatus {
    /// The returned design meets the nominal specs (and, for `min_probability`, the
    /// validated lower bound of the spec probability reaches the requirement).
    Met,
    /// The nominal specs hold but the validated lower bound stays below the required
    /// probability.
    NotCertified,
    /// The nominal tune does not meet the specs: the returned design is its best found.
    NominalNotMet,
}

/// One probability certified on the validation sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SpecProbability {
    /// The spec.
    pub spec: Spec,
    /// Validation samples meeting it.
    pub holds: Certified,
}

/// A validation sample singled out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct WorstSample {
    /// Its index in the validation stream (`bauv robust --seed` sample index).
    pub index: u64,
    /// Largest normalized spec violation (1: unstable or not settled).
    pub violation: f64,
    /// Its parameters.
    pub parameters: Vec<ParamValue>,
    /// Its figures.
    pub figures: SampleFigures,
}

/// A design's probabilities on the validation sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Probabilities {
    /// Diagonal of Q (μ = `mu`).
    pub q: [f64; 4],
    /// μ.
    pub mu: f64,
    /// Stable samples.
    pub stable: Certified,
    /// Each spec.
    pub specs: Vec<SpecProbability>,
    /// Every spec at once.
    pub joint: Certified,
    /// The worst samples by their largest normalized violation, worst first.
    pub worst: Vec<WorstSample>,
}

/// The validation of the returned and the nominal design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Validation {
    /// Seed of the validation stream.
    pub seed: u64,
    /// Samples.
    pub samples: usize,
    /// Confidence of the lower bounds.
    pub confidence: f64,
    /// The returned design.
    pub robust: Probabilities,
    /// The nominal tune's design.
    pub nominal: Probabilities,
}

/// One round of optimize–analyse–grow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Round {
    /// Scenarios drawn from the tuning stream the round optimized on.
    pub scenarios: usize,
    /// Worst-case plants (found unstable in earlier rounds) it had to keep stable.
    pub worst_cases: usize,
    /// Designs judged on them.
    pub designs: usize,
    /// The round's best: fraction of its scenarios where every spec holds.
    pub scenario_holds: f64,
    /// The round's best on the analysis sample: every spec holds.
    pub analysis_holds: f64,
    /// The round's best on the analysis sample: stable.
    pub analysis_stable: f64,
}

/// How the scenario set was built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ScenarioLog {
    /// The sizing rule, in words.
    pub rule: String,
    /// Initial scenarios.
    pub initial: usize,
    /// Scenarios drawn from the tuning stream at the end.
    pub last: usize,
    /// Worst-case plants at the end.
    pub worst_cases: usize,
    /// Analysis samples per round.
    pub analysis_samples: usize,
    /// Seed of the tuning and analysis streams.
    pub tuning_seed: u64,
    /// The rounds, in order.
    pub rounds: Vec<Round>,
    /// The round whose design is returned (0-based).
    pub chosen_round: usize,
}

/// A design of the Pareto front of nominal performance against probability.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FrontPoint {
    /// Diagonal of Q (μ = 1).
    pub q: [f64; 4],
    /// Nominal largest normalized spec violation (≤ 0: met; lower is better).
    pub nominal_violation: f64,
    /// Fraction of the final scenario set where every spec holds.
    pub holds: f64,
    /// Fraction of the final scenario set that is stable.
    pub stable: f64,
}

/// The outcome of [`tune_robust`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobustTuneOutcome {
    /// How it ended.
    pub status: RobustTuneStatus,
    /// What was optimized.
    pub objective: Objective,
    /// The required probability (with `min_probability`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_probability: Option<f64>,
    /// The returned design, judged on the nominal model as `bauv tune` judges.
    pub robust: TuneOutcome,
    /// The nominal tune's design, for comparison.
    pub nominal: TuneOutcome,
    /// Both designs on the independent validation sample.
    pub validation: Validation,
    /// The scenario set and rounds.
    pub scenarios: ScenarioLog,
    /// Designs of the last round not dominated in (nominal violation ↓, spec probability ↑),
    /// by nominal violation.
    pub front: Vec<FrontPoint>,
    /// Designs judged on scenarios, over all rounds.
    pub evaluations: usize,
}

/// A design judged on the scenario set.
#[derive(Debug, Clone)]
struct Scored {
    theta: Vec<f64>,
    nominal: Merit,
    holds: f64,
    stable: f64,
    /// Fraction of the worst-case plants it keeps stable (1 with none).
    worst_stable: f64,
    /// Mean over the scenarios of the largest normalized violation, clamped to \[−1, 1\].
    soft: f64,
}

/// The largest normalized violation of the specs on one sample, in \[−1, 1\] (1: unstable,
/// not settled, margins withheld).
fn violation(f: &SampleFigures, specs: &[Spec]) -> f64 {
    if !f.stable {
        return 1.0;
    }
    let withheld = f.margins.is_some_and(|m| m.withheld);
    specs
        .iter()
        .map(|s| {
            let v = match f.value(s.figure) {
                None if s.figure == Figure::SettlingS => 1.0,
                None if withheld && s.figure.is_margin() => 1.0,
                None => -1.0,
                Some(v) if s.figure.is_lower_bound() => (s.bound - v) / s.bound.abs().max(1e-12),
                Some(v) if s.figure == Figure::SpectralRadius => {
                    (v - s.bound) / (1.0 - s.bound).abs().max(1e-12)
                }
                Some(v) => (v - s.bound) / s.bound.abs().max(1e-12),
            };
            // A sample that meets a spec by the Monte Carlo rule counts as ≤ 0.
            if f.meets(s) { v.min(0.0) } else { v.max(1e-12) }
        })
        .fold(-1.0f64, f64::max)
        .clamp(-1.0, 1.0)
}

/// The lexicographic key of a design under the objective (smaller is better).
/// Nominal specs first, then stability on the worst-case plants, then the objective.
fn key(c: &Scored, objective: Objective, need: f64) -> [f64; 6] {
    if !c.nominal.met {
        return [1.0, c.nominal.worst, 0.0, 0.0, 0.0, 0.0];
    }
    let w = -c.worst_stable;
    match objective {
        Objective::SpecsHold => [0.0, w, -c.holds, c.soft, -c.stable, c.nominal.worst],
        Objective::Stable => [0.0, w, -c.stable, -c.holds, c.soft, c.nominal.worst],
        Objective::MinProbability if c.holds >= need => {
            [0.0, w, 0.0, c.nominal.worst, -c.holds, c.soft]
        }
        Objective::MinProbability => [0.0, w, 1.0, -c.holds, c.soft, c.nominal.worst],
    }
}

fn compare(a: &[f64; 6], b: &[f64; 6]) -> Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(Ordering::Equal)
}

/// The scenario set: plants drawn from the tuning stream (on which the probabilities are
/// estimated) and worst-case plants found unstable (which a design must keep stable).
struct Set {
    iid: Vec<Scenario>,
    worst: Vec<Scenario>,
}

/// The search state shared by the rounds.
struct Search<'a> {
    judge: Judge<'a>,
    mc: MonteCarlo,
    specs: Vec<Spec>,
    objective: Objective,
    need: f64,
}

impl Search<'_> {
    /// Each θ judged nominally, then (if nominally met) on every scenario and worst case; in
    /// order.
    fn score(&self, thetas: &[Vec<f64>], set: &Set) -> Result<Vec<Scored>> {
        thetas
            .par_iter()
            .map_init(StepEvaluator::new, |ev, theta| {
                let nominal = self.judge.merit(ev, theta);
                let mut c = Scored {
                    theta: theta.clone(),
                    nominal,
                    holds: 0.0,
                    stable: 0.0,
                    worst_stable: 0.0,
                    soft: f64::INFINITY,
                };
                if !nominal.met {
                    return Ok(c);
                }
                let Ok(design) = refine::design(&self.judge.grid.model, theta) else {
                    return Ok(c);
                };
                let mc = self.mc.with_design(design);
                let (mut holds, mut stable, mut soft) = (0usize, 0usize, 0.0);
                for s in &set.iid {
                    let f = mc.figures_on(s)?;
                    let v = violation(&f, &self.specs);
                    stable += usize::from(f.stable);
                    holds += usize::from(self.specs.iter().all(|sp| f.meets(sp)));
                    soft += v;
                }
                let n = set.iid.len().max(1) as f64;
                c.holds = holds as f64 / n;
                c.stable = stable as f64 / n;
                c.soft = soft / n;
                let mut kept = 0usize;
                for s in &set.worst {
                    kept += usize::from(mc.figures_on(s)?.stable);
                }
                c.worst_stable = if set.worst.is_empty() {
                    1.0
                } else {
                    kept as f64 / set.worst.len() as f64
                };
                Ok(c)
            })
            .collect()
    }

    fn rank(&self, c: &mut [Scored]) {
        c.sort_by(|a, b| {
            compare(
                &key(a, self.objective, self.need),
                &key(b, self.objective, self.need),
            )
        });
    }

    /// Starts judged; then, from each of the best `centres` distinct designs,
    /// shrinking Sobol boxes (1, 1/3, 1/9, 1/27 decade) around the best so far; then a
    /// compass search from the best (±h on each log q, h halved from 0.3 to 0.01 when no
    /// step improves). Every design judged, best first.
    fn optimize(&self, starts: Vec<Vec<f64>>, set: &Set, centres: usize) -> Result<Vec<Scored>> {
        let mut all = self.score(&starts, set)?;
        self.rank(&mut all);
        for centre in distinct(&all, centres) {
            let mut centre = centre;
            let mut half = std::f64::consts::LN_10;
            for _ in 0..4 {
                let thetas: Vec<Vec<f64>> = sobol(POLISH_POINTS + 1, 4)
                    .into_iter()
                    .skip(1)
                    .map(|u| {
                        (0..4)
                            .map(|i| {
                                (centre[i] + (2.0 * u[i] - 1.0) * half).clamp(LOG_Q_MIN, LOG_Q_MAX)
                            })
                            .collect()
                    })
                    .collect();
                let mut box_best = self.score(&thetas, set)?;
                box_best.push(
                    all.iter()
                        .find(|c| c.theta == centre)
                        .cloned()
                        .expect("the centre was judged"),
                );
                self.rank(&mut box_best);
                centre = box_best[0].theta.clone();
                all.extend(box_best);
                half /= 3.0;
            }
        }
        self.rank(&mut all);
        let mut best = all[0].clone();
        let mut h = 0.3;
        while h >= 0.01 {
            let thetas: Vec<Vec<f64>> = (0..8)
                .map(|j| {
                    let mut t = best.theta.clone();
                    let i = j / 2;
                    let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                    t[i] = (t[i] + sign * h).clamp(LOG_Q_MIN, LOG_Q_MAX);
                    t
                })
                .collect();
            let mut trial = self.score(&thetas, set)?;
            self.rank(&mut trial);
            let better = compare(
                &key(&trial[0], self.objective, self.need),
                &key(&best, self.objective, self.need),
            )
            .is_lt();
            if better {
                best = trial[0].clone();
            } else {
                h *= 0.5;
            }
            all.extend(trial);
        }
        self.rank(&mut all);
        Ok(all)
    }
}

/// The first `n` designs whose θ differ from every earlier one by a tenth of a decade.
fn distinct(c: &[Scored], n: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for cand in c {
        if out.len() == n {
            break;
        }
        let far = |o: &Vec<f64>| o.iter().zip(&cand.theta).any(|(a, b)| (a - b).abs() > 0.23);
        if out.iter().all(far) {
            out.push(cand.theta.clone());
        }
    }
    out
}

/// Tunes the weights for the probability of meeting the specs under `robust.uncertainty`,
/// the nominal specs held (see the module docs). Diagonal weights only.
pub fn tune_robust(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    robust: &RobustTuning,
) -> Result<RobustTuneOutcome> {
    run(
        point,
        specs,
        settings,
        robust,
        0..robust.validation_samples as u64,
    )
}

/// [`tune_robust`] with the validation run on the samples `range` only (a shard's slice);
/// everything else is the whole run's.
fn run(
    point: &DesignSpec,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    robust: &RobustTuning,
    range: std::ops::Range<u64>,
) -> Result<RobustTuneOutcome> {
    specs.validate("")?;
    settings.validate("")?;
    robust.validate("robust")?;
    if settings.family != Family::Diagonal {
        return Err(Error::invalid(
            "family",
            "full",
            "robust tuning searches the diagonal family only",
        ));
    }
    let sample_specs = sample_specs(specs);
    if sample_specs.is_empty() && robust.objective != Objective::Stable {
        return Err(Error::invalid(
            "specs",
            "none",
            "robust tuning for the spec probability needs at least one spec",
        ));
    }
    // The Monte Carlo's step is the tuning's own.
    let step_settings = specs.step(settings);
    let request = |weights: LqrWeights, samples: usize| RobustRequest {
        design: DesignSpec {
            weights,
            ..point.clone()
        },
        uncertainty: robust.uncertainty.clone(),
        samples,
        seed: robust.seed,
        step: step_settings,
        realism: robust.realism.clone(),
        specs: sample_specs.clone(),
        search: SearchSettings::default(),
        feedback: robust.feedback.clone(),
    };
    // Sized before any work: the Monte Carlo request checks samples and step points.
    request(point.weights, robust.validation_samples).validate()?;

    // 1. Nominal first.
    let nominal = super::tune_with(point, specs, settings, robust.feedback.as_ref())?;
    let nominal_weights = nominal.weights();
    // Only a spec on the delay margin needs it; the search and validation leave it out otherwise.
    let delay = sample_specs
        .iter()
        .any(|s| s.figure == Figure::DelayMarginS);
    let mc = MonteCarlo::new(&request(nominal_weights, robust.validation_samples))?
        .with_delay_margin(delay);
    let confidence = robust.confidence;
    let validate = |weights: LqrWeights| -> Result<Probabilities> {
        validation_on(
            &request(weights, robust.validation_samples),
            &sample_specs,
            confidence,
            range.clone(),
        )
    };
    let initial = robust.scenario_count();
    let rule = robust.scenario_rule();
    // Without uncertainty every sampled plant is the nominal one: the nominal design is the
    // answer, and so is a nominal design that does not meet the specs.
    let certain = robust.uncertainty.0.iter().all(|u| u.bound() == 0.0);
    if nominal.status != TuneStatus::Met || certain {
        let nominal_p = validate(nominal_weights)?;
        let validation = Validation {
            seed: robust.seed,
            samples: robust.validation_samples,
            confidence,
            robust: nominal_p.clone(),
            nominal: nominal_p,
        };
        return Ok(RobustTuneOutcome {
            status: status_of(&nominal, robust.min_probability, &validation),
            objective: robust.objective,
            min_probability: robust.min_probability,
            robust: nominal.clone(),
            nominal,
            validation,
            scenarios: ScenarioLog {
                rule,
                initial: 0,
                last: 0,
                worst_cases: 0,
                analysis_samples: robust.analysis_samples,
                tuning_seed: robust.tuning_seed,
                rounds: Vec::new(),
                chosen_round: 0,
            },
            front: Vec::new(),
            evaluations: 0,
        });
    }

    let step = specs.step(settings);
    let model = point.plant()?;
    let discrete = discretize(&model, &point.fins, point.operating_point())?;
    let plant = HybridPlant::new(
        &model,
        &point.fins,
        point.operating_point(),
        step.points_per_period,
    )?;
    let grid = Grid::new(discrete, &plant, &step).with_estimator(mc.filter().cloned());
    let search = Search {
        judge: Judge {
            grid: &grid,
            step: &step,
            specs,
            duration: settings.duration,
        },
        mc,
        specs: sample_specs.clone(),
        objective: robust.objective,
        need: robust.min_probability.unwrap_or(0.0),
    };

    // 2. The scenario set and the analysis sample, each plant discretized once.
    let draw = |tag: u64, range: std::ops::Range<u64>| -> Result<Vec<Scenario>> {
        range
            .into_par_iter()
            .map(|i| search.mc.scenario(robust.tuning_seed ^ tag, i))
            .collect()
    };
    let mut set = Set {
        iid: draw(TUNING_TAG, 0..initial as u64)?,
        worst: Vec::new(),
    };
    let analysis = draw(ANALYSIS_TAG, 0..robust.analysis_samples as u64)?;

    // 3. Starts: the nominally met points of a Sobol pass, and the nominal design.
    let theta0 = refine::log_q(&nominal_weights);
    let mut global: Vec<Scored> = {
        let thetas: Vec<Vec<f64>> = sobol(settings.global_points, 4)
            .into_iter()
            .map(|u| {
                (0..4)
                    .map(|i| LOG_Q_MIN + u[i] * (LOG_Q_MAX - LOG_Q_MIN))
                    .collect()
            })
            .collect();
        let merits = search.judge.merits(&thetas);
        thetas
            .into_iter()
            .zip(merits)
            .filter(|(_, m)| m.met)
            .map(|(theta, nominal)| Scored {
                theta,
                nominal,
                holds: 0.0,
                stable: 0.0,
                worst_stable: 0.0,
                soft: 0.0,
            })
            .collect()
    };
    global.sort_by(|a, b| a.nominal.cmp(&b.nominal));
    let mut starts = vec![theta0.clone()];
    starts.extend(distinct(&global, GLOBAL_STARTS));
    // And a box of ±one decade around the nominal design.
    starts.extend(sobol(LOCAL_STARTS + 1, 4).into_iter().skip(1).map(|u| {
        (0..4)
            .map(|i| {
                (theta0[i] + (2.0 * u[i] - 1.0) * std::f64::consts::LN_10)
                    .clamp(LOG_Q_MIN, LOG_Q_MAX)
            })
            .collect::<Vec<f64>>()
    }));

    let mut rounds = Vec::new();
    let mut evaluations = 0;
    let mut best: Option<(usize, Scored, [f64; 6])> = None;
    let mut pool: Vec<Scored>;
    loop {
        // The first round polishes from several designs, later ones from their best.
        let centres = if rounds.is_empty() { POLISH_CENTRES } else { 1 };
        pool = search.optimize(std::mem::take(&mut starts), &set, centres)?;
        evaluations += pool.len();
        // Analyse the round's best few on the analysis sample; the best there is the
        // round's design (the scenario estimate of the very best is optimistic).
        let mut analysed: Vec<(Scored, Vec<SampleFigures>)> = Vec::new();
        for theta in distinct(&pool, ANALYSED) {
            let c = pool
                .iter()
                .find(|c| c.theta == theta)
                .cloned()
                .expect("from the pool");
            if !c.nominal.met && !analysed.is_empty() {
                continue;
            }
            let figures: Vec<SampleFigures> = match refine::design(&grid.model, &c.theta) {
                Ok(d) => {
                    let mc = search.mc.with_design(d);
                    analysis
                        .par_iter()
                        .map(|s| mc.figures_on(s))
                        .collect::<Result<_>>()?
                }
                Err(_) => Vec::new(),
            };
            let n = figures.len().max(1) as f64;
            let on_analysis = Scored {
                holds: figures
                    .iter()
                    .filter(|f| sample_specs.iter().all(|s| f.meets(s)))
                    .count() as f64
                    / n,
                stable: figures.iter().filter(|f| f.stable).count() as f64 / n,
                soft: figures
                    .iter()
                    .map(|f| violation(f, &sample_specs))
                    .sum::<f64>()
                    / n,
                ..c
            };
            analysed.push((on_analysis, figures));
        }
        analysed.sort_by(|a, b| {
            compare(
                &key(&a.0, robust.objective, search.need),
                &key(&b.0, robust.objective, search.need),
            )
        });
        let (on_analysis, figures) = analysed.swap_remove(0);
        let chosen = pool
            .iter()
            .find(|c| c.theta == on_analysis.theta)
            .cloned()
            .expect("from the pool");
        let (holds, stable) = (on_analysis.holds, on_analysis.stable);
        let k = key(&on_analysis, robust.objective, search.need);
        let round = rounds.len();
        let improved = best
            .as_ref()
            .is_none_or(|(_, _, bk)| compare(&k, bk).is_lt());
        if improved {
            best = Some((round, chosen.clone(), k));
        }
        // Grow: as many fresh plants again, and the unstable plants the analysis and a
        // pattern search over the uncertainty box found, as worst cases.
        let mut unstable: Vec<Scenario> = figures
            .iter()
            .zip(&analysis)
            .filter(|(f, _)| !f.stable)
            .take(ENRICH)
            .map(|(_, s)| s.clone())
            .collect();
        if let Ok(d) = refine::design(&grid.model, &chosen.theta) {
            let mc = search.mc.with_design(d);
            let records: Vec<SampleRecord> = figures
                .iter()
                .enumerate()
                .map(|(i, f)| SampleRecord {
                    index: i as u64,
                    delta: analysis[i].delta.clone(),
                    draws: 1,
                    figures: *f,
                })
                .collect();
            if let Some(w) = mc.search(&records)?
                && !w.point.figures.stable
            {
                let delta: Vec<f64> = w.point.parameters.iter().map(|p| p.delta).collect();
                unstable.push(mc.scenario_of(&delta, 0)?);
            }
        }
        let room = MAX_SCENARIOS.saturating_sub(set.iid.len() + set.worst.len());
        let grow = improved && round + 1 < robust.max_rounds && room > 0;
        let fresh = initial.min(room);
        rounds.push(Round {
            scenarios: set.iid.len(),
            worst_cases: set.worst.len(),
            designs: pool.len(),
            scenario_holds: chosen.holds,
            analysis_holds: holds,
            analysis_stable: stable,
        });
        if !grow {
            break;
        }
        let from = set.iid.len() as u64;
        set.iid.extend(draw(TUNING_TAG, from..from + fresh as u64)?);
        let room = room - fresh;
        set.worst.extend(unstable.into_iter().take(room));
        starts = distinct(&pool, CARRIED);
    }
    let (chosen_round, chosen, _) = best.expect("at least one round");

    // The front of the last round (every design there judged on the same scenarios).
    let mut met: Vec<&Scored> = pool.iter().filter(|c| c.nominal.met).collect();
    met.sort_by(|a, b| {
        a.nominal
            .worst
            .total_cmp(&b.nominal.worst)
            .then(b.holds.total_cmp(&a.holds))
    });
    let mut front: Vec<FrontPoint> = Vec::new();
    for c in met {
        if front.last().is_none_or(|f| c.holds > f.holds) {
            front.push(FrontPoint {
                q: [0, 1, 2, 3].map(|i| c.theta[i].exp()),
                nominal_violation: c.nominal.worst,
                holds: c.holds,
                stable: c.stable,
            });
        }
    }

    if front.len() > MAX_FRONT {
        // Evenly thinned, both ends kept.
        let n = front.len();
        front = (0..MAX_FRONT)
            .map(|k| front[k * (n - 1) / (MAX_FRONT - 1)])
            .collect();
    }

    // 4. The returned design judged nominally, and both validated.
    let design = refine::design(&grid.model, &chosen.theta).map_err(|e| {
        Error::invalid(
            "robust",
            format!(
                "q = {:?}",
                chosen.theta.iter().map(|t| t.exp()).collect::<Vec<_>>()
            ),
            format!("the chosen weights lost their stabilizing solution: {e}"),
        )
    })?;
    let weights = design.weights;
    let robust_outcome =
        super::evaluate_with(point, specs, settings, &weights, robust.feedback.as_ref())?;
    let validation = Validation {
        seed: robust.seed,
        samples: robust.validation_samples,
        confidence,
        robust: validate(weights)?,
        nominal: validate(nominal_weights)?,
    };
    let status = status_of(&robust_outcome, robust.min_probability, &validation);
    Ok(RobustTuneOutcome {
        status,
        objective: robust.objective,
        min_probability: robust.min_probability,
        robust: robust_outcome,
        nominal,
        validation,
        scenarios: ScenarioLog {
            rule,
            initial,
            last: set.iid.len(),
            worst_cases: set.worst.len(),
            analysis_samples: robust.analysis_samples,
            tuning_seed: robust.tuning_seed,
            rounds,
            chosen_round,
        },
        front,
        evaluations,
    })
}

/// How a run ended, from the returned design's nominal verdict and its validation.
fn status_of(
    robust: &TuneOutcome,
    min_probability: Option<f64>,
    v: &Validation,
) -> RobustTuneStatus {
    match (robust.status, min_probability) {
        (TuneStatus::Met, Some(p)) if v.robust.joint.lower < p => RobustTuneStatus::NotCertified,
        (TuneStatus::Met, _) => RobustTuneStatus::Met,
        _ => RobustTuneStatus::NominalNotMet,
    }
}

/// A design's probabilities on the validation stream: exactly the samples of `bauv robust`
/// with the request's seed.
pub fn validation(req: &RobustRequest, specs: &[Spec], confidence: f64) -> Result<Probabilities> {
    validation_on(req, specs, confidence, 0..req.samples as u64)
}

/// [`validation`] on the samples `range` of the stream only.
fn validation_on(
    req: &RobustRequest,
    specs: &[Spec],
    confidence: f64,
    range: std::ops::Range<u64>,
) -> Result<Probabilities> {
    let delay = specs.iter().any(|s| s.figure == Figure::DelayMarginS);
    let ev = MonteCarlo::new(req)?.with_delay_margin(delay);
    let records = ev.samples(range)?;
    let n = records.len();
    let stable = records.iter().filter(|r| r.figures.stable).count();
    let joint = records
        .iter()
        .filter(|r| specs.iter().all(|s| r.figures.meets(s)))
        .count();
    let per_spec = specs
        .iter()
        .map(|s| SpecProbability {
            spec: *s,
            holds: Certified::new(
                records.iter().filter(|r| r.figures.meets(s)).count(),
                n,
                confidence,
            ),
        })
        .collect();
    let mut order: Vec<(f64, &SampleRecord)> = records
        .iter()
        .map(|r| (violation(&r.figures, specs), r))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.index.cmp(&b.1.index)));
    let worst = order
        .iter()
        .take(WORST_REPORTED)
        .map(|(v, r)| WorstSample {
            index: r.index,
            violation: *v,
            parameters: ev.parameters(&r.delta),
            figures: r.figures,
        })
        .collect();
    Ok(Probabilities {
        q: req.design.weights.q,
        mu: req.design.weights.mu,
        stable: Certified::new(stable, n, confidence),
        specs: per_spec,
        joint: Certified::new(joint, n, confidence),
        worst,
    })
}

/// What a robust tuning computes: the design point, the specs, the tuner's settings and the
/// robust tuning (a shard file's request).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustTuneRequest {
    /// The design point (its weights start the nominal tune).
    pub point: DesignSpec,
    /// The specs.
    pub specs: TuneSpecs,
    /// The nominal tuner's settings.
    pub settings: TuneSettings,
    /// The uncertainty and the method.
    pub robust: RobustTuning,
}

impl RobustTuneRequest {
    /// Checks every value before any work.
    pub fn validate(&self) -> Result<()> {
        self.point.weights.validate()?;
        self.point.vehicle.model()?;
        self.point.fins.validate()?;
        self.point.operating_point().validate()?;
        self.specs.validate("")?;
        self.settings.validate("")?;
        self.robust.validate("robust")
    }
}

/// The `format_version` of the `bauv tune --robust --json` object ([`RobustTuneOutcome`], as
/// [`crate::store::Versioned`]).
pub const ROBUST_TUNE_FORMAT_VERSION: &str = "1";

/// One shard of a robust tuning (`bauv tune --robust --shard K/M --out FILE`): the whole
/// tuning (deterministic, so every shard finds the same designs) with the validation run on
/// the shard's slice of the validation samples only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RobustTuneShardFile {
    /// [`crate::shard::SHARD_FORMAT_VERSION`].
    pub format_version: String,
    /// Always [`ShardKind::RobustTune`].
    pub kind: ShardKind,
    /// The whole run's request.
    pub request: RobustTuneRequest,
    /// Which shard.
    pub shard: Shard,
    /// The outcome, its validation counts over the shard's slice.
    pub outcome: RobustTuneOutcome,
}

/// Runs shard `shard` of the request.
pub fn tune_robust_shard(req: &RobustTuneRequest, shard: Shard) -> Result<RobustTuneShardFile> {
    shard.validate()?;
    req.validate()?;
    let outcome = run(
        &req.point,
        &req.specs,
        &req.settings,
        &req.robust,
        shard.range(req.robust.validation_samples),
    )?;
    Ok(RobustTuneShardFile {
        format_version: crate::shard::SHARD_FORMAT_VERSION.into(),
        kind: ShardKind::RobustTune,
        request: req.clone(),
        shard,
        outcome,
    })
}

/// Combines every shard of one robust tuning into the outcome of the whole run, value for
/// value: one request, one M, each K once, the same designs in every shard, each shard's
/// counts over exactly its slice.
pub fn merge(shards: &[RobustTuneShardFile]) -> Result<RobustTuneOutcome> {
    let bad = |what: String| Error::invalid("shards", "the set", what);
    let first = shards
        .first()
        .ok_or_else(|| bad("needs at least one shard".into()))?;
    let (req, m) = (&first.request, first.shard.m);
    let n = req.robust.validation_samples;
    let mut seen = vec![false; m.min(crate::shard::MAX_SHARDS)];
    for s in shards {
        s.shard.validate()?;
        if s.kind != ShardKind::RobustTune || &s.request != req || s.shard.m != m {
            return Err(bad(format!(
                "shard {}/{} is not of the run of the first",
                s.shard.k, s.shard.m
            )));
        }
        if std::mem::replace(&mut seen[s.shard.k], true) {
            return Err(bad(format!("shard {}/{m} is given twice", s.shard.k)));
        }
        let (a, b) = (&s.outcome, &first.outcome);
        let same_run = a.objective == b.objective
            && a.min_probability == b.min_probability
            && a.robust == b.robust
            && a.nominal == b.nominal
            && a.scenarios == b.scenarios
            && a.front == b.front
            && a.evaluations == b.evaluations;
        if !same_run {
            return Err(bad(format!(
                "shard {}/{m} tuned other designs than shard {}/{m}",
                s.shard.k, first.shard.k
            )));
        }
        let r = s.shard.range(n);
        let len = (r.end - r.start) as usize;
        let v = &a.validation;
        for p in [&v.robust, &v.nominal] {
            let counts = [p.stable.of, p.joint.of]
                .into_iter()
                .chain(p.specs.iter().map(|x| x.holds.of));
            let within = [&p.stable, &p.joint]
                .into_iter()
                .chain(p.specs.iter().map(|x| &x.holds))
                .all(|c| c.count <= c.of);
            if counts.into_iter().any(|of| of != len)
                || !within
                || p.worst.iter().any(|w| !r.contains(&w.index))
            {
                return Err(bad(format!(
                    "shard {}/{m} does not hold the counts of samples {}..{}",
                    s.shard.k, r.start, r.end
                )));
            }
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(bad(format!("shard {k}/{m} is missing")));
    }
    let conf = req.robust.confidence;
    let total = |pick: fn(&Validation) -> &Probabilities| -> Result<Probabilities> {
        let p0 = pick(&first.outcome.validation);
        let sum = |f: &dyn Fn(&Probabilities) -> usize| -> usize {
            shards.iter().map(|s| f(pick(&s.outcome.validation))).sum()
        };
        let mut specs = Vec::new();
        for (i, sp) in p0.specs.iter().enumerate() {
            if shards
                .iter()
                .any(|s| pick(&s.outcome.validation).specs.get(i).map(|x| x.spec) != Some(sp.spec))
            {
                return Err(bad("the shards judge different specs".into()));
            }
            specs.push(SpecProbability {
                spec: sp.spec,
                holds: Certified::new(sum(&|p| p.specs[i].holds.count), n, conf),
            });
        }
        let mut worst: Vec<WorstSample> = shards
            .iter()
            .flat_map(|s| pick(&s.outcome.validation).worst.iter().cloned())
            .collect();
        worst.sort_by(|a, b| {
            b.violation
                .total_cmp(&a.violation)
                .then(a.index.cmp(&b.index))
        });
        worst.truncate(WORST_REPORTED);
        Ok(Probabilities {
            q: p0.q,
            mu: p0.mu,
            stable: Certified::new(sum(&|p| p.stable.count), n, conf),
            specs,
            joint: Certified::new(sum(&|p| p.joint.count), n, conf),
            worst,
        })
    };
    let validation = Validation {
        seed: first.outcome.validation.seed,
        samples: n,
        confidence: conf,
        robust: total(|v| &v.robust)?,
        nominal: total(|v| &v.nominal)?,
    };
    let mut out = first.outcome.clone();
    out.status = status_of(&out.robust, out.min_probability, &validation);
    out.validation = validation;
    Ok(out)
}
