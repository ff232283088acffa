//! What acts on the continuous plant besides the fins' held bias: a first-order fin servo lag
//! and wave and current disturbances, each off by default.
//!
//! **Servo lag.** The fin bias follows its command β_c,k (held over each T*) with time
//! constant τ, `β̇ = (β_c − β)/τ`, continuous across switches, β(0) = 0. Over one output step
//! h from t_i, β(t_i + s) = β_c + (β_i − β_c) e^{−s/τ}; the fin forcing is linear in β and
//! e^{−s/τ} φ(t_i + s) = e^{(Ω − I/τ) s} φ(t_i), so
//!
//! ```text
//! x(t_i + h) = E x(t_i) + (F_c + β_c F_b) φ(t_i) + (β_i − β_c) G_b φ(t_i)
//! β(t_i + h) = β_c + (β_i − β_c) e^{−h/τ}
//! G_b = ∫₀^h e^{A(h−s)} B0 P_b e^{(Ω − I/τ)s} ds      (a block of one Van Loan exponential)
//! ```
//!
//! exactly, as for the unlagged plant ([`crate::discretize::ForcedStep`]); τ → 0 gives G_b → 0
//! and the held bias back.
//!
//! **Disturbances** act as a sway force Y_d(t) \[N\] and a yaw moment N_d(t) \[N·m\] added to
//! the fins' F_y and M_z (ẋ = A x + B0 (F_fins + (Y_d, N_d))):
//!
//! - a constant current (`current_y`, `current_n`): added to the constant term of the fin
//!   forcing, so every interval stays the same and the discrete model, its steady state and
//!   the fast step evaluators include it exactly;
//! - sinusoids ([`Wave`]): Y_d or N_d += a sin(2π f t + p), f in **hertz**, p in degrees;
//! - band-limited noise ([`BandNoise`]): the random-phase sum of M sinusoids,
//!   a_m sin(ω_m t + p_m), at the midpoints ω_m of M equal bins over \[2π f_lo, 2π f_hi\], with
//!   a_m = √(2 S(ω_m) Δω) for a one-sided spectrum S; for the flat spectrum of RMS σ,
//!   S = σ²/(ω_hi − ω_lo) and a_m = σ √(2/M). The phases p_m are uniform on \[0, 2π) from the
//!   counter-based stream [`crate::stream::Stream`] keyed by the run's noise
//!   seed, so a run is reproducible. The Pierson–Moskowitz spectrum (`spectrum:
//!   "pierson_moskowitz"`) is the wave elevation spectrum of significant height H_s \[m\] and
//!   peak period T_p \[s\], S_η(ω) = (5/16) H_s² ω_p⁴ ω⁻⁵ exp(−(5/4)(ω_p/ω)⁴), ω_p = 2π/T_p,
//!   mapped to the force or moment by a constant `gain` (N or N·m per metre of elevation):
//!   S = gain² S_η. It is a first-order, frequency-independent force model, stated as such.
//!
//! Each sinusoid propagates exactly: with s(t) = (sin θ(t), cos θ(t)), ṡ = Ω_w s,
//! Ω_w = \[\[0, w\], \[−w, 0\]\], the step is x(t_i + h) += W s(t_i) with
//! W = ∫₀^h e^{A(h−s)} b \[1, 0\] e^{Ω_w s} ds from a 5 × 5 Van Loan exponential, valid at any w
//! (a fin harmonic, a resonance) — no resolvent is inverted. The oscillator state is set from
//! sin/cos at each sample instant and rotated exactly by e^{Ω_w h} between output points.
//! The time-varying parts make every sample interval different, so they are propagated
//! point by point.
#![allow(non_snake_case)]

use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix2, Matrix3x2, SMatrix, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_finite, check_positive};
use crate::fin::PairCoefficients;
use crate::vehicle::YawModel;

pub use crate::sizing::MAX_COMPONENTS;

pub use crate::sizing::MAX_FORCE;

pub use crate::sizing::MAX_WAVE_HEIGHT_M;

/// Which input a disturbance term enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Sway force Y_d \[N\].
    Y,
    /// Yaw moment N_d \[N·m\].
    N,
}

impl Axis {
    fn column(self) -> usize {
        match self {
            Axis::Y => 0,
            Axis::N => 1,
        }
    }
}

/// One sinusoid a sin(2π f t + p) on Y_d or N_d.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Wave {
    /// The input it enters.
    pub axis: Axis,
    /// Amplitude a \[N or N·m\].
    pub amplitude: f64,
    /// Frequency f \[Hz\] (> 0; a constant is a current).
    pub freq_hz: f64,
    /// Phase p \[deg\] (default 0).
    #[serde(default)]
    pub phase_deg: f64,
}

