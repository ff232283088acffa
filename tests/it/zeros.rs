//! Zeros of the pulse transfer function against the paper (MODEL.md §4) and identities.

use crate::common;
use bauv::discretize::OperatingPoint;

use crate::common::{point, real_zeros};
use bauv::transfer::{PulseTransfer, ZeroLocation};
use nalgebra::{Complex, Matrix3};

#[test]
fn paper_6hz_zeros_to_four_decimals() {
    // Paper Sec. 6, Case 2: d_cg = 0 → −1.6813, 0.0331; d_cg = 0.15 m → 1.7138, −0.7058.
    let z = real_zeros(&point(6.0, 0.0, 4));
    assert!(
        (z[0] + 1.6813).abs() < 1e-4 && (z[1] - 0.0331).abs() < 1e-4,
        "{z:?}"
    );
    let z = real_zeros(&point(6.0, 0.15, 4));
    assert!(
        (z[0] + 0.7058).abs() < 1e-4 && (z[1] - 1.7138).abs() < 1e-4,
        "{z:?}"
    );
}

#[test]
fn eight_hz_zeros_pinned_at_this_models_values() {
    // The paper prints 0.0965, −1.5548 (d_cg = 0) and 1.48, −0.75 (d_cg = 0.15 m). The
    // published Fourier vectors do not reproduce these under any reading tried (MODEL.md §4),
    // so these pins guard this model's own values; the sign pattern and the side of the unit
    // circle agree with the paper.
    let z = real_zeros(&point(8.0, 0.0, 4));
    assert!(
        (z[0] + 1.519740094).abs() < 1e-6 && (z[1] - 0.111803569).abs() < 1e-6,
        "{z:?}"
    );
    let z = real_zeros(&point(8.0, 0.15, 4));
    assert!(
        (z[0] + 0.756016734).abs() < 1e-6 && (z[1] - 1.497621121).abs() < 1e-6,
        "{z:?}"
    );
}

#[test]
fn every_paper_case_is_nonminimum_phase_but_ns1_is_minimum_phase() {
    for (f, d) in [(6.0, 0.0), (6.0, 0.15), (8.0, 0.0), (8.0, 0.15)] {
        assert!(!point(f, d, 4).transfer.is_minimum_phase(), "{f} Hz, {d} m");
    }
    for f in [6.0, 8.0] {
        let p = point(f, 0.0, 1);
        assert!(
            p.transfer.is_minimum_phase(),
            "{f} Hz n_s = 1: {:?}",
            p.transfer.zeros
        );
    }
}

#[test]
fn transfer_function_vanishes_at_its_zeros() {
    for (f, d, ns) in [
        (6.0, 0.0, 4),
        (8.0, 0.15, 4),
        (3.3, -0.2, 2),
        (11.0, 0.3, 8),
    ] {
        let p = point(f, d, ns);
        let m = &p.model;
        // G(z) from the state space, independent of the polynomial coefficients.
        let g = |z: Complex<f64>| {
            let zi = Matrix3::<Complex<f64>>::identity() * z - m.A_d.map(|x| Complex::new(x, 0.0));
            let x = zi.lu().solve(&m.B_d.map(|x| Complex::new(x, 0.0))).unwrap();
            x[2]
        };
        for &z in &p.transfer.zeros {
            let scale = g(z * 1.1 + 0.3).norm() + g(Complex::new(0.5, 0.5)).norm();
            assert!(
                g(z).norm() < 1e-10 * scale,
                "{f} Hz: |G({z})| = {}",
                g(z).norm()
            );
        }
        // numerator/denominator agree with the state-space G at an ordinary point.
        let z0 = Complex::new(0.3, -0.7);
        assert!((p.transfer.eval(z0) - g(z0)).norm() < 1e-12 * g(z0).norm());
        // poles are the denominator's roots, one of them the heading integrator at z = 1.
        assert!(p.transfer.poles.iter().any(|z| (z - 1.0).norm() < 1e-9));
        for &z in &p.transfer.poles {
            assert!(bauv::poly::eval(&p.transfer.denominator, z).norm() < 1e-10);
        }
    }
}

#[test]
fn vanishing_leading_coefficient_and_complex_zeros() {
    let mut m = common::model(8.0, 0.0, 4);
    // Choose B_d so that C B_d = 0: the relative degree rises to 2 and one zero remains.
    m.B_d[2] = 0.0;
    let tf = PulseTransfer::new(&m);
    assert_eq!(tf.relative_degree(), 2);
    assert_eq!(tf.zeros.len(), 1);
    // A rotation-like A_d with B_d giving complex zeros: they come as an exact conjugate pair.
    m.A_d = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.3, 0.2, 1.0);
    m.B_d = nalgebra::Vector3::new(1.0, 0.0, 0.1);
    let tf = PulseTransfer::new(&m);
    assert_eq!(tf.zeros.len(), 2);
    assert!(
        tf.zeros[0].im != 0.0 && tf.zeros[0] == tf.zeros[1].conj(),
        "{:?}",
        tf.zeros
    );
    for &z in &tf.zeros {
        assert!(tf.eval(z).norm() < 1e-12);
        assert_eq!(
            ZeroLocation::of(z),
            if z.norm() < 1.0 {
                ZeroLocation::Inside
            } else {
                ZeroLocation::Outside
            }
        );
    }
}

#[test]
fn integrator_poles_agree_with_the_general_eigenvalues() {
    use bauv::transfer::integrator_poles;
    let plant = bauv::vehicle::Vehicle::default().model().unwrap();
    let fins = bauv::fin::FinData::default();
    for (f, n_s) in [(2.0, 1), (6.0, 4), (8.0, 4), (11.3, 8), (4.4, 3)] {
        let d = bauv::discretize::discretize(
            &plant,
            &fins,
            OperatingPoint {
                freq: f,
                n_s,
                d_cg: 0.1,
            },
        )
        .unwrap();
        let fast = integrator_poles(&d.A_d).expect("third column e3");
        let general = bauv::eig::eigenvalues_of(&d.A_d).unwrap();
        for (a, b) in fast.iter().zip(&general) {
            assert!((a - b).norm() <= 1e-12, "{f} Hz, n_s {n_s}: {a} vs {b}");
        }
    }
    // Any other structure takes the general route.
    let mut m = Matrix3::identity();
    m[(0, 2)] = 1e-300;
    assert!(integrator_poles(&m).is_none());
}
