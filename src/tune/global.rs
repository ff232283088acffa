//! The global stage: quasi-random weights over the whole weight space, judged on the exact
//! intersample step by the fast sampled-loop evaluator ([`crate::sim::affine`]).
//!
//! The LQR gain depends on Q/μ only, so μ = 1 and the search is over θ = log q ∈
//! \[ln 10⁻⁶, ln 10⁹\]⁴ (fifteen decades per weight, the bounds of the refinement). Two
//! passes, each the first points of a 4-dimensional Sobol sequence:
//!
//! 1. the whole box ([`TuneSettings::global_points`] points, the same for every spec);
//! 2. around each of the best few of pass 1 (distinct by at least a decade), a box of ±1
//!    decade per weight ([`TuneSettings::zoom_points`] points each).
//!
//! Every point is judged by the merit of [`super::verdict`] (met first, then the largest
//! normalized violation). The points are evaluated in parallel (rayon) but collected in
//! order and ranked with the point index breaking ties, so the result does not depend on the
//! thread count.

use rayon::prelude::*;

use super::grid::Grid;
use super::refine::{LOG_Q_MAX, LOG_Q_MIN, design};
use super::sobol::sobol;
use super::verdict::{Achieved, Merit, judge};
use super::{TuneSettings, TuneSpecs};
use crate::sim::affine::StepEvaluator;
use crate::sim::step::StepSpec;

/// Distinct pass-1 points zoomed into.
const ZOOM_CENTRES: usize = 4;
/// Half-width of a zoom box in log q: one decade.
const ZOOM_HALF_WIDTH: f64 = std::f64::consts::LN_10;

/// Weights θ with their merit.
#[derive(Debug, Clone)]
pub(super) struct Candidate {
    pub(super) theta: Vec<f64>,
    pub(super) merit: Merit,
}

/// Judges designs on the fast evaluator.
pub(super) struct Judge<'a> {
    pub(super) grid: &'a Grid,
    pub(super) step: &'a StepSpec,
    pub(super) specs: &'a TuneSpecs,
    pub(super) duration: f64,
}

impl Judge<'_> {
    /// The merit of each θ, in order, evaluated in parallel.
    pub(super) fn merits(&self, thetas: &[Vec<f64>]) -> Vec<Merit> {
        thetas
            .par_iter()
            .map_init(StepEvaluator::new, |ev, t| self.merit(ev, t))
            .collect()
    }

    pub(super) fn merit(&self, ev: &mut StepEvaluator, theta: &[f64]) -> Merit {
        let Ok(d) = design(&self.grid.model, theta) else {
            return Merit::NONE;
        };
        let figures = ev.figures(&self.grid.rows, &self.grid.model, &d.gain, self.step);
        let mut a = Achieved::new(&figures, self.grid.radius(&d));
        if self.specs.min_phase_margin_deg.is_some() || self.specs.min_disk_margin.is_some() {
            a = a.with_margins(&self.grid.loop_margins(&d));
        }
        let merit = Merit::of(&judge(self.specs, self.duration, &a));
        match self.specs.settle_s {
            Some(t) if merit.met => {
                let (psi, _) = self.grid.simulate(&d.gain);
                let times: Vec<f64> = (0..psi.len()).map(|p| self.grid.time(p)).collect();
                let a = a.with_tail(&times, &psi, self.specs.step_deg, t);
                Merit::of(&judge(self.specs, self.duration, &a))
            }
            _ => merit,
        }
    }

    /// Points of the unit cube mapped into the box `lo..hi` and judged.
    fn pass(&self, lo: &[f64; 4], hi: &[f64; 4], n: usize) -> Vec<Candidate> {
        let thetas: Vec<Vec<f64>> = sobol(n, 4)
            .into_iter()
            .map(|u| (0..4).map(|i| lo[i] + u[i] * (hi[i] - lo[i])).collect())
            .collect();
        let merits = self.merits(&thetas);
        thetas
            .into_iter()
            .zip(merits)
            .map(|(theta, merit)| Candidate { theta, merit })
            .collect()
    }
}

/// Every point of both passes, best first (ties: earlier first), and the evaluations made.
pub(super) fn search(judge: &Judge, settings: &TuneSettings) -> (Vec<Candidate>, usize) {
    let mut all = judge.pass(&[LOG_Q_MIN; 4], &[LOG_Q_MAX; 4], settings.global_points);
    let mut evaluations = all.len();
    rank(&mut all);
    let mut centres: Vec<Vec<f64>> = Vec::new();
    for c in &all {
        if centres.len() == ZOOM_CENTRES || !c.merit.worst.is_finite() {
            break;
        }
        let far = |o: &Vec<f64>| {
            o.iter()
                .zip(&c.theta)
                .any(|(a, b)| (a - b).abs() >= std::f64::consts::LN_10)
        };
        if centres.iter().all(far) {
            centres.push(c.theta.clone());
        }
    }
    for centre in centres {
        let lo = std::array::from_fn(|i| (centre[i] - ZOOM_HALF_WIDTH).max(LOG_Q_MIN));
        let hi = std::array::from_fn(|i| (centre[i] + ZOOM_HALF_WIDTH).min(LOG_Q_MAX));
        let zoomed = judge.pass(&lo, &hi, settings.zoom_points);
        evaluations += zoomed.len();
        all.extend(zoomed);
    }
    rank(&mut all);
    (all, evaluations)
}

/// Shrinking Sobol boxes around the best candidate (θ of any family; the first four
/// coordinates are log q, the rest factors): half-widths of 1, 1/3, 1/9 and 1/27 decade (in
/// factor units the same numbers), each pass centred on the best so far, `n` points each.
/// Derivative-free, so it follows the merit itself, steps of the settling time included.
/// Returns every point judged and the evaluations made.
pub(super) fn polish(judge: &Judge, best: &Candidate, n: usize) -> (Vec<Candidate>, usize) {
    let dims = best.theta.len();
    let mut centre = best.clone();
    let mut out = Vec::new();
    let mut half = std::f64::consts::LN_10;
    for _ in 0..POLISH_PASSES {
        let thetas: Vec<Vec<f64>> = sobol(n, dims)
            .into_iter()
            .skip(1)
            .map(|u| {
                (0..dims)
                    .map(|i| {
                        let (lo, hi) = if i < 4 {
                            (LOG_Q_MIN, LOG_Q_MAX)
                        } else {
                            (-10.0, 10.0)
                        };
                        let h = if i < 4 {
                            half
                        } else {
                            half / std::f64::consts::LN_10
                        };
                        (centre.theta[i] + (2.0 * u[i] - 1.0) * h).clamp(lo, hi)
                    })
                    .collect()
            })
            .collect();
        let merits = judge.merits(&thetas);
        for (theta, merit) in thetas.into_iter().zip(merits) {
            let c = Candidate { theta, merit };
            if c.merit.cmp(&centre.merit).is_lt() {
                centre = c.clone();
            }
            out.push(c);
        }
        half /= 3.0;
    }
    let evaluations = out.len();
    (out, evaluations)
}

/// Passes of [`polish`].
const POLISH_PASSES: usize = 4;

/// Best first; a stable sort keeps the earlier of equal merits first.
pub(super) fn rank(c: &mut [Candidate]) {
    c.sort_by(|a, b| a.merit.cmp(&b.merit));
}
