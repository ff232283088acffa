//! Step 5 of the careful path: the single-input gain from the stable roots of the
//! return-difference polynomial, with its a posteriori bound.
#![allow(non_snake_case)]

use nalgebra::{Complex, SMatrix};

use super::{Dd, finite, fro, solve_dd};

/// A complex double-double number, for the roots of the return-difference polynomial.
#[derive(Debug, Clone, Copy, Default)]
struct Cd(Dd, Dd);

impl Cd {
    fn re(x: Dd) -> Self {
        Cd(x, Dd::default())
    }
    fn add(self, o: Cd) -> Cd {
        Cd(self.0.add(o.0), self.1.add(o.1))
    }
    fn sub(self, o: Cd) -> Cd {
        Cd(self.0.sub(o.0), self.1.sub(o.1))
    }
    fn mul(self, o: Cd) -> Cd {
        Cd(
            self.0.mul(o.0).sub(self.1.mul(o.1)),
            self.0.mul(o.1).add(self.1.mul(o.0)),
        )
    }
    fn div(self, o: Cd) -> Cd {
        let den = o.0.mul(o.0).add(o.1.mul(o.1));
        let re = self.0.mul(o.0).add(self.1.mul(o.1));
        let im = self.1.mul(o.0).sub(self.0.mul(o.1));
        Cd(re.div(den), im.div(den))
    }
    fn to_c(self) -> Complex<f64> {
        Complex::new(self.0.0 + self.0.1, self.1.0 + self.1.1)
    }
    fn from_c(z: Complex<f64>) -> Self {
        Cd(Dd::new(z.re), Dd::new(z.im))
    }
    fn norm(self) -> f64 {
        self.to_c().norm()
    }
}

/// The rounding of one double-double operation: |fl(x ± y) − (x ± y)| ≤ G (|x| + |y|) and
/// |fl(x y) − x y| ≤ G |x y|, G = 2⁻¹⁰³ = 8u² (u = 2⁻⁵³). `Dd`'s sum (exact two-sum of the
/// leading parts, the trailing parts added in double, renormalized) rounds by at most 4u²
/// (|x| + |y|), its product (exact product of the leading parts, the cross terms in double)
/// by 7u² |x y| (Joldes, Muller, Popescu 2017); the rest of 8u² covers the second-order
/// terms that the running error bounds below drop and their own rounding in double.
const G: f64 = 1.0 / (1u128 << 103) as f64;

/// The polynomial (ascending coefficients) and its derivative at w.
fn eval_cd(p: &[Dd], w: Cd) -> (Cd, Cd) {
    let (mut v, mut dv) = (Cd::default(), Cd::default());
    for &c in p.iter().rev() {
        dv = dv.mul(w).add(v);
        v = v.mul(w).add(Cd::re(c));
    }
    (v, dv)
}

/// The stable root z of z² − w z + 1 = 0, z = 2/(w + s), s² = (w − 2)(w + 2), |w + s|
/// largest; with a bound on |z + 1/z − w| (the computed value of it, plus its rounding): the
/// computed z is the exact root for that nearby w.
fn stable_z(w: Cd) -> Option<(Cd, f64)> {
    let two = Cd::re(Dd::new(2.0));
    let t = w.sub(two).mul(w.add(two));
    let mut s = Cd::from_c(t.to_c().sqrt());
    for _ in 0..3 {
        if s.norm() == 0.0 {
            return None;
        }
        s = s.add(t.div(s)).mul(Cd::re(Dd::new(0.5)));
    }
    let (p1, p2) = (w.add(s), w.sub(s));
    let den = if p1.norm() >= p2.norm() { p1 } else { p2 };
    let z = two.div(den);
    let zn = z.norm();
    let back =
        z.add(Cd::re(Dd::new(1.0)).div(z)).sub(w).norm() + 8.0 * G * (zn + 1.0 / zn + w.norm());
    Some((z, back))
}

