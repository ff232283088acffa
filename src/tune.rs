//! Constrained tuning of the LQR weights (diagonal Q, μ) from step-response specs.
//!
//! A designer states specs for the heading set-point step: settle within ±`band` of the set
//! point by T seconds, keep |β| ≤ B, swing the wrong way by at most U, keep the closed-loop
//! pole radius ≤ R. Every spec is judged on the intersample heading of the hybrid
//! simulation, on the same grid as [`crate::metrics::StepMetrics`].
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
//! The returned gain is always the DARE gain of the returned weights.
#![allow(non_snake_case)]

use nalgebra::{Matrix4, RowVector3, RowVector4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::analysis::Cx;
use crate::control::lqr::{self, LqrController, LqrDesign, LqrWeights};
use crate::convex::{Qp, QpFailure};
use crate::discretize::{DiscreteModel, discretize};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::fin::FinData;
use crate::metrics::StepMetrics;
use crate::riccati::DareFailure;
use crate::sim::{HybridPlant, TimeResponse};
use crate::vehicle::YawModel;

/// The specs of a tuning problem; a spec left out is not imposed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
}

impl Default for TuneSpecs {
    fn default() -> Self {
        TuneSpecs {
            step_deg: 15.0,
            band: 0.02,
            settle_s: None,
            max_bias_deg: None,
            max_undershoot_deg: None,
            pole_radius: None,
        }
    }
}

impl TuneSpecs {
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
        if self.settle_s.is_none()
            && self.max_bias_deg.is_none()
            && self.max_undershoot_deg.is_none()
            && self.pole_radius.is_none()
        {
            return Err(Error::invalid(
                field("specs"),
                "none",
                "give at least one of settle_s, max_bias_deg, max_undershoot_deg, pole_radius",
            ));
        }
        Ok(())
    }
}

/// `prefix.name`, or `name` without a prefix.
fn field_path(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// Numerical settings of the tuner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TuneSettings {
    /// Simulated time of the step \[s\]; the specs are judged over it.
    pub duration: f64,
    /// Intersample points per fin period.
    pub points_per_period: usize,
    /// Margin the refinement aims for on every spec, as a fraction of its scale (0.05: a
    /// bias limit of 1.2° is aimed at 1.14°).
    pub margin: f64,
    /// Trust-region LP steps at most.
    pub max_iterations: usize,
}

impl Default for TuneSettings {
    fn default() -> Self {
        TuneSettings {
            duration: 30.0,
            points_per_period: 20,
            margin: 0.05,
            max_iterations: 60,
        }
    }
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

/// One spec as required and as achieved in the hybrid simulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpecCheck {
    /// The requirement (an upper bound).
    pub required: f64,
    /// The value in the simulation; `None` for a settling time when the heading never
    /// settles.
    pub achieved: Option<f64>,
    /// Whether the requirement holds.
    pub met: bool,
}

impl SpecCheck {
    fn new(required: f64, achieved: Option<f64>) -> Self {
        SpecCheck {
            required,
            achieved,
            met: achieved.is_some_and(|a| a <= required),
        }
    }
}

/// The imposed specs, each as required and achieved.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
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
}

impl SpecReport {
    /// All imposed specs hold.
    pub fn all_met(&self) -> bool {
        [
            self.settle_s,
            self.max_bias_deg,
            self.max_undershoot_deg,
            self.pole_radius,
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
        ] {
            if let Some(s) = s {
                out.push((name, s));
            }
        }
        out
    }
}

/// The step response of one set of weights, as the hybrid simulation measures it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepFigures {
    /// Settling time into the band \[s\] (`None`: not settled at the end).
    pub settle_s: Option<f64>,
    /// Largest |β| \[deg\].
    pub max_bias_deg: f64,
    /// Wrong-way swing \[deg\].
    pub max_undershoot_deg: f64,
    /// Overshoot beyond ψ* \[deg\].
    pub overshoot_deg: f64,
    /// Closed-loop spectral radius.
    pub pole_radius: f64,
}

/// A spec that no bias sequence can meet, with the nearest achievable value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BindingSpec {
    /// Which spec (`settle_s`, `max_bias_deg`, `max_undershoot_deg`).
    pub spec: String,
    /// The requirement.
    pub required: f64,
    /// The best value any bias sequence reaches with the other specs held; `None` when the
    /// other specs cannot be met together even with this one free.
    pub nearest_achievable: Option<f64>,
}

/// How a tuning run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TuneStatus {
    /// The returned weights meet every spec in the hybrid simulation.
    Met,
    /// Some bias sequence meets the specs, but no LQR weights were found that do; the
    /// returned weights are the best found.
    NotMet,
    /// No bias sequence switching every T* meets the specs on the simulated horizon.
    Infeasible,
    /// No weights tried give a stabilizing Riccati solution at this design point.
    NoStabilizingDesign,
}

