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

/// A tracking error in degrees; values at the rounding floor are machine noise, so they are
/// given as a bound.
pub fn tiny_deg(x: f64) -> String {
    if x < 1e-10 {
        "below 1e-10°".to_string()
    } else {
        format!("{x:.1e}°")
    }
}

/// A relative Riccati residual; residuals at the rounding floor differ from machine to
/// machine, so they are given as a bound.
pub fn residual(x: f64) -> String {
    if x < 1e-12 {
        "below 1e-12".to_string()
    } else {
        format!("{x:.1e}")
    }
}

/// A complex number with `digits` decimals, the imaginary part left out when it is zero.
pub fn cx(z: &Cx, digits: usize) -> String {
    if z.im.abs() < 1e-12 {
        num(z.re, digits)
    } else {
        format!(
            "{} {} {}i",
            num(z.re, digits),
            if z.im < 0.0 { "−" } else { "+" },
            num(z.im.abs(), digits)
        )
    }
}

/// Complex numbers, comma-separated.
pub fn list(v: &[Cx], digits: usize) -> String {
    v.iter()
        .map(|z| cx(z, digits))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Real numbers, comma-separated.
pub fn reals(v: &[f64], digits: usize) -> String {
    v.iter()
        .map(|x| num(*x, digits))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A complex number for terminal tables: six decimals, ASCII minus on the real part.
pub fn cx_plain(re: f64, im: f64) -> String {
    if im == 0.0 {
        format!("{re:.6}")
    } else {
        format!(
            "{re:.6} {} {:.6}i",
            if im < 0.0 { "−" } else { "+" },
            im.abs()
        )
    }
}

/// An optional value, "—" when absent.
pub fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".to_string(), |x| num(x, digits))
}

/// A small or large value in scientific notation with a true minus sign ("1.3e−5"), or with
/// three significant digits in between.
pub fn sci_num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        return num(x, digits);
    }
    let s = format!("{x:.1e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    format!(
        "{}e{}",
        num(m.parse().unwrap_or(0.0), 1),
        e.replace('-', "−")
    )
}

/// A gain factor with its value in dB, e.g. "0.534 (−5.44 dB)".
pub fn factor_db(g: f64, digits: usize) -> String {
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
