//! The sentences of the paper report that state findings, each derived from the results it
//! describes: counts, case lists, "every"/"none" and the figures quoted come from the study's
//! own results, and a sentence whose premise is absent (no case at the paper's point, no
//! paper zeros, no claim evaluated) is left out.

use crate::kinds::paper::claims::{Cause, ClaimResult, Kind};
use crate::kinds::paper::{CaseResult, ControllerKind, PaperResults};
use crate::report::format::{num, sci_num, short};

/// Agreement with a printed zero: within this distance the zeros "agree to four decimals"
/// (the rule of the zeros table).
pub(crate) const ZERO_AGREEMENT: f64 = 5e-4;

/// The zeros the paper prints at 8 Hz, n_s = 4, by d_cg: they are not reproduced by the
/// paper's published Fourier vectors (MODEL.md).
const PAPER_8HZ_ZEROS: [(f64, [f64; 2]); 2] = [(0.0, [0.0965, -1.5548]), (0.15, [1.48, -0.75])];

/// `n` in words up to twelve, in digits beyond.
pub fn count_words(n: usize) -> String {
    const WORDS: [&str; 13] = [
        "no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ];
    WORDS
        .get(n)
        .map_or_else(|| n.to_string(), |w| w.to_string())
}

/// The summary's heading: "Summary: the eight cases", "Summary: the case".
pub fn summary_heading(r: &PaperResults) -> String {
    match r.cases.len() {
        1 => "Summary: the case".into(),
        n => format!("Summary: the {} cases", count_words(n)),
    }
}

/// Where the study's cases have the fins: "The cases here have the fins at the cg (d_cg = 0)
/// and forward of the cg (d_cg = 0.15 m)."
pub fn positions_sentence(r: &PaperResults) -> String {
    let mut d: Vec<f64> = r.cases.iter().map(|c| c.spec.d_cg).collect();
    d.sort_by(f64::total_cmp);
    d.dedup();
    let list =
        |v: Vec<f64>| -> String { v.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", ") };
    let mut parts = Vec::new();
    if d.contains(&0.0) {
        parts.push("at the cg (d_cg = 0)".to_string());
    }
    let forward: Vec<f64> = d.iter().copied().filter(|x| *x > 0.0).collect();
    if !forward.is_empty() {
        parts.push(format!("forward of the cg (d_cg = {} m)", list(forward)));
    }
    let aft: Vec<f64> = d.iter().copied().filter(|x| *x < 0.0).collect();
    if !aft.is_empty() {
        parts.push(format!("aft of the cg (d_cg = {} m)", list(aft)));
    }
    let subject = if r.cases.len() == 1 {
        "The case here has"
    } else {
        "The cases here have"
    };
    format!("{subject} the fins {}.", and_list(&parts))
}

