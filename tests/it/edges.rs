//! The edges of the design space (issue 10): every design point that was refused, accepted
//! wrongly or analysed from a broken model, with its expected status and, where a stabilizing
//! solution exists, the gain checked by the Riccati residual and closed-loop stability.

use bauv::analysis::{DesignPoint, DesignSpec};
use bauv::control::inverse::InverseFailure;
use bauv::control::lqr::{self, LqrWeights};
use bauv::riccati::{DareFailure, solve_dare, spectral_radius};
use bauv::transfer::ZeroLocation;
use nalgebra::{Matrix1, Matrix4, SMatrix, Vector4};
use proptest::prelude::*;

fn spec(freq: f64, d_cg: f64, n_s: u32, q: Option<[f64; 4]>, mu: Option<f64>) -> DesignSpec {
    let d = LqrWeights::default();
    DesignSpec {
        freq,
        d_cg,
        n_s,
        weights: LqrWeights {
            q: q.unwrap_or(d.q),
            mu: mu.unwrap_or(d.mu),
        },
        ..DesignSpec::default()
    }
}

/// Backward error of P for (A, B, Q, R), recomputed here from the plain formula.
fn backward_error<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, 1>,
    q: &SMatrix<f64, N, N>,
    r: f64,
    p: &SMatrix<f64, N, N>,
) -> f64 {
    let btp = b.transpose() * p;
    let k = (btp * a) / (r + (btp * b)[0]);
    let atpa = a.transpose() * p * a;
    let atpbk = a.transpose() * p * b * k;
    let res = atpa - p - atpbk + q;
    res.norm() / (q.norm() + p.norm() + atpa.norm() + atpbk.norm())
}

/// Asserts a certified stabilizing design and returns its spectral radius.
fn stabilizing(point: &DesignPoint, spec: &DesignSpec) -> f64 {
    let d = point
        .lqr
        .as_ref()
        .unwrap_or_else(|e| panic!("{spec:?}: {e}"));
    let (aa, ba) = lqr::augment(&point.model);
    let rho = spectral_radius(&(aa - ba * d.gain));
    assert!(rho < 1.0, "closed-loop spectral radius {rho}");
    assert!((rho - d.spectral_radius()).abs() < 1e-9);
    let q = Matrix4::from_diagonal(&Vector4::from(spec.weights.q));
    let be = backward_error(&aa, &ba, &q, spec.weights.mu, &d.P);
    assert!(be < 1e-7, "backward error {be:e}");
    // The gain is the one of P, to what P's backward error allows: next to a zero just
    // outside z = 1, P is huge and BᵀPA cancels, so a relative error η of P moves the gain
    // by η |Bᵀ||P||A| / (μ + BᵀPB), far more than η‖K‖ (the gain is certified on its own).
    let btp = ba.transpose() * d.P;
    let s = spec.weights.mu + (btp * ba)[0];
    let k = (btp * aa) / s;
    let floor = be.max(f64::EPSILON) * (ba.abs().transpose() * d.P.abs() * aa.abs()).norm() / s;
    assert!(
        (k - d.gain).norm() <= 1e-6 * d.gain.norm() + floor,
        "{k} vs {}",
        d.gain
    );
    rho
}

fn analyze(s: &DesignSpec) -> DesignPoint {
    s.analyze().expect("valid design point")
}

#[test]
fn zero_just_outside_one_at_long_sample_period() {
    let s = spec(1.0, 0.4079345607096842, 12, None, None);
    let p = analyze(&s);
    assert!((p.transfer.max_zero_modulus() - 1.117).abs() < 1e-3);
    let rho = stabilizing(&p, &s);
    assert!((rho - 0.895).abs() < 1e-3, "ρ = {rho}");
}

#[test]
fn zero_at_1_053_with_spread_weights() {
    let s = spec(1.0, 0.41, 7, Some([0.01, 5.0, 300.0, 2000.0]), Some(0.07));
    let p = analyze(&s);
    stabilizing(&p, &s);
}

#[test]
fn nearly_unreachable_integrator_is_not_called_unreachable() {
    let s = spec(
        1.0,
        0.4179,
        12,
        Some([0.01, 5.0, 300.0, 2000.0]),
        Some(0.07),
    );
    let p = analyze(&s);
    let z = p.transfer.max_zero_modulus();
    let rho = stabilizing(&p, &s);
    // The optimal loop mirrors the zero just outside the circle: a pole at 1/z.
    assert!((rho - 1.0 / z).abs() < 1e-6, "ρ = {rho}, 1/z = {}", 1.0 / z);
}

