//! LQG with integral action: the LQR gain of [`crate::control::lqr`] on the Kalman estimate of
//! [`crate::control::kalman`], its closed-loop poles, its loop margins at the fin input and
//! loop transfer recovery.
//!
//! The law (MATLAB `lqgreg` with the integrator of `lqi`; the integral state is the
//! controller's own and needs no estimate):
//!
//! ```text
//! β_k = −K_x x̂_k − k_I x_I[k],   K_a = [K_x, k_I]
//! x_I[k+1] = x_I[k] + ψ* − y_ψ[k]           (the measured heading)
//! x̂_k = x̂[k|k−1] (predictor form)  or  x̂[k|k] = x̂[k|k−1] + M (y_k − C_m x̂[k|k−1]) (current form)
//! ```
//!
//! **Closed loop and separation.** With the error e = x − x̂\[k|k−1\] the noise-free loop is block
//! triangular, \[\[A_a − B_a K_a, ·\], \[0, A_d − L C_m\]\], so its poles are the LQR's and the
//! estimator's ([`LqgDesign::closed_loop_poles`]). Two checks on the 7 × 7 loop in the original
//! coordinates (x, x̂\[k|k−1\], x_I): [`LqgDesign::separation_residual`], its determinant
//! det(zI − A_L + B_L K_L) against the product of the two factors at three points (part of
//! every design), and
//! [`LqgDesign::separation_error`], the eigenvalues of the 7 × 7 matrix matched pole by pole to
//! the union (on demand, shown by `analyze`).
//!
//! **Margins.** Every margin here is of a loop broken at the fin input β, in negative
//! feedback, with the controller a fixed system from the measurements to β whose estimator
//! is fed the controller's own β (MATLAB `loopsens`/`allmargin` on `lqgreg`'s regulator; the
//! plant-input loop of Doyle and Stein). In the state (x, x̂\[k|k−1\], x_I):
//!
//! ```text
//! x⁺  = A_d x + B_d u                                      (u: the plant input, loop broken)
//! x̂⁺  = L C_m x + (A_d − L C_m − B_d K_x) x̂ − B_d k_I x_I    predictor
//! x̂⁺  = (A_d − B_d K_x) M C_m x + (A_d − B_d K_x)(I − M C_m) x̂ − B_d k_I x_I   current
//! x_I⁺ = x_I − C_ψ x
//! β   = −K_L (x, x̂, x_I),   K_L = [0, K_x, k_I]  or  [K_x M C_m, K_x (I − M C_m), k_I]
//! L_LQG(z) = K_L (zI − A_L)⁻¹ B_L,   B_L = [B_d; 0; 0]
//! ```
//!
//! a seventh-order loop (its polynomials from the block structure, [`loop_transfer`]),
//! evaluated by [`crate::margins::margins`] as the full-state
//! loop L(z) = K_a (zI − A_a)⁻¹ B_a of [`crate::margins::of_lqr`] is ([`LqgDesign::margins`];
//! [`crate::feedback`] shows both side by side). LQG loops have no guaranteed margins
//! (Doyle 1978): these can be far smaller than the full-state loop's.
//!
//! **Loop transfer recovery** at the plant input (Doyle and Stein 1979; for sampled loops
//! Maciejowski 1985): the filter is redesigned with fictitious process noise q B_d B_dᵀ added
//! to G W Gᵀ, for q over a range. With the current form, L_LQG → K_a (zI − A_a)⁻¹ B_a as
//! q → ∞ when the transfer from β to the measurements has no zeros outside the unit circle.
//! Heading alone has the zeros of G(z) (every case of the paper has one outside), and the
//! estimator poles tend to the zeros inside the disk and to the mirror images 1/z̄ of those
//! outside: the mirrored zero stops the recovery. With heading and rate the two-output
//! transfer generically has no transmission zero at all, and the loop recovers.
//! [`recovery`] returns the margins of each q and the largest gap
//! max_ω |L_LQG − L_LQR| / |1 + L_LQR| on a grid (below 1 at every ω: the full-state loop's
//! stability carries over).
#![allow(non_snake_case)]

