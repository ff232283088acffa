//! The options several commands share (the design point, the estimator, the realism and the
//! plant effects), their typed value parsers, and the option values that are lists (grid
//! axes, uncertainties, shards).

use std::path::PathBuf;

use bauv::analysis::DesignSpec;
use bauv::control::lqr::LqrWeights;
use clap::Args;

use super::error::{CommandError, bad};

#[derive(Args, Debug)]
pub struct DesignArgs {
    /// Fin flapping frequency f [Hz]
    #[arg(long, value_name = "HZ", default_value = "8", value_parser = positive, allow_hyphen_values = true)]
    pub freq: f64,
    /// Fin position d_cg from the centre of gravity, positive forward [m]
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite, allow_hyphen_values = true)]
    pub dcg: f64,
    /// Fin periods per sample n_s (T* = n_s / f) [whole number ≥ 1]
    #[arg(long, value_name = "N", default_value = "4", value_parser = whole, allow_hyphen_values = true)]
    pub ns: u32,
    /// Diagonal of the LQR state weight Q on (v, r, ψ, x_I) [four non-negative numbers]
    #[arg(long, value_name = "Q1,Q2,Q3,Q4", default_value = "1000,1000,1000,1000", value_parser = weights4, allow_hyphen_values = true)]
    pub q: Weights4,
    /// LQR weight μ on β² [positive]
    #[arg(long, value_name = "MU", default_value = "1.5", value_parser = positive, allow_hyphen_values = true)]
    pub mu: f64,
    /// Tracking-error polynomial coefficients p_{r−1},…,p₀ of the inverse controller
    /// [comma-separated; default deadbeat]
    #[arg(long, value_name = "P1,P0", value_parser = number_list, allow_hyphen_values = true)]
    pub tracking: Option<NumberList>,
}

impl DesignArgs {
    pub fn spec(&self) -> DesignSpec {
        DesignSpec {
            freq: self.freq,
            d_cg: self.dcg,
            n_s: self.ns,
            weights: LqrWeights {
                q: self.q.0,
                mu: self.mu,
            },
            tracking: self.tracking.clone().map(|t| t.0).unwrap_or_default(),
            ..DesignSpec::default()
        }
    }
}

/// Output feedback: what the vehicle measures and the Kalman filter that estimates the rest.
#[derive(Args, Debug)]
pub struct EstimatorArgs {
    /// Measured outputs: psi (heading), psi,r (heading and yaw rate) or full (the whole
    /// state, exactly: the paper's LQR, nothing estimated) [default: full]
    #[arg(long, value_name = "SET")]
    pub measure: Option<String>,
    /// Estimate the LQR gain acts on: current (x̂[k|k], uses the sample just taken) or
    /// predictor (x̂[k|k−1]) [default: current]
    #[arg(long, value_name = "FORM")]
    pub estimator: Option<String>,
    /// Heading sensor noise σ_ψ the filter assumes [deg; default 0.5]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    pub sensor_noise_deg: Option<f64>,
    /// Heading quantization step q_ψ the filter assumes (variance q_ψ²/12) [deg; default 0]
    #[arg(long, value_name = "DEG", value_parser = finite, allow_negative_numbers = true)]
    pub sensor_quantization_deg: Option<f64>,
    /// Gyro noise σ_r the filter assumes, with --measure psi,r [deg/s; default 0.1]
    #[arg(long, value_name = "DEGPS", value_parser = finite, allow_negative_numbers = true)]
    pub gyro_noise_degps: Option<f64>,
    /// Process noise: RMS sway force and yaw moment held over each sample, Y,N [N, N·m;
    /// default 1,0.1]
    #[arg(long, value_name = "Y,N", value_parser = number_list, allow_hyphen_values = true)]
    pub process_noise: Option<NumberList>,
    /// Loop transfer recovery: fictitious input noise values q (Q_f = G W Gᵀ + q B_d B_dᵀ),
    /// comma-separated, each in [0, 1e12]
    #[arg(long, value_name = "Q1,Q2,..", value_parser = number_list, allow_hyphen_values = true)]
    pub ltr: Option<NumberList>,
}

