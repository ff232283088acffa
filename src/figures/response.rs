//! A closed-loop time response like the paper's Figs. 6–13: the heading over the run with the
//! uncontrolled first interval shaded, the steady-state heading zoomed to its intersample
//! ripple, the error, the bias, and the fin force and moment, lateral velocity and yaw rate
//! as the mean of each fin period with its min–max envelope (from every simulated point).

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Kind, Series, legend_strip, line_style, palette, range, tick_formatter,
    write_svg,
};
use crate::trace::{Envelope, Trace};

/// Size of a response figure \[px\]: 960 wide, so that its 19-px text prints at 8 pt across
/// the A4 text width.
pub const SIZE: (u32, u32) = (960, 1280);

/// Font size of the smallest figure text (ticks, legends) \[px\].
pub(crate) const TEXT_PX: u32 = 19;

/// A per fin period envelope as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Band {
    /// Legend label of the mean.
    pub label: String,
    /// Middle of each fin period \[s\].
    pub t: Vec<f64>,
    /// Period means, minima and maxima.
    pub envelope: Envelope,
}

/// What a response figure draws (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ResponseData {
    /// Figure title.
    pub title: String,
    /// Sample period T* \[s\]: the first interval, where β₀ = 0, is shaded.
    pub period: f64,
    /// Intersample heading ψ(t) \[deg\] (decimated to the figure's resolution).
    pub heading: Series,
    /// Heading at the samples ψ\[k\] \[deg\].
    pub heading_samples: Series,
    /// Set point (a constant) or reference y_r\[k\] \[deg\].
    pub target: Series,
    /// Modified output y_a\[k\] at the samples \[deg\] (inverse control).
    pub modified_output: Option<Series>,
    /// The last sample intervals of ψ(t) at full resolution \[deg\].
    pub zoom: Option<Series>,
    /// The fin-period means of ψ over the zoom window \[deg\].
    pub zoom_mean: Option<Series>,
    /// ψ − ψ* or ψ − y_r \[deg\].
    pub error: Option<Series>,
    /// ψ\[k\] − y_a\[k\] at the samples \[deg\] (inverse control).
    pub modified_gap: Option<Series>,
    /// Bias angle β, a staircase \[deg\].
    pub bias: Series,
    /// Net sway force of the fin pair F_y \[N\] per fin period.
    pub force: Band,
    /// Net yaw moment of the fin pair M_z \[N·m\] per fin period.
    pub moment: Band,
    /// Lateral velocity v \[m/s\] per fin period.
    pub sway: Band,
    /// Yaw rate r \[deg/s\] per fin period.
    pub yaw_rate: Band,
}

