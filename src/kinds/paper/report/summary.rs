//! The summary table: one row per case with its figures, margins and flags.

use super::*;

/// One row of the summary table at the top of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Anchor of the case.
    pub name: String,
    /// The paper's figure.
    pub figure: String,
    /// Controller.
    pub controller: String,
    /// Design point in words.
    pub design: String,
    /// Zeros of G(z).
    pub zeros: String,
    /// The case's main figure: settling time or tracking error.
    pub key: String,
    /// max |β|.
    pub bias: String,
    /// max |f_y| of one fin.
    pub force: String,
    /// Largest distance of ψ(t) from the line through the samples, after the first two.
    pub ripple: String,
    /// Phase margin, delay margin and |S| peak of the case's loop.
    pub margins: String,
    /// Whether `flags` has any.
    pub has_flags: bool,
    /// Claims about this case: held of checked.
    pub claims: String,
    /// CSS class of the claims cell.
    pub class: String,
    /// Flags, in words.
    pub flags: Vec<String>,
}

pub(super) fn key_of(c: &CaseResult) -> CaseKey {
    CaseKey {
        controller: c.spec.controller,
        freq: c.spec.freq,
        d_cg: c.spec.d_cg,
        n_s: c.spec.n_s,
    }
}

pub(super) fn primary_case(q: &Quantity) -> &CaseKey {
    match q {
        Quantity::Value { case, .. } | Quantity::Ratio { case, .. } => case,
    }
}

pub(super) fn same_key(a: &CaseKey, b: &CaseKey) -> bool {
    a.controller == b.controller
        && (a.freq - b.freq).abs() < 1e-9
        && (a.d_cg - b.d_cg).abs() < 1e-9
        && a.n_s == b.n_s
}

/// The claims about case `c` (counted with their first case) that are close to their bound.
pub(super) fn close_claims<'a>(
    c: &CaseResult,
    claims: &'a [ClaimResult],
) -> impl Iterator<Item = &'a ClaimResult> {
    let key = key_of(c);
    claims
        .iter()
        .filter(move |cl| cl.close && same_key(primary_case(&cl.quantity), &key))
}