/// Numbers as a user types them: comma-separated.
pub fn comma_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl EstimatorArgs {
    /// The output-feedback spec, `None` for full measurement; estimator options without an
    /// estimator are refused.
    pub fn spec(&self) -> Result<Option<bauv::feedback::FeedbackSpec>, CommandError> {
        self.spec_on(bauv::control::kalman::NoiseModel::default())
    }

    /// As [`EstimatorArgs::spec`], with the filter's noise starting from `base` (the noise
    /// of the simulated sensors and disturbances) before the options given.
    pub fn spec_on(
        &self,
        base: bauv::control::kalman::NoiseModel,
    ) -> Result<Option<bauv::feedback::FeedbackSpec>, CommandError> {
        use bauv::control::kalman::{EstimatorForm, Measurement};
        let measurement = match &self.measure {
            None => Measurement::Full,
            Some(text) => Measurement::parse(text)
                .ok_or_else(|| bad("measure", text, "expected psi, psi,r or full".into()))?,
        };
        let form = match &self.estimator {
            None => EstimatorForm::Current,
            Some(text) => EstimatorForm::parse(text)
                .ok_or_else(|| bad("estimator", text, "expected predictor or current".into()))?,
        };
        let given: Vec<(&str, String)> = [
            ("estimator", self.estimator.clone()),
            (
                "sensor-noise-deg",
                self.sensor_noise_deg.map(|v| v.to_string()),
            ),
            (
                "sensor-quantization-deg",
                self.sensor_quantization_deg.map(|v| v.to_string()),
            ),
            (
                "gyro-noise-degps",
                self.gyro_noise_degps.map(|v| v.to_string()),
            ),
            (
                "process-noise",
                self.process_noise.as_ref().map(|v| comma_list(&v.0)),
            ),
            ("ltr", self.ltr.as_ref().map(|v| comma_list(&v.0))),
        ]
        .into_iter()
        .filter_map(|(o, v)| v.map(|v| (o, v)))
        .collect();
        if measurement == Measurement::Full {
            if let Some((option, value)) = given.first() {
                return Err(bad(
                    option,
                    value,
                    "an estimator option needs --measure psi or psi,r".into(),
                ));
            }
            return Ok(None);
        }
        if measurement == Measurement::Psi
            && let Some(v) = self.gyro_noise_degps
        {
            return Err(bad(
                "gyro-noise-degps",
                &v.to_string(),
                "the gyro is measured only with --measure psi,r".into(),
            ));
        }
        let mut fb = bauv::feedback::FeedbackSpec {
            measurement,
            form,
            noise: base,
            ..Default::default()
        };
        if let Some(v) = self.sensor_noise_deg {
            fb.noise.heading_noise_deg = v;
        }
        if let Some(v) = self.sensor_quantization_deg {
            fb.noise.quantization_deg = v;
        }
        if let Some(v) = self.gyro_noise_degps {
            fb.noise.gyro_noise_degps = v;
        }
        if let Some(p) = &self.process_noise {
            let [y, n]: [f64; 2] = p.0.clone().try_into().map_err(|v: Vec<f64>| {
                let typed: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                bad(
                    "process-noise",
                    &typed.join(","),
                    format!(
                        "has {} number{}, expected Y,N",
                        v.len(),
                        if v.len() == 1 { "" } else { "s" }
                    ),
                )
            })?;
            fb.noise.sway_force_n = y;
            fb.noise.yaw_moment_nm = n;
        }
        if let Some(q) = &self.ltr {
            fb.ltr = q.0.clone();
        }
        Ok(Some(fb))
    }
}

/// The realism options, shared by `simulate` and `robust`: the sampled law of the optimal
/// controller, then the effects on the continuous plant.
#[derive(Args, Debug)]
pub struct RealismArgs {
    /// Fin bias saturation |β| ≤ B of the optimal controller [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true)]
    pub max_bias_deg: Option<f64>,
    /// Largest change of β per switch of the optimal controller [deg]
    #[arg(long, value_name = "DEG", value_parser = positive, allow_negative_numbers = true)]
    pub rate_limit_deg: Option<f64>,
    /// Anti-windup of the integral state (conditional integration) when a limit binds
    #[arg(long)]
    pub anti_windup: bool,
    /// Heading sensor noise σ [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    pub noise_deg: f64,
    /// Heading quantization step [deg]
    #[arg(long, value_name = "DEG", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    pub quantization_deg: f64,
    /// Yaw-rate gyro noise σ_r of the simulated sensor, read by an estimator with
    /// --measure psi,r [deg/s]
    #[arg(long, value_name = "DEGPS", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    pub rate_noise_degps: f64,
    /// One sample of computation delay
    #[arg(long)]
    pub delay: bool,
    #[command(flatten)]
    pub effects: PlantEffectArgs,
}

