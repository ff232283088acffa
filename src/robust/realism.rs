//! Actuator and sensor realism around the LQR set-point law (paper Eqs. 14–20), as a sampled
//! controller ([`crate::sim::Controller`]); every effect is off by default, and with all of
//! them off [`RealisticLqr`] chooses exactly the biases of
//! [`crate::control::lqr::LqrController`].
//!
//! At sample k, with the measured heading y_k:
//!
//! ```text
//! y_k   = q · round((ψ_k + σ n_k) / q)          heading sensor: noise σ, quantization step q
//! u_k   = −K (v_k, r_k, y_k, x_I[k])            the LQR law on the measured heading
//! β_k   = clamp(u_k, β_{k−1} ± Δ_max)           rate limit per switch
//! β_k   = clamp(β_k, ±β_max)                    fin bias saturation
//! x_I[k+1] = x_I[k] + (ψ* − y_k)                unless the anti-windup holds it (below)
//! ```
//!
//! Anti-windup is **conditional integration** (clamping): when the bias is limited (by the
//! saturation or the rate limit) and the integration step would drive the unlimited command
//! u further beyond the limit, x_I is held for that sample. With a one-sample computation
//! delay the bias applied at sample k is the one computed at sample k − 1 (β₀ = 0).
//!
//! The noise n_k is standard normal from the counter-based stream of
//! [`crate::robust::uncertainty::Stream`] keyed by (`noise_seed`, k), so a run is
//! reproducible.
//!
//! A first-order fin servo lag (`servo_tau_s`) and wave and current disturbances
//! (`disturbance`) act on the continuous plant, not on the sampled law: they are part of the
//! plant a [`Realism`] builds ([`Realism::plant`], see [`crate::sim::effects`] for what is
//! modelled and how it is propagated exactly). The rate limit and the saturation apply to the
//! command β_c; with a lag the fin bias follows it continuously.

