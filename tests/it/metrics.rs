//! Figures of merit: sinusoid fits, tracking errors, and the step's elementary measures.

use crate::common;
use bauv::discretize::OperatingPoint;

use bauv::metrics::{TrackingMetrics, sinusoid_fit_r2};
use bauv::sim::step::{band_entry, peak_to_peak};

#[test]
fn a_sinusoid_fits_exactly_and_a_ramp_does_not() {
    let omega = 0.2;
    let t: Vec<f64> = (0..400).map(|k| k as f64 * 0.25).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 0.3 * (omega * t + 0.4).sin() - 0.1)
        .collect();
    assert!((sinusoid_fit_r2(&t, &y, omega, 0.0) - 1.0).abs() < 1e-12);
    // A signal at three times the frequency has almost no component at ω over whole periods.
    let y3: Vec<f64> = t.iter().map(|t| (3.0 * omega * t).sin()).collect();
    let from = *t.last().unwrap() - 2.0 * std::f64::consts::PI / omega;
    assert!(sinusoid_fit_r2(&t, &y3, omega, from) < 0.05);
}

#[test]
fn band_entry_and_peak_to_peak_on_known_signals() {
    let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
    // A first-order rise to 1 with time constant 1: inside ±2 % from t = ln 50.
    let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
    let entry = band_entry(&t, &y, 1.0, 0.02).unwrap();
    assert!((entry - 50f64.ln()).abs() <= 0.01, "{entry}");
    // Peak to peak of a sinusoid of amplitude 0.5 over its last periods.
    let s: Vec<f64> = t
        .iter()
        .map(|t| 0.5 * (2.0 * std::f64::consts::PI * t).sin())
        .collect();
    let p = peak_to_peak(&t, &s, 5.0);
    assert!((p - 1.0).abs() < 1e-3, "{p}");
}

#[test]
fn inverse_tracking_at_8_hz_has_exact_samples_and_the_measured_heading_error() {
    use bauv::control::inverse::InverseController;
    use bauv::control::reference::CommandGenerator;
    let p = common::point(8.0, 0.0, 4);
    let inv = p.inverse.as_ref().unwrap();
    let spec = common::spec(8.0, 0.0, 4);
    let plant = bauv::sim::HybridPlant::new(
        &common::plant(),
        &spec.fins,
        OperatingPoint {
            freq: 8.0,
            n_s: 4,
            d_cg: 0.0,
        },
        50,
    )
    .unwrap();
    let g = CommandGenerator {
        amplitude: 15f64.to_radians(),
        omega_r: 0.2,
        ..CommandGenerator::default()
    };
    let mut c = InverseController::with_generator(&p.model, inv, &g, 82);
    let r = plant.simulate(&mut c, 40.0).unwrap();
    let m = TrackingMetrics::measure(&r, inv.relative_degree).unwrap();
    assert_eq!(m.from_sample, inv.relative_degree);
    assert!(m.sample_error < 1e-10, "{}", m.sample_error);
    assert!(
        (m.heading_error.to_degrees() - 1.04).abs() < 0.01,
        "{}",
        m.heading_error.to_degrees()
    );
    assert!((m.max_abs_bias.to_degrees() - 2.94).abs() < 0.01);
}
