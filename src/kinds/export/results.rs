//! What an export study stores: the controller's numbers exactly (as the text of
//! `controller.json` and `vectors.csv`, which the store does not round, so that the C files a
//! redraw writes are the computed ones to the bit), the schedule's verification, and the
//! deviations of the double and float builds from bauv's biases; with their checks when read
//! back.

use serde::{Deserialize, Serialize};

use super::spec::ExportEntry;
use crate::control::kalman::Measurement;
use crate::export::check::{Deviation, deviation};
use crate::export::vectors::Row;
use crate::export::verify::Verification;
use crate::export::{
    CONTROLLER_FORMAT_VERSION, ControllerData, MAX_SCHEDULE_NODES, MAX_VERIFY_POINTS, output_names,
};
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
    /// The controller, parsed (one JSON object, nothing after it).
    pub fn controller(&self) -> Result<ControllerData, FieldError> {
        if self.controller_json.len() > MAX_CONTROLLER_JSON_BYTES {
            return Err(FieldError::bad(
                "controller_json",
                format!("{} bytes", self.controller_json.len()),
                &format!("at most {MAX_CONTROLLER_JSON_BYTES} bytes"),
            ));
        }
        let de = &mut serde_json::Deserializer::from_str(&self.controller_json);
        let c: ControllerData =
            serde_path_to_error::deserialize(&mut *de).map_err(|e| FieldError {
                path: format!("controller_json.{}", e.path()),
                message: crate::error::printable(&e.into_inner().to_string()),
            })?;
        de.end().map_err(|_| {
            FieldError::bad(
                "controller_json",
                "text after the object",
                "one JSON object",
            )
        })?;
        Ok(c)
    }

    /// The rows of `vectors_csv` (checked as [`crate::export::vectors::parse`] does).
    pub fn rows(&self, c: &ControllerData) -> Result<Vec<Row>, FieldError> {
        if self.vectors_csv.len() > MAX_VECTORS_CSV_BYTES {
            return Err(FieldError::bad(
                "vectors_csv",
                format!("{} bytes", self.vectors_csv.len()),
                &format!("at most {MAX_VECTORS_CSV_BYTES} bytes"),
            ));
        }
        crate::export::vectors::parse(&self.vectors_csv, &c.outputs).map_err(|m| FieldError {
            path: "vectors_csv".into(),
            message: m,
        })
    }

    /// Checks results read back from a file anyone may have edited: the controller's shape
    /// and values, and that its numbers, run in Rust as the C runs them, choose the biases
    /// `vectors_csv` records and reproduce the stored deviations (so that a redraw never
    /// writes C files that fail their own check).
    pub fn validate(&self) -> Result<(), FieldError> {
        check_name("name", &self.name)?;
        let c = self.controller()?;
        check_controller(&c)?;
        let rows = self.rows(&c)?;
        if !rows.iter().any(|r| r.run == "step") {
            return Err(FieldError::bad(
                "vectors_csv",
                "no step run",
                "the runs start with the step",
            ));
        }
        if c.nodes.len() > 1 {
            for i in 0..c.nodes.len() {
                if !rows.iter().any(|r| r.run == format!("node-{i}")) {
                    return Err(FieldError::bad(
                        "vectors_csv",
                        format!("no run node-{i}"),
                        "a schedule's vectors hold a run at every node",
                    ));
                }
            }
        }
        if let Some(v) = &self.verification {
            check_verification(v, c.nodes.len())?;
        } else if c.nodes.len() > 1 {
            return Err(FieldError::bad(
                "verification",
                "none",
                "a schedule is verified between its nodes",
            ));
        }
        let double = deviation::<f64>(&c, &rows);
        if double.replay_diverged || double.replay > 1e-12 * double.largest_beta {
            return Err(FieldError::bad(
                "vectors_csv",
                format!("a deviation of {:.3e} rad", double.replay),
                "the controller does not choose the biases its vectors record",
            ));
        }
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-300;
        for (name, stored, computed) in [
            ("double", &self.double, double),
            ("float", &self.float, deviation::<f32>(&c, &rows)),
        ] {
            let pairs = [
                (stored.replay, computed.replay),
                (stored.closed_loop, computed.closed_loop),
                (stored.largest_beta, computed.largest_beta),
                (stored.loop_largest_beta, computed.loop_largest_beta),
            ];
            if stored.samples != computed.samples
                || stored.loop_samples != computed.loop_samples
                || stored.replay_diverged != computed.replay_diverged
                || stored.closed_loop_diverged != computed.closed_loop_diverged
                || pairs.iter().any(|(a, b)| !same(*a, *b))
            {
                return Err(FieldError::bad(
                    name,
                    "the stored deviations",
                    "not those of the controller on its vectors",
                ));
            }
        }
        let largest = |run: &str| crate::export::vectors::largest_bias_deg(&rows, run);
        for (name, v, want) in [
            ("step_max_bias_deg", self.step_max_bias_deg, largest("step")),
            (
                "noisy_max_bias_deg",
                self.noisy_max_bias_deg,
                largest("noisy"),
            ),
        ] {
            if !same(v, want) {
                return Err(FieldError::bad(name, v, "not the largest |β| of its run"));
            }
        }
        Ok(())
    }
}

