//! Tuned against reference weights: the two heading steps and the two bias sequences
//! overlaid, with the settling band and the bias limit.

use std::path::Path;

use serde::Serialize;

use super::response::{Kind, bias_staircase, panel};
use super::{FONT, FigureResult, Series, decimate, palette, write_svg};
use crate::sim::TimeResponse;

/// What a tuning figure draws (degrees).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuningData {
    /// Figure title.
    pub title: String,
    /// Intersample heading with the tuned weights, then with the reference weights.
    pub heading: [Series; 2],
    /// The set point and the settling band (ψ* and ψ* ± band) over the run.
    pub band: [Series; 3],
    /// Bias staircases, tuned then reference.
    pub bias: [Series; 2],
    /// ±B when a bias limit is imposed.
    pub bias_limit: Option<[Series; 2]>,
}

const BUCKETS: usize = 500;

impl TuningData {
    /// The figure data of two step responses to the same set point.
    pub fn new(
        title: impl Into<String>,
        tuned: &TimeResponse,
        reference: &TimeResponse,
        labels: [&str; 2],
        band: f64,
        bias_limit_deg: Option<f64>,
    ) -> Self {
        let heading = |label: &str, r: &TimeResponse| {
            let deg: Vec<f64> = r.psi.iter().map(|p| p.to_degrees()).collect();
            let (x, y) = decimate(&r.t, &deg, BUCKETS);
            Series::new(format!("ψ(t), {label}"), x, y)
        };
        let t_end = tuned.t.last().copied().unwrap_or(0.0);
        let sp = tuned.setpoint.unwrap_or(0.0).to_degrees();
        let flat = |label: &str, v: f64| Series::new(label, vec![0.0, t_end], vec![v; 2]);
        let width = band * sp.abs();
        TuningData {
            title: title.into(),
            heading: [heading(labels[0], tuned), heading(labels[1], reference)],
            band: [
                flat("set point ψ*", sp),
                flat(&format!("ψ* + {}%", band * 100.0), sp + width),
                flat(&format!("ψ* − {}%", band * 100.0), sp - width),
            ],
            bias: [
                bias_staircase(&format!("β, {}", labels[0]), tuned),
                bias_staircase(&format!("β, {}", labels[1]), reference),
            ],
            bias_limit: bias_limit_deg.map(|b| [flat("+B", b), flat("−B", -b)]),
        }
    }
}

/// Draws the two-panel figure (1200 × 520 px) to `path`.
pub fn tuning_figure(data: &TuningData, path: &Path) -> FigureResult<()> {
    write_svg(path, (1200, 520), |root| {
        let (title, body) = root.split_vertically(36);
        title.titled(&data.title, (FONT, 20))?;
        let t_end = data.heading[0].x.last().copied().unwrap_or(1.0).max(1e-9);
        let x = 0.0..t_end;
        let (left, right) = body.split_horizontally(600);
        panel(
            &left,
            "Heading",
            x.clone(),
            "ψ [deg]",
            &[
                (&data.heading[0], palette::HEADING, Kind::Line),
                (&data.heading[1], palette::BIAS, Kind::Line),
                (&data.band[0], palette::TARGET, Kind::Dashed),
                (&data.band[1], palette::MODIFIED, Kind::Dashed),
                (&data.band[2], palette::MODIFIED, Kind::Dashed),
            ],
        )?;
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
