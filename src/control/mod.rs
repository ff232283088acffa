//! Controllers of the paper: optimal set-point control with integral action (Eqs. 14–20),
//! inverse trajectory control (Eqs. 21–33) and the command generator for its references;
//! and output feedback for a vehicle that measures heading (and yaw rate) only: the Kalman
//! filter ([`kalman`]) and LQG with integral action and loop transfer recovery ([`lqg`]).

pub mod inverse;
pub mod kalman;
pub mod lqg;
pub mod lqr;
pub mod reference;
