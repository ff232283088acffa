//! The results of a sweep study: the maps, the boundary, the trajectories and the
//! trade-off curves, as plain numbers that serialize both ways; their checks when read back.

use super::*;

use serde::{Deserialize, Serialize};

use crate::analysis::Cx;
pub use crate::study::fields::Axis;
use crate::study::fields::{FieldError, at_least_one};
use crate::sweep::{BoundaryPoint, SweepSummary};

/// Everything the atlas report shows, as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SweepResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// Frequencies of the maps \[Hz\].
    pub freq: Vec<f64>,
    /// Fin positions of the maps \[m\].
    pub d_cg: Vec<f64>,
    /// One map per n_s.
    pub maps: Vec<ZeroMap>,
    /// Counts over the map points.
    pub summary: SweepSummary,
    /// Zeros as d_cg varies, one trajectory per frequency.
    pub trajectories_dcg: Vec<Trajectory>,
    /// Zeros as the frequency varies, one trajectory per d_cg.
    pub trajectories_freq: Vec<Trajectory>,
    /// n_s of the trajectories and gain curves.
    pub trajectory_n_s: u32,
    /// The n_s trade-off.
    pub tradeoff: Tradeoff,
    /// The paper's design points.
    pub paper_points: Vec<PaperPoint>,
    /// Loop margins of the LQR loop (broken at β) over the map, one per n_s.
    #[serde(default)]
    pub margin_maps: Vec<MarginMap>,
    /// The output-feedback design the feedback maps are of.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feedback: Option<crate::feedback::FeedbackSpec>,
    /// Margins of the LQR loop with the Kalman filter in it (L_LQG at β), one per n_s.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub feedback_margin_maps: Vec<MarginMap>,
}

/// The LQR loop's margins, L(z) = K_a (zI − A_a)⁻¹ B_a broken at the fin input β, over
/// (f, d_cg) at one n_s (`None` where there is no stabilizing LQR design or no gain crossover).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct MarginMap {
    /// n_s.
    pub n_s: u32,
    /// Symmetric disk margin α, one row per frequency, one column per d_cg.
    pub disk_margin: Vec<Vec<Option<f64>>>,
    /// Phase margin \[deg\], one row per frequency, one column per d_cg.
    pub phase_margin_deg: Vec<Vec<Option<f64>>>,
    /// The largest disk margin over the map and where: (α, f \[Hz\], d_cg \[m\]).
    pub best_disk_margin: Option<[f64; 3]>,
    /// Fraction of the map's points with a stabilizing design whose phase margin exceeds 30°.
    pub phase_margin_over_30: f64,
}

/// Largest zero modulus over (f, d_cg) at one n_s, with the located boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZeroMap {
    /// n_s.
    pub n_s: u32,
    /// max |z|, one row per frequency, one column per d_cg.
    pub max_modulus: Vec<Vec<f64>>,
    /// Points where the largest zero crosses |z| = 1.
    pub boundary: Vec<BoundaryPoint>,
    /// Fraction of the map that is nonminimum phase.
    pub nonminimum_fraction: f64,
    /// Points of the map without a stabilizing LQR solution.
    pub failed: usize,
    /// Largest ||z| − 1| over the located boundary points.
    pub boundary_error: f64,
    /// Boundary points where the crossing zero is on the z = −1 side.
    pub crossings_negative: usize,
    /// Boundary points where the crossing zero is on the z = +1 side.
    pub crossings_positive: usize,
    /// Where the unstable open-loop mode becomes unreachable from β, per frequency of the
    /// boundary grid ([`crate::reachability`]).
    pub stabilizability: Vec<StabilizabilityPoint>,
    /// Map cells with d_cg ≥ 0 (fins at or forward of the cg).
    pub forward_cells: usize,
    /// Of those, the minimum-phase ones (max |z| < 1).
    pub forward_minimum_phase: usize,
    /// Lowest and highest frequency of a minimum-phase cell with d_cg ≥ 0 \[Hz\].
    pub forward_minimum_phase_freq: Option<[f64; 2]>,
    /// Largest d_cg of a minimum-phase cell \[m\].
    pub forward_minimum_phase_max_d_cg: Option<f64>,
}