use nalgebra::{Complex, RowVector4, SMatrix, SVector};
use serde::Serialize;

use crate::control::kalman::{self, Covariances, EstimatorForm, KalmanDesign, Measurement};
use crate::control::lqr::LqrDesign;
use crate::discretize::DiscreteModel;
use crate::error::Result;
use crate::margins::{self, LoopTransfer, Margins};

/// States of the output-feedback loop: plant (3), estimate (3), integral (1).
pub(crate) const LOOP_ORDER: usize = 7;

/// The loop matrices (A_L, B_L, K_L) of the module docs.
pub(crate) type LoopMatrices = (
    SMatrix<f64, LOOP_ORDER, LOOP_ORDER>,
    SVector<f64, LOOP_ORDER>,
    SMatrix<f64, 1, LOOP_ORDER>,
);

/// An LQG design with integral action: the filter, the gain, the loop and the closed-loop
/// poles with the separation check. The loop margins are computed on demand
/// ([`LqgDesign::margins`]), and so are the eigenvalues of the 7 × 7 closed loop
/// ([`LqgDesign::closed_loop_eigenvalues`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqgDesign {
    /// The filter.
    pub kalman: KalmanDesign,
    /// The LQR gain K_a = \[K_x, k_I\].
    pub gain: RowVector4<f64>,
    /// L_LQG(z) = K_L (zI − A_L)⁻¹ B_L.
    pub loop_transfer: LoopTransfer,
    /// The closed-loop poles: the LQR poles and the estimator poles together, largest
    /// modulus first (the separation principle, checked by `separation_residual`).
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// The separation identity det(zI − A_L + B_L K_L) = det(zI − A_a + B_a K_a) ·
    /// det(zI − A_d + L C_m), checked at z = −1.5, 1.25, 2: the largest relative
    /// difference, the left side by LU of the 7 × 7 closed loop built from the law.
    pub separation_residual: f64,
}

impl LqgDesign {
    /// Margins of L_LQG at β (see the module docs).
    pub fn margins(&self) -> Margins {
        margins::margins(&self.loop_transfer)
    }

    /// [`LqgDesign::margins`] with the sampled-data delay margin of the 7-state loop
    /// (A_L, K_L) on `model`, the plant and fins it was made from
    /// ([`margins::DelayedLoop::of_loop`]).
    pub fn margins_sampled(
        &self,
        model: &DiscreteModel,
        plant: &crate::vehicle::YawModel,
        fins: &crate::fin::FinData,
    ) -> Margins {
        let m = self.margins();
        let (a_l, _, k_l) = loop_matrices(model, &self.gain, &self.kalman);
        let d = margins::DelayedLoop::of_loop(plant, fins, model, &a_l, &k_l)
            .margin(m.pm_over_crossover_samples);
        m.with_sampled_delay(d.as_ref())
    }

    /// Largest closed-loop pole modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.closed_loop_poles.first().map_or(0.0, |z| z.norm())
    }

    /// Eigenvalues of A_L − B_L K_L computed from the 7 × 7 matrix itself (the Francis
    /// iteration on stack arrays, [`crate::eig::hessenberg_qr`]), largest modulus first.
    pub fn closed_loop_eigenvalues(&self, model: &DiscreteModel) -> Vec<Complex<f64>> {
        closed_loop_eigenvalues_on(model, model, &self.gain, &self.kalman)
    }

    /// The largest distance between [`Self::closed_loop_eigenvalues`] and the union of the
    /// LQR and estimator poles, matched pole by pole.
    pub fn separation_error(&self, model: &DiscreteModel) -> f64 {
        match_error(
            &self.closed_loop_poles,
            &self.closed_loop_eigenvalues(model),
        )
    }
}

/// (A_L, B_L, K_L) of the output-feedback loop broken at β.
pub fn loop_matrices(
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    k: &KalmanDesign,
) -> LoopMatrices {
    loop_matrices_on(model, model, gain, k)
}

