//! Output feedback: the Kalman filter against independent solutions of its Riccati equation
//! (python-control `dlqe` values, a plain iteration of the Riccati difference equation), the
//! error covariance of a long noisy simulation against P, the separation identity, the LQG
//! loop margins against a dense-grid evaluation of the loop built here from the matrices,
//! loop transfer recovery, and full measurement reducing to the LQR.

use crate::common;

use crate::common::{model, plant, spec};
use bauv::control::kalman::{
    self, Covariances, Estimator, EstimatorForm, KalmanDesign, Measurement, NoiseModel,
};
use bauv::control::lqg;
use bauv::control::lqr::{self, LqrWeights, augment};
use bauv::discretize::DiscreteModel;
use bauv::feedback::{self, FeedbackSpec};
use bauv::margins::{self, Margins};
use bauv::stream::Stream;
use nalgebra::{Complex, DMatrix, DVector, Matrix3, Vector3};

const POINTS: [(f64, f64); 4] = [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)];
const FORMS: [EstimatorForm; 2] = [EstimatorForm::Predictor, EstimatorForm::Current];
const SETS: [Measurement; 2] = [Measurement::Psi, Measurement::PsiR];

fn cov(m: &DiscreteModel) -> Covariances {
    NoiseModel::default()
        .covariances(&plant(), m.period)
        .unwrap()
}

fn filter(m: &DiscreteModel, set: Measurement, form: EstimatorForm, q: f64) -> KalmanDesign {
    kalman::design(m, set, form, &cov(m), q)
        .unwrap()
        .expect("a stabilizing filter")
}

fn c_rows(set: Measurement) -> DMatrix<f64> {
    match set {
        Measurement::Psi => DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]),
        _ => DMatrix::from_row_slice(2, 3, &[0.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
    }
}

fn v_of(set: Measurement, c: &Covariances) -> DMatrix<f64> {
    let p = set.outputs();
    DMatrix::from_fn(p, p, |i, j| c.V[(i, j)])
}

fn dm3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |i, j| m[(i, j)])
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// (f, d_cg, measurement, L row by row, P row by row).
type Reference = (f64, f64, Measurement, Vec<f64>, [f64; 9]);

/// python-control 0.10 `dlqe(A, G, C, W, V)` on the A_d, G, W, V this crate prints (`analyze
/// --measure … --json`, shortest round-trip digits): 8 Hz, d_cg = 0, heading only; and 6 Hz,
/// d_cg = 0.15 m, heading and rate; default noise.
#[test]
fn the_gain_and_covariance_match_python_control_dlqe() {
    let cases: [Reference; 2] = [
        (
            8.0,
            0.0,
            Measurement::Psi,
            vec![-1.2843112338703928, 2.4273436457242448, 1.8973000375430509],
            [
                0.0012105006823551069,
                -0.0014396315787880984,
                -0.0005875451574800093,
                -0.0014396315787880984,
                0.002450192206056604,
                0.001040789597515409,
                -0.0005875451574800093,
                0.001040789597515409,
                0.0005388337456315367,
            ],
        ),
        (
            6.0,
            0.15,
            Measurement::PsiR,
            vec![
                0.2561977867946394,
                -0.9674690529303923,
                -0.24122489025612898,
                1.7285092229936345,
                0.056272907021173296,
                1.1603871270197572,
            ],
            [
                0.0011835177257684074,
                -0.0011570313455599062,
                -0.00033005787669517644,
                -0.0011570313455599062,
                0.0018789829669613569,
                0.000576156785165469,
                -0.00033005787669517644,
                0.000576156785165469,
                0.00018827450823434734,
            ],
        ),
    ];
    for (f, d, set, l_ref, p_ref) in cases {
        let m = model(f, d, 4);
        let k = filter(&m, set, EstimatorForm::Current, 0.0);
        let l_ref = DMatrix::from_row_slice(3, set.outputs(), &l_ref);
        let p_ref = DMatrix::from_row_slice(3, 3, &p_ref);
        let (el, ep) = (rel(&k.L, &l_ref), rel(&dm3(&k.P), &p_ref));
        assert!(el < 1e-12, "{f} Hz {set:?}: L differs by {el:e}");
        assert!(ep < 1e-12, "{f} Hz {set:?}: P differs by {ep:e}");
    }
}

/// The Riccati difference equation P ← A P Aᵀ − A P Cᵀ (C P Cᵀ + V)⁻¹ C P Aᵀ + Q_f, iterated
/// from Q_f until it stops moving, reaches the same P; the filter's gains follow from it.
#[test]
fn the_gain_matches_the_iterated_riccati_difference_equation() {
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let c = cov(&m);
        for set in SETS {
            let k = filter(&m, set, EstimatorForm::Current, 0.0);
            let a = dm3(&m.A_d);
            let cm = c_rows(set);
            let v = v_of(set, &c);
            let q = dm3(&(c.G * c.W * c.G.transpose()));
            // Joseph form, symmetrized: P ← (A − L C) P (A − L C)ᵀ + L V Lᵀ + Q_f with
            // L = A P Cᵀ (C P Cᵀ + V)⁻¹; it keeps P symmetric positive semidefinite.
            let mut p = q.clone();
            let mut steps = 0;
            let mut still = 0;
            while still < 200 && steps < 200_000 {
                let s = &cm * &p * cm.transpose() + &v;
                let l = &a * &p * cm.transpose() * s.try_inverse().unwrap();
                let f = &a - &l * &cm;
                let next = &f * &p * f.transpose() + &l * &v * l.transpose() + &q;
                let next = (&next + next.transpose()) * 0.5;
                let moved = (&next - &p).norm();
                p = next;
                steps += 1;
                // Converged once the steps stay at the rounding level for 200 iterations.
                if moved <= 1e-14 * p.norm() {
                    still += 1;
                }
            }
            assert!(steps < 200_000, "{f} Hz {set:?}: no convergence");
            let e = rel(&dm3(&k.P), &p);
            assert!(
                e < 1e-10,
                "{f} Hz {set:?}: P differs by {e:e} after {steps} steps"
            );
            let s = &cm * &p * cm.transpose() + &v;
            let sinv = s.clone().try_inverse().unwrap();
            let l = &a * &p * cm.transpose() * &sinv;
            let mg = &p * cm.transpose() * &sinv;
            assert!(rel(&k.L, &l) < 1e-9, "{f} Hz {set:?}: L");
            assert!(rel(&k.M, &mg) < 1e-9, "{f} Hz {set:?}: M");
            // L = A M, and Z = P − M S Mᵀ.
            assert!(rel(&(&a * &k.M), &k.L) < 1e-13);
            let z = &p - &mg * &s * mg.transpose();
            assert!(rel(&dm3(&k.Z), &z) < 1e-9, "{f} Hz {set:?}: Z");
            // The residual of the filter equation at the library's P, directly.
            let kp = dm3(&k.P);
            let s = &cm * &kp * cm.transpose() + &v;
            let apc = &a * &kp * cm.transpose();
            let res = &a * &kp * a.transpose() - &apc * s.try_inverse().unwrap() * apc.transpose()
                + &q
                - &kp;
            assert!(res.norm() / kp.norm() < 1e-13, "{f} Hz {set:?}: residual");
            assert!(k.riccati_residual < 1e-13);
            // Stable estimator, and the poles are those of A − L C.
            let acl = &a - &k.L * &cm;
            let eig = acl.complex_eigenvalues();
            let rho = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(rho < 1.0 && (rho - k.spectral_radius()).abs() < 1e-9);
        }
    }
}

