//! The output points of a simulation as a stream: a [`PointSink`] receives each point as it
//! is computed, so that a long run is measured and written without being held.
//! [`Recorder`] is the sink that keeps them all (a [`TimeResponse`]).

use nalgebra::Vector3;

use crate::sim::{Samples, TimeResponse};

/// One output point of the intersample response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Time \[s\].
    pub t: f64,
    /// State (v \[m/s\], r \[rad/s\], ψ \[rad\]).
    pub x: Vector3<f64>,
    /// Bias in effect \[rad\] (held over T*, or the lagged fin bias with a servo lag).
    pub beta: f64,
    /// Net sway force of the fin pair F_y \[N\].
    pub f_y: f64,
    /// Net yaw moment of the fin pair M_z \[N·m\].
    pub m_z: f64,
    /// The commanded bias β_c \[rad\] (with a servo lag only).
    pub beta_command: Option<f64>,
    /// Disturbance (Y_d \[N\], N_d \[N·m\]) (with a disturbance only).
    pub disturbance: Option<(f64, f64)>,
    /// Modified output y_a = C_a x \[rad\] (tracking controllers).
    pub y_a: Option<f64>,
    /// Reference of the current sample interval \[rad\] (tracking controllers).
    pub y_r: Option<f64>,
}

impl Point {
    /// Whether every value of the point is finite.
    pub fn is_finite(&self) -> bool {
        let optional = [
            self.beta_command,
            self.disturbance.map(|d| d.0),
            self.disturbance.map(|d| d.1),
            self.y_a,
            self.y_r,
        ];
        [self.t, self.beta, self.f_y, self.m_z]
            .iter()
            .chain(self.x.iter())
            .all(|v| v.is_finite())
            && optional.iter().flatten().all(|v| v.is_finite())
    }
}

/// What a run will produce, known before its first point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Sample period T* \[s\].
    pub period: f64,
    /// Heading set point of a regulator \[rad\].
    pub setpoint: Option<f64>,
    /// Number of output points.
    pub points: usize,
    /// Time of the last output point \[s\].
    pub t_end: f64,
    /// Whether the points carry y_a and y_r.
    pub tracking: bool,
    /// Whether the points carry the commanded bias.
    pub lag: bool,
    /// Whether the points carry a disturbance.
    pub disturbed: bool,
}

/// Receives the output points of a simulation in time order.
pub trait PointSink {
    /// Called once before the first point.
    fn start(&mut self, _layout: &Layout) {}
    /// One output point; `samples` holds at least the sample instants up to the point's
    /// interval (a replay of a whole response passes them all: a sink must not read the
    /// point's sample as the last one).
    fn point(&mut self, p: &Point, samples: &Samples);
}

impl<A: PointSink + ?Sized, B: PointSink + ?Sized> PointSink for (&mut A, &mut B) {
    fn start(&mut self, layout: &Layout) {
        self.0.start(layout);
        self.1.start(layout);
    }
    fn point(&mut self, p: &Point, samples: &Samples) {
        self.0.point(p, samples);
        self.1.point(p, samples);
    }
}

/// The first non-finite output point, if any: a loop that leaves double range.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FiniteCheck {
    /// Time of the first point holding inf or NaN.
    pub first_bad: Option<f64>,
}

impl PointSink for FiniteCheck {
    fn point(&mut self, p: &Point, _samples: &Samples) {
        if self.first_bad.is_none() && !p.is_finite() {
            self.first_bad = Some(p.t);
        }
    }
}

/// The sink that keeps every point: builds a [`TimeResponse`].
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    out: TimeResponse,
}

impl PointSink for Recorder {
    fn start(&mut self, l: &Layout) {
        let n = l.points;
        let with = |on: bool| on.then(|| Vec::with_capacity(n));
        self.out = TimeResponse {
            t: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            r: Vec::with_capacity(n),
            psi: Vec::with_capacity(n),
            beta: Vec::with_capacity(n),
            f_y: Vec::with_capacity(n),
            m_z: Vec::with_capacity(n),
            y_a: with(l.tracking),
            y_r: with(l.tracking),
            beta_command: with(l.lag),
            y_d: with(l.disturbed),
            n_d: with(l.disturbed),
            setpoint: l.setpoint,
            period: l.period,
            samples: Samples::default(),
        };
    }

    fn point(&mut self, p: &Point, _samples: &Samples) {
        let o = &mut self.out;
        o.t.push(p.t);
        o.v.push(p.x[0]);
        o.r.push(p.x[1]);
        o.psi.push(p.x[2]);
        o.beta.push(p.beta);
        o.f_y.push(p.f_y);
        o.m_z.push(p.m_z);
        if let (Some(v), Some(a), Some(r)) = (o.y_a.as_mut(), p.y_a, p.y_r) {
            v.push(a);
            o.y_r.as_mut().expect("y_r with y_a").push(r);
        }
        if let (Some(v), Some(b)) = (o.beta_command.as_mut(), p.beta_command) {
            v.push(b);
        }
        if let (Some(y), Some((yd, nd))) = (o.y_d.as_mut(), p.disturbance) {
            y.push(yd);
            o.n_d.as_mut().expect("n_d with y_d").push(nd);
        }
    }
}

impl Recorder {
    /// The recorded response with its samples.
    pub(crate) fn into_response(self, samples: Samples) -> TimeResponse {
        TimeResponse {
            samples,
            ..self.out
        }
    }
}

impl TimeResponse {
    /// Output point `i`.
    pub fn point(&self, i: usize) -> Point {
        Point {
            t: self.t[i],
            x: Vector3::new(self.v[i], self.r[i], self.psi[i]),
            beta: self.beta[i],
            f_y: self.f_y[i],
            m_z: self.m_z[i],
            beta_command: self.beta_command.as_ref().map(|b| b[i]),
            disturbance: self
                .y_d
                .as_ref()
                .zip(self.n_d.as_ref())
                .map(|(y, n)| (y[i], n[i])),
            y_a: self.y_a.as_ref().map(|y| y[i]),
            y_r: self.y_r.as_ref().map(|y| y[i]),
        }
    }

    /// The layout the response was recorded with.
    pub fn layout(&self) -> Layout {
        Layout {
            period: self.period,
            setpoint: self.setpoint,
            points: self.t.len(),
            t_end: self.t.last().copied().unwrap_or(0.0),
            tracking: self.y_a.is_some(),
            lag: self.beta_command.is_some(),
            disturbed: self.y_d.is_some(),
        }
    }

    /// Replays the response into `sink`. Every point sees all the samples, which a sink
    /// must treat as it treats the samples up to the point's interval.
    pub(crate) fn replay<S: PointSink + ?Sized>(&self, sink: &mut S) {
        sink.start(&self.layout());
        for i in 0..self.t.len() {
            sink.point(&self.point(i), &self.samples);
        }
    }
}
