//! Pole–zero map in the z-plane with the unit circle: one axis range shared by the maps of a
//! report, coincident markers drawn once with their multiplicity, and near-coincident ones
//! listed by value under the map.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{FONT, FigureResult, Fonts, Kind, legend_row_px, legend_strip, palette, write_svg};
use crate::analysis::Cx;

/// Size of a pole–zero map \[px\]: the square plot, a legend row and up to three note rows
/// below it.
pub const SIZE: (u32, u32) = (600, 700);

/// Smallest text of a pole–zero map on screen \[px\] (two maps side by side).
const SCREEN_TEXT_PX: u32 = 15;

/// Markers closer than this (in z) are the same point, drawn once with its multiplicity.
pub const SAME: f64 = 1e-3;

/// Markers closer than this fraction of the axis half-width overlap on the map; their values
/// are listed under it.
pub const NEAR: f64 = 0.05;

/// What a pole–zero map draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PoleZeroData {
    /// Figure title.
    pub title: String,
    /// Zeros of G(z).
    pub zeros: Vec<Cx>,
    /// Open-loop poles (eigenvalues of A_d).
    pub poles: Vec<Cx>,
    /// Closed-loop poles of the case's controller.
    pub closed_loop_poles: Vec<Cx>,
    /// Half-width of the square view, the same for every map of a report ([`common_range`]).
    pub range: f64,
}

/// The half-width of one square view holding every finite point of every map, and the unit
/// circle, with a margin.
pub fn common_range<'a>(points: impl IntoIterator<Item = &'a Cx>) -> f64 {
    let reach = points
        .into_iter()
        .filter(|z| z.re.is_finite() && z.im.is_finite())
        .fold(1.0f64, |m, z| m.max(z.re.abs()).max(z.im.abs()));
    ((reach * 1.12) * 10.0).ceil() / 10.0
}

/// One drawn marker: where, and how many points it stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Position.
    pub at: (f64, f64),
    /// Multiplicity.
    pub count: usize,
}

/// The points merged into markers: points within [`SAME`] of a marker join it.
pub fn markers(points: &[Cx]) -> Vec<Marker> {
    let mut out: Vec<Marker> = Vec::new();
    for z in points
        .iter()
        .filter(|z| z.re.is_finite() && z.im.is_finite())
    {
        match out
            .iter_mut()
            .find(|m| (m.at.0 - z.re).hypot(m.at.1 - z.im) < SAME)
        {
            Some(m) => m.count += 1,
            None => out.push(Marker {
                at: (z.re, z.im),
                count: 1,
            }),
        }
    }
    out
}

/// A z-plane chart over [−r, r]² with axes, captions and the dashed unit circle drawn.
pub(super) fn zplane<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    fonts: Fonts,
) -> Result<
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    Box<dyn std::error::Error>,
> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, fonts.caption))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(fonts.tick * 2 + 12)
        .y_label_area_size(fonts.tick * 3 + 10)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .max_light_lines(1)
        .x_desc("Re z")
        .y_desc("Im z")
        .label_style((FONT, fonts.tick))
        .axis_desc_style((FONT, fonts.desc))
        .draw()?;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|i| (i as f64).to_radians())
        .map(|a| (a.cos(), a.sin()))
        .collect();
    chart.draw_series(DashedLineSeries::new(
        circle,
        6,
        4,
        ShapeStyle::from(palette::TARGET).stroke_width(1),
    ))?;
    Ok(chart)
}

/// A number as the note under a map shows it.
fn value(z: (f64, f64)) -> String {
    let clean = |v: f64| if v.abs() < 5e-5 { 0.0 } else { v };
    let (re, im) = (clean(z.0), clean(z.1));
    if im == 0.0 {
        format!("{re:.4}")
    } else {
        format!(
            "{re:.4} {} {:.4}i",
            if im < 0.0 { "−" } else { "+" },
            im.abs()
        )
    }
}

/// Splits a note after its commas into lines of at most `room` characters.
fn wrap(line: &str, room: usize) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for part in line.split_inclusive(", ") {
        match out.last_mut() {
            Some(l) if l.chars().count() + part.chars().count() <= room => l.push_str(part),
            _ => out.push(if out.is_empty() {
                part.to_string()
            } else {
                format!("  {part}")
            }),
        }
    }
    out
}

/// What a marker stands for: 0 open-loop pole, 1 zero, 2 closed-loop pole.
type Kinded = (usize, Marker);

