//! Figures of merit measured on a [`TimeResponse`], judged on the intersample curve.

use serde::Serialize;

use crate::sim::TimeResponse;

/// Step-response figures for a heading set point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Set point ψ* \[rad\].
    pub setpoint: f64,
    /// First time after which the intersample heading stays within ±`band`·|ψ*| of ψ* \[s\];
    /// `None` if it is outside the band at the end of the run.
    pub settling_time: Option<f64>,
    /// Band used for the settling time (fraction of |ψ*|).
    pub band: f64,
    /// Largest |β| \[rad\].
    pub max_abs_bias: f64,
    /// Largest heading excursion opposite to ψ* \[rad\] (0 if none).
    pub wrong_way: f64,
    /// Largest heading beyond ψ* \[rad\] (0 if none).
    pub overshoot: f64,
    /// Peak-to-peak heading over the last `ripple_window` seconds \[rad\].
    pub ripple: f64,
    /// Window for the ripple \[s\].
    pub ripple_window: f64,
    /// Largest |F_y| \[N\] and |M_z| \[N·m\] of the fin pair.
    pub max_abs_force: f64,
    /// Largest |M_z| \[N·m\] of the fin pair.
    pub max_abs_moment: f64,
    /// Largest |ψ\[k\] − ψ*| over the samples in the last `ripple_window` seconds \[rad\].
    pub terminal_sample_error: f64,
}

/// Tracking figures for a reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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

/// Earliest time after which |y − target| ≤ tol holds to the end; `None` if the last value
/// is outside.
pub fn settling_time(t: &[f64], y: &[f64], target: f64, tol: f64) -> Option<f64> {
    let last_out = y.iter().rposition(|v| (v - target).abs() > tol);
    match last_out {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// Peak-to-peak of y over t ≥ t_from.
pub fn peak_to_peak(t: &[f64], y: &[f64], t_from: f64) -> f64 {
    let (lo, hi) = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= t_from)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, &v)| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo { hi - lo } else { 0.0 }
}

impl StepMetrics {
    /// Measures a set-point response; ripple over the last `ripple_window` seconds.
    pub fn measure(resp: &TimeResponse, setpoint: f64, band: f64, ripple_window: f64) -> Self {
        let sign = if setpoint >= 0.0 { 1.0 } else { -1.0 };
        let wrong_way = resp.psi.iter().fold(0.0f64, |m, &p| m.max(-sign * p));
        let overshoot = resp
            .psi
            .iter()
            .fold(0.0f64, |m, &p| m.max(sign * (p - setpoint)));
        let t_end = resp.t.last().copied().unwrap_or(0.0);
        let t_from = t_end - ripple_window;
        let s = &resp.samples;
        let terminal_sample_error =
            s.t.iter()
                .zip(&s.psi)
                .filter(|(t, _)| **t >= t_from)
                .fold(0.0f64, |m, (_, p)| m.max((p - setpoint).abs()));
        StepMetrics {
            setpoint,
            settling_time: settling_time(&resp.t, &resp.psi, setpoint, band * setpoint.abs()),
            band,
            max_abs_bias: max_abs(&resp.beta),
            wrong_way,
            overshoot,
            ripple: peak_to_peak(&resp.t, &resp.psi, t_from),
            ripple_window,
            max_abs_force: max_abs(&resp.f_y),
            max_abs_moment: max_abs(&resp.m_z),
            terminal_sample_error,
        }
    }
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

/// Largest |ψ(t) − ψ_lin(t)| for t ≥ `t_from`, where ψ_lin interpolates the sampled headings
/// linearly: the size of the intersample oscillation \[rad\].
pub fn intersample_deviation(resp: &TimeResponse, t_from: f64) -> f64 {
    let s = &resp.samples;
    let mut worst = 0.0f64;
    for (&t, &psi) in resp.t.iter().zip(&resp.psi) {
        if t < t_from - 1e-12 {
            continue;
        }
        let x = t / resp.period;
        let k = (x.floor() as usize).min(s.psi.len().saturating_sub(1));
        let next = s.psi.get(k + 1).copied().unwrap_or(s.psi[k]);
        let lin = s.psi[k] + (x - k as f64) * (next - s.psi[k]);
        worst = worst.max((psi - lin).abs());
    }
    worst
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