/// The return-difference function at a point z, from φ and n evaluated there rather than
/// from the coefficients in w: with φ*(z) = z^N φ(1/z) and n*(z) = z^{N−1} n(1/z),
///
/// ```text
/// z^N L(z) = R φ(z) φ*(z) + z n*(z)ᵀ Q n(z)
/// ```
///
/// (Q symmetrized, as in the coefficients of q). Returns the computed L(z) and an upper bound
/// on |L(z)| for the exact a_k and n_k (errors at most ea, en), a running error bound: each
/// polynomial's error is Σ (e_k + 4(d + 1)g|p_k|)|z|^{deg}, d its degree, as for q; each
/// complex product of computed factors x̂, ŷ (errors ex, ey) adds |x̂|ey + ex|ŷ| + ex ey and
/// rounds by at most 4g|x̂||ŷ| (two products here: 8g), each complex sum by 2g(|x̂| + |ŷ|).
/// Next to z = 1, where φ(z), φ*(z) and n(z) all nearly vanish, every term of this bound is a
/// product with one of them, so it is far below the error of q's coefficients (whose terms,
/// of size one, cancel there).
fn return_difference_at<const N: usize>(
    z: Cd,
    a: &[Dd],
    ea: &[f64],
    nv: &[Vec<Dd>],
    en: &[Vec<f64>],
    Q: &SMatrix<f64, N, N>,
    R: f64,
) -> (Cd, f64) {
    let g = G;
    let zn = z.norm();
    let horner = |coef: &[f64], x: f64| coef.iter().rev().fold(0.0, |s, &c| s * x + c);
    // A polynomial (ascending) at z, with its error bound.
    let at = |p: &[Dd], e: &[f64]| -> (Cd, f64) {
        let bound: Vec<f64> = p
            .iter()
            .zip(e)
            .map(|(x, e)| e + 4.0 * p.len() as f64 * g * x.abs())
            .collect();
        (eval_cd(p, z).0, horner(&bound, zn))
    };
    let rev = |v: &[Dd]| v.iter().rev().copied().collect::<Vec<_>>();
    let revf = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
    // φ(z) = Σ a_k z^{N−k}, φ*(z) = Σ a_k z^k.
    let (f, ef) = at(&rev(a), &revf(ea));
    let (fs, efs) = at(a, ea);
    // n_j(z) = Σ_k n_{k,j} z^{N−1−k}, n*_j(z) = Σ_k n_{k,j} z^k.
    let mut nz = Vec::with_capacity(N);
    let mut ns = Vec::with_capacity(N);
    for j in 0..N {
        let col: Vec<Dd> = nv.iter().map(|x| x[j]).collect();
        let ecol: Vec<f64> = en.iter().map(|x| x[j]).collect();
        nz.push(at(&rev(&col), &revf(&ecol)));
        ns.push(at(&col, &ecol));
    }
    let prod =
        |x: (Cd, f64), y: (Cd, f64)| -> f64 { x.0.norm() * y.1 + x.1 * y.0.norm() + x.1 * y.1 };
    let t1 = Cd::re(Dd::new(R)).mul(f).mul(fs);
    let e1 = R.abs() * prod((f, ef), (fs, efs)) + 8.0 * g * t1.norm();
    let (mut sq, mut esq) = (Cd::default(), 0.0);
    for i in 0..N {
        for j in 0..N {
            if Q[(i, j)] == 0.0 && Q[(j, i)] == 0.0 {
                continue;
            }
            // ½(Q_ij + Q_ji) is exact in double-double.
            let qs = Dd::new(Q[(i, j)]).add(Dd::new(Q[(j, i)])).mul(Dd::new(0.5));
            let t = Cd::re(qs).mul(ns[i].0).mul(nz[j].0);
            esq += qs.abs() * prod(ns[i], nz[j])
                + 8.0 * g * t.norm()
                + 2.0 * g * (sq.norm() + t.norm());
            sq = sq.add(t);
        }
    }
    let t2 = z.mul(sq);
    let e2 = zn * esq + 4.0 * g * zn * sq.norm();
    let pz = t1.add(t2);
    let ep = e1 + e2 + 2.0 * g * (t1.norm() + t2.norm());
    let mut zN = Cd::re(Dd::new(1.0));
    for _ in 0..N {
        zN = zN.mul(z);
    }
    let bound = (pz.norm() + ep) / zn.powi(N as i32) * (1.0 + 1e-12);
    (pz.div(zN), bound)
}

