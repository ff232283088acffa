//! Hybrid intersample simulation under the optimal controller (paper Figs. 6–9), and the
//! step figures measured on it.

use crate::common;
use bauv::discretize::OperatingPoint;

use crate::common::{plant, point, setpoint};
use bauv::FinData;
use bauv::control::lqr::LqrController;
use bauv::sim::step::{StepFigures, StepSpec};
use bauv::sim::{HybridPlant, OpenLoop, TimeResponse};
use nalgebra::Vector3;

fn hybrid(freq: f64, d_cg: f64) -> HybridPlant {
    HybridPlant::new(
        &plant(),
        &FinData::default(),
        OperatingPoint { freq, n_s: 4, d_cg },
        50,
    )
    .unwrap()
}

fn optimal(freq: f64, d_cg: f64, duration: f64) -> TimeResponse {
    let p = point(freq, d_cg, 4);
    let mut c = LqrController::new(p.lqr.as_ref().unwrap(), setpoint());
    hybrid(freq, d_cg).simulate(&mut c, duration).unwrap()
}

/// The 15° step at 50 points per fin period over `duration`, and its figures.
fn step(freq: f64, d_cg: f64, duration: f64) -> (StepFigures, TimeResponse) {
    let spec = StepSpec {
        horizon: duration,
        points_per_period: 50,
        ..StepSpec::default()
    };
    let r = optimal(freq, d_cg, duration);
    (spec.measure(&hybrid(freq, d_cg), &r), r)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn fig6_eight_hz_on_the_cg_settles_in_about_five_seconds_with_small_bias() {
    let (m, r) = step(8.0, 0.0, 20.0);
    let ts = m.settling_time.expect("settles");
    assert!(m.settled);
    assert!((4.0..=5.5).contains(&ts), "settling time {ts}");
    assert!(
        m.max_abs_bias_deg < 3.0,
        "max |β| = {}°",
        m.max_abs_bias_deg
    );
    assert!((m.max_abs_bias_deg - 1.42).abs() < 0.05);
    // The samples reach ψ* in the terminal phase; the intersample ripple is small.
    assert!(
        m.terminal_sample_error_deg < 1e-3,
        "{}",
        m.terminal_sample_error_deg
    );
    assert!(m.ripple_deg < 0.5);
    // 2 500 output points per 12.5 s: at least 50 per fin period.
    assert!(r.t.len() >= (20.0 * 8.0 * 50.0) as usize);
    // The first sample is set by the zero-bias fin force alone: y[1] = C d ≈ +1.62°.
    let d = point(8.0, 0.0, 4).model.d;
    assert!((r.samples.psi[1] - d[2]).abs() < 1e-12 && (d[2].to_degrees() - 1.62).abs() < 0.01);
}

#[test]
fn fig7_fins_ahead_of_the_cg_swing_the_wrong_way_first() {
    let r = optimal(8.0, 0.15, 20.0);
    let s = &r.samples;
    assert!(
        (s.psi[1].to_degrees() + 1.46).abs() < 0.01,
        "ψ[1] = {}°",
        s.psi[1].to_degrees()
    );
    let (m, _) = step(8.0, 0.15, 20.0);
    assert!(
        m.wrong_way_deg > 1.4,
        "wrong-way swing {}°",
        m.wrong_way_deg
    );
    assert!(m.settling_time.is_some() && m.terminal_sample_error_deg < 1e-3);
    assert!((m.first_sample_deg - s.psi[1].to_degrees()).abs() < 1e-12);
    // The most negative heading comes in the first second.
    let (i, _) = r
        .psi
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    assert!(r.t[i] < 1.0);
}

#[test]
fn six_hz_needs_more_bias_and_ripples_more() {
    let (m8, _) = step(8.0, 0.0, 20.0);
    let (m6, r6) = step(6.0, 0.0, 20.0);
    assert!(m6.max_abs_bias_deg > m8.max_abs_bias_deg);
    assert!(
        m6.ripple_deg > m8.ripple_deg,
        "ripple 6 Hz {} vs 8 Hz {}",
        m6.ripple_deg,
        m8.ripple_deg
    );
    // Paper Case 2: |F_y| < 60 N and |M_z| < 1 N·m hold per fin (half the pair's values).
    assert!(max_abs(&r6.f_y) / 2.0 < 60.0 && max_abs(&r6.m_z) / 2.0 < 1.0);
    let (o6, _) = step(6.0, 0.15, 30.0);
    assert!(
        o6.overshoot_deg > 2.0 * m6.overshoot_deg,
        "6 Hz, 0.15 m overshoot {}",
        o6.overshoot_deg
    );
}

#[test]
fn samples_of_the_hybrid_simulation_equal_the_discrete_model() {
    for (f, d, ns, ppp) in [
        (8.0, 0.15, 4, 50),
        (6.0, 0.0, 4, 37),
        (3.0, -0.2, 2, 64),
        (10.0, 0.3, 1, 1),
    ] {
        let m = point(f, d, ns).model;
        let hp = HybridPlant::new(
            &plant(),
            &FinData::default(),
            OperatingPoint {
                freq: f,
                n_s: ns,
                d_cg: d,
            },
            ppp,
        )
        .unwrap();
        let betas: Vec<f64> = (0..40).map(|k| 0.05 * ((k as f64) * 0.7).sin()).collect();
        let r = hp
            .simulate(&mut OpenLoop(betas.clone()), 40.0 * m.period)
            .unwrap();
        // One-step identity x[k+1] = A_d x[k] + B_d β_k + d at every sample (a step-by-step
        // check: the open-loop plant is unstable, so whole trajectories amplify rounding).
        let s = &r.samples;
        let x = |k: usize| Vector3::new(s.v[k], s.r[k], s.psi[k]);
        assert_eq!(s.t.len(), 41);
        for (k, &beta) in betas.iter().enumerate() {
            assert_eq!(s.beta[k], beta);
            let want = m.A_d * x(k) + m.B_d * beta + m.d;
            assert!(
                (x(k + 1) - want).norm() <= 1e-12 * (1.0 + want.norm()),
                "{f} Hz k = {k}: {} vs {want}",
                x(k + 1)
            );
            assert!((s.t[k] - k as f64 * m.period).abs() < 1e-12);
        }
    }
}

#[test]
fn intersample_forces_follow_the_fin_model() {
    let r = optimal(8.0, 0.15, 2.0);
    let fins = FinData::default();
    for i in (0..r.t.len()).step_by(7) {
        let (t, b) = (r.t[i], r.beta[i]);
        let fy = 2.0 * fins.force(8.0, t, b);
        let mz = 2.0 * (0.15 * fins.force(8.0, t, b) + fins.moment(8.0, t, b));
        assert!(
            (r.f_y[i] - fy).abs() < 1e-9 && (r.m_z[i] - mz).abs() < 1e-9,
            "t = {t}"
        );
    }
}

#[test]
fn a_heading_that_never_stays_in_the_band_is_not_settled_whatever_the_horizon() {
    // 6 Hz, d_cg = 0.15 m (Fig. 9): the periodic steady state swings 0.43° from ψ* between
    // samples, beyond the ±0.3° band, so hundreds of points of every late fin period lie
    // outside it. The settling time used to track the end of the run (19.967 s, 39.967 s).
    let tol = 0.02 * 15.0;
    for duration in [20.0, 40.0] {
        let (m, r) = step(6.0, 0.15, duration);
        assert!(!m.settled, "{duration} s: {m:?}");
        assert_eq!(m.settling_time, None);
        let t_end = *r.t.last().unwrap();
        let outside =
            r.t.iter()
                .zip(&r.psi)
                .filter(|&(&t, &p)| t >= t_end - 5.0 && (p.to_degrees() - 15.0).abs() > tol)
                .count();
        assert!(outside > 300, "{duration} s: {outside} points outside");
        let dev = m.steady_state_deviation_deg.unwrap();
        assert!(dev > tol && (dev - 0.432).abs() < 1e-3, "{dev}");
    }
    // The figures that do not depend on settling are the run's own.
    let (m20, _) = step(6.0, 0.15, 20.0);
    assert!(
        (m20.max_abs_bias_deg - 4.026).abs() < 1e-3,
        "{}",
        m20.max_abs_bias_deg
    );
}

#[test]
fn a_settled_heading_has_the_same_settling_time_on_any_long_enough_horizon() {
    // 8 Hz on the cg settles at 4.96 s and stays: the figure does not depend on the run
    // length once the run leaves the ripple window after it.
    let (m20, _) = step(8.0, 0.0, 20.0);
    let (m40, _) = step(8.0, 0.0, 40.0);
    let (t20, t40) = (m20.settling_time.unwrap(), m40.settling_time.unwrap());
    assert!((t20 - 4.96).abs() < 0.005, "{t20}");
    assert_eq!(t20, t40);
    assert!(m20.steady_state_deviation_deg.unwrap() < 0.3);
    // A run too short to leave the ripple window after the entry into the band: the heading
    // is in the band at the end, but that is not yet settling.
    let (m8, r8) = step(8.0, 0.0, 8.0);
    let t_end = *r8.t.last().unwrap();
    assert!((r8.psi.last().unwrap().to_degrees() - 15.0).abs() < 0.3);
    assert!(t_end - t20 < 5.0);
    assert!(!m8.settled && m8.settling_time.is_none(), "{m8:?}");
}

#[test]
fn the_settling_rule_needs_the_ripple_window_in_the_band_and_a_steady_state_inside_it() {
    let spec = StepSpec {
        horizon: 20.0,
        ..StepSpec::default()
    };
    let (sp, tol) = (spec.setpoint(), spec.tolerance());
    assert!((tol - 0.02 * 15f64.to_radians()).abs() < 1e-15);
    let inside = bauv::sim::affine::SteadyState {
        x: [0.0, 0.0, sp],
        beta: 0.0,
        deviation: 0.9 * tol,
    };
    let outside = bauv::sim::affine::SteadyState {
        deviation: 1.1 * tol,
        ..inside
    };
    assert_eq!(
        spec.settling_time(Some(4.96), 20.0, Some(&inside)),
        Some(4.96)
    );
    // Entry exactly one ripple window before the end still counts; later does not.
    assert_eq!(
        spec.settling_time(Some(15.0), 20.0, Some(&inside)),
        Some(15.0)
    );
    assert_eq!(spec.settling_time(Some(15.01), 20.0, Some(&inside)), None);
    assert_eq!(spec.settling_time(Some(19.967), 20.0, Some(&inside)), None);
    assert_eq!(spec.settling_time(None, 20.0, Some(&inside)), None);
    assert_eq!(spec.settling_time(Some(4.96), 20.0, Some(&outside)), None);
    assert_eq!(spec.settling_time(Some(4.96), 20.0, None), None);
    // A run shorter than the window: only a heading in the band all along is settled.
    assert_eq!(spec.settling_time(Some(0.0), 3.0, Some(&inside)), Some(0.0));
    assert_eq!(spec.settling_time(Some(0.5), 3.0, Some(&inside)), None);
}

#[test]
fn step_specs_are_validated_naming_the_field() {
    let ok = StepSpec::new(15.0, 30.0, 20).unwrap();
    assert_eq!((ok.band, ok.ripple_window), (0.02, 5.0));
    for (bad, field) in [
        (StepSpec { band: 0.0, ..ok }, "sweep.band"),
        (StepSpec { band: 1.0, ..ok }, "sweep.band"),
        (
            StepSpec {
                ripple_window: -1.0,
                ..ok
            },
            "sweep.ripple_window",
        ),
        (
            StepSpec {
                horizon: f64::NAN,
                ..ok
            },
            "sweep.horizon",
        ),
        (
            StepSpec {
                points_per_period: 0,
                ..ok
            },
            "sweep.points_per_period",
        ),
        (
            StepSpec {
                setpoint_deg: f64::INFINITY,
                ..ok
            },
            "sweep.setpoint_deg",
        ),
    ] {
        let e = bad.validate("sweep").unwrap_err().to_string();
        assert!(e.contains(&format!("`{field}`")), "{e}");
    }
    // Documented defaults, field by field.
    let parsed: StepSpec = serde_json::from_str(r#"{ "horizon": 12 }"#).unwrap();
    assert_eq!(
        parsed,
        StepSpec {
            horizon: 12.0,
            ..StepSpec::default()
        }
    );
    assert_eq!(StepSpec::default().setpoint_deg, 15.0);
    assert_eq!(StepSpec::default().points_per_period, 20);
    assert!(serde_json::from_str::<StepSpec>(r#"{ "window": 3 }"#).is_err());
}

#[test]
fn cli_simulate_says_when_the_heading_does_not_settle() {
    let dir = std::env::temp_dir().join(format!("bauv-sim-settle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("run.csv");
    let summary = |extra: &[&str]| {
        let mut args = vec!["simulate", "--csv", csv.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = common::bauv(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr)
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    for duration in ["20", "40"] {
        let line = summary(&["--freq", "6", "--dcg", "0.15", "--duration", duration]);
        assert!(
            line.contains("settling (±2%, intersample) not settled within the horizon"),
            "{line}"
        );
    }
    let line = summary(&["--freq", "8", "--dcg", "0", "--duration", "20"]);
    assert!(
        line.contains("settling (±2%, intersample) 4.960 s"),
        "{line}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The optimal law, reporting a made-up estimate (the state it saw, scaled) so that the CSV
/// carries the estimate columns.
struct Reporting {
    law: LqrController,
    seen: Option<Vector3<f64>>,
}

impl bauv::sim::Controller for Reporting {
    fn bias(&mut self, k: usize, x: &Vector3<f64>) -> f64 {
        self.seen = Some(x * 0.9 + Vector3::new(1e-3, -2e-3, k as f64 * 1e-4));
        self.law.bias(k, x)
    }
    fn setpoint(&self) -> Option<f64> {
        self.law.setpoint()
    }
    fn estimate(&self) -> Option<Vector3<f64>> {
        self.seen
    }
}

/// A run streamed point by point (`simulate_into`, nothing held) is measured and written as
/// the recorded run is: the step figures of the streaming meter equal those computed from the
/// whole arrays by the module's own array functions and by an intersample line computed here,
/// and the streamed CSV equals the CSV of the recorded response, on the paper's plant and on
/// one with a servo lag and a wave (whose points carry β_c and the disturbance).
#[test]
fn a_streamed_run_is_measured_and_written_as_the_recorded_one() {
    use bauv::sim::effects::{Axis, Disturbance, Wave};
    use bauv::sim::step::{band_entry, peak_to_peak};
    let (freq, d_cg) = (6.0, 0.15);
    let p = point(freq, d_cg, 4);
    let disturbance = Disturbance {
        waves: vec![Wave::parse(Axis::N, "0.02@0.7").unwrap()],
        ..Disturbance::default()
    };
    let plants = [
        hybrid(freq, d_cg),
        HybridPlant::with_effects(
            &plant(),
            &FinData::default(),
            OperatingPoint { freq, n_s: 4, d_cg },
            50,
            Some(0.05),
            &disturbance,
            7,
        )
        .unwrap(),
    ];
    let spec = StepSpec {
        horizon: 14.0,
        points_per_period: 50,
        ..StepSpec::default()
    };
    for (n, hp) in plants.iter().enumerate() {
        let law = || Reporting {
            law: LqrController::new(p.lqr.as_ref().unwrap(), setpoint()),
            seen: None,
        };
        let rec = hp.simulate(&mut law(), spec.horizon).unwrap();
        let mut meter = spec.meter(hp);
        let mut streamed = Vec::new();
        let mut csv = bauv::report::text::CsvRows::new(&mut streamed);
        let (layout, samples) = hp
            .simulate_into(
                &mut law(),
                spec.horizon,
                Vector3::zeros(),
                &mut (&mut meter, &mut csv),
            )
            .unwrap();
        csv.finish().unwrap();
        assert_eq!(samples, rec.samples, "plant {n}");
        assert_eq!(layout.points, rec.t.len());
        assert_eq!(layout.t_end, *rec.t.last().unwrap());
        assert_eq!(rec.beta_command.is_some(), n == 1);
        let m = meter.finish(&samples);
        assert_eq!(m, spec.measure(hp, &rec), "plant {n}");
        // The figures from the whole arrays.
        let t_end = layout.t_end;
        let entry = band_entry(&rec.t, &rec.psi, spec.setpoint(), spec.tolerance());
        if m.settled {
            assert_eq!(m.settling_time, entry);
        }
        let ripple = peak_to_peak(&rec.t, &rec.psi, t_end - spec.ripple_window);
        assert_eq!(m.ripple_deg, ripple.to_degrees());
        let bias = rec.beta_command.as_ref().unwrap_or(&rec.beta);
        assert_eq!(m.max_abs_bias_deg, max_abs(bias).to_degrees());
        let s = &samples.psi;
        let mut line = 0.0f64;
        for (&t, &y) in rec.t.iter().zip(&rec.psi) {
            let k = ((t / rec.period).floor() as usize).min(s.len() - 1);
            let next = if k + 1 < s.len() { s[k + 1] } else { s[k] };
            line = line.max((y - (s[k] + (t / rec.period - k as f64) * (next - s[k]))).abs());
        }
        assert_eq!(m.intersample_deg, line.to_degrees());
        assert!(m.intersample_deg > 1e-3, "{m:?}");
        let mut recorded = Vec::new();
        bauv::report::text::write_response_csv(&rec, &mut recorded).unwrap();
        assert_eq!(
            String::from_utf8(streamed).unwrap(),
            String::from_utf8(recorded).unwrap()
        );
    }
}
