//! Nyquist figure of a sampled loop near −1: L(e^{jωT*}) for 0 < ω ≤ π/T* (and its mirror
//! image for negative ω), the unit circle, the critical point −1, and the disk the symmetric
//! disk margin α keeps L out of.
//!
//! With skew 0 the loop tolerates every multiplicative change f = (1 + δ/2)/(1 − δ/2),
//! |δ| < α; fL reaches −1 exactly when L = −1/f, so L stays out of
//! {L : 2|1 + L| / |1 − L| < α}: for α < 2 the disk through −g_lo and −g_hi on the real axis,
//! g_lo = (1 − α/2)/(1 + α/2), g_hi = 1/g_lo (the disk margin's gain range). Its boundary
//! touches the curve where |S − ½| peaks.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    Entry, FONT, FigureResult, Fonts, Kind, legend_row_px, legend_rows, legend_strip, line_style,
    palette, write_svg,
};
use crate::margins::{FrequencyResponse, Margins};

/// Size of a Nyquist figure \[px\].
pub const SIZE: (u32, u32) = (960, 460);

/// Half-width of the overview window around −1 when every mark fits in it (units of L).
pub const REACH: f64 = 2.0;

/// What a Nyquist figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct NyquistData {
    /// Figure title.
    pub title: String,
    /// Re L(e^{jωT*}) over the grid, ω ascending.
    pub re: Vec<f64>,
    /// Im L(e^{jωT*}).
    pub im: Vec<f64>,
    /// The symmetric disk margin α.
    pub disk_margin: f64,
    /// L at the gain crossover of the phase margin (on the unit circle).
    pub gain_crossover: Option<[f64; 2]>,
    /// −1/g at each gain margin g that exists (on the negative real axis).
    pub phase_crossovers: Vec<[f64; 2]>,
}

impl NyquistData {
    /// The figure data of a loop's response and margins.
    pub fn new(title: impl Into<String>, response: &FrequencyResponse, margins: &Margins) -> Self {
        let gain_crossover = margins.gain_crossover_rad_s.and_then(|w| {
            let i = response
                .omega_rad_s
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - w).abs().total_cmp(&(b.1 - w).abs()))?
                .0;
            Some([response.re[i], response.im[i]])
        });
        NyquistData {
            title: title.into(),
            re: response.re.clone(),
            im: response.im.clone(),
            disk_margin: margins.disk_margin,
            gain_crossover,
            phase_crossovers: [margins.gain_margin_lower, margins.gain_margin_upper]
                .into_iter()
                .flatten()
                .map(|g| [-1.0 / g, 0.0])
                .collect(),
        }
    }

    /// The excluded disk (centre on the real axis, radius) for 0 < α < 2.
    pub fn disk(&self) -> Option<(f64, f64)> {
        let a = self.disk_margin;
        (a > 0.0 && a < 2.0).then(|| {
            let lo = (1.0 - a / 2.0) / (1.0 + a / 2.0);
            let hi = 1.0 / lo;
            (-(lo + hi) / 2.0, (hi - lo) / 2.0)
        })
    }
}

