//! A map of a loop margin over (d_cg, f): cells coloured on a diverging scale about a
//! reference value (red below: fragile; blue above), grey where the margin does not exist;
//! contour lines at chosen levels (marching squares over the grid) and the design points
//! that lie in the map.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, Kind, legend_strip, write_svg};

/// Size of a margin map \[px\].
pub const SIZE: (u32, u32) = (super::MAP_WIDTH, 690);

/// Height of the legend strip under the map \[px\].
const LEGEND_PX: u32 = 70;

/// What a margin map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// Contour levels, drawn as black lines: the first solid, the others dashed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contours: Vec<Level>,
    /// Design points to mark (d_cg \[m\], f \[Hz\]); only those inside the map are drawn.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<[f64; 2]>,
    /// The legend of the marked design points.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub points_label: String,
}

/// A contour level and its legend text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Level {
    /// The margin's value on the line.
    pub value: f64,
    /// Legend text ("α = 0.4").
    pub label: String,
}

/// A contour segment: two points (d_cg \[m\], f \[Hz\]).
pub(crate) type Segment = [(f64, f64); 2];

/// The contour of `values` (one row per `y`, one column per `x`) at `level` by marching
/// squares: in each grid square whose four corners have values, a segment between the
/// crossings of its edges, placed by linear interpolation; a saddle (crossings on all four
/// edges) is split by the mean of the corners. A square with a missing corner has none.
pub fn contour(x: &[f64], y: &[f64], values: &[Vec<Option<f64>>], level: f64) -> Vec<Segment> {
    let mut out = Vec::new();
    let at = |i: usize, j: usize| {
        values
            .get(i)
            .and_then(|r| r.get(j).copied().flatten())
            .filter(|v| v.is_finite())
    };
    for i in 0..y.len().saturating_sub(1) {
        for j in 0..x.len().saturating_sub(1) {
            let (Some(a), Some(b), Some(c), Some(d)) =
                (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j))
            else {
                continue;
            };
            // Corners counter-clockwise from (x_j, y_i); edge k runs from corner k to k + 1.
            let corners = [
                (x[j], y[i], a),
                (x[j + 1], y[i], b),
                (x[j + 1], y[i + 1], c),
                (x[j], y[i + 1], d),
            ];
            let cross = |k: usize| {
                let (p, q) = (corners[k], corners[(k + 1) % 4]);
                ((p.2 >= level) != (q.2 >= level)).then(|| {
                    let t = (level - p.2) / (q.2 - p.2);
                    (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1))
                })
            };
            let hits: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| cross(k).map(|p| (k, p))).collect();
            match hits.as_slice() {
                [(_, p), (_, q)] => out.push([*p, *q]),
                [h0, h1, h2, h3] => {
                    // Corner 0 sits with its neighbours across edges 0 and 3 when the centre
                    // is on its side; otherwise across edges 0 and 1.
                    let centre = 0.25 * (a + b + c + d);
                    if (centre >= level) == (a >= level) {
                        out.push([h0.1, h1.1]);
                        out.push([h2.1, h3.1]);
                    } else {
                        out.push([h0.1, h3.1]);
                        out.push([h1.1, h2.1]);
                    }
                }
                _ => {}
            }
        }
    }
    out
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
        let (main, legend_area) = root.split_vertically(SIZE.1 - LEGEND_PX);
        let (plot, bar) = main.split_horizontally(SIZE.0 - 150);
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
        draw_contours(&mut chart, map)?;
        let inside = |v: &[f64], x: f64| {
            v.first().zip(v.last()).is_some_and(|(a, b)| {
                let (a, b) = (a.min(*b), a.max(*b));
                x >= a - 1e-12 && x <= b + 1e-12
            })
        };
        let points: Vec<(f64, f64)> = map
            .points
            .iter()
            .filter(|p| inside(&map.d_cg, p[0]) && inside(&map.freq, p[1]))
            .map(|p| (p[0], p[1]))
            .collect();
        chart.draw_series(points.iter().map(|&p| {
            EmptyElement::at(p)
                + TriangleMarker::new((0, 0), 9, WHITE.filled())
                + super::triangle_outline()
        }))?;
        legend(&legend_area, map, !points.is_empty(), fonts.tick)?;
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
        // The contour levels across the bar, drawn as on the map.
        for (k, level) in map.contours.iter().enumerate() {
            if level.value > lo && level.value < hi {
                draw_level(&mut cb, vec![(0.0, level.value), (1.0, level.value)], k)?;
            }
        }
        Ok(())
    })
}

type MapChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One contour piece: solid black for the first level, dashed for the others.
fn draw_level(
    chart: &mut MapChart,
    line: Vec<(f64, f64)>,
    k: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let style = ShapeStyle::from(BLACK).stroke_width(2);
    if k == 0 {
        chart.draw_series(LineSeries::new(line, style))?;
    } else {
        chart.draw_series(DashedLineSeries::new(line, 5, 4, style))?;
    }
    Ok(())
}

/// The contour lines of every level of the map.
fn draw_contours(
    chart: &mut MapChart,
    map: &MarginMapData,
) -> Result<(), Box<dyn std::error::Error>> {
    for (k, level) in map.contours.iter().enumerate() {
        for seg in contour(&map.d_cg, &map.freq, &map.values, level.value) {
            draw_level(chart, seg.to_vec(), k)?;
        }
    }
    Ok(())
}

/// The legend under the map: the contour levels, then the design points when any is drawn.
fn legend(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    map: &MarginMapData,
    points: bool,
    font: u32,
) -> Result<(), Box<dyn std::error::Error>> {
    let entries: Vec<super::Entry> = map
        .contours
        .iter()
        .enumerate()
        .map(|(k, level)| {
            (
                level.label.clone(),
                BLACK,
                if k == 0 { Kind::Line } else { Kind::Dashed },
            )
        })
        .collect();
    let (top, bottom) = area.split_vertically(LEGEND_PX / 2);
    if !entries.is_empty() {
        legend_strip(&top, &entries, font, 70)?;
    }
    if points {
        let y = (LEGEND_PX / 4) as i32;
        bottom.draw(
            &(EmptyElement::at((82, y))
                + TriangleMarker::new((0, 0), 9, WHITE.filled())
                + super::triangle_outline()),
        )?;
        let size = f64::from(font) / super::SVG_FONT_SCALE;
        bottom.draw(&Text::new(
            map.points_label.as_str(),
            (100, y - (0.55 * size) as i32),
            (FONT, font).into_font(),
        ))?;
    }
    Ok(())
}
