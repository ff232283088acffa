//! Pole–zero map in the z-plane with the unit circle.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, legend, palette, write_svg};
use crate::analysis::Cx;

/// Size of a pole–zero map \[px\].
pub const SIZE: (u32, u32) = (560, 560);

/// What a pole–zero map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoleZeroData {
    /// Figure title.
    pub title: String,
    /// Zeros of G(z).
    pub zeros: Vec<Cx>,
    /// Open-loop poles (eigenvalues of A_d).
    pub poles: Vec<Cx>,
    /// Closed-loop poles of the case's controller.
    pub closed_loop_poles: Vec<Cx>,
}

/// A z-plane chart over [−r, r]² with axes, captions and the dashed unit circle drawn.
pub(super) fn zplane<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    r: f64,
) -> Result<
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    Box<dyn std::error::Error>,
> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 16))
        .margin(12)
        .margin_right(22)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-r..r, -r..r)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("Re z")
        .y_desc("Im z")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|i| (i as f64).to_radians())
        .map(|a| (a.cos(), a.sin()))
        .collect();
    chart
        .draw_series(DashedLineSeries::new(
            circle,
            6,
            4,
            ShapeStyle::from(palette::TARGET).stroke_width(1),
        ))?
        .label("unit circle")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], palette::TARGET));
    Ok(chart)
}

/// Draws the map ([`SIZE`]) to `path`.
pub fn pole_zero_figure(data: &PoleZeroData, path: &Path) -> FigureResult<()> {
    let all = data
        .zeros
        .iter()
        .chain(&data.poles)
        .chain(&data.closed_loop_poles);
    let reach = all
        .filter(|z| z.re.is_finite() && z.im.is_finite())
        .fold(1.0f64, |m, z| m.max(z.re.abs()).max(z.im.abs()));
    let r = (reach * 1.15).max(1.25);
    write_svg(path, SIZE, |root| {
        let mut chart = zplane(root, &data.title, r)?;
        let pts = |v: &[Cx]| v.iter().map(|z| (z.re, z.im)).collect::<Vec<_>>();
        let pole = ShapeStyle::from(palette::POLE).stroke_width(2);
        chart
            .draw_series(pts(&data.poles).into_iter().map(|p| Cross::new(p, 6, pole)))?
            .label("open-loop poles")
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, pole));
        let zero = ShapeStyle::from(palette::ZERO).stroke_width(2);
        chart
            .draw_series(
                pts(&data.zeros)
                    .into_iter()
                    .map(|p| Circle::new(p, 6, zero)),
            )?
            .label("zeros of G(z)")
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, zero));
        let cl = ShapeStyle::from(palette::CLOSED_LOOP).filled();
        chart
            .draw_series(
                pts(&data.closed_loop_poles)
                    .into_iter()
                    .map(|p| Circle::new(p, 4, cl)),
            )?
            .label("closed-loop poles")
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, cl));
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
        Ok(())
    })
}