#[test]
fn zero_within_5e_5_of_one_at_the_paper_frequency() {
    let s = spec(8.0, 0.4178345607096842, 4, None, None);
    let p = analyze(&s);
    let z = p.transfer.max_zero_modulus();
    assert!((z - 1.0000452).abs() < 1e-7, "zero {z}");
    let rho = stabilizing(&p, &s);
    assert!((rho - 0.999955).abs() < 1e-6, "ρ = {rho}");
}

#[test]
fn cheap_control_and_long_sample_period() {
    for s in [
        spec(1.0, -0.5, 12, None, Some(1e-4)),
        spec(8.0, 0.15, 4, None, Some(1e-12)),
    ] {
        let p = analyze(&s);
        stabilizing(&p, &s);
    }
}

#[test]
fn residual_relative_to_p_is_not_the_acceptance_test() {
    // ‖Res‖/‖P‖ is about 4e-8 here (P spans many orders), the backward error is tiny.
    let s = spec(1.0, 0.16655116949627974, 12, None, None);
    let p = analyze(&s);
    stabilizing(&p, &s);
}

#[test]
fn weights_blind_to_the_unit_circle_modes_are_refused_with_the_mode() {
    let s = spec(1.0, -0.5, 12, Some([0.0; 4]), None);
    let p = analyze(&s);
    let err = p.lqr.unwrap_err();
    assert!(
        matches!(err, DareFailure::NotDetectable { re, modulus, .. }
            if (re - 1.0).abs() < 1e-6 && (modulus - 1.0).abs() < 1e-6),
        "{err:?}"
    );
    assert!(err.to_string().contains("not observable through Q"));
}

#[test]
fn zero_within_rounding_of_minus_one_is_on_the_circle() {
    // True zero −1.0000000000000002. The numerator's coefficients gave −0.99999999867, whose
    // error exceeded the 1e-9 unit-circle band (undecided); the zero dynamics' eigenvalues
    // keep the digits (−0.99999999999973, within 1e-12 of the zero of the rounded A_d, B_d,
    // −0.9999999999998055 at 60 digits), so the zero is decided: on the circle, and the
    // inverse design says so.
    let p = analyze(&spec(1.0, 0.5080226799846833, 12, None, None));
    let locs = p.transfer.locations();
    let i = p
        .transfer
        .zeros
        .iter()
        .position(|z| (z.re + 1.0).abs() < 1e-6)
        .unwrap();
    let bound = p.transfer.zero_bounds[i];
    let err = (p.transfer.zeros[i].re + 0.9999999999998055).abs();
    assert!(
        err < 1e-12 && bound >= err && bound < 1e-9,
        "bound {bound:e}, error {err:e}"
    );
    assert_eq!(locs[i], ZeroLocation::OnCircle);
    assert!(!p.transfer.is_minimum_phase());
    assert!(matches!(
        p.inverse,
        Err(InverseFailure::ZeroOnUnitCircle { .. })
    ));
}

/// Long samples: the zeros of the rounded discrete model agree with its 60-digit zeros to
/// about 1e-12 (the numerator's coefficients lost five digits more), inside their bounds.
#[test]
fn long_sample_zeros_keep_their_digits() {
    // T* = 16.7 s (f = 0.657 Hz, n_s = 11); 60-digit zeros of this A_d, B_d.
    let p = analyze(&spec(
        0.6573810490232728,
        -0.10470131754680106,
        11,
        None,
        None,
    ));
    let truth = [-9.952015953835447, -0.0029347328972396764];
    for t in truth {
        let (i, z) = p
            .transfer
            .zeros
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1.re - t).abs().total_cmp(&(b.1.re - t).abs()))
            .unwrap();
        let err = (z - nalgebra::Complex::new(t, 0.0)).norm();
        let bound = p.transfer.zero_bounds[i];
        assert!(
            err < 1e-11 && err <= bound && bound < 1e-8,
            "{z}: error {err:e}, bound {bound:e}"
        );
        // The Rosenbrock matrix [A − zI, B; c, 0] is singular at the computed zero, to
        // rounding: its smallest singular value over its largest.
        let (a, b) = (&p.model.A_d, &p.model.B_d);
        let r = nalgebra::Matrix4::from_fn(|i, j| match (i, j) {
            (3, 3) => 0.0,
            (3, j) => {
                if j == 2 {
                    1.0
                } else {
                    0.0
                }
            }
            (i, 3) => b[i],
            (i, j) => a[(i, j)] - if i == j { z.re } else { 0.0 },
        });
        let sv = r.singular_values();
        let ratio = sv.min() / sv.max();
        assert!(ratio < 1e-14, "σ_min/σ_max = {ratio:e} at {z}");
    }
}

