//! The DARE solver: residuals, stability, agreement with value iteration, failure statuses.

use crate::common;

use bauv::riccati::{DareFailure, solve_dare, spectral_radius};
use nalgebra::{Const, DimMin, Matrix1, Matrix2, SMatrix, Vector2};
use proptest::prelude::*;

/// The Riccati difference equation iterated to its fixed point: an independent route to the
/// stabilizing solution when Q > 0.
fn value_iteration<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> SMatrix<f64, N, N> {
    let mut p = *q;
    for _ in 0..200_000 {
        let btp = b.transpose() * p;
        let k = (r + btp * b).try_inverse().unwrap() * btp * a;
        let next = a.transpose() * p * a - a.transpose() * p * b * k + q;
        let next = (next + next.transpose()) * 0.5;
        if (next - p).norm() <= 1e-15 * next.norm() {
            return next;
        }
        p = next;
    }
    p
}

#[test]
fn paper_cases_have_tiny_residuals_and_stable_loops() {
    for (f, d) in [(6.0, 0.0), (6.0, 0.15), (8.0, 0.0), (8.0, 0.15)] {
        let p = common::point(f, d, 4);
        let lqr = p.lqr.as_ref().unwrap();
        assert!(
            lqr.riccati_residual < 1e-12,
            "{f} Hz {d} m: residual {}",
            lqr.riccati_residual
        );
        assert!(lqr.spectral_radius() < 1.0);
        // Closed-loop poles are those of A_a − B_a K, recomputed here.
        let (aa, ba) = bauv::control::lqr::augment(&p.model);
        let rho = spectral_radius(&(aa - ba * lqr.gain));
        assert!((rho - lqr.spectral_radius()).abs() < 1e-9);
    }
    // MODEL.md §4 check value at 6 Hz, d_cg = 0.
    let k = common::point(6.0, 0.0, 4).lqr.unwrap().gain;
    for (got, want) in k.iter().zip([0.284009, -0.384639, -0.395810, 0.099261]) {
        assert!((got - want).abs() < 1e-6, "K = {k}");
    }
}

fn random_system<const N: usize, const M: usize>(
    seed: &[f64],
) -> (
    SMatrix<f64, N, N>,
    SMatrix<f64, N, M>,
    SMatrix<f64, N, N>,
    SMatrix<f64, M, M>,
) {
    let mut it = seed.iter().copied().cycle();
    let mut next = || it.next().unwrap();
    // Spectral radius up to ~1.8: often unstable.
    let a = SMatrix::<f64, N, N>::from_fn(|_, _| next() * 1.8 / (N as f64).sqrt());
    let b = SMatrix::<f64, N, M>::from_fn(|_, _| next());
    let lq = SMatrix::<f64, N, N>::from_fn(|_, _| next());
    let q = lq * lq.transpose() + SMatrix::<f64, N, N>::identity() * 0.05;
    let lr = SMatrix::<f64, M, M>::from_fn(|_, _| next());
    let r = lr * lr.transpose() + SMatrix::<f64, M, M>::identity() * 0.1;
    (a, b, q, r)
}

fn check_random<const N: usize, const M: usize>(seed: &[f64])
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    let (a, b, q, r) = random_system::<N, M>(seed);
    let sol = solve_dare(&a, &b, &q, &r).expect("random systems are stabilizable");
    // A draw with zeros in B can be all but unstabilizable (condition 1e21 in the saved
    // case): there the residual, relative to ‖P‖ of 10⁷, is held to 1e-8.
    let tol = if sol.condition.is_some_and(|c| c > 1e15) {
        1e-8
    } else {
        1e-10
    };
    assert!(
        sol.residual < tol,
        "{N}×{M}: residual {} (condition {:?})",
        sol.residual,
        sol.condition
    );
    assert!(sol.spectral_radius() < 1.0);
    let vi = value_iteration(&a, &b, &q, &r);
    assert!(
        (sol.P - vi).norm() <= 1e-7 * vi.norm(),
        "P {} vs {}",
        sol.P,
        vi
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn random_stabilizable_systems(seed in prop::collection::vec(-1.0f64..1.0, 40)) {
        check_random::<2, 1>(&seed);
        check_random::<3, 1>(&seed);
        check_random::<4, 2>(&seed);
        check_random::<5, 2>(&seed);
    }
}

