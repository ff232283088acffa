//! Panels of curves against a parameter (gains, spectral radius, trade-offs).

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Fonts, Kind, Series, integer_ticks, legend_row_px, legend_rows,
    legend_strip, line_style, palette, range, tick_formatter, write_svg,
};

/// Width of a curves figure \[px\].
pub(crate) const WIDTH: u32 = 960;
/// Height of the title strip \[px\].
pub(crate) const TITLE_HEIGHT: u32 = 40;
/// Height of each row of two panels \[px\].
pub(crate) const ROW_HEIGHT: u32 = 340;

/// The legend of a curves figure: one entry per series label, in order of first use; drawn
/// once under the title, outside the panels.
fn entries(panels: &[Panel]) -> Vec<super::Entry> {
    let mut labels: Vec<&str> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.series) {
        if !s.label.is_empty() && !labels.contains(&s.label.as_str()) {
            labels.push(&s.label);
        }
    }
    // A single series per panel is named by the panel's caption: no legend.
    if panels.iter().all(|p| p.series.len() <= 1) {
        return Vec::new();
    }
    let mut out: Vec<super::Entry> = labels
        .into_iter()
        .enumerate()
        .map(|(k, l)| {
            (
                l.to_string(),
                palette::SEQUENCE[k % palette::SEQUENCE.len()],
                Kind::Line,
            )
        })
        .collect();
    if panels.iter().any(|p| !p.marks.is_empty()) {
        out.push((MARKS_LEGEND.to_string(), palette::TARGET, Kind::Dashed));
    }
    out
}

fn legend_height(panels: &[Panel]) -> u32 {
    let e = entries(panels);
    if e.is_empty() {
        0
    } else {
        let f = Fonts::for_width(WIDTH, 0).tick;
        legend_rows(&e, f, WIDTH, 16) * legend_row_px(f) + 6
    }
}

/// The size of a curves figure with these panels \[px\].
pub fn size(panels: &[Panel]) -> (u32, u32) {
    (
        WIDTH,
        TITLE_HEIGHT + legend_height(panels) + ROW_HEIGHT * panels.len().div_ceil(2).max(1) as u32,
    )
}

/// What a curves figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CurvesData {
    /// Figure title.
    pub title: String,
    /// The panels, two per row.
    pub panels: Vec<Panel>,
}

/// One panel of a curves figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Panel {
    /// Caption.
    pub caption: String,
    /// x-axis label with unit.
    pub x_desc: String,
    /// y-axis label with unit.
    pub y_desc: String,
    /// Curves (gaps where a value is missing are left out).
    pub series: Vec<Series>,
    /// Draw markers at the points (for few points, e.g. n_s).
    pub markers: bool,
    /// The abscissa is a count (n_s): integer ticks only.
    #[serde(default)]
    pub integer_x: bool,
    /// The largest value the ordinate can take (a probability: 1); the axis stops there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_max: Option<f64>,
    /// How the ordinate is scaled.
    #[serde(default, skip_serializing_if = "Scale::is_linear")]
    pub scale: Scale,
    /// A value marked by a dashed line across the panel (|z| = 1, ρ = 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_y: Option<f64>,
    /// Values marked by a solid vertical line across the panel, each with its label written
    /// beside it (a spec limit, the stability limit ρ = 1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vlines: Vec<Mark>,
    /// One value of a series marked by a dashed vertical line in the series' colour (the
    /// nominal design's value on a distribution); `label` is the series' label.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub marks: Vec<Mark>,
}

/// A labelled abscissa of a panel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Mark {
    /// The line's text, or the label of the series it belongs to.
    pub label: String,
    /// The abscissa.
    pub x: f64,
}

/// The legend entry of the dashed marks ([`Panel::marks`]) of a curves figure.
pub const MARKS_LEGEND: &str = "dashed: nominal design, in its colour";

