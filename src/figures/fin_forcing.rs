//! Fin force and moment over one fin period for several bias angles (like the paper's
//! Fig. 5), per fin and for the pair.

use std::path::Path;

use plotters::prelude::*;

use super::{FONT, FigureResult, legend, line_style, palette, range, tick_formatter, write_svg};
use crate::studies::paper::FinForcingData;

/// Draws the four-panel figure (1200 × 720 px) to `path`.
pub fn fin_forcing_figure(data: &FinForcingData, path: &Path) -> FigureResult<()> {
    write_svg(path, (1200, 720), |root| {
        let (title, body) = root.split_vertically(36);
        title.titled(
            &format!(
                "Fin forcing over one period, f = {} Hz (pair moment at d_cg = {} m)",
                data.freq, data.d_cg
            ),
            (FONT, 20),
        )?;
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
                .caption(caption, (FONT, 17))
                .margin(8)
                .margin_right(22)
                .x_label_area_size(38)
                .y_label_area_size(62)
                .build_cartesian_2d(0.0..1.0, y)?;
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_desc("phase t / T_f")
                .y_desc(y_desc)
                .y_label_formatter(&yf)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()?;
            for (i, (b, ys)) in data.bias_deg.iter().zip(curves.iter()).enumerate() {
                let c = palette::SEQUENCE[i % palette::SEQUENCE.len()];
                chart
                    .draw_series(LineSeries::new(
                        data.phase.iter().copied().zip(ys.iter().copied()),
                        line_style(c),
                    ))?
                    .label(format!("β = {b}°"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], line_style(c))
                    });
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        }
        Ok(())
    })
}
