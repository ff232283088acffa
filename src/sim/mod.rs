//! Hybrid simulation: the continuous plant under the periodic fin forces, with β held over
//! each T* and chosen by a sampled controller.
//!
//! Between output points, spaced h = T_f / points_per_period, the state is propagated exactly,
//! `x(t+h) = e^{Ah} x(t) + (F_c + β F_b) φ(t)` (see [`crate::discretize::ForcedStep`]); the
//! sample instants are output points, so the samples equal the discrete model.
//!
//! A plant built with [`HybridPlant::with_effects`] adds a first-order fin servo lag and wave
//! and current disturbances, propagated exactly too ([`effects`]); [`HybridPlant::new`] is
//! the plant without them.
//!
//! [`step`] defines the set-point step and its figures for every command and study;
//! [`affine`] measures the same figures from the sampled loop without the per-point
//! propagation, for sweeps and tuning.
#![allow(non_snake_case)]

pub mod affine;
pub mod effects;
pub mod heading;
pub mod output;
pub mod step;

use std::f64::consts::PI;

use nalgebra::{DVector, Matrix3, RowVector3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

pub use crate::control::Controller;
use crate::discretize::{ForcedStep, OperatingPoint};
use crate::error::{Error, Result, check_positive};
use crate::fin::{FinData, PairCoefficients, basis};
use crate::sim::effects::{Disturbance, EffectStep};
pub use crate::sim::output::{Layout, Point, PointSink};
use crate::vehicle::YawModel;

/// A fixed bias sequence (open loop); the last value is held.
#[derive(Debug, Clone)]
pub struct OpenLoop(pub Vec<f64>);

impl Controller for OpenLoop {
    fn bias(&mut self, k: usize, _x: &Vector3<f64>) -> f64 {
        self.0.get(k).or(self.0.last()).copied().unwrap_or(0.0)
    }
}

/// Values at the sample instants t = k T*.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Samples {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Lateral velocity v \[m/s\].
    pub v: Vec<f64>,
    /// Yaw rate r \[rad/s\].
    pub r: Vec<f64>,
    /// Heading ψ \[rad\].
    pub psi: Vec<f64>,
    /// Bias β_k chosen at the sample \[rad\] (the command, with a servo lag).
    pub beta: Vec<f64>,
    /// Modified output y_a = C_a x \[rad\] (tracking controllers).
    pub y_a: Option<Vec<f64>>,
    /// Reference y_r\[k\] \[rad\] (tracking controllers).
    pub y_r: Option<Vec<f64>>,
    /// The estimate x̂ the law used at the sample (output-feedback laws).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<EstimateTrace>,
}

/// State estimates at the samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EstimateTrace {
    /// v̂ \[m/s\].
    pub v: Vec<f64>,
    /// r̂ \[rad/s\].
    pub r: Vec<f64>,
    /// ψ̂ \[rad\].
    pub psi: Vec<f64>,
}

impl Samples {
    /// No samples yet; with the y_a and y_r series for a tracking controller.
    fn new(tracking: bool) -> Self {
        Samples {
            y_a: tracking.then(Vec::new),
            y_r: tracking.then(Vec::new),
            ..Samples::default()
        }
    }

    /// Samples `controller` at sample `k` (time `t`, state `x`) and records the sample; the
    /// bias it chose and its reference y_r\[k\] (0 without a tracking output `c_a`).
    fn take(
        &mut self,
        controller: &mut dyn Controller,
        k: usize,
        t: f64,
        x: &Vector3<f64>,
        c_a: Option<RowVector3<f64>>,
    ) -> Result<(f64, f64)> {
        let beta = controller.bias(k, x);
        if !beta.is_finite() {
            return Err(Error::invalid(
                "controller",
                beta,
                format!("produced a non-finite bias at sample {k}"),
            ));
        }
        self.push_estimate(controller.estimate());
        self.t.push(t);
        self.v.push(x[0]);
        self.r.push(x[1]);
        self.psi.push(x[2]);
        self.beta.push(beta);
        let mut y_r = 0.0;
        if let Some(c) = c_a {
            y_r = controller.reference(k).unwrap_or(0.0);
            self.y_a.as_mut().unwrap().push((c * x)[0]);
            self.y_r.as_mut().unwrap().push(y_r);
        }
        Ok((beta, y_r))
    }