#[test]
fn zero_bounds_are_tiny_at_the_paper_points_and_verdicts_unchanged() {
    for (f, d) in [(6.0, 0.0), (6.0, 0.15), (8.0, 0.0), (8.0, 0.15)] {
        let p = analyze(&spec(f, d, 4, None, None));
        for (z, b) in p.transfer.zeros.iter().zip(&p.transfer.zero_bounds) {
            assert!(*b < 1e-12, "{f} Hz {d} m: zero {z} bound {b:e}");
            // G vanishes at the zero to within its bound.
            let n = bauv::poly::eval(&p.transfer.numerator, *z).norm();
            assert!(n < 1e-12, "n({z}) = {n:e}");
        }
        assert_eq!(
            p.summary(&LqrWeights::default()).phase_verdict,
            "nonminimum_phase"
        );
    }
}

#[test]
fn broken_models_are_errors_that_name_the_input() {
    for (s, field) in [
        (spec(0.001, 0.0, 4, None, None), "`freq`"),
        (spec(8.0, 0.0, 99999, None, None), "`n_s`"),
        (spec(8.0, 0.0, 1000, None, None), "`n_s`"),
        (spec(8.0, 1e160, 4, None, None), "`d_cg`"),
        (spec(8.0, 1e308, 4, None, None), "`d_cg`"),
        (spec(8.0, 0.0, 4, Some([1e308; 4]), None), "`q[0]`"),
    ] {
        let e = s.analyze().unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
        assert!(!e.contains("NaN") && !e.contains("inf "), "{e}");
        assert!(e.len() < 200, "{e}");
    }
}

#[test]
fn non_finite_data_is_a_status_and_nothing_hangs() {
    let a = Matrix4::<f64>::identity() * 2.0;
    let b = Vector4::new(1.0, f64::INFINITY, 0.0, 0.0);
    let err = solve_dare(&a, &b, &Matrix4::identity(), &Matrix1::new(1.0)).unwrap_err();
    assert_eq!(err, DareFailure::NonFinite { matrix: "B" });
    let q = Matrix4::identity() * 1e308;
    let b = Vector4::new(1.0, 1.0, 1.0, 1.0);
    // Huge but finite weights: scaled, never overflow into the PBH tests.
    let a = Matrix4::from_diagonal(&Vector4::new(0.5, 0.6, 0.7, 1.5));
    let r = solve_dare(&a, &b, &q, &Matrix1::new(1e300));
    match r {
        Ok(sol) => assert!(sol.spectral_radius() < 1.0),
        Err(e) => assert_eq!(e, DareFailure::NonFinite { matrix: "P" }),
    }
    // Ratios in range: P is finite.
    let sol = solve_dare(&a, &b, &(q * 1e-200), &Matrix1::new(1e100)).unwrap();
    assert!(sol.spectral_radius() < 1.0);
}

#[test]
fn failure_reasons_never_print_nan_or_inf() {
    let texts = [
        DareFailure::NoConvergence {
            spectral_radius: f64::INFINITY,
            residual: f64::INFINITY,
        }
        .to_string(),
        DareFailure::NoConvergence {
            spectral_radius: 1.2,
            residual: f64::NAN,
        }
        .to_string(),
    ];
    for t in texts {
        assert!(!t.contains("NaN") && !t.contains("inf"), "{t}");
    }
}

