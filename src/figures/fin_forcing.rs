//! Fin force and moment over one fin period for several bias angles (like the paper's
//! Fig. 5), per fin and for the pair.

use std::path::Path;

use plotters::prelude::*;

use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Fonts, Kind, legend_row_px, legend_rows, legend_strip, line_style, palette,
    range, tick_formatter, write_svg,
};

/// Size of the fin-forcing figure \[px\].
pub const SIZE: (u32, u32) = (960, 780);

/// What the fin-forcing figure draws: one curve per bias angle in each of four panels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FinForcingPlot {
    /// Figure title.
    pub title: String,
    /// Bias angles, one curve each \[deg\].
    pub bias_deg: Vec<f64>,
    /// Phase t/T_f, 0 to 1.
    pub phase: Vec<f64>,
    /// One fin's sway force f_y \[N\], per bias.
    pub fin_force: Vec<Vec<f64>>,
    /// One fin's yaw moment m_y \[N·m\], per bias.
    pub fin_moment: Vec<Vec<f64>>,
    /// The pair's F_y \[N\], per bias.
    pub pair_force: Vec<Vec<f64>>,
    /// The pair's M_z \[N·m\], per bias.
    pub pair_moment: Vec<Vec<f64>>,
}

/// Draws the four-panel figure ([`SIZE`]) to `path`.
pub fn fin_forcing_figure(data: &FinForcingPlot, path: &Path) -> FigureResult<()> {
    let fonts = Fonts::for_width(SIZE.0, 0);
    let entries: Vec<super::Entry> = data
        .bias_deg
        .iter()
        .enumerate()
        .map(|(i, b)| {
            (
                format!("β = {b}°"),
                palette::SEQUENCE[i % palette::SEQUENCE.len()],
                Kind::Line,
            )
        })
        .collect();
    write_svg(path, SIZE, |root| {
        let (title, body) = root.split_vertically(40);
        title.titled(&data.title, (FONT, fonts.title))?;
        let rows = legend_rows(&entries, fonts.tick, SIZE.0, 16);
        let (strip, body) = body.split_vertically(rows * legend_row_px(fonts.tick) + 6);
        legend_strip(&strip, &entries, fonts.tick, 16)?;
        let panels = body.split_evenly((2, 2));
        let sets: [(&str, &str, &Vec<Vec<f64>>); 4] = [
            ("One fin: sway force", "f_y [N]", &data.fin_force),
            ("One fin: yaw moment", "m_y [N·m]", &data.fin_moment),
            ("Fin pair: sway force", "F_y [N]", &data.pair_force),
            ("Fin pair: yaw moment", "M_z [N·m]", &data.pair_moment),
        ];
        for (area, (caption, y_desc, curves)) in panels.iter().zip(sets) {
            let y = range(curves.iter().flatten().copied(), &[0.0]);
            let yf = tick_formatter(y.end - y.start);
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, fonts.caption))
                .margin(8)
                .margin_right(26)
                .x_label_area_size(fonts.tick * 2 + 12)
                .y_label_area_size(fonts.tick * 4)
                .build_cartesian_2d(0.0..1.0, y)?;
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_desc("phase t / T_f")
                .y_desc(y_desc)
                .y_label_formatter(&yf)
                .label_style((FONT, fonts.tick))
                .axis_desc_style((FONT, fonts.desc))
                .draw()?;
            for (i, ys) in curves.iter().enumerate() {
                let c = palette::SEQUENCE[i % palette::SEQUENCE.len()];
                chart.draw_series(LineSeries::new(
                    data.phase.iter().copied().zip(ys.iter().copied()),
                    line_style(c),
                ))?;
            }
        }
        Ok(())
    })
}
