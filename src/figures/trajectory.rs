//! Zero trajectories: the zeros of G(z) as one parameter (d_cg or f) varies. Real zeros are
//! drawn as Re z against the parameter, like a root locus read along its parameter, with the
//! unit circle's crossings z = ±1 marked; complex ones in the z-plane, with the first and
//! last values marked. Zeros beyond the view are pinned at its edge and counted.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    FONT, FigureResult, Fonts, Kind, legend_row_px, legend_rows, legend_strip, palette,
    tick_formatter, write_svg,
};
use crate::analysis::Cx;

/// Size of a trajectory figure \[px\].
pub const SIZE: (u32, u32) = (900, 640);

/// A zero is real when its imaginary part is below this.
const REAL: f64 = 1e-9;

/// One trajectory: the zeros at each value of the parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZeroPath {
    /// Legend label.
    pub label: String,
    /// The parameter's values, in order.
    pub values: Vec<f64>,
    /// Zeros at each value, in order.
    pub zeros: Vec<Vec<Cx>>,
}

/// What a trajectory figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrajectoryData {
    /// Figure title.
    pub title: String,
    /// The parameter's axis label with its unit.
    pub parameter: String,
    /// The view: |Re z| (and |Im z|) up to this; zeros beyond are pinned at the edge.
    pub limit: f64,
    /// The trajectories.
    pub paths: Vec<ZeroPath>,
}

impl TrajectoryData {
    /// Whether every zero is real (then Re z is drawn against the parameter).
    pub fn all_real(&self) -> bool {
        self.paths
            .iter()
            .flat_map(|p| p.zeros.iter().flatten())
            .all(|z| z.im.abs() < REAL)
    }

    /// How many (parameter value, zero) points lie beyond the view.
    pub fn beyond(&self) -> usize {
        self.paths
            .iter()
            .flat_map(|p| p.zeros.iter().flatten())
            .filter(|z| !(z.re.abs() <= self.limit && z.im.abs() <= self.limit))
            .count()
    }

    /// The sentence under the figure about the zeros beyond the view, if any.
    pub fn clip_notice(&self) -> Option<String> {
        match self.beyond() {
            0 => None,
            n => Some(format!(
                "{n} zero{} beyond |z| > {} not to scale: pinned at the edge as ▲ / ▼",
                if n == 1 { "" } else { "s" },
                self.limit
            )),
        }
    }
}

