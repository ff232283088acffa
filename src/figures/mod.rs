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

use std::path::Path;

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

pub use bars::{BarPanel, BarsData, bars_figure};
pub use bode::{BodeData, bode_figure};
pub use curves::{CurvesData, Mark, Panel, Scale, curves_figure};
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
pub(crate) type FigureResult<T> = std::result::Result<T, FigureError>;

/// A figure of any kind with the data it draws: the one list of figure kinds, each with its
/// size and its drawing. It serializes as its data alone (the JSON written beside the SVG).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
// A report builds its few dozen figures once and draws each: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum Figure {
    /// Panels of bars ([`bars`]).
    Bars(BarsData),
    /// A loop's Bode plot ([`bode`]).
    Bode(BodeData),
    /// Panels of curves ([`curves`]).
    Curves(CurvesData),
    /// A fan of sampled responses ([`fan`]).
    Fan(FanData),
    /// The fin forcing over a period ([`fin_forcing`]).
    FinForcing(FinForcingPlot),
    /// A map of loop margins over (f, d_cg) ([`margin_map`]).
    MarginMap(MarginMapData),
    /// A loop's Nyquist plot ([`nyquist`]).
    Nyquist(NyquistData),
    /// A pole–zero map ([`pole_zero`]).
    PoleZero(PoleZeroData),
    /// A map of probabilities over (f, d_cg) ([`probability_map`]).
    ProbabilityMap(ProbabilityMapData),
    /// A time response with the intersample motion ([`response`]).
    Response(ResponseData),
    /// Zero trajectories ([`trajectory`]).
    Trajectory(TrajectoryData),
    /// A tuned step against its specs ([`tuning`]).
    Tuning(Box<TuningData>),
    /// A map of the zeros over (f, d_cg) ([`zero_map`]).
    ZeroMap(ZeroMapData),
}

impl Figure {
    /// Its display size in px: the kind's `SIZE`, or its `size(..)` of the data.
    pub fn size(&self) -> (u32, u32) {
        match self {
            Figure::Bars(d) => bars::size(
                d.panels.len(),
                d.panels.iter().map(|p| p.labels.len()).max().unwrap_or(1),
            ),
            Figure::Bode(_) => bode::SIZE,
            Figure::Curves(d) => curves::size(&d.panels),
            Figure::Fan(_) => fan::SIZE,
            Figure::FinForcing(_) => fin_forcing::SIZE,
            Figure::MarginMap(_) => margin_map::SIZE,
            Figure::Nyquist(_) => nyquist::SIZE,
            Figure::PoleZero(_) => pole_zero::SIZE,
            Figure::ProbabilityMap(_) => probability_map::SIZE,
            Figure::Response(_) => response::SIZE,
            Figure::Trajectory(_) => trajectory::SIZE,
            Figure::Tuning(_) => tuning::SIZE,
            Figure::ZeroMap(_) => zero_map::SIZE,
        }
    }

    /// Draws it as the SVG `path`.
    pub fn draw(&self, path: &Path) -> FigureResult<()> {
        match self {
            Figure::Bars(d) => bars_figure(d, path),
            Figure::Bode(d) => bode_figure(d, path),
            Figure::Curves(d) => curves_figure(d, path),
            Figure::Fan(d) => fan_figure(d, path),
            Figure::FinForcing(d) => fin_forcing_figure(d, path),
            Figure::MarginMap(d) => margin_map_figure(d, path),
            Figure::Nyquist(d) => nyquist_figure(d, path),
            Figure::PoleZero(d) => pole_zero_figure(d, path),
            Figure::ProbabilityMap(d) => probability_map_figure(d, path),
            Figure::Response(d) => response_figure(d, path),
            Figure::Trajectory(d) => trajectory_figure(d, path),
            Figure::Tuning(d) => tuning_figure(d, path),
            Figure::ZeroMap(d) => zero_map_figure(d, path),
        }
    }
}

