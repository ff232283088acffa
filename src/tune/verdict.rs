//! How a design is judged against the specs: each imposed spec's achieved value, its
//! normalized distance from the requirement, and whether it is met.
//!
//! A spec is an upper bound r on a figure a. It is **met** when
//! a ≤ r + [`MET_TOLERANCE`]·max(1, |r|): a figure exactly at its bound counts as met, and
//! so does one above it by rounding only. Its normalized violation is (a − r)/scale, with the
//! scale r for the settling time and max |β|, max(U, band·|ψ*|) for the wrong-way swing and
//! 1 − R for the pole radius; ≤ 0 where met, and the distance to go where not. A heading that
//! never settles within the horizon has the violation of settling at the end of the run plus
//! one. The largest violation over the imposed specs is the design's merit (lower is
//! better; −m: every spec met with margin m), the one number every stage of the tuner and
//! the brute-force comparison rank designs by.

use super::TuneSpecs;
use crate::sim::step::StepFigures;

/// Relative tolerance of the met comparison a ≤ r + tol·max(1, |r|).
pub const MET_TOLERANCE: f64 = 1e-9;

/// The figures a spec can bound, as a design achieves them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Achieved {
    pub(super) settling_time: Option<f64>,
    pub(super) max_bias_deg: f64,
    pub(super) wrong_way_deg: f64,
    pub(super) radius: f64,
    /// Largest |ψ − ψ*| from the settling spec's time on \[deg\], where known.
    pub(super) after_settle_deg: Option<f64>,
    pub(super) phase_margin_deg: Option<f64>,
    pub(super) disk_margin: Option<f64>,
}

impl Achieved {
    pub(super) fn new(figures: &StepFigures, radius: f64) -> Self {
        Achieved {
            settling_time: figures.settling_time,
            max_bias_deg: figures.max_abs_bias_deg,
            wrong_way_deg: figures.wrong_way_deg,
            radius,
            after_settle_deg: None,
            phase_margin_deg: None,
            disk_margin: None,
        }
    }

    /// With the loop margins of the design (judged by the `min_*` margin specs).
    pub(super) fn with_margins(mut self, m: &crate::margins::Margins) -> Self {
        self.phase_margin_deg = m.phase_margin_deg;
        self.disk_margin = Some(m.disk_margin);
        self
    }

    /// With the largest |ψ − ψ*| at the output points from time `from` on.
    pub(super) fn with_tail(
        mut self,
        t: &[f64],
        psi: &[f64],
        setpoint_deg: f64,
        from: f64,
    ) -> Self {
        let sp = setpoint_deg.to_radians();
        let dev = t
            .iter()
            .zip(psi)
            .filter(|(t, _)| **t >= from - 1e-12)
            .fold(0.0f64, |m, (_, p)| m.max((p - sp).abs()));
        self.after_settle_deg = Some(dev.to_degrees());
        self
    }
}

/// One imposed spec judged: name, requirement, achieved value, normalized violation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Judgement {
    pub(super) spec: &'static str,
    pub(super) required: f64,
    pub(super) achieved: Option<f64>,
    pub(super) violation: f64,
    pub(super) met: bool,
}

/// Whether `achieved` meets the upper bound `required` (see the module docs).
pub(super) fn meets(achieved: f64, required: f64) -> bool {
    achieved <= required + MET_TOLERANCE * required.abs().max(1.0)
}

/// Every imposed spec judged, in the order of [`super::SpecReport::entries`]; `duration` is
/// the simulated horizon.
pub(super) fn judge(specs: &TuneSpecs, duration: f64, a: &Achieved) -> Vec<Judgement> {
    let band_deg = specs.band * specs.step_deg.abs();
    let one = |spec, required: f64, achieved: Option<f64>, scale: f64, never: f64| Judgement {
        spec,
        required,
        achieved,
        violation: achieved.map_or(never, |v| (v - required) / scale),
        met: achieved.is_some_and(|v| meets(v, required)),
    };
    let mut out = Vec::with_capacity(4);
    if let Some(t) = specs.settle_s {
        let mut j = one("settle_s", t, a.settling_time, t, (duration - t) / t + 1.0);
        // Met: the margin is also how deep in the band the heading stays from T on.
        if j.met
            && let Some(d) = a.after_settle_deg
        {
            j.violation = j.violation.max((d - band_deg) / band_deg);
        }
        out.push(j);
    }
    if let Some(b) = specs.max_bias_deg {
        out.push(one("max_bias_deg", b, Some(a.max_bias_deg), b, 0.0));
    }
    if let Some(u) = specs.max_undershoot_deg {
        let scale = u.max(band_deg);
        out.push(one(
            "max_undershoot_deg",
            u,
            Some(a.wrong_way_deg),
            scale,
            0.0,
        ));
    }
    if let Some(r) = specs.pole_radius {
        out.push(one("pole_radius", r, Some(a.radius), 1.0 - r, 0.0));
    }
    // Lower bounds on the loop margins: the violation is (required − achieved)/required.
    let at_least = |spec, required: f64, achieved: Option<f64>| Judgement {
        spec,
        required,
        achieved,
        violation: achieved.map_or(1.0, |v| (required - v) / required.abs().max(1e-12)),
        met: achieved.is_some_and(|v| meets(required, v)),
    };
    if let Some(p) = specs.min_phase_margin_deg {
        out.push(at_least("min_phase_margin_deg", p, a.phase_margin_deg));
    }
    if let Some(d) = specs.min_disk_margin {
        out.push(at_least("min_disk_margin", d, a.disk_margin));
    }
    out
}

/// A design's standing: all met first, then the largest normalized violation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Merit {
    pub(super) met: bool,
    pub(super) worst: f64,
}

impl Merit {
    pub(super) fn of(judged: &[Judgement]) -> Self {
        Merit {
            met: judged.iter().all(|j| j.met),
            worst: judged
                .iter()
                .map(|j| j.violation)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// No design at all (no stabilizing Riccati solution).
    pub(super) const NONE: Merit = Merit {
        met: false,
        worst: f64::INFINITY,
    };

    /// The ranking: met before not met, then the smaller largest violation.
    pub(super) fn cmp(&self, other: &Merit) -> std::cmp::Ordering {
        other
            .met
            .cmp(&self.met)
            .then(self.worst.total_cmp(&other.worst))
    }
}