/// The controller's shape and values.
fn check_controller(c: &ControllerData) -> Result<(), FieldError> {
    let p = "controller_json";
    let bad = |field: &str, v: String, why: &str| FieldError::bad(&format!("{p}.{field}"), v, why);
    let lib = |e: crate::Error| FieldError::from_lib(p, e);
    if c.format_version != CONTROLLER_FORMAT_VERSION {
        return Err(bad(
            "format_version",
            c.format_version.clone(),
            "this bauv writes and reads format 1",
        ));
    }
    let version_ok = c.generator.strip_prefix("bauv ").is_some_and(|v| {
        !v.is_empty()
            && v.len() <= 40
            && v.chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ".+-".contains(ch))
    });
    if !version_ok {
        return Err(bad(
            "generator",
            crate::error::printable(&c.generator.chars().take(40).collect::<String>()),
            "bauv and its version",
        ));
    }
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
        other => {
            return Err(bad(
                "law",
                crate::error::printable(other),
                "optimal or inverse",
            ));
        }
    };
    if inverse != (c.preview > 0) || c.preview > 3 || (inverse && c.nodes.len() > 1) {
        return Err(bad(
            "preview",
            c.preview.to_string(),
            "1 to 3 for the inverse law (one node), 0 for the optimal",
        ));
    }
    crate::control::lqr::LqrWeights { q: c.q, mu: c.mu }
        .validate()
        .map_err(lib)?;
    crate::discretize::OperatingPoint {
        freq: c.design_freq_hz,
        n_s: c.n_s,
        d_cg: c.d_cg_m,
    }
    .validate()
    .map_err(lib)?;
    let outputs = c.measurement.outputs();
    for (i, n) in c.nodes.iter().enumerate() {
        let q = |f: &str| format!("nodes[{i}].{f}");
        crate::sizing::freq(&format!("{p}.{}", q("freq_hz")), n.freq_hz).map_err(lib)?;
        if i > 0 && n.freq_hz <= c.nodes[i - 1].freq_hz {
            return Err(bad(
                &q("freq_hz"),
                n.freq_hz.to_string(),
                "the nodes increase",
            ));
        }
        let period = f64::from(c.n_s) / n.freq_hz;
        if (n.sample_period_s - period).abs() > 1e-12 * period {
            return Err(bad(
                &q("sample_period_s"),
                n.sample_period_s.to_string(),
                "must be n_s / f",
            ));
        }
        let law_ok = if inverse {
            n.gain.is_empty()
                && n.inverse.as_ref().is_some_and(|v| {
                    v.rows.len() == c.preview + 1
                        && v.drift.len() == c.preview + 1
                        && v.p.len() == c.preview
                })
        } else {
            n.gain.len() == 4 && n.inverse.is_none()
        };
        if !law_ok {
            let field = if inverse { "inverse" } else { "gain" };
            return Err(bad(
                &q(field),
                "this node".into(),
                &format!("not the shape of the {} law", c.law),
            ));
        }
        let estimator_ok = match &n.estimator {
            None => c.estimator_form.is_none(),
            Some(e) => {
                c.estimator_form.is_some()
                    && e.gain.len() == 3
                    && e.gain.iter().all(|r| r.len() == outputs)
            }
        };
        if !estimator_ok {
            return Err(bad(
                &q("estimator"),
                "this node".into(),
                "an estimator of 3 rows × one column per measured output, exactly when the state is not measured",
            ));
        }
        if n.gain_status
            .as_deref()
            .is_some_and(|s| !["stabilizing", "stabilizing_uncertain"].contains(&s))
        {
            return Err(bad(
                &q("gain_status"),
                crate::error::printable(n.gain_status.as_deref().unwrap_or("")),
                "stabilizing or stabilizing_uncertain",
            ));
        }
        if let Some(b) = n.gain_error_bound.filter(|b| !(b.is_finite() && *b >= 0.0)) {
            return Err(bad(
                &q("gain_error_bound"),
                b.to_string(),
                "a finite bound ≥ 0",
            ));
        }
    }
    let (first, last) = (c.nodes[0].freq_hz, c.nodes[c.nodes.len() - 1].freq_hz);
    if c.design_freq_hz < first || c.design_freq_hz > last {
        return Err(bad(
            "design_freq_hz",
            c.design_freq_hz.to_string(),
            "within the nodes",
        ));
    }
    crate::export::c::files(c, 0.0).map_err(lib)?;
    Ok(())
}

/// A schedule's verification: its shape and finite figures of stable loops.
fn check_verification(v: &Verification, nodes: usize) -> Result<(), FieldError> {
    let between = v.points.iter().filter(|p| !p.node).count();
    let node_points = v.points.len() - between;
    if v.points.len() > MAX_SCHEDULE_NODES * (MAX_VERIFY_POINTS + 1)
        || v.worst_between >= v.points.len()
        || between == 0
        || node_points != nodes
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
            || q.phase_margin_deg.is_some_and(|s| !s.is_finite())
        {
            return Err(FieldError::bad(
                &format!("verification.points[{i}]"),
                q.freq_hz,
                "finite figures of a stable loop",
            ));
        }
    }
    v.step
        .validate("verification.step")
        .map_err(|e| FieldError::from_lib("", e))
}
