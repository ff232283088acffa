//! Real polynomials (descending coefficients): roots, products, evaluation.

use bauv::poly::{eval, from_roots, mul, roots};
use nalgebra::Complex;

#[test]
fn quadratic_cases() {
    // (z − 2)(z + 0.5)
    let r = roots(&[1.0, -1.5, -1.0]);
    assert!((r[0].re - 2.0).abs() < 1e-15 && (r[1].re + 0.5).abs() < 1e-15);
    // double root
    let r = roots(&[1.0, -2.0, 1.0]);
    assert!(r.iter().all(|z| (z - Complex::new(1.0, 0.0)).norm() < 1e-7));
    // complex pair 0.3 ± 0.4i
    let r = roots(&[2.0, -1.2, 0.5]);
    assert!((r[0] - Complex::new(0.3, 0.4)).norm() < 1e-15);
    assert_eq!(r[0], r[1].conj());
    // vanishing leading coefficient → degree 1
    let r = roots(&[1e-30, 1.0, -0.25]);
    assert_eq!(r.len(), 1);
    assert!((r[0].re - 0.25).abs() < 1e-15);
    // tiny but non-negligible leading coefficient: a far zero, kept
    let r = roots(&[1e-6, 1.0, -0.25]);
    assert_eq!(r.len(), 2);
    assert!(r[0].norm() > 1e5);
}

#[test]
fn companion_roots_and_from_roots() {
    let want = [
        Complex::new(1.5, 0.0),
        Complex::new(-0.2, 0.7),
        Complex::new(-0.2, -0.7),
        Complex::new(0.1, 0.0),
    ];
    let p = mul(&[3.0], &from_roots(&want));
    let r = roots(&p);
    for w in want {
        assert!(r.iter().any(|z| (z - w).norm() < 1e-12), "{w} not in {r:?}");
        assert!(eval(&p, w).norm() < 1e-12);
    }
}
