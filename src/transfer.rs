//! Pulse transfer function of the design model (paper Eq. 21).
//!
//! ```text
//! G(z) = C (zI − A_d)⁻¹ B_d = n(z) / A(z),   A(z) = det(zI − A_d) = z³ + a₂z² + a₁z + a₀
//! ```
//!
//! The numerator follows from the Leverrier (Faddeev) expansion of the adjugate,
//! adj(zI − A) = N₀z² + N₁z + N₂ with N₀ = I, N₁ = A + a₂I, N₂ = A² + a₂A + a₁I, so
//! n(z) = (C N₀ B) z² + (C N₁ B) z + C N₂ B. Its leading coefficients may vanish (relative
//! degree above one); zeros are the roots of what remains.
#![allow(non_snake_case)]

use nalgebra::{Complex, Matrix3, RowVector3, Vector3};
use serde::{Deserialize, Serialize};

use crate::discretize::DiscreteModel;
use crate::poly;
use crate::vehicle::C;

/// Distance from the unit circle below which a zero counts as on it.
pub const UNIT_CIRCLE_TOL: f64 = 1e-9;

/// Where a zero lies, for the minimum-phase verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ZeroLocation {
    /// Strictly inside the unit disk.
    Inside,
    /// Within [`UNIT_CIRCLE_TOL`] of the unit circle.
    OnCircle,
    /// Outside the unit disk (nonminimum phase).
    Outside,
    /// So close to the unit circle that the zero's error bound straddles the boundary of the
    /// [`UNIT_CIRCLE_TOL`] band: the side cannot be decided in double precision.
    Undecided,
}

/// The kind of a zero on the real line or off it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ZeroKind {
    /// Real and negative (an oscillating, sign-alternating mode).
    NegativeReal,
    /// Real and non-negative (wrong-way response when outside the disk).
    PositiveReal,
    /// One of a complex-conjugate pair.
    ComplexPair,
}

impl ZeroLocation {
    /// A phrase for people.
    pub fn describe(self) -> &'static str {
        match self {
            ZeroLocation::Inside => "inside the unit disk",
            ZeroLocation::OnCircle => "on the unit circle",
            ZeroLocation::Outside => "outside the unit disk",
            ZeroLocation::Undecided => "undecided: within its error bound of the unit circle",
        }
    }

    /// Location of `z` relative to the unit circle, taking `z` as exact.
    pub fn of(z: Complex<f64>) -> Self {
        Self::with_bound(z, 0.0)
    }

    /// Location of a zero known to within `bound` (absolute): decided only when every point
    /// within the bound falls on the same side of the [`UNIT_CIRCLE_TOL`] band, or inside it.
    pub(crate) fn with_bound(z: Complex<f64>, bound: f64) -> Self {
        let d = z.norm() - 1.0;
        let bound = if bound.is_nan() { f64::INFINITY } else { bound };
        if d.abs() + bound <= UNIT_CIRCLE_TOL {
            ZeroLocation::OnCircle
        } else if d + bound < -UNIT_CIRCLE_TOL {
            ZeroLocation::Inside
        } else if d - bound > UNIT_CIRCLE_TOL {
            ZeroLocation::Outside
        } else if bound <= UNIT_CIRCLE_TOL && d.abs() <= UNIT_CIRCLE_TOL {
            ZeroLocation::OnCircle
        } else {
            ZeroLocation::Undecided
        }
    }
}

impl ZeroKind {
    /// A phrase for people.
    pub fn describe(self) -> &'static str {
        match self {
            ZeroKind::NegativeReal => "negative real",
            ZeroKind::PositiveReal => "positive real",
            ZeroKind::ComplexPair => "complex pair",
        }
    }

    /// Kind of `z`.
    pub fn of(z: Complex<f64>) -> Self {
        if z.im.abs() > 1e-12 * z.norm().max(1e-300) {
            ZeroKind::ComplexPair
        } else if z.re < 0.0 {
            ZeroKind::NegativeReal
        } else {
            ZeroKind::PositiveReal
        }
    }
}

