//! The atlas report: template context and figure data from [`SweepResults`], formatting only.

use std::path::Path;

use serde::Serialize;

use crate::figures::Figure;
use crate::figures::Scale;
use crate::figures::{
    CurvesData, MarginMapData, Panel, Series, TrajectoryData, ZeroMapData, ZeroPath, curves,
    margin_map::{self, Level},
    trajectory, zero_map,
};
use crate::kinds::sweep::{Parameter, SweepResults, Trajectory};
use crate::report::format::{num, opt, sci, short};
use crate::report::{FigureFile, ReportError, draw, write_page};

/// A table row of formatted values.
pub(crate) type Row = Vec<String>;

/// Everything the atlas template shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepContext {
    /// Title.
    pub title: String,
    /// Number of figures.
    pub figure_count: usize,
    /// Summary sentence.
    pub summary: String,
    /// The atlas's answer, one sentence per n_s and one for the stabilizability line.
    pub answer: Vec<String>,
    /// The sentence on the maps' triangles (empty when none is drawn).
    pub triangles: String,
    /// Whether some map draws the unreachability line.
    pub has_line: bool,
    /// Whether some map cell reaches the top of the colour scale.
    pub clipped: bool,
    /// Stabilizability line at the paper's design points: (point, line, distance).
    pub line_rows: Vec<Row>,
    /// One map per n_s.
    pub maps: Vec<FigureFile>,
    /// Boundary table: (n_s, points, nonminimum fraction, sides, worst error).
    pub boundary_rows: Vec<Row>,
    /// Zero trajectories.
    pub trajectories: Vec<FigureFile>,
    /// Gains and spectral radius.
    pub gains: Vec<FigureFile>,
    /// The n_s trade-off.
    pub tradeoff: FigureFile,
    /// Trade-off table rows.
    pub tradeoff_rows: Vec<Row>,
    /// Disk-margin and phase-margin maps, one pair per n_s (empty for results without them).
    pub margin_maps: Vec<FigureFile>,
    /// Margin maps table: (n_s, best disk margin and where, share with PM > 30°).
    pub margin_rows: Vec<Row>,
    /// The same maps with the Kalman filter in the loop (empty without a feedback block).
    pub feedback_maps: Vec<FigureFile>,
    /// Their table, as `margin_rows`.
    pub feedback_rows: Vec<Row>,
    /// What the filter measures, in words (absent without one).
    pub feedback: Option<String>,
    /// The margins against n_s (absent for results without them).
    pub tradeoff_margins: Option<FigureFile>,
    /// Trade-off margins table rows: (n_s, PM, α, delay margin, |S| peak).
    pub tradeoff_margin_rows: Vec<Row>,
}

fn label(t: &Trajectory) -> String {
    match t.parameter {
        Parameter::DCg => format!("f = {} Hz", t.fixed),
        Parameter::Freq => format!("d_cg = {} m", t.fixed),
    }
}