impl ResponseData {
    /// The figure data of a stored response.
    pub fn new(title: impl Into<String>, r: &Trace) -> Self {
        let target = match (&r.reference_deg, r.setpoint_deg) {
            (Some(yr), _) => Series::new("y_r[k]", r.sample_t.clone(), yr.clone()),
            (None, Some(sp)) => Series::new("ψ*", vec![0.0, r.t_end], vec![sp; 2]),
            (None, None) => Series::new("", Vec::new(), Vec::new()),
        };
        let cycles = r.cycles.clone().unwrap_or_default();
        let band = |label: &str, e: &Envelope| Band {
            label: label.to_string(),
            t: cycles.t.clone(),
            envelope: e.clone(),
        };
        let zoom_mean = r.zoom.as_ref().map(|z| {
            let (t, y): (Vec<f64>, Vec<f64>) = cycles
                .t
                .iter()
                .zip(&cycles.heading_deg.mean)
                .filter(|(t, _)| **t >= z.from)
                .map(|(t, y)| (*t, *y))
                .unzip();
            Series::new("fin-period mean", t, y)
        });
        ResponseData {
            title: title.into(),
            period: r.period,
            heading: Series::from_curve("ψ(t)", &r.heading_deg),
            heading_samples: Series::new("ψ[k]", r.sample_t.clone(), r.sample_heading_deg.clone()),
            target,
            modified_output: r
                .modified_output_deg
                .as_ref()
                .map(|ya| Series::new("y_a[k]", r.sample_t.clone(), ya.clone())),
            zoom: r
                .zoom
                .as_ref()
                .map(|z| Series::from_curve("ψ(t), full resolution", &z.heading_deg)),
            zoom_mean,
            error: r.error_deg.as_ref().map(|e| {
                Series::from_curve(
                    if r.reference_deg.is_some() {
                        "ψ(t) − y_r(t)"
                    } else {
                        "ψ(t) − ψ*"
                    },
                    e,
                )
            }),
            modified_gap: r
                .modified_gap_deg
                .as_ref()
                .map(|e| Series::from_curve("ψ[k] − y_a[k]", e)),
            bias: Series::from_curve("β", &r.bias_deg),
            force: band("F_y (fin pair)", &cycles.force),
            moment: band("M_z (fin pair)", &cycles.moment),
            sway: band("v", &cycles.sway),
            yaw_rate: band("r", &cycles.yaw_rate_degps),
        }
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Height of the legend strip above a panel's plot: two rows \[px\].
const LEGEND_PX: u32 = 2 * 28;

/// The legend strip starts at the plot's left edge \[px\].
const LEGEND_X0: i32 = 16;

fn chart<'a, 'b>(
    area: &'a Area<'b>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    y_desc: &str,
) -> Result<
    ChartContext<
        'a,
        SVGBackend<'b>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    Box<dyn std::error::Error>,
> {
    let (xf, yf) = (
        tick_formatter(x.end - x.start),
        tick_formatter(y.end - y.start),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(30)
        .x_label_area_size(46)
        .y_label_area_size(78)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("time [s]")
        .y_desc(y_desc)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FONT, TEXT_PX))
        .axis_desc_style((FONT, TEXT_PX + 1))
        .draw()?;
    Ok(chart)
}

/// One panel: a legend strip (when there is more than one series) and the chart.
pub(crate) fn panel(
    area: &Area,
    caption: &str,
    x: std::ops::Range<f64>,
    y_desc: &str,
    curves: &[(&Series, RGBColor, Kind)],
) -> Result<(), Box<dyn std::error::Error>> {
    shaded_panel(area, caption, x, y_desc, curves, None, false)
}

fn shaded_panel(
    area: &Area,
    caption: &str,
    x: std::ops::Range<f64>,
    y_desc: &str,
    curves: &[(&Series, RGBColor, Kind)],
    shade: Option<(f64, &str)>,
    samples_on_top: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    // The caption, then the legend, then the plot: the legend reads as the panel's own.
    let body = area.titled(caption, (FONT, TEXT_PX + 2))?;
    let (strip, plot) = body.split_vertically(LEGEND_PX);
    let (x0, x1) = (x.start - 1e-9, x.end + 1e-9);
    // What each curve has in the window: lines clipped to it (a set point given by its ends
    // stays a line), markers inside it, drawn thinned to at most MAX_MARKERS.
    let shown: Vec<(Vec<(f64, f64)>, usize)> = curves
        .iter()
        .map(|(s, _, kind)| match kind {
            Kind::Line | Kind::Dashed | Kind::Fill => (clip(&s.points(), x0, x1), 1),
            _ => {
                let inside: Vec<(f64, f64)> = s
                    .points()
                    .into_iter()
                    .filter(|p| p.0 >= x0 && p.0 <= x1)
                    .collect();
                let every = inside.len().div_ceil(MAX_MARKERS).max(1);
                (inside, every)
            }
        })
        .collect();
    let mut entries: Vec<super::Entry> = curves
        .iter()
        .zip(&shown)
        .filter(|((s, _, _), _)| !s.label.is_empty())
        .map(|((s, c, k), (_, every))| (thinned_label(&s.label, *every), *c, *k))
        .collect();
    if let Some((_, label)) = shade {
        entries.push((label.to_string(), palette::TARGET, Kind::Fill));
    }
    if entries.len() > 1 {
        legend_strip(&strip, &entries, TEXT_PX, LEGEND_X0)?;
    }
    let y = range(shown.iter().flat_map(|(p, _)| p.iter().map(|p| p.1)), &[]);
    let mut chart = chart(&plot, x, y.clone(), y_desc)?;
    if let Some((t, _)) = shade {
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y.start), (t, y.end)],
            ShapeStyle::from(palette::TARGET.mix(0.15)).filled(),
        )))?;
    }
    // Bands, then markers, then lines, then dashed lines: the continuous curves stay on
    // top of the samples, and the set point or reference on top of everything; or the
    // samples over the lines (a sampled error over a rippling one).
    let layer = |k: &Kind| match k {
        Kind::Fill => 0,
        Kind::Markers | Kind::Crosses | Kind::Rings if samples_on_top => 3,
        Kind::Markers | Kind::Crosses | Kind::Rings => 1,
        Kind::Line => 2,
        Kind::Dashed => 4,
    };
    let mut order: Vec<usize> = (0..curves.len()).collect();
    order.sort_by_key(|&i| layer(&curves[i].2));
    for i in order {
        let (_, c, kind) = curves[i];
        let (pts, every) = &shown[i];
        draw_curve(
            &mut chart,
            pts.iter().copied().step_by(*every).collect(),
            c,
            kind,
        )?;
    }
    Ok(())
}