/// Numerator, denominator, zeros and poles of G(z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PulseTransfer {
    /// Numerator coefficients, descending powers of z, leading vanishing terms removed.
    pub numerator: Vec<f64>,
    /// Monic denominator \[1, a₂, a₁, a₀\].
    pub denominator: [f64; 4],
    /// Roots of the numerator, largest modulus first.
    pub zeros: Vec<Complex<f64>>,
    /// First-order error bound of each zero (absolute), from the rounding of A_d, B_d and of
    /// the Leverrier coefficients; see [`zero_error_bound`].
    pub zero_bounds: Vec<f64>,
    /// Eigenvalues of A_d, largest modulus first.
    pub poles: Vec<Complex<f64>>,
}

/// Characteristic polynomial \[1, a₂, a₁, a₀\] of a 3×3 matrix.
pub fn characteristic(A: &Matrix3<f64>) -> [f64; 4] {
    let minors = A[(0, 0)] * A[(1, 1)] - A[(0, 1)] * A[(1, 0)] + A[(0, 0)] * A[(2, 2)]
        - A[(0, 2)] * A[(2, 0)]
        + A[(1, 1)] * A[(2, 2)]
        - A[(1, 2)] * A[(2, 1)];
    [1.0, -A.trace(), minors, -A.determinant()]
}

/// The Leverrier vectors \[N₀B, N₁B, N₂B\]: the numerator of c (zI − A)⁻¹ B is c times them.
pub fn leverrier_columns(A: &Matrix3<f64>, B: &Vector3<f64>, den: &[f64; 4]) -> Matrix3<f64> {
    let ab = A * B;
    let n1 = ab + B * den[1];
    let n2 = A * ab + ab * den[1] + B * den[2];
    Matrix3::from_columns(&[*B, n1, n2])
}

/// Numerator coefficients \[c N₀B, c N₁B, c N₂B\] of c (zI − A)⁻¹ B (untrimmed).
pub(crate) fn numerator_of(c: &RowVector3<f64>, A: &Matrix3<f64>, B: &Vector3<f64>) -> [f64; 3] {
    let cols = leverrier_columns(A, B, &characteristic(A));
    let n = c * cols;
    [n[0], n[1], n[2]]
}

/// The eigenvalues of A_d (poles in the z-plane, dimensionless), largest modulus first, when
/// its third column is exactly e₃: the heading integrates the yaw rate and feeds back into
/// nothing, so A_d = [[A₂, 0], [c, 1]] and the poles are 1 and the eigenvalues of the 2×2
/// block A₂ (a quadratic, solved without cancellation). `None` for any other structure (or a
/// non-finite A₂), where [`crate::eig::eigenvalues_of`] applies.
pub fn integrator_poles(A: &Matrix3<f64>) -> Option<Vec<Complex<f64>>> {
    if A[(0, 2)] != 0.0 || A[(1, 2)] != 0.0 || A[(2, 2)] != 1.0 {
        return None;
    }
    let (a, b, c, d) = (A[(0, 0)], A[(0, 1)], A[(1, 0)], A[(1, 1)]);
    if ![a, b, c, d].iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut out = Vec::with_capacity(3);
    out.push(Complex::new(1.0, 0.0));
    out.extend(eig2(a, b, c, d));
    out.sort_by(|x, y| y.norm_sqr().total_cmp(&x.norm_sqr()));
    Some(out)
}

/// The eigenvalues of [[a, b], [c, d]], from the quadratic solved without cancellation.
fn eig2(a: f64, b: f64, c: f64, d: f64) -> [Complex<f64>; 2] {
    let m = 0.5 * (a + d);
    let h = 0.5 * (a - d);
    let disc = h * h + b * c;
    if disc >= 0.0 {
        let r1 = m + disc.sqrt().copysign(m);
        let det = a * d - b * c;
        let r2 = if r1 != 0.0 { det / r1 } else { m - disc.sqrt() };
        [Complex::new(r1, 0.0), Complex::new(r2, 0.0)]
    } else {
        let w = (-disc).sqrt();
        [Complex::new(m, w), Complex::new(m, -w)]
    }
}

