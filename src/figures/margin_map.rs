//! A map of a loop margin over (d_cg, f): cells coloured on a diverging scale about a
//! reference value (red below: fragile; blue above), grey where the margin does not exist.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, write_svg};

/// Size of a margin map \[px\].
pub const SIZE: (u32, u32) = (super::MAP_WIDTH, 620);

/// What a margin map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginMapData {
    /// Figure title.
    pub title: String,
    /// Frequencies, one row each \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions, one column each \[m\].
    pub d_cg: Vec<f64>,
    /// The margin per (frequency, d_cg); `None` where it does not exist.
    pub values: Vec<Vec<Option<f64>>>,
    /// Colour-bar caption (the margin and its unit).
    pub label: String,
    /// Colour scale: values at or below `scale[0]` are darkest red, at or above `scale[1]`
    /// darkest blue.
    pub scale: [f64; 2],
    /// The value drawn white (a conventional bound).
    pub reference: f64,
}

/// Colour of a value: red below the reference, white at it, blue above, grey if absent.
fn colour(v: Option<f64>, scale: [f64; 2], reference: f64) -> RGBColor {
    let mix = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
        let t = t.clamp(0.0, 1.0);
        RGBColor(
            (a.0 + (b.0 - a.0) * t) as u8,
            (a.1 + (b.1 - a.1) * t) as u8,
            (a.2 + (b.2 - a.2) * t) as u8,
        )
    };
    let white = (247.0, 247.0, 247.0);
    match v {
        Some(v) if v.is_finite() => {
            if v < reference {
                let t = (reference - v) / (reference - scale[0]).max(f64::MIN_POSITIVE);
                mix(white, (178.0, 24.0, 43.0), t)
            } else {
                let t = (v - reference) / (scale[1] - reference).max(f64::MIN_POSITIVE);
                mix(white, (33.0, 102.0, 172.0), t)
            }
        }
        _ => RGBColor(150, 150, 150),
    }
}

/// Draws one map ([`SIZE`]): cells coloured by the margin over (d_cg, f), and a colour bar.
/// Both axes need at least two values.
pub fn margin_map_figure(map: &MarginMapData, path: &Path) -> FigureResult<()> {
    let (fe, de) = (super::cell_edges(&map.freq), super::cell_edges(&map.d_cg));
    write_svg(path, SIZE, |root| {
        let fonts = Fonts::for_width(SIZE.0, 0);
        let (plot, bar) = root.split_horizontally(SIZE.0 - 150);
        let mut chart = super::map_chart(&plot, &map.title, &de, &fe)?;
        let mut cells = Vec::with_capacity(map.freq.len() * map.d_cg.len());
        for (i, row) in map.values.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                cells.push(Rectangle::new(
                    [(de[j], fe[i]), (de[j + 1], fe[i + 1])],
                    colour(v, map.scale, map.reference).filled(),
                ));
            }
        }
        chart.draw_series(cells)?;
        let [lo, hi] = map.scale;
        let span = hi - lo;
        let finite = || {
            map.values
                .iter()
                .flatten()
                .flatten()
                .filter(|v| v.is_finite())
        };
        let yf = super::clamped_ticks(lo, hi, finite().any(|v| *v < lo), finite().any(|v| *v > hi));
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(60)
            .margin_right(50)
            .y_label_area_size(fonts.tick * 4)
            .caption(map.label.as_str(), (FONT, fonts.caption))
            .top_x_label_area_size(fonts.tick)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(7)
            .y_label_formatter(&yf)
            .label_style((FONT, fonts.tick))
            .draw()?;
        cb.draw_series((0..60).map(|k| {
            let (a, b) = (
                lo + span * k as f64 / 60.0,
                lo + span * (k + 1) as f64 / 60.0,
            );
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(Some(0.5 * (a + b)), map.scale, map.reference).filled(),
            )
        }))?;
        Ok(())
    })
}