    fn push_estimate(&mut self, e: Option<Vector3<f64>>) {
        if let Some(e) = e {
            let t = self.estimate.get_or_insert_with(EstimateTrace::default);
            t.v.push(e[0]);
            t.r.push(e[1]);
            t.psi.push(e[2]);
        }
    }
}

/// The intersample time response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TimeResponse {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Lateral velocity v \[m/s\].
    pub v: Vec<f64>,
    /// Yaw rate r \[rad/s\].
    pub r: Vec<f64>,
    /// Heading ψ \[rad\].
    pub psi: Vec<f64>,
    /// Bias in effect \[rad\]: held over each T*, or the lagged fin bias β(t) with a servo
    /// lag.
    pub beta: Vec<f64>,
    /// The commanded bias β_c, held over each T* \[rad\] (with a servo lag only).
    pub beta_command: Option<Vec<f64>>,
    /// Disturbance sway force Y_d \[N\] (with a disturbance only).
    pub y_d: Option<Vec<f64>>,
    /// Disturbance yaw moment N_d \[N·m\] (with a disturbance only).
    pub n_d: Option<Vec<f64>>,
    /// Net sway force of the fin pair F_y \[N\].
    pub f_y: Vec<f64>,
    /// Net yaw moment of the fin pair M_z \[N·m\].
    pub m_z: Vec<f64>,
    /// Modified output y_a = C_a x(t) \[rad\] (tracking controllers).
    pub y_a: Option<Vec<f64>>,
    /// Reference of the current sample interval, held \[rad\] (tracking controllers).
    pub y_r: Option<Vec<f64>>,
    /// Heading set point \[rad\] (regulators).
    pub setpoint: Option<f64>,
    /// Sample period T* \[s\].
    pub period: f64,
    /// The sample instants.
    pub samples: Samples,
}

/// The state at one output point of a sample interval as an affine map of the sample state
/// and the held bias: x(kT* + j h) = `state`·x\[k\] + `drift` + `bias`·β_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalMap {
    /// M_j: how the sample state propagates to the point.
    pub state: Matrix3<f64>,
    /// c_j: the response to the zero-bias fin forcing (F_c).
    pub drift: Vector3<f64>,
    /// b_j: the response to a unit bias (F_b).
    pub bias: Vector3<f64>,
}

/// The continuous plant with fins at one design point, ready to simulate.
#[derive(Debug, Clone)]
pub struct HybridPlant {
    freq: f64,
    n_s: u32,
    points_per_period: usize,
    step: ForcedStep,
    pair: PairCoefficients,
    /// φ at the output phases of one fin period.
    phases: Vec<Vec<f64>>,
    /// (F_c φ_j, F_b φ_j) at those phases (F_c with the constant current, if any).
    drive: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Servo lag and disturbances (`None`: the plant of the paper).
    effects: Option<Box<Effects>>,
}

/// The plant effects of a [`HybridPlant::with_effects`].
#[derive(Debug, Clone)]
struct Effects {
    step: EffectStep,
    current: (f64, f64),
    lag: bool,
    disturbed: bool,
}

impl HybridPlant {
    /// Prepares exact propagation over h = T_f / points_per_period.
    pub fn new(
        model: &YawModel,
        fins: &FinData,
        point: OperatingPoint,
        points_per_period: usize,
    ) -> Result<Self> {
        let OperatingPoint { freq, n_s, d_cg } = point;
        check_positive("freq", freq)?;
        if n_s == 0 {
            return Err(Error::invalid("n_s", n_s, "must be a whole number ≥ 1"));
        }
        if points_per_period == 0 {
            return Err(Error::invalid("points_per_period", 0, "must be at least 1"));
        }
        fins.validate()?;
        let pair = fins.pair(d_cg);
        Self::build(
            model,
            fins,
            freq,
            n_s,
            points_per_period,
            pair.clone(),
            pair,
        )
    }