/// G = ∫₀^T e^{As} ds B0: A G = (A_d − I) B0 exactly, and Simpson's rule agrees.
#[test]
fn the_process_input_is_the_held_force_integral() {
    let yaw = plant();
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let g = kalman::process_input(&yaw, m.period).unwrap();
        let lhs = yaw.A * g;
        let rhs = (m.A_d - Matrix3::identity()) * yaw.B0;
        assert!((lhs - rhs).norm() < 1e-14 * rhs.norm().max(1.0));
        let n = 2000;
        let h = m.period / n as f64;
        let mut sum = nalgebra::Matrix3x2::zeros();
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += bauv::expm::expm(&(yaw.A * (i as f64 * h))).unwrap() * yaw.B0 * w;
        }
        sum *= h / 3.0;
        assert!((sum - g).norm() < 1e-12 * g.norm(), "{}", (sum - g).norm());
    }
}

/// The closed loop in (x, x̂[k|k−1], x_I), built here from the law, and the matrices
/// (A_L, B_L, K_L) built here from the definitions of the module docs.
fn loop_here(
    m: &DiscreteModel,
    k_a: &[f64; 4],
    kf: &KalmanDesign,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let a = dm3(&m.A_d);
    let b = DMatrix::from_column_slice(3, 1, m.B_d.as_slice());
    let kx = DMatrix::from_row_slice(1, 3, &k_a[..3]);
    let ki = k_a[3];
    let cm = &kf.C;
    let i3 = DMatrix::<f64>::identity(3, 3);
    // β = −F_x x − F_h x̂ − k_I x_I, the estimate x̂_used = E_x x + E_h x̂.
    let (ex, eh) = match kf.form {
        EstimatorForm::Predictor => (DMatrix::zeros(3, 3), i3.clone()),
        EstimatorForm::Current => (&kf.M * cm, &i3 - &kf.M * cm),
    };
    let fx = &kx * &ex;
    let fh = &kx * &eh;
    let mut al = DMatrix::zeros(7, 7);
    al.view_mut((0, 0), (3, 3)).copy_from(&a);
    // x̂⁺ = A x̂_used + B β (+ d) + [predictor] L (y − C x̂)
    let (hx, hh) = match kf.form {
        EstimatorForm::Predictor => (&kf.L * cm, &a - &kf.L * cm),
        EstimatorForm::Current => (&a * &ex, &a * &eh),
    };
    al.view_mut((3, 0), (3, 3)).copy_from(&hx);
    al.view_mut((3, 3), (3, 3)).copy_from(&hh);
    al.view_mut((3, 0), (3, 3)).add_assign(&(-(&b * &fx)));
    al.view_mut((3, 3), (3, 3)).add_assign(&(-(&b * &fh)));
    al.view_mut((3, 6), (3, 1)).copy_from(&(&b * -ki));
    al[(6, 2)] = -1.0;
    al[(6, 6)] = 1.0;
    let mut bl = DMatrix::zeros(7, 1);
    bl.view_mut((0, 0), (3, 1)).copy_from(&b);
    let mut kl = DMatrix::zeros(1, 7);
    kl.view_mut((0, 0), (1, 3)).copy_from(&fx);
    kl.view_mut((0, 3), (1, 3)).copy_from(&fh);
    kl[6] = ki;
    (al, bl, kl)
}

trait AddAssignView {
    fn add_assign(&mut self, other: &DMatrix<f64>);
}

impl AddAssignView for nalgebra::DMatrixViewMut<'_, f64> {
    fn add_assign(&mut self, other: &DMatrix<f64>) {
        for i in 0..other.nrows() {
            for j in 0..other.ncols() {
                self[(i, j)] += other[(i, j)];
            }
        }
    }
}

fn det_at(m: &DMatrix<f64>, z: Complex<f64>) -> Complex<f64> {
    let n = m.nrows();
    let mc = m.map(|x| Complex::new(x, 0.0));
    (DMatrix::<Complex<f64>>::identity(n, n) * z - mc).determinant()
}

/// det(zI − A_cl) = det(zI − A_a + B_a K_a) · det(zI − A_d + L C_m) at points off the poles,
/// with A_cl built here from the law; and the library's matched poles agree.
#[test]
fn the_closed_loop_poles_are_the_lqr_and_estimator_poles() {
    let pts = [
        Complex::new(0.3, 0.7),
        Complex::new(-0.8, 0.1),
        Complex::new(1.2, -0.4),
        Complex::new(-0.3, -0.9),
    ];
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let (aa, ba) = augment(&m);
        let lqr_cl = DMatrix::from_fn(4, 4, |i, j| (aa - ba * lq.gain)[(i, j)]);
        let k_a = [lq.gain[0], lq.gain[1], lq.gain[2], lq.gain[3]];
        for set in SETS {
            for form in FORMS {
                let kf = filter(&m, set, form, 0.0);
                let est_cl = dm3(&m.A_d) - &kf.L * &kf.C;
                let (al, bl, kl) = loop_here(&m, &k_a, &kf);
                let acl = &al - &bl * &kl;
                // The library's loop is the same loop.
                let (al2, bl2, kl2) = lqg::loop_matrices(&m, &lq.gain, &kf);
                let acl2 = DMatrix::from_fn(7, 7, |i, j| (al2 - bl2 * kl2)[(i, j)]);
                assert!((&acl - &acl2).norm() < 1e-13 * acl.norm());
                for &z in &pts {
                    let lhs = det_at(&acl, z);
                    let rhs = det_at(&lqr_cl, z) * det_at(&est_cl, z);
                    // Two 7 × 7 and 4 × 4 + 3 × 3 determinants by LU: agreement to
                    // about 1e-11 is what their rounding allows.
                    assert!(
                        (lhs - rhs).norm() < 1e-10 * rhs.norm().max(1e-3),
                        "{f} Hz {set:?} {form:?} at {z}: {lhs} vs {rhs}"
                    );
                }
                let design = lqg::design(&m, &lq, kf);
                let eig = acl.complex_eigenvalues();
                let eig: Vec<Complex<f64>> = eig.iter().copied().collect();
                let err = lqg::match_error(&design.closed_loop_poles, &eig);
                assert!(
                    err < 1e-7,
                    "{f} Hz {set:?} {form:?}: separation error {err:e}"
                );
                assert!(design.separation_error(&m) < 1e-7);
                assert!(
                    design.separation_residual < 1e-11,
                    "{f} Hz {set:?} {form:?}: residual {:e}",
                    design.separation_residual
                );
                assert_eq!(design.closed_loop_poles.len(), 7);
            }
        }
    }
}

