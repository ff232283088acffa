//! One design point: discretization, zeros, LQR gain, closed-loop poles and C_a, as typed
//! results ([`DesignPoint`]) and as plain serializable data ([`DesignSummary`]).
//!
//! The summary carries the loop margins ([`crate::margins`]) of both controllers, each loop
//! broken at the fin input β: `margins` is the optimal controller's loop
//! L(z) = K_a (zI − A_a)⁻¹ B_a (`null` without a stabilizing design), and `inverse.margins`
//! the inverse controller's state-feedback loop L(z) = K (zI − A_d)⁻¹ B_d (`null` without an
//! inverse design).

pub mod json;

use nalgebra::Complex;
use serde::{Deserialize, Serialize};

use crate::control::{inverse, lqr};
use crate::discretize::{DiscreteModel, PeriodMap};
use crate::error::Result;
use crate::fin::FinData;
use crate::margins::{self, Margins};
use crate::riccati::DareFailure;
use crate::transfer::{PulseTransfer, ZeroKind, ZeroLocation};
use crate::vehicle::{Vehicle, YawModel};

/// What defines a design point. Defaults are the paper's (8 Hz, d_cg = 0, n_s = 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct DesignSpec {
    /// Vehicle parameters.
    pub vehicle: Vehicle,
    /// Fin Fourier data.
    pub fins: FinData,
    /// Fin frequency f \[Hz\].
    pub freq: f64,
    /// Fin position d_cg \[m\].
    pub d_cg: f64,
    /// Fin periods per sample, n_s.
    pub n_s: u32,
    /// LQR weights.
    pub weights: lqr::LqrWeights,
    /// Tracking-error polynomial \[p_{r−1}, …, p₀\]; empty = deadbeat.
    pub tracking: Vec<f64>,
}

impl Default for DesignSpec {
    fn default() -> Self {
        DesignSpec {
            vehicle: Vehicle::default(),
            fins: FinData::default(),
            freq: 8.0,
            d_cg: 0.0,
            n_s: 4,
            weights: lqr::LqrWeights::default(),
            tracking: Vec::new(),
        }
    }
}

/// Typed results at one design point.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// The discrete model.
    pub model: DiscreteModel,
    /// G(z).
    pub transfer: PulseTransfer,
    /// The LQR design, or why there is none.
    pub lqr: std::result::Result<lqr::LqrDesign, DareFailure>,
    /// The inverse design, or why there is none.
    pub inverse: std::result::Result<inverse::InverseDesign, inverse::InverseFailure>,
}

crate::discretize::has_operating_point!(DesignSpec);

impl DesignSpec {
    /// Validates the spec and analyses the design point.
    pub fn analyze(&self) -> Result<DesignPoint> {
        self.weights.validate()?;
        let plant = self.vehicle.model()?;
        let map = PeriodMap::new(&plant, &self.fins, self.freq)?;
        let model = map.discrete(self.n_s, self.d_cg)?;
        Ok(analyze_model(&model, &self.weights, &self.tracking))
    }

    /// The continuous model of the vehicle.
    pub fn plant(&self) -> Result<YawModel> {
        self.vehicle.model()
    }
}

/// Analyses a discrete model (no validation; for sweeps and callers holding a model).
pub fn analyze_model(
    model: &DiscreteModel,
    weights: &lqr::LqrWeights,
    tracking: &[f64],
) -> DesignPoint {
    let transfer = PulseTransfer::new(model);
    let lqr = lqr::design(model, weights);
    let inverse = inverse::design(model, &transfer, tracking);
    DesignPoint {
        model: *model,
        transfer,
        lqr,
        inverse,
    }
}

/// A complex number as `{"re": .., "im": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Cx {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<Complex<f64>> for Cx {
    fn from(z: Complex<f64>) -> Self {
        Cx { re: z.re, im: z.im }
    }
}

