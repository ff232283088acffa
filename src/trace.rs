//! A time response reduced to what a figure can show: each intersample curve decimated to
//! keep its envelope (first, smallest, largest and last point of each of [`BUCKETS`] equal
//! spans), the samples kept whole. Plain numbers, stored with a study's results so its
//! figures can be redrawn without simulating again.
//!
//! [`Trace::with_cycles`] adds what the decimated curves cannot show, computed from every
//! simulated point: per fin period the mean, minimum and maximum of ψ, F_y, M_z, v and r
//! ([`Cycles`]); the last sample intervals of the heading at full resolution ([`Zoom`]); and
//! the tracking error curves.

use serde::{Deserialize, Serialize};

use crate::sim::TimeResponse;

/// Spans per curve (about one per pixel column of a figure panel).
pub const BUCKETS: usize = 500;

/// A curve y(x).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Curve {
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

/// A closed-loop time response as drawn (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Per fin period statistics from the full-resolution response.
    pub cycles: Option<Cycles>,
    /// The last sample intervals of the heading at full resolution.
    pub zoom: Option<Zoom>,
    /// ψ(t) − ψ* (regulators) or ψ(t) − y_r(t), y_r interpolated linearly between samples
    /// (tracking controllers) \[deg\].
    pub error_deg: Option<Curve>,
    /// ψ\[k\] − y_a\[k\] at the samples: the heading against the modified output (tracking
    /// controllers) \[deg\].
    pub modified_gap_deg: Option<Curve>,
}

/// Mean, minimum and maximum of a signal over each fin period.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Envelope {
    /// Period means.
    pub mean: Vec<f64>,
    /// Period minima.
    pub min: Vec<f64>,
    /// Period maxima.
    pub max: Vec<f64>,
}

/// Per fin period statistics of a response (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Cycles {
    /// Fin period T_f \[s\].
    pub fin_period: f64,
    /// Middle of each fin period \[s\].
    pub t: Vec<f64>,
    /// Heading ψ \[deg\].
    pub heading_deg: Envelope,
    /// Net sway force of the fin pair F_y \[N\].
    pub force: Envelope,
    /// Net yaw moment of the fin pair M_z \[N·m\].
    pub moment: Envelope,
    /// Lateral velocity v \[m/s\].
    pub sway: Envelope,
    /// Yaw rate r \[deg/s\].
    pub yaw_rate_degps: Envelope,
}

/// The heading over the last sample intervals, every simulated point kept.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Zoom {
    /// Start of the window \[s\].
    pub from: f64,
    /// ψ(t) \[deg\].
    pub heading_deg: Curve,
}

/// Sample intervals shown at full resolution by [`Zoom`].
pub(crate) const ZOOM_SAMPLES: usize = 4;

/// Per fin period of `t` (from `t[0]`): (mean, min, max) of `y` over the points of each
/// complete period in \[from, to\].
pub(crate) fn period_stats(
    t: &[f64],
    y: &[f64],
    fin_period: f64,
    from: f64,
    to: f64,
) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    let mut current: Option<(i64, f64, usize, f64, f64)> = None;
    let flush = |c: Option<(i64, f64, usize, f64, f64)>, out: &mut Vec<[f64; 3]>| {
        if let Some((_, sum, n, lo, hi)) = c {
            out.push([sum / n as f64, lo, hi]);
        }
    };
    for (&t, &v) in t.iter().zip(y) {
        if t < from - 1e-9 || t > to + 1e-9 {
            continue;
        }
        let j = ((t - from) / fin_period + 1e-9).floor() as i64;
        match &mut current {
            Some((cj, sum, n, lo, hi)) if *cj == j => {
                *sum += v;
                *n += 1;
                *lo = lo.min(v);
                *hi = hi.max(v);
            }
            _ => {
                flush(current.take(), &mut out);
                current = Some((j, v, 1, v, v));
            }
        }
    }
    // A period that holds only its first point (the end of the run) is left out.
    if let Some((_, _, n, _, _)) = current
        && n > 1
    {
        flush(current, &mut out);
    }
    out
}

fn envelope(stats: Vec<[f64; 3]>) -> Envelope {
    Envelope {
        mean: stats.iter().map(|s| s[0]).collect(),
        min: stats.iter().map(|s| s[1]).collect(),
        max: stats.iter().map(|s| s[2]).collect(),
    }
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
            cycles: None,
            zoom: None,
            error_deg: None,
            modified_gap_deg: None,
        }
    }

    /// The trace with the fin-period statistics, the zoom and the error curves, for a
    /// response whose fin period is `fin_period` \[s\].
    pub fn with_cycles(r: &TimeResponse, fin_period: f64) -> Self {
        let mut out = Trace::of(r);
        let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
        let t_end = out.t_end;
        let stats = |y: &[f64]| envelope(period_stats(&r.t, y, fin_period, 0.0, t_end));
        let psi = deg(&r.psi);
        let force = stats(&r.f_y);
        out.cycles = Some(Cycles {
            fin_period,
            t: (0..force.mean.len())
                .map(|j| (j as f64 + 0.5) * fin_period)
                .collect(),
            heading_deg: stats(&psi),
            force,
            moment: stats(&r.m_z),
            sway: stats(&r.v),
            yaw_rate_degps: stats(&deg(&r.r)),
        });
        let from = (t_end - ZOOM_SAMPLES as f64 * r.period).max(0.0);
        let keep: Vec<usize> = (0..r.t.len()).filter(|&i| r.t[i] >= from - 1e-9).collect();
        out.zoom = Some(Zoom {
            from,
            heading_deg: Curve {
                x: keep.iter().map(|&i| r.t[i]).collect(),
                y: keep.iter().map(|&i| psi[i]).collect(),
            },
        });
        let s = &r.samples;
        let target: Option<Vec<f64>> = match (&s.y_r, r.setpoint) {
            (Some(yr), _) if !yr.is_empty() => Some(
                r.t.iter()
                    .map(|&t| {
                        let x = t / r.period;
                        let k = (x.floor().max(0.0) as usize).min(yr.len() - 1);
                        let next = yr.get(k + 1).copied().unwrap_or(yr[k]);
                        yr[k] + (x - k as f64) * (next - yr[k])
                    })
                    .collect(),
            ),
            (_, Some(sp)) => Some(vec![sp; r.t.len()]),
            _ => None,
        };
        let curve = |y: Vec<f64>| {
            let (x, y) = decimate(&r.t, &y, BUCKETS);
            Curve { x, y }
        };
        out.error_deg = target.map(|g| {
            curve(
                r.psi
                    .iter()
                    .zip(&g)
                    .map(|(p, g)| (p - g).to_degrees())
                    .collect(),
            )
        });
        // At the samples: between them y_a = C_a x carries the fin-period oscillation of v and r.
        out.modified_gap_deg = s.y_a.as_ref().map(|ya| Curve {
            x: s.t.clone(),
            y: s.psi
                .iter()
                .zip(ya)
                .map(|(p, a)| (p - a).to_degrees())
                .collect(),
        });
        out
    }
}

/// β_k held over \[kT*, (k+1)T*): a staircase in degrees ending at the last output time.
pub(crate) fn bias_staircase(r: &TimeResponse) -> Curve {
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
