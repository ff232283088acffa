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
