//! A map of a probability over (d_cg, f), grey where the value does not exist. Red is the bad
//! end everywhere in the reports (nonminimum phase, unstable): a probability of something good
//! (P(stable)) runs from red at 0 to blue at 1, one of something bad (P(nonminimum phase))
//! from blue at 0 to red at 1, as the zero maps colour a zero outside the unit disk.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, write_svg};

/// Size of a probability map \[px\].
pub const SIZE: (u32, u32) = (super::MAP_WIDTH, 620);

/// What a probability map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ProbabilityMapData {
    /// Figure title.
    pub title: String,
    /// Colour-bar caption.
    pub bar: String,
    /// Frequencies, one row each \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions, one column each \[m\].
    pub d_cg: Vec<f64>,
    /// The probability per (frequency, d_cg); `None` where it does not exist.
    pub probability: Vec<Vec<Option<f64>>>,
    /// Whether the probability is of something bad (red at 1) rather than good (red at 0).
    #[serde(default)]
    pub high_is_bad: bool,
}

fn colour(p: Option<f64>, high_is_bad: bool) -> RGBColor {
    let Some(p) = p.filter(|p| p.is_finite()) else {
        return RGBColor(150, 150, 150);
    };
    let p = if high_is_bad { 1.0 - p } else { p };
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        let t = t.clamp(0.0, 1.0);
        RGBColor(
            (a.0 + (b.0 - a.0) * t) as u8,
            (a.1 + (b.1 - a.1) * t) as u8,
            (a.2 + (b.2 - a.2) * t) as u8,
        )
    };
    let (red, white, blue) = (
        (178.0, 24.0, 43.0),
        (247.0, 247.0, 247.0),
        (33.0, 102.0, 172.0),
    );
    if p < 0.5 {
        mix(red, white, 2.0 * p)
    } else {
        mix(white, blue, 2.0 * p - 1.0)
    }
}

/// Draws one map ([`SIZE`]) with its colour bar.
pub fn probability_map_figure(map: &ProbabilityMapData, path: &Path) -> FigureResult<()> {
    let (fe, de) = (super::cell_edges(&map.freq), super::cell_edges(&map.d_cg));
    write_svg(path, SIZE, |root| {
        let fonts = Fonts::for_width(SIZE.0, 0);
        let (plot, bar) = root.split_horizontally(SIZE.0 - 140);
        let mut chart = super::map_chart(&plot, &map.title, &de, &fe)?;
        let mut cells = Vec::new();
        for (i, row) in map.probability.iter().enumerate() {
            for (j, &p) in row.iter().enumerate() {
                cells.push(Rectangle::new(
                    [(de[j], fe[i]), (de[j + 1], fe[i + 1])],
                    colour(p, map.high_is_bad).filled(),
                ));
            }
        }
        chart.draw_series(cells)?;
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(60)
            .margin_right(50)
            .y_label_area_size(fonts.tick * 3 + 12)
            .caption(map.bar.as_str(), (FONT, fonts.caption))
            .top_x_label_area_size(fonts.tick)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style((FONT, fonts.tick))
            .draw()?;
        cb.draw_series((0..50).map(|k| {
            let (a, b) = (k as f64 * 0.02, (k + 1) as f64 * 0.02);
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(Some(0.5 * (a + b)), map.high_is_bad).filled(),
            )
        }))?;
        Ok(())
    })
}
