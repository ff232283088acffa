//! Numbers as the reports print them: roots with their multiplicities, true minus signs.

use bauv::analysis::Cx;
use bauv::report::format::{cluster_roots, root_plain, roots, sci, short, tiny_deg};

fn c(re: f64, im: f64) -> Cx {
    Cx { re, im }
}

#[test]
fn a_perturbed_double_pole_prints_once_with_its_multiplicity() {
    // The inverse controller's deadbeat pair as the eigen solver returns it: a complex
    // pair (fig10) or two real values of opposite sign (fig11).
    let pair = [c(0.1118, 0.0), c(6.4e-16, 1.44e-8), c(6.4e-16, -1.44e-8)];
    assert_eq!(roots(&pair, 4), "0.1118, 0 (×2)");
    let split = [c(-0.756, 0.0), c(-1.56e-6, 0.0), c(1.56e-6, 0.0)];
    assert_eq!(roots(&split, 4), "−0.7560, 0 (×2)");
    let r = cluster_roots(&split);
    assert_eq!(r.len(), 2);
    assert_eq!(r[1].multiplicity, 2);
    assert_eq!(r[1].value, c(0.0, 0.0));
}

#[test]
fn distinct_roots_stay_distinct_and_small_ones_keep_their_value() {
    // A genuine complex pair, a small real pole (the LQR's 4e−5), and two real poles
    // 1e−3 apart: farther than any double root's rounding.
    let v = [
        c(0.5502, 0.2992),
        c(0.5502, -0.2992),
        c(4.2e-5, 0.0),
        c(0.300, 0.0),
        c(0.301, 0.0),
    ];
    assert_eq!(
        roots(&v, 4),
        "0.5502 + 0.2992i, 0.5502 − 0.2992i, 4.2e−5, 0.3000, 0.3010"
    );
    // A tiny imaginary part above the accuracy is shown, not rounded to "0.0000i".
    assert_eq!(
        roots(&[c(0.5, 3e-5), c(0.5, -3e-5)], 4),
        "0.5000 + 3.0e−5i, 0.5000 − 3.0e−5i"
    );
    // A triple root within its (larger) rounding radius.
    let t = [
        c(0.2 + 2e-5, 0.0),
        c(0.2 - 1e-5, 1.7e-5),
        c(0.2 - 1e-5, -1.7e-5),
    ];
    assert_eq!(roots(&t, 4), "0.2000 (×3)");
    assert_eq!(root_plain(&cluster_roots(&t)[0]), "0.200000 (×3)");
    assert_eq!(root_plain(&cluster_roots(&[c(-0.25, 0.0)])[0]), "-0.250000");
}

#[test]
fn scientific_notation_uses_true_minus_signs() {
    assert_eq!(sci(1.0191e-5, 4), "1.0191e−5");
    assert_eq!(sci(-2.5e7, 1), "−2.5e7");
    assert_eq!(short(-0.3), "−0.3");
    assert_eq!(short(-0.0), "0");
    assert_eq!(tiny_deg(1e-12), "below 1e−10°");
}
