//! Controllers of the paper: optimal set-point control with integral action (Eqs. 14–20),
//! inverse trajectory control (Eqs. 21–33) and the command generator for its references;
//! and output feedback for a vehicle that measures heading (and yaw rate) only: the Kalman
//! filter ([`kalman`]) and LQG with integral action and loop transfer recovery ([`lqg`]).

pub mod inverse;
pub mod kalman;
pub mod lqg;
pub mod lqr;
pub mod reference;

use nalgebra::{RowVector3, Vector3};

/// A sampled controller: picks β_k from the state at sample k (the simulation, [`crate::sim`],
/// runs it on the plant; `sim::Controller` is this trait).
pub trait Controller {
    /// Bias angle β_k \[rad\] from x\[k\]; called once per sample, in order.
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64;
    /// The modified output row C_a of a tracking controller.
    fn modified_output(&self) -> Option<RowVector3<f64>> {
        None
    }
    /// The reference y_r\[k\] of a tracking controller \[rad\].
    fn reference(&self, _k: usize) -> Option<f64> {
        None
    }
    /// The heading set point of a regulator \[rad\].
    fn setpoint(&self) -> Option<f64> {
        None
    }
    /// The state estimate the last [`Controller::bias`] acted on (output-feedback laws).
    fn estimate(&self) -> Option<Vector3<f64>> {
        None
    }
}