fn cxs(v: &[Complex<f64>]) -> Vec<Cx> {
    v.iter().map(|&z| z.into()).collect()
}

/// A zero with its classification.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZeroInfo {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// |z|.
    pub modulus: f64,
    /// Inside, on or outside the unit circle, or undecided within its error bound.
    pub location: ZeroLocation,
    /// First-order error bound of the zero (absolute).
    pub error_bound: f64,
    /// Negative real, positive real or complex pair.
    pub kind: ZeroKind,
}

/// A_d, B_d, d as nested lists.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DiscreteSummary {
    /// A_d, row by row.
    pub a: [[f64; 3]; 3],
    /// B_d.
    pub b: [f64; 3],
    /// d.
    pub d: [f64; 3],
}

/// LQR results as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LqrSummary {
    /// `stabilizing` or `no_stabilizing_solution`.
    pub status: String,
    /// Why there is no solution.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Diagonal of Q.
    pub q: [f64; 4],
    /// μ.
    pub mu: f64,
    /// K (β = −K x_a).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gain: Option<[f64; 4]>,
    /// Eigenvalues of A_a − B_a K.
    pub closed_loop_poles: Vec<Cx>,
    /// Largest closed-loop pole modulus.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spectral_radius: Option<f64>,
    /// Relative Riccati residual.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub riccati_residual: Option<f64>,
    /// κ_K, the gain's relative condition number for componentwise relative perturbations
    /// of A_a, B_a, Q and μ ([`crate::riccati::gain_condition`]): κ_K·ε is the error the
    /// rounding of the data alone leaves in K.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_condition: Option<f64>,
    /// Bound on ‖K − K_exact‖/‖K‖: the careful path's a posteriori estimate where it ran,
    /// otherwise κ_K times the backward error (at least κ_K·ε).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_error_bound: Option<f64>,
}

/// A design's status is `stabilizing_uncertain` instead of `stabilizing` when the bound on
/// its gain's relative error exceeds both this and 100 κ_K ε (a small multiple of what the
/// data's rounding alone leaves).
pub const UNCERTAIN_GAIN_ERROR: f64 = 1e-10;

/// Inverse-design results as plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct InverseSummary {
    /// `ok` or the failure status.
    pub status: String,
    /// Why there is no design.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Zeros replaced by (1 − z_u).
    pub removed_zeros: Vec<Cx>,
    /// Zeros kept.
    pub kept_zeros: Vec<Cx>,
    /// C_a.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_a: Option<[f64; 3]>,
    /// Relative degree of G_a.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_degree: Option<usize>,
    /// Tracking polynomial \[p_{r−1}, …, p₀\].
    pub tracking: Vec<f64>,
    /// Margins of the state-feedback part β = −K x of the law, broken at β (see
    /// [`margins::of_inverse`]).
    pub margins: Option<Margins>,
    /// The sampled-data delay margin of that loop ([`margins::SampledDelayMargin`]; `analyze`
    /// fills it, from the continuous plant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_delay_margin: Option<margins::SampledDelayMargin>,
}

