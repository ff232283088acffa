//! The set-point step on the output-point grid of the hybrid simulation: the heading rows of
//! the design point, the horizon, and the closed-loop response of a gain from the shared
//! sampled-loop evaluator ([`crate::sim::affine`]).

use nalgebra::RowVector4;

use crate::control::kalman::KalmanDesign;
use crate::control::lqr::LqrDesign;
use crate::discretize::DiscreteModel;
use crate::margins::Margins;
use crate::sim::HybridPlant;
use crate::sim::affine::{HeadingRows, SampledLoop, sample_count};
use crate::sim::step::StepSpec;

/// The step response of the sampled loop at every intersample point, as affine maps.
#[derive(Debug, Clone)]
pub(super) struct Grid {
    pub(super) model: DiscreteModel,
    /// ψ(kT* + j h) = m_j·x\[k\] + γ_j + η_j β_k.
    pub(super) rows: HeadingRows,
    /// Samples k = 0..=samples.
    pub(super) samples: usize,
    pub(super) h: f64,
    pub(super) setpoint: f64,
    /// The latest band entry that counts as settled (the step's settling rule).
    pub(super) latest_settling: f64,
    /// The Kalman filter of an output-feedback tuning: the law on its estimate. On the
    /// noise-free nominal plant the estimate is exact, so the step is the full-state law's;
    /// the loop margins and the pole radius are of the loop with the filter in it.
    pub(super) estimator: Option<KalmanDesign>,
}

/// The closed-loop pole radius a design is judged on: the LQR poles', and the estimator's
/// with a filter (the separation principle).
pub(super) fn judged_radius(d: &LqrDesign, estimator: Option<&KalmanDesign>) -> f64 {
    let r = d.spectral_radius();
    estimator.map_or(r, |k| r.max(k.spectral_radius()))
}

/// The loop margins a design is judged on: of the full-state loop, or of the loop with the
/// filter in it, broken at β.
pub(super) fn judged_margins(
    d: &LqrDesign,
    model: &DiscreteModel,
    estimator: Option<&KalmanDesign>,
) -> Margins {
    match estimator {
        None => crate::margins::of_lqr(d, model),
        Some(k) => crate::margins::margins(&crate::control::lqg::loop_transfer(model, &d.gain, k)),
    }
}

/// A closed-loop step response on the grid.
#[derive(Debug, Clone)]
pub(super) struct Response {
    /// Heading at every point.
    pub(super) psi: Vec<f64>,
    /// Bias at every sample (k = 0..=samples).
    pub(super) beta: Vec<f64>,
    /// Closed-loop pole moduli, largest first.
    pub(super) moduli: [f64; 4],
    /// Phase margin \[deg\] (180° without a gain crossover) and disk margin α of the LQR
    /// loop broken at β.
    pub(super) margins: [f64; 2],
}

impl Grid {
    pub(super) fn new(model: DiscreteModel, plant: &HybridPlant, step: &StepSpec) -> Self {
        let rows = HeadingRows::new(plant);
        let samples = sample_count(step.horizon, model.period);
        let h = model.period / rows.len() as f64;
        let t_end = (samples * rows.len()) as f64 * h;
        Grid {
            model,
            samples,
            h,
            setpoint: step.setpoint(),
            latest_settling: step.latest_settling(t_end),
            rows,
            estimator: None,
        }
    }

    /// The same grid judging designs with the filter `k` in the loop.
    pub(super) fn with_estimator(mut self, k: Option<KalmanDesign>) -> Self {
        self.estimator = k;
        self
    }

    /// [`judged_radius`] with this grid's filter.
    pub(super) fn radius(&self, d: &LqrDesign) -> f64 {
        judged_radius(d, self.estimator.as_ref())
    }

    /// [`judged_margins`] with this grid's filter.
    pub(super) fn loop_margins(&self, d: &LqrDesign) -> Margins {
        judged_margins(d, &self.model, self.estimator.as_ref())
    }

    pub(super) fn points(&self) -> usize {
        self.samples * self.rows.len() + 1
    }

    pub(super) fn time(&self, p: usize) -> f64 {
        p as f64 * self.h
    }

    /// The last point from which settling still counts.
    pub(super) fn last_settling_point(&self) -> usize {
        let mut p =
            ((self.latest_settling / self.h).floor().max(0.0) as usize).min(self.points() - 1);
        while p > 0 && self.time(p) > self.latest_settling {
            p -= 1;
        }
        while p + 1 < self.points() && self.time(p + 1) <= self.latest_settling {
            p += 1;
        }
        p
    }

    /// The heading at every point and the bias at every sample under gain K.
    pub(super) fn simulate(&self, gain: &RowVector4<f64>) -> (Vec<f64>, Vec<f64>) {
        let mut run = SampledLoop::default();
        run.run(&self.model, gain, self.setpoint, self.samples);
        let mut psi = Vec::new();
        self.rows.headings(&run, &mut psi);
        (psi, run.betas)
    }
}