/// The scale of a panel's ordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Logarithmic (positive values only; others are left out).
    Log,
    /// Symmetric logarithmic: linear within ±1, logarithmic beyond, for values of either sign
    /// that span decades (gains that pass through ±∞).
    SymLog,
}

impl Scale {
    /// Whether the scale is linear.
    pub(crate) fn is_linear(&self) -> bool {
        *self == Scale::Linear
    }

    /// The drawn coordinate of a value (`None`: not drawable on this scale).
    pub fn to_axis(self, v: f64) -> Option<f64> {
        match self {
            Scale::Linear => Some(v),
            Scale::Log => (v > 0.0).then(|| v.log10()),
            Scale::SymLog => Some(v.signum() * v.abs().ln_1p() / std::f64::consts::LN_10),
        }
        .filter(|x| x.is_finite())
    }

    /// The value at a drawn coordinate.
    pub fn from_axis(self, x: f64) -> f64 {
        match self {
            Scale::Linear => x,
            Scale::Log => 10f64.powf(x),
            Scale::SymLog => x.signum() * (10f64.powf(x.abs()) - 1.0),
        }
    }
}

/// Draws panels of curves against a parameter, two per row ([`size`]), with one legend
/// under the title (the series of every panel share their labels and colours). A y axis of
/// non-negative values does not go below zero.
pub fn curves_figure(data: &CurvesData, path: &Path) -> FigureResult<()> {
    let (title, panels) = (data.title.as_str(), &data.panels);
    let rows = panels.len().div_ceil(2).max(1);
    let fonts = Fonts::for_width(WIDTH, 0);
    let legend = entries(panels);
    write_svg(path, size(panels), |root| {
        let (head, body) = root.split_vertically(TITLE_HEIGHT);
        head.titled(title, (FONT, fonts.title))?;
        let (strip, body) = body.split_vertically(legend_height(panels));
        if !legend.is_empty() {
            legend_strip(&strip, &legend, fonts.tick, 16)?;
        }
        let areas = body.split_evenly((rows, 2));
        for (area, p) in areas.iter().zip(panels) {
            let xs = || p.series.iter().flat_map(|s| s.x.iter().copied());
            let x = if p.integer_x {
                let lo = xs().fold(f64::INFINITY, f64::min);
                let hi = xs().fold(f64::NEG_INFINITY, f64::max);
                if lo.is_finite() {
                    (lo - 0.5)..(hi + 0.5)
                } else {
                    0.0..1.0
                }
            } else {
                let lines: Vec<f64> = p.vlines.iter().chain(&p.marks).map(|m| m.x).collect();
                range(xs(), &lines)
            };
            let scale = p.scale;
            let ys = || {
                p.series
                    .iter()
                    .flat_map(|s| s.y.iter().copied())
                    .filter_map(move |v| scale.to_axis(v))
            };
            let reference = p.reference_y.and_then(|r| scale.to_axis(r));
            let mut y = range(ys(), &reference.into_iter().collect::<Vec<_>>());
            if scale.is_linear() && ys().all(|v| v >= 0.0) && y.start < 0.0 {
                y.start = 0.0;
            }
            if let Some(top) = p.y_max
                && y.end > top
            {
                // Values at the top sit on the edge, where their markers still show.
                y.end = top;
                if y.start >= top {
                    y.start = top - 0.05;
                }
            }
            let (xf, linear_yf) = (
                tick_formatter(x.end - x.start),
                tick_formatter(y.end - y.start),
            );
            let yf = move |v: &f64| {
                if scale.is_linear() {
                    linear_yf(v)
                } else {
                    super::significant(scale.from_axis(*v))
                }
            };
            let count = (x.end - x.start).round() as usize;
            let mut chart = ChartBuilder::on(area)
                .caption(&p.caption, (FONT, fonts.caption))
                .margin(8)
                .margin_right(26)
                .x_label_area_size(fonts.tick * 2 + 12)
                .y_label_area_size(fonts.tick * 5)
                .build_cartesian_2d(x, y)?;
            let mut mesh = chart.configure_mesh();
            mesh.max_light_lines(1)
                .x_desc(p.x_desc.as_str())
                .y_desc(p.y_desc.as_str())
                .y_label_formatter(&yf)
                .label_style((FONT, fonts.tick))
                .axis_desc_style((FONT, fonts.desc));
            if p.integer_x {
                mesh.x_labels(count.min(12))
                    .x_label_formatter(&integer_ticks);
            } else {
                // Few enough labels that the widest never touch (a panel is ~430 px wide).
                mesh.x_labels(7).x_label_formatter(&xf);
            }
            mesh.draw()?;
            if let Some(r) = reference {
                let (a, b) = (chart.x_range().start, chart.x_range().end);
                chart.draw_series(DashedLineSeries::new(
                    vec![(a, r), (b, r)],
                    6,
                    4,
                    ShapeStyle::from(palette::TARGET).stroke_width(1),
                ))?;
            }
            let colour = |label: &str| {
                let k = legend.iter().position(|(l, _, _)| l == label).unwrap_or(0);
                palette::SEQUENCE[k % palette::SEQUENCE.len()]
            };
            draw_lines(&mut chart, p, &colour, fonts.tick, false)?;
            for s in &p.series {
                let c = colour(&s.label);
                let pts: Vec<(f64, f64)> = s
                    .points()
                    .into_iter()
                    .filter_map(|(x, y)| scale.to_axis(y).map(|y| (x, y)))
                    .collect();
                chart.draw_series(LineSeries::new(pts.clone(), line_style(c)))?;
                if p.markers {
                    chart.draw_series(
                        pts.into_iter()
                            .map(|q| Circle::new(q, 4, ShapeStyle::from(c).filled())),
                    )?;
                }
            }
            draw_lines(&mut chart, p, &colour, fonts.tick, true)?;
        }
        Ok(())
    })
}