/// "a", "a and b", "a, b and c".
fn and_list(parts: &[String]) -> String {
    match parts {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// Whether the case is one of the paper's 8 Hz points with the zeros the paper prints there.
fn paper_8hz_point(c: &CaseResult) -> Option<[f64; 2]> {
    let s = &c.spec;
    PAPER_8HZ_ZEROS
        .iter()
        .find(|(d, z)| s.freq == 8.0 && s.n_s == 4 && s.d_cg == *d && s.paper_zeros == z[..])
        .map(|(_, z)| *z)
}

/// Whether the printed zeros and the computed ones have the same signs and lie on the same
/// sides of the unit circle, matched in order of real part.
fn same_pattern(c: &CaseResult) -> bool {
    let mut printed = c.spec.paper_zeros.clone();
    let mut computed: Vec<(f64, f64)> = c.design.zeros.iter().map(|z| (z.re, z.modulus)).collect();
    if printed.len() != computed.len() {
        return false;
    }
    printed.sort_by(f64::total_cmp);
    computed.sort_by(|a, b| a.0.total_cmp(&b.0));
    printed
        .iter()
        .zip(&computed)
        .all(|(p, (re, m))| (p.signum() == re.signum()) && ((p.abs() > 1.0) == (*m > 1.0)))
}

/// The note under the zeros table: which frequencies agree with the paper's printed zeros,
/// which do not (and, at the paper's 8 Hz points, that no reading of the paper's Fourier
/// vectors gives them), whether the sign pattern holds, and how many cases are nonminimum
/// phase by the usual definition.
pub fn zeros_note(r: &PaperResults) -> String {
    let mut rows: Vec<&CaseResult> = Vec::new();
    for c in &r.cases {
        let key = (c.spec.freq, c.spec.d_cg, c.spec.n_s);
        if !rows
            .iter()
            .any(|o| (o.spec.freq, o.spec.d_cg, o.spec.n_s) == key)
        {
            rows.push(c);
        }
    }
    let compared: Vec<&CaseResult> = rows
        .iter()
        .copied()
        .filter(|c| c.paper_zero_error.is_some())
        .collect();
    let agrees = |c: &CaseResult| c.paper_zero_error.is_some_and(|e| e < ZERO_AGREEMENT);
    let mut freqs: Vec<f64> = compared.iter().map(|c| c.spec.freq).collect();
    freqs.sort_by(f64::total_cmp);
    freqs.dedup();
    let mut out: Vec<String> = Vec::new();
    let at = |f: f64| compared.iter().copied().filter(move |c| c.spec.freq == f);
    for &f in &freqs {
        if at(f).all(agrees) {
            out.push(format!(
                "At {} Hz the zeros agree with the paper to four decimals.",
                short(f)
            ));
        }
    }
    let differing: Vec<&CaseResult> = compared.iter().copied().filter(|c| !agrees(c)).collect();
    let known: Vec<(&CaseResult, [f64; 2])> = differing
        .iter()
        .filter_map(|c| paper_8hz_point(c).map(|z| (*c, z)))
        .collect();
    for &f in &freqs {
        let other: Vec<&CaseResult> = differing
            .iter()
            .copied()
            .filter(|c| c.spec.freq == f && paper_8hz_point(c).is_none())
            .collect();
        if let Some(worst) = other
            .iter()
            .filter_map(|c| c.paper_zero_error)
            .reduce(f64::max)
        {
            out.push(format!(
                "At {} Hz the zeros differ from those the paper prints by up to {} ({}).",
                short(f),
                num(worst, 4),
                other
                    .iter()
                    .map(|c| format!("d_cg = {} m", short(c.spec.d_cg)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
    }
    if !known.is_empty() {
        out.push(format!(
            "The 8 Hz zeros printed in the paper ({}) are not reproduced by the paper's published \
             Fourier vectors under any reading tried (orderings of φ, coefficient assignments, time \
             reversal, truncation, speed, frequency); the table shows what those vectors give.",
            known
                .iter()
                .map(|(c, z)| format!(
                    "{} at d_cg = {}",
                    z.iter().map(|x| short(*x)).collect::<Vec<_>>().join(", "),
                    if c.spec.d_cg == 0.0 {
                        "0".to_string()
                    } else {
                        format!("{} m", short(c.spec.d_cg))
                    }
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    if !differing.is_empty() {
        let broken: Vec<&str> = differing
            .iter()
            .filter(|c| !same_pattern(c))
            .map(|c| c.spec.name.as_str())
            .collect();
        out.push(if broken.is_empty() {
            "The sign pattern and the side of the unit circle agree.".to_string()
        } else {
            format!(
                "The sign pattern or the side of the unit circle differs for {}.",
                broken.join(", ")
            )
        });
    }
    let nmp = rows.iter().filter(|c| c.design.nonminimum_phase).count();
    let verdict = match (nmp, rows.len()) {
        (0, 1) => "the case here is minimum phase".to_string(),
        (0, _) => "no case here is nonminimum phase".to_string(),
        (1, 1) => "the case here is nonminimum phase".to_string(),
        (n, m) if n == m => "every case here is nonminimum phase".to_string(),
        (n, m) => format!(
            "{} of the {} design points here {} nonminimum phase",
            count_words(n),
            count_words(m),
            if n == 1 { "is" } else { "are" }
        ),
    };
    // The paper calls the d_cg = 0 model minimum phase: said where a d_cg = 0 case compared
    // with the paper has a zero outside the unit disk.
    let outside: Vec<usize> = compared
        .iter()
        .filter(|c| c.spec.d_cg == 0.0 && c.design.nonminimum_phase)
        .map(|c| c.design.zeros.iter().filter(|z| z.modulus > 1.0).count())
        .collect();
    if outside.is_empty() {
        out.push(format!(
            "By the usual definition (every zero strictly inside the unit disk) {verdict}."
        ));
    } else {
        let which = if outside.iter().all(|&n| n == 1) {
            "one zero lies"
        } else {
            "zeros lie"
        };
        out.push(format!(
            "The paper calls the d_cg = 0 model minimum phase although {which} outside the unit disk: \
             by the usual definition (every zero strictly inside) {verdict}."
        ));
    }
    out.join(" ")
}

/// The claims headline: rows held and failed by kind, the paper's reasons as wholes (a reason
/// checked in several parts matches, matches in part or does not), and how many causes the
/// failing rows come down to ([`failure_causes`]).
pub fn claims_summary(claims: &[ClaimResult], left_out: usize) -> String {
    let of = |k: Kind| claims.iter().filter(|c| c.kind == k).collect::<Vec<_>>();
    let statements = of(Kind::Statement);
    let decompositions = of(Kind::Decomposition);
    let implied = of(Kind::Implied);
    let held = |v: &[&ClaimResult]| v.iter().filter(|c| c.holds).count();
    if claims.is_empty() {
        return if left_out > 0 {
            format!(
                "None of the paper's statements of Secs. 6 and 7 can be checked on this study: each of \
                 the {left_out} rows needs a case it does not simulate."
            )
        } else {
            "No statement of the paper is checked on this study.".into()
        };
    }
    let mut out = Vec::new();
    let missing = match left_out {
        0 => String::new(),
        1 => " (1 row is left out: it needs a case this study does not simulate)".into(),
        n => format!(" ({n} rows are left out: they need a case this study does not simulate)"),
    };
    let rows = |n: usize| {
        if n == 1 {
            "1 row".to_string()
        } else {
            format!("{n} rows")
        }
    };
    if !statements.is_empty() {
        let groups = statement_groups(&statements).len();
        out.push(format!(
            "{} as {} ({} {}, one row per measurable part): {} of {} hold in this model and {} do not{missing}.",
            if left_out > 0 {
                "The statements of Secs. 6 and 7 that this study's cases can answer are checked"
            } else {
                "Every statement of Secs. 6 and 7 is checked"
            },
            rows(statements.len()),
            groups,
            if groups == 1 { "statement" } else { "statements" },
            held(&statements),
            statements.len(),
            statements.len() - held(&statements),
        ));
    } else {
        out.push(format!(
            "No statement of Secs. 6 and 7 is checked on its own here{missing}."
        ));
    }
    let reasons = of(Kind::Reason);
    let groups = statement_groups(&reasons);
    if !groups.is_empty() {
        let whole = |g: &Vec<&ClaimResult>| g.iter().filter(|c| c.holds).count();
        let full = groups.iter().filter(|g| whole(g) == g.len()).count();
        let none = groups.iter().filter(|g| whole(g) == 0).count();
        let part = groups.len() - full - none;
        let mut parts = Vec::new();
        if full > 0 {
            parts.push(format!(
                "{full} {}",
                if full == 1 { "matches" } else { "match" }
            ));
        }
        if part > 0 {
            parts.push(format!(
                "{part} {} in part",
                if part == 1 { "matches" } else { "match" }
            ));
        }
        if none > 0 {
            parts.push(format!(
                "{none} {}",
                if none == 1 {
                    "does not match"
                } else {
                    "do not match"
                }
            ));
        }
        let list = match parts.len() {
            1 => parts.remove(0),
            _ => {
                let last = parts.pop().unwrap_or_default();
                format!("{} and {last}", parts.join(", "))
            }
        };
        let checked = if reasons.len() > groups.len() {
            format!(", checked as {},", rows(reasons.len()))
        } else {
            String::new()
        };
        out.push(if groups.len() == 1 {
            let verb = match (full, part) {
                (1, _) => "matches",
                (_, 1) => "matches in part",
                _ => "does not match",
            };
            format!("The one reason the paper gives for an effect{checked} {verb} what the model shows.")
        } else {
            format!(
                "Of the {} reasons the paper gives for an effect{checked} {list} what the model shows.",
                groups.len(),
            )
        });
    }
    if !implied.is_empty() {
        out.push(format!(
            "{} what the paper implies without stating it against conventional bounds ({} {}).",
            if implied.len() == 1 {
                "1 row judges".to_string()
            } else {
                format!("{} rows judge", implied.len())
            },
            held(&implied),
            if held(&implied) == 1 { "holds" } else { "hold" }
        ));
    }
    if !decompositions.is_empty() {
        out.push(format!(
            "{} the first, uncontrolled sample interval from the controller's and the zeros' effect.",
            if decompositions.len() == 1 {
                "1 further row separates".to_string()
            } else {
                format!("{} further rows separate", decompositions.len())
            }
        ));
    }
    let causes = failure_causes(claims);
    let failed: usize = causes.iter().map(|c| c.ids.len()).sum();
    match (failed, causes.len()) {
        (0, _) => {}
        (1, _) => out.push("The failing row is listed with its cause below.".into()),
        (f, 1) => out.push(format!(
            "The {f} failing rows share one cause, given below."
        )),
        (f, n) => out.push(format!(
            "The {f} failing rows come down to {n} causes, listed below."
        )),
    }
    out.join(" ")
}

/// Rows with the same paper case and statement: one statement checked in several parts.
fn statement_groups<'a>(rows: &[&'a ClaimResult]) -> Vec<Vec<&'a ClaimResult>> {
    let mut groups: Vec<Vec<&ClaimResult>> = Vec::new();
    for r in rows {
        match groups
            .iter_mut()
            .find(|g| g[0].case == r.case && g[0].statement == r.statement)
        {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    groups
}

/// A root cause of failing rows, with the rows it explains.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FailureCause {
    /// The cause in words.
    pub cause: String,
    /// The failing rows' ids, in the table's order.
    pub ids: Vec<String>,
}

/// The failing rows grouped by root cause: the shared causes first (in the order of
/// [`Cause`]), then each row whose failure is its own, described by its statement.
pub fn failure_causes(claims: &[ClaimResult]) -> Vec<FailureCause> {
    let failing: Vec<&ClaimResult> = claims.iter().filter(|c| c.evaluated && !c.holds).collect();
    let mut shared: Vec<Cause> = failing.iter().filter_map(|c| c.cause).collect();
    shared.sort();
    shared.dedup();
    let mut out: Vec<FailureCause> = shared
        .into_iter()
        .map(|cause| FailureCause {
            cause: cause_words(cause).into(),
            ids: failing
                .iter()
                .filter(|c| c.cause == Some(cause))
                .map(|c| c.id.clone())
                .collect(),
        })
        .collect();
    // Rows without a shared cause: one cause per statement, its parts together.
    let mut own: Vec<(&ClaimResult, Vec<&ClaimResult>)> = Vec::new();
    for c in failing.iter().filter(|c| c.cause.is_none()) {
        match own
            .iter_mut()
            .find(|(first, _)| first.statement == c.statement)
        {
            Some((_, rows)) => rows.push(c),
            None => own.push((c, vec![c])),
        }
    }
    out.extend(own.into_iter().map(|(first, rows)| {
        let same_case = rows.iter().all(|r| r.case == first.case);
        let parts: Vec<&str> = rows
            .iter()
            .map(|r| r.aspect.as_str())
            .filter(|a| !a.is_empty())
            .collect();
        let mut cause = if same_case {
            format!("{}: {}", first.case, first.statement)
        } else {
            first.statement.clone()
        };
        if parts.len() == rows.len() {
            let mut unique: Vec<&str> = Vec::new();
            for p in parts {
                if !unique.contains(&p) {
                    unique.push(p);
                }
            }
            cause = format!("{cause} ({})", unique.join("; "));
        }
        FailureCause {
            cause,
            ids: rows.iter().map(|r| r.id.clone()).collect(),
        }
    }));
    out
}

fn cause_words(c: Cause) -> &'static str {
    match c {
        Cause::PrintedZeros => {
            "the 8 Hz zeros the paper prints are not those of its published Fourier vectors (see the zeros section)"
        }
        Cause::FinData => {
            "the fin data alone, with β = 0, already exceed the bound: no controller can meet it"
        }
        Cause::NearUnreachable => {
            "the design point lies next to the d_cg where the unstable yaw mode becomes unreachable from β (the case is flagged so): the gains, and with them the bias, grow"
        }
        Cause::ModifiedOutputGap => {
            "the inverse law tracks the modified output y_a; the heading differs from it by (C − C_a)x, which follows the reference itself and does not decay"
        }
    }
}

/// The report's opening findings in words: what this model reproduces of the paper's
/// statements, what it does not and the largest causes, and how fragile the designs are (each
/// controller's range of phase and delay margins and |S| peaks, and the fin positions next to
/// the d_cg where the unstable mode becomes unreachable). Each sentence is made from the
/// results; one whose premise is absent (no claim checked, no failing row, no loop margins)
/// is left out.
pub fn headline_findings(r: &PaperResults) -> Vec<String> {
    let mut out = Vec::new();
    let statements: Vec<&ClaimResult> = r
        .claims
        .iter()
        .filter(|c| c.kind == Kind::Statement)
        .collect();
    if !statements.is_empty() {
        let groups = statement_groups(&statements);
        let whole = groups.iter().filter(|g| g.iter().all(|c| c.holds)).count();
        let rows = statements.iter().filter(|c| c.holds).count();
        out.push(format!(
            "Reproduced: {whole} of the {} statements of the paper checked here hold in every \
             measurable part ({rows} of {} rows hold).",
            groups.len(),
            statements.len()
        ));
    }
    let causes = failure_causes(&r.claims);
    if !causes.is_empty() {
        let failing: usize = causes.iter().map(|c| c.ids.len()).sum();
        let mut ranked: Vec<&FailureCause> = causes.iter().filter(|c| c.ids.len() > 1).collect();
        // The causes explaining most rows first; ties keep the table's order.
        ranked.sort_by_key(|c| std::cmp::Reverse(c.ids.len()));
        let top: Vec<String> = ranked
            .iter()
            .take(2)
            .map(|c| format!("{}, {} rows", c.cause, c.ids.len()))
            .collect();
        let rows = if failing == 1 { "row" } else { "rows" };
        let n = causes.len();
        let mut s = format!(
            "Not reproduced: {failing} failing {rows} come down to {} {}",
            count_words(n),
            if n == 1 { "cause" } else { "causes" }
        );
        if !top.is_empty() {
            s.push_str(&format!("; the largest: {}", top.join("; and ")));
        }
        s.push('.');
        out.push(s);
    }
    let mut fragile = Vec::new();
    for (kind, name) in [
        (ControllerKind::Optimal, "optimal"),
        (ControllerKind::Inverse, "inverse"),
    ] {
        let margins: Vec<_> = r
            .cases
            .iter()
            .filter(|c| c.spec.controller == kind)
            .filter_map(|c| c.loop_margins())
            .filter(|m| m.closed_loop_stable && m.unavailable.is_none())
            .collect();
        let range = |v: Vec<f64>, f: &dyn Fn(f64) -> String| -> Option<String> {
            let lo = v.iter().copied().reduce(f64::min)?;
            let hi = v.iter().copied().reduce(f64::max)?;
            Some(if f(lo) == f(hi) {
                f(lo)
            } else {
                format!("{}–{}", f(lo), f(hi))
            })
        };
        let pm = range(
            margins.iter().filter_map(|m| m.phase_margin_deg).collect(),
            &|x| num(x, 1),
        );
        let delay = range(
            margins.iter().filter_map(|m| m.delay_margin_s).collect(),
            &|x| sci_num(x),
        );
        let peak = margins.iter().map(|m| m.sensitivity_peak).reduce(f64::max);
        let mut parts = Vec::new();
        if let Some(pm) = pm {
            parts.push(format!("phase margins of {pm}°"));
        }
        if let Some(d) = delay {
            parts.push(format!("delay margins of {d} s"));
        }
        if let Some(p) = peak {
            parts.push(format!("|S| peaks up to {}", num(p, 2)));
        }
        if !parts.is_empty() {
            fragile.push(format!("the {name} loops have {}", and_list(&parts)));
        }
    }
    let near: Vec<&crate::reachability::Stabilizability> = r
        .cases
        .iter()
        .filter_map(|c| c.design.stabilizability.as_ref())
        .collect();
    if let (Some(lo), Some(hi)) = (
        near.iter().map(|s| s.distance_m.abs()).reduce(f64::min),
        near.iter().map(|s| s.distance_m.abs()).reduce(f64::max),
    ) {
        let cm = |x: f64| num(100.0 * x, 1);
        let mut lines: Vec<f64> = near.iter().map(|s| s.unreachable_d_cg_m).collect();
        lines.sort_by(f64::total_cmp);
        lines.dedup_by(|a, b| (*a - *b).abs() < 5e-5);
        let at: Vec<String> = lines.iter().map(|d| format!("{} m", num(*d, 4))).collect();
        let cases = count_words(near.len());
        fragile.push(format!(
            "{cases} {} {} {} cm from d_cg = {}, where the unstable yaw mode becomes unreachable from β",
            if near.len() == 1 { "case" } else { "cases" },
            if near.len() == 1 { "lies" } else { "lie" },
            if cm(lo) == cm(hi) {
                cm(lo)
            } else {
                format!("{}–{}", cm(lo), cm(hi))
            },
            at.join(" or ")
        ));
    }
    if !fragile.is_empty() {
        let mut s = format!("How fragile: {}.", fragile.join("; "));
        if let Some(first) = s.get_mut(13..14) {
            first.make_ascii_uppercase();
        }
        out.push(s);
    }
    out
}
