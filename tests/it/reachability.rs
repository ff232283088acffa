//! The stabilizability line: where the unstable yaw mode becomes unreachable from β.

use crate::common;

use bauv::analysis::DesignSpec;
use bauv::reachability::{self, TOLERANCE};

fn map(freq: f64) -> bauv::PeriodMap {
    let spec = DesignSpec::default();
    bauv::PeriodMap::new(&spec.plant().unwrap(), &spec.fins, freq).unwrap()
}

#[test]
fn the_line_is_where_the_unstable_mode_loses_its_input() {
    for (freq, expected) in [(8.0, 0.166495), (6.0, 0.166509)] {
        let m = map(freq);
        let d = reachability::locate(&m, 4, 0.0, 0.3).unwrap();
        assert!((d - expected).abs() < 1e-6, "{freq} Hz: {d}");
        // PBH: wᵀB_d vanishes there, and a zero of G(z) sits on the unstable pole.
        let model = m.discrete(4, d).unwrap();
        let (lambda, w) = reachability::unstable_mode(&model.A_d).unwrap();
        assert!((w.transpose() * model.A_d - lambda * w.transpose()).norm() < 1e-12);
        assert!(reachability::measure(&w, &model.B_d).abs() < 1e-7);
        let g = bauv::PulseTransfer::new(&model);
        let nearest = g
            .zeros
            .iter()
            .map(|z| (z - lambda).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-5,
            "{freq} Hz: zero {nearest} from λ_u = {lambda}"
        );
        // The bracket is closed to the tolerance: the measure changes sign across it.
        let rho = |x: f64| reachability::measure(&w, &m.discrete(4, x).unwrap().B_d);
        assert!(rho(d - TOLERANCE) * rho(d + TOLERANCE) <= 0.0);
    }
}

#[test]
fn analyze_json_reports_the_line_only_when_near() {
    let near = common::bauv(&["analyze", "--freq", "8", "--dcg", "0.15", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&common::stdout(&near)).unwrap();
    let s = &v["stabilizability"];
    assert!((s["unreachable_d_cg_m"].as_f64().unwrap() - 0.166495).abs() < 1e-6);
    assert!((s["distance_m"].as_f64().unwrap() + 0.016495).abs() < 1e-6);
    assert!((s["unstable_pole"].as_f64().unwrap() - 1.392851).abs() < 1e-6);
    let far = common::bauv(&["analyze", "--freq", "8", "--dcg", "0", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&common::stdout(&far)).unwrap();
    assert!(v.get("stabilizability").is_none());
}
