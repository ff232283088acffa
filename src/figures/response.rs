//! A closed-loop time response like the paper's Figs. 6–13: heading, bias, fin force and
//! moment, lateral velocity and yaw rate, with the intersample motion and the samples.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Series, legend, line_style, palette, range, tick_formatter, write_svg,
};
use crate::trace::Trace;

/// Size of a response figure \[px\].
pub const SIZE: (u32, u32) = (1200, 1020);

/// What a response figure draws (angles in degrees, rates in deg/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

impl ResponseData {
    /// The figure data of a stored response.
    pub fn new(title: impl Into<String>, r: &Trace) -> Self {
        let target = match (&r.reference_deg, r.setpoint_deg) {
            (Some(yr), _) => Series::new("reference y_r[k]", r.sample_t.clone(), yr.clone()),
            (None, Some(sp)) => Series::new("set point ψ*", vec![0.0, r.t_end], vec![sp; 2]),
            (None, None) => Series::new("", Vec::new(), Vec::new()),
        };
        ResponseData {
            title: title.into(),
            heading: Series::from_curve("ψ(t)", &r.heading_deg),
            heading_samples: Series::new(
                "ψ[k] at the samples",
                r.sample_t.clone(),
                r.sample_heading_deg.clone(),
            ),
            target,
            modified_output: r
                .modified_output_deg
                .as_ref()
                .map(|ya| Series::new("y_a[k] = C_a x[k]", r.sample_t.clone(), ya.clone())),
            bias: Series::from_curve("β", &r.bias_deg),
            force: Series::from_curve("F_y (fin pair)", &r.force),
            moment: Series::from_curve("M_z (fin pair)", &r.moment),
            sway: Series::from_curve("v", &r.sway),
            yaw_rate: Series::from_curve("r", &r.yaw_rate_degps),
        }
    }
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

/// Draws the six-panel response figure ([`SIZE`]) to `path`.
pub fn response_figure(data: &ResponseData, path: &Path) -> FigureResult<()> {
    write_svg(path, SIZE, |root| {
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
