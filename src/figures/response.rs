//! A closed-loop time response like the paper's Figs. 6–13: heading, bias, fin force and
//! moment, lateral velocity and yaw rate, with the intersample motion and the samples.

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use super::{
    FONT, FigureResult, Series, decimate, legend, line_style, palette, range, tick_formatter,
    write_svg,
};
use crate::sim::TimeResponse;

/// What a response figure draws (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseData {
    /// Figure title.
    pub title: String,
    /// Intersample heading ψ(t) \[deg\] (decimated to the figure's resolution).
    pub heading: Series,
    /// Heading at the samples ψ\[k\] \[deg\].
    pub heading_samples: Series,
    /// Set point (a constant) or reference y_r\[k\] \[deg\].
    pub target: Series,
    /// Modified output y_a\[k\] at the samples \[deg\] (inverse control).
    pub modified_output: Option<Series>,
    /// Bias angle β, a staircase \[deg\].
    pub bias: Series,
    /// Net sway force of the fin pair F_y \[N\].
    pub force: Series,
    /// Net yaw moment of the fin pair M_z \[N·m\].
    pub moment: Series,
    /// Lateral velocity v \[m/s\].
    pub sway: Series,
    /// Yaw rate r \[deg/s\].
    pub yaw_rate: Series,
}

/// Horizontal resolution the curves are decimated to (about one bucket per pixel column).
const BUCKETS: usize = 500;

impl ResponseData {
    /// The figure data of a response.
    pub fn from_response(title: impl Into<String>, r: &TimeResponse) -> Self {
        let deg = |v: &[f64]| v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>();
        let curve = |label: &str, y: Vec<f64>| {
            let (x, y) = decimate(&r.t, &y, BUCKETS);
            Series::new(label, x, y)
        };
        let s = &r.samples;
        let t_end = r.t.last().copied().unwrap_or(0.0);
        let target = match (&s.y_r, r.setpoint) {
            (Some(yr), _) => Series::new("reference y_r[k]", s.t.clone(), deg(yr)),
            (None, Some(sp)) => {
                Series::new("set point ψ*", vec![0.0, t_end], vec![sp.to_degrees(); 2])
            }
            (None, None) => Series::new("", Vec::new(), Vec::new()),
        };
        ResponseData {
            title: title.into(),
            heading: curve("ψ(t)", deg(&r.psi)),
            heading_samples: Series::new("ψ[k] at the samples", s.t.clone(), deg(&s.psi)),
            target,
            modified_output: s
                .y_a
                .as_ref()
                .map(|ya| Series::new("y_a[k] = C_a x[k]", s.t.clone(), deg(ya))),
            bias: bias_staircase("β", r),
            force: curve("F_y (fin pair)", r.f_y.clone()),
            moment: curve("M_z (fin pair)", r.m_z.clone()),
            sway: curve("v", r.v.clone()),
            yaw_rate: curve("r", deg(&r.r)),
        }
    }
}

/// β_k held over \[kT*, (k+1)T*): a staircase in degrees ending at the last output time.
pub(crate) fn bias_staircase(label: &str, r: &TimeResponse) -> Series {
    let s = &r.samples;
    let t_end = r.t.last().copied().unwrap_or(0.0);
    let mut x = Vec::with_capacity(2 * s.t.len());
    let mut y = Vec::with_capacity(2 * s.t.len());
    for (k, (&t, &b)) in s.t.iter().zip(&s.beta).enumerate() {
        let next = s.t.get(k + 1).copied().unwrap_or(t_end);
        if next <= t && k + 1 == s.t.len() && k > 0 {
            break;
        }
        x.extend([t, next]);
        y.extend([b.to_degrees(); 2]);
    }
    Series::new(label, x, y)
}

pub(crate) enum Kind {
    Line,
    Dashed,
    Markers,
    Crosses,
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

pub(crate) fn panel(
    area: &Area,
    caption: &str,
    x: std::ops::Range<f64>,
    y_desc: &str,
    curves: &[(&Series, RGBColor, Kind)],
) -> Result<(), Box<dyn std::error::Error>> {
    let y = range(curves.iter().flat_map(|(s, _, _)| s.y.iter().copied()), &[]);
    let (xf, yf) = (
        tick_formatter(x.end - x.start),
        tick_formatter(y.end - y.start),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 17))
        .margin(8)
        .margin_right(22)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("time [s]")
        .y_desc(y_desc)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    for (s, color, kind) in curves {
        let c = *color;
        let anno = match kind {
            Kind::Line => chart.draw_series(LineSeries::new(s.points(), line_style(c)))?,
            Kind::Dashed => chart.draw_series(DashedLineSeries::new(
                s.points(),
                7,
                5,
                ShapeStyle::from(c).stroke_width(2),
            ))?,
            Kind::Markers => chart.draw_series(
                s.points()
                    .into_iter()
                    .map(|p| Circle::new(p, 3, ShapeStyle::from(c).filled())),
            )?,
            Kind::Crosses => chart.draw_series(
                s.points()
                    .into_iter()
                    .map(|p| Cross::new(p, 4, ShapeStyle::from(c).stroke_width(2))),
            )?,
        };
        match kind {
            Kind::Markers => anno
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, ShapeStyle::from(c).filled())),
            Kind::Crosses => anno.label(s.label.as_str()).legend(move |(x, y)| {
                Cross::new((x + 10, y), 4, ShapeStyle::from(c).stroke_width(2))
            }),
            _ => anno
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], line_style(c))),
        };
    }
    if curves.len() > 1 {
        legend(&mut chart, SeriesLabelPosition::LowerRight, 13)?;
    }
    Ok(())
}

/// Draws the six-panel response figure (1200 × 1020 px) to `path`.
pub fn response_figure(data: &ResponseData, path: &Path) -> FigureResult<()> {
    write_svg(path, (1200, 1020), |root| {
        let (title, body) = root.split_vertically(36);
        title.titled(&data.title, (FONT, 20))?;
        let t_end = data.heading.x.last().copied().unwrap_or(1.0).max(1e-9);
        let x = 0.0..t_end;
        let p = body.split_evenly((3, 2));
        let mut heading: Vec<(&Series, RGBColor, Kind)> = vec![
            (&data.heading, palette::HEADING, Kind::Line),
            (&data.target, palette::TARGET, Kind::Dashed),
            (&data.heading_samples, palette::SAMPLES, Kind::Markers),
        ];
        if let Some(ya) = &data.modified_output {
            heading.push((ya, palette::MODIFIED, Kind::Crosses));
        }
        panel(&p[0], "Heading", x.clone(), "ψ [deg]", &heading)?;
        panel(
            &p[1],
            "Bias angle (held over each T*)",
            x.clone(),
            "β [deg]",
            &[(&data.bias, palette::BIAS, Kind::Line)],
        )?;
        panel(
            &p[2],
            "Sway force of the fin pair",
            x.clone(),
            "F_y [N]",
            &[(&data.force, palette::FORCE, Kind::Line)],
        )?;
        panel(
            &p[3],
            "Yaw moment of the fin pair",
            x.clone(),
            "M_z [N·m]",
            &[(&data.moment, palette::MOMENT, Kind::Line)],
        )?;
        panel(
            &p[4],
            "Lateral velocity",
            x.clone(),
            "v [m/s]",
            &[(&data.sway, palette::SWAY, Kind::Line)],
        )?;
        panel(
            &p[5],
            "Yaw rate",
            x,
            "r [deg/s]",
            &[(&data.yaw_rate, palette::YAW_RATE, Kind::Line)],
        )?;
        Ok(())
    })
}
