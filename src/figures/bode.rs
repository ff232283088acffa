//! Bode figure of a sampled loop L(e^{jωT*}): magnitude in dB and phase over a log grid up
//! to the Nyquist frequency π/T*, with the phase margin at the gain crossover and the gain
//! margins at the phase crossovers marked.

use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    Entry, FONT, FigureResult, Fonts, Kind, legend_row_px, legend_rows, legend_strip, line_style,
    palette, range, tick_formatter, write_svg,
};
use crate::margins::{FrequencyResponse, Margins};

/// Size of a Bode figure \[px\].
pub const SIZE: (u32, u32) = (900, 680);

/// The phase margin as drawn: at the gain crossover, from the −180° line of the drawn phase
/// branch to the phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PhaseMark {
    /// Gain crossover \[rad/s\].
    pub omega_rad_s: f64,
    /// ∠L there, on the drawn (unwrapped) branch \[deg\].
    pub phase_deg: f64,
    /// Phase margin \[deg\].
    pub margin_deg: f64,
}

/// A gain margin as drawn: at its phase crossover, from |L| to 0 dB.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GainMark {
    /// Phase crossover \[rad/s\].
    pub omega_rad_s: f64,
    /// |L| there \[dB\] (−20 log₁₀ of the factor).
    pub magnitude_db: f64,
    /// The gain margin factor.
    pub factor: f64,
}

/// What a Bode figure draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BodeData {
    /// Figure title.
    pub title: String,
    /// ω \[rad/s\], ascending, positive.
    pub omega_rad_s: Vec<f64>,
    /// 20 log₁₀ |L| \[dB\].
    pub magnitude_db: Vec<f64>,
    /// ∠L \[deg\], unwrapped.
    pub phase_deg: Vec<f64>,
    /// π/T* \[rad/s\], the right end of the axis.
    pub nyquist_rad_s: f64,
    /// The phase margin (absent without a gain crossover).
    pub phase_margin: Option<PhaseMark>,
    /// The lower and upper gain margins that exist.
    pub gain_margins: Vec<GainMark>,
    /// 20 log₁₀ |S| \[dB\], S = 1/(1 + L).
    pub sensitivity_db: Vec<f64>,
    /// 20 log₁₀ |T| \[dB\], T = L/(1 + L).
    pub complementary_db: Vec<f64>,
    /// The exact |S| and |T| peaks (ω \[rad/s\], dB), where the margins give them.
    pub peaks: Option<[[f64; 2]; 2]>,
}

/// Index of the grid frequency nearest to `w` (in log ω).
fn nearest(omega: &[f64], w: f64) -> Option<usize> {
    omega
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 / w).ln().abs().total_cmp(&(b.1 / w).ln().abs()))
        .map(|(i, _)| i)
}