/// Everything about a design point as plain data (the `analyze --json` object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DesignSummary {
    /// f \[Hz\].
    pub freq: f64,
    /// d_cg \[m\].
    pub d_cg: f64,
    /// n_s.
    pub n_s: u32,
    /// T* \[s\].
    pub sample_period_s: f64,
    /// A_d, B_d, d.
    pub discrete: DiscreteSummary,
    /// Numerator of G(z), descending.
    pub numerator: Vec<f64>,
    /// Denominator of G(z), descending, monic.
    pub denominator: [f64; 4],
    /// Zeros of G(z), largest modulus first.
    pub zeros: Vec<ZeroInfo>,
    /// Poles of G(z) (eigenvalues of A_d).
    pub poles: Vec<Cx>,
    /// True when some zero is on or outside the unit circle, or undecided.
    pub nonminimum_phase: bool,
    /// `minimum_phase`, `nonminimum_phase`, or `undecided` (a zero within its error bound
    /// of the unit circle, with every other zero inside).
    pub phase_verdict: String,
    /// LQR results.
    pub lqr: LqrSummary,
    /// Inverse-design results.
    pub inverse: InverseSummary,
    /// Margins of the optimal controller's loop broken at β, L(z) = K_a (zI − A_a)⁻¹ B_a
    /// (see [`margins::of_lqr`]); `None` without a stabilizing design.
    pub margins: Option<Margins>,
    /// The sampled-data delay margin of that loop: the actuator delay at which it loses
    /// stability, the fin forcing inside the sample included ([`margins::DelayedLoop`];
    /// `analyze` fills it, from the continuous plant).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampled_delay_margin: Option<margins::SampledDelayMargin>,
    /// Where the unstable mode becomes unreachable from β, when it is near this design point
    /// ([`crate::reachability`]); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stabilizability: Option<crate::reachability::Stabilizability>,
}

impl DesignPoint {
    /// Margins of the optimal controller's loop, broken at β ([`margins::of_lqr`]).
    pub fn lqr_margins(&self) -> Option<Margins> {
        self.lqr
            .as_ref()
            .ok()
            .map(|d| margins::of_lqr(d, &self.model))
    }

    /// Margins of the inverse controller's state-feedback loop ([`margins::of_inverse`]).
    pub fn inverse_margins(&self) -> Option<Margins> {
        self.inverse
            .as_ref()
            .ok()
            .map(|d| margins::of_inverse(d, &self.model))
    }

    /// Fills the sampled-data delay margins of both loops into `summary` (a summary of this
    /// point), as `sampled_delay_margin` and as each loop's `margins.delay_margin_s`: they need
    /// the continuous plant and the fins ([`margins::DelayedLoop`]). Not for an LQR loop too
    /// close to the unit circle for double precision ([`margins::Unavailable::Unresolved`]):
    /// the delayed loop at zero delay is that same loop.
    pub fn add_sampled_delay_margins(
        &self,
        summary: &mut DesignSummary,
        plant: &YawModel,
        fins: &crate::fin::FinData,
    ) {
        let unresolved = matches!(
            summary.margins.and_then(|m| m.unavailable),
            Some(margins::Unavailable::Unresolved { .. })
        );
        if let Ok(d) = &self.lqr
            && !unresolved
        {
            let ideal = summary.margins.and_then(|m| m.pm_over_crossover_samples);
            summary.sampled_delay_margin =
                margins::DelayedLoop::lqr(plant, fins, &self.model, d).margin(ideal);
            summary.margins = summary
                .margins
                .map(|m| m.with_sampled_delay(summary.sampled_delay_margin.as_ref()));
        }
        if let Ok(d) = &self.inverse {
            let ideal = summary
                .inverse
                .margins
                .and_then(|m| m.pm_over_crossover_samples);
            summary.inverse.sampled_delay_margin =
                margins::DelayedLoop::inverse(plant, fins, &self.model, d).margin(ideal);
            summary.inverse.margins = summary
                .inverse
                .margins
                .map(|m| m.with_sampled_delay(summary.inverse.sampled_delay_margin.as_ref()));
        }
    }