    fn build(
        model: &YawModel,
        fins: &FinData,
        freq: f64,
        n_s: u32,
        points_per_period: usize,
        pair: PairCoefficients,
        driving: PairCoefficients,
    ) -> Result<Self> {
        let h = 1.0 / (freq * points_per_period as f64);
        let step = ForcedStep::new(model, &driving, freq, h)?;
        let omega = 2.0 * PI * freq;
        let phases: Vec<Vec<f64>> = (0..points_per_period)
            .map(|j| basis(fins.harmonics(), omega, j as f64 * h))
            .collect();
        let to3 = |v: DVector<f64>| Vector3::new(v[0], v[1], v[2]);
        let drive = phases
            .iter()
            .map(|p| {
                let p = DVector::from_column_slice(p);
                (to3(&step.F_c * &p), to3(&step.F_b * &p))
            })
            .collect();
        Ok(HybridPlant {
            freq,
            n_s,
            points_per_period,
            step,
            pair,
            phases,
            drive,
            effects: None,
        })
    }

    /// The plant with a fin servo lag of time constant `servo_tau` \[s\] (`None`: none) and
    /// the `disturbance`, whose noise phases `seed` keys (see [`effects`]). With neither, the
    /// same plant as [`HybridPlant::new`].
    ///
    /// Its [`HybridPlant::interval_maps`] and [`HybridPlant::sample_map`] include the
    /// constant current, not the lag or the time-varying disturbance.
    pub fn with_effects(
        model: &YawModel,
        fins: &FinData,
        point: OperatingPoint,
        points_per_period: usize,
        servo_tau: Option<f64>,
        disturbance: &Disturbance,
        seed: u64,
    ) -> Result<Self> {
        if let Some(tau) = servo_tau {
            check_positive("servo_tau_s", tau)?;
        }
        disturbance.validate("disturbance")?;
        let mut plant = Self::new(model, fins, point, points_per_period)?;
        let OperatingPoint { freq, n_s, .. } = point;
        if servo_tau.is_none() && disturbance.is_off() {
            return Ok(plant);
        }
        let driving = disturbance.with_current(&plant.pair);
        if !disturbance.is_off() {
            plant = Self::build(
                model,
                fins,
                freq,
                n_s,
                points_per_period,
                plant.pair.clone(),
                driving.clone(),
            )?;
        }
        let h = 1.0 / (freq * points_per_period as f64);
        let step = EffectStep::new(
            model,
            &driving,
            freq,
            h,
            &plant.phases,
            servo_tau,
            &disturbance.components(seed),
        )?;
        plant.effects = Some(Box::new(Effects {
            step,
            current: (disturbance.current_y, disturbance.current_n),
            lag: servo_tau.is_some(),
            disturbed: !disturbance.is_off(),
        }));
        Ok(plant)
    }

    /// True when the plant has a servo lag or a time-varying disturbance, so that its
    /// sample intervals differ from the [`HybridPlant::interval_maps`].
    pub fn has_dynamic_effects(&self) -> bool {
        self.effects
            .as_ref()
            .is_some_and(|e| e.lag || !e.step.sinusoids.is_empty())
    }