/// The LQG loop and its margins, from a dense grid: L(e^{jθ}) = K_L (e^{jθ}I − A_L)⁻¹ B_L by
/// a complex solve of the loop built here, on 400 000 frequencies.
fn grid_margins(al: &DMatrix<f64>, bl: &DMatrix<f64>, kl: &DMatrix<f64>) -> GridMargins {
    let n = 400_000;
    let alc = al.map(|x| Complex::new(x, 0.0));
    let blc = DVector::from_iterator(7, bl.iter().map(|&x| Complex::new(x, 0.0)));
    let klc = kl.map(|x| Complex::new(x, 0.0));
    let l_at = |theta: f64| {
        let z = Complex::from_polar(1.0, theta);
        let m = DMatrix::<Complex<f64>>::identity(7, 7) * z - &alc;
        let x = m.lu().solve(&blc).unwrap();
        (&klc * x)[0]
    };
    let pi = std::f64::consts::PI;
    let thetas: Vec<f64> = (1..=n).map(|i| pi * i as f64 / n as f64).collect();
    let ls: Vec<Complex<f64>> = thetas.iter().map(|&t| l_at(t)).collect();
    let mut g = GridMargins {
        phase_margin_deg: f64::INFINITY,
        lower: 0.0,
        upper: f64::INFINITY,
        disk: f64::INFINITY,
        s_peak: 0.0,
    };
    let wrap = |a: f64| {
        let w = a.rem_euclid(360.0);
        if w > 180.0 { w - 360.0 } else { w }
    };
    for i in 0..n {
        let l = ls[i];
        g.s_peak = g.s_peak.max(1.0 / (l + 1.0).norm());
        g.disk = g
            .disk
            .min(1.0 / ((Complex::new(1.0, 0.0) - l) / (2.0 * (l + 1.0))).norm());
        if i + 1 < n {
            let (a, b) = (l, ls[i + 1]);
            if (a.norm() - 1.0) * (b.norm() - 1.0) < 0.0 {
                let t = (1.0 - a.norm()) / (b.norm() - a.norm());
                let c = a + (b - a) * t;
                let pm = wrap(180.0 + c.arg().to_degrees());
                if pm.abs() < g.phase_margin_deg.abs() {
                    g.phase_margin_deg = pm;
                }
            }
            if a.im * b.im < 0.0 {
                let t = a.im / (a.im - b.im);
                let c = a + (b - a) * t;
                if c.re < 0.0 {
                    let factor = 1.0 / c.re.abs();
                    if factor < 1.0 {
                        g.lower = g.lower.max(factor);
                    } else {
                        g.upper = g.upper.min(factor);
                    }
                }
            }
        }
    }
    // θ = π: L is real there.
    let l_pi = ls[n - 1];
    if l_pi.re < 0.0 {
        let factor = 1.0 / l_pi.re.abs();
        if factor < 1.0 {
            g.lower = g.lower.max(factor);
        } else {
            g.upper = g.upper.min(factor);
        }
    }
    g
}

struct GridMargins {
    phase_margin_deg: f64,
    lower: f64,
    upper: f64,
    disk: f64,
    s_peak: f64,
}

fn assert_close(what: &str, exact: f64, grid: f64, tol: f64) {
    assert!(
        (exact - grid).abs() <= tol * exact.abs().max(1.0),
        "{what}: exact {exact} vs grid {grid}"
    );
}

fn check_against_grid(m: &Margins, g: &GridMargins, label: &str) {
    assert!(m.closed_loop_stable, "{label}");
    assert_close(
        &format!("{label} phase margin"),
        m.phase_margin_deg.unwrap(),
        g.phase_margin_deg,
        1e-3,
    );
    assert_close(
        &format!("{label} lower gain margin"),
        m.gain_margin_lower.unwrap(),
        g.lower,
        1e-5,
    );
    assert_close(
        &format!("{label} upper gain margin"),
        m.gain_margin_upper.unwrap(),
        g.upper,
        1e-5,
    );
    assert_close(&format!("{label} disk margin"), m.disk_margin, g.disk, 1e-6);
    assert_close(
        &format!("{label} |S| peak"),
        m.sensitivity_peak,
        g.s_peak,
        1e-6,
    );
}

#[test]
fn the_lqg_margins_match_a_dense_grid_of_the_loop() {
    for (f, d) in [(8.0, 0.0), (6.0, 0.15)] {
        let m = model(f, d, 4);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let k_a = [lq.gain[0], lq.gain[1], lq.gain[2], lq.gain[3]];
        for set in SETS {
            for form in FORMS {
                let kf = filter(&m, set, form, 0.0);
                let (al, bl, kl) = loop_here(&m, &k_a, &kf);
                let g = grid_margins(&al, &bl, &kl);
                let design = lqg::design(&m, &lq, kf);
                check_against_grid(&design.margins(), &g, &format!("{f} Hz {set:?} {form:?}"));
            }
        }
    }
}