/// The zeros of c (zI − A)⁻¹ B when c B ≠ 0 (relative degree one), with first-order error
/// bounds, as the eigenvalues of the zero dynamics: a zero z has a state x with c x = 0 and
/// input u = −(c A x)/(c B), so z is an eigenvalue of P A = A − B (c A)/(c B) restricted to
/// ker c (P A maps into ker c). With N an orthonormal basis of ker c (a Householder
/// reflection), the zeros are the eigenvalues of the 2×2 matrix Nᵀ P A N. This is the
/// deflation QZ performs on the Rosenbrock pencil, and unlike the numerator's coefficients it
/// keeps its digits at long samples, where A_d and B_d grow large and the coefficients cancel.
/// `None` when c B = 0 or the data are not finite.
pub(crate) fn zero_dynamics_zeros(
    A: &Matrix3<f64>,
    B: &Vector3<f64>,
    c: &RowVector3<f64>,
) -> Option<Vec<(Complex<f64>, f64)>> {
    const GAMMA: f64 = 32.0 * f64::EPSILON;
    let cb = (c * B)[0];
    if cb == 0.0 || !cb.is_finite() || !A.iter().chain(B.iter()).all(|x| x.is_finite()) {
        return None;
    }
    let ca = c * A;
    let pa = A - B * ca / cb;
    // Householder reflection H with H e₀ ∥ cᵀ: its columns 1 and 2 span ker c.
    let norm = c.norm();
    let v = c.transpose() / norm;
    let mut u = v;
    u[0] += if v[0] >= 0.0 { 1.0 } else { -1.0 };
    let h = Matrix3::identity() - u * u.transpose() * (2.0 / u.norm_squared());
    let n = h.fixed_columns::<2>(1).into_owned();
    let m = n.transpose() * pa * n;
    let scale = A.norm() + B.norm() * ca.norm() / cb.abs();
    let zeros = eig2(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
    let out = zeros
        .iter()
        .map(|&z| {
            // Condition of z as an eigenvalue of m: ‖x‖‖y‖/|yᵀx| for its right and left
            // eigenvectors (∞ at a double zero).
            let (a, b, cc, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            let right = if (z - a).norm() + b.abs() >= (z - d).norm() + cc.abs() {
                [Complex::new(b, 0.0), z - a]
            } else {
                [z - d, Complex::new(cc, 0.0)]
            };
            let left = if (z - a).norm() + cc.abs() >= (z - d).norm() + b.abs() {
                [Complex::new(cc, 0.0), z - a]
            } else {
                [z - d, Complex::new(b, 0.0)]
            };
            let dot = (left[0] * right[0] + left[1] * right[1]).norm();
            let len = |v: &[Complex<f64>; 2]| (v[0].norm_sqr() + v[1].norm_sqr()).sqrt();
            let kappa = len(&left) * len(&right) / dot;
            let bound = GAMMA * scale * kappa;
            (
                z,
                if bound.is_finite() {
                    bound
                } else {
                    f64::INFINITY
                },
            )
        })
        .collect();
    Some(out)
}

impl PulseTransfer {
    /// G(z) of the heading output y = ψ.
    pub fn new(model: &DiscreteModel) -> Self {
        Self::with_output(model, &C)
    }

    /// G(z) for an output row `c`.
    pub(crate) fn with_output(model: &DiscreteModel, c: &RowVector3<f64>) -> Self {
        let denominator = characteristic(&model.A_d);
        let cols = leverrier_columns(&model.A_d, &model.B_d, &denominator);
        let n = c * cols;
        let numerator = poly::trim(&[n[0], n[1], n[2]]).to_vec();
        // Relative degree one: the zero dynamics' eigenvalues; otherwise the numerator's roots.
        let (zeros, zero_bounds) = match zero_dynamics_zeros(&model.A_d, &model.B_d, c) {
            Some(z) if numerator.len() == 3 => z.into_iter().unzip(),
            _ => {
                let zeros = poly::roots(&numerator);
                let bounds = zeros
                    .iter()
                    .map(|&z| zero_error_bound(&model.A_d, &model.B_d, c, &numerator, z))
                    .collect();
                (zeros, bounds)
            }
        };
        let poles = integrator_poles(&model.A_d).unwrap_or_else(|| {
            crate::eig::eigenvalues_of(&model.A_d)
                .unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); 3])
        });
        PulseTransfer {
            numerator,
            denominator,
            zeros,
            zero_bounds,
            poles,
        }
    }

    /// Leading numerator coefficient k_p (0 for G ≡ 0).
    pub fn gain(&self) -> f64 {
        self.numerator.first().copied().unwrap_or(0.0)
    }

    /// Relative degree: denominator degree minus numerator degree (4 for G ≡ 0).
    pub fn relative_degree(&self) -> usize {
        4 - self.numerator.len()
    }

    /// G evaluated at z.
    pub fn eval(&self, z: Complex<f64>) -> Complex<f64> {
        poly::eval(&self.numerator, z) / poly::eval(&self.denominator, z)
    }

    /// Location of each zero, judged with its error bound.
    pub fn locations(&self) -> Vec<ZeroLocation> {
        self.zeros
            .iter()
            .enumerate()
            .map(|(i, &z)| {
                ZeroLocation::with_bound(z, self.zero_bounds.get(i).copied().unwrap_or(0.0))
            })
            .collect()
    }

    /// True when every zero lies certainly inside the unit disk (an undecided zero is not).
    pub fn is_minimum_phase(&self) -> bool {
        self.locations().iter().all(|&l| l == ZeroLocation::Inside)
    }

    /// True when some zero's side of the unit circle cannot be decided.
    pub fn is_undecided(&self) -> bool {
        self.locations().contains(&ZeroLocation::Undecided)
    }

    /// Largest zero modulus (0 without zeros).
    pub fn max_zero_modulus(&self) -> f64 {
        self.zeros.iter().map(|z| z.norm()).fold(0.0, f64::max)
    }
}