/// Draws a panel's vertical lines, under the curves: each of [`Panel::vlines`] solid black,
/// each of [`Panel::marks`] dashed in its series' colour; or (`labels`), over the curves, the
/// text of each of [`Panel::vlines`] at the top.
fn draw_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    p: &Panel,
    colour: &dyn Fn(&str) -> RGBColor,
    font: u32,
    labels: bool,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let (y0, y1) = (chart.y_range().start, chart.y_range().end);
    for m in p.marks.iter().filter(|_| !labels) {
        chart.draw_series(DashedLineSeries::new(
            vec![(m.x, y0), (m.x, y1)],
            5,
            4,
            ShapeStyle::from(colour(&m.label)).stroke_width(2),
        ))?;
    }
    let (x0, x1) = (chart.x_range().start, chart.x_range().end);
    let size = f64::from(font) / super::SVG_FONT_SCALE;
    for (k, v) in p.vlines.iter().enumerate() {
        if !labels {
            chart.draw_series(LineSeries::new(
                vec![(v.x, y0), (v.x, y1)],
                ShapeStyle::from(BLACK).stroke_width(2),
            ))?;
            continue;
        }
        // The text on a white box beside the line, on the side with more room, below the top
        // edge; a second line's text lower.
        let y = y1 - (y1 - y0) * (0.03 + 0.09 * k as f64);
        let w = (v.label.chars().count() as f64 * 0.56 * size).ceil() as i32 + 6;
        let h = (1.3 * size).ceil() as i32;
        let right = v.x < x0 + 0.6 * (x1 - x0);
        let (box_x, text_x, anchor) = if right {
            (4, 7, HPos::Left)
        } else {
            (-4 - w, -7, HPos::Right)
        };
        let style = TextStyle::from((FONT, font).into_font()).pos(Pos::new(anchor, VPos::Top));
        chart.draw_series(std::iter::once(
            EmptyElement::at((v.x, y))
                + Rectangle::new([(box_x, -2), (box_x + w, h)], WHITE.mix(0.85).filled())
                + Text::new(v.label.clone(), (text_x, 0), style),
        ))?;
    }
    Ok(())
}
