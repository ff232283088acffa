//! The polynomial kernel of the margins: real roots in an interval, isolated exactly (one per
//! monotone interval between consecutive roots of the derivative, recursively) and refined by
//! safeguarded Newton steps; the extremum polynomial of a ratio; the Schur–Cohn test.

use super::{CAP, MAX_ORDER};

/// P′Q − PQ′ (ascending), whose roots are the extrema of P/Q.
pub(super) fn extremum_polynomial(p: &[f64], q: &[f64]) -> [f64; CAP] {
    let mut w = [0.0; CAP];
    for i in 0..p.len() {
        for j in 0..q.len() {
            // d/dx (x^i) x^j − x^i d/dx (x^j) = (i − j) x^{i+j−1}
            if i != j {
                w[i + j - 1] += (i as f64 - j as f64) * p[i] * q[j];
            }
        }
    }
    w
}

/// p(x) and p′(x), ascending coefficients.
pub(super) fn eval_with_derivative(p: &[f64], x: f64) -> (f64, f64) {
    let (mut f, mut df) = (0.0, 0.0);
    for &c in p.iter().rev() {
        df = df * x + f;
        f = f * x + c;
    }
    (f, df)
}

/// The real roots of p (ascending coefficients) in \[lo, hi\], ascending, into `out`; returns
/// how many. Each lies in an interval between consecutive roots of p′ where p is monotone, so
/// a sign change brackets exactly one; it is refined by Newton steps kept inside the bracket
/// (bisection otherwise). A root where p touches zero without changing sign (even
/// multiplicity) is found only if p vanishes exactly there.
///
/// `p` has at most [`CAP`] coefficients; \[lo, hi\] and the roots are in the unit of x.
pub fn real_roots(p: &[f64], lo: f64, hi: f64, out: &mut [f64; CAP]) -> usize {
    roots_where(p, lo, hi, out, false)
}

/// As [`real_roots`]; with `falling`, only the roots where p changes from positive to
/// negative as x increases (the maxima in x of a ratio whose derivative's numerator is p).
pub(super) fn roots_where(
    p: &[f64],
    lo: f64,
    hi: f64,
    out: &mut [f64; CAP],
    falling: bool,
) -> usize {
    let scale = p.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return 0;
    }
    let mut len = p.len();
    while len > 0 && p[len - 1].abs() <= 1e-14 * scale {
        len -= 1;
    }
    let p = &p[..len];
    match len {
        0 | 1 => 0,
        2 => {
            let x = -p[0] / p[1];
            if (lo..=hi).contains(&x) && !(falling && p[1] > 0.0) {
                out[0] = x;
                1
            } else {
                0
            }
        }
        3 if !falling => {
            // c₀ + c₁x + c₂x²: the cancellation-free quadratic formula.
            let (c0, c1, c2) = (p[0], p[1], p[2]);
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if disc < 0.0 {
                return 0;
            }
            let q = -0.5 * (c1 + disc.sqrt().copysign(c1));
            let (mut r1, mut r2) = (q / c2, if q != 0.0 { c0 / q } else { q / c2 });
            if r1 > r2 {
                std::mem::swap(&mut r1, &mut r2);
            }
            let mut count = 0;
            for r in [r1, r2] {
                if (lo..=hi).contains(&r) && (count == 0 || r > out[0]) {
                    out[count] = r;
                    count += 1;
                }
            }
            count
        }
        _ => {
            let mut dp = [0.0; CAP];
            for i in 1..len {
                dp[i - 1] = i as f64 * p[i];
            }
            let mut crit = [0.0; CAP];
            let m = real_roots(&dp[..len - 1], lo, hi, &mut crit);
            let mut count = 0;
            let mut push = |x: f64, count: &mut usize| {
                if *count == 0 || x > out[*count - 1] {
                    out[*count] = x;
                    *count += 1;
                }
            };
            let (mut a, mut fa) = (lo, eval_with_derivative(p, lo).0);
            for &bnd in crit[..m].iter().chain(std::iter::once(&hi)) {
                let fb = eval_with_derivative(p, bnd).0;
                if fa == 0.0 {
                    if !falling {
                        push(a, &mut count);
                    }
                } else if fa * fb < 0.0 && !(falling && fa < 0.0) {
                    push(bracketed_root(p, a, bnd, fa, fb), &mut count);
                }
                a = bnd;
                fa = fb;
            }
            if fa == 0.0 && !falling {
                push(hi, &mut count);
            }
            count
        }
    }
}

/// The root of p in (a, b), where p(a) = fa and p(b) = fb have opposite signs: Newton steps
/// from the regula-falsi point, kept inside the shrinking bracket (bisection otherwise).
pub(super) fn bracketed_root(p: &[f64], mut a: f64, mut b: f64, fa: f64, fb: f64) -> f64 {
    let neg_at_a = fa < 0.0;
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    for _ in 0..100 {
        let (f, df) = eval_with_derivative(p, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == neg_at_a {
            a = x;
        } else {
            b = x;
        }
        let mut next = x - f / df;
        if !(next > a && next < b) {
            next = 0.5 * (a + b);
        }
        if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs().max(1e-3) || b - a <= f64::EPSILON {
            return next;
        }
        x = next;
    }
    x
}

/// Schur–Cohn test: every root of the real polynomial (ascending coefficients) strictly
/// inside the unit circle. Each step replaces p by (p_n p(z) − p₀ p̃(z))/z, p̃ the reversed
/// polynomial, which keeps the roots inside iff |p₀| < |p_n|.
///
/// # Panics
///
/// If `p` has more than [`MAX_ORDER`] + 1 coefficients.
pub fn schur_stable(p: &[f64]) -> bool {
    let mut a = [0.0; MAX_ORDER + 1];
    let mut len = p.len();
    a[..len].copy_from_slice(p);
    while len > 1 {
        let (lead, c0) = (a[len - 1], a[0]);
        if c0.abs() >= lead.abs() || c0.is_nan() {
            return false;
        }
        let mut next = [0.0; MAX_ORDER + 1];
        for i in 1..len {
            next[i - 1] = lead * a[i] - c0 * a[len - 1 - i];
        }
        len -= 1;
        let s = next[..len].iter().fold(0.0f64, |m, c| m.max(c.abs()));
        if s == 0.0 || !s.is_finite() {
            return false;
        }
        for (i, c) in next[..len].iter().enumerate() {
            a[i] = c / s;
        }
    }
    true
}