/// The outcome of [`tune`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuneOutcome {
    /// How it ended.
    pub status: TuneStatus,
    /// Why there is no design (with [`TuneStatus::NoStabilizingDesign`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Diagonal of Q on x_a = (v, r, ψ, x_I).
    pub q: [f64; 4],
    /// Weight μ on β².
    pub mu: f64,
    /// K = the DARE gain of (q, μ), β = −K x_a (`None` without a stabilizing solution).
    pub gain: Option<[f64; 4]>,
    /// Closed-loop poles, largest modulus first.
    pub closed_loop_poles: Vec<Cx>,
    /// Relative Riccati residual of the returned design.
    pub riccati_residual: Option<f64>,
    /// The imposed specs, required and achieved.
    pub specs: SpecReport,
    /// Every step figure of the returned weights.
    pub response: Option<StepFigures>,
    /// Specs no bias sequence can meet (infeasible runs).
    pub binding: Vec<BindingSpec>,
    /// Weights recovered by inverse LQR from the constrained trajectory, if that step ran.
    pub inverse_lqr: Option<LqrWeights>,
    /// Trust-region LP steps taken.
    pub iterations: usize,
    /// Largest normalized spec violation at the end (≤ 0: all met; −margin: met with margin).
    #[serde(deserialize_with = "crate::store::f64_or_nan")]
    pub worst_violation: f64,
}

impl TuneOutcome {
    /// The returned weights.
    pub fn weights(&self) -> LqrWeights {
        LqrWeights {
            q: self.q,
            mu: self.mu,
        }
    }

