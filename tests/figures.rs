//! Figure functions draw their data into SVG files.

mod common;

use bauv::analysis::Cx;
use bauv::figures::{self, FinForcingPlot, PoleZeroData, ResponseData};
use bauv::studies::{Results, run_study};
use common::small_paper;

#[test]
fn figure_functions_render_svg_files() {
    let dir = tempfile::tempdir().unwrap();
    let Results::Paper(r) = run_study(&small_paper()).unwrap() else {
        panic!("a paper study")
    };
    let case = &r.cases[1];
    let trace = case.trace.as_ref().unwrap();
    let data = ResponseData::new("test", trace);
    assert_eq!(data.heading.y, trace.heading_deg.y);
    assert!(data.modified_output.is_some());
    let path = dir.path().join("r.svg");
    figures::response_figure(&data, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("time [s]")
            && svg.contains("ψ [deg]")
            && svg.contains("y_a[k]")
    );
    let pz = PoleZeroData {
        title: "pz".into(),
        zeros: vec![Cx { re: -1.5, im: 0.0 }],
        poles: vec![Cx { re: 1.0, im: 0.0 }],
        closed_loop_poles: vec![Cx { re: 0.3, im: 0.2 }],
    };
    figures::pole_zero_figure(&pz, &dir.path().join("pz.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("pz.svg")).unwrap();
    assert!(svg.contains("Re z") && svg.contains("unit circle") && svg.contains("<circle"));
    let f = &r.fin_forcing;
    let plot = FinForcingPlot {
        title: "fins".into(),
        bias_deg: f.bias_deg.clone(),
        phase: f.phase.clone(),
        fin_force: f.fin_force.clone(),
        fin_moment: f.fin_moment.clone(),
        pair_force: f.pair_force.clone(),
        pair_moment: f.pair_moment.clone(),
    };
    figures::fin_forcing_figure(&plot, &dir.path().join("fin.svg")).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("fin.svg")).unwrap();
    assert!(svg.contains("β = 20°") && svg.contains("M_z [N·m]"));
}

#[test]
fn decimation_keeps_envelope_and_ends() {
    let x: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
    let y: Vec<f64> = x.iter().map(|t| (t * 300.0).sin() + t).collect();
    let (dx, dy) = bauv::trace::decimate(&x, &y, 100);
    assert!(dx.len() <= 400 && dx.len() >= 200);
    assert_eq!((dx[0], *dx.last().unwrap()), (x[0], *x.last().unwrap()));
    let max = y.iter().cloned().fold(f64::MIN, f64::max);
    let min = y.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(dy.iter().cloned().fold(f64::MIN, f64::max), max);
    assert_eq!(dy.iter().cloned().fold(f64::MAX, f64::min), min);
    assert!(dx.windows(2).all(|w| w[0] < w[1]));
}
