//! A map of the largest zero modulus over (d_cg, f) with the located minimum-phase boundary.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, legend, tick_formatter, write_svg};

/// Size of a zero map \[px\].
pub const SIZE: (u32, u32) = (820, 620);

/// What a zero map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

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

/// Draws one map ([`SIZE`]): cells coloured by max |z| over (d_cg, f), the boundary
/// points, and a colour bar.
pub fn zero_map_figure(map: &ZeroMapData, path: &Path) -> FigureResult<()> {
    let (freq, d_cg) = (&map.freq, &map.d_cg);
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
    let _ = (freq.len(), d_cg.len());
    write_svg(path, SIZE, |root| {
        let (plot, bar) = root.split_horizontally(700);
        let x = de[0]..de[de.len() - 1];
        let y = fe[0]..fe[fe.len() - 1];
        let (xf, yf) = (
            tick_formatter(x.end - x.start),
            tick_formatter(y.end - y.start),
        );
        let mut chart = ChartBuilder::on(&plot)
            .caption(map.title.as_str(), (FONT, 17))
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
                    .map(|b| Circle::new((b[0], b[1]), 2, BLACK.filled())),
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