use nalgebra::{RowVector4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::control::kalman::{Estimator, KalmanDesign, NoiseModel};
use crate::discretize::{DiscreteModel, OperatingPoint};
use crate::error::{Error, Result, check_finite};
use crate::fin::FinData;
use crate::robust::uncertainty::Stream;
use crate::sim::effects::Disturbance;
use crate::sim::{Controller, HybridPlant};
use crate::vehicle::YawModel;

/// The actuator and sensor effects; all off by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Realism {
    /// Fin bias saturation |β| ≤ β_max \[deg\] (`None`: no limit). The CFD data end at 20°.
    pub max_bias_deg: Option<f64>,
    /// Largest change of β from one switch to the next \[deg\] (`None`: no limit).
    pub rate_limit_deg: Option<f64>,
    /// Integral anti-windup (conditional integration) when a limit binds.
    pub anti_windup: bool,
    /// Heading sensor noise σ \[deg\] (0: none).
    pub noise_deg: f64,
    /// Heading quantization step \[deg\] (0: none).
    pub quantization_deg: f64,
    /// Yaw-rate gyro noise σ_r \[deg/s\] (0: none); measured only by a law with an estimator
    /// that takes the rate ([`RealisticLqr::with_estimator`], `psi,r`).
    #[serde(skip_serializing_if = "is_zero")]
    pub gyro_noise_degps: f64,
    /// One sample of computation delay.
    pub delay: bool,
    /// First-order fin servo lag: time constant τ \[s\] of β̇ = (β_c − β)/τ (`None`: β
    /// follows its command at once).
    pub servo_tau_s: Option<f64>,
    /// Wave and current disturbances on the sway force and the yaw moment (none by default).
    pub disturbance: Disturbance,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

pub use crate::sizing::MAX_GYRO_NOISE_DEGPS;

pub use crate::sizing::MAX_ANGLE_DEG;

pub use crate::sizing::MAX_SERVO_TAU_S;

impl Realism {
    /// Checks positive limits and non-negative noise and quantization.
    pub fn validate(&self) -> Result<()> {
        // Angles beyond a half turn and lags beyond MAX_SERVO_TAU_S describe no fin servo
        // or sensor; refusing them keeps every simulated value finite.
        for (name, v) in [
            ("max_bias_deg", self.max_bias_deg),
            ("rate_limit_deg", self.rate_limit_deg),
        ] {
            if let Some(v) = v {
                crate::error::check_positive(name, v)?;
                if v > MAX_ANGLE_DEG {
                    return Err(Error::invalid(name, v, format!("at most {MAX_ANGLE_DEG}°")));
                }
            }
        }
        if let Some(tau) = self.servo_tau_s {
            crate::error::check_positive("servo_tau_s", tau)?;
            if tau > MAX_SERVO_TAU_S {
                return Err(Error::invalid(
                    "servo_tau_s",
                    tau,
                    format!("at most {MAX_SERVO_TAU_S} s"),
                ));
            }
        }
        self.disturbance.validate("disturbance")?;
        for (name, v) in [
            ("noise_deg", self.noise_deg),
            ("quantization_deg", self.quantization_deg),
        ] {
            check_finite(name, v)?;
            if v < 0.0 {
                return Err(Error::invalid(name, v, "must be ≥ 0"));
            }
            if v > MAX_ANGLE_DEG {
                return Err(Error::invalid(name, v, format!("at most {MAX_ANGLE_DEG}°")));
            }
        }
        check_finite("gyro_noise_degps", self.gyro_noise_degps)?;
        if !(0.0..=MAX_GYRO_NOISE_DEGPS).contains(&self.gyro_noise_degps) {
            return Err(Error::invalid(
                "gyro_noise_degps",
                self.gyro_noise_degps,
                format!("must lie in [0, {MAX_GYRO_NOISE_DEGPS}] deg/s"),
            ));
        }
        Ok(())
    }

    /// True when every effect is off.
    pub fn is_off(&self) -> bool {
        self.max_bias_deg.is_none()
            && self.rate_limit_deg.is_none()
            && self.noise_deg == 0.0
            && self.quantization_deg == 0.0
            && self.gyro_noise_degps == 0.0
            && !self.delay
            && self.servo_tau_s.is_none()
            && self.disturbance.is_off()
    }

    /// The command-line option and value of the first effect on the sampled law that is on
    /// (the saturation, rate limit, anti-windup, sensor noise, quantization, delay), if any.
    pub fn sampled_option(&self) -> Option<(&'static str, String)> {
        let some = |v: Option<f64>| v.map(|v| v.to_string());
        let nonzero = |v: f64| (v != 0.0).then(|| v.to_string());
        let flag = |b: bool| b.then(|| "given".to_string());
        [
            ("max-bias-deg", some(self.max_bias_deg)),
            ("rate-limit-deg", some(self.rate_limit_deg)),
            ("anti-windup", flag(self.anti_windup)),
            ("noise-deg", nonzero(self.noise_deg)),
            ("quantization-deg", nonzero(self.quantization_deg)),
            ("rate-noise-degps", nonzero(self.gyro_noise_degps)),
            ("delay", flag(self.delay)),
        ]
        .into_iter()
        .find_map(|(name, v)| v.map(|v| (name, v)))
    }

    /// True when an effect on the continuous plant is on (servo lag or disturbance).
    pub fn acts_on_plant(&self) -> bool {
        self.servo_tau_s.is_some() || !self.disturbance.is_off()
    }

    /// The hybrid plant with this servo lag and disturbance; `seed` keys the disturbance
    /// noise phases.
    pub fn plant(
        &self,
        model: &YawModel,
        fins: &FinData,
        point: OperatingPoint,
        points_per_period: usize,
        seed: u64,
    ) -> Result<HybridPlant> {
        HybridPlant::with_effects(
            model,
            fins,
            point,
            points_per_period,
            self.servo_tau_s,
            &self.disturbance,
            seed,
        )
    }
}

/// Any sampled law on a Kalman estimate: at sample k the sensors of `realism` read the
/// heading (noise and quantization) and, for `psi,r`, the rate (gyro noise); the filter's
/// estimate (of its form) goes to the inner law in place of the state, and the filter then
/// predicts with the bias the law chose. The inverse controller on an estimate is this with
/// [`crate::control::inverse::InverseController`] inside; the LQR has its own,
/// [`RealisticLqr::with_estimator`], which also limits the bias.
#[derive(Debug, Clone)]
pub struct OnEstimate<C> {
    inner: C,
    estimator: Estimator,
    realism: Realism,
    noise: u64,
    estimate: Option<Vector3<f64>>,
}

impl<C: Controller> OnEstimate<C> {
    /// `inner` on the estimate of the filter `design` (designed on `model`, started at rest),
    /// with the sensors of `realism` keyed by `noise_seed` (the effects on the law, such as
    /// limits and delay, are not applied here).
    pub fn new(
        inner: C,
        design: &KalmanDesign,
        model: &DiscreteModel,
        realism: Realism,
        noise_seed: u64,
    ) -> Self {
        OnEstimate {
            inner,
            estimator: Estimator::new(design, model, Vector3::zeros()),
            realism,
            noise: noise_seed,
            estimate: None,
        }
    }
}

impl<C: Controller> Controller for OnEstimate<C> {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let y = [
            sensed_heading(&self.realism, self.noise, k, x[2]),
            sensed_rate(&self.realism, self.noise, k, x[1]),
        ];
        let xh = self.estimator.estimate(&y);
        self.estimate = Some(xh);
        let beta = self.inner.bias(k, &xh);
        self.estimator.update(&y, beta);
        beta
    }

    fn modified_output(&self) -> Option<nalgebra::RowVector3<f64>> {
        self.inner.modified_output()
    }

    fn reference(&self, k: usize) -> Option<f64> {
        self.inner.reference(k)
    }

    fn setpoint(&self) -> Option<f64> {
        self.inner.setpoint()
    }

    fn estimate(&self) -> Option<Vector3<f64>> {
        self.estimate
    }
}

