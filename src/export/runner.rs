//! The exported controller in Rust: the arithmetic of `bauv_controller.c`, operation for
//! operation (the same order of the sums, the same interpolation), so that the C in double
//! precision and this agree to rounding and the verification of a schedule runs the
//! controller a vehicle gets, not a reconstruction of it.

use nalgebra::Vector3;

use super::ControllerData;
use crate::control::kalman::{EstimatorForm, Measurement};

/// The arithmetic type of a [`Runner`]: `f64` (the C's double build) or `f32` (its
/// `-DBAUV_REAL=float` build). IEEE single and double operations with no extended precision
/// and no contraction, as the C compiles on x86-64 and AArch64 with `-std=c99`.
pub trait Real:
    Copy
    + PartialEq
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
{
    /// The nearest value of this type (C's conversion from double).
    fn of(x: f64) -> Self;
    /// As a double.
    fn f64(self) -> f64;
}

impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn f64(self) -> f64 {
        f64::from(self)
    }
}

/// The exported controller's state and its numbers, in arithmetic `T`.
#[derive(Debug, Clone)]
pub struct Runner<'a, T: Real = f64> {
    data: &'a ControllerData,
    x_i: T,
    x_hat: [T; 3],
    y_r: [T; 3],
    /// Fin frequency the [`crate::sim::Controller`] impl runs at.
    freq: f64,
    /// ψ_ref the [`crate::sim::Controller`] impl passes at sample k.
    reference: Option<Vec<f64>>,
    setpoint: f64,
}

impl<'a, T: Real> Runner<'a, T> {
    /// `bauv_controller_init`: integrator, estimate and reference history at zero.
    pub fn new(data: &'a ControllerData) -> Self {
        let zero = T::of(0.0);
        Runner {
            data,
            x_i: zero,
            x_hat: [zero; 3],
            y_r: [zero; 3],
            freq: data.design_freq_hz,
            reference: None,
            setpoint: 0.0,
        }
    }

    /// As a [`crate::sim::Controller`] on the true state: run at `freq`, measuring the
    /// outputs of the controller's measurement exactly, to the set point `setpoint` \[rad\]
    /// (the optimal law) or with ψ_ref\[k\] = `reference[k]` (the inverse law: y_r\[k + r\]).
    pub fn on_plant(mut self, freq: f64, setpoint: f64, reference: Option<Vec<f64>>) -> Self {
        self.freq = freq;
        self.setpoint = setpoint;
        self.reference = reference;
        self
    }

    /// `bauv_controller_step`: one sample at the design frequency.
    pub fn step(&mut self, y: &[f64], psi_ref: f64) -> f64 {
        self.step_at(self.data.design_freq_hz, y, psi_ref)
    }