#[test]
fn walking_the_zero_through_one_from_both_sides() {
    // 8 Hz, n_s = 4: the positive zero crosses z = 1 near d_cg = 0.41783; locate it.
    let zero = |d: f64| {
        analyze(&spec(8.0, d, 4, None, None))
            .transfer
            .zeros
            .iter()
            .filter(|z| z.re > 0.0)
            .map(|z| z.re)
            .fold(f64::NAN, f64::max)
    };
    let (mut lo, mut hi) = (0.40, 0.43);
    assert!(zero(lo) > 1.0 && zero(hi) < 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if zero(mid) > 1.0 { lo = mid } else { hi = mid }
    }
    let crossing = 0.5 * (lo + hi);
    for k in [2, 3, 4, 5, 6] {
        for side in [-1.0, 1.0] {
            let d = crossing + side * 10f64.powi(-k);
            let s = spec(8.0, d, 4, None, None);
            let p = analyze(&s);
            if k >= 5 {
                // Within ~1e-5 of the crossing the careful path may not certify the gain;
                // it then says so, and never returns a gain that does not stabilize.
                match &p.lqr {
                    Ok(d) => assert!(d.spectral_radius() < 1.0),
                    Err(e) => assert!(!e.to_string().contains("NaN")),
                }
                continue;
            }
            let z = p.transfer.max_zero_modulus();
            let rho = stabilizing(&p, &s);
            if side < 0.0 {
                // Outside: the loop keeps the mirror image 1/z, the slowest pole.
                assert!(
                    (rho - 1.0 / z).abs() < 1e-6,
                    "d_cg {d}: ρ {rho}, 1/z {}",
                    1.0 / z
                );
            }
        }
    }
}

