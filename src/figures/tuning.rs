//! Tuned against reference weights: the two heading steps and the two bias sequences
//! overlaid, with the settling band and the bias limit.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::response::{TEXT_PX, panel};
use super::{FONT, FigureResult, Kind, Series, palette, write_svg};
use crate::trace::Trace;

/// Size of a tuning figure \[px\]: the response figure's width and text.
pub const SIZE: (u32, u32) = (960, 520);

/// What a tuning figure draws (degrees).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TuningData {
    /// Figure title.
    pub title: String,
    /// Intersample heading with the tuned weights, then with the reference weights.
    pub heading: [Series; 2],
    /// The set point and the settling band (ψ* and ψ* ± band) over the run; the legend
    /// names the band once, on the upper edge.
    pub band: [Series; 3],
    /// Bias staircases, tuned then reference.
    pub bias: [Series; 2],
    /// ±β_max when a bias limit is imposed; the legend names it once, on the upper line.
    pub bias_limit: Option<[Series; 2]>,
    /// The settling deadline, a vertical line across the heading panel (with a settling spec).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline: Option<Series>,
}

impl TuningData {
    /// The figure data of two stored step responses to the same set point.
    pub fn new(
        title: impl Into<String>,
        tuned: &Trace,
        reference: &Trace,
        labels: [&str; 2],
        band: f64,
        bias_limit_deg: Option<f64>,
        deadline_s: Option<f64>,
    ) -> Self {
        let t_end = tuned.t_end;
        let sp = tuned.setpoint_deg.unwrap_or(0.0);
        let flat = |label: &str, v: f64| Series::new(label, vec![0.0, t_end], vec![v; 2]);
        let width = band * sp.abs();
        TuningData {
            title: title.into(),
            heading: [
                Series::from_curve(format!("ψ(t), {}", labels[0]), &tuned.heading_deg),
                Series::from_curve(format!("ψ(t), {}", labels[1]), &reference.heading_deg),
            ],
            band: [
                flat("set point ψ*", sp),
                flat(
                    &format!("ψ* ± {}% (settling band)", band * 100.0),
                    sp + width,
                ),
                flat("", sp - width),
            ],
            bias: [
                Series::from_curve(format!("β, {}", labels[0]), &tuned.bias_deg),
                Series::from_curve(format!("β, {}", labels[1]), &reference.bias_deg),
            ],
            bias_limit: bias_limit_deg
                .map(|b| [flat(&format!("bias limit ±{b}°"), b), flat("", -b)]),
            deadline: deadline_s.filter(|t| t.is_finite()).map(|t| {
                let ys = tuned.heading_deg.y.iter().chain(&reference.heading_deg.y);
                let (lo, hi) = ys
                    .copied()
                    .filter(|v| v.is_finite())
                    .fold((sp.min(0.0), sp.max(0.0)), |(a, b), v| (a.min(v), b.max(v)));
                Series::new(format!("settle by {t} s"), vec![t, t], vec![lo, hi])
            }),
        }
    }
}

/// Draws the two-panel figure ([`SIZE`]) to `path`.
pub fn tuning_figure(data: &TuningData, path: &Path) -> FigureResult<()> {
    write_svg(path, SIZE, |root| {
        let (title, body) = root.split_vertically(36);
        title.titled(&data.title, (FONT, TEXT_PX + 3))?;
        let t_end = data.heading[0].x.last().copied().unwrap_or(1.0).max(1e-9);
        let x = 0.0..t_end;
        let (left, right) = body.split_horizontally(SIZE.0 / 2);
        let mut heading = vec![
            (&data.heading[0], palette::HEADING, Kind::Line),
            (&data.heading[1], palette::BIAS, Kind::Line),
            (&data.band[0], palette::TARGET, Kind::Dashed),
            (&data.band[1], palette::MODIFIED, Kind::Dashed),
            (&data.band[2], palette::MODIFIED, Kind::Dashed),
        ];
        if let Some(d) = &data.deadline {
            heading.push((d, palette::CLOSED_LOOP, Kind::Dashed));
        }
        panel(&left, "Heading", x.clone(), "ψ [deg]", &heading)?;
        let mut bias = vec![
            (&data.bias[0], palette::HEADING, Kind::Line),
            (&data.bias[1], palette::BIAS, Kind::Line),
        ];
        if let Some([hi, lo]) = &data.bias_limit {
            bias.push((hi, palette::MODIFIED, Kind::Dashed));
            bias.push((lo, palette::MODIFIED, Kind::Dashed));
        }
        panel(
            &right,
            "Bias angle (held over each T*)",
            x,
            "β [deg]",
            &bias,
        )?;
        Ok(())
    })
}