/// The stabilizability line at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StabilizabilityPoint {
    /// f \[Hz\].
    pub freq_hz: f64,
    /// The d_cg in the map's range where the unstable mode cannot be reached from β \[m\]
    /// (`None`: nowhere in the range).
    pub unreachable_d_cg_m: Option<f64>,
}

/// One of the paper's design points (n_s = 4), as the atlas sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PaperPoint {
    /// f \[Hz\].
    pub freq_hz: f64,
    /// d_cg \[m\].
    pub d_cg_m: f64,
    /// n_s.
    pub n_s: u32,
    /// Largest zero modulus there.
    pub max_zero_modulus: f64,
    /// Where the unstable mode becomes unreachable at this frequency and n_s \[m\].
    pub unreachable_d_cg_m: Option<f64>,
}

/// The paper's four design points (f \[Hz\], d_cg \[m\]), all at n_s = 4.
pub const PAPER_POINTS: [(f64, f64); 4] = [(8.0, 0.0), (8.0, 0.15), (6.0, 0.0), (6.0, 0.15)];

/// The parameter a trajectory varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// Fin position d_cg, at a fixed frequency.
    DCg,
    /// Fin frequency f, at a fixed d_cg.
    Freq,
}

/// Zeros, gains and closed-loop spectral radius along one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Trajectory {
    /// What varies.
    pub parameter: Parameter,
    /// The value of the other parameter, held fixed (d_cg \[m\] or f \[Hz\]).
    pub fixed: f64,
    /// Its values.
    pub values: Vec<f64>,
    /// Zeros at each value.
    pub zeros: Vec<Vec<Cx>>,
    /// K at each value (None where the DARE has no stabilizing solution).
    pub gain: Vec<Option<[f64; 4]>>,
    /// Closed-loop spectral radius at each value.
    pub spectral_radius: Vec<Option<f64>>,
}

/// Switching rate against intersample ripple at one design point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Tradeoff {
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s values.
    pub n_s: Vec<u32>,
    /// Sample period T* \[s\].
    pub period: Vec<f64>,
    /// ±2 % settling time of the intersample heading \[s\].
    pub settling_time: Vec<Option<f64>>,
    /// max |β| \[deg\].
    pub max_abs_bias_deg: Vec<Option<f64>>,
    /// Steady-state heading ripple, peak to peak \[deg\].
    pub ripple_deg: Vec<Option<f64>>,
    /// Wrong-way swing \[deg\].
    pub wrong_way_deg: Vec<Option<f64>>,
    /// Largest intersample deviation from the sampled line \[deg\].
    pub intersample_deg: Vec<Option<f64>>,
    /// Phase margin of the LQR loop broken at β \[deg\].
    #[serde(default)]
    pub phase_margin_deg: Vec<Option<f64>>,
    /// Symmetric disk margin α of the LQR loop.
    #[serde(default)]
    pub disk_margin: Vec<Option<f64>>,
    /// Delay margin of the LQR loop \[s\].
    #[serde(default)]
    pub delay_margin_s: Vec<Option<f64>>,
    /// Peak of |S| of the LQR loop.
    #[serde(default)]
    pub sensitivity_peak: Vec<Option<f64>>,
}