/// (A_L, B_L, K_L) of the loop broken at β with the controller (filter and gain) designed on
/// `model` and run on the plant `plant` (a sampled vehicle of a Monte Carlo run): the plant's
/// rows take `plant`'s A_d and B_d, the estimator's rows `model`'s.
pub fn loop_matrices_on(
    plant: &DiscreteModel,
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    k: &KalmanDesign,
) -> LoopMatrices {
    let A = model.A_d;
    let B = model.B_d;
    let Kx = gain.fixed_view::<1, 3>(0, 0).into_owned();
    let kI = gain[3];
    let I3 = nalgebra::Matrix3::<f64>::identity();
    let mut AL = SMatrix::<f64, LOOP_ORDER, LOOP_ORDER>::zeros();
    let mut KL = SMatrix::<f64, 1, LOOP_ORDER>::zeros();
    AL.fixed_view_mut::<3, 3>(0, 0).copy_from(&plant.A_d);
    let BKx = B * Kx;
    let (from_x, from_xhat) = match k.form {
        EstimatorForm::Predictor => {
            KL.fixed_view_mut::<1, 3>(0, 3).copy_from(&Kx);
            (k.LC, A - k.LC - BKx)
        }
        EstimatorForm::Current => {
            KL.fixed_view_mut::<1, 3>(0, 0).copy_from(&(Kx * k.MC));
            KL.fixed_view_mut::<1, 3>(0, 3)
                .copy_from(&(Kx * (I3 - k.MC)));
            ((A - BKx) * k.MC, (A - BKx) * (I3 - k.MC))
        }
    };
    AL.fixed_view_mut::<3, 3>(3, 0).copy_from(&from_x);
    AL.fixed_view_mut::<3, 3>(3, 3).copy_from(&from_xhat);
    AL.fixed_view_mut::<3, 1>(3, 6).copy_from(&(-B * kI));
    AL[(6, 2)] = -1.0;
    AL[(6, 6)] = 1.0;
    KL[6] = kI;
    let mut BL = SVector::<f64, LOOP_ORDER>::zeros();
    BL.fixed_rows_mut::<3>(0).copy_from(&plant.B_d);
    (AL, BL, KL)
}

/// L(z) = K_L (zI − A_L)⁻¹ B_L of [`loop_matrices_on`]: the controller designed on `model`
/// on the plant `plant`, where the separation principle no longer gives D + N. Built from
/// the loop's block structure, each factor a 3 × 3 resolvent (Leverrier on 3 × 3 blocks
/// only). With v = (zI − A_s)⁻¹ B_s = n_x/det_s, Y the estimate's block, g = −B k_I its
/// column from x_I, F_x its rows from x and R = K_x̂ adj(zI − Y):
///
/// ```text
/// L = K_x n_x/det_s + R F_x n_x/(det_Y det_s) − (R g + k_I det_Y) n_ψ/((z − 1) det_Y det_s)
/// D = det_s · det_Y · (z − 1)
/// ```
///
/// On the design model (`plant` = `model`) it equals [`loop_transfer`].
pub fn loop_transfer_on(
    plant: &DiscreteModel,
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    k: &KalmanDesign,
) -> Result<LoopTransfer> {
    let (AL, _, KL) = loop_matrices_on(plant, model, gain, k);
    block_loop(
        plant,
        &Blocks {
            Fx: AL.fixed_view::<3, 3>(3, 0).into_owned(),
            Y: AL.fixed_view::<3, 3>(3, 3).into_owned(),
            K1: KL.fixed_view::<1, 3>(0, 0).into_owned(),
            Kh: KL.fixed_view::<1, 3>(0, 3).into_owned(),
            integral: Some((AL.fixed_view::<3, 1>(3, 6).into_owned(), KL[6])),
        },
        model.period,
    )
}

/// The controller part of a loop broken at β in (x, x̂\[, x_I\]): x̂⁺ = F_x x + Y x̂ (+ g x_I),
/// β = −(K_1 x + K_x̂ x̂ (+ k_I x_I)), x_I⁺ = x_I − ψ.
struct Blocks {
    Fx: nalgebra::Matrix3<f64>,
    Y: nalgebra::Matrix3<f64>,
    K1: nalgebra::RowVector3<f64>,
    Kh: nalgebra::RowVector3<f64>,
    integral: Option<(nalgebra::Vector3<f64>, f64)>,
}

