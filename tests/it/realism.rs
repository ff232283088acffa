//! The plant effects of `sim::effects` (fin servo lag, current, waves, band-limited noise):
//! exact propagation against a fine RK4 integration, the τ → 0 limit, the effect of a lag on
//! settling, the integral action against a current, reproducibility, and the CLI options.

use crate::common;
use bauv::discretize::OperatingPoint;

use crate::common::{bauv, code, plant, point, setpoint, stderr, stdout};
use bauv::FinData;
use bauv::analysis::DesignSpec;
use bauv::control::lqr::LqrController;
use bauv::fin::basis;
use bauv::robust::{Distribution, Evaluator, RobustRequest, Uncertainty, run};
use bauv::robust::{Realism, RealisticLqr};
use bauv::sim::effects::{Axis, BandNoise, Disturbance, Spectrum, Wave};
use bauv::sim::step::StepSpec;
use bauv::sim::{Controller, HybridPlant, OpenLoop, TimeResponse};
use nalgebra::Vector3;
use std::f64::consts::PI;

const FREQ: f64 = 8.0;
const PPP: usize = 20;

fn effects(tau: Option<f64>, d: &Disturbance, seed: u64) -> HybridPlant {
    HybridPlant::with_effects(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.1,
        },
        PPP,
        tau,
        d,
        seed,
    )
    .unwrap()
}

fn bias_sequence() -> OpenLoop {
    OpenLoop(
        [0.0, 2.0, -1.0, 3.0, 0.5, -2.5, 1.0, 0.0, 1.5, -0.5, 2.0]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect(),
    )
}

/// RK4 with `sub` steps per output step of (x, β) under the held commands of `r`, the fin
/// forcing evaluated from its Fourier series and the disturbance of `d` (components keyed by
/// `seed`); the largest difference from `r` in (v, r, ψ) and in β.
fn rk4_error(
    r: &TimeResponse,
    tau: Option<f64>,
    d: &Disturbance,
    seed: u64,
    sub: usize,
) -> (f64, f64) {
    let model = plant();
    let fins = FinData::default();
    let pair = fins.pair(0.1);
    let comps = d.components(seed);
    let n = fins.harmonics();
    let omega = 2.0 * PI * FREQ;
    let per_sample = 4 * PPP;
    let h = 1.0 / (FREQ * PPP as f64);
    let dt = h / sub as f64;
    let rhs = |t: f64, x: &Vector3<f64>, beta: f64, command: f64| -> (Vector3<f64>, f64) {
        let (mut fy, mut mz) = pair.inputs(&basis(n, omega, t), beta);
        fy += d.current_y;
        mz += d.current_n;
        for c in &comps {
            let v = c.amplitude * (c.omega * t + c.phase).sin();
            match c.axis {
                Axis::Y => fy += v,
                Axis::N => mz += v,
            }
        }
        let dx = model.A * x + model.B0 * nalgebra::Vector2::new(fy, mz);
        let db = match tau {
            Some(tau) => (command - beta) / tau,
            None => 0.0,
        };
        (dx, db)
    };
    let commands = &r.samples.beta;
    let (mut x, mut beta) = (Vector3::zeros(), 0.0);
    let (mut err_x, mut err_b) = (0.0f64, 0.0f64);
    for i in 0..r.t.len() {
        let got = Vector3::new(r.v[i], r.r[i], r.psi[i]);
        err_x = err_x.max((got - x).amax());
        if tau.is_some() && i + 1 < r.t.len() {
            err_b = err_b.max((r.beta[i] - beta).abs());
        }
        if i + 1 == r.t.len() {
            break;
        }
        let command = commands[i / per_sample];
        if tau.is_none() {
            beta = command;
        }
        for s in 0..sub {
            let t = i as f64 * h + s as f64 * dt;
            let (k1, l1) = rhs(t, &x, beta, command);
            let (k2, l2) = rhs(
                t + dt / 2.0,
                &(x + k1 * dt / 2.0),
                beta + l1 * dt / 2.0,
                command,
            );
            let (k3, l3) = rhs(
                t + dt / 2.0,
                &(x + k2 * dt / 2.0),
                beta + l2 * dt / 2.0,
                command,
            );
            let (k4, l4) = rhs(t + dt, &(x + k3 * dt), beta + l3 * dt, command);
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            beta += (l1 + 2.0 * l2 + 2.0 * l3 + l4) * (dt / 6.0);
        }
    }
    (err_x, err_b)
}

