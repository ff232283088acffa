//! A time response reduced to what a figure can show: each intersample curve decimated to
//! keep its envelope (first, smallest, largest and last point of each of [`BUCKETS`] equal
//! spans), the samples kept whole. Plain numbers, stored with a study's results so its
//! figures can be redrawn without simulating again.

use serde::{Deserialize, Serialize};

use crate::sim::TimeResponse;

/// Spans per curve (about one per pixel column of a figure panel).
pub const BUCKETS: usize = 500;

/// A curve y(x).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

/// A closed-loop time response as drawn (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Sample period T* \[s\].
    pub period: f64,
    /// Last output time \[s\].
    pub t_end: f64,
    /// Intersample heading ψ(t) \[deg\].
    pub heading_deg: Curve,
    /// Sample instants kT* \[s\].
    pub sample_t: Vec<f64>,
    /// Heading at the samples ψ\[k\] \[deg\].
    pub sample_heading_deg: Vec<f64>,
    /// Heading set point \[deg\] (regulators).
    pub setpoint_deg: Option<f64>,
    /// Reference y_r\[k\] at the samples \[deg\] (tracking controllers).
    pub reference_deg: Option<Vec<f64>>,
    /// Modified output y_a\[k\] = C_a x\[k\] at the samples \[deg\] (tracking controllers).
    pub modified_output_deg: Option<Vec<f64>>,
    /// β held over each T*: a staircase \[deg\].
    pub bias_deg: Curve,
    /// Net sway force of the fin pair F_y(t) \[N\].
    pub force: Curve,
    /// Net yaw moment of the fin pair M_z(t) \[N·m\].
    pub moment: Curve,
    /// Lateral velocity v(t) \[m/s\].
    pub sway: Curve,
    /// Yaw rate r(t) \[deg/s\].
    pub yaw_rate_degps: Curve,
}

impl Trace {
    /// The trace of a response.
    pub fn of(r: &TimeResponse) -> Self {
        let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
        let curve = |y: &[f64]| {
            let (x, y) = decimate(&r.t, y, BUCKETS);
            Curve { x, y }
        };
        let s = &r.samples;
        Trace {
            period: r.period,
            t_end: r.t.last().copied().unwrap_or(0.0),
            heading_deg: curve(&deg(&r.psi)),
            sample_t: s.t.clone(),
            sample_heading_deg: deg(&s.psi),
            setpoint_deg: r.setpoint.map(f64::to_degrees),
            reference_deg: s.y_r.as_deref().map(deg),
            modified_output_deg: s.y_a.as_deref().map(deg),
            bias_deg: bias_staircase(r),
            force: curve(&r.f_y),
            moment: curve(&r.m_z),
            sway: curve(&r.v),
            yaw_rate_degps: curve(&deg(&r.r)),
        }
    }
}

/// β_k held over \[kT*, (k+1)T*): a staircase in degrees ending at the last output time.
pub fn bias_staircase(r: &TimeResponse) -> Curve {
    let s = &r.samples;
    let t_end = r.t.last().copied().unwrap_or(0.0);
    let mut x = Vec::with_capacity(2 * s.t.len());
    let mut y = Vec::with_capacity(2 * s.t.len());
    for (k, (&t, &b)) in s.t.iter().zip(&s.beta).enumerate() {
        let next = s.t.get(k + 1).copied().unwrap_or(t_end);
        if next <= t && k + 1 == s.t.len() && k > 0 {
            break;
        }
        x.extend([t, next]);
        y.extend([b.to_degrees(); 2]);
    }
    Curve { x, y }
}

/// Keeps, in each of `buckets` equal spans of x, the first, smallest, largest and last
/// points: a curve with far more points than pixels keeps its envelope and its shape.
pub fn decimate(x: &[f64], y: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    if n <= 4 * buckets || n < 2 {
        return (x[..n].to_vec(), y[..n].to_vec());
    }
    let (x0, x1) = (x[0], x[n - 1]);
    let width = (x1 - x0) / buckets as f64;
    let mut keep: Vec<usize> = Vec::with_capacity(4 * buckets);
    let mut start = 0;
    while start < n {
        let b = (((x[start] - x0) / width) as usize).min(buckets - 1);
        let mut end = start + 1;
        while end < n && ((((x[end] - x0) / width) as usize).min(buckets - 1)) == b {
            end += 1;
        }
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let mut idx = [start, lo, hi, end - 1];
        idx.sort_unstable();
        for i in idx {
            if keep.last() != Some(&i) {
                keep.push(i);
            }
        }
        start = end;
    }
    (
        keep.iter().map(|&i| x[i]).collect(),
        keep.iter().map(|&i| y[i]).collect(),
    )
}