/// L(z) of the block-triangular loop (see [`loop_transfer_on`]): each factor a 3 × 3
/// resolvent by Leverrier; without the integral state the last term and the factor z − 1
/// drop out.
fn block_loop(plant: &DiscreteModel, b: &Blocks, period: f64) -> Result<LoopTransfer> {
    use crate::poly::mul;
    use crate::transfer::{characteristic, leverrier_columns};
    let As = plant.A_d;
    let det_s = characteristic(&As);
    // n_x(z) = N0 B z² + N1 B z + N2 B: column j of `nx` is the coefficient of z^(2−j).
    let nx = leverrier_columns(&As, &plant.B_d, &det_s);
    let det_y = characteristic(&b.Y);
    // adj(zI − Y) = I z² + (Y + c₁ I) z + (Y (Y + c₁ I) + c₂ I).
    let I3 = nalgebra::Matrix3::<f64>::identity();
    let n1 = b.Y + I3 * det_y[1];
    let n2 = b.Y * n1 + I3 * det_y[2];
    let R = [b.Kh, b.Kh * n1, b.Kh * n2]; // coefficients of z², z, 1
    let k1_nx: Vec<f64> = (0..3).map(|j| (b.K1 * nx.column(j))[0]).collect();
    // R F_x n_x: the products of R's and n_x's coefficients.
    let mut r_f_nx = vec![0.0; 5];
    for (a, r) in R.iter().enumerate() {
        let rf = r * b.Fx;
        for c in 0..3 {
            r_f_nx[a + c] += (rf * nx.column(c))[0];
        }
    }
    let add = |num: &mut Vec<f64>, p: &[f64], sign: f64| {
        let off = num.len() - p.len();
        for (i, c) in p.iter().enumerate() {
            num[off + i] += sign * c;
        }
    };
    match b.integral {
        Some((g, kI)) => {
            // R g + k_I det_Y (degree 3).
            let mut rg = vec![kI * det_y[0], 0.0, 0.0, 0.0];
            for (a, r) in R.iter().enumerate() {
                rg[a + 1] += (r * g)[0];
            }
            for (i, c) in det_y.iter().enumerate().skip(1) {
                rg[i] += kI * c;
            }
            let z1 = [1.0, -1.0];
            let n_psi = vec![nx[(2, 0)], nx[(2, 1)], nx[(2, 2)]];
            let mut num = vec![0.0; 7];
            add(&mut num, &mul(&mul(&k1_nx, &det_y), &z1), 1.0);
            add(&mut num, &mul(&r_f_nx, &z1), 1.0);
            add(&mut num, &mul(&rg, &n_psi), -1.0);
            let den = mul(&mul(&det_s, &det_y), &z1);
            LoopTransfer::new(&num, &den, period)
        }
        None => {
            let mut num = vec![0.0; 6];
            add(&mut num, &mul(&k1_nx, &det_y), 1.0);
            add(&mut num, &r_f_nx, 1.0);
            LoopTransfer::new(&num, &mul(&det_s, &det_y), period)
        }
    }
}

/// The loop of [`inverse_loop_transfer`] as matrices: state (x, x̂), F with the plant rows
/// A_d alone (β enters through B_d) and the gain K (β = −K (x, x̂)), for
/// [`crate::margins::DelayedLoop::of_loop`].
pub fn inverse_loop_matrices(
    model: &DiscreteModel,
    gain: &nalgebra::RowVector3<f64>,
    k: &KalmanDesign,
) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 1, 6>) {
    let (A, B) = (model.A_d, model.B_d);
    let I3 = nalgebra::Matrix3::<f64>::identity();
    let BK = B * gain;
    let (fx, y, k1, kh) = match k.form {
        EstimatorForm::Predictor => (k.LC, A - k.LC - BK, nalgebra::RowVector3::zeros(), *gain),
        EstimatorForm::Current => (
            (A - BK) * k.MC,
            (A - BK) * (I3 - k.MC),
            gain * k.MC,
            gain * (I3 - k.MC),
        ),
    };
    let mut f = SMatrix::<f64, 6, 6>::zeros();
    f.fixed_view_mut::<3, 3>(0, 0).copy_from(&A);
    f.fixed_view_mut::<3, 3>(3, 0).copy_from(&fx);
    f.fixed_view_mut::<3, 3>(3, 3).copy_from(&y);
    let mut kl = SMatrix::<f64, 1, 6>::zeros();
    kl.fixed_view_mut::<1, 3>(0, 0).copy_from(&k1);
    kl.fixed_view_mut::<1, 3>(0, 3).copy_from(&kh);
    (f, kl)
}