/// Most sample markers a panel draws of one series; denser samples are thinned to every
/// second, third, … one, and drawn small.
pub const MAX_MARKERS: usize = 48;

/// A series' legend label, saying how it was thinned ("ψ[k], every 2nd").
fn thinned_label(label: &str, every: usize) -> String {
    match every {
        1 => label.to_string(),
        2 => format!("{label}, every 2nd"),
        3 => format!("{label}, every 3rd"),
        n => format!("{label}, every {n}th"),
    }
}

/// The polyline `pts` (x ascending) clipped to `x0 ≤ x ≤ x1`, with the crossings of the
/// window's edges interpolated: a line given by its ends alone stays a line in the window.
fn clip(pts: &[(f64, f64)], x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let at = |p: (f64, f64), q: (f64, f64), x: f64| {
        let t = (x - p.0) / (q.0 - p.0);
        (x, p.1 + t * (q.1 - p.1))
    };
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut push = |p: (f64, f64)| {
        if out.last() != Some(&p) {
            out.push(p);
        }
    };
    if let [p] = pts
        && p.0 >= x0
        && p.0 <= x1
    {
        push(*p);
    }
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        if q.0 < x0 || p.0 > x1 {
            continue;
        }
        push(if p.0 < x0 { at(p, q, x0) } else { p });
        push(if q.0 > x1 { at(p, q, x1) } else { q });
    }
    out
}

/// Draws one curve's points as its kind; markers of a dense series (more than half of
/// [`MAX_MARKERS`]) small and thin, so that the lines drawn over them stay readable.
fn draw_curve(
    chart: &mut ChartContext<
        '_,
        SVGBackend<'_>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    pts: Vec<(f64, f64)>,
    c: RGBColor,
    kind: Kind,
) -> Result<(), Box<dyn std::error::Error>> {
    let dense = pts.len() > MAX_MARKERS / 2;
    let (ring, cross, width) = if dense { (3, 3, 1) } else { (6, 5, 2) };
    match kind {
        Kind::Line => {
            chart.draw_series(LineSeries::new(pts, line_style(c)))?;
        }
        Kind::Dashed => {
            chart.draw_series(DashedLineSeries::new(
                pts,
                7,
                5,
                ShapeStyle::from(c).stroke_width(2),
            ))?;
        }
        Kind::Markers => {
            let r = if dense { 3 } else { 4 };
            chart.draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, r, ShapeStyle::from(c).filled())),
            )?;
        }
        Kind::Crosses => {
            chart.draw_series(
                pts.into_iter()
                    .map(|p| Cross::new(p, cross, ShapeStyle::from(c).stroke_width(width))),
            )?;
        }
        Kind::Rings => {
            chart.draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, ring, ShapeStyle::from(c).stroke_width(width))),
            )?;
        }
        Kind::Fill => {
            let mut outline = pts;
            if let (Some(first), Some(last)) = (outline.first().copied(), outline.last().copied()) {
                outline.push((last.0, 0.0));
                outline.push((first.0, 0.0));
            }
            chart.draw_series(std::iter::once(Polygon::new(
                outline,
                ShapeStyle::from(c.mix(0.3)).filled(),
            )))?;
        }
    }
    Ok(())
}

