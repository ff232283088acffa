//! The one place numbers become text, for reports and terminal tables alike.

use crate::analysis::Cx;

/// `x` with `digits` decimals, a true minus sign, and no sign on zero ("−0.0000" reads as a
/// sign error).
pub fn num(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s.replace('-', "−")
    }
}

/// `s` with its first letter upper-case.
pub(crate) fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// `x` in its shortest exact decimal form ("0.15", "−0.3"), for values that are given, not
/// computed (grid ends, study settings).
pub fn short(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x}").replace('-', "−")
    }
}

/// A tracking error in degrees; values at the rounding floor are machine noise, so they are
/// given as a bound.
pub fn tiny_deg(x: f64) -> String {
    if x < 1e-10 {
        "below 1e−10°".to_string()
    } else {
        format!("{}°", sci(x, 1))
    }
}

/// A relative Riccati residual; residuals at the rounding floor differ from machine to
/// machine, so they are given as a bound.
pub fn residual(x: f64) -> String {
    if x < 1e-12 {
        "below 1e−12".to_string()
    } else {
        sci(x, 1)
    }
}

/// The backward error the eigenvalue and root routines are trusted to: the loosest deflation
/// tolerance of `eig.rs` (1e-12) on matrices of norm up to 100 (the largest closed-loop
/// matrices here, with the fins-forward gains). A root of multiplicity m moves by up to
/// about this to the power 1/m (a double pole at 0 comes out as ±1e-6 or ±1e-8i).
pub(crate) const ROOT_BACKWARD_ERROR: f64 = 1e-10;

/// Roots that agree to the computation's accuracy, as one value and its multiplicity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The cluster's mean (real when the cluster is a perturbed real root).
    pub value: Cx,
    /// How many computed roots it stands for.
    pub multiplicity: usize,
}

/// How far the computed roots of an m-fold root may lie from it, relative to the roots'
/// scale: `ROOT_BACKWARD_ERROR^(1/m)`.
fn cluster_radius(m: usize, scale: f64) -> f64 {
    ROOT_BACKWARD_ERROR.powf(1.0 / m as f64) * scale
}

/// Groups computed roots (poles, zeros) into distinct roots with multiplicities: a group of m
/// roots within `ROOT_BACKWARD_ERROR^(1/m)` (relative to max(1, largest |z|)) of its mean is
/// one m-fold root, and an imaginary part within that radius is a rounding artefact of a real
/// root. The order of first appearance is kept.
pub fn cluster_roots(v: &[Cx]) -> Vec<Root> {
    let scale = v.iter().map(|z| z.re.hypot(z.im)).fold(1.0, f64::max);
    let dist = |a: &Cx, b: &Cx| (a.re - b.re).hypot(a.im - b.im);
    let mut used = vec![false; v.len()];
    let mut out = Vec::new();
    for i in 0..v.len() {
        if used[i] {
            continue;
        }
        // The largest group around v[i] that is consistent with one multiple root.
        let mut best = vec![i];
        for m in (2..=v.len()).rev() {
            let r = cluster_radius(m, scale);
            let mut near: Vec<usize> = (0..v.len())
                .filter(|&j| !used[j] && dist(&v[i], &v[j]) <= 2.0 * r)
                .collect();
            near.sort_by(|&a, &b| dist(&v[i], &v[a]).total_cmp(&dist(&v[i], &v[b])));
            near.truncate(m);
            if near.len() < m {
                continue;
            }
            let mean = mean_of(v, &near);
            if near.iter().all(|&j| dist(&mean, &v[j]) <= r) {
                best = near;
                break;
            }
        }
        for &j in &best {
            used[j] = true;
        }
        let m = best.len();
        let mut value = mean_of(v, &best);
        if value.im.abs() <= cluster_radius(m, scale) {
            value.im = 0.0;
        }
        if value.re.abs() <= cluster_radius(m, scale) {
            value.re = 0.0;
        }
        out.push(Root {
            value,
            multiplicity: m,
        });
    }
    out
}

fn mean_of(v: &[Cx], idx: &[usize]) -> Cx {
    let n = idx.len() as f64;
    Cx {
        re: idx.iter().map(|&j| v[j].re).sum::<f64>() / n,
        im: idx.iter().map(|&j| v[j].im).sum::<f64>() / n,
    }
}

/// A complex value with `digits` decimals: the real part alone when the imaginary part is
/// zero; an imaginary part too small for `digits` decimals in scientific notation, never as
/// "± 0.0000i".
fn complex(z: &Cx, digits: usize, minus: &str) -> String {
    // A part that is zero to the computation's accuracy (`cluster_roots` sets it to 0) is
    // "0"; a nonzero part too small for `digits` decimals is given in scientific notation.
    let part = |x: f64| {
        if x == 0.0 {
            "0".to_string()
        } else if num(x, digits) == num(0.0, digits) {
            sci_num(x)
        } else {
            num(x, digits)
        }
    };
    let re = part(z.re).replace('−', minus);
    if z.im == 0.0 {
        return re;
    }
    format!(
        "{re} {} {}i",
        if z.im < 0.0 { "−" } else { "+" },
        part(z.im.abs()).replace('−', minus)
    )
}

/// One root with `digits` decimals and its multiplicity, e.g. "0.1118", "0 (×2)",
/// "0.5502 + 0.2992i", "4.2e−5".
pub fn root(r: &Root, digits: usize) -> String {
    with_multiplicity(complex(&r.value, digits, "−"), r.multiplicity)
}

fn with_multiplicity(s: String, m: usize) -> String {
    if m > 1 { format!("{s} (×{m})") } else { s }
}

/// Computed roots (poles or zeros) as text, one entry per distinct root (`cluster_roots`).
pub(crate) fn root_list(v: &[Cx], digits: usize) -> Vec<String> {
    cluster_roots(v).iter().map(|r| root(r, digits)).collect()
}

/// Computed roots, comma-separated, one entry per distinct root.
pub fn roots(v: &[Cx], digits: usize) -> String {
    root_list(v, digits).join(", ")
}

/// Real numbers, comma-separated.
pub fn reals(v: &[f64], digits: usize) -> String {
    v.iter()
        .map(|x| num(*x, digits))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One root for terminal tables: six decimals, ASCII minus on the real part, its
/// multiplicity when it stands for several computed roots.
pub fn root_plain(r: &Root) -> String {
    with_multiplicity(complex(&r.value, 6, "-"), r.multiplicity)
}

/// An optional value, "—" when absent.
pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".to_string(), |x| num(x, digits))
}

/// A small or large value in scientific notation with a true minus sign ("1.3e−5"), or with
/// three significant digits in between.
pub(crate) fn sci_num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        return num(x, digits);
    }
    sci(x, 1)
}

/// `x` in scientific notation with `digits` decimals in the mantissa and true minus signs
/// ("1.0191e−5").
pub fn sci(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    format!(
        "{}e{}",
        num(m.parse().unwrap_or(0.0), digits),
        e.replace('-', "−")
    )
}

/// A gain factor with its value in dB, e.g. "0.534 (−5.44 dB)".
pub(crate) fn factor_db(g: f64, digits: usize) -> String {
    let db = 20.0 * g.log10();
    format!(
        "{} ({}{} dB)",
        num(g, digits),
        if db > 0.0 && num(db, 2) != "0.00" {
            "+"
        } else {
            ""
        },
        num(db, 2)
    )
}