/// The heading sensor of `realism` at sample k: noise σ (stream `noise`, k), then
/// quantization.
pub(crate) fn sensed_heading(r: &Realism, noise: u64, k: usize, psi: f64) -> f64 {
    let mut y = psi;
    if r.noise_deg > 0.0 {
        y += r.noise_deg.to_radians() * Stream::new(noise, k as u64).normal();
    }
    if r.quantization_deg > 0.0 {
        let q = r.quantization_deg.to_radians();
        y = q * (y / q).round();
    }
    y
}

/// The gyro of `realism` at sample k (its own stream).
pub(crate) fn sensed_rate(r: &Realism, noise: u64, k: usize, rate: f64) -> f64 {
    let s = r.gyro_noise_degps;
    if s > 0.0 {
        rate + s.to_radians() * Stream::new(noise ^ GYRO_STREAM, k as u64).normal()
    } else {
        rate
    }
}

/// Key of the gyro noise stream, apart from the heading sensor's.
const GYRO_STREAM: u64 = 0x6779_726f_0000_0000;

/// The LQR set-point law with the effects of a [`Realism`], on the measured state or, with
/// [`RealisticLqr::with_estimator`], on a Kalman estimate from the measured outputs.
#[derive(Debug, Clone)]
pub struct RealisticLqr {
    gain: RowVector4<f64>,
    setpoint: f64,
    realism: Realism,
    noise: u64,
    x_i: f64,
    last: f64,
    pending: f64,
    largest_x_i: f64,
    estimator: Option<Estimator>,
    estimate: Option<Vector3<f64>>,
}

impl RealisticLqr {
    /// The law β = −K x_a to `setpoint` \[rad\] with `realism`; `noise_seed` keys the sensor
    /// noise stream.
    pub fn new(gain: RowVector4<f64>, setpoint: f64, realism: Realism, noise_seed: u64) -> Self {
        RealisticLqr {
            gain,
            setpoint,
            realism,
            noise: noise_seed,
            x_i: 0.0,
            last: 0.0,
            pending: 0.0,
            largest_x_i: 0.0,
            estimator: None,
            estimate: None,
        }
    }