/// The optimal gain of a single-input problem without forming P: by the return-difference
/// identity
///
/// ```text
/// S φ_c(z) φ_c(1/z) = R φ(z) φ(1/z) + n(1/z)ᵀ Q n(z),   n(z) = adj(zI − A) B,
/// ```
///
/// φ = det(zI − A), the closed-loop poles are the stable roots of the right-hand side, a
/// palindromic polynomial: in w = z + 1/z it has degree N, and a reciprocal pair next to
/// z = 1 (the pole near a zero just outside the circle, and its mirror image) is one simple
/// root w ≈ 2. Its coefficients (Faddeev–LeVerrier), the roots in w (Newton-polished), the
/// stable z and φ_c, and K = e_Nᵀ C⁻¹ φ_c(A) (Ackermann, C the reachability matrix) are all
/// computed in double-double arithmetic. The bound on ‖K − K_exact‖/‖K‖ is a posteriori: by
/// the determinant lemma det(zI − A + BK) = φ(z) + K adj(zI − A) B is affine in K, so
/// K − K_exact = Σ_k r_k L_k with r the residual of the rounded K's closed-loop coefficients
/// against the exact φ_c and L_k = e_Nᵀ C⁻¹ A^{N−k} the Ackermann rows. That sum is computed
/// signed, and to it are added, each times ‖L_k‖ (at most 1/(1 − τ) times the computed rows',
/// τ = 64Nuκ(C)): the error of φ_c's coefficients (from inclusion radii of the w roots, by
/// Rouché or else Smith, mapped through z with |dz/dw| = |z|²/|1 − z²| and a 1.03 allowance
/// for its change over the disk, and expanded over the product), and the rounding of r and of
/// the computed a_k and n_k. Every rounding term is a running error bound derived from the
/// double-double operations' rounding (`G`): of Faddeev–LeVerrier's a_k, n_k and M_k, of
/// the Laurent coefficients and q (so the radii hold for the exact q, not only the computed
/// one), of Horner's evaluation, of z from w and of φ_c from z.
///
/// Next to w = 2 (z = 1) q's coefficients, of size one, cancel in q(w): their error bound,
/// some hundred G relative, is what limits the root there, and through |dz/dw| ≈ 1/(2|1 − z|)
/// it grows as the pole approaches 1. There q is also evaluated as L(z) at the computed stable
/// z of w (`return_difference_at`): from φ, φ* and n, n* evaluated at z, each of which nearly
/// vanishes next to z = 1, so every term of its running bound is a product with a small
/// factor. That evaluation gives the root its last Newton steps in w, wherever its bound is
/// the smaller of the two, and the radii: |q(w_i)| is bounded by the smaller of the
/// coefficients' bound and |L(z_i)| + β(|q'(w_i)| + its error) + ½β² max|q''|, Taylor's
/// bound from ŵ = z_i + 1/z_i, where q(ŵ) = L(z_i), to w_i, |ŵ − w_i| ≤ β (the computed
/// |z_i + 1/z_i − w_i| plus its rounding).
/// `None` if M ≠ 1, a solve breaks down, a root is not well separated or lies on the circle.
#[allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)] // NaN must fail the tests; i indexes several arrays
pub(super) fn spectral_factor_gain<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
) -> Option<(SMatrix<f64, M, N>, f64, Vec<Complex<f64>>)> {
    if M != 1 || N == 0 {
        return None;
    }
    let d = Dd::new;
    let Ad: Vec<Dd> = (0..N * N).map(|x| d(A[(x / N, x % N)])).collect();
    let matmul = |a: &[Dd], b: &[Dd]| -> Vec<Dd> {
        (0..N * N)
            .map(|x| {
                let (i, j) = (x / N, x % N);
                (0..N).fold(Dd::default(), |s, l| s.add(a[i * N + l].mul(b[l * N + j])))
            })
            .collect()
    };
    // Faddeev–LeVerrier: adj(zI − A) = Σ_k z^{N−1−k} M_k, φ(z) = Σ_k a_k z^{N−k}; with
    // running bounds ea, en, eM on the absolute errors of the computed a_k, n_k = M_k B and
    // M_k against those of the data A, B (see `G`).
    let g = G;
    let mut a = vec![d(1.0)];
    let mut ea = vec![0.0; N + 1];
    let mut nv: Vec<Vec<Dd>> = Vec::new();
    let mut en: Vec<Vec<f64>> = Vec::new();
    let mut Mk: Vec<Dd> = (0..N * N)
        .map(|x| d(f64::from(u8::from(x / N == x % N))))
        .collect();
    let mut eM = vec![0.0; N * N];
    let dot = (N as f64 + 1.0) * g;
    for k in 1..=N {
        nv.push(
            (0..N)
                .map(|i| (0..N).fold(Dd::default(), |s, l| s.add(Mk[i * N + l].mul(d(B[(l, 0)])))))
                .collect(),
        );
        en.push(
            (0..N)
                .map(|i| {
                    (0..N)
                        .map(|l| (eM[i * N + l] + dot * Mk[i * N + l].abs()) * B[(l, 0)].abs())
                        .sum()
                })
                .collect(),
        );
        let AM = matmul(&Ad, &Mk);
        let eAM: Vec<f64> = (0..N * N)
            .map(|x| {
                let (i, j) = (x / N, x % N);
                (0..N)
                    .map(|l| A[(i, l)].abs() * (eM[l * N + j] + dot * Mk[l * N + j].abs()))
                    .sum()
            })
            .collect();
        let tr = (0..N).fold(Dd::default(), |s, i| s.add(AM[i * N + i]));
        let etr: f64 = (0..N)
            .map(|i| eAM[i * N + i] + dot * AM[i * N + i].abs())
            .sum();
        let ak = tr.div(d(k as f64)).neg();
        ea[k] = etr / k as f64 + 4.0 * g * ak.abs();
        a.push(ak);
        Mk = AM;
        eM = eAM;
        for i in 0..N {
            eM[i * N + i] += ea[k] + g * (Mk[i * N + i].abs() + ak.abs());
            Mk[i * N + i] = Mk[i * N + i].add(ak);
        }
    }
    // Laurent coefficients c_m, m = 0..N, of R φ(z)φ(1/z) + n(1/z)ᵀ Q n(z).
    // With running error bounds ec, ecn: each term's propagated error and two products'
    // rounding, each sum's rounding.
    let r = d(R[(0, 0)]);
    let ra = R[(0, 0)].abs();
    let mut c = vec![Dd::default(); N + 1];
    let mut cneg = vec![Dd::default(); N + 1];
    let (mut ec, mut ecn) = (vec![0.0; N + 1], vec![0.0; N + 1]);
    let mut accumulate = |m: isize, v: Dd, e: f64| {
        let (acc, err) = if m >= 0 {
            (&mut c[m as usize], &mut ec[m as usize])
        } else {
            (&mut cneg[(-m) as usize], &mut ecn[(-m) as usize])
        };
        *err += e + g * (acc.abs() + v.abs());
        *acc = acc.add(v);
    };
    for k in 0..=N {
        for l in 0..=N {
            let v = r.mul(a[k]).mul(a[l]);
            let e = ra * (ea[k] * a[l].abs() + a[k].abs() * ea[l]) + 2.0 * g * v.abs();
            accumulate(l as isize - k as isize, v, e);
        }
    }
    for k in 0..N {
        for l in 0..N {
            let mut v = Dd::default();
            let mut e = 0.0;
            for i in 0..N {
                for j in 0..N {
                    if Q[(i, j)] != 0.0 {
                        let t = d(Q[(i, j)]).mul(nv[k][i]).mul(nv[l][j]);
                        e += Q[(i, j)].abs()
                            * (en[k][i] * nv[l][j].abs() + nv[k][i].abs() * en[l][j])
                            + 2.0 * g * t.abs()
                            + g * (v.abs() + t.abs());
                        v = v.add(t);
                    }
                }
            }
            accumulate(k as isize - l as isize, v, e);
        }
    }
    for m in 1..=N {
        ec[m] = 0.5 * (ec[m] + ecn[m] + g * (c[m].abs() + cneg[m].abs()));
        c[m] = c[m].add(cneg[m]).mul(d(0.5));
    }
    // In w = z + 1/z: z^m + z^{−m} = D_m(w), D_0 = 2, D_1 = w, D_m = w D_{m−1} − D_{m−2}.
    let mut q = vec![Dd::default(); N + 1];
    let mut eq = vec![0.0; N + 1];
    q[0] = c[0];
    eq[0] = ec[0];
    let (mut dm2, mut dm1) = (vec![d(2.0)], vec![Dd::default(), d(1.0)]);
    for (m, cm) in c.iter().enumerate().skip(1) {
        let dm = if m == 1 {
            dm1.clone()
        } else {
            let mut x = vec![Dd::default(); m + 1];
            for (i, v) in dm1.iter().enumerate() {
                x[i + 1] = x[i + 1].add(*v);
            }
            for (i, v) in dm2.iter().enumerate() {
                x[i] = x[i].sub(*v);
            }
            dm2 = dm1;
            dm1 = x.clone();
            x
        };
        for (i, v) in dm.iter().enumerate() {
            // D_m's coefficients are small integers, exact.
            let t = cm.mul(*v);
            eq[i] += v.abs() * ec[m] + g * t.abs() + g * (q[i].abs() + t.abs());
            q[i] = q[i].add(t);
        }
    }
    let lead = q[N];
    if lead.0 == 0.0 {
        return None;
    }
    let desc: Vec<f64> = q.iter().rev().map(|x| x.0).collect();
    let w0 = crate::poly::roots(&desc);
    if w0.len() != N || w0.iter().any(|w| !(w.re.is_finite() && w.im.is_finite())) {
        return None;
    }
    let mut w: Vec<Cd> = w0.iter().map(|&z| Cd::from_c(z)).collect();
    for wi in w.iter_mut() {
        for _ in 0..8 {
            let (v, dv) = eval_cd(&q, *wi);
            if dv.norm() == 0.0 {
                return None;
            }
            *wi = wi.sub(v.div(dv));
        }
    }
    // Where evaluating q through φ and n at z bounds its error more tightly than through q's
    // coefficients (next to w = 2), a few more Newton steps with that evaluation.
    let scale: Vec<f64> = q
        .iter()
        .zip(&eq)
        .map(|(x, e)| 4.0 * (N as f64 + 1.0) * g * x.abs() + e)
        .collect();
    let horner = |coef: &[f64], x: f64| coef.iter().rev().fold(0.0, |s, &c| s * x + c);
    let ra0 = R[(0, 0)];
    let at_z = |w: Cd| {
        stable_z(w).map(|(z, back)| (z, back, return_difference_at(z, &a, &ea, &nv, &en, Q, ra0)))
    };
    for wi in w.iter_mut() {
        for _ in 0..4 {
            let Some((_, _, (lv, lb))) = at_z(*wi) else {
                break;
            };
            if !(lb - lv.norm() < horner(&scale, wi.norm())) {
                break;
            }
            let (_, dv) = eval_cd(&q, *wi);
            if dv.norm() == 0.0 {
                return None;
            }
            *wi = wi.sub(lv.div(dv));
        }
    }
    // Inclusion radii for the roots of the exact q. |q(w_i)| is at most the computed value,
    // plus Horner's rounding in complex double-double (each step's complex product and sum
    // round by at most 4g times |v w| + |q_k|, so the whole by 4(N + 1)g Σ|q_k||w|^k), plus
    // the coefficients' own error Σ eq_k |w|^k; q' likewise (its recurrence rounds twice
    // per step: 8(N + 1)g). By Rouché, the disk |w − w_i| ≤ ρ_i = 1.01|q(w_i)|/|q'(w_i)|
    // holds exactly one root when ½ ρ_i max|q''| ≤ 0.009|q'(w_i)| (then on its circle
    // |q(w_i)| + ½ρ_i² max|q''| ≤ (1/1.01 + 0.009) ρ_i |q'(w_i)| < ρ_i |q'(w_i)|, the size
    // of the linear term); where that fails at any root, Smith's radii
    // N|q(w_i)|/(|lead| Π|w_i − w_j|), the leading coefficient at its smallest.
    let lead_min = lead.abs() - eq[N];
    if !(lead_min > 0.0) {
        return None;
    }
    let mut zs = Vec::with_capacity(N);
    let mut radius = vec![0.0; N];
    let mut smith = vec![0.0; N];
    let mut rouche = true;
    for i in 0..N {
        let (v, dv) = eval_cd(&q, w[i]);
        let wn = w[i].norm();
        let noise = horner(&scale, wn);
        let d1: Vec<f64> = (1..=N).map(|k| k as f64 * 2.0 * scale[k]).collect();
        let slope = dv.norm() - horner(&d1, wn);
        let d2: Vec<f64> = (2..=N)
            .map(|k| (k * (k - 1)) as f64 * (q[k].abs() + eq[k]) * (1.0 + 1e-12))
            .collect();
        // |q(w_i)| for the exact q: from the coefficients, or from L at the computed z_i,
        // which is q at ŵ = z_i + 1/z_i, |ŵ − w_i| ≤ back, by Taylor's bound from there.
        let (zi, back, (_, lb)) = at_z(w[i])?;
        let via_z =
            lb + back * (dv.norm() + horner(&d1, wn)) + 0.5 * back * back * horner(&d2, wn + back);
        let qw = (v.norm() + noise).min(via_z);
        zs.push((zi, back));
        let rho = 1.01 * qw / slope;
        rouche &=
            slope > 0.0 && rho.is_finite() && 0.5 * rho * horner(&d2, wn + rho) <= 0.009 * slope;
        radius[i] = rho;
        let mut den = lead_min;
        for j in 0..N {
            if j != i {
                den *= w[i].sub(w[j]).norm();
            }
        }
        smith[i] = (N as f64) * qw / den;
        if !smith[i].is_finite() {
            return None;
        }
    }
    if !rouche {
        radius = smith;
    }
    for i in 0..N {
        for j in 0..N {
            if i != j && radius[i] + radius[j] >= 0.5 * w[i].sub(w[j]).norm() {
                return None;
            }
        }
    }
    // The stable z of z² − w z + 1 = 0 (`stable_z`).
    let mut z: Vec<Cd> = Vec::with_capacity(N);
    let mut zerr = Vec::with_capacity(N);
    for i in 0..N {
        let (zi, back) = zs[i];
        let zc = zi.to_c();
        let gap = (Complex::new(1.0, 0.0) - zc * zc).norm();
        // The computed z_i is the exact root for w_i + δ, δ = z_i + 1/z_i − w_i (evaluated,
        // with its rounding): its distance to the exact q's root is |dz/dw| = |z|²/|1 − z²|
        // times radius + |δ|, to first order (doubled for the rest, at the separation below).
        // Along the segment to w_i + dw the derivative −z/s (s = 1/z − z, |s| = gap/|z|)
        // changes little: |s²| by at most η = (2|w| + dw) dw/|s|² relative, |z| by about
        // μ = dw/|s|. With both at most 1e-2, |dz/dw| stays within 1.03 of its value here.
        let dw = radius[i] + back;
        let s_abs = gap / zc.norm();
        let eta = (2.0 * w[i].norm() + dw) * dw / (s_abs * s_abs);
        let mu = dw / s_abs;
        if !(zc.norm() < 1.0)
            || dw * zc.norm_sqr() / gap > 1e-3 * gap
            || !(eta <= 1e-2 && mu <= 1e-2)
        {
            return None;
        }
        zerr.push(1.03 * dw * zc.norm_sqr() / gap);
        z.push(zi);
    }
    // φ_c = Π (z − z_i), descending; and for each i the product without it.
    let from_roots = |roots: &[Cd]| -> Vec<Cd> {
        let mut p = vec![Cd::re(d(1.0))];
        for &rt in roots {
            let mut next = vec![Cd::default(); p.len() + 1];
            for (k, &x) in p.iter().enumerate() {
                next[k] = next[k].add(x);
                next[k + 1] = next[k + 1].sub(x.mul(rt));
            }
            p = next;
        }
        p
    };
    let cc: Vec<Dd> = from_roots(&z).iter().map(|x| x.0).collect();
    // Forming φ_c rounds by at most 4g per root and step times the coefficients of
    // Π (z + |z_i|).
    let zabs: Vec<Cd> = z.iter().map(|x| Cd::re(d(-x.norm()))).collect();
    let mut dc: Vec<f64> = from_roots(&zabs)
        .iter()
        .map(|x| 4.0 * (N as f64) * g * x.norm())
        .collect();
    // Moving each z_i by at most zerr_i moves φ_c's coefficients by at most those of
    // Π (z + |z_i| + zerr_i) − Π (z + |z_i|) (expand the product over subsets).
    let moved: Vec<Cd> = z
        .iter()
        .zip(&zerr)
        .map(|(x, e)| Cd::re(d(-(x.norm() + e))))
        .collect();
    for (k, (hi, lo)) in from_roots(&moved).iter().zip(from_roots(&zabs)).enumerate() {
        dc[k] += (hi.0.sub(lo.0)).abs() * (1.0 + 1e-12);
    }
    // Ackermann: y = e_Nᵀ C⁻¹, L_k = y A^{N−k}, K = Σ_k c_k L_k.
    let mut ctrb = vec![Dd::default(); N * N];
    let mut col: Vec<Dd> = (0..N).map(|i| d(B[(i, 0)])).collect();
    for j in 0..N {
        for i in 0..N {
            ctrb[i * N + j] = col[i];
        }
        col = (0..N)
            .map(|i| (0..N).fold(Dd::default(), |s, l| s.add(Ad[i * N + l].mul(col[l]))))
            .collect();
    }
    let ident: Vec<Dd> = (0..N * N)
        .map(|x| d(f64::from(u8::from(x / N == x % N))))
        .collect();
    let cinv = solve_dd(ctrb.clone(), ident, N, N)?;
    let kappa = ctrb.iter().map(|x| x.0 * x.0).sum::<f64>().sqrt()
        * cinv.iter().map(|x| x.0 * x.0).sum::<f64>().sqrt();
    let mut L: Vec<Vec<Dd>> = vec![Vec::new(); N + 1];
    let mut row: Vec<Dd> = cinv[(N - 1) * N..].to_vec();
    for k in (0..=N).rev() {
        L[k] = row.clone();
        row = (0..N)
            .map(|j| (0..N).fold(Dd::default(), |s, l| s.add(row[l].mul(Ad[l * N + j]))))
            .collect();
    }
    let norm = |v: &[Dd]| v.iter().map(|x| x.0 * x.0).sum::<f64>().sqrt();
    let Kd: Vec<Dd> = (0..N)
        .map(|j| (0..=N).fold(Dd::default(), |s, k| s.add(cc[k].mul(L[k][j]))))
        .collect();
    let K = SMatrix::<f64, M, N>::from_fn(|_, j| Kd[j].0 + Kd[j].1);
    let kn = fro(&K);
    // The computed L_k are the exact Ackermann rows to a relative κ(C)·u (a factor 2 below).
    let u = 2f64.powi(-104);
    let tau = 64.0 * (N as f64) * u * kappa;
    if !(tau <= 0.5) {
        return None;
    }
    // A posteriori: det(zI − A + BK) = φ(z) + K adj(zI − A) B (determinant lemma), so the
    // rounded K's closed-loop coefficients are a_k + K n_{k−1}, exactly affine in K, and
    // K − K_exact = Σ_k (a_k + K n_{k−1} − c*_k) L_k. With |c − c*| ≤ dc, and the rounding of
    // a and n (entries of powers of A times B) and of this evaluation:
    let mut delta = vec![Dd::default(); N];
    let mut err = 0.0;
    for k in 1..=N {
        let mut rk = a[k].sub(cc[k]);
        let mut mag = a[k].abs() + cc[k].abs();
        for j in 0..N {
            rk = rk.add(d(K[(0, j)]).mul(nv[k - 1][j]));
            mag += K[(0, j)].abs() * nv[k - 1][j].abs();
        }
        for (x, l) in delta.iter_mut().zip(&L[k]) {
            *x = x.add(rk.mul(*l));
        }
        let data: f64 = ea[k] + (0..N).map(|j| K[(0, j)].abs() * en[k - 1][j]).sum::<f64>();
        let round = 8.0 * (N as f64) * u * mag + data;
        // ‖L_k‖ of the exact rows, at most 1/(1 − τ) times the computed ones'.
        err += (dc[k] + round) * norm(&L[k]) / (1.0 - tau);
    }
    // The residual's image, signed (its terms cancel: K's own rounding to double is in it).
    err += norm(&delta) * (1.0 + 128.0 * (N as f64) * u * kappa);
    let bound = err / kn;
    // The poles of A − BK for this very K: roots of φ(z) + K adj(zI − A) B (coefficients in
    // double-double), Newton-polished from the z_i. Eigenvalues of A − BK in double lose
    // the pole next to 1 where K is large.
    let mut ch = vec![d(1.0)];
    for k in 1..=N {
        ch.push((0..N).fold(a[k], |s, j| s.add(d(K[(0, j)]).mul(nv[k - 1][j]))));
    }
    ch.reverse();
    let mut poles = Vec::with_capacity(N);
    for &zi in &z {
        let mut p = zi;
        for _ in 0..6 {
            let (v, dv) = eval_cd(&ch, p);
            if dv.norm() == 0.0 {
                return None;
            }
            p = p.sub(v.div(dv));
        }
        poles.push(p.to_c());
    }
    poles.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
    (finite(&K) && kn > 0.0 && bound.is_finite() && poles.iter().all(|p| p.norm().is_finite()))
        .then_some((K, bound.max(f64::EPSILON), poles))
}