fn random_problem(
    seed: &[f64],
    log_q: &[f64; 4],
    log_mu: f64,
) -> (Matrix4<f64>, Vector4<f64>, Matrix4<f64>, Matrix1<f64>) {
    let mut it = seed.iter().copied().cycle();
    let a = Matrix4::from_fn(|_, _| it.next().unwrap() * 0.9);
    let b = Vector4::from_fn(|_, _| it.next().unwrap() + 0.1);
    let q = Matrix4::from_diagonal(&Vector4::from_fn(|i, _| 10f64.powf(log_q[i])));
    (a, b, q, Matrix1::new(10f64.powf(log_mu)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    #[test]
    fn random_stabilizable_systems_with_spread_weights(
        seed in prop::collection::vec(-1.0f64..1.0, 20),
        log_q in prop::array::uniform4(-8.0f64..8.0),
        log_mu in -12.0f64..16.0,
    ) {
        let (a, b, q, r) = random_problem(&seed, &log_q, log_mu);
        // Generic B reaches every mode; Q > 0 sees every mode.
        let sol = solve_dare(&a, &b, &q, &r).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let rho = spectral_radius(&(a - b * sol.K));
        prop_assert!(rho < 1.0, "ρ = {}", rho);
        let be = backward_error(&a, &b, &q, r[0], &sol.P);
        prop_assert!(be < 1e-9, "backward error {:e}", be);
        prop_assert!(sol.backward_error < 1e-9);
    }
}

/// Issue 22's reproducers of the LQR design, each with its expected status and, where a gain
/// is returned, the gain against a 60-digit solution for the same discrete model
/// (`tests/data/dare_reference.py`).
#[test]
fn issue_22_reproducers_have_their_expected_status_and_value() {
    struct Case {
        spec: DesignSpec,
        want: Option<[f64; 4]>,
        rho: f64,
        tol: f64,
    }
    let cases = [
        // The band on the z > 1 side of d₁: was off by 1.7e-4 relative.
        Case {
            spec: spec(8.0, 0.4178345607096842, 4, None, None),
            want: Some([
                -4659.4145412006255,
                1038.8289439381172,
                -2248.05820696352,
                0.0508276851782561,
            ]),
            rho: 0.999954777913,
            tol: 1e-10,
        },
        // Was refused ("spectral radius 1.000025"); ρ = 1 − 2.5e-5, well conditioned.
        Case {
            spec: spec(8.0, 0.41787832657716517, 4, None, None),
            want: Some([
                -8285.059891255481,
                1846.8698538305885,
                -3997.576572931049,
                0.050822542169510355,
            ]),
            rho: 0.999974572408,
            tol: 1e-9,
        },
        // The isolated false refusal ("spectral radius 1.449624").
        Case {
            spec: spec(
                0.7713220297170393,
                -0.5864812175580855,
                15,
                Some([
                    0.034111645806005404,
                    13.841285449545868,
                    0.004715393535317164,
                    0.06925582915344107,
                ]),
                Some(0.011720530549451177),
            ),
            want: Some([
                0.01932747876382203,
                -0.012785688600182463,
                -6.568617216635382e-09,
                1.8744622317262953e-09,
            ]),
            rho: 0.485743811552,
            tol: 1e-13,
        },
        // A long sample (T* = 16.7 s): ρ was 0.380421.
        Case {
            spec: spec(0.6573810490232728, -0.10470131754680106, 11, None, None),
            want: Some([
                0.05314783290479649,
                -0.03515890957032687,
                -1.3350951323671333e-07,
                3.882618768621919e-08,
            ]),
            rho: 0.381184692091,
            tol: 1e-12,
        },
        // Was off by 2.1e-2. The exact loop has ρ = 0.999983932722; P is about 1e21 here
        // and the double-double path bounds its gain only to 2.6e-6: refused, with the bound.
        Case {
            spec: spec(
                2.0,
                0.4178990793707609,
                1,
                Some([0.01, 5.0, 300.0, 2000.0]),
                Some(0.07),
            ),
            // Refused by the Newton–Hewer path (bound 2.6e-6); the return-difference route
            // certifies it (tests/data/dare_reference.py, 60 digits).
            want: Some([
                -59948.63763628759,
                13362.072929553184,
                -28926.7416778743,
                0.2323847351289291,
            ]),
            rho: 0.999983932722,
            tol: 1e-13,
        },
    ];
    for c in &cases {
        let point = analyze(&c.spec);
        let s = point.summary(&c.spec.weights);
        match (&c.want, &point.lqr) {
            (Some(want), Ok(d)) => {
                assert_eq!(s.lqr.status, "stabilizing", "{:?}", c.spec);
                let kmax = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                let err = (0..4)
                    .map(|j| (d.gain[j] - want[j]).abs())
                    .fold(0.0, f64::max)
                    / kmax;
                assert!(err <= c.tol, "{:?}: error {err:e}", c.spec);
                let bound = s.lqr.gain_error_bound.unwrap();
                assert!(
                    err <= 10.0 * bound,
                    "{:?}: error {err:e}, bound {bound:e}",
                    c.spec
                );
                // The slowest pole moves with K (next to d₁ by about 1e4 times K's relative
                // error): the loop of the returned gain, within that of the exact one.
                let drho = (d.spectral_radius() - c.rho).abs();
                assert!(drho < 1e-10 + 1e5 * err, "{:?}: ρ off by {drho:e}", c.spec);
            }
            (None, Err(e)) => {
                let DareFailure::Uncertain {
                    spectral_radius,
                    gain_error,
                } = e
                else {
                    panic!("{:?}: {e:?}", c.spec);
                };
                assert!(*spectral_radius < 1.0 && (spectral_radius - c.rho).abs() < 1e-5);
                assert!(*gain_error > 1e-6 && *gain_error < 1e-4, "{gain_error:e}");
                assert!(e.to_string().contains("relative error is only bounded by"));
            }
            (want, got) => panic!("{:?}: expected {want:?}, got {got:?}", c.spec),
        }
    }
}

#[test]
fn a_loop_too_close_to_the_unit_circle_withholds_its_margins_not_its_stability() {
    // 7e-10 from d₁ the LQR gain is about 3e8 and its closed loop stable with ρ = 1 − 4.3e-10;
    // the Schur–Cohn test on D + N in double precision cannot resolve that loop. The margins
    // are withheld with the design's ρ, the loop stays stable, and no delay margin is given.
    let o = crate::common::bauv(&[
        "analyze",
        "--json",
        "--freq",
        "6",
        "--dcg",
        "0.41793456",
        "--ns",
        "4",
    ]);
    assert_eq!(crate::common::code(&o), 0, "{}", crate::common::stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&crate::common::stdout(&o)).unwrap();
    assert_eq!(j["lqr"]["status"], "stabilizing");
    let rho = j["lqr"]["spectral_radius"].as_f64().unwrap();
    assert!(rho < 1.0 && rho > 1.0 - 1e-9, "{rho}");
    let m = &j["margins"];
    assert_eq!(m["closed_loop_stable"], true);
    assert_eq!(
        m["unavailable"]["unresolved"]["spectral_radius"].as_f64(),
        Some(rho)
    );
    assert!(m["phase_margin_deg"].is_null() && m["delay_margin_s"].is_null());
    assert!(
        j["sampled_delay_margin"].is_null(),
        "{}",
        j["sampled_delay_margin"]
    );
    let o = crate::common::bauv(&["analyze", "--freq", "6", "--dcg", "0.41793456", "--ns", "4"]);
    let text = crate::common::stdout(&o);
    assert!(
        text.contains("margins unavailable: the closed loop's spectral radius is 0.99999999957"),
        "{text}"
    );
    assert!(!text.contains("closed loop unstable"), "{text}");
}