fn gain_panels(trajectories: &[Trajectory], x_desc: &str) -> Vec<Panel> {
    let curve = |t: &Trajectory, f: &dyn Fn(usize) -> Option<f64>| {
        let (x, y): (Vec<f64>, Vec<f64>) = (0..t.values.len())
            .filter_map(|i| f(i).map(|y| (t.values[i], y)))
            .unzip();
        Series::new(label(t), x, y)
    };
    // A gain that passes through ±∞ (next to the unreachability line) spans decades: its
    // panel gets a symmetric log scale, which a gain of one size does not need.
    let spans_decades = |k: usize| {
        let mut v: Vec<f64> = trajectories
            .iter()
            .flat_map(|t| t.gain.iter().flatten().map(move |g| g[k].abs()))
            .filter(|g| g.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        match (v.get(v.len() / 2), v.last()) {
            (Some(&median), Some(&max)) => max > 50.0 * median.max(1e-300),
            _ => false,
        }
    };
    let mut panels: Vec<Panel> = (0..4)
        .map(|k| Panel {
            caption: format!(
                "LQR gain K{} ({}){}",
                k + 1,
                ["v", "r", "ψ", "x_I"][k],
                if spans_decades(k) {
                    ", symmetric log scale"
                } else {
                    ""
                }
            ),
            x_desc: x_desc.into(),
            y_desc: format!("K{} [{}]", k + 1, ["rad·s/m", "s", "1", "1"][k]),
            series: trajectories
                .iter()
                .map(|t| curve(t, &|i| t.gain[i].map(|g| g[k])))
                .collect(),
            markers: false,
            integer_x: false,
            y_max: None,
            scale: if spans_decades(k) {
                Scale::SymLog
            } else {
                Scale::Linear
            },
            reference_y: None,
            vlines: Vec::new(),
            marks: Vec::new(),
        })
        .collect();
    panels.push(Panel {
        caption: "Closed-loop spectral radius (dashed: 1)".into(),
        x_desc: x_desc.into(),
        y_desc: "max |λ(A_a − B_a K)|".into(),
        series: trajectories
            .iter()
            .map(|t| curve(t, &|i| t.spectral_radius[i]))
            .collect(),
        markers: false,
        integer_x: false,
        y_max: None,
        scale: Scale::Linear,
        reference_y: Some(1.0),
        vlines: Vec::new(),
        marks: Vec::new(),
    });
    panels.push(Panel {
        caption: "Largest zero modulus (log scale; dashed: |z| = 1)".into(),
        x_desc: x_desc.into(),
        y_desc: "max |z|".into(),
        series: trajectories
            .iter()
            .map(|t| {
                curve(t, &|i| {
                    t.zeros[i].iter().map(|z| z.re.hypot(z.im)).reduce(f64::max)
                })
            })
            .collect(),
        markers: false,
        integer_x: false,
        y_max: None,
        scale: Scale::Log,
        reference_y: Some(1.0),
        vlines: Vec::new(),
        marks: Vec::new(),
    });
    panels
}

fn paths(title: String, parameter: &str, trajectories: &[Trajectory]) -> TrajectoryData {
    TrajectoryData {
        title,
        parameter: parameter.to_string(),
        limit: ZERO_VIEW,
        paths: trajectories
            .iter()
            .map(|t| ZeroPath {
                label: label(t),
                values: t.values.clone(),
                zeros: t.zeros.clone(),
            })
            .collect(),
    }
}

/// The zero trajectories show |z| up to this; zeros beyond are pinned at the edge.
const ZERO_VIEW: f64 = 3.0;

/// The paper's design points that a map of `n_s` draws: those at its n_s inside its range.
fn paper_points_on(r: &SweepResults, n_s: u32) -> Vec<&crate::kinds::sweep::PaperPoint> {
    let inside = |v: &[f64], x: f64| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &y| {
                (lo.min(y), hi.max(y))
            });
        x >= lo - 1e-12 && x <= hi + 1e-12
    };
    r.paper_points
        .iter()
        .filter(|p| p.n_s == n_s && inside(&r.freq, p.freq_hz) && inside(&r.d_cg, p.d_cg_m))
        .collect()
}

/// A margin map's contour level, written "α = 0.4" or "PM = 30°".
fn contour_level(symbol: &str, unit: &str, value: f64) -> Level {
    Level {
        value,
        label: format!("{symbol} = {}{unit}", short(value)),
    }
}

/// The legend of the paper's points on a map.
fn points_label(points: &[&crate::kinds::sweep::PaperPoint], n_s: u32) -> String {
    if points.len() == crate::kinds::sweep::PAPER_POINTS.len() {
        format!("the paper's design points (6 and 8 Hz × d_cg = 0, 0.15 m; n_s = {n_s})")
    } else {
        format!(
            "the paper's design points in this map ({}; n_s = {n_s})",
            points
                .iter()
                .map(|p| format!(
                    "{} Hz, d_cg = {} m",
                    p.freq_hz,
                    crate::report::format::short(p.d_cg_m)
                ))
                .collect::<Vec<_>>()
                .join("; ")
        )
    }
}

