//! The claims section: each claim of the paper checked against the results.

use super::*;

/// One claim row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimRow {
    /// Identifier.
    pub id: String,
    /// Paper case.
    pub case: String,
    /// Statement.
    pub statement: String,
    /// The part of the statement the row measures (empty: all of it).
    pub aspect: String,
    /// What the row tests, when not a plain statement.
    pub kind: String,
    /// The quantity measured.
    pub quantity: String,
    /// The window it is measured over.
    pub window: String,
    /// The test.
    pub test: String,
    /// Measured.
    pub measured: String,
    /// Margin to the test.
    pub margin: String,
    /// "holds", "does not hold", "not evaluated".
    pub verdict: String,
    /// CSS class.
    pub class: String,
    /// What the model shows.
    pub note: String,
}

pub(super) fn case_words(k: &CaseKey) -> String {
    format!(
        "{}, {} Hz, d_cg = {} m{}",
        k.controller.label(),
        k.freq,
        k.d_cg,
        if k.n_s == 4 {
            String::new()
        } else {
            format!(", n_s = {}", k.n_s)
        }
    )
}

pub(super) fn window_words(w: &Window) -> String {
    match w {
        Window::Design => "the design model".into(),
        Window::Run => "the whole run".into(),
        Window::FirstInterval => "the first interval (β₀ = 0)".into(),
        Window::SecondInterval => "the second interval".into(),
        Window::FromSample(0) => "every sample".into(),
        Window::FromSample(_) => "from the relative degree on".into(),
        Window::Last(s) => format!("the last {} s", num(*s, 0)),
        Window::First(s) => format!("the first {} s", num(*s, 0)),
        Window::SecondHalf => "the second half of the run".into(),
        Window::LastReferencePeriod => "the last reference period".into(),
    }
}

pub(super) fn span_words(spans: &[[f64; 2]]) -> String {
    let one = |s: &[f64; 2]| format!("[{}, {}] s", num(s[0], 2), num(s[1], 2));
    match spans {
        [] => String::new(),
        [a] => format!(": t ∈ {}", one(a)),
        [a, b] if a == b => format!(": t ∈ {}", one(a)),
        [a, b] => format!(": t ∈ {} and {}", one(a), one(b)),
        _ => String::new(),
    }
}

/// Whether a claim is about the design model G(z) alone (its zeros), not about a controller.
pub(super) fn about_model(c: &ClaimResult) -> bool {
    let metric = match &c.quantity {
        Quantity::Value { metric, .. } | Quantity::Ratio { metric, .. } => metric,
    };
    matches!(
        metric,
        Metric::NearestZero { .. }
            | Metric::MaxZeroModulus
            | Metric::MinZeroModulus
            | Metric::KeptZeroModulus
    )
}

pub(super) fn claim_row(c: &ClaimResult) -> ClaimRow {
    let (metric, window, case, against) = match &c.quantity {
        Quantity::Value {
            metric,
            window,
            case,
        } => (metric, window, case, None),
        Quantity::Ratio {
            metric,
            window,
            case,
            against,
        } => (metric, window, case, Some(against)),
    };
    let (name, unit, show) = metric_words(metric);
    let value = |v: Option<f64>| match v {
        Some(v) => format!("{}{unit}", show(v)),
        None if matches!(metric, Metric::SettlingTime) => "not settled".into(),
        None => "—".into(),
    };
    let (quantity, measured) = match against {
        None => (format!("{name} ({})", case_words(case)), value(c.measured)),
        Some(other) => (
            format!(
                "{name}: {} divided by {}",
                case_words(case),
                case_words(other)
            ),
            format!(
                "{} ({} against {})",
                c.measured.map_or("—".into(), |v| num(v, 3)),
                value(c.operands.first().copied().flatten()),
                value(c.operands.get(1).copied().flatten())
            ),
        ),
    };
    let ratio = against.is_some();
    let limit = |b: f64| {
        if ratio {
            num(b, 2)
        } else {
            format!("{}{unit}", show(b))
        }
    };
    let test = match c.test {
        Test::Printed { value, decimals } => format!(
            "printed {} (±{})",
            num(value, decimals as usize),
            num(c.bound, decimals as usize + 1)
        ),
        Test::Below { bound } => format!("< {}", limit(bound)),
        Test::Above { bound } => format!("> {}", limit(bound)),
        Test::Larger => format!("ratio > {}", num(c.bound, 2)),
        Test::Smaller => format!("ratio < {}", num(c.bound, 2)),
        Test::Similar => format!("ratio within 1 ± {}", num(c.bound, 2)),
    };
    let margin_unit = if ratio || matches!(c.test, Test::Printed { .. }) {
        ""
    } else {
        unit
    };
    let amount = |m: f64| {
        if m.abs() < 1e-3 && m != 0.0 {
            format!("{}{margin_unit}", sci_num(m.abs()))
        } else {
            format!("{}{margin_unit}", num(m.abs(), 3))
        }
    };
    let margin = match (c.evaluated, c.margin) {
        (false, _) => "—".to_string(),
        (true, Some(m)) if c.holds => format!("inside by {}", amount(m)),
        (true, Some(m)) => format!("fails by {}", amount(m)),
        (true, None) if c.holds => "inside".to_string(),
        (true, None) => "fails (not finite)".to_string(),
    };
    let (verdict, class) = match (c.evaluated, c.holds, c.close) {
        (false, _, _) => ("not evaluated", "na"),
        (true, true, true) => ("holds, close to the bound", "close"),
        (true, true, false) => ("holds", "holds"),
        (true, false, true) => ("does not hold, close to the bound", "fails"),
        (true, false, false) => ("does not hold", "fails"),
    };
    let kind = match c.kind {
        Kind::Statement => "",
        Kind::Reason => "the paper's reason",
        Kind::Decomposition => "separates the uncontrolled start",
        Kind::Implied => "implied by the paper, judged against a conventional bound",
    };
    ClaimRow {
        id: c.id.clone(),
        case: c.case.clone(),
        statement: c.statement.clone(),
        aspect: c.aspect.clone(),
        kind: kind.into(),
        quantity,
        window: format!("{}{}", window_words(window), span_words(&c.window_s)),
        test,
        measured: if c.evaluated {
            measured
        } else {
            "needs a case this study does not have".into()
        },
        margin,
        verdict: verdict.into(),
        class: class.into(),
        note: c.note.clone(),
    }
}