impl RealismArgs {
    pub fn realism(&self) -> Result<bauv::robust::Realism, CommandError> {
        Ok(bauv::robust::Realism {
            max_bias_deg: self.max_bias_deg,
            rate_limit_deg: self.rate_limit_deg,
            anti_windup: self.anti_windup,
            noise_deg: self.noise_deg,
            quantization_deg: self.quantization_deg,
            delay: self.delay,
            servo_tau_s: self.effects.servo_tau,
            disturbance: self.effects.disturbance()?,
            gyro_noise_degps: self.rate_noise_degps,
        })
    }
}

/// The effects on the continuous plant, shared by `simulate` and `robust`.
#[derive(Args, Debug)]
pub struct PlantEffectArgs {
    /// First-order fin servo lag: time constant τ of β̇ = (β_c − β)/τ [s]
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    pub servo_tau: Option<f64>,
    /// Constant current sway force, added to the fins' F_y [N]
    #[arg(long, value_name = "N", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    pub current_y: f64,
    /// Constant current yaw moment, added to the fins' M_z [N·m]
    #[arg(long, value_name = "NM", default_value = "0", value_parser = finite, allow_negative_numbers = true)]
    pub current_n: f64,
    /// Sinusoidal sway force AMP@FREQ[@PHASE]: amplitude [N], frequency [Hz], phase [deg]
    /// (repeatable)
    #[arg(long, value_name = "AMP@HZ[@DEG]", allow_hyphen_values = true)]
    pub wave_y: Vec<String>,
    /// Sinusoidal yaw moment AMP@FREQ[@PHASE]: amplitude [N·m], frequency [Hz], phase [deg]
    /// (repeatable)
    #[arg(long, value_name = "AMP@HZ[@DEG]", allow_hyphen_values = true)]
    pub wave_n: Vec<String>,
    /// Band-limited sway force noise, flat spectrum RMS@LO:HI[@M]: RMS [N], band [Hz], M
    /// random-phase sinusoids (default 32) (repeatable)
    #[arg(long, value_name = "RMS@LO:HI[@M]", allow_hyphen_values = true)]
    pub noise_y: Vec<String>,
    /// Band-limited yaw moment noise, flat spectrum RMS@LO:HI[@M]: RMS [N·m], band [Hz], M
    /// sinusoids (default 32) (repeatable)
    #[arg(long, value_name = "RMS@LO:HI[@M]", allow_hyphen_values = true)]
    pub noise_n: Vec<String>,
    /// Pierson–Moskowitz sway force HS@TP@GAIN@LO:HI[@M]: significant height [m], peak
    /// period [s], force per metre of elevation [N/m], band [Hz], M sinusoids (repeatable)
    #[arg(long, value_name = "HS@TP@GAIN@LO:HI[@M]", allow_hyphen_values = true)]
    pub pm_y: Vec<String>,
    /// Pierson–Moskowitz yaw moment HS@TP@GAIN@LO:HI[@M]: as --pm-y, GAIN in N·m/m
    /// (repeatable)
    #[arg(long, value_name = "HS@TP@GAIN@LO:HI[@M]", allow_hyphen_values = true)]
    pub pm_n: Vec<String>,
}

impl PlantEffectArgs {
    pub fn disturbance(&self) -> Result<bauv::sim::effects::Disturbance, CommandError> {
        use bauv::sim::effects::{Axis, BandNoise, Disturbance, Wave};
        let bad = |option: &str, value: &str, reason: String| CommandError::Option {
            option: option.into(),
            value: format!("'{value}'"),
            reason,
        };
        let mut d = Disturbance {
            current_y: self.current_y,
            current_n: self.current_n,
            ..Disturbance::default()
        };
        for (option, axis, items) in [
            ("wave-y", Axis::Y, &self.wave_y),
            ("wave-n", Axis::N, &self.wave_n),
        ] {
            for text in items {
                d.waves
                    .push(Wave::parse(axis, text).map_err(|e| bad(option, text, e))?);
            }
        }
        type Parse = fn(Axis, &str) -> Result<BandNoise, String>;
        let flat: Parse = BandNoise::parse_flat;
        let pm: Parse = BandNoise::parse_pierson_moskowitz;
        for (option, axis, items, parse) in [
            ("noise-y", Axis::Y, &self.noise_y, flat),
            ("noise-n", Axis::N, &self.noise_n, flat),
            ("pm-y", Axis::Y, &self.pm_y, pm),
            ("pm-n", Axis::N, &self.pm_n, pm),
        ] {
            for text in items {
                d.noise
                    .push(parse(axis, text).map_err(|e| bad(option, text, e))?);
            }
        }
        Ok(d)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Weights4(pub [f64; 4]);

#[derive(Clone, Debug)]
pub struct NumberList(pub Vec<f64>);

/// A value as shown in a message: cut short when long.
pub fn shown(s: &str) -> String {
    let s = &bauv::error::printable(s);
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!(
            "{}… ({} characters)",
            s.chars().take(24).collect::<String>(),
            s.chars().count()
        )
    }
}

/// A finite number (the library's [`bauv::error::check_finite`]).
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", shown(s)))?;
    bauv::error::check_finite("", v)
        .map(|()| v)
        .map_err(|_| format!("'{}' is not a finite number", shown(s)))
}

