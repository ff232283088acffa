//! Fin forcing from the CFD Fourier parametrization (paper Eqs. 4–9).
//!
//! Per fin, with the bias angle β in radians and ω = 2πf:
//!
//! ```text
//! f_y(t) = φ(t)ᵀ (f_c + β f_b),   m_y(t) = φ(t)ᵀ (m_c + β m_b)
//! φ(t) = [1, sin ωt, cos ωt, sin 2ωt, cos 2ωt, …, sin Nωt, cos Nωt]
//! ```
//!
//! The fin pair, symmetric about the hull at distance d_cg (positive forward) from the centre
//! of gravity, gives F_y = 2 f_y and M_z = 2 (d_cg f_y + m_y).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_finite};

/// Fourier coefficient vectors of one fin's sway force and yaw moment, each of length 2N + 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct FinData {
    /// Force coefficients at zero bias, f_c \[N\].
    pub f_c: Vec<f64>,
    /// Force coefficients per radian of bias, f_b \[N/rad\].
    pub f_b: Vec<f64>,
    /// Moment coefficients at zero bias, m_c \[N·m\].
    pub m_c: Vec<f64>,
    /// Moment coefficients per radian of bias, m_b \[N·m/rad\].
    pub m_b: Vec<f64>,
}

impl Default for FinData {
    /// The paper's vectors (N = 4 harmonics).
    fn default() -> Self {
        FinData {
            f_c: vec![
                0.0, -40.0893, -43.6632, -0.3885, 0.6215, 6.2154, -10.17, -0.1554, 0.6992,
            ],
            f_b: vec![
                68.9975, 0.4451, -16.4704, 64.1009, -19.5864, -0.8903, -2.2257, 2.2257, 4.8966,
            ],
            m_c: vec![
                0.0054, 0.6037, 0.4895, 0.0, -0.0054, 0.0, -0.0925, 0.0, -0.0054,
            ],
            m_b: vec![
                -0.5297, -0.3739, -0.0935, -0.2493, 0.1246, 0.0312, -0.0312, 0.0935, 0.0,
            ],
        }
    }
}

/// Coefficients of the fin pair's inputs to the vehicle, for a fixed d_cg:
/// `[F_y, M_z]ᵀ = (P_c + β P_b) φ(t)`, with P rows `2 f` and `2 (d_cg f + m)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCoefficients {
    /// Row of F_y at zero bias: 2 f_c.
    pub force_c: Vec<f64>,
    /// Row of F_y per radian: 2 f_b.
    pub force_b: Vec<f64>,
    /// Row of M_z at zero bias: 2 (d_cg f_c + m_c).
    pub moment_c: Vec<f64>,
    /// Row of M_z per radian: 2 (d_cg f_b + m_b).
    pub moment_b: Vec<f64>,
}

impl FinData {
    /// Number of harmonics N (the vectors have length 2N + 1).
    pub fn harmonics(&self) -> usize {
        self.f_c.len() / 2
    }

    /// Length of each coefficient vector, 2N + 1.
    pub fn len(&self) -> usize {
        self.f_c.len()
    }

    /// True when the vectors are empty (never for valid data).
    pub fn is_empty(&self) -> bool {
        self.f_c.is_empty()
    }

    /// Checks the four vectors have the same odd length and finite entries.
    pub fn validate(&self) -> Result<()> {
        let n = self.f_c.len();
        if n.is_multiple_of(2) {
            return Err(Error::invalid(
                "fins.f_c",
                format!("a vector of length {n}"),
                "needs odd length 2N + 1 (constant term, then sin/cos pairs)",
            ));
        }
        for (name, v) in self.named() {
            if v.len() != n {
                return Err(Error::invalid(
                    format!("fins.{name}"),
                    format!("a vector of length {}", v.len()),
                    format!("must have the length of fins.f_c ({n})"),
                ));
            }
            // The field is named only when a value fails (this runs once per sampled plant).
            if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                check_finite(&format!("fins.{name}[{i}]"), x)?;
            }
        }
        Ok(())
    }

    fn named(&self) -> [(&'static str, &Vec<f64>); 4] {
        [
            ("f_c", &self.f_c),
            ("f_b", &self.f_b),
            ("m_c", &self.m_c),
            ("m_b", &self.m_b),
        ]
    }

    /// Sway force of one fin at time `t` \[s\], flapping at `freq` \[Hz\], bias `beta` \[rad\].
    pub fn force(&self, freq: f64, t: f64, beta: f64) -> f64 {
        let phi = basis(self.harmonics(), 2.0 * PI * freq, t);
        combine(&phi, &self.f_c, &self.f_b, beta)
    }

    /// Yaw moment of one fin at time `t` \[s\], flapping at `freq` \[Hz\], bias `beta` \[rad\].
    pub fn moment(&self, freq: f64, t: f64, beta: f64) -> f64 {
        let phi = basis(self.harmonics(), 2.0 * PI * freq, t);
        combine(&phi, &self.m_c, &self.m_b, beta)
    }

    /// The pair's input rows for fins at `d_cg` \[m\] from the centre of gravity.
    pub fn pair(&self, d_cg: f64) -> PairCoefficients {
        let two = |v: &[f64]| v.iter().map(|x| 2.0 * x).collect::<Vec<_>>();
        let moment = |f: &[f64], m: &[f64]| {
            f.iter()
                .zip(m)
                .map(|(f, m)| 2.0 * (d_cg * f + m))
                .collect::<Vec<_>>()
        };
        PairCoefficients {
            force_c: two(&self.f_c),
            force_b: two(&self.f_b),
            moment_c: moment(&self.f_c, &self.m_c),
            moment_b: moment(&self.f_b, &self.m_b),
        }
    }
}

impl PairCoefficients {
    /// Net sway force F_y \[N\] and yaw moment M_z \[N·m\] for basis values `phi` and bias `beta`.
    pub fn inputs(&self, phi: &[f64], beta: f64) -> (f64, f64) {
        (
            combine(phi, &self.force_c, &self.force_b, beta),
            combine(phi, &self.moment_c, &self.moment_b, beta),
        )
    }
}

/// φ(t) with `n` harmonics at angular frequency `omega` \[rad/s\], interleaved sin/cos.
pub fn basis(n: usize, omega: f64, t: f64) -> Vec<f64> {
    let mut phi = Vec::with_capacity(2 * n + 1);
    phi.push(1.0);
    for h in 1..=n {
        let (s, c) = (h as f64 * omega * t).sin_cos();
        phi.push(s);
        phi.push(c);
    }
    phi
}

/// φᵀ(c + β b).
fn combine(phi: &[f64], c: &[f64], b: &[f64], beta: f64) -> f64 {
    phi.iter()
        .zip(c.iter().zip(b))
        .map(|(p, (c, b))| p * (c + beta * b))
        .sum()
}
