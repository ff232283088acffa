//! `vectors.csv`: closed-loop runs of bauv's own laws on the hybrid plant (the true
//! intersample motion), with what the controller saw and chose at every sample: the measured
//! outputs as its sensors gave them, ψ_ref and β. `check.c` replays them through the C.
//!
//! The runs: `step` (from rest, no noise: the optimal law's set-point step, or the inverse
//! law's tracking of the command generator's sinusoid), `noisy` (the same with heading sensor
//! noise and, for `psi,r`, gyro noise, from the counter-based stream keyed by the run spec's
//! seed) and, for a schedule, `between` (the step at the verification's worst frequency
//! between nodes, the law's numbers interpolated as the C does).

use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

use super::{Export, Law, Node};
use crate::control::inverse::InverseController;
use crate::control::kalman::{EstimatorForm, KalmanDesign, Measurement};
use crate::control::reference::CommandGenerator;
use crate::discretize::{DiscreteModel, OperatingPoint};
use crate::error::{Error, Result};
use crate::robust::realism::{sensed_heading, sensed_rate};
use crate::robust::{OnEstimate, Realism, RealisticLqr};
use crate::sim::{Controller, HybridPlant};

/// One sample of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The run's name.
    pub run: String,
    /// Sample index k.
    pub k: usize,
    /// Time of the sample \[s\].
    pub t_s: f64,
    /// Fin frequency of the run \[Hz\].
    pub freq_hz: f64,
    /// The measured outputs as the law saw them, in the order of y.
    pub y: Vec<f64>,
    /// ψ_ref passed to the controller \[rad\].
    pub psi_ref: f64,
    /// The bias bauv's law chose \[rad\].
    pub beta: f64,
}

/// A law that records what it saw and chose.
struct Recorder<'a> {
    inner: Box<dyn Controller>,
    run: &'a str,
    freq: f64,
    period: f64,
    measurement: Measurement,
    realism: Realism,
    seed: u64,
    preview: usize,
    rows: Vec<Row>,
}

impl Controller for Recorder<'_> {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let psi = sensed_heading(&self.realism, self.seed, k, x[2]);
        let y = match self.measurement {
            Measurement::Full => vec![x[0], x[1], psi],
            Measurement::Psi => vec![psi],
            Measurement::PsiR => vec![psi, sensed_rate(&self.realism, self.seed, k, x[1])],
        };
        let psi_ref = match self.inner.setpoint() {
            Some(s) => s,
            None => self.inner.reference(k + self.preview).unwrap_or(0.0),
        };
        let beta = self.inner.bias(k, x);
        self.rows.push(Row {
            run: self.run.to_string(),
            k,
            t_s: k as f64 * self.period,
            freq_hz: self.freq,
            y,
            psi_ref,
            beta,
        });
        beta
    }

    fn setpoint(&self) -> Option<f64> {
        self.inner.setpoint()
    }

    fn reference(&self, k: usize) -> Option<f64> {
        self.inner.reference(k)
    }
}

/// The inverse law on the measured state with the heading sensor of `realism`.
struct Sensed<C> {
    inner: C,
    realism: Realism,
    seed: u64,
}

impl<C: Controller> Controller for Sensed<C> {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let psi = sensed_heading(&self.realism, self.seed, k, x[2]);
        self.inner.bias(k, &Vector3::new(x[0], x[1], psi))
    }

    fn reference(&self, k: usize) -> Option<f64> {
        self.inner.reference(k)
    }
}

/// The filter with the numbers of an (interpolated) node: its gain, and L C_m or M C_m.
pub(crate) fn kalman_of(base: &KalmanDesign, node: &Node) -> KalmanDesign {
    let mut k = base.clone();
    if let Some(e) = &node.estimator {
        let p = e.gain[0].len();
        let g = DMatrix::from_fn(3, p, |i, j| e.gain[i][j]);
        let gc = &g * &base.C;
        let gc3 = nalgebra::Matrix3::from_fn(|i, j| gc[(i, j)]);
        match base.form {
            EstimatorForm::Current => {
                k.M = g;
                k.MC = gc3;
            }
            EstimatorForm::Predictor => {
                k.L = g;
                k.LC = gc3;
            }
        }
    }
    k
}