/// A fin-period band: the min–max envelope filled, the period mean as a line.
fn band_panel(
    area: &Area,
    caption: &str,
    x: std::ops::Range<f64>,
    y_desc: &str,
    b: &Band,
    c: RGBColor,
) -> Result<(), Box<dyn std::error::Error>> {
    // The caption, then the legend, then the plot: the legend reads as the panel's own.
    let body = area.titled(caption, (FONT, TEXT_PX + 2))?;
    let (strip, plot) = body.split_vertically(LEGEND_PX);
    legend_strip(
        &strip,
        &[
            (format!("{}: fin-period mean", b.label), c, Kind::Line),
            ("min–max per fin period".to_string(), c, Kind::Fill),
        ],
        TEXT_PX,
        LEGEND_X0,
    )?;
    let e = &b.envelope;
    let y = range(e.min.iter().chain(&e.max).copied(), &[]);
    let mut chart = chart(&plot, x, y, y_desc)?;
    let mut outline: Vec<(f64, f64)> = b.t.iter().copied().zip(e.max.iter().copied()).collect();
    outline.extend(b.t.iter().copied().zip(e.min.iter().copied()).rev());
    if !outline.is_empty() {
        chart.draw_series(std::iter::once(Polygon::new(
            outline,
            ShapeStyle::from(c.mix(0.3)).filled(),
        )))?;
    }
    chart.draw_series(LineSeries::new(
        b.t.iter().copied().zip(e.mean.iter().copied()),
        line_style(c),
    ))?;
    Ok(())
}

/// Draws the eight-panel response figure ([`SIZE`]) to `path`.
pub fn response_figure(data: &ResponseData, path: &Path) -> FigureResult<()> {
    write_svg(path, SIZE, |root| {
        let (title, body) = root.split_vertically(40);
        title.titled(&data.title, (FONT, TEXT_PX + 3))?;
        let t_end = data.heading.x.last().copied().unwrap_or(1.0).max(1e-9);
        let x = 0.0..t_end;
        let p = body.split_evenly((4, 2));
        // The samples hollow under ψ(t), the set point or reference dashed on top of all.
        let mut heading: Vec<(&Series, RGBColor, Kind)> = vec![
            (&data.heading, palette::HEADING, Kind::Line),
            (&data.heading_samples, palette::SAMPLES, Kind::Rings),
        ];
        if let Some(ya) = &data.modified_output {
            heading.push((ya, palette::MODIFIED, Kind::Crosses));
        }
        heading.push((&data.target, palette::SETPOINT, Kind::Dashed));
        shaded_panel(
            &p[0],
            "Heading",
            x.clone(),
            "ψ [deg]",
            &heading,
            Some((data.period, "β₀ = 0")),
            false,
        )?;
        if let Some(z) = &data.zoom {
            let from = z.x.first().copied().unwrap_or(0.0);
            let mut zc: Vec<(&Series, RGBColor, Kind)> = vec![(z, palette::HEADING, Kind::Line)];
            if let Some(m) = &data.zoom_mean {
                zc.push((m, palette::BIAS, Kind::Line));
            }
            zc.push((&data.heading_samples, palette::SAMPLES, Kind::Rings));
            zc.push((&data.target, palette::SETPOINT, Kind::Dashed));
            panel(
                &p[1],
                "Heading, last sample intervals (intersample ripple)",
                from..t_end,
                "ψ [deg]",
                &zc,
            )?;
        }
        if let Some(e) = &data.error {
            let mut ec: Vec<(&Series, RGBColor, Kind)> = vec![(e, palette::HEADING, Kind::Line)];
            if let Some(g) = &data.modified_gap {
                ec.push((g, palette::MODIFIED, Kind::Crosses));
            }
            shaded_panel(
                &p[2],
                "Heading error",
                x.clone(),
                "error [deg]",
                &ec,
                Some((data.period, "β₀ = 0")),
                true,
            )?;
        }
        panel(
            &p[3],
            "Bias angle (held over each T*)",
            x.clone(),
            "β [deg]",
            &[(&data.bias, palette::BIAS, Kind::Line)],
        )?;
        band_panel(
            &p[4],
            "Sway force of the fin pair",
            x.clone(),
            "F_y [N]",
            &data.force,
            palette::FORCE,
        )?;
        band_panel(
            &p[5],
            "Yaw moment of the fin pair",
            x.clone(),
            "M_z [N·m]",
            &data.moment,
            palette::MOMENT,
        )?;
        band_panel(
            &p[6],
            "Lateral velocity",
            x.clone(),
            "v [m/s]",
            &data.sway,
            palette::SWAY,
        )?;
        band_panel(
            &p[7],
            "Yaw rate",
            x,
            "r [deg/s]",
            &data.yaw_rate,
            palette::YAW_RATE,
        )?;
        Ok(())
    })
}