/// The spectrum of a [`BandNoise`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Spectrum {
    /// Flat over the band, of RMS `rms`.
    #[default]
    Flat,
    /// Pierson–Moskowitz of `height_m` and `period_s`, times `gain`², over the band.
    PiersonMoskowitz,
}

/// Band-limited noise on Y_d or N_d as a random-phase sum of sinusoids.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct BandNoise {
    /// The input it enters.
    pub axis: Axis,
    /// The spectrum (default `flat`).
    #[serde(default)]
    pub spectrum: Spectrum,
    /// RMS σ of the flat spectrum \[N or N·m\].
    #[serde(default)]
    pub rms: f64,
    /// Significant wave height H_s \[m\] (Pierson–Moskowitz).
    #[serde(default)]
    pub height_m: f64,
    /// Peak period T_p \[s\] (Pierson–Moskowitz).
    #[serde(default)]
    pub period_s: f64,
    /// Force or moment per metre of wave elevation \[N/m or N·m/m\] (Pierson–Moskowitz).
    #[serde(default)]
    pub gain: f64,
    /// Lower band edge f_lo \[Hz\].
    pub lo_hz: f64,
    /// Upper band edge f_hi \[Hz\].
    pub hi_hz: f64,
    /// Number of sinusoids M (default 32).
    #[serde(default = "default_components")]
    pub components: usize,
}

fn default_components() -> usize {
    32
}

fn parse_number(what: &str, text: &str) -> std::result::Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{what} `{text}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{what} must be finite"));
    }
    Ok(v)
}

fn parse_positive(what: &str, text: &str) -> std::result::Result<f64, String> {
    let v = parse_number(what, text)?;
    if v <= 0.0 {
        return Err(format!("{what} must be > 0"));
    }
    Ok(v)
}

/// `LO:HI[@M]` of a band, in hertz, and its component count (default 32).
fn parse_band(parts: &[&str]) -> std::result::Result<(f64, f64, usize), String> {
    let (lo, hi) = parts
        .first()
        .and_then(|b| b.split_once(':'))
        .ok_or("expected a band LO:HI in hertz")?;
    let (lo, hi) = (
        parse_positive("lower band edge", lo)?,
        parse_positive("upper band edge", hi)?,
    );
    if hi <= lo {
        return Err("the upper band edge must be above the lower".into());
    }
    let m = match parts.get(1) {
        Some(m) => m
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|&m| (1..=MAX_COMPONENTS).contains(&m))
            .ok_or(format!("the component count must be 1 to {MAX_COMPONENTS}"))?,
        None => default_components(),
    };
    if parts.len() > 2 {
        return Err("too many fields".into());
    }
    Ok((lo, hi, m))
}

impl Wave {
    /// Parses `AMP@FREQ_HZ[@PHASE_DEG]` (the command line's `--wave-y`, `--wave-n`).
    pub fn parse(axis: Axis, text: &str) -> std::result::Result<Wave, String> {
        let parts: Vec<&str> = text.split('@').collect();
        if !(2..=3).contains(&parts.len()) {
            return Err("expected AMP@FREQ_HZ[@PHASE_DEG], e.g. 2@0.2@90".into());
        }
        Ok(Wave {
            axis,
            amplitude: parse_number("amplitude", parts[0])?,
            freq_hz: parse_positive("frequency", parts[1])?,
            phase_deg: match parts.get(2) {
                Some(p) => parse_number("phase", p)?,
                None => 0.0,
            },
        })
    }
}

impl BandNoise {
    /// Parses the flat band `RMS@LO:HI[@M]` (the command line's `--noise-y`, `--noise-n`).
    pub fn parse_flat(axis: Axis, text: &str) -> std::result::Result<BandNoise, String> {
        let parts: Vec<&str> = text.split('@').collect();
        if parts.len() < 2 {
            return Err("expected RMS@LO_HZ:HI_HZ[@M], e.g. 0.5@0.05:1@32".into());
        }
        let rms = parse_number("RMS", parts[0])?;
        if rms < 0.0 {
            return Err("RMS must be ≥ 0".into());
        }
        let (lo_hz, hi_hz, components) = parse_band(&parts[1..])?;
        Ok(BandNoise {
            axis,
            spectrum: Spectrum::Flat,
            rms,
            height_m: 0.0,
            period_s: 0.0,
            gain: 0.0,
            lo_hz,
            hi_hz,
            components,
        })
    }

    /// Parses the Pierson–Moskowitz band `HS@TP@GAIN@LO:HI[@M]` (the command line's
    /// `--pm-y`, `--pm-n`).
    pub fn parse_pierson_moskowitz(
        axis: Axis,
        text: &str,
    ) -> std::result::Result<BandNoise, String> {
        let parts: Vec<&str> = text.split('@').collect();
        if parts.len() < 4 {
            return Err("expected HS_M@TP_S@GAIN@LO_HZ:HI_HZ[@M], e.g. 0.3@4@20@0.05:1".into());
        }
        let (lo_hz, hi_hz, components) = parse_band(&parts[3..])?;
        Ok(BandNoise {
            axis,
            spectrum: Spectrum::PiersonMoskowitz,
            rms: 0.0,
            height_m: parse_positive("significant height", parts[0])?,
            period_s: parse_positive("peak period", parts[1])?,
            gain: parse_number("gain", parts[2])?,
            lo_hz,
            hi_hz,
            components,
        })
    }
}

/// Wave and current disturbances; none by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Disturbance {
    /// Constant current sway force \[N\].
    pub current_y: f64,
    /// Constant current yaw moment \[N·m\].
    pub current_n: f64,
    /// Sinusoids.
    pub waves: Vec<Wave>,
    /// Band-limited noise.
    pub noise: Vec<BandNoise>,
}

/// One sinusoid of the expanded disturbance: a sin(w t + p) on `axis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// The input.
    pub axis: Axis,
    /// Amplitude a.
    pub amplitude: f64,
    /// Angular frequency w \[rad/s\].
    pub omega: f64,
    /// Phase p \[rad\].
    pub phase: f64,
}