    /// `bauv_controller_step_at`: one sample at fin frequency `freq` \[Hz\], every number
    /// interpolated in `T` between the nodes as the C's `bauv_at` does.
    pub fn step_at(&mut self, freq: f64, y: &[f64], psi_ref: f64) -> f64 {
        let d = self.data;
        let (i, w) = d.interval(freq);
        let w = T::of(w);
        let zero = T::of(0.0);
        // The number of node i (and i + 1) that `get` picks, interpolated.
        let at = |get: &dyn Fn(&super::Node) -> f64| -> T {
            let a = T::of(get(&d.nodes[i]));
            if w == zero {
                return a;
            }
            a + w * (T::of(get(&d.nodes[i + 1])) - a)
        };
        let m = d.measurement;
        let p = m.outputs();
        let estimator = d.estimator_form.is_some();
        let current = d.estimator_form == Some(EstimatorForm::Current);
        let gain = |r: usize, j: usize| at(&|n| n.estimator.as_ref().map_or(0.0, |e| e.gain[r][j]));
        let mut innov = [zero; 2];
        let mut x = [zero; 3];
        let psi;
        if estimator {
            innov[0] = T::of(y[0]) - self.x_hat[2];
            if p > 1 {
                innov[1] = T::of(y[1]) - self.x_hat[1];
            }
            psi = T::of(y[0]);
            if current {
                for (r, xr) in x.iter_mut().enumerate() {
                    let mut s = zero;
                    for (j, v) in innov.iter().enumerate().take(p) {
                        s += gain(r, j) * *v;
                    }
                    *xr = self.x_hat[r] + s;
                }
            } else {
                x = self.x_hat;
            }
        } else {
            x = [T::of(y[0]), T::of(y[1]), T::of(y[2])];
            psi = x[2];
        }
        let reference = T::of(psi_ref);
        let beta = if d.law == "inverse" {
            let r = d.preview;
            let inv =
                |f: &dyn Fn(&super::InverseNode) -> f64| at(&|n| n.inverse.as_ref().map_or(0.0, f));
            let pred = |m: usize| {
                inv(&|v| v.rows[m][0]) * x[0]
                    + inv(&|v| v.rows[m][1]) * x[1]
                    + inv(&|v| v.rows[m][2]) * x[2]
                    + inv(&|v| v.drift[m])
            };
            let mut yr = [zero; 4];
            yr[..r].copy_from_slice(&self.y_r[..r]);
            yr[r] = reference;
            let mut sum = zero;
            for (j, yj) in yr.iter().enumerate().take(r) {
                sum += inv(&|v| v.p[j]) * (pred(j) - *yj);
            }
            let v = reference - sum;
            let beta = (v - pred(r)) / inv(&|v| v.markov);
            self.y_r[..r].copy_from_slice(&yr[1..=r]);
            beta
        } else {
            let k = |j: usize| at(&|n| n.gain[j]);
            let beta = -(k(0) * x[0] + k(1) * x[1] + k(2) * x[2] + k(3) * self.x_i);
            self.x_i += reference - psi;
            beta
        };
        if estimator {
            let e = |f: &dyn Fn(&super::EstimatorNode) -> f64| {
                at(&|n| n.estimator.as_ref().map_or(0.0, f))
            };
            let mut next = [zero; 3];
            for (r, nr) in next.iter_mut().enumerate() {
                let mut s =
                    e(&|v| v.a[r][0]) * x[0] + e(&|v| v.a[r][1]) * x[1] + e(&|v| v.a[r][2]) * x[2];
                s += e(&|v| v.b[r]) * beta;
                s += e(&|v| v.d[r]);
                if !current {
                    let mut g = zero;
                    for (j, v) in innov.iter().enumerate().take(p) {
                        g += gain(r, j) * *v;
                    }
                    s += g;
                }
                *nr = s;
            }
            self.x_hat = next;
        }
        beta.f64()
    }

    /// The integral state x_I.
    pub fn integral(&self) -> f64 {
        self.x_i.f64()
    }

    /// The estimator's prediction x̂\[k+1|k\] after the last sample.
    pub fn prediction(&self) -> [f64; 3] {
        self.x_hat.map(Real::f64)
    }
}

/// The measured outputs of `m` from the state, in the order of y.
pub(crate) fn outputs_of(m: Measurement, x: &Vector3<f64>) -> Vec<f64> {
    match m {
        Measurement::Full => vec![x[0], x[1], x[2]],
        Measurement::Psi => vec![x[2]],
        Measurement::PsiR => vec![x[2], x[1]],
    }
}

impl<T: Real> crate::sim::Controller for Runner<'_, T> {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let y = outputs_of(self.data.measurement, x);
        let psi_ref = match &self.reference {
            Some(r) => r.get(k).or(r.last()).copied().unwrap_or(0.0),
            None => self.setpoint,
        };
        self.step_at(self.freq, &y, psi_ref)
    }

    fn setpoint(&self) -> Option<f64> {
        self.reference.is_none().then_some(self.setpoint)
    }
}