/// κ_K, the first-order condition number of [`super::gain_condition`] (every nonzero entry x
/// of A, B, Q and R moved to x(1 + t), κ = ‖Σ_p |∂K/∂t_p|‖_F / ‖K‖_F), for a gain from
/// [`spectral_factor_gain`], by central differences of that route itself. Next to a zero at
/// z = 1 P is huge and both ways of reaching dK through it fail in finite precision: P from
/// a Stein equation in double is wrong by many orders, and even the exact P leaves a Stein
/// operator of condition number up to 1e49 for dP, so the formula's κ is off by up to 1e6
/// either way. The route's K is known to its own bound e (about 1e-12 there), and K moves
/// smoothly with the data while the perturbation stays well inside the distance to the
/// crossing; so for each direction p, with x± = x(1 ± δ) rounded (the step h = x₊ − x₋
/// exact),
///
/// ```text
/// ∂K/∂t_p ≈ x (K(x₊) − K(x₋)) / h
/// ```
///
/// Its error has two parts. The route's rounding, at most x (e₊‖K₊‖ + e₋‖K₋‖)/h by the
/// route's own bounds (rigorous); summed over p it must stay below 1% of the estimate. The
/// truncation, O(δ²) times K''' : where K behaves like c/(s − s₀) near the crossing s₀
/// (which is what makes κ large), the relative second difference r = ‖K₊ + K₋ − 2K‖ /
/// ‖K₊ − K₋‖ (less its rounding) is the ratio δ/|s − s₀| and the central difference's
/// relative truncation r²/(1 − r²); r must stay below 1e-2. δ starts at 2⁻³⁰ and is
/// adapted: divided (toward r ≈ 1e-3) when r is too large or a perturbed route fails, multiplied
/// by 16 when the rounding part is too large, within [2⁻⁵⁰, 2⁻²⁰], for at most eight passes.
/// An accepted estimate is within 1% + 1e-4 of κ where the model holds; it can underestimate
/// only by that (and, beyond the model, by a third-derivative term that the check on r
/// bounds only heuristically). `None` if no pass is accepted, the caller then uses the
/// formula. Q is symmetrized inside the route, so an off-diagonal Q entry moves as half a
/// symmetric pair (identical for the diagonal weights of the LQR design).
pub(super) fn route_gain_condition<const N: usize, const M: usize>(
    A: &SMatrix<f64, N, N>,
    B: &SMatrix<f64, N, M>,
    Q: &SMatrix<f64, N, N>,
    R: &SMatrix<f64, M, M>,
    K: &SMatrix<f64, M, N>,
    own: f64,
) -> Option<f64> {
    let kn = fro(K);
    if M != 1 || !(kn > 0.0 && kn.is_finite()) {
        return None;
    }
    let dirs = super::perturbation_directions(A, B, Q, R);
    let route = |m: u8, i: usize, j: usize, x: f64| {
        let (mut A, mut B, mut Q, mut R) = (*A, *B, *Q, *R);
        match m {
            0 => A[(i, j)] = x,
            1 => B[(i, j)] = x,
            2 => Q[(i, j)] = x,
            _ => R[(i, j)] = x,
        }
        spectral_factor_gain(&A, &B, &Q, &R).map(|(K, e, _)| (K, e))
    };
    let (lo, hi) = (2f64.powi(-50), 2f64.powi(-20));
    let mut delta = 2f64.powi(-30);
    for _ in 0..8 {
        let mut sum = SMatrix::<f64, M, N>::zeros();
        let (mut noise, mut r) = (0.0f64, 0.0f64);
        let mut failed = false;
        for &(m, i, j, x) in &dirs {
            let (xp, xm) = (x + x * delta, x - x * delta);
            let h = xp - xm;
            let (Some((Kp, ep)), Some((Km, em))) = (route(m, i, j, xp), route(m, i, j, xm)) else {
                failed = true;
                break;
            };
            let s = (x / h).abs();
            let first = fro(&(Kp - Km));
            let round = ep * fro(&Kp) + em * fro(&Km);
            sum += (Kp - Km).abs() * s;
            noise += round * s;
            let second = (fro(&(Kp + Km - K * 2.0)) - round - 2.0 * own * kn).max(0.0);
            if first > 0.0 {
                r = r.max(second / first);
            }
        }
        let total = fro(&sum);
        if failed || !total.is_finite() || r > 1e-2 {
            // Too close to the crossing for this step: shrink toward r ≈ 1e-3.
            let f = if failed || !r.is_finite() {
                1e-3
            } else {
                (1e-3 / r).max(1e-4)
            };
            delta *= f;
        } else if noise > 1e-2 * total {
            delta *= 16.0;
        } else {
            let k = total / kn;
            return (k.is_finite() && k > 0.0).then_some(k);
        }
        if !(lo..=hi).contains(&delta) {
            return None;
        }
    }
    None
}