impl Disturbance {
    /// True when nothing acts.
    pub fn is_off(&self) -> bool {
        self.current_y == 0.0
            && self.current_n == 0.0
            && self.waves.is_empty()
            && self.noise.is_empty()
    }

    /// True when something time-varying acts (waves or noise).
    pub(crate) fn varies(&self) -> bool {
        !self.waves.is_empty() || !self.noise.is_empty()
    }

    /// Checks every value; `prefix` names the fields (e.g. `realism.disturbance`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let f = |name: String| {
            if prefix.is_empty() {
                name
            } else {
                format!("{prefix}.{name}")
            }
        };
        let bounded = |name: String, v: f64| -> Result<()> {
            check_finite(&name, v)?;
            if v.abs() > MAX_FORCE {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("must lie within ±{MAX_FORCE:.0e} (N or N·m)"),
                ));
            }
            Ok(())
        };
        let frequency = |name: String, v: f64| -> Result<()> {
            check_positive(&name, v)?;
            crate::sizing::freq(&name, v)
        };
        bounded(f("current_y".into()), self.current_y)?;
        bounded(f("current_n".into()), self.current_n)?;
        for (i, w) in self.waves.iter().enumerate() {
            bounded(f(format!("waves[{i}].amplitude")), w.amplitude)?;
            frequency(f(format!("waves[{i}].freq_hz")), w.freq_hz)?;
            check_finite(&f(format!("waves[{i}].phase_deg")), w.phase_deg)?;
        }
        let mut count = self.waves.len();
        for (i, b) in self.noise.iter().enumerate() {
            let g = |n: &str| f(format!("noise[{i}].{n}"));
            check_positive(&g("lo_hz"), b.lo_hz)?;
            frequency(g("hi_hz"), b.hi_hz)?;
            if b.hi_hz <= b.lo_hz {
                return Err(Error::invalid(
                    g("hi_hz"),
                    b.hi_hz,
                    format!("must be above lo_hz = {}", b.lo_hz),
                ));
            }
            if b.components == 0 {
                return Err(Error::invalid(g("components"), 0, "must be at least 1"));
            }
            match b.spectrum {
                Spectrum::Flat => {
                    bounded(g("rms"), b.rms)?;
                    if b.rms < 0.0 {
                        return Err(Error::invalid(g("rms"), b.rms, "must be ≥ 0"));
                    }
                }
                Spectrum::PiersonMoskowitz => {
                    check_positive(&g("height_m"), b.height_m)?;
                    check_positive(&g("period_s"), b.period_s)?;
                    if b.height_m > MAX_WAVE_HEIGHT_M {
                        return Err(Error::invalid(
                            g("height_m"),
                            b.height_m,
                            format!("at most {MAX_WAVE_HEIGHT_M} m"),
                        ));
                    }
                    if b.period_s > 1e3 {
                        return Err(Error::invalid(g("period_s"), b.period_s, "at most 1000 s"));
                    }
                    bounded(g("gain"), b.gain)?;
                }
            }
            count = count.saturating_add(b.components);
        }
        if count > MAX_COMPONENTS {
            return Err(Error::invalid(
                f("noise".into()),
                format!("{count} sinusoids"),
                format!("waves and noise components together must be at most {MAX_COMPONENTS}"),
            ));
        }
        Ok(())
    }

    /// The number of sinusoids the time-varying part expands to.
    pub(crate) fn component_count(&self) -> usize {
        self.waves.len() + self.noise.iter().map(|b| b.components).sum::<usize>()
    }

    /// The time-varying part as sinusoids; `seed` keys the noise phases.
    pub fn components(&self, seed: u64) -> Vec<Component> {
        let mut out: Vec<Component> = self
            .waves
            .iter()
            .map(|w| Component {
                axis: w.axis,
                amplitude: w.amplitude,
                omega: 2.0 * PI * w.freq_hz,
                phase: w.phase_deg.to_radians(),
            })
            .collect();
        for (i, b) in self.noise.iter().enumerate() {
            let (lo, hi) = (2.0 * PI * b.lo_hz, 2.0 * PI * b.hi_hz);
            let m = b.components;
            let dw = (hi - lo) / m as f64;
            for j in 0..m {
                let w = lo + (j as f64 + 0.5) * dw;
                let s = match b.spectrum {
                    Spectrum::Flat => b.rms * b.rms / (hi - lo),
                    Spectrum::PiersonMoskowitz => {
                        let wp = 2.0 * PI / b.period_s;
                        let eta = 5.0 / 16.0
                            * b.height_m.powi(2)
                            * wp.powi(4)
                            * w.powi(-5)
                            * (-1.25 * (wp / w).powi(4)).exp();
                        b.gain * b.gain * eta
                    }
                };
                let index = ((i as u64) << 32) | j as u64;
                let mut stream = crate::stream::Stream::new(phase_key(seed), index);
                out.push(Component {
                    axis: b.axis,
                    amplitude: (2.0 * s * dw).sqrt(),
                    omega: w,
                    phase: 2.0 * PI * stream.uniform(),
                });
            }
        }
        out
    }

    /// Fin data whose pair at `d_cg` carries the constant current in its constant terms
    /// (f_c₀ += Y/2, m_c₀ += (N − d_cg·Y)/2), so that the discrete model and the fast step
    /// evaluators of those fins include the current exactly.
    pub(crate) fn fins_with_current(
        &self,
        fins: &crate::fin::FinData,
        d_cg: f64,
    ) -> crate::fin::FinData {
        let mut f = fins.clone();
        f.f_c[0] += self.current_y / 2.0;
        f.m_c[0] += (self.current_n - d_cg * self.current_y) / 2.0;
        f
    }

    /// The fin pair's coefficients with the constant current added to their constant terms.
    pub(crate) fn with_current(&self, pair: &PairCoefficients) -> PairCoefficients {
        let mut p = pair.clone();
        p.force_c[0] += self.current_y;
        p.moment_c[0] += self.current_n;
        p
    }
}

