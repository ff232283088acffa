//! Panels of curves against a parameter (gains, spectral radius, trade-offs).

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Series, legend, line_style, palette, range, tick_formatter, write_svg,
};

/// Width of a curves figure \[px\].
pub const WIDTH: u32 = 1200;
/// Height of the title strip and of each row of two panels \[px\].
pub const TITLE_HEIGHT: u32 = 36;
/// Height of each row of two panels \[px\].
pub const ROW_HEIGHT: u32 = 330;

/// The size of a curves figure with `panels` panels \[px\].
pub fn size(panels: usize) -> (u32, u32) {
    (
        WIDTH,
        TITLE_HEIGHT + ROW_HEIGHT * panels.div_ceil(2).max(1) as u32,
    )
}

/// What a curves figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvesData {
    /// Figure title.
    pub title: String,
    /// The panels, two per row.
    pub panels: Vec<Panel>,
}

/// One panel of a curves figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

/// Draws panels of curves against a parameter, two per row ([`size`]).
pub fn curves_figure(data: &CurvesData, path: &Path) -> FigureResult<()> {
    let (title, panels) = (data.title.as_str(), &data.panels);
    let rows = panels.len().div_ceil(2).max(1);
    write_svg(path, size(panels.len()), |root| {
        let (head, body) = root.split_vertically(TITLE_HEIGHT);
        head.titled(title, (FONT, 20))?;
        let areas = body.split_evenly((rows, 2));
        for (area, p) in areas.iter().zip(panels) {
            let x = range(p.series.iter().flat_map(|s| s.x.iter().copied()), &[]);
            let y = range(p.series.iter().flat_map(|s| s.y.iter().copied()), &[]);
            let (xf, yf) = (
                tick_formatter(x.end - x.start),
                tick_formatter(y.end - y.start),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(&p.caption, (FONT, 17))
                .margin(8)
                .margin_right(22)
                .x_label_area_size(38)
                .y_label_area_size(62)
                .build_cartesian_2d(x, y)?;
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_desc(p.x_desc.as_str())
                .y_desc(p.y_desc.as_str())
                .x_label_formatter(&xf)
                .y_label_formatter(&yf)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()?;
            for (k, s) in p.series.iter().enumerate() {
                let c = palette::SEQUENCE[k % palette::SEQUENCE.len()];
                let pts = s.points();
                chart
                    .draw_series(LineSeries::new(pts.clone(), line_style(c)))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], line_style(c))
                    });
                if p.markers {
                    chart.draw_series(
                        pts.into_iter()
                            .map(|q| Circle::new(q, 4, ShapeStyle::from(c).filled())),
                    )?;
                }
            }
            if p.series.len() > 1 {
                legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
            }
        }
        Ok(())
    })
}
