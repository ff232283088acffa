//! The robustness report: template context and figure data from [`RobustnessResults`],
//! formatting only.

use std::path::Path;

use serde::Serialize;

use crate::figures::Figure;
use crate::figures::Scale;
use crate::figures::{
    BarPanel, BarsData, CurvesData, FanData, Mark, Panel, ProbabilityMapData, Series, bars, curves,
    fan, probability_map,
};
use crate::kinds::robustness::{CDF_FIGURES, PointResults, RobustnessResults};
use crate::report::format::{num, opt, sci_num, short};
use crate::report::{FigureFile, ReportError, draw, write_page};
use crate::robust::Distribution;
use crate::robust::montecarlo::Figure as SpecFigure;
use crate::robust::uncertainty::Param;

/// A table row of formatted values.
pub(crate) type Row = Vec<String>;

/// Everything the robustness template shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessContext {
    /// Title.
    pub title: String,
    /// What every sample carries and when its loop is stable, from the stored summaries.
    pub lead: String,
    /// Number of figures.
    pub figure_count: usize,
    /// What is sampled, one row per parameter.
    pub uncertainty_rows: Vec<Row>,
    /// Samples and seed.
    pub sampling: String,
    /// One verdict per design point, and which fares best ([`verdicts`]).
    pub verdicts: Vec<String>,
    /// Per point: stability, nonminimum phase, redraws.
    pub stability_rows: Vec<Row>,
    /// Per point and figure: nominal and quantiles.
    pub quantile_rows: Vec<Row>,
    /// Per point and spec.
    pub spec_rows: Vec<Row>,
    /// Worst sample and worst found per point.
    pub worst_rows: Vec<Row>,
    /// The CDFs.
    pub cdfs: FigureFile,
    /// The fans.
    pub fans: Vec<FigureFile>,
    /// The sensitivity bars.
    pub sensitivity: FigureFile,
    /// The robust atlas maps.
    pub atlas: Vec<FigureFile>,
    /// The atlas sentence.
    pub atlas_note: String,
    /// The robust tunings.
    pub tuning: Vec<RobustTuningEntry>,
}

/// One robust tuning of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustTuningEntry {
    /// Name (anchor).
    pub name: String,
    /// Design point and specs, one line.
    pub heading: String,
    /// Both designs side by side.
    pub robust: crate::report::robust_tune::RobustTuningContext,
}

/// The template context of the robustness report.
pub fn context(r: &RobustnessResults) -> RobustnessContext {
    build(r).0
}

/// The rule of the verdicts: a design is robust when the lower end of the 95 % interval of
/// P(stable), and of P(all specs) where there are specs, reaches this.
pub const ROBUST_PROBABILITY: f64 = 0.95;