/// The sentence about the triangles, from what the maps draw (empty when none is drawn).
fn triangles_sentence(r: &SweepResults) -> String {
    let drawn: Vec<(u32, usize)> = r
        .maps
        .iter()
        .map(|m| (m.n_s, paper_points_on(r, m.n_s).len()))
        .filter(|(_, n)| *n > 0)
        .collect();
    match drawn.as_slice() {
        [] => String::new(),
        [(4, n)] if *n == crate::kinds::sweep::PAPER_POINTS.len() => {
            "The triangles are the paper's four design points.".into()
        }
        _ => format!(
            "The triangles are those of the paper's design points (all at n_s = 4) that lie in a map: {}.",
            drawn
                .iter()
                .map(|(ns, n)| format!("{n} on the n_s = {ns} map"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The settling panel's caption, saying which n_s do not settle (a point the panel cannot
/// draw).
fn settling_caption(n_s: &[u32], settling: &[Option<f64>]) -> String {
    let missing: Vec<String> = n_s
        .iter()
        .zip(settling)
        .filter(|(_, s)| s.is_none())
        .map(|(n, _)| n.to_string())
        .collect();
    if missing.is_empty() {
        "Settling time (±2 %)".into()
    } else if missing.len() == n_s.len() {
        "Settling time (±2 %): no n_s settles within the horizon".into()
    } else {
        format!(
            "Settling time (±2 %); not settled: n_s = {}",
            missing.join(", ")
        )
    }
}

/// One map's line of the answer: where a minimum-phase design exists with the fins at or
/// forward of the cg, and aft of it, over the cells the map has.
fn map_answer(r: &SweepResults, m: &crate::kinds::sweep::ZeroMap) -> String {
    let mut parts = Vec::new();
    if m.forward_cells > 0 {
        parts.push(
            match (m.forward_minimum_phase_freq, m.forward_minimum_phase_max_d_cg) {
                (Some([lo, hi]), Some(d)) => format!(
                    "with the fins at or forward of the cg (d_cg ≥ 0) a minimum-phase design exists at {} of {} grid points, for f from {} to {} Hz and d_cg up to {} m",
                    m.forward_minimum_phase,
                    m.forward_cells,
                    num(lo, 2),
                    num(hi, 2),
                    num(d, 3)
                ),
                _ => "with the fins at or forward of the cg (d_cg ≥ 0) no grid point is minimum phase"
                    .into(),
            },
        );
    }
    // The cells aft of the cg, counted from the map itself.
    let mut aft = 0;
    let mut aft_mp: Vec<(f64, f64)> = Vec::new();
    for (i, row) in m.max_modulus.iter().enumerate() {
        for (j, &z) in row.iter().enumerate() {
            let (Some(&f), Some(&d)) = (r.freq.get(i), r.d_cg.get(j)) else {
                continue;
            };
            if d < 0.0 {
                aft += 1;
                if z < 1.0 {
                    aft_mp.push((f, d));
                }
            }
        }
    }
    if aft > 0 {
        let range = |v: &mut dyn Iterator<Item = f64>| {
            v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
        };
        parts.push(if aft_mp.is_empty() {
            "with the fins aft of the cg (d_cg < 0) no grid point is minimum phase".into()
        } else {
            let (flo, fhi) = range(&mut aft_mp.iter().map(|p| p.0));
            let (dlo, dhi) = range(&mut aft_mp.iter().map(|p| p.1));
            format!(
                "with the fins aft of the cg (d_cg < 0) a minimum-phase design exists at {} of {aft} grid points, for f from {} to {} Hz and d_cg from {} to {} m",
                aft_mp.len(),
                num(flo, 2),
                num(fhi, 2),
                num(dlo, 3),
                num(dhi, 3)
            )
        });
    }
    format!("n_s = {}: {}.", m.n_s, parts.join("; "))
}

/// The atlas's answer in words, from the maps and the line.
fn answer(r: &SweepResults) -> Vec<String> {
    let mut out: Vec<String> = r.maps.iter().map(|m| map_answer(r, m)).collect();
    let at = |f: f64| {
        r.maps
            .iter()
            .find(|m| m.n_s == 4)
            .and_then(|m| {
                m.stabilizability
                    .iter()
                    .min_by(|a, b| (a.freq_hz - f).abs().total_cmp(&(b.freq_hz - f).abs()))
            })
            .and_then(|p| p.unreachable_d_cg_m.map(|d| (p.freq_hz, d)))
    };
    let paper: Vec<String> = r
        .paper_points
        .iter()
        .filter(|p| p.d_cg_m > 0.0)
        .filter_map(|p| {
            p.unreachable_d_cg_m.map(|d| {
                format!(
                    "{} Hz: d_cg = {} m, {} cm from the paper's {} m",
                    p.freq_hz,
                    num(d, 4),
                    num((p.d_cg_m - d).abs() * 100.0, 1),
                    p.d_cg_m
                )
            })
        })
        .collect();
    // The closed-loop spectral radius on each gain curve at its point nearest the line.
    let radii: Vec<String> = r
        .paper_points
        .iter()
        .filter(|p| p.d_cg_m > 0.0)
        .filter_map(|p| {
            let d = p.unreachable_d_cg_m?;
            let t = r
                .trajectories_dcg
                .iter()
                .find(|t| r.trajectory_n_s == p.n_s && (t.fixed - p.freq_hz).abs() < 1e-9)?;
            let i = (0..t.values.len())
                .min_by(|&a, &b| (t.values[a] - d).abs().total_cmp(&(t.values[b] - d).abs()))?;
            let rho = t.spectral_radius.get(i).copied().flatten()?;
            Some(format!(
                "{} at {} Hz, d_cg = {} m",
                num(rho, 3),
                p.freq_hz,
                num(t.values[i], 4)
            ))
        })
        .collect();
    if !paper.is_empty() || at(8.0).is_some() {
        let radius = if radii.is_empty() {
            String::new()
        } else {
            format!(
                ", while the closed-loop spectral radius stays inside the circle (next to the line on the gain curves: {})",
                radii.join("; ")
            )
        };
        out.push(format!(
            "The unstable yaw mode becomes unreachable from β on the dashed line (n_s = 4 at the paper's frequencies: {}). There a zero of G(z) cancels the unstable pole and the LQR gain goes through ±∞{radius}: the paper's fins-forward cases sit next to it, which is why their LQR gains are far larger than with the fins at the cg.",
            paper.join("; ")
        ));
    }
    out
}

/// The template context of the atlas report.
pub fn context(r: &SweepResults) -> SweepContext {
    build(r).0
}

/// Writes the atlas report's figures and page into `dir`; the figures, as listed.
pub fn render(r: &SweepResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
    let (context, figures) = build(r);
    let placed = crate::report::place(figures.iter().map(|(f, _)| f))?;
    for ((_, fig), file) in figures.iter().zip(&placed) {
        draw(fig, file, dir)?;
    }
    write_page(dir, "sweep.html", &context)?;
    Ok(figures.into_iter().map(|(f, _)| f).collect())
}

/// The context and the figures, each with the data it draws.
fn build(r: &SweepResults) -> (SweepContext, Vec<(FigureFile, Figure)>) {
    let mut figures: Vec<(FigureFile, Figure)> = Vec::new();
    let mut add = |file: FigureFile, fig: Figure| {
        figures.push((file.clone(), fig));
        file
    };
    let maps: Vec<FigureFile> = r
        .maps
        .iter()
        .map(|m| {
            add(
                FigureFile::new(
                    &format!("map-ns{}", m.n_s),
                    format!(
                        "n_s = {}: max |z| over {} frequencies × {} fin positions; {} boundary points ({} points without a stabilizing LQR solution).",
                        m.n_s,
                        r.freq.len(),
                        r.d_cg.len(),
                        m.boundary.len(),
                        m.failed
                    ),
                    zero_map::SIZE,
                ),
                Figure::ZeroMap(ZeroMapData {
                    title: format!(
                        "Largest zero modulus of G(z), n_s = {} ({:.0} % nonminimum phase)",
                        m.n_s,
                        100.0 * m.nonminimum_fraction
                    ),
                    freq: r.freq.clone(),
                    d_cg: r.d_cg.clone(),
                    max_modulus: m.max_modulus.clone(),
                    boundary: m.boundary.iter().map(|b| [b.d_cg, b.freq]).collect(),
                    line: m
                        .stabilizability
                        .iter()
                        .filter_map(|p| p.unreachable_d_cg_m.map(|d| [d, p.freq_hz]))
                        .collect(),
                    points: paper_points_on(r, m.n_s)
                        .iter()
                        .map(|p| [p.d_cg_m, p.freq_hz])
                        .collect(),
                    points_label: points_label(&paper_points_on(r, m.n_s), m.n_s),
                }),
            )
        })
        .collect();
    let boundary_rows = r
        .maps
        .iter()
        .map(|m| {
            vec![
                m.n_s.to_string(),
                m.boundary.len().to_string(),
                format!("{:.0} %", 100.0 * m.nonminimum_fraction),
                format!(
                    "{} at z = −1 side, {} at z = +1 side",
                    m.crossings_negative, m.crossings_positive
                ),
                if m.boundary.is_empty() {
                    "— (no boundary)".to_string()
                } else {
                    sci(m.boundary_error, 1)
                },
            ]
        })
        .collect();
    let ns = r.trajectory_n_s;
    let zeros_dcg = paths(
        format!("Zeros of G(z) against the fin position, n_s = {ns}"),
        "fin position d_cg [m] (positive: fins forward of the cg)",
        &r.trajectories_dcg,
    );
    let zeros_freq = paths(
        format!("Zeros of G(z) against the fin frequency, n_s = {ns}"),
        "fin frequency f [Hz]",
        &r.trajectories_freq,
    );
    let trajectory_caption = |d: &TrajectoryData, against: &str| {
        let clipped = match d.beyond() {
            0 => String::new(),
            n => format!(" {n} zeros beyond ±{ZERO_VIEW} are pinned at the edge as triangles."),
        };
        if d.all_real() {
            format!(
                "The zeros of G(z), all real, against {against} (n_s = {ns}): between the dashed lines z = ±1 a zero \
                 is minimum phase. A zero leaving through one edge and returning through the other passes through \
                 infinity; it does not cross the unit circle.{clipped}"
            )
        } else {
            format!(
                "The zeros of G(z) in the z-plane as {against} varies (n_s = {ns}); squares mark the first value, \
                 diamonds the last.{clipped}"
            )
        }
    };
    let trajectories = vec![
        add(
            FigureFile::new(
                "zeros-dcg",
                trajectory_caption(&zeros_dcg, "d_cg"),
                trajectory::SIZE,
            ),
            Figure::Trajectory(zeros_dcg),
        ),
        add(
            FigureFile::new(
                "zeros-freq",
                trajectory_caption(&zeros_freq, "the fin frequency"),
                trajectory::SIZE,
            ),
            Figure::Trajectory(zeros_freq),
        ),
    ];
    let pd = gain_panels(&r.trajectories_dcg, "d_cg [m]");
    let pf = gain_panels(&r.trajectories_freq, "f [Hz]");
    let gains = vec![
        add(
            FigureFile::new(
                "gains-dcg",
                format!(
                    "LQR gain, closed-loop spectral radius and largest zero modulus against d_cg (n_s = {ns})."
                ),
                curves::size(&pd),
            ),
            Figure::Curves(CurvesData {
                title: "Gains against the fin position".into(),
                panels: pd,
            }),
        ),
        add(
            FigureFile::new(
                "gains-freq",
                format!("The same against the fin frequency (n_s = {ns})."),
                curves::size(&pf),
            ),
            Figure::Curves(CurvesData {
                title: "Gains against the fin frequency".into(),
                panels: pf,
            }),
        ),
    ];
    let t = &r.tradeoff;
    let ns_x: Vec<f64> = t.n_s.iter().map(|&n| n as f64).collect();
    let nscurve = |label: &str, v: &[Option<f64>]| {
        let (x, y): (Vec<f64>, Vec<f64>) = ns_x
            .iter()
            .zip(v)
            .filter_map(|(x, y)| y.map(|y| (*x, y)))
            .unzip();
        Series::new(label, x, y)
    };
    let panel = |caption: &str, y_desc: &str, series: Series| Panel {
        caption: caption.into(),
        x_desc: "n_s".into(),
        y_desc: y_desc.into(),
        series: vec![series],
        markers: true,
        integer_x: true,
        y_max: None,
        scale: Scale::Linear,
        reference_y: None,
        vlines: Vec::new(),
        marks: Vec::new(),
    };
    let tradeoff_panels = vec![
        panel(
            &settling_caption(&t.n_s, &t.settling_time),
            "time [s]",
            nscurve("settling time", &t.settling_time),
        ),
        panel(
            "Largest bias angle",
            "max |β| [deg]",
            nscurve("max |β|", &t.max_abs_bias_deg),
        ),
        panel(
            "Steady-state intersample ripple",
            "ψ peak to peak [deg]",
            nscurve("ripple", &t.ripple_deg),
        ),
        panel(
            "Oscillation between switches",
            "max |ψ − sampled line| [deg]",
            nscurve("intersample deviation", &t.intersample_deg),
        ),
    ];
    let tradeoff = add(
        FigureFile::new(
            "tradeoff",
            format!(
                "The n_s trade-off at f = {} Hz, d_cg = {} m: the 15° step, judged on the intersample heading.",
                t.freq, t.d_cg
            ),
            curves::size(&tradeoff_panels),
        ),
        Figure::Curves(CurvesData {
            title: "The n_s trade-off: settling, bias, steady ripple and the oscillation between switches".into(),
            panels: tradeoff_panels,
        }),
    );
    let tradeoff_rows = (0..t.n_s.len())
        .map(|i| {
            vec![
                t.n_s[i].to_string(),
                num(t.period[i], 4),
                opt(t.settling_time[i], 2),
                opt(t.max_abs_bias_deg[i], 3),
                opt(t.ripple_deg[i], 4),
                opt(t.intersample_deg[i], 4),
                opt(t.wrong_way_deg[i], 3),
            ]
        })
        .collect();
    let loops: [(&[crate::kinds::sweep::MarginMap], &str, String); 2] = [
        (
            &r.margin_maps,
            "",
            "the LQR loop L(z) = K_a(zI − A_a)⁻¹B_a".to_string(),
        ),
        (
            &r.feedback_margin_maps,
            "-of",
            r.feedback.as_ref().map_or(String::new(), |f| {
                format!(
                    "the LQR loop with the Kalman filter from {} ({} form) in it, L_LQG(z)",
                    f.measurement.name(),
                    f.form.name()
                )
            }),
        ),
    ];
    let mut margin_maps = Vec::new();
    let mut feedback_maps = Vec::new();
    let mut rows_of = Vec::new();
    for (maps, tag, loop_words) in &loops {
        let mut files = Vec::new();
        for m in maps.iter() {
            let points = paper_points_on(r, m.n_s);
            for (stem, what, label, values, scale, reference, (symbol, unit, levels)) in [
                (
                    "disk",
                    "Disk margin α",
                    "α",
                    &m.disk_margin,
                    [0.0, 1.0],
                    0.5,
                    ("α", "", [0.4, 0.2]),
                ),
                (
                    "phase",
                    "Phase margin",
                    "PM [deg]",
                    &m.phase_margin_deg,
                    [0.0, 60.0],
                    30.0,
                    ("PM", "°", [30.0, 15.0]),
                ),
            ] {
                files.push(add(
                    FigureFile::new(
                        &format!("{stem}-margin{tag}-ns{}", m.n_s),
                        format!(
                            "n_s = {}: {} of {loop_words}, broken at the fin input β, over {} \
                             frequencies × {} fin positions; white at {}, red below, blue above; grey: no stabilizing \
                             LQR design (or no gain crossover{}). Black contours: {} solid, {} dashed{}.",
                            m.n_s,
                            what.to_lowercase(),
                            r.freq.len(),
                            r.d_cg.len(),
                            if stem == "disk" { "α = 0.5 (gain 0.6 to 1.67, phase ±28°)" } else { "30°" },
                            if tag.is_empty() { "" } else { ", or no stabilizing filter" },
                            contour_level(symbol, unit, levels[0]).label,
                            contour_level(symbol, unit, levels[1]).label,
                            if points.is_empty() { "" } else { "; triangles: the paper's design points in the map" }
                        ),
                        margin_map::SIZE,
                    ),
                    Figure::MarginMap(MarginMapData {
                        title: if tag.is_empty() {
                            format!("{what} of the LQR loop at β, n_s = {}", m.n_s)
                        } else {
                            format!("{what} with the filter in the loop, n_s = {}", m.n_s)
                        },
                        freq: r.freq.clone(),
                        d_cg: r.d_cg.clone(),
                        values: values.clone(),
                        label: label.into(),
                        scale,
                        reference,
                        contours: levels
                            .iter()
                            .map(|&v| contour_level(symbol, unit, v))
                            .collect(),
                        points: points.iter().map(|p| [p.d_cg_m, p.freq_hz]).collect(),
                        points_label: if points.is_empty() {
                            String::new()
                        } else {
                            points_label(&points, m.n_s)
                        },
                    }),
                ));
            }
        }
        let rows: Vec<Row> = maps
            .iter()
            .map(|m| {
                vec![
                    m.n_s.to_string(),
                    m.best_disk_margin.map_or("—".into(), |b| {
                        format!(
                            "{} at {} Hz, d_cg = {} m",
                            num(b[0], 3),
                            num(b[1], 2),
                            num(b[2], 3)
                        )
                    }),
                    format!("{:.0} %", 100.0 * m.phase_margin_over_30),
                ]
            })
            .collect();
        if tag.is_empty() {
            margin_maps = files;
        } else {
            feedback_maps = files;
        }
        rows_of.push(rows);
    }
    let feedback_rows = rows_of.pop().unwrap_or_default();
    let margin_rows = rows_of.pop().unwrap_or_default();
    let feedback = r
        .feedback
        .as_ref()
        .filter(|_| !r.feedback_margin_maps.is_empty())
        .map(|f| {
            format!(
                "The same maps with the LQR gain on the estimate of a steady-state Kalman filter from the measured {} ({} \
                 form; heading noise σ_ψ = {}°, gyro noise σ_r = {}°/s, process noise of RMS {} N and {} N·m held over \
                 each sample), the filter designed at every point for its own model: the margins of the loop broken at β \
                 with the filter in it.",
                f.measurement.name(),
                f.form.name(),
                num(f.noise.heading_noise_deg, 2),
                num(f.noise.gyro_noise_degps, 2),
                num(f.noise.sway_force_n, 2),
                num(f.noise.yaw_moment_nm, 2),
            )
        });
    let margin_panels = vec![
        panel(
            "Phase margin (LQR loop at β)",
            "PM [deg]",
            nscurve("phase margin", &t.phase_margin_deg),
        ),
        panel(
            "Disk margin (LQR loop at β)",
            "α",
            nscurve("disk margin", &t.disk_margin),
        ),
        panel(
            "Sampled-data delay margin (LQR loop at β)",
            "delay [s]",
            nscurve("delay margin", &t.delay_margin_s),
        ),
        panel(
            "Sensitivity peak (LQR loop at β)",
            "max |S|",
            nscurve("|S| peak", &t.sensitivity_peak),
        ),
    ];
    let tradeoff_margins = (!t.phase_margin_deg.is_empty()).then(|| {
        add(
            FigureFile::new(
                "tradeoff-margins",
                format!(
                    "Loop margins against n_s at f = {} Hz, d_cg = {} m: the LQR loop L(z) = K_a(zI − A_a)⁻¹B_a, \
                     broken at the fin input β, with the study's weights.",
                    t.freq, t.d_cg
                ),
                curves::size(&margin_panels),
            ),
            Figure::Curves(CurvesData {
                title: "Loop margins against the sampling multiple".into(),
                panels: margin_panels,
            }),
        )
    });
    let tradeoff_margin_rows = (0..t.phase_margin_deg.len())
        .map(|i| {
            vec![
                t.n_s[i].to_string(),
                opt(t.phase_margin_deg[i], 2),
                opt(t.disk_margin[i], 3),
                opt(t.delay_margin_s[i], 4),
                opt(t.sensitivity_peak[i], 3),
            ]
        })
        .collect();
    let context = SweepContext {
        title: r.title.clone(),
        figure_count: figures.len(),
        answer: answer(r),
        triangles: triangles_sentence(r),
        has_line: r.maps.iter().any(|m| {
            m.stabilizability
                .iter()
                .any(|p| p.unreachable_d_cg_m.is_some())
        }),
        clipped: r
            .maps
            .iter()
            .any(|m| m.max_modulus.iter().flatten().any(|z| *z >= zero_map::CLIP)),
        line_rows: r
            .paper_points
            .iter()
            .map(|p| {
                vec![
                    format!("{} Hz, d_cg = {} m, n_s = {}", p.freq_hz, p.d_cg_m, p.n_s),
                    num(p.max_zero_modulus, 4),
                    p.unreachable_d_cg_m
                        .map_or("not in the map's range".into(), |d| {
                            format!("{} m", num(d, 6))
                        }),
                    p.unreachable_d_cg_m.map_or("—".into(), |d| {
                        format!("{} cm", num((p.d_cg_m - d).abs() * 100.0, 2))
                    }),
                ]
            })
            .collect(),
        summary: format!(
            "{} design points (f from {} to {} Hz, d_cg from {} to {} m, n_s ∈ {{{}}}): {} nonminimum phase, {} without a stabilizing LQR solution or with a zero on the unit circle.",
            r.summary.points,
            short(r.freq.first().copied().unwrap_or(0.0)),
            short(r.freq.last().copied().unwrap_or(0.0)),
            short(r.d_cg.first().copied().unwrap_or(0.0)),
            short(r.d_cg.last().copied().unwrap_or(0.0)),
            r.maps
                .iter()
                .map(|m| m.n_s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            r.summary.nonminimum_phase,
            r.summary.failed
        ),
        maps,
        boundary_rows,
        trajectories,
        gains,
        tradeoff,
        tradeoff_rows,
        margin_maps,
        margin_rows,
        feedback_maps,
        feedback_rows,
        feedback,
        tradeoff_margins,
        tradeoff_margin_rows,
    };
    (context, figures)
}

impl crate::report::Render for super::Kind {
    fn render(results: &SweepResults, dir: &Path) -> Result<Vec<FigureFile>, ReportError> {
        render(results, dir)
    }
}
