//! What an export study stores: the controller's numbers exactly (as the text of
//! `controller.json` and `vectors.csv`, which the store does not round, so that the C files a
//! redraw writes are the computed ones to the bit), the schedule's verification, and the
//! deviations of the double and float builds from bauv's biases; with their checks when read
//! back.

use serde::{Deserialize, Serialize};

use super::spec::ExportEntry;
use crate::control::kalman::Measurement;
use crate::export::check::Deviation;
use crate::export::verify::Verification;
use crate::export::{ControllerData, MAX_SCHEDULE_NODES, MAX_VERIFY_POINTS, output_names};
use crate::study::fields::{FieldError, check_name};

/// The largest `controller_json` read back \[bytes\].
pub const MAX_CONTROLLER_JSON_BYTES: usize = 1 << 20;
/// The largest `vectors_csv` read back \[bytes\].
pub const MAX_VECTORS_CSV_BYTES: usize = 32 << 20;

/// The results of an export study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ExportResults {
    /// Study name.
    pub name: String,
    /// Report title.
    pub title: String,
    /// The study's entry, as given.
    pub entry: ExportEntry,
    /// `controller.json`, exact.
    pub controller_json: String,
    /// `vectors.csv`, exact.
    pub vectors_csv: String,
    /// The schedule's verification (`None` without a schedule).
    pub verification: Option<Verification>,
    /// `check.c`'s figures for the double build (computed in Rust, operation for operation).
    pub double: Deviation,
    /// The same for the float build.
    pub float: Deviation,
    /// Largest |β| of bauv's step run \[deg\].
    pub step_max_bias_deg: f64,
    /// Largest |β| of bauv's noisy run \[deg\].
    pub noisy_max_bias_deg: f64,
}

impl ExportResults {
    /// The controller, parsed.
    pub fn controller(&self) -> Result<ControllerData, FieldError> {
        if self.controller_json.len() > MAX_CONTROLLER_JSON_BYTES {
            return Err(FieldError::bad(
                "controller_json",
                format!("{} bytes", self.controller_json.len()),
                &format!("at most {MAX_CONTROLLER_JSON_BYTES} bytes"),
            ));
        }
        let de = &mut serde_json::Deserializer::from_str(&self.controller_json);
        serde_path_to_error::deserialize(de).map_err(|e| FieldError {
            path: format!("controller_json: {}", e.path()),
            message: crate::error::printable(&e.into_inner().to_string()),
        })
    }

    /// The rows of `vectors_csv` as (run, numbers).
    pub fn vector_rows(&self) -> Vec<(&str, Vec<f64>)> {
        self.vectors_csv
            .lines()
            .skip(1)
            .filter_map(|l| {
                let mut it = l.split(',');
                let run = it.next()?;
                Some((run, it.map(|v| v.parse().unwrap_or(f64::NAN)).collect()))
            })
            .collect()
    }

