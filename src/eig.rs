//! Eigenvalues of small real matrices with a bounded iteration.
//!
//! nalgebra's `complex_eigenvalues` runs the Schur QR iteration with machine-epsilon
//! deflation and no iteration limit, which can loop forever on structured matrices
//! (companion forms, exact zeros). Here the iteration is bounded, the deflation tolerance is
//! relaxed step by step, and a fixed orthogonal similarity breaks exceptional structure.

use nalgebra::{Complex, DMatrix, DVector, Schur};

/// Eigenvalues of a square matrix, largest modulus first; `None` for non-finite input or if
/// every attempt fails to converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = m.nrows();
    if n != m.ncols() || !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    if n == 0 {
        return Some(Vec::new());
    }
    let iters = 100 * n.max(3);
    let attempt = |a: &DMatrix<f64>| {
        [4.0 * f64::EPSILON, 1e-14, 1e-12]
            .iter()
            .find_map(|&eps| Schur::try_new(a.clone(), eps, iters))
            .map(|s| s.complex_eigenvalues())
    };
    let values = attempt(m).or_else(|| {
        // A Householder reflection H = I − 2vvᵀ/vᵀv with a generic v: H m H has the same
        // eigenvalues and none of m's zero pattern.
        let v = DVector::from_fn(n, |i, _| 1.0 + 0.37 * i as f64 + 0.11 * (i * i) as f64);
        let h = DMatrix::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
        attempt(&(&h * m * &h))
    })?;
    let mut e: Vec<_> = values.iter().copied().collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Some(e)
}

/// Eigenvalues of a fixed-size matrix, largest modulus first. Up to 4×4 (the sizes of the
/// design model and its integral augmentation) a reduction to Hessenberg form and the Francis
/// double-shift QR iteration run on stack arrays ([`hessenberg_qr`]); should that not converge,
/// or for larger sizes, the bounded Schur iteration runs instead.
pub fn eigenvalues_of<const N: usize>(
    m: &nalgebra::SMatrix<f64, N, N>,
) -> Option<Vec<Complex<f64>>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    if N <= 4 {
        let a: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        if let Some(e) = hessenberg_qr(a) {
            // Largest modulus first; the squared modulus orders the same and needs no hypot.
            let mut e = e.to_vec();
            e.sort_by(|a, b| b.norm_sqr().total_cmp(&a.norm_sqr()));
            return Some(e);
        }
    }
    macro_rules! fixed {
        ($t:ty, $k:expr) => {{
            let a = <$t>::from_column_slice(m.as_slice());
            [4.0 * f64::EPSILON, 1e-14, 1e-12]
                .iter()
                .find_map(|&eps| Schur::try_new(a, eps, 100 * $k))
                .map(|s| {
                    let mut e: Vec<_> = s.complex_eigenvalues().iter().copied().collect();
                    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
                    e
                })
        }};
    }
    let fast = match N {
        3 => fixed!(nalgebra::Matrix3<f64>, 3),
        4 => fixed!(nalgebra::Matrix4<f64>, 4),
        _ => None,
    };
    fast.or_else(|| eigenvalues(&DMatrix::from_column_slice(N, N, m.as_slice())))
}

