//! Refinement on the true response: a trust-region sequence of LPs in log q that lowers the
//! largest normalized spec violation of the LQR closed loop (heading at every intersample
//! point, every bias, the pole radius), linearized by finite differences, from several
//! starting weights.

use super::TuneSettings;
use super::grid::{Grid, Response};
use super::limits::{Limits, Quantity, Row, worst};
use crate::control::lqr::{self, LqrDesign, LqrWeights};
use crate::convex::Qp;
use crate::riccati::DareFailure;

/// Bounds of log q (q relative to μ = 1).
const LOG_Q_MIN: f64 = -13.815510557964274; // ln 1e-6
const LOG_Q_MAX: f64 = 20.72326583694641; // ln 1e9

/// The closed-loop step of weights θ = log q (μ = 1) on the grid, judged by the limits.
pub(super) struct Evaluator<'a> {
    pub(super) grid: &'a Grid,
    pub(super) limits: Limits,
}

impl Evaluator<'_> {
    fn design(&self, theta: &[f64; 4]) -> std::result::Result<LqrDesign, DareFailure> {
        let q = theta.map(f64::exp);
        lqr::design(&self.grid.model, &LqrWeights { q, mu: 1.0 })
    }

    pub(super) fn response(&self, theta: &[f64; 4]) -> Option<(LqrDesign, Response)> {
        let design = self.design(theta).ok()?;
        let (psi, beta) = self.grid.simulate(&design.gain);
        let mut moduli = [0.0; 4];
        for (m, z) in moduli.iter_mut().zip(&design.closed_loop_poles) {
            *m = z.norm();
        }
        let m = crate::margins::of_lqr(&design, &self.grid.model);
        let margins = [m.phase_margin_deg.unwrap_or(180.0), m.disk_margin];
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

/// Where a refinement ended.
pub(super) struct Refined {
    pub(super) theta: [f64; 4],
    pub(super) best: Option<(LqrDesign, Response)>,
    pub(super) merit: f64,
    pub(super) iterations: usize,
}

/// Refines from each start, best start first; the others run only while the result falls
/// short of the margin. Returns the best end point and the LP steps taken in all.
pub(super) fn from_starts(
    eval: &Evaluator,
    start: &LqrWeights,
    inverse: Option<LqrWeights>,
    settings: &TuneSettings,
) -> (Refined, usize) {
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
        let r = refine(eval, t, settings);
        iterations += r.iterations;
        if result.as_ref().is_none_or(|b| r.merit < b.merit) {
            result = Some(r);
        }
    }
    (result.expect("at least the starting weights"), iterations)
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
