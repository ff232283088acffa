//! A map of the largest zero modulus over (d_cg, f) with the located minimum-phase boundary.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, tick_formatter, write_svg};

/// Size of a zero map \[px\].
pub const SIZE: (u32, u32) = (super::MAP_WIDTH, 640);

/// What a zero map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZeroMapData {
    /// Figure title.
    pub title: String,
    /// Frequencies, one row each \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions, one column each \[m\].
    pub d_cg: Vec<f64>,
    /// max |z| per (frequency, d_cg).
    pub max_modulus: Vec<Vec<f64>>,
    /// Boundary points (d_cg \[m\], f \[Hz\]).
    pub boundary: Vec<[f64; 2]>,
    /// The stabilizability line: where the unstable mode is unreachable (d_cg \[m\], f \[Hz\]).
    pub line: Vec<[f64; 2]>,
    /// Design points to mark (d_cg \[m\], f \[Hz\]).
    pub points: Vec<[f64; 2]>,
    /// The legend of the marked design points.
    pub points_label: String,
}

/// Top of the colour scale; larger moduli are drawn in its colour and the bar says "≥".
pub(crate) const CLIP: f64 = 3.0;

/// Colour of a cell by max |z|: blues inside the unit disk, reds outside, white at |z| = 1.
fn modulus_colour(m: f64) -> RGBColor {
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        let t = t.clamp(0.0, 1.0);
        RGBColor(
            (a.0 + (b.0 - a.0) * t) as u8,
            (a.1 + (b.1 - a.1) * t) as u8,
            (a.2 + (b.2 - a.2) * t) as u8,
        )
    };
    if !m.is_finite() {
        RGBColor(120, 120, 120)
    } else if m < 1.0 {
        // 0 → dark blue, just inside the circle → light blue: never white, so a
        // minimum-phase cell is told apart from the red side at a glance.
        mix((33.0, 82.0, 160.0), (150.0, 196.0, 230.0), m)
    } else {
        // 1 → light red, CLIP and beyond → dark red.
        mix(
            (253.0, 212.0, 192.0),
            (165.0, 15.0, 21.0),
            (m - 1.0) / (CLIP - 1.0),
        )
    }
}

/// Draws one map ([`SIZE`]): cells coloured by max |z| over (d_cg, f), the boundary
/// points, and a colour bar.
pub fn zero_map_figure(map: &ZeroMapData, path: &Path) -> FigureResult<()> {
    let (freq, d_cg) = (&map.freq, &map.d_cg);
    let (fe, de) = (super::cell_edges(freq), super::cell_edges(d_cg));
    let fonts = Fonts::for_width(SIZE.0, 0);
    write_svg(path, SIZE, |root| {
        let (main, legend_area) = root.split_vertically(SIZE.1 - 70);
        let (plot, bar) = main.split_horizontally(SIZE.0 - 150);
        let x = de[0]..de[de.len() - 1];
        let y = fe[0]..fe[fe.len() - 1];
        let (xf, yf) = (
            tick_formatter(x.end - x.start),
            tick_formatter(y.end - y.start),
        );
        let mut chart = ChartBuilder::on(&plot)
            .caption(map.title.as_str(), (FONT, fonts.title))
            .margin(10)
            .margin_right(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("fin position d_cg [m] (positive: fins forward of the cg)")
            .y_desc("fin frequency f [Hz]")
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .label_style((FONT, fonts.tick))
            .axis_desc_style((FONT, fonts.desc))
            .draw()?;
        let mut cells = Vec::with_capacity(freq.len() * d_cg.len());
        for (i, row) in map.max_modulus.iter().enumerate() {
            for (j, &m) in row.iter().enumerate() {
                cells.push(Rectangle::new(
                    [(de[j], fe[i]), (de[j + 1], fe[i + 1])],
                    modulus_colour(m).filled(),
                ));
            }
        }
        chart.draw_series(cells)?;
        chart.draw_series(
            map.boundary
                .iter()
                .map(|b| Circle::new((b[0], b[1]), 2, BLACK.filled())),
        )?;
        // The line, split where consecutive frequencies have no crossing.
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let step = if freq.len() > 1 {
            (freq[1] - freq[0]).abs()
        } else {
            1.0
        };
        for p in &map.line {
            match runs.last_mut() {
                Some(run) if run.last().is_some_and(|l| (p[1] - l.1).abs() <= step) => {
                    run.push((p[0], p[1]))
                }
                _ => runs.push(vec![(p[0], p[1])]),
            }
        }
        for run in runs {
            chart.draw_series(DashedLineSeries::new(
                run,
                8,
                5,
                ShapeStyle::from(BLACK).stroke_width(3),
            ))?;
        }
        let mark = |(x, y): (f64, f64)| {
            EmptyElement::at((x, y))
                + TriangleMarker::new((0, 0), 9, ShapeStyle::from(WHITE).filled())
                + super::triangle_outline()
        };
        chart.draw_series(map.points.iter().map(|p| mark((p[0], p[1]))))?;
        // Legend below the map, outside the data, swatches as drawn.
        let font = (FONT, fonts.tick).into_font();
        let y0 = 20;
        legend_area.draw(&Circle::new((80, y0), 3, BLACK.filled()))?;
        legend_area.draw(&Text::new(
            "|z| = 1 (bisection)",
            (92, y0 - 9),
            font.clone(),
        ))?;
        if !map.line.is_empty() {
            let dash: Vec<(i32, i32)> = vec![(270, y0), (282, y0)];
            legend_area.draw(&PathElement::new(
                dash,
                ShapeStyle::from(BLACK).stroke_width(3),
            ))?;
            legend_area.draw(&PathElement::new(
                vec![(288, y0), (300, y0)],
                ShapeStyle::from(BLACK).stroke_width(3),
            ))?;
            legend_area.draw(&Text::new(
                "unstable mode unreachable from β",
                (308, y0 - 9),
                font.clone(),
            ))?;
        }
        if !map.points.is_empty() {
            legend_area.draw(
                &(EmptyElement::at((80, y0 + 26))
                    + TriangleMarker::new((0, 0), 9, ShapeStyle::from(WHITE).filled())
                    + super::triangle_outline()),
            )?;
            legend_area.draw(&Text::new(map.points_label.as_str(), (92, y0 + 17), font))?;
        }
        // Colour bar for max |z| from 0 to CLIP, labelled as clipped.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(64)
            .margin_bottom(58)
            .margin_right(44)
            .y_label_area_size(fonts.tick * 3 + 12)
            .caption("max |z|", (FONT, fonts.caption))
            .top_x_label_area_size(fonts.tick)
            .build_cartesian_2d(0.0..1.0, 0.0..CLIP)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(7)
            .y_label_formatter(&|v| {
                if *v >= CLIP - 1e-9 {
                    format!("≥ {v:.0}")
                } else {
                    format!("{v:.1}")
                }
            })
            .label_style((FONT, fonts.tick))
            .draw()?;
        let n = 120;
        cb.draw_series((0..n).map(|k| {
            let (a, b) = (k as f64 * CLIP / n as f64, (k + 1) as f64 * CLIP / n as f64);
            Rectangle::new([(0.0, a), (1.0, b)], modulus_colour(0.5 * (a + b)).filled())
        }))?;
        cb.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 1.0), (1.0, 1.0)],
            ShapeStyle::from(BLACK).stroke_width(2),
        )))?;
        Ok(())
    })
}