/// One verdict per design point, in words, from its summary: robust or not by
/// [`ROBUST_PROBABILITY`], why not (unstable samples, specs that fail, even on the nominal
/// vehicle), the parameter that moves the margin most and the worst case found; then which
/// point of the study fares best when some are not robust.
pub fn verdicts(r: &RobustnessResults) -> Vec<String> {
    let pct = |x: f64| format!("{} %", num(100.0 * x, 1));
    let mut out = Vec::new();
    let mut robust_points = Vec::new();
    for p in &r.points {
        let s = &p.summary;
        let stable_ok = s.stable_ci95[0] >= ROBUST_PROBABILITY;
        let specs_ok = s
            .all_specs
            .as_ref()
            .is_none_or(|a| a.ci95[0] >= ROBUST_PROBABILITY);
        let robust = stable_ok && specs_ok;
        if robust {
            robust_points.push(p.name.as_str());
        }
        let mut parts = vec![format!(
            "{} ({} Hz, d_cg = {} m, n_s = {}) is {}: stable in {} of {} samples (P(stable) {}, 95 % interval {} to {})",
            p.name,
            s.freq,
            short(s.d_cg),
            s.n_s,
            if robust { "robust" } else { "not robust" },
            s.stable_count,
            s.samples,
            pct(s.stable_fraction),
            pct(s.stable_ci95[0]),
            pct(s.stable_ci95[1]),
        )];
        if !s.nominal.stable {
            parts.push("the nominal design itself is unstable".into());
        }
        if let Some(a) = &s.all_specs {
            parts.push(format!(
                "every spec holds in {} of {} (95 % interval {} to {})",
                a.count,
                a.of,
                pct(a.ci95[0]),
                pct(a.ci95[1])
            ));
        }
        let nominal_fails: Vec<String> = s
            .specs
            .iter()
            .filter(|o| s.nominal.stable && !s.nominal.meets(&o.spec))
            .map(|o| {
                let f = o.spec.figure;
                let unit = figure_words(f).1;
                let value = s.nominal.value(f).map_or(
                    if f == SpecFigure::SettlingS {
                        "not settled".to_string()
                    } else {
                        "none".to_string()
                    },
                    |v| format!("{}{unit}", num(v, 3)),
                );
                format!("{} (nominal: {value})", spec_words(&o.spec))
            })
            .collect();
        if !nominal_fails.is_empty() {
            parts.push(format!(
                "even the nominal vehicle fails {}: no uncertainty is needed to miss {}",
                nominal_fails.join(" and "),
                if nominal_fails.len() == 1 {
                    "it"
                } else {
                    "them"
                }
            ));
        }
        if !robust {
            let weakest = s
                .specs
                .iter()
                .filter(|o| o.holds.ci95[0] < ROBUST_PROBABILITY)
                .min_by(|a, b| a.holds.fraction.total_cmp(&b.holds.fraction));
            if let Some(o) = weakest {
                parts.push(format!(
                    "the spec met least often is {} ({})",
                    spec_words(&o.spec),
                    pct(o.holds.fraction)
                ));
            }
            if s.stable_count < s.samples
                && let Some(top) = s
                    .sensitivity
                    .iter()
                    .filter(|x| x.spearman.is_finite())
                    .max_by(|a, b| a.spearman.abs().total_cmp(&b.spearman.abs()))
            {
                parts.push(format!(
                    "the stability margin falls most as {} {} (Spearman {})",
                    symbol(top.param),
                    if top.spearman < 0.0 { "rises" } else { "falls" },
                    num(top.spearman, 2)
                ));
            }
            if let Some(w) = &s.worst_found
                && !w.point.figures.stable
            {
                parts.push(format!(
                    "the worst case found inside the box has spectral radius {} (its offsets in the worst-case table)",
                    num(w.point.figures.spectral_radius, 3)
                ));
            }
        }
        out.push(format!("{}.", parts.join("; ")));
    }
    // What to change: a robust point of the study that differs in one coordinate.
    if !robust_points.is_empty() && robust_points.len() < r.points.len() {
        for p in r
            .points
            .iter()
            .filter(|p| !robust_points.contains(&p.name.as_str()))
        {
            let s = &p.summary;
            let robust = r
                .points
                .iter()
                .filter(|q| robust_points.contains(&q.name.as_str()));
            let same = |q: &&crate::kinds::robustness::PointResults| {
                let t = &q.summary;
                (t.freq == s.freq) as u8 + (t.d_cg == s.d_cg) as u8 + (t.n_s == s.n_s) as u8 == 2
            };
            if let Some(q) = robust.clone().find(same) {
                let t = &q.summary;
                let change = if t.d_cg != s.d_cg {
                    format!(
                        "the fins at d_cg = {} m instead of {} m",
                        short(t.d_cg),
                        short(s.d_cg)
                    )
                } else if t.freq != s.freq {
                    format!("f = {} Hz instead of {} Hz", t.freq, s.freq)
                } else {
                    format!("n_s = {} instead of {}", t.n_s, s.n_s)
                };
                out.push(format!(
                    "For {}: the same design with {change} ({}) is robust in this study.",
                    p.name, q.name
                ));
            }
        }
    }
    out
}

/// What is sampled and how, in words: only the kinds of parameter the study samples.
fn sampling_sentence(r: &RobustnessResults) -> String {
    use crate::robust::uncertainty::Param;
    let params: Vec<Param> = r.uncertainty.0.iter().map(|u| u.param).collect();
    let fourier = |p: &Param| matches!(p, Param::FC | Param::FB | Param::MC | Param::MB);
    let mut how = Vec::new();
    if params.iter().any(|p| !p.is_absolute() && !fourier(p)) {
        how.push("a relative parameter is p₀ (1 + δ)");
    }
    if params.iter().any(fourier) {
        how.push("a Fourier vector is scaled as a whole by 1 + δ");
    }
    if params.iter().any(|p| p.is_absolute()) {
        how.push("the fin position is d_cg₀ + δ in metres");
    }
    let mut s = format!(
        "{} samples per design point, seed {}; each sample's random stream depends on (seed, sample index) alone.",
        r.samples, r.seed
    );
    if !how.is_empty() {
        s.push(' ');
        s.push_str(&crate::report::format::capitalize(&how.join("; ")));
        s.push('.');
    }
    // Only the vehicle's mass and inertia terms can make a draw the model rejects.
    let inertial = |p: &Param| {
        matches!(
            p,
            Param::Mass
                | Param::Iz
                | Param::Xg
                | Param::YVdot
                | Param::YRdot
                | Param::NVdot
                | Param::NRdot
        )
    };
    if params.iter().any(inertial) {
        s.push_str(
            " A draw the vehicle model rejects (mass or inertia after added mass not positive) is drawn again from the same stream.",
        );
    }
    s
}

