//! The stabilizability line: the fin position at which the unstable open-loop yaw mode of the
//! discrete model x\[k+1\] = A_d x\[k\] + B_d β_k + d (Eq. 10) cannot be reached from β.
//!
//! A_d = e^{A T*} does not depend on d_cg; B_d(d_cg) is affine in it. With wᵀ the left
//! eigenvector of A_d for its unstable eigenvalue λ_u = e^{λ T*} (|λ_u| > 1), the PBH test says
//! the mode is reachable exactly when wᵀB_d ≠ 0. The measure used here,
//!
//! ```text
//! ρ(d_cg) = wᵀ B_d(d_cg) / (‖w‖ ‖B_d(d_cg)‖)      (the cosine of the angle between w and B_d)
//! ```
//!
//! changes sign where the mode becomes unreachable; there a zero of G(z) coincides with λ_u,
//! the LQR gain goes through ±∞ and the closed-loop spectral radius tends to |λ_u| (a mode that
//! cannot be moved). The line is located by bisection on the sign of ρ to [`TOLERANCE`].
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::discretize::PeriodMap;

/// Width of the final bracket of the bisection \[m\].
pub const TOLERANCE: f64 = 1e-9;

/// The unstable eigenvalue of A_d (largest modulus above 1, real) and its unit left
/// eigenvector; `None` when A_d has no real eigenvalue outside the unit circle.
pub fn unstable_mode(A_d: &Matrix3<f64>) -> Option<(f64, Vector3<f64>)> {
    // Bounded routines only: nalgebra's unbounded Schur iteration can loop on matrices that
    // differ from the identity by rounding (very high fin frequencies).
    if !A_d.iter().all(|x| x.is_finite()) {
        return None;
    }
    let eig = crate::eig::eigenvalues_of(A_d)?;
    let lambda = eig
        .iter()
        .filter(|z| z.im.abs() < 1e-9 * (1.0 + z.re.abs()) && z.re.abs() > 1.0 + 1e-9)
        .map(|z| z.re)
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))?;
    // wᵀ(A_d − λI) = 0: the right singular vector of (A_d − λI)ᵀ for its smallest singular value.
    let m = (A_d - Matrix3::identity() * lambda).transpose();
    let svd = nalgebra::SVD::try_new(m, false, true, f64::EPSILON, 200)?;
    let v_t = svd.v_t?;
    let (i, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let w: Vector3<f64> = v_t.row(i).transpose();
    Some((lambda, w.normalize()))
}

/// ρ = wᵀB / (‖w‖‖B‖), 0 for B = 0.
pub fn measure(w: &Vector3<f64>, B_d: &Vector3<f64>) -> f64 {
    let n = w.norm() * B_d.norm();
    if n > 0.0 { w.dot(B_d) / n } else { 0.0 }
}

/// Where the unstable mode is unreachable, at one frequency and n_s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Stabilizability {
    /// Fin position d_cg where the unstable mode cannot be reached from β \[m\].
    pub unreachable_d_cg_m: f64,
    /// The design point's distance from it, d_cg − unreachable_d_cg_m \[m\].
    pub distance_m: f64,
    /// ρ at the design point (±1: fully reachable, 0: unreachable).
    pub reachability: f64,
    /// The unstable eigenvalue λ_u of A_d.
    pub unstable_pole: f64,
}

/// The d_cg in \[lo, hi\] where ρ changes sign, by bisection to [`TOLERANCE`]; `None` when ρ has
/// the same sign at both ends or there is no unstable mode.
pub fn locate(map: &PeriodMap, n_s: u32, lo: f64, hi: f64) -> Option<f64> {
    let mp = map.multi(n_s);
    let (_, w) = unstable_mode(&mp.A_d)?;
    let rho = |d: f64| measure(&w, &map.discrete_with(&mp, d).B_d);
    bisect(&rho, lo, hi)
}

fn bisect(rho: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> Option<f64> {
    let (mut f_lo, f_hi) = (rho(lo), rho(hi));
    if f_lo == 0.0 {
        return Some(lo);
    }
    if f_hi == 0.0 {
        return Some(hi);
    }
    if f_lo.signum() == f_hi.signum() {
        return None;
    }
    while hi - lo > TOLERANCE {
        let mid = 0.5 * (lo + hi);
        let f = rho(mid);
        if f == 0.0 {
            return Some(mid);
        }
        if f.signum() == f_lo.signum() {
            (lo, f_lo) = (mid, f);
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Every sign change of ρ between consecutive values of `d_cg` (sorted), each bisected.
pub fn lines(map: &PeriodMap, n_s: u32, d_cg: &[f64]) -> Vec<f64> {
    let mp = map.multi(n_s);
    let Some((_, w)) = unstable_mode(&mp.A_d) else {
        return Vec::new();
    };
    let rho = |d: f64| measure(&w, &map.discrete_with(&mp, d).B_d);
    d_cg.windows(2)
        .filter_map(|p| {
            let (a, b) = (rho(p[0]), rho(p[1]));
            (a.signum() != b.signum() || b == 0.0)
                .then(|| bisect(&rho, p[0], p[1]))
                .flatten()
        })
        .fold(Vec::new(), |mut v, d| {
            if v.last()
                .is_none_or(|l: &f64| (d - l).abs() > 10.0 * TOLERANCE)
            {
                v.push(d);
            }
            v
        })
}

/// The line nearest to `d_cg` within `within` metres, with the design point's reachability;
/// `None` when there is no unstable mode or no line that close.
pub fn near(map: &PeriodMap, n_s: u32, d_cg: f64, within: f64) -> Option<Stabilizability> {
    let mp = map.multi(n_s);
    let (lambda, w) = unstable_mode(&mp.A_d)?;
    let steps = 64;
    let grid: Vec<f64> = (0..=steps)
        .map(|i| d_cg - within + 2.0 * within * i as f64 / steps as f64)
        .collect();
    let line = lines(map, n_s, &grid)
        .into_iter()
        .min_by(|a, b| (a - d_cg).abs().total_cmp(&(b - d_cg).abs()))?;
    Some(Stabilizability {
        unreachable_d_cg_m: line,
        distance_m: d_cg - line,
        reachability: measure(&w, &map.discrete_with(&mp, d_cg).B_d),
        unstable_pole: lambda,
    })
}