impl SweepResults {
    /// Checks results read from a file anyone may have edited (`bauv redraw`): the name, the
    /// axes within the study limits, every map over (f, d_cg) of the axes' shape, every
    /// trajectory and the trade-off with one entry per swept value, each n_s map once.
    pub fn validate(&self) -> Result<(), FieldError> {
        use crate::study::fields::{check_name, length, shape};
        check_name("name", &self.name)?;
        let (nf, nd) = (self.freq.len(), self.d_cg.len());
        for (path, n) in [("freq", nf), ("d_cg", nd)] {
            if n == 0 || n > MAX_AXIS {
                return Err(FieldError::bad(
                    path,
                    format!("an axis of {n} values"),
                    &format!("must hold 1 to {MAX_AXIS} values"),
                ));
            }
        }
        if self.maps.len() > MAX_AXIS || self.margin_maps.len() > MAX_AXIS {
            return Err(FieldError::bad(
                "maps",
                format!("{} maps", self.maps.len().max(self.margin_maps.len())),
                &format!("at most {MAX_AXIS}"),
            ));
        }
        for (i, m) in self.maps.iter().enumerate() {
            at_least_one(&format!("maps[{i}].n_s"), m.n_s)?;
            if self.maps[..i].iter().any(|o| o.n_s == m.n_s) {
                return Err(FieldError::bad(
                    &format!("maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(&format!("maps[{i}].max_modulus"), &m.max_modulus, nf, nd)?;
        }
        if self.feedback_margin_maps.len() > MAX_AXIS {
            return Err(FieldError::bad(
                "feedback_margin_maps",
                format!("{} maps", self.feedback_margin_maps.len()),
                &format!("at most {MAX_AXIS} maps"),
            ));
        }
        for (i, m) in self.feedback_margin_maps.iter().enumerate() {
            at_least_one(&format!("feedback_margin_maps[{i}].n_s"), m.n_s)?;
            if self.feedback_margin_maps[..i]
                .iter()
                .any(|o| o.n_s == m.n_s)
            {
                return Err(FieldError::bad(
                    &format!("feedback_margin_maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(
                &format!("feedback_margin_maps[{i}].disk_margin"),
                &m.disk_margin,
                nf,
                nd,
            )?;
            shape(
                &format!("feedback_margin_maps[{i}].phase_margin_deg"),
                &m.phase_margin_deg,
                nf,
                nd,
            )?;
        }
        for (i, m) in self.margin_maps.iter().enumerate() {
            at_least_one(&format!("margin_maps[{i}].n_s"), m.n_s)?;
            if self.margin_maps[..i].iter().any(|o| o.n_s == m.n_s) {
                return Err(FieldError::bad(
                    &format!("margin_maps[{i}].n_s"),
                    m.n_s,
                    "is mapped twice",
                ));
            }
            shape(
                &format!("margin_maps[{i}].disk_margin"),
                &m.disk_margin,
                nf,
                nd,
            )?;
            shape(
                &format!("margin_maps[{i}].phase_margin_deg"),
                &m.phase_margin_deg,
                nf,
                nd,
            )?;
        }
        for (name, list) in [
            ("trajectories_dcg", &self.trajectories_dcg),
            ("trajectories_freq", &self.trajectories_freq),
        ] {
            for (i, t) in list.iter().enumerate() {
                let n = t.values.len();
                if n > MAX_AXIS {
                    return Err(FieldError::bad(
                        &format!("{name}[{i}].values"),
                        format!("{n} values"),
                        &format!("at most {MAX_AXIS}"),
                    ));
                }
                length(&format!("{name}[{i}].zeros"), t.zeros.len(), n)?;
                length(&format!("{name}[{i}].gain"), t.gain.len(), n)?;
                length(
                    &format!("{name}[{i}].spectral_radius"),
                    t.spectral_radius.len(),
                    n,
                )?;
            }
        }
        let t = &self.tradeoff;
        let n = t.n_s.len();
        for (name, len) in [
            ("period", t.period.len()),
            ("settling_time", t.settling_time.len()),
            ("max_abs_bias_deg", t.max_abs_bias_deg.len()),
            ("ripple_deg", t.ripple_deg.len()),
            ("wrong_way_deg", t.wrong_way_deg.len()),
            ("intersample_deg", t.intersample_deg.len()),
        ] {
            length(&format!("tradeoff.{name}"), len, n)?;
        }
        // The margins may be absent (results stored before they were added): empty or whole.
        for (name, len) in [
            ("phase_margin_deg", t.phase_margin_deg.len()),
            ("disk_margin", t.disk_margin.len()),
            ("delay_margin_s", t.delay_margin_s.len()),
            ("sensitivity_peak", t.sensitivity_peak.len()),
        ] {
            if len != 0 {
                length(&format!("tradeoff.{name}"), len, n)?;
            }
        }
        Ok(())
    }
}