/// The noise phases use their own key, apart from the sensor noise of the same seed.
fn phase_key(seed: u64) -> u64 {
    seed ^ 0x6a09_e667_f3bc_c908
}

/// ∫₀^h e^{A(h−s)} B0 P e^{(Ω − decay·I) s} ds, 3 × (2N+1), for the fin coefficients
/// (`force`, `moment`) of P, by one Van Loan exponential.
pub(crate) fn damped_forcing(
    model: &YawModel,
    force: &[f64],
    moment: &[f64],
    freq: f64,
    h: f64,
    decay: f64,
) -> Result<DMatrix<f64>> {
    let k = force.len();
    let mut om = crate::discretize::basis_generator(k / 2, 2.0 * PI * freq);
    for i in 0..k {
        om[(i, i)] -= decay;
    }
    let mut m = DMatrix::zeros(3 + k, 3 + k);
    m.view_mut((0, 0), (3, 3)).copy_from(&model.A);
    for i in 0..k {
        for r in 0..3 {
            m[(r, 3 + i)] = model.B0[(r, 0)] * force[i] + model.B0[(r, 1)] * moment[i];
        }
    }
    m.view_mut((3, 3), (k, k)).copy_from(&om);
    let e = crate::expm::expm_dyn(&(m * h))
        .ok_or_else(|| Error::invalid("servo_tau_s", 1.0 / decay, "exponential not finite"))?;
    Ok(e.view((0, 3), (3, k)).into_owned())
}