fn waves() -> Disturbance {
    Disturbance {
        current_y: 0.8,
        current_n: -0.05,
        waves: vec![
            // Exactly the fin frequency and its second harmonic.
            Wave {
                axis: Axis::Y,
                amplitude: 3.0,
                freq_hz: FREQ,
                phase_deg: 30.0,
            },
            Wave {
                axis: Axis::N,
                amplitude: 0.2,
                freq_hz: 2.0 * FREQ,
                phase_deg: 0.0,
            },
            // A ratio to the fin frequency that is not whole.
            Wave {
                axis: Axis::Y,
                amplitude: 2.0,
                freq_hz: FREQ / 2f64.sqrt() / 7.0,
                phase_deg: -45.0,
            },
        ],
        noise: vec![BandNoise {
            axis: Axis::N,
            spectrum: Spectrum::Flat,
            rms: 0.1,
            height_m: 0.0,
            period_s: 0.0,
            gain: 0.0,
            lo_hz: 0.1,
            hi_hz: 1.5,
            components: 8,
        }],
    }
}

#[test]
fn the_servo_lag_is_exact_against_a_fine_rk4() {
    let d = Disturbance::default();
    let r = effects(Some(0.08), &d, 1)
        .simulate(&mut bias_sequence(), 5.0)
        .unwrap();
    let (ex, eb) = rk4_error(&r, Some(0.08), &d, 1, 64);
    eprintln!("servo lag vs RK4: state {ex:.3e}, bias {eb:.3e}");
    assert!(ex < 1e-9 && eb < 1e-12, "state {ex:e}, bias {eb:e}");
    // The lagged bias is continuous and reaches its command.
    assert!(r.beta_command.is_some());
    assert_eq!(r.beta[0], 0.0);
}

#[test]
fn disturbances_are_exact_against_a_fine_rk4_at_a_fin_harmonic_and_off_it() {
    let d = waves();
    let r = effects(Some(0.05), &d, 7)
        .simulate(&mut bias_sequence(), 5.0)
        .unwrap();
    let (ex, eb) = rk4_error(&r, Some(0.05), &d, 7, 64);
    eprintln!("lag + current + waves + noise vs RK4: state {ex:.3e}, bias {eb:.3e}");
    assert!(ex < 1e-9 && eb < 1e-12, "state {ex:e}, bias {eb:e}");
    let (y, n) = (r.y_d.as_ref().unwrap(), r.n_d.as_ref().unwrap());
    assert_eq!(y.len(), r.t.len());
    assert!((y[0] - (0.8 + 3.0 * 0.5 + 2.0 * (-PI / 4.0).sin())).abs() < 1e-12);
    assert!(n.iter().any(|v| (v + 0.05).abs() > 0.01));
}

#[test]
fn a_vanishing_lag_recovers_the_unlagged_plant() {
    let unlagged = HybridPlant::new(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.1,
        },
        PPP,
    )
    .unwrap()
    .simulate(&mut bias_sequence(), 5.0)
    .unwrap();
    let diff = |tau: f64| {
        let lagged = effects(Some(tau), &Disturbance::default(), 1)
            .simulate(&mut bias_sequence(), 5.0)
            .unwrap();
        (0..unlagged.t.len())
            .map(|i| {
                (unlagged.psi[i] - lagged.psi[i])
                    .abs()
                    .max((unlagged.v[i] - lagged.v[i]).abs())
                    .max((unlagged.r[i] - lagged.r[i]).abs())
            })
            .fold(0.0, f64::max)
    };
    // The lagged plant differs from the unlagged one by O(τ) (each switch arrives about τ
    // late), so the difference shrinks in proportion to τ down to rounding.
    let (d6, d7, d9) = (diff(1e-6), diff(1e-7), diff(1e-9));
    eprintln!("lag vs none: τ 1e-6 s {d6:.3e}, 1e-7 s {d7:.3e}, 1e-9 s {d9:.3e}");
    assert!((d6 / d7 - 10.0).abs() < 0.1, "{d6:e} {d7:e}");
    assert!(d9 < 1e-9, "{d9:e}");
}

fn lqr_step(tau: Option<f64>, d: &Disturbance) -> (Option<f64>, TimeResponse) {
    let p = point(FREQ, 0.0, 4);
    let hybrid = HybridPlant::with_effects(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.0,
        },
        PPP,
        tau,
        d,
        1,
    )
    .unwrap();
    let spec = StepSpec {
        horizon: 40.0,
        points_per_period: PPP,
        ..StepSpec::default()
    };
    let mut c = LqrController::new(p.lqr.as_ref().unwrap(), setpoint());
    let (m, r) = spec.run(&hybrid, &mut c).unwrap();
    (m.settling_time, r)
}

