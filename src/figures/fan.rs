//! A fan of sampled responses: the heading and the bias of many sampled plants, one thin line
//! each, stable samples in the heading colour and unstable ones in red.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, Series, palette, range, tick_formatter, write_svg};

/// Size of a fan figure \[px\].
pub const SIZE: (u32, u32) = (960, 440);

/// What a fan draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FanData {
    /// Figure title.
    pub title: String,
    /// Headings ψ(t) \[deg\], one per sample.
    pub headings: Vec<Series>,
    /// Biases β at the samples \[deg\], one per sample (drawn as staircases).
    pub biases: Vec<Series>,
    /// Whether each sample's loop is stable.
    pub stable: Vec<bool>,
    /// Heading set point \[deg\].
    pub setpoint_deg: f64,
    /// Clip the heading axis to ± this many set points (unstable samples leave it).
    pub clip: f64,
}

/// Draws the fan ([`SIZE`]): headings left, biases right.
pub fn fan_figure(data: &FanData, path: &Path) -> FigureResult<()> {
    let fonts = Fonts::for_width(SIZE.0, 0);
    write_svg(path, SIZE, |root| {
        let (head, body) = root.split_vertically(40);
        head.titled(&data.title, (FONT, fonts.title))?;
        let areas = body.split_evenly((1, 2));
        let lim = data.clip * data.setpoint_deg.abs();
        let clipped = |s: &Series| -> Vec<(f64, f64)> {
            s.x.iter()
                .zip(&s.y)
                .map(|(&x, &y)| (x, y.clamp(-lim, lim)))
                .collect()
        };
        for (panel, area) in areas.iter().enumerate() {
            let series = if panel == 0 {
                &data.headings
            } else {
                &data.biases
            };
            let x = range(series.iter().flat_map(|s| s.x.iter().copied()), &[0.0]);
            let y = if panel == 0 {
                range(
                    series
                        .iter()
                        .flat_map(|s| clipped(s).into_iter().map(|p| p.1)),
                    &[0.0, data.setpoint_deg],
                )
            } else {
                range(
                    series
                        .iter()
                        .flat_map(|s| s.y.iter().map(|v| v.clamp(-lim, lim))),
                    &[0.0],
                )
            };
            let (xf, yf) = (
                tick_formatter(x.end - x.start),
                tick_formatter(y.end - y.start),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(
                    if panel == 0 {
                        "Heading ψ(t), intersample"
                    } else {
                        "Bias β, held over each T*"
                    },
                    (FONT, fonts.caption),
                )
                .margin(8)
                .margin_right(26)
                .x_label_area_size(fonts.tick * 2 + 12)
                .y_label_area_size(fonts.tick * 4)
                .build_cartesian_2d(x, y)?;
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_desc("time [s]")
                .y_desc(if panel == 0 { "ψ [deg]" } else { "β [deg]" })
                .x_label_formatter(&xf)
                .y_label_formatter(&yf)
                .label_style((FONT, fonts.tick))
                .axis_desc_style((FONT, fonts.desc))
                .draw()?;
            for (s, &ok) in series.iter().zip(&data.stable) {
                let c = if ok { palette::HEADING } else { palette::ZERO };
                let style = ShapeStyle::from(c.mix(0.45)).stroke_width(1);
                let pts = if panel == 0 {
                    clipped(s)
                } else {
                    // A staircase: each bias held until the next sample.
                    let mut p = Vec::with_capacity(2 * s.x.len());
                    for (i, (&x, &y)) in s.x.iter().zip(&s.y).enumerate() {
                        let y = y.clamp(-lim, lim);
                        if i > 0 {
                            p.push((x, p.last().map_or(y, |q: &(f64, f64)| q.1)));
                        }
                        p.push((x, y));
                    }
                    p
                };
                chart.draw_series(LineSeries::new(pts, style))?;
            }
            if panel == 0 {
                let (x0, x1) = (chart.x_range().start, chart.x_range().end);
                chart.draw_series(LineSeries::new(
                    vec![(x0, data.setpoint_deg), (x1, data.setpoint_deg)],
                    ShapeStyle::from(palette::TARGET).stroke_width(1),
                ))?;
            }
        }
        Ok(())
    })
}
