//! Refinement on the true response: a trust-region sequence of LPs in log q that lowers the
//! largest normalized spec violation of the LQR closed loop (heading at every intersample
//! point, every bias, the pole radius), linearized by finite differences, from several
//! starting weights, in the diagonal family (log q) or the full one (log q and the factors
//! of a unit lower-triangular M, Q = S M Mᵀ S).

#![allow(non_snake_case)]

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Matrix1, Matrix4, Vector4};
use rayon::prelude::*;

use super::TuneSettings;
use super::grid::{Grid, Response};
use super::limits::{Limits, Quantity, Row, worst};
use crate::control::lqr::{self, LqrDesign, LqrWeights};
use crate::convex::Qp;
use crate::discretize::DiscreteModel;
use crate::riccati::{DareFailure, solve_dare};

/// Bounds of log q (q relative to μ = 1).
pub(super) const LOG_Q_MIN: f64 = -13.815510557964274; // ln 1e-6
pub(super) const LOG_Q_MAX: f64 = 20.72326583694641; // ln 1e9
/// Bound on the off-diagonal factors of the full family.
const FACTOR_MAX: f64 = 10.0;

/// The closed-loop step of weights θ on the grid, judged by the limits. θ is log q (μ = 1)
/// for the diagonal family, and log q followed by the six factors c of
/// Q = S M Mᵀ S (S = diag(√q), M unit lower triangular) for the full one.
pub(super) struct Evaluator<'a> {
    pub(super) grid: &'a Grid,
    pub(super) limits: Limits,
    /// Closed-loop evaluations so far.
    pub(super) count: AtomicUsize,
}

impl Evaluator<'_> {
    pub(super) fn new(grid: &Grid, limits: Limits) -> Evaluator<'_> {
        Evaluator {
            grid,
            limits,
            count: AtomicUsize::new(0),
        }
    }

    pub(super) fn response(&self, theta: &[f64]) -> Option<(LqrDesign, Response)> {
        self.count.fetch_add(1, Ordering::Relaxed);
        let design = design(&self.grid.model, theta).ok()?;
        let (psi, beta) = self.grid.simulate(&design.gain);
        let mut moduli = [0.0; 4];
        for (m, z) in moduli.iter_mut().zip(&design.closed_loop_poles) {
            *m = z.norm();
        }
        let m = self.grid.loop_margins(&design);
        // Withheld margins count as none (a failing design), no gain crossover as 180°.
        let margins = if m.unavailable.is_some() {
            [-180.0, 0.0]
        } else {
            [m.phase_margin_deg.unwrap_or(180.0), m.disk_margin]
        };
        Some((
            design,
            Response {
                psi,
                beta,
                moduli,
                margins,
            },
        ))
    }

    /// Largest normalized violation over all rows (∞ if the design fails).
    pub(super) fn merit(&self, resp: &Response) -> f64 {
        let rows = self.limits.rows(self.grid, resp);
        worst(&rows, resp)
    }
}

/// The weight matrix of parameters θ (see [`Evaluator`]).
pub(super) fn q_matrix(theta: &[f64]) -> Matrix4<f64> {
    let s = Vector4::from_fn(|i, _| (0.5 * theta[i]).exp());
    if theta.len() == 4 {
        return Matrix4::from_diagonal(&s.component_mul(&s));
    }
    let mut m = Matrix4::identity();
    let mut c = theta[4..].iter();
    for i in 1..4 {
        for j in 0..i {
            m[(i, j)] = *c.next().expect("six factors");
        }
    }
    let f = Matrix4::from_diagonal(&s) * m;
    f * f.transpose()
}

/// The LQR design of parameters θ: for the diagonal family exactly [`lqr::design`].
pub(super) fn design(
    model: &DiscreteModel,
    theta: &[f64],
) -> std::result::Result<LqrDesign, DareFailure> {
    if theta.len() == 4 {
        let q = [0, 1, 2, 3].map(|i| theta[i].exp());
        return lqr::design(model, &LqrWeights { q, mu: 1.0 });
    }
    let (A_a, B_a) = lqr::augment(model);
    let Q = q_matrix(theta);
    let sol = solve_dare(&A_a, &B_a, &Q, &Matrix1::new(1.0))?;
    Ok(LqrDesign {
        weights: LqrWeights {
            q: [0, 1, 2, 3].map(|i| Q[(i, i)]),
            mu: 1.0,
        },
        gain: sol.K,
        P: sol.P,
        closed_loop_poles: sol.closed_loop_poles,
        riccati_residual: sol.residual,
        iterations: sol.iterations,
        gain_error: sol.gain_error,
        measured_condition: sol.measured_condition,
    })
}