/// The law on the discrete model with its drift d, process noise G w and measurement noise
/// v, for `steps` samples: the sample covariance of the error against the filter's P (prior)
/// or Z (posterior), with its standard error from 100 batch means.
#[test]
fn a_long_noisy_simulation_has_the_riccati_error_covariance() {
    let steps = 300_000;
    let burn = 2_000;
    let batches = 100;
    for (f, d, set, form) in [
        (8.0, 0.0, Measurement::Psi, EstimatorForm::Current),
        (6.0, 0.15, Measurement::PsiR, EstimatorForm::Predictor),
    ] {
        let m = model(f, d, 4);
        let c = cov(&m);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let kf = filter(&m, set, form, 0.0);
        let mut est = Estimator::new(&kf, &m, Vector3::zeros());
        let (w_sd, v_sd) = (
            [c.W[(0, 0)].sqrt(), c.W[(1, 1)].sqrt()],
            [c.V[(0, 0)].sqrt(), c.V[(1, 1)].sqrt()],
        );
        let setpoint = 15f64.to_radians();
        let mut x = Vector3::zeros();
        let mut x_i = 0.0;
        let mut rng = Stream::new(24, 0);
        let p = set.outputs();
        let mut prior_errors = Vec::with_capacity(steps);
        let mut post_errors = Vec::with_capacity(steps);
        for _ in 0..steps {
            let y: Vec<f64> = (0..p)
                .map(|i| {
                    let clean = if i == 0 { x[2] } else { x[1] };
                    clean + v_sd[i] * rng.normal()
                })
                .collect();
            let prior = est.prior();
            let used = est.estimate(&y);
            let beta = -(lq.gain[0] * used[0]
                + lq.gain[1] * used[1]
                + lq.gain[2] * used[2]
                + lq.gain[3] * x_i);
            let filtered = {
                let innov = DVector::from_column_slice(&y) - &kf.C * prior;
                let corr = &kf.M * innov;
                prior + Vector3::new(corr[0], corr[1], corr[2])
            };
            prior_errors.push(x - prior);
            post_errors.push(x - filtered);
            x_i += setpoint - y[0];
            est.update(&y, beta);
            let w = nalgebra::Vector2::new(w_sd[0] * rng.normal(), w_sd[1] * rng.normal());
            x = m.A_d * x + m.B_d * beta + m.d + c.G * w;
        }
        for (errors, target, name) in [(&prior_errors, kf.P, "P"), (&post_errors, kf.Z, "Z")] {
            let e = &errors[burn..];
            let per = e.len() / batches;
            for (i, j) in [(0, 0), (1, 1), (2, 2), (1, 2), (0, 1)] {
                let batch_values: Vec<f64> = (0..batches)
                    .map(|b| {
                        let s = &e[b * per..(b + 1) * per];
                        s.iter().map(|v| v[i] * v[j]).sum::<f64>() / per as f64
                    })
                    .collect();
                let mean = batch_values.iter().sum::<f64>() / batches as f64;
                let var = batch_values.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                    / (batches - 1) as f64;
                let se = (var / batches as f64).sqrt();
                let want = target[(i, j)];
                // Statistical tolerance: 5 standard errors of the batch-mean estimate (the
                // batches, 2 980 samples each, are far longer than the error's correlation
                // time), and at most 5 % of the diagonal scale.
                let scale = (target[(i, i)] * target[(j, j)]).sqrt();
                assert!(
                    (mean - want).abs() < 5.0 * se && (mean - want).abs() < 0.05 * scale,
                    "{f} Hz {set:?} {form:?} {name}[{i}{j}]: simulated {mean:e} ± {se:e}, Riccati {want:e}"
                );
            }
            // No bias from the fin forcing d: the error's mean is zero within 5 standard
            // errors.
            for i in 0..3 {
                let means: Vec<f64> = (0..batches)
                    .map(|b| {
                        e[b * per..(b + 1) * per].iter().map(|v| v[i]).sum::<f64>() / per as f64
                    })
                    .collect();
                let mean = means.iter().sum::<f64>() / batches as f64;
                let sd = (means.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                    / (batches - 1) as f64)
                    .sqrt();
                assert!(
                    mean.abs() < 5.0 * sd / (batches as f64).sqrt(),
                    "{f} Hz {set:?} {name}: mean error {mean:e} in state {i}"
                );
            }
        }
    }
}

/// Without noise and from the true initial state the estimate stays exact, although d ≠ 0:
/// the prediction carries the fin forcing; leaving it out biases the estimate.
#[test]
fn the_fin_forcing_is_in_the_prediction() {
    let m = model(8.0, 0.15, 4);
    assert!(m.d.norm() > 1e-2);
    let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
    for form in FORMS {
        let kf = filter(&m, Measurement::Psi, form, 0.0);
        let mut est = Estimator::new(&kf, &m, Vector3::zeros());
        let (mut x, mut x_i) = (Vector3::zeros(), 0.0);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let y = [x[2]];
            let u = est.estimate(&y);
            let beta = -(lq.gain.fixed_view::<1, 3>(0, 0) * u)[0] - lq.gain[3] * x_i;
            x_i += 15f64.to_radians() - y[0];
            est.update(&y, beta);
            x = m.A_d * x + m.B_d * beta + m.d;
            worst = worst.max((x - est.prior()).norm());
        }
        assert!(worst < 1e-12, "{form:?}: estimate drifts by {worst:e}");
        // The same filter without d in its prediction has a steady error.
        let mut no_d = m;
        no_d.d = Vector3::zeros();
        let mut est = Estimator::new(&kf, &no_d, Vector3::zeros());
        let (mut x, mut x_i) = (Vector3::zeros(), 0.0);
        for _ in 0..200 {
            let y = [x[2]];
            let u = est.estimate(&y);
            let beta = -(lq.gain.fixed_view::<1, 3>(0, 0) * u)[0] - lq.gain[3] * x_i;
            x_i += 15f64.to_radians() - y[0];
            est.update(&y, beta);
            x = m.A_d * x + m.B_d * beta + m.d;
        }
        assert!((x - est.prior()).norm() > 1e-3, "{form:?}");
    }
}

/// With the state measured exactly (C = I, M = I in the current form, so x̂[k|k] = x) the
/// seventh-order loop is the full-state loop: the same L(e^{jωT}), margins and poles.
#[test]
fn full_measurement_reduces_to_the_lqr() {
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let mut kf = filter(&m, Measurement::Psi, EstimatorForm::Current, 0.0);
        kf.C = DMatrix::identity(3, 3);
        kf.M = DMatrix::identity(3, 3);
        kf.L = dm3(&m.A_d);
        kf.MC = Matrix3::identity();
        kf.LC = m.A_d;
        kf.poles = vec![Complex::new(0.0, 0.0); 3];
        let l7 = lqg::loop_transfer(&m, &lq.gain, &kf);
        let l4 = margins::lqr_loop(&lq, &m);
        for i in 1..=500 {
            let w = l4.nyquist_rad_s() * i as f64 / 500.0;
            let (a, b) = (l7.at(w), l4.at(w));
            assert!(
                (a - b).norm() < 1e-9 * b.norm().max(1.0),
                "{f} Hz ω = {w}: {a} vs {b}"
            );
        }
        let design = lqg::design(&m, &lq, kf);
        let full = margins::of_lqr(&lq, &m);
        let (a, b) = (design.margins(), full);
        for (x, y) in [
            (a.phase_margin_deg.unwrap(), b.phase_margin_deg.unwrap()),
            (a.gain_margin_lower.unwrap(), b.gain_margin_lower.unwrap()),
            (a.gain_margin_upper.unwrap(), b.gain_margin_upper.unwrap()),
            (a.disk_margin, b.disk_margin),
            (a.sensitivity_peak, b.sensitivity_peak),
        ] {
            assert!(
                (x - y).abs() < 1e-7 * y.abs().max(1.0),
                "{f} Hz: {x} vs {y}"
            );
        }
        // A triple estimator pole at 0 (A_d − A_d·I): its computed eigenvalues may be off by
        // about ε^(1/3) ≈ 6e-6; the determinant identity holds to rounding.
        let err = design.separation_error(&m);
        assert!(err < 1e-4, "{err:e}");
        assert!(
            design.separation_residual < 1e-11,
            "{:e}",
            design.separation_residual
        );
    }
    // And `full` is no estimator at all: the design summary alone, byte for byte.
    let s = spec(8.0, 0.0, 4);
    let point = s.analyze().unwrap();
    let fb = FeedbackSpec {
        measurement: Measurement::Full,
        ..FeedbackSpec::default()
    };
    assert!(feedback::summary(&s, &point, &fb).unwrap().is_none());
    // (`bauv analyze --measure full` prints the plain output byte for byte: see
    // `the_command_line_block_and_its_errors`.)
}