/// The inverse controller's state feedback β = −K x̂ on the estimate of the filter `k`,
/// broken at β: L(z) = K_L (zI − A_L)⁻¹ B_L in (x, x̂), the reference terms outside the loop
/// as in [`crate::margins::inverse_loop`]. Predictor: K_L = \[0, K\], x̂⁺ = L C x + (A − L C −
/// B K) x̂; current: K_L = \[K M C, K (I − M C)\], x̂⁺ = (A − B K)(M C x + (I − M C) x̂).
/// N/D from the block structure ([`loop_transfer_on`]); D + N by the separation principle,
/// det(zI − A + B K) · det(zI − A + L C), which the sum of N and D would give only to about
/// 1e-9 where the deadbeat gain is large.
pub fn inverse_loop_transfer(
    model: &DiscreteModel,
    gain: &nalgebra::RowVector3<f64>,
    k: &KalmanDesign,
) -> Result<LoopTransfer> {
    let plant = model;
    let (A, B) = (model.A_d, model.B_d);
    let I3 = nalgebra::Matrix3::<f64>::identity();
    let BK = B * gain;
    let blocks = match k.form {
        EstimatorForm::Predictor => Blocks {
            Fx: k.LC,
            Y: A - k.LC - BK,
            K1: nalgebra::RowVector3::zeros(),
            Kh: *gain,
            integral: None,
        },
        EstimatorForm::Current => Blocks {
            Fx: (A - BK) * k.MC,
            Y: (A - BK) * (I3 - k.MC),
            K1: gain * k.MC,
            Kh: gain * (I3 - k.MC),
            integral: None,
        },
    };
    let l = block_loop(plant, &blocks, model.period)?;
    use crate::poly::mul;
    use crate::transfer::characteristic;
    let cl = mul(&characteristic(&(A - BK)), &characteristic(&(A - k.LC)));
    LoopTransfer::with_closed_loop(l.numerator(), l.denominator(), &cl, model.period)
}

/// Eigenvalues of A_L − B_L K_L of [`loop_matrices_on`], largest modulus first (empty when
/// the iteration fails).
pub fn closed_loop_eigenvalues_on(
    plant: &DiscreteModel,
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    k: &KalmanDesign,
) -> Vec<Complex<f64>> {
    let (AL, BL, KL) = loop_matrices_on(plant, model, gain, k);
    let m = AL - BL * KL;
    let a: [[f64; LOOP_ORDER]; LOOP_ORDER] =
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
    let mut e = match crate::eig::hessenberg_qr(a) {
        Some(e) => e.to_vec(),
        None => crate::eig::eigenvalues_of(&m).unwrap_or_default(),
    };
    e.sort_by(|a, b| b.norm_sqr().total_cmp(&a.norm_sqr()));
    e
}