#[test]
fn unreachable_unstable_mode_is_reported() {
    let a = Matrix2::new(1.5, 0.0, 0.0, 0.5);
    let b = Vector2::new(0.0, 1.0);
    let err = solve_dare(&a, &b, &Matrix2::identity(), &Matrix1::new(1.0)).unwrap_err();
    assert!(
        matches!(err, DareFailure::NotStabilizable { re, .. } if (re - 1.5).abs() < 1e-12),
        "{err:?}"
    );
    assert!(err.to_string().contains("not reachable"));
}

#[test]
fn the_paper_plant_with_a_zero_at_one_cannot_hold_a_set_point() {
    // A plant zero at z = 1 cancels the integrator: the augmented pair loses stabilizability.
    let mut m = common::model(8.0, 0.0, 4);
    // adj(I − A_d) = v wᵀ with wᵀ(I − A_d) = 0, so B_d = (I − A_d) u gives n(1) = 0.
    let u = nalgebra::Vector3::new(0.3, -0.2, 0.0);
    m.B_d = (nalgebra::Matrix3::identity() - m.A_d) * u;
    let tf = bauv::PulseTransfer::new(&m);
    let n1 = bauv::poly::eval(&tf.numerator, nalgebra::Complex::new(1.0, 0.0)).norm();
    assert!(n1 < 1e-12, "numerator at z = 1: {n1}");
    let err = bauv::control::lqr::design(&m, &Default::default()).unwrap_err();
    assert!(
        matches!(err, DareFailure::NotStabilizable { re, .. } if (re - 1.0).abs() < 1e-6),
        "{err:?}"
    );
}

#[test]
fn weights_blind_to_an_unstable_mode_still_give_the_stabilizing_solution() {
    // Scalar a = 2, b = 1, q = 0, r = 1: p = 0 and p = 3 both solve; only p = 3 stabilizes.
    let sol = solve_dare(
        &Matrix1::new(2.0),
        &Matrix1::new(1.0),
        &Matrix1::new(0.0),
        &Matrix1::new(1.0),
    )
    .unwrap();
    assert!((sol.P[0] - 3.0).abs() < 1e-12, "P = {}", sol.P);
    assert!((sol.K[0] - 1.5).abs() < 1e-12);
    // The paper plant with Q weighting only x_I still has a stabilizing design.
    let m = common::model(8.0, 0.0, 4);
    let w = bauv::control::lqr::LqrWeights {
        q: [0.0, 0.0, 0.0, 1.0],
        mu: 1.0,
    };
    let d = bauv::control::lqr::design(&m, &w).unwrap();
    assert!(d.spectral_radius() < 1.0 && d.riccati_residual < 1e-10);
}

#[test]
fn unweighted_mode_on_the_unit_circle_is_reported() {
    // a = 1 (on the circle), q = 0: the optimal gain is zero and leaves the pole at 1.
    let err = solve_dare(
        &Matrix1::new(1.0),
        &Matrix1::new(1.0),
        &Matrix1::new(0.0),
        &Matrix1::new(1.0),
    )
    .unwrap_err();
    assert!(matches!(err, DareFailure::NotDetectable { .. }), "{err:?}");
    let err = solve_dare(
        &Matrix1::new(2.0),
        &Matrix1::new(1.0),
        &Matrix1::new(1.0),
        &Matrix1::new(-1.0),
    )
    .unwrap_err();
    assert_eq!(err, DareFailure::IndefiniteR);
}