/// Heading and rate: the two-output transfer has no transmission zero and the current-form
/// loop recovers the full-state loop. Heading alone: the zero outside the disk stops it, and
/// the estimator poles tend to the zero inside and the mirror image of the one outside.
#[test]
fn loop_transfer_recovery_and_where_the_zeros_stop_it() {
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let c = cov(&m);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let full = margins::of_lqr(&lq, &m);
        assert!(lqg::measured_zeros(&m, Measurement::PsiR).is_empty());
        let curve = lqg::recovery(
            &m,
            &lq,
            Measurement::PsiR,
            EstimatorForm::Current,
            &c,
            &[0.0, 1e4],
        )
        .unwrap();
        let end = &curve[1];
        assert!(
            end.loop_gap.unwrap() < 0.05,
            "{f} Hz {d}: gap {:?}",
            end.loop_gap
        );
        let mr = end.margins.unwrap();
        assert!(
            (mr.disk_margin - full.disk_margin).abs() < 1e-3 * full.disk_margin,
            "{f} Hz {d}: disk margin {} vs {}",
            mr.disk_margin,
            full.disk_margin
        );
        assert!((mr.phase_margin_deg.unwrap() - full.phase_margin_deg.unwrap()).abs() < 0.05);
        assert!(curve[0].loop_gap.unwrap() > 20.0 * end.loop_gap.unwrap());

        let curve = lqg::recovery(
            &m,
            &lq,
            Measurement::Psi,
            EstimatorForm::Current,
            &c,
            &[1e8],
        )
        .unwrap();
        let end = &curve[0];
        let zeros = lqg::measured_zeros(&m, Measurement::Psi);
        assert!(
            zeros.iter().any(|z| z.norm() > 1.0),
            "{f} Hz {d}: {zeros:?}"
        );
        let limit = lqg::recovery_limit_poles(&m);
        let err = lqg::match_error(&limit, &end.estimator_poles);
        assert!(
            err < 1e-3,
            "{f} Hz {d}: poles {:?} vs {limit:?}",
            end.estimator_poles
        );
        // Not recovered: the loop stays well away from the full-state loop.
        assert!(
            end.loop_gap.unwrap() > 0.1,
            "{f} Hz {d}: gap {:?}",
            end.loop_gap
        );
    }
}

/// Without process noise the heading mode on the unit circle is not excited: a reported
/// status, not a panic; with no measurement noise the options are refused.
#[test]
fn statuses_and_refusals() {
    let s = spec(8.0, 0.0, 4);
    let point = s.analyze().unwrap();
    let mut fb = FeedbackSpec::default();
    fb.noise.sway_force_n = 0.0;
    fb.noise.yaw_moment_nm = 0.0;
    let sum = feedback::summary(&s, &point, &fb).unwrap().unwrap();
    assert_eq!(sum.status, "no_stabilizing_solution");
    assert!(
        sum.reason
            .as_deref()
            .unwrap()
            .contains("not excited by the process noise"),
        "{:?}",
        sum.reason
    );
    assert!(sum.lqg.is_none());
    let mut fb = FeedbackSpec::default();
    fb.noise.heading_noise_deg = 0.0;
    assert!(fb.validate().is_err());
    fb.noise.quantization_deg = 0.1; // V = q²/12 > 0
    assert!(fb.validate().is_ok());
    let cov = fb.noise.covariances(&plant(), 0.5).unwrap();
    assert!((cov.V[(0, 0)] - 0.1f64.to_radians().powi(2) / 12.0).abs() < 1e-20);
}

#[test]
fn the_command_line_block_and_its_errors() {
    let base = common::bauv(&["analyze"]);
    let full = common::bauv(&["analyze", "--measure", "full"]);
    assert_eq!(base.stdout, full.stdout);
    let o = common::bauv(&["analyze", "--measure", "psi,r", "--ltr", "0,1e4", "--json"]);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let e = &v["estimator"];
    assert_eq!(e["status"], "stabilizing");
    assert_eq!(e["estimator"]["gain_l"].as_array().unwrap().len(), 3);
    assert_eq!(e["lqg"]["closed_loop_poles"].as_array().unwrap().len(), 7);
    assert_eq!(e["recovery"]["points"].as_array().unwrap().len(), 2);
    let text = common::stdout(&common::bauv(&["analyze", "--measure", "psi"]));
    assert!(text.starts_with(&common::stdout(&base)));
    assert!(text.contains("LQG loop"));
    for args in [
        vec!["analyze", "--measure", "heading"],
        vec!["analyze", "--sensor-noise-deg", "1"],
        vec!["analyze", "--measure", "psi", "--estimator", "late"],
        vec!["analyze", "--measure", "psi", "--sensor-noise-deg", "-1"],
        vec!["analyze", "--measure", "psi", "--gyro-noise-degps", "0.1"],
        vec!["analyze", "--measure", "psi", "--process-noise", "1"],
        vec!["analyze", "--measure", "psi", "--ltr", "1e20"],
        vec![
            "tune",
            "--settle-s",
            "6",
            "--robust",
            "--uniform",
            "n_v=0.1",
            "--measure",
            "psi",
            "--rate-noise-degps",
            "0.1",
        ],
    ] {
        let o = common::bauv(&args);
        assert_eq!(common::code(&o), 2, "{args:?}");
        let err = common::stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("--"), "{args:?}: {err}");
    }
    // A refused value is quoted as typed.
    let o = common::bauv(&["analyze", "--process-noise", "1,2"]);
    assert!(
        common::stderr(&o).contains("'1,2' for `--process-noise`"),
        "{}",
        common::stderr(&o)
    );
    let o = common::bauv(&["analyze", "--measure", "psi", "--process-noise", "1"]);
    assert!(
        common::stderr(&o).contains("has 1 number, expected Y,N"),
        "{}",
        common::stderr(&o)
    );
}

/// K_L (zI − A_L)⁻¹ B_L by a complex LU solve of the loop's matrices.
fn loop_at(
    al: &DMatrix<f64>,
    bl: &DMatrix<f64>,
    kl: &DMatrix<f64>,
    z: Complex<f64>,
) -> Complex<f64> {
    let n = al.nrows();
    let c = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
    let x = (DMatrix::<Complex<f64>>::identity(n, n) * z - c(al))
        .lu()
        .solve(&c(bl))
        .unwrap();
    (c(kl) * x)[(0, 0)]
}