    /// Propagates one sample interval k from the state `x` and the actual fin bias `beta`
    /// at t = kT* under the command `command`, calling `visit(j, x, β, (Y_d, N_d))` at the
    /// output points j = 0, …, n_s·points_per_period − 1; leaves `x` and `beta` at
    /// (k+1)T*. `osc` is scratch for the oscillator states.
    pub(crate) fn advance_interval(
        &self,
        k: usize,
        x: &mut Vector3<f64>,
        beta: &mut f64,
        command: f64,
        osc: &mut Vec<Vector2<f64>>,
        mut visit: impl FnMut(usize, &Vector3<f64>, f64, (f64, f64)),
    ) {
        let per_sample = self.n_s as usize * self.points_per_period;
        let fx = self.effects.as_deref();
        match fx {
            Some(fx) => fx.step.oscillators(k as f64 * self.period(), osc),
            None => osc.clear(),
        }
        for j in 0..per_sample {
            let phase = j % self.points_per_period;
            let dist = match fx {
                Some(fx) => {
                    let (y, n) = fx.step.value(osc);
                    (y + fx.current.0, n + fx.current.1)
                }
                None => (0.0, 0.0),
            };
            visit(j, x, *beta, dist);
            let (dc, db) = &self.drive[phase];
            let mut next = self.step.E * *x + dc + db * command;
            *beta = match fx {
                Some(fx) => fx.step.advance(phase, *beta, command, osc, &mut next),
                None => command,
            };
            *x = next;
        }
    }

    /// Affine maps from a sample instant to every output point of its interval:
    /// x(kT* + j h) = M_j x\[k\] + c_j + b_j β_k for j = 0, …, n_s·points_per_period − 1.
    /// T* is a whole number of fin periods, so the maps are the same for every k.
    pub fn interval_maps(&self) -> Vec<IntervalMap> {
        let per_sample = self.n_s as usize * self.points_per_period;
        let mut maps = self.maps_through(per_sample);
        maps.pop();
        maps
    }

    /// The map over a whole sample interval, x\[k+1\] = M x\[k\] + c + b β_k, by the same
    /// intersample steps as the simulation (A_d, d and B_d of the discrete model, to rounding).
    pub fn sample_map(&self) -> IntervalMap {
        let per_sample = self.n_s as usize * self.points_per_period;
        self.maps_through(per_sample)[per_sample]
    }

    /// The maps to output points j = 0, …, `last` of an interval.
    fn maps_through(&self, last: usize) -> Vec<IntervalMap> {
        let mut maps = Vec::with_capacity(last + 1);
        let mut map = IntervalMap {
            state: Matrix3::identity(),
            drift: Vector3::zeros(),
            bias: Vector3::zeros(),
        };
        for j in 0..=last {
            maps.push(map);
            let (dc, db) = &self.drive[j % self.points_per_period];
            map = IntervalMap {
                state: self.step.E * map.state,
                drift: self.step.E * map.drift + dc,
                bias: self.step.E * map.bias + db,
            };
        }
        maps
    }

    /// Output points per fin period.
    pub fn points_per_period(&self) -> usize {
        self.points_per_period
    }

    /// Sample period T* \[s\].
    pub fn period(&self) -> f64 {
        self.n_s as f64 / self.freq
    }

    /// Simulates from x(0) = 0 for at least `duration` seconds.
    pub fn simulate(&self, controller: &mut dyn Controller, duration: f64) -> Result<TimeResponse> {
        self.simulate_from(controller, duration, Vector3::zeros())
    }

    /// Simulates from `x0` for at least `duration` seconds.
    pub(crate) fn simulate_from(
        &self,
        controller: &mut dyn Controller,
        duration: f64,
        x0: Vector3<f64>,
    ) -> Result<TimeResponse> {
        let mut rec = output::Recorder::default();
        let (_, samples) = self.simulate_into(controller, duration, x0, &mut rec)?;
        Ok(rec.into_response(samples))
    }

    /// The output layout of a run of at least `duration` seconds under `controller`.
    fn layout(&self, controller: &dyn Controller, duration: f64) -> (Layout, usize, f64) {
        let period = self.period();
        let samples = (duration / period - 1e-9).ceil().max(1.0) as usize;
        let per_sample = self.n_s as usize * self.points_per_period;
        let h = period / per_sample as f64;
        let points = samples * per_sample + 1;
        let fx = self.effects.as_deref();
        let layout = Layout {
            period,
            setpoint: controller.setpoint(),
            points,
            t_end: (points - 1) as f64 * h,
            tracking: controller.modified_output().is_some(),
            lag: fx.is_some_and(|e| e.lag),
            disturbed: fx.is_some_and(|e| e.disturbed),
        };
        (layout, samples, h)
    }

