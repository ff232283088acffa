//! The set-point step of one sampled plant under a sampled controller, judged on the
//! intersample heading — the one place the robustness code measures a step, so that it can
//! follow the crate's shared step definition when that moves.
//!
//! The definitions are those of [`crate::metrics::StepMetrics`] on the hybrid simulation
//! ([`crate::sim::HybridPlant::simulate`]), at the same output points: ±2 % settling time
//! (the time after the last output point outside the band; `None` when the last point is
//! outside), max |β| (including the choice at the final sample), the largest heading opposite
//! to the set point, and the peak-to-peak heading over the last `ripple_window` seconds. The
//! intersample heading is evaluated from the exact affine maps of each sample interval
//! ([`crate::sim::HybridPlant::interval_maps`]), the samples from the exact discrete model,
//! without allocating a time response.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::discretize::DiscreteModel;
use crate::error::{Error, Result, check_positive};
use crate::fin::FinData;
use crate::sim::{Controller, HybridPlant};
use crate::vehicle::YawModel;

/// Length, resolution and set point of the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepSettings {
    /// Heading set point ψ* \[deg\].
    pub setpoint_deg: f64,
    /// Simulated time \[s\], rounded up to whole samples.
    pub duration: f64,
    /// Output points per fin period of the intersample heading.
    pub points_per_period: usize,
    /// Window at the end of the run for the ripple \[s\].
    pub ripple_window: f64,
    /// Settling band, a fraction of |ψ*|.
    pub band: f64,
}

impl Default for StepSettings {
    /// 15°, 30 s, 20 points per fin period, 5 s ripple window, ±2 % (as `bauv sweep`).
    fn default() -> Self {
        StepSettings {
            setpoint_deg: 15.0,
            duration: 30.0,
            points_per_period: 20,
            ripple_window: 5.0,
            band: 0.02,
        }
    }
}

/// Most output points of one step (duration × f × points per period).
pub const MAX_STEP_POINTS: f64 = 1e6;

impl StepSettings {
    /// Checks the values and the size of one step at fin frequency `freq`.
    pub fn validate(&self, freq: f64) -> Result<()> {
        crate::error::check_finite("setpoint_deg", self.setpoint_deg)?;
        if self.setpoint_deg == 0.0 {
            return Err(Error::invalid(
                "setpoint_deg",
                0,
                "must not be zero (the settling band is relative to it)",
            ));
        }
        check_positive("duration", self.duration)?;
        check_positive("ripple_window", self.ripple_window)?;
        check_positive("band", self.band)?;
        if self.points_per_period == 0 || self.points_per_period > 1000 {
            return Err(Error::invalid(
                "points_per_period",
                self.points_per_period,
                "must be 1 to 1000",
            ));
        }
        let points = self.duration * freq * self.points_per_period as f64;
        if points > MAX_STEP_POINTS {
            return Err(Error::invalid(
                "duration",
                self.duration,
                format!(
                    "duration × freq × points_per_period is {points:.3e} points per step, over the limit of {MAX_STEP_POINTS:.0e}"
                ),
            ));
        }
        Ok(())
    }
}

/// What the robustness code measures on a step \[s, deg\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepFigures {
    /// ±band settling time \[s\]; `None` if not settled within the run.
    pub settling_s: Option<f64>,
    /// Largest |β| \[deg\].
    pub max_bias_deg: f64,
    /// Largest heading opposite to the set point \[deg\] (0 if none).
    pub wrong_way_deg: f64,
    /// Peak-to-peak heading over the ripple window \[deg\].
    pub ripple_deg: f64,
}

/// Optional record of the step: headings and biases at the output points and samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepRecord {
    /// Output times \[s\].
    pub t: Vec<f64>,
    /// Heading at the output points \[rad\].
    pub psi: Vec<f64>,
    /// Bias chosen at each sample, including the final one \[rad\].
    pub beta: Vec<f64>,
}

/// The step of the plant `(plant, fins)` at the design point of `model` (its frequency, n_s,
/// d_cg and exact discrete matrices) under `controller`, from x(0) = 0; with `record`, the
/// headings and biases too.
pub fn step_figures(
    plant: &YawModel,
    fins: &FinData,
    model: &DiscreteModel,
    controller: &mut dyn Controller,
    s: &StepSettings,
    mut record: Option<&mut StepRecord>,
) -> Result<StepFigures> {
    let hybrid = HybridPlant::new(
        plant,
        fins,
        model.freq,
        model.n_s,
        model.d_cg,
        s.points_per_period,
    )?;
    // Heading rows of the interval maps: ψ_j = m_j·x + c_j + b_j β.
    let maps: Vec<(Vector3<f64>, f64, f64)> = hybrid
        .interval_maps()
        .iter()
        .map(|(m, c, b)| (m.row(2).transpose(), c[2], b[2]))
        .collect();
    let per_sample = maps.len();
    let period = hybrid.period();
    let samples = (s.duration / period - 1e-9).ceil().max(1.0) as usize;
    let points = samples * per_sample + 1;
    let h = period / per_sample as f64;
    let sp = s.setpoint_deg.to_radians();
    let tol = s.band * sp.abs();
    let sign = if sp >= 0.0 { 1.0 } else { -1.0 };
    let t_end = (points - 1) as f64 * h;
    let t_from = t_end - s.ripple_window;

    let mut last_out: Option<usize> = None;
    let mut wrong = 0.0f64;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut max_beta = 0.0f64;
    let mut visit = |i: usize, psi: f64, rec: &mut Option<&mut StepRecord>| {
        let t = i as f64 * h;
        if (psi - sp).abs() > tol {
            last_out = Some(i);
        }
        wrong = wrong.max(-sign * psi);
        if t >= t_from {
            lo = lo.min(psi);
            hi = hi.max(psi);
        }
        if let Some(r) = rec.as_deref_mut() {
            r.t.push(t);
            r.psi.push(psi);
        }
    };
    let mut x = Vector3::zeros();
    for k in 0..samples {
        let beta = controller.bias(k, &x);
        if !beta.is_finite() {
            return Err(Error::invalid(
                "controller",
                beta,
                format!("produced a non-finite bias at sample {k}"),
            ));
        }
        max_beta = max_beta.max(beta.abs());
        if let Some(r) = record.as_deref_mut() {
            r.beta.push(beta);
        }
        let base = k * per_sample;
        for (j, (m, c, b)) in maps.iter().enumerate() {
            visit(base + j, m.dot(&x) + c + b * beta, &mut record);
        }
        x = model.A_d * x + model.B_d * beta + model.d;
    }
    // The final output point is a sample: the controller chooses once more.
    let beta = controller.bias(samples, &x);
    max_beta = max_beta.max(beta.abs());
    if let Some(r) = record.as_deref_mut() {
        r.beta.push(beta);
    }
    visit(points - 1, x[2], &mut record);
    let settling_s = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < points => Some((i + 1) as f64 * h),
        Some(_) => None,
    };
    Ok(StepFigures {
        settling_s,
        max_bias_deg: max_beta.to_degrees(),
        wrong_way_deg: wrong.to_degrees(),
        ripple_deg: if hi >= lo {
            (hi - lo).to_degrees()
        } else {
            0.0
        },
    })
}