/// The parts of a polyline inside the box x.0 ≤ x ≤ x.1, y.0 ≤ y ≤ y.1 (data units), each
/// segment cut at the box (Liang–Barsky): the runs the figure draws.
pub fn clip(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut inside = true;
        for (p, q) in [
            (-dx, x0 - x.0),
            (dx, x.1 - x0),
            (-dy, y0 - y.0),
            (dy, y.1 - y0),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    inside = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !inside || t0 > t1 || !(dx.is_finite() && dy.is_finite()) {
            if current.len() > 1 {
                runs.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let a = (x0 + t0 * dx, y0 + t0 * dy);
        let b = (x0 + t1 * dx, y0 + t1 * dy);
        if current.last() != Some(&a) {
            if current.len() > 1 {
                runs.push(std::mem::take(&mut current));
            }
            current = vec![a];
        }
        current.push(b);
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        runs.push(current);
    }
    runs
}

/// The closest approach of the curve to −1, min |1 + L| (the reciprocal of the |S| peak on the
/// drawn grid).
fn closest_approach(data: &NyquistData) -> f64 {
    data.re
        .iter()
        .zip(&data.im)
        .map(|(x, y)| (x + 1.0).hypot(*y))
        .filter(|d| d.is_finite())
        .fold(f64::INFINITY, f64::min)
}

/// Half-widths of the two windows about −1: the overview, wide enough for the marks (capped),
/// and the zoom, a few times the curve's closest approach and the disk's reach (so that the
/// marks that crowd −1 in the overview are told apart).
pub fn windows(data: &NyquistData) -> (f64, f64) {
    let disk = data.disk();
    let overview = data
        .phase_crossovers
        .iter()
        .map(|p| (p[0] + 1.0).abs())
        .chain(disk.map(|(c, r)| (c + 1.0).abs() + r))
        .fold(REACH, |m, d| m.max(1.15 * d))
        .min(4.0 * REACH);
    let near = closest_approach(data);
    let zoom = disk
        .map(|(c, r)| (c + 1.0).abs() + r)
        .into_iter()
        .chain(near.is_finite().then_some(near))
        .fold(0.0f64, f64::max);
    let zoom = (2.5 * zoom).clamp(1e-9, overview);
    (overview, zoom)
}

/// Arrowheads along the positive-frequency curve, pointing the way ω grows: at the points
/// where the curve has run a quarter, a half and three quarters of its length inside the
/// window; each a chevron of `size` (data units, equal aspect): its three points, the tip (on
/// the curve) in the middle.
pub fn arrows(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    size: f64,
) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: &(f64, f64)| p.0 > x.0 && p.0 < x.1 && p.1 > y.0 && p.1 < y.1;
    let mut length = vec![0.0];
    for w in points.windows(2) {
        let step = if inside(&w[0]) && inside(&w[1]) {
            (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)
        } else {
            0.0
        };
        length.push(length.last().unwrap() + if step.is_finite() { step } else { 0.0 });
    }
    let total = *length.last().unwrap_or(&0.0);
    if total <= 4.0 * size {
        return Vec::new();
    }
    [0.25, 0.5, 0.75]
        .iter()
        .filter_map(|f| {
            let i = length.iter().position(|l| *l >= f * total)?.max(1);
            let (a, b) = (points[i - 1], points[i]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let n = dx.hypot(dy);
            if n.is_nan() || n <= 0.0 {
                return None;
            }
            let (ux, uy) = (dx / n, dy / n);
            let back = |s: f64| {
                (
                    b.0 - size * ux + s * 0.6 * size * -uy,
                    b.1 - size * uy + s * 0.6 * size * ux,
                )
            };
            Some(vec![back(1.0), b, back(-1.0)])
        })
        .collect()
}

/// Draws the overview and the zoom on −1 ([`SIZE`]) to `path`, each with equal scales on
/// both axes.
pub fn nyquist_figure(data: &NyquistData, path: &Path) -> FigureResult<()> {
    let disk = data.disk();
    let (overview, zoom) = windows(data);
    let positive: Vec<(f64, f64)> = data
        .re
        .iter()
        .copied()
        .zip(data.im.iter().copied())
        .collect();
    let negative: Vec<(f64, f64)> = positive.iter().map(|&(x, y)| (x, -y)).collect();
    let fonts = Fonts::for_width(SIZE.0, 14);
    let mut entries: Vec<Entry> = Vec::new();
    if disk.is_some() {
        entries.push((
            format!("disk of the disk margin α = {:.3}", data.disk_margin),
            palette::ZERO,
            Kind::Fill,
        ));
    }
    entries.push((
        "L(e^{jωT*}), 0 < ω ≤ π/T* (arrows: ω rising)".to_string(),
        palette::HEADING,
        Kind::Line,
    ));
    entries.push(("ω < 0".to_string(), palette::HEADING, Kind::Dashed));
    entries.push(("unit circle".to_string(), palette::TARGET, Kind::Dashed));
    entries.push(("−1".to_string(), palette::ZERO, Kind::Crosses));
    if data.gain_crossover.is_some() {
        entries.push((
            "gain crossover |L| = 1".to_string(),
            palette::CLOSED_LOOP,
            Kind::Markers,
        ));
    }
    if !data.phase_crossovers.is_empty() {
        entries.push((
            "phase crossovers: −1/(gain margin)".to_string(),
            palette::BIAS,
            Kind::Markers,
        ));
    }
    let strip = legend_rows(&entries, fonts.tick, SIZE.0, 16) * legend_row_px(fonts.tick) + 6;
    let title_h = fonts.title as i32 + 14;
    write_svg(path, SIZE, |root| {
        let (plot, below) = root.split_vertically(SIZE.1 - strip);
        legend_strip(&below, &entries, fonts.tick, 16)?;
        let (head, plot) = plot.split_vertically(title_h);
        head.draw(&Text::new(
            data.title.as_str(),
            (12, 6),
            (FONT, fonts.title).into_font(),
        ))?;
        let (left, right) = plot.split_horizontally(SIZE.0 / 2);
        let panels = [
            (left, overview, "near −1".to_string()),
            (
                right,
                zoom,
                format!("zoom on −1 (±{})", super::significant(zoom)),
            ),
        ];
        for (area, reach, caption) in panels {
            let (w, h) = area.dim_in_pixel();
            let (margin, right_margin) = (8u32, 16u32);
            let (x_label, y_label) = (fonts.tick * 2 + 12, fonts.tick * 3 + 10);
            let caption_h = fonts.caption + 10;
            let pw = w.saturating_sub(margin + right_margin + y_label).max(1) as f64;
            let ph = h.saturating_sub(2 * margin + x_label + caption_h).max(1) as f64;
            let (xr, yr) = (
                (-1.0 - reach, -1.0 + reach),
                (-reach * ph / pw, reach * ph / pw),
            );
            let mut chart = ChartBuilder::on(&area)
                .caption(caption.as_str(), (FONT, fonts.caption))
                .margin(margin)
                .margin_right(right_margin)
                .x_label_area_size(x_label)
                .y_label_area_size(y_label)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            let (xf, yf) = (
                super::tick_formatter(xr.1 - xr.0),
                super::tick_formatter(yr.1 - yr.0),
            );
            chart
                .configure_mesh()
                .max_light_lines(1)
                .x_labels(5)
                .y_labels(7)
                .x_label_formatter(&xf)
                .y_label_formatter(&yf)
                .x_desc("Re L")
                .y_desc("Im L")
                .label_style((FONT, fonts.tick))
                .axis_desc_style((FONT, fonts.desc))
                .draw()?;
            if let Some((c, r)) = disk {
                let ring: Vec<(f64, f64)> = (0..=360)
                    .map(|i| (i as f64).to_radians())
                    .map(|t| (c + r * t.cos(), r * t.sin()))
                    .collect();
                let fill = palette::ZERO.mix(0.15).filled();
                for run in clip(&ring, xr, yr) {
                    chart.draw_series(std::iter::once(Polygon::new(run.clone(), fill)))?;
                    chart.draw_series(std::iter::once(PathElement::new(
                        run,
                        ShapeStyle::from(palette::ZERO).stroke_width(1),
                    )))?;
                }
            }
            let circle: Vec<(f64, f64)> = (0..=3600)
                .map(|i| (i as f64 / 10.0).to_radians())
                .map(|a| (a.cos(), a.sin()))
                .collect();
            for run in clip(&circle, xr, yr) {
                chart.draw_series(DashedLineSeries::new(
                    run,
                    6,
                    4,
                    ShapeStyle::from(palette::TARGET).stroke_width(1),
                ))?;
            }
            let faint = ShapeStyle::from(palette::HEADING.mix(0.45)).stroke_width(1);
            for run in clip(&negative, xr, yr) {
                chart.draw_series(DashedLineSeries::new(run, 5, 4, faint))?;
            }
            for run in clip(&positive, xr, yr) {
                chart.draw_series(LineSeries::new(run, line_style(palette::HEADING)))?;
            }
            for a in arrows(&positive, xr, yr, 0.05 * reach) {
                chart.draw_series(std::iter::once(PathElement::new(
                    a,
                    line_style(palette::HEADING),
                )))?;
            }
            let red = ShapeStyle::from(palette::ZERO).stroke_width(2);
            chart.draw_series(std::iter::once(Cross::new((-1.0, 0.0), 7, red)))?;
            let shown = |p: &[f64; 2]| p[0] >= xr.0 && p[0] <= xr.1 && p[1] >= yr.0 && p[1] <= yr.1;
            if let Some(p) = data.gain_crossover.filter(shown) {
                let g = ShapeStyle::from(palette::CLOSED_LOOP).filled();
                chart.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, g)))?;
            }
            let m = ShapeStyle::from(palette::BIAS).filled();
            chart.draw_series(
                data.phase_crossovers
                    .iter()
                    .filter(|p| shown(p))
                    .map(|p| Circle::new((p[0], p[1]), 4, m)),
            )?;
        }
        Ok(())
    })
}
