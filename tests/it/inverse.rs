//! Inverse (trajectory) control (paper Eqs. 21–33, Figs. 10–13).

use crate::common::{plant, point};
use bauv::FinData;
use bauv::control::inverse::{self, InverseController, InverseFailure};
use bauv::control::reference::CommandGenerator;
use bauv::discretize::OperatingPoint;
use bauv::metrics::TrackingMetrics;
use bauv::sim::{HybridPlant, TimeResponse};
use nalgebra::{Complex, Matrix3};

fn track(freq: f64, d_cg: f64, ns: u32, tracking: &[f64], duration: f64) -> TimeResponse {
    let p = point(freq, d_cg, ns);
    let design = inverse::design(&p.model, &p.transfer, tracking).unwrap();
    let samples = (duration / p.model.period).ceil() as usize + 1;
    let mut c =
        InverseController::with_generator(&p.model, &design, &CommandGenerator::default(), samples);
    let hp = HybridPlant::new(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq,
            n_s: ns,
            d_cg,
        },
        50,
    )
    .unwrap();
    hp.simulate(&mut c, duration).unwrap()
}

#[test]
fn fig10_modified_output_equals_reference_from_k2() {
    let r = track(8.0, 0.0, 4, &[], 40.0);
    let s = &r.samples;
    let (ya, yr) = (s.y_a.as_ref().unwrap(), s.y_r.as_ref().unwrap());
    for k in 2..ya.len() {
        assert!(
            (ya[k] - yr[k]).abs() < 1e-9,
            "k = {k}: {} vs {}",
            ya[k],
            yr[k]
        );
    }
    // The reference is the generator's delayed sinusoid.
    assert!((yr[10] - 15f64.to_radians() * (0.2 * 7.0 * 0.5f64).sin()).abs() < 1e-15);
    let m = TrackingMetrics::measure(&r, 2).unwrap();
    assert!(
        m.max_abs_bias.to_degrees() < 3.0,
        "max |β| {}°",
        m.max_abs_bias.to_degrees()
    );
    assert!(m.max_abs_bias.to_degrees() > 2.8);
    // The heading itself tracks within about a degree.
    assert!(m.heading_error.to_degrees() < 1.5);
}

#[test]
fn fins_ahead_of_the_cg_need_large_bias_and_track_worse() {
    let near = TrackingMetrics::measure(&track(8.0, 0.0, 4, &[], 40.0), 2).unwrap();
    let far = TrackingMetrics::measure(&track(8.0, 0.15, 4, &[], 40.0), 2).unwrap();
    assert!(far.sample_error < 1e-9);
    let b = far.max_abs_bias.to_degrees();
    assert!((10.0..=17.0).contains(&b), "max |β| {b}°");
    assert!(far.heading_error > 2.0 * near.heading_error);
}

#[test]
fn tracking_error_obeys_the_chosen_polynomial() {
    // Roots 0.2 and 0.3: z² − 0.5 z + 0.06.
    let (p1, p0) = (-0.5, 0.06);
    let r = track(8.0, 0.0, 4, &[p1, p0], 30.0);
    let s = &r.samples;
    let e: Vec<f64> = s
        .y_a
        .as_ref()
        .unwrap()
        .iter()
        .zip(s.y_r.as_ref().unwrap())
        .map(|(a, b)| a - b)
        .collect();
    assert!(e[3].abs() > 1e-6, "the error starts nonzero");
    for k in 0..e.len() - 2 {
        let res = e[k + 2] + p1 * e[k + 1] + p0 * e[k];
        assert!(res.abs() < 1e-12, "k = {k}: {res}");
    }
}

#[test]
fn modified_output_realises_the_approximate_transfer_function() {
    for (f, d) in [(6.0, 0.0), (6.0, 0.15), (8.0, 0.15), (4.0, -0.25)] {
        let p = point(f, d, 4);
        let des = inverse::design(&p.model, &p.transfer, &[]).unwrap();
        assert_eq!(des.removed_zeros.len(), 1);
        let z1 = des.removed_zeros[0];
        let m = &p.model;
        let ga = |z: Complex<f64>| {
            let kept: Complex<f64> = des.kept_zeros.iter().map(|zk| z - zk).product();
            p.transfer.gain() * (1.0 - z1) * kept / bauv::poly::eval(&p.transfer.denominator, z)
        };
        let ca_g = |z: Complex<f64>| {
            let zi = Matrix3::<Complex<f64>>::identity() * z - m.A_d.map(|x| Complex::new(x, 0.0));
            let x = zi.lu().solve(&m.B_d.map(|x| Complex::new(x, 0.0))).unwrap();
            (des.c_a.map(|x| Complex::new(x, 0.0)) * x)[0]
        };
        for z in [
            Complex::new(0.4, 0.3),
            Complex::new(-2.0, 0.0),
            Complex::new(1.2, 0.0),
        ] {
            assert!(
                (ga(z) - ca_g(z)).norm() < 1e-10 * ga(z).norm(),
                "{f} Hz at {z}"
            );
        }
        // Relative degree 2: C_a B_d = 0.
        assert_eq!(des.relative_degree, 2);
        assert!((des.c_a * m.B_d)[0].abs() < 1e-12 * m.B_d.norm());
    }
}

