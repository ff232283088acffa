//! Tracking figures measured on a [`TimeResponse`], judged on the intersample curve. The
//! set-point step's figures are [`crate::sim::step`]'s.

use serde::{Deserialize, Serialize};

use crate::sim::TimeResponse;

/// Tracking figures for a reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingMetrics {
    /// max |y_a\[k\] − y_r\[k\]| over samples k ≥ `from_sample` \[rad\].
    pub sample_error: f64,
    /// max |ψ(t) − y_r(t)| over t ≥ `from_sample`·T*, with y_r interpolated linearly between
    /// samples \[rad\].
    pub heading_error: f64,
    /// First sample counted.
    pub from_sample: usize,
    /// Largest |β| \[rad\].
    pub max_abs_bias: f64,
    /// Largest |F_y| \[N\].
    pub max_abs_force: f64,
    /// Largest |M_z| \[N·m\].
    pub max_abs_moment: f64,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

impl TrackingMetrics {
    /// Measures a tracking response from sample `from_sample` on; `None` without a reference.
    pub fn measure(resp: &TimeResponse, from_sample: usize) -> Option<Self> {
        let s = &resp.samples;
        let (ya, yr) = (s.y_a.as_ref()?, s.y_r.as_ref()?);
        let sample_error = ya
            .iter()
            .zip(yr)
            .skip(from_sample)
            .fold(0.0f64, |m, (a, r)| m.max((a - r).abs()));
        let t0 = from_sample as f64 * resp.period;
        let mut heading_error = 0.0f64;
        for (&t, &psi) in resp.t.iter().zip(&resp.psi) {
            if t < t0 - 1e-12 {
                continue;
            }
            let x = t / resp.period;
            let k = (x.floor() as usize).min(yr.len().saturating_sub(1));
            let frac = x - k as f64;
            let next = yr.get(k + 1).copied().unwrap_or(yr[k]);
            let reference = yr[k] + frac * (next - yr[k]);
            heading_error = heading_error.max((psi - reference).abs());
        }
        Some(TrackingMetrics {
            sample_error,
            heading_error,
            from_sample,
            max_abs_bias: max_abs(&resp.beta),
            max_abs_force: max_abs(&resp.f_y),
            max_abs_moment: max_abs(&resp.m_z),
        })
    }
}

/// Coefficient of determination R² of the least-squares fit a + b sin ωt + c cos ωt to
/// (t, y) over t ≥ `t_from`: 1 for a pure sinusoid of frequency ω (0 if y is constant).
pub fn sinusoid_fit_r2(t: &[f64], y: &[f64], omega: f64, t_from: f64) -> f64 {
    use nalgebra::{Matrix3, Vector3};
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t_from)
        .map(|(&t, &y)| (t, y))
        .collect();
    if pts.len() < 4 {
        return 0.0;
    }
    let mut ata = Matrix3::zeros();
    let mut aty = Vector3::zeros();
    for &(t, y) in &pts {
        let row = Vector3::new(1.0, (omega * t).sin(), (omega * t).cos());
        ata += row * row.transpose();
        aty += row * y;
    }
    let Some(coef) = ata.lu().solve(&aty) else {
        return 0.0;
    };
    let mean = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let (mut ss_res, mut ss_tot) = (0.0, 0.0);
    for &(t, y) in &pts {
        let fit = coef[0] + coef[1] * (omega * t).sin() + coef[2] * (omega * t).cos();
        ss_res += (y - fit).powi(2);
        ss_tot += (y - mean).powi(2);
    }
    if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else {
        0.0
    }
}
