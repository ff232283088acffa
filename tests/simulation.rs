//! Hybrid intersample simulation under the optimal controller (paper Figs. 6–9).

mod common;

use bauv::FinData;
use bauv::control::lqr::LqrController;
use bauv::metrics::StepMetrics;
use bauv::sim::{HybridPlant, OpenLoop, TimeResponse};
use common::{plant, point, setpoint};
use nalgebra::Vector3;

fn optimal(freq: f64, d_cg: f64, duration: f64) -> TimeResponse {
    let p = point(freq, d_cg, 4);
    let hp = HybridPlant::new(&plant(), &FinData::default(), freq, 4, d_cg, 50).unwrap();
    let mut c = LqrController::new(p.lqr.as_ref().unwrap(), setpoint());
    hp.simulate(&mut c, duration).unwrap()
}

#[test]
fn fig6_eight_hz_on_the_cg_settles_in_about_five_seconds_with_small_bias() {
    let r = optimal(8.0, 0.0, 20.0);
    let m = StepMetrics::measure(&r, setpoint(), 0.02, 5.0);
    let ts = m.settling_time.expect("settles");
    assert!((4.0..=5.5).contains(&ts), "settling time {ts}");
    assert!(
        m.max_abs_bias.to_degrees() < 3.0,
        "max |β| = {}°",
        m.max_abs_bias.to_degrees()
    );
    assert!((m.max_abs_bias.to_degrees() - 1.42).abs() < 0.05);
    // The samples reach ψ* in the terminal phase; the intersample ripple is small.
    assert!(
        m.terminal_sample_error.to_degrees() < 1e-3,
        "{}",
        m.terminal_sample_error.to_degrees()
    );
    assert!(m.ripple.to_degrees() < 0.5);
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
    let m = StepMetrics::measure(&r, setpoint(), 0.02, 5.0);
    assert!(
        m.wrong_way.to_degrees() > 1.4,
        "wrong-way swing {}°",
        m.wrong_way.to_degrees()
    );
    assert!(m.settling_time.is_some() && m.terminal_sample_error.to_degrees() < 1e-3);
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
    let m8 = StepMetrics::measure(&optimal(8.0, 0.0, 20.0), setpoint(), 0.02, 5.0);
    let m6 = StepMetrics::measure(&optimal(6.0, 0.0, 20.0), setpoint(), 0.02, 5.0);
    assert!(m6.max_abs_bias > m8.max_abs_bias);
    assert!(
        m6.ripple > m8.ripple,
        "ripple 6 Hz {} vs 8 Hz {}",
        m6.ripple,
        m8.ripple
    );
    // Paper Case 2: |F_y| < 60 N and |M_z| < 1 N·m hold per fin (half the pair's values).
    assert!(m6.max_abs_force / 2.0 < 60.0 && m6.max_abs_moment / 2.0 < 1.0);
    let o6 = StepMetrics::measure(&optimal(6.0, 0.15, 30.0), setpoint(), 0.02, 5.0);
    assert!(
        o6.overshoot > 2.0 * m6.overshoot,
        "6 Hz, 0.15 m overshoot {}",
        o6.overshoot.to_degrees()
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
        let hp = HybridPlant::new(&plant(), &FinData::default(), f, ns, d, ppp).unwrap();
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
