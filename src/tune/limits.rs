//! The specs as constraint rows on a sampled step response: each row is one quantity (a
//! heading, a bias, a pole modulus) with its sign, limit and scale.

use super::TuneSpecs;
use super::grid::{Grid, Response};

/// One family of rows of the spec constraints: normalized violation v = (σ·value − limit)/scale.
#[derive(Debug, Clone, Copy)]
pub(super) struct Limits {
    pub(super) setpoint: f64,
    pub(super) sign: f64,
    pub(super) band: f64,
    /// Settle by this time: the spec, or the latest time the settling rule lets count if
    /// that is earlier.
    pub(super) settle: Option<f64>,
    pub(super) bias: Option<f64>,
    pub(super) undershoot: Option<(f64, f64)>,
    pub(super) radius: Option<(f64, f64)>,
    /// (smallest phase margin \[deg\], scale), of the LQR loop broken at β.
    pub(super) phase_margin: Option<(f64, f64)>,
    /// (smallest disk margin α, scale).
    pub(super) disk_margin: Option<(f64, f64)>,
}

impl Limits {
    /// The specs' limits on `grid`.
    pub(super) fn new(specs: &TuneSpecs, grid: &Grid) -> Self {
        let setpoint = specs.step_deg.to_radians();
        let band = specs.band * setpoint.abs();
        Limits {
            setpoint,
            sign: setpoint.signum(),
            band,
            settle: specs.settle_s.map(|t| t.min(grid.latest_settling)),
            bias: specs.max_bias_deg.map(f64::to_radians),
            undershoot: specs
                .max_undershoot_deg
                .map(|u| (u.to_radians(), u.to_radians().max(band))),
            radius: specs.pole_radius.map(|r| (r, (1.0 - r).max(0.01))),
            phase_margin: specs.min_phase_margin_deg.map(|p| (p, p.max(1.0))),
            disk_margin: specs.min_disk_margin.map(|a| (a, a.max(0.05))),
        }
    }

    /// Every constraint row of a response, family by family in time order: (the quantity,
    /// σ, limit, scale); the normalized violation is (σ·value − limit)/scale.
    pub(super) fn rows(&self, grid: &Grid, resp: &Response) -> Vec<Row> {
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
        // Lower bounds: −margin ≤ −required.
        if let Some((p, scale)) = self.phase_margin {
            out.push((Quantity::PhaseMargin, -1.0, -p, scale));
        }
        if let Some((a, scale)) = self.disk_margin {
            out.push((Quantity::DiskMargin, -1.0, -a, scale));
        }
        out
    }
}

pub(super) type Row = (Quantity, f64, f64, f64);

#[derive(Debug, Clone, Copy)]
pub(super) enum Quantity {
    Psi(usize),
    Beta(usize),
    Modulus(usize),
    /// Phase margin of the LQR loop \[deg\].
    PhaseMargin,
    /// Disk margin α of the LQR loop.
    DiskMargin,
}

pub(super) fn worst(rows: &[Row], resp: &Response) -> f64 {
    rows.iter()
        .map(|&(q, s, lim, scale)| (s * resp.value(q) - lim) / scale)
        .fold(f64::NEG_INFINITY, f64::max)
}

impl Response {
    pub(super) fn value(&self, q: Quantity) -> f64 {
        match q {
            Quantity::Psi(p) => self.psi[p],
            Quantity::Beta(k) => self.beta[k],
            Quantity::Modulus(i) => self.moduli[i],
            Quantity::PhaseMargin => self.margins[0],
            Quantity::DiskMargin => self.margins[1],
        }
    }
}