impl BodeData {
    /// The figure data of a loop's response and margins (the crossovers are read at the
    /// grid point nearest to each; the compute stage puts them on the grid).
    pub fn new(
        title: impl Into<String>,
        response: &FrequencyResponse,
        margins: &Margins,
        nyquist_rad_s: f64,
    ) -> Self {
        let omega = &response.omega_rad_s;
        let phase_margin = match (margins.phase_margin_deg, margins.gain_crossover_rad_s) {
            (Some(pm), Some(w)) => nearest(omega, w).map(|i| PhaseMark {
                omega_rad_s: w,
                phase_deg: response.phase_deg[i],
                margin_deg: pm,
            }),
            _ => None,
        };
        let gain_margins = [
            (
                margins.gain_margin_lower,
                margins.phase_crossover_lower_rad_s,
            ),
            (
                margins.gain_margin_upper,
                margins.phase_crossover_upper_rad_s,
            ),
        ]
        .into_iter()
        .filter_map(|(g, w)| {
            let (g, w) = (g?, w?);
            (w > 0.0).then_some(GainMark {
                omega_rad_s: w,
                magnitude_db: -20.0 * g.log10(),
                factor: g,
            })
        })
        .collect();
        let db = |v: &[f64]| v.iter().map(|m| 20.0 * m.log10()).collect::<Vec<f64>>();
        let finite = |x: f64| x.is_finite() && x < 1e300;
        let peaks = (finite(margins.sensitivity_peak)
            && finite(margins.complementary_sensitivity_peak))
        .then(|| {
            [
                [
                    margins.sensitivity_peak_rad_s,
                    20.0 * margins.sensitivity_peak.log10(),
                ],
                [
                    margins.complementary_sensitivity_peak_rad_s,
                    20.0 * margins.complementary_sensitivity_peak.log10(),
                ],
            ]
        });
        // The phase on the branch where the −180° line of the phase margin lies, so that the
        // critical line is −180° (the loop's phase at the gain crossover in (−360°, 0°]).
        let at = phase_margin.map_or_else(
            || response.phase_deg.last().copied().unwrap_or(0.0),
            |p| p.phase_deg,
        );
        let shift = if at.is_finite() {
            -360.0 * (at / 360.0).ceil()
        } else {
            0.0
        };
        let phase_margin = phase_margin.map(|p| PhaseMark {
            phase_deg: p.phase_deg + shift,
            ..p
        });
        BodeData {
            title: title.into(),
            omega_rad_s: omega.clone(),
            magnitude_db: db(&response.magnitude),
            phase_deg: response.phase_deg.iter().map(|p| p + shift).collect(),
            nyquist_rad_s,
            phase_margin,
            gain_margins,
            sensitivity_db: db(&response.sensitivity),
            complementary_db: db(&response.complementary_sensitivity),
            peaks,
        }
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

/// A chart over log ω.
type OmegaChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<
        plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>>,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// Span of a log axis \[decades\] up to which it is labelled at 1, 2 and 5 × 10^k.
pub const SUB_DECADE_SPAN: f64 = 2.0;

/// The labelled and the grid-only ticks of a log ω axis from `lo` to `hi`: 1, 2 and 5 × 10^k
/// when it spans at most [`SUB_DECADE_SPAN`] decades, otherwise the whole decades (unless
/// fewer than three of them lie on the axis: then 1, 2 and 5 × 10^k too); the grid lines at
/// the other integer multiples of each decade.
pub fn omega_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let decades = omega_multiples(lo, hi, &[1]);
    if (hi / lo).log10() <= SUB_DECADE_SPAN + 1e-9 || decades.0.len() < 3 {
        omega_multiples(lo, hi, &[1, 2, 5])
    } else {
        decades
    }
}

/// The multiples m × 10^k (m = 1…9) within `lo..hi`: those with m in `labelled`, the others.
fn omega_multiples(lo: f64, hi: f64, labelled: &[u32]) -> (Vec<f64>, Vec<f64>) {
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    let eps = 1e-9;
    for k in lo.log10().floor() as i32..=hi.log10().ceil() as i32 {
        for m in 1..10u32 {
            // Exact decimals (0.2, not 0.2000000000000000111), so labels and data agree.
            let v: f64 = format!("{m}e{k}").parse().unwrap_or(f64::NAN);
            if v < lo * (1.0 - eps) || v > hi * (1.0 + eps) {
                continue;
            }
            if labelled.contains(&m) {
                bold.push(v);
            } else {
                light.push(v);
            }
        }
    }
    (bold, light)
}

/// A tick of a log ω axis: as many decimals as its decade needs ("0.05", "0.2", "1", "20").
pub fn omega_label(v: f64) -> String {
    let k = v.abs().log10().floor();
    if !(-6.0..6.0).contains(&k) {
        return super::significant(v);
    }
    let decimals = (-k).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// One panel's chart: log ω from `omega` to π/T* against `y`, with its grid and labels.
fn omega_chart<'a, 'b>(
    area: &'a Area<'b>,
    omega: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    y_desc: &str,
    fonts: &Fonts,
) -> Result<OmegaChart<'a, 'b>, Box<dyn std::error::Error>> {
    let yf = tick_formatter(y.end - y.start);
    let (bold, light) = omega_ticks(omega.start, omega.end);
    let x = omega
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(26)
        .x_label_area_size(fonts.tick * 2 + 10)
        .y_label_area_size(fonts.tick * 4)
        .build_cartesian_2d(x, y)?;
    // One y label per two tick heights of the panel, so that short panels stay legible.
    let y_labels = (area.dim_in_pixel().1 as usize / (2 * fonts.tick as usize)).clamp(4, 10);
    chart
        .configure_mesh()
        .max_light_lines(1)
        .y_labels(y_labels)
        .x_label_formatter(&|v| omega_label(*v))
        .x_desc("ω [rad/s]")
        .y_desc(y_desc)
        .y_label_formatter(&yf)
        .label_style((FONT, fonts.tick))
        .axis_desc_style((FONT, fonts.desc))
        .draw()?;
    Ok(chart)
}

/// Odd multiples of 180° within `lo..hi`.
fn critical_phases(lo: f64, hi: f64) -> Vec<f64> {
    let first = ((lo - 180.0) / 360.0).ceil() as i64;
    let last = ((hi - 180.0) / 360.0).floor() as i64;
    (first..=last).map(|k| 180.0 + 360.0 * k as f64).collect()
}

/// Draws the three-panel Bode figure ([`SIZE`]) to `path`: |L|, ∠L about −180° and the
/// sensitivities |S|, |T| with their peaks.
pub fn bode_figure(data: &BodeData, path: &Path) -> FigureResult<()> {
    let pts = |y: &[f64]| -> Vec<(f64, f64)> {
        data.omega_rad_s
            .iter()
            .copied()
            .zip(y.iter().copied())
            .filter(|(x, y)| *x > 0.0 && x.is_finite() && y.is_finite())
            .collect()
    };
    let (mag, phase) = (pts(&data.magnitude_db), pts(&data.phase_deg));
    let lo = mag.first().map_or(1e-2, |p| p.0);
    let hi = data.nyquist_rad_s.max(lo * 10.0);
    let marks_db: Vec<f64> = data.gain_margins.iter().map(|g| g.magnitude_db).collect();
    let y_mag = range(mag.iter().map(|p| p.1).chain(marks_db), &[0.0]);
    let y_phase = {
        let r = range(phase.iter().map(|p| p.1), &[]);
        // Show the −180° line of the phase margin's branch.
        let line = data.phase_margin.map(|p| p.phase_deg - p.margin_deg);
        let (a, b) = line.map_or((r.start, r.end), |l| {
            (r.start.min(l - 10.0), r.end.max(l + 10.0))
        });
        a..b
    };
    let fonts = Fonts::for_width(SIZE.0, 0);
    let mut top_entries: Vec<Entry> = vec![("|L| [dB]".to_string(), palette::HEADING, Kind::Line)];
    if let Some(p) = data.phase_margin {
        top_entries.push((
            format!("gain crossover {:.3} rad/s", p.omega_rad_s),
            palette::CLOSED_LOOP,
            Kind::Dashed,
        ));
    }
    for g in &data.gain_margins {
        top_entries.push((
            format!(
                "gain margin ×{:.3} ({:+.2} dB) at {:.3} rad/s",
                g.factor, -g.magnitude_db, g.omega_rad_s
            ),
            palette::ZERO,
            Kind::Line,
        ));
    }
    let mut bottom_entries: Vec<Entry> = vec![("∠L [deg]".to_string(), palette::BIAS, Kind::Line)];
    if let Some(p) = data.phase_margin {
        bottom_entries.push((
            format!(
                "phase margin {:.2}° at {:.3} rad/s",
                p.margin_deg, p.omega_rad_s
            ),
            palette::CLOSED_LOOP,
            Kind::Line,
        ));
    }
    let (sens, comp) = (pts(&data.sensitivity_db), pts(&data.complementary_db));
    let peak_db: Vec<f64> = data.peaks.iter().flat_map(|p| [p[0][1], p[1][1]]).collect();
    // Down to −40 dB: below, |S| or |T| is too small to matter for robustness.
    let y_sens = range(
        sens.iter()
            .chain(&comp)
            .map(|p| p.1)
            .chain(peak_db)
            .map(|v| v.max(-40.0)),
        &[0.0],
    );
    let y_sens = y_sens.start.max(-40.0)..y_sens.end;
    let mut third_entries: Vec<Entry> = Vec::new();
    match data.peaks {
        Some([ps, pt]) => {
            third_entries.push((
                format!(
                    "|S|, peak {:.3} ({:+.2} dB) at {:.3} rad/s",
                    10f64.powf(ps[1] / 20.0),
                    ps[1],
                    ps[0]
                ),
                palette::HEADING,
                Kind::Line,
            ));
            third_entries.push((
                format!(
                    "|T|, peak {:.3} ({:+.2} dB) at {:.3} rad/s",
                    10f64.powf(pt[1] / 20.0),
                    pt[1],
                    pt[0]
                ),
                palette::BIAS,
                Kind::Line,
            ));
        }
        None => {
            third_entries.push(("|S|".to_string(), palette::HEADING, Kind::Line));
            third_entries.push(("|T|".to_string(), palette::BIAS, Kind::Line));
        }
    }
    let strip_px =
        |e: &[Entry]| legend_rows(e, fonts.tick, SIZE.0, 16) * legend_row_px(fonts.tick) + 4;
    write_svg(path, SIZE, |root| {
        let (title, body) = root.split_vertically(40);
        title.titled(&data.title, (FONT, fonts.title))?;
        let panel = (SIZE.1 - 40) / 3;
        let (top, rest) = body.split_vertically(panel);
        let (bottom, third) = rest.split_vertically(panel);
        // Each panel: its caption, its legend, its plot.
        let top = top.titled("Magnitude |L(e^{jωT*})|", (FONT, fonts.caption))?;
        let (top_strip, top) = top.split_vertically(strip_px(&top_entries));
        legend_strip(&top_strip, &top_entries, fonts.tick, 16)?;
        let bottom = bottom.titled("Phase ∠L(e^{jωT*})", (FONT, fonts.caption))?;
        let (bottom_strip, bottom) = bottom.split_vertically(strip_px(&bottom_entries));
        legend_strip(&bottom_strip, &bottom_entries, fonts.tick, 16)?;
        let grey = ShapeStyle::from(palette::TARGET).stroke_width(1);
        let mark = ShapeStyle::from(palette::ZERO).stroke_width(2);
        let cross = ShapeStyle::from(palette::CLOSED_LOOP).stroke_width(2);
        let vertical = |w: f64, r: &std::ops::Range<f64>| vec![(w, r.start), (w, r.end)];

        // Magnitude.
        let mut chart = omega_chart(&top, lo..hi, y_mag.clone(), "|L| [dB]", &fonts)?;
        chart.draw_series(DashedLineSeries::new(
            vec![(lo, 0.0), (hi, 0.0)],
            6,
            4,
            grey,
        ))?;
        chart.draw_series(LineSeries::new(mag, line_style(palette::HEADING)))?;
        if let Some(p) = data.phase_margin {
            chart.draw_series(DashedLineSeries::new(
                vertical(p.omega_rad_s, &y_mag),
                3,
                3,
                cross,
            ))?;
        }
        for g in &data.gain_margins {
            chart.draw_series(std::iter::once(Circle::new(
                (g.omega_rad_s, g.magnitude_db),
                4,
                mark.filled(),
            )))?;
            chart.draw_series(LineSeries::new(
                vec![(g.omega_rad_s, g.magnitude_db), (g.omega_rad_s, 0.0)],
                mark,
            ))?;
        }

        // Phase.
        let mut chart = omega_chart(&bottom, lo..hi, y_phase.clone(), "∠L [deg]", &fonts)?;
        for c in critical_phases(y_phase.start, y_phase.end) {
            chart.draw_series(DashedLineSeries::new(vec![(lo, c), (hi, c)], 6, 4, grey))?;
        }
        chart.draw_series(LineSeries::new(phase, line_style(palette::BIAS)))?;
        for g in &data.gain_margins {
            chart.draw_series(DashedLineSeries::new(
                vertical(g.omega_rad_s, &y_phase),
                3,
                3,
                ShapeStyle::from(palette::ZERO).stroke_width(1),
            ))?;
        }
        if let Some(p) = data.phase_margin {
            chart.draw_series(DashedLineSeries::new(
                vertical(p.omega_rad_s, &y_phase),
                3,
                3,
                ShapeStyle::from(palette::CLOSED_LOOP).stroke_width(1),
            ))?;
        }
        if let Some(p) = data.phase_margin {
            let base = p.phase_deg - p.margin_deg;
            chart.draw_series(LineSeries::new(
                vec![(p.omega_rad_s, base), (p.omega_rad_s, p.phase_deg)],
                cross,
            ))?;
            chart.draw_series(std::iter::once(Circle::new(
                (p.omega_rad_s, p.phase_deg),
                4,
                cross.filled(),
            )))?;
        }

        // Sensitivities.
        let third = third.titled(
            "Sensitivity |S| = |1/(1 + L)|, complementary |T| = |L/(1 + L)|",
            (FONT, fonts.caption),
        )?;
        let (third_strip, third) = third.split_vertically(strip_px(&third_entries));
        legend_strip(&third_strip, &third_entries, fonts.tick, 16)?;
        let mut chart = omega_chart(&third, lo..hi, y_sens.clone(), "[dB]", &fonts)?;
        chart.draw_series(DashedLineSeries::new(
            vec![(lo, 0.0), (hi, 0.0)],
            6,
            4,
            grey,
        ))?;
        // Below the axis the curves are left out, not drawn along its edge.
        for (curve, colour) in [(&sens, palette::HEADING), (&comp, palette::BIAS)] {
            for run in curve.split(|p| p.1 < y_sens.start) {
                if run.len() > 1 {
                    chart.draw_series(LineSeries::new(run.to_vec(), line_style(colour)))?;
                }
            }
        }
        if let Some([ps, pt]) = data.peaks {
            for (p, c) in [(ps, palette::HEADING), (pt, palette::BIAS)] {
                if p[0] >= lo && p[0] <= hi {
                    chart.draw_series(std::iter::once(Circle::new(
                        (p[0], p[1]),
                        4,
                        ShapeStyle::from(c).filled(),
                    )))?;
                }
            }
        }
        Ok(())
    })
}