    /// Simulates from `x0` for at least `duration` seconds, handing each output point to
    /// `sink` as it is computed (nothing but the samples is held); returns the layout and
    /// the samples.
    pub fn simulate_into<S: PointSink + ?Sized>(
        &self,
        controller: &mut dyn Controller,
        duration: f64,
        x0: Vector3<f64>,
        sink: &mut S,
    ) -> Result<(Layout, Samples)> {
        check_positive("duration", duration)?;
        let (layout, samples, h) = self.layout(controller, duration);
        sink.start(&layout);
        if let Some(fx) = self.effects.as_deref() {
            let s = self.simulate_effects(controller, samples, h, x0, fx, sink)?;
            return Ok((layout, s));
        }
        let ppp = self.points_per_period;
        let per_sample = self.n_s as usize * ppp;
        let c_a = controller.modified_output();
        let mut s = Samples::new(c_a.is_some());
        let mut x = x0;
        let mut beta = 0.0;
        let mut y_r = 0.0;
        for i in 0..layout.points {
            let t = i as f64 * h;
            if i % per_sample == 0 {
                (beta, y_r) = s.take(controller, i / per_sample, t, &x, c_a)?;
            }
            let phase = i % ppp;
            let (f_y, m_z) = self.pair.inputs(&self.phases[phase], beta);
            let point = Point {
                t,
                x,
                beta,
                f_y,
                m_z,
                beta_command: None,
                disturbance: None,
                y_a: c_a.map(|c| (c * x)[0]),
                y_r: c_a.map(|_| y_r),
            };
            sink.point(&point, &s);
            if i + 1 < layout.points {
                let (dc, db) = &self.drive[phase];
                x = self.step.E * x + dc + db * beta;
            }
        }
        Ok((layout, s))
    }

    /// [`HybridPlant::simulate_into`] with the plant effects, interval by interval.
    fn simulate_effects<S: PointSink + ?Sized>(
        &self,
        controller: &mut dyn Controller,
        samples: usize,
        h: f64,
        x0: Vector3<f64>,
        fx: &Effects,
        sink: &mut S,
    ) -> Result<Samples> {
        let period = self.period();
        let ppp = self.points_per_period;
        let per_sample = self.n_s as usize * ppp;
        let c_a = controller.modified_output();
        let mut s = Samples::new(c_a.is_some());
        let mut x = x0;
        let mut beta = 0.0;
        let mut osc = Vec::new();
        let point = |i: usize,
                     x: &Vector3<f64>,
                     beta: f64,
                     command: f64,
                     y_r: f64,
                     (y_d, n_d): (f64, f64)| {
            let (f_y, m_z) = self.pair.inputs(&self.phases[i % ppp], beta);
            Point {
                t: i as f64 * h,
                x: *x,
                beta,
                f_y,
                m_z,
                beta_command: fx.lag.then_some(command),
                disturbance: fx.disturbed.then_some((y_d, n_d)),
                y_a: c_a.map(|c| (c * x)[0]),
                y_r: c_a.map(|_| y_r),
            }
        };
        for k in 0..=samples {
            let (command, y_r) = s.take(controller, k, k as f64 * period, &x, c_a)?;
            if k == samples {
                // The final output point, as in the plain simulation: the command chosen
                // there, and the lagged bias arriving there.
                let mut last = Vec::new();
                fx.step.oscillators(k as f64 * period, &mut last);
                let (y, n) = fx.step.value(&last);
                let shown = if fx.lag { beta } else { command };
                let p = point(
                    k * per_sample,
                    &x,
                    shown,
                    command,
                    y_r,
                    (y + fx.current.0, n + fx.current.1),
                );
                sink.point(&p, &s);
                break;
            }
            let base = k * per_sample;
            let (mut xs, mut bs) = (x, beta);
            self.advance_interval(k, &mut xs, &mut bs, command, &mut osc, |j, x, b, d| {
                sink.point(&point(base + j, x, b, command, y_r, d), &s)
            });
            (x, beta) = (xs, bs);
        }
        Ok(s)
    }
}
