//! The tuning section: each tuning's outcome, weights and spec checks.

use super::*;

/// One tuning, tuned and reference weights side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuningContext {
    /// Name (anchor).
    pub name: String,
    /// Design point and specs, one line.
    pub heading: String,
    /// "all specs met", "not met", "infeasible".
    pub status: String,
    /// CSS class of the status.
    pub class: String,
    /// The one-line diagnosis when not met.
    pub diagnosis: String,
    /// Rows: (quantity, required, tuned, reference).
    pub rows: Vec<[String; 4]>,
    /// The figure (absent when there is nothing to draw).
    pub figure: Option<FigureFile>,
    /// The robust tuning beside it (an entry with a `robust` block).
    pub robust: Option<crate::report::robust_tune::RobustTuningContext>,
}

pub(super) fn tuning_context(t: &TuningResult, figure: Option<FigureFile>) -> TuningContext {
    let o = &t.outcome;
    let sp = &t.spec.specs;
    let heading = format!(
        "{}: {} Hz, d_cg = {} m, n_s = {}, {}",
        t.spec.name,
        t.spec.freq,
        t.spec.d_cg,
        t.spec.n_s,
        crate::report::robust_tune::spec_words(sp)
    );
    let status = crate::report::tables::tune_status_words(o.status);
    let class = if o.status == TuneStatus::Met {
        "holds"
    } else {
        "fails"
    };
    let r = &t.reference_weights;
    let settle = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{} s", num(v, 3)));
    let mut rows = Vec::new();
    let row = |a: &str, b: String, c: String, d: String| [a.to_string(), b, c, d];
    for i in 0..4 {
        rows.push(row(
            &format!("q{} / μ", i + 1),
            "—".to_string(),
            sci(o.q[i] / o.mu, 4),
            sci(r.q[i] / r.mu, 4),
        ));
    }
    let gains = |g: Option<[f64; 4]>| {
        g.map_or("—".to_string(), |g| {
            g.iter().map(|k| num(*k, 6)).collect::<Vec<_>>().join(", ")
        })
    };
    rows.push(row(
        "K",
        "—".to_string(),
        gains(o.gain),
        gains(t.reference_gain),
    ));
    let poles = |p: &[Cx]| {
        if p.is_empty() {
            "—".to_string()
        } else {
            roots(p, 4)
        }
    };
    rows.push(row(
        "closed-loop poles",
        "—".to_string(),
        poles(&o.closed_loop_poles),
        poles(&t.reference_poles),
    ));
    let req = |v: Option<f64>, unit: &str, digits: usize| {
        v.map_or("—".to_string(), |v| format!("≤ {}{unit}", num(v, digits)))
    };
    let (a, b) = (o.response.as_ref(), t.reference.as_ref());
    let deg = |f: Option<&StepFigures>, g: fn(&StepFigures) -> f64| {
        f.map_or("—".to_string(), |f| format!("{}°", num(g(f), 3)))
    };
    rows.push(row(
        "settling time (±band, intersample)",
        req(sp.settle_s, " s", 3),
        a.map_or("—".to_string(), |f| settle(f.settling_time)),
        b.map_or("—".to_string(), |f| settle(f.settling_time)),
    ));
    rows.push(row(
        "max |β|",
        req(sp.max_bias_deg, "°", 3),
        deg(a, |f| f.max_abs_bias_deg),
        deg(b, |f| f.max_abs_bias_deg),
    ));
    rows.push(row(
        "wrong-way swing",
        req(sp.max_undershoot_deg, "°", 3),
        deg(a, |f| f.wrong_way_deg),
        deg(b, |f| f.wrong_way_deg),
    ));
    rows.push(row(
        "overshoot",
        "—".to_string(),
        deg(a, |f| f.overshoot_deg),
        deg(b, |f| f.overshoot_deg),
    ));
    rows.push(row(
        "closed-loop pole radius",
        req(sp.pole_radius, "", 4),
        opt(a.and(o.spectral_radius), 4),
        opt(b.and(t.reference_spectral_radius), 4),
    ));
    let at_least = |v: Option<f64>, unit: &str, digits: usize| {
        v.map_or("—".to_string(), |v| format!("≥ {}{unit}", num(v, digits)))
    };
    let margin = |m: Option<&Margins>, f: fn(&Margins) -> Option<f64>, unit: &str, digits| {
        m.and_then(f)
            .map_or("—".to_string(), |v| format!("{}{unit}", num(v, digits)))
    };
    rows.push(row(
        "phase margin (LQR loop broken at β)",
        at_least(sp.min_phase_margin_deg, "°", 2),
        margin(o.margins.as_ref(), |m| m.phase_margin_deg, "°", 2),
        margin(t.reference_margins.as_ref(), |m| m.phase_margin_deg, "°", 2),
    ));
    rows.push(row(
        "disk margin α (LQR loop broken at β)",
        at_least(sp.min_disk_margin, "", 3),
        margin(o.margins.as_ref(), |m| Some(m.disk_margin), "", 3),
        margin(t.reference_margins.as_ref(), |m| Some(m.disk_margin), "", 3),
    ));
    if o.status == TuneStatus::Infeasible {
        // Nothing was tuned: the outcome holds the study's weights unchanged.
        for r in &mut rows {
            r[2] = "—".to_string();
        }
    }
    TuningContext {
        name: t.spec.name.clone(),
        heading,
        status: status.into(),
        class: class.into(),
        diagnosis: o.explanation(),
        rows,
        figure,
        robust: None,
    }
}
