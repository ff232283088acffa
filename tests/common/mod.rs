//! Shared fixtures: the paper's design points.
#![allow(dead_code)]

use bauv::analysis::{DesignPoint, DesignSpec};
use bauv::discretize::DiscreteModel;
use bauv::vehicle::YawModel;

/// The paper's spec at (f, d_cg, n_s), default weights.
pub fn spec(freq: f64, d_cg: f64, n_s: u32) -> DesignSpec {
    DesignSpec {
        freq,
        d_cg,
        n_s,
        ..DesignSpec::default()
    }
}

/// Analysis at (f, d_cg, n_s).
pub fn point(freq: f64, d_cg: f64, n_s: u32) -> DesignPoint {
    spec(freq, d_cg, n_s).analyze().expect("valid design point")
}

/// Discrete model at (f, d_cg, n_s).
pub fn model(freq: f64, d_cg: f64, n_s: u32) -> DiscreteModel {
    point(freq, d_cg, n_s).model
}

/// The paper's continuous model.
pub fn plant() -> YawModel {
    bauv::Vehicle::default().model().unwrap()
}

/// Real parts of the zeros, ascending (for real zeros).
pub fn real_zeros(p: &DesignPoint) -> Vec<f64> {
    assert!(
        p.transfer.zeros.iter().all(|z| z.im == 0.0),
        "zeros {:?}",
        p.transfer.zeros
    );
    let mut z: Vec<f64> = p.transfer.zeros.iter().map(|z| z.re).collect();
    z.sort_by(f64::total_cmp);
    z
}

/// The paper's 15° set point.
pub fn setpoint() -> f64 {
    15f64.to_radians()
}