/// Writes the report's figures and page into `dir`; the figures, as listed.
pub fn render(r: &RobustnessResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let (context, figures) = build(r);
    let placed = crate::report::place(figures.iter().map(|(f, _)| f))?;
    for ((_, fig), file) in figures.iter().zip(&placed) {
        draw(fig, file, dir)?;
    }
    write_page(dir, "robustness.html", &context)?;
    Ok(figures.into_iter().map(|(f, _)| f).collect())
}

fn interval(ci: [f64; 2]) -> String {
    format!("{} to {}", num(ci[0], 4), num(ci[1], 4))
}

fn build(r: &RobustnessResults) -> (RobustnessContext, Vec<(FigureFile, Figure)>) {
    let mut figures: Vec<(FigureFile, Figure)> = Vec::new();
    let mut add = |file: FigureFile, fig: Figure| {
        figures.push((file.clone(), fig));
        file
    };
    let uncertainty_rows = r
        .uncertainty
        .0
        .iter()
        .map(|u| {
            let unit = if u.param.is_absolute() { " m" } else { "" };
            vec![
                format!("{} ({})", symbol(u.param), u.param.name()),
                match u.distribution {
                    Distribution::Uniform => format!("uniform, ±{}{unit}", u.width),
                    Distribution::Normal => {
                        format!("normal, σ = {}{unit}, truncated at ±3σ", u.width)
                    }
                },
                if u.param.is_absolute() {
                    "d_cg₀ + δ".to_string()
                } else {
                    "p₀ (1 + δ)".to_string()
                },
            ]
        })
        .collect();
    let mut stability_rows = Vec::new();
    let mut quantile_rows = Vec::new();
    let mut spec_rows = Vec::new();
    let mut worst_rows = Vec::new();
    for p in &r.points {
        let s = &p.summary;
        stability_rows.push(vec![
            p.name.clone(),
            format!("{} Hz, d_cg = {} m, n_s = {}", s.freq, s.d_cg, s.n_s),
            num(s.nominal.spectral_radius, 4),
            format!("{} of {}", s.stable_count, s.samples),
            num(s.stable_fraction, 4),
            interval(s.stable_ci95),
            num(s.nonminimum_phase_fraction, 4),
            s.redraws.to_string(),
        ]);
        let shown =
            crate::report::tables::quantile_rows(s).filter(|r| CDF_FIGURES.contains(&r.figure));
        for row in shown {
            let (x, d) = (row.quantiles, row.digits);
            quantile_rows.push(vec![
                p.name.clone(),
                row.label.to_string(),
                opt(row.nominal, d),
                opt(x.p5, d),
                opt(x.p50, d),
                opt(x.p95, d),
                opt(x.max, d),
                x.count.to_string(),
            ]);
        }
        for o in &s.specs {
            spec_rows.push(vec![
                p.name.clone(),
                spec_words(&o.spec),
                num(o.holds.fraction, 4),
                interval(o.holds.ci95),
            ]);
        }
        let params = |e: &crate::robust::montecarlo::Extreme| {
            e.parameters
                .iter()
                .map(|v| format!("{} δ = {}", symbol(v.param), num(v.delta, 4)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if let Some(w) = &s.worst {
            worst_rows.push(vec![
                p.name.clone(),
                format!("sample {}", w.index.unwrap_or(0)),
                num(w.figures.spectral_radius, 4),
                params(w),
            ]);
        }
        if let Some(w) = &s.worst_found {
            worst_rows.push(vec![
                p.name.clone(),
                format!(
                    "worst found ({} evaluations from samples {})",
                    w.evaluations,
                    w.starts
                        .iter()
                        .map(|i| i.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                num(w.point.figures.spectral_radius, 4),
                params(&w.point),
            ]);
        }
    }
    let (panels, cdf_caption) = cdf_panels(r);
    let cdfs = add(
        FigureFile::new("cdfs", cdf_caption, curves::size(&panels)),
        Figure::Curves(CurvesData {
            title: "Distribution of each figure under the uncertainty".into(),
            panels,
        }),
    );
    let fans = r
        .points
        .iter()
        .map(|p| {
            let unstable = p.fan.iter().filter(|f| !f.stable).count();
            add(
                FigureFile::new(
                    &format!("fan-{}", p.name),
                    format!(
                        "{} ({} Hz, d_cg = {} m, n_s = {}): the first {} samples under the nominal gain ({}).",
                        p.name,
                        p.summary.freq,
                        p.summary.d_cg,
                        p.summary.n_s,
                        p.fan.len(),
                        if unstable == 0 {
                            "all stable".to_string()
                        } else {
                            format!("{unstable} unstable, in red, clipped at ±3 ψ*")
                        }
                    ),
                    fan::SIZE,
                ),
                Figure::Fan(FanData {
                    title: format!("Sampled responses, {}", p.name),
                    headings: p
                        .fan
                        .iter()
                        .map(|f| Series::new(f.index.to_string(), f.t.clone(), f.psi_deg.clone()))
                        .collect(),
                    biases: p
                        .fan
                        .iter()
                        .map(|f| {
                            Series::new(
                                f.index.to_string(),
                                (0..f.beta_deg.len()).map(|k| k as f64 * p.period).collect(),
                                f.beta_deg.clone(),
                            )
                        })
                        .collect(),
                    stable: p.fan.iter().map(|f| f.stable).collect(),
                    setpoint_deg: r.setpoint_deg,
                    clip: 3.0,
                }),
            )
        })
        .collect();
    let bar_panels: Vec<BarPanel> = r
        .points
        .iter()
        .map(|p| BarPanel {
            caption: p.name.clone(),
            labels: p
                .summary
                .sensitivity
                .iter()
                .map(|s| symbol(s.param).to_string())
                .collect(),
            values: p.summary.sensitivity.iter().map(|s| s.spearman).collect(),
        })
        .collect();
    let most = bar_panels.iter().map(|p| p.labels.len()).max().unwrap_or(1);
    let sensitivity = add(
        FigureFile::new(
            "sensitivity",
            "Spearman rank correlation of each parameter's offset δ with the stability margin 1 − spectral radius; negative (red): raising the parameter erodes the margin.".into(),
            bars::size(bar_panels.len(), most),
        ),
        Figure::Bars(BarsData {
            title: "Sensitivity ranking".into(),
            x_desc: "Spearman ρ_s with 1 − spectral radius".into(),
            panels: bar_panels,
        }),
    );
    let (atlas, atlas_note) = match &r.atlas {
        Some(a) => {
            let caption = |what: &str| {
                format!(
                    "{what} over {} frequencies × {} fin positions, n_s = {}, {} samples per point (the same samples at every point); the LQR gain designed at each point on its nominal model. Red is the bad end, as on every map of the reports.",
                    a.freq.len(),
                    a.d_cg.len(),
                    a.n_s,
                    a.samples
                )
            };
            let files = vec![
                add(
                    FigureFile::new("atlas-stable", caption("P(stable)"), probability_map::SIZE),
                    Figure::ProbabilityMap(ProbabilityMapData {
                        title: format!("P(stable), n_s = {}", a.n_s),
                        bar: "P(stable)".into(),
                        freq: a.freq.clone(),
                        d_cg: a.d_cg.clone(),
                        probability: a.stable.clone(),
                        high_is_bad: false,
                    }),
                ),
                add(
                    FigureFile::new(
                        "atlas-nmp",
                        caption("P(nonminimum phase)"),
                        probability_map::SIZE,
                    ),
                    Figure::ProbabilityMap(ProbabilityMapData {
                        title: format!("P(nonminimum phase), n_s = {}", a.n_s),
                        bar: "P(NMP)".into(),
                        freq: a.freq.clone(),
                        d_cg: a.d_cg.clone(),
                        probability: a
                            .nonminimum_phase
                            .iter()
                            .map(|row| row.iter().map(|&p| Some(p)).collect())
                            .collect(),
                        high_is_bad: true,
                    }),
                ),
            ];
            (
                files,
                format!(
                    "{} grid points without a stabilizing nominal design (grey).",
                    a.no_design
                ),
            )
        }
        None => (Vec::new(), String::new()),
    };
    let mut tuning = Vec::new();
    for t in &r.tuning {
        let (robust, more) = crate::report::robust_tune::context(
            &t.spec.name,
            &t.spec.specs,
            Some(&r.uncertainty),
            &t.outcome,
            t.robust_trace.as_ref(),
            t.nominal_trace.as_ref(),
        );
        for (file, fig) in more {
            add(file, fig);
        }
        tuning.push(RobustTuningEntry {
            name: t.spec.name.clone(),
            heading: format!(
                "{}: {} Hz, d_cg = {} m, n_s = {}; {}",
                t.spec.name,
                t.spec.freq,
                t.spec.d_cg,
                t.spec.n_s,
                crate::report::robust_tune::spec_words(&t.spec.specs)
            ),
            robust,
        });
    }
    let lead = match r.points.first().and_then(|p| p.summary.feedback.as_ref()) {
        None => "The LQR gain with integral action is designed once on the nominal model at each design point and \
                 carried, unchanged, by every sampled vehicle. Each sample's plant is discretized exactly again; its loop is stable when \
                 the spectral radius of A_a − B_a K (its own A_a, B_a, the nominal K) is below 1."
            .to_string(),
        Some(f) => format!(
            "The LQR gain with integral action and a steady-state Kalman filter from the measured {} ({} form) are \
             designed once on the nominal model at each design point and carried, unchanged, by every sampled vehicle: \
             the gain acts on the filter's estimate. Each sample's plant is discretized exactly again; its loop is stable \
             when the spectral radius of its seven-state loop (its own plant, the nominal filter and gain, the integral \
             state) is below 1, and its margins are of that loop broken at β.",
            f.measurement.name(),
            f.form.name()
        ),
    };
    let context = RobustnessContext {
        lead,
        title: r.title.clone(),
        figure_count: figures.len(),
        uncertainty_rows,
        sampling: sampling_sentence(r),
        verdicts: verdicts(r),
        stability_rows,
        quantile_rows,
        spec_rows,
        worst_rows,
        cdfs,
        fans,
        sensitivity,
        atlas,
        atlas_note,
        tuning,
    };
    (context, figures)
}

/// The CDF panels' captions, abscissae and the samples each is over, in the order of
/// [`CDF_FIGURES`].
const CDF_PANELS: [(&str, &str, &str); 8] = [
    ("Closed-loop spectral radius", "spectral radius ρ", "all"),
    ("Settling time", "time [s]", "stable settled"),
    ("Largest bias", "max |β| [deg]", "stable"),
    ("Wrong-way swing", "swing [deg]", "stable"),
    ("Steady-state ripple", "ψ peak to peak [deg]", "stable"),
    ("Disk margin", "α", "stable"),
    ("Upper gain margin (where bounded)", "gain factor", "stable"),
    (
        "Phase margin (where it exists)",
        "phase margin [deg]",
        "stable",
    ),
];

/// The CDF panels, one per figure and one curve per point, each with the specs' limits and
/// ρ = 1 as solid lines and every point's nominal value dashed; and the figure's caption,
/// which names the nominal values outside their samples' 5–95 % band.
fn cdf_panels(r: &RobustnessResults) -> (Vec<Panel>, String) {
    let mut outside = Vec::new();
    let panels = CDF_FIGURES
        .iter()
        .zip(CDF_PANELS)
        .enumerate()
        .map(|(k, (&f, (caption, x_desc, over)))| {
            let drawn: Vec<&PointResults> = r
                .points
                .iter()
                .filter(|p| p.cdfs.get(k).is_some_and(|c| c.values.len() > 1))
                .collect();
            let caption = if drawn.len() == r.points.len() {
                caption.to_string()
            } else if drawn.is_empty() {
                format!("{caption}: no sample to draw")
            } else {
                let absent: Vec<&str> = r
                    .points
                    .iter()
                    .filter(|p| !drawn.iter().any(|d| d.name == p.name))
                    .map(|p| p.name.as_str())
                    .collect();
                format!("{caption}; none for {}", absent.join(", "))
            };
            let mut marks = Vec::new();
            for p in &drawn {
                let Some(v) = p.summary.nominal.value(f) else {
                    continue;
                };
                marks.push(Mark {
                    label: p.name.clone(),
                    x: v,
                });
                let q = p.summary.quantiles.of(f);
                if let (Some(lo), Some(hi)) = (q.p5, q.p95)
                    && (v < lo || v > hi)
                {
                    let (name, unit) = figure_words(f);
                    outside.push(format!(
                        "{}'s {name} {}{unit} (band {}–{}{unit})",
                        p.name,
                        sci_num(v),
                        sci_num(lo),
                        sci_num(hi)
                    ));
                }
            }
            Panel {
                caption,
                x_desc: x_desc.to_string(),
                y_desc: format!("fraction of {over} samples ≤ x"),
                series: drawn
                    .iter()
                    .map(|p| {
                        let c = &p.cdfs[k];
                        let n = c.values.len();
                        Series::new(
                            p.name.clone(),
                            c.values.clone(),
                            (0..n).map(|i| i as f64 / (n - 1) as f64).collect(),
                        )
                    })
                    .collect(),
                markers: false,
                integer_x: false,
                y_max: None,
                scale: Scale::Linear,
                reference_y: None,
                vlines: limit_lines(r, f),
                marks,
            }
        })
        .collect();
    let mut caption = format!(
        "Empirical CDFs over {} samples per design point: the spectral radius over all samples, \
         the step figures and margins over the stable samples only (the settling time over those \
         that settle, the upper gain and phase margins over those that have one). Solid black: \
         the study's spec limits, and ρ = 1, beyond which a loop is unstable; dashed: each \
         design's nominal value, in its colour. ",
        r.samples
    );
    if outside.is_empty() {
        caption.push_str("Every nominal value lies within its samples' 5–95 % band.");
    } else {
        caption.push_str(&format!(
            "Nominal values outside their samples' 5–95 % band, where the nominal design is no \
             guide to the uncertain vehicle: {}.",
            outside.join("; ")
        ));
    }
    (panels, caption)
}

/// The solid lines of a figure's CDF panel: ρ = 1 on the spectral radius, and the limit of
/// every spec of the study on the figure (once, however many points share it).
fn limit_lines(r: &RobustnessResults, f: SpecFigure) -> Vec<Mark> {
    let mut lines = Vec::new();
    if f == SpecFigure::SpectralRadius {
        lines.push(Mark {
            label: "ρ = 1: unstable beyond".into(),
            x: 1.0,
        });
    }
    for o in r.points.iter().flat_map(|p| &p.summary.specs) {
        if o.spec.figure == f && !lines.iter().any(|m: &Mark| m.x == o.spec.bound) {
            let op = if f.is_lower_bound() { "≥" } else { "≤" };
            lines.push(Mark {
                label: format!("spec {op} {}{}", o.spec.bound, figure_words(f).1),
                x: o.spec.bound,
            });
        }
    }
    lines
}

/// A sampled parameter as the model writes it (MODEL.md's symbols); the study-file name is
/// `Param::name`.
fn symbol(p: Param) -> &'static str {
    match p {
        Param::U => "U",
        Param::Mass => "m",
        Param::Iz => "I_z",
        Param::Xg => "x_G",
        Param::YVdot => "Y_v̇",
        Param::YRdot => "Y_ṙ",
        Param::YV => "Y_v",
        Param::YR => "Y_r",
        Param::NVdot => "N_v̇",
        Param::NRdot => "N_ṙ",
        Param::NV => "N_v",
        Param::NR => "N_r",
        Param::FC => "f_c",
        Param::FB => "f_b",
        Param::MC => "m_c",
        Param::MB => "m_b",
        Param::DCg => "d_cg",
    }
}

/// A figure of a spec in words, and its unit.
/// A spec in words: "settling time ≤ 8 s", "disk margin ≥ 0.1".
fn spec_words(spec: &crate::robust::montecarlo::Spec) -> String {
    let (name, unit) = figure_words(spec.figure);
    let op = if spec.figure.is_lower_bound() {
        "≥"
    } else {
        "≤"
    };
    format!("{name} {op} {}{unit}", spec.bound)
}

fn figure_words(f: SpecFigure) -> (&'static str, &'static str) {
    match f {
        SpecFigure::SpectralRadius => ("spectral radius", ""),
        SpecFigure::SettlingS => ("settling time", " s"),
        SpecFigure::MaxBiasDeg => ("max |β|", "°"),
        SpecFigure::WrongWayDeg => ("wrong-way swing", "°"),
        SpecFigure::RippleDeg => ("ripple", "°"),
        SpecFigure::GainMarginUpper => ("upper gain margin", ""),
        SpecFigure::GainMarginLower => ("lower gain margin", ""),
        SpecFigure::PhaseMarginDeg => ("phase margin", "°"),
        SpecFigure::DelayMarginS => ("delay margin", " s"),
        SpecFigure::DiskMargin => ("disk margin α", ""),
    }
}

impl crate::report::Render for super::Kind {
    fn render(results: &RobustnessResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
        render(results, dir)
    }
}
