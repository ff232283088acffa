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
pub const SIZE: (u32, u32) = (640, 760);

/// Half-width of the window around −1 when every mark fits in it.
const REACH: f64 = 2.0;

/// What a Nyquist figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// The parts of a polyline inside the box, each segment cut at the box (Liang–Barsky).
fn clip(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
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

/// Draws the map near −1 ([`SIZE`]) to `path`.
pub fn nyquist_figure(data: &NyquistData, path: &Path) -> FigureResult<()> {
    // A square window about −1, wide enough for the marks (capped).
    let disk = data.disk();
    let reach = data
        .phase_crossovers
        .iter()
        .map(|p| (p[0] + 1.0).abs())
        .chain(disk.map(|(c, r)| (c + 1.0).abs() + r))
        .fold(REACH, |m, d| m.max(1.15 * d))
        .min(4.0 * REACH);
    let (xr, yr) = ((-1.0 - reach, -1.0 + reach), (-reach, reach));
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
        "L(e^{jωT*}), 0 < ω ≤ π/T*".to_string(),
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
    write_svg(path, SIZE, |root| {
        let (plot, below) = root.split_vertically(SIZE.1 - strip);
        legend_strip(&below, &entries, fonts.tick, 16)?;
        let mut chart = ChartBuilder::on(&plot)
            .caption(data.title.as_str(), (FONT, fonts.caption))
            .margin(12)
            .margin_right(24)
            .x_label_area_size(fonts.tick * 2 + 12)
            .y_label_area_size(fonts.tick * 3 + 10)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        chart
            .configure_mesh()
            .max_light_lines(1)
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
            chart.draw_series(std::iter::once(Polygon::new(ring.clone(), fill)))?;
            chart.draw_series(std::iter::once(PathElement::new(
                ring,
                ShapeStyle::from(palette::ZERO).stroke_width(1),
            )))?;
        }
        let circle: Vec<(f64, f64)> = (0..=360)
            .map(|i| (i as f64).to_radians())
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
        let red = ShapeStyle::from(palette::ZERO).stroke_width(2);
        chart.draw_series(std::iter::once(Cross::new((-1.0, 0.0), 7, red)))?;
        if let Some(p) = data.gain_crossover {
            let g = ShapeStyle::from(palette::CLOSED_LOOP).filled();
            chart.draw_series(std::iter::once(Circle::new((p[0], p[1]), 4, g)))?;
        }
        if !data.phase_crossovers.is_empty() {
            let m = ShapeStyle::from(palette::BIAS).filled();
            chart.draw_series(
                data.phase_crossovers
                    .iter()
                    .map(|p| Circle::new((p[0], p[1]), 4, m)),
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_cuts_segments_at_the_box() {
        let runs = clip(
            &[(-2.0, 0.0), (0.0, 0.0), (2.0, 0.0), (2.0, 5.0), (0.5, 0.5)],
            (-1.0, 1.0),
            (-1.0, 1.0),
        );
        // (2, 5) → (0.5, 0.5) enters through y = 1 at x = 2 − 1.5·8/9.
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], [(-1.0, 0.0), (0.0, 0.0), (1.0, 0.0)]);
        assert!((runs[1][0].0 - 2.0 / 3.0).abs() < 1e-15 && runs[1][0].1 == 1.0);
        assert_eq!(runs[1][1], (0.5, 0.5));
    }

    #[test]
    fn the_disk_spans_the_disk_margins_gain_range() {
        let d = NyquistData {
            title: String::new(),
            re: vec![],
            im: vec![],
            disk_margin: 0.5,
            gain_crossover: None,
            phase_crossovers: vec![],
        };
        let (c, r) = d.disk().unwrap();
        // g_lo = 0.75/1.25 = 0.6, g_hi = 5/3.
        assert!((c - r + 5.0 / 3.0).abs() < 1e-15 && (c + r + 0.6).abs() < 1e-15);
    }
}
