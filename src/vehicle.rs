//! The vehicle in the yaw plane (paper Eqs. 1–3).
//!
//! State x = (v, r, ψ): lateral velocity \[m/s\], yaw rate \[rad/s\], heading \[rad\], at a constant
//! forward speed U:
//!
//! ```text
//! M ẋ = A0 x + [F_y, M_z, 0]ᵀ,   A = M⁻¹A0,   B0 = first two columns of M⁻¹,   y = ψ = C x
//! ```
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Matrix3x2, RowVector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_finite, check_positive};

/// Output row C = \[0 0 1\]: the heading.
pub const C: RowVector3<f64> = RowVector3::new(0.0, 0.0, 1.0);

/// Rigid-body and hydrodynamic parameters (SI, dimensional, at forward speed `u`).
///
/// The default is the paper's vehicle at U = 0.7 m/s, with the coefficient assignment that
/// reproduces the paper's 6 Hz zeros (MODEL.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Vehicle {
    /// Forward speed U \[m/s\].
    pub u: f64,
    /// Length l \[m\] (reported only; the yaw-plane model does not use it).
    pub length: f64,
    /// Mass m \[kg\].
    pub mass: f64,
    /// Yaw moment of inertia I_z \[kg·m²\].
    pub iz: f64,
    /// Longitudinal position of the centre of gravity x_G \[m\].
    pub xg: f64,
    /// Lateral position of the centre of gravity y_G \[m\] (zero in the yaw-plane model).
    pub yg: f64,
    /// Added mass Y_v̇ \[kg\].
    pub y_vdot: f64,
    /// Added mass Y_ṙ \[kg·m\].
    pub y_rdot: f64,
    /// Sway damping Y_v \[kg/m\] (multiplied by U in A0).
    pub y_v: f64,
    /// Sway coupling Y_r \[kg\] (multiplied by U in A0).
    pub y_r: f64,
    /// Added inertia N_v̇ \[kg·m\].
    pub n_vdot: f64,
    /// Added inertia N_ṙ \[kg·m²\].
    pub n_rdot: f64,
    /// Yaw coupling N_v \[kg\] (multiplied by U in A0).
    pub n_v: f64,
    /// Yaw damping N_r \[kg·m\] (multiplied by U in A0).
    pub n_r: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            u: 0.7,
            length: 1.391,
            mass: 18.826,
            iz: 1.77,
            xg: -0.012,
            yg: 0.0,
            y_vdot: -5.6198,
            y_rdot: -0.3781,
            y_v: -12.0868,
            y_r: 1.1694,
            n_vdot: -0.8967,
            n_rdot: -0.3781,
            n_v: -4.9587,
            n_r: -1.0186,
        }
    }
}

/// The continuous-time yaw-plane model ẋ = A x + B0 \[F_y, M_z\]ᵀ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct YawModel {
    /// State matrix A = M⁻¹A0.
    pub A: Matrix3<f64>,
    /// Input matrix B0 (columns: net sway force F_y, net yaw moment M_z).
    pub B0: Matrix3x2<f64>,
}

impl Vehicle {
    /// Checks every field is finite and the mass and inertia after added mass are positive.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("u", self.u),
            ("length", self.length),
            ("mass", self.mass),
            ("iz", self.iz),
            ("xg", self.xg),
            ("yg", self.yg),
            ("y_vdot", self.y_vdot),
            ("y_rdot", self.y_rdot),
            ("y_v", self.y_v),
            ("y_r", self.y_r),
            ("n_vdot", self.n_vdot),
            ("n_rdot", self.n_rdot),
            ("n_v", self.n_v),
            ("n_r", self.n_r),
        ];
        // The field is named only when a value fails (this runs once per sampled plant).
        if let Some((name, value)) = fields.into_iter().find(|(_, v)| !v.is_finite()) {
            check_finite(&format!("vehicle.{name}"), value)?;
        }
        check_positive("vehicle.mass", self.mass)?;
        check_positive("vehicle.iz", self.iz)?;
        // The linearization is about forward motion at u > 0; the length scales the
        // dimensionless CFD coefficients.
        check_positive("vehicle.u", self.u)?;
        check_positive("vehicle.length", self.length)?;
        let m11 = self.mass - self.y_vdot;
        if m11 <= 0.0 {
            return Err(Error::invalid(
                "vehicle.y_vdot",
                self.y_vdot,
                format!("mass after added mass m − Y_v̇ = {m11} must be positive"),
            ));
        }
        let m22 = self.iz - self.n_rdot;
        if m22 <= 0.0 {
            return Err(Error::invalid(
                "vehicle.n_rdot",
                self.n_rdot,
                format!("inertia after added inertia I_z − N_ṙ = {m22} must be positive"),
            ));
        }
        let det =
            m11 * m22 - (self.mass * self.xg - self.y_rdot) * (self.mass * self.xg - self.n_vdot);
        if det.abs() <= 1e-12 * (m11 * m22).abs() {
            return Err(Error::invalid(
                "vehicle",
                det,
                "the mass matrix M is singular (det M ≈ 0)",
            ));
        }
        Ok(())
    }

    /// The mass matrix M of Eq. (1).
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        let m = self.mass;
        Matrix3::new(
            m - self.y_vdot,
            m * self.xg - self.y_rdot,
            0.0,
            m * self.xg - self.n_vdot,
            self.iz - self.n_rdot,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }

    /// The matrix A0 of Eq. (1).
    pub fn a0(&self) -> Matrix3<f64> {
        let (m, u) = (self.mass, self.u);
        Matrix3::new(
            self.y_v * u,
            self.y_r * u - m * u,
            0.0,
            self.n_v * u,
            self.n_r * u - m * self.xg * u,
            0.0,
            0.0,
            1.0,
            0.0,
        )
    }

    /// A and B0 of Eqs. (2)–(3), after validation.
    pub fn model(&self) -> Result<YawModel> {
        self.validate()?;
        let m_inv = self
            .mass_matrix()
            .try_inverse()
            .ok_or_else(|| Error::invalid("vehicle", "M", "the mass matrix M is singular"))?;
        Ok(YawModel {
            A: m_inv * self.a0(),
            B0: m_inv.fixed_columns::<2>(0).into_owned(),
        })
    }
}
