//! Estimates from samples: proportions with their 95 % interval, quantiles, rank correlation.
//!
//! The interval of a proportion is Wilson's score interval,
//!
//! ```text
//! p̂ = k/n,  z = 1.959964,  centre = (p̂ + z²/2n) / (1 + z²/n),
//! half-width = z / (1 + z²/n) · √(p̂(1 − p̂)/n + z²/4n²)
//! ```
//!
//! which keeps close to its nominal 95 % coverage for small n and for p̂ near 0 or 1, where
//! the normal (Wald) interval collapses to a point.

use serde::{Deserialize, Serialize};

/// The two-sided 95 % normal quantile.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A proportion k/n with its Wilson 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Proportion {
    /// Successes k.
    pub count: usize,
    /// Trials n.
    pub of: usize,
    /// k/n (0 when n = 0).
    pub fraction: f64,
    /// Wilson 95 % interval \[low, high\] (\[0, 1\] when n = 0).
    pub ci95: [f64; 2],
}

/// The Wilson 95 % score interval of k successes in n trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 (k = n) the lower (upper) end is 0 (1) exactly, not a rounding residue.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

impl Proportion {
    /// k of n, with its interval.
    pub fn new(count: usize, of: usize) -> Self {
        Proportion {
            count,
            of,
            fraction: if of == 0 {
                0.0
            } else {
                count as f64 / of as f64
            },
            ci95: wilson(count, of),
        }
    }
}

/// Quantiles of a figure over the samples where it exists.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Quantiles {
    /// Values the quantiles are taken over.
    pub count: usize,
    /// 5 % quantile.
    pub p5: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 95 % quantile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// The q-quantile of sorted values by linear interpolation between order statistics
/// (Hyndman–Fan type 7, the default of R and NumPy).
pub(crate) fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

impl Quantiles {
    /// Quantiles of `values` (order does not matter; NaN values are left out).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
        v.sort_by(f64::total_cmp);
        Quantiles {
            count: v.len(),
            p5: quantile_sorted(&v, 0.05),
            p50: quantile_sorted(&v, 0.5),
            p95: quantile_sorted(&v, 0.95),
            max: v.last().copied(),
        }
    }
}

/// Ranks 1..n with ties given their average rank.
pub(crate) fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let mut r = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of x and y (Pearson's of the average ranks); 0 when either
/// is constant or there are fewer than two pairs.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    if n < 2 {
        return 0.0;
    }
    let (rx, ry) = (ranks(&x[..n]), ranks(&y[..n]));
    let mean = (n as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        let (a, b) = (a - mean, b - mean);
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    if sxx == 0.0 || syy == 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, nine terms: about 15 digits).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).abs().ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized incomplete beta function I_x(a, b), a, b > 0, x in \[0, 1\]: the
/// continued fraction of Numerical Recipes §6.4 evaluated by the modified Lentz method, on
/// the side of x where it converges fast (I_x(a, b) = 1 − I_{1−x}(b, a)).
pub(crate) fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_fraction(x, a, b) / a
    } else {
        1.0 - front * beta_fraction(1.0 - x, b, a) / b
    }
}

fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// P(X ≥ k) for X binomial(n, p): I_p(k, n − k + 1) (1 for k = 0).
pub fn binomial_tail(k: usize, n: usize, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    incomplete_beta(p, k as f64, (n - k + 1) as f64)
}

/// The one-sided Clopper–Pearson lower confidence bound of a probability from k successes
/// in n independent trials, at `confidence` (e.g. 0.95): the smallest p with
/// P(X ≥ k | p) ≥ 1 − confidence, so that p ≥ bound with at least that confidence, whatever
/// p is (an exact, conservative interval). 0 for k = 0; (1 − confidence)^{1/n} for k = n.
pub fn clopper_pearson_lower(k: usize, n: usize, confidence: f64) -> f64 {
    let alpha = 1.0 - confidence;
    if k == 0 || n == 0 {
        return 0.0;
    }
    if k >= n {
        return alpha.powf(1.0 / n as f64);
    }
    // P(X ≥ k | p) rises with p: bisection to the last bit.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if binomial_tail(k, n, mid) < alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The fewest trials whose all-successes lower bound at `confidence` reaches `probability`:
/// ⌈ln(1 − confidence) / ln(probability)⌉ (the zero-failure Clopper–Pearson sample size).
pub fn samples_to_certify(probability: f64, confidence: f64) -> usize {
    ((1.0 - confidence).ln() / probability.ln()).ceil() as usize
}

/// A proportion with its one-sided Clopper–Pearson lower bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Certified {
    /// Successes k.
    pub count: usize,
    /// Trials n.
    pub of: usize,
    /// k/n.
    pub fraction: f64,
    /// The confidence of the bound.
    pub confidence: f64,
    /// The one-sided Clopper–Pearson lower bound: p ≥ `lower` with that confidence.
    pub lower: f64,
}

impl Certified {
    /// k of n, bounded at `confidence`.
    pub fn new(count: usize, of: usize, confidence: f64) -> Self {
        Certified {
            count,
            of,
            fraction: if of == 0 {
                0.0
            } else {
                count as f64 / of as f64
            },
            confidence,
            lower: clopper_pearson_lower(count, of, confidence),
        }
    }
}
