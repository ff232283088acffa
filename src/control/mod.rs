//! Controllers of the paper: optimal set-point control with integral action (Eqs. 14–20),
//! inverse trajectory control (Eqs. 21–33) and the command generator for its references.

pub mod inverse;
pub mod lqr;
pub mod reference;
