//! Zero trajectories in the z-plane: the zeros of G(z) as one parameter varies.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FigureResult, legend, palette, write_svg};
use crate::analysis::Cx;

/// Size of a trajectory figure \[px\].
pub const SIZE: (u32, u32) = (620, 620);

/// One trajectory: the zeros at each value of the parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZeroPath {
    /// Legend label.
    pub label: String,
    /// Zeros at each value, in order.
    pub zeros: Vec<Vec<Cx>>,
}

/// What a trajectory figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryData {
    /// Figure title.
    pub title: String,
    /// The trajectories.
    pub paths: Vec<ZeroPath>,
}

/// Draws zero trajectories in the z-plane ([`SIZE`]), one colour per trajectory, with the
/// unit circle; the view is limited to |Re z|, |Im z| ≤ 3.
pub fn trajectory_figure(data: &TrajectoryData, path: &Path) -> FigureResult<()> {
    let (title, trajectories) = (data.title.as_str(), &data.paths);
    write_svg(path, SIZE, |root| {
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
                .label(t.label.as_str())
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