/// The model the controller carries at an (interpolated) node: its A_d, B_d and d over the
/// true model's other fields.
pub(crate) fn model_of(truth: &DiscreteModel, node: &Node) -> DiscreteModel {
    let mut m = *truth;
    if let Some(e) = &node.estimator {
        m.A_d = nalgebra::Matrix3::from_fn(|i, j| e.a[i][j]);
        m.B_d = Vector3::from(e.b);
        m.d = Vector3::from(e.d);
    }
    m
}

/// The rows of one run of bauv's own law at `freq` with the controller's numbers there.
fn run(export: &Export, name: &str, freq: f64, noisy: bool) -> Result<Vec<Row>> {
    let spec = &export.spec;
    let data = &export.data;
    let truth = spec.model_at(freq)?;
    let node = data.at(freq);
    let nearest = export
        .designs
        .iter()
        .min_by(|a, b| {
            (a.model.freq - freq)
                .abs()
                .total_cmp(&(b.model.freq - freq).abs())
        })
        .ok_or_else(|| Error::invalid("schedule_freq", "no nodes", "a controller has a node"))?;
    let measurement = data.measurement;
    let realism = if noisy {
        Realism {
            noise_deg: spec.runs.noise_deg,
            gyro_noise_degps: if measurement == Measurement::PsiR {
                spec.runs.gyro_noise_degps
            } else {
                0.0
            },
            ..Realism::default()
        }
    } else {
        Realism::default()
    };
    let seed = spec.runs.seed;
    let plant = spec.design.plant()?;
    let hybrid = HybridPlant::new(
        &plant,
        &spec.design.fins,
        OperatingPoint {
            freq,
            ..spec.design.operating_point()
        },
        2,
    )?;
    let kalman = nearest.kalman.as_ref().map(|k| kalman_of(k, &node));
    let model = model_of(&truth, &node);
    let law: Box<dyn Controller> = match spec.law {
        Law::Optimal { setpoint_deg } => {
            let gain = nalgebra::RowVector4::from_iterator(node.gain.iter().copied());
            let mut c = RealisticLqr::new(gain, setpoint_deg.to_radians(), realism.clone(), seed);
            if let Some(k) = &kalman {
                c = c.with_estimator(k, &model);
            }
            Box::new(c)
        }
        Law::Inverse {
            amplitude_deg,
            omega_r,
        } => {
            let design = nearest.point.inverse.as_ref().map_err(|e| {
                Error::no_solution(
                    format!("f = {freq} Hz"),
                    format!("no inverse controller: {e}"),
                )
            })?;
            let generator = CommandGenerator {
                amplitude: amplitude_deg.to_radians(),
                omega_r,
                ..CommandGenerator::default()
            };
            let samples = (spec.runs.duration_s / truth.period).ceil() as usize + 1;
            let inner = InverseController::with_generator(&truth, design, &generator, samples);
            match &kalman {
                Some(k) => Box::new(OnEstimate::new(inner, k, &model, realism.clone(), seed)),
                None => Box::new(Sensed {
                    inner,
                    realism: realism.clone(),
                    seed,
                }),
            }
        }
    };
    let mut rec = Recorder {
        inner: law,
        run: name,
        freq,
        period: truth.period,
        measurement,
        realism,
        seed,
        preview: data.preview,
        rows: Vec::new(),
    };
    hybrid.simulate(&mut rec, spec.runs.duration_s)?;
    if let Some(bad) = rec.rows.iter().find(|r| !r.beta.is_finite()) {
        return Err(Error::no_solution(
            format!("f = {freq} Hz"),
            format!("the {name} run's bias is not finite at sample {}", bad.k),
        ));
    }
    Ok(rec.rows)
}