/// The controller designed on one model run on another plant (a sampled vehicle of a Monte
/// Carlo run): `loop_transfer_on` against a complex solve of the loop built here at 200
/// frequencies, its closed-loop eigenvalues against the 7 × 7 matrix's, and on the design
/// model itself the separation route of `loop_transfer`.
#[test]
fn the_loop_on_another_plant_matches_the_matrices() {
    for (f, d, plant_d) in [(8.0, 0.0, 0.03), (6.0, 0.15, 0.1), (8.0, 0.15, 0.15)] {
        let m = model(f, d, 4);
        let p = model(f, plant_d, 4);
        let lq = lqr::design(&m, &LqrWeights::default()).unwrap();
        let k_a = [lq.gain[0], lq.gain[1], lq.gain[2], lq.gain[3]];
        for set in SETS {
            for form in FORMS {
                let kf = filter(&m, set, form, 0.0);
                let label = format!("{f} Hz d {d} on {plant_d} {set:?} {form:?}");
                let (mut al, mut bl, kl) = loop_here(&m, &k_a, &kf);
                al.view_mut((0, 0), (3, 3)).copy_from(&dm3(&p.A_d));
                bl.view_mut((0, 0), (3, 1))
                    .copy_from(&DMatrix::from_column_slice(3, 1, p.B_d.as_slice()));
                let l = lqg::loop_transfer_on(&p, &m, &lq.gain, &kf).unwrap();
                for i in 1..=200 {
                    let theta = std::f64::consts::PI * (i as f64 - 0.5) / 200.0;
                    let z = Complex::from_polar(1.0, theta);
                    let want = loop_at(&al, &bl, &kl, z);
                    let got = l.eval_z(z);
                    assert!(
                        (got - want).norm() < 1e-9 * want.norm().max(1.0),
                        "{label} at θ {theta}: {got} vs {want}"
                    );
                }
                let acl = &al - &bl * &kl;
                let eig: Vec<Complex<f64>> = acl.complex_eigenvalues().iter().copied().collect();
                let ours = lqg::closed_loop_eigenvalues_on(&p, &m, &lq.gain, &kf);
                assert!(lqg::match_error(&ours, &eig) < 1e-8, "{label}");
                // The roots of D + N are the same poles.
                let roots = bauv::poly::roots(&l.closed_loop_polynomial());
                assert!(
                    lqg::match_error(&roots, &eig) < 1e-6,
                    "{label}: D + N roots"
                );
                // On its own model the route gives the separation route's loop.
                let own = lqg::loop_transfer_on(&m, &m, &lq.gain, &kf).unwrap();
                let sep = lqg::loop_transfer(&m, &lq.gain, &kf);
                for i in 1..=50 {
                    let w = l.nyquist_rad_s() * i as f64 / 51.0;
                    let (a, b) = (own.at(w), sep.at(w));
                    assert!(
                        (a - b).norm() < 1e-9 * b.norm().max(1.0),
                        "{label} own model"
                    );
                }
            }
        }
    }
}

/// `bauv simulate --measure`: without noise the filter, started at rest as the plant is and
/// knowing the fin forcing, estimates the sampled state exactly, so the loop is the LQR's to
/// rounding (the separation principle on the true intersample plant); with sensor noise the
/// estimate columns differ from the state by about the noise, and the refusals are one line.
#[test]
fn simulate_runs_the_law_on_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let csv = |name: &str, extra: &[&str]| -> Vec<Vec<f64>> {
        let path = dir.path().join(name);
        let mut args = vec!["simulate", "--duration", "12", "--points-per-period", "10"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--csv", path.to_str().unwrap()]);
        let o = common::bauv(&args);
        assert_eq!(common::code(&o), 0, "{extra:?}: {}", common::stderr(&o));
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let head = lines.next().unwrap();
        if extra.contains(&"--measure") {
            assert!(
                head.ends_with(",v_hat_mps,r_hat_degps,psi_hat_deg"),
                "{head}"
            );
        }
        lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let full = csv("full.csv", &[]);
    for set in ["psi", "psi,r"] {
        for form in ["current", "predictor"] {
            let of = csv("of.csv", &["--measure", set, "--estimator", form]);
            assert_eq!(of.len(), full.len());
            for (a, b) in of.iter().zip(&full) {
                for j in 0..7 {
                    assert!((a[j] - b[j]).abs() < 1e-9, "{set} {form}: {a:?} vs {b:?}");
                }
                // v̂, r̂, ψ̂ at the samples equal v, r, ψ (held over the interval).
                assert_eq!(a.len(), 10);
            }
            for row in of.iter().step_by(4 * 10) {
                assert!((row[7] - row[5]).abs() < 1e-10);
                assert!((row[8] - row[6]).abs() < 1e-8);
                assert!((row[9] - row[1]).abs() < 1e-8);
            }
        }
    }
    // Heading noise of 0.5°: the estimate errs by a fraction of a degree, not zero.
    let noisy = csv(
        "noisy.csv",
        &[
            "--measure",
            "psi",
            "--noise-deg",
            "0.5",
            "--noise-seed",
            "3",
        ],
    );
    let err = noisy
        .iter()
        .step_by(40)
        .map(|r| (r[9] - r[1]).abs())
        .fold(0.0f64, f64::max);
    assert!(err > 0.01 && err < 1.5, "ψ estimate error {err}°");
    for args in [
        vec!["simulate", "--measure", "psi", "--rate-noise-degps", "0.1"],
        vec!["simulate", "--rate-noise-degps", "0.1"],
        vec!["simulate", "--controller", "inverse", "--measure", "psi"],
        vec!["simulate", "--measure", "psi", "--ltr", "1"],
        vec!["simulate", "--measure", "psi,r", "--gyro-noise-degps", "-1"],
    ] {
        let o = common::bauv(&args);
        assert_eq!(common::code(&o), 2, "{args:?}");
        let err = common::stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("--"), "{args:?}: {err}");
    }
}