/// Draws the trajectories ([`SIZE`]), one colour per trajectory.
pub fn trajectory_figure(data: &TrajectoryData, path: &Path) -> FigureResult<()> {
    let fonts = Fonts::for_width(SIZE.0, 0);
    let mut entries: Vec<super::Entry> = data
        .paths
        .iter()
        .enumerate()
        .map(|(k, p)| {
            (
                p.label.clone(),
                palette::SEQUENCE[k % palette::SEQUENCE.len()],
                Kind::Markers,
            )
        })
        .collect();
    let real = data.all_real();
    entries.push((
        if real {
            "z = ±1 (unit circle)".to_string()
        } else {
            "unit circle; □ first value, ◇ last value".to_string()
        },
        palette::TARGET,
        Kind::Dashed,
    ));
    let rows = legend_rows(&entries, fonts.tick, SIZE.0, 16);
    let notice = data.clip_notice();
    write_svg(path, SIZE, |root| {
        let (title, body) = root.split_vertically(fonts.title + 16);
        title.titled(&data.title, (FONT, fonts.title))?;
        let (strip, body) = body.split_vertically(rows * legend_row_px(fonts.tick) + 4);
        legend_strip(&strip, &entries, fonts.tick, 16)?;
        let note_px = if notice.is_some() {
            legend_row_px(fonts.tick) + 4
        } else {
            0
        };
        let (plot, note) = body.split_vertically(body.dim_in_pixel().1 - note_px);
        if let Some(n) = &notice {
            note.draw(&Text::new(
                n.clone(),
                (16, 2),
                (FONT, fonts.tick).into_font(),
            ))?;
        }
        let r = data.limit;
        if real {
            real_view(&plot, data, fonts, r)
        } else {
            plane_view(&plot, data, fonts, r)
        }
    })
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// Re z against the parameter; ±1 dashed, the unit disk shaded.
fn real_view(
    area: &Area,
    data: &TrajectoryData,
    fonts: Fonts,
    r: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let (lo, hi) = data
        .paths
        .iter()
        .flat_map(|p| p.values.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let pad = 0.02 * (hi - lo);
    let x = (lo - pad)..(hi + pad);
    let ymax = r * 1.06;
    let xf = tick_formatter(x.end - x.start);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(24)
        .x_label_area_size(fonts.tick * 2 + 14)
        .y_label_area_size(fonts.tick * 3 + 10)
        .build_cartesian_2d(x.clone(), -ymax..ymax)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc(data.parameter.as_str())
        .y_desc("real zero z of G(z)")
        .x_label_formatter(&xf)
        .y_label_formatter(&|v| format!("{v:.1}"))
        .label_style((FONT, fonts.tick))
        .axis_desc_style((FONT, fonts.desc))
        .draw()?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x.start, -1.0), (x.end, 1.0)],
        ShapeStyle::from(palette::TARGET.mix(0.08)).filled(),
    )))?;
    for edge in [-1.0, 1.0] {
        chart.draw_series(DashedLineSeries::new(
            vec![(x.start, edge), (x.end, edge)],
            8,
            5,
            ShapeStyle::from(palette::TARGET).stroke_width(2),
        ))?;
    }
    for (k, p) in data.paths.iter().enumerate() {
        let c = palette::SEQUENCE[k % palette::SEQUENCE.len()];
        for (v, zs) in p.values.iter().zip(&p.zeros) {
            for z in zs {
                if z.re.abs() <= r {
                    chart.draw_series(std::iter::once(Circle::new(
                        (*v, z.re),
                        3,
                        ShapeStyle::from(c).filled(),
                    )))?;
                } else if z.re.is_finite() {
                    let y = r.copysign(z.re);
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((*v, y))
                            + pinned(z.re > 0.0, ShapeStyle::from(c).filled()),
                    ))?;
                }
            }
        }
    }
    Ok(())
}

/// A small triangle pointing up (out of the top edge) or down.
fn pinned(up: bool, style: ShapeStyle) -> Polygon<(i32, i32)> {
    let s = if up { -1 } else { 1 };
    Polygon::new(vec![(-4, 0), (4, 0), (0, 7 * s)], style)
}

/// The z-plane, for complex zeros: first values as squares, last as diamonds.
fn plane_view(
    area: &Area,
    data: &TrajectoryData,
    fonts: Fonts,
    r: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let w = area.dim_in_pixel();
    let side = w.0.min(w.1);
    let (sq, _) = area.split_horizontally(side + fonts.tick * 3);
    let mut chart = super::pole_zero::zplane(&sq, "", -r..r, -r..r, fonts)?;
    let clamp = |z: &Cx| (z.re.clamp(-r, r), z.im.clamp(-r, r));
    for (k, p) in data.paths.iter().enumerate() {
        let c = palette::SEQUENCE[k % palette::SEQUENCE.len()];
        for z in p.zeros.iter().flatten().filter(|z| z.re.is_finite()) {
            chart.draw_series(std::iter::once(Circle::new(
                clamp(z),
                2,
                ShapeStyle::from(c).filled(),
            )))?;
        }
        if let Some(first) = p.zeros.first() {
            chart.draw_series(first.iter().map(|z| {
                EmptyElement::at(clamp(z))
                    + Rectangle::new([(-5, -5), (5, 5)], ShapeStyle::from(c).stroke_width(2))
            }))?;
        }
        if let Some(last) = p.zeros.last() {
            chart.draw_series(last.iter().map(|z| {
                EmptyElement::at(clamp(z))
                    + PathElement::new(
                        vec![(0, -7), (7, 0), (0, 7), (-7, 0), (0, -7)],
                        ShapeStyle::from(c).stroke_width(2),
                    )
            }))?;
        }
    }
    Ok(())
}
