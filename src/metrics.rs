//! Tracking figures measured on a [`TimeResponse`], judged on the intersample curve. The
//! set-point step's figures are [`crate::sim::step`]'s.

use serde::{Deserialize, Serialize};

use crate::sim::step::LineDeviation;
use crate::sim::{Layout, Point, PointSink, Samples, TimeResponse};

/// Tracking figures for a reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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

impl TrackingMetrics {
    /// Measures a tracking response from sample `from_sample` on; `None` without a reference.
    pub fn measure(resp: &TimeResponse, from_sample: usize) -> Option<Self> {
        let mut meter = TrackingMeter::new(from_sample);
        resp.replay(&mut meter);
        meter.finish(&resp.samples)
    }
}

/// The streaming form of [`TrackingMetrics::measure`]: feed it the points of a run (as a
/// [`PointSink`]) and [`TrackingMeter::finish`] it with the run's samples.
#[derive(Debug, Clone)]
pub(crate) struct TrackingMeter {
    from_sample: usize,
    t0: f64,
    heading: LineDeviation,
    max_bias: f64,
    max_force: f64,
    max_moment: f64,
}

impl TrackingMeter {
    /// A meter counting from sample `from_sample` on.
    pub fn new(from_sample: usize) -> Self {
        TrackingMeter {
            from_sample,
            t0: 0.0,
            heading: LineDeviation::new(1.0),
            max_bias: 0.0,
            max_force: 0.0,
            max_moment: 0.0,
        }
    }

    /// The figures of the run whose points were fed; `None` without a reference.
    pub fn finish(self, samples: &Samples) -> Option<TrackingMetrics> {
        let (ya, yr) = (samples.y_a.as_ref()?, samples.y_r.as_ref()?);
        let sample_error = ya
            .iter()
            .zip(yr)
            .skip(self.from_sample)
            .fold(0.0f64, |m, (a, r)| m.max((a - r).abs()));
        Some(TrackingMetrics {
            sample_error,
            heading_error: self.heading.finish(yr),
            from_sample: self.from_sample,
            max_abs_bias: self.max_bias,
            max_abs_force: self.max_force,
            max_abs_moment: self.max_moment,
        })
    }
}

impl PointSink for TrackingMeter {
    fn start(&mut self, layout: &Layout) {
        self.t0 = self.from_sample as f64 * layout.period;
        self.heading = LineDeviation::new(layout.period);
    }

    fn point(&mut self, p: &Point, samples: &Samples) {
        if p.t >= self.t0 - 1e-12
            && let Some(yr) = &samples.y_r
        {
            self.heading.point(p.t, p.x[2], yr);
        }
        self.max_bias = self.max_bias.max(p.beta.abs());
        self.max_force = self.max_force.max(p.f_y.abs());
        self.max_moment = self.max_moment.max(p.m_z.abs());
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