fn bounds(i: usize) -> (f64, f64) {
    if i < 4 {
        (LOG_Q_MIN, LOG_Q_MAX)
    } else {
        (-FACTOR_MAX, FACTOR_MAX)
    }
}

/// Where a refinement ended.
pub(super) struct Refined {
    /// The last accepted step.
    pub(super) theta: Vec<f64>,
    /// Every design the run judged, the start and each trial step, in order: the tuner
    /// ranks them all on its merit, so the design it returns is never worse than one the
    /// refinement passed through.
    pub(super) path: Vec<Vec<f64>>,
    /// Trust-region LP steps taken.
    pub(super) iterations: usize,
}

/// The log q of weights (relative to μ), each weight at least 10⁻³ of the largest: in log q
/// a weight at the floor has no influence, hence no gradient, and the refinement could not
/// raise it.
pub(super) fn log_q(w: &LqrWeights) -> Vec<f64> {
    let top = w.q.iter().fold(0.0f64, |m, &q| m.max(q)) / w.mu;
    w.q.iter()
        .map(|&q| (q / w.mu).max(1e-3 * top).max(1e-6).ln().min(LOG_Q_MAX))
        .collect()
}

/// Refines from each start, in parallel (each start's run is independent, so the results do
/// not depend on the thread count), in the order given.
pub(super) fn from_starts(
    eval: &Evaluator,
    starts: &[Vec<f64>],
    settings: &TuneSettings,
) -> Vec<Refined> {
    starts
        .par_iter()
        .map(|t| refine(eval, t.clone(), settings))
        .collect()
}

/// Trust-region LP steps from `theta` until the margin is reached or no step improves.
fn refine(eval: &Evaluator, mut theta: Vec<f64>, settings: &TuneSettings) -> Refined {
    let mut path = vec![theta.clone()];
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
        let trial: Vec<f64> = theta
            .iter()
            .zip(&step.delta)
            .enumerate()
            .map(|(i, (t, d))| {
                let (lo, hi) = bounds(i);
                (t + d).clamp(lo, hi)
            })
            .collect();
        let candidate = eval.response(&trial);
        path.push(trial.clone());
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
        path,
        iterations,
    }
}

struct Step {
    delta: Vec<f64>,
    /// Predicted decrease of the merit.
    predicted: f64,
    at_boundary: bool,
}

/// One trust-region LP: minimize t subject to the linearized violations ≤ t,
/// |Δθ| ≤ radius, t ≥ −margin.
fn lp_step(
    eval: &Evaluator,
    theta: &[f64],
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
            Quantity::PhaseMargin => (3, 0),
            Quantity::DiskMargin => (4, 0),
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
    let n = theta.len();
    let mut sens = Vec::with_capacity(n);
    for i in 0..n {
        let mut t = theta.to_vec();
        t[i] += H;
        let (_, r) = eval.response(&t)?;
        sens.push(r);
    }
    let mut qp = Qp::new(n + 1);
    qp.add_linear(n, 1.0);
    // A light pull towards the current point keeps the step unique.
    for (i, th) in theta.iter().enumerate() {
        let (lo, hi) = bounds(i);
        qp.add_quadratic(i, i, 1e-6);
        qp.bound(i, (lo - th).max(-radius), (hi - th).min(radius));
    }
    qp.bound(n, -margin, f64::INFINITY);
    for &(q, s, lim, scale) in &keep {
        let v0 = resp.value(q);
        let mut a = vec![0.0; n + 1];
        for i in 0..n {
            a[i] = s * (sens[i].value(q) - v0) / H / scale;
        }
        a[n] = -1.0;
        qp.leq(a, (lim - s * v0) / scale);
    }
    let sol = qp.solve().ok()?;
    let delta = sol.x[..n].to_vec();
    let at_boundary = delta.iter().any(|d| d.abs() > 0.99 * radius);
    Some(Step {
        delta,
        predicted: merit - sol.x[n],
        at_boundary,
    })
}