fn derivative(num: &[f64]) -> Vec<f64> {
    let deg = num.len() - 1;
    num[..deg]
        .iter()
        .enumerate()
        .map(|(i, c)| c * (deg - i) as f64)
        .collect()
}

/// First-order error bound of a zero z of n(z) = c adj(zI − A) B: each coefficient of the
/// Leverrier expansion is c N_k B with N₁ = A + a₂I, N₂ = A² + a₂A + a₁I, and carries an error
/// up to a small multiple of ε · |c| |N|_k |B|, with |N|₁ = |A| + (Σ|aᵢᵢ|) I and
/// |N|₂ = |A|² + (Σ|aᵢᵢ|)|A| + (Σ|aᵢᵢaⱼⱼ| + |aᵢⱼaⱼᵢ|) I the sums of the magnitudes of the
/// terms (the cancellation a long T* brings shows up here), which also covers A_d and B_d
/// rounded to a few ulps. The bound is Σ_k δn_k |z|^{deg−k} / |n′(z)| (∞ at a double zero).
pub fn zero_error_bound(
    A: &Matrix3<f64>,
    B: &Vector3<f64>,
    c: &RowVector3<f64>,
    num: &[f64],
    z: Complex<f64>,
) -> f64 {
    const GAMMA: f64 = 32.0 * f64::EPSILON;
    if num.len() < 2 {
        return 0.0;
    }
    let a = A.abs();
    let tr: f64 = (0..3).map(|i| a[(i, i)]).sum();
    let mut minors = 0.0;
    for i in 0..3 {
        for j in i + 1..3 {
            minors += a[(i, i)] * a[(j, j)] + a[(i, j)] * a[(j, i)];
        }
    }
    let (ca, ba) = (c.abs(), B.abs());
    let ab = a * ba;
    let e = [
        (ca * ba)[0],
        (ca * (ab + ba * tr))[0],
        (ca * (a * ab + ab * tr + ba * minors))[0],
    ];
    let deg = num.len() - 1;
    let m = z.norm();
    let dn: f64 = e[3 - num.len()..]
        .iter()
        .enumerate()
        .map(|(k, ek)| ek * m.powi((deg - k) as i32))
        .sum();
    let d = poly::eval(&derivative(num), z).norm();
    let b = GAMMA * dn / d;
    if b.is_finite() { b } else { f64::INFINITY }
}