/// Next to the stabilizability line (11.196 Hz, d_cg = 0.16734 m, n_s = 1: a zero of G(z)
/// 1 mm from cancelling the unstable pole, |K| ≈ 6000) the DARE goes through the careful
/// path. Its gain must match the stabilizing solution computed independently in 60-digit
/// arithmetic (Hewer's iteration with an exact Kronecker solve, mpmath; rounded to double here) for these exact
/// matrices, to near double precision.
#[test]
fn a_gain_next_to_the_stabilizability_line_matches_a_60_digit_solution() {
    let a_d = [
        [0.9733498275469031, -0.04427584166466648, 0.0],
        [-0.13246354381962805, 0.9940487074202083, 0.0],
        [-0.005951293956594061, 0.08900713463139917, 1.0],
    ];
    let b_d = [0.47213427191549057, 0.7188245187200086, 0.03755310007736817];
    let mut a = SMatrix::<f64, 4, 4>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            a[(i, j)] = a_d[i][j];
        }
    }
    a[(3, 2)] = -1.0;
    a[(3, 3)] = 1.0;
    let b = SMatrix::<f64, 4, 1>::new(b_d[0], b_d[1], b_d[2], 0.0);
    let q = SMatrix::<f64, 4, 4>::identity() * 1000.0;
    let r = Matrix1::new(1.5);
    let reference = [
        -5801.093322221239,
        3814.1213067043395,
        -36.71277790528524,
        0.8990833511476582,
    ];
    let sol = solve_dare(&a, &b, &q, &r).expect("a stabilizing solution");
    for (j, want) in reference.iter().enumerate() {
        let rel = (sol.K[(0, j)] - want).abs() / want.abs();
        assert!(
            rel < 1e-13,
            "K[{j}] = {} against {want}: {rel:e}",
            sol.K[(0, j)]
        );
    }
    assert!(spectral_radius(&(a - b * sol.K)) < 1.0);
}

/// The walk through d₁ = 0.41793456070968421 m, where a zero of G(z) crosses z = 1 (for every
/// f and n_s), from both sides, at four (f, n_s, weights), against the 60-digit stabilizing
/// gains of `tests/data/dare_walk_d1.json` (made by `tests/data/dare_walk_d1.py`: Newton–Hewer
/// in mpmath from the stable eigenvectors of the symplectic matrix, on the discrete model
/// stored with each point). A returned gain agrees with the exact one within a small multiple
/// of its stated error bound, and one called `stabilizing` within 1e-8; on the z < 1 side every
/// point is accepted to near double precision. On the z > 1 side P grows like (1 − ρ)⁻³ and
/// the gain cancels in BᵀPA: within about 1e-5 of d₁ the double-double Newton–Hewer gain is
/// itself wrong beyond 1e-6, and the gain from the return-difference polynomial's stable roots
/// takes over. Its bound certifies every point, the closest ones too (f = 6 Hz, n_s = 2, 3e-9
/// and 1e-9 from d₁: about 6e-10 and 5e-9, the errors about 2e-13 and 7e-13); a refusal, if
/// any, must name the bound that failed.
#[test]
fn the_walk_through_the_zero_crossing_matches_a_60_digit_reference() {
    use bauv::analysis::DesignSpec;
    use bauv::control::lqr::LqrWeights;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/dare_walk_d1.json"
    ))
    .unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let d1 = data["d1"].as_f64().unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let (mut accepted, mut refused) = (0, 0);
    for p in data["points"].as_array().unwrap() {
        let q: Vec<f64> = p["q"].as_array().unwrap().iter().map(f).collect();
        let spec = DesignSpec {
            freq: f(&p["freq"]),
            d_cg: f(&p["d_cg"]),
            n_s: p["n_s"].as_u64().unwrap() as u32,
            weights: LqrWeights {
                q: [q[0], q[1], q[2], q[3]],
                mu: f(&p["mu"]),
            },
            ..DesignSpec::default()
        };
        let point = spec.analyze().unwrap();
        // The reference was made on these very matrices.
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(point.model.A_d[(i, j)], f(&p["a"][i][j]), "{spec:?}");
            }
            assert_eq!(point.model.B_d[i], f(&p["b"][i]), "{spec:?}");
        }
        let want: Vec<f64> = p["k"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().parse().unwrap())
            .collect();
        let kmax = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let s = point.summary(&spec.weights);
        let off = spec.d_cg - d1;
        match &s.lqr.gain {
            Some(k) => {
                accepted += 1;
                let err = (0..4).map(|j| (k[j] - want[j]).abs()).fold(0.0, f64::max) / kmax;
                let bound = s.lqr.gain_error_bound.unwrap();
                assert!(
                    err <= 10.0 * bound + 4.0 * f64::EPSILON,
                    "{spec:?}: error {err:e} against the bound {bound:e}"
                );
                if s.lqr.status == "stabilizing" {
                    assert!(err <= 1e-8, "{spec:?}: error {err:e}");
                } else {
                    assert_eq!(s.lqr.status, "stabilizing_uncertain");
                }
                if off > 0.0 {
                    assert!(err < 1e-13, "z < 1 side, {spec:?}: error {err:e}");
                }
                // The summary's bound includes κ_K ε; the solver's own a posteriori bound stays
                // small up to 1e-9 from d₁ (evaluating the return difference at z).
                if off > -3.1e-9 && off < 0.0 {
                    let own = point.lqr.as_ref().unwrap().gain_error.unwrap();
                    assert!(own <= 2e-8, "{spec:?}: bound {own:e}");
                }
                let rho: f64 = p["rho"].as_str().unwrap().parse().unwrap();
                // The slowest pole moves with K, by up to about 2e5 times K's error here.
                let got = s.lqr.spectral_radius.unwrap();
                assert!(got < 1.0, "{spec:?}: ρ = {got}");
                let drho = (got - rho).abs();
                assert!(drho <= 1e-10 + 1e6 * err, "{spec:?}: ρ off by {drho:e}");
            }
            None => {
                refused += 1;
                assert!(
                    off < 0.0 && off > -3.1e-9,
                    "{spec:?} refused: {:?}",
                    s.lqr.reason
                );
                let reason = s.lqr.reason.unwrap();
                assert!(
                    !reason.contains("NaN") && !reason.contains("inf"),
                    "{reason}"
                );
                // The reference gain exists: the refusal names the bound that failed.
                assert!(reason.contains("only bounded by"), "{reason}");
            }
        }
    }
    assert!(
        accepted >= 128 && refused == 0,
        "{accepted} accepted, {refused} refused"
    );
}

