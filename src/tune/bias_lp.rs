//! What any controller can do: the open-loop step on the grid as an LP in the bias sequence.
//!
//! The heading at every intersample point is affine in the bias sequence β₁, β₂, … (β₀ = 0:
//! the integral controller starts from rest), so the specs on the simulated horizon are
//! linear constraints on it. If the LP is infeasible no controller switching every T* can
//! meet them; the LPs with one spec freed give the nearest achievable value of each, which
//! names the binding spec. A QP gives a smooth sequence meeting the specs with margin.

use super::BindingSpec;
use super::grid::Grid;
use super::limits::Limits;
use crate::convex::{Qp, QpFailure};

/// The open-loop step on the grid as an LP in the bias sequence, in degrees: variables
/// β₁ … β_{S−1} (β₀ = 0; β_S moves nothing on the horizon), then the states z₁ … z_S
/// (z = x·180/π, z₀ = 0) tied by the dynamics, then one spare column for a freed spec.
pub(super) struct BiasLp<'a> {
    grid: &'a Grid,
    /// Number of free biases, S − 1.
    n: usize,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

impl<'a> BiasLp<'a> {
    pub(super) fn new(grid: &'a Grid) -> Self {
        BiasLp {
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
        let (mrow, c, b) = self
            .grid
            .rows
            .row(if k == self.grid.samples { 0 } else { j });
        let mut terms = Vec::with_capacity(4);
        for (i, &m) in mrow.iter().enumerate() {
            if let Some(col) = self.state(k, i) {
                terms.push((col, m));
            }
        }
        if let Some(col) = self.beta(k)
            && k < self.grid.samples
        {
            terms.push((col, b));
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

    /// The earliest grid time from which the band can hold, with the others held; `None`
    /// when it cannot hold from the latest time the settling rule counts.
    fn fastest_settling(&self, limits: &Limits) -> Option<f64> {
        let last = self.grid.last_settling_point();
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
    pub(super) fn binding_specs(&self, limits: &Limits) -> Vec<BindingSpec> {
        if self.n == 0 || self.feasible(limits, limits.settle).is_ok() {
            return Vec::new();
        }
        self.nearest_values(limits)
            .into_iter()
            .filter(|b| b.nearest_achievable.is_none_or(|v| v > b.required))
            .collect()
    }

    /// The nearest achievable value of every imposed spec (settling time, max |β|, wrong-way
    /// swing) with the others held, in the units of the specs (s, rad).
    pub(super) fn nearest_values(&self, limits: &Limits) -> Vec<BindingSpec> {
        let mut out = Vec::new();
        if self.n == 0 {
            return out;
        }
        let entry = |spec: &str, required: f64, v: Option<f64>| BindingSpec {
            spec: spec.into(),
            required,
            nearest_achievable: v,
            steady_state: None,
        };
        if let Some(t_s) = limits.settle {
            out.push(entry("settle_s", t_s, self.fastest_settling(limits)));
        }
        if let Some(b) = limits.bias {
            let v = self.minimize(limits, Free::Bias);
            out.push(entry(
                "max_bias_deg",
                b.to_degrees(),
                v.map(f64::to_degrees),
            ));
        }
        if let Some((u, _)) = limits.undershoot {
            let v = self.minimize(limits, Free::Undershoot);
            out.push(entry(
                "max_undershoot_deg",
                u.to_degrees(),
                v.map(f64::to_degrees),
            ));
        }
        out
    }

    /// A smooth bias sequence meeting the specs with `margin` (least Σ(Δβ)² + 10⁻³Σβ²),
    /// in radians.
    pub(super) fn smooth_sequence(&self, limits: &Limits, margin: f64) -> Option<Vec<f64>> {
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
