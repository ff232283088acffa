//! The uncertainty model: which parameters of the nominal vehicle, fins and fin position are
//! uncertain, how each is distributed, and reproducible samples of it.
//!
//! A parameter p is sampled as p = p₀ (1 + δ) (relative), except the fin position, which is
//! sampled as d_cg = d_cg₀ + δ (absolute, in metres: the paper's design points have
//! d_cg₀ = 0). Each Fourier vector (`f_c`, `f_b`, `m_c`, `m_b`) is scaled as a whole by one
//! factor 1 + δ.
//!
//! ```text
//! uniform:  δ ~ U(−h, h),                   h < 1 (relative) or ≤ 1 m (d_cg)
//! normal:   δ ~ N(0, σ²) truncated to |δ| ≤ 3σ,   σ ≤ 0.3 (relative) or ≤ 0.3 m (d_cg)
//! ```
//!
//! so a relative factor stays at least 0.1: no mass, inertia, speed or hydrodynamic
//! derivative changes sign. A draw whose vehicle [`Vehicle::model`] rejects (a mass matrix
//! that is not positive after added mass, or singular) is drawn again from the same stream,
//! at most [`MAX_DRAWS`] times.
//!
//! Reproducibility: the random stream of sample `i` is SplitMix64 started from a state
//! derived from (seed, i) alone, so a sample is the same whatever thread computes it and
//! however the indices are split across runs or machines.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fin::FinData;
use crate::vehicle::Vehicle;

pub use crate::sizing::MAX_DRAWS;
pub use crate::sizing::MAX_RELATIVE_SIGMA;
/// Truncation of a normal parameter, in σ.
pub const TRUNCATION_SIGMAS: f64 = 3.0;
pub use crate::sizing::MAX_DCG_WIDTH;

/// An uncertain parameter, by its study-file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Forward speed U.
    U,
    /// Mass m.
    Mass,
    /// Yaw inertia I_z.
    Iz,
    /// Centre of gravity x_G.
    Xg,
    /// Y_v̇.
    YVdot,
    /// Y_ṙ.
    YRdot,
    /// Y_v.
    YV,
    /// Y_r.
    YR,
    /// N_v̇.
    NVdot,
    /// N_ṙ.
    NRdot,
    /// N_v.
    NV,
    /// N_r.
    NR,
    /// The zero-bias force vector f_c, scaled as a whole.
    FC,
    /// The force vector per radian f_b, scaled as a whole.
    FB,
    /// The zero-bias moment vector m_c, scaled as a whole.
    MC,
    /// The moment vector per radian m_b, scaled as a whole.
    MB,
    /// Fin position d_cg (absolute offset in metres).
    DCg,
}

impl Param {
    /// Every parameter, in the order of the study-file documentation.
    pub const ALL: [Param; 17] = [
        Param::U,
        Param::Mass,
        Param::Iz,
        Param::Xg,
        Param::YVdot,
        Param::YRdot,
        Param::YV,
        Param::YR,
        Param::NVdot,
        Param::NRdot,
        Param::NV,
        Param::NR,
        Param::FC,
        Param::FB,
        Param::MC,
        Param::MB,
        Param::DCg,
    ];

    /// The study-file name.
    pub fn name(self) -> &'static str {
        match self {
            Param::U => "u",
            Param::Mass => "mass",
            Param::Iz => "iz",
            Param::Xg => "xg",
            Param::YVdot => "y_vdot",
            Param::YRdot => "y_rdot",
            Param::YV => "y_v",
            Param::YR => "y_r",
            Param::NVdot => "n_vdot",
            Param::NRdot => "n_rdot",
            Param::NV => "n_v",
            Param::NR => "n_r",
            Param::FC => "f_c",
            Param::FB => "f_b",
            Param::MC => "m_c",
            Param::MB => "m_b",
            Param::DCg => "d_cg",
        }
    }

    /// The parameter of a study-file name.
    pub fn parse(name: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == name)
    }

    /// True for d_cg, whose width is absolute \[m\]; every other width is relative.
    pub fn is_absolute(self) -> bool {
        self == Param::DCg
    }
}

/// How a parameter is distributed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on (1 ± width) (relative) or d_cg₀ ± width (absolute).
    Uniform,
    /// Normal with σ = width (relative or absolute), truncated at 3σ.
    Normal,
}

/// One uncertain parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Uncertain {
    /// Which parameter.
    pub param: Param,
    /// Its distribution.
    pub distribution: Distribution,
    /// Half-width (uniform) or σ (normal): relative, or in metres for d_cg.
    pub width: f64,
}

impl Uncertain {
    /// The interval δ can take: ±width (uniform) or ±3σ (normal).
    pub fn bound(&self) -> f64 {
        match self.distribution {
            Distribution::Uniform => self.width,
            Distribution::Normal => TRUNCATION_SIGMAS * self.width,
        }
    }
}

/// The uncertain parameters, each at most once; the order fixes the draws.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(transparent)]
pub struct Uncertainty(pub Vec<Uncertain>);

/// A perturbed design: the vehicle, fins and fin position of one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbed {
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Fin vectors.
    pub fins: FinData,
    /// Fin position \[m\].
    pub d_cg: f64,
}

pub use crate::stream::Stream;

impl Uncertainty {
    /// No uncertain parameter.
    pub fn none() -> Self {
        Uncertainty(Vec::new())
    }