const KIND_NAMES: [&str; 3] = ["open-loop pole", "zero", "closed-loop pole"];

/// The groups of markers that overlap on the map (closer than [`NEAR`] of the view to one
/// another, transitively), each sorted by kind; single markers are left out.
pub fn clusters(data: &PoleZeroData) -> Vec<Vec<(usize, Marker)>> {
    let all: Vec<Kinded> = [&data.poles, &data.zeros, &data.closed_loop_poles]
        .iter()
        .enumerate()
        .flat_map(|(k, v)| markers(v).into_iter().map(move |m| (k, m)))
        .collect();
    let near = NEAR * data.range;
    let mut taken = vec![false; all.len()];
    let mut groups = Vec::new();
    for i in 0..all.len() {
        if taken[i] {
            continue;
        }
        taken[i] = true;
        let mut members = vec![i];
        let mut k = 0;
        while k < members.len() {
            let a = all[members[k]].1.at;
            for (j, (_, m)) in all.iter().enumerate() {
                if !taken[j] && (m.at.0 - a.0).hypot(m.at.1 - a.1) < near {
                    taken[j] = true;
                    members.push(j);
                }
            }
            k += 1;
        }
        if members.len() > 1 {
            let mut g: Vec<Kinded> = members.into_iter().map(|i| all[i]).collect();
            g.sort_by_key(|(k, _)| [1, 0, 2][*k]);
            groups.push(g);
        }
    }
    groups
}

/// The notes under a map: each group of markers that overlap on the map, by value.
pub fn overlap_notes(data: &PoleZeroData) -> Vec<String> {
    clusters(data)
        .into_iter()
        .map(|g| {
            let parts: Vec<String> = g
                .iter()
                .map(|(k, m)| {
                    let times = if m.count > 1 {
                        format!(" (×{})", m.count)
                    } else {
                        String::new()
                    };
                    format!("{} {}{}", KIND_NAMES[*k], value(m.at), times)
                })
                .collect();
            format!("overlapping: {}", parts.join(", "))
        })
        .collect()
}

/// Draws one marker of `kind` at `at`, with "×n" beside it when it stands for n points.
fn draw_marker<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    kind: usize,
    m: &Marker,
    fonts: Fonts,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let pole = ShapeStyle::from(palette::POLE).stroke_width(2);
    let zero = ShapeStyle::from(palette::ZERO).stroke_width(2);
    let cl = ShapeStyle::from(palette::CLOSED_LOOP).filled();
    match kind {
        0 => chart.draw_series(std::iter::once(Cross::new(m.at, 7, pole)))?,
        1 => chart.draw_series(std::iter::once(Circle::new(m.at, 9, zero)))?,
        _ => chart.draw_series(std::iter::once(Circle::new(m.at, 4, cl)))?,
    };
    if m.count > 1 {
        // Above-right of a pole, below-right of a zero, left of a closed-loop pole, so that
        // the labels of a cluster do not share a place.
        let t = fonts.tick as i32;
        let (dx, dy) = match kind {
            0 => (9, -t - 8),
            1 => (9, 8),
            _ => (-2 * t - 4, -t / 2 - 2),
        };
        let font = (FONT, fonts.tick).into_font().color(&BLACK);
        chart.draw_series(std::iter::once(
            EmptyElement::at(m.at) + Text::new(format!("×{}", m.count), (dx, dy), font),
        ))?;
    }
    Ok(())
}

/// Side of the zoomed inset \[px\].
const INSET_PX: u32 = 190;

