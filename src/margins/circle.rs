//! Polynomials on the unit circle in s = 1 − cos θ: with w = e^{jθ} − 1, w w̄ = 2s and
//! w + w̄ = −2s, so P(w) Q(w̄) for real P, Q is a polynomial in s (real part) plus sin θ times
//! one (imaginary part); the Taylor shift to w = z − 1 and evaluation there.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::Complex;

use super::{CAP, MAX_ORDER};

/// p(x) → p(x + c) in place, ascending coefficients (repeated synthetic division); x and c
/// in the same (any) unit.
pub fn taylor_shift(p: &mut [f64], c: f64) {
    let n = p.len();
    for k in 0..n.saturating_sub(1) {
        for j in (k..n - 1).rev() {
            p[j] += c * p[j + 1];
        }
    }
}

/// The point of the unit circle with 1 − cos θ = s (0 ≤ s ≤ 2), as (w = z − 1, θ): w =
/// (−s, sin θ), sin θ = √(s(2 − s)), and θ from an arcsine that keeps its relative accuracy
/// near both ends.
pub(super) fn at_s(s: f64) -> (Complex<f64>, f64) {
    let s = s.clamp(0.0, 2.0);
    let sin = (s * (2.0 - s)).sqrt();
    let theta = if s <= 1.0 {
        2.0 * (0.5 * s).sqrt().asin()
    } else {
        PI - 2.0 * (1.0 - 0.5 * s).sqrt().asin()
    };
    (Complex::new(-s, sin), theta)
}

/// Tables of R_m(s) = Re w^m and F_m(s) = Im w^m / sin θ (ascending in s), m ≤ MAX_ORDER.
const fn shifted_powers(imag: bool) -> [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] {
    let mut t = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    if imag {
        t[1][0] = 1.0;
    } else {
        t[0][0] = 1.0;
        t[1][1] = -1.0;
    }
    let mut m = 2;
    while m <= MAX_ORDER {
        let mut i = 1;
        while i <= MAX_ORDER {
            t[m][i] = -2.0 * (t[m - 1][i - 1] + t[m - 2][i - 1]);
            i += 1;
        }
        m += 1;
    }
    t
}

const RE_W: [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] = shifted_powers(false);

const IM_W: [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] = shifted_powers(true);

/// For ascending P(w), Q(w) (equal lengths, at most [`MAX_ORDER`] + 1 coefficients; w = z − 1
/// with z = e^{jθ} on the unit circle), P(w) Q(w̄) on the circle as (Re, Im / sin θ),
/// polynomials in s = 1 − cos θ (ascending, dimensionless).
pub fn products(p: &[f64], q: &[f64]) -> ([f64; CAP], [f64; CAP]) {
    let mut re = [0.0; CAP];
    let mut im = [0.0; CAP];
    for (j, &pj) in p.iter().enumerate() {
        for (k, &qk) in q.iter().enumerate() {
            let c = pj * qk;
            if c == 0.0 {
                continue;
            }
            let (m, lo, sign) = if j >= k {
                (j - k, k, 1.0)
            } else {
                (k - j, j, -1.0)
            };
            let c = c * 2f64.powi(lo as i32);
            for i in 0..=m {
                re[lo + i] += c * RE_W[m][i];
                im[lo + i] += sign * c * IM_W[m][i];
            }
        }
    }
    (re, im)
}

/// P(z) at z, ascending coefficients.
pub(super) fn horner_asc(p: &[f64], z: Complex<f64>) -> Complex<f64> {
    p.iter()
        .rev()
        .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}