/// A finite positive number (the library's [`bauv::error::check_positive`]).
pub fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    bauv::error::check_positive("", v)
        .map(|()| v)
        .map_err(|_| format!("'{}' must be positive", shown(s)))
}

/// A whole number from 1 (the library's [`bauv::study::fields::at_least_one`]).
pub fn whole(s: &str) -> Result<u32, String> {
    let message = || format!("'{}' must be a whole number from 1 to 4294967295", shown(s));
    let v = s.trim().parse::<u32>().map_err(|_| message())?;
    bauv::study::fields::at_least_one("", v)
        .map(|()| v)
        .map_err(|_| message())
}

pub fn whole_usize(s: &str) -> Result<usize, String> {
    whole(s).map(|v| v as usize)
}

pub fn number_list(s: &str) -> Result<NumberList, String> {
    s.split(',')
        .map(finite)
        .collect::<Result<Vec<_>, _>>()
        .map(NumberList)
}

pub fn weights4(s: &str) -> Result<Weights4, String> {
    let v = number_list(s)?.0;
    let q: [f64; 4] = v
        .try_into()
        .map_err(|v: Vec<f64>| format!("'{}' has {} numbers, Q needs 4", shown(s), v.len()))?;
    if let Some(x) = q.iter().find(|x| **x < 0.0) {
        return Err(format!(
            "'{}' has a negative weight {x}; weights are non-negative",
            shown(s)
        ));
    }
    Ok(Weights4(q))
}

/// One grid axis (`start:stop:count` or a list) of `option`; frequencies must be positive.
pub fn axis(option: &str, text: &str) -> Result<Vec<f64>, CommandError> {
    let v = bauv::sweep::parse_values(option, text)
        .map_err(|e| bad(option, text, e.reason().to_string()))?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            option,
            text,
            "the range overflows: its values are not finite numbers".into(),
        ));
    }
    if option == "freq"
        && let Some(f) = v.iter().find(|f| **f <= 0.0)
    {
        return Err(bad(option, text, format!("{f} is not positive")));
    }
    Ok(v)
}

/// The uncertainty of `--uniform` and `--normal`.
pub fn uncertainty(
    uniform: &Option<String>,
    normal: &Option<String>,
) -> Result<bauv::robust::Uncertainty, CommandError> {
    use bauv::robust::{Distribution, Uncertainty};
    let mut u = Uncertainty::none();
    for (option, dist, text) in [
        ("uniform", Distribution::Uniform, uniform),
        ("normal", Distribution::Normal, normal),
    ] {
        if let Some(text) = text {
            u.push_list(dist, text)
                .map_err(|e| bad(option, text, format!("{}: {}", e.field(), e.reason())))?;
        }
    }
    Ok(u)
}

/// `--shard K/M` with its `--out FILE`.
pub fn shard(
    text: &Option<String>,
    out: &Option<PathBuf>,
) -> Result<Option<(bauv::shard::Shard, PathBuf)>, CommandError> {
    match (text, out) {
        (Some(text), Some(out)) => {
            let shard = bauv::shard::Shard::parse(text).ok_or_else(|| {
                bad(
                    "shard",
                    text,
                    "expected K/M with 0 ≤ K < M, e.g. 0/4".into(),
                )
            })?;
            Ok(Some((shard, out.clone())))
        }
        _ => Ok(None),
    }
}
