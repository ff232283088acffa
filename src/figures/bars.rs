//! Horizontal bars of signed values per label, one panel per group (sensitivity rankings).

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, palette, write_svg};

/// Width of a bars figure \[px\].
pub(crate) const WIDTH: u32 = 960;

/// The size of a bars figure with `panels` panels of at most `bars` bars each \[px\].
pub fn size(panels: usize, bars: usize) -> (u32, u32) {
    let row = 90 + 30 * bars.max(1) as u32;
    (WIDTH, 40 + row * panels.div_ceil(2).max(1) as u32)
}

/// One panel: labelled values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BarPanel {
    /// Caption.
    pub caption: String,
    /// Labels, top to bottom.
    pub labels: Vec<String>,
    /// Values, in \[−1, 1\].
    pub values: Vec<f64>,
}

/// What a bars figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BarsData {
    /// Figure title.
    pub title: String,
    /// x-axis label.
    pub x_desc: String,
    /// The panels, two per row.
    pub panels: Vec<BarPanel>,
}

/// Draws the panels of bars ([`size`]) on a fixed axis from −1 to 1.
pub fn bars_figure(data: &BarsData, path: &Path) -> FigureResult<()> {
    let bars = data
        .panels
        .iter()
        .map(|p| p.labels.len())
        .max()
        .unwrap_or(1);
    let rows = data.panels.len().div_ceil(2).max(1);
    let fonts = Fonts::for_width(WIDTH, 0);
    write_svg(path, size(data.panels.len(), bars), |root| {
        let (head, body) = root.split_vertically(40);
        head.titled(&data.title, (FONT, fonts.title))?;
        for (area, p) in body.split_evenly((rows, 2)).iter().zip(&data.panels) {
            let n = p.labels.len().max(1);
            let labels = p.labels.clone();
            let fmt = move |y: &f64| {
                let i = (n as f64 - 0.5 - *y).round();
                if i >= 0.0 && (i as usize) < labels.len() && (y.fract().abs() - 0.5).abs() < 1e-9 {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            };
            let mut chart = ChartBuilder::on(area)
                .caption(&p.caption, (FONT, fonts.caption))
                .margin(8)
                .margin_right(26)
                .x_label_area_size(fonts.tick * 2 + 10)
                .y_label_area_size(fonts.tick * 5)
                .build_cartesian_2d(-1.0..1.0, 0.0..n as f64)?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(2 * n + 1)
                .y_label_formatter(&fmt)
                .x_desc(data.x_desc.as_str())
                .x_label_formatter(&|v| format!("{v:.1}"))
                .label_style((FONT, fonts.tick))
                .axis_desc_style((FONT, fonts.desc))
                .draw()?;
            chart.draw_series(p.values.iter().enumerate().map(|(i, &v)| {
                let y = (n - 1 - i) as f64;
                let c = if v < 0.0 {
                    palette::ZERO
                } else {
                    palette::HEADING
                };
                Rectangle::new(
                    [(0.0, y + 0.15), (v.clamp(-1.0, 1.0), y + 0.85)],
                    c.filled(),
                )
            }))?;
        }
        Ok(())
    })
}