/// `bauv robust --measure`: the filter designed on the nominal model runs on every sampled
/// plant. With no uncertainty every sample is the nominal LQG loop (its poles and margins);
/// with uncertainty the sampled loops differ from the full-state run's, a run split into
/// shards merges to the whole run, and `--measure full` is the full-state run byte for byte.
#[test]
fn monte_carlo_runs_the_nominal_filter_on_the_sampled_plants() {
    use bauv::robust::montecarlo::{Figure, Spec};
    use bauv::robust::{Distribution, RobustRequest, Shard, Uncertainty, merge, run, run_shard};
    let fb = FeedbackSpec::default();
    let mut req = RobustRequest {
        design: spec(8.0, 0.0, 4),
        samples: 40,
        feedback: Some(fb.clone()),
        specs: vec![Spec {
            figure: Figure::PhaseMarginDeg,
            bound: 12.0,
        }],
        ..RobustRequest::default()
    };
    let nominal = run(&req).unwrap();
    let point = spec(8.0, 0.0, 4).analyze().unwrap();
    let lqg = feedback::design(&spec(8.0, 0.0, 4), &point, &fb)
        .unwrap()
        .unwrap();
    let m = lqg.margins();
    let note = nominal
        .feedback
        .as_ref()
        .expect("the run says it estimates");
    assert_eq!(note.measurement, Measurement::Psi);
    assert!((note.estimator_spectral_radius - lqg.kalman.spectral_radius()).abs() < 1e-15);
    let rho = nominal.nominal.spectral_radius;
    assert!(
        (rho - lqg.spectral_radius()).abs() < 1e-9,
        "{rho} vs {}",
        lqg.spectral_radius()
    );
    let pm = nominal.nominal.margins.unwrap().phase_margin_deg.unwrap();
    assert!((pm - m.phase_margin_deg.unwrap()).abs() < 1e-9, "{pm}");
    let full = bauv::margins::of_lqr(point.lqr.as_ref().unwrap(), &point.model);
    assert!(
        (pm - full.phase_margin_deg.unwrap()).abs() > 1.0,
        "the estimator costs phase"
    );
    // Uncertain: the sampled loops are not the full-state ones, and shards merge.
    let mut u = Uncertainty::none();
    u.push_list(Distribution::Uniform, "n_v=0.2,f_b=0.2")
        .unwrap();
    req.uncertainty = u;
    let whole = run(&req).unwrap();
    let state = run(&RobustRequest {
        feedback: None,
        ..req.clone()
    })
    .unwrap();
    let radii = |s: &bauv::robust::RobustSummary| s.quantiles.spectral_radius;
    assert_ne!(radii(&whole), radii(&state));
    let shards: Vec<_> = (0..3)
        .map(|k| run_shard(&req, Shard { k, m: 3 }).unwrap())
        .map(|s| serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap())
        .collect();
    assert_eq!(merge(&shards).unwrap(), whole);
    // The command line: --measure full is the full-state run.
    let args = [
        "robust",
        "--uniform",
        "n_v=0.2",
        "--samples",
        "30",
        "--json",
    ];
    let plain = common::bauv(&args);
    let mut with_full = args.to_vec();
    with_full.extend(["--measure", "full"]);
    assert_eq!(common::bauv(&with_full).stdout, plain.stdout);
    let mut psi = args.to_vec();
    psi.extend(["--measure", "psi"]);
    let o = common::bauv(&psi);
    assert_eq!(common::code(&o), 0, "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feedback"]["measurement"], "psi");
    for args in [
        vec!["robust", "--uniform", "n_v=0.2", "--rate-noise-degps", "1"],
        vec![
            "robust",
            "--uniform",
            "n_v=0.2",
            "--measure",
            "psi",
            "--ltr",
            "1",
        ],
        vec![
            "robust",
            "--uniform",
            "n_v=0.2",
            "--measure",
            "psi",
            "--sensor-noise-deg",
            "-1",
        ],
    ] {
        let o = common::bauv(&args);
        assert_eq!(common::code(&o), 2, "{args:?}");
        let err = common::stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("--"), "{args:?}: {err}");
    }
}

