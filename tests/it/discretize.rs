//! The continuous model and its exact discretization (MODEL.md §1–3).
#![allow(clippy::needless_range_loop)] // matrix entries read best by (i, j)

use crate::common::plant;
use bauv::discretize::OperatingPoint;
use bauv::discretize::{PeriodMap, discretize, discretize_direct};
use bauv::expm::expm;
use bauv::fin::{FinData, basis};
use nalgebra::{Matrix3, Vector2, Vector3};
use std::f64::consts::PI;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn continuous_model_matches_check_values() {
    let m = plant();
    let a = [
        [-0.33670, -0.50497, 0.0],
        [-1.51075, -0.10063, 0.0],
        [0.0, 1.0, 0.0],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                close(m.A[(i, j)], a[i][j], 1e-5),
                "A[{i}][{j}] = {}",
                m.A[(i, j)]
            );
        }
    }
    let b = [[0.040987, -0.0029038], [-0.012799, 0.46643], [0.0, 0.0]];
    for i in 0..3 {
        for j in 0..2 {
            assert!(
                close(m.B0[(i, j)], b[i][j], 1e-5),
                "B0[{i}][{j}] = {}",
                m.B0[(i, j)]
            );
        }
    }
    // Directionally unstable: poles 0, −1.0999, +0.6627.
    let mut p: Vec<f64> = m.A.complex_eigenvalues().iter().map(|z| z.re).collect();
    p.sort_by(f64::total_cmp);
    // MODEL.md gives them to about four digits.
    assert!(
        close(p[0], -1.0999, 5e-4) && close(p[1], 0.0, 1e-12) && close(p[2], 0.6627, 1e-4),
        "{p:?}"
    );
}

#[test]
fn six_hz_discrete_model_matches_check_values() {
    let d = discretize(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: 6.0,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap();
    assert!(close(d.period, 2.0 / 3.0, 1e-15));
    let a = [
        [0.945905, -0.308014, 0.0],
        [-0.921510, 1.089901, 0.0],
        [-0.313508, 0.679840, 1.0],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                close(d.A_d[(i, j)], a[i][j], 1e-6),
                "A_d[{i}][{j}] = {}",
                d.A_d[(i, j)]
            );
        }
    }
    for (i, (b, dd)) in [
        (3.812815, -0.009831),
        (-3.379587, 0.083861),
        (-0.948127, 0.057512),
    ]
    .into_iter()
    .enumerate()
    {
        assert!(close(d.B_d[i], b, 1e-6), "B_d[{i}] = {}", d.B_d[i]);
        assert!(close(d.d[i], dd, 1e-6), "d[{i}] = {}", d.d[i]);
    }
}

#[test]
fn fast_route_equals_one_exponential_over_t_star() {
    let fins = FinData::default();
    for (f, dcg, ns) in [
        (6.0, 0.0, 4),
        (8.0, 0.15, 4),
        (2.0, -0.3, 1),
        (12.0, 0.25, 8),
        (5.5, 0.1, 3),
    ] {
        let fast = discretize(
            &plant(),
            &fins,
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: dcg,
            },
        )
        .unwrap();
        let direct = discretize_direct(
            &plant(),
            &fins,
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: dcg,
            },
        )
        .unwrap();
        let scale = direct.B_d.norm() + direct.d.norm();
        assert!(
            (fast.A_d - direct.A_d).norm() < 1e-12 * direct.A_d.norm(),
            "A_d at {f} Hz"
        );
        assert!(
            (fast.B_d - direct.B_d).norm() < 1e-11 * scale,
            "B_d at {f} Hz: {} vs {}",
            fast.B_d,
            direct.B_d
        );
        assert!((fast.d - direct.d).norm() < 1e-11 * scale, "d at {f} Hz");
    }
}

/// ∫₀^{T*} e^{A(T*−s)} B0 [F_y(s), M_z(s)]ᵀ ds by composite 8-point Gauss–Legendre on 100
/// panels per fin period, with e^{A(T*−s)} from the plain matrix exponential.
fn quadrature(freq: f64, ns: u32, dcg: f64, beta_part: bool) -> Vector3<f64> {
    const X: [f64; 4] = [
        0.1834346424956498,
        0.525532409916329,
        0.7966664774136267,
        0.9602898564975363,
    ];
    const W: [f64; 4] = [
        0.362683783378362,
        0.3137066458778873,
        0.2223810344533745,
        0.1012285362903763,
    ];
    let m = plant();
    let fins = FinData::default();
    let pair = fins.pair(dcg);
    let (fr, mo) = if beta_part {
        (&pair.force_b, &pair.moment_b)
    } else {
        (&pair.force_c, &pair.moment_c)
    };
    let t_star = ns as f64 / freq;
    let panels = 100 * ns as usize;
    let h = t_star / panels as f64;
    let omega = 2.0 * PI * freq;
    let mut acc = Vector3::zeros();
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in X.iter().zip(W) {
            for s in [mid - 0.5 * h * x, mid + 0.5 * h * x] {
                let phi = basis(fins.harmonics(), omega, s);
                let u = Vector2::new(
                    phi.iter().zip(fr).map(|(a, b)| a * b).sum(),
                    phi.iter().zip(mo).map(|(a, b)| a * b).sum(),
                );
                let e: Matrix3<f64> = expm(&(m.A * (t_star - s))).unwrap();
                acc += e * m.B0 * u * (0.5 * h * w);
            }
        }
    }
    acc
}

