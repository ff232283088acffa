//! Figures of the design-space atlas: maps of the largest zero modulus with the located
//! minimum-phase boundary, zero trajectories in the z-plane, and curves against a parameter.

use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use super::{
    FONT, FigureResult, Series, legend, line_style, palette, range, tick_formatter, write_svg,
};
use crate::studies::atlas::{Trajectory, ZeroMap};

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
    let white = (247.0, 247.0, 247.0);
    if !m.is_finite() {
        RGBColor(120, 120, 120)
    } else if m < 1.0 {
        mix((33.0, 102.0, 172.0), white, m)
    } else {
        // 1 → white, 3 and beyond → dark red.
        mix(white, (178.0, 24.0, 43.0), (m - 1.0) / 2.0)
    }
}

/// Draws one map (820 × 620 px): cells coloured by max |z| over (d_cg, f), the boundary
/// points, and a colour bar.
pub fn zero_map_figure(map: &ZeroMap, freq: &[f64], d_cg: &[f64], path: &Path) -> FigureResult<()> {
    let edges = |v: &[f64]| -> Vec<f64> {
        let mut e = Vec::with_capacity(v.len() + 1);
        e.push(v[0] - 0.5 * (v[1] - v[0]));
        for w in v.windows(2) {
            e.push(0.5 * (w[0] + w[1]));
        }
        e.push(v[v.len() - 1] + 0.5 * (v[v.len() - 1] - v[v.len() - 2]));
        e
    };
    let (fe, de) = (edges(freq), edges(d_cg));
    write_svg(path, (820, 620), |root| {
        let (plot, bar) = root.split_horizontally(700);
        let x = de[0]..de[de.len() - 1];
        let y = fe[0]..fe[fe.len() - 1];
        let (xf, yf) = (
            tick_formatter(x.end - x.start),
            tick_formatter(y.end - y.start),
        );
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!(
                    "Largest zero modulus of G(z), n_s = {} ({:.0} % nonminimum phase)",
                    map.n_s,
                    100.0 * map.nonminimum_fraction
                ),
                (FONT, 17),
            )
            .margin(10)
            .margin_right(16)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("fin position d_cg [m]")
            .y_desc("fin frequency f [Hz]")
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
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
        chart
            .draw_series(
                map.boundary
                    .iter()
                    .map(|b| Circle::new((b.d_cg, b.freq), 2, BLACK.filled())),
            )?
            .label("|z| = 1, located by bisection")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        // Colour bar for max |z| from 0 to 3.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(50)
            .margin_right(40)
            .y_label_area_size(40)
            .caption("max |z|", (FONT, 13))
            .build_cartesian_2d(0.0..1.0, 0.0..3.0)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(7)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style((FONT, 12))
            .draw()?;
        cb.draw_series((0..60).map(|k| {
            let (a, b) = (k as f64 * 0.05, (k + 1) as f64 * 0.05);
            Rectangle::new([(0.0, a), (1.0, b)], modulus_colour(0.5 * (a + b)).filled())
        }))?;
        Ok(())
    })
}

/// Draws zero trajectories in the z-plane (620 × 620 px), one colour per trajectory, with the
/// unit circle; the view is limited to |Re z|, |Im z| ≤ 3.
pub fn trajectory_figure(
    title: &str,
    trajectories: &[Trajectory],
    path: &Path,
) -> FigureResult<()> {
    write_svg(path, (620, 620), |root| {
        let r = 3.0;
        let mut chart = super::pole_zero::zplane(root, title, r)?;
        for (k, t) in trajectories.iter().enumerate() {
            let c = palette::SEQUENCE[k % palette::SEQUENCE.len()];
            let pts: Vec<(f64, f64)> = t
                .zeros
                .iter()
                .flatten()
                .filter(|z| z.re.abs() <= r && z.im.abs() <= r)
                .map(|z| (z.re, z.im))
                .collect();
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, 2, ShapeStyle::from(c).filled())),
                )?
                .label(format!(
                    "{}, {} from {} to {}",
                    t.label,
                    t.parameter,
                    t.values.first().copied().unwrap_or(0.0),
                    t.values.last().copied().unwrap_or(0.0)
                ))
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, ShapeStyle::from(c).filled()));
            // Mark where each trajectory starts.
            if let Some(first) = t.zeros.first() {
                chart.draw_series(
                    first
                        .iter()
                        .filter(|z| z.re.abs() <= r && z.im.abs() <= r)
                        .map(|z| {
                            Rectangle::new(
                                [(z.re - 0.05, z.im - 0.05), (z.re + 0.05, z.im + 0.05)],
                                ShapeStyle::from(c).stroke_width(2),
                            )
                        }),
                )?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;
        Ok(())
    })
}

/// One panel of a curves figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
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

/// Draws panels of curves against a parameter, two per row (1200 px wide).
pub fn curves_figure(title: &str, panels: &[Panel], path: &Path) -> FigureResult<()> {
    let rows = panels.len().div_ceil(2).max(1);
    write_svg(path, (1200, 36 + 330 * rows as u32), |root| {
        let (head, body) = root.split_vertically(36);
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