/// One colour per signal, the same in every figure.
pub mod palette {
    use plotters::style::RGBColor;
    /// Heading ψ.
    pub(crate) const HEADING: RGBColor = RGBColor(31, 119, 180);
    /// Bias angle β.
    pub(crate) const BIAS: RGBColor = RGBColor(255, 127, 14);
    /// Sway force F_y.
    pub(crate) const FORCE: RGBColor = RGBColor(44, 160, 44);
    /// Yaw moment M_z.
    pub(crate) const MOMENT: RGBColor = RGBColor(148, 103, 189);
    /// Lateral velocity v.
    pub(crate) const SWAY: RGBColor = RGBColor(140, 86, 75);
    /// Yaw rate r.
    pub(crate) const YAW_RATE: RGBColor = RGBColor(23, 190, 207);
    /// Set point or reference.
    pub(crate) const TARGET: RGBColor = RGBColor(90, 90, 90);
    /// The set point ψ* or reference y_r drawn dashed over a response's signals, in a colour
    /// none of them takes.
    pub(crate) const SETPOINT: RGBColor = RGBColor(204, 0, 122);
    /// Sample instants.
    pub(crate) const SAMPLES: RGBColor = RGBColor(0, 0, 0);
    /// Modified output y_a.
    pub(crate) const MODIFIED: RGBColor = RGBColor(214, 39, 40);
    /// Zeros in pole–zero maps.
    pub(crate) const ZERO: RGBColor = RGBColor(214, 39, 40);
    /// Open-loop poles.
    pub(crate) const POLE: RGBColor = RGBColor(31, 119, 180);
    /// Closed-loop poles.
    pub(crate) const CLOSED_LOOP: RGBColor = RGBColor(44, 160, 44);
    /// Curves that differ by a parameter (e.g. bias angles), in order.
    pub(crate) const SEQUENCE: [RGBColor; 5] = [
        RGBColor(27, 158, 119),
        RGBColor(217, 95, 2),
        RGBColor(117, 112, 179),
        RGBColor(231, 41, 138),
        RGBColor(102, 166, 30),
    ];
}

/// A named curve, as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    pub(crate) fn from_curve(label: impl Into<String>, c: &crate::trace::Curve) -> Self {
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

/// Width of the map figures (zero, margin and probability maps) \[px\].
pub(crate) const MAP_WIDTH: u32 = 820;

/// The colour-bar tick labels of a scale from `lo` to `hi` whose values are clamped to it:
/// "≤ lo" and "≥ hi" at the ends that values go beyond.
fn clamped_ticks(lo: f64, hi: f64, below: bool, above: bool) -> impl Fn(&f64) -> String {
    let f = tick_formatter(hi - lo);
    move |v: &f64| {
        let eps = 1e-9 * (hi - lo).abs().max(1.0);
        if above && *v >= hi - eps {
            format!("≥ {}", f(v))
        } else if below && *v <= lo + eps {
            format!("≤ {}", f(v))
        } else {
            f(v)
        }
    }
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
    let fonts = Fonts::for_width(MAP_WIDTH, 0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, fonts.caption))
        .margin(10)
        .margin_right(16)
        .x_label_area_size(fonts.tick * 2 + 14)
        .y_label_area_size(fonts.tick * 4)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("fin position d_cg [m]")
        .y_desc("fin frequency f [Hz]")
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((FONT, fonts.tick))
        .axis_desc_style((FONT, fonts.desc))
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
        // A constant: centred on its value with a small relative span.
        let mid = 0.5 * (lo + hi);
        let pad = if mid.abs() > 1e-12 {
            0.05 * mid.abs()
        } else {
            0.5
        };
        return (mid - pad)..(mid + pad);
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
    crate::store::write_plain(path, svg).map_err(|e| err(path)(e.to_string()))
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

/// plotters' SVG backend writes a font of requested size `s` as `font-size="s / 1.24"`.
const SVG_FONT_SCALE: f64 = 1.24;

/// Width at which a printed figure is shown: the A4 text width of 180 mm \[CSS px\].
pub const PRINT_WIDTH_PX: f64 = 680.0;

/// Smallest printed text \[CSS px\]: 8 pt.
pub(crate) const PRINT_MIN_TEXT_PX: f64 = 8.0 * 4.0 / 3.0;

/// The smallest `font-size` an SVG `width` px wide may use so that, printed across the A4
/// text width ([`PRINT_WIDTH_PX`]), its text is at least 8 pt \[px\].
pub fn min_text_px(width: u32) -> f64 {
    PRINT_MIN_TEXT_PX * f64::from(width) / PRINT_WIDTH_PX
}

/// The font sizes of one figure (as requested from plotters) \[px\].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fonts {
    /// Tick labels, legends and notes: the smallest text of the figure.
    pub tick: u32,
    /// Axis descriptions.
    pub desc: u32,
    /// Panel captions.
    pub caption: u32,
    /// The figure title.
    pub title: u32,
}