    /// The same law on the estimate of the filter `design` (designed on `model`, the model
    /// the vehicle carries; its prediction starts at rest, as the plant does): at sample k the
    /// measured outputs are the heading y_k of the sensor (noise and quantization of the
    /// realism) and, for `psi,r`, the rate r_k + σ_r n'_k; the law is
    /// u_k = −K_x x̂ − k_I x_I with x̂ the estimate of the filter's form, and the filter
    /// predicts with the bias actually applied (limited and, with a delay, the previous one).
    pub fn with_estimator(mut self, design: &KalmanDesign, model: &DiscreteModel) -> Self {
        self.estimator = Some(Estimator::new(design, model, Vector3::zeros()));
        self
    }

    fn rate(&self, k: usize, r: f64) -> f64 {
        sensed_rate(&self.realism, self.noise, k, r)
    }

    /// The integral state x_I now.
    pub fn integral(&self) -> f64 {
        self.x_i
    }

    /// The largest |x_I| so far.
    pub fn largest_integral(&self) -> f64 {
        self.largest_x_i
    }

    fn measure(&self, k: usize, psi: f64) -> f64 {
        sensed_heading(&self.realism, self.noise, k, psi)
    }
}

impl Controller for RealisticLqr {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        let r = &self.realism;
        let y = self.measure(k, x[2]);
        let outputs = [y, self.rate(k, x[1])];
        let state = match &self.estimator {
            Some(e) => {
                let xh = e.estimate(&outputs);
                self.estimate = Some(xh);
                xh
            }
            None => Vector3::new(x[0], x[1], y),
        };
        let u = -(self.gain * Vector4::new(state[0], state[1], state[2], self.x_i))[0];
        let mut beta = u;
        if let Some(d) = r.rate_limit_deg {
            let d = d.to_radians();
            beta = beta.clamp(self.last - d, self.last + d);
        }
        if let Some(m) = r.max_bias_deg {
            let m = m.to_radians();
            beta = beta.clamp(-m, m);
        }
        let step = self.setpoint - y;
        // The integration step changes u by −K₄ · step; hold it when that pushes u further
        // past the limit that binds.
        let push = -self.gain[3] * step;
        let hold = r.anti_windup && ((u > beta && push > 0.0) || (u < beta && push < 0.0));
        if !hold {
            self.x_i += step;
        }
        self.largest_x_i = self.largest_x_i.max(self.x_i.abs());
        self.last = beta;
        let applied = if r.delay {
            std::mem::replace(&mut self.pending, beta)
        } else {
            beta
        };
        if let Some(e) = self.estimator.as_mut() {
            e.update(&outputs, applied);
        }
        applied
    }

    fn estimate(&self) -> Option<Vector3<f64>> {
        self.estimate
    }

    fn setpoint(&self) -> Option<f64> {
        Some(self.setpoint)
    }
}

/// The filter's noise model from a realism setting (in the layer that knows both).
impl NoiseModel {
    /// The default noise with the sensors and the disturbances of a realism setting: σ_ψ and
    /// q_ψ from its sensor noise and quantization when either is on, σ_r from its gyro noise
    /// when on, and σ_Y², σ_N² the mean squares of its current, waves and noise on each axis
    /// when any is on.
    pub fn from_realism(realism: &Realism) -> Self {
        let mut n = NoiseModel::default();
        if realism.noise_deg > 0.0 || realism.quantization_deg > 0.0 {
            n.heading_noise_deg = realism.noise_deg;
            n.quantization_deg = realism.quantization_deg;
        }
        if realism.gyro_noise_degps > 0.0 {
            n.gyro_noise_degps = realism.gyro_noise_degps;
        }
        let d = &realism.disturbance;
        if !d.is_off() {
            use crate::sim::effects::Axis;
            let (mut y, mut m) = (d.current_y.powi(2), d.current_n.powi(2));
            for c in d.components(0) {
                match c.axis {
                    Axis::Y => y += 0.5 * c.amplitude.powi(2),
                    Axis::N => m += 0.5 * c.amplitude.powi(2),
                }
            }
            n.sway_force_n = y.sqrt();
            n.yaw_moment_nm = m.sqrt();
        }
        n
    }
}
