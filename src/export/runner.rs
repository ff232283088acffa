//! The exported controller in Rust: the arithmetic of `bauv_controller.c`, operation for
//! operation (the same order of the sums, the same interpolation), so that the C in double
//! precision and this agree to rounding and the verification of a schedule runs the
//! controller a vehicle gets, not a reconstruction of it.

use nalgebra::Vector3;

use super::{ControllerData, Node};
use crate::control::kalman::{EstimatorForm, Measurement};

/// The exported controller's state and its numbers.
#[derive(Debug, Clone)]
pub struct Runner<'a> {
    data: &'a ControllerData,
    x_i: f64,
    x_hat: [f64; 3],
    y_r: [f64; 3],
    /// Fin frequency the [`crate::sim::Controller`] impl runs at.
    freq: f64,
    /// ψ_ref the [`crate::sim::Controller`] impl passes at sample k.
    reference: Option<Vec<f64>>,
    setpoint: f64,
}

impl<'a> Runner<'a> {
    /// `bauv_controller_init`: integrator, estimate and reference history at zero.
    pub fn new(data: &'a ControllerData) -> Self {
        Runner {
            data,
            x_i: 0.0,
            x_hat: [0.0; 3],
            y_r: [0.0; 3],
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

    /// `bauv_controller_step_at`: one sample at fin frequency `freq` \[Hz\].
    pub fn step_at(&mut self, freq: f64, y: &[f64], psi_ref: f64) -> f64 {
        let node = self.data.at(freq);
        self.step_node(&node, y, psi_ref)
    }

    fn step_node(&mut self, n: &Node, y: &[f64], psi_ref: f64) -> f64 {
        let m = self.data.measurement;
        // Innovation y − C_m x̂⁻: C_m picks ψ (and r).
        let mut innov = [0.0; 2];
        let mut x = [0.0; 3];
        match (&n.estimator, m) {
            (None, _) => x = [y[0], y[1], y[2]],
            (Some(e), _) => {
                innov[0] = y[0] - self.x_hat[2];
                if m == Measurement::PsiR {
                    innov[1] = y[1] - self.x_hat[1];
                }
                let p = m.outputs();
                match self.data.estimator_form {
                    Some(EstimatorForm::Current) => {
                        for (i, xi) in x.iter_mut().enumerate() {
                            let mut s = 0.0;
                            for (j, v) in innov.iter().enumerate().take(p) {
                                s += e.gain[i][j] * v;
                            }
                            *xi = self.x_hat[i] + s;
                        }
                    }
                    _ => x = self.x_hat,
                }
            }
        }
        let psi = if n.estimator.is_none() { y[2] } else { y[0] };
        let beta = match &n.inverse {
            None => {
                let k = &n.gain;
                let beta = -(k[0] * x[0] + k[1] * x[1] + k[2] * x[2] + k[3] * self.x_i);
                self.x_i += psi_ref - psi;
                beta
            }
            Some(inv) => {
                let r = inv.p.len();
                let hist = self.y_r;
                let yr = |i: usize| if i < r { hist[i] } else { psi_ref };
                let pred = |i: usize| {
                    let c = &inv.rows[i];
                    c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + inv.drift[i]
                };
                let mut sum = 0.0;
                for i in 0..r {
                    sum += inv.p[i] * (pred(i) - yr(i));
                }
                let v = psi_ref - sum;
                let beta = (v - pred(r)) / inv.markov;
                for i in 0..r {
                    self.y_r[i] = yr(i + 1);
                }
                beta
            }
        };
        if let Some(e) = &n.estimator {
            let p = m.outputs();
            let current = self.data.estimator_form == Some(EstimatorForm::Current);
            // The corrected estimate (current) or the prior (predictor), then the prediction.
            let base = if current { x } else { self.x_hat };
            let mut next = [0.0; 3];
            for (i, ni) in next.iter_mut().enumerate() {
                let mut s = e.a[i][0] * base[0] + e.a[i][1] * base[1] + e.a[i][2] * base[2];
                s += e.b[i] * beta;
                s += e.d[i];
                if !current {
                    let mut c = 0.0;
                    for (j, v) in innov.iter().enumerate().take(p) {
                        c += e.gain[i][j] * v;
                    }
                    s += c;
                }
                *ni = s;
            }
            self.x_hat = next;
        }
        beta
    }

    /// The integral state x_I.
    pub fn integral(&self) -> f64 {
        self.x_i
    }

    /// The estimator's prediction x̂\[k+1|k\] after the last sample.
    pub fn prediction(&self) -> [f64; 3] {
        self.x_hat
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

impl crate::sim::Controller for Runner<'_> {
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