#[test]
fn a_servo_lag_delays_settling_and_one_past_the_delay_margin_destabilizes() {
    let d = Disturbance::default();
    let settle = |tau| lqr_step(tau, &d).0;
    let (none, small, large) = (settle(None), settle(Some(0.02)), settle(Some(0.05)));
    eprintln!("settling: no lag {none:?}, τ 0.02 s {small:?}, τ 0.05 s {large:?}");
    let (none, small, large) = (none.unwrap(), small.unwrap(), large.unwrap());
    assert!(none <= small && small < large, "{none} {small} {large}");
    // The loop's delay margin at 8 Hz on the cg is 0.095 s; a lag of 0.15 s (about that
    // much delay at the crossover) leaves the heading diverging.
    let (t, r) = lqr_step(Some(0.15), &d);
    assert!(t.is_none());
    assert!(r.samples.psi.last().unwrap().abs() > 1.0);
}

#[test]
fn integral_action_removes_the_sampled_error_under_a_current_and_a_pure_p_does_not() {
    let d = Disturbance {
        current_y: 2.0,
        current_n: 0.1,
        ..Disturbance::default()
    };
    let (settled, r) = lqr_step(None, &d);
    let last = *r.samples.psi.last().unwrap();
    assert!(settled.is_some());
    assert!(
        (last - setpoint()).abs() < 1e-6,
        "{}",
        (last - setpoint()).to_degrees()
    );

    // The same gain without its integral term (a pure state feedback on ψ − ψ*).
    struct Proportional(nalgebra::RowVector4<f64>, f64);
    impl Controller for Proportional {
        fn bias(&mut self, _: usize, x: &Vector3<f64>) -> f64 {
            -(self.0[0] * x[0] + self.0[1] * x[1] + self.0[2] * (x[2] - self.1))
        }
    }
    let p = point(FREQ, 0.0, 4);
    let hybrid = HybridPlant::with_effects(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.0,
        },
        PPP,
        None,
        &d,
        1,
    )
    .unwrap();
    let gain = p.lqr.as_ref().unwrap().gain;
    let r = hybrid
        .simulate(&mut Proportional(gain, setpoint()), 60.0)
        .unwrap();
    let tail = &r.samples.psi[r.samples.psi.len() - 5..];
    let spread = tail.iter().fold(0.0f64, |m, v| m.max((v - tail[0]).abs()));
    let offset = (tail[tail.len() - 1] - setpoint()).abs();
    eprintln!("pure P under current: offset {:.4}°", offset.to_degrees());
    assert!(
        spread < 1e-6 && offset > 1e-3,
        "spread {spread:e}, offset {offset:e}"
    );
}

#[test]
fn realism_off_builds_the_plain_plant_and_the_same_noise_seed_the_same_run() {
    let plain = HybridPlant::new(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.1,
        },
        PPP,
    )
    .unwrap()
    .simulate(&mut bias_sequence(), 3.0)
    .unwrap();
    let off = effects(None, &Disturbance::default(), 9)
        .simulate(&mut bias_sequence(), 3.0)
        .unwrap();
    assert_eq!(plain, off);
    let run = |seed| {
        let p = point(FREQ, 0.1, 4);
        let realism = Realism {
            noise_deg: 0.1,
            servo_tau_s: Some(0.1),
            disturbance: waves(),
            ..Realism::default()
        };
        let mut c = RealisticLqr::new(p.lqr.as_ref().unwrap().gain, setpoint(), realism, seed);
        effects(Some(0.1), &waves(), seed)
            .simulate(&mut c, 3.0)
            .unwrap()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3).psi, run(4).psi);
}

