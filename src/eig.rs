//! Eigenvalues of small real matrices with a bounded iteration.
//!
//! nalgebra's `complex_eigenvalues` runs the Schur QR iteration with machine-epsilon
//! deflation and no iteration limit, which can loop forever on structured matrices
//! (companion forms, exact zeros). Here the iteration is bounded, the deflation tolerance is
//! relaxed step by step, and a fixed orthogonal similarity breaks exceptional structure.

use nalgebra::{Complex, DMatrix, DVector, Schur};

/// Eigenvalues of a square matrix, largest modulus first; `None` for non-finite input or if
/// every attempt fails to converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = m.nrows();
    if n != m.ncols() || !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    if n == 0 {
        return Some(Vec::new());
    }
    let iters = 100 * n.max(3);
    let attempt = |a: &DMatrix<f64>| {
        [4.0 * f64::EPSILON, 1e-14, 1e-12]
            .iter()
            .find_map(|&eps| Schur::try_new(a.clone(), eps, iters))
            .map(|s| s.complex_eigenvalues())
    };
    let values = attempt(m).or_else(|| {
        // A Householder reflection H = I − 2vvᵀ/vᵀv with a generic v: H m H has the same
        // eigenvalues and none of m's zero pattern.
        let v = DVector::from_fn(n, |i, _| 1.0 + 0.37 * i as f64 + 0.11 * (i * i) as f64);
        let h = DMatrix::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
        attempt(&(&h * m * &h))
    })?;
    let mut e: Vec<_> = values.iter().copied().collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Some(e)
}

/// Eigenvalues of a fixed-size matrix, largest modulus first; 3×3 and 4×4 (the sizes of the
/// design model and its integral augmentation) run without heap allocation.
pub fn eigenvalues_of<const N: usize>(
    m: &nalgebra::SMatrix<f64, N, N>,
) -> Option<Vec<Complex<f64>>> {
    macro_rules! fixed {
        ($t:ty, $k:expr) => {{
            let a = <$t>::from_column_slice(m.as_slice());
            if a.iter().all(|x| x.is_finite()) {
                [4.0 * f64::EPSILON, 1e-14, 1e-12]
                    .iter()
                    .find_map(|&eps| Schur::try_new(a, eps, 100 * $k))
                    .map(|s| {
                        let mut e: Vec<_> = s.complex_eigenvalues().iter().copied().collect();
                        e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
                        e
                    })
            } else {
                None
            }
        }};
    }
    let fast = match N {
        3 => fixed!(nalgebra::Matrix3<f64>, 3),
        4 => fixed!(nalgebra::Matrix4<f64>, 4),
        _ => None,
    };
    fast.or_else(|| eigenvalues(&DMatrix::from_column_slice(N, N, m.as_slice())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn companion_matrix_that_stalls_the_unbounded_iteration() {
        // Observable canonical form of (z − 1)(z − 0.5)(z − 0.2).
        let m = DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.1, 1.0, 0.0, -0.8, 0.0, 1.0, 1.7]);
        let e = eigenvalues(&m).unwrap();
        for (got, want) in e.iter().zip([1.0, 0.5, 0.2]) {
            assert!((got - Complex::new(want, 0.0)).norm() < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn rotation_and_jordan_block() {
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
        let e = eigenvalues(&m).unwrap();
        assert!(
            e.iter()
                .all(|z| (z.norm() - 1.0).abs() < 1e-14 && z.re.abs() < 1e-14)
        );
        let j = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
        assert!(
            eigenvalues(&j)
                .unwrap()
                .iter()
                .all(|z| (z - 1.0).norm() < 1e-5)
        );
        assert!(eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_none());
    }
}