/// W = ∫₀^h e^{A(h−s)} B0 e_axis \[1, 0\] e^{Ω_w s} ds for one sinusoid (5 × 5 Van Loan).
pub(crate) fn sinusoid_step(
    model: &YawModel,
    axis: Axis,
    omega: f64,
    h: f64,
) -> Result<Matrix3x2<f64>> {
    let mut m = SMatrix::<f64, 5, 5>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&model.A);
    m.fixed_view_mut::<3, 1>(0, 3)
        .copy_from(&model.B0.column(axis.column()));
    m[(3, 4)] = omega;
    m[(4, 3)] = -omega;
    let e = crate::expm::expm(&(m * h))
        .ok_or_else(|| Error::invalid("disturbance", omega, "exponential not finite"))?;
    Ok(e.fixed_view::<3, 2>(0, 3).into_owned())
}

/// The exact per-output-step propagation of the plant effects (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct EffectStep {
    /// e^{−h/τ} (0 without a lag).
    pub decay: f64,
    /// G_b φ_j at the output phases of one fin period (empty without a lag).
    pub lag: Vec<Vector3<f64>>,
    /// The sinusoids, each with its W (scaled by the amplitude) and e^{Ω_w h}.
    pub sinusoids: Vec<(Component, Matrix3x2<f64>, Matrix2<f64>)>,
}

impl EffectStep {
    /// The propagation over h = T_f / points_per_period at the phases `phases` (φ at each
    /// output phase), for the servo lag `tau` \[s\] and the sinusoids `components`.
    pub fn new(
        model: &YawModel,
        pair: &PairCoefficients,
        freq: f64,
        h: f64,
        phases: &[Vec<f64>],
        tau: Option<f64>,
        components: &[Component],
    ) -> Result<Self> {
        let (decay, lag) = match tau {
            Some(tau) => {
                let g = damped_forcing(model, &pair.force_b, &pair.moment_b, freq, h, 1.0 / tau)?;
                let lag = phases
                    .iter()
                    .map(|p| {
                        let v = &g * DMatrix::from_column_slice(p.len(), 1, p);
                        Vector3::new(v[0], v[1], v[2])
                    })
                    .collect();
                ((-h / tau).exp(), lag)
            }
            None => (0.0, Vec::new()),
        };
        let sinusoids = components
            .iter()
            .map(|c| {
                let w = sinusoid_step(model, c.axis, c.omega, h)? * c.amplitude;
                let (sn, cs) = (c.omega * h).sin_cos();
                Ok((*c, w, Matrix2::new(cs, sn, -sn, cs)))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(EffectStep {
            decay,
            lag,
            sinusoids,
        })
    }

    /// The oscillator states (sin θ, cos θ) of every sinusoid at time `t`.
    pub(crate) fn oscillators(&self, t: f64, out: &mut Vec<Vector2<f64>>) {
        out.clear();
        out.extend(self.sinusoids.iter().map(|(c, _, _)| {
            let (sn, cs) = (c.omega * t + c.phase).sin_cos();
            Vector2::new(sn, cs)
        }));
    }

    /// The disturbance (Y_d, N_d) of the sinusoids at the oscillator states `osc`.
    pub fn value(&self, osc: &[Vector2<f64>]) -> (f64, f64) {
        let (mut y, mut n) = (0.0, 0.0);
        for ((c, _, _), s) in self.sinusoids.iter().zip(osc) {
            let v = c.amplitude * s[0];
            match c.axis {
                Axis::Y => y += v,
                Axis::N => n += v,
            }
        }
        (y, n)
    }

    /// The part of one output step the effects add, from phase `phase` with actual bias
    /// `beta` and command `command`; advances the oscillators and returns the new bias.
    pub(crate) fn advance(
        &self,
        phase: usize,
        beta: f64,
        command: f64,
        osc: &mut [Vector2<f64>],
        x: &mut Vector3<f64>,
    ) -> f64 {
        for ((_, w, rot), s) in self.sinusoids.iter().zip(osc.iter_mut()) {
            *x += w * *s;
            *s = rot * *s;
        }
        if self.lag.is_empty() {
            command
        } else {
            *x += self.lag[phase] * (beta - command);
            command + (beta - command) * self.decay
        }
    }
}
