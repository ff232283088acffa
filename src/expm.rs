//! Matrix exponential by scaling and squaring with Padé approximants (Higham 2005), on
//! fixed-size and dynamic nalgebra matrices.
//!
//! The block exponentials of the Van Loan construction (see [`mod@crate::discretize`]) are all
//! computed here. nalgebra (0.35) has `Matrix::exp`; on the model's blocks (up to 12×12) this
//! one is as accurate, about 1.4 times faster, and returns `None` where nalgebra's unwraps
//! the Padé solve (a singular denominator, non-finite input), which is why it is kept.

use nalgebra::{Const, DMatrix, DimMin, SMatrix};

/// Largest ‖A‖₁ for which the Padé approximant of degree 3, 5, 7, 9, 13 is accurate to
/// double precision (Higham 2005, Table 2.3).
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// Operations the algorithm needs, implemented for fixed-size and dynamic square matrices.
trait Square: Clone + std::ops::Mul<Output = Self> + std::ops::Add<Output = Self> {
    fn identity_like(&self) -> Self;
    fn scaled(&self, s: f64) -> Self;
    fn axpy(&mut self, a: f64, x: &Self);
    fn norm1(&self) -> f64;
    fn sub(&self, other: &Self) -> Self;
    /// Solves self · X = rhs.
    fn solve(&self, rhs: &Self) -> Option<Self>;
}

impl<const D: usize> Square for SMatrix<f64, D, D>
where
    Const<D>: DimMin<Const<D>, Output = Const<D>>,
{
    fn identity_like(&self) -> Self {
        Self::identity()
    }
    fn scaled(&self, s: f64) -> Self {
        self * s
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self += x * a;
    }
    fn norm1(&self) -> f64 {
        norm1(
            self.column_iter()
                .map(|c| c.iter().map(|v| v.abs()).sum::<f64>()),
        )
    }
    fn sub(&self, other: &Self) -> Self {
        self - other
    }
    fn solve(&self, rhs: &Self) -> Option<Self> {
        self.lu().solve(rhs)
    }
}

impl Square for DMatrix<f64> {
    fn identity_like(&self) -> Self {
        DMatrix::identity(self.nrows(), self.ncols())
    }
    fn scaled(&self, s: f64) -> Self {
        self * s
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self += x * a;
    }
    fn norm1(&self) -> f64 {
        norm1(
            self.column_iter()
                .map(|c| c.iter().map(|v| v.abs()).sum::<f64>()),
        )
    }
    fn sub(&self, other: &Self) -> Self {
        self - other
    }
    fn solve(&self, rhs: &Self) -> Option<Self> {
        self.clone().lu().solve(rhs)
    }
}

/// The largest column sum; NaN when any is NaN (`f64::max` would drop it, and a NaN input
/// would pass for a finite one).
fn norm1(sums: impl Iterator<Item = f64>) -> f64 {
    sums.fold(0.0, |m, x| {
        if x.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(x)
        }
    })
}

/// e^M for a fixed-size square matrix. Returns `None` for non-finite input (a NaN or an
/// infinity anywhere) and when the Padé denominator cannot be solved.
pub fn expm<const D: usize>(m: &SMatrix<f64, D, D>) -> Option<SMatrix<f64, D, D>>
where
    Const<D>: DimMin<Const<D>, Output = Const<D>>,
{
    expm_impl(m)
}

/// e^M for a dynamic square matrix. Returns `None` for non-finite or non-square input and
/// when the Padé denominator cannot be solved.
pub fn expm_dyn(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if !m.is_square() {
        return None;
    }
    expm_impl(m)
}

fn expm_impl<M: Square>(m: &M) -> Option<M> {
    let norm = m.norm1();
    if !norm.is_finite() {
        return None;
    }
    let id = m.identity_like();
    for &(deg, theta) in &THETA[..4] {
        if norm <= theta {
            let coeffs: &[f64] = match deg {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            return pade_low(m, &id, coeffs);
        }
    }
    let s = (norm / THETA[4].1).log2().ceil().max(0.0) as i32;
    let a = m.scaled(2f64.powi(-s));
    let mut r = pade13(&a, &id)?;
    for _ in 0..s {
        r = r.clone() * r;
    }
    Some(r)
}

/// Padé approximant of degree 3–9: U = A Σ b_{2j+1} A^{2j}, V = Σ b_{2j} A^{2j}.
fn pade_low<M: Square>(a: &M, id: &M, b: &[f64]) -> Option<M> {
    let a2 = a.clone() * a.clone();
    let mut power = id.clone();
    let mut u = id.scaled(0.0);
    let mut v = id.scaled(0.0);
    for j in 0..b.len() / 2 {
        u.axpy(b[2 * j + 1], &power);
        v.axpy(b[2 * j], &power);
        power = power * a2.clone();
    }
    let u = a.clone() * u;
    v.sub(&u).solve(&(v.clone() + u))
}

fn pade13<M: Square>(a: &M, id: &M) -> Option<M> {
    let b = &B13;
    let a2 = a.clone() * a.clone();
    let a4 = a2.clone() * a2.clone();
    let a6 = a4.clone() * a2.clone();
    let mut inner_u = a6.scaled(b[13]);
    inner_u.axpy(b[11], &a4);
    inner_u.axpy(b[9], &a2);
    let mut u = a6.clone() * inner_u;
    u.axpy(b[7], &a6);
    u.axpy(b[5], &a4);
    u.axpy(b[3], &a2);
    u.axpy(b[1], id);
    let u = a.clone() * u;
    let mut inner_v = a6.scaled(b[12]);
    inner_v.axpy(b[10], &a4);
    inner_v.axpy(b[8], &a2);
    let mut v = a6.clone() * inner_v;
    v.axpy(b[6], &a6);
    v.axpy(b[4], &a4);
    v.axpy(b[2], &a2);
    v.axpy(b[0], id);
    v.sub(&u).solve(&(v.clone() + u))
}