/// Draws a zoom of the first cluster of overlapping markers in the corner of the plot that
/// holds no marker (none free: no inset; the note under the map lists the cluster anyway).
fn inset<'a>(
    plot: &DrawingArea<SVGBackend<'a>, plotters::coord::Shift>,
    chart: &ChartContext<'_, SVGBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    data: &PoleZeroData,
    cluster: &[(usize, Marker)],
    fonts: Fonts,
) -> Result<(), Box<dyn std::error::Error>> {
    let all: Vec<(i32, i32)> = [&data.poles, &data.zeros, &data.closed_loop_poles]
        .into_iter()
        .flatten()
        .filter(|z| z.re.is_finite() && z.im.is_finite())
        .map(|z| chart.backend_coord(&(z.re, z.im)))
        .collect();
    let area = chart.plotting_area();
    let (xs, ys) = area.get_pixel_range();
    let side = INSET_PX as i32;
    let pad = 8;
    let corners = [
        (xs.start + pad, ys.start + pad),
        (xs.end - side - pad, ys.start + pad),
        (xs.start + pad, ys.end - side - pad),
        (xs.end - side - pad, ys.end - side - pad),
    ];
    let free = corners.into_iter().find(|&(x, y)| {
        all.iter()
            .all(|&(px, py)| px < x - 12 || px > x + side + 12 || py < y - 12 || py > y + side + 12)
    });
    let Some((x0, y0)) = free else {
        return Ok(());
    };
    let (cx, cy, ext) = {
        let (lo_x, hi_x, lo_y, hi_y) = cluster.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), (_, m)| (a.min(m.at.0), b.max(m.at.0), c.min(m.at.1), d.max(m.at.1)),
        );
        (
            0.5 * (lo_x + hi_x),
            0.5 * (lo_y + hi_y),
            (hi_x - lo_x).max(hi_y - lo_y),
        )
    };
    let h = (0.9 * ext).max(0.01 * data.range);
    let sub = plot.clone().shrink((x0, y0), (INSET_PX, INSET_PX));
    sub.fill(&WHITE)?;
    sub.draw(&Rectangle::new(
        [(0, 0), (side - 1, side - 1)],
        ShapeStyle::from(BLACK.mix(0.6)).stroke_width(1),
    ))?;
    let mut zoom = ChartBuilder::on(&sub)
        .margin(6)
        .margin_right(14)
        .caption("zoom", (FONT, fonts.tick))
        .x_label_area_size(fonts.tick + 8)
        .build_cartesian_2d((cx - h)..(cx + h), (cy - h)..(cy + h))?;
    let f = super::tick_formatter(2.0 * h);
    zoom.configure_mesh()
        .disable_mesh()
        .disable_y_axis()
        .x_labels(3)
        .x_label_formatter(&f)
        .label_style((FONT, fonts.tick))
        .draw()?;
    zoom.draw_series(std::iter::once(PathElement::new(
        vec![(cx - h, 0.0), (cx + h, 0.0)],
        ShapeStyle::from(palette::TARGET.mix(0.5)).stroke_width(1),
    )))?;
    for (kind, m) in cluster {
        draw_marker(&mut zoom, *kind, m, fonts)?;
    }
    Ok(())
}

/// Draws the map ([`SIZE`]) to `path`: open-loop poles as crosses, zeros as rings,
/// closed-loop poles as dots (so a cancelled zero is a dot in a ring), "×n" beside a marker
/// that stands for n coincident points, a zoom of overlapping markers in a free corner, and
/// the overlapping markers listed under the map.
pub fn pole_zero_figure(data: &PoleZeroData, path: &Path) -> FigureResult<()> {
    let fonts = Fonts::for_width(SIZE.0, SCREEN_TEXT_PX);
    let r = data.range;
    write_svg(path, SIZE, |root| {
        let (plot, below) = root.split_vertically(SIZE.0 - 24);
        let (legend, notes) = below.split_vertically(legend_row_px(fonts.tick) + 4);
        let mut chart = zplane(&plot, &data.title, -r..r, -r..r, fonts)?;
        for (kind, points) in [&data.poles, &data.zeros, &data.closed_loop_poles]
            .into_iter()
            .enumerate()
        {
            for m in markers(points) {
                draw_marker(&mut chart, kind, &m, fonts)?;
            }
        }
        if let Some(cluster) = clusters(data).first() {
            inset(&plot, &chart, data, cluster, fonts)?;
        }
        legend_strip(
            &legend,
            &[
                ("open-loop poles".to_string(), palette::POLE, Kind::Crosses),
                ("zeros of G(z)".to_string(), palette::ZERO, Kind::Rings),
                (
                    "closed-loop poles".to_string(),
                    palette::CLOSED_LOOP,
                    Kind::Markers,
                ),
            ],
            fonts.tick,
            16,
        )?;
        let note_font = (FONT, fonts.tick).into_font();
        let mut y = 2;
        let mut lines = vec!["dashed: unit circle; ×n: n coincident points".to_string()];
        lines.extend(overlap_notes(data));
        let room = (SIZE.0 as usize - 32) * 20 / (9 * fonts.tick as usize);
        for line in lines {
            for part in wrap(&line, room) {
                notes.draw(&Text::new(part, (16, y), note_font.clone()))?;
                y += legend_row_px(fonts.tick) as i32;
            }
        }
        Ok(())
    })
}
