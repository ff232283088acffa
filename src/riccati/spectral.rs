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

/// The polynomial (ascending coefficients) and its derivative at w.
fn eval_cd(p: &[Dd], w: Cd) -> (Cd, Cd) {
    let (mut v, mut dv) = (Cd::default(), Cd::default());
    for &c in p.iter().rev() {
        dv = dv.mul(w).add(v);
        v = v.mul(w).add(Cd::re(c));
    }
    (v, dv)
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
/// signed, and to it are added Smith's inclusion radii of the w roots propagated to first
/// order (doubled) through z and φ_c's coefficients, and the rounding of r, each times ‖L_k‖.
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
    // Faddeev–LeVerrier: adj(zI − A) = Σ_k z^{N−1−k} M_k, φ(z) = Σ_k a_k z^{N−k}.
    let mut a = vec![d(1.0)];
    let mut nv: Vec<Vec<Dd>> = Vec::new();
    let mut Mk: Vec<Dd> = (0..N * N)
        .map(|x| d(f64::from(u8::from(x / N == x % N))))
        .collect();
    for k in 1..=N {
        nv.push(
            (0..N)
                .map(|i| (0..N).fold(Dd::default(), |s, l| s.add(Mk[i * N + l].mul(d(B[(l, 0)])))))
                .collect(),
        );
        let AM = matmul(&Ad, &Mk);
        let tr = (0..N).fold(Dd::default(), |s, i| s.add(AM[i * N + i]));
        let ak = tr.div(d(k as f64)).neg();
        a.push(ak);
        Mk = AM;
        for i in 0..N {
            Mk[i * N + i] = Mk[i * N + i].add(ak);
        }
    }
    // Laurent coefficients c_m, m = 0..N, of R φ(z)φ(1/z) + n(1/z)ᵀ Q n(z).
    let r = d(R[(0, 0)]);
    let mut c = vec![Dd::default(); N + 1];
    let mut cneg = vec![Dd::default(); N + 1];
    for k in 0..=N {
        for l in 0..=N {
            let m = l as isize - k as isize;
            let v = r.mul(a[k]).mul(a[l]);
            if m >= 0 {
                c[m as usize] = c[m as usize].add(v);
            } else {
                cneg[(-m) as usize] = cneg[(-m) as usize].add(v);
            }
        }
    }
    for k in 0..N {
        for l in 0..N {
            let m = k as isize - l as isize;
            let mut v = Dd::default();
            for i in 0..N {
                for j in 0..N {
                    if Q[(i, j)] != 0.0 {
                        v = v.add(d(Q[(i, j)]).mul(nv[k][i]).mul(nv[l][j]));
                    }
                }
            }
            if m >= 0 {
                c[m as usize] = c[m as usize].add(v);
            } else {
                cneg[(-m) as usize] = cneg[(-m) as usize].add(v);
            }
        }
    }
    for m in 1..=N {
        c[m] = c[m].add(cneg[m]).mul(d(0.5));
    }
    // In w = z + 1/z: z^m + z^{−m} = D_m(w), D_0 = 2, D_1 = w, D_m = w D_{m−1} − D_{m−2}.
    let mut q = vec![Dd::default(); N + 1];
    q[0] = c[0];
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
            q[i] = q[i].add(cm.mul(*v));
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
    // Smith's inclusion radii, with the rounding of the evaluation.
    let scale: Vec<f64> = q.iter().map(|x| x.0.abs()).collect();
    let mut radius = vec![0.0; N];
    for i in 0..N {
        let (v, _) = eval_cd(&q, w[i]);
        let wn = w[i].norm();
        let noise = 1e-30 * scale.iter().rev().fold(0.0, |s, &x| s * wn + x);
        let mut den = lead.0.abs();
        for j in 0..N {
            if j != i {
                den *= w[i].sub(w[j]).norm();
            }
        }
        radius[i] = (N as f64) * (v.norm() + noise) / den;
        if !radius[i].is_finite() {
            return None;
        }
    }
    for i in 0..N {
        for j in 0..N {
            if i != j && radius[i] + radius[j] >= 0.5 * w[i].sub(w[j]).norm() {
                return None;
            }
        }
    }
    // The stable z of z² − w z + 1 = 0: z = 2/(w + s), s² = (w − 2)(w + 2), |w + s| largest.
    let two = Cd::re(d(2.0));
    let mut z: Vec<Cd> = Vec::with_capacity(N);
    let mut zerr = Vec::with_capacity(N);
    for i in 0..N {
        let t = w[i].sub(two).mul(w[i].add(two));
        let mut s = Cd::from_c(t.to_c().sqrt());
        for _ in 0..3 {
            if s.norm() == 0.0 {
                return None;
            }
            s = s.add(t.div(s)).mul(Cd::re(d(0.5)));
        }
        let (p1, p2) = (w[i].add(s), w[i].sub(s));
        let den = if p1.norm() >= p2.norm() { p1 } else { p2 };
        let zi = two.div(den);
        let zc = zi.to_c();
        let gap = (Complex::new(1.0, 0.0) - zc * zc).norm();
        if !(zc.norm() < 1.0) || radius[i] * zc.norm_sqr() / gap > 1e-3 * gap {
            return None;
        }
        zerr.push(2.0 * radius[i] * zc.norm_sqr() / gap);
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
    let mut dc = vec![0.0; N + 1];
    for i in 0..N {
        let others: Vec<Cd> = (0..N).filter(|&j| j != i).map(|j| z[j]).collect();
        for (k, x) in from_roots(&others).iter().enumerate() {
            dc[k + 1] += 2.0 * zerr[i] * x.norm();
        }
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
    if !(64.0 * (N as f64) * u * kappa <= 0.5) {
        return None;
    }
    // A posteriori: det(zI − A + BK) = φ(z) + K adj(zI − A) B (determinant lemma), so the
    // rounded K's closed-loop coefficients are a_k + K n_{k−1}, exactly affine in K, and
    // K − K_exact = Σ_k (a_k + K n_{k−1} − c*_k) L_k. With |c − c*| ≤ dc, and the rounding of
    // a and n (entries of powers of A times B) and of this evaluation:
    let an = 1.0 + fro(A);
    let bn = fro(B);
    let data_err = 1e3 * (N as f64) * u * an.powi(N as i32) * (1.0 + bn);
    let kabs: f64 = K.iter().map(|x| x.abs()).sum();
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
        let round = 8.0 * (N as f64) * u * mag + data_err * (1.0 + kabs);
        err += 2.0 * (dc[k] + round) * norm(&L[k]);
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