/// L_LQG(z) = N/D from the block structure of the loop, each factor a small characteristic
/// polynomial: D = det(zI − A_L) = det(zI − A_d) · det(zI − Y) · (z − 1), Y the estimate's
/// block of A_L (the loop is block triangular in x, then (x̂, x_I)), and by the separation
/// principle D + N = det(zI − A_a + B_a K_a) · det(zI − A_d + L C_m). Faddeev–LeVerrier on
/// the 7 × 7 matrix would lose up to about 1e-5 of the coefficients here.
pub fn loop_transfer(
    model: &DiscreteModel,
    gain: &RowVector4<f64>,
    k: &KalmanDesign,
) -> LoopTransfer {
    use crate::poly::mul;
    use crate::transfer::characteristic;
    let (AL, _, _) = loop_matrices(model, gain, k);
    let Y = AL.fixed_view::<3, 3>(3, 3).into_owned();
    let den = mul(
        &mul(&characteristic(&model.A_d), &characteristic(&Y)),
        &[1.0, -1.0],
    );
    let (A_a, B_a) = crate::control::lqr::augment(model);
    let lqr_cl = LoopTransfer::state_feedback(&A_a, &B_a, gain, model.period)
        .expect("a converged design has a finite gain on a fourth-order loop")
        .closed_loop_polynomial();
    let cl = mul(&lqr_cl, &characteristic(&(model.A_d - k.LC)));
    let num: Vec<f64> = cl.iter().zip(&den).map(|(c, d)| c - d).collect();
    LoopTransfer::with_closed_loop(&num[1..], &den, &cl, model.period)
        .expect("a converged design has a finite loop of order 7")
}

/// Points (real, outside the unit disk; every pole of a stabilizing design lies inside) where the separation
/// identity is checked by determinants.
const CHECK_POINTS: [f64; 3] = [-1.5, 1.25, 2.0];

/// max over [`CHECK_POINTS`] of |det(zI − A_L + B_L K_L) − (D + N)(z)| / |(D + N)(z)|, the
/// determinant by LU of the 7 × 7 closed loop.
fn separation_check(m: &SMatrix<f64, LOOP_ORDER, LOOP_ORDER>, cl: &[f64]) -> f64 {
    CHECK_POINTS
        .iter()
        .map(|&z| {
            let det = (SMatrix::<f64, LOOP_ORDER, LOOP_ORDER>::identity() * z - m).determinant();
            let want = cl.iter().fold(0.0, |acc, c| acc * z + c);
            (det - want).abs() / want.abs()
        })
        .fold(0.0f64, f64::max)
}

/// The largest distance between the poles `a` and their nearest unused matches in `b`
/// (∞ when the counts differ).
pub fn match_error(a: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let mut used = vec![false; b.len()];
    let mut worst = 0.0f64;
    for z in a {
        let best = b
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .min_by(|(_, p), (_, q)| (*p - z).norm().total_cmp(&(*q - z).norm()));
        match best {
            Some((i, p)) => {
                used[i] = true;
                worst = worst.max((p - z).norm());
            }
            None => return f64::INFINITY,
        }
    }
    worst
}

/// The LQG design from an LQR design and a filter.
pub fn design(model: &DiscreteModel, lqr: &LqrDesign, kalman: KalmanDesign) -> LqgDesign {
    let loop_transfer = loop_transfer(model, &lqr.gain, &kalman);
    let mut closed_loop_poles: Vec<Complex<f64>> = lqr
        .closed_loop_poles
        .iter()
        .chain(&kalman.poles)
        .copied()
        .collect();
    closed_loop_poles.sort_by(|a, b| b.norm_sqr().total_cmp(&a.norm_sqr()));
    let (AL, BL, KL) = loop_matrices(model, &lqr.gain, &kalman);
    let separation_residual =
        separation_check(&(AL - BL * KL), &loop_transfer.closed_loop_polynomial());
    LqgDesign {
        gain: lqr.gain,
        loop_transfer,
        closed_loop_poles,
        separation_residual,
        kalman,
    }
}

/// One point of the recovery curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecoveryPoint {
    /// Fictitious input noise q (Q_f = G W Gᵀ + q B_d B_dᵀ).
    pub q: f64,
    /// The filter's reason when there is none at this q.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Estimator poles.
    pub estimator_poles: Vec<Complex<f64>>,
    /// Relative residual of the filter's dual DARE.
    pub riccati_residual: Option<f64>,
    /// Margins of L_LQG at β.
    pub margins: Option<Margins>,
    /// max_ω |L_LQG − L_LQR| / |1 + L_LQR| over the grid of [`GAP_GRID`] frequencies.
    pub loop_gap: Option<f64>,
}

