//! Command generator for sinusoidal heading references (paper Sec. 6.2):
//!
//! ```text
//! (E³ + p_c2 E² + p_c1 E + p_c0) y_r[k] = (1 + p_c0 + p_c1 + p_c2) d* sin(ω_r k T*)
//! ```
//!
//! with E the advance operator and zero initial state. With p_ci = 0 (the paper's choice,
//! poles at z = 0), y_r\[k\] = d* sin(ω_r (k − 3) T*) from k = 3.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_finite};

/// Parameters of the command generator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct CommandGenerator {
    /// Amplitude d* \[rad\].
    pub amplitude: f64,
    /// Reference frequency ω_r \[rad/s\].
    pub omega_r: f64,
    /// Generator coefficients \[p_c2, p_c1, p_c0\].
    pub p_c: [f64; 3],
}

impl Default for CommandGenerator {
    /// d* = 15°, ω_r = 0.2 rad/s, p_ci = 0.
    fn default() -> Self {
        CommandGenerator {
            amplitude: 15f64.to_radians(),
            omega_r: 0.2,
            p_c: [0.0; 3],
        }
    }
}

impl CommandGenerator {
    /// Checks finite values and a stable generator (roots inside the unit disk).
    pub fn validate(&self) -> Result<()> {
        check_finite("reference.amplitude", self.amplitude)?;
        crate::sizing::heading_deg("reference.amplitude_deg", self.amplitude.to_degrees())?;
        check_finite("reference.omega_r", self.omega_r)?;
        for (i, &p) in self.p_c.iter().enumerate() {
            check_finite(&format!("reference.p_c[{i}]"), p)?;
        }
        let poly = [1.0, self.p_c[0], self.p_c[1], self.p_c[2]];
        if let Some(r) = crate::poly::roots(&poly).iter().find(|z| z.norm() >= 1.0) {
            return Err(Error::invalid(
                "reference.p_c",
                format!("{:?}", self.p_c),
                format!("the generator has a root of modulus {:.6} ≥ 1", r.norm()),
            ));
        }
        Ok(())
    }

    /// y_r\[0\], …, y_r\[len − 1\] for sample period `period` \[s\].
    pub fn sequence(&self, len: usize, period: f64) -> Vec<f64> {
        let [p2, p1, p0] = self.p_c;
        let gain = (1.0 + p0 + p1 + p2) * self.amplitude;
        let mut y = vec![0.0; len];
        for k in 3..len {
            let j = k - 3;
            y[k] = -p2 * y[k - 1] - p1 * y[k - 2] - p0 * y[k - 3]
                + gain * (self.omega_r * j as f64 * period).sin();
        }
        y
    }
}
