//! The margins section: the stability margins of each loop and their figures.

use super::*;

/// The margins section: one table row and two figures per case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginsContext {
    /// The margins' column labels ([`crate::report::tables::MARGIN_COLUMNS`]), after case
    /// and loop.
    pub columns: Vec<&'static str>,
    /// Rows: case, loop, then the margins in the order of `columns`.
    pub rows: Vec<Row>,
    /// Figures per case.
    pub cases: Vec<MarginFigures>,
    /// The drawn frequency grid, in words.
    pub grid: String,
}

/// The Bode and Nyquist figures of one case's loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginFigures {
    /// Case name (anchor).
    pub name: String,
    /// Case title.
    pub title: String,
    /// Bode figure.
    pub bode: FigureFile,
    /// Nyquist figure.
    pub nyquist: FigureFile,
}

/// Which loop a case's margins refer to, in words.
pub(super) fn loop_words(c: &CaseResult) -> &'static str {
    match c.spec.controller {
        ControllerKind::Optimal => "LQR loop L(z) = K_a(zI − A_a)⁻¹B_a",
        ControllerKind::Inverse => "inverse controller's feedback loop L(z) = K(zI − A_d)⁻¹B_d",
    }
}

/// A case as a reader names it: the paper's figure ("Fig. 6"), or the case's name when it
/// reproduces no figure.
pub(super) fn case_label(c: &CaseResult) -> String {
    if c.spec.figure.is_empty() {
        c.spec.name.clone()
    } else {
        c.spec.figure.clone()
    }
}

/// One row of the margins table: case, loop, phase margin, lower and upper gain margins,
/// delay margin, disk margin, |S| and |T| peaks.
pub(super) fn margin_row(c: &CaseResult, m: &Margins) -> Row {
    let nyquist = std::f64::consts::PI / c.sample_period_s;
    let at = |v: String, w: Option<f64>| match w {
        Some(w) if (w - nyquist).abs() <= 1e-9 * nyquist => format!("{v} at π/T*"),
        Some(w) => format!("{v} at {} rad/s", num(w, 3)),
        None => v,
    };
    let or_none = |v: Option<String>, w: Option<f64>| v.map_or("none".into(), |v| at(v, w));
    let controller: String = match c.spec.controller {
        ControllerKind::Optimal => "LQR".into(),
        ControllerKind::Inverse => "inverse".into(),
    };
    if m.unavailable.is_some() {
        let mut row = vec![case_label(c), controller];
        row.extend(std::iter::repeat_n("withheld".to_string(), 7));
        row.push(
            if m.closed_loop_stable {
                "stable"
            } else {
                "unstable"
            }
            .into(),
        );
        return row;
    }
    vec![
        case_label(c),
        controller,
        or_none(
            m.phase_margin_deg.map(|p| format!("{}°", num(p, 2))),
            m.gain_crossover_rad_s,
        ),
        or_none(
            m.gain_margin_lower.map(|g| factor_db(g, 3)),
            m.phase_crossover_lower_rad_s,
        ),
        or_none(
            m.gain_margin_upper.map(|g| factor_db(g, 3)),
            m.phase_crossover_upper_rad_s,
        ),
        {
            let ideal = match (m.pm_over_crossover_s, m.pm_over_crossover_samples) {
                (Some(s), Some(k)) => format!("{} s ({} samples)", num(s, 4), num(k, 3)),
                _ => "none".into(),
            };
            match c.loop_sampled_delay() {
                Some(sd) => format!(
                    "{}; PM/ω_c {ideal}",
                    match (sd.delay_s, sd.delay_samples) {
                        (Some(s), Some(k)) => format!("{} s ({} samples)", num(s, 4), num(k, 3)),
                        _ => format!("none up to {} s", num(sd.searched_s, 3)),
                    }
                ),
                None => format!("PM/ω_c {ideal}"),
            }
        },
        format!(
            "{}: gain {} to {}, phase ±{}°",
            at(num(m.disk_margin, 3), Some(m.disk_margin_rad_s)),
            num(m.disk_gain_range.0, 3),
            m.disk_gain_range.1.map_or("∞".into(), |g| num(g, 3)),
            num(m.disk_phase_margin_deg, 2)
        ),
        at(
            factor_db(m.sensitivity_peak, 3),
            Some(m.sensitivity_peak_rad_s),
        ),
        at(
            factor_db(m.complementary_sensitivity_peak, 3),
            Some(m.complementary_sensitivity_peak_rad_s),
        ),
        if m.closed_loop_stable {
            "stable".into()
        } else {
            "unstable".into()
        },
    ]
}

/// The margins table and, per case with a loop response, its Bode and Nyquist figures.
pub(super) fn margins_context(
    r: &PaperResults,
    figures: &mut Vec<(FigureFile, Figure)>,
) -> MarginsContext {
    let mut rows = Vec::new();
    let mut cases = Vec::new();
    for c in &r.cases {
        let Some(m) = c.loop_margins() else {
            continue;
        };
        rows.push(margin_row(c, m));
        let Some(resp) = &c.loop_response else {
            continue;
        };
        let n = &c.spec.name;
        let label = case_label(c);
        let point = format!(
            "{} Hz, d_cg = {} m, n_s = {}",
            c.spec.freq, c.spec.d_cg, c.spec.n_s
        );
        let bode = FigureFile::new(
            &format!("{n}-bode"),
            format!(
                "{label}: Bode plot of the {}, broken at the fin input β ({point}, T* = {} s), up to π/T* = {} rad/s; \
                 green: the gain crossover and the phase margin; red: the gain margins at the phase crossovers; the phase is drawn on the branch where the critical line is −180°; below, |S| and |T| with their exact peaks.",
                loop_words(c),
                num(c.sample_period_s, 4),
                num(std::f64::consts::PI / c.sample_period_s, 3)
            ),
            bode::SIZE,
        );
        figures.push((
            bode.clone(),
            Figure::Bode(BodeData::new(
                format!("{}, loop broken at β", case_heading(c)),
                resp,
                m,
                std::f64::consts::PI / c.sample_period_s,
            )),
        ));
        let data = NyquistData::new(case_heading(c), resp, m);
        let (_, zoom) = nyquist::windows(&data);
        let nyq = FigureFile::new(
            &format!("{n}-nyquist"),
            format!(
                "{label}: Nyquist plot of the same loop, left near −1, right zoomed on −1 (half-width {}, equal scales), \
                 with the unit circle and the disk that the disk margin α = {} keeps L out of (gain {} to {}, phase ±{}°); \
                 the arrows point the way ω rises.",
                sci_num(zoom),
                num(m.disk_margin, 3),
                num(m.disk_gain_range.0, 3),
                m.disk_gain_range.1.map_or("∞".into(), |g| num(g, 3)),
                num(m.disk_phase_margin_deg, 2)
            ),
            nyquist::SIZE,
        );
        figures.push((nyq.clone(), Figure::Nyquist(data)));
        cases.push(MarginFigures {
            name: n.clone(),
            title: case_title(c),
            bode,
            nyquist: nyq,
        });
    }
    MarginsContext {
        columns: crate::report::tables::MARGIN_COLUMNS.to_vec(),
        rows,
        cases,
        grid: format!(
            "{LOOP_RESPONSE_POINTS} log-spaced frequencies over {LOOP_RESPONSE_DECADES} decades below π/T*"
        ),
    }
}