/// `bauv sweep --measure`: every point carries the output-feedback design of `analyze
/// --measure` at that point (estimator poles, LQG radius and margins), the CSV gains its
/// columns before `reason` in every row, and without --measure nothing changes.
#[test]
fn a_sweep_records_the_output_feedback_design_at_every_point() {
    use bauv::sweep::{self, Grid, SweepSettings};
    let grid = Grid {
        freq: vec![6.0, 8.0],
        d_cg: vec![0.0, 0.05, 0.1, 0.15],
        n_s: vec![2, 4],
    };
    for set in SETS {
        let fb = FeedbackSpec {
            measurement: set,
            ..FeedbackSpec::default()
        };
        let s = SweepSettings {
            feedback: Some(fb.clone()),
            ..SweepSettings::default()
        };
        let mut records = Vec::new();
        sweep::run(
            &grid,
            &s,
            |r| {
                records.push(r.clone());
                Ok(())
            },
            |_| {},
        )
        .unwrap();
        assert_eq!(records.len(), 16);
        let header = sweep::csv_header(&s);
        let columns = header.split(',').count();
        assert!(header.contains(",of_phase_margin_deg,") && header.ends_with(",reason"));
        for r in &records {
            let point = spec(r.freq, r.d_cg, r.n_s);
            let a = point.analyze().unwrap();
            let lqg = feedback::design(&point, &a, &fb).unwrap().unwrap();
            let of = r.output_feedback.as_ref().unwrap();
            assert_eq!(of.status, sweep::Status::Ok);
            assert_eq!(of.spectral_radius, Some(lqg.spectral_radius()));
            assert_eq!(
                of.estimator_spectral_radius,
                Some(lqg.kalman.spectral_radius())
            );
            let plant = point.plant().unwrap();
            assert_eq!(
                of.margins,
                Some(lqg.margins_sampled(&a.model, &plant, &point.fins))
            );
            // The sampled-data delay margin of the 7-state loop, PM/ω_c beside it.
            let m = of.margins.unwrap();
            assert!(m.delay_margin_searched_s.is_some(), "{m:?}");
            assert_eq!(m.pm_over_crossover_s, lqg.margins().pm_over_crossover_s);
            // The full-state part is the sweep without an estimator.
            assert_eq!(
                r.margins,
                Some(bauv::margins::of_lqr_sampled(
                    a.lqr.as_ref().unwrap(),
                    &a.model,
                    &plant,
                    &point.fins
                ))
            );
            assert_eq!(sweep::csv_row(r).split(',').count(), columns);
        }
    }
    let mut plain = Vec::new();
    sweep::run(
        &grid,
        &SweepSettings::default(),
        |r| {
            plain.push(r.clone());
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    assert!(plain.iter().all(|r| r.output_feedback.is_none()));
    assert_eq!(
        sweep::csv_header(&SweepSettings::default()),
        sweep::CSV_HEADER
    );
}

/// `bauv tune --measure`: the weights are chosen with the filter in the loop. The returned
/// design's margins and radius are those of `analyze --measure` at the returned weights (an
/// independent route: the design point, the filter and the LQG loop built afresh), the
/// full-state tuning's weights miss the margin spec once the filter is in the loop, and
/// `full` is the full-state tuning.
#[test]
fn tuning_with_the_estimator_in_the_loop() {
    use bauv::tune::{TuneSettings, TuneSpecs, TuneStatus, evaluate_with, tune, tune_with};
    let point = spec(8.0, 0.0, 4);
    let specs = TuneSpecs {
        settle_s: Some(6.0),
        min_phase_margin_deg: Some(22.0),
        ..TuneSpecs::default()
    };
    let settings = TuneSettings {
        global_points: 512,
        zoom_points: 64,
        polish_points: 64,
        ..TuneSettings::default()
    };
    let fb = FeedbackSpec::default();
    let state = tune(&point, &specs, &settings).unwrap();
    assert_eq!(state.status, TuneStatus::Met);
    let full = FeedbackSpec {
        measurement: Measurement::Full,
        ..FeedbackSpec::default()
    };
    assert_eq!(
        tune_with(&point, &specs, &settings, Some(&full)).unwrap(),
        state
    );
    let of = tune_with(&point, &specs, &settings, Some(&fb)).unwrap();
    assert_eq!(of.status, TuneStatus::Met, "{}", of.diagnosis());
    let note = of.feedback.as_ref().unwrap();
    assert_eq!(note.measurement, Measurement::Psi);
    // The independent route at the returned weights.
    let at = bauv::DesignSpec {
        weights: of.weights(),
        ..point.clone()
    };
    let a = at.analyze().unwrap();
    let lqg = feedback::design(&at, &a, &fb).unwrap().unwrap();
    let m = lqg.margins();
    let pm = of.margins.as_ref().unwrap().phase_margin_deg.unwrap();
    assert!((pm - m.phase_margin_deg.unwrap()).abs() < 1e-9, "{pm}");
    assert!(pm >= 22.0);
    assert!((of.spectral_radius.unwrap() - lqg.spectral_radius()).abs() < 1e-12);
    assert_eq!(of.closed_loop_poles.len(), 7);
    // The full-state weights judged with the filter: the margin spec fails.
    let judged = evaluate_with(&point, &specs, &settings, &state.weights(), Some(&fb)).unwrap();
    let pm_state = judged.margins.unwrap().phase_margin_deg.unwrap();
    let pm_full = state.margins.unwrap().phase_margin_deg.unwrap();
    assert!(pm_state < pm_full - 3.0, "{pm_state} vs {pm_full}");
    assert!(
        pm_full >= 22.0 && pm_state < 22.0,
        "{pm_state} vs {pm_full}"
    );
    assert_eq!(judged.status, TuneStatus::NotMet);
    for args in [
        vec!["tune", "--settle-s", "6", "--measure", "psi", "--ltr", "1"],
        vec![
            "tune",
            "--settle-s",
            "6",
            "--measure",
            "psi",
            "--process-noise",
            "-1,1",
        ],
    ] {
        let o = common::bauv(&args);
        assert_eq!(common::code(&o), 2, "{args:?}");
        let err = common::stderr(&o);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("--"), "{args:?}: {err}");
    }
}

/// The inverse law β = −K x̂ (+ reference terms) on the estimate, broken at β: the loop of
/// `inverse_loop_transfer` against a complex solve of the 6 × 6 loop built here, and its
/// closed-loop poles (roots of D + N) are the inverse loop's and the estimator's.
#[test]
fn the_inverse_law_on_the_estimate_matches_its_matrices() {
    for (f, d) in POINTS {
        let m = model(f, d, 4);
        let point = spec(f, d, 4).analyze().unwrap();
        let inv = point.inverse.as_ref().unwrap();
        let k = inv.feedback_gain(&m);
        let kd = DMatrix::from_row_slice(1, 3, k.as_slice());
        for set in SETS {
            for form in FORMS {
                let kf = filter(&m, set, form, 0.0);
                let a = dm3(&m.A_d);
                let b = DMatrix::from_column_slice(3, 1, m.B_d.as_slice());
                let i3 = DMatrix::<f64>::identity(3, 3);
                let mc = &kf.M * &kf.C;
                let lc = &kf.L * &kf.C;
                let (fx, y, k1, kh) = match form {
                    EstimatorForm::Predictor => (
                        lc.clone(),
                        &a - &lc - &b * &kd,
                        DMatrix::zeros(1, 3),
                        kd.clone(),
                    ),
                    EstimatorForm::Current => (
                        (&a - &b * &kd) * &mc,
                        (&a - &b * &kd) * (&i3 - &mc),
                        &kd * &mc,
                        &kd * (&i3 - &mc),
                    ),
                };
                let mut al = DMatrix::zeros(6, 6);
                al.view_mut((0, 0), (3, 3)).copy_from(&a);
                al.view_mut((3, 0), (3, 3)).copy_from(&fx);
                al.view_mut((3, 3), (3, 3)).copy_from(&y);
                let mut bl = DMatrix::zeros(6, 1);
                bl.view_mut((0, 0), (3, 1)).copy_from(&b);
                let mut kl = DMatrix::zeros(1, 6);
                kl.view_mut((0, 0), (1, 3)).copy_from(&k1);
                kl.view_mut((0, 3), (1, 3)).copy_from(&kh);
                let l = lqg::inverse_loop_transfer(&m, &k, &kf).unwrap();
                for i in 1..=200 {
                    let z =
                        Complex::from_polar(1.0, std::f64::consts::PI * (i as f64 - 0.5) / 200.0);
                    let want = loop_at(&al, &bl, &kl, z);
                    // The deadbeat gain is large (|K| ~ 1e2): two routes agree to about 1e-9 relative.
                    let got = l.eval_z(z);
                    assert!(
                        (got - want).norm() < 1e-7 * want.norm().max(1.0),
                        "{f} Hz {d} {set:?} {form:?}: {got} vs {want}"
                    );
                }
                let mut union: Vec<Complex<f64>> = (&a - &b * &kd)
                    .complex_eigenvalues()
                    .iter()
                    .copied()
                    .collect();
                union.extend(kf.poles.iter().copied());
                // Compared as polynomials (the deadbeat poles at 0 are repeated, and repeated
                // roots are found only to about ε^(1/m)): the separation identity, and the sum
                // N + D of the loop's own polynomials.
                let want = bauv::poly::from_roots(&union);
                let got = l.closed_loop_polynomial();
                let sum: Vec<f64> = l
                    .denominator()
                    .iter()
                    .enumerate()
                    .map(|(i, d)| {
                        let off = l.denominator().len() - l.numerator().len();
                        d + if i >= off {
                            l.numerator()[i - off]
                        } else {
                            0.0
                        }
                    })
                    .collect();
                for (a, b) in sum.iter().zip(&want) {
                    assert!(
                        (a - b).abs() < 1e-8,
                        "{f} {d} {set:?} {form:?}: N + D {sum:?}"
                    );
                }
                assert_eq!(want.len(), got.len());
                let scale = want.iter().fold(0.0f64, |m, c| m.max(c.abs()));
                for (a, b) in got.iter().zip(&want) {
                    assert!(
                        (a - b).abs() < 1e-9 * scale,
                        "{f} {d} {set:?} {form:?}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }
}