#[test]
fn exact_b_and_d_equal_fine_quadrature_of_their_integrals() {
    for (f, dcg, ns) in [(6.0, 0.0, 4), (8.0, 0.15, 4), (3.0, -0.25, 2)] {
        let d = discretize(
            &plant(),
            &FinData::default(),
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: dcg,
            },
        )
        .unwrap();
        let qb = quadrature(f, ns, dcg, true);
        let qd = quadrature(f, ns, dcg, false);
        assert!(
            (d.B_d - qb).norm() < 1e-10 * qb.norm(),
            "B_d {} vs {}",
            d.B_d,
            qb
        );
        assert!((d.d - qd).norm() < 1e-9 * qb.norm(), "d {} vs {}", d.d, qd);
        let e: Matrix3<f64> = expm(&(plant().A * d.period)).unwrap();
        assert!((d.A_d - e).norm() < 1e-13);
    }
}

#[test]
fn b_and_d_are_affine_in_dcg_and_periods_compose() {
    let map = PeriodMap::new(&plant(), &FinData::default(), 7.0).unwrap();
    let at = |dcg: f64| map.discrete(3, dcg).unwrap();
    let (a, b, c) = (at(-0.2), at(0.1), at(0.4));
    // Equally spaced d_cg: the middle value is the mean.
    assert!(((a.B_d + c.B_d) * 0.5 - b.B_d).norm() < 1e-13 * b.B_d.norm());
    assert!(((a.d + c.d) * 0.5 - b.d).norm() < 1e-13 * b.B_d.norm());
    // Two samples of n_s = 3 equal one of n_s = 6 with β held: A² , A B + B, A d + d.
    let six = map.discrete(6, 0.1).unwrap();
    assert!((b.A_d * b.A_d - six.A_d).norm() < 1e-13);
    assert!((b.A_d * b.B_d + b.B_d - six.B_d).norm() < 1e-12 * six.B_d.norm());
    assert!((b.A_d * b.d + b.d - six.d).norm() < 1e-12 * six.B_d.norm());
}

#[test]
fn invalid_design_points_are_errors_naming_the_field() {
    let fins = FinData::default();
    let err = discretize(
        &plant(),
        &fins,
        OperatingPoint {
            freq: 6.0,
            n_s: 0,
            d_cg: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("n_s") && err.contains('0'), "{err}");
    let err = discretize(
        &plant(),
        &fins,
        OperatingPoint {
            freq: -1.0,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("freq") && err.contains("-1"), "{err}");
    let err = discretize(
        &plant(),
        &fins,
        OperatingPoint {
            freq: f64::NAN,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("freq") && err.contains("NaN"), "{err}");
    let mut bad = fins.clone();
    bad.m_b.pop();
    let err = discretize(
        &plant(),
        &bad,
        OperatingPoint {
            freq: 6.0,
            n_s: 4,
            d_cg: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("fins.m_b"), "{err}");
    let v = bauv::Vehicle {
        y_vdot: 30.0,
        ..bauv::Vehicle::default()
    };
    let err = v.model().unwrap_err().to_string();
    assert!(
        err.contains("vehicle.y_vdot") && err.contains("30"),
        "{err}"
    );
    let v = bauv::Vehicle {
        iz: f64::INFINITY,
        ..bauv::Vehicle::default()
    };
    assert!(v.model().unwrap_err().to_string().contains("vehicle.iz"));
}

#[test]
fn harmonic_routes_agree_and_resonance_falls_back_to_the_exponential() {
    use bauv::discretize::{harmonic_by_exponential, harmonic_by_resolvent};
    let m = plant();
    for f in [0.5, 3.0, 8.0, 40.0] {
        let tf = 1.0 / f;
        let phi = expm(&(m.A * tf)).unwrap();
        for h in 1..=4 {
            let w = 2.0 * PI * f * h as f64;
            let a = harmonic_by_resolvent(&m, &phi, w).unwrap();
            let b = harmonic_by_exponential(&m, w, tf).unwrap();
            for j in 0..2 {
                let scale = b[j].0.norm() + b[j].1.norm();
                assert!(
                    (a[j].0 - b[j].0).norm() < 1e-12 * scale
                        && (a[j].1 - b[j].1).norm() < 1e-12 * scale,
                    "{f} Hz h = {h}"
                );
            }
        }
    }
    // A plant with an undamped mode at exactly 2 × 5 Hz: the second harmonic resonates.
    let w = 2.0 * PI * 10.0;
    let resonant = bauv::YawModel {
        A: Matrix3::new(0.0, w, 0.0, -w, 0.0, 0.0, 0.0, 1.0, 0.0),
        B0: m.B0,
    };
    let phi = expm(&(resonant.A * 0.2)).unwrap();
    assert!(harmonic_by_resolvent(&resonant, &phi, w).is_none());
    let fast = discretize(
        &resonant,
        &FinData::default(),
        OperatingPoint {
            freq: 5.0,
            n_s: 2,
            d_cg: 0.1,
        },
    )
    .unwrap();
    let direct = discretize_direct(
        &resonant,
        &FinData::default(),
        OperatingPoint {
            freq: 5.0,
            n_s: 2,
            d_cg: 0.1,
        },
    )
    .unwrap();
    assert!((fast.B_d - direct.B_d).norm() < 1e-11 * direct.B_d.norm());
    assert!((fast.d - direct.d).norm() < 1e-11 * direct.B_d.norm());
}