/// Eigenvalues of a small dense matrix (row-major) by balancing, reduction to upper Hessenberg form
/// (Gaussian elimination with partial pivoting) and the Francis double-shift QR iteration with
/// exceptional shifts (the EISPACK `balanc`/`elmhes`/`hqr` sequence). Complex pairs come out exactly
/// conjugate, the one with positive imaginary part first. `None` if some eigenvalue takes more
/// than 30 iterations or the input is not finite.
#[allow(clippy::needless_range_loop)] // rows k, k+1, k+2 are updated together
pub fn hessenberg_qr<const N: usize>(mut a: [[f64; N]; N]) -> Option<[Complex<f64>; N]> {
    if !a.iter().flatten().all(|x| x.is_finite()) {
        return None;
    }
    // Balancing: a diagonal similarity by powers of two (exact) that evens out row and column
    // norms, so that rounding is relative to the balanced matrix's smaller norm.
    for _ in 0..64 {
        let mut done = true;
        for i in 0..N {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in (0..N).filter(|&j| j != i) {
                c += a[j][i].abs();
                r += a[i][j].abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > r * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                for v in a[i].iter_mut() {
                    *v /= f;
                }
                for row in a.iter_mut() {
                    row[i] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    // Reduction to Hessenberg form by stabilized elementary similarity transformations.
    for m in 1..N.saturating_sub(1) {
        let mut x = 0.0f64;
        let mut piv = m;
        for (j, row) in a.iter().enumerate().skip(m) {
            if row[m - 1].abs() > x.abs() {
                x = row[m - 1];
                piv = j;
            }
        }
        if piv != m {
            a.swap(piv, m);
            for row in a.iter_mut() {
                row.swap(piv, m);
            }
        }
        if x != 0.0 {
            for i in m + 1..N {
                let y = a[i][m - 1] / x;
                if y != 0.0 {
                    a[i][m - 1] = 0.0;
                    let (upper, lower) = a.split_at_mut(i);
                    for (t, s) in lower[0][m..].iter_mut().zip(&upper[m][m..]) {
                        *t -= y * s;
                    }
                    for row in a.iter_mut() {
                        row[m] += y * row[i];
                    }
                }
            }
        }
    }
    let mut out = [Complex::new(0.0, 0.0); N];
    let mut found = 0usize;
    let mut anorm = 0.0;
    for (i, row) in a.iter().enumerate() {
        for v in &row[i.saturating_sub(1)..] {
            anorm += v.abs();
        }
    }
    let sign = |a: f64, b: f64| if b >= 0.0 { a.abs() } else { -a.abs() };
    let mut nn = N as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            let n = nn as usize;
            // Look for a single small subdiagonal element.
            let mut l = 0usize;
            for ll in (1..=n).rev() {
                let mut s = a[ll - 1][ll - 1].abs() + a[ll][ll].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[ll][ll - 1].abs() + s == s {
                    a[ll][ll - 1] = 0.0;
                    l = ll;
                    break;
                }
            }
            let mut x = a[n][n];
            if l == n {
                out[found] = Complex::new(x + t, 0.0);
                found += 1;
                nn -= 1;
            } else {
                let mut y = a[n - 1][n - 1];
                let mut w = a[n][n - 1] * a[n - 1][n];
                if l == n - 1 {
                    // A 2×2 block: two real roots or a complex pair.
                    let p = 0.5 * (y - x);
                    let q = p * p + w;
                    let z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        let z = p + sign(z, p);
                        let lo = if z != 0.0 { x - w / z } else { x + z };
                        out[found] = Complex::new(x + z, 0.0);
                        out[found + 1] = Complex::new(lo, 0.0);
                    } else {
                        out[found] = Complex::new(x + p, z);
                        out[found + 1] = Complex::new(x + p, -z);
                    }
                    found += 2;
                    nn -= 2;
                } else {
                    if its == 30 {
                        return None;
                    }
                    if its == 10 || its == 20 {
                        // Exceptional shift.
                        t += x;
                        for (i, row) in a.iter_mut().enumerate().take(n + 1) {
                            row[i] -= x;
                        }
                        let s = a[n][n - 1].abs() + a[n - 1][n - 2].abs();
                        x = 0.75 * s;
                        y = x;
                        w = -0.4375 * s * s;
                    }
                    its += 1;
                    // Look for two consecutive small subdiagonal elements.
                    let (mut p, mut q, mut r): (f64, f64, f64);
                    let mut m = n - 2;
                    loop {
                        let z = a[m][m];
                        let rr = x - z;
                        let ss = y - z;
                        p = (rr * ss - w) / a[m + 1][m] + a[m][m + 1];
                        q = a[m + 1][m + 1] - z - rr - ss;
                        r = a[m + 2][m + 1];
                        let inv = 1.0 / (p.abs() + q.abs() + r.abs());
                        p *= inv;
                        q *= inv;
                        r *= inv;
                        if m == l {
                            break;
                        }
                        let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                        let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                        if u + v == v {
                            break;
                        }
                        m -= 1;
                    }
                    for i in m + 2..=n {
                        a[i][i - 2] = 0.0;
                        if i != m + 2 {
                            a[i][i - 3] = 0.0;
                        }
                    }
                    // The double QR step on rows l..=n and columns m..=n.
                    for k in m..n {
                        if k != m {
                            p = a[k][k - 1];
                            q = a[k + 1][k - 1];
                            r = if k != n - 1 { a[k + 2][k - 1] } else { 0.0 };
                            x = p.abs() + q.abs() + r.abs();
                            if x != 0.0 {
                                let inv = 1.0 / x;
                                p *= inv;
                                q *= inv;
                                r *= inv;
                            }
                        }
                        let s = sign((p * p + q * q + r * r).sqrt(), p);
                        if s != 0.0 {
                            if k == m {
                                if l != m {
                                    a[k][k - 1] = -a[k][k - 1];
                                }
                            } else {
                                a[k][k - 1] = -s * x;
                            }
                            p += s;
                            let (inv_s, inv_p) = (1.0 / s, 1.0 / p);
                            x = p * inv_s;
                            y = q * inv_s;
                            let z = r * inv_s;
                            q *= inv_p;
                            r *= inv_p;
                            for j in k..=n {
                                let mut p = a[k][j] + q * a[k + 1][j];
                                if k != n - 1 {
                                    p += r * a[k + 2][j];
                                    a[k + 2][j] -= p * z;
                                }
                                a[k + 1][j] -= p * y;
                                a[k][j] -= p * x;
                            }
                            let mmin = n.min(k + 3);
                            for row in a.iter_mut().take(mmin + 1).skip(l) {
                                let mut p = x * row[k] + y * row[k + 1];
                                if k != n - 1 {
                                    p += z * row[k + 2];
                                    row[k + 2] -= p * r;
                                }
                                row[k + 1] -= p * q;
                                row[k] -= p;
                            }
                        }
                    }
                }
            }
            if nn < 0 || l as isize >= nn - 1 {
                break;
            }
        }
    }
    out.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(out)
}