/// The runs of an export: `step` and `noisy` at the design frequency and, for a schedule,
/// `between` at `between` (the worst frequency between nodes) and `node-<i>`, the step at
/// each node i, so that the replay exercises every number of the schedule.
pub fn runs(export: &Export, between: Option<f64>) -> Result<Vec<Row>> {
    let f = export.spec.design.freq;
    let mut rows = run(export, "step", f, false)?;
    rows.extend(run(export, "noisy", f, true)?);
    if let Some(b) = between {
        rows.extend(run(export, "between", b, false)?);
        for (i, node) in export.data.nodes.iter().enumerate() {
            rows.extend(run(export, &format!("node-{i}"), node.freq_hz, false)?);
        }
    }
    Ok(rows)
}

/// The largest |β| of run `run` among `rows` \[deg\] (0 without it).
pub fn largest_bias_deg(rows: &[Row], run: &str) -> f64 {
    rows.iter()
        .filter(|r| r.run == run)
        .map(|r| r.beta.abs().to_degrees())
        .fold(0.0, f64::max)
}

/// Whether `name` is a run [`runs`] writes.
pub fn is_run_name(name: &str) -> bool {
    matches!(name, "step" | "noisy" | "between")
        || name
            .strip_prefix("node-")
            .is_some_and(|i| !i.is_empty() && i.len() <= 2 && i.bytes().all(|b| b.is_ascii_digit()))
}

/// The rows of a `vectors.csv` text whose outputs are `names`, read as hostile input: the
/// header, the run names, the shapes and finite numbers checked; the error names the line
/// and the column and quotes the value.
pub fn parse(text: &str, names: &[String]) -> std::result::Result<Vec<Row>, String> {
    let header = format!("run,k,t_s,freq_hz,{},psi_ref_rad,beta_rad", names.join(","));
    let mut lines = text.lines();
    if lines.next() != Some(header.as_str()) {
        return Err(format!("line 1 must be {header}"));
    }
    let p = names.len();
    let cols: Vec<String> = ["k", "t_s", "freq_hz"]
        .into_iter()
        .map(String::from)
        .chain(names.iter().cloned())
        .chain(["psi_ref_rad".to_string(), "beta_rad".to_string()])
        .collect();
    let quote = |s: &str| crate::error::printable(&s.chars().take(40).collect::<String>());
    let mut rows = Vec::new();
    for (j, line) in lines.enumerate() {
        let at = j + 2;
        let mut it = line.split(',');
        let run = it.next().unwrap_or("");
        if !is_run_name(run) {
            return Err(format!(
                "line {at}: run \"{}\" is not step, noisy, between or node-<i>",
                quote(run)
            ));
        }
        let fields: Vec<&str> = it.collect();
        if fields.len() != p + 5 {
            return Err(format!(
                "line {at}: {} numbers after the run, expected {} ({})",
                fields.len(),
                p + 5,
                cols.join(", ")
            ));
        }
        let mut v = Vec::with_capacity(fields.len());
        for (c, f) in fields.iter().enumerate() {
            match f.parse::<f64>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => {
                    return Err(format!(
                        "line {at}, column {}: \"{}\" is not a finite number",
                        cols[c],
                        quote(f)
                    ));
                }
            }
        }
        if v[0] < 0.0 || v[0].fract() != 0.0 || v[0] > 1e9 {
            return Err(format!(
                "line {at}, column k: {} is not a sample index",
                v[0]
            ));
        }
        rows.push(Row {
            run: run.to_string(),
            k: v[0] as usize,
            t_s: v[1],
            freq_hz: v[2],
            y: v[3..3 + p].to_vec(),
            psi_ref: v[3 + p],
            beta: v[4 + p],
        });
    }
    Ok(rows)
}

/// The rows as CSV: `run,k,t_s,freq_hz,<outputs>,psi_ref_rad,beta_rad`, every number in
/// the shortest form that reads back to the same double.
pub fn csv(export: &Export, rows: &[Row]) -> String {
    let mut out = format!(
        "run,k,t_s,freq_hz,{},psi_ref_rad,beta_rad\n",
        export.data.outputs.join(",")
    );
    for r in rows {
        let y: Vec<String> = r.y.iter().map(|v| format!("{v:?}")).collect();
        out.push_str(&format!(
            "{},{},{:?},{:?},{},{:?},{:?}\n",
            r.run,
            r.k,
            r.t_s,
            r.freq_hz,
            y.join(","),
            r.psi_ref,
            r.beta
        ));
    }
    out
}
