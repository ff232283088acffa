//! Real polynomials in descending powers: evaluation, products, roots.

use nalgebra::{Complex, DMatrix};

/// Relative size below which a leading coefficient counts as zero.
pub(crate) const LEADING_TOL: f64 = 1e-12;

/// Drops leading coefficients that are zero relative to the largest one.
pub fn trim(coeffs: &[f64]) -> &[f64] {
    let scale = coeffs.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let first = coeffs
        .iter()
        .position(|c| c.abs() > LEADING_TOL * scale)
        .unwrap_or(coeffs.len());
    &coeffs[first..]
}

/// Evaluates the polynomial at a complex point (Horner).
pub fn eval(coeffs: &[f64], z: Complex<f64>) -> Complex<f64> {
    coeffs
        .iter()
        .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}

/// Product of two polynomials.
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Monic polynomial with the given roots; conjugate pairs give real coefficients
/// (imaginary rounding residue is dropped).
pub fn from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, &x) in c.iter().enumerate() {
            next[i] += x;
            next[i + 1] -= x * r;
        }
        c = next;
    }
    c.into_iter().map(|x| x.re).collect()
}

/// Roots of a real polynomial (descending coefficients), after trimming vanishing leading
/// coefficients: closed forms up to degree 2 (a cancellation-free quadratic formula), the
/// eigenvalues of the companion matrix above (NaN if that iteration fails). Conjugate pairs
/// come out exactly conjugate.
pub fn roots(coeffs: &[f64]) -> Vec<Complex<f64>> {
    let c = trim(coeffs);
    match c.len() {
        0 | 1 => Vec::new(),
        2 => vec![Complex::new(-c[1] / c[0], 0.0)],
        3 => quadratic(c[0], c[1], c[2]),
        n => {
            let deg = n - 1;
            let mut m = DMatrix::zeros(deg, deg);
            for j in 0..deg {
                m[(0, j)] = -c[j + 1] / c[0];
            }
            for i in 1..deg {
                m[(i, i - 1)] = 1.0;
            }
            crate::eig::eigenvalues(&m)
                .unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); deg])
        }
    }
}

fn quadratic(a: f64, b: f64, c: f64) -> Vec<Complex<f64>> {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q == 0.0 {
            // b = 0 and c = 0: a double root at zero.
            return vec![Complex::new(0.0, 0.0); 2];
        }
        let (r1, r2) = (q / a, c / q);
        let mut r = [r1, r2];
        r.sort_by(|x, y| y.abs().total_cmp(&x.abs()));
        r.iter().map(|&x| Complex::new(x, 0.0)).collect()
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a.abs());
        vec![Complex::new(re, im), Complex::new(re, -im)]
    }
}