    /// A one-line account of an infeasible or unmet run (empty when met).
    pub fn diagnosis(&self) -> String {
        match self.status {
            TuneStatus::Met => String::new(),
            TuneStatus::NoStabilizingDesign => format!(
                "no stabilizing LQR design at this point: {}",
                self.reason
                    .as_deref()
                    .unwrap_or("the Riccati equation has no solution")
            ),
            TuneStatus::Infeasible => {
                let parts: Vec<String> = self.binding.iter().map(describe_binding).collect();
                format!(
                    "infeasible: no bias sequence switching every T* meets the specs; {}",
                    parts.join("; ")
                )
            }
            TuneStatus::NotMet => {
                let broken: Vec<String> = self
                    .specs
                    .entries()
                    .into_iter()
                    .filter(|(_, s)| !s.met)
                    .map(|(name, s)| {
                        format!(
                            "{name} reaches {} (required ≤ {})",
                            s.achieved
                                .map_or("never settles".to_string(), |a| format!("{a:.4}")),
                            s.required
                        )
                    })
                    .collect();
                format!(
                    "not met: a bias sequence meeting the specs exists, but the best LQR weights found miss: {}",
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

/// The step response of the sampled loop at every intersample point, as affine maps.
#[derive(Debug, Clone)]
struct Grid {
    model: DiscreteModel,
    /// ψ(kT* + j h) = m_j·x\[k\] + c_j + b_j β_k.
    rows: Vec<(RowVector3<f64>, f64, f64)>,
    /// Samples k = 0..=samples.
    samples: usize,
    h: f64,
    setpoint: f64,
}

/// A closed-loop step response on the grid.
#[derive(Debug, Clone)]
struct Response {
    /// Heading at every point.
    psi: Vec<f64>,
    /// Bias at every sample (k = 0..=samples).
    beta: Vec<f64>,
    /// Closed-loop pole moduli, largest first.
    moduli: [f64; 4],
}

impl Grid {
    fn points(&self) -> usize {
        self.samples * self.rows.len() + 1
    }

    fn time(&self, p: usize) -> f64 {
        p as f64 * self.h
    }

    fn simulate(&self, gain: &RowVector4<f64>) -> (Vec<f64>, Vec<f64>) {
        let per = self.rows.len();
        let mut psi = Vec::with_capacity(self.points());
        let mut beta = Vec::with_capacity(self.samples + 1);
        let mut x = Vector3::zeros();
        let mut x_i = 0.0;
        for k in 0..=self.samples {
            let xa = Vector4::new(x[0], x[1], x[2], x_i);
            let b = -(gain * xa)[0];
            beta.push(b);
            if k == self.samples {
                psi.push(x[2]);
                break;
            }
            for (m, c, bj) in &self.rows[..per] {
                psi.push((m * x)[0] + c + bj * b);
            }
            x_i += self.setpoint - x[2];
            x = self.model.A_d * x + self.model.B_d * b + self.model.d;
        }
        (psi, beta)
    }
}

/// One family of rows of the spec constraints: normalized violation v = (σ·value − limit)/scale.
#[derive(Debug, Clone, Copy)]
struct Limits {
    setpoint: f64,
    sign: f64,
    band: f64,
    settle: Option<f64>,
    bias: Option<f64>,
    undershoot: Option<(f64, f64)>,
    radius: Option<(f64, f64)>,
}

impl Limits {
    fn new(specs: &TuneSpecs) -> Self {
        let setpoint = specs.step_deg.to_radians();
        let band = specs.band * setpoint.abs();
        Limits {
            setpoint,
            sign: setpoint.signum(),
            band,
            settle: specs.settle_s,
            bias: specs.max_bias_deg.map(f64::to_radians),
            undershoot: specs
                .max_undershoot_deg
                .map(|u| (u.to_radians(), u.to_radians().max(band))),
            radius: specs.pole_radius.map(|r| (r, (1.0 - r).max(0.01))),
        }
    }

    /// Every constraint row of a response, family by family in time order: (the quantity,
    /// σ, limit, scale); the normalized violation is (σ·value − limit)/scale.
    fn rows(&self, grid: &Grid, resp: &Response) -> Vec<Row> {
        let mut out = Vec::new();
        if let Some(t_s) = self.settle {
            for (p, &psi) in resp.psi.iter().enumerate() {
                if grid.time(p) >= t_s - 1e-12 {
                    let s = if psi >= self.setpoint { 1.0 } else { -1.0 };
                    // σ(ψ − ψ*) ≤ band  ⇔  σψ ≤ band + σψ*.
                    out.push((
                        Quantity::Psi(p),
                        s,
                        self.band + s * self.setpoint,
                        self.band,
                    ));
                }
            }
        }
        if let Some(b) = self.bias {
            for (k, &beta) in resp.beta.iter().enumerate() {
                let s = if beta >= 0.0 { 1.0 } else { -1.0 };
                out.push((Quantity::Beta(k), s, b, b));
            }
        }
        if let Some((u, scale)) = self.undershoot {
            for p in 0..resp.psi.len() {
                out.push((Quantity::Psi(p), -self.sign, u, scale));
            }
        }
        if let Some((r, scale)) = self.radius {
            // Every pole modulus (largest first), so a step that shrinks one cannot hide
            // another growing past the bound.
            for i in 0..4 {
                out.push((Quantity::Modulus(i), 1.0, r, scale));
            }
        }
        out
    }
}

type Row = (Quantity, f64, f64, f64);

#[derive(Debug, Clone, Copy)]
enum Quantity {
    Psi(usize),
    Beta(usize),
    Modulus(usize),
}

impl Response {
    fn value(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Psi(p) => self.psi[p],
            Quantity::Beta(k) => self.beta[k],
            Quantity::Modulus(i) => self.moduli[i],
        }
    }
}

fn worst(rows: &[Row], resp: &Response) -> f64 {
    rows.iter()
        .map(|&(q, s, lim, scale)| (s * resp.value(q) - lim) / scale)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Bounds of log q (q relative to μ = 1).
const LOG_Q_MIN: f64 = -13.815510557964274; // ln 1e-6
const LOG_Q_MAX: f64 = 20.72326583694641; // ln 1e9

struct Evaluator<'a> {
    grid: &'a Grid,
    limits: Limits,
}

impl Evaluator<'_> {
    fn design(&self, theta: &[f64; 4]) -> std::result::Result<LqrDesign, DareFailure> {
        let q = theta.map(f64::exp);
        lqr::design(&self.grid.model, &LqrWeights { q, mu: 1.0 })
    }

    fn response(&self, theta: &[f64; 4]) -> Option<(LqrDesign, Response)> {
        let design = self.design(theta).ok()?;
        let (psi, beta) = self.grid.simulate(&design.gain);
        let mut moduli = [0.0; 4];
        for (m, z) in moduli.iter_mut().zip(&design.closed_loop_poles) {
            *m = z.norm();
        }
        Some((design, Response { psi, beta, moduli }))
    }

    /// Largest normalized violation over all rows (∞ if the design fails).
    fn merit(&self, resp: &Response) -> f64 {
        let rows = self.limits.rows(self.grid, resp);
        worst(&rows, resp)
    }
}

/// Tunes diagonal Q and μ for the set-point step at one design point.
///
/// `start` seeds the refinement (the paper's weights are a good default). Bad specs or
/// settings are an [`Error`]; an infeasible or unmet design is a [`TuneStatus`].
#[allow(clippy::too_many_arguments)]
pub fn tune(
    model: &YawModel,
    fins: &FinData,
    freq: f64,
    d_cg: f64,
    n_s: u32,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    start: &LqrWeights,
) -> Result<TuneOutcome> {
    specs.validate("")?;
    settings.validate("")?;
    start.validate()?;
    let discrete = discretize(model, fins, freq, n_s, d_cg)?;
    let plant = HybridPlant::new(model, fins, freq, n_s, d_cg, settings.points_per_period)?;
    let rows = plant
        .interval_maps()
        .into_iter()
        .map(|(m, c, b)| (m.row(2).into_owned(), c[2], b[2]))
        .collect::<Vec<_>>();
    let samples = (settings.duration / discrete.period - 1e-9).ceil().max(1.0) as usize;
    let limits = Limits::new(specs);
    let grid = Grid {
        h: discrete.period / rows.len() as f64,
        model: discrete,
        rows,
        samples,
        setpoint: limits.setpoint,
    };

    // 1. What any bias sequence can do.
    let affine = Trajectory::new(&grid);
    let mut binding = affine.binding_specs(&limits);
    for b in &mut binding {
        // The requirement as written, not through a degree–radian round trip.
        b.required = match b.spec.as_str() {
            "settle_s" => specs.settle_s,
            "max_bias_deg" => specs.max_bias_deg,
            _ => specs.max_undershoot_deg,
        }
        .unwrap_or(b.required);
    }
    if !binding.is_empty() {
        let weights = *start;
        let design = lqr::design(&discrete, &weights).ok();
        return finish(
            &plant,
            &discrete,
            specs,
            settings,
            TuneStatus::Infeasible,
            weights,
            design,
            binding,
            None,
            0,
            f64::NAN,
        );
    }

    // 2. Inverse LQR from a smooth sequence that meets the specs with margin.
    let eval = Evaluator {
        grid: &grid,
        limits,
    };
    let inverse = affine
        .smooth_sequence(&limits, settings.margin)
        .and_then(|beta| {
            let settle = specs.settle_s.unwrap_or(settings.duration / 3.0);
            let last = (settle / discrete.period).ceil() as usize + 4;
            fit_gain(&grid, &beta, last)
        })
        .and_then(|k| inverse_lqr(&discrete, &k));
    // 3. Trust-region LPs on the true closed loop, from each start, best start first; the
    //    others run only while the result falls short of the margin.
    // Each start weights every state at least 10⁻³ of the largest weight: in log q a weight at
    // the floor has no influence, hence no gradient, and the refinement could not raise it.
    let log_q = |w: &LqrWeights| {
        let top = w.q.iter().fold(0.0f64, |m, &q| m.max(q)) / w.mu;
        w.q.map(|q| (q / w.mu).max(1e-3 * top).max(1e-6).ln().min(LOG_Q_MAX))
    };
    // Cheaper and costlier control than the study's (all of Q scaled by 10⁻³ and 10³) as
    // further starts: the refinement is local and the spec set is not convex in q.
    let scaled = |f: f64| LqrWeights {
        q: start.q.map(|q| q * f),
        mu: start.mu,
    };
    let mut starts: Vec<([f64; 4], f64)> = std::iter::once(*start)
        .chain(inverse)
        .chain([scaled(1e-3), scaled(1e3)])
        .map(|w| {
            let t = log_q(&w);
            let m = eval
                .response(&t)
                .map_or(f64::INFINITY, |(_, r)| eval.merit(&r));
            (t, m)
        })
        .collect();
    starts.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut result: Option<Refined> = None;
    let mut iterations = 0;
    for (t, _) in starts {
        if result.as_ref().is_some_and(|r| r.merit <= -settings.margin) {
            break;
        }
        let r = refine(&eval, t, settings);
        iterations += r.iterations;
        if result.as_ref().is_none_or(|b| r.merit < b.merit) {
            result = Some(r);
        }
    }
    let Refined {
        theta, best, merit, ..
    } = result.expect("at least the starting weights");

    let weights = LqrWeights {
        q: theta.map(f64::exp),
        mu: 1.0,
    };
    let design = best.map(|(d, _)| d);
    finish(
        &plant,
        &discrete,
        specs,
        settings,
        TuneStatus::Met,
        weights,
        design,
        Vec::new(),
        inverse,
        iterations,
        merit,
    )
}

struct Refined {
    theta: [f64; 4],
    best: Option<(LqrDesign, Response)>,
    merit: f64,
    iterations: usize,
}

/// Trust-region LP steps from `theta` until the margin is reached or no step improves.
fn refine(eval: &Evaluator, mut theta: [f64; 4], settings: &TuneSettings) -> Refined {
    let mut best = eval.response(&theta);
    let mut merit = best.as_ref().map_or(f64::INFINITY, |(_, r)| eval.merit(r));
    let mut radius = 1.0;
    let mut iterations = 0;
    while iterations < settings.max_iterations && merit > -settings.margin && radius > 1e-4 {
        let Some((_, resp)) = &best else { break };
        iterations += 1;
        let Some(step) = lp_step(eval, &theta, resp, merit, radius, settings.margin) else {
            radius *= 0.25;
            continue;
        };
        let mut trial = theta;
        for (t, d) in trial.iter_mut().zip(step.delta) {
            *t = (*t + d).clamp(LOG_Q_MIN, LOG_Q_MAX);
        }
        let candidate = eval.response(&trial);
        let m = candidate
            .as_ref()
            .map_or(f64::INFINITY, |(_, r)| eval.merit(r));
        if m < merit - 1e-9 {
            // Actual against predicted decrease of the merit.
            let ratio = if step.predicted > 0.0 {
                (merit - m) / step.predicted
            } else {
                1.0
            };
            (theta, best, merit) = (trial, candidate, m);
            if ratio > 0.75 && step.at_boundary {
                radius = (radius * 2.0).min(8.0);
            } else if ratio < 0.25 {
                radius *= 0.5;
            }
        } else {
            radius *= 0.35;
        }
    }
    Refined {
        theta,
        best,
        merit,
        iterations,
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    plant: &HybridPlant,
    discrete: &DiscreteModel,
    specs: &TuneSpecs,
    settings: &TuneSettings,
    status: TuneStatus,
    weights: LqrWeights,
    design: Option<LqrDesign>,
    binding: Vec<BindingSpec>,
    inverse_lqr: Option<LqrWeights>,
    iterations: usize,
    worst_violation: f64,
) -> Result<TuneOutcome> {
    let design = match design {
        Some(d) => Ok(d),
        None => lqr::design(discrete, &weights),
    };
    let design = match design {
        Ok(d) => d,
        Err(e) => {
            // No stabilizing LQR at all here (e.g. a zero on the unit circle at z = 1 cancels
            // the integrator): a status, with the specs unmet.
            let unmet = |r: Option<f64>| r.map(|r| SpecCheck::new(r, None));
            return Ok(TuneOutcome {
                status: TuneStatus::NoStabilizingDesign,
                reason: Some(e.to_string()),
                q: weights.q,
                mu: weights.mu,
                gain: None,
                closed_loop_poles: Vec::new(),
                riccati_residual: None,
                specs: SpecReport {
                    settle_s: unmet(specs.settle_s),
                    max_bias_deg: unmet(specs.max_bias_deg),
                    max_undershoot_deg: unmet(specs.max_undershoot_deg),
                    pole_radius: unmet(specs.pole_radius),
                },
                response: None,
                binding,
                inverse_lqr,
                iterations,
                worst_violation,
            });
        }
    };
    let figures = judge(plant, &design, specs, settings)?;
    let report = SpecReport {
        settle_s: specs.settle_s.map(|t| SpecCheck::new(t, figures.settle_s)),
        max_bias_deg: specs
            .max_bias_deg
            .map(|b| SpecCheck::new(b, Some(figures.max_bias_deg))),
        max_undershoot_deg: specs
            .max_undershoot_deg
            .map(|u| SpecCheck::new(u, Some(figures.max_undershoot_deg))),
        pole_radius: specs
            .pole_radius
            .map(|r| SpecCheck::new(r, Some(figures.pole_radius))),
    };
    let status = match status {
        TuneStatus::Infeasible => TuneStatus::Infeasible,
        _ if report.all_met() => TuneStatus::Met,
        _ => TuneStatus::NotMet,
    };
    Ok(TuneOutcome {
        status,
        reason: None,
        q: weights.q,
        mu: weights.mu,
        gain: Some(std::array::from_fn(|i| design.gain[i])),
        closed_loop_poles: design
            .closed_loop_poles
            .iter()
            .map(|&z| Cx::from(z))
            .collect(),
        riccati_residual: Some(design.riccati_residual),
        specs: report,
        response: Some(figures),
        binding,
        inverse_lqr,
        iterations,
        worst_violation,
    })
}

/// The step figures of a design, from the hybrid simulation.
pub fn judge(
    plant: &HybridPlant,
    design: &LqrDesign,
    specs: &TuneSpecs,
    settings: &TuneSettings,
) -> Result<StepFigures> {
    step_response(plant, design, specs, settings).map(|(f, _)| f)
}

/// The simulated step of a design and its figures, as [`tune`] judges them.
pub fn step_response(
    plant: &HybridPlant,
    design: &LqrDesign,
    specs: &TuneSpecs,
    settings: &TuneSettings,
) -> Result<(StepFigures, TimeResponse)> {
    let setpoint = specs.step_deg.to_radians();
    let mut controller = LqrController::new(design, setpoint);
    let resp = plant.simulate(&mut controller, settings.duration)?;
    let m = StepMetrics::measure(&resp, setpoint, specs.band, 5.0_f64.min(settings.duration));
    let figures = StepFigures {
        settle_s: m.settling_time,
        max_bias_deg: m.max_abs_bias.to_degrees(),
        max_undershoot_deg: m.wrong_way.to_degrees(),
        overshoot_deg: m.overshoot.to_degrees(),
        pole_radius: design.spectral_radius(),
    };
    Ok((figures, resp))
}

struct Step {
    delta: [f64; 4],
    /// Predicted decrease of the merit.
    predicted: f64,
    at_boundary: bool,
}

/// One trust-region LP: minimize t subject to the linearized violations ≤ t,
/// |Δθ| ≤ radius, t ≥ −margin.
fn lp_step(
    eval: &Evaluator,
    theta: &[f64; 4],
    resp: &Response,
    merit: f64,
    radius: f64,
    margin: f64,
) -> Option<Step> {
    let rows = eval.limits.rows(eval.grid, resp);
    // The headings form curves over time: what matters are their peaks. Keep the rows that
    // are a local maximum of the violation along their family (and their neighbours, as
    // peaks move), and only those near the worst.
    let v: Vec<f64> = rows
        .iter()
        .map(|&(q, s, lim, scale)| (s * resp.value(q) - lim) / scale)
        .collect();
    let same = |a: usize, b: usize| {
        let (qa, qb) = (rows[a].0, rows[b].0);
        let kind = |q: Quantity| match q {
            Quantity::Psi(p) => (0, p as i64),
            Quantity::Beta(k) => (1, k as i64),
            Quantity::Modulus(i) => (2, i as i64),
        };
        let ((ka, ia), (kb, ib)) = (kind(qa), kind(qb));
        ka == kb && (ia - ib).abs() == 1 && rows[a].3 == rows[b].3
    };
    let n = rows.len();
    let peak = |i: usize| {
        (i == 0 || !same(i, i - 1) || v[i] >= v[i - 1])
            && (i + 1 == n || !same(i, i + 1) || v[i] >= v[i + 1])
    };
    let threshold = merit - 0.75;
    let keep: Vec<Row> = (0..n)
        .filter(|&i| {
            v[i] > threshold
                && (peak(i)
                    || (i > 0 && same(i, i - 1) && peak(i - 1))
                    || (i + 1 < n && same(i, i + 1) && peak(i + 1)))
        })
        .map(|i| rows[i])
        .collect();
    const H: f64 = 1e-6;
    let mut sens = Vec::with_capacity(4);
    for i in 0..4 {
        let mut t = *theta;
        t[i] += H;
        let (_, r) = eval.response(&t)?;
        sens.push(r);
    }
    let mut qp = Qp::new(5);
    qp.add_linear(4, 1.0);
    // A light pull towards the current point keeps the step unique.
    for (i, th) in theta.iter().enumerate() {
        qp.add_quadratic(i, i, 1e-6);
        let lo = (LOG_Q_MIN - th).max(-radius);
        let hi = (LOG_Q_MAX - th).min(radius);
        qp.bound(i, lo, hi);
    }
    qp.bound(4, -margin, f64::INFINITY);
    for &(q, s, lim, scale) in &keep {
        let v0 = resp.value(q);
        let mut a = vec![0.0; 5];
        for i in 0..4 {
            a[i] = s * (sens[i].value(q) - v0) / H / scale;
        }
        a[4] = -1.0;
        qp.leq(a, (lim - s * v0) / scale);
    }
    let sol = qp.solve().ok()?;
    let delta = [sol.x[0], sol.x[1], sol.x[2], sol.x[3]];
    let at_boundary = delta.iter().any(|d| d.abs() > 0.99 * radius);
    Some(Step {
        delta,
        predicted: merit - sol.x[4],
        at_boundary,
    })
}

/// The open-loop step on the grid as an LP in the bias sequence, in degrees: variables
/// β₁ … β_{S−1} (β₀ = 0; β_S moves nothing on the horizon), then the states z₁ … z_S
/// (z = x·180/π, z₀ = 0) tied by the dynamics, then one spare column for a freed spec.
struct Trajectory<'a> {
    grid: &'a Grid,
    /// Number of free biases, S − 1.
    n: usize,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

impl<'a> Trajectory<'a> {
    fn new(grid: &'a Grid) -> Self {
        Trajectory {
            grid,
            n: grid.samples.saturating_sub(1),
        }
    }

    fn beta(&self, k: usize) -> Option<usize> {
        (k >= 1 && k <= self.n).then(|| k - 1)
    }

    fn state(&self, k: usize, i: usize) -> Option<usize> {
        (k >= 1).then(|| self.n + 3 * (k - 1) + i)
    }

    fn spare(&self) -> usize {
        self.n + 3 * self.grid.samples
    }

    fn problem(&self) -> Qp {
        let mut qp = Qp::new(self.spare() + 1);
        let m = &self.grid.model;
        // z_{k+1} = A z_k + B β_k + d·180/π.
        for k in 0..self.grid.samples {
            for i in 0..3 {
                let mut terms = vec![(self.state(k + 1, i).unwrap(), 1.0)];
                for j in 0..3 {
                    if let Some(c) = self.state(k, j) {
                        terms.push((c, -m.A_d[(i, j)]));
                    }
                }
                if let Some(c) = self.beta(k) {
                    terms.push((c, -m.B_d[i]));
                }
                qp.equal_terms(terms, m.d[i] * DEG);
            }
        }
        qp
    }

    /// ψ at point p in degrees: (terms, constant).
    fn heading(&self, p: usize) -> (Vec<(usize, f64)>, f64) {
        let per = self.grid.rows.len();
        let (k, j) = (p / per, p % per);
        let (mrow, c, b) = &self.grid.rows[if k == self.grid.samples { 0 } else { j }];
        let mut terms = Vec::with_capacity(4);
        for i in 0..3 {
            if let Some(col) = self.state(k, i) {
                terms.push((col, mrow[i]));
            }
        }
        if let Some(col) = self.beta(k)
            && k < self.grid.samples
        {
            terms.push((col, *b));
        }
        (terms, c * DEG)
    }

    /// Adds the spec rows; `free` puts one spec's limit in the spare column.
    fn constraints(&self, qp: &mut Qp, limits: &Limits, settle: Option<f64>, free: Free) {
        let points = self.grid.points();
        let spare = self.spare();
        let (setpoint, band) = (limits.setpoint * DEG, limits.band * DEG);
        let scaled = |terms: &[(usize, f64)], s: f64| -> Vec<(usize, f64)> {
            terms.iter().map(|&(c, v)| (c, s * v)).collect()
        };
        if let Some(t_s) = settle {
            for p in 0..points {
                if self.grid.time(p) >= t_s - 1e-12 {
                    let (terms, c0) = self.heading(p);
                    qp.leq_terms(scaled(&terms, 1.0), setpoint + band - c0);
                    qp.leq_terms(scaled(&terms, -1.0), band - setpoint + c0);
                }
            }
        }
        match (free, limits.bias) {
            (Free::Bias, _) => {
                for k in 0..self.n {
                    qp.leq_terms(vec![(k, 1.0), (spare, -1.0)], 0.0);
                    qp.leq_terms(vec![(k, -1.0), (spare, -1.0)], 0.0);
                }
            }
            (_, Some(b)) => {
                for k in 0..self.n {
                    qp.bound(k, -b * DEG, b * DEG);
                }
            }
            _ => {}
        }
        let undershoot = match free {
            Free::Undershoot => Some(None),
            _ => limits.undershoot.map(|(u, _)| Some(u * DEG)),
        };
        if let Some(u) = undershoot {
            // −σψ ≤ U.
            for p in 0..points {
                let (terms, c0) = self.heading(p);
                let mut row = scaled(&terms, -limits.sign);
                match u {
                    Some(u) => qp.leq_terms(row, u + limits.sign * c0),
                    None => {
                        row.push((spare, -1.0));
                        qp.leq_terms(row, limits.sign * c0);
                    }
                }
            }
        }
    }

    fn feasible(&self, limits: &Limits, settle: Option<f64>) -> std::result::Result<(), QpFailure> {
        let mut qp = self.problem();
        self.constraints(&mut qp, limits, settle, Free::None);
        qp.solve().map(|_| ())
    }

    /// The smallest value of a freed spec with the others held (`None`: infeasible anyway),
    /// in radians.
    fn minimize(&self, limits: &Limits, free: Free) -> Option<f64> {
        let mut qp = self.problem();
        qp.add_linear(self.spare(), 1.0);
        self.constraints(&mut qp, limits, limits.settle, free);
        qp.solve().ok().map(|s| s.x[self.spare()] / DEG)
    }

    /// The earliest grid time from which the band can hold, with the others held.
    fn fastest_settling(&self, limits: &Limits) -> Option<f64> {
        let last = self.grid.points() - 1;
        if self.feasible(limits, Some(self.grid.time(last))).is_err() {
            return None;
        }
        if self.feasible(limits, Some(0.0)).is_ok() {
            return Some(0.0);
        }
        let (mut lo, mut hi) = (0usize, last);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.feasible(limits, Some(self.grid.time(mid))).is_ok() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(self.grid.time(hi))
    }

    /// Empty when the specs are feasible; otherwise each spec whose requirement is beaten by
    /// its nearest achievable value.
    fn binding_specs(&self, limits: &Limits) -> Vec<BindingSpec> {
        if self.n == 0 || self.feasible(limits, limits.settle).is_ok() {
            return Vec::new();
        }
        let mut out = Vec::new();
        if let Some(t_s) = limits.settle {
            let v = self.fastest_settling(limits);
            if v.is_none_or(|v| v > t_s) {
                out.push(BindingSpec {
                    spec: "settle_s".into(),
                    required: t_s,
                    nearest_achievable: v,
                });
            }
        }
        if let Some(b) = limits.bias {
            let v = self.minimize(limits, Free::Bias);
            if v.is_none_or(|v| v > b) {
                out.push(BindingSpec {
                    spec: "max_bias_deg".into(),
                    required: b.to_degrees(),
                    nearest_achievable: v.map(f64::to_degrees),
                });
            }
        }
        if let Some((u, _)) = limits.undershoot {
            let v = self.minimize(limits, Free::Undershoot);
            if v.is_none_or(|v| v > u) {
                out.push(BindingSpec {
                    spec: "max_undershoot_deg".into(),
                    required: u.to_degrees(),
                    nearest_achievable: v.map(f64::to_degrees),
                });
            }
        }
        out
    }

    /// A smooth bias sequence meeting the specs with `margin` (least Σ(Δβ)² + 10⁻³Σβ²),
    /// in radians.
    fn smooth_sequence(&self, limits: &Limits, margin: f64) -> Option<Vec<f64>> {
        let tight = Limits {
            band: limits.band * (1.0 - margin),
            bias: limits.bias.map(|b| b * (1.0 - margin)),
            undershoot: limits.undershoot.map(|(u, s)| (u * (1.0 - margin), s)),
            ..*limits
        };
        let n = self.n;
        let mut qp = self.problem();
        for k in 0..n {
            // (β_k − β_{k−1})² with β₀ = 0 before; the last is held after.
            let w = if k + 1 < n { 2.0 } else { 1.0 };
            qp.add_quadratic(k, k, 2.0 * (w + 1e-3));
            if k >= 1 {
                qp.add_quadratic(k - 1, k, -2.0);
            }
        }
        self.constraints(&mut qp, &tight, tight.settle, Free::None);
        qp.solve()
            .ok()
            .map(|s| s.x[..n].iter().map(|b| b / DEG).collect())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Free {
    None,
    Bias,
    Undershoot,
}

/// Least-squares K with β_k ≈ −K x_a\[k\] along the transient of the sequence,
/// 1 ≤ k ≤ `last` (the settled tail would only repeat the equilibrium row).
fn fit_gain(grid: &Grid, beta: &[f64], last: usize) -> Option<RowVector4<f64>> {
    let n = beta.len().min(last);
    let mut x = Vector3::zeros();
    let mut x_i = 0.0;
    let mut normal = Matrix4::zeros();
    let mut rhs = Vector4::zeros();
    for k in 0..=n {
        let b = if k == 0 { 0.0 } else { beta[k - 1] };
        let xa = Vector4::new(x[0], x[1], x[2], x_i);
        if k >= 1 {
            normal += xa * xa.transpose();
            rhs += xa * (-b);
        }
        x_i += grid.setpoint - x[2];
        x = grid.model.A_d * x + grid.model.B_d * b + grid.model.d;
    }
    // Scale columns so the normal equations are well posed.
    let d = Vector4::from_fn(|i, _| normal[(i, i)].sqrt().max(1e-300));
    let scaled = Matrix4::from_fn(|i, j| normal[(i, j)] / (d[i] * d[j]));
    let k = scaled.cholesky()?.solve(&rhs.component_div(&d));
    Some(k.component_div(&d).transpose())
}

/// The symmetric Stein solution P = A_cᵀ P A_c + W.
fn stein(Ac: &Matrix4<f64>, W: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let P = crate::riccati::solve_stein(Ac, W)?;
    Some((P + P.transpose()) * 0.5)
}

/// Diagonal Q ≥ 0 (μ = 1) whose LQR gain best reproduces `k`: non-negative least squares on
/// the optimality condition B_aᵀ P (A_a − B_a K) = μ K.
fn inverse_lqr(model: &DiscreteModel, k: &RowVector4<f64>) -> Option<LqrWeights> {
    let (A, B) = lqr::augment(model);
    let Ac = A - B * k;
    if crate::riccati::spectral_radius(&Ac) >= 1.0 {
        return None;
    }
    let mut columns = Vec::with_capacity(4);
    for i in 0..4 {
        let mut W = Matrix4::zeros();
        W[(i, i)] = 1.0;
        let P = stein(&Ac, &W)?;
        columns.push((B.transpose() * P * Ac).transpose());
    }
    let PK = stein(&Ac, &(k.transpose() * k))?;
    let r: Vector4<f64> = k.transpose() - (B.transpose() * PK * Ac).transpose();
    // Columns scaled to unit norm; q = scaled q / norm.
    let norms: Vec<f64> = columns.iter().map(|c| c.norm().max(1e-300)).collect();
    let mut qp = Qp::new(4);
    for i in 0..4 {
        for j in i..4 {
            let v = columns[i].dot(&columns[j]) / (norms[i] * norms[j]);
            qp.add_quadratic(i, j, v);
        }
        qp.add_linear(i, -columns[i].dot(&r) / norms[i]);
        qp.bound(i, 0.0, f64::INFINITY);
    }
    let sol = qp.solve().ok()?;
    // An interior-point answer sits a hair inside an active bound q ≥ 0: those are zeros.
    let top = sol.x[..4].iter().fold(0.0f64, |m, &x| m.max(x));
    let q = [0, 1, 2, 3].map(|i| {
        if sol.x[i] <= 1e-7 * top {
            0.0
        } else {
            sol.x[i] / norms[i]
        }
    });
    LqrWeights::new(q, 1.0).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_lqr_recovers_the_weights_of_an_lqr_gain() {
        let model = crate::vehicle::Vehicle::default().model().unwrap();
        let fins = FinData::default();
        let d = discretize(&model, &fins, 8.0, 4, 0.0).unwrap();
        let w = LqrWeights {
            q: [3.0, 700.0, 90.0, 40.0],
            mu: 1.0,
        };
        let k = lqr::design(&d, &w).unwrap().gain;
        let back = inverse_lqr(&d, &k).unwrap();
        let k2 = lqr::design(&d, &back).unwrap().gain;
        assert!((k2 - k).norm() < 1e-6 * k.norm(), "{k} vs {k2}");
    }

    #[test]
    fn stein_solution_satisfies_its_equation() {
        let Ac = Matrix4::new(
            0.5, 0.1, 0.0, 0.2, -0.1, 0.3, 0.05, 0.0, 0.0, 0.2, 0.9, 0.1, 0.1, 0.0, -0.2, 0.4,
        );
        let W = Matrix4::from_diagonal(&Vector4::new(1.0, 2.0, 3.0, 4.0));
        let P = stein(&Ac, &W).unwrap();
        assert!((Ac.transpose() * P * Ac + W - P).norm() < 1e-12);
    }
}