    /// Checks each parameter once, widths in range; the message names the parameter.
    pub fn validate(&self) -> Result<()> {
        for (i, u) in self.0.iter().enumerate() {
            let name = u.param.name();
            if self.0[..i].iter().any(|v| v.param == u.param) {
                return Err(Error::invalid(
                    name,
                    "a second entry",
                    "each parameter may be uncertain only once",
                ));
            }
            let w = u.width;
            if !w.is_finite() || w < 0.0 {
                return Err(Error::invalid(
                    name,
                    w,
                    "the width must be a finite number ≥ 0",
                ));
            }
            let (limit, what) = match (u.param.is_absolute(), u.distribution) {
                (true, Distribution::Uniform) => (MAX_DCG_WIDTH, "half-width of d_cg [m]"),
                (true, Distribution::Normal) => (MAX_RELATIVE_SIGMA, "σ of d_cg [m]"),
                (false, Distribution::Uniform) => (1.0, "relative half-width"),
                (false, Distribution::Normal) => (MAX_RELATIVE_SIGMA, "relative σ"),
            };
            let over = match (u.param.is_absolute(), u.distribution) {
                (false, Distribution::Uniform) => w >= limit,
                _ => w > limit,
            };
            if over {
                return Err(Error::invalid(
                    name,
                    w,
                    format!(
                        "the {what} must be {} {limit}, so the parameter keeps its sign",
                        if matches!(
                            (u.param.is_absolute(), u.distribution),
                            (false, Distribution::Uniform)
                        ) {
                            "below"
                        } else {
                            "at most"
                        }
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The parameters, in order.
    pub fn params(&self) -> Vec<Param> {
        self.0.iter().map(|u| u.param).collect()
    }

    /// The offsets δ of sample `index` (one per parameter, in order) and how many draws it
    /// took to get a physical vehicle; an error when [`MAX_DRAWS`] did not.
    pub fn draw(
        &self,
        seed: u64,
        index: u64,
        vehicle: &Vehicle,
        fins: &FinData,
        d_cg: f64,
    ) -> Result<(Vec<f64>, u32)> {
        let mut s = Stream::new(seed, index);
        for attempt in 1..=MAX_DRAWS {
            let delta: Vec<f64> = self
                .0
                .iter()
                .map(|u| match u.distribution {
                    Distribution::Uniform => u.width * (2.0 * s.uniform() - 1.0),
                    Distribution::Normal => loop {
                        let z = s.normal();
                        if z.abs() <= TRUNCATION_SIGMAS {
                            break u.width * z;
                        }
                    },
                })
                .collect();
            if self.apply(&delta, vehicle, fins, d_cg).is_ok() {
                return Ok((delta, attempt));
            }
        }
        Err(Error::invalid(
            "uncertainty",
            format!("sample {index}"),
            format!("no physical vehicle in {MAX_DRAWS} draws; narrow the widths"),
        ))
    }

    /// The design perturbed by offsets `delta` (one per parameter, in order), checked
    /// physical by [`Vehicle::model`].
    pub fn apply(
        &self,
        delta: &[f64],
        vehicle: &Vehicle,
        fins: &FinData,
        d_cg: f64,
    ) -> Result<Perturbed> {
        let mut p = Perturbed {
            vehicle: vehicle.clone(),
            fins: fins.clone(),
            d_cg,
        };
        for (u, &d) in self.0.iter().zip(delta) {
            let f = 1.0 + d;
            let v = &mut p.vehicle;
            let scale = |x: &mut Vec<f64>| x.iter_mut().for_each(|c| *c *= f);
            match u.param {
                Param::U => v.u *= f,
                Param::Mass => v.mass *= f,
                Param::Iz => v.iz *= f,
                Param::Xg => v.xg *= f,
                Param::YVdot => v.y_vdot *= f,
                Param::YRdot => v.y_rdot *= f,
                Param::YV => v.y_v *= f,
                Param::YR => v.y_r *= f,
                Param::NVdot => v.n_vdot *= f,
                Param::NRdot => v.n_rdot *= f,
                Param::NV => v.n_v *= f,
                Param::NR => v.n_r *= f,
                Param::FC => scale(&mut p.fins.f_c),
                Param::FB => scale(&mut p.fins.f_b),
                Param::MC => scale(&mut p.fins.m_c),
                Param::MB => scale(&mut p.fins.m_b),
                Param::DCg => p.d_cg += d,
            }
        }
        p.vehicle.model()?;
        Ok(p)
    }

    /// Parses the command line's `NAME=W,NAME=W` for one distribution, appending; on an
    /// error nothing is appended.
    pub fn push_list(&mut self, distribution: Distribution, text: &str) -> Result<()> {
        let mut next = self.clone();
        for item in text.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, w) = item.split_once('=').ok_or_else(|| {
                Error::invalid(
                    "uncertainty",
                    format!("'{item}'"),
                    "expected NAME=WIDTH, e.g. y_v=0.1",
                )
            })?;
            let name = name.trim();
            let param = Param::parse(name).ok_or_else(|| {
                Error::invalid(
                    "uncertainty",
                    format!("'{name}'"),
                    format!(
                        "unknown parameter; one of {}",
                        Param::ALL.map(Param::name).join(", ")
                    ),
                )
            })?;
            let width: f64 = w.trim().parse().map_err(|_| {
                Error::invalid(name, format!("'{}'", w.trim()), "the width is not a number")
            })?;
            next.0.push(Uncertain {
                param,
                distribution,
                width,
            });
        }
        next.validate()?;
        *self = next;
        Ok(())
    }
}