    /// Plain-data view.
    pub fn summary(&self, weights: &lqr::LqrWeights) -> DesignSummary {
        let m = &self.model;
        let row = |i: usize| [m.A_d[(i, 0)], m.A_d[(i, 1)], m.A_d[(i, 2)]];
        let v3 = |v: &nalgebra::Vector3<f64>| [v[0], v[1], v[2]];
        let lqr = match &self.lqr {
            Ok(d) => {
                let condition = d.gain_condition(m);
                // The careful path measured its own error; the data's rounding leaves κ_K·ε
                // whatever the method. The fast path's answer has a small residual: κ_K
                // times it, or the residual amplified by the closed-loop Stein operator
                // (at least 1/(1 − ρ²)) where that is larger.
                let bound = match d.gain_error {
                    Some(e) => Some(e.max(condition.unwrap_or(0.0) * f64::EPSILON)),
                    None => condition.map(|k| {
                        let res = d.riccati_residual.max(f64::EPSILON);
                        let rho = d.spectral_radius();
                        (k * res).max(res / (1.0 - rho * rho))
                    }),
                };
                let floor =
                    UNCERTAIN_GAIN_ERROR.max(100.0 * condition.unwrap_or(0.0) * f64::EPSILON);
                let uncertain = bound.is_none_or(|b| b > floor);
                LqrSummary {
                    status: if uncertain {
                        "stabilizing_uncertain"
                    } else {
                        "stabilizing"
                    }
                    .into(),
                    reason: None,
                    q: weights.q,
                    mu: weights.mu,
                    gain: Some([d.gain[0], d.gain[1], d.gain[2], d.gain[3]]),
                    closed_loop_poles: cxs(&d.closed_loop_poles),
                    spectral_radius: Some(d.spectral_radius()),
                    riccati_residual: Some(d.riccati_residual),
                    gain_condition: condition,
                    gain_error_bound: bound,
                }
            }
            Err(e) => LqrSummary {
                status: "no_stabilizing_solution".into(),
                reason: Some(e.to_string()),
                q: weights.q,
                mu: weights.mu,
                gain: None,
                closed_loop_poles: Vec::new(),
                spectral_radius: None,
                riccati_residual: None,
                gain_condition: None,
                gain_error_bound: None,
            },
        };
        let inverse = match &self.inverse {
            Ok(d) => InverseSummary {
                status: "ok".into(),
                reason: None,
                removed_zeros: cxs(&d.removed_zeros),
                kept_zeros: cxs(&d.kept_zeros),
                c_a: Some([d.c_a[0], d.c_a[1], d.c_a[2]]),
                relative_degree: Some(d.relative_degree),
                tracking: d.tracking.clone(),
                margins: Some(margins::of_inverse(d, m)),
                sampled_delay_margin: None,
            },
            Err(e) => InverseSummary {
                status: "failed".into(),
                reason: Some(e.to_string()),
                removed_zeros: Vec::new(),
                kept_zeros: Vec::new(),
                c_a: None,
                relative_degree: None,
                tracking: Vec::new(),
                margins: None,
                sampled_delay_margin: None,
            },
        };
        DesignSummary {
            freq: m.freq,
            d_cg: m.d_cg,
            n_s: m.n_s,
            sample_period_s: m.period,
            discrete: DiscreteSummary {
                a: [row(0), row(1), row(2)],
                b: v3(&m.B_d),
                d: v3(&m.d),
            },
            numerator: self.transfer.numerator.clone(),
            denominator: self.transfer.denominator,
            zeros: self
                .transfer
                .zeros
                .iter()
                .zip(self.transfer.locations())
                .zip(&self.transfer.zero_bounds)
                .map(|((&z, location), &bound)| ZeroInfo {
                    re: z.re,
                    im: z.im,
                    modulus: z.norm(),
                    location,
                    error_bound: if bound.is_finite() { bound } else { f64::MAX },
                    kind: ZeroKind::of(z),
                })
                .collect(),
            poles: cxs(&self.transfer.poles),
            nonminimum_phase: !self.transfer.is_minimum_phase(),
            phase_verdict: {
                let locs = self.transfer.locations();
                if locs.iter().all(|&l| l == ZeroLocation::Inside) {
                    "minimum_phase"
                } else if locs
                    .iter()
                    .any(|&l| l == ZeroLocation::Outside || l == ZeroLocation::OnCircle)
                {
                    "nonminimum_phase"
                } else {
                    "undecided"
                }
                .to_string()
            },
            lqr,
            inverse,
            margins: self.lqr_margins(),
            stabilizability: None,
            sampled_delay_margin: None,
        }
    }
}