#[test]
fn minimum_phase_plant_uses_g_itself() {
    let p = point(8.0, 0.0, 1);
    assert!(p.transfer.is_minimum_phase());
    let des = p.inverse.as_ref().unwrap();
    assert_eq!(des.c_a, bauv::vehicle::C);
    assert_eq!(des.relative_degree, 1);
    assert!(des.removed_zeros.is_empty());
    let r = track(8.0, 0.0, 1, &[], 20.0);
    let s = &r.samples;
    for k in 1..s.psi.len() {
        assert!((s.psi[k] - s.y_r.as_ref().unwrap()[k]).abs() < 1e-9);
    }
}

/// A model in observable canonical form: with C = [0 0 1],
/// G(z) = (b₂z² + b₁z + b₀) / (z³ + a₂z² + a₁z + a₀).
fn canonical(a: [f64; 3], b: [f64; 3]) -> bauv::DiscreteModel {
    let mut m = point(8.0, 0.0, 4).model;
    let [a2, a1, a0] = a;
    m.A_d = Matrix3::new(0.0, 0.0, -a0, 1.0, 0.0, -a1, 0.0, 1.0, -a2);
    m.B_d = nalgebra::Vector3::new(b[0], b[1], b[2]);
    m.d = nalgebra::Vector3::new(0.01, -0.02, 0.005);
    m
}

#[test]
fn two_removed_zeros_raise_the_relative_degree_to_three() {
    // den (z − 1)(z − 0.5)(z − 0.2), numerator z² + z − 6 = (z − 2)(z + 3).
    let m = canonical([-1.7, 0.8, -0.1], [-6.0, 1.0, 1.0]);
    let tf = bauv::PulseTransfer::new(&m);
    assert_eq!(tf.zeros.len(), 2);
    let d = inverse::design(&m, &tf, &[]).unwrap();
    assert_eq!(d.relative_degree, 3);
    assert_eq!(d.removed_zeros.len(), 2);
    // G_a = k_p (1 − 2)(1 + 3) / A(z): C_a B = C_a A B = 0, C_a A² B = −4.
    assert!((d.markov + 4.0).abs() < 1e-12, "{}", d.markov);
    assert!((d.c_a * m.B_d)[0].abs() < 1e-12 && (d.c_a * m.A_d * m.B_d)[0].abs() < 1e-12);
    // Deadbeat tracking on the discrete model: y_a = y_r from k = 3.
    let reference: Vec<f64> = (0..60).map(|k| (0.3 * k as f64).sin()).collect();
    let mut c = InverseController::new(&m, &d, reference.clone());
    let mut x = nalgebra::Vector3::zeros();
    for (k, &y_r) in reference.iter().enumerate().take(50) {
        if k >= 3 {
            assert!(((d.c_a * x)[0] - y_r).abs() < 1e-9, "k = {k}");
        }
        let beta = bauv::sim::Controller::bias(&mut c, k, &x);
        x = m.A_d * x + m.B_d * beta + m.d;
    }
}

#[test]
fn zero_on_the_unit_circle_is_reported() {
    // numerator (z + 1)(z − 0.5) = z² + 0.5 z − 0.5.
    let m = canonical([-1.7, 0.8, -0.1], [-0.5, 0.5, 1.0]);
    let tf = bauv::PulseTransfer::new(&m);
    let err = inverse::design(&m, &tf, &[]).unwrap_err();
    assert!(
        matches!(err, InverseFailure::ZeroOnUnitCircle { re, .. } if (re + 1.0).abs() < 1e-9),
        "{err:?}"
    );
    assert!(err.to_string().contains("unit circle"));
    let m = point(8.0, 0.0, 4).model;
    let tf = bauv::PulseTransfer::new(&m);
    let err = inverse::design(&m, &tf, &[0.1]).unwrap_err();
    assert_eq!(
        err,
        InverseFailure::TrackingLength {
            expected: 2,
            got: 1
        }
    );
    let err = inverse::design(&m, &tf, &[0.0, 1.5]).unwrap_err();
    assert!(matches!(err, InverseFailure::TrackingUnstable { .. }));
}

#[test]
fn inverse_closed_loop_poles_are_tracking_roots_and_kept_zeros() {
    let p = point(6.0, 0.15, 4);
    let d = inverse::design(&p.model, &p.transfer, &[-0.5, 0.06]).unwrap();
    let poles = d.closed_loop_poles(&p.model);
    let mut want = vec![Complex::new(0.3, 0.0), Complex::new(0.2, 0.0)];
    want.extend(d.kept_zeros.iter().copied());
    for w in want {
        assert!(
            poles.iter().any(|z| (z - w).norm() < 1e-8),
            "{w} not in {poles:?}"
        );
    }
}

#[test]
fn an_unstable_tracking_polynomial_is_refused_with_its_largest_root() {
    let m = point(8.0, 0.0, 4).model;
    let tf = bauv::PulseTransfer::new(&m);
    // z² + 3z + 2 = (z + 1)(z + 2); z² + 0.5z + 2 has roots of modulus √2; z² − 0.5z − 0.5 =
    // (z − 1)(z + 0.5) has one on the circle.
    for (p, want) in [
        ([3.0, 2.0], 2.0),
        ([0.5, 2.0], 2f64.sqrt()),
        ([-0.5, -0.5], 1.0),
    ] {
        match inverse::design(&m, &tf, &p).unwrap_err() {
            InverseFailure::TrackingUnstable { modulus } => {
                assert!(
                    (modulus - want).abs() < 1e-9,
                    "{p:?}: {modulus} against {want}"
                );
            }
            other => panic!("{p:?}: {other:?}"),
        }
    }
}
