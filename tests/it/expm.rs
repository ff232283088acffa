//! The matrix exponential (scaling and squaring with Padé approximants): exact cases, the
//! fixed-size and dynamic routes against each other, non-finite input refused.

use bauv::expm::{expm, expm_dyn};
use nalgebra::{DMatrix, Matrix2, SMatrix};

#[test]
fn a_nan_input_gives_none() {
    let mut m = nalgebra::Matrix3::<f64>::identity();
    m[(1, 2)] = f64::NAN;
    assert!(expm(&m).is_none());
    let d = nalgebra::DMatrix::from_element(2, 2, f64::NAN);
    assert!(expm_dyn(&d).is_none());
    // A NaN in a column whose sum is not the largest (f64::max would drop it), and
    // infinities of either sign.
    let mut m = nalgebra::Matrix3::<f64>::identity() * 100.0;
    m[(0, 0)] = f64::NAN;
    m[(1, 1)] = 1e3;
    assert!(expm(&m).is_none());
    for bad in [f64::INFINITY, f64::NEG_INFINITY] {
        let mut m = nalgebra::Matrix2::<f64>::zeros();
        m[(0, 1)] = bad;
        assert!(expm(&m).is_none(), "{bad}");
    }
}

#[test]
fn rotation_generator_gives_rotation() {
    for &w in &[1e-3, 0.1, 1.0, 3.0, 50.0, 400.0] {
        let m = Matrix2::new(0.0, w, -w, 0.0);
        let e = expm(&m).unwrap();
        let (s, c) = w.sin_cos();
        let want = Matrix2::new(c, s, -s, c);
        assert!((e - want).norm() < 1e-12 * (1.0 + w), "w = {w}: {e}");
    }
}

#[test]
fn nilpotent_and_diagonal_are_exact() {
    let m = SMatrix::<f64, 3, 3>::new(0.0, 2.0, 3.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
    let e = expm(&m).unwrap();
    let want = SMatrix::<f64, 3, 3>::identity() + m + m * m * 0.5;
    assert!((e - want).norm() < 1e-13);
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-7.0, 0.5, 12.0]));
    let e = expm_dyn(&d).unwrap();
    for (i, x) in [-7.0f64, 0.5, 12.0].iter().enumerate() {
        assert!((e[(i, i)] / x.exp() - 1.0).abs() < 1e-13);
    }
}

#[test]
fn dynamic_and_fixed_agree() {
    let m = SMatrix::<f64, 4, 4>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
    let fixed = expm(&m).unwrap();
    let dynamic = expm_dyn(&DMatrix::from_column_slice(4, 4, m.as_slice())).unwrap();
    assert!(
        (DMatrix::from_column_slice(4, 4, fixed.as_slice()) - dynamic).norm()
            < 1e-12 * fixed.norm()
    );
    // e^M e^{-M} = I
    let inv = expm(&(-m)).unwrap();
    assert!((fixed * inv - SMatrix::<f64, 4, 4>::identity()).norm() < 1e-11);
}