#[test]
fn realism_is_validated_naming_the_field() {
    let bad = |r: Realism| r.validate().unwrap_err().to_string();
    let e = bad(Realism {
        servo_tau_s: Some(-1.0),
        ..Realism::default()
    });
    assert!(e.contains("servo_tau_s"), "{e}");
    let mut d = waves();
    d.noise[0].hi_hz = 0.05;
    let e = bad(Realism {
        disturbance: d,
        ..Realism::default()
    });
    assert!(e.contains("disturbance.noise[0].hi_hz"), "{e}");
    let mut d = waves();
    d.waves[1].freq_hz = 0.0;
    let e = bad(Realism {
        disturbance: d,
        ..Realism::default()
    });
    assert!(e.contains("disturbance.waves[1].freq_hz"), "{e}");
    let e = serde_json::from_str::<Realism>(r#"{"disturbance": {"curent_y": 1}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("curent_y"), "{e}");
}

#[test]
fn flat_band_noise_has_its_rms_and_pierson_moskowitz_its_peak() {
    let d = Disturbance {
        noise: vec![BandNoise {
            axis: Axis::Y,
            spectrum: Spectrum::Flat,
            rms: 2.0,
            height_m: 0.0,
            period_s: 0.0,
            gain: 0.0,
            lo_hz: 0.1,
            hi_hz: 1.0,
            components: 50,
        }],
        ..Disturbance::default()
    };
    let c = d.components(5);
    let rms = (c
        .iter()
        .map(|c| c.amplitude * c.amplitude / 2.0)
        .sum::<f64>())
    .sqrt();
    assert!((rms - 2.0).abs() < 1e-12);
    assert_eq!(c, d.components(5));
    assert_ne!(c, d.components(6));
    let pm = Disturbance {
        noise: vec![BandNoise {
            axis: Axis::Y,
            spectrum: Spectrum::PiersonMoskowitz,
            rms: 0.0,
            height_m: 0.5,
            period_s: 4.0,
            gain: 10.0,
            lo_hz: 0.05,
            hi_hz: 1.0,
            components: 95,
        }],
        ..Disturbance::default()
    };
    let c = pm.components(1);
    let peak = c
        .iter()
        .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .unwrap();
    // The PM spectrum peaks at ω_p = 2π/T_p (0.25 Hz); bins are 0.01 Hz wide.
    assert!(
        (peak.omega / (2.0 * PI) - 0.25).abs() < 0.011,
        "{}",
        peak.omega
    );
    // Its variance over a wide band is H_s²/16 times gain².
    let var: f64 = c.iter().map(|c| c.amplitude * c.amplitude / 2.0).sum();
    assert!((var / (100.0 * 0.25 / 16.0) - 1.0).abs() < 0.05, "{var}");
}

fn plant_effects() -> Realism {
    Realism {
        servo_tau_s: Some(0.03),
        disturbance: Disturbance {
            current_y: 0.5,
            current_n: -0.02,
            waves: vec![
                Wave {
                    axis: Axis::N,
                    amplitude: 0.005,
                    freq_hz: 0.3,
                    phase_deg: 10.0,
                },
                Wave {
                    axis: Axis::Y,
                    amplitude: 1.0,
                    freq_hz: FREQ,
                    phase_deg: 0.0,
                },
            ],
            noise: Vec::new(),
        },
        ..Realism::default()
    }
}

fn effects_request(realism: Realism) -> RobustRequest {
    let mut u = Uncertainty::none();
    u.push_list(Distribution::Uniform, "n_r=0.1,f_b=0.1")
        .unwrap();
    RobustRequest {
        design: DesignSpec {
            freq: FREQ,
            d_cg: 0.05,
            ..DesignSpec::default()
        },
        uncertainty: u,
        samples: 6,
        seed: 3,
        realism,
        ..RobustRequest::default()
    }
}

#[test]
fn a_monte_carlo_sample_with_plant_effects_equals_the_hybrid_simulation() {
    let current = Realism {
        disturbance: Disturbance {
            current_y: 1.5,
            current_n: -0.05,
            ..Disturbance::default()
        },
        ..Realism::default()
    };
    // Point by point (lag and waves), and the fast path (a constant current only).
    for realism in [plant_effects(), current] {
        let req = effects_request(realism);
        let ev = Evaluator::new(&req).unwrap();
        // The Monte Carlo's step is the one step definition.
        let spec: StepSpec = req.step;
        let s = &spec;
        let mut settled = 0;
        for i in 0..6 {
            let rec = ev.sample(i).unwrap();
            let p = ev.perturb(&rec.delta).unwrap();
            let plant = p.vehicle.model().unwrap();
            let hybrid = req
                .realism
                .plant(
                    &plant,
                    &p.fins,
                    OperatingPoint {
                        freq: FREQ,
                        n_s: 4,
                        d_cg: p.d_cg,
                    },
                    s.points_per_period,
                    0,
                )
                .unwrap();
            let mut c =
                RealisticLqr::new(ev.design().gain, spec.setpoint(), req.realism.clone(), 0);
            let (sim, _) = spec.run(&hybrid, &mut c).unwrap();
            let step = rec.figures.step.unwrap();
            let t = |v: Option<f64>| v.unwrap_or(-1.0);
            assert!((t(step.settling_s) - t(sim.settling_time)).abs() < 1e-9);
            assert!((step.max_bias_deg - sim.max_abs_bias_deg).abs() < 1e-9);
            assert!((step.wrong_way_deg - sim.wrong_way_deg).abs() < 1e-9);
            assert!((step.ripple_deg - sim.ripple_deg).abs() < 1e-9);
            settled += usize::from(step.settling_s.is_some());
        }
        assert!(settled > 0);
    }
    // Every effect off: the run is the plain one.
    let plain = effects_request(Realism::default());
    let off = effects_request(Realism {
        disturbance: Disturbance::default(),
        servo_tau_s: None,
        ..plant_effects()
    });
    assert_eq!(run(&plain).unwrap(), run(&off).unwrap());
}

#[test]
fn the_documented_realism_example_parses() {
    let readme = std::fs::read_to_string("studies/README.md").unwrap();
    let start = readme.find("\"realism\": {\n").unwrap() + "\"realism\": ".len();
    let end = start + readme[start..].find("\n}\n").unwrap() + 2;
    let r: Realism = serde_json::from_str(&readme[start..end]).unwrap();
    r.validate().unwrap();
    assert_eq!(r.servo_tau_s, Some(0.03));
    assert_eq!(r.disturbance.noise[0].spectrum, Spectrum::PiersonMoskowitz);
}

const DESIGN: [&str; 8] = [
    "simulate",
    "--freq",
    "8",
    "--dcg",
    "0",
    "--ns",
    "4",
    "--duration",
];

fn simulate(extra: &[&str]) -> std::process::Output {
    let mut args: Vec<&str> = DESIGN.to_vec();
    args.push("6");
    args.extend_from_slice(extra);
    bauv(&args)
}

#[test]
fn cli_simulate_with_every_effect_off_is_the_plain_loop() {
    let plain = simulate(&[]);
    assert_eq!(code(&plain), 0);
    let off = simulate(&[
        "--noise-deg",
        "0",
        "--quantization-deg",
        "0",
        "--current-y",
        "0",
    ]);
    assert_eq!(stdout(&plain), stdout(&off));
    // The library's plain loop, row for row.
    let p = point(FREQ, 0.0, 4);
    let hybrid = HybridPlant::new(
        &plant(),
        &FinData::default(),
        OperatingPoint {
            freq: FREQ,
            n_s: 4,
            d_cg: 0.0,
        },
        50,
    )
    .unwrap();
    let mut c = LqrController::new(p.lqr.as_ref().unwrap(), setpoint());
    let r = hybrid.simulate(&mut c, 6.0).unwrap();
    assert_eq!(stdout(&plain), bauv::report::text::response_csv(&r));
    assert!(stdout(&plain).starts_with("t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps\n"));
}

#[test]
fn cli_simulate_with_effects_writes_the_lagged_bias_and_the_disturbance() {
    let args = [
        "--servo-tau",
        "0.03",
        "--current-y",
        "0.5",
        "--wave-n",
        "0.03@0.3@10",
        "--noise-y",
        "0.5@0.05:1@16",
        "--pm-n",
        "0.2@4@0.1@0.05:1",
        "--max-bias-deg",
        "20",
        "--anti-windup",
        "--noise-deg",
        "0.05",
        "--noise-seed",
        "5",
    ];
    let a = simulate(&args);
    assert_eq!(code(&a), 0, "{}", stderr(&a));
    let csv = stdout(&a);
    assert!(csv.starts_with(
        "t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps,beta_cmd_deg,y_d_n,n_d_nm\n"
    ));
    assert_eq!(
        csv,
        stdout(&simulate(&args)),
        "the same seed gives the same bytes"
    );
    let mut other = args.to_vec();
    *other.last_mut().unwrap() = "6";
    assert_ne!(csv, stdout(&simulate(&other)));
    // Only a disturbance: no command column.
    let d = stdout(&simulate(&["--current-n", "0.01"]));
    assert!(d.starts_with("t_s,psi_deg,beta_deg,f_y_n,m_z_nm,v_mps,r_degps,y_d_n,n_d_nm\n"));
    // The inverse controller takes the plant effects.
    let inv = simulate(&[
        "--controller",
        "inverse",
        "--servo-tau",
        "0.02",
        "--wave-y",
        "1@0.5",
    ]);
    assert_eq!(code(&inv), 0, "{}", stderr(&inv));
}

#[test]
fn cli_bad_realism_values_exit_2_naming_the_option() {
    for (args, option) in [
        (&["--wave-y", "1@-2"][..], "--wave-y"),
        (&["--wave-n", "1"], "--wave-n"),
        (&["--wave-y", "x@1"], "--wave-y"),
        (&["--noise-y", "1@2:1"], "--noise-y"),
        (&["--noise-n", "-1@0.1:1"], "--noise-n"),
        (&["--noise-y", "1@0.1:1@0"], "--noise-y"),
        (&["--pm-y", "0@4@1@0.1:1"], "--pm-y"),
        (&["--pm-n", "1@4"], "--pm-n"),
        (&["--servo-tau", "0"], "--servo-tau"),
        (&["--servo-tau", "-0.1"], "--servo-tau"),
        (&["--current-y", "nan"], "--current-y"),
        (&["--noise-deg", "-1"], "--noise-deg"),
        (&["--max-bias-deg", "0"], "--max-bias-deg"),
        (
            &["--controller", "inverse", "--max-bias-deg", "5"],
            "--max-bias-deg",
        ),
    ] {
        let o = simulate(args);
        let e = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
        assert!(e.contains(option), "{args:?}: {e}");
    }
    for (args, option) in [
        (&["--servo-tau", "-1"][..], "--servo-tau"),
        (&["--wave-n", "1@0"], "--wave-n"),
        (&["--noise-y", "1@0.1:0.2@99999"], "--noise-y"),
    ] {
        let mut a = vec!["robust", "--samples", "10"];
        a.extend_from_slice(args);
        let o = bauv(&a);
        let e = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {e}");
        assert!(e.contains(option), "{args:?}: {e}");
    }
    // Too much disturbed work is refused before it is done.
    let o = bauv(&[
        "robust",
        "--samples",
        "1000000",
        "--noise-y",
        "1@0.1:1@4000",
        "--duration",
        "60",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--samples"), "{}", stderr(&o));
}

#[test]
fn cli_robust_with_plant_effects_is_reproducible() {
    let args = [
        "robust",
        "--samples",
        "40",
        "--uniform",
        "n_r=0.1",
        "--servo-tau",
        "0.02",
        "--current-y",
        "0.3",
        "--noise-n",
        "0.01@0.05:0.5@8",
        "--json",
    ];
    let a = bauv(&args);
    assert_eq!(code(&a), 0, "{}", stderr(&a));
    assert_eq!(stdout(&a), stdout(&bauv(&args)));
    let plain = bauv(&args[..5]);
    assert_ne!(stdout(&a), stdout(&plain));
}

fn robustness_study(realism: &str, samples: usize) -> String {
    format!(
        r#"{{"name": "r", "kind": "robustness",
            "uncertainty": [{{"param": "n_r", "distribution": "uniform", "width": 0.1}}],
            "points": [{{"name": "a", "freq": 8, "d_cg": 0}}],
            "samples": {samples}, "realism": {realism}}}"#
    )
}

#[test]
fn a_robustness_study_takes_the_plant_effects_and_names_a_bad_field() {
    let ok = robustness_study(
        r#"{"servo_tau_s": 0.02, "disturbance": {"current_y": 0.5,
            "waves": [{"axis": "n", "amplitude": 0.005, "freq_hz": 0.3}]}}"#,
        20,
    );
    common::study(&ok);
    let e = common::parse_err(&robustness_study(
        r#"{"disturbance": {"waves": [{"axis": "n", "amplitude": 1, "freq_hz": -1}]}}"#,
        20,
    ));
    assert!(e.contains("realism.disturbance.waves[0].freq_hz"), "{e}");
    let e = common::parse_err(&robustness_study(r#"{"servo_tau_s": 0}"#, 20));
    assert!(e.contains("realism.servo_tau_s"), "{e}");
    let e = common::parse_err(&robustness_study(
        r#"{"disturbance": {"noise": [{"axis": "z", "lo_hz": 0.1, "hi_hz": 1}]}}"#,
        20,
    ));
    assert!(e.contains("realism"), "{e}");
    // Disturbed work over the limit is refused with the field.
    let e = common::parse_err(&robustness_study(
        r#"{"disturbance": {"noise": [{"axis": "y", "rms": 1, "lo_hz": 0.1, "hi_hz": 1,
            "components": 4000}]}}"#,
        200000,
    ));
    assert!(e.contains("samples"), "{e}");
}