/// The case's flags in words, and the claims about it that are close to their bound.
pub(super) fn flag_words(c: &CaseResult, claims: &[ClaimResult]) -> Vec<String> {
    let mut out: Vec<String> = c
        .flags
        .iter()
        .map(|f| match *f {
            Flag::Sideslip {
                max_mean_deg,
                max_instantaneous_deg,
                max_mean_yaw_rate_degps,
                limit_deg,
            } => format!(
                "the vehicle leaves the small-motion model: its mean sideslip atan(|v̄|/U) (v̄ the fin-period mean of v) reaches {}°, beyond {}°, with a mean yaw rate up to {}°/s (instantaneous sideslip, the fin-period oscillation included: {}°)",
                num(max_mean_deg, 1),
                num(limit_deg, 0),
                num(max_mean_yaw_rate_degps, 1),
                num(max_instantaneous_deg, 1)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } if max_deg > limit_deg => format!(
                "|β| reaches {}°, beyond the {}° of the CFD data the fin model is fitted to",
                num(max_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } => format!(
                "|β| reaches {}°, near the {}° edge of the CFD data the fin model is fitted to",
                num(max_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::MeanOffset {
                mean_deg,
                setpoint_deg,
            } => format!(
                "the intersample heading averages {}° over the last 5 s while the samples sit at {}°: integral action corrects only the sampled value",
                num(mean_deg, 2),
                num(setpoint_deg, 0)
            ),
            Flag::NearUnreachable { line_m, distance_m } => format!(
                "{} cm from d_cg = {} m, where the unstable yaw mode becomes unreachable from β (the gain grows without bound there)",
                num(distance_m.abs() * 100.0, 1),
                num(line_m, 4)
            ),
        })
        .collect();
    for cl in close_claims(c, claims) {
        let row = claim_row(cl);
        let what = if cl.aspect.is_empty() {
            cl.statement.clone()
        } else {
            format!("{}: {}", cl.statement, cl.aspect)
        };
        out.push(format!(
            "{} ({what}) {} close to its bound: {} against {}",
            cl.id,
            if cl.holds { "holds" } else { "fails" },
            row.measured,
            row.test
        ));
    }
    out
}

/// The loop's phase margin, delay margin (sampled-data where computed, PM/ω_c otherwise, said
/// which) and |S| peak, for the summary; "—" without margins.
pub(super) fn summary_margins(c: &CaseResult) -> String {
    let Some(m) = c.loop_margins() else {
        return "—".into();
    };
    if !m.closed_loop_stable {
        return "closed loop unstable".into();
    }
    let pm = m
        .phase_margin_deg
        .map_or("PM —".to_string(), |p| format!("PM {}°", num(p, 1)));
    let delay = match c.loop_sampled_delay().and_then(|d| d.delay_s) {
        Some(d) => format!("delay {} s", sci_num(d)),
        None => m.pm_over_crossover_s.map_or("delay —".to_string(), |d| {
            format!("PM/ω_c {} s", sci_num(d))
        }),
    };
    format!("{pm}, {delay}, |S| {}", num(m.sensitivity_peak, 2))
}

pub(super) fn summary_rows(r: &PaperResults) -> Vec<SummaryRow> {
    r.cases
        .iter()
        .map(|c| {
            let key = key_of(c);
            // The paper's own statements and reasons; what it only implies is judged in the
            // claims table, not counted against the case.
            let mine: Vec<&ClaimResult> = r
                .claims
                .iter()
                .filter(|cl| cl.kind != Kind::Implied)
                .filter(|cl| same_key(primary_case(&cl.quantity), &key))
                .collect();
            let held = mine.iter().filter(|cl| cl.holds).count();
            let m = c.metrics.as_ref();
            let key_figure = match m {
                None => "no controller".to_string(),
                Some(m) => match (&m.step, &m.tracking) {
                    (Some(s), _) => s
                        .settling_time
                        .map_or("not settled within the run".to_string(), |t| {
                            format!("settles in {} s", num(t, 2))
                        }),
                    (None, Some(t)) => {
                        format!(
                            "max |ψ − y_r| {}° over the run",
                            num(t.heading_error_run_deg, 2)
                        )
                    }
                    _ => "—".to_string(),
                },
            };
            // One measure for every case: the distance of ψ(t) from the line through the
            // samples, after the first two samples.
            let ripple = m.map_or("—".to_string(), |m| {
                format!("{}°", num(m.intersample_deg, 3))
            });
            let loop_margins = summary_margins(c);
            let failed: Vec<&str> = mine
                .iter()
                .filter(|cl| cl.evaluated && !cl.holds)
                .map(|cl| cl.id.as_str())
                .collect();
            let flags = flag_labels(c, &r.claims);
            SummaryRow {
                has_flags: !flags.is_empty(),
                name: c.spec.name.clone(),
                figure: case_label(c),
                controller: c.spec.controller.label().into(),
                design: format!(
                    "{} Hz, d_cg = {} m, n_s = {}",
                    c.spec.freq, c.spec.d_cg, c.spec.n_s
                ),
                zeros: roots(
                    &c.design
                        .zeros
                        .iter()
                        .map(|z| Cx { re: z.re, im: z.im })
                        .collect::<Vec<_>>(),
                    4,
                ),
                key: key_figure,
                bias: m.map_or("—".into(), |m| format!("{}°", num(m.max_abs_bias_deg, 2))),
                force: m.map_or("—".into(), |m| {
                    format!("{} N", num(m.max_abs_force_fin, 1))
                }),
                ripple,
                margins: loop_margins,
                claims: if mine.is_empty() {
                    "none checked".into()
                } else if failed.is_empty() {
                    format!("{held} of {} hold", mine.len())
                } else {
                    format!("{held} of {} hold; fail: {}", mine.len(), failed.join(", "))
                },
                class: if mine.is_empty() {
                    ""
                } else if failed.is_empty() {
                    "holds"
                } else {
                    "fails"
                }
                .into(),
                flags,
            }
        })
        .collect()
}

/// The case's flags in a few words each, for the one-page summary (the case's section gives
/// them in full, [`flag_words`]).
pub(super) fn flag_labels(c: &CaseResult, claims: &[ClaimResult]) -> Vec<String> {
    let mut out: Vec<String> = c
        .flags
        .iter()
        .map(|f| match *f {
            Flag::Sideslip {
                max_mean_deg,
                limit_deg,
                ..
            } => format!(
                "mean sideslip {}° (beyond {}°)",
                num(max_mean_deg, 1),
                num(limit_deg, 0)
            ),
            Flag::BiasOutsideData { max_deg, limit_deg } => format!(
                "|β| {}°, {} the {}° CFD data",
                num(max_deg, 1),
                if max_deg > limit_deg {
                    "beyond"
                } else {
                    "near"
                },
                num(limit_deg, 0)
            ),
            Flag::MeanOffset {
                mean_deg,
                setpoint_deg,
            } => format!(
                "intersample mean {}° off ψ*",
                num((mean_deg - setpoint_deg).abs(), 2)
            ),
            Flag::NearUnreachable { line_m, distance_m } => format!(
                "{} cm from d_cg = {} m (unstable mode unreachable)",
                num(distance_m.abs() * 100.0, 1),
                num(line_m, 4)
            ),
        })
        .collect();
    let close: Vec<&str> = close_claims(c, claims).map(|cl| cl.id.as_str()).collect();
    if !close.is_empty() {
        out.push(format!("near the bound: {}", close.join(", ")));
    }
    out
}