    /// Checks results read back from a file anyone may have edited.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_name("name", &self.name)?;
        let c = self.controller()?;
        let p = "controller_json";
        let bad =
            |field: &str, v: String, why: &str| FieldError::bad(&format!("{p}.{field}"), v, why);
        if c.nodes.is_empty() || c.nodes.len() > MAX_SCHEDULE_NODES {
            return Err(bad(
                "nodes",
                format!("{} nodes", c.nodes.len()),
                &format!("1 to {MAX_SCHEDULE_NODES} nodes"),
            ));
        }
        if c.outputs != output_names(c.measurement) {
            return Err(bad(
                "outputs",
                format!("{:?}", c.outputs),
                "not the outputs of its measurement",
            ));
        }
        if (c.measurement == Measurement::Full) != c.estimator_form.is_none() {
            return Err(bad(
                "estimator_form",
                format!("{:?}", c.estimator_form),
                "an estimator exactly when the state is not measured",
            ));
        }
        let inverse = match c.law.as_str() {
            "optimal" => false,
            "inverse" => true,
            other => return Err(bad("law", other.to_string(), "optimal or inverse")),
        };
        if inverse != (c.preview > 0) || c.preview > 3 || (inverse && c.nodes.len() > 1) {
            return Err(bad(
                "preview",
                c.preview.to_string(),
                "1 to 3 for the inverse law (one node), 0 for the optimal",
            ));
        }
        let outputs = c.measurement.outputs();
        for (i, n) in c.nodes.iter().enumerate() {
            let q = |f: &str| format!("nodes[{i}].{f}");
            crate::sizing::freq(&q("freq_hz"), n.freq_hz)
                .map_err(|e| FieldError::from_lib(p, e))?;
            if i > 0 && n.freq_hz <= c.nodes[i - 1].freq_hz {
                return Err(bad(
                    &q("freq_hz"),
                    n.freq_hz.to_string(),
                    "the nodes increase",
                ));
            }
            let shape_ok = if inverse {
                n.gain.is_empty()
                    && n.inverse.as_ref().is_some_and(|v| {
                        v.rows.len() == c.preview + 1
                            && v.drift.len() == c.preview + 1
                            && v.p.len() == c.preview
                    })
            } else {
                n.gain.len() == 4 && n.inverse.is_none()
            } && match &n.estimator {
                None => c.estimator_form.is_none(),
                Some(e) => {
                    c.estimator_form.is_some()
                        && e.gain.len() == 3
                        && e.gain.iter().all(|r| r.len() == outputs)
                }
            };
            if n.gain_status
                .as_deref()
                .is_some_and(|s| !["stabilizing", "stabilizing_uncertain"].contains(&s))
                || n.gain_error_bound
                    .is_some_and(|b| !(b.is_finite() && b >= 0.0))
            {
                return Err(bad(
                    &q("gain_status"),
                    format!("{:?}", n.gain_status),
                    "stabilizing or stabilizing_uncertain, with a finite bound",
                ));
            }
            if !shape_ok {
                return Err(bad(
                    &q("gain"),
                    "a node".into(),
                    "not the shape of its law and measurement",
                ));
            }
        }
        crate::export::c::files(&c).map_err(|e| FieldError::from_lib(p, e))?;
        if c.design_freq_hz < c.nodes[0].freq_hz
            || c.design_freq_hz > c.nodes[c.nodes.len() - 1].freq_hz
        {
            return Err(bad(
                "design_freq_hz",
                c.design_freq_hz.to_string(),
                "within the nodes",
            ));
        }
        if self.vectors_csv.len() > MAX_VECTORS_CSV_BYTES {
            return Err(FieldError::bad(
                "vectors_csv",
                format!("{} bytes", self.vectors_csv.len()),
                &format!("at most {MAX_VECTORS_CSV_BYTES} bytes"),
            ));
        }
        let header = format!(
            "run,k,t_s,freq_hz,{},psi_ref_rad,beta_rad",
            c.outputs.join(",")
        );
        if self.vectors_csv.lines().next() != Some(header.as_str()) {
            return Err(FieldError::bad(
                "vectors_csv",
                "its first line",
                &format!("must be {header}"),
            ));
        }
        for (j, (run, v)) in self.vector_rows().iter().enumerate() {
            if !["step", "noisy", "between"].contains(run)
                || v.len() != outputs + 5
                || v.iter().any(|x| !x.is_finite())
            {
                return Err(FieldError::bad(
                    &format!("vectors_csv, row {}", j + 2),
                    crate::error::printable(&run.chars().take(40).collect::<String>()),
                    "a row is run (step, noisy or between), k, t_s, freq_hz, the outputs, psi_ref and beta, all finite",
                ));
            }
        }
        if let Some(v) = &self.verification {
            let between = v.points.iter().filter(|p| !p.node).count();
            if v.points.is_empty()
                || v.points.len() > MAX_SCHEDULE_NODES * (MAX_VERIFY_POINTS + 1)
                || v.worst_between >= v.points.len()
                || between == 0
                || v.points[v.worst_between].node
            {
                return Err(FieldError::bad(
                    "verification.points",
                    format!("{} points", v.points.len()),
                    "the nodes and the frequencies between them, the worst one between nodes",
                ));
            }
            for (i, q) in v.points.iter().enumerate() {
                let vals = [q.freq_hz, q.spectral_radius, q.disk_margin, q.max_bias_deg];
                if vals.iter().any(|x| !x.is_finite())
                    || q.spectral_radius >= 1.0
                    || q.settling_s.is_some_and(|s| !s.is_finite())
                {
                    return Err(FieldError::bad(
                        &format!("verification.points[{i}]"),
                        q.freq_hz,
                        "finite figures of a stable loop",
                    ));
                }
            }
        }
        for (name, d) in [("double", &self.double), ("float", &self.float)] {
            let vals = [d.largest_beta, d.replay, d.loop_largest_beta, d.closed_loop];
            if vals.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(FieldError::bad(
                    name,
                    "a deviation",
                    "finite and non-negative",
                ));
            }
        }
        for (name, v) in [
            ("step_max_bias_deg", self.step_max_bias_deg),
            ("noisy_max_bias_deg", self.noisy_max_bias_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FieldError::bad(name, v, "finite and non-negative"));
            }
        }
        Ok(())
    }
}