/// Frequencies (evenly spaced in ω over (0, π/T*]) of the recovery gap.
pub const GAP_GRID: usize = 1024;

pub use crate::sizing::MAX_LTR_Q;

pub use crate::sizing::MAX_LTR_POINTS;

/// The recovery curve for `qs` (each ≥ 0, at most [`MAX_LTR_Q`], at most
/// [`MAX_LTR_POINTS`] of them), with the noise `cov` and the form `form`.
pub fn recovery(
    model: &DiscreteModel,
    lqr: &LqrDesign,
    measurement: Measurement,
    form: EstimatorForm,
    cov: &Covariances,
    qs: &[f64],
) -> Result<Vec<RecoveryPoint>> {
    if qs.len() > MAX_LTR_POINTS {
        return Err(crate::Error::invalid(
            "ltr",
            format!("{} values", qs.len()),
            format!("at most {MAX_LTR_POINTS} values"),
        ));
    }
    for &q in qs {
        if q > MAX_LTR_Q {
            return Err(crate::Error::invalid(
                "ltr",
                crate::error::format_value(q),
                format!("each q must be at most {MAX_LTR_Q:e}"),
            ));
        }
    }
    let target = margins::lqr_loop(lqr, model);
    let n = model.period;
    let omegas: Vec<f64> = (1..=GAP_GRID)
        .map(|i| std::f64::consts::PI / n * i as f64 / GAP_GRID as f64)
        .collect();
    let mut out = Vec::with_capacity(qs.len());
    for &q in qs {
        match kalman::design(model, measurement, form, cov, q)? {
            Ok(k) => {
                let poles = k.poles.clone();
                let l = loop_transfer(model, &lqr.gain, &k);
                let gap = omegas
                    .iter()
                    .map(|&w| {
                        let t = target.at(w);
                        (l.at(w) - t).norm() / (t + 1.0).norm()
                    })
                    .fold(0.0f64, f64::max);
                out.push(RecoveryPoint {
                    q,
                    reason: None,
                    estimator_poles: poles,
                    riccati_residual: Some(k.riccati_residual),
                    margins: Some(margins::margins(&l)),
                    loop_gap: Some(gap),
                });
            }
            Err(e) => out.push(RecoveryPoint {
                q,
                reason: Some(e.reason),
                estimator_poles: Vec::new(),
                riccati_residual: None,
                margins: None,
                loop_gap: None,
            }),
        }
    }
    Ok(out)
}

/// Zeros of the transfer from β to the measured outputs: the zeros of G(z) for `psi`; for
/// `psi,r` the common zeros of both channels (transmission zeros; generically none).
pub fn measured_zeros(model: &DiscreteModel, measurement: Measurement) -> Vec<Complex<f64>> {
    let g = crate::transfer::PulseTransfer::new(model);
    match measurement {
        Measurement::Psi => g.zeros.clone(),
        Measurement::Full => Vec::new(),
        Measurement::PsiR => {
            let c = nalgebra::RowVector3::new(0.0, 1.0, 0.0);
            let r = crate::transfer::numerator_of(&c, &model.A_d, &model.B_d);
            let scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            g.zeros
                .iter()
                .copied()
                .filter(|&z| {
                    let v = crate::poly::eval(&r, z).norm();
                    let size = scale * (1.0 + z.norm()).powi(2);
                    v <= 1e-9 * size
                })
                .collect()
        }
    }
}

/// The estimator poles that loop transfer recovery tends to for heading alone: each zero of
/// G(z) inside the disk, the mirror image 1/z̄ of each outside, and 0 for each missing zero.
pub fn recovery_limit_poles(model: &DiscreteModel) -> Vec<Complex<f64>> {
    let zeros = measured_zeros(model, Measurement::Psi);
    let mut v: Vec<Complex<f64>> = zeros
        .iter()
        .map(|&z| if z.norm() > 1.0 { 1.0 / z.conj() } else { z })
        .collect();
    while v.len() < 3 {
        v.push(Complex::new(0.0, 0.0));
    }
    v.sort_by(|a, b| b.norm_sqr().total_cmp(&a.norm_sqr()));
    v
}
