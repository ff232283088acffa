//! RENDER SVG: one file per figure kind, each a plain function `*_figure(data, path)` drawing
//! with plotters' SVG backend, its data type (what is drawn, built by the report from a
//! study's results) and its size beside it. Figures know nothing of studies; the data is
//! written beside each figure as JSON so a figure can be checked without recomputing.

pub mod bars;
pub mod bode;
pub mod curves;
pub mod fan;
pub mod fin_forcing;
pub mod margin_map;
pub mod nyquist;
pub mod pole_zero;
pub mod probability_map;
pub mod response;
pub mod trajectory;
pub mod tuning;
pub mod zero_map;

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

pub use bars::{BarPanel, BarsData, bars_figure};
pub use bode::{BodeData, bode_figure};
pub use curves::{CurvesData, Panel, curves_figure};
pub use fan::{FanData, fan_figure};
pub use fin_forcing::{FinForcingPlot, fin_forcing_figure};
pub use margin_map::{MarginMapData, margin_map_figure};
pub use nyquist::{NyquistData, nyquist_figure};
pub use pole_zero::{PoleZeroData, pole_zero_figure};
pub use probability_map::{ProbabilityMapData, probability_map_figure};
pub use response::{ResponseData, response_figure};
pub use trajectory::{TrajectoryData, ZeroPath, trajectory_figure};
pub use tuning::{TuningData, tuning_figure};
pub use zero_map::{ZeroMapData, zero_map_figure};

/// Error while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct FigureError {
    /// The figure file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Result alias for figures.
pub type FigureResult<T> = std::result::Result<T, FigureError>;

/// One colour per signal, the same in every figure.
pub mod palette {
    use plotters::style::RGBColor;
    /// Heading ψ.
    pub const HEADING: RGBColor = RGBColor(31, 119, 180);
    /// Bias angle β.
    pub const BIAS: RGBColor = RGBColor(255, 127, 14);
    /// Sway force F_y.
    pub const FORCE: RGBColor = RGBColor(44, 160, 44);
    /// Yaw moment M_z.
    pub const MOMENT: RGBColor = RGBColor(148, 103, 189);
    /// Lateral velocity v.
    pub const SWAY: RGBColor = RGBColor(140, 86, 75);
    /// Yaw rate r.
    pub const YAW_RATE: RGBColor = RGBColor(23, 190, 207);
    /// Set point or reference.
    pub const TARGET: RGBColor = RGBColor(90, 90, 90);
    /// Sample instants.
    pub const SAMPLES: RGBColor = RGBColor(0, 0, 0);
    /// Modified output y_a.
    pub const MODIFIED: RGBColor = RGBColor(214, 39, 40);
    /// Zeros in pole–zero maps.
    pub const ZERO: RGBColor = RGBColor(214, 39, 40);
    /// Open-loop poles.
    pub const POLE: RGBColor = RGBColor(31, 119, 180);
    /// Closed-loop poles.
    pub const CLOSED_LOOP: RGBColor = RGBColor(44, 160, 44);
    /// Curves that differ by a parameter (e.g. bias angles), in order.
    pub const SEQUENCE: [RGBColor; 5] = [
        RGBColor(27, 158, 119),
        RGBColor(217, 95, 2),
        RGBColor(117, 112, 179),
        RGBColor(231, 41, 138),
        RGBColor(102, 166, 30),
    ];
}

/// A named curve, as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
}

impl Series {
    /// A series from points.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
        }
    }

    /// A series from a stored curve.
    pub fn from_curve(label: impl Into<String>, c: &crate::trace::Curve) -> Self {
        Series::new(label, c.x.clone(), c.y.clone())
    }

    fn points(&self) -> Vec<(f64, f64)> {
        self.x.iter().copied().zip(self.y.iter().copied()).collect()
    }
}

pub use crate::trace::decimate;

/// Cell edges of a map axis: midpoints between the values, and half a step beyond each end
/// (one value: ±0.5 around it).
fn cell_edges(v: &[f64]) -> Vec<f64> {
    if v.len() < 2 {
        return vec![v[0] - 0.5, v[0] + 0.5];
    }
    let mut e = Vec::with_capacity(v.len() + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(v[v.len() - 1] + 0.5 * (v[v.len() - 1] - v[v.len() - 2]));
    e
}

/// The axes of a map over (d_cg, f) with cell edges `de`, `fe`: captioned, labelled, no mesh.
fn map_chart<'a, 'b>(
    area: &'a plotters::drawing::DrawingArea<
        plotters::backend::SVGBackend<'b>,
        plotters::coord::Shift,
    >,
    title: &str,
    de: &[f64],
    fe: &[f64],
) -> Result<
    plotters::chart::ChartContext<
        'a,
        plotters::backend::SVGBackend<'b>,
        plotters::coord::cartesian::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::types::RangedCoordf64,
        >,
    >,
    Box<dyn std::error::Error>,
> {
    use plotters::prelude::*;
    let x = de[0]..de[de.len() - 1];
    let y = fe[0]..fe[fe.len() - 1];
    let (xf, yf) = (
        tick_formatter(x.end - x.start),
        tick_formatter(y.end - y.start),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 17))
        .margin(10)
        .margin_right(16)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("fin position d_cg [m]")
        .y_desc("fin frequency f [Hz]")
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()?;
    Ok(chart)
}

/// A padded axis range covering every value (and `must` values such as zero).
fn range(values: impl Iterator<Item = f64>, must: &[f64]) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = must
        .iter()
        .copied()
        .chain(values)
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-6 * (1.0 + hi.abs().max(lo.abs())) {
        let pad = 0.5 * (1.0 + lo.abs());
        return (lo - pad)..(hi + pad);
    }
    let pad = 0.06 * (hi - lo);
    (lo - pad)..(hi + pad)
}

fn err(path: &std::path::Path) -> impl Fn(String) -> FigureError + '_ {
    move |message| FigureError {
        path: path.display().to_string(),
        message,
    }
}

/// Draws into an SVG string with `draw`, then writes it to `path`.
fn write_svg(
    path: &std::path::Path,
    size: (u32, u32),
    draw: impl for<'a> FnOnce(
        &plotters::drawing::DrawingArea<plotters::backend::SVGBackend<'a>, plotters::coord::Shift>,
    ) -> Result<(), Box<dyn std::error::Error>>,
) -> FigureResult<()> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path)(e.to_string()))?;
        draw(&root).map_err(|e| err(path)(e.to_string()))?;
        root.present().map_err(|e| err(path)(e.to_string()))?;
    }
    std::fs::write(path, svg).map_err(|e| err(path)(e.to_string()))
}

const FONT: &str = "sans-serif";

/// Tick labels with as many decimals as the axis span needs, and no "−0".
fn tick_formatter(span: f64) -> impl Fn(&f64) -> String {
    let digits = if span > 0.0 {
        (1.0 - (span / 2.0).log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        2
    };
    move |v: &f64| {
        let s = format!("{v:.digits$}");
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }
}

/// The legend box every figure uses, at `position`.
fn legend<'a, DB, CT>(
    chart: &mut plotters::chart::ChartContext<'a, DB, CT>,
    position: plotters::chart::SeriesLabelPosition,
    font_size: u32,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB: plotters::prelude::DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    use plotters::prelude::*;
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, font_size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn line_style(c: RGBColor) -> plotters::style::ShapeStyle {
    plotters::style::ShapeStyle::from(c).stroke_width(2)
}