impl Fonts {
    /// The fonts of a figure `width` px wide: the smallest text prints at 8 pt or more
    /// ([`min_text_px`]) and is at least `floor` on screen.
    pub(crate) fn for_width(width: u32, floor: u32) -> Fonts {
        let least = (min_text_px(width) * SVG_FONT_SCALE - 1e-9).ceil() as u32;
        let tick = least.max(floor);
        Fonts {
            tick,
            desc: tick + 1,
            caption: tick + 2,
            title: tick + 4,
        }
    }
}

/// `v` with three significant digits and a true minus sign (scientific notation outside
/// 10⁻³…10⁵): log-axis ticks and window sizes.
pub(crate) fn significant(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if (1e-3..1e5).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.1e}")
    };
    s.replace('-', "−")
}

/// The black outline of a design point's white triangle, relative to its centre: plotters
/// fills every triangle marker, so the outline is a path of its own.
pub(crate) fn triangle_outline() -> plotters::element::PathElement<(i32, i32)> {
    use plotters::style::{BLACK, ShapeStyle};
    plotters::element::PathElement::new(
        vec![(0, -9), (-8, 5), (8, 5), (0, -9)],
        ShapeStyle::from(BLACK).stroke_width(2),
    )
}

/// How a series is drawn, and so how its legend swatch looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kind {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// Filled dots.
    Markers,
    /// Crosses.
    Crosses,
    /// Hollow circles.
    Rings,
    /// A filled band.
    Fill,
}

/// One legend entry: label, colour and how its series is drawn.
pub(crate) type Entry = (String, RGBColor, Kind);

/// Width of one legend entry at font size `font` \[px\] (a generous estimate of the text).
fn entry_width(label: &str, font: u32) -> i32 {
    30 + (label.chars().count() as i32) * (font as i32) * 9 / 20 + 22
}

/// Height of one legend row at font size `font` \[px\].
pub(crate) fn legend_row_px(font: u32) -> u32 {
    font + 9
}

/// How many rows the entries take in a strip `width` px wide starting at `x0`.
pub(crate) fn legend_rows(entries: &[Entry], font: u32, width: u32, x0: i32) -> u32 {
    let mut rows = 1;
    let mut x = x0;
    for (label, _, _) in entries {
        let w = entry_width(label, font);
        if x > x0 && x + w > width as i32 {
            rows += 1;
            x = x0;
        }
        x += w;
    }
    rows
}

/// Draws a legend in a strip outside the data (above or below the plot), wrapping to new
/// rows as needed; each swatch is drawn as its series is (dashed, markers, crosses, lines,
/// bands).
pub(crate) fn legend_strip<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    entries: &[Entry],
    font_size: u32,
    x0: i32,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let font = (FONT, font_size).into_font();
    let width = area.dim_in_pixel().0 as i32;
    let row = legend_row_px(font_size) as i32;
    let (mut x, mut y) = (x0, row / 2 + 2);
    for (label, c, kind) in entries {
        let c = *c;
        let w = entry_width(label, font_size);
        if x > x0 && x + w > width {
            x = x0;
            y += row;
        }
        match kind {
            Kind::Markers => {
                area.draw(&Circle::new((x + 12, y), 4, ShapeStyle::from(c).filled()))?
            }
            Kind::Rings => area.draw(&Circle::new(
                (x + 12, y),
                6,
                ShapeStyle::from(c).stroke_width(2),
            ))?,
            Kind::Crosses => area.draw(&Cross::new(
                (x + 12, y),
                5,
                ShapeStyle::from(c).stroke_width(2),
            ))?,
            Kind::Dashed => {
                for k in 0..3 {
                    area.draw(&PathElement::new(
                        vec![(x + k * 9, y), (x + k * 9 + 5, y)],
                        line_style(c),
                    ))?;
                }
            }
            Kind::Line => area.draw(&PathElement::new(vec![(x, y), (x + 24, y)], line_style(c)))?,
            Kind::Fill => area.draw(&Rectangle::new(
                [(x, y - 6), (x + 24, y + 6)],
                ShapeStyle::from(c.mix(0.3)).filled(),
            ))?,
        }
        let size = font_size as f64 / SVG_FONT_SCALE;
        area.draw(&Text::new(
            label.clone(),
            (x + 30, y - (0.55 * size) as i32),
            font.clone(),
        ))?;
        x += w;
    }
    Ok(())
}

/// Tick labels of a count axis (n_s, a sample index): integers only, none between.
fn integer_ticks(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 {
        format!("{:.0}", v.round())
    } else {
        String::new()
    }
}

fn line_style(c: RGBColor) -> plotters::style::ShapeStyle {
    plotters::style::ShapeStyle::from(c).stroke_width(2)
}