/// κ_K on the walk through d₁ against its exact value (`tests/data/dare_walk_d1_kappa.json`,
/// made by `tests/data/dare_walk_d1_kappa.py`: the definition of `gain_condition` evaluated
/// with the stabilizing P at 120 digits, each checked by a finite difference). Next to d₁ on
/// the z > 1 side (the return-difference route) the formula on P was off by up to 2.6e6 (too
/// high) and 13× (too low); the route's own central differences give it within 1%, and
/// there the solver states it (`measured_condition`). Every other point keeps the formula,
/// within 10% (its largest deviation 7%, Newton–Hewer at 12 Hz, 1e-5 from d₁), and the fast
/// path measures nothing.
#[test]
fn the_gain_condition_on_the_walk_matches_its_exact_value() {
    use bauv::analysis::DesignSpec;
    use bauv::control::lqr::LqrWeights;
    let read = |name: &str| -> serde_json::Value {
        let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let walk = read("dare_walk_d1.json");
    let exact = read("dare_walk_d1_kappa.json");
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let mut measured = 0;
    for e in exact["points"].as_array().unwrap() {
        let p = &walk["points"][e["index"].as_u64().unwrap() as usize];
        assert_eq!(f(&p["d_cg"]), f(&e["d_cg"]));
        let q: Vec<f64> = p["q"].as_array().unwrap().iter().map(f).collect();
        let spec = DesignSpec {
            freq: f(&p["freq"]),
            d_cg: f(&p["d_cg"]),
            n_s: p["n_s"].as_u64().unwrap() as u32,
            weights: LqrWeights {
                q: [q[0], q[1], q[2], q[3]],
                mu: f(&p["mu"]),
            },
            ..DesignSpec::default()
        };
        let point = spec.analyze().unwrap();
        let design = point.lqr.as_ref().expect("a design");
        let got = point.summary(&spec.weights).lqr.gain_condition.unwrap();
        let want: f64 = e["kappa"].as_str().unwrap().parse().unwrap();
        let ratio = got / want;
        let off = spec.d_cg - f(&walk["d1"]);
        if design.measured_condition.is_some() {
            measured += 1;
            assert!(off < 0.0, "{spec:?}");
            assert!(
                (ratio - 1.0).abs() < 1e-2,
                "{spec:?}: κ_K {got:e} against {want:e}"
            );
        } else {
            assert!(
                (ratio - 1.0).abs() < 0.1,
                "{spec:?}: κ_K {got:e} against {want:e}"
            );
        }
        if design.gain_error.is_none() {
            // The fast path: nothing measured, the formula as before.
            assert!(design.measured_condition.is_none(), "{spec:?}");
        }
    }
    assert!(measured >= 35, "{measured} measured");
}
